//! A small network of "hosts" for the federation tests: Linux network namespaces made
//! and removed by the test itself, each with one `eth0` (multicast on) on a bridge that
//! lives in a namespace of its own (the "switch"). Nothing on the host's own interfaces
//! changes. A link is cut by taking the host's switch port off the bridge: the host's
//! `eth0` stays up (as when a cable is pulled at the far end), frames go nowhere.
//!
//! Needs root (or CAP_NET_ADMIN) and iproute2; [`Network::available`] says why not.

use std::process::{Command, Stdio};

/// One test network: `<prefix>sw` (the bridge) and `<prefix>h1` … `<prefix>hN`, host i at
/// `10.<subnet>.0.<i>/24`. Removed when dropped.
pub struct Network {
    prefix: String,
    hosts: usize,
    subnet: u8,
    switch: bool,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("ip {}: {e}", args.join(" ")))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Network {
    /// Why this machine cannot make test networks, if it cannot (tries one namespace).
    pub fn unavailable() -> Option<String> {
        static PROBES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = PROBES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let probe = format!("afprobe{}x{n}", std::process::id());
        match ip(&["netns", "add", &probe]) {
            Ok(()) => {
                let _ = ip(&["netns", "del", &probe]);
                None
            }
            Err(e) => Some(format!(
                "cannot create a network namespace (needs root and iproute2): {e}"
            )),
        }
    }

    /// Makes the network. `prefix` must be short (namespace and link names) and unique
    /// among the tests running at once; `subnet` picks the addresses.
    pub fn new(prefix: &str, hosts: usize, subnet: u8) -> Result<Self, String> {
        let net = Network {
            prefix: prefix.to_string(),
            hosts: 0,
            subnet,
            switch: true,
        };
        // Leftovers of a killed earlier run with the same prefix.
        for i in 1..=hosts {
            let _ = ip(&["netns", "del", &net.host(i)]);
        }
        let _ = ip(&["netns", "del", &net.switch()]);
        let mut net = net;
        let sw = net.switch();
        ip(&["netns", "add", &sw])?;
        ip(&["-n", &sw, "link", "add", "br0", "type", "bridge"])?;
        ip(&["-n", &sw, "link", "set", "br0", "up"])?;
        for i in 1..=hosts {
            let h = net.host(i);
            ip(&["netns", "add", &h])?;
            net.hosts = i;
            let port = format!("p{i}");
            ip(&[
                "-n", &sw, "link", "add", &port, "type", "veth", "peer", "name", "eth0", "netns",
                &h,
            ])?;
            ip(&["-n", &sw, "link", "set", &port, "master", "br0", "up"])?;
            let addr = format!("{}/24", net.address(i));
            ip(&["-n", &h, "addr", "add", &addr, "dev", "eth0"])?;
            ip(&["-n", &h, "link", "set", "eth0", "up", "multicast", "on"])?;
            ip(&["-n", &h, "link", "set", "lo", "up"])?;
            ip(&["-n", &h, "route", "add", "224.0.0.0/4", "dev", "eth0"])?;
        }
        Ok(net)
    }

    /// A namespace of one host only, whose `lo` has multicast on (many federates on one
    /// host). Removed when dropped.
    pub fn single_host_with_multicast_lo(prefix: &str) -> Result<Self, String> {
        let net = Network {
            prefix: prefix.to_string(),
            hosts: 0,
            subnet: 0,
            switch: false,
        };
        let _ = ip(&["netns", "del", &net.host(1)]);
        let mut net = net;
        let h = net.host(1);
        ip(&["netns", "add", &h])?;
        net.hosts = 1;
        ip(&["-n", &h, "link", "set", "lo", "up", "multicast", "on"])?;
        ip(&["-n", &h, "route", "add", "224.0.0.0/4", "dev", "lo"])?;
        Ok(net)
    }

    fn switch(&self) -> String {
        format!("{}sw", self.prefix)
    }

    /// The namespace name of host `i` (1-based).
    pub fn host(&self, i: usize) -> String {
        format!("{}h{i}", self.prefix)
    }

    /// The address of host `i`.
    pub fn address(&self, i: usize) -> String {
        format!("10.{}.0.{i}", self.subnet)
    }

    /// A command that runs `program` in host `i`'s namespace.
    pub fn command(&self, i: usize, program: &std::path::Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.host(i)]).arg(program);
        c
    }

    /// Cuts host `i` off the network (its `eth0` stays up).
    pub fn cut(&self, i: usize) {
        ip(&[
            "-n",
            &self.switch(),
            "link",
            "set",
            &format!("p{i}"),
            "nomaster",
        ])
        .unwrap_or_else(|e| panic!("cutting host {i}: {e}"));
    }

    /// Joins host `i` to the network again.
    pub fn heal(&self, i: usize) {
        ip(&[
            "-n",
            &self.switch(),
            "link",
            "set",
            &format!("p{i}"),
            "master",
            "br0",
        ])
        .unwrap_or_else(|e| panic!("reconnecting host {i}: {e}"));
    }
}

impl Drop for Network {
    fn drop(&mut self) {
        for i in 1..=self.hosts {
            let _ = ip(&["netns", "del", &self.host(i)]);
        }
        if self.switch {
            let _ = ip(&["netns", "del", &self.switch()]);
        }
    }
}

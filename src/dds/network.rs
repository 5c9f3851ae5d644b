//! Which networks a process's DDS participant uses, and how often it announces itself.
//!
//! One setting per process (the CLI sets it from `--dds-network` or the launch
//! config's `[network]` before any federate joins; [`crate::dds::Federation::join`]
//! reads it), because every federate of a process shares its one participant.

use std::net::IpAddr;
use std::sync::OnceLock;
use std::time::Duration;

/// How often a participant announces itself (SPDP). RustDDS's default is 10 s with
/// a 50 s lease; aerofed announces every 2 s, so its lease (five announcements) is
/// 10 s, as Cyclone DDS's default. Peers then notice a crashed federate within 10 s
/// (inside the object model's 12 s entity timeout), and a peer that lost us during a
/// network outage finds us again within 2 s of the link's return. The cost is one
/// ~400-byte datagram per destination every 2 s.
pub const ANNOUNCEMENT_PERIOD: Duration = Duration::from_secs(2);

/// The network settings of the process's participant.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct NetworkOptions {
    /// Addresses of the local interfaces DDS announces and joins multicast on
    /// (RustDDS `with_only_networks`); empty: every interface.
    pub only_networks: Vec<IpAddr>,
}

/// The settings could not be taken.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NetworkError {
    /// An address is not one of this host's interface addresses.
    #[error(
        "{address}: not an address of a network interface of this host (its addresses: {available})"
    )]
    NotLocal {
        /// The address asked for.
        address: IpAddr,
        /// The host's addresses, for the message.
        available: String,
    },
    /// Neither an IP address nor the name of an interface with an IPv4 address.
    #[error(
        "{spec:?}: neither an IP address nor a network interface with an IPv4 address (interfaces: {available})"
    )]
    UnknownInterface {
        /// What was given.
        spec: String,
        /// The host's interface names, for the message.
        available: String,
    },
    /// The process's settings were already fixed (by an earlier call or a join).
    #[error("the DDS network settings of this process are already fixed")]
    AlreadySet,
}

static OPTIONS: OnceLock<NetworkOptions> = OnceLock::new();

/// Fixes the settings for this process. Each address must be an address of one of
/// this host's interfaces (checked: RustDDS would silently announce nothing).
pub fn configure(options: NetworkOptions) -> Result<(), NetworkError> {
    let local = local_addresses();
    for a in &options.only_networks {
        if !local.contains(a) {
            return Err(NetworkError::NotLocal {
                address: *a,
                available: local
                    .iter()
                    .map(IpAddr::to_string)
                    .collect::<Vec<_>>()
                    .join(", "),
            });
        }
    }
    OPTIONS.set(options).map_err(|_| NetworkError::AlreadySet)
}

/// The settings in force (the default, every interface, if none were configured;
/// the first call fixes them).
pub fn current() -> &'static NetworkOptions {
    OPTIONS.get_or_init(NetworkOptions::default)
}

/// This host's interface addresses (enumerated as RustDDS does, with `netdev`).
pub fn local_addresses() -> Vec<IpAddr> {
    let mut out = Vec::new();
    for iface in netdev::get_interfaces() {
        out.extend(iface.ipv4.iter().map(|n| IpAddr::V4(n.addr())));
        out.extend(iface.ipv6.iter().map(|n| IpAddr::V6(n.addr())));
    }
    out
}

/// Whether DDS has a multicast-capable interface that is up among `only_networks`
/// (every interface when empty): then RustDDS discovers by multicast (SPDP to
/// 239.255.0.1), and any number of participants on the host find each other.
pub fn multicast_available(only_networks: &[IpAddr]) -> bool {
    netdev::get_interfaces().into_iter().any(|i| {
        i.is_up()
            && i.is_multicast()
            && i.ipv4
                .iter()
                .any(|n| only_networks.is_empty() || only_networks.contains(&IpAddr::V4(n.addr())))
    })
}

/// Resolves a `--dds-network` value: an interface address, or an interface name
/// (all its IPv4 addresses).
pub fn resolve(spec: &str) -> Result<Vec<IpAddr>, NetworkError> {
    if let Ok(a) = spec.parse::<IpAddr>() {
        return Ok(vec![a]);
    }
    let by_name: Vec<IpAddr> = netdev::get_interfaces()
        .into_iter()
        .filter(|i| i.name == spec)
        .flat_map(|i| i.ipv4.into_iter().map(|n| IpAddr::V4(n.addr())))
        .collect();
    if by_name.is_empty() {
        let names: Vec<String> = netdev::get_interfaces()
            .into_iter()
            .map(|i| i.name)
            .collect();
        return Err(NetworkError::UnknownInterface {
            spec: spec.to_string(),
            available: names.join(", "),
        });
    }
    Ok(by_name)
}

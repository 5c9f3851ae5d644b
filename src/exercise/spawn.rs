//! `aerofed exercise --spawn`: the atmosphere and every aircraft of a launch config as
//! their own federate processes, supervised by the exercise process.
//!
//! The exercise process keeps the scripts, the recorder, the live table and the summary;
//! it sees the spawned aircraft as the federation does, through `/fom/aircraft` and
//! `/fom/flight_data`, and commands them with the object model's interactions. Each child
//! is `aerofed federate exercise-aircraft --exercise FILE --aircraft MARKING` (it builds its
//! entity from the launch config exactly as the in-process mode does, and writes its own
//! `OUT/<MARKING>.csv`) or `aerofed federate atmosphere --exercise FILE`.
//!
//! What a separate process cannot get: script actions that have no interaction in the
//! object model (engine failure and restore, wind and turbulence changes) reach only the
//! exercise's own aircraft; for spawned ones they are reported as not applied. Aircraft
//! added by an event are flown in the exercise process.
//!
//! Supervision: [`Supervisor::poll`] reports a child that exited (status or signal); the
//! exercise goes on without it and its exit status says so. On the way out
//! [`Supervisor::stop`] sends SIGTERM (the federates dispose their instances and exit),
//! waits, and kills what is left.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use super::config::ExerciseSpec;

/// Without multicast, RustDDS participants on one host find each other by unicast to
/// 127.0.0.1 in the first 12 port slots only (`../shared/design/dds-notes.md`): the
/// exercise, the atmosphere and the aircraft.
pub const MAX_PARTICIPANTS_ON_HOST: usize = 12;
/// With multicast discovery, RustDDS tries participant ids 0-119 for its ports.
pub const MAX_PARTICIPANTS_WITH_MULTICAST: usize = 120;

/// Why the federates could not be started.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// Too many processes for one host's DDS discovery without multicast.
    #[error(
        "--spawn: {aircraft} aircraft need {needed} DDS participants (the exercise, the atmosphere \
         and one per aircraft), but no network interface that DDS uses here has multicast, and \
         without it RustDDS participants on one host find each other only by unicast to \
         127.0.0.1 in the first {MAX_PARTICIPANTS_ON_HOST} port slots. Give DDS a multicast-capable \
         interface (--dds-network IFACE; in a network namespace of your own, `ip link set lo \
         multicast on`), or run this launch config without --spawn"
    )]
    TooMany {
        /// Aircraft in the launch config.
        aircraft: usize,
        /// Participants needed.
        needed: usize,
    },
    /// More processes than RustDDS has participant ids for.
    #[error(
        "--spawn: {aircraft} aircraft need {needed} DDS participants (the exercise, the atmosphere \
         and one per aircraft), more than the {MAX_PARTICIPANTS_WITH_MULTICAST} participant ids \
         RustDDS has on one host and domain; run this launch config without --spawn"
    )]
    TooManyForIds {
        /// Aircraft in the launch config.
        aircraft: usize,
        /// Participants needed.
        needed: usize,
    },
    /// A child could not be started.
    #[error("--spawn: starting {name} ({program}): {source}")]
    Start {
        /// What it was to be.
        name: String,
        /// The program.
        program: String,
        /// Why.
        source: std::io::Error,
    },
}

/// One supervised federate process.
#[derive(Debug)]
struct Federate {
    name: String,
    child: Child,
    exited: bool,
}

/// The federate processes of an exercise.
#[derive(Debug, Default)]
pub struct Supervisor {
    children: Vec<Federate>,
}

impl Supervisor {
    /// Starts `program` (the `aerofed` binary) as the atmosphere federate and one
    /// aircraft federate per aircraft of `spec`, on `domain`, writing their CSV files
    /// into `out_dir` and their output to `out_dir/<name>.log`.
    pub fn start(
        program: &Path,
        spec: &ExerciseSpec,
        domain: u16,
        out_dir: &Path,
        csv_rate_hz: f64,
        physics_dt_s: f64,
    ) -> Result<Self, SpawnError> {
        let aircraft = spec.aircraft.len();
        let needed = aircraft + 2;
        let networks = &crate::dds::network::current().only_networks;
        if needed > MAX_PARTICIPANTS_WITH_MULTICAST {
            return Err(SpawnError::TooManyForIds { aircraft, needed });
        }
        if needed > MAX_PARTICIPANTS_ON_HOST && !crate::dds::network::multicast_available(networks)
        {
            return Err(SpawnError::TooMany { aircraft, needed });
        }
        // The children use the networks this process uses.
        let network_args: Vec<String> = networks
            .iter()
            .flat_map(|a| ["--dds-network".to_string(), a.to_string()])
            .collect();
        let mut s = Supervisor::default();
        let file = spec.path.display().to_string();
        let mut atmosphere = Command::new(program);
        atmosphere.args(&network_args);
        atmosphere.args(["federate", "atmosphere", "--exercise", &file, "--domain"]);
        atmosphere.arg(domain.to_string());
        s.spawn("atmosphere".into(), atmosphere, out_dir, program)?;
        for a in &spec.aircraft {
            let marking = a.marking.as_str().to_string();
            let mut c = Command::new(program);
            c.args(&network_args);
            c.args([
                "federate",
                "exercise-aircraft",
                "--exercise",
                &file,
                "--aircraft",
                &marking,
            ]);
            c.arg("--domain").arg(domain.to_string());
            c.arg("--dt").arg(physics_dt_s.to_string());
            c.arg("--csv").arg(out_dir.join(csv_name(&marking)));
            c.arg("--csv-rate-hz").arg(csv_rate_hz.to_string());
            if let Err(e) = s.spawn(marking, c, out_dir, program) {
                s.stop(Duration::from_secs(2));
                return Err(e);
            }
        }
        Ok(s)
    }

    fn spawn(
        &mut self,
        name: String,
        mut c: Command,
        out_dir: &Path,
        program: &Path,
    ) -> Result<(), SpawnError> {
        let err = |source| SpawnError::Start {
            name: name.clone(),
            program: program.display().to_string(),
            source,
        };
        let log =
            std::fs::File::create(out_dir.join(format!("{}.log", sanitize(&name)))).map_err(err)?;
        let log2 = log.try_clone().map_err(err)?;
        c.stdin(Stdio::null()).stdout(log).stderr(log2);
        let child = c.spawn().map_err(err)?;
        tracing::info!(federate = %name, pid = child.id(), "federate started");
        self.children.push(Federate {
            name,
            child,
            exited: false,
        });
        Ok(())
    }

    /// Children that exited since the last call, as messages (`"federate W2 exited: ..."`).
    pub fn poll(&mut self) -> Vec<String> {
        let mut out = Vec::new();
        for f in self.children.iter_mut().filter(|f| !f.exited) {
            match f.child.try_wait() {
                Ok(Some(status)) => {
                    f.exited = true;
                    out.push(format!(
                        "federate {} exited during the exercise: {status}",
                        f.name
                    ));
                }
                Ok(None) => {}
                Err(e) => {
                    f.exited = true;
                    out.push(format!("federate {}: cannot be watched: {e}", f.name));
                }
            }
        }
        out
    }

    /// Asks every running child to stop (SIGTERM), waits up to `grace`, then kills the
    /// rest. Returns the children that did not exit cleanly when asked.
    pub fn stop(&mut self, grace: Duration) -> Vec<String> {
        for f in self.children.iter().filter(|f| !f.exited) {
            terminate(f.child.id());
        }
        let t0 = Instant::now();
        let mut out = Vec::new();
        for f in self.children.iter_mut().filter(|f| !f.exited) {
            loop {
                match f.child.try_wait() {
                    Ok(Some(status)) => {
                        if !status.success() {
                            out.push(format!("federate {} stopped with {status}", f.name));
                        }
                        break;
                    }
                    Ok(None) if t0.elapsed() < grace => {
                        std::thread::sleep(Duration::from_millis(20))
                    }
                    _ => {
                        let _ = f.child.kill();
                        let _ = f.child.wait();
                        out.push(format!(
                            "federate {} did not stop within {:.0} s and was killed",
                            f.name,
                            grace.as_secs_f64()
                        ));
                        break;
                    }
                }
            }
            f.exited = true;
        }
        out
    }
}

impl Drop for Supervisor {
    fn drop(&mut self) {
        if self.children.iter().any(|f| !f.exited) {
            self.stop(Duration::from_secs(3));
        }
    }
}

/// The CSV file name of an aircraft (as the in-process mode names it).
pub fn csv_name(marking: &str) -> PathBuf {
    PathBuf::from(format!("{}.csv", sanitize(marking)))
}

/// File-name-safe form of a marking (as the runner's).
pub(crate) fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// SIGTERM to `pid` (through kill(1): no unsafe code for one signal per child).
fn terminate(pid: u32) {
    let sent = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status();
    if !matches!(sent, Ok(s) if s.success()) {
        tracing::debug!(pid, "SIGTERM not delivered (the process may have exited)");
    }
}

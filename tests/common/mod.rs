//! Helpers shared by the integration tests.

#![allow(dead_code)]

pub mod idl;
pub mod netns;

use std::path::PathBuf;

/// `idl/aerofed_msgs` in this repository.
pub fn idl_package_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("idl/aerofed_msgs")
}

/// Whether the test runs under CI (env `CI` set and not empty/"false"/"0"):
/// missing tools are then a failure, not a skip.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

/// Skips (prints why and returns `true`) or, under CI, panics.
pub fn skip_or_fail(why: &str) -> bool {
    if in_ci() {
        panic!("required in CI (env CI is set): {why}");
    }
    // Written to the process's stderr directly (not eprintln!) so that libtest's
    // output capture does not hide the notice of a passing-but-skipped test.
    use std::io::Write;
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED: {why} (with env CI set this is a failure)"
    );
    true
}

/// A child process that is killed (by its own pid) when the guard is dropped, so
/// a failing test leaves nothing running.
pub struct ChildGuard(pub Option<std::process::Child>);

impl ChildGuard {
    /// The child.
    pub fn child(&mut self) -> &mut std::process::Child {
        self.0
            .as_mut()
            .unwrap_or_else(|| panic!("child already reaped"))
    }

    /// Closes the child's stdin (its signal to stop) and waits up to `limit` for
    /// it to exit; kills it if it does not. Returns its exit status, if any.
    pub fn finish(&mut self, limit: std::time::Duration) -> Option<std::process::ExitStatus> {
        let mut child = self.0.take()?;
        drop(child.stdin.take());
        let deadline = std::time::Instant::now() + limit;
        loop {
            match child.try_wait() {
                Ok(Some(status)) => return Some(status),
                Ok(None) if std::time::Instant::now() < deadline => {
                    std::thread::sleep(std::time::Duration::from_millis(20))
                }
                _ => {
                    let _ = child.kill();
                    let _ = child.wait();
                    return None;
                }
            }
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Forwards the lines of a child's stdout to an unbounded tokio channel from a
/// plain thread.
pub fn forward_lines(
    out: std::process::ChildStdout,
) -> tokio::sync::mpsc::UnboundedReceiver<String> {
    use std::io::BufRead;
    let (tx, rx) = tokio::sync::mpsc::unbounded_channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(out).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    rx
}

/// A deterministic Aircraft sample for entity `entity` at step `seq`: every field
/// set to a distinct, exactly representable value.
pub fn aircraft_sample(entity: u16, seq: u32) -> aerofed::federation::wire::Aircraft {
    use aerofed::federation::wire::*;
    let e = f64::from(entity);
    let s = f64::from(seq);
    let ef = f32::from(entity);
    let sf = seq as f32;
    Aircraft {
        entity_id: EntityIdentifier::new(7, 3, entity),
        sim_time_ns: i64::from(seq) * 50_000_000,
        entity_type: EntityType {
            kind: EntityType::KIND_PLATFORM,
            domain: EntityType::DOMAIN_AIR,
            country: 225,
            category: 1,
            subcategory: 3,
            specific: u8::try_from(entity % 200).unwrap_or(0),
            extra: 9,
        },
        marking: Marking::new(&format!("VIPER{entity:02}")).unwrap_or_default(),
        force_id: Aircraft::FORCE_FRIENDLY,
        damage_state: Aircraft::DAMAGE_SLIGHT,
        is_frozen: seq % 2 == 1,
        dead_reckoning_algorithm: Aircraft::DRM_RVW,
        world_location_ecef_m: Vector3d {
            x: 4_000_000.5 + e,
            y: -123_456.25 - s,
            z: 4_900_000.125 + e * 0.5,
        },
        orientation: Orientation {
            psi_rad: 0.5 + ef * 0.25,
            theta_rad: -0.125,
            phi_rad: 0.0625 * sf,
        },
        velocity_ecef_mps: Vector3f {
            x: 100.5,
            y: -20.25 - ef,
            z: 3.0,
        },
        acceleration_ecef_mps2: Vector3f {
            x: 0.5,
            y: -9.75,
            z: 0.125 * ef,
        },
        angular_velocity_body_radps: Vector3f {
            x: 0.01,
            y: -0.02,
            z: 0.03 + sf,
        },
    }
}

/// The NESC check-case data: `AEROFED_NESC_DIR`, or `../shared/verification/nesc` beside
/// the crate. Returns `None` (after printing why) when it is missing outside CI; panics
/// when it is missing and `CI` is set, because CI must run the verification.
pub fn nesc_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("AEROFED_NESC_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/verification/nesc")
        });
    if dir.join("Atmospheric_checkcases").is_dir() {
        return Some(dir);
    }
    skip_or_fail(&format!(
        "{test}: NESC check-case data not found at {} (set AEROFED_NESC_DIR)",
        dir.display()
    ));
    None
}

/// A fresh scratch directory under the target directory.
pub fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The aerofed binary built for this test run.
pub fn aerofed() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_aerofed"))
}

/// Whether the NASA F-16's DAVE-ML files that `tables/f16/aircraft.toml` refers to
/// (in `../shared`) are there; skips (or, under CI, fails) when not.
pub fn f16_available() -> bool {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/verification/nesc/All_models/F16_package/F16_S119_source");
    dir.join("F16_aero.dml").is_file()
        || !skip_or_fail(&format!(
            "the F-16 needs the NESC DAVE-ML files in {}",
            dir.display()
        ))
}

//! `aerofed exercise` in real time on DDS (loopback): an external `federate aircraft`
//! joins a running exercise and appears in its summary and recording; `--spawn` runs the
//! aircraft as federate processes of their own, and a federate that crashes is reported,
//! the exercise goes on, and its exit status says so. MCAP recordings of these runs are
//! read by the independent Python reader (`tests/peers/mcap_check.py`).
//!
//! Domains 113–115 (each test its own, so they can run side by side).

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::ChildGuard;

fn config(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch-configs")
        .join(name)
        .display()
        .to_string()
}

fn summary(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("summary.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", out.join("summary.json").display()));
    serde_json::from_str(&text).unwrap()
}

fn aircraft<'a>(s: &'a serde_json::Value, marking: &str) -> &'a serde_json::Value {
    s["aircraft"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["marking"] == marking)
        .unwrap_or_else(|| panic!("no {marking} in {:#}", s["aircraft"]))
}

/// Decodes every message of a recording with the independent Python reader and returns
/// how many it decoded, or `None` when the reader is not installed (outside CI).
fn mcap_decoded(recording: &Path) -> Option<u64> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/peers/mcap_check.py");
    let jsonl = recording.with_extension("jsonl");
    let o = match Command::new("python3")
        .arg(&script)
        .arg(recording)
        .arg(&jsonl)
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            common::skip_or_fail(&format!("python3 not runnable: {e}"));
            return None;
        }
    };
    let err = String::from_utf8_lossy(&o.stderr);
    if o.status.code() == Some(2) {
        common::skip_or_fail(&format!("the Python MCAP reader is not installed: {err}"));
        return None;
    }
    assert!(
        o.status.success(),
        "mcap_check.py on {}: {err}",
        recording.display()
    );
    let n = err
        .lines()
        .find_map(|l| {
            l.strip_prefix("decoded ")?
                .strip_suffix(" messages")?
                .parse()
                .ok()
        })
        .unwrap_or_else(|| panic!("no count in {err}"));
    Some(n)
}

/// An aircraft federate started by hand joins the 49 s level-flight exercise while it
/// runs: it is in the summary as external, with the distance it flew, and its samples
/// are in the recording.
#[test]
fn an_external_aircraft_federate_joins_a_running_exercise() {
    let out = common::scratch("exercise_rt_external");
    let mut ex = ChildGuard(Some(
        common::aerofed()
            .args(["exercise", &config("p68b-level-49s.toml")])
            .args([
                "--duration",
                "14",
                "--domain",
                "113",
                "--no-pictures",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    ));
    std::thread::sleep(Duration::from_secs(1));
    let mut ext = ChildGuard(Some(
        common::aerofed()
            .args(["federate", "aircraft", "--model"])
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tables/p68b"))
            .args(["--entity", "2.2.2", "--marking", "EXT", "--autopilot"])
            .args(["--lat-deg", "52.0", "--lon-deg", "10.0", "--alt-m", "1500"])
            .args(["--heading-deg", "90", "--tas-mps", "60", "--domain", "113"])
            .args(["--duration", "16"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    ));
    let status = ex
        .finish(Duration::from_secs(40))
        .expect("exercise finished");
    assert!(status.success(), "exercise failed: {status}");
    let _ = ext.finish(Duration::from_secs(10));
    let s = summary(&out);
    let e = aircraft(&s, "EXT");
    assert_eq!(e["external"], true, "{e:#}");
    // About 10 s of flight at 60 m/s were seen.
    let d = e["distance_km"].as_f64().unwrap();
    assert!(d > 0.3, "EXT flew {d} km in the exercise's eyes");
    assert_eq!(aircraft(&s, "VICTOR")["external"], false);
    let per_topic = &s["recording"]["per_topic"];
    // 14 s at 60 Hz of VICTOR plus EXT's samples.
    assert!(
        per_topic["/fom/aircraft"].as_u64().unwrap() > 840 + 300,
        "{per_topic:#}"
    );
    if let Some(n) = mcap_decoded(&out.join("recording.mcap")) {
        assert_eq!(n, s["recording"]["messages"].as_u64().unwrap(), "decoded");
    }
}

/// `--spawn`: the atmosphere and the aircraft are processes of their own; the exercise
/// sees its aircraft through DDS, each federate writes its own CSV, and all stop at
/// the end.
#[test]
fn spawn_runs_each_federate_as_its_own_process() {
    let out = common::scratch("exercise_rt_spawn");
    let o = common::aerofed()
        .args(["exercise", &config("p68b-level-49s.toml"), "--spawn"])
        .args([
            "--duration",
            "10",
            "--domain",
            "114",
            "--no-pictures",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{}: {err}", o.status);
    let s = summary(&out);
    assert_eq!(
        s["failures"].as_array().unwrap().len(),
        0,
        "{:#}",
        s["failures"]
    );
    let v = aircraft(&s, "VICTOR");
    assert_eq!(v["external"], true, "{v:#}");
    // 10 s at 150 kt TAS (77 m/s) in calm air: 0.77 km (plus what it flew while the
    // exercise waited for it, if it was seen then).
    let d = v["distance_km"].as_f64().unwrap();
    assert!((0.6..1.1).contains(&d), "VICTOR flew {d} km in 10 s");
    let csv = std::fs::read_to_string(out.join("VICTOR.csv")).unwrap();
    assert!(
        csv.lines().count() > 80,
        "{} CSV lines",
        csv.lines().count()
    );
    assert!(out.join("atmosphere.log").exists());
    // The aircraft heard the atmosphere federate.
    let log = std::fs::read_to_string(out.join("VICTOR.log")).unwrap();
    let last = log
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .expect("summary line");
    let fed: serde_json::Value = serde_json::from_str(last).unwrap();
    assert!(
        fed["counters"]["atmosphere_samples"].as_u64().unwrap() > 50,
        "{fed:#}"
    );
    // It ran its own 60 Hz frame loop for the exercise: its releases (frames run plus
    // releases skipped after a stall) stay on the wall-clock grid, so they are at least
    // 8 s worth, as the distance above. How many of its frames overran is the host's
    // load, not the federate's behaviour, while this binary runs three exercises side
    // by side on two cores: it is reported, and measured where timing belongs, in
    // `cargo bench --bench realtime` and the README's main command in CI.
    let timing = &fed["timing"];
    let frames = timing["frames"].as_u64().unwrap();
    let skipped = timing["skipped_frames"].as_u64().unwrap();
    let overruns = timing["overruns"].as_u64().unwrap();
    assert!(frames + skipped >= 8 * 60, "{timing:#}");
    assert!(overruns <= frames, "{timing:#}");
    assert_eq!(timing["step"]["count"].as_u64(), Some(frames), "{timing:#}");
}

/// A spawned federate killed during the exercise is reported; the exercise goes on to
/// its end and exits 1.
#[test]
fn a_crashed_spawned_federate_is_reported_and_the_exercise_goes_on() {
    let out = common::scratch("exercise_rt_crash");
    let mut ex = ChildGuard(Some(
        common::aerofed()
            .args(["exercise", &config("two-ship-formation.toml"), "--spawn"])
            .args([
                "--duration",
                "12",
                "--domain",
                "115",
                "--no-pictures",
                "--out",
            ])
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    ));
    // Let everything start, then kill the wingman's federate (its CSV path is unique).
    std::thread::sleep(Duration::from_secs(6));
    let pattern = out.join("WING.csv").display().to_string();
    let killed = Command::new("pkill")
        .args(["-KILL", "-f", &pattern])
        .status()
        .unwrap();
    assert!(killed.success(), "no federate matched {pattern}");
    let status = ex
        .finish(Duration::from_secs(40))
        .expect("exercise finished");
    assert_eq!(status.code(), Some(1), "{status}");
    let s = summary(&out);
    let failures: Vec<String> = s["failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    assert!(
        failures
            .iter()
            .any(|f| f.contains("WING") && f.contains("exited")),
        "{failures:?}"
    );
    // The exercise went on: the lead flew all 12 s (about 0.7 km at 110 kt).
    let d = aircraft(&s, "LEAD")["distance_km"].as_f64().unwrap();
    assert!(d > 0.55, "LEAD flew {d} km");
    assert!((s["duration_s"].as_f64().unwrap() - 12.0).abs() < 0.1);
}

//! Interop with eProsima Fast DDS 2.9 (Debian `libfastrtps-dev`), ROS 2's default
//! middleware: a C++ peer (`tests/peers/fastdds/fastdds_peer.cpp`, built by
//! `tests/peers/fastdds/build.sh` into the target directory, its types generated from
//! `idl/` by `fastddsgen -cs -typeros2`) against a real aircraft federate
//! (`aerofed federate aircraft` as a child process).
//!
//! - `fastdds_reads_and_commands_the_federate` (domain 50): federate first, then the
//!   peer. ~60 samples/s on `/fom/aircraft` and `/fom/flight_data`, ECEF position and DIS
//!   orientation agreeing with the geodetic flight data, instance handles equal to the
//!   key hash; with the autopilot engaged at start and after a pause longer than the
//!   input hold, a pilot input takes over pitch, then roll, within a frame or two; an
//!   AutopilotCommand turns the aircraft; StopFreeze/StartResume are obeyed and
//!   acknowledged.
//! - `fastdds_first_then_federate` (domain 51): the peer runs first; the federate joins
//!   later: discovery and first-sample times; RemoveEntity is acknowledged and ends the
//!   federate.
//! - `fastdds_sees_the_federate_leave` (domain 52): at the federate's stop, Fast DDS sees
//!   each instance disposed *on its own instance* within 1 s and the participant gone
//!   within 2 s.
//! - `keyless_fastdds_peer_with_ros2_keyless` (domain 53): a keyless peer (the IDL with
//!   `@key` stripped: what ROS 2 Humble registers) reads and commands the federate through
//!   `--ros2-keyless`'s `/fom_keyless/*` mirrors, and a keyless reader of the keyed
//!   `/fom/aircraft` gets nothing (Fast DDS refuses keyed/keyless matches).
//!
//! The peer binds UDPv4 to 127.0.0.1 only. Skips with a message when fastddsgen, g++ or
//! the Fast DDS headers are missing; fails instead when env `CI` is set.

mod common;

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use aerofed::earth::{EarthModel, Geodetic, c_ecef_to_ned};
use common::{ChildGuard, forward_lines};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use tokio::sync::mpsc::UnboundedReceiver;

const LAT: f64 = 36.0;
const LON: f64 = -75.0;
const ALT_M: f64 = 1500.0;
const TAS: f64 = 80.0;
const HEADING_DEG: f64 = 90.0;
/// The entity 7.8.9: its key hash is its CDR big-endian serialization, zero padded.
const KEY_HASH: &str = "00070008000900000000000000000000";

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The peer binary of `flavour` ("keyed" or "keyless"), built once per test binary.
/// `None` (after printing SKIPPED) when the tools are missing outside CI.
fn peer_binary(flavour: &str) -> Option<PathBuf> {
    static BUILT: Mutex<Option<HashMap<String, Option<PathBuf>>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    let map = built.get_or_insert_with(HashMap::new);
    if let Some(b) = map.get(flavour) {
        return b.clone();
    }
    let out_dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fastdds-peer");
    let t0 = Instant::now();
    let out = Command::new("bash")
        .arg(repo().join("tests/peers/fastdds/build.sh"))
        .arg(&out_dir)
        .arg(flavour)
        .stderr(Stdio::inherit())
        .output()
        .unwrap_or_else(|e| panic!("running tests/peers/fastdds/build.sh: {e}"));
    let result = match out.status.code() {
        Some(0) => {
            let stdout = String::from_utf8_lossy(&out.stdout);
            let path = PathBuf::from(stdout.lines().last().unwrap_or_default().trim());
            assert!(path.is_file(), "build.sh printed {path:?}, not a file");
            eprintln!(
                "Fast DDS peer ({flavour}) ready after {:.1} s: {}",
                t0.elapsed().as_secs_f64(),
                path.display()
            );
            Some(path)
        }
        Some(3) => {
            common::skip_or_fail(
                "the Fast DDS peer needs fastddsgen, g++ and libfastrtps-dev (apt-get install fastddsgen libfastrtps-dev g++)",
            );
            None
        }
        other => panic!("building the Fast DDS peer failed ({other:?})"),
    };
    map.insert(flavour.to_owned(), result.clone());
    result
}

fn spawn_peer(bin: &PathBuf, domain: u16, prefix: &str) -> (ChildGuard, UnboundedReceiver<String>) {
    let mut child = Command::new(bin)
        .args(["--domain", &domain.to_string(), "--prefix", prefix])
        .args(["--timeout", "120", "--depth", "256"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("spawning the Fast DDS peer: {e}"));
    let out = child.stdout.take().unwrap_or_else(|| panic!("peer stdout"));
    (ChildGuard(Some(child)), forward_lines(out))
}

/// The federate: a P68B, entity 7.8.9, heading east, level.
fn spawn_federate(domain: u16, extra: &[&str]) -> ChildGuard {
    let child = Command::new(env!("CARGO_BIN_EXE_aerofed"))
        .args(["federate", "aircraft", "--model"])
        .arg(repo().join("tables/p68b/aircraft.toml"))
        .args(["--entity", "7.8.9", "--marking", "FDDS1"])
        .args(["--heading-deg", &HEADING_DEG.to_string()])
        .args(["--lat-deg", &LAT.to_string(), "--lon-deg", &LON.to_string()])
        .args(["--alt-m", &ALT_M.to_string(), "--tas-mps", &TAS.to_string()])
        .args(["--domain", &domain.to_string(), "--duration", "100"])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("spawning the federate: {e}"));
    ChildGuard(Some(child))
}

fn sigterm(fed: &mut ChildGuard) {
    let pid = fed.child().id();
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
}

fn wall_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// The peer's event stream, with what arrived kept for later questions.
struct Events {
    rx: UnboundedReceiver<String>,
    /// Every event so far, with the test's Instant of arrival.
    all: Vec<(Instant, Value)>,
}

impl Events {
    fn new(rx: UnboundedReceiver<String>) -> Self {
        Self {
            rx,
            all: Vec::new(),
        }
    }

    /// Reads events until `pred` holds for one (returned) or `limit` passes.
    async fn until(
        &mut self,
        limit: Duration,
        mut pred: impl FnMut(&Value) -> bool,
    ) -> Option<Value> {
        let deadline = Instant::now() + limit;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            let line = match tokio::time::timeout(left, self.rx.recv()).await {
                Ok(Some(l)) => l,
                _ => return None,
            };
            let Ok(v) = serde_json::from_str::<Value>(&line) else {
                eprintln!("peer: {line}");
                continue;
            };
            if v["event"] == "error" || v["event"] == "incompatible_qos" {
                eprintln!("peer: {v}");
            }
            self.all.push((Instant::now(), v.clone()));
            if pred(&v) {
                return Some(v);
            }
        }
    }

    /// Collects `n` events named `event` (bounded by `limit`).
    async fn collect(&mut self, event: &str, n: usize, limit: Duration) -> Vec<Value> {
        let mut got = Vec::new();
        self.until(limit, |v| {
            if v["event"] == event {
                got.push(v.clone());
            }
            got.len() >= n
        })
        .await;
        got
    }
}

fn send(peer: &mut ChildGuard, line: &str) {
    use std::io::Write;
    let stdin = peer
        .child()
        .stdin
        .as_mut()
        .unwrap_or_else(|| panic!("peer stdin"));
    writeln!(stdin, "{line}").unwrap_or_else(|e| panic!("peer stdin: {e}"));
    stdin.flush().unwrap_or_else(|e| panic!("peer stdin: {e}"));
}

fn f(v: &Value, k: &str) -> f64 {
    v[k].as_f64()
        .unwrap_or_else(|| panic!("no number {k} in {v}"))
}

fn v3(v: &Value) -> Vector3<f64> {
    let a = |i: usize| v[i].as_f64().unwrap_or_else(|| panic!("not a vector: {v}"));
    Vector3::new(a(0), a(1), a(2))
}

fn rx(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, s, 0.0, -s, c)
}
fn ry(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, 0.0, -s, 0.0, 1.0, 0.0, s, 0.0, c)
}
fn rz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Checks one aircraft sample against the flight-data sample of the same time: the ECEF
/// position is the geodetic position, and the DIS orientation (Z-Y-X from ECEF) is the
/// NED attitude composed with the NED frame at that position. Returns the errors
/// (position m, largest direction-cosine difference).
fn compare(aircraft: &Value, fd: &Value) -> (f64, f64) {
    let earth = EarthModel::wgs84();
    let (lat, lon) = (f(fd, "lat_deg"), f(fd, "lon_deg"));
    let ecef = earth.geodetic_to_ecef(&Geodetic::from_deg(lat, lon, f(fd, "alt_msl_m")));
    let pos_err = (v3(&aircraft["pos"]) - ecef).norm();
    let o = v3(&aircraft["ori"]);
    let c_dis = rx(o.z) * ry(o.y) * rz(o.x);
    let c_ned_body = rx(f(fd, "roll_rad")) * ry(f(fd, "pitch_rad")) * rz(f(fd, "heading_rad"));
    let c_local = c_ned_body * c_ecef_to_ned(lat.to_radians(), lon.to_radians());
    let ori_err = (c_dis - c_local).abs().max();
    (pos_err, ori_err)
}

/// Stream checks shared by the keyed and keyless tests: collects ~3 s of samples and
/// checks rate, key hashes (`keyed`), positions and orientations. Returns the last
/// flight-data sample.
async fn check_streams(ev: &mut Events, keyed: bool) -> Value {
    let mut aircraft = Vec::new();
    let mut flight = Vec::new();
    ev.until(Duration::from_secs(20), |v| {
        match v["event"].as_str() {
            Some("aircraft") => aircraft.push(v.clone()),
            Some("flight_data") => flight.push(v.clone()),
            _ => {}
        }
        aircraft.len() >= 180 && flight.len() >= 180
    })
    .await;
    assert!(
        aircraft.len() >= 180 && flight.len() >= 180,
        "only {} aircraft and {} flight-data samples in 20 s",
        aircraft.len(),
        flight.len()
    );
    // Discovery and first sample, s on the peer's clock since it started.
    let peer_t = |event: &str, status: Option<&str>| {
        ev.all
            .iter()
            .map(|(_, v)| v)
            .find(|v| v["event"] == event && status.is_none_or(|s| v["status"] == s))
            .and_then(|v| v["t"].as_f64())
    };
    eprintln!(
        "peer clock: federate's participant discovered at {:?} s, first aircraft sample at {:?} s",
        peer_t("participant", Some("discovered")),
        peer_t("aircraft", None)
    );
    // Rate: simulation times 1/60 s apart, none missing over the last 150 samples.
    let t: Vec<i64> = aircraft
        .iter()
        .map(|a| a["sim_time_ns"].as_i64().unwrap_or(0))
        .collect();
    let tail = &t[t.len() - 150..];
    let span_s = (tail[149] - tail[0]) as f64 * 1e-9;
    let rate = 149.0 / span_s;
    eprintln!("aircraft samples: {rate:.2} per s of simulation time over 150 samples");
    assert!(
        (rate - 60.0).abs() < 1.0,
        "{rate:.2} samples/s, not 60 (some lost or late)"
    );
    // Key hashes: the instance handle Fast DDS gives our samples is the key hash of
    // entity 7.8.9, as the type itself computes it.
    for a in aircraft.iter().chain(&flight) {
        assert_eq!(a["entity_id"]["entity"], 9);
        if keyed {
            assert_eq!(a["handle"], KEY_HASH, "instance handle: {a}");
            assert_eq!(a["key_hash"], KEY_HASH, "the type's key hash: {a}");
        }
    }
    assert_eq!(aircraft[0]["marking"], "FDDS1");
    // Position and orientation against the geodetic flight data of the same frame.
    let by_time: HashMap<i64, &Value> = flight
        .iter()
        .map(|v| (v["sim_time_ns"].as_i64().unwrap_or(0), v))
        .collect();
    let (mut pairs, mut worst_pos, mut worst_ori) = (0, 0.0f64, 0.0f64);
    for a in &aircraft {
        if let Some(fd) = by_time.get(&a["sim_time_ns"].as_i64().unwrap_or(0)) {
            let (p, o) = compare(a, fd);
            worst_pos = worst_pos.max(p);
            worst_ori = worst_ori.max(o);
            pairs += 1;
        }
    }
    eprintln!(
        "{pairs} aircraft/flight-data pairs: position within {worst_pos:.4} m, orientation within {worst_ori:.2e}"
    );
    assert!(pairs >= 150, "only {pairs} frames with both samples");
    // f64 positions; f32 angles on the wire (~1e-7 rad).
    assert!(worst_pos < 0.01, "ECEF position off by {worst_pos} m");
    assert!(worst_ori < 2e-5, "orientation off by {worst_ori}");
    // Where it should be: near the initial condition, heading east at TAS.
    let fd = flight.last().cloned().unwrap_or_default();
    let earth = EarthModel::wgs84();
    let ic = earth.geodetic_to_ecef(&Geodetic::from_deg(LAT, LON, ALT_M));
    let d_ned = c_ecef_to_ned(LAT.to_radians(), LON.to_radians())
        * (v3(&aircraft.last().unwrap_or(&Value::Null)["pos"]) - ic);
    assert!(d_ned.x.abs() < 100.0, "north offset {} m", d_ned.x);
    assert!(
        d_ned.y > 0.0 && d_ned.y < TAS * 30.0,
        "east offset {} m",
        d_ned.y
    );
    assert!(
        (f(&fd, "heading_rad").to_degrees() - HEADING_DEG).abs() < 3.0,
        "heading {}",
        f(&fd, "heading_rad").to_degrees()
    );
    assert!(
        (f(&fd, "tas_mps") - TAS).abs() < 3.0,
        "tas {}",
        f(&fd, "tas_mps")
    );
    fd
}

/// Sends `command`, then waits (bounded) for a flight-data sample of a frame at least
/// 20 ms after the send for which `responded(sample)` holds; returns the simulation time
/// from the send to that frame, s.
async fn response_time(
    ev: &mut Events,
    peer: &mut ChildGuard,
    command: &str,
    limit: Duration,
    mut responded: impl FnMut(&Value) -> bool,
) -> Option<f64> {
    let sent_ns = wall_ns();
    send(peer, command);
    let got = ev
        .until(limit, |v| {
            v["event"] == "flight_data"
                && v["sim_time_ns"].as_i64().unwrap_or(0) > sent_ns
                && responded(v)
        })
        .await?;
    Some((got["sim_time_ns"].as_i64().unwrap_or(0) - sent_ns) as f64 * 1e-9)
}

async fn wait_ready(ev: &mut Events) -> Value {
    let r = ev
        .until(Duration::from_secs(20), |v| v["event"] == "ready")
        .await;
    r.unwrap_or_else(|| panic!("the Fast DDS peer did not start"))
}

async fn expect_ack(ev: &mut Events, request_id: u64, flag: u64) -> Duration {
    let t0 = Instant::now();
    let ack = ev
        .until(Duration::from_secs(5), |v| {
            v["event"] == "acknowledge" && v["request_id"] == request_id
        })
        .await
        .unwrap_or_else(|| panic!("no Acknowledge for request {request_id} within 5 s"));
    assert_eq!(ack["acknowledge_flag"], flag, "{ack}");
    assert_eq!(ack["response_flag"], 1, "AbleToComply: {ack}");
    assert_eq!(ack["originating_entity"]["entity"], 9, "{ack}");
    assert_eq!(ack["receiving_entity"]["site"], 1, "{ack}");
    t0.elapsed()
}

/// Freezes and resumes the aircraft through the SIMAN interactions.
async fn freeze_and_resume(ev: &mut Events, peer: &mut ChildGuard) {
    send(peer, "freeze 7 8 9 101");
    let ack_t = expect_ack(ev, 101, 4).await;
    let frozen = ev.collect("aircraft", 40, Duration::from_secs(5)).await;
    let frozen: Vec<&Value> = frozen.iter().filter(|a| a["is_frozen"] == true).collect();
    assert!(frozen.len() >= 20, "is_frozen not set after StopFreeze");
    let (p0, p1) = (v3(&frozen[0]["pos"]), v3(&frozen[frozen.len() - 1]["pos"]));
    assert!(
        (p1 - p0).norm() < 1e-6,
        "moved {} m while frozen",
        (p1 - p0).norm()
    );
    send(peer, "resume 7 8 9 102");
    expect_ack(ev, 102, 3).await;
    let moving = ev.collect("aircraft", 60, Duration::from_secs(5)).await;
    let moving: Vec<&Value> = moving.iter().filter(|a| a["is_frozen"] == false).collect();
    assert!(moving.len() >= 20, "is_frozen still set after StartResume");
    let (p0, p1) = (v3(&moving[0]["pos"]), v3(&moving[moving.len() - 1]["pos"]));
    assert!((p1 - p0).norm() > 10.0, "not moving after StartResume");
    eprintln!("StopFreeze acknowledged after {ack_t:?}; frozen and resumed");
}

/// Pilot input from Fast DDS takes over from the autopilot (engaged at start with
/// `--autopilot`) after a pause longer than the input hold, and the aircraft obeys it
/// within a frame or two; then an autopilot command turns it.
async fn fly_it(ev: &mut Events, peer: &mut ChildGuard, before: &Value) {
    let el0 = f(before, "elevator_rad");
    // Half aft stick (nose up) at the throttle setting of the trim: the elevator moves
    // trailing edge up at once.
    let pitch_t = response_time(
        ev,
        peer,
        "pilot 7 8 9 1 0 0.5 0 0.55",
        Duration::from_secs(3),
        |v| f(v, "elevator_rad") < el0 - 1f64.to_radians(),
    )
    .await;
    let pitch_t = pitch_t.unwrap_or_else(|| {
        panic!("the elevator did not follow the pilot's stick (autopilot still holding pitch?)")
    });
    eprintln!(
        "pitch input obeyed {:.3} s (simulation time) after it was sent",
        pitch_t
    );
    assert!(pitch_t < 0.15, "took {pitch_t} s: more than a few frames");
    let th = ev
        .until(Duration::from_secs(4), |v| {
            v["event"] == "flight_data"
                && f(v, "pitch_rad") > f(before, "pitch_rad") + 2f64.to_radians()
        })
        .await;
    assert!(th.is_some(), "the nose did not come up");
    // A pause longer than the hold (0.5 s): the old federate engaged its autopilot here
    // and ignored later inputs. Then roll right.
    ev.collect("flight_data", 90, Duration::from_secs(5)).await;
    let now = ev.collect("flight_data", 1, Duration::from_secs(2)).await;
    let ail0 = now
        .first()
        .map(|v| f(v, "aileron_right_rad"))
        .unwrap_or_default();
    let roll_t = response_time(
        ev,
        peer,
        "pilot 7 8 9 2 0.5 0 0 0.55",
        Duration::from_secs(3),
        |v| (f(v, "aileron_right_rad") - ail0).abs() > 1f64.to_radians(),
    )
    .await
    .unwrap_or_else(|| panic!("the ailerons did not follow the stick after the pause"));
    eprintln!("roll input after a 1.5 s pause obeyed {roll_t:.3} s after it was sent");
    assert!(roll_t < 0.15, "took {roll_t} s");
    let banked = ev
        .until(Duration::from_secs(4), |v| {
            v["event"] == "flight_data" && f(v, "roll_rad") > 5f64.to_radians()
        })
        .await;
    assert!(banked.is_some(), "the aircraft did not roll right");
    // Autopilot: hold heading 60° (left of the present course), altitude 1500 m. The stick
    // was released to neutral after the hold; the autopilot banks left.
    send(
        peer,
        &format!("autopilot 7 8 9 3 1 {} 1 1500 0 0 0 0", 60f64.to_radians()),
    );
    let left = ev
        .until(Duration::from_secs(10), |v| {
            v["event"] == "flight_data" && f(v, "roll_rad") < -5f64.to_radians()
        })
        .await;
    assert!(
        left.is_some(),
        "the AutopilotCommand from Fast DDS did not bank the aircraft left"
    );
    let turned = ev
        .until(Duration::from_secs(25), |v| {
            v["event"] == "flight_data" && (f(v, "heading_rad").to_degrees() - 60.0).abs() < 5.0
        })
        .await;
    assert!(turned.is_some(), "the heading did not reach 60°");
    eprintln!("autopilot command: heading 60° reached");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fastdds_reads_and_commands_the_federate() {
    const DOMAIN: u16 = 50;
    let Some(bin) = peer_binary("keyed") else {
        return;
    };
    let mut fed = spawn_federate(DOMAIN, &["--autopilot", "--input-hold-s", "0.5"]);
    let (mut peer, rx) = spawn_peer(&bin, DOMAIN, "rt/fom");
    let mut ev = Events::new(rx);
    let ready = wait_ready(&mut ev).await;
    assert_eq!(ready["aircraft_keyed"], true);
    let last = check_streams(&mut ev, true).await;
    fly_it(&mut ev, &mut peer, &last).await;
    freeze_and_resume(&mut ev, &mut peer).await;
    sigterm(&mut fed);
    let status = fed.finish(Duration::from_secs(10));
    assert!(
        status.is_some_and(|s| s.success()),
        "federate exit: {status:?}"
    );
    let _ = peer.finish(Duration::from_secs(5));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fastdds_first_then_federate() {
    const DOMAIN: u16 = 51;
    let Some(bin) = peer_binary("keyed") else {
        return;
    };
    let (mut peer, rx) = spawn_peer(&bin, DOMAIN, "rt/fom");
    let mut ev = Events::new(rx);
    wait_ready(&mut ev).await;
    // The peer has been alone for a while when the federate starts.
    ev.until(Duration::from_secs(2), |_| false).await;
    let spawned = Instant::now();
    let spawned_ns = wall_ns();
    let mut fed = spawn_federate(DOMAIN, &[]);
    let disc = ev
        .until(Duration::from_secs(20), |v| {
            v["event"] == "participant" && v["status"] == "discovered"
        })
        .await
        .unwrap_or_else(|| panic!("Fast DDS did not discover the federate within 20 s"));
    let discovered = spawned.elapsed();
    let first = ev
        .until(Duration::from_secs(20), |v| v["event"] == "aircraft")
        .await
        .unwrap_or_else(|| panic!("no aircraft sample within 20 s of discovery"));
    let first_sample = spawned.elapsed();
    eprintln!(
        "peer first: participant {} discovered {:.3} s after the federate was spawned, first aircraft sample after {:.3} s (its simulation time {:.3} s after the spawn)",
        disc["guid"],
        discovered.as_secs_f64(),
        first_sample.as_secs_f64(),
        (first["sim_time_ns"].as_i64().unwrap_or(0) - spawned_ns) as f64 * 1e-9
    );
    let last = check_streams(&mut ev, true).await;
    // Pilot input from the peer that was there first.
    let el0 = f(&last, "elevator_rad");
    let t = response_time(
        &mut ev,
        &mut peer,
        "pilot 7 8 9 1 0 -0.4 0 0.55",
        Duration::from_secs(3),
        |v| f(v, "elevator_rad") > el0 + 2f64.to_radians(),
    )
    .await;
    assert!(t.is_some(), "the elevator did not follow the pilot input");
    // RemoveEntity: acknowledged, then the federate (its only entity gone) exits.
    send(&mut peer, "remove 7 8 9 201");
    expect_ack(&mut ev, 201, 2).await;
    let deadline = Instant::now() + Duration::from_secs(10);
    let status = loop {
        if let Ok(Some(s)) = fed.child().try_wait() {
            break Some(s);
        }
        if Instant::now() > deadline {
            break None;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(
        status.is_some_and(|s| s.success()),
        "the federate did not exit cleanly after RemoveEntity: {status:?}"
    );
    let _ = peer.finish(Duration::from_secs(5));
}

/// What the peer saw after the federate's stop: the dispose on the aircraft's own
/// instance (1 s) and the participant's removal (2 s). Needs the vendored RustDDS's
/// patches 0001 (key hash with dispose and removal messages) and 0004 (padded key).
///
/// With 0001 alone the participant's removal is seen 0.22 s after the stop, but the
/// dispose still lands on `00010000 07000800 09…`. Fast DDS 2.9's
/// `MessageReceiver::proc_Submsg_Data` copies a key-only payload of at most 16 bytes over
/// the instance handle *after* reading the inline key hash (Fast DDS 3 only does so when
/// no key hash came), and our key's payload is 10 bytes (encapsulation + 3 x u16): the
/// dispose must carry the key hash without the serialized-key payload (no K flag) for Fast
/// DDS 2.9 to find the instance. Tried locally (not committed) by making
/// `with_key::DataWriter::dispose` send `DDSData::new_disposed_by_key_hash`: this test
/// passed (dispose on the right instance after 16 ms, participant gone after 0.22 s) but
/// Cyclone 11 then saw none of the disposes (`tests/cyclone_interop.rs`
/// `aircraft_rust_to_cyclone*` failed with 0 of 5): Cyclone needs the serialized key, Fast
/// DDS 2.9 must not get one of 16 bytes or less. Hence 0004: the serialized key padded
/// to 16 bytes (both pass).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn fastdds_sees_the_federate_leave() {
    const DOMAIN: u16 = 52;
    let Some(bin) = peer_binary("keyed") else {
        return;
    };
    let mut fed = spawn_federate(DOMAIN, &[]);
    let (mut peer, rx) = spawn_peer(&bin, DOMAIN, "rt/fom");
    let mut ev = Events::new(rx);
    wait_ready(&mut ev).await;
    let disc = ev
        .until(Duration::from_secs(20), |v| {
            v["event"] == "participant" && v["status"] == "discovered"
        })
        .await
        .unwrap_or_else(|| panic!("Fast DDS did not discover the federate"));
    let guid = disc["guid"].clone();
    let samples = ev.collect("aircraft", 60, Duration::from_secs(20)).await;
    assert_eq!(samples.len(), 60, "no aircraft samples");
    let handle = samples[0]["handle"].clone();
    ev.collect("flight_data", 5, Duration::from_secs(5)).await;
    let stop = Instant::now();
    sigterm(&mut fed);
    let mut disposed: HashMap<String, (Duration, Value)> = HashMap::new();
    let mut wrong = Vec::new();
    let mut gone: Option<Duration> = None;
    ev.until(Duration::from_secs(3), |v| {
        match v["event"].as_str() {
            Some("dispose") if v["state"] == "disposed" => {
                let topic = v["topic"].as_str().unwrap_or("?").to_owned();
                if v["handle"] == handle {
                    disposed.entry(topic).or_insert((stop.elapsed(), v.clone()));
                } else {
                    wrong.push(format!(
                        "{topic} on {} (get_key_value returned {}) after {:?}",
                        v["handle"],
                        v["get_key_value"],
                        stop.elapsed()
                    ));
                }
            }
            Some("participant")
                if v["guid"] == guid && (v["status"] == "removed" || v["status"] == "dropped") =>
            {
                gone.get_or_insert(stop.elapsed());
            }
            _ => {}
        }
        disposed.len() == 2 && gone.is_some()
    })
    .await;
    let status = fed.finish(Duration::from_secs(10));
    let _ = peer.finish(Duration::from_secs(5));
    eprintln!(
        "after SIGTERM: disposes on the right instance {:?}; on other instances {wrong:?}; participant gone after {gone:?}",
        disposed
            .iter()
            .map(|(k, (t, _))| (k, t))
            .collect::<Vec<_>>()
    );
    assert!(
        status.is_some_and(|s| s.success()),
        "federate exit: {status:?}"
    );
    for topic in ["aircraft", "flight_data"] {
        let t = disposed.get(topic).map(|(t, _)| *t);
        assert!(
            t.is_some_and(|t| t < Duration::from_secs(1)),
            "{topic}: no dispose on instance {handle} within 1 s of the stop (seen on other instances: {wrong:?})"
        );
    }
    assert!(
        gone.is_some_and(|t| t < Duration::from_secs(2)),
        "Fast DDS did not see the federate's participant leave within 2 s ({gone:?})"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keyless_fastdds_peer_with_ros2_keyless() {
    const DOMAIN: u16 = 53;
    let Some(bin) = peer_binary("keyless") else {
        return;
    };
    let mut fed = spawn_federate(DOMAIN, &["--ros2-keyless", "--input-hold-s", "0.5"]);
    let (mut peer, rx) = spawn_peer(&bin, DOMAIN, "rt/fom_keyless");
    // A Humble-like node reading the keyed topics directly: it must get nothing.
    let (mut blind, blind_rx) = spawn_peer(&bin, DOMAIN, "rt/fom");
    let mut ev = Events::new(rx);
    let mut blind_ev = Events::new(blind_rx);
    let ready = wait_ready(&mut ev).await;
    assert_eq!(
        ready["aircraft_keyed"], false,
        "the keyless peer's types have no key"
    );
    wait_ready(&mut blind_ev).await;
    let last = check_streams(&mut ev, false).await;
    // Pilot input on /fom_keyless/pilot_input.
    let el0 = f(&last, "elevator_rad");
    let t = response_time(
        &mut ev,
        &mut peer,
        "pilot 7 8 9 1 0 0.5 0 0.55",
        Duration::from_secs(3),
        |v| f(v, "elevator_rad") < el0 - 2f64.to_radians(),
    )
    .await
    .unwrap_or_else(|| panic!("the keyless pilot input was not obeyed"));
    eprintln!("keyless pilot input obeyed {t:.3} s after it was sent");
    // An autopilot command on /fom_keyless/autopilot: heading 120° (right).
    send(
        &mut peer,
        &format!("autopilot 7 8 9 2 1 {} 1 1500 0 0 0 0", 120f64.to_radians()),
    );
    let right = ev
        .until(Duration::from_secs(10), |v| {
            v["event"] == "flight_data" && f(v, "roll_rad") > 5f64.to_radians()
        })
        .await;
    assert!(
        right.is_some(),
        "the keyless AutopilotCommand was not obeyed"
    );
    // SIMAN on the (keyless already) /fom/stop_freeze and /fom/start_resume.
    freeze_and_resume(&mut ev, &mut peer).await;
    // The keyless reader of the keyed topics matched nothing and got nothing.
    blind_ev.until(Duration::from_millis(200), |_| false).await;
    let blind_samples = blind_ev
        .all
        .iter()
        .filter(|(_, v)| v["event"] == "aircraft" || v["event"] == "flight_data")
        .count();
    let blind_matches: Vec<&Value> = blind_ev
        .all
        .iter()
        .map(|(_, v)| v)
        .filter(|v| {
            v["event"] == "matched"
                && (v["topic"] == "rt/fom/aircraft" || v["topic"] == "rt/fom/flight_data")
                && v["count"].as_u64().unwrap_or(0) > 0
        })
        .collect();
    eprintln!(
        "keyless reader of the keyed topics: {blind_samples} samples, matches {blind_matches:?}"
    );
    assert_eq!(blind_samples, 0, "a keyless reader received keyed samples");
    assert!(
        blind_matches.is_empty(),
        "a keyless reader matched a keyed writer"
    );
    // Stop: a keyless reader cannot see a dispose; the samples stop.
    let stop_ns = wall_ns();
    sigterm(&mut fed);
    let status = fed.finish(Duration::from_secs(10));
    assert!(
        status.is_some_and(|s| s.success()),
        "federate exit: {status:?}"
    );
    ev.until(Duration::from_millis(500), |_| false).await;
    let after = ev
        .all
        .iter()
        .filter(|(_, v)| {
            v["event"] == "aircraft"
                && v["sim_time_ns"].as_i64().unwrap_or(0) > stop_ns + 500_000_000
        })
        .count();
    assert_eq!(after, 0, "samples after the stop");
    let _ = peer.finish(Duration::from_secs(5));
    let _ = blind.finish(Duration::from_secs(5));
}

/// `aerofed exercise --ros2-keyless`: the exercise's own aircraft on the keyless mirrors,
/// read by the keyless peer (domain 54).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn keyless_fastdds_peer_reads_an_exercise() {
    const DOMAIN: u16 = 54;
    let Some(bin) = peer_binary("keyless") else {
        return;
    };
    let out = common::scratch("fastdds_keyless_exercise");
    let child = Command::new(env!("CARGO_BIN_EXE_aerofed"))
        .arg("exercise")
        .arg(repo().join("launch-configs/p68b-level-49s.toml"))
        .args([
            "--realtime",
            "--duration",
            "12",
            "--no-pictures",
            "--ros2-keyless",
        ])
        .args(["--domain", &DOMAIN.to_string(), "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap_or_else(|e| panic!("spawning the exercise: {e}"));
    let mut exercise = ChildGuard(Some(child));
    let (mut peer, rx) = spawn_peer(&bin, DOMAIN, "rt/fom_keyless");
    let mut ev = Events::new(rx);
    wait_ready(&mut ev).await;
    let got = ev.collect("aircraft", 120, Duration::from_secs(20)).await;
    assert_eq!(
        got.len(),
        120,
        "the keyless peer got {} exercise samples",
        got.len()
    );
    assert!(
        got.iter().all(|a| a["marking"] == "VICTOR"),
        "{:?}",
        got.first()
    );
    let fd = ev.collect("flight_data", 10, Duration::from_secs(5)).await;
    assert_eq!(fd.len(), 10, "no keyless flight data from the exercise");
    // The level flight: 5000 ft.
    let alt = f(&fd[0], "alt_msl_m");
    assert!((alt - 1524.0).abs() < 10.0, "altitude {alt} m");
    let status = exercise.finish(Duration::from_secs(30));
    assert!(
        status.is_some_and(|s| s.success()),
        "exercise exit: {status:?}"
    );
    let _ = peer.finish(Duration::from_secs(5));
}

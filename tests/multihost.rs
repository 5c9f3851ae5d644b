//! The federation across several hosts and through faults, in network namespaces that
//! the tests make and remove themselves (`common::netns`): four "hosts" on a bridge,
//!
//! - host 1: two aircraft federates (`aerofed federate aircraft`, one process each),
//! - host 2: the atmosphere federate,
//! - host 3: an exercise with an aircraft of its own, and `aerofed record`,
//! - host 4: an Eclipse Cyclone DDS reader (Python, `tests/peers/cyclone_peer.py`),
//!
//! and checks discovery and data across hosts, a link cut of host 1 (20 s, and 70 s:
//! longer than every DDS lease in the federation), `kill -9` of an aircraft federate and
//! its restart: peers report the aircraft lost (RPR timeout 12 s, or the DDS lease of
//! 10 s), nothing hangs or crashes, every aircraft is back within 5 s of the link's
//! return, and a restarted federate rejoins.
//!
//! A third test runs `aerofed exercise --spawn` with 50 aircraft federate processes in
//! one namespace whose `lo` has multicast on.
//!
//! Needs root (network namespaces) and python3 with `cyclonedds`; skips with a message
//! without them, and fails under CI.

mod common;

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use common::ChildGuard;
use common::netns::Network;
use serde_json::Value;

/// The outage tests run side by side (each in its own network); the 50-process test and
/// the start-up measurement run alone, so that the host's two cores are theirs.
static HOST: std::sync::RwLock<()> = std::sync::RwLock::new(());

fn wall_now() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_aerofed"))
}

fn python() -> String {
    std::env::var("AEROFED_PYTHON").unwrap_or_else(|_| "python3".to_owned())
}

/// Whether the test can run here; skips (or fails under CI) when not.
fn runnable(test: &str, need_cyclone: bool) -> bool {
    if let Some(why) = Network::unavailable() {
        return !common::skip_or_fail(&format!("{test}: {why}"));
    }
    if need_cyclone {
        let ok = std::process::Command::new(python())
            .args(["-c", "import cyclonedds"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            return !common::skip_or_fail(&format!(
                "{test}: python3 has no `cyclonedds` module (pip install cyclonedds==11.0.1)"
            ));
        }
    }
    true
}

/// Starts a process in host `host` with stdout and stderr into `log`.
fn start(net: &Network, host: usize, program: &Path, args: &[String], log: &Path) -> ChildGuard {
    let out = File::create(log).unwrap_or_else(|e| panic!("{}: {e}", log.display()));
    let err = out.try_clone().unwrap();
    let child = net
        .command(host, program)
        .args(args)
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .unwrap_or_else(|e| panic!("starting {} in {}: {e}", program.display(), net.host(host)));
    ChildGuard(Some(child))
}

/// A Cyclone DDS reader of `/fom/aircraft` on host `host` (best effort, as the object
/// model's stream readers), reporting every sample and dispose to `log` until `timeout_s`.
fn cyclone_reader(
    net: &Network,
    host: usize,
    domain: u16,
    timeout_s: f64,
    log: &Path,
) -> ChildGuard {
    start(
        net,
        host,
        Path::new(&python()),
        &[
            repo()
                .join("tests/peers/cyclone_peer.py")
                .display()
                .to_string(),
            "sub".into(),
            "Aircraft".into(),
            "--idl-dir".into(),
            repo().join("idl/aerofed_msgs/msg").display().to_string(),
            "--domain".into(),
            domain.to_string(),
            "--topic".into(),
            "rt/fom/aircraft".into(),
            "--stay".into(),
            "--timeout".into(),
            format!("{timeout_s}"),
        ],
        log,
    )
}

fn signal(child: &mut ChildGuard, sig: &str) {
    let pid = child.child().id().to_string();
    let _ = std::process::Command::new("kill")
        .args([sig, &pid])
        .status();
}

/// Sends SIGTERM and waits up to `limit`; returns whether it exited by itself and its
/// status.
fn stop(child: &mut ChildGuard, limit: Duration) -> Option<std::process::ExitStatus> {
    signal(child, "-TERM");
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if let Ok(Some(s)) = child.child().try_wait() {
            child.0 = None;
            return Some(s);
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

fn aircraft_args(entity: &str, marking: &str, lon_deg: f64, domain: u16) -> Vec<String> {
    let repo = repo();
    [
        "federate",
        "aircraft",
        "--model",
        &repo.join("tables/p68b").display().to_string(),
        "--entity",
        entity,
        "--marking",
        marking,
        "--lat-deg",
        "45",
        "--lon-deg",
        &lon_deg.to_string(),
        "--alt-m",
        "1500",
        "--heading-deg",
        "90",
        "--tas-mps",
        "70",
        "--autopilot",
        "--stats",
        "--domain",
        &domain.to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// The exercise of host 3: one P68B of its own, `duration_s` long.
fn write_launch_config(dir: &Path, domain: u16, duration_s: f64) -> PathBuf {
    let path = dir.join("multihost.toml");
    std::fs::write(
        &path,
        format!(
            r#"format = "aerofed-exercise-1"

[federation]
name = "multihost"
domain = {domain}
rate = {{ value = 60, unit = "Hz" }}
duration = {{ value = {duration_s}, unit = "s" }}
origin = {{ lat = {{ value = 45, unit = "deg" }}, lon = {{ value = 8, unit = "deg" }}, alt = {{ value = 200, unit = "m" }} }}

[[aircraft]]
marking = "HOTEL"
entity_id = "2.9.1"
model = "p68b"
autopilot = true
start = {{ lat = {{ value = 45.1, unit = "deg" }}, lon = {{ value = 8, unit = "deg" }}, alt = {{ value = 5000, unit = "ft" }}, heading = {{ value = 270, unit = "deg" }}, speed = {{ value = 140, unit = "kt" }} }}
"#
        ),
    )
    .unwrap();
    path
}

/// The samples and disposes the Cyclone reader reported: per entity number (site and
/// application are fixed per test), the wall times of its samples and of its disposes.
#[derive(Default, Debug)]
struct CycloneView {
    samples: BTreeMap<(u64, u64, u64), Vec<f64>>,
    disposes: BTreeMap<(u64, u64, u64), Vec<f64>>,
}

fn key3(v: &Value) -> Option<(u64, u64, u64)> {
    Some((
        v.get("site")?.as_u64()?,
        v.get("application")?.as_u64()?,
        v.get("entity")?.as_u64()?,
    ))
}

fn cyclone_view(path: &Path) -> CycloneView {
    let mut view = CycloneView::default();
    let text = std::fs::read_to_string(path).unwrap_or_default();
    for line in text.lines() {
        let Ok(e) = serde_json::from_str::<Value>(line) else {
            continue;
        };
        let wall = e["wall_s"].as_f64().unwrap_or(0.0);
        match e["event"].as_str() {
            Some("sample") => {
                if let Some(k) = key3(&e["value"]["entity_id"]) {
                    view.samples.entry(k).or_default().push(wall);
                }
            }
            Some("dispose") => {
                if let Some(k) = key3(&e["key"]["entity_id"]) {
                    view.disposes.entry(k).or_default().push(wall);
                }
            }
            _ => {}
        }
    }
    view
}

impl CycloneView {
    fn first_after(&self, k: (u64, u64, u64), t: f64) -> Option<f64> {
        self.samples.get(&k)?.iter().copied().find(|&x| x > t)
    }
    fn count_between(&self, k: (u64, u64, u64), a: f64, b: f64) -> usize {
        self.samples
            .get(&k)
            .map_or(0, |v| v.iter().filter(|&&x| x > a && x < b).count())
    }
}

/// Waits (polling the Cyclone log) until `pred` holds, up to `limit`.
fn wait_for(path: &Path, limit: Duration, mut pred: impl FnMut(&CycloneView) -> bool) -> bool {
    let deadline = Instant::now() + limit;
    while Instant::now() < deadline {
        if pred(&cyclone_view(path)) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    pred(&cyclone_view(path))
}

/// Wall time (s since the epoch) of a tracing log line (`2026-12-22T06:49:06.507061Z ...`).
fn tracing_time(line: &str) -> Option<f64> {
    let t = line.split_whitespace().next()?;
    let (date, time) = t.strip_suffix('Z')?.split_once('T')?;
    let mut d = date.split('-').map(|x| x.parse::<i64>());
    let (y, m, dd) = (d.next()?.ok()?, d.next()?.ok()?, d.next()?.ok()?);
    let mut h = time.split(':');
    let (hh, mm) = (
        h.next()?.parse::<f64>().ok()?,
        h.next()?.parse::<f64>().ok()?,
    );
    let ss = h.next()?.parse::<f64>().ok()?;
    // Days from the civil date (proleptic Gregorian), H. Hinnant's algorithm.
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + dd - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    Some(days as f64 * 86_400.0 + hh * 3600.0 + mm * 60.0 + ss)
}

/// The wall times of the log lines of `path` that contain every one of `needles`.
fn log_times(path: &Path, needles: &[&str]) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| needles.iter().all(|n| l.contains(n)))
        .filter_map(tracing_time)
        .collect()
}

/// Lines of a log at ERROR or WARN level, with the ones that are expected in a run with
/// outages (the aircraft falls back to its own atmosphere; the exercise and the
/// atmosphere federate report lost aircraft) left out.
fn unexpected_noise(path: &Path) -> Vec<String> {
    let allowed = [
        "no atmosphere sample fresher than",
        "an aircraft of another federate was lost",
        "ROS_DISTRO",
    ];
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter(|l| l.contains(" ERROR ") || l.contains(" WARN "))
        .filter(|l| !allowed.iter().any(|a| l.contains(a)))
        .map(str::to_string)
        .collect()
}

struct Outage {
    /// The link cut, s.
    cut_s: f64,
    /// Also kill -9 and restart one aircraft federate after the outage.
    crash: bool,
}

const A1: (u64, u64, u64) = (1, 9, 1);
const A2: (u64, u64, u64) = (1, 9, 2);
const HOTEL: (u64, u64, u64) = (2, 9, 1);

fn federation_through_faults(prefix: &str, subnet: u8, domain: u16, o: Outage) {
    let test = format!("multihost {prefix}");
    if !runnable(&test, true) {
        return;
    }
    let _shared = HOST.read().unwrap_or_else(|e| e.into_inner());
    let dir = common::scratch(&format!("multihost-{prefix}"));
    let net = Network::new(prefix, 4, subnet).unwrap_or_else(|e| panic!("{e}"));
    let b = bin();
    let d = domain.to_string();

    // Host 4 first: the Cyclone reader must not miss the start.
    let cyc_log = dir.join("cyclone.jsonl");
    let total_s = 40.0 + o.cut_s + if o.crash { 45.0 } else { 0.0 };
    let mut cyclone = cyclone_reader(&net, 4, domain, total_s + 30.0, &cyc_log);
    let a1_log = dir.join("alpha.log");
    let a2_log = dir.join("bravo.log");
    let mut a1 = start(
        &net,
        1,
        &b,
        &aircraft_args("1.9.1", "ALPHA", 8.0, domain),
        &a1_log,
    );
    let mut a2 = start(
        &net,
        1,
        &b,
        &aircraft_args("1.9.2", "BRAVO", 8.1, domain),
        &a2_log,
    );
    let atm_log = dir.join("atmosphere.log");
    let mut atm = start(
        &net,
        2,
        &b,
        &[
            "federate".into(),
            "atmosphere".into(),
            "--domain".into(),
            d.clone(),
        ],
        &atm_log,
    );
    let cfg = write_launch_config(&dir, domain, total_s + 60.0);
    let ex_log = dir.join("exercise.log");
    let ex_out = dir.join("exercise");
    let mut ex = start(
        &net,
        3,
        &b,
        &[
            "exercise".into(),
            cfg.display().to_string(),
            "--out".into(),
            ex_out.display().to_string(),
            "--no-pictures".into(),
        ],
        &ex_log,
    );
    let rec_log = dir.join("record.log");
    let mut rec = start(
        &net,
        3,
        &b,
        &[
            "record".into(),
            dir.join("record.mcap").display().to_string(),
            "--domain".into(),
            d.clone(),
        ],
        &rec_log,
    );

    // Discovery and data across hosts.
    let t0 = wall_now();
    assert!(
        wait_for(&cyc_log, Duration::from_secs(60), |v| {
            [A1, A2, HOTEL]
                .iter()
                .all(|k| v.samples.get(k).is_some_and(|s| s.len() > 30))
        }),
        "{test}: the Cyclone reader on host 4 did not get samples of all three aircraft \
         (hosts 1 and 3) within 60 s: {:?}",
        cyclone_view(&cyc_log).samples.keys().collect::<Vec<_>>()
    );
    let up_s = wall_now() - t0;
    std::thread::sleep(Duration::from_secs(3));

    // The outage of host 1.
    let t_cut = wall_now();
    net.cut(1);
    std::thread::sleep(Duration::from_secs_f64(o.cut_s));
    let t_heal = wall_now();
    net.heal(1);
    let back = wait_for(&cyc_log, Duration::from_secs(20), |v| {
        v.first_after(A1, t_heal).is_some() && v.first_after(A2, t_heal).is_some()
    });
    let v = cyclone_view(&cyc_log);
    let a1_back = v.first_after(A1, t_heal).map(|t| t - t_heal);
    let a2_back = v.first_after(A2, t_heal).map(|t| t - t_heal);
    // Let the exercise and the atmosphere federate see them back too.
    std::thread::sleep(Duration::from_secs(6));

    // A crash: kill -9 of BRAVO's federate, then a restart.
    let mut crash = None;
    if o.crash {
        let t_kill = wall_now();
        signal(&mut a2, "-KILL");
        let _ = a2.child().wait();
        a2.0 = None;
        std::thread::sleep(Duration::from_secs(14));
        let t_restart = wall_now();
        a2 = start(
            &net,
            1,
            &b,
            &aircraft_args("1.9.2", "BRAVO", 8.1, domain),
            &dir.join("bravo-restarted.log"),
        );
        let rejoined = wait_for(&cyc_log, Duration::from_secs(30), |v| {
            v.first_after(A2, t_restart).is_some()
        });
        std::thread::sleep(Duration::from_secs(6));
        crash = Some((t_kill, t_restart, rejoined));
    }

    // Stop everything cleanly; each must exit by itself (no hang).
    let exits: Vec<(&str, Option<std::process::ExitStatus>)> = vec![
        ("exercise", stop(&mut ex, Duration::from_secs(20))),
        ("record", stop(&mut rec, Duration::from_secs(10))),
        ("ALPHA", stop(&mut a1, Duration::from_secs(10))),
        ("BRAVO", stop(&mut a2, Duration::from_secs(10))),
        ("atmosphere", stop(&mut atm, Duration::from_secs(10))),
    ];
    let _ = stop(&mut cyclone, Duration::from_secs(5));
    drop(net);

    let v = cyclone_view(&cyc_log);
    eprintln!(
        "{test}: all three aircraft at the Cyclone reader {up_s:.2} s after launch; \
         after the {:.0} s cut: ALPHA back after {a1_back:?} s, BRAVO after {a2_back:?} s",
        o.cut_s
    );
    for (name, status) in &exits {
        assert!(
            status.is_some_and(|s| s.success()),
            "{test}: {name} did not exit cleanly on SIGTERM (status {status:?}); see {}",
            dir.display()
        );
    }
    assert!(
        back,
        "{test}: after the link returned, host 1's aircraft did not reach Cyclone within 20 s"
    );
    for (name, back) in [("ALPHA", a1_back), ("BRAVO", a2_back)] {
        let back = back.unwrap();
        assert!(
            back <= 5.0,
            "{test}: {name} reached Cyclone again {back:.2} s after the link returned (limit 5 s)"
        );
    }
    // Nothing got through during the cut.
    for k in [A1, A2] {
        let n = v.count_between(k, t_cut + 1.0, t_heal - 0.5);
        assert_eq!(n, 0, "{test}: {k:?}: {n} samples crossed a cut link");
    }
    // The exercise's own aircraft (host 3) flowed to host 4 all along.
    let hotel = v.count_between(HOTEL, t_cut + 1.0, t_heal - 0.5);
    assert!(
        hotel as f64 > 40.0 * (o.cut_s - 1.5),
        "{test}: HOTEL (host 3) reached Cyclone (host 4) only {hotel} times during host 1's cut"
    );

    // The peers reported host 1's aircraft lost during the cut and back after it.
    let lost_ex = log_times(
        &ex_log,
        &["an aircraft of another federate was lost", "1:9:1"],
    );
    let back_ex = log_times(
        &ex_log,
        &["an aircraft of another federate rejoined", "1:9:1"],
    );
    let lost_atm = log_times(&atm_log, &["aircraft", "entity=1:9:1"])
        .into_iter()
        .filter(|&t| t > t_cut && t < t_heal)
        .collect::<Vec<_>>();
    let back_atm = log_times(&atm_log, &["aircraft discovered", "entity=1:9:1"])
        .into_iter()
        .filter(|&t| t > t_heal)
        .collect::<Vec<_>>();
    eprintln!(
        "{test}: exercise: ALPHA lost {:?} s into the cut, rejoined {:?} s after it; \
         atmosphere federate: lost {:?} s into the cut, back {:?} s after it",
        lost_ex.first().map(|t| t - t_cut),
        back_ex.iter().find(|&&t| t > t_heal).map(|t| t - t_heal),
        lost_atm.first().map(|t| t - t_cut),
        back_atm.first().map(|t| t - t_heal),
    );
    let lost_ex_s = lost_ex
        .iter()
        .find(|&&t| t > t_cut)
        .map(|t| t - t_cut)
        .unwrap_or_else(|| panic!("{test}: the exercise did not report ALPHA lost during the cut"));
    assert!(
        (9.0..=13.0).contains(&lost_ex_s),
        "{test}: the exercise reported ALPHA lost {lost_ex_s:.2} s into the cut (expected the \
         10 s DDS lease or the 12 s RPR timeout)"
    );
    let back_ex_s = back_ex
        .iter()
        .find(|&&t| t > t_heal)
        .map(|t| t - t_heal)
        .unwrap_or_else(|| panic!("{test}: the exercise did not report ALPHA rejoined"));
    assert!(
        back_ex_s <= 5.0,
        "{test}: ALPHA rejoined the exercise {back_ex_s:.2} s after the link returned"
    );
    let lost_atm_s = lost_atm
        .first()
        .map(|t| t - t_cut)
        .unwrap_or_else(|| panic!("{test}: the atmosphere federate did not drop ALPHA"));
    assert!(
        (9.0..=13.0).contains(&lost_atm_s),
        "{test}: the atmosphere federate dropped ALPHA {lost_atm_s:.2} s into the cut"
    );
    let back_atm_s = back_atm
        .first()
        .map(|t| t - t_heal)
        .unwrap_or_else(|| panic!("{test}: the atmosphere federate did not find ALPHA again"));
    assert!(
        back_atm_s <= 5.0,
        "{test}: the atmosphere federate found ALPHA again {back_atm_s:.2} s after the link returned"
    );
    // The other direction: ALPHA (host 1) takes atmosphere samples (from hosts 2 and 3)
    // again after the cut; it fell back to its own atmosphere during it.
    let fell_back = log_times(&a1_log, &["no atmosphere sample fresher than"])
        .into_iter()
        .any(|t| t > t_cut && t < t_heal);
    let air_back = log_times(&a1_log, &["using the atmosphere federate's samples"])
        .into_iter()
        .find(|&t| t > t_heal)
        .map(|t| t - t_heal);
    eprintln!("{test}: ALPHA took the federation's atmosphere again {air_back:?} s after the cut");
    assert!(
        fell_back,
        "{test}: ALPHA did not notice the atmosphere missing during the cut"
    );
    let air_back =
        air_back.unwrap_or_else(|| panic!("{test}: ALPHA got no atmosphere samples after the cut"));
    assert!(
        air_back <= 5.0,
        "{test}: ALPHA got atmosphere samples again {air_back:.2} s after the link returned"
    );

    if let Some((t_kill, t_restart, rejoined)) = crash {
        // Cyclone saw BRAVO's instance end (its writer's participant lost) ...
        let dropped = v
            .disposes
            .get(&A2)
            .and_then(|d| d.iter().find(|&&t| t > t_kill))
            .map(|t| t - t_kill);
        // ... and so did the exercise.
        let ex_dropped = log_times(
            &ex_log,
            &["an aircraft of another federate was lost", "1:9:2"],
        )
        .into_iter()
        .find(|&t| t > t_kill)
        .map(|t| t - t_kill);
        let atm_dropped = log_times(&atm_log, &["aircraft", "entity=1:9:2"])
            .into_iter()
            .find(|&t| t > t_kill && t < t_restart)
            .map(|t| t - t_kill);
        let rejoin_ex = log_times(
            &ex_log,
            &["an aircraft of another federate rejoined", "1:9:2"],
        )
        .into_iter()
        .find(|&t| t > t_restart)
        .map(|t| t - t_restart);
        eprintln!(
            "{test}: kill -9 of BRAVO: dropped by Cyclone after {dropped:?} s, by the exercise \
             after {ex_dropped:?} s, by the atmosphere federate after {atm_dropped:?} s; \
             restarted: back at the exercise {rejoin_ex:?} s after the restart"
        );
        for (who, t) in [
            ("Cyclone", dropped),
            ("the exercise", ex_dropped),
            ("the atmosphere federate", atm_dropped),
        ] {
            let t = t.unwrap_or_else(|| panic!("{test}: {who} did not drop the killed BRAVO"));
            assert!(
                t <= 12.5,
                "{test}: {who} dropped the killed BRAVO after {t:.2} s (limit: the 12 s timeout)"
            );
        }
        assert!(
            rejoined,
            "{test}: the restarted BRAVO did not reach Cyclone"
        );
        assert!(
            rejoin_ex.is_some(),
            "{test}: the exercise did not report the restarted BRAVO"
        );
    }

    // The exercise's summary has the same story.
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(ex_out.join("summary.json"))
            .unwrap_or_else(|e| panic!("{test}: exercise summary: {e}")),
    )
    .unwrap();
    let events: Vec<(String, String)> = summary["federation_events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["entity_id"].as_str().unwrap_or("").to_string(),
                e["event"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect();
    let of = |id: &str| -> Vec<&str> {
        events
            .iter()
            .filter(|(e, _)| e == id)
            .map(|(_, k)| k.as_str())
            .collect()
    };
    assert_eq!(
        of("1.9.1"),
        ["joined", "lost", "rejoined"],
        "{test}: {events:?}"
    );
    if o.crash {
        assert_eq!(
            of("1.9.2"),
            ["joined", "lost", "rejoined", "lost", "rejoined"],
            "{test}: {events:?}"
        );
    }
    // The recorder on host 3 kept recording through the outage.
    let rec_count = aerofed::record::read_recording(&dir.join("record.mcap"))
        .map(|r| r.count())
        .unwrap_or(0);
    assert!(
        rec_count > 1000,
        "{test}: the recorder wrote {rec_count} messages"
    );

    // Quiet logs: no ERROR or WARN beyond the expected reports.
    for log in [&a1_log, &atm_log, &ex_log, &rec_log] {
        let noise = unexpected_noise(log);
        assert!(
            noise.is_empty(),
            "{test}: {} has unexpected warnings/errors:\n{}",
            log.display(),
            noise.join("\n")
        );
    }
}

#[test]
fn outage_of_20_s_then_a_crashed_and_restarted_federate() {
    federation_through_faults(
        "afma",
        211,
        64,
        Outage {
            cut_s: 20.0,
            crash: true,
        },
    );
}

#[test]
fn outage_of_70_s_longer_than_every_lease() {
    federation_through_faults(
        "afmb",
        212,
        65,
        Outage {
            cut_s: 70.0,
            crash: false,
        },
    );
}

/// A launch config of `n` P68Bs in straight flight, side by side.
fn write_many_aircraft(dir: &Path, n: usize, domain: u16, duration_s: f64) -> PathBuf {
    let mut s = format!(
        r#"format = "aerofed-exercise-1"

[federation]
name = "spawn-{n}"
domain = {domain}
rate = {{ value = 60, unit = "Hz" }}
duration = {{ value = {duration_s}, unit = "s" }}
origin = {{ lat = {{ value = 45, unit = "deg" }}, lon = {{ value = 8, unit = "deg" }}, alt = {{ value = 200, unit = "m" }} }}
"#
    );
    for i in 1..=n {
        s.push_str(&format!(
            r#"
[[aircraft]]
marking = "S{i:02}"
entity_id = "3.1.{i}"
model = "p68b"
autopilot = true
start = {{ lat = {{ value = {lat}, unit = "deg" }}, lon = {{ value = 8, unit = "deg" }}, alt = {{ value = 5000, unit = "ft" }}, heading = {{ value = 90, unit = "deg" }}, speed = {{ value = 140, unit = "kt" }} }}
"#,
            lat = 45.0 + 0.01 * i as f64
        ));
    }
    let path = dir.join(format!("spawn-{n}.toml"));
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn fifty_federate_processes_on_one_host_with_multicast() {
    let test = "spawn 50";
    if !runnable(test, false) {
        return;
    }
    let _alone = HOST.write().unwrap_or_else(|e| e.into_inner());
    let dir = common::scratch("multihost-spawn50");
    let n = 50;
    let cfg = write_many_aircraft(&dir, n, 66, 20.0);
    let net = Network::single_host_with_multicast_lo("afms").unwrap_or_else(|e| panic!("{e}"));
    let out = dir.join("out");
    let t0 = Instant::now();
    let run = net
        .command(1, &bin())
        .args(["exercise"])
        .arg(&cfg)
        .args(["--spawn", "--no-pictures", "--json", "--out"])
        .arg(&out)
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let wall_s = t0.elapsed().as_secs_f64();
    drop(net);
    assert!(
        run.status.success(),
        "{test}: exit {:?}\n{}",
        run.status,
        String::from_utf8_lossy(&run.stderr)
    );
    let summary: Value = serde_json::from_slice(&run.stdout).unwrap();
    let aircraft = summary["aircraft"].as_array().unwrap();
    assert_eq!(aircraft.len(), n, "{test}: aircraft in the summary");
    // 140 kt for 20 s is 1.44 km.
    let short: Vec<String> = aircraft
        .iter()
        .filter(|a| !a["distance_km"].as_f64().is_some_and(|d| d > 1.0))
        .map(|a| format!("{} {}", a["marking"], a["distance_km"]))
        .collect();
    assert!(
        short.is_empty(),
        "{test}: aircraft that flew less than 1 km of the 20 s at 140 kt: {short:?}"
    );
    assert_eq!(
        summary["failures"].as_array().map(Vec::len),
        Some(0),
        "{test}: {}",
        summary["failures"]
    );
    eprintln!(
        "{test}: {n} aircraft federate processes, the atmosphere and the exercise on one host: \
         all flew; {wall_s:.1} s wall for a 20 s exercise; overruns {}",
        summary["overruns"]
    );
}

#[test]
fn spawn_without_multicast_explains_the_limit() {
    let test = "spawn without multicast";
    if !runnable(test, false) {
        return;
    }
    let dir = common::scratch("multihost-spawn-nomc");
    let cfg = write_many_aircraft(&dir, 20, 67, 5.0);
    // A namespace whose lo has no multicast flag (the Linux default): only unicast
    // discovery to 127.0.0.1, 12 participants.
    let net = Network::new("afmn", 1, 213).unwrap_or_else(|e| panic!("{e}"));
    let run = net
        .command(1, &bin())
        .args(["--dds-network", "127.0.0.1", "exercise"])
        .arg(&cfg)
        .args(["--spawn", "--out"])
        .arg(dir.join("out"))
        .stdin(Stdio::null())
        .output()
        .unwrap();
    drop(net);
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{test}: {err}");
    assert!(
        err.contains("20 aircraft need 22 DDS participants") && err.contains("multicast"),
        "{test}: {err}"
    );
}

/// A federate that starts after its peers delivers from its first frame: every sample it
/// published reaches the Cyclone reader that was there first.
#[test]
fn a_late_federate_loses_no_sample_to_discovery() {
    let test = "late joiner";
    if !runnable(test, true) {
        return;
    }
    let _alone = HOST.write().unwrap_or_else(|e| e.into_inner());
    let dir = common::scratch("multihost-late");
    let net = Network::new("afml", 1, 214).unwrap_or_else(|e| panic!("{e}"));
    let domain = 68u16;
    let cyc_log = dir.join("cyclone.jsonl");
    let mut cyclone = cyclone_reader(&net, 1, domain, 40.0, &cyc_log);
    // The reader is up and has announced itself before the federate starts.
    let deadline = Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(&cyc_log)
        .unwrap_or_default()
        .contains("\"ready\"")
    {
        assert!(
            Instant::now() < deadline,
            "{test}: the Cyclone reader did not start"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_secs(2));
    let mut args = aircraft_args("1.9.7", "LATE", 8.0, domain);
    args.extend(["--duration".to_string(), "5".to_string()]);
    let run = net
        .command(1, &bin())
        .args(&args)
        .env("RUST_LOG", "info")
        .env("NO_COLOR", "1")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{test}: {}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::thread::sleep(Duration::from_secs(1));
    let _ = stop(&mut cyclone, Duration::from_secs(5));
    drop(net);
    let counters: Value = String::from_utf8_lossy(&run.stdout)
        .lines()
        .find_map(|l| serde_json::from_str::<Value>(l).ok())
        .unwrap_or_else(|| panic!("{test}: no counters from the federate"));
    let published = counters["counters"]["aircraft_published"].as_u64().unwrap();
    let received = cyclone_view(&cyc_log)
        .samples
        .get(&(1, 9, 7))
        .map_or(0, Vec::len) as u64;
    let settled = String::from_utf8_lossy(&run.stderr)
        .lines()
        .find(|l| l.contains("discovery settled"))
        .unwrap_or("")
        .to_string();
    eprintln!("{test}: published {published}, Cyclone received {received}; {settled}");
    assert!(published >= 280, "{test}: only {published} frames in 5 s");
    assert_eq!(
        received, published,
        "{test}: the reader that was there first missed samples"
    );
}

//! The example launch configs (`launch-configs/*.toml`) run in fast mode and do what they
//! say: the route followers stay on their routes, the holds keep their altitudes in
//! moderate turbulence, the wingman keeps station, the engine-failure drill climbs at the
//! single-engine rate `aerofed performance` predicts. Each run also writes its outputs
//! (recording, CSV per aircraft, summary), which are checked for existence and content.
//!
//! The checks run frame by frame on the library's [`Exercise`] (what `aerofed exercise
//! --fast` runs), so a failure says when and where it happened.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use aerofed::exercise::config::LaunchConfig;
use aerofed::exercise::runner::{Exercise, ExerciseSummary, Pacing, RunOptions};
use aerofed::fly::FLY_COLUMNS;

fn config(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("launch-configs")
        .join(name)
}

fn column(name: &str) -> usize {
    FLY_COLUMNS
        .iter()
        .position(|c| *c == name)
        .unwrap_or_else(|| panic!("no fly column {name}"))
}

/// Loads a launch config and makes a fast exercise writing to a scratch directory.
fn exercise(name: &str, scratch: &str) -> (Exercise, PathBuf) {
    let spec = LaunchConfig::from_file(&config(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    let out = common::scratch(scratch);
    let mut options = RunOptions::new(Pacing::Fast, &out);
    options.pictures = false;
    (
        Exercise::new(spec, options).unwrap_or_else(|e| panic!("{name}: {e}")),
        out,
    )
}

/// Runs `ex` to its end, calling `check` after every frame.
fn run_checked(mut ex: Exercise, mut check: impl FnMut(&Exercise)) -> ExerciseSummary {
    let end = ex.duration_s().expect("the example has a duration");
    while ex.time_s() < end - 1e-9 {
        let failed = ex.frame().unwrap();
        assert!(
            failed.is_empty(),
            "FDM failed for {failed:?} at {} s",
            ex.time_s()
        );
        check(&ex);
    }
    // The frames ran; `run` finds nothing left to do and writes the outputs.
    ex.run(&Arc::new(AtomicBool::new(false))).unwrap()
}

fn marking(e: &aerofed::federate::entity::AircraftEntity) -> String {
    e.identity.marking.as_str().to_string()
}

/// The paper's 49 s level flight: the P68B holds its altitude and speed with the
/// autopilot, and every output is written.
#[test]
fn p68b_level_49s_holds_level_flight() {
    let (ex, out) = exercise("p68b-level-49s.toml", "exercise_level49");
    let alt = column("alt_msl_m");
    let tas = column("tas_mps");
    let start: Vec<(f64, f64)> = ex
        .entities()
        .iter()
        .map(|e| {
            let r = e.fly_row();
            (r[alt], r[tas])
        })
        .collect();
    let mut worst = (0.0f64, 0.0f64);
    let summary = run_checked(ex, |ex| {
        for (e, (a0, v0)) in ex.entities().iter().zip(&start) {
            let r = e.fly_row();
            worst.0 = worst.0.max((r[alt] - a0).abs());
            worst.1 = worst.1.max((r[tas] - v0).abs());
        }
    });
    println!(
        "level 49 s: worst altitude change {:.2} m, airspeed {:.3} m/s",
        worst.0, worst.1
    );
    assert!(worst.0 < 3.0, "altitude wandered {:.2} m", worst.0);
    assert!(worst.1 < 1.0, "airspeed wandered {:.3} m/s", worst.1);
    assert_eq!(summary.overruns, 0);
    for a in &summary.aircraft {
        let csv = out.join(format!("{}.csv", a.marking));
        let text = std::fs::read_to_string(&csv).unwrap();
        assert_eq!(text.lines().next().unwrap(), FLY_COLUMNS.join(","));
        // 10 rows per second over 49 s, plus the header.
        assert!(
            text.lines().count() >= 490,
            "{}: {} lines",
            csv.display(),
            text.lines().count()
        );
    }
    assert!(out.join("recording.mcap").metadata().unwrap().len() > 10_000);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["name"], "p68b-level-49s");
}

/// Two-ship formation: the lead follows its route within 100 m of the path once it has
/// captured it (first leg done), the wingman is within 20 m of its station from 60 s
/// after the join on, except in the seconds after a commanded station change (the
/// cross-over) where it is moving to the new station.
#[test]
fn two_ship_formation_route_and_station() {
    let (ex, _out) = exercise("two-ship-formation.toml", "exercise_two_ship");
    let mut path_worst: BTreeMap<String, f64> = BTreeMap::new();
    let mut station_worst: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let summary = run_checked(ex, |ex| {
        let t = ex.time_s();
        for e in ex.entities() {
            let id = e.identity.entity_id;
            let m = marking(e);
            if let (Some(err), Some(p)) = (
                ex.engine().path_error_m(&id),
                ex.engine().route_progress(&id),
            ) && p.legs_completed > 0
            {
                let w = path_worst.entry(m.clone()).or_default();
                *w = w.max(err.abs());
            }
            // The wingman's present station was assigned by its latest formation event
            // (the join, the cross-over): it has 60 s from then to get there.
            let assigned = ex
                .engine()
                .fired()
                .iter()
                .rev()
                .find(|f| f.action == "formation" && f.aircraft.as_deref() == Some(&m))
                .map(|f| f.t_s);
            if let (Some(s), Some(t0)) = (ex.engine().station_error(&id), assigned)
                && t - t0 > 60.0
            {
                let d = s.distance_m();
                let w = station_worst.entry(m).or_insert((0.0, t));
                if d > w.0 {
                    *w = (d, t);
                }
            }
        }
    });
    println!("route: worst cross-track after capture {path_worst:?}");
    println!("formation: worst station error 60 s after assignment {station_worst:?}");
    assert!(
        path_worst.contains_key("LEAD"),
        "the lead never captured its route"
    );
    for (m, w) in &path_worst {
        assert!(*w < 100.0, "{m}: {w:.1} m from its route after capture");
    }
    for m in ["WING", "THREE"] {
        let (w, t) = station_worst
            .get(m)
            .unwrap_or_else(|| panic!("{m} never kept station"));
        assert!(*w < 20.0, "{m}: {w:.1} m from its station at {t:.1} s");
    }
    let wing = summary
        .aircraft
        .iter()
        .find(|a| a.marking == "THREE")
        .unwrap();
    assert!(wing.removed, "THREE is removed by the script");
    assert_eq!(summary.script.fired.len(), 5, "{:?}", summary.script.fired);
}

/// Twenty aircraft in racetrack holds in a sheared wind and moderate turbulence: each
/// holds its assigned altitude within 15 m and its hold within 100 m cross-track once
/// captured, before the 4-minute freeze and again from a minute after the wind steps
/// up (by 5 to 15 kt, in one step, at 6 min) to the end.
#[test]
fn racetrack_20_holds_altitude_and_route_in_turbulence() {
    let (ex, _out) = exercise("racetrack-20.toml", "exercise_racetrack");
    let alt = column("alt_msl_m");
    let mut alt_worst: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut path_worst: BTreeMap<String, (f64, f64)> = BTreeMap::new();
    let mut captured: BTreeMap<String, bool> = BTreeMap::new();
    let summary = run_checked(ex, |ex| {
        let t = ex.time_s();
        // Checked: from 30 s (the aircraft start over their fixes and turn onto the
        // hold) to the freeze at 4 min, and from 60 s after the wind steps up at 6 min
        // to the end (the turbulence eases to light at 8 min).
        if !((30.0..240.0).contains(&t) || (420.0..600.0).contains(&t)) {
            return;
        }
        for e in ex.entities() {
            let m = marking(e);
            if m == "N050" {
                continue; // leaves the hold for an approach (a descent) at ~3.5 min.
            }
            let id = e.identity.entity_id;
            if e.autopilot.modes.altitude {
                let err = (e.fly_row()[alt] - e.autopilot.targets.alt_msl_m).abs();
                let w = alt_worst.entry(m.clone()).or_insert((0.0, t));
                if err > w.0 {
                    *w = (err, t);
                }
            }
            if let (Some(err), Some(p)) = (
                ex.engine().path_error_m(&id),
                ex.engine().route_progress(&id),
            ) {
                let c = captured.entry(m.clone()).or_default();
                *c |= p.legs_completed > 0;
                if *c {
                    let w = path_worst.entry(m).or_insert((0.0, t));
                    if err.abs() > w.0 {
                        *w = (err.abs(), t);
                    }
                }
            }
        }
    });
    println!("altitude hold, worst |error| (m, at s): {alt_worst:?}");
    println!("hold cross-track after capture, worst (m, at s): {path_worst:?}");
    assert_eq!(
        alt_worst.len(),
        19,
        "aircraft holding altitude: {alt_worst:?}"
    );
    for (m, (w, t)) in &alt_worst {
        assert!(*w < 15.0, "{m}: {w:.1} m off its altitude at {t:.1} s");
    }
    assert_eq!(
        path_worst.len(),
        19,
        "aircraft that captured their hold: {path_worst:?}"
    );
    for (m, (w, t)) in &path_worst {
        assert!(*w < 100.0, "{m}: {w:.1} m off its hold at {t:.1} s");
    }
    assert_eq!(summary.aircraft.len(), 20);
    assert!(summary.aircraft.iter().all(|a| !a.removed));
    assert_eq!(summary.script.fired.len(), 5, "{:?}", summary.script.fired);
}

/// The engine-failure drill: after the left engine is cut and feathered, the autopilot
/// holds the blue-line speed and the P68B climbs at what the right engine gives. That
/// climb rate, averaged over 300 ft bands, is within 20 % of the single-engine climb the
/// performance model predicts (a 6-DOF trim, left engine feathered, full throttle, zero
/// sideslip) at the band's altitude and the flown airspeed. The 20 % is the issue's
/// tolerance: the drill flies in a wind gradient (8 kt at the surface to 15 kt at
/// 3000 ft, a headwind), with the autopilot's bank, not in still ISA air.
#[test]
fn engine_failure_drill_climbs_at_the_single_engine_rate() {
    let (ex, _out) = exercise("engine-failure-drill.toml", "exercise_drill");
    let alt = column("alt_msl_m");
    let vs = column("vs_mps");
    let tas = column("tas_mps");
    let model = ex.entities()[0].sim.model.clone();
    let mut cut_t = None;
    // (alt, vs, tas) samples once the single-engine climb is established.
    let mut samples = Vec::new();
    let summary = run_checked(ex, |ex| {
        let t = ex.time_s();
        let fired = |name: &str| {
            ex.engine()
                .fired()
                .iter()
                .find(|f| f.name.as_deref() == Some(name))
                .map(|f| f.t_s)
        };
        if cut_t.is_none() {
            cut_t = fired("engine-cut");
        }
        let climbing = fired("single-engine-climb").is_some() && fired("level-off").is_none();
        if let Some(tc) = cut_t
            && climbing
            && t > tc + 40.0
        {
            let r = ex.entities()[0].fly_row();
            samples.push((r[alt], r[vs], r[tas]));
        }
    });
    assert_eq!(summary.script.fired.len(), 8, "{:?}", summary.script.fired);
    assert!(
        samples.len() > 60 * 60,
        "only {} climb samples",
        samples.len()
    );
    let perf = aerofed::performance::PerformanceModel::new(&model);
    let (lo, hi) = (samples[0].0, samples.last().unwrap().0);
    let mut band = lo;
    let mut bands = 0;
    while band + 91.44 <= hi {
        let in_band: Vec<_> = samples
            .iter()
            .filter(|s| s.0 >= band && s.0 < band + 91.44)
            .collect();
        let n = in_band.len() as f64;
        let vs_flown = in_band.iter().map(|s| s.1).sum::<f64>() / n;
        let tas_flown = in_band.iter().map(|s| s.2).sum::<f64>() / n;
        let mid = band + 45.72;
        let gamma = perf
            .climb_gamma(mid, tas_flown, 1.0, &[0])
            .expect("single-engine climb trim");
        let vs_pred = tas_flown * gamma.sin();
        let ratio = vs_flown / vs_pred;
        println!(
            "{:5.0}-{:5.0} ft: flown {:4.0} ft/min at {:5.1} kt TAS, predicted {:4.0} ft/min ({:+.1} %)",
            band / 0.3048,
            (band + 91.44) / 0.3048,
            vs_flown * 196.850_394,
            tas_flown / 0.514_444,
            vs_pred * 196.850_394,
            (ratio - 1.0) * 100.0
        );
        assert!(
            (0.8..=1.2).contains(&ratio),
            "at {:.0} ft the drill climbs {:.0} ft/min, the performance model predicts {:.0}",
            mid / 0.3048,
            vs_flown * 196.850_394,
            vs_pred * 196.850_394
        );
        band += 91.44;
        bands += 1;
    }
    assert!(
        bands >= 3,
        "the single-engine climb covered only {bands} 300 ft bands"
    );
}

/// A malformed launch config is refused by `aerofed exercise` with the file, the line and
/// the field, and nothing is run or written.
#[test]
fn malformed_launch_configs_name_file_line_and_field() {
    let good = std::fs::read_to_string(config("two-ship-formation.toml")).unwrap();
    let dir = common::scratch("exercise_malformed");
    std::fs::copy(
        config("atmosphere-example.toml"),
        dir.join("atmosphere-example.toml"),
    )
    .unwrap();
    let cases: Vec<(&str, String, String, &str)> = vec![
        (
            "unknown_key",
            good.replacen(
                "force = \"friendly\"\n",
                "force = \"friendly\"\nautopilott = true\n",
                1,
            ),
            "autopilott".into(),
            "unknown field",
        ),
        (
            "unknown_model",
            good.replacen("model = \"p68b\"", "model = \"p99x\"", 1),
            "aircraft[0].model".into(),
            "unknown model",
        ),
        (
            "duplicate_id",
            good.replacen("entity_id = \"1.1.2\"", "entity_id = \"1.1.1\"", 1),
            "aircraft[1].entity_id".into(),
            "duplicate entity id",
        ),
        (
            "waypoint_out_of_range",
            good.replacen(
                "{ name = \"NE\", lat = { value = 47.30",
                "{ name = \"NE\", lat = { value = 97.30",
                1,
            ),
            "route[0].waypoints[1].lat".into(),
            "outside",
        ),
    ];
    for (name, text, field, what) in cases {
        assert_ne!(text, good, "{name}: the edit did not apply");
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, &text).unwrap();
        let out = dir.join(format!("out_{name}"));
        let o = common::aerofed()
            .arg("exercise")
            .arg(&path)
            .args(["--fast", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name}: accepted");
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        // The line of the offending entry (the second `1.1.1` for the duplicate).
        let (needle, nth) = match name {
            "unknown_key" => ("autopilott", 0),
            "unknown_model" => ("p99x", 0),
            "duplicate_id" => ("entity_id = \"1.1.1\"", 1),
            _ => ("97.30", 0),
        };
        let line = text
            .lines()
            .enumerate()
            .filter(|(_, l)| l.contains(needle))
            .nth(nth)
            .unwrap()
            .0
            + 1;
        let file = path.display().to_string();
        assert!(err.contains(&file), "{name}: no file name in {err}");
        assert!(
            err.contains(&format!("{file}:{line}:")) || err.contains(&format!("line {line}")),
            "{name}: no line {line} in {err}"
        );
        assert!(err.contains(&field), "{name}: no field {field} in {err}");
        assert!(err.contains(what), "{name}: no '{what}' in {err}");
        assert!(!out.exists(), "{name}: output written for a refused config");
    }
}

/// Fast mode's second core changes no result: the 20 aircraft fly the first 60 s of the
/// racetrack exercise (turns, turbulence, wind shear) to the same CSV bytes on one core
/// and on two.
#[test]
fn fast_mode_on_two_cores_gives_the_same_flights() {
    // On one core the fast mode has no helper, and both runs would be the same code.
    if std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs two cores to check fast mode's helper thread"
        );
        eprintln!("SKIP fast_mode_on_two_cores_gives_the_same_flights: one core available");
        return;
    }
    let spec = LaunchConfig::from_file(&config("racetrack-20.toml")).unwrap();
    let mut csvs = Vec::new();
    for two_cores in [false, true] {
        let out = common::scratch(if two_cores {
            "exercise_split_two"
        } else {
            "exercise_split_one"
        });
        let mut options = RunOptions::new(Pacing::Fast, &out);
        options.pictures = false;
        options.duration_s = Some(60.0);
        options.two_cores = two_cores;
        let summary = Exercise::new(spec.clone(), options)
            .unwrap()
            .run(&Arc::new(AtomicBool::new(false)))
            .unwrap();
        assert_eq!(summary.aircraft.len(), 20);
        // The helper did take aircraft (else both runs were one-core runs).
        if two_cores {
            assert!(
                summary.helper_aircraft_frames > 1000,
                "helper advanced {}",
                summary.helper_aircraft_frames
            );
        } else {
            assert_eq!(summary.helper_aircraft_frames, 0);
        }
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
            .unwrap()
            .map(|f| f.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "csv"))
            .map(|p| {
                let name = p.file_name().unwrap().to_string_lossy().into_owned();
                (name, std::fs::read(&p).unwrap())
            })
            .collect();
        files.sort();
        assert_eq!(files.len(), 20);
        csvs.push(files);
    }
    for ((name, one), (_, two)) in csvs[0].iter().zip(&csvs[1]) {
        assert!(one.len() > 1000, "{name} has rows");
        assert!(one == two, "{name} differs between one core and two");
    }
}

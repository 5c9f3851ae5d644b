//! One federated aircraft without DDS (`AircraftEntity`, driven frame by frame as the
//! federate and the exercise runner drive it): the pilot-input hold, what happens when
//! the controller falls silent and how a pilot input takes over from the autopilot, the
//! atmosphere federate's turbulence severity and its 2 s freshness, and the DIS
//! dead-reckoning publishing rule of object-model.md (1 m / 3° thresholds, 5 s
//! heartbeat) on a real flight. The aircraft is the P68B (its tables are in the
//! repository, so nothing outside it is needed).

use aerofed::autopilot::Modes;
use aerofed::earth::Geodetic;
use aerofed::environment::turbulence::Severity;
use aerofed::federate::entity::{AircraftEntity, EntityConfig, InitialFlight};
use aerofed::federation::dead_reckoning::{DrThresholds, PublishPolicy, PublishReason, dr_error};
use aerofed::federation::mapping::EntityIdentity;
use aerofed::federation::wire::{
    Aircraft, AtmosphereSample, EntityIdentifier, EntityType, Marking, PilotInput, Vector3f,
};

const ID: EntityIdentifier = EntityIdentifier::new(7, 8, 1);
const FRAME_NS: i64 = 16_666_667;
const FRAME_S: f64 = FRAME_NS as f64 * 1e-9;
const ALT_M: f64 = 1500.0;
const TAS: f64 = 80.0;

fn p68b(config: EntityConfig) -> AircraftEntity {
    p68b_with(config, false)
}

fn p68b_with(config: EntityConfig, autopilot: bool) -> AircraftEntity {
    let path =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tables/p68b/aircraft.toml");
    let model =
        aerofed::aircraft::load(&path, &Default::default()).unwrap_or_else(|e| panic!("{e}"));
    let identity = EntityIdentity {
        entity_id: ID,
        entity_type: EntityType::default(),
        marking: Marking::new("OSCAR1").unwrap_or_default(),
        force_id: Aircraft::FORCE_FRIENDLY,
    };
    let init = InitialFlight {
        position: Geodetic::from_deg(36.0, -75.0, ALT_M),
        heading_rad: 0.0,
        tas_mps: TAS,
        autopilot,
    };
    AircraftEntity::new(identity, model, &init, config, Default::default())
        .unwrap_or_else(|e| panic!("{e}"))
}

fn pilot(roll: f32, pitch: f32, throttle: f32) -> PilotInput {
    PilotInput {
        target: ID,
        stick_roll_norm: roll,
        stick_pitch_norm: pitch,
        throttle_norm: [throttle; 4],
        ..Default::default()
    }
}

fn standard_sample(severity: u8) -> AtmosphereSample {
    AtmosphereSample {
        entity_id: ID,
        temperature_k: 268.65,
        pressure_pa: 70_121.0,
        density_kgpm3: 0.909_25,
        speed_of_sound_mps: 328.58,
        wind_ned_mps: Vector3f::default(),
        turbulence_severity: severity,
        ..Default::default()
    }
}

#[test]
fn silent_controller_lets_go_of_the_stick_and_no_autopilot_engages() {
    const HOLD_S: f64 = 2.0;
    let mut e = p68b(EntityConfig {
        input_hold_s: HOLD_S,
        ..Default::default()
    });
    let trim = e.sim.controls;
    let trim_throttle = trim.throttle[0] as f32;
    let mut now = 1_000_000_000_000i64;
    // A right-roll input with some aft stick, sent once: it stays in force for the hold.
    e.pilot_input(&pilot(0.4, 0.1, trim_throttle), now);
    let mut timed_out = None;
    let mut timeouts = 0;
    for frame in 1..=(6 * 60) {
        now += FRAME_NS;
        let ev = e.advance(FRAME_S, now).unwrap();
        let t = frame as f64 * FRAME_S;
        if ev.input_timed_out {
            timeouts += 1;
            timed_out.get_or_insert((t, e.evaluation().euler_ned_to_body().phi_rad));
        }
        assert!(!e.autopilot.modes.any(), "autopilot engaged at {t} s");
    }
    let (t, phi_at_timeout) = timed_out.expect("the input never timed out");
    assert!(
        (t - HOLD_S).abs() <= 1.5 * FRAME_S,
        "timed out after {t} s, hold {HOLD_S} s"
    );
    assert_eq!(timeouts, 1, "the timeout is an event, not a state");
    // The input was in force until then: the aircraft had rolled right.
    assert!(
        phi_at_timeout > 10f64.to_radians(),
        "bank {}° when the hold ran out: the input was not in force",
        phi_at_timeout.to_degrees()
    );
    // Then the stick and pedals are at neutral (the trimmed surfaces), the throttle
    // where the pilot left it, and no autopilot: the aircraft flies on hands-off.
    let c = e.sim.controls;
    assert!(
        (c.elevator_rad - trim.elevator_rad).abs() < 1e-9,
        "elevator {c:?}"
    );
    assert!(
        (c.aileron_rad - trim.aileron_rad).abs() < 1e-9,
        "aileron {c:?}"
    );
    assert!(
        (c.rudder_rad - trim.rudder_rad).abs() < 1e-9,
        "rudder {c:?}"
    );
    assert!((c.throttle[0] - f64::from(trim_throttle)).abs() < 1e-6);
    assert!(!e.autopilot.modes.any());
    // A pilot input long after the hold is obeyed at once.
    now += 10 * 1_000_000_000;
    e.pilot_input(&pilot(-0.5, 0.0, trim_throttle), now);
    now += FRAME_NS;
    e.advance(FRAME_S, now).unwrap();
    now += FRAME_NS;
    e.advance(FRAME_S, now).unwrap();
    assert!(
        e.sim.controls.aileron_rad > trim.aileron_rad + 1f64.to_radians(),
        "left stick after a pause: aileron {} (trim {})",
        e.sim.controls.aileron_rad,
        trim.aileron_rad
    );
}

/// The autopilot engaged at start (holding heading, altitude, airspeed), an input after
/// any pause: aft stick takes over pitch at once (altitude hold released, heading and
/// airspeed kept), roll stick then takes over the heading, a throttle move the airspeed.
#[test]
fn pilot_input_takes_over_the_modes_it_conflicts_with() {
    let mut e = p68b_with(
        EntityConfig {
            input_hold_s: 0.5,
            ..Default::default()
        },
        true,
    );
    assert_eq!(e.autopilot.modes, Modes::ALL);
    let trim = e.sim.controls;
    let mut now = 1_000_000_000_000i64;
    // 5 s with the autopilot flying, no input at all (longer than any hold).
    for _ in 0..300 {
        now += FRAME_NS;
        e.advance(FRAME_S, now).unwrap();
    }
    let throttle_now = e.sim.controls.throttle[0] as f32;
    let taken = e.pilot_input(&pilot(0.0, 0.5, throttle_now), now);
    assert_eq!(
        taken,
        Modes {
            altitude: true,
            ..Modes::default()
        }
    );
    assert_eq!(
        e.autopilot.modes,
        Modes {
            heading: true,
            airspeed: true,
            ..Modes::default()
        }
    );
    let el0 = e.sim.controls.elevator_rad;
    // Within two frames the elevator is well on its way to half aft stick.
    for _ in 0..2 {
        now += FRAME_NS;
        e.advance(FRAME_S, now).unwrap();
    }
    // Within two frames the elevator runs towards half aft stick at its actuator rate.
    let lim = e.sim.model.controls.elevator;
    let commanded = trim.elevator_rad - 0.5 * 0.5 * (lim.max - lim.min);
    let reachable = lim
        .rate_per_s
        .map_or(f64::INFINITY, |r| r * 2.0 * FRAME_S)
        .min(el0 - commanded);
    let el = e.sim.controls.elevator_rad;
    eprintln!(
        "two frames after the input: elevator moved {:.2}° towards the command ({:.2}° reachable)",
        (el0 - el).to_degrees(),
        reachable.to_degrees()
    );
    assert!(
        el0 - el >= 0.9 * reachable && reachable > 0.5f64.to_radians(),
        "elevator {el} after two frames (was {el0}, commanded {commanded})"
    );
    // The same input again (a controller re-sending at its rate): nothing else taken.
    assert_eq!(
        e.pilot_input(&pilot(0.0, 0.5, throttle_now), now),
        Modes::default()
    );
    // Roll: heading hold goes; airspeed stays.
    let taken = e.pilot_input(&pilot(0.3, 0.5, throttle_now), now);
    assert!(taken.heading && !taken.airspeed);
    // Throttle moved: airspeed hold goes.
    let taken = e.pilot_input(&pilot(0.3, 0.5, throttle_now + 0.2), now);
    assert!(taken.airspeed);
    assert!(!e.autopilot.modes.any());
}

/// What the exercise scripts do: a held input (re-sent every 0.1 s) is in force when an
/// autopilot command engages the loops; re-sending it, or centring the stick, takes
/// nothing over (the engine-failure drill's rotate / initial-climb / flaps-up).
#[test]
fn held_inputs_and_a_released_stick_take_nothing_over() {
    let mut e = p68b(EntityConfig {
        input_hold_s: 2.0,
        ..Default::default()
    });
    let mut now = 1_000_000_000_000i64;
    let rotate = pilot(0.0, 0.35, 1.0);
    e.pilot_input(&rotate, now);
    let mut cmd = aerofed::federation::wire::AutopilotCommand {
        target: ID,
        heading_engaged: true,
        heading_true_rad: 0.0,
        airspeed_engaged: true,
        airspeed_mps: TAS as f32,
        vertical_speed_engaged: true,
        vertical_speed_mps: 5.0,
        ..Default::default()
    };
    e.autopilot_command(&cmd);
    let engaged = e.autopilot.modes;
    for frame in 0..120 {
        if frame % 6 == 0 {
            assert_eq!(e.pilot_input(&rotate, now), Modes::default());
        }
        now += FRAME_NS;
        e.advance(FRAME_S, now).unwrap();
    }
    // Stick centred (flaps up): released, not moved into a deflection.
    assert_eq!(e.pilot_input(&pilot(0.0, 0.0, 1.0), now), Modes::default());
    assert_eq!(e.autopilot.modes, engaged);
    // Re-engaging after a takeover starts the loop afresh.
    e.pilot_input(&pilot(0.0, -0.3, 1.0), now);
    assert!(!e.autopilot.modes.vertical_speed);
    cmd.sequence_number += 1;
    e.autopilot_command(&cmd);
    assert!(e.autopilot.modes.vertical_speed);
}

#[test]
fn inputs_refreshed_within_the_hold_stay_in_force() {
    let mut e = p68b(EntityConfig {
        input_hold_s: 0.5,
        ..Default::default()
    });
    let thr = e.sim.controls.throttle[0] as f32;
    let mut now = 1_000_000_000_000i64;
    for frame in 0..(10 * 60) {
        // A controller at 10 Hz (every 6th frame): never silent for 0.5 s.
        if frame % 6 == 0 {
            e.pilot_input(&pilot(0.0, 0.0, thr), now);
        }
        now += FRAME_NS;
        let ev = e.advance(FRAME_S, now).unwrap();
        assert!(!ev.input_timed_out, "timed out at frame {frame}");
    }
    assert!(!e.autopilot.modes.any());
}

#[test]
fn turbulence_follows_fresh_atmosphere_samples() {
    let mut e = p68b(EntityConfig::default());
    let mut now = 1_000_000_000_000i64;
    assert!(e.sim.turbulence.is_none());
    e.atmosphere_sample(&standard_sample(AtmosphereSample::TURBULENCE_MODERATE), now);
    now += FRAME_NS;
    let ev = e.advance(FRAME_S, now).unwrap();
    assert!(ev.atmosphere_source_changed);
    assert_eq!(
        e.sim.turbulence.as_ref().map(|d| d.severity()),
        Some(Severity::Moderate)
    );
    // Gusts act: over 5 s of moderate turbulence the angle of attack varies.
    let (mut lo, mut hi) = (f64::MAX, f64::MIN);
    for _ in 0..300 {
        now += FRAME_NS;
        // The sample is refreshed at 10 Hz (as the atmosphere federate does).
        e.atmosphere_sample(&standard_sample(AtmosphereSample::TURBULENCE_MODERATE), now);
        e.advance(FRAME_S, now).unwrap();
        let a = e.evaluation().alpha_rad;
        lo = lo.min(a);
        hi = hi.max(a);
    }
    assert!(
        hi - lo > 0.2f64.to_radians(),
        "alpha range {}° in moderate turbulence",
        (hi - lo).to_degrees()
    );
    // Severity changes with the samples.
    e.atmosphere_sample(&standard_sample(AtmosphereSample::TURBULENCE_SEVERE), now);
    now += FRAME_NS;
    e.advance(FRAME_S, now).unwrap();
    assert_eq!(
        e.sim.turbulence.as_ref().map(|d| d.severity()),
        Some(Severity::Severe)
    );
    e.atmosphere_sample(&standard_sample(AtmosphereSample::TURBULENCE_NONE), now);
    now += FRAME_NS;
    e.advance(FRAME_S, now).unwrap();
    assert!(e.sim.turbulence.is_none());
    // Stale samples: back to the built-in atmosphere, calm air, no turbulence.
    e.atmosphere_sample(&standard_sample(AtmosphereSample::TURBULENCE_LIGHT), now);
    now += FRAME_NS;
    e.advance(FRAME_S, now).unwrap();
    assert!(e.sim.turbulence.is_some());
    let mut changed = false;
    for _ in 0..(3 * 60) {
        now += FRAME_NS;
        changed |= e.advance(FRAME_S, now).unwrap().atmosphere_source_changed;
    }
    assert!(changed, "no switch back to the built-in atmosphere");
    assert!(e.sim.turbulence.is_none());
    assert!(e.sim.environment.external.is_none());
}

/// Flies `seconds` publishing by the DIS rule; checks after every frame that what
/// receivers extrapolate from the last published record is within the thresholds of
/// the true state, and returns the times and reasons of the publications.
fn fly_dead_reckoned(
    e: &mut AircraftEntity,
    now: &mut i64,
    last_pub: &mut Option<Aircraft>,
    seconds: f64,
    input: Option<PilotInput>,
) -> Vec<(f64, PublishReason)> {
    let t = DrThresholds::default();
    let mut out = Vec::new();
    for frame in 0..(seconds * 60.0).round() as usize {
        if let Some(p) = &input {
            e.pilot_input(p, *now);
        }
        *now += FRAME_NS;
        e.advance(FRAME_S, *now).unwrap();
        let record = e.aircraft(*now);
        if let Some(reason) = e.should_publish(&record, *now) {
            e.mark_published(record.clone(), *now);
            out.push((frame as f64 * FRAME_S, reason));
            *last_pub = Some(record.clone());
        }
        let published = last_pub.as_ref().expect("the first frame publishes");
        let err = dr_error(published, &record);
        assert!(
            err.position_m <= t.position_m && err.orientation_rad <= t.orientation_rad,
            "receivers' extrapolation off by {:.3} m / {:.3}° at {:.2} s",
            err.position_m,
            err.orientation_rad.to_degrees(),
            frame as f64 * FRAME_S
        );
    }
    out
}

#[test]
fn dead_reckoning_publishes_by_the_dis_rule() {
    let mut e = p68b(EntityConfig {
        publish: PublishPolicy::DeadReckoning(DrThresholds::default()),
        input_hold_s: 1000.0,
        ..Default::default()
    });
    let thr = e.sim.controls.throttle[0] as f32;
    let mut now = 1_000_000_000_000i64;
    let mut last = None;
    // Trimmed straight and level: RVW extrapolation (velocity, acceleration, body
    // rates) follows it, so after the first record only the 5 s heartbeat is due.
    let steady = fly_dead_reckoned(&mut e, &mut now, &mut last, 30.0, None);
    eprintln!("steady: {steady:?}");
    assert_eq!(steady[0].1, PublishReason::First);
    let heartbeats = steady
        .iter()
        .filter(|(_, r)| *r == PublishReason::Heartbeat)
        .count();
    assert!(
        steady.len() <= 8 && heartbeats >= 5,
        "steady flight: {} records in 30 s ({heartbeats} heartbeats) instead of 1 + 6 heartbeats",
        steady.len()
    );
    for w in steady.windows(2) {
        assert!(
            // The heartbeat goes out on the first frame at or after 5 s.
            w[1].0 - w[0].0 <= 5.0 + FRAME_S,
            "more than 5 s without a record: {w:?}"
        );
    }
    // Rolling into a turn and out again: the thresholds force updates.
    let rolling = fly_dead_reckoned(&mut e, &mut now, &mut last, 3.0, Some(pilot(0.5, 0.0, thr)));
    let back = fly_dead_reckoned(
        &mut e,
        &mut now,
        &mut last,
        3.0,
        Some(pilot(-0.5, 0.1, thr)),
    );
    let forced = rolling
        .iter()
        .chain(&back)
        .filter(|(_, r)| matches!(r, PublishReason::Position | PublishReason::Orientation))
        .count();
    eprintln!(
        "manoeuvre: {} records, {forced} forced",
        rolling.len() + back.len()
    );
    assert!(
        forced >= 10,
        "only {forced} threshold updates while rolling"
    );
    // Far fewer than every frame (360 frames).
    assert!(rolling.len() + back.len() < 200);
}

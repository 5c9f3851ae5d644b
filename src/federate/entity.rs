//! One federated aircraft, without DDS: the FDM, its autopilot, the inputs received for
//! it and the records it publishes. The aircraft federate and the exercise runner drive
//! many of these from one frame loop; everything here is deterministic given the frame
//! times passed in (no clock, no I/O).
//!
//! # Inputs, their hold, and control takeover
//! A [`PilotInput`] sets the stick, pedals, throttles, flaps and trim, and the aircraft
//! obeys it at once. It stays in force for [`EntityConfig::input_hold_s`] after the last
//! sample; when the controller falls silent longer than that, the stick and pedals are
//! released to neutral (the trimmed elevator, aileron and rudder: a trimmed aircraft
//! flies on hands-off) while the levers (throttles, flaps, gear, brakes, pitch trim) stay
//! where they were; this is logged once. The timer never engages the autopilot: the
//! autopilot engages only by an [`AutopilotCommand`] or at start
//! ([`InitialFlight::autopilot`], a launch config's `autopilot`).
//!
//! An engaged loop flies its axis, and a pilot input **takes over** the loops it
//! conflicts with, as control-wheel steering and an autothrottle disconnect do
//! ([`overridden_modes`]): moving the stick in pitch disengages altitude and
//! vertical-speed hold, moving it in roll or moving the pedals disengages heading hold,
//! moving a throttle disengages airspeed hold. "Moving" is a change of more than
//! [`TAKEOVER_DEADBAND`] from the inceptor's position before the sample (the previous
//! input while it is in force; else stick and pedals neutral and the throttles where
//! they are), and for the stick and pedals a deflection of more than the dead band from
//! neutral: a controller re-sending the same positions at its rate, or letting go of the
//! stick, takes nothing over. The takeover acts on the same frame, whatever the hold
//! timer says; the released axes then follow the input.

//! # Atmosphere
//! An [`AtmosphereSample`] addressed to the entity (or to all entities) replaces the
//! built-in US 1976 atmosphere and calm air while it is fresher than
//! [`EntityConfig::atmosphere_timeout_s`] (2 s); otherwise the built-in model is used, and
//! the switch is logged once each way. The sample's turbulence severity turns the
//! aircraft's own Dryden model (MIL-F-8785C) on at that severity — the gusts are computed
//! on board, at the aircraft's rate, from its height and airspeed, seeded by its entity
//! id so a run is repeatable — and the built-in fallback is calm air, no turbulence.

use crate::aero::kinematics::calibrated_airspeed;
use crate::aircraft::{Controls, MAX_ENGINES, VehicleModel};
use crate::autopilot::{Autopilot, AutopilotGains, Measurements, Modes};
use crate::earth::Geodetic;
use crate::environment::atmosphere::sutherland_viscosity_pas;
use crate::environment::turbulence::Severity;
use crate::environment::{AirState, ExternalAir, FederateEnvironment};
use crate::federation::dead_reckoning::{EntityPublisher, PublishPolicy, PublishReason};
use crate::federation::mapping::{
    EngineOutput, EntityAppearance, EntityIdentity, EntityKinematics, FlightDataInputs,
    SurfaceDeflections, aircraft_record, flight_data_record,
};
use crate::federation::wire::{
    Aircraft, AtmosphereSample, AutopilotCommand, FlightData, PilotInput,
};
use crate::sim::{AirKinematics, Evaluation, SimConfig, Simulation, StepError};
use crate::trim::{TrimError, TrimTarget, trim};
use nalgebra::Vector3;

/// How far (normalised units) an inceptor must move, and the stick or pedals be
/// deflected from neutral, for a pilot input to take over the autopilot loops of its
/// axis ([`overridden_modes`]).
pub const TAKEOVER_DEADBAND: f32 = 0.05;

/// The inceptor positions a pilot input is compared with to decide a takeover
/// (normalised as on `/fom/pilot_input`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InceptorPositions {
    /// Stick roll, [-1, 1].
    pub stick_roll: f32,
    /// Stick pitch, [-1, 1].
    pub stick_pitch: f32,
    /// Pedals, [-1, 1].
    pub pedals: f32,
    /// Throttle per engine, [0, 1].
    pub throttle: [f32; MAX_ENGINES],
}

impl InceptorPositions {
    /// The positions of a pilot input.
    pub fn of(p: &PilotInput) -> Self {
        Self {
            stick_roll: p.stick_roll_norm,
            stick_pitch: p.stick_pitch_norm,
            pedals: p.pedals_norm,
            throttle: p.throttle_norm,
        }
    }
}

/// The autopilot loops of `engaged` that pilot input `p` takes over, given the inceptor
/// positions `before` it and the number of engines in use (see the module docs): stick
/// pitch → altitude and vertical-speed hold, stick roll or pedals → heading hold, any
/// used engine's throttle → airspeed hold. Pure; the entity applies it with
/// [`Autopilot::release`].
pub fn overridden_modes(
    engaged: Modes,
    before: &InceptorPositions,
    p: &PilotInput,
    engines: usize,
) -> Modes {
    let db = TAKEOVER_DEADBAND;
    // A stick axis takes over when it is out of neutral and was moved there.
    let stick = |now: f32, was: f32| now.abs() > db && (now - was).abs() > db;
    let pitch = stick(p.stick_pitch_norm, before.stick_pitch);
    let lateral =
        stick(p.stick_roll_norm, before.stick_roll) || stick(p.pedals_norm, before.pedals);
    let throttle = p
        .throttle_norm
        .iter()
        .zip(&before.throttle)
        .take(engines.min(MAX_ENGINES))
        .any(|(now, was)| (now - was).abs() > db);
    engaged.and(&Modes {
        heading: lateral,
        altitude: pitch,
        vertical_speed: pitch,
        airspeed: throttle,
    })
}

/// How an entity is flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EntityConfig {
    /// Physics step, s (frames are divided into whole steps).
    pub dt_s: f64,
    /// How long the last pilot input stays in force without a new one, s.
    pub input_hold_s: f64,
    /// How long an atmosphere sample stays valid, s.
    pub atmosphere_timeout_s: f64,
    /// When to publish `/fom/aircraft`.
    pub publish: PublishPolicy,
}

impl Default for EntityConfig {
    fn default() -> Self {
        Self {
            dt_s: 1.0 / 120.0,
            input_hold_s: 2.0,
            atmosphere_timeout_s: 2.0,
            publish: PublishPolicy::EveryFrame { divider: 1 },
        }
    }
}

/// Where and how an entity starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialFlight {
    /// Position.
    pub position: Geodetic,
    /// True heading, rad.
    pub heading_rad: f64,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Engage the autopilot on the initial heading, altitude and airspeed.
    pub autopilot: bool,
}

/// One frame's records of an aircraft ([`AircraftEntity::records`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FrameRecords {
    /// The `/fom/aircraft` sample.
    pub aircraft: Aircraft,
    /// The `/fom/flight_data` sample.
    pub flight_data: FlightData,
    /// The `fly` row (CSV frames only; its time column is the caller's to set).
    pub row: Option<[f64; crate::fly::FLY_COLUMNS.len()]>,
}

/// What changed in an entity during a frame that the federation should hear about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct FrameEvents {
    /// The controller fell silent for the hold: the stick and pedals were released to
    /// neutral (the autopilot is not engaged by this).
    pub input_timed_out: bool,
    /// The atmosphere source changed (external <-> built-in).
    pub atmosphere_source_changed: bool,
}

/// One aircraft in the federation.
#[derive(Debug, Clone)]
pub struct AircraftEntity {
    /// Who it is.
    pub identity: EntityIdentity,
    /// Damage and freeze state.
    pub appearance: EntityAppearance,
    /// The FDM.
    pub sim: Simulation<FederateEnvironment>,
    /// Its autopilot.
    pub autopilot: Autopilot,
    /// How it is flown.
    pub config: EntityConfig,
    /// The last pilot input and when it arrived (frame time, ns).
    pilot: Option<(PilotInput, i64)>,
    /// The last atmosphere sample and when it arrived (frame time, ns).
    atmosphere: Option<(AtmosphereSample, i64)>,
    /// The pilot's control positions (the autopilot overrides the axes it flies).
    manual: Controls,
    publisher: EntityPublisher,
    /// Aircraft records published.
    pub published: u64,
    last_eval: Evaluation,
}

/// Why an entity could not be created.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EntityError {
    /// The initial condition cannot be trimmed.
    #[error("{marking}: {source}")]
    Trim {
        /// The entity's marking.
        marking: String,
        /// The trim error.
        source: TrimError,
    },
    /// The frame rate and step do not fit.
    #[error("{0}")]
    Config(String),
}

/// What the autopilot measures: stages 1 to 4 of an evaluation (no forces needed).
fn measurements(sim: &Simulation<FederateEnvironment>, e: &AirKinematics) -> Measurements {
    let eu = e.euler_ned_to_body();
    let w =
        sim.state.body.omega_body_radps - e.c_ecef_to_body.column(2) * sim.config.earth.omega_radps;
    let v = e.v_ned_mps(&sim.state.body);
    Measurements {
        psi_rad: eu.psi_rad,
        theta_rad: eu.theta_rad,
        phi_rad: eu.phi_rad,
        pqr_radps: [w.x, w.y, w.z],
        beta_rad: e.beta_rad,
        alt_msl_m: e.pos.alt_m,
        vs_mps: -v.z,
        tas_mps: e.tas_mps,
        qbar_pa: e.qbar_pa,
    }
}

/// The wire's turbulence severity code as the aircraft's turbulence model takes it
/// (codes above severe, which validation rejects, read as severe).
fn turbulence_severity(code: u8) -> Option<Severity> {
    match code {
        AtmosphereSample::TURBULENCE_NONE => None,
        AtmosphereSample::TURBULENCE_LIGHT => Some(Severity::Light),
        AtmosphereSample::TURBULENCE_MODERATE => Some(Severity::Moderate),
        _ => Some(Severity::Severe),
    }
}

/// `gains` with the altitude-hold speed floor from the model's clean stall speed
/// (unchanged when the gains have one, or when the model has no trimmable stall). The
/// entity constructors apply it; callers making many entities of one model apply it once
/// and pass the result.
pub fn with_stall_floor(gains: AutopilotGains, model: &VehicleModel) -> AutopilotGains {
    if gains.alt_hold_min_qbar_pa > 0.0 {
        return gains;
    }
    match crate::performance::PerformanceModel::new(model).stall_speed(0.0) {
        Ok(vs) => gains.with_stall_speed(vs),
        Err(e) => {
            tracing::debug!(error = %e, "no stall speed: altitude hold has no speed floor");
            gains
        }
    }
}

impl AircraftEntity {
    /// Trims `model` at the initial flight condition and makes an entity of it.
    pub fn new(
        identity: EntityIdentity,
        model: VehicleModel,
        init: &InitialFlight,
        config: EntityConfig,
        gains: AutopilotGains,
    ) -> Result<Self, EntityError> {
        if !(config.dt_s.is_finite() && config.dt_s > 0.0) {
            return Err(EntityError::Config(format!(
                "physics step {} s must be positive",
                config.dt_s
            )));
        }
        let sim_cfg = SimConfig {
            dt_s: config.dt_s,
            ..SimConfig::default()
        };
        let env = FederateEnvironment::default();
        let target = TrimTarget::straight(init.position, init.tas_mps, 0.0, init.heading_rad);
        let t =
            trim(&model, &sim_cfg, &env.builtin, &target).map_err(|source| EntityError::Trim {
                marking: identity.marking.as_str().to_string(),
                source,
            })?;
        let mut sim = Simulation::new(model, sim_cfg, env, t.state);
        sim.controls = t.controls;
        let last_eval = sim.evaluate();
        let m = measurements(&sim, &sim.kinematics());
        let gains = with_stall_floor(gains, &sim.model);
        let mut autopilot = Autopilot::new(gains, t.controls, t.theta_rad, &m);
        if init.autopilot {
            autopilot.modes = Modes::ALL;
        }
        Ok(Self {
            identity,
            appearance: EntityAppearance::default(),
            sim,
            autopilot,
            config,
            pilot: None,
            atmosphere: None,
            manual: t.controls,
            publisher: EntityPublisher::new(config.publish),
            published: 0,
            last_eval,
        })
    }

    /// Makes an entity of `model` at rest on its gear at `position` (ground
    /// elevation in `alt_m`), brakes set, engines running at idle; the autopilot is off.
    pub fn on_ground(
        identity: EntityIdentity,
        model: VehicleModel,
        position: Geodetic,
        heading_rad: f64,
        config: EntityConfig,
        gains: AutopilotGains,
    ) -> Result<Self, EntityError> {
        if !(config.dt_s.is_finite() && config.dt_s > 0.0) {
            return Err(EntityError::Config(format!(
                "physics step {} s must be positive",
                config.dt_s
            )));
        }
        let sim_cfg = SimConfig {
            dt_s: config.dt_s,
            ..SimConfig::default()
        };
        let sim = crate::start::on_runway(
            model,
            sim_cfg,
            FederateEnvironment::default(),
            position,
            heading_rad,
            3.0,
        )
        .map_err(|e| EntityError::Config(format!("{}: {e}", identity.marking.as_str())))?;
        let last_eval = sim.clone().evaluate();
        let m = measurements(&sim, &sim.kinematics());
        let controls = sim.controls;
        let gains = with_stall_floor(gains, &sim.model);
        let autopilot = Autopilot::new(gains, controls, m.theta_rad, &m);
        Ok(Self {
            identity,
            appearance: EntityAppearance::default(),
            sim,
            autopilot,
            config,
            pilot: None,
            atmosphere: None,
            manual: controls,
            publisher: EntityPublisher::new(config.publish),
            published: 0,
            last_eval,
        })
    }

    /// Fails (`running = false`, optionally feathering its propeller) or restores an
    /// engine (index from 0). Out-of-range indices are ignored (returns `false`).
    pub fn set_engine(&mut self, index: usize, running: bool, feather: bool) -> bool {
        if index >= self.sim.model.propulsion.engine_count().min(MAX_ENGINES) {
            return false;
        }
        for c in [&mut self.manual, &mut self.sim.controls] {
            c.engine_running[index] = running;
            c.feather[index] = feather && !running;
        }
        true
    }

    /// The `fly` CSV row of the current state ([`crate::fly::FLY_COLUMNS`]).
    pub fn fly_row(&self) -> [f64; crate::fly::FLY_COLUMNS.len()] {
        crate::fly::fly_row(&self.sim, &self.last_eval)
    }

    /// This frame's records at frame time `now_ns`: the `/fom/aircraft` and
    /// `/fom/flight_data` samples, and the `fly` row when `row` is set.
    pub fn records(&self, now_ns: i64, row: bool) -> FrameRecords {
        FrameRecords {
            aircraft: self.aircraft(now_ns),
            flight_data: self.flight_data(now_ns),
            row: row.then(|| self.fly_row()),
        }
    }

    /// [`Self::advance`], then [`Self::records`] of the new state: what an exercise does
    /// with each of its aircraft every frame (on whichever core advances it).
    pub fn advance_and_record(
        &mut self,
        frame_dt_s: f64,
        now_ns: i64,
        row: bool,
    ) -> Result<FrameRecords, StepError> {
        self.advance(frame_dt_s, now_ns)?;
        Ok(self.records(now_ns, row))
    }

    /// The inceptor positions a new pilot input at frame time `now_ns` is compared with
    /// ([`overridden_modes`]): those of the input in force, else stick and pedals neutral
    /// and the throttles where they are now.
    fn inceptors_before(&self, now_ns: i64) -> InceptorPositions {
        match &self.pilot {
            Some((p, t)) if (now_ns - t) as f64 * 1e-9 <= self.config.input_hold_s => {
                InceptorPositions::of(p)
            }
            _ => InceptorPositions {
                throttle: std::array::from_fn(|i| self.sim.controls.throttle[i] as f32),
                ..InceptorPositions::default()
            },
        }
    }

    /// A pilot input for this entity arrived at frame time `now_ns`: it takes over the
    /// autopilot loops it conflicts with (module docs) and is in force from this frame.
    /// Returns the loops it took over.
    pub fn pilot_input(&mut self, p: &PilotInput, now_ns: i64) -> Modes {
        let engines = self.sim.model.propulsion.engine_count().min(MAX_ENGINES);
        let taken = overridden_modes(
            self.autopilot.modes,
            &self.inceptors_before(now_ns),
            p,
            engines,
        );
        if taken.any() {
            self.autopilot.release(taken);
            tracing::info!(
                entity = %self.identity.marking.as_str(),
                heading = taken.heading,
                altitude = taken.altitude,
                vertical_speed = taken.vertical_speed,
                airspeed = taken.airspeed,
                "pilot input takes over from the autopilot"
            );
        }
        let lim = &self.sim.model.controls;
        let trim = &self.autopilot.trim;
        let half = |l: &crate::aircraft::Limit| 0.5 * (l.max - l.min);
        let mut c = self.manual;
        // Stick aft (+) is nose up: trailing edge up (negative elevator).
        c.elevator_rad = trim.elevator_rad - f64::from(p.stick_pitch_norm) * half(&lim.elevator);
        // Stick right (+) rolls right: right aileron up (negative aileron).
        c.aileron_rad = trim.aileron_rad - f64::from(p.stick_roll_norm) * half(&lim.aileron);
        // Right pedal (+) yaws right: rudder trailing edge right (negative).
        c.rudder_rad = trim.rudder_rad - f64::from(p.pedals_norm) * half(&lim.rudder);
        c.flap_rad = lim.flap.min + f64::from(p.flaps_norm) * (lim.flap.max - lim.flap.min);
        // Nose-up trim (+) is tab/stabilator trailing edge up (negative).
        c.pitch_trim_rad = -f64::from(p.pitch_trim_norm) * half(&lim.pitch_trim);
        for i in 0..MAX_ENGINES {
            c.throttle[i] = f64::from(p.throttle_norm[i]);
        }
        c.gear = if p.gear_down { 1.0 } else { 0.0 };
        c.brakes = [f64::from(p.brake_left_norm), f64::from(p.brake_right_norm)];
        // The pedals also steer the nose wheel (right pedal: right).
        c.steering = f64::from(p.pedals_norm);
        self.manual = c;
        self.pilot = Some((p.clone(), now_ns));
        taken
    }

    /// An autopilot command for this entity.
    pub fn autopilot_command(&mut self, c: &AutopilotCommand) {
        let was = self.autopilot.modes;
        let ap = &mut self.autopilot;
        ap.modes = Modes {
            heading: c.heading_engaged,
            altitude: c.altitude_engaged,
            vertical_speed: c.vertical_speed_engaged,
            airspeed: c.airspeed_engaged,
        };
        if c.heading_engaged {
            ap.targets.heading_rad = f64::from(c.heading_true_rad);
        }
        if c.altitude_engaged {
            ap.targets.alt_msl_m = c.alt_msl_m;
        }
        if c.vertical_speed_engaged {
            ap.targets.vs_mps = f64::from(c.vertical_speed_mps);
        }
        if c.airspeed_engaged {
            let v = f64::from(c.airspeed_mps);
            ap.targets.tas_mps = if c.airspeed_kind == AutopilotCommand::AIRSPEED_CAS {
                // Hold the true airspeed that gives this CAS here and now.
                let e = &self.last_eval;
                let cas_here = calibrated_airspeed(e.mach, e.air.air.pressure_pa);
                if cas_here > 1.0 {
                    e.tas_mps * v / cas_here
                } else {
                    v
                }
            } else {
                v
            };
        }
        if !was.any() && ap.modes.any() {
            // The loops' operating point stays the trim solution: the pilot's present
            // stick and throttle positions are not a trim (a rolled-in aileron taken
            // as "trim" would hold a bank the integrators cannot take out).
            ap.reset();
        }
    }

    /// An atmosphere sample for this entity (or for all) arrived at frame time `now_ns`.
    pub fn atmosphere_sample(&mut self, s: &AtmosphereSample, now_ns: i64) {
        // A sample addressed to this entity wins over a global one.
        let specific = s.entity_id == self.identity.entity_id;
        if let Some((old, _)) = &self.atmosphere
            && old.entity_id == self.identity.entity_id
            && !specific
        {
            return;
        }
        self.atmosphere = Some((s.clone(), now_ns));
    }

    /// Puts a new airborne entity into the air mass of `s` (its atmosphere sample at the
    /// start): the sample is applied and its steady wind added to the velocity over the
    /// ground, so the aircraft keeps the airspeed it was trimmed for (the trim is made
    /// in still air) instead of meeting the wind as a step gust. An entity on its gear
    /// only takes the sample.
    pub fn start_in_air_mass(&mut self, s: &AtmosphereSample, now_ns: i64) {
        self.atmosphere_sample(s, now_ns);
        if self.last_eval.on_ground() {
            return;
        }
        let w = &s.wind_ned_mps;
        let wind_ned_mps = nalgebra::Vector3::new(w.x as f64, w.y as f64, w.z as f64);
        if !wind_ned_mps.iter().all(|c| c.is_finite()) {
            return;
        }
        let e = &self.last_eval;
        self.sim.state.body.v_ecef_mps += e.c_ecef_to_ned.transpose() * wind_ned_mps;
        self.last_eval = self.sim.evaluate();
    }

    /// Freezes (StopFreeze) or resumes (StartResume) the entity.
    pub fn set_frozen(&mut self, frozen: bool) {
        self.appearance.is_frozen = frozen;
    }

    /// Advances the entity over one frame of `frame_dt_s` ending at frame time
    /// `now_ns`: input hold, atmosphere freshness, autopilot, control limits, physics
    /// steps. A frozen entity does not move.
    pub fn advance(&mut self, frame_dt_s: f64, now_ns: i64) -> Result<FrameEvents, StepError> {
        let mut ev = FrameEvents::default();
        // Atmosphere: external while fresh.
        let fresh = self
            .atmosphere
            .as_ref()
            .filter(|(_, t)| (now_ns - t) as f64 * 1e-9 <= self.config.atmosphere_timeout_s)
            .map(|(s, _)| s);
        let alt_m = self.last_eval.pos.alt_m;
        let builtin = &self.sim.environment.builtin.atmosphere;
        let external = fresh.map(|s| {
            let temperature_k = f64::from(s.temperature_k);
            let air = AirState {
                temperature_k,
                pressure_pa: f64::from(s.pressure_pa),
                density_kgm3: f64::from(s.density_kgpm3),
                speed_of_sound_mps: f64::from(s.speed_of_sound_mps),
                // The sample carries no viscosity: Sutherland's law at its temperature.
                viscosity_pas: sutherland_viscosity_pas(temperature_k),
            };
            let wind_ned_mps = Vector3::new(
                f64::from(s.wind_ned_mps.x),
                f64::from(s.wind_ned_mps.y),
                f64::from(s.wind_ned_mps.z),
            );
            ExternalAir::new(air, wind_ned_mps, alt_m, builtin)
        });
        if external.is_some() != self.sim.environment.external.is_some() {
            ev.atmosphere_source_changed = true;
            if external.is_some() {
                tracing::info!(entity = %self.identity.marking.as_str(), "using the atmosphere federate's samples");
            } else {
                tracing::warn!(
                    entity = %self.identity.marking.as_str(),
                    "no atmosphere sample fresher than {} s: falling back to the built-in US 1976 atmosphere, calm air",
                    self.config.atmosphere_timeout_s
                );
            }
        }
        self.sim.environment.external = external;
        let severity = fresh.and_then(|s| turbulence_severity(s.turbulence_severity));
        if severity != self.sim.turbulence.as_ref().map(|d| d.severity()) {
            let id = &self.identity.entity_id;
            let seed = (u64::from(id.site) << 32)
                | (u64::from(id.application) << 16)
                | u64::from(id.entity);
            self.sim.set_turbulence(severity, seed);
            tracing::info!(entity = %self.identity.marking.as_str(), ?severity, "turbulence");
        }
        // Input hold: a silent controller lets go of the stick and pedals.
        if let Some((_, t)) = &self.pilot
            && (now_ns - t) as f64 * 1e-9 > self.config.input_hold_s
        {
            self.pilot = None;
            ev.input_timed_out = true;
            let trim = &self.autopilot.trim;
            self.manual.elevator_rad = trim.elevator_rad;
            self.manual.aileron_rad = trim.aileron_rad;
            self.manual.rudder_rad = trim.rudder_rad;
            self.manual.steering = 0.0;
            tracing::info!(
                entity = %self.identity.marking.as_str(),
                "no pilot input for {} s: stick and pedals released to neutral",
                self.config.input_hold_s
            );
        }
        if self.appearance.is_frozen {
            return Ok(ev);
        }
        let steps = (frame_dt_s / self.config.dt_s).round().max(1.0) as usize;
        let lim = self.sim.model.controls;
        for _ in 0..steps {
            let m = measurements(&self.sim, &self.sim.kinematics());
            let command = if self.autopilot.modes.any() {
                self.autopilot.update(&m, &self.manual, self.config.dt_s)
            } else {
                self.manual
            };
            self.sim.controls = lim.follow(&self.sim.controls, &command, self.config.dt_s);
            self.sim.step()?;
        }
        self.last_eval = self.sim.evaluate();
        Ok(ev)
    }

    /// The evaluation of the current state.
    pub fn evaluation(&self) -> &Evaluation {
        &self.last_eval
    }

    /// The kinematics of the current state at simulation time `sim_time_ns`.
    pub fn kinematics(&self, sim_time_ns: i64) -> EntityKinematics {
        EntityKinematics::from_rigid_body(
            sim_time_ns,
            &self.sim.state.body,
            &self.last_eval.derivative.body.d_v_ecef_mps2,
            &self.sim.config.earth,
        )
    }

    /// The `/fom/aircraft` record of the current state.
    pub fn aircraft(&self, sim_time_ns: i64) -> Aircraft {
        aircraft_record(
            &self.identity,
            &self.appearance,
            &self.kinematics(sim_time_ns),
        )
    }

    /// Whether the publishing policy wants this record sent now; call
    /// [`Self::mark_published`] after a successful write.
    pub fn should_publish(&mut self, record: &Aircraft, sim_time_ns: i64) -> Option<PublishReason> {
        self.publisher.decide(record, sim_time_ns)
    }

    /// Records a successful write.
    pub fn mark_published(&mut self, record: Aircraft, sim_time_ns: i64) {
        self.publisher.published(record, sim_time_ns);
        self.published += 1;
    }

    /// The `/fom/flight_data` record of the current state.
    pub fn flight_data(&self, sim_time_ns: i64) -> FlightData {
        let e = &self.last_eval;
        let s = &self.sim.state.body;
        let lim = &self.sim.model.controls;
        let c = &self.sim.controls;
        let mut engines = [EngineOutput::default(); MAX_ENGINES];
        let n = self.sim.model.propulsion.engine_count().min(MAX_ENGINES);
        match &self.sim.model.propulsion {
            crate::aircraft::Propulsion::Piston(_) => {
                for (w, o) in engines.iter_mut().zip(&e.engines).take(n) {
                    w.thrust_n = o.thrust_n;
                    w.rpm = o.omega_radps * 60.0 / std::f64::consts::TAU;
                }
            }
            _ if n > 0 => engines[0].thrust_n = e.f_prop_body_n.x,
            _ => {}
        }
        let flap_span = lim.flap.max - lim.flap.min;
        flight_data_record(&FlightDataInputs {
            entity_id: self.identity.entity_id,
            sim_time_ns,
            position: e.geodetic(),
            euler_ned_to_body: e.euler_ned_to_body(),
            v_ned_mps: e.v_ned_mps(s),
            tas_mps: e.tas_mps,
            cas_mps: calibrated_airspeed(e.mach, e.air.air.pressure_pa),
            alpha_rad: e.alpha_rad,
            beta_rad: e.beta_rad,
            mach: e.mach,
            qbar_pa: e.qbar_pa,
            load_factor_g: e.nz_g(self.sim.model.mass.mass_kg),
            on_ground: e.on_ground(),
            gear_position_norm: c.gear,
            flaps_position_norm: if flap_span > 0.0 {
                (c.flap_rad - lim.flap.min) / flap_span
            } else {
                0.0
            },
            engine_count: n,
            engines,
            surfaces: SurfaceDeflections {
                elevator_rad: c.elevator_rad,
                // aileron = (right - left)/2, trailing edge down positive.
                aileron_left_rad: -c.aileron_rad,
                aileron_right_rad: c.aileron_rad,
                rudder_rad: c.rudder_rad,
                flaps_rad: c.flap_rad,
            },
        })
    }
}

//! The event engine (pure, deterministic): fires the launch config's events and runs
//! route and formation guidance, turning both into [`ScriptAction`]s each frame.
//!
//! # A tick
//! [`ScriptEngine::tick`]`(t_s, observations)` — `t_s` is the **exercise time** since
//! start, which keeps running while entities are frozen (so a `resume` can be
//! scheduled); `observations` are what the aircraft are doing now. In order:
//!
//! 1. **Guidance**: every present, airborne aircraft under route or formation guidance
//!    gets its targets ([`super::route`], [`super::formation`]); waypoints passed are
//!    recorded. A new autopilot command is sent when the targets moved by more than a
//!    dead band (0.1° heading, 0.5 m altitude, 0.1 m/s speed) and
//!    [`ScriptSettings::command_period_s`] (0.1 s) has passed since the last one, or at
//!    once when a mode changes.
//! 2. **Events**: every event not yet fired whose trigger holds fires, in file order;
//!    this repeats until none fires, so `after` chains with no delay fire in the same
//!    tick whatever their order. **Every event fires once.** Conditions are levels, not
//!    edges: a condition already true at start fires at the first tick. An aircraft
//!    with no observation (not yet added, removed) satisfies no condition.
//! 3. **Pilot inputs** being held are re-sent every
//!    [`ScriptSettings::pilot_input_period_s`] (0.1 s; the aircraft keeps an input for
//!    2 s only, then lets go of the stick and pedals) until their `duration` has passed.
//!    Re-sending a held input takes no autopilot loop over: only moving an inceptor does
//!    ([`crate::federate::entity::overridden_modes`]).
//!
//! The actions of one tick come out in that order, so the runner applies them in the
//! order given (an event's autopilot command after the guidance's).
//!
//! Actions for an aircraft that is not in the exercise (not yet added, or removed)
//! are still returned; the runner drops what it cannot deliver. An aircraft added by
//! `add_aircraft` starts with its own `autopilot` and `route`, like those at start.
//!
//! # Guidance ownership
//! Route (`fly_route`, or the aircraft's `route`) and formation guidance own the
//! heading, altitude and airspeed of their aircraft and engage those three modes. An
//! `autopilot` event ends the guidance of its aircraft; `fly_route` and `formation`
//! replace each other. A closed route (hold) never ends; an open one ends at its last
//! waypoint, leaving the autopilot on the last leg's course, altitude and speed.
//! Guidance is not run while the aircraft is on the ground.
//!
//! # On the wire ([`ScriptAction::to_wire`])
//! | action | interaction | notes |
//! |---|---|---|
//! | autopilot, route/formation guidance | `AutopilotCommand` (`/fom/autopilot`) | the whole autopilot state: every mode's engaged flag and target |
//! | pilot_input | `PilotInput` (`/fom/pilot_input`) | every inceptor, re-sent while held |
//! | freeze | `StopFreeze` (`/fom/stop_freeze`) | reason Recess; reflect values, keep the clock running, keep publishing (`is_frozen`); receiver = the aircraft or all (0xFFFF) |
//! | resume | `StartResume` (`/fom/start_resume`) | at once (`real_world_time_ns` 0) |
//! | add_aircraft | `CreateEntity` (`/fom/create_entity`) | receiver = the new entity's application (site, application, 0); entity type platform/air (the runner may fill it from the model) |
//! | remove_aircraft | `RemoveEntity` (`/fom/remove_entity`) | |
//! | engine_failure, engine_restore | [`EngineFailureCommand`] | **extension**, see below |
//! | wind, turbulence | — | environment: [`ScriptAction::apply_to_atmosphere`] changes the atmosphere federate's config, whose `/fom/atmosphere` samples carry it |
//!
//! `sequence_number` of autopilot commands and pilot inputs is the `request_id` the
//! runner passes (one counter for everything it sends), and `sim_time_ns` stamps them.
//!
//! ## Engine failure: an extension
//! The object model has no interaction that fails an engine. A `PilotInput` with the
//! engine's throttle at 0 is not one: the engine keeps running at idle with its
//! propeller governing (no windmilling drag, no feathering), and the next pilot input,
//! or the autopilot's airspeed hold (which sets every throttle), opens it again.
//! So it is a direct action: [`EngineFailureCommand`] (target, engine index, failed,
//! feather) is what the runner applies to the entity's propulsion (`running = false`,
//! `feather`), in process. It is laid out like the object model's other commands so
//! that it can become a topic `/fom/engine_failure` (keyed by `target`, reliable,
//! transient-local like `/fom/autopilot`) and an external controller could send it;
//! until then it does not leave the runner.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::AircraftObservation;
use super::config::{
    Action, AircraftSpec, AutopilotChange, EventSpec, ExerciseSpec, PilotInputChange, StartSpec,
    Trigger,
};
use super::formation::{FormationGains, FormationKeeper, StationError};
use super::route::{Route, RouteFollower, RouteGains, RouteProgress};
use crate::environment::wind::WindField;
use crate::federation::atmosphere::{AtmosphereConfig, TurbulenceBand, TurbulenceSeverity};
use crate::federation::wire::{
    AutopilotCommand, CreateEntity, EntityIdentifier, EntityType, MAX_ENGINES, PilotInput,
    RemoveEntity, StartResume, StopFreeze,
};
use crate::math::wrap_pi;

/// Settings of the engine and its guidance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScriptSettings {
    /// Route guidance.
    pub route: RouteGains,
    /// Formation guidance.
    pub formation: FormationGains,
    /// Shortest time between two guidance commands to one aircraft, s.
    pub command_period_s: f64,
    /// Heading change that warrants a new guidance command, rad.
    pub heading_deadband_rad: f64,
    /// Altitude change that warrants a new guidance command, m.
    pub alt_deadband_m: f64,
    /// Airspeed change that warrants a new guidance command, m/s.
    pub speed_deadband_mps: f64,
    /// How often a held pilot input is re-sent, s.
    pub pilot_input_period_s: f64,
}

impl Default for ScriptSettings {
    fn default() -> Self {
        Self {
            route: RouteGains::default(),
            formation: FormationGains::default(),
            command_period_s: 0.1,
            heading_deadband_rad: 0.1f64.to_radians(),
            alt_deadband_m: 0.5,
            speed_deadband_mps: 0.1,
            pilot_input_period_s: 0.1,
        }
    }
}

/// An aircraft's autopilot as the engine last commanded it: `None` = mode released.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct AutopilotTargets {
    /// Heading hold: true heading, rad.
    pub heading_rad: Option<f64>,
    /// Altitude hold: m MSL.
    pub alt_msl_m: Option<f64>,
    /// Airspeed hold: m/s.
    pub airspeed_mps: Option<f64>,
    /// `airspeed_mps` is calibrated airspeed (else true).
    pub airspeed_is_cas: bool,
    /// Vertical speed hold: m/s, + up.
    pub vertical_speed_mps: Option<f64>,
}

impl AutopilotTargets {
    /// The state an aircraft starts with: heading, altitude and airspeed held at the
    /// start values when its `autopilot` is on (what the entity engages by itself).
    pub fn at_start(spec: &AircraftSpec) -> Self {
        match (&spec.start, spec.autopilot) {
            (
                StartSpec::Airborne {
                    position,
                    heading_rad,
                    tas_mps,
                },
                true,
            ) => Self {
                heading_rad: Some(*heading_rad),
                alt_msl_m: Some(position.alt_m),
                airspeed_mps: Some(*tas_mps),
                airspeed_is_cas: false,
                vertical_speed_mps: None,
            },
            _ => Self::default(),
        }
    }

    /// Applies an `autopilot` event.
    pub fn apply(&mut self, c: &AutopilotChange) {
        if c.off {
            *self = Self::default();
            return;
        }
        if let Some(h) = c.heading_rad {
            self.heading_rad = Some(h);
        }
        match (c.alt_msl_m, c.vertical_speed_mps) {
            (Some(a), Some(v)) => {
                self.alt_msl_m = Some(a);
                self.vertical_speed_mps = Some(v);
            }
            (Some(a), None) => {
                self.alt_msl_m = Some(a);
                self.vertical_speed_mps = None;
            }
            (None, Some(v)) => {
                self.alt_msl_m = None;
                self.vertical_speed_mps = Some(v);
            }
            (None, None) => {}
        }
        if let Some(s) = c.airspeed_mps {
            self.airspeed_mps = Some(s);
            self.airspeed_is_cas = c.airspeed_is_cas;
        }
    }

    /// Whether `other` differs by more than the dead bands (or in its modes).
    fn differs(&self, other: &Self, s: &ScriptSettings) -> bool {
        fn d(a: Option<f64>, b: Option<f64>, band: f64, angle: bool) -> bool {
            match (a, b) {
                (Some(x), Some(y)) => {
                    let e = if angle { wrap_pi(x - y) } else { x - y };
                    e.abs() > band
                }
                (None, None) => false,
                _ => true,
            }
        }
        d(
            self.heading_rad,
            other.heading_rad,
            s.heading_deadband_rad,
            true,
        ) || d(self.alt_msl_m, other.alt_msl_m, s.alt_deadband_m, false)
            || d(
                self.airspeed_mps,
                other.airspeed_mps,
                s.speed_deadband_mps,
                false,
            )
            || d(
                self.vertical_speed_mps,
                other.vertical_speed_mps,
                s.speed_deadband_mps,
                false,
            )
            || self.airspeed_is_cas != other.airspeed_is_cas
    }

    /// The `AutopilotCommand` for `target`.
    pub fn to_wire(
        &self,
        target: EntityIdentifier,
        sequence_number: u32,
        sim_time_ns: i64,
    ) -> AutopilotCommand {
        AutopilotCommand {
            target,
            sim_time_ns,
            sequence_number,
            heading_engaged: self.heading_rad.is_some(),
            heading_true_rad: self.heading_rad.map_or(0.0, heading_f32),
            altitude_engaged: self.alt_msl_m.is_some(),
            alt_msl_m: self.alt_msl_m.unwrap_or(0.0),
            airspeed_engaged: self.airspeed_mps.is_some(),
            airspeed_kind: if self.airspeed_is_cas {
                AutopilotCommand::AIRSPEED_CAS
            } else {
                AutopilotCommand::AIRSPEED_TAS
            },
            airspeed_mps: self.airspeed_mps.unwrap_or(0.0) as f32,
            vertical_speed_engaged: self.vertical_speed_mps.is_some(),
            vertical_speed_mps: self.vertical_speed_mps.unwrap_or(0.0) as f32,
        }
    }
}

/// A heading in [0, 2π) as `f32` (rounding never gives 2π).
fn heading_f32(h: f64) -> f32 {
    let v = crate::math::wrap_two_pi(h) as f32;
    if v >= std::f32::consts::TAU { 0.0 } else { v }
}

/// Inceptor positions, normalised as on `/fom/pilot_input`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Inceptors {
    /// Stick roll, [-1, 1], + right.
    pub stick_roll: f64,
    /// Stick pitch, [-1, 1], + aft.
    pub stick_pitch: f64,
    /// Pedals, [-1, 1], + right.
    pub pedals: f64,
    /// Throttle per engine, [0, 1].
    pub throttle: [f64; MAX_ENGINES],
    /// Flap lever, [0, 1].
    pub flaps: f64,
    /// Gear lever down.
    pub gear_down: bool,
    /// Left brake, [0, 1].
    pub brake_left: f64,
    /// Right brake, [0, 1].
    pub brake_right: f64,
    /// Pitch trim, [-1, 1], + nose up.
    pub pitch_trim: f64,
}

impl Default for Inceptors {
    /// Before any scripted input: centred, throttles closed, flaps up, gear down,
    /// brakes off, trim neutral.
    fn default() -> Self {
        Self {
            stick_roll: 0.0,
            stick_pitch: 0.0,
            pedals: 0.0,
            throttle: [0.0; MAX_ENGINES],
            flaps: 0.0,
            gear_down: true,
            brake_left: 0.0,
            brake_right: 0.0,
            pitch_trim: 0.0,
        }
    }
}

impl Inceptors {
    /// Applies a `pilot_input` event (fields it leaves out keep their value).
    pub fn apply(&mut self, c: &PilotInputChange) {
        let set = |v: &mut f64, x: Option<f64>| {
            if let Some(x) = x {
                *v = x;
            }
        };
        set(&mut self.stick_roll, c.stick_roll);
        set(&mut self.stick_pitch, c.stick_pitch);
        set(&mut self.pedals, c.pedals);
        for (t, x) in self.throttle.iter_mut().zip(c.throttle) {
            set(t, x);
        }
        set(&mut self.flaps, c.flaps);
        if let Some(g) = c.gear_down {
            self.gear_down = g;
        }
        set(&mut self.brake_left, c.brake_left);
        set(&mut self.brake_right, c.brake_right);
        set(&mut self.pitch_trim, c.pitch_trim);
    }

    /// The `PilotInput` for `target`.
    pub fn to_wire(
        &self,
        target: EntityIdentifier,
        sequence_number: u32,
        sim_time_ns: i64,
    ) -> PilotInput {
        PilotInput {
            target,
            sim_time_ns,
            sequence_number,
            stick_roll_norm: self.stick_roll as f32,
            stick_pitch_norm: self.stick_pitch as f32,
            pedals_norm: self.pedals as f32,
            throttle_norm: self.throttle.map(|t| t as f32),
            flaps_norm: self.flaps as f32,
            gear_down: self.gear_down,
            brake_left_norm: self.brake_left as f32,
            brake_right_norm: self.brake_right as f32,
            pitch_trim_norm: self.pitch_trim as f32,
        }
    }
}

/// Fails or restores an engine: **extension**, not (yet) in the object model (see the
/// module docs). Laid out for a future keyed topic `/fom/engine_failure`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EngineFailureCommand {
    /// The aircraft (instance key).
    pub target: EntityIdentifier,
    /// Simulation time the command was issued, ns.
    pub sim_time_ns: i64,
    /// Incremented by the sender with every command.
    pub sequence_number: u32,
    /// The engine, from 0 (left to right).
    pub engine_index: u8,
    /// True: the engine fails (stops producing power); false: it is restored.
    pub failed: bool,
    /// Feather the failed engine's propeller.
    pub feather: bool,
}

/// What an action becomes on the wire.
#[derive(Debug, Clone, PartialEq)]
pub enum WireInteraction {
    /// `/fom/autopilot`.
    Autopilot(AutopilotCommand),
    /// `/fom/pilot_input`.
    PilotInput(PilotInput),
    /// `/fom/stop_freeze`.
    StopFreeze(StopFreeze),
    /// `/fom/start_resume`.
    StartResume(StartResume),
    /// `/fom/create_entity`.
    CreateEntity(CreateEntity),
    /// `/fom/remove_entity`.
    RemoveEntity(RemoveEntity),
    /// Extension: applied by the runner to the entity (no topic yet).
    EngineFailure(EngineFailureCommand),
}

/// Something the runner must do now.
#[derive(Debug, Clone, PartialEq)]
pub enum ScriptAction {
    /// Send the autopilot state (event or guidance).
    Autopilot {
        /// The aircraft.
        target: EntityIdentifier,
        /// Every mode and target.
        targets: AutopilotTargets,
    },
    /// Send the inceptors.
    PilotInput {
        /// The aircraft.
        target: EntityIdentifier,
        /// The inceptors.
        inceptors: Inceptors,
    },
    /// Fail an engine (extension).
    EngineFailure {
        /// The aircraft.
        target: EntityIdentifier,
        /// Engine index, from 0.
        engine: usize,
        /// Feather its propeller.
        feather: bool,
    },
    /// Restore an engine (extension).
    EngineRestore {
        /// The aircraft.
        target: EntityIdentifier,
        /// Engine index, from 0.
        engine: usize,
    },
    /// Replace the atmosphere's wind.
    Wind {
        /// The new wind field.
        wind: WindField,
    },
    /// Replace the atmosphere's turbulence bands by one band.
    Turbulence {
        /// Severity (none: no turbulence anywhere).
        severity: TurbulenceSeverity,
        /// Lower edge, m MSL.
        bottom_m: f64,
        /// Upper edge, m MSL.
        top_m: f64,
    },
    /// Freeze an entity, or every one ([`EntityIdentifier::ALL`]).
    Freeze {
        /// Receiver.
        target: EntityIdentifier,
    },
    /// Resume an entity, or every one ([`EntityIdentifier::ALL`]).
    Resume {
        /// Receiver.
        target: EntityIdentifier,
    },
    /// Create an aircraft.
    AddAircraft(Box<AircraftSpec>),
    /// Remove an aircraft.
    RemoveAircraft {
        /// The aircraft.
        target: EntityIdentifier,
    },
}

impl ScriptAction {
    /// The aircraft the action is for (`None`: the environment, or every entity).
    pub fn target(&self) -> Option<EntityIdentifier> {
        match self {
            Self::Autopilot { target, .. }
            | Self::PilotInput { target, .. }
            | Self::EngineFailure { target, .. }
            | Self::EngineRestore { target, .. }
            | Self::RemoveAircraft { target } => Some(*target),
            Self::Freeze { target } | Self::Resume { target } => {
                (*target != EntityIdentifier::ALL).then_some(*target)
            }
            Self::AddAircraft(a) => Some(a.entity_id),
            Self::Wind { .. } | Self::Turbulence { .. } => None,
        }
    }

    /// The interaction to send for this action, from the exercise manager `origin`
    /// (a simulation address: site, application, entity or 0), with `request_id`
    /// (SIMAN request id, or sequence number of commands and inputs) at simulation
    /// time `sim_time_ns`. `None` for environment changes ([`Self::apply_to_atmosphere`]).
    pub fn to_wire(
        &self,
        origin: EntityIdentifier,
        request_id: u32,
        sim_time_ns: i64,
    ) -> Option<WireInteraction> {
        Some(match self {
            Self::Autopilot { target, targets } => {
                WireInteraction::Autopilot(targets.to_wire(*target, request_id, sim_time_ns))
            }
            Self::PilotInput { target, inceptors } => {
                WireInteraction::PilotInput(inceptors.to_wire(*target, request_id, sim_time_ns))
            }
            Self::EngineFailure {
                target,
                engine,
                feather,
            } => WireInteraction::EngineFailure(EngineFailureCommand {
                target: *target,
                sim_time_ns,
                sequence_number: request_id,
                engine_index: *engine as u8,
                failed: true,
                feather: *feather,
            }),
            Self::EngineRestore { target, engine } => {
                WireInteraction::EngineFailure(EngineFailureCommand {
                    target: *target,
                    sim_time_ns,
                    sequence_number: request_id,
                    engine_index: *engine as u8,
                    failed: false,
                    feather: false,
                })
            }
            Self::Freeze { target } => WireInteraction::StopFreeze(StopFreeze {
                originating_entity: origin,
                receiving_entity: *target,
                request_id,
                real_world_time_ns: 0,
                reason: StopFreeze::REASON_RECESS,
                reflect_values: true,
                run_internal_simulation_clock: true,
                update_attributes: true,
            }),
            Self::Resume { target } => WireInteraction::StartResume(StartResume {
                originating_entity: origin,
                receiving_entity: *target,
                request_id,
                real_world_time_ns: 0,
                sim_time_ns,
            }),
            Self::AddAircraft(a) => {
                let p = a.start.position();
                WireInteraction::CreateEntity(CreateEntity {
                    originating_entity: origin,
                    receiving_entity: EntityIdentifier::new(
                        a.entity_id.site,
                        a.entity_id.application,
                        0,
                    ),
                    request_id,
                    new_entity_id: a.entity_id,
                    entity_type: EntityType {
                        kind: EntityType::KIND_PLATFORM,
                        domain: EntityType::DOMAIN_AIR,
                        ..Default::default()
                    },
                    marking: a.marking.clone(),
                    force_id: a.force_id,
                    model: a.model.name.clone(),
                    latitude_deg: p.lat_rad.to_degrees(),
                    longitude_deg: p.lon_rad.to_degrees(),
                    alt_msl_m: p.alt_m,
                    heading_true_rad: heading_f32(a.start.heading_rad()),
                    tas_mps: a.start.tas_mps() as f32,
                })
            }
            Self::RemoveAircraft { target } => WireInteraction::RemoveEntity(RemoveEntity {
                originating_entity: origin,
                receiving_entity: *target,
                request_id,
            }),
            Self::Wind { .. } | Self::Turbulence { .. } => return None,
        })
    }

    /// Applies an environment change to the atmosphere federate's configuration;
    /// `false` (and no change) for every other action.
    pub fn apply_to_atmosphere(&self, cfg: &mut AtmosphereConfig) -> bool {
        match self {
            Self::Wind { wind } => {
                cfg.wind = wind.clone();
                true
            }
            Self::Turbulence {
                severity,
                bottom_m,
                top_m,
            } => {
                cfg.turbulence_bands = if *severity == TurbulenceSeverity::None {
                    Vec::new()
                } else {
                    vec![TurbulenceBand {
                        bottom_m: *bottom_m,
                        top_m: *top_m,
                        severity: *severity,
                    }]
                };
                true
            }
            _ => false,
        }
    }
}

/// An event that fired.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FiredEvent {
    /// Its index in the launch config.
    pub index: usize,
    /// Its name.
    pub name: Option<String>,
    /// Its description.
    pub description: Option<String>,
    /// Its action keyword (`autopilot`, ...).
    pub action: &'static str,
    /// The marking of the aircraft it acted on.
    pub aircraft: Option<String>,
    /// Exercise time it fired at, s.
    pub t_s: f64,
}

/// A waypoint an aircraft passed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaypointPass {
    /// Exercise time, s.
    pub t_s: f64,
    /// The aircraft.
    pub aircraft: EntityIdentifier,
    /// Its marking.
    pub marking: String,
    /// The route's index.
    pub route: usize,
    /// The route's name.
    pub route_name: String,
    /// The waypoint's index.
    pub waypoint: usize,
    /// The waypoint's name.
    pub waypoint_name: String,
}

/// What the scripts did, for the exercise summary (JSON with serde).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScriptSummary {
    /// Events that fired, in firing order.
    pub fired: Vec<FiredEvent>,
    /// Events that did not fire: (index, name, line).
    pub not_fired: Vec<(usize, Option<String>, usize)>,
    /// Every waypoint passed.
    pub waypoint_passes: Vec<WaypointPass>,
    /// Route progress of every aircraft under route guidance: (marking, route, progress).
    pub routes: Vec<(String, String, RouteProgress)>,
    /// Station error of every wingman: (marking, lead marking, last error).
    pub formations: Vec<(String, String, StationError)>,
}

#[derive(Debug, Clone)]
enum Guidance {
    None,
    Route {
        route: usize,
        follower: Option<Box<RouteFollower>>,
    },
    Formation {
        lead: EntityIdentifier,
        keeper: Box<FormationKeeper>,
    },
}

#[derive(Debug, Clone)]
struct Craft {
    marking: String,
    present: bool,
    autopilot: AutopilotTargets,
    guidance: Guidance,
    inceptors: Inceptors,
    /// A held pilot input: (until, last sent).
    pilot: Option<(Option<f64>, f64)>,
    /// When the last guidance command went out.
    last_command_s: Option<f64>,
    /// The route guidance's last distance from the path, m (+ right).
    path_error_m: Option<f64>,
}

impl Craft {
    fn new(a: &AircraftSpec, present: bool) -> Self {
        Self {
            marking: a.marking.as_str().to_string(),
            present,
            autopilot: AutopilotTargets::at_start(a),
            guidance: match a.route {
                Some(route) => Guidance::Route {
                    route,
                    follower: None,
                },
                None => Guidance::None,
            },
            inceptors: Inceptors::default(),
            pilot: None,
            last_command_s: None,
            path_error_m: None,
        }
    }
}

/// The event engine and guidance of one exercise (see the module docs).
#[derive(Debug, Clone)]
pub struct ScriptEngine {
    settings: ScriptSettings,
    routes: Vec<Route>,
    events: Vec<EventSpec>,
    fired_at: Vec<Option<f64>>,
    fired: Vec<FiredEvent>,
    passes: Vec<WaypointPass>,
    craft: BTreeMap<EntityIdentifier, Craft>,
    last_t_s: Option<f64>,
}

impl ScriptEngine {
    /// The engine for `spec`, with the default settings.
    pub fn new(spec: &ExerciseSpec) -> Self {
        Self::with_settings(spec, ScriptSettings::default())
    }

    /// The engine for `spec`.
    pub fn with_settings(spec: &ExerciseSpec, settings: ScriptSettings) -> Self {
        let mut craft = BTreeMap::new();
        for a in &spec.aircraft {
            craft.insert(a.entity_id, Craft::new(a, true));
        }
        for a in spec.all_aircraft().skip(spec.aircraft.len()) {
            craft.insert(a.entity_id, Craft::new(a, false));
        }
        Self {
            settings,
            routes: spec.routes.clone(),
            events: spec.events.clone(),
            fired_at: vec![None; spec.events.len()],
            fired: Vec::new(),
            passes: Vec::new(),
            craft,
            last_t_s: None,
        }
    }

    /// Events fired so far, in firing order.
    pub fn fired(&self) -> &[FiredEvent] {
        &self.fired
    }

    /// When event `index` fired.
    pub fn fired_at(&self, index: usize) -> Option<f64> {
        self.fired_at.get(index).copied().flatten()
    }

    /// Waypoints passed so far.
    pub fn waypoint_passes(&self) -> &[WaypointPass] {
        &self.passes
    }

    /// The autopilot state last commanded to `id`.
    pub fn autopilot_targets(&self, id: &EntityIdentifier) -> Option<AutopilotTargets> {
        self.craft.get(id).map(|c| c.autopilot)
    }

    /// The progress of `id` along its route, while it flies one.
    pub fn route_progress(&self, id: &EntityIdentifier) -> Option<RouteProgress> {
        match &self.craft.get(id)?.guidance {
            Guidance::Route {
                follower: Some(f), ..
            } => Some(f.progress()),
            _ => None,
        }
    }

    /// The route guidance's distance of `id` from its path (legs and turn fillets), m,
    /// + right, at the last tick; `None` when it does not fly a route.
    pub fn path_error_m(&self, id: &EntityIdentifier) -> Option<f64> {
        let c = self.craft.get(id)?;
        match &c.guidance {
            Guidance::Route {
                follower: Some(_), ..
            } => c.path_error_m,
            _ => None,
        }
    }

    /// The station error of `id`, while it keeps station.
    pub fn station_error(&self, id: &EntityIdentifier) -> Option<StationError> {
        match &self.craft.get(id)?.guidance {
            Guidance::Formation { keeper, .. } => keeper.last_error(),
            _ => None,
        }
    }

    /// Whether `id` is in the exercise now (at start or added, and not removed).
    pub fn is_present(&self, id: &EntityIdentifier) -> bool {
        self.craft.get(id).is_some_and(|c| c.present)
    }

    /// What the scripts did so far.
    pub fn summary(&self) -> ScriptSummary {
        let marking = |id: &EntityIdentifier| {
            self.craft
                .get(id)
                .map_or_else(|| id.to_string(), |c| c.marking.clone())
        };
        let mut routes = Vec::new();
        let mut formations = Vec::new();
        for c in self.craft.values() {
            match &c.guidance {
                Guidance::Route {
                    route,
                    follower: Some(f),
                } => routes.push((
                    c.marking.clone(),
                    self.routes[*route].name.clone(),
                    f.progress(),
                )),
                Guidance::Formation { lead, keeper } => {
                    if let Some(e) = keeper.last_error() {
                        formations.push((c.marking.clone(), marking(lead), e));
                    }
                }
                _ => {}
            }
        }
        ScriptSummary {
            fired: self.fired.clone(),
            not_fired: self
                .events
                .iter()
                .enumerate()
                .filter(|(i, _)| self.fired_at[*i].is_none())
                .map(|(i, e)| (i, e.name.clone(), e.line))
                .collect(),
            waypoint_passes: self.passes.clone(),
            routes,
            formations,
        }
    }

    /// One frame at exercise time `t_s` (see the module docs). `observations` holds
    /// the aircraft present now (others are ignored).
    pub fn tick(&mut self, t_s: f64, observations: &[AircraftObservation]) -> Vec<ScriptAction> {
        let dt_s = self.last_t_s.map_or(0.0, |t0| (t_s - t0).max(0.0));
        self.last_t_s = Some(t_s);
        let obs: BTreeMap<EntityIdentifier, &AircraftObservation> =
            observations.iter().map(|o| (o.entity_id, o)).collect();
        let mut out = Vec::new();
        self.guidance(t_s, dt_s, &obs, &mut out);
        self.events(t_s, &obs, &mut out);
        let period = self.settings.pilot_input_period_s;
        for (id, c) in self.craft.iter_mut() {
            let Some((until, last)) = c.pilot else {
                continue;
            };
            if !c.present || until.is_some_and(|u| t_s >= u) {
                c.pilot = None;
                continue;
            }
            if t_s - last >= period - 1e-9 {
                out.push(ScriptAction::PilotInput {
                    target: *id,
                    inceptors: c.inceptors,
                });
                c.pilot = Some((until, t_s));
            }
        }
        out
    }

    fn guidance(
        &mut self,
        t_s: f64,
        dt_s: f64,
        obs: &BTreeMap<EntityIdentifier, &AircraftObservation>,
        out: &mut Vec<ScriptAction>,
    ) {
        let s = self.settings;
        for (id, c) in self.craft.iter_mut() {
            if !c.present {
                continue;
            }
            let Some(o) = obs.get(id) else { continue };
            if o.on_ground {
                continue;
            }
            let want = match &mut c.guidance {
                Guidance::None => continue,
                Guidance::Route { route, follower } => {
                    let f = follower.get_or_insert_with(|| {
                        let tas = match (c.autopilot.airspeed_mps, c.autopilot.airspeed_is_cas) {
                            (Some(v), false) => v,
                            _ => o.tas_mps,
                        };
                        Box::new(RouteFollower::new(
                            self.routes[*route].clone(),
                            s.route,
                            c.autopilot.alt_msl_m.unwrap_or(o.position.alt_m),
                            tas,
                        ))
                    });
                    let g = f.update(o, dt_s);
                    c.path_error_m = Some(g.path_error_m);
                    for w in g.passed {
                        let r = f.route();
                        self.passes.push(WaypointPass {
                            t_s,
                            aircraft: *id,
                            marking: c.marking.clone(),
                            route: *route,
                            route_name: r.name.clone(),
                            waypoint: w,
                            waypoint_name: r.waypoints[w].name.clone(),
                        });
                    }
                    (g.heading_rad, g.alt_msl_m, g.tas_mps)
                }
                Guidance::Formation { lead, keeper } => {
                    let Some(l) = obs.get(lead) else { continue };
                    let g = keeper.update(l, o, dt_s);
                    (g.heading_rad, g.alt_msl_m, g.tas_mps)
                }
            };
            let targets = AutopilotTargets {
                heading_rad: Some(want.0),
                alt_msl_m: Some(want.1),
                airspeed_mps: Some(want.2),
                airspeed_is_cas: false,
                vertical_speed_mps: None,
            };
            let due = c
                .last_command_s
                .is_none_or(|t0| t_s - t0 >= s.command_period_s - 1e-9);
            let modes_change = {
                let a = &c.autopilot;
                a.heading_rad.is_none()
                    || a.alt_msl_m.is_none()
                    || a.airspeed_mps.is_none()
                    || a.vertical_speed_mps.is_some()
                    || a.airspeed_is_cas
            };
            if modes_change || (due && targets.differs(&c.autopilot, &s)) {
                c.autopilot = targets;
                c.last_command_s = Some(t_s);
                out.push(ScriptAction::Autopilot {
                    target: *id,
                    targets,
                });
            }
        }
    }

    fn holds(
        &self,
        t: &Trigger,
        t_s: f64,
        obs: &BTreeMap<EntityIdentifier, &AircraftObservation>,
    ) -> bool {
        let seen = |a: &EntityIdentifier| {
            self.craft
                .get(a)
                .filter(|c| c.present)
                .and_then(|_| obs.get(a).copied())
        };
        match t {
            Trigger::At { t_s: at } => t_s >= *at,
            Trigger::After { event, delay_s } => {
                self.fired_at[*event].is_some_and(|tf| t_s >= tf + delay_s)
            }
            Trigger::PassesWaypoint {
                aircraft,
                route,
                waypoint,
            } => self
                .passes
                .iter()
                .any(|p| p.aircraft == *aircraft && p.route == *route && p.waypoint == *waypoint),
            Trigger::AltitudeBelow {
                aircraft,
                alt_msl_m,
            } => seen(aircraft).is_some_and(|o| o.position.alt_m < *alt_msl_m),
            Trigger::AltitudeAbove {
                aircraft,
                alt_msl_m,
            } => seen(aircraft).is_some_and(|o| o.position.alt_m > *alt_msl_m),
            Trigger::SpeedAbove { aircraft, tas_mps } => {
                seen(aircraft).is_some_and(|o| o.tas_mps > *tas_mps)
            }
            Trigger::SpeedBelow { aircraft, tas_mps } => {
                seen(aircraft).is_some_and(|o| o.tas_mps < *tas_mps)
            }
        }
    }

    fn events(
        &mut self,
        t_s: f64,
        obs: &BTreeMap<EntityIdentifier, &AircraftObservation>,
        out: &mut Vec<ScriptAction>,
    ) {
        loop {
            let mut any = false;
            for i in 0..self.events.len() {
                if self.fired_at[i].is_some() || !self.holds(&self.events[i].trigger, t_s, obs) {
                    continue;
                }
                any = true;
                self.fired_at[i] = Some(t_s);
                let action = self.events[i].action.clone();
                let aircraft = self.act(&action, t_s, out);
                let e = &self.events[i];
                self.fired.push(FiredEvent {
                    index: i,
                    name: e.name.clone(),
                    description: e.description.clone(),
                    action: action.keyword(),
                    aircraft: aircraft
                        .and_then(|id| self.craft.get(&id).map(|c| c.marking.clone())),
                    t_s,
                });
            }
            if !any {
                break;
            }
        }
    }

    /// Carries out an event's action; returns the aircraft it acted on.
    fn act(
        &mut self,
        action: &Action,
        t_s: f64,
        out: &mut Vec<ScriptAction>,
    ) -> Option<EntityIdentifier> {
        match action {
            Action::Autopilot { aircraft, change } => {
                let c = self.craft.get_mut(aircraft)?;
                c.guidance = Guidance::None;
                c.autopilot.apply(change);
                c.last_command_s = Some(t_s);
                out.push(ScriptAction::Autopilot {
                    target: *aircraft,
                    targets: c.autopilot,
                });
                Some(*aircraft)
            }
            Action::FlyRoute { aircraft, route } => {
                let c = self.craft.get_mut(aircraft)?;
                c.guidance = Guidance::Route {
                    route: *route,
                    follower: None,
                };
                Some(*aircraft)
            }
            Action::Formation {
                wingman,
                lead,
                offset,
            } => {
                let formation = self.settings.formation;
                let c = self.craft.get_mut(wingman)?;
                c.guidance = Guidance::Formation {
                    lead: *lead,
                    keeper: Box::new(FormationKeeper::new(*offset, formation)),
                };
                Some(*wingman)
            }
            Action::PilotInput {
                aircraft,
                change,
                duration_s,
            } => {
                let c = self.craft.get_mut(aircraft)?;
                c.inceptors.apply(change);
                c.pilot = Some((duration_s.map(|d| t_s + d), t_s));
                out.push(ScriptAction::PilotInput {
                    target: *aircraft,
                    inceptors: c.inceptors,
                });
                Some(*aircraft)
            }
            Action::EngineFailure {
                aircraft,
                engine,
                feather,
            } => {
                out.push(ScriptAction::EngineFailure {
                    target: *aircraft,
                    engine: *engine,
                    feather: *feather,
                });
                Some(*aircraft)
            }
            Action::EngineRestore { aircraft, engine } => {
                out.push(ScriptAction::EngineRestore {
                    target: *aircraft,
                    engine: *engine,
                });
                Some(*aircraft)
            }
            Action::Wind { wind } => {
                out.push(ScriptAction::Wind { wind: wind.clone() });
                None
            }
            Action::Turbulence {
                severity,
                bottom_m,
                top_m,
            } => {
                out.push(ScriptAction::Turbulence {
                    severity: *severity,
                    bottom_m: *bottom_m,
                    top_m: *top_m,
                });
                None
            }
            Action::Freeze { aircraft } => {
                out.push(ScriptAction::Freeze {
                    target: aircraft.unwrap_or(EntityIdentifier::ALL),
                });
                *aircraft
            }
            Action::Resume { aircraft } => {
                out.push(ScriptAction::Resume {
                    target: aircraft.unwrap_or(EntityIdentifier::ALL),
                });
                *aircraft
            }
            Action::AddAircraft(a) => {
                self.craft.insert(a.entity_id, Craft::new(a, true));
                out.push(ScriptAction::AddAircraft(a.clone()));
                Some(a.entity_id)
            }
            Action::RemoveAircraft { aircraft } => {
                let c = self.craft.get_mut(aircraft)?;
                c.present = false;
                c.guidance = Guidance::None;
                c.pilot = None;
                out.push(ScriptAction::RemoveAircraft { target: *aircraft });
                Some(*aircraft)
            }
        }
    }
}

#[cfg(test)]
mod tests;

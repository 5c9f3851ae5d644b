//! Launch configs: the exercise file (TOML) → a checked [`ExerciseSpec`] in SI units.
//!
//! Read one with [`LaunchConfig::from_file`]. Every unknown key is an error, and every
//! error names the file, the line and the field (`racetrack.toml:42: aircraft[3].model:
//! unknown model ...`). The examples in `launch-configs/` document every field.
//!
//! # Units
//! The project's one rule, as in vehicle files and the atmosphere config: **every
//! dimensional number is a table with its unit**, `alt = { value = 5000, unit = "ft" }`,
//! converted to SI here. Units: lengths `m ft km nmi`, speeds `m/s kt km/h ft/s ft/min`,
//! angles `deg rad` (latitudes, longitudes, headings, courses), times `s min h`, frame
//! rate `Hz`. Plain numbers are dimensionless: normalised inceptor positions (stick
//! −1..1, throttle 0..1, ...), engine numbers, the DDS domain.
//!
//! # Schema
//! ```toml
//! format = "aerofed-exercise-1"           # required, first
//!
//! [federation]
//! name = "two-ship"                       # exercise name (summary, logs)
//! domain = 0                              # DDS domain 0..=232 (absent: ROS_DOMAIN_ID, else 0)
//! dds_networks = ["eth1"]                 # networks DDS uses: interface names or addresses (absent: all; --dds-network overrides)
//! rate = { value = 60, unit = "Hz" }      # frame rate (absent: 60 Hz)
//! duration = { value = 5, unit = "min" }  # how long the exercise runs (absent: until stopped)
//! start_time = 2025-06-01T09:00:00Z       # UTC of t = 0, a TOML offset date-time
//!                                         # (absent: the wall clock at start)
//! origin = { lat = { value = 47.26, unit = "deg" }, lon = { value = 11.35, unit = "deg" },
//!            alt = { value = 581, unit = "m" } }   # exercise origin (the map frame of ROS mirrors)
//! ros2_keyless = false                    # true: the aircraft also publish and obey the keyless
//!                                         # /fom_keyless/* mirrors for ROS 2 Humble nodes
//!                                         # (crate::federation::keyless; absent: false)
//!
//! [atmosphere]                            # the atmosphere federate's config, inline
//! # ... every field of launch-configs/atmosphere-example.toml ...
//! # or by path, relative to this file:   path = "atmosphere-example.toml"
//! # (absent: standard day, calm)
//!
//! [[runway]]                              # named runways (optional)
//! name = "LOWI 26"
//! lat = {...}  lon = {...}                # threshold
//! heading = { value = 262, unit = "deg" } # true
//! elevation = { value = 1900, unit = "ft" }
//!
//! [[route]]                               # named routes
//! name = "ROUTE1"
//! closed = false                          # true: after the last waypoint, back to the first
//! waypoints = [                           # at least 1 (closed: 3); 50 m apart at least
//!   { name = "A", lat = {...}, lon = {...}, alt = {...}, speed = {...} },
//!   { name = "B", lat = {...}, lon = {...} },    # alt, speed optional: keep the targets
//! ]
//!
//! [[hold]]                                # racetrack holds (each also a closed route)
//! name = "HOLD_N"
//! fix = { lat = {...}, lon = {...} }
//! inbound_course = { value = 180, unit = "deg" }
//! leg = { value = 1, unit = "min" }       # a time at `speed`, or a length (m, nmi)
//! turn = "right"                          # or "left"
//! speed = { value = 120, unit = "kt" }    # sets the turn radius (standard rate)
//! alt = { value = 5000, unit = "ft" }     # optional: absent keeps the aircraft's altitude
//!
//! [[aircraft]]
//! marking = "LEAD"                        # DIS marking, 1..=11 printable ASCII, unique
//! entity_id = "1.1.1"                     # site.application.entity, each 1..=65534, unique
//! model = "p68b"                          # see "Models" below
//! force = "friendly"                      # friendly | opposing | neutral | other (default friendly)
//! autopilot = true                        # engage heading/altitude/speed hold at start
//!                                         # (default: true airborne, false on the ground)
//! route = "ROUTE1"                        # optional: fly this route (or hold) from the start
//! start = { lat = {...}, lon = {...}, alt = {...}, heading = {...}, speed = {...} }  # airborne
//! # or on the ground:  start = { runway = "LOWI 26" }
//! #                or  start = { lat = {...}, lon = {...}, heading = {...}, elevation = {...} }
//!
//! [[event]]                               # scripted events, see below
//! name = "turn"                           # optional, unique (for `after` and the summary)
//! description = "..."                     # optional, for the summary
//! aircraft = "LEAD"                       # the aircraft the action acts on (marking or id)
//! at = { value = 30, unit = "s" }         # exactly one trigger ...
//! autopilot = { heading = { value = 90, unit = "deg" } }   # ... and exactly one action
//! ```
//!
//! # Models
//! `model` is a **bare name** (letters, digits, `_`, `-`: `p68b`, `f16`), looked up as
//! `tables/<name>/aircraft.toml`, then `tables/<name>.toml`, in the `tables/` directory
//! of the repository: the first ancestor directory of the launch config that has a
//! `tables/` directory (so `launch-configs/x.toml` finds `tables/` beside it), else the
//! one the binary was built from; [`LaunchConfig::with_tables_dir`] overrides it.
//! Anything else (containing `/`, or ending in `.toml` or `.xml`) is a **path relative
//! to the launch config's directory**. The file must exist ("unknown model"); the
//! runner loads it. The name sent in `CreateEntity.model` is the bare name, or for a
//! path the directory name of an `aircraft.toml` (else the file stem); at most 32 bytes.
//!
//! # Events
//! Triggers (exactly one):
//! - `at = <time>`: exercise time since start (≥ 0);
//! - `after = { event = "<name>", delay = <time> }`: that long after another event fired
//!   (delay optional, 0);
//! - `when_passes = { aircraft = "X", route = "R", waypoint = "W" }`: when X, flying R,
//!   passes W (see [`super::route`]; `aircraft` defaults to the event's aircraft);
//! - `when_altitude_below` / `when_altitude_above = { aircraft = "X", alt = <length> }`;
//! - `when_speed_above` / `when_speed_below = { aircraft = "X", speed = <speed> }` (TAS).
//!
//! Actions (exactly one; `aircraft` = the event's aircraft):
//! - `autopilot = { heading?, altitude?, speed?, speed_type? = "tas"|"cas", vertical_speed?, off? }`:
//!   engages the modes given with those targets (others stay as they were; `altitude`
//!   without `vertical_speed` releases vertical-speed hold and vice versa; `off = true`
//!   releases every mode). Ends route or formation guidance of the aircraft.
//! - `fly_route = { route = "R" }`: direct to R's first waypoint, then along R.
//! - `formation = { lead = "L", right?, aft?, up? }`: the aircraft keeps station on L
//!   at that offset (lengths in L's heading frame; default 0).
//! - `pilot_input = { stick_roll?, stick_pitch?, pedals?, throttle? | throttles = [..]?,
//!   flaps?, gear? = "down"|"up", brakes? | brake_left?/brake_right?, pitch_trim?, duration? }`:
//!   sets the inceptors given (the others keep their last scripted value; before any:
//!   centred, throttles 0, flaps 0, gear down, brakes off, trim 0) and sends them until
//!   `duration` has passed (absent: until the aircraft's next `pilot_input`).
//! - `engine_failure = { engine = 1, feather? = false }`, `engine_restore = { engine = 1 }`:
//!   engine numbers from 1 (left to right).
//! - `wind = { from, speed }` (steady) or `wind = { layers = [{ altitude, from, speed }, ..] }`;
//! - `turbulence = { severity = "none"|"light"|"moderate"|"severe", from?, to? }` (a band,
//!   default every altitude);
//! - `freeze = {}`, `resume = {}`: the event's aircraft, or every entity without one;
//! - `add_aircraft = { <every field of [[aircraft]]> }`, `remove_aircraft = {}`.
//!
//! How they fire and what goes on the wire: [`super::script`].

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::formation::FormationOffset;
use super::route::{self, Route, RouteGains, TurnDirection, Waypoint};
use crate::earth::Geodetic;
use crate::environment::wind::{WindField, from_direction_ned};
use crate::federate::entity::InitialFlight;
use crate::federation::atmosphere::{AtmosphereConfig, RawConfig, TurbulenceSeverity, limits};
use crate::federation::wire::{Aircraft, EntityIdentifier, MAX_ENGINES, Marking, ModelName};
use crate::input::{FieldError, InputError, Quantity, SourceFile};
use crate::units::Dimension;

/// The format identifier every launch config starts with.
pub const FORMAT: &str = "aerofed-exercise-1";

/// Limits the launch config is checked against.
pub mod bounds {
    /// Waypoint, start and target altitudes, m MSL.
    pub const ALT_M: (f64, f64) = (-500.0, 20_000.0);
    /// Airspeeds (waypoints, starts, targets, holds), m/s.
    pub const SPEED_MPS: (f64, f64) = (1.0, 350.0);
    /// Vertical speed targets, m/s.
    pub const VERTICAL_SPEED_MPS: (f64, f64) = (-100.0, 100.0);
    /// Frame rate, Hz.
    pub const RATE_HZ: (f64, f64) = (1.0, 1000.0);
    /// DDS domain (ROS 2 allows 0..=232 with the default port mapping).
    pub const DOMAIN: (i64, i64) = (0, 232);
    /// Consecutive waypoints must be at least this far apart, m.
    pub const WAYPOINT_SPACING_M: f64 = 50.0;
    /// Formation offsets: right and aft, m.
    pub const FORMATION_HORIZONTAL_M: f64 = 5_000.0;
    /// Formation offset: up, m.
    pub const FORMATION_VERTICAL_M: f64 = 1_000.0;
    /// Hold legs, m.
    pub const HOLD_LEG_M: (f64, f64) = (500.0, 100_000.0);
}

// --- the checked spec ---------------------------------------------------------

/// A launch config, checked, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct ExerciseSpec {
    /// The launch config file.
    pub path: PathBuf,
    /// The federation.
    pub federation: FederationSpec,
    /// The atmosphere federate's configuration.
    pub atmosphere: AtmosphereConfig,
    /// Where [`Self::atmosphere`] came from.
    pub atmosphere_source: AtmosphereSource,
    /// Named runways.
    pub runways: Vec<RunwaySpec>,
    /// Routes: the `[[route]]`s, then one closed route per `[[hold]]` (same order).
    pub routes: Vec<Route>,
    /// The holds (their routes are in [`Self::routes`] under the same names).
    pub holds: Vec<HoldSpec>,
    /// The aircraft at start.
    pub aircraft: Vec<AircraftSpec>,
    /// The events, in file order.
    pub events: Vec<EventSpec>,
}

impl ExerciseSpec {
    /// The index of the route (or hold) named `name`.
    pub fn route_index(&self, name: &str) -> Option<usize> {
        self.routes.iter().position(|r| r.name == name)
    }

    /// Every aircraft the exercise may have: those at start, then those added by
    /// events (in event order).
    pub fn all_aircraft(&self) -> impl Iterator<Item = &AircraftSpec> {
        self.aircraft
            .iter()
            .chain(self.events.iter().filter_map(|e| match &e.action {
                Action::AddAircraft(a) => Some(a.as_ref()),
                _ => None,
            }))
    }

    /// The aircraft (at start or added) with `id`.
    pub fn aircraft_spec(&self, id: &EntityIdentifier) -> Option<&AircraftSpec> {
        self.all_aircraft().find(|a| a.entity_id == *id)
    }
}

/// The `[federation]` section.
#[derive(Debug, Clone, PartialEq)]
pub struct FederationSpec {
    /// Exercise name.
    pub name: String,
    /// DDS domain; `None`: `ROS_DOMAIN_ID`, else 0 (the runner decides).
    pub domain: Option<u16>,
    /// The networks DDS uses (interface addresses or names, as `--dds-network`);
    /// empty: every interface.
    pub dds_networks: Vec<String>,
    /// Frame rate, Hz.
    pub rate_hz: f64,
    /// Exercise length, s; `None`: until stopped.
    pub duration_s: Option<f64>,
    /// UTC of exercise time 0, ns since the Unix epoch; `None`: the wall clock at start.
    pub start_time_unix_ns: Option<i64>,
    /// Exercise origin (the ROS `map` frame, the atmosphere's global sample by default).
    pub origin: Geodetic,
    /// `ros2_keyless = true`: the aircraft federates also publish and obey the keyless
    /// `/fom_keyless/*` mirrors for ROS 2 Humble nodes ([`crate::federation::keyless`]).
    pub ros2_keyless: bool,
}

/// Where the atmosphere configuration came from.
#[derive(Debug, Clone, PartialEq)]
pub enum AtmosphereSource {
    /// No `[atmosphere]`: the standard day, calm.
    Standard,
    /// The `[atmosphere]` table of the launch config.
    Inline,
    /// `[atmosphere] path = ...`: this file.
    File(PathBuf),
}

/// A named runway.
#[derive(Debug, Clone, PartialEq)]
pub struct RunwaySpec {
    /// Its name.
    pub name: String,
    /// The threshold; `alt_m` is the elevation.
    pub threshold: Geodetic,
    /// True heading, rad.
    pub heading_rad: f64,
}

/// A `[[hold]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct HoldSpec {
    /// Its name (also its route's).
    pub name: String,
    /// The fix (altitude 0).
    pub fix: Geodetic,
    /// Inbound course, rad.
    pub inbound_course_rad: f64,
    /// Straight leg length, m.
    pub leg_m: f64,
    /// Turn direction.
    pub turn: TurnDirection,
    /// Altitude, m MSL (`None`: the aircraft's).
    pub alt_msl_m: Option<f64>,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Turn radius, m: [`route::turn_radius_m`] at [`route::planning_speed_mps`] (the
    /// hold speed plus the wind allowance), default gains.
    pub radius_m: f64,
}

/// Which aircraft model, and where its file is.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelRef {
    /// As written in the launch config.
    pub written: String,
    /// The name sent in `CreateEntity.model`.
    pub name: ModelName,
    /// The vehicle file (exists when the config was read).
    pub path: PathBuf,
}

/// Where an aircraft starts.
#[derive(Debug, Clone, PartialEq)]
pub enum StartSpec {
    /// In the air, trimmed straight and level.
    Airborne {
        /// Position (`alt_m` MSL).
        position: Geodetic,
        /// True heading, rad.
        heading_rad: f64,
        /// True airspeed, m/s.
        tas_mps: f64,
    },
    /// On the ground (at rest), on a runway or at a point.
    OnGround {
        /// The `[[runway]]`, if started on one.
        runway: Option<String>,
        /// Position; `alt_m` is the ground elevation.
        position: Geodetic,
        /// True heading, rad.
        heading_rad: f64,
    },
}

impl StartSpec {
    /// The position.
    pub fn position(&self) -> Geodetic {
        match self {
            Self::Airborne { position, .. } | Self::OnGround { position, .. } => *position,
        }
    }

    /// The true heading, rad.
    pub fn heading_rad(&self) -> f64 {
        match self {
            Self::Airborne { heading_rad, .. } | Self::OnGround { heading_rad, .. } => *heading_rad,
        }
    }

    /// The true airspeed, m/s (0 on the ground).
    pub fn tas_mps(&self) -> f64 {
        match self {
            Self::Airborne { tas_mps, .. } => *tas_mps,
            Self::OnGround { .. } => 0.0,
        }
    }
}

/// An aircraft of the exercise.
#[derive(Debug, Clone, PartialEq)]
pub struct AircraftSpec {
    /// DIS marking.
    pub marking: Marking,
    /// Entity identifier.
    pub entity_id: EntityIdentifier,
    /// The model.
    pub model: ModelRef,
    /// RPR ForceIdentifier (`Aircraft::FORCE_*`).
    pub force_id: u8,
    /// Where it starts.
    pub start: StartSpec,
    /// Engage the autopilot (heading, altitude, airspeed) at start.
    pub autopilot: bool,
    /// The route (index into [`ExerciseSpec::routes`]) to fly from the start.
    pub route: Option<usize>,
    /// Line of the aircraft's definition in the launch config (for messages).
    pub line: usize,
}

impl AircraftSpec {
    /// The entity's initial flight condition, for an airborne start.
    pub fn initial_flight(&self) -> Option<InitialFlight> {
        match &self.start {
            StartSpec::Airborne {
                position,
                heading_rad,
                tas_mps,
            } => Some(InitialFlight {
                position: *position,
                heading_rad: *heading_rad,
                tas_mps: *tas_mps,
                autopilot: self.autopilot,
            }),
            StartSpec::OnGround { .. } => None,
        }
    }
}

/// A scripted event.
#[derive(Debug, Clone, PartialEq)]
pub struct EventSpec {
    /// Its name.
    pub name: Option<String>,
    /// What it is for.
    pub description: Option<String>,
    /// When it fires.
    pub trigger: Trigger,
    /// What it does.
    pub action: Action,
    /// Line of its `[[event]]` in the launch config.
    pub line: usize,
}

/// When an event fires (see [`super::script`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Trigger {
    /// At exercise time `t_s`.
    At {
        /// Exercise time, s (≥ 0).
        t_s: f64,
    },
    /// `delay_s` after event `event` fired.
    After {
        /// Index of the event.
        event: usize,
        /// Delay, s (≥ 0).
        delay_s: f64,
    },
    /// When `aircraft`, flying `route`, passes `waypoint`.
    PassesWaypoint {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// Index into [`ExerciseSpec::routes`].
        route: usize,
        /// Index into the route's waypoints.
        waypoint: usize,
    },
    /// When `aircraft` is below `alt_msl_m`.
    AltitudeBelow {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// m MSL.
        alt_msl_m: f64,
    },
    /// When `aircraft` is above `alt_msl_m`.
    AltitudeAbove {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// m MSL.
        alt_msl_m: f64,
    },
    /// When `aircraft`'s true airspeed is above `tas_mps`.
    SpeedAbove {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// m/s.
        tas_mps: f64,
    },
    /// When `aircraft`'s true airspeed is below `tas_mps`.
    SpeedBelow {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// m/s.
        tas_mps: f64,
    },
}

/// A change of an aircraft's autopilot (see [`Action::Autopilot`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AutopilotChange {
    /// Hold this true heading, rad.
    pub heading_rad: Option<f64>,
    /// Hold this altitude, m MSL.
    pub alt_msl_m: Option<f64>,
    /// Hold this airspeed, m/s.
    pub airspeed_mps: Option<f64>,
    /// `airspeed_mps` is calibrated (else true) airspeed.
    pub airspeed_is_cas: bool,
    /// Hold this vertical speed, m/s (+ up).
    pub vertical_speed_mps: Option<f64>,
    /// Release every mode.
    pub off: bool,
}

/// A change of an aircraft's inceptors; `None` keeps the last value.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PilotInputChange {
    /// Stick roll, [-1, 1], + right.
    pub stick_roll: Option<f64>,
    /// Stick pitch, [-1, 1], + aft (nose up).
    pub stick_pitch: Option<f64>,
    /// Pedals, [-1, 1], + right.
    pub pedals: Option<f64>,
    /// Throttle per engine, [0, 1].
    pub throttle: [Option<f64>; MAX_ENGINES],
    /// Flap lever, [0, 1].
    pub flaps: Option<f64>,
    /// Gear lever down.
    pub gear_down: Option<bool>,
    /// Left brake, [0, 1].
    pub brake_left: Option<f64>,
    /// Right brake, [0, 1].
    pub brake_right: Option<f64>,
    /// Pitch trim, [-1, 1], + nose up.
    pub pitch_trim: Option<f64>,
}

/// What an event does (see [`super::script`] for how each reaches the federation).
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Change the autopilot's modes and targets.
    Autopilot {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// The change.
        change: AutopilotChange,
    },
    /// Fly a route.
    FlyRoute {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// Index into [`ExerciseSpec::routes`].
        route: usize,
    },
    /// Set inceptors.
    PilotInput {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// The change.
        change: PilotInputChange,
        /// How long to hold them, s (`None`: until the next pilot input).
        duration_s: Option<f64>,
    },
    /// Fail an engine.
    EngineFailure {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// Engine index, from 0.
        engine: usize,
        /// Feather its propeller.
        feather: bool,
    },
    /// Restore a failed engine.
    EngineRestore {
        /// The aircraft.
        aircraft: EntityIdentifier,
        /// Engine index, from 0.
        engine: usize,
    },
    /// Replace the wind.
    Wind {
        /// The new wind.
        wind: WindField,
    },
    /// Replace the turbulence bands with one band.
    Turbulence {
        /// Severity.
        severity: TurbulenceSeverity,
        /// Lower edge, m MSL.
        bottom_m: f64,
        /// Upper edge, m MSL.
        top_m: f64,
    },
    /// Freeze one entity, or all.
    Freeze {
        /// The aircraft (`None`: every entity).
        aircraft: Option<EntityIdentifier>,
    },
    /// Resume one entity, or all.
    Resume {
        /// The aircraft (`None`: every entity).
        aircraft: Option<EntityIdentifier>,
    },
    /// Add an aircraft.
    AddAircraft(Box<AircraftSpec>),
    /// Remove an aircraft.
    RemoveAircraft {
        /// The aircraft.
        aircraft: EntityIdentifier,
    },
    /// Keep station on a lead.
    Formation {
        /// The aircraft keeping station.
        wingman: EntityIdentifier,
        /// The lead.
        lead: EntityIdentifier,
        /// The station.
        offset: FormationOffset,
    },
}

impl Action {
    /// The keyword of the action in the file (`autopilot`, `fly_route`, ...).
    pub fn keyword(&self) -> &'static str {
        match self {
            Self::Autopilot { .. } => "autopilot",
            Self::FlyRoute { .. } => "fly_route",
            Self::PilotInput { .. } => "pilot_input",
            Self::EngineFailure { .. } => "engine_failure",
            Self::EngineRestore { .. } => "engine_restore",
            Self::Wind { .. } => "wind",
            Self::Turbulence { .. } => "turbulence",
            Self::Freeze { .. } => "freeze",
            Self::Resume { .. } => "resume",
            Self::AddAircraft(_) => "add_aircraft",
            Self::RemoveAircraft { .. } => "remove_aircraft",
            Self::Formation { .. } => "formation",
        }
    }
}

// --- the file, as written -----------------------------------------------------

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLaunch {
    format: Spanned<String>,
    federation: Spanned<RawFederation>,
    /// Checked in a second pass (inline: the atmosphere federate's schema; or `path`).
    atmosphere: Option<Spanned<toml::Table>>,
    #[serde(default)]
    runway: Vec<Spanned<RawRunway>>,
    #[serde(default)]
    route: Vec<Spanned<RawRoute>>,
    #[serde(default)]
    hold: Vec<Spanned<RawHold>>,
    #[serde(default)]
    aircraft: Vec<Spanned<RawAircraft>>,
    #[serde(default)]
    event: Vec<Spanned<RawEvent>>,
}

/// Second pass, inline atmosphere: every other key is ignored here.
#[derive(Debug, Deserialize)]
struct InlineAtmosphere {
    atmosphere: RawConfig,
}

/// Second pass, atmosphere by path.
#[derive(Debug, Deserialize)]
struct AtmospherePathOnly {
    atmosphere: AtmospherePath,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AtmospherePath {
    path: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFederation {
    name: Spanned<String>,
    domain: Option<Spanned<i64>>,
    dds_networks: Option<Vec<Spanned<String>>>,
    rate: Option<Spanned<Quantity>>,
    duration: Option<Spanned<Quantity>>,
    start_time: Option<Spanned<toml::value::Datetime>>,
    origin: Spanned<RawPosition>,
    ros2_keyless: Option<Spanned<toml::Value>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPosition {
    lat: Spanned<Quantity>,
    lon: Spanned<Quantity>,
    alt: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLatLon {
    lat: Spanned<Quantity>,
    lon: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRunway {
    name: Spanned<String>,
    lat: Spanned<Quantity>,
    lon: Spanned<Quantity>,
    heading: Spanned<Quantity>,
    elevation: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoute {
    name: Spanned<String>,
    #[serde(default)]
    closed: bool,
    waypoints: Spanned<Vec<Spanned<RawWaypoint>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWaypoint {
    name: Spanned<String>,
    lat: Spanned<Quantity>,
    lon: Spanned<Quantity>,
    alt: Option<Spanned<Quantity>>,
    speed: Option<Spanned<Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHold {
    name: Spanned<String>,
    fix: Spanned<RawLatLon>,
    inbound_course: Spanned<Quantity>,
    leg: Spanned<Quantity>,
    turn: Spanned<String>,
    speed: Spanned<Quantity>,
    alt: Option<Spanned<Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAircraft {
    marking: Spanned<String>,
    entity_id: Spanned<String>,
    model: Spanned<String>,
    force: Option<Spanned<String>>,
    autopilot: Option<Spanned<bool>>,
    route: Option<Spanned<String>>,
    start: Spanned<RawStart>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawStart {
    lat: Option<Spanned<Quantity>>,
    lon: Option<Spanned<Quantity>>,
    alt: Option<Spanned<Quantity>>,
    heading: Option<Spanned<Quantity>>,
    speed: Option<Spanned<Quantity>>,
    elevation: Option<Spanned<Quantity>>,
    runway: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEvent {
    name: Option<Spanned<String>>,
    description: Option<String>,
    aircraft: Option<Spanned<String>>,
    // triggers
    at: Option<Spanned<Quantity>>,
    after: Option<Spanned<RawAfter>>,
    when_passes: Option<Spanned<RawPasses>>,
    when_altitude_below: Option<Spanned<RawAltitudeCondition>>,
    when_altitude_above: Option<Spanned<RawAltitudeCondition>>,
    when_speed_above: Option<Spanned<RawSpeedCondition>>,
    when_speed_below: Option<Spanned<RawSpeedCondition>>,
    // actions
    autopilot: Option<Spanned<RawAutopilot>>,
    fly_route: Option<Spanned<RawFlyRoute>>,
    formation: Option<Spanned<RawFormation>>,
    pilot_input: Option<Spanned<RawPilotInput>>,
    engine_failure: Option<Spanned<RawEngineFailure>>,
    engine_restore: Option<Spanned<RawEngine>>,
    wind: Option<Spanned<RawWind>>,
    turbulence: Option<Spanned<RawTurbulence>>,
    freeze: Option<Spanned<RawNothing>>,
    resume: Option<Spanned<RawNothing>>,
    add_aircraft: Option<Spanned<RawAircraft>>,
    remove_aircraft: Option<Spanned<RawNothing>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawNothing {}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAfter {
    event: Spanned<String>,
    delay: Option<Spanned<Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPasses {
    aircraft: Option<Spanned<String>>,
    route: Spanned<String>,
    waypoint: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAltitudeCondition {
    aircraft: Option<Spanned<String>>,
    alt: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpeedCondition {
    aircraft: Option<Spanned<String>>,
    speed: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAutopilot {
    heading: Option<Spanned<Quantity>>,
    altitude: Option<Spanned<Quantity>>,
    speed: Option<Spanned<Quantity>>,
    speed_type: Option<Spanned<String>>,
    vertical_speed: Option<Spanned<Quantity>>,
    off: Option<Spanned<bool>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFlyRoute {
    route: Spanned<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFormation {
    lead: Spanned<String>,
    right: Option<Spanned<Quantity>>,
    aft: Option<Spanned<Quantity>>,
    up: Option<Spanned<Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPilotInput {
    stick_roll: Option<Spanned<f64>>,
    stick_pitch: Option<Spanned<f64>>,
    pedals: Option<Spanned<f64>>,
    throttle: Option<Spanned<f64>>,
    throttles: Option<Spanned<Vec<f64>>>,
    flaps: Option<Spanned<f64>>,
    gear: Option<Spanned<String>>,
    brakes: Option<Spanned<f64>>,
    brake_left: Option<Spanned<f64>>,
    brake_right: Option<Spanned<f64>>,
    pitch_trim: Option<Spanned<f64>>,
    duration: Option<Spanned<Quantity>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEngineFailure {
    engine: Spanned<i64>,
    #[serde(default)]
    feather: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEngine {
    engine: Spanned<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWind {
    from: Option<Spanned<Quantity>>,
    speed: Option<Spanned<Quantity>>,
    layers: Option<Spanned<Vec<RawWindLayer>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWindLayer {
    altitude: Spanned<Quantity>,
    from: Spanned<Quantity>,
    speed: Spanned<Quantity>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTurbulence {
    severity: Spanned<String>,
    from: Option<Spanned<Quantity>>,
    to: Option<Spanned<Quantity>>,
}

// --- reading ------------------------------------------------------------------

/// Reads launch configs (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct LaunchConfig {
    /// The `tables/` directory bare model names are looked up in (`None`: found from
    /// the launch config's location, see the module docs).
    pub tables_dir: Option<PathBuf>,
}

impl LaunchConfig {
    /// A reader that looks bare model names up in `dir`.
    pub fn with_tables_dir(dir: impl Into<PathBuf>) -> Self {
        Self {
            tables_dir: Some(dir.into()),
        }
    }

    /// Reads and checks a launch config file.
    pub fn from_file(path: &Path) -> Result<ExerciseSpec, InputError> {
        Self::default().load_file(path)
    }

    /// Parses and checks a launch config held in memory (its path locates the files
    /// it refers to).
    pub fn from_source(src: &SourceFile) -> Result<ExerciseSpec, InputError> {
        Self::default().load_source(src)
    }

    /// Reads and checks a launch config file.
    pub fn load_file(&self, path: &Path) -> Result<ExerciseSpec, InputError> {
        self.load_source(&SourceFile::read(path)?)
    }

    /// Parses and checks a launch config held in memory.
    pub fn load_source(&self, src: &SourceFile) -> Result<ExerciseSpec, InputError> {
        let raw: RawLaunch = src.parse_toml()?;
        let dir = src.path.parent().map(Path::to_path_buf).unwrap_or_default();
        let tables = self
            .tables_dir
            .clone()
            .unwrap_or_else(|| find_tables_dir(&dir));
        let mut p = Parser {
            src,
            dir,
            tables,
            ids: BTreeMap::new(),
            markings: BTreeMap::new(),
        };
        p.launch(raw)
    }
}

/// The `tables/` directory for a launch config in `dir`: the first ancestor with one,
/// else the one beside this crate's manifest.
fn find_tables_dir(dir: &Path) -> PathBuf {
    let abs = if dir.is_absolute() {
        dir.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(dir)
    };
    abs.ancestors()
        .map(|a| a.join("tables"))
        .find(|t| t.is_dir())
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tables"))
}

struct Parser<'a> {
    src: &'a SourceFile,
    dir: PathBuf,
    tables: PathBuf,
    /// Entity id -> marking, of every aircraft seen.
    ids: BTreeMap<EntityIdentifier, String>,
    /// Marking -> entity id.
    markings: BTreeMap<String, EntityIdentifier>,
}

type R<T> = Result<T, FieldError>;

impl Parser<'_> {
    fn err<T>(&self, v: &Spanned<T>, field: &str, problem: impl Into<String>) -> FieldError {
        self.src.error_at(v, field, problem)
    }

    fn si(&self, q: &Spanned<Quantity>, field: &str, dim: Dimension) -> R<f64> {
        self.src.si(q, field, dim)
    }

    fn ranged(
        &self,
        q: &Spanned<Quantity>,
        field: &str,
        dim: Dimension,
        (min, max): (f64, f64),
        unit: &str,
    ) -> R<f64> {
        let v = self.si(q, field, dim)?;
        if (min..=max).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(
                q,
                field,
                format!("{v} {unit} is outside [{min}, {max}] {unit}"),
            ))
        }
    }

    fn angle_deg(&self, q: &Spanned<Quantity>, field: &str, (min, max): (f64, f64)) -> R<f64> {
        let v = self.si(q, field, Dimension::Angle)?;
        let d = v.to_degrees();
        if (min..=max).contains(&d) {
            Ok(v)
        } else {
            Err(self.err(q, field, format!("{d} deg is outside [{min}, {max}] deg")))
        }
    }

    fn lat(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        self.angle_deg(q, field, (-90.0, 90.0))
    }

    fn lon(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        self.angle_deg(q, field, (-180.0, 180.0))
    }

    fn heading(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        Ok(crate::math::wrap_two_pi(self.angle_deg(
            q,
            field,
            (0.0, 360.0),
        )?))
    }

    fn alt(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        self.ranged(q, field, Dimension::Length, bounds::ALT_M, "m")
    }

    fn speed(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        self.ranged(q, field, Dimension::Speed, bounds::SPEED_MPS, "m/s")
    }

    fn time(&self, q: &Spanned<Quantity>, field: &str) -> R<f64> {
        let v = self.si(q, field, Dimension::Time)?;
        if v < 0.0 {
            return Err(self.err(q, field, format!("{v} s is negative")));
        }
        Ok(v)
    }

    fn name(&self, s: &Spanned<String>, field: &str) -> R<String> {
        let v = s.get_ref().trim();
        if v.is_empty() {
            return Err(self.err(s, field, "empty"));
        }
        Ok(v.to_string())
    }

    fn launch(&mut self, raw: RawLaunch) -> Result<ExerciseSpec, InputError> {
        if raw.format.get_ref() != FORMAT {
            return Err(self
                .err(
                    &raw.format,
                    "format",
                    format!("expected \"{FORMAT}\", found \"{}\"", raw.format.get_ref()),
                )
                .into());
        }
        let federation = self.federation(&raw.federation)?;
        let (atmosphere, atmosphere_source) = self.atmosphere(&raw.atmosphere)?;
        let runways = self.runways(&raw.runway)?;
        let mut routes = Vec::new();
        for (i, r) in raw.route.iter().enumerate() {
            let route = self.route(r, i)?;
            if routes.iter().any(|x: &Route| x.name == route.name) {
                return Err(self
                    .err(
                        &r.get_ref().name,
                        &format!("route[{i}].name"),
                        format!("route `{}` is defined twice", route.name),
                    )
                    .into());
            }
            routes.push(route);
        }
        let mut holds = Vec::new();
        for (i, h) in raw.hold.iter().enumerate() {
            let hold = self.hold(h, i)?;
            if routes.iter().any(|x| x.name == hold.name) {
                return Err(self
                    .err(
                        &h.get_ref().name,
                        &format!("hold[{i}].name"),
                        format!("`{}` is already the name of a route or hold", hold.name),
                    )
                    .into());
            }
            routes.push(route::racetrack(
                &hold.name,
                &route::HoldPattern {
                    fix: hold.fix,
                    inbound_course_rad: hold.inbound_course_rad,
                    leg_m: hold.leg_m,
                    turn: hold.turn,
                    radius_m: hold.radius_m,
                    alt_msl_m: hold.alt_msl_m,
                    tas_mps: Some(hold.tas_mps),
                },
            ));
            holds.push(hold);
        }
        // Every aircraft's identity first (events may refer to aircraft added later).
        for (i, a) in raw.aircraft.iter().enumerate() {
            self.identity(a.get_ref(), &format!("aircraft[{i}]"))?;
        }
        for (i, e) in raw.event.iter().enumerate() {
            if let Some(a) = &e.get_ref().add_aircraft {
                self.identity(a.get_ref(), &format!("event[{i}].add_aircraft"))?;
            }
        }
        let mut aircraft = Vec::new();
        for (i, a) in raw.aircraft.iter().enumerate() {
            aircraft.push(self.aircraft(a, &format!("aircraft[{i}]"), &runways, &routes)?);
        }
        let names = self.event_names(&raw.event)?;
        let mut events = Vec::new();
        for (i, e) in raw.event.iter().enumerate() {
            events.push(self.event(e, i, &names, &runways, &routes)?);
        }
        self.check_after_cycles(&raw.event, &events)?;
        Ok(ExerciseSpec {
            path: self.src.path.clone(),
            federation,
            atmosphere,
            atmosphere_source,
            runways,
            routes,
            holds,
            aircraft,
            events,
        })
    }

    fn federation(&self, f: &Spanned<RawFederation>) -> R<FederationSpec> {
        let r = f.get_ref();
        let domain = match &r.domain {
            None => None,
            Some(d) => {
                let v = *d.get_ref();
                if !(bounds::DOMAIN.0..=bounds::DOMAIN.1).contains(&v) {
                    return Err(self.err(
                        d,
                        "federation.domain",
                        format!(
                            "{v} is outside [{}, {}]",
                            bounds::DOMAIN.0,
                            bounds::DOMAIN.1
                        ),
                    ));
                }
                Some(v as u16)
            }
        };
        let mut dds_networks = Vec::new();
        for n in r.dds_networks.iter().flatten() {
            let v = n.get_ref().trim();
            if v.is_empty() || v.contains(char::is_whitespace) {
                return Err(self.err(
                    n,
                    "federation.dds_networks",
                    format!("{v:?} is not an interface address or name"),
                ));
            }
            dds_networks.push(v.to_string());
        }
        let rate_hz = match &r.rate {
            None => 60.0,
            Some(q) => self.ranged(
                q,
                "federation.rate",
                Dimension::Frequency,
                bounds::RATE_HZ,
                "Hz",
            )?,
        };
        let duration_s = match &r.duration {
            None => None,
            Some(q) => {
                let v = self.time(q, "federation.duration")?;
                if v <= 0.0 {
                    return Err(self.err(q, "federation.duration", "must be positive"));
                }
                Some(v)
            }
        };
        let start_time_unix_ns = match &r.start_time {
            None => None,
            Some(t) => {
                Some(unix_ns(t.get_ref()).map_err(|p| self.err(t, "federation.start_time", p))?)
            }
        };
        let o = r.origin.get_ref();
        let origin = Geodetic {
            lat_rad: self.lat(&o.lat, "federation.origin.lat")?,
            lon_rad: self.lon(&o.lon, "federation.origin.lon")?,
            alt_m: self.alt(&o.alt, "federation.origin.alt")?,
        };
        let ros2_keyless = match &r.ros2_keyless {
            None => false,
            Some(v) => match v.get_ref() {
                toml::Value::Boolean(b) => *b,
                other => {
                    return Err(self.err(
                        v,
                        "federation.ros2_keyless",
                        format!("must be true or false, not {other}"),
                    ));
                }
            },
        };
        Ok(FederationSpec {
            name: self.name(&r.name, "federation.name")?,
            domain,
            dds_networks,
            rate_hz,
            duration_s,
            start_time_unix_ns,
            origin,
            ros2_keyless,
        })
    }

    fn atmosphere(
        &self,
        a: &Option<Spanned<toml::Table>>,
    ) -> Result<(AtmosphereConfig, AtmosphereSource), InputError> {
        let Some(a) = a else {
            return Ok((AtmosphereConfig::standard_day(), AtmosphereSource::Standard));
        };
        if a.get_ref().contains_key("path") {
            let p: AtmospherePathOnly = self.src.parse_toml()?;
            let path = &p.atmosphere.path;
            let file = self.dir.join(path.get_ref());
            if !file.is_file() {
                return Err(self
                    .err(
                        path,
                        "atmosphere.path",
                        format!("no such file: {}", file.display()),
                    )
                    .into());
            }
            let cfg = AtmosphereConfig::from_file(&file)?;
            return Ok((cfg, AtmosphereSource::File(file)));
        }
        let inline: InlineAtmosphere = self.src.parse_toml()?;
        let cfg = AtmosphereConfig::from_raw(self.src, inline.atmosphere).map_err(|mut e| {
            e.field = format!("atmosphere.{}", e.field);
            e
        })?;
        Ok((cfg, AtmosphereSource::Inline))
    }

    fn runways(&self, raw: &[Spanned<RawRunway>]) -> R<Vec<RunwaySpec>> {
        let mut out: Vec<RunwaySpec> = Vec::new();
        for (i, r) in raw.iter().enumerate() {
            let f = |x: &str| format!("runway[{i}].{x}");
            let v = r.get_ref();
            let name = self.name(&v.name, &f("name"))?;
            if out.iter().any(|x| x.name == name) {
                return Err(self.err(
                    &v.name,
                    &f("name"),
                    format!("runway `{name}` is defined twice"),
                ));
            }
            out.push(RunwaySpec {
                name,
                threshold: Geodetic {
                    lat_rad: self.lat(&v.lat, &f("lat"))?,
                    lon_rad: self.lon(&v.lon, &f("lon"))?,
                    alt_m: self.alt(&v.elevation, &f("elevation"))?,
                },
                heading_rad: self.heading(&v.heading, &f("heading"))?,
            });
        }
        Ok(out)
    }

    fn route(&self, r: &Spanned<RawRoute>, i: usize) -> R<Route> {
        let v = r.get_ref();
        let name = self.name(&v.name, &format!("route[{i}].name"))?;
        let wps = v.waypoints.get_ref();
        let min = if v.closed { 3 } else { 1 };
        if wps.len() < min {
            return Err(self.err(
                &v.waypoints,
                &format!("route[{i}].waypoints"),
                format!(
                    "{} waypoint(s): a{} route needs at least {min}",
                    wps.len(),
                    if v.closed { " closed" } else { "n open" }
                ),
            ));
        }
        let mut waypoints: Vec<Waypoint> = Vec::new();
        for (j, w) in wps.iter().enumerate() {
            let f = |x: &str| format!("route[{i}].waypoints[{j}].{x}");
            let wv = w.get_ref();
            let wname = self.name(&wv.name, &f("name"))?;
            if waypoints.iter().any(|x| x.name == wname) {
                return Err(self.err(
                    &wv.name,
                    &f("name"),
                    format!("waypoint `{wname}` appears twice in route `{name}`"),
                ));
            }
            let wp = Waypoint {
                name: wname,
                lat_rad: self.lat(&wv.lat, &f("lat"))?,
                lon_rad: self.lon(&wv.lon, &f("lon"))?,
                alt_msl_m: wv
                    .alt
                    .as_ref()
                    .map(|q| self.alt(q, &f("alt")))
                    .transpose()?,
                tas_mps: wv
                    .speed
                    .as_ref()
                    .map(|q| self.speed(q, &f("speed")))
                    .transpose()?,
            };
            if let Some(prev) = waypoints.last() {
                let d = route::distance_m(&prev.position(), &wp.position());
                if d < bounds::WAYPOINT_SPACING_M {
                    return Err(self.err(
                        w,
                        &format!("route[{i}].waypoints[{j}]"),
                        format!(
                            "{d:.1} m from `{}`: consecutive waypoints must be at least {} m apart",
                            prev.name,
                            bounds::WAYPOINT_SPACING_M
                        ),
                    ));
                }
            }
            waypoints.push(wp);
        }
        if v.closed {
            let d = route::distance_m(
                &waypoints[0].position(),
                &waypoints[waypoints.len() - 1].position(),
            );
            if d < bounds::WAYPOINT_SPACING_M {
                return Err(self.err(
                    &v.waypoints,
                    &format!("route[{i}].waypoints"),
                    format!("the last waypoint is {d:.1} m from the first: a closed route returns to its first waypoint by itself"),
                ));
            }
        }
        Ok(Route {
            name,
            waypoints,
            closed: v.closed,
        })
    }

    fn hold(&self, h: &Spanned<RawHold>, i: usize) -> R<HoldSpec> {
        let f = |x: &str| format!("hold[{i}].{x}");
        let v = h.get_ref();
        let tas_mps = self.speed(&v.speed, &f("speed"))?;
        let leg_m = {
            let q = v.leg.get_ref();
            let m = if crate::input::unit_factor(&q.unit, Dimension::Time).is_ok() {
                self.time(&v.leg, &f("leg"))? * tas_mps
            } else {
                self.si(&v.leg, &f("leg"), Dimension::Length)
                    .map_err(|mut e| {
                        e.problem = format!("{} (a hold leg is a time or a length)", e.problem);
                        e
                    })?
            };
            if !(bounds::HOLD_LEG_M.0..=bounds::HOLD_LEG_M.1).contains(&m) {
                return Err(self.err(
                    &v.leg,
                    &f("leg"),
                    format!(
                        "{m:.0} m is outside [{}, {}] m",
                        bounds::HOLD_LEG_M.0,
                        bounds::HOLD_LEG_M.1
                    ),
                ));
            }
            m
        };
        let turn = match v.turn.get_ref().as_str() {
            "right" => TurnDirection::Right,
            "left" => TurnDirection::Left,
            other => {
                return Err(self.err(
                    &v.turn,
                    &f("turn"),
                    format!("`{other}`: expected \"right\" or \"left\""),
                ));
            }
        };
        let fix = v.fix.get_ref();
        Ok(HoldSpec {
            name: self.name(&v.name, &f("name"))?,
            fix: Geodetic {
                lat_rad: self.lat(&fix.lat, &f("fix.lat"))?,
                lon_rad: self.lon(&fix.lon, &f("fix.lon"))?,
                alt_m: 0.0,
            },
            inbound_course_rad: self.heading(&v.inbound_course, &f("inbound_course"))?,
            leg_m,
            turn,
            alt_msl_m: v.alt.as_ref().map(|q| self.alt(q, &f("alt"))).transpose()?,
            tas_mps,
            radius_m: {
                let g = RouteGains::default();
                route::turn_radius_m(route::planning_speed_mps(tas_mps, 0.0, &g), &g)
            },
        })
    }

    /// Checks and registers an aircraft's marking and entity id (unique over the
    /// aircraft at start and those added by events).
    fn identity(&mut self, a: &RawAircraft, prefix: &str) -> R<()> {
        let id = parse_entity_id(a.entity_id.get_ref())
            .map_err(|p| self.err(&a.entity_id, &format!("{prefix}.entity_id"), p))?;
        let marking = a.marking.get_ref().clone();
        Marking::new(&marking)
            .map_err(|e| self.err(&a.marking, &format!("{prefix}.marking"), e.to_string()))?;
        if marking.is_empty() || !marking.bytes().all(|b| (0x20..=0x7e).contains(&b)) {
            return Err(self.err(
                &a.marking,
                &format!("{prefix}.marking"),
                "1 to 11 printable ASCII characters",
            ));
        }
        if parse_entity_id(&marking).is_ok() {
            return Err(self.err(
                &a.marking,
                &format!("{prefix}.marking"),
                "a marking must not look like an entity id (events refer to aircraft by either)",
            ));
        }
        if let Some(m) = self.ids.get(&id) {
            return Err(self.err(
                &a.entity_id,
                &format!("{prefix}.entity_id"),
                format!("duplicate entity id {id} (already `{m}`)"),
            ));
        }
        if let Some(other) = self.markings.get(&marking) {
            return Err(self.err(
                &a.marking,
                &format!("{prefix}.marking"),
                format!("duplicate marking `{marking}` (already entity {other})"),
            ));
        }
        self.ids.insert(id, marking.clone());
        self.markings.insert(marking, id);
        Ok(())
    }

    /// The aircraft an event refers to, by marking or entity id.
    fn aircraft_ref(&self, s: &Spanned<String>, field: &str) -> R<EntityIdentifier> {
        let v = s.get_ref().trim();
        if let Some(id) = self.markings.get(v) {
            return Ok(*id);
        }
        if let Ok(id) = parse_entity_id(v)
            && self.ids.contains_key(&id)
        {
            return Ok(id);
        }
        Err(self.err(
            s,
            field,
            format!("aircraft `{v}` is not defined (no [[aircraft]] or add_aircraft has that marking or entity id)"),
        ))
    }

    fn route_ref(&self, s: &Spanned<String>, field: &str, routes: &[Route]) -> R<usize> {
        let v = s.get_ref().trim();
        routes.iter().position(|r| r.name == v).ok_or_else(|| {
            self.err(
                s,
                field,
                format!("route `{v}` is not defined (no [[route]] or [[hold]] has that name)"),
            )
        })
    }

    fn model(&self, m: &Spanned<String>, field: &str) -> R<ModelRef> {
        let written = m.get_ref().trim().to_string();
        if written.is_empty() {
            return Err(self.err(m, field, "empty"));
        }
        let is_path = written.contains('/')
            || written.contains('\\')
            || written.ends_with(".toml")
            || written.ends_with(".xml");
        let (path, name) = if is_path {
            let p = self.dir.join(&written);
            if !p.is_file() {
                return Err(self.err(
                    m,
                    field,
                    format!("unknown model `{written}`: no file {}", p.display()),
                ));
            }
            let name = if p.file_name().is_some_and(|n| n == "aircraft.toml") {
                p.parent().and_then(|d| d.file_name())
            } else {
                p.file_stem()
            }
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| written.clone());
            (p, name)
        } else {
            if !written
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
            {
                return Err(self.err(
                    m,
                    field,
                    format!("`{written}`: a bare model name has only letters, digits, `_` and `-` (or give a path)"),
                ));
            }
            let a = self.tables.join(&written).join("aircraft.toml");
            let b = self.tables.join(format!("{written}.toml"));
            let p = if a.is_file() {
                a
            } else if b.is_file() {
                b
            } else {
                return Err(self.err(
                    m,
                    field,
                    format!(
                        "unknown model `{written}`: neither {} nor {} exists",
                        a.display(),
                        b.display()
                    ),
                ));
            };
            (p, written.clone())
        };
        let name = ModelName::new(&name).map_err(|e| {
            self.err(
                m,
                field,
                format!("model name `{name}` for CreateEntity: {e}"),
            )
        })?;
        Ok(ModelRef {
            written,
            name,
            path,
        })
    }

    fn aircraft(
        &self,
        a: &Spanned<RawAircraft>,
        prefix: &str,
        runways: &[RunwaySpec],
        routes: &[Route],
    ) -> R<AircraftSpec> {
        let f = |x: &str| format!("{prefix}.{x}");
        let v = a.get_ref();
        let entity_id = parse_entity_id(v.entity_id.get_ref())
            .map_err(|p| self.err(&v.entity_id, &f("entity_id"), p))?;
        let marking = Marking::new(v.marking.get_ref())
            .map_err(|e| self.err(&v.marking, &f("marking"), e.to_string()))?;
        let model = self.model(&v.model, &f("model"))?;
        let force_id = match &v.force {
            None => Aircraft::FORCE_FRIENDLY,
            Some(s) => match s.get_ref().as_str() {
                "friendly" => Aircraft::FORCE_FRIENDLY,
                "opposing" => Aircraft::FORCE_OPPOSING,
                "neutral" => Aircraft::FORCE_NEUTRAL,
                "other" => Aircraft::FORCE_OTHER,
                other => {
                    return Err(self.err(
                        s,
                        &f("force"),
                        format!("`{other}`: one of friendly, opposing, neutral, other"),
                    ));
                }
            },
        };
        let start = self.start(&v.start, &f("start"), runways)?;
        let autopilot = v
            .autopilot
            .as_ref()
            .map_or(matches!(start, StartSpec::Airborne { .. }), |b| {
                *b.get_ref()
            });
        let route = v
            .route
            .as_ref()
            .map(|r| self.route_ref(r, &f("route"), routes))
            .transpose()?;
        Ok(AircraftSpec {
            marking,
            entity_id,
            model,
            force_id,
            start,
            autopilot,
            route,
            line: self.src.line_of(a.span().start),
        })
    }

    fn start(&self, s: &Spanned<RawStart>, field: &str, runways: &[RunwaySpec]) -> R<StartSpec> {
        let v = s.get_ref();
        let f = |x: &str| format!("{field}.{x}");
        let given: Vec<&str> = [
            ("lat", v.lat.is_some()),
            ("lon", v.lon.is_some()),
            ("alt", v.alt.is_some()),
            ("heading", v.heading.is_some()),
            ("speed", v.speed.is_some()),
            ("elevation", v.elevation.is_some()),
            ("runway", v.runway.is_some()),
        ]
        .iter()
        .filter(|x| x.1)
        .map(|x| x.0)
        .collect();
        let exactly = |want: &[&str]| {
            let mut g = given.clone();
            g.sort_unstable();
            let mut w = want.to_vec();
            w.sort_unstable();
            g == w
        };
        let forms = "in the air: lat, lon, alt, heading, speed; on a runway: runway; on the ground: lat, lon, heading, elevation";
        if let Some(r) = &v.runway {
            if !exactly(&["runway"]) {
                return Err(self.err(
                    s,
                    field,
                    format!(
                        "a runway start takes only `runway` (found {}); {forms}",
                        given.join(", ")
                    ),
                ));
            }
            let name = r.get_ref().trim();
            let rw = runways.iter().find(|x| x.name == name).ok_or_else(|| {
                self.err(
                    r,
                    &f("runway"),
                    format!("runway `{name}` is not defined (no [[runway]] has that name)"),
                )
            })?;
            return Ok(StartSpec::OnGround {
                runway: Some(rw.name.clone()),
                position: rw.threshold,
                heading_rad: rw.heading_rad,
            });
        }
        match (&v.lat, &v.lon, &v.heading, &v.alt, &v.speed, &v.elevation) {
            (Some(lat), Some(lon), Some(hdg), Some(alt), Some(speed), None) => {
                Ok(StartSpec::Airborne {
                    position: Geodetic {
                        lat_rad: self.lat(lat, &f("lat"))?,
                        lon_rad: self.lon(lon, &f("lon"))?,
                        alt_m: self.alt(alt, &f("alt"))?,
                    },
                    heading_rad: self.heading(hdg, &f("heading"))?,
                    tas_mps: self.speed(speed, &f("speed"))?,
                })
            }
            (Some(lat), Some(lon), Some(hdg), None, None, Some(elev)) => Ok(StartSpec::OnGround {
                runway: None,
                position: Geodetic {
                    lat_rad: self.lat(lat, &f("lat"))?,
                    lon_rad: self.lon(lon, &f("lon"))?,
                    alt_m: self.alt(elev, &f("elevation"))?,
                },
                heading_rad: self.heading(hdg, &f("heading"))?,
            }),
            _ => Err(self.err(
                s,
                field,
                format!(
                    "found {}; {forms}",
                    if given.is_empty() {
                        "nothing".to_string()
                    } else {
                        given.join(", ")
                    }
                ),
            )),
        }
    }

    fn event_names(&self, raw: &[Spanned<RawEvent>]) -> R<BTreeMap<String, usize>> {
        let mut names = BTreeMap::new();
        for (i, e) in raw.iter().enumerate() {
            if let Some(n) = &e.get_ref().name {
                let name = self.name(n, &format!("event[{i}].name"))?;
                if names.insert(name.clone(), i).is_some() {
                    return Err(self.err(
                        n,
                        &format!("event[{i}].name"),
                        format!("event `{name}` is defined twice"),
                    ));
                }
            }
        }
        Ok(names)
    }

    fn event(
        &self,
        e: &Spanned<RawEvent>,
        i: usize,
        names: &BTreeMap<String, usize>,
        runways: &[RunwaySpec],
        routes: &[Route],
    ) -> R<EventSpec> {
        let v = e.get_ref();
        let pre = format!("event[{i}]");
        let f = |x: &str| format!("{pre}.{x}");
        let target = v
            .aircraft
            .as_ref()
            .map(|a| self.aircraft_ref(a, &f("aircraft")))
            .transpose()?;
        // The aircraft of a condition: its own, else the event's.
        let cond_aircraft = |a: &Option<Spanned<String>>,
                             field: &str,
                             span: std::ops::Range<usize>|
         -> R<EntityIdentifier> {
            match a {
                Some(a) => self.aircraft_ref(a, field),
                None => target.ok_or_else(|| {
                    self.src.error(
                        span,
                        field,
                        "missing: which aircraft (here or as the event's `aircraft`)",
                    )
                }),
            }
        };
        let mut triggers = Vec::new();
        if let Some(q) = &v.at {
            triggers.push((
                "at",
                Trigger::At {
                    t_s: self.time(q, &f("at"))?,
                },
            ));
        }
        if let Some(a) = &v.after {
            let av = a.get_ref();
            let name = av.event.get_ref().trim();
            let event = *names.get(name).ok_or_else(|| {
                self.err(
                    &av.event,
                    &f("after.event"),
                    format!("event `{name}` is not defined (no [[event]] has that name)"),
                )
            })?;
            if event == i {
                return Err(self.err(
                    &av.event,
                    &f("after.event"),
                    "an event cannot follow itself",
                ));
            }
            let delay_s = av
                .delay
                .as_ref()
                .map(|q| self.time(q, &f("after.delay")))
                .transpose()?
                .unwrap_or(0.0);
            triggers.push(("after", Trigger::After { event, delay_s }));
        }
        if let Some(w) = &v.when_passes {
            let wv = w.get_ref();
            let aircraft = cond_aircraft(&wv.aircraft, &f("when_passes.aircraft"), w.span())?;
            let route = self.route_ref(&wv.route, &f("when_passes.route"), routes)?;
            let wname = wv.waypoint.get_ref().trim();
            let waypoint = routes[route]
                .waypoints
                .iter()
                .position(|x| x.name == wname)
                .ok_or_else(|| {
                    self.err(
                        &wv.waypoint,
                        &f("when_passes.waypoint"),
                        format!(
                            "route `{}` has no waypoint `{wname}` (it has {})",
                            routes[route].name,
                            routes[route]
                                .waypoints
                                .iter()
                                .map(|x| x.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?;
            triggers.push((
                "when_passes",
                Trigger::PassesWaypoint {
                    aircraft,
                    route,
                    waypoint,
                },
            ));
        }
        for (key, c, below) in [
            ("when_altitude_below", &v.when_altitude_below, true),
            ("when_altitude_above", &v.when_altitude_above, false),
        ] {
            if let Some(c) = c {
                let cv = c.get_ref();
                let aircraft =
                    cond_aircraft(&cv.aircraft, &f(&format!("{key}.aircraft")), c.span())?;
                let alt_msl_m = self.alt(&cv.alt, &f(&format!("{key}.alt")))?;
                triggers.push((
                    key,
                    if below {
                        Trigger::AltitudeBelow {
                            aircraft,
                            alt_msl_m,
                        }
                    } else {
                        Trigger::AltitudeAbove {
                            aircraft,
                            alt_msl_m,
                        }
                    },
                ));
            }
        }
        for (key, c, above) in [
            ("when_speed_above", &v.when_speed_above, true),
            ("when_speed_below", &v.when_speed_below, false),
        ] {
            if let Some(c) = c {
                let cv = c.get_ref();
                let aircraft =
                    cond_aircraft(&cv.aircraft, &f(&format!("{key}.aircraft")), c.span())?;
                let tas_mps = self.speed(&cv.speed, &f(&format!("{key}.speed")))?;
                triggers.push((
                    key,
                    if above {
                        Trigger::SpeedAbove { aircraft, tas_mps }
                    } else {
                        Trigger::SpeedBelow { aircraft, tas_mps }
                    },
                ));
            }
        }
        let trigger = match triggers.len() {
            1 => triggers.pop().map(|t| t.1),
            0 => None,
            _ => {
                return Err(self.err(
                    e,
                    &pre,
                    format!(
                        "{} triggers ({}): an event has exactly one",
                        triggers.len(),
                        triggers.iter().map(|t| t.0).collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
        }
        .ok_or_else(|| {
            self.err(e, &pre, "no trigger: give one of at, after, when_passes, when_altitude_below, when_altitude_above, when_speed_above, when_speed_below")
        })?;

        let actions: Vec<&str> = [
            ("autopilot", v.autopilot.is_some()),
            ("fly_route", v.fly_route.is_some()),
            ("formation", v.formation.is_some()),
            ("pilot_input", v.pilot_input.is_some()),
            ("engine_failure", v.engine_failure.is_some()),
            ("engine_restore", v.engine_restore.is_some()),
            ("wind", v.wind.is_some()),
            ("turbulence", v.turbulence.is_some()),
            ("freeze", v.freeze.is_some()),
            ("resume", v.resume.is_some()),
            ("add_aircraft", v.add_aircraft.is_some()),
            ("remove_aircraft", v.remove_aircraft.is_some()),
        ]
        .iter()
        .filter(|x| x.1)
        .map(|x| x.0)
        .collect();
        if actions.len() != 1 {
            return Err(self.err(
                e,
                &pre,
                if actions.is_empty() {
                    "no action: give one of autopilot, fly_route, formation, pilot_input, engine_failure, engine_restore, wind, turbulence, freeze, resume, add_aircraft, remove_aircraft".to_string()
                } else {
                    format!("{} actions ({}): an event has exactly one", actions.len(), actions.join(", "))
                },
            ));
        }
        let kw = actions[0];
        let needs = |what: &str| -> R<EntityIdentifier> {
            target.ok_or_else(|| {
                self.err(
                    e,
                    &f("aircraft"),
                    format!("missing: `{what}` acts on an aircraft"),
                )
            })
        };
        let forbid = |what: &str| -> R<()> {
            match &v.aircraft {
                Some(a) => Err(self.err(
                    a,
                    &f("aircraft"),
                    format!("`{what}` acts on no single aircraft"),
                )),
                None => Ok(()),
            }
        };
        let action = match kw {
            "autopilot" => {
                let Some(ap) = &v.autopilot else {
                    unreachable_action()
                };
                let span = ap.span();
                let a = ap.get_ref();
                let aircraft = needs(kw)?;
                let g = |x: &str| f(&format!("autopilot.{x}"));
                let off = a.off.as_ref().is_some_and(|b| *b.get_ref());
                let change = AutopilotChange {
                    heading_rad: a
                        .heading
                        .as_ref()
                        .map(|q| self.heading(q, &g("heading")))
                        .transpose()?,
                    alt_msl_m: a
                        .altitude
                        .as_ref()
                        .map(|q| self.alt(q, &g("altitude")))
                        .transpose()?,
                    airspeed_mps: a
                        .speed
                        .as_ref()
                        .map(|q| self.speed(q, &g("speed")))
                        .transpose()?,
                    airspeed_is_cas: match &a.speed_type {
                        None => false,
                        Some(s) => match s.get_ref().as_str() {
                            "tas" => false,
                            "cas" => true,
                            other => {
                                return Err(self.err(
                                    s,
                                    &g("speed_type"),
                                    format!("`{other}`: \"tas\" or \"cas\""),
                                ));
                            }
                        },
                    },
                    vertical_speed_mps: a
                        .vertical_speed
                        .as_ref()
                        .map(|q| {
                            self.ranged(
                                q,
                                &g("vertical_speed"),
                                Dimension::Speed,
                                bounds::VERTICAL_SPEED_MPS,
                                "m/s",
                            )
                        })
                        .transpose()?,
                    off,
                };
                let any = change.heading_rad.is_some()
                    || change.alt_msl_m.is_some()
                    || change.airspeed_mps.is_some()
                    || change.vertical_speed_mps.is_some();
                if off && any {
                    return Err(self.src.error(
                        span,
                        &g("off"),
                        "`off = true` releases every mode: give no targets with it",
                    ));
                }
                if !off && !any {
                    return Err(self.src.error(span, &f("autopilot"), "give at least one of heading, altitude, speed, vertical_speed (or off = true)"));
                }
                if a.speed_type.is_some() && change.airspeed_mps.is_none() {
                    return Err(self
                        .src
                        .error(span, &g("speed_type"), "given without `speed`"));
                }
                Action::Autopilot { aircraft, change }
            }
            "fly_route" => {
                let Some(r) = &v.fly_route else {
                    unreachable_action()
                };
                Action::FlyRoute {
                    aircraft: needs(kw)?,
                    route: self.route_ref(&r.get_ref().route, &f("fly_route.route"), routes)?,
                }
            }
            "formation" => {
                let Some(fm) = &v.formation else {
                    unreachable_action()
                };
                let fv = fm.get_ref();
                let wingman = needs(kw)?;
                let lead = self.aircraft_ref(&fv.lead, &f("formation.lead"))?;
                if lead == wingman {
                    return Err(self.err(
                        &fv.lead,
                        &f("formation.lead"),
                        "the lead is the event's aircraft itself",
                    ));
                }
                let h = bounds::FORMATION_HORIZONTAL_M;
                let vv = bounds::FORMATION_VERTICAL_M;
                let off = |q: &Option<Spanned<Quantity>>, x: &str, lim: f64| -> R<f64> {
                    q.as_ref()
                        .map(|q| {
                            self.ranged(
                                q,
                                &f(&format!("formation.{x}")),
                                Dimension::Length,
                                (-lim, lim),
                                "m",
                            )
                        })
                        .transpose()
                        .map(|o| o.unwrap_or(0.0))
                };
                Action::Formation {
                    wingman,
                    lead,
                    offset: FormationOffset {
                        right_m: off(&fv.right, "right", h)?,
                        aft_m: off(&fv.aft, "aft", h)?,
                        up_m: off(&fv.up, "up", vv)?,
                    },
                }
            }
            "pilot_input" => {
                let Some(p) = &v.pilot_input else {
                    unreachable_action()
                };
                let aircraft = needs(kw)?;
                let (change, duration_s) = self.pilot_input(p, &f("pilot_input"))?;
                Action::PilotInput {
                    aircraft,
                    change,
                    duration_s,
                }
            }
            "engine_failure" => {
                let Some(x) = &v.engine_failure else {
                    unreachable_action()
                };
                Action::EngineFailure {
                    aircraft: needs(kw)?,
                    engine: self.engine(&x.get_ref().engine, &f("engine_failure.engine"))?,
                    feather: x.get_ref().feather,
                }
            }
            "engine_restore" => {
                let Some(x) = &v.engine_restore else {
                    unreachable_action()
                };
                Action::EngineRestore {
                    aircraft: needs(kw)?,
                    engine: self.engine(&x.get_ref().engine, &f("engine_restore.engine"))?,
                }
            }
            "wind" => {
                forbid(kw)?;
                let Some(w) = &v.wind else {
                    unreachable_action()
                };
                Action::Wind {
                    wind: self.wind(w, &f("wind"))?,
                }
            }
            "turbulence" => {
                forbid(kw)?;
                let Some(t) = &v.turbulence else {
                    unreachable_action()
                };
                let tv = t.get_ref();
                let severity = match tv.severity.get_ref().as_str() {
                    "none" => TurbulenceSeverity::None,
                    "light" => TurbulenceSeverity::Light,
                    "moderate" => TurbulenceSeverity::Moderate,
                    "severe" => TurbulenceSeverity::Severe,
                    other => {
                        return Err(self.err(
                            &tv.severity,
                            &f("turbulence.severity"),
                            format!(
                                "unknown severity `{other}` (one of none, light, moderate, severe)"
                            ),
                        ));
                    }
                };
                let band = |q: &Option<Spanned<Quantity>>, x: &str, d: f64| -> R<f64> {
                    q.as_ref()
                        .map(|q| {
                            self.ranged(
                                q,
                                &f(&format!("turbulence.{x}")),
                                Dimension::Length,
                                limits::ALTITUDE_M,
                                "m",
                            )
                        })
                        .transpose()
                        .map(|o| o.unwrap_or(d))
                };
                let bottom_m = band(&tv.from, "from", limits::ALTITUDE_M.0)?;
                let top_m = band(&tv.to, "to", limits::ALTITUDE_M.1)?;
                if top_m <= bottom_m {
                    return Err(self.err(
                        t,
                        &f("turbulence.to"),
                        format!("{top_m} m is not above `from` ({bottom_m} m)"),
                    ));
                }
                Action::Turbulence {
                    severity,
                    bottom_m,
                    top_m,
                }
            }
            "freeze" => Action::Freeze { aircraft: target },
            "resume" => Action::Resume { aircraft: target },
            "add_aircraft" => {
                forbid(kw)?;
                let Some(a) = &v.add_aircraft else {
                    unreachable_action()
                };
                Action::AddAircraft(Box::new(self.aircraft(
                    a,
                    &f("add_aircraft"),
                    runways,
                    routes,
                )?))
            }
            "remove_aircraft" => Action::RemoveAircraft {
                aircraft: needs(kw)?,
            },
            _ => unreachable_action(),
        };
        Ok(EventSpec {
            name: v.name.as_ref().map(|n| n.get_ref().trim().to_string()),
            description: v.description.clone(),
            trigger,
            action,
            line: self.src.line_of(e.span().start),
        })
    }

    fn engine(&self, n: &Spanned<i64>, field: &str) -> R<usize> {
        let v = *n.get_ref();
        if !(1..=MAX_ENGINES as i64).contains(&v) {
            return Err(self.err(
                n,
                field,
                format!("{v}: engines are numbered 1..={MAX_ENGINES}"),
            ));
        }
        Ok((v - 1) as usize)
    }

    fn pilot_input(
        &self,
        p: &Spanned<RawPilotInput>,
        field: &str,
    ) -> R<(PilotInputChange, Option<f64>)> {
        let v = p.get_ref();
        let f = |x: &str| format!("{field}.{x}");
        let norm = |x: &Option<Spanned<f64>>, name: &str, (lo, hi): (f64, f64)| -> R<Option<f64>> {
            match x {
                None => Ok(None),
                Some(s) => {
                    let val = *s.get_ref();
                    if val.is_finite() && (lo..=hi).contains(&val) {
                        Ok(Some(val))
                    } else {
                        Err(self.err(s, &f(name), format!("{val} is outside [{lo}, {hi}]")))
                    }
                }
            }
        };
        let sym = (-1.0, 1.0);
        let unit = (0.0, 1.0);
        let mut throttle = [None; MAX_ENGINES];
        match (&v.throttle, &v.throttles) {
            (Some(_), Some(t)) => {
                return Err(self.err(
                    t,
                    &f("throttles"),
                    "give `throttle` (every engine) or `throttles` (per engine), not both",
                ));
            }
            (Some(_), None) => {
                let t = norm(&v.throttle, "throttle", unit)?;
                throttle = [t; MAX_ENGINES];
            }
            (None, Some(t)) => {
                let list = t.get_ref();
                if list.is_empty() || list.len() > MAX_ENGINES {
                    return Err(self.err(
                        t,
                        &f("throttles"),
                        format!("{} values: 1 to {MAX_ENGINES} (one per engine)", list.len()),
                    ));
                }
                for (k, &x) in list.iter().enumerate() {
                    if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
                        return Err(self.err(
                            t,
                            &f(&format!("throttles[{k}]")),
                            format!("{x} is outside [0, 1]"),
                        ));
                    }
                    throttle[k] = Some(x);
                }
            }
            (None, None) => {}
        }
        let (brake_left, brake_right) = match (&v.brakes, &v.brake_left, &v.brake_right) {
            (Some(b), None, None) => {
                let x = norm(&Some(b.clone()), "brakes", unit)?;
                (x, x)
            }
            (Some(b), _, _) => {
                return Err(self.err(
                    b,
                    &f("brakes"),
                    "give `brakes` (both) or `brake_left`/`brake_right`, not both",
                ));
            }
            (None, l, r) => (norm(l, "brake_left", unit)?, norm(r, "brake_right", unit)?),
        };
        let gear_down = match &v.gear {
            None => None,
            Some(g) => match g.get_ref().as_str() {
                "down" => Some(true),
                "up" => Some(false),
                other => {
                    return Err(self.err(g, &f("gear"), format!("`{other}`: \"down\" or \"up\"")));
                }
            },
        };
        let change = PilotInputChange {
            stick_roll: norm(&v.stick_roll, "stick_roll", sym)?,
            stick_pitch: norm(&v.stick_pitch, "stick_pitch", sym)?,
            pedals: norm(&v.pedals, "pedals", sym)?,
            throttle,
            flaps: norm(&v.flaps, "flaps", unit)?,
            gear_down,
            brake_left,
            brake_right,
            pitch_trim: norm(&v.pitch_trim, "pitch_trim", sym)?,
        };
        let duration_s = match &v.duration {
            None => None,
            Some(q) => {
                let d = self.time(q, &f("duration"))?;
                if d <= 0.0 {
                    return Err(self.err(q, &f("duration"), "must be positive"));
                }
                Some(d)
            }
        };
        if change == PilotInputChange::default() {
            return Err(self.err(p, field, "sets no inceptor"));
        }
        Ok((change, duration_s))
    }

    fn wind(&self, w: &Spanned<RawWind>, field: &str) -> R<WindField> {
        let v = w.get_ref();
        let f = |x: &str| format!("{field}.{x}");
        let from =
            |q: &Spanned<Quantity>, name: &str| self.angle_deg(q, &f(name), limits::WIND_FROM_DEG);
        let speed = |q: &Spanned<Quantity>, name: &str| {
            self.ranged(q, &f(name), Dimension::Speed, limits::WIND_SPEED_MPS, "m/s")
        };
        match (&v.from, &v.speed, &v.layers) {
            (Some(fr), Some(sp), None) => Ok(WindField::Steady {
                wind_ned_mps: from_direction_ned(
                    from(fr, "from")?.to_degrees(),
                    speed(sp, "speed")?,
                ),
            }),
            (None, None, Some(layers)) => {
                let list = layers.get_ref();
                if list.is_empty() {
                    return Err(self.err(
                        layers,
                        &f("layers"),
                        "empty (for calm air give a steady wind of 0)",
                    ));
                }
                let mut alts = Vec::new();
                let mut winds = Vec::new();
                for (k, l) in list.iter().enumerate() {
                    let g = |x: &str| format!("layers[{k}].{x}");
                    let alt = self.ranged(
                        &l.altitude,
                        &f(&g("altitude")),
                        Dimension::Length,
                        limits::ALTITUDE_M,
                        "m",
                    )?;
                    if let Some(&prev) = alts.last()
                        && alt <= prev
                    {
                        return Err(self.err(
                            &l.altitude,
                            &f(&g("altitude")),
                            format!("{alt} m is not above the layer before ({prev} m): layers must be in strictly increasing altitude"),
                        ));
                    }
                    alts.push(alt);
                    winds.push(from_direction_ned(
                        from(&l.from, &g("from"))?.to_degrees(),
                        speed(&l.speed, &g("speed"))?,
                    ));
                }
                Ok(WindField::Layers {
                    alt_m: alts,
                    wind_ned_mps: winds,
                })
            }
            _ => Err(self.err(
                w,
                field,
                "give `from` and `speed` (a steady wind) or `layers`",
            )),
        }
    }

    /// `after` chains must not loop (no event of a loop could ever fire).
    fn check_after_cycles(&self, raw: &[Spanned<RawEvent>], events: &[EventSpec]) -> R<()> {
        for start in 0..events.len() {
            let mut seen = BTreeSet::new();
            let mut i = start;
            while let Trigger::After { event, .. } = events[i].trigger {
                if !seen.insert(i) {
                    let name = events[start].name.clone().unwrap_or_default();
                    let at = raw[start]
                        .get_ref()
                        .after
                        .as_ref()
                        .map(span_of)
                        .unwrap_or_else(|| span_of(&raw[start]));
                    return Err(self.src.error(
                        at,
                        &format!("event[{start}].after.event"),
                        format!("event `{name}` waits, through `after`, for itself: none of them can fire"),
                    ));
                }
                i = event;
            }
        }
        Ok(())
    }
}

fn span_of<T>(s: &Spanned<T>) -> std::ops::Range<usize> {
    s.span()
}

fn unreachable_action() -> ! {
    panic!("fdm internal bug: an action keyword without its table")
}

/// Parses `site.application.entity` (or with `:`), each 1..=65534.
pub fn parse_entity_id(s: &str) -> Result<EntityIdentifier, String> {
    let parts: Vec<&str> = s.trim().split(['.', ':']).collect();
    if parts.len() != 3 {
        return Err(format!(
            "`{s}`: expected site.application.entity, e.g. \"1.1.1\""
        ));
    }
    let mut v = [0u16; 3];
    for (k, p) in parts.iter().enumerate() {
        let n: u32 = p.parse().map_err(|_| {
            format!("`{s}`: `{p}` is not a number (expected site.application.entity)")
        })?;
        if !(1..=65534).contains(&n) {
            return Err(format!(
                "`{s}`: every number must be 1..=65534 (one specific entity)"
            ));
        }
        v[k] = n as u16;
    }
    Ok(EntityIdentifier::new(v[0], v[1], v[2]))
}

/// A TOML offset date-time as ns since the Unix epoch.
fn unix_ns(t: &toml::value::Datetime) -> Result<i64, String> {
    let (Some(d), Some(tm)) = (t.date, t.time) else {
        return Err(format!(
            "{t}: give a full UTC date and time, e.g. 2025-06-01T09:00:00Z"
        ));
    };
    let offset_min = match t.offset {
        Some(toml::value::Offset::Z) => 0,
        Some(toml::value::Offset::Custom { minutes }) => i64::from(minutes),
        None => {
            return Err(format!(
                "{t}: give the UTC offset (`Z` or `+02:00`), e.g. 2025-06-01T09:00:00Z"
            ));
        }
    };
    let days = days_from_civil(i64::from(d.year), i64::from(d.month), i64::from(d.day));
    let secs = days * 86_400
        + i64::from(tm.hour) * 3600
        + i64::from(tm.minute) * 60
        + i64::from(tm.second.unwrap_or(0))
        - offset_min * 60;
    Ok(secs * 1_000_000_000 + i64::from(tm.nanosecond.unwrap_or(0)))
}

/// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests;

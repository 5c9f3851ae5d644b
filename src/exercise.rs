//! Exercises: launch configs, and the scripting and guidance the exercise runner calls
//! every frame.
//!
//! - [`config`]: the launch-config file (TOML) → a checked, SI [`config::ExerciseSpec`]
//!   (federation, atmosphere, aircraft, runways, routes and holds, events). The schema
//!   is documented there and, field by field, in the examples in `launch-configs/`.
//! - [`script`]: the event engine. [`script::ScriptEngine::tick`] takes the exercise
//!   time and what the aircraft are doing ([`AircraftObservation`]) and returns
//!   [`script::ScriptAction`]s; each maps to the DDS interaction of the object model
//!   ([`script::ScriptAction::to_wire`]) or is an environment change for the
//!   atmosphere federate's configuration ([`script::ScriptAction::apply_to_atmosphere`]).
//! - [`route`]: route following with turn anticipation, and racetrack holds.
//! - [`formation`]: station keeping of a wingman on its lead.
//!
//! Everything but reading the files is pure and deterministic: no clock, no I/O; time
//! comes in as the exercise time of each tick.
//!
//! # A frame of the runner
//! ```text
//!  observations (FlightData of every aircraft) --> ScriptEngine::tick(t_s, &obs)
//!     --> Vec<ScriptAction> --> to_wire(): AutopilotCommand, PilotInput, StopFreeze,
//!                                StartResume, CreateEntity, RemoveEntity (+ the engine
//!                                failure extension) --> DDS / the entities
//!                           --> apply_to_atmosphere(): wind, turbulence
//! ```

pub mod config;
pub mod formation;
pub mod route;
pub mod runner;
pub mod script;
pub mod spawn;
pub mod split;

use crate::earth::Geodetic;
use crate::federation::wire::{EntityIdentifier, FlightData};
use nalgebra::Vector3;

/// What the scripts and the guidance need to know of an aircraft each frame (the
/// runner fills it from the aircraft's `/fom/flight_data` record:
/// [`Self::from_flight_data`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AircraftObservation {
    /// The aircraft.
    pub entity_id: EntityIdentifier,
    /// Position; `alt_m` is the altitude MSL (aerofed takes the height above the
    /// WGS-84 ellipsoid as MSL).
    pub position: Geodetic,
    /// True heading, rad.
    pub heading_rad: f64,
    /// Bank, rad, + right wing down (the formation guidance takes the lead's turn
    /// rate from it).
    pub roll_rad: f64,
    /// Velocity relative to the earth, NED, m/s (the guidance estimates the wind from
    /// it and the airspeed).
    pub v_ned_mps: Vector3<f64>,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Whether a gear carries weight.
    pub on_ground: bool,
}

impl AircraftObservation {
    /// From a `/fom/flight_data` record.
    pub fn from_flight_data(f: &FlightData) -> Self {
        Self {
            entity_id: f.entity_id,
            position: Geodetic::from_deg(f.latitude_deg, f.longitude_deg, f.alt_msl_m),
            heading_rad: f64::from(f.heading_true_rad),
            roll_rad: f64::from(f.roll_rad),
            v_ned_mps: Vector3::new(
                f64::from(f.velocity_ned_mps.x),
                f64::from(f.velocity_ned_mps.y),
                f64::from(f.velocity_ned_mps.z),
            ),
            tas_mps: f64::from(f.tas_mps),
            on_ground: f.on_ground,
        }
    }

    /// Altitude MSL, m.
    pub fn alt_msl_m(&self) -> f64 {
        self.position.alt_m
    }
}

/// A point-mass aircraft for the guidance tests: an autopilot-like heading loop (bank
/// command `K_ψ · heading error`, limited to 25°, bank following it with a first-order
/// lag and a roll-rate limit; turn rate `g tan φ / V`), airspeed following its command
/// with a first-order lag and an acceleration limit, altitude captured at a limited
/// vertical speed, and a steady wind.
#[cfg(test)]
pub(crate) mod testmodel {
    use super::AircraftObservation;
    use crate::earth::Geodetic;
    use crate::exercise::route::{destination, ne_bearing, ne_unit};
    use crate::math::{wrap_pi, wrap_two_pi};
    use crate::units::G0_MPS2;
    use nalgebra::{Vector2, Vector3};

    pub(crate) struct PointMass {
        pub pos: Geodetic,
        pub psi_rad: f64,
        pub phi_rad: f64,
        pub tas_mps: f64,
        pub vs_mps: f64,
        /// Air-mass velocity (north, east), m/s.
        pub wind_ne_mps: Vector2<f64>,
        /// Fly this bank instead of the heading loop's.
        pub bank_override_rad: Option<f64>,
        /// Time constant of the airspeed response, s (0: airspeed constant).
        pub speed_tau_s: f64,
    }

    impl PointMass {
        pub fn new(pos: Geodetic, psi_rad: f64, tas_mps: f64, wind_ne_mps: Vector2<f64>) -> Self {
            Self {
                pos,
                psi_rad,
                phi_rad: 0.0,
                tas_mps,
                vs_mps: 0.0,
                wind_ne_mps,
                bank_override_rad: None,
                speed_tau_s: 4.0,
            }
        }

        pub fn v_ground_ne(&self) -> Vector2<f64> {
            ne_unit(self.psi_rad) * self.tas_mps + self.wind_ne_mps
        }

        pub fn step(&mut self, dt: f64, psi_cmd: f64, alt_cmd: f64, tas_cmd: f64) {
            let ap = crate::autopilot::AutopilotGains::default();
            let phi_cmd = self.bank_override_rad.unwrap_or_else(|| {
                (ap.hdg_kp * wrap_pi(psi_cmd - self.psi_rad)).clamp(-ap.phi_max_rad, ap.phi_max_rad)
            });
            let rate_max = 20f64.to_radians();
            let dphi = ((phi_cmd - self.phi_rad) / 0.8).clamp(-rate_max, rate_max);
            self.phi_rad += dphi * dt;
            self.psi_rad =
                wrap_two_pi(self.psi_rad + G0_MPS2 * self.phi_rad.tan() / self.tas_mps * dt);
            if self.speed_tau_s > 0.0 {
                let a = ((tas_cmd - self.tas_mps) / self.speed_tau_s).clamp(-1.5, 1.5);
                self.tas_mps += a * dt;
            }
            let vs_cmd = (0.2 * (alt_cmd - self.pos.alt_m)).clamp(-5.0, 5.0);
            self.vs_mps += (vs_cmd - self.vs_mps) * (dt / 2.0).min(1.0);
            let vg = self.v_ground_ne();
            let alt = self.pos.alt_m + self.vs_mps * dt;
            self.pos = destination(&self.pos, ne_bearing(&vg), vg.norm() * dt);
            self.pos.alt_m = alt;
        }

        pub fn observation(&self) -> AircraftObservation {
            let vg = self.v_ground_ne();
            AircraftObservation {
                position: self.pos,
                heading_rad: self.psi_rad,
                roll_rad: self.phi_rad,
                v_ned_mps: Vector3::new(vg.x, vg.y, -self.vs_mps),
                tas_mps: self.tas_mps,
                ..Default::default()
            }
        }
    }
}

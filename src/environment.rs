//! The environment a vehicle flies through: atmosphere, wind, turbulence (the Dryden
//! model and discrete gusts of [`turbulence`]).
//!
//! The step asks an [`Environment`] for the air at a position; the built-in one is
//! [`StandardEnvironment`] (US 1976 with offsets, plus a [`WindField`]). The atmosphere
//! federate's samples enter through the same trait later, so the physics does not know
//! where its air comes from.

pub mod atmosphere;
pub mod turbulence;
pub mod wind;

pub use atmosphere::{AirState, AtmosphereAnchor, Us1976};
pub use turbulence::{DiscreteGust, Dryden, Gust, Severity};
pub use wind::WindField;

use crate::earth::GeodeticTrig;
use nalgebra::Vector3;

/// The air at one point: thermodynamic state and the velocity of the air mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirSample {
    /// Temperature, pressure, density, speed of sound, viscosity.
    pub air: AirState,
    /// Velocity of the air mass relative to the earth (wind *towards*), NED axes, m/s.
    pub wind_ned_mps: Vector3<f64>,
}

/// Where the step gets its air from. Implementations must be pure functions of their
/// arguments (no I/O, clock or interior mutability): RK4 evaluates them at several
/// trial states inside one step.
pub trait Environment {
    /// Whether the air depends on the height (and time) alone, never on latitude or
    /// longitude. The step's stages then hand [`air_near`](Self::air_near) their own
    /// height with their anchor's latitude and longitude (within
    /// [`crate::earth::GeodeticAnchor::RADIUS_M`]), and spare converting their own where
    /// nothing else reads them (calm air, gear clear of the ground). Default: false.
    const HEIGHT_ONLY: bool = false;

    /// The air at a position and simulation time.
    fn air_at(&self, pos: &GeodeticTrig, t_s: f64) -> AirSample;

    /// An anchor for [`air_near`](Self::air_near) at a geometric altitude, if this
    /// environment's atmosphere has a cheaper evaluation near a known point (the step
    /// makes one per vehicle and renews it as the vehicle moves). Default: none.
    fn atmosphere_anchor(&self, alt_m: f64) -> Option<AtmosphereAnchor> {
        let _ = alt_m;
        None
    }

    /// [`air_at`](Self::air_at) given an anchor from
    /// [`atmosphere_anchor`](Self::atmosphere_anchor): the same air to rounding, at less
    /// cost. Default: `air_at`.
    #[inline]
    fn air_near(&self, pos: &GeodeticTrig, t_s: f64, anchor: &AtmosphereAnchor) -> AirSample {
        let _ = anchor;
        self.air_at(pos, t_s)
    }
}

/// The built-in environment: US 1976 standard atmosphere (with optional offsets) and a
/// wind field.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StandardEnvironment {
    /// The atmosphere model.
    pub atmosphere: Us1976,
    /// The wind field.
    pub wind: WindField,
}

impl Environment for StandardEnvironment {
    /// The US 1976 atmosphere and the wind field are functions of height.
    const HEIGHT_ONLY: bool = true;

    /// Inlined, with the standard day's logarithm and exponential out of line: in the
    /// step's stages this is the fallback of [`Self::air_near`], and when its result came
    /// back through memory the two paths' air was merged there, so that every field was
    /// computed on the hot path too (the viscosity's square root and division among
    /// them) though the stages read only some.
    #[inline(always)]
    fn air_at(&self, pos: &GeodeticTrig, _t_s: f64) -> AirSample {
        AirSample {
            air: self.atmosphere.at_geometric_inline(pos.alt_m),
            wind_ned_mps: self.wind.wind_ned_mps(pos.alt_m),
        }
    }

    fn atmosphere_anchor(&self, alt_m: f64) -> Option<AtmosphereAnchor> {
        Some(self.atmosphere.anchor(alt_m))
    }

    #[inline(always)]
    fn air_near(&self, pos: &GeodeticTrig, _t_s: f64, anchor: &AtmosphereAnchor) -> AirSample {
        AirSample {
            air: self.atmosphere.at_geometric_near(pos.alt_m, anchor),
            wind_ned_mps: self.wind.wind_ned_mps(pos.alt_m),
        }
    }
}

/// Air supplied from outside (an atmosphere federate's sample for this aircraft).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExternalAir {
    /// The thermodynamic state at the sample's position.
    pub air: AirState,
    /// Air-mass velocity, NED, m/s.
    pub wind_ned_mps: Vector3<f64>,
    /// Geometric altitude the sample was computed for, m.
    pub alt_m: f64,
    /// The built-in atmosphere at `alt_m` (what the sample is scaled against): derived
    /// by [`Self::new`], so kept private.
    builtin_at_alt: AirState,
}

impl ExternalAir {
    /// A sample for `alt_m`, with the built-in atmosphere's air there.
    pub fn new(air: AirState, wind_ned_mps: Vector3<f64>, alt_m: f64, builtin: &Us1976) -> Self {
        Self {
            air,
            wind_ned_mps,
            alt_m,
            builtin_at_alt: builtin.at_geometric(alt_m),
        }
    }

    /// The sample carried to the altitude where the built-in atmosphere gives `here`.
    #[inline]
    fn carried_to(&self, here: &AirState) -> AirSample {
        let there = &self.builtin_at_alt;
        let kp = here.pressure_pa / there.pressure_pa;
        let dt = here.temperature_k - there.temperature_k;
        let t = self.air.temperature_k + dt;
        let p = self.air.pressure_pa * kp;
        let rho = self.air.density_kgm3 * kp * self.air.temperature_k / t;
        AirSample {
            air: AirState {
                temperature_k: t,
                pressure_pa: p,
                density_kgm3: rho,
                speed_of_sound_mps: self.air.speed_of_sound_mps
                    * (t / self.air.temperature_k).sqrt(),
                viscosity_pas: self.air.viscosity_pas,
            },
            wind_ned_mps: self.wind_ned_mps,
        }
    }
}

/// The environment of a federated aircraft: the built-in standard environment, or the
/// latest external sample while it is fresh (the caller decides freshness between
/// steps, so the step itself stays pure).
///
/// An external sample describes the air at one point; between samples the aircraft may
/// climb or descend, so its pressure and density are carried to the current altitude
/// with the ratio of the built-in atmosphere's values there and at the sample's altitude
/// (the sample's temperature offset and wind are kept). This keeps the air consistent
/// with height within a sample period.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FederateEnvironment {
    /// Used when no fresh external sample is available.
    pub builtin: StandardEnvironment,
    /// The external sample in force, if any.
    pub external: Option<ExternalAir>,
}

impl Environment for FederateEnvironment {
    /// An external sample is carried in height only (and the built-in air is height-only).
    const HEIGHT_ONLY: bool = true;

    #[inline]
    fn air_at(&self, pos: &GeodeticTrig, t_s: f64) -> AirSample {
        match &self.external {
            None => self.builtin.air_at(pos, t_s),
            Some(x) => x.carried_to(&self.builtin.atmosphere.at_geometric(pos.alt_m)),
        }
    }

    fn atmosphere_anchor(&self, alt_m: f64) -> Option<AtmosphereAnchor> {
        self.builtin.atmosphere_anchor(alt_m)
    }

    #[inline]
    fn air_near(&self, pos: &GeodeticTrig, t_s: f64, anchor: &AtmosphereAnchor) -> AirSample {
        match &self.external {
            None => self.builtin.air_near(pos, t_s, anchor),
            Some(x) => x.carried_to(&self.builtin.atmosphere.at_geometric_near(pos.alt_m, anchor)),
        }
    }
}

//! A variable-pitch propeller from thrust and power coefficient tables, and the
//! constant-speed governor that sets its blade angle.
//!
//! # Coefficients
//! With `n = ω/2π` (rev/s), diameter `D` and axial airspeed `V` (along the thrust axis),
//! the advance ratio is `J = V/(nD)` and (McCormick, *Aerodynamics, Aeronautics and
//! Flight Mechanics*, 2nd ed. 1995, ch. 6; NACA Report 640)
//!
//! ```text
//! T = CT(J, β) ρ n² D⁴        P = CP(J, β) ρ n³ D⁵        Q = P/ω = CP ρ n² D⁵ / 2π
//! η = J CT / CP
//! ```
//!
//! `β` is the blade angle at the reference station the tables use (conventionally
//! 0.75 R). Both tables are [`GriddedTable`]s over the **same** two axes (advance ratio,
//! blade angle in rad), looked up with one shared cell search.
//!
//! # Beyond the last advance ratio, and the stopped propeller
//! `J → ∞` as the propeller stops, where `n`-based coefficients are singular. Above the
//! last tabulated advance ratio `J_max` the coefficients are held at their values at
//! `J_max` **in advance-angle form**, i.e. normalised by `V²` instead of `n²`:
//!
//! ```text
//! n_eff = V / (J_max D),   T = CT(J_max, β) ρ n_eff² D⁴,   Q = CQ(J_max, β) ρ n_eff² D⁵ s(ω)
//! ```
//!
//! so thrust and torque stay finite and continuous at `J_max` and a stopped propeller
//! keeps its drag (`T ∝ V²`). Tabulate far enough for the flow angle to approach 90°
//! at the reference station (`J_max ≫ 0.75 π tan β_feather`, e.g. 20–40 when the
//! tables include the feathered blade angle). The torque there carries a regularised
//! sign `s(ω) = ω/√(ω² + ω_reg²)` so that a stopped propeller cannot be driven
//! backwards by a held coefficient. A negative `V` (flow from behind) is treated as
//! static (`J` clamped to 0).
//!
//! # Governor
//! A flyweight governor drives the pitch-change piston so as to hold the speed set by
//! the propeller lever. It is modelled as a PI law on the speed error that commands the
//! blade angle, followed by a first-order, rate-limited blade-angle actuator:
//!
//! ```text
//! e      = ω − ω_set(lever),       ω_set = ω_min + lever (ω_max − ω_min)
//! β_cmd  = clamp(β_i + Kp e, β_fine, β_coarse),    β̇_i = Ki e  (frozen when saturated)
//! β̇      = clamp((β_cmd − β)/τ, −β̇_max, +β̇_max)
//! ```
//!
//! An overspeed (`e > 0`) coarsens the blades, which raises the power absorbed and
//! slows the shaft. The integral is conditionally frozen (anti-windup) at the stops and
//! while the actuator is rate-limited in the direction the integral would push it.
//! When the feather command is set, the actuator drives the blades to `β_feather` at
//! the feathering rate and the integral holds; releasing it returns the blades to the
//! governed range at the normal rate (no unfeathering accumulator is modelled). The
//! governor acts whether or not the engine fires, so a failed, unfeathered engine
//! windmills with its blades on the fine stop — the high-drag case.

use crate::tables::{Breakpoints, GriddedTable};
use std::f64::consts::PI;
use std::sync::Arc;

/// Problems building a propeller or governor.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PropellerError {
    /// A parameter is out of its physical range.
    #[error("{field}: {problem}")]
    BadParameter {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The coefficient tables do not fit the model.
    #[error("propeller tables: {0}")]
    BadTables(String),
}

fn bad(field: &'static str, problem: impl Into<String>) -> PropellerError {
    PropellerError::BadParameter {
        field,
        problem: problem.into(),
    }
}

/// Default regularisation speed of the held-coefficient torque sign, rad/s.
pub const DEFAULT_REG_SPEED_RADPS: f64 = 1.0;

/// A propeller: geometry, inertia and the CT/CP tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Propeller {
    /// Diameter, m.
    pub diameter_m: f64,
    /// Number of blades (information only: the tables carry the aerodynamics).
    pub blades: u32,
    /// Polar moment of inertia about the shaft, kg·m².
    pub inertia_kgm2: f64,
    /// Regularisation speed of the torque sign beyond `J_max`, rad/s.
    pub reg_speed_radps: f64,
    ct: GriddedTable,
    cp: GriddedTable,
    j_max: f64,
}

/// The propeller's aerodynamic loads at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PropellerLoads {
    /// Thrust along the thrust axis, N (negative: drag).
    pub thrust_n: f64,
    /// Aerodynamic torque absorbed, N·m (negative: the airflow drives the shaft).
    pub torque_nm: f64,
    /// Advance ratio used for the tables (clamped to `[0, J_max]`).
    pub advance_ratio: f64,
    /// Thrust coefficient at that point.
    pub ct: f64,
    /// Power coefficient at that point.
    pub cp: f64,
}

impl Propeller {
    /// Builds a propeller. `ct` and `cp` must both be 2-D over the same breakpoint sets
    /// (advance ratio starting at 0 or above, then blade angle in rad), each with at
    /// least two points.
    pub fn new(
        diameter_m: f64,
        blades: u32,
        inertia_kgm2: f64,
        ct: GriddedTable,
        cp: GriddedTable,
    ) -> Result<Self, PropellerError> {
        if !(diameter_m.is_finite() && diameter_m > 0.0) {
            return Err(bad("diameter", "must be positive"));
        }
        if !(inertia_kgm2.is_finite() && inertia_kgm2 > 0.0) {
            return Err(bad("inertia", "must be positive"));
        }
        if ct.dims() != 2 || cp.dims() != 2 {
            return Err(PropellerError::BadTables(
                "CT and CP need 2 axes (advance ratio, blade angle)".into(),
            ));
        }
        for k in 0..2 {
            if ct.axes()[k].values() != cp.axes()[k].values() {
                return Err(PropellerError::BadTables(format!(
                    "CT and CP must share their breakpoints (axis {k} differs)"
                )));
            }
            if ct.axes()[k].len() < 2 {
                return Err(PropellerError::BadTables(format!(
                    "axis {k} needs at least two breakpoints"
                )));
            }
        }
        let j = ct.axes()[0].values();
        if j[0] < 0.0 {
            return Err(PropellerError::BadTables(
                "advance ratios must not be negative".into(),
            ));
        }
        let j_max = j[j.len() - 1];
        Ok(Self {
            diameter_m,
            blades,
            inertia_kgm2,
            reg_speed_radps: DEFAULT_REG_SPEED_RADPS,
            ct,
            cp,
            j_max,
        })
    }

    /// The thrust coefficient table.
    pub fn ct_table(&self) -> &GriddedTable {
        &self.ct
    }

    /// The power coefficient table.
    pub fn cp_table(&self) -> &GriddedTable {
        &self.cp
    }

    /// The advance-ratio breakpoints.
    pub fn advance_ratio_axis(&self) -> &Arc<Breakpoints> {
        &self.ct.axes()[0]
    }

    /// The blade-angle breakpoints, rad.
    pub fn blade_angle_axis(&self) -> &Arc<Breakpoints> {
        &self.ct.axes()[1]
    }

    /// `(CT, CP)` at an advance ratio and blade angle (bilinear, clamped; one cell
    /// search serves both tables).
    #[inline]
    pub fn coefficients(&self, advance_ratio: f64, blade_angle_rad: f64) -> (f64, f64) {
        self.coefficients_hinted(
            advance_ratio,
            blade_angle_rad,
            &mut super::EngineHints::default(),
        )
    }

    /// [`Self::coefficients`] with the cell search started from `hints` (updated; the
    /// result is the same).
    #[inline]
    pub fn coefficients_hinted(
        &self,
        advance_ratio: f64,
        blade_angle_rad: f64,
        hints: &mut super::EngineHints,
    ) -> (f64, f64) {
        let (i, tx) = self.ct.axes()[0].locate_hinted(advance_ratio, &mut hints.advance_ratio);
        let (j, ty) = self.ct.axes()[1].locate_hinted(blade_angle_rad, &mut hints.blade_angle);
        let nb = self.ct.axes()[1].len();
        (
            super::bilerp(self.ct.data(), nb, i, tx, j, ty),
            super::bilerp(self.cp.data(), nb, i, tx, j, ty),
        )
    }

    /// Thrust and torque for air density, axial airspeed, shaft speed and blade angle
    /// (see the module docs for the regime beyond `J_max`). Pure; no allocation.
    #[inline]
    pub fn loads(
        &self,
        density_kgm3: f64,
        v_axial_mps: f64,
        omega_radps: f64,
        blade_angle_rad: f64,
    ) -> PropellerLoads {
        let mut hints = super::EngineHints::default();
        self.loads_hinted(
            density_kgm3,
            v_axial_mps,
            omega_radps,
            blade_angle_rad,
            &mut hints,
        )
    }

    /// [`Self::loads`] with the table searches started from `hints` (updated; the result
    /// is the same).
    #[inline]
    pub fn loads_hinted(
        &self,
        density_kgm3: f64,
        v_axial_mps: f64,
        omega_radps: f64,
        blade_angle_rad: f64,
        hints: &mut super::EngineHints,
    ) -> PropellerLoads {
        let d = self.diameter_m;
        let n = omega_radps.max(0.0) / (2.0 * PI);
        let v = v_axial_mps.max(0.0);
        let d4 = d * d * d * d;
        if v < self.j_max * n * d {
            let j = v / (n * d);
            let (ct, cp) = self.coefficients_hinted(j, blade_angle_rad, hints);
            let rn2 = density_kgm3 * n * n;
            PropellerLoads {
                thrust_n: ct * rn2 * d4,
                torque_nm: cp * rn2 * d4 * d / (2.0 * PI),
                advance_ratio: j,
                ct,
                cp,
            }
        } else {
            let (ct, cp) = self.coefficients_hinted(self.j_max, blade_angle_rad, hints);
            let n_eff = v / (self.j_max * d);
            let rn2 = density_kgm3 * n_eff * n_eff;
            let sign = super::piston::regularised_sign(omega_radps, self.reg_speed_radps);
            PropellerLoads {
                thrust_n: ct * rn2 * d4,
                torque_nm: cp * rn2 * d4 * d / (2.0 * PI) * sign,
                advance_ratio: self.j_max,
                ct,
                cp,
            }
        }
    }
}

/// The constant-speed governor and the blade-angle actuator (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Governor {
    /// Speed set with the lever fully back (lever 0), rad/s.
    pub min_speed_radps: f64,
    /// Speed set with the lever fully forward (lever 1), rad/s.
    pub max_speed_radps: f64,
    /// Proportional gain, rad of blade angle per rad/s of speed error (= s).
    pub kp_s: f64,
    /// Integral gain, rad/s of blade-angle rate per rad/s of speed error.
    pub ki: f64,
    /// Time constant of the blade-angle actuator, s.
    pub actuator_time_constant_s: f64,
    /// Largest blade-angle rate while governing, rad/s.
    pub max_rate_radps: f64,
    /// Fine (low-pitch) stop, rad.
    pub fine_stop_rad: f64,
    /// Coarse (high-pitch) stop of the governed range, rad.
    pub coarse_stop_rad: f64,
    /// Feathered blade angle, rad (at or above the coarse stop).
    pub feather_rad: f64,
    /// Blade-angle rate while feathering, rad/s.
    pub feather_rate_radps: f64,
}

/// The governor's rates and command at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GovernorRates {
    /// Blade-angle rate, rad/s.
    pub d_blade_angle_radps: f64,
    /// Rate of the governor's integral state, rad/s.
    pub d_integral_radps: f64,
    /// The speed set point, rad/s.
    pub setpoint_radps: f64,
    /// The blade angle commanded (governed range or feather), rad.
    pub blade_angle_cmd_rad: f64,
}

impl Governor {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), PropellerError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(pos(self.min_speed_radps) && self.max_speed_radps >= self.min_speed_radps) {
            return Err(bad("governor speeds", "need 0 < min_speed <= max_speed"));
        }
        if !(self.kp_s.is_finite() && self.kp_s >= 0.0 && self.ki.is_finite() && self.ki >= 0.0) {
            return Err(bad("governor gains", "must be finite and not negative"));
        }
        if !pos(self.actuator_time_constant_s) {
            return Err(bad("actuator_time_constant", "must be positive"));
        }
        if !(pos(self.max_rate_radps) && pos(self.feather_rate_radps)) {
            return Err(bad("pitch rates", "must be positive"));
        }
        if !(self.fine_stop_rad.is_finite()
            && self.fine_stop_rad < self.coarse_stop_rad
            && self.coarse_stop_rad <= self.feather_rad
            && self.feather_rad.is_finite())
        {
            return Err(bad(
                "blade-angle stops",
                "need fine_stop < coarse_stop <= feather",
            ));
        }
        Ok(())
    }

    /// The speed set point for a lever position in [0, 1] (clamped), rad/s.
    #[inline]
    pub fn setpoint_radps(&self, lever: f64) -> f64 {
        self.min_speed_radps + lever.clamp(0.0, 1.0) * (self.max_speed_radps - self.min_speed_radps)
    }

    /// The blade-angle and integral rates for the lever, feather command and state.
    #[inline]
    pub fn rates(
        &self,
        lever: f64,
        feather: bool,
        omega_radps: f64,
        blade_angle_rad: f64,
        integral_rad: f64,
    ) -> GovernorRates {
        let setpoint = self.setpoint_radps(lever);
        if feather {
            let rate = ((self.feather_rad - blade_angle_rad) / self.actuator_time_constant_s)
                .clamp(-self.feather_rate_radps, self.feather_rate_radps);
            return GovernorRates {
                d_blade_angle_radps: rate,
                d_integral_radps: 0.0,
                setpoint_radps: setpoint,
                blade_angle_cmd_rad: self.feather_rad,
            };
        }
        let e = omega_radps - setpoint;
        let (lo, hi) = (self.fine_stop_rad, self.coarse_stop_rad);
        let cmd = (integral_rad + self.kp_s * e).clamp(lo, hi);
        // Out of feather the blades come back at the feathering rate.
        let max_rate = if blade_angle_rad > hi {
            self.feather_rate_radps
        } else {
            self.max_rate_radps
        };
        let raw = (cmd - blade_angle_rad) / self.actuator_time_constant_s;
        // Anti-windup: hold the integral at the stops and while the actuator is
        // rate-limited in the direction the integral would push it.
        let at_stop = (integral_rad >= hi && e > 0.0) || (integral_rad <= lo && e < 0.0);
        let rate_limited = raw.abs() > max_rate && raw * e > 0.0;
        let d_integral = if at_stop || rate_limited {
            0.0
        } else {
            self.ki * e
        };
        let rate = raw.clamp(-max_rate, max_rate);
        GovernorRates {
            d_blade_angle_radps: rate,
            d_integral_radps: d_integral,
            setpoint_radps: setpoint,
            blade_angle_cmd_rad: cmd,
        }
    }
}

//! A normally aspirated, direct-drive aircraft piston engine (e.g. the Lycoming
//! IO-360-A1B6 of the P68B: 200 hp at 2700 rpm), as a mean-value model.
//!
//! # Manifold pressure (throttle loss)
//! The throttle is an orifice that feeds the manifold; the cylinders draw from it. In a
//! mean-value engine model (Hendricks & Sorenson, *Mean value modelling of spark
//! ignition engines*, SAE 900616, 1990; Heywood, *Internal Combustion Engine
//! Fundamentals*, 1988, ch. 7) the two mass flows balance in the steady state:
//!
//! ```text
//! throttle (incompressible orifice):  ṁ = Cd A(τ) √(2 ρ_amb (p_amb − MAP))
//! cylinders (speed-density):          ṁ = η_v (MAP / (R T)) V_d ω / (4π)
//! ```
//!
//! With the manifold at ambient temperature `T`, and `x = MAP / p_amb`, both sides
//! reduce to `√(1 − x) / x = u` with
//!
//! ```text
//! u = (ω / ω_ref) · √(T0 / T) / a(τ),     a(τ) = a_idle + (a_full − a_idle) τ
//! x = 2 / (1 + √(1 + 4u²))                 (the positive root; x → 1 as ω → 0)
//! ```
//!
//! where `a` is the throttle's effective area in units that fold in `Cd`, `η_v`, `V_d`
//! and `R`. The two areas are **calibrated** from two figures an engine manual gives:
//! the full-throttle manifold pressure at rated speed and the closed-throttle manifold
//! pressure at idle, both at ISA sea level ([`ThrottleModel::from_calibration`]). The
//! model then predicts the throttle loss at any speed, throttle and temperature, and
//! reads ambient pressure when the engine is stopped. The effective area is taken as
//! linear in the lever position; a real linkage may differ. Ram recovery in the intake
//! is neglected.
//!
//! # Brake power
//! The data is the engine's **sea-level power map** `P_map(ω, MAP)`: brake power at
//! ISA sea level (exhaust back pressure `p0`, intake temperature `T0`) against speed
//! and manifold pressure, the left half of a Lycoming "sea level and altitude
//! performance" chart, best-power mixture. Away from sea level the map is corrected
//! the way those charts are used, split into its physical parts (Heywood 1988,
//! chs. 2 and 13: brake = gross indicated − pumping − friction):
//!
//! ```text
//! P_pump(Δp) = Δp · V_d ω / (4π)                 (pumping loop, pmep = p_exh − MAP)
//! P_fric     = fmep(ω) · V_d ω / (4π)            (friction mean effective pressure)
//! P_gross_SL = P_map(ω, MAP) + P_pump(p0 − MAP) + P_fric
//! P_gross    = P_gross_SL · (T0 / T_std) · √(T_std / T)       (charge temperature)
//! P_brake    = P_gross − P_pump(p_amb − MAP) − P_fric
//! ```
//!
//! `T_std = T0 (p_amb/p0)^0.190263` is the ISA temperature at the ambient pressure
//! altitude. The charge-temperature factor follows how the manufacturer's charts are
//! built and used: along the standard day the altitude curves scale with charge
//! density (`T0/T_std` at constant MAP), and a deviation from the standard temperature
//! is corrected by about 1 % per 10 °F (Lycoming operator's manuals, "Sea level and
//! altitude performance", step 6), which is the square-root law `√(T_std/T)` of SAE
//! J1349. The pressure lapse with altitude enters through `MAP` (throttle model
//! above), the lower back pressure at altitude through `P_pump`. At full throttle the
//! result follows the Gagg–Farrar rule `P/P0 = (σ − 0.12)/0.88` (Gagg & Farrar, 1934,
//! as given by Lowry, *Performance of Light Aircraft*, AIAA 1999) to within 2 % up to
//! 12 500 ft — a test checks this.
//!
//! Mixture is **not** an input: best-power mixture is assumed throughout.
//!
//! # Torque, off and failed engines
//! Running, the shaft torque is `P_gross / max(ω, ω_floor) − (Q_pump + Q_fric) s(ω)`.
//! Not firing (failed, or shut down: the physics is the same), only the losses act,
//! `Q = −(Q_pump + Q_fric) s(ω)`, so a windmilling engine absorbs power from the
//! propeller. `s(ω) = ω / √(ω² + ω_reg²)` is a regularised sign, so the loss torques
//! vanish smoothly at rest instead of chattering. A running engine below `ω_floor`
//! develops little torque (the map must go to zero power at zero speed); no starter is
//! modelled, so start the state at or above idle speed.
//!
//! # Fuel flow
//! `ṁ_fuel = isfc · max(P_gross, 0)` while running, with the indicated-specific
//! consumption derived at load from the brake-specific figure at the rated point
//! (`isfc = bsfc · P_brake / P_gross` there), so the engine still burns fuel at idle
//! where brake power is near zero.

use crate::environment::atmosphere::{AirState, P0_PA, T0_K};
use crate::tables::GriddedTable;
use std::f64::consts::PI;

/// Problems building a piston engine model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PistonError {
    /// A parameter is out of its physical range.
    #[error("{field}: {problem}")]
    BadParameter {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// A table does not have the axes the model needs.
    #[error("table `{table}`: {problem}")]
    BadTable {
        /// The table.
        table: String,
        /// What is wrong.
        problem: String,
    },
}

fn bad(field: &'static str, problem: impl Into<String>) -> PistonError {
    PistonError::BadParameter {
        field,
        problem: problem.into(),
    }
}

/// Exponent of the ISA troposphere's temperature–pressure relation, `R L / g0`.
const ISA_T_P_EXPONENT: f64 = 0.190_263;

/// Pressure ratio of the ISA tropopause (11 km), `(216.65/288.15)^(1/0.190263)`.
const ISA_TROPOPAUSE_P_RATIO: f64 = 0.223_361;

/// The charge-temperature factor `(T0/T_std) √(T_std/T)` of the module docs, computed
/// as `√(T0/T) · (T0/T_std)^½` with `(T0/T_std)^½ = (p/p0)^(−0.0951315)` in the
/// troposphere (held at the tropopause value above it).
#[inline]
pub fn charge_temperature_factor(air: &AirState) -> f64 {
    charge_temperature_factor_with(air, (T0_K / air.temperature_k).sqrt())
}

/// The factors of an engine's performance that depend on the ambient air alone: computed
/// once per evaluation for all the engines of an aircraft (they breathe the same air).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirFactors {
    /// `√(T0/T)`.
    pub sqrt_t0_over_t: f64,
    /// [`charge_temperature_factor`].
    pub charge_temperature_factor: f64,
}

impl AirFactors {
    /// The factors for `air`.
    #[inline]
    pub fn new(air: &AirState) -> Self {
        let sqrt_t0_over_t = (T0_K / air.temperature_k).sqrt();
        Self {
            sqrt_t0_over_t,
            charge_temperature_factor: charge_temperature_factor_with(air, sqrt_t0_over_t),
        }
    }
}

#[inline]
fn charge_temperature_factor_with(air: &AirState, sqrt_t0_over_t: f64) -> f64 {
    let ratio = (air.pressure_pa / P0_PA).max(ISA_TROPOPAUSE_P_RATIO);
    sqrt_t0_over_t * (-0.5 * ISA_T_P_EXPONENT * ratio.ln()).exp()
}

/// `ω / √(ω² + ω_reg²)`, the smooth sign of the loss torques; exactly ±1 (to within
/// 5·10⁻⁷) beyond `1000 ω_reg`, where the square root is skipped.
#[inline]
pub fn regularised_sign(omega_radps: f64, reg_radps: f64) -> f64 {
    if omega_radps.abs() > 1e3 * reg_radps {
        omega_radps.signum()
    } else {
        omega_radps / (omega_radps * omega_radps + reg_radps * reg_radps).sqrt()
    }
}

/// The throttle and intake: manifold pressure from lever, speed and ambient air
/// (see the module docs for the equations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrottleModel {
    /// Effective area at closed throttle (normalised, see the module docs).
    pub area_idle: f64,
    /// Effective area at full throttle (normalised).
    pub area_full: f64,
    /// The reference speed of the normalisation (the rated speed), rad/s.
    pub ref_speed_radps: f64,
}

impl ThrottleModel {
    /// Calibrates the two throttle areas from the full-throttle manifold pressure at
    /// rated speed and the closed-throttle manifold pressure at idle speed, both as
    /// fractions of ambient pressure at ISA sea level (e.g. 28.8 / 29.92 and 12 / 29.92).
    ///
    /// Inverts `x = 2/(1 + √(1 + 4u²))`: `u = √(1 − x)/x`, then `a = (ω/ω_ref)/u`.
    pub fn from_calibration(
        rated_speed_radps: f64,
        full_throttle_map_ratio: f64,
        idle_speed_radps: f64,
        idle_map_ratio: f64,
    ) -> Result<Self, PistonError> {
        if !(rated_speed_radps.is_finite() && rated_speed_radps > 0.0) {
            return Err(bad("rated_speed", "must be positive"));
        }
        if !(idle_speed_radps > 0.0 && idle_speed_radps < rated_speed_radps) {
            return Err(bad(
                "idle_speed",
                "must be positive and below the rated speed",
            ));
        }
        if !(full_throttle_map_ratio > 0.0 && full_throttle_map_ratio < 1.0) {
            return Err(bad(
                "full_throttle_manifold_pressure",
                format!(
                    "must be between 0 and the sea-level pressure (ratio {full_throttle_map_ratio})"
                ),
            ));
        }
        if !(idle_map_ratio > 0.0 && idle_map_ratio < full_throttle_map_ratio) {
            return Err(bad(
                "idle_manifold_pressure",
                "must be positive and below the full-throttle manifold pressure",
            ));
        }
        let u = |x: f64| (1.0 - x).sqrt() / x;
        let area_full = 1.0 / u(full_throttle_map_ratio);
        let area_idle = (idle_speed_radps / rated_speed_radps) / u(idle_map_ratio);
        if area_idle >= area_full {
            return Err(bad(
                "idle_manifold_pressure",
                "gives a closed-throttle area at least as large as the open-throttle area",
            ));
        }
        Ok(Self {
            area_idle,
            area_full,
            ref_speed_radps: rated_speed_radps,
        })
    }

    /// Manifold pressure, Pa, for a throttle position in [0, 1] (clamped), shaft speed
    /// (negative treated as zero) and the ambient air.
    #[inline]
    pub fn manifold_pressure_pa(&self, throttle: f64, omega_radps: f64, air: &AirState) -> f64 {
        self.manifold_pressure_with(
            throttle,
            omega_radps,
            air,
            (T0_K / air.temperature_k).sqrt(),
        )
    }

    #[inline]
    fn manifold_pressure_with(
        &self,
        throttle: f64,
        omega_radps: f64,
        air: &AirState,
        sqrt_t0_over_t: f64,
    ) -> f64 {
        let a = self.area_idle + (self.area_full - self.area_idle) * throttle.clamp(0.0, 1.0);
        let u = (omega_radps.max(0.0) / self.ref_speed_radps) * sqrt_t0_over_t / a;
        air.pressure_pa * 2.0 / (1.0 + (1.0 + 4.0 * u * u).sqrt())
    }
}

/// A piston engine's parameters (SI). Build with [`PistonEngine::new`], which checks
/// the tables and derives the fuel consumption constant.
#[derive(Debug, Clone, PartialEq)]
pub struct PistonEngine {
    /// Swept volume of all cylinders, m³ (IO-360: 361 in³ = 5.92 L).
    pub displacement_m3: f64,
    /// Rated (maximum continuous) speed, rad/s (IO-360-A: 2700 rpm).
    pub rated_speed_radps: f64,
    /// The throttle model.
    pub throttle: ThrottleModel,
    /// Sea-level brake power map (see [`PistonEngine::power_map`]).
    power_map: GriddedTable,
    /// Friction mean effective pressure (see [`PistonEngine::friction_mep`]).
    friction_mep: GriddedTable,
    /// Indicated-specific fuel consumption, kg/J (derived from the BSFC).
    pub isfc_kgpj: f64,
    /// Inertia of the engine's rotating parts about the shaft, kg·m².
    pub inertia_kgm2: f64,
    /// Speed below which a running engine's gross torque is taken as `P / ω_floor`,
    /// rad/s (default [`DEFAULT_FLOOR_SPEED_RADPS`]).
    pub floor_speed_radps: f64,
    /// Regularisation speed of the loss torques' sign, rad/s (default
    /// [`DEFAULT_REG_SPEED_RADPS`]).
    pub reg_speed_radps: f64,
}

/// Default `ω_floor`, rad/s (about 190 rpm).
pub const DEFAULT_FLOOR_SPEED_RADPS: f64 = 20.0;
/// Default regularisation speed of the friction sign, rad/s (about 10 rpm).
pub const DEFAULT_REG_SPEED_RADPS: f64 = 1.0;

/// What the engine delivers at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PistonOutputs {
    /// Manifold pressure, Pa.
    pub manifold_pressure_pa: f64,
    /// Shaft torque delivered to the propeller, N·m (negative: absorbs power).
    pub torque_nm: f64,
    /// Gross indicated power, W (zero when not firing).
    pub gross_power_w: f64,
    /// Fuel mass flow, kg/s.
    pub fuel_flow_kgps: f64,
}

impl PistonEngine {
    /// Builds an engine, checking the tables' shapes and deriving the indicated-specific
    /// fuel consumption from `bsfc_kgpj`, the brake-specific consumption at the rated
    /// point (rated speed, full throttle, ISA sea level).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        displacement_m3: f64,
        rated_speed_radps: f64,
        throttle: ThrottleModel,
        power_map: GriddedTable,
        friction_mep: GriddedTable,
        bsfc_kgpj: f64,
        inertia_kgm2: f64,
    ) -> Result<Self, PistonError> {
        if !(displacement_m3.is_finite() && displacement_m3 > 0.0) {
            return Err(bad("displacement", "must be positive"));
        }
        if !(rated_speed_radps.is_finite() && rated_speed_radps > 0.0) {
            return Err(bad("rated_speed", "must be positive"));
        }
        if !(bsfc_kgpj.is_finite() && bsfc_kgpj > 0.0) {
            return Err(bad("bsfc", "must be positive"));
        }
        if !(inertia_kgm2.is_finite() && inertia_kgm2 >= 0.0) {
            return Err(bad("inertia", "must not be negative"));
        }
        if power_map.dims() != 2 {
            return Err(PistonError::BadTable {
                table: power_map.name().to_string(),
                problem: format!(
                    "the power map needs 2 axes (speed, manifold pressure), it has {}",
                    power_map.dims()
                ),
            });
        }
        if power_map.axes().iter().any(|a| a.len() < 2) {
            return Err(PistonError::BadTable {
                table: power_map.name().to_string(),
                problem: "each axis of the power map needs at least two breakpoints".into(),
            });
        }
        if friction_mep.dims() != 1 {
            return Err(PistonError::BadTable {
                table: friction_mep.name().to_string(),
                problem: "the friction table needs 1 axis (speed)".into(),
            });
        }
        // Put both tables on the union of their speed breakpoints, so that one search
        // serves both. Both are piecewise linear in speed between their own breakpoints
        // (and clamped outside), so sampling them at the union reproduces them exactly.
        let mut speeds: Vec<f64> = power_map.axes()[0]
            .values()
            .iter()
            .chain(friction_mep.axes()[0].values())
            .copied()
            .collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        let speed_axis = std::sync::Arc::new(
            crate::tables::Breakpoints::new(power_map.axes()[0].name(), speeds.clone()).map_err(
                |e| PistonError::BadTable {
                    table: power_map.name().to_string(),
                    problem: e.to_string(),
                },
            )?,
        );
        let map_axis = power_map.axes()[1].clone();
        let mut data = Vec::with_capacity(speeds.len() * map_axis.len());
        for &w in &speeds {
            for &m in map_axis.values() {
                data.push(power_map.lookup2(w, m));
            }
        }
        let table_err = |e: crate::tables::TableError| PistonError::BadTable {
            table: "resampled".into(),
            problem: e.to_string(),
        };
        let power_map =
            GriddedTable::new(power_map.name(), vec![speed_axis.clone(), map_axis], data)
                .map_err(table_err)?;
        let fdata = speeds.iter().map(|&w| friction_mep.lookup1(w)).collect();
        let friction_mep =
            GriddedTable::new(friction_mep.name(), vec![speed_axis], fdata).map_err(table_err)?;
        let mut e = Self {
            displacement_m3,
            rated_speed_radps,
            throttle,
            power_map,
            friction_mep,
            isfc_kgpj: 0.0,
            inertia_kgm2,
            floor_speed_radps: DEFAULT_FLOOR_SPEED_RADPS,
            reg_speed_radps: DEFAULT_REG_SPEED_RADPS,
        };
        let air = crate::environment::Us1976::standard().at_geometric(0.0);
        let map = e
            .throttle
            .manifold_pressure_pa(1.0, rated_speed_radps, &air);
        let brake = e.power_map.lookup2(rated_speed_radps, map);
        let gross = e.gross_power_sl_w(rated_speed_radps, map);
        if !(brake > 0.0 && gross > 0.0) {
            return Err(PistonError::BadTable {
                table: e.power_map.name().to_string(),
                problem: format!(
                    "the power at the rated point ({:.0} rpm, full throttle, {:.1} inHg) is not positive",
                    rated_speed_radps / crate::units::RADPS_PER_RPM,
                    map / crate::units::PA_PER_INHG
                ),
            });
        }
        e.isfc_kgpj = bsfc_kgpj * brake / gross;
        Ok(e)
    }

    /// `V_d / (4π)`: mean effective pressure (Pa) to torque (N·m), four-stroke.
    #[inline]
    fn mep_to_torque(&self) -> f64 {
        self.displacement_m3 / (4.0 * PI)
    }

    /// Gross indicated power at ISA sea level for a speed and manifold pressure, W.
    fn gross_power_sl_w(&self, omega_radps: f64, map_pa: f64) -> f64 {
        let w = omega_radps.max(0.0);
        self.power_map.lookup2(w, map_pa)
            + (P0_PA - map_pa + self.friction_mep.lookup1(w)) * self.mep_to_torque() * w
    }

    /// The sea-level brake power map, W, over (shaft speed rad/s, manifold pressure
    /// Pa), ISA sea level, best-power mixture, clamped at its edges (it should span zero
    /// speed, where the power is zero, to above rated speed, and closed-throttle to
    /// above full-throttle manifold pressure). Stored on the union of its speed
    /// breakpoints and the friction table's (the same function).
    pub fn power_map(&self) -> &GriddedTable {
        &self.power_map
    }

    /// Friction mean effective pressure, Pa, over shaft speed (rad/s), 1-D, on the
    /// same speed breakpoints as [`PistonEngine::power_map`].
    pub fn friction_mep(&self) -> &GriddedTable {
        &self.friction_mep
    }

    /// Brake power at the rated point (rated speed, full throttle, ISA sea level), W.
    pub fn rated_power_w(&self) -> f64 {
        let air = crate::environment::Us1976::standard().at_geometric(0.0);
        let map = self
            .throttle
            .manifold_pressure_pa(1.0, self.rated_speed_radps, &air);
        self.power_map.lookup2(self.rated_speed_radps, map)
    }

    /// The engine at one instant: manifold pressure, shaft torque, power and fuel flow
    /// (see the module docs). Pure; no allocation. A shaft turning backwards
    /// (`ω ≤ 0`) does not fire.
    #[inline]
    pub fn evaluate(
        &self,
        throttle: f64,
        running: bool,
        omega_radps: f64,
        air: &AirState,
    ) -> PistonOutputs {
        self.evaluate_with(throttle, running, omega_radps, air, &AirFactors::new(air))
    }

    /// [`Self::evaluate`] with the air's factors computed by the caller (`factors` must be
    /// `AirFactors::new(air)`).
    #[inline]
    pub fn evaluate_with(
        &self,
        throttle: f64,
        running: bool,
        omega_radps: f64,
        air: &AirState,
        factors: &AirFactors,
    ) -> PistonOutputs {
        let mut hints = super::EngineHints::default();
        self.evaluate_hinted(throttle, running, omega_radps, air, factors, &mut hints)
    }

    /// [`Self::evaluate_with`] with the table searches started from `hints` (updated;
    /// the result is the same).
    #[inline]
    pub fn evaluate_hinted(
        &self,
        throttle: f64,
        running: bool,
        omega_radps: f64,
        air: &AirState,
        factors: &AirFactors,
        hints: &mut super::EngineHints,
    ) -> PistonOutputs {
        let sqrt_t = factors.sqrt_t0_over_t;
        let map = self
            .throttle
            .manifold_pressure_with(throttle, omega_radps, air, sqrt_t);
        let k = self.mep_to_torque();
        let w = omega_radps.abs();
        // One speed search for both tables (they share the speed axis).
        let (i, t) = self.friction_mep.axes()[0].locate_hinted(w, &mut hints.speed);
        let fmep = super::lerp(self.friction_mep.data(), i, t);
        let sign = regularised_sign(omega_radps, self.reg_speed_radps);
        let q_loss = ((air.pressure_pa - map).max(0.0) + fmep) * k * sign;
        // A shaft turning backwards does not fire.
        if running && omega_radps > 0.0 {
            let map_axis = &self.power_map.axes()[1];
            let (j, u) = map_axis.locate_hinted(map, &mut hints.manifold_pressure);
            let p_map = super::bilerp(self.power_map.data(), map_axis.len(), i, t, j, u);
            let gross = (p_map + (P0_PA - map + fmep) * k * w) * factors.charge_temperature_factor;
            PistonOutputs {
                manifold_pressure_pa: map,
                torque_nm: gross / omega_radps.max(self.floor_speed_radps) - q_loss,
                gross_power_w: gross,
                fuel_flow_kgps: self.isfc_kgpj * gross.max(0.0),
            }
        } else {
            PistonOutputs {
                manifold_pressure_pa: map,
                torque_nm: -q_loss,
                gross_power_w: 0.0,
                fuel_flow_kgps: 0.0,
            }
        }
    }
}

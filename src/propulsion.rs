//! Propulsion: piston engines driving constant-speed propellers.
//!
//! One *engine* here is a [`PistonEngine`] on a direct-drive shaft with a [`Propeller`]
//! whose blade angle a [`Governor`] sets. Its dynamics have three states
//! ([`EngineState`]): the shaft speed, the blade angle and the governor's integral.
//!
//! ```text
//! (I_engine + I_prop) ω̇ = Q_engine(throttle, ω, air, running) − Q_prop(ρ, V, ω, β)
//! β̇, β̇_i               = governor(lever, feather, ω, β, β_i)
//! ```
//!
//! [`derivative`] evaluates them (pure, no allocation), returning the state derivative
//! and everything the rest of the step needs ([`EngineOutputs`]): thrust, the two
//! torques, power, manifold pressure, fuel flow and the spin angular momentum. The
//! states are meant to be integrated by the vehicle's integrator alongside the rigid
//! body ([`EngineState`] implements [`OdeState`]).
//!
//! # Forces on the airframe
//! [`installed_forces`] turns the outputs into a force and a moment about the CG in
//! body axes for an [`EngineInstallation`] (hub position, thrust axis, sense of
//! rotation):
//!
//! ```text
//! f_body = T â
//! m_body = (r_hub − r_cg) × f_body − s Q_engine â           (torque reaction)
//! h_body = s (I_engine + I_prop) ω â                          (spin angular momentum)
//! ```
//!
//! with `â` the unit thrust axis and `s = +1` for a propeller turning clockwise seen
//! from behind (its spin vector points forward along `â`), `−1` otherwise. The engine
//! mount feels the reaction of the *engine's* torque: taking the airframe and rotor
//! together, `dH/dt` of the rotor is `(Q_engine − Q_prop) s â`, so the external
//! aerodynamic torque `−Q_prop s â` on the rotor leaves `−Q_engine s â` acting on the
//! airframe (Stevens & Lewis, *Aircraft Control and Simulation*, 2nd ed. 2003, for
//! the spinning-rotor term of the moment equation). The rigid-body equation then needs the gyroscopic
//! term: `I ω̇_b = M − ω_b × (I ω_b + Σ h_body)`. The thrust line is fixed along `â`:
//! no P-factor, propeller normal force or slipstream effects are modelled.
//!
//! # Wiring into the step
//! Per engine, keep an [`EngineState`] next to the rigid-body state and integrate both
//! with the same RK4 (the states are independent of the rigid body's except through
//! the inputs). At each derivative evaluation:
//!
//! 1. `v_axial_mps = inst.axial_airspeed_mps(&v_air_body, &omega_air_body, &cg_m)`;
//! 2. `let (d, out) = derivative(&model, &EngineInputs { throttle, prop_lever, running,
//!    feather, air, v_axial_mps }, &state)`;
//! 3. `let l = installed_forces(&inst, &out, &cg_m)`; add `l.f_body_n` to the body
//!    force, `l.m_body_nm` to the moment about the CG, and `l.h_body_kgm2ps` to the
//!    rotor angular momentum `h` of the moment equation, `I ω̇ = M − ω × (I ω + h)`;
//! 4. return `d` as the engine state's derivative.
//!
//! [`settle`] gives a settled engine state for initial conditions and trim.

pub mod bemt;
pub mod file;
pub mod piston;
pub mod propeller;

pub use piston::{PistonEngine, ThrottleModel};
pub use propeller::{Governor, Propeller};

use crate::dynamics::OdeState;
use crate::environment::AirState;
use nalgebra::Vector3;

/// Linear interpolation in `d` at a located interval `(i, t)` (from
/// [`crate::tables::Breakpoints::locate`]).
#[inline]
pub(crate) fn lerp(d: &[f64], i: usize, t: f64) -> f64 {
    if t == 0.0 {
        return d[i];
    }
    d[i] + t * (d[i + 1] - d[i])
}

/// Bilinear interpolation in row-major `d` (`n_fast` values per row) at located
/// intervals `(i, t)` (rows) and `(j, u)` (columns); both axes have two or more points.
#[inline]
pub(crate) fn bilerp(d: &[f64], n_fast: usize, i: usize, t: f64, j: usize, u: f64) -> f64 {
    let k = i * n_fast + j;
    let a = d[k] + u * (d[k + 1] - d[k]);
    let b = d[k + n_fast] + u * (d[k + n_fast + 1] - d[k + n_fast]);
    a + t * (b - a)
}

/// One engine-propeller-governor unit (immutable once built).
#[derive(Debug, Clone, PartialEq)]
pub struct PropulsionModel {
    /// The engine.
    pub engine: PistonEngine,
    /// The propeller.
    pub propeller: Propeller,
    /// The governor and blade-angle actuator.
    pub governor: Governor,
}

impl PropulsionModel {
    /// Total inertia on the shaft (engine rotating parts + propeller), kg·m².
    #[inline]
    pub fn shaft_inertia_kgm2(&self) -> f64 {
        self.engine.inertia_kgm2 + self.propeller.inertia_kgm2
    }
}

/// The inputs of one engine at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineInputs {
    /// Throttle lever, 0 (closed) to 1 (full); clamped.
    pub throttle: f64,
    /// Propeller lever, 0 (minimum governed speed) to 1 (maximum); clamped.
    pub prop_lever: f64,
    /// Whether the engine fires. `false` covers a failed engine and one shut down: the
    /// physics is the same (friction and pumping losses only; it windmills).
    pub running: bool,
    /// Feather command: drives the blades to the feather stop.
    pub feather: bool,
    /// Ambient air (temperature, pressure and density are used).
    pub air: AirState,
    /// Airspeed along the thrust axis, m/s (see [`EngineInstallation::axial_airspeed_mps`]).
    pub v_axial_mps: f64,
}

/// The integrated states of one engine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineState {
    /// Shaft speed, rad/s.
    pub omega_radps: f64,
    /// Blade angle (at the tables' reference station), rad.
    pub blade_angle_rad: f64,
    /// The governor's integral state, rad.
    pub governor_integral_rad: f64,
}

/// The time derivative of an [`EngineState`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineStateDerivative {
    /// Shaft acceleration, rad/s².
    pub d_omega_radps2: f64,
    /// Blade-angle rate, rad/s.
    pub d_blade_angle_radps: f64,
    /// Governor integral rate, rad/s.
    pub d_governor_integral_radps: f64,
}

impl EngineState {
    /// A state at a shaft speed and blade angle, with the governor integral at that
    /// blade angle (so a governed state starts without a transient in the command).
    pub fn new(omega_radps: f64, blade_angle_rad: f64) -> Self {
        Self {
            omega_radps,
            blade_angle_rad,
            governor_integral_rad: blade_angle_rad,
        }
    }

    /// `self + k · d`.
    #[inline]
    pub fn add_scaled(&self, d: &EngineStateDerivative, k: f64) -> Self {
        Self {
            omega_radps: self.omega_radps + k * d.d_omega_radps2,
            blade_angle_rad: self.blade_angle_rad + k * d.d_blade_angle_radps,
            governor_integral_rad: self.governor_integral_rad + k * d.d_governor_integral_radps,
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.omega_radps.is_finite()
            && self.blade_angle_rad.is_finite()
            && self.governor_integral_rad.is_finite()
    }
}

impl EngineStateDerivative {
    /// `self + w · d` (for the integrators' weighted sums).
    #[inline]
    pub fn accumulate(&mut self, d: &Self, w: f64) {
        self.d_omega_radps2 += w * d.d_omega_radps2;
        self.d_blade_angle_radps += w * d.d_blade_angle_radps;
        self.d_governor_integral_radps += w * d.d_governor_integral_radps;
    }
}

impl OdeState for EngineState {
    type Derivative = EngineStateDerivative;
    #[inline]
    fn add_scaled(&self, d: &EngineStateDerivative, k: f64) -> Self {
        EngineState::add_scaled(self, d, k)
    }
    #[inline]
    fn accumulate(acc: &mut EngineStateDerivative, d: &EngineStateDerivative, w: f64) {
        acc.accumulate(d, w);
    }
}

/// What one engine produces at one instant (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineOutputs {
    /// Propeller thrust along the thrust axis, N (negative: windmilling drag).
    pub thrust_n: f64,
    /// Torque the engine delivers to the shaft, N·m (negative when it absorbs power);
    /// its reaction acts on the airframe.
    pub engine_torque_nm: f64,
    /// Aerodynamic torque the propeller absorbs, N·m (negative when windmilling).
    pub propeller_torque_nm: f64,
    /// Engine brake (shaft) power, `Q_engine ω`, W.
    pub engine_power_w: f64,
    /// Power absorbed by the propeller, `Q_prop ω`, W.
    pub propeller_power_w: f64,
    /// Manifold pressure, Pa.
    pub manifold_pressure_pa: f64,
    /// Shaft speed, rad/s (see [`EngineOutputs::rpm`] for display).
    pub omega_radps: f64,
    /// Fuel mass flow, kg/s.
    pub fuel_flow_kgps: f64,
    /// Advance ratio used for the tables (clamped to the tables' range).
    pub advance_ratio: f64,
    /// Blade angle used for the tables (the state, clamped to the stops), rad.
    pub blade_angle_rad: f64,
    /// Thrust coefficient.
    pub ct: f64,
    /// Power coefficient.
    pub cp: f64,
    /// The governor's speed set point, rad/s.
    pub governor_setpoint_radps: f64,
    /// Spin angular momentum of the shaft and propeller, `(I_engine + I_prop) ω`,
    /// kg·m²/s (its direction comes from the installation).
    pub spin_momentum_kgm2ps: f64,
}

impl EngineOutputs {
    /// Shaft speed in revolutions per minute (a display unit).
    pub fn rpm(&self) -> f64 {
        self.omega_radps / crate::units::RADPS_PER_RPM
    }

    /// Propeller efficiency `η = J CT / CP` (0 when the propeller absorbs no power or
    /// the advance ratio is at the end of the tables).
    pub fn efficiency(&self) -> f64 {
        if self.cp > 1e-9 {
            (self.advance_ratio * self.ct / self.cp).max(0.0)
        } else {
            0.0
        }
    }
}

/// The engine state derivative and outputs at one instant (module docs). Pure; no
/// allocation; cannot fail (a NaN input gives NaN outputs for the step's check).
#[inline]
pub fn derivative(
    model: &PropulsionModel,
    inputs: &EngineInputs,
    state: &EngineState,
) -> (EngineStateDerivative, EngineOutputs) {
    derivative_with(model, inputs, state, &piston::AirFactors::new(&inputs.air))
}

/// Where an engine's table searches ended last time (working memory: see
/// [`crate::tables::Breakpoints::locate_hinted`]; it never changes a result).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EngineHints {
    /// The engine tables' speed axis.
    pub speed: u32,
    /// The power map's manifold-pressure axis.
    pub manifold_pressure: u32,
    /// The propeller tables' advance-ratio axis.
    pub advance_ratio: u32,
    /// The propeller tables' blade-angle axis.
    pub blade_angle: u32,
}

/// [`derivative`] with the air's factors computed by the caller, once for all the engines
/// of an aircraft (`factors` must be `AirFactors::new(&inputs.air)`; the result is the same).
#[inline]
pub fn derivative_with(
    model: &PropulsionModel,
    inputs: &EngineInputs,
    state: &EngineState,
    factors: &piston::AirFactors,
) -> (EngineStateDerivative, EngineOutputs) {
    derivative_hinted(model, inputs, state, factors, &mut EngineHints::default())
}

/// [`derivative_with`] with the table searches started from `hints` (updated): the same
/// result, found faster when the engine's state moved little since the last evaluation.
#[inline(always)]
pub fn derivative_hinted(
    model: &PropulsionModel,
    inputs: &EngineInputs,
    state: &EngineState,
    factors: &piston::AirFactors,
    hints: &mut EngineHints,
) -> (EngineStateDerivative, EngineOutputs) {
    let gov = &model.governor;
    let omega = state.omega_radps;
    let beta = state
        .blade_angle_rad
        .clamp(gov.fine_stop_rad, gov.feather_rad);
    let eng = model.engine.evaluate_hinted(
        inputs.throttle,
        inputs.running,
        omega,
        &inputs.air,
        factors,
        hints,
    );
    let prop = model.propeller.loads_hinted(
        inputs.air.density_kgm3,
        inputs.v_axial_mps,
        omega,
        beta,
        hints,
    );
    let inertia = model.shaft_inertia_kgm2();
    let rates = gov.rates(
        inputs.prop_lever,
        inputs.feather,
        omega,
        state.blade_angle_rad,
        state.governor_integral_rad,
    );
    (
        EngineStateDerivative {
            d_omega_radps2: (eng.torque_nm - prop.torque_nm) / inertia,
            d_blade_angle_radps: rates.d_blade_angle_radps,
            d_governor_integral_radps: rates.d_integral_radps,
        },
        EngineOutputs {
            thrust_n: prop.thrust_n,
            engine_torque_nm: eng.torque_nm,
            propeller_torque_nm: prop.torque_nm,
            engine_power_w: eng.torque_nm * omega,
            propeller_power_w: prop.torque_nm * omega,
            manifold_pressure_pa: eng.manifold_pressure_pa,
            omega_radps: omega,
            fuel_flow_kgps: eng.fuel_flow_kgps,
            advance_ratio: prop.advance_ratio,
            blade_angle_rad: beta,
            ct: prop.ct,
            cp: prop.cp,
            governor_setpoint_radps: rates.setpoint_radps,
            spin_momentum_kgm2ps: inertia * omega,
        },
    )
}

/// Integrates one engine alone at fixed inputs with RK4 for `duration_s` (step
/// `dt_s`) and returns the final state: a convenience to start a simulation or a trim
/// from a settled engine. Pure; no allocation.
pub fn settle(
    model: &PropulsionModel,
    inputs: &EngineInputs,
    initial: &EngineState,
    dt_s: f64,
    duration_s: f64,
) -> EngineState {
    let n = (duration_s / dt_s).ceil().max(0.0) as usize;
    let mut x = *initial;
    for _ in 0..n {
        x = crate::dynamics::Integrator::Rk4
            .step(&x, 0.0, dt_s, |_, _, s: &EngineState| {
                derivative(model, inputs, s).0
            })
            .0;
    }
    x
}

/// Which way a propeller turns, **seen from behind** (looking forward along the thrust
/// axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rotation {
    /// Clockwise seen from behind: the spin vector points forward along the thrust axis.
    Clockwise,
    /// Counter-clockwise seen from behind: the spin vector points aft.
    CounterClockwise,
}

impl Rotation {
    /// `+1` for clockwise (seen from behind), `−1` for counter-clockwise.
    #[inline]
    pub fn sense(self) -> f64 {
        match self {
            Rotation::Clockwise => 1.0,
            Rotation::CounterClockwise => -1.0,
        }
    }
}

/// Where and how an engine is mounted on the airframe.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineInstallation {
    /// Name (for reports and errors).
    pub name: String,
    /// Propeller hub (thrust point), structural frame (body axes FRD from the
    /// vehicle's datum), m.
    pub position_m: Vector3<f64>,
    /// Unit vector of the thrust axis, body axes (forward for a tractor: `(1, 0, 0)`).
    pub thrust_axis_body: Vector3<f64>,
    /// Sense of rotation, seen from behind.
    pub rotation: Rotation,
}

/// The loads one engine puts on the airframe, body axes, about the CG.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InstalledLoads {
    /// Force, body axes, N.
    pub f_body_n: Vector3<f64>,
    /// Moment about the CG, body axes, N·m (thrust offset plus torque reaction).
    pub m_body_nm: Vector3<f64>,
    /// Spin angular momentum of the rotor, body axes, kg·m²/s: add `−ω_body × h_body`
    /// to the moment equation.
    pub h_body_kgm2ps: Vector3<f64>,
}

impl EngineInstallation {
    /// The airspeed along the thrust axis at the hub, m/s: `(v_air + ω × r) · â` with
    /// `v_air_body_mps` the CG's velocity relative to the air mass and `ω` the body
    /// rate relative to the air mass, body axes.
    #[inline]
    pub fn axial_airspeed_mps(
        &self,
        v_air_body_mps: &Vector3<f64>,
        omega_air_body_radps: &Vector3<f64>,
        cg_m: &Vector3<f64>,
    ) -> f64 {
        let r = self.position_m - cg_m;
        (v_air_body_mps + omega_air_body_radps.cross(&r)).dot(&self.thrust_axis_body)
    }
}

/// The force, moment about the CG and spin angular momentum of one installed engine,
/// body axes (module docs). `cg_m` is the CG in the structural frame.
#[inline]
pub fn installed_forces(
    inst: &EngineInstallation,
    out: &EngineOutputs,
    cg_m: &Vector3<f64>,
) -> InstalledLoads {
    let axis = inst.thrust_axis_body;
    let s = inst.rotation.sense();
    let f_body_n = axis * out.thrust_n;
    let r = inst.position_m - cg_m;
    InstalledLoads {
        f_body_n,
        m_body_nm: r.cross(&f_body_n) - axis * (s * out.engine_torque_nm),
        h_body_kgm2ps: axis * (s * out.spin_momentum_kgm2ps),
    }
}

#[cfg(test)]
mod tests;

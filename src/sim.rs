//! The step: the one place where the stages of the flow are wired together, in order.
//!
//! One derivative evaluation ([`evaluate`]) runs these stages, each a pure function whose
//! inputs are built explicitly from the outputs of the stages before it:
//!
//! 1. **Attitude**: `c_ecef_to_body` from the quaternion.
//! 2. **Position**: geodetic latitude/longitude (as sines and cosines) and height, and
//!    the local NED frame.
//! 3. **Environment**: the air at that position ([`Environment::air_at`]): atmosphere and
//!    wind.
//! 4. **Air-relative kinematics**: body aerodynamic velocity, airspeed, alpha, beta,
//!    dynamic pressure, Mach, body rates relative to the air mass.
//! 5. **Aerodynamics**: coefficients (tables or DAVE-ML), then forces and moments in body
//!    axes about the moment reference point.
//! 6. **Propulsion**: engine forces and moments, and the rates of the engine states.
//! 7. **Landing gear**: contact forces of the gear on the terrain.
//! 8. **Sum about the CG**: forces and moments transferred from their points of
//!    application to the centre of mass, plus the gyroscopic moment of the rotors.
//! 9. **Equations of motion**: gravitation, Coriolis and centripetal terms, rigid-body
//!    accelerations, quaternion rate.
//!
//! [`Simulation::step`] integrates with the configured fixed-step [`Integrator`] and then
//! checks the state: a non-finite value is an error naming the stage that produced it,
//! never a silent NaN. Nothing here performs I/O, reads a clock or allocates.
//!
//! The integrator's stages use the same function as the outputs, compiled without the
//! diagnostics nobody reads inside a step (`FULL = false`): one code path, two builds.
//! They also start stages 2 and 3 from an [`Anchor`] (exact conversions at a point within
//! 200 m), which replaces the square roots, divisions, logarithm and exponential of the
//! exact position and atmosphere by series that agree with them to rounding. So do
//! [`Simulation::evaluate`] and [`Simulation::kinematics`], the outputs and the
//! autopilot's measurements, once the first step has made an anchor. In the stages the
//! anchored position gives the height first, and the latitude and longitude only where
//! they are read: by an environment that is not height-only
//! ([`Environment::HEIGHT_ONLY`]), to turn a wind into body axes, by the gear near the
//! ground. A vehicle without engine states integrates its rigid body alone.

use crate::aero::kinematics as kin;
use crate::aero::{AeroCoefficients, AeroVar, AeroVars, ForceAxes};
use crate::aircraft::{AeroModel, Controls, Propulsion, Scratch, VehicleModel};
use crate::dynamics::{
    Integrator, OdeState, RigidBodyDerivative, RigidBodyState, rigid_body_derivative,
};
use crate::earth::{EarthModel, Geodetic, GeodeticAnchor, GeodeticTrig};
use crate::environment::AtmosphereAnchor;
use crate::environment::{AirSample, Environment};
use crate::math::{Euler, Quat, dcm_to_euler};
use nalgebra::{Matrix3, Vector3};

/// Most integrated states a vehicle may carry besides the rigid body (engine spool,
/// propeller speed, blade angle, ...).
pub const MAX_AUX: usize = 12;

/// How a simulation is run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The earth model.
    pub earth: EarthModel,
    /// The integration scheme.
    pub integrator: Integrator,
    /// The fixed step, s.
    pub dt_s: f64,
    /// When false, aerodynamic forces and moments are zero (NESC cases 1 and 2 fly their
    /// vehicles "without drag" / "without damping" this way).
    pub aero_enabled: bool,
    /// Elevation of the (flat) terrain above the ellipsoid, m: sets the height above
    /// ground for ground effect and landing gear.
    pub terrain_elevation_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            earth: EarthModel::wgs84(),
            integrator: Integrator::Rk4,
            dt_s: 1.0 / 120.0,
            aero_enabled: true,
            terrain_elevation_m: 0.0,
        }
    }
}

/// The integrated state of a vehicle: the rigid body and the vehicle's own states.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Position, velocity, attitude, body rates.
    pub body: RigidBodyState,
    /// Engine and other states; the first [`Propulsion::state_count`] are used. For a
    /// DAVE-ML engine with spool-up: `aux[0]` = delivered power, percent.
    pub aux: [f64; MAX_AUX],
}

/// The time derivative of a [`VehicleState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleDerivative {
    /// Rigid-body part.
    pub body: RigidBodyDerivative,
    /// Rates of the auxiliary states.
    pub aux: [f64; MAX_AUX],
    /// Not integrated: the rates of the flow angles at the evaluated state (α̇, β̇, rad/s),
    /// computed when the model has α̇ or β̇ terms. The simulation feeds the values of a
    /// step's first stage to the next step's α̇/β̇ terms (as JSBSim uses the previous
    /// frame's α̇).
    pub flow_rates_radps: [f64; 2],
}

impl VehicleState {
    /// A state with no auxiliary states set.
    pub fn from_body(body: RigidBodyState) -> Self {
        Self {
            body,
            aux: [0.0; MAX_AUX],
        }
    }

    /// The first non-finite part, if any.
    pub fn non_finite_part(&self) -> Option<&'static str> {
        self.body
            .non_finite_part()
            .or_else(|| (!self.aux.iter().all(|x| x.is_finite())).then_some("engine state"))
    }
}

impl OdeState for VehicleState {
    type Derivative = VehicleDerivative;
    #[inline]
    fn add_scaled(&self, d: &VehicleDerivative, k: f64) -> Self {
        let mut aux = self.aux;
        for (a, da) in aux.iter_mut().zip(&d.aux) {
            *a += k * da;
        }
        Self {
            body: self.body.add_scaled(&d.body, k),
            aux,
        }
    }
    #[inline]
    fn accumulate(acc: &mut VehicleDerivative, d: &VehicleDerivative, w: f64) {
        RigidBodyDerivative::accumulate(&mut acc.body, &d.body, w);
        for (a, da) in acc.aux.iter_mut().zip(&d.aux) {
            *a += w * da;
        }
    }
    #[inline]
    fn renormalize(&mut self) {
        self.body.renormalize();
    }
}

/// Everything one derivative evaluation computed: the derivative itself and the
/// per-stage outputs (the quantities the paper's methods return), for diagnostics,
/// recording and the federation mapping. SI units, frames in the names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Simulation time of the evaluated state, s.
    pub t_s: f64,
    /// Geodetic position (sines/cosines) and height of the CG.
    pub pos: GeodeticTrig,
    /// ECEF to body DCM.
    pub c_ecef_to_body: Matrix3<f64>,
    /// ECEF to local NED DCM.
    pub c_ecef_to_ned: Matrix3<f64>,
    /// The air at the CG.
    pub air: AirSample,
    /// Velocity relative to the earth, body axes, m/s.
    pub v_body_mps: Vector3<f64>,
    /// Velocity relative to the air mass, body axes, m/s.
    pub v_air_body_mps: Vector3<f64>,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Angle of attack, rad.
    pub alpha_rad: f64,
    /// Sideslip, rad.
    pub beta_rad: f64,
    /// Mach number.
    pub mach: f64,
    /// Dynamic pressure, Pa.
    pub qbar_pa: f64,
    /// Body rates relative to the air mass (here: to the earth), body axes, rad/s.
    pub omega_air_body_radps: Vector3<f64>,
    /// The aerodynamic coefficients.
    pub coefficients: AeroCoefficients,
    /// Lift (wind axes), N.
    pub lift_n: f64,
    /// Drag, N.
    pub drag_n: f64,
    /// Side force, N.
    pub side_force_n: f64,
    /// Aerodynamic force, body axes, N.
    pub f_aero_body_n: Vector3<f64>,
    /// Aerodynamic moment about the CG, body axes, N·m.
    pub m_aero_body_nm: Vector3<f64>,
    /// Propulsive force, body axes, N.
    pub f_prop_body_n: Vector3<f64>,
    /// Propulsive moment about the CG, body axes, N·m.
    pub m_prop_body_nm: Vector3<f64>,
    /// Delivered engine power, percent of the engine model's scale (DAVE-ML engines).
    pub power_pct: f64,
    /// Piston engine outputs, per engine (the first `engine_count` of the model).
    pub engines: [crate::propulsion::EngineOutputs; crate::aircraft::MAX_ENGINES],
    /// Landing-gear force, body axes, N.
    pub f_gear_body_n: Vector3<f64>,
    /// Landing-gear moment about the CG, body axes, N·m.
    pub m_gear_body_nm: Vector3<f64>,
    /// Landing-gear contact states, when the vehicle has gear.
    pub gear: Option<crate::gear::GearOutputs>,
    /// Gravitational acceleration, ECEF axes, m/s².
    pub gravitation_ecef_mps2: Vector3<f64>,
    /// The state derivative.
    pub derivative: VehicleDerivative,
}

impl Evaluation {
    /// Geodetic latitude, longitude (rad) and height (m).
    pub fn geodetic(&self) -> Geodetic {
        self.pos.to_geodetic()
    }

    /// Velocity relative to the earth, NED axes, m/s.
    pub fn v_ned_mps(&self, state: &RigidBodyState) -> Vector3<f64> {
        self.c_ecef_to_ned * state.v_ecef_mps
    }

    /// Euler angles of the body relative to the local NED frame.
    pub fn euler_ned_to_body(&self) -> Euler {
        dcm_to_euler(&(self.c_ecef_to_body * self.c_ecef_to_ned.transpose()))
    }

    /// Total non-gravitational force, body axes, N.
    pub fn f_total_body_n(&self) -> Vector3<f64> {
        self.f_aero_body_n + self.f_prop_body_n + self.f_gear_body_n
    }

    /// Whether any wheel carries weight.
    pub fn on_ground(&self) -> bool {
        self.gear.as_ref().is_some_and(|g| g.weight_on_wheels())
    }

    /// Load factor along body -z (g), from the non-gravitational force.
    pub fn nz_g(&self, mass_kg: f64) -> f64 {
        -self.f_total_body_n().z / (mass_kg * crate::units::G0_MPS2)
    }

    /// Body-axis acceleration relative to the earth as seen in the body frame
    /// (`u̇, v̇, ẇ`), m/s².
    pub fn body_accel_mps2(&self, state: &RigidBodyState, earth: &EarthModel) -> Vector3<f64> {
        let w_be = state.omega_body_radps - self.c_ecef_to_body * earth.omega_ecef_radps();
        kin::body_accelerations(
            &self.c_ecef_to_body,
            &self.derivative.body.d_v_ecef_mps2,
            &w_be,
            &self.v_body_mps,
        )
    }
}

/// A non-finite value appeared: which stage produced it, at which time and RK stage.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("non-finite {what} from the {stage} stage at t = {t_s} s (integrator stage {rk_stage})")]
pub struct StepError {
    /// The stage of the flow whose output was first non-finite.
    pub stage: &'static str,
    /// The quantity.
    pub what: &'static str,
    /// Simulation time of the evaluation, s.
    pub t_s: f64,
    /// Integrator stage (0..4 for RK4), or 4 for the state after the step.
    pub rk_stage: usize,
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// The inputs of an evaluation besides the state: control positions, the flow-angle
/// rates the α̇/β̇ terms use (see [`VehicleDerivative::flow_rates_radps`]) and the
/// turbulence of the air mass, all held for the step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepInputs {
    /// Control positions.
    pub controls: Controls,
    /// α̇ and β̇, rad/s.
    pub flow_rates_radps: [f64; 2],
    /// Turbulence: the air mass's gust velocity and rotation, body axes.
    pub gust: crate::environment::turbulence::Gust,
}

/// Exact conversions at one point that the step's evaluations near it start from: the
/// geodetic position ([`GeodeticAnchor`]) and the atmosphere ([`AtmosphereAnchor`]).
/// Evaluations within [`GeodeticAnchor::RADIUS_M`] of it convert positions by series
/// (no square root or division) and carry the atmosphere by series (no logarithm or
/// exponential); both agree with the exact conversions to far below the check cases'
/// tolerances (1e-8 m, 1e-11 in sines and cosines, 1e-14 relative in the air: see the
/// tests of [`crate::earth`] and [`crate::environment::atmosphere`]). A
/// [`Simulation`] keeps one and renews it when the vehicle has moved farther. Being
/// state, it is also why a simulation restarted from a copy of its state (anchored
/// afresh) can differ from the uninterrupted run in the last digits (at most 1.7e-12
/// relative over the NESC cases 1 to 10, which is what the anchors changed there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// The position.
    pub geodetic: GeodeticAnchor,
    /// The atmosphere at its height, when the environment has an anchored evaluation.
    pub atmosphere: Option<AtmosphereAnchor>,
}

impl Anchor {
    /// An anchor at an ECEF point.
    pub fn new<E: Environment>(earth: &EarthModel, env: &E, r_ecef_m: &Vector3<f64>) -> Self {
        let geodetic = earth.geodetic_anchor(r_ecef_m);
        Self {
            atmosphere: env.atmosphere_anchor(geodetic.trig.alt_m),
            geodetic,
        }
    }
}

/// One derivative evaluation of a vehicle at a state, with every diagnostic output
/// (the stages of the module docs).
#[inline]
pub fn evaluate<E: Environment>(
    model: &VehicleModel,
    cfg: &SimConfig,
    env: &E,
    inputs: &StepInputs,
    t_s: f64,
    state: &VehicleState,
    scratch: &mut Scratch,
) -> Evaluation {
    evaluate_impl::<E, true>(
        model,
        cfg,
        env,
        inputs,
        t_s,
        &state.body,
        &state.aux,
        true,
        None,
        scratch,
    )
}

/// What stages 1 to 4 of an evaluation give: attitude, position, the air, and the
/// kinematics relative to the earth and to the air mass. All an autopilot's or a
/// display's measurements need, without the forces ([`Simulation::kinematics`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirKinematics {
    /// Geodetic position (sines/cosines) and height of the CG.
    pub pos: GeodeticTrig,
    /// ECEF to body DCM.
    pub c_ecef_to_body: Matrix3<f64>,
    /// ECEF to local NED DCM.
    pub c_ecef_to_ned: Matrix3<f64>,
    /// The air at the CG.
    pub air: AirSample,
    /// Velocity relative to the earth, body axes, m/s.
    pub v_body_mps: Vector3<f64>,
    /// Velocity relative to the air mass (wind and gust removed), body axes, m/s.
    pub v_air_body_mps: Vector3<f64>,
    /// Airspeed and the flow angles' sines and cosines.
    pub flow: kin::FlowTrig,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Angle of attack, rad (0 when not computed: see [`air_kinematics`]).
    pub alpha_rad: f64,
    /// Sideslip, rad (0 when not computed).
    pub beta_rad: f64,
    /// Dynamic pressure, Pa.
    pub qbar_pa: f64,
    /// Mach number.
    pub mach: f64,
    /// The earth's rotation rate, body axes, rad/s.
    pub w_ie_body: Vector3<f64>,
    /// Body rates relative to the earth, body axes, rad/s.
    pub omega_be_body_radps: Vector3<f64>,
    /// Body rates relative to the air mass (gust rotation removed), body axes, rad/s.
    pub omega_air_body_radps: Vector3<f64>,
}

impl AirKinematics {
    /// Velocity relative to the earth, NED axes, m/s.
    pub fn v_ned_mps(&self, state: &RigidBodyState) -> Vector3<f64> {
        self.c_ecef_to_ned * state.v_ecef_mps
    }

    /// Euler angles of the body relative to the local NED frame.
    pub fn euler_ned_to_body(&self) -> Euler {
        dcm_to_euler(&(self.c_ecef_to_body * self.c_ecef_to_ned.transpose()))
    }
}

/// Stages 1 to 4 of an evaluation (module docs) for a body state in a gust. `anchor`:
/// exact conversions at a nearby point, which make the position and atmosphere stages
/// cheaper without losing accuracy ([`Anchor`]); `angles`: whether alpha and beta themselves are computed (two
/// `atan2`; their sines and cosines always are).
#[inline(always)]
pub fn air_kinematics<E: Environment>(
    cfg: &SimConfig,
    env: &E,
    gust: &crate::environment::turbulence::Gust,
    t_s: f64,
    body: &RigidBodyState,
    anchor: Option<&Anchor>,
    angles: bool,
) -> AirKinematics {
    air_kinematics_impl(cfg, env, gust, t_s, body, anchor, angles, true, true)
}

/// The geodetic position of a stage: from the anchor when it serves, exactly otherwise.
#[inline(always)]
fn stage_position(cfg: &SimConfig, body: &RigidBodyState, anchor: Option<&Anchor>) -> GeodeticTrig {
    anchor
        .and_then(|a| {
            cfg.earth
                .ecef_to_geodetic_trig_anchored(&body.pos_ecef_m, &a.geodetic)
        })
        .unwrap_or_else(|| cfg.earth.ecef_to_geodetic_trig(&body.pos_ecef_m))
}

/// [`air_kinematics`]; `positions`: whether `pos` and `c_ecef_to_ned` are wanted. When
/// not, and the environment is height-only ([`Environment::HEIGHT_ONLY`]), only
/// `pos.alt_m` is the stage's: its latitude and longitude (and `c_ecef_to_ned`) are the
/// anchor's. `flow_trig`: whether the flow angles' sines and cosines are wanted (when
/// not, `flow` has the airspeed only: see [`kin::flow_airspeed_only`]).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn air_kinematics_impl<E: Environment>(
    cfg: &SimConfig,
    env: &E,
    gust: &crate::environment::turbulence::Gust,
    t_s: f64,
    body: &RigidBodyState,
    anchor: Option<&Anchor>,
    angles: bool,
    positions: bool,
    flow_trig: bool,
) -> AirKinematics {
    // 1. Attitude.
    let c_ecef_to_body = body.q_ecef_to_body.to_dcm();
    // 2. Position and local frame. From the anchor, the height comes first and the
    // latitude and longitude only where they are read: by the outputs (`positions`), by
    // an environment that is not height-only, by a wind to turn into body axes.
    let near = anchor.and_then(|a| {
        cfg.earth
            .anchored_offset(&body.pos_ecef_m, &a.geodetic)
            .map(|o| (o, &a.geodetic))
    });
    let pos = match near {
        Some((o, g)) if E::HEIGHT_ONLY && !positions => GeodeticTrig {
            alt_m: o.alt_m,
            ..g.trig
        },
        Some((o, g)) => o.trig(g),
        None => cfg.earth.ecef_to_geodetic_trig(&body.pos_ecef_m),
    };
    // 3. Environment.
    let air = match anchor.and_then(|a| a.atmosphere.as_ref()) {
        Some(a) => env.air_near(&pos, t_s, a),
        None => env.air_at(&pos, t_s),
    };
    // 4. Air-relative kinematics.
    let v_body_mps = c_ecef_to_body * body.v_ecef_mps;
    let wind = &air.wind_ned_mps;
    let v_air_body_mps = if wind.x == 0.0 && wind.y == 0.0 && wind.z == 0.0 {
        v_body_mps - gust.v_gust_body_mps
    } else {
        let c_ecef_to_ned = if positions {
            pos
        } else {
            stage_position(cfg, body, anchor)
        }
        .c_ecef_to_ned();
        let wind_body_mps =
            c_ecef_to_body * (c_ecef_to_ned.transpose() * wind) + gust.v_gust_body_mps;
        kin::body_aero_velocity(&v_body_mps, &wind_body_mps)
    };
    let flow = if flow_trig {
        kin::flow_trig(&v_air_body_mps)
    } else {
        kin::flow_airspeed_only(&v_air_body_mps)
    };
    let tas_mps = flow.tas_mps;
    let (alpha_rad, beta_rad) = if angles {
        (kin::alpha(&v_air_body_mps), kin::beta(&v_air_body_mps))
    } else {
        (0.0, 0.0)
    };
    let qbar_pa = kin::dynamic_pressure(air.air.density_kgm3, tas_mps);
    let mach = kin::mach(tas_mps, air.air.speed_of_sound_mps);
    // The earth's rate in body axes: C · (0, 0, Ω) is Ω times the third column.
    let w_ie_body = c_ecef_to_body.column(2) * cfg.earth.omega_radps;
    let omega_be_body_radps = body.omega_body_radps - w_ie_body;
    let omega_air_body_radps = omega_be_body_radps - gust.omega_gust_body_radps;
    AirKinematics {
        pos,
        c_ecef_to_body,
        c_ecef_to_ned: pos.c_ecef_to_ned(),
        air,
        v_body_mps,
        v_air_body_mps,
        flow,
        tas_mps,
        alpha_rad,
        beta_rad,
        qbar_pa,
        mach,
        w_ie_body,
        omega_be_body_radps,
        omega_air_body_radps,
    }
}

/// The aerodynamic loads of coefficients `c`: the coefficients, the body force (N), the
/// moment about the moment reference point (N·m) and drag, side force and lift (N; in
/// the stages only for wind-axes coefficients).
#[inline(always)]
fn aero_loads<const FULL: bool>(
    model: &VehicleModel,
    c: AeroCoefficients,
    qbar_pa: f64,
    flow: &kin::FlowTrig,
) -> (AeroCoefficients, Vector3<f64>, Vector3<f64>, [f64; 3]) {
    let r = &model.reference;
    let qs = qbar_pa * r.area_m2;
    let wind_axes = flow.wind_axes();
    let mut f_aero_body_n = Vector3::zeros();
    let mut wind_forces_n = [0.0; 3];
    // A model of moments only has no force to turn into body axes (its force
    // coefficients are zero): the stages skip the flow angles' trigonometry.
    match model.aero.force_axes() {
        _ if !(FULL || model.aero_forces_needed) => {}
        ForceAxes::Wind => {
            let drag_n = kin::drag(qbar_pa, r.area_m2, c.force[0]);
            let side_force_n = kin::side_force(qbar_pa, r.area_m2, c.force[1]);
            let lift_n = kin::lift(qbar_pa, r.area_m2, c.force[2]);
            f_aero_body_n = kin::wind_to_body_force(&wind_axes, drag_n, side_force_n, lift_n);
            wind_forces_n = [drag_n, side_force_n, lift_n];
        }
        ForceAxes::Body => {
            f_aero_body_n = Vector3::new(c.force[0], c.force[1], c.force[2]) * qs;
            if FULL {
                wind_forces_n = kin::body_to_wind_force(&wind_axes, &f_aero_body_n);
            }
        }
    }
    let m_aero_mrc_nm = Vector3::new(
        qs * r.span_m * c.moment[0],
        qs * r.chord_m * c.moment[1],
        qs * r.span_m * c.moment[2],
    );
    (c, f_aero_body_n, m_aero_mrc_nm, wind_forces_n)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn evaluate_impl<E: Environment, const FULL: bool>(
    model: &VehicleModel,
    cfg: &SimConfig,
    env: &E,
    inputs: &StepInputs,
    t_s: f64,
    body: &RigidBodyState,
    aux: &[f64; MAX_AUX],
    engine_states: bool,
    anchor: Option<&Anchor>,
    scratch: &mut Scratch,
) -> Evaluation {
    let controls = &inputs.controls;
    let aero_on = cfg.aero_enabled && !matches!(model.aero, AeroModel::None);
    let angles = FULL || (aero_on && model.flow_angles_needed);
    // Stages 1 to 4.
    let AirKinematics {
        pos,
        c_ecef_to_body,
        c_ecef_to_ned,
        air,
        v_body_mps,
        v_air_body_mps,
        flow,
        tas_mps,
        alpha_rad,
        beta_rad,
        qbar_pa,
        mach,
        w_ie_body,
        omega_be_body_radps,
        omega_air_body_radps,
    } = air_kinematics_impl(
        cfg,
        env,
        &inputs.gust,
        t_s,
        body,
        anchor,
        angles,
        FULL,
        FULL || (aero_on && model.aero_forces_needed),
    );
    // The stages of a vehicle that does not read it are spared the speed of sound.
    let mach = if FULL || model.mach_needed { mach } else { 0.0 };

    // 5. Aerodynamics (about the moment reference point).
    let r = &model.reference;
    let mut coefficients = AeroCoefficients::default();
    let mut f_aero_body_n = Vector3::zeros();
    let mut m_aero_mrc_nm = Vector3::zeros();
    let (mut lift_n, mut drag_n, mut side_force_n) = (0.0, 0.0, 0.0);
    if aero_on {
        let mut vars = AeroVars::default();
        vars.set(AeroVar::Alpha, alpha_rad);
        vars.set(AeroVar::Beta, beta_rad);
        vars.set(AeroVar::AbsBeta, beta_rad.abs());
        vars.set(AeroVar::Mach, mach);
        vars.set(AeroVar::Tas, tas_mps);
        vars.set(AeroVar::Qbar, qbar_pa);
        vars.set(AeroVar::AltMsl, pos.alt_m);
        if r.span_m > 0.0 && (FULL || model.height_over_span_needed) {
            vars.set(
                AeroVar::HeightAglOverSpan,
                (pos.alt_m - cfg.terrain_elevation_m) / r.span_m,
            );
        }
        vars.set(AeroVar::P, omega_air_body_radps.x);
        vars.set(AeroVar::Q, omega_air_body_radps.y);
        vars.set(AeroVar::R, omega_air_body_radps.z);
        if tas_mps > kin::MIN_AIRSPEED_MPS {
            let k_b = r.span_m / (2.0 * tas_mps);
            let k_c = r.chord_m / (2.0 * tas_mps);
            vars.set(AeroVar::PHat, omega_air_body_radps.x * k_b);
            vars.set(AeroVar::QHat, omega_air_body_radps.y * k_c);
            vars.set(AeroVar::RHat, omega_air_body_radps.z * k_b);
            vars.set(AeroVar::AlphaDotHat, inputs.flow_rates_radps[0] * k_c);
            vars.set(AeroVar::BetaDotHat, inputs.flow_rates_radps[1] * k_b);
        }
        vars.set(AeroVar::Elevator, controls.elevator_rad);
        vars.set(AeroVar::Aileron, controls.aileron_rad);
        vars.set(AeroVar::Rudder, controls.rudder_rad);
        vars.set(AeroVar::Flap, controls.flap_rad);
        vars.set(AeroVar::PitchTrim, controls.pitch_trim_rad);
        vars.set(AeroVar::Gear, controls.gear);
        // The loads are formed in each model's arm, from coefficients still in
        // registers. Merged after the arms, the coefficients went through memory (one
        // struct for both models): the table model's six were stored one by one and
        // read back two at a time, a store-forwarding stall with 15% of the brick's
        // step's samples on the one instruction after it (290 -> 262 ns, A/B).
        let loads = |c: AeroCoefficients| aero_loads::<FULL>(model, c, qbar_pa, &flow);
        (
            coefficients,
            f_aero_body_n,
            m_aero_mrc_nm,
            [drag_n, side_force_n, lift_n],
        ) = match &model.aero {
            AeroModel::Table(t) => loads(t.evaluate_hinted(&vars, &mut scratch.aero_hints)),
            AeroModel::DaveMl(d) => loads(match scratch.aero.as_mut() {
                Some(st) => d.evaluate(st, &vars),
                None => {
                    let mut st = d.model.new_state();
                    d.evaluate(&mut st, &vars)
                }
            }),
            AeroModel::None => loads(AeroCoefficients::default()),
        };
    }

    // 6. Propulsion.
    let mut aux_dot = [0.0; crate::sim::MAX_AUX];
    let mut f_prop_body_n: Vector3<f64> = Vector3::zeros();
    let mut m_prop_at_nm: Vector3<f64> = Vector3::zeros();
    let mut prop_point_m = model.cg_m;
    let mut power_pct = 0.0;
    let mut engines = [crate::propulsion::EngineOutputs::default(); crate::aircraft::MAX_ENGINES];
    let mut h_rotors_body = Vector3::zeros();
    // (`engine_states` false: the vehicle has none, so neither has it piston engines;
    // the stages' code then leaves them out.)
    if let Propulsion::Piston(list) = &model.propulsion
        && engine_states
    {
        use crate::aircraft::PISTON_STATES;
        let air_factors = crate::propulsion::piston::AirFactors::new(&air.air);
        for (i, (inst, pm)) in list.iter().enumerate() {
            let k = PISTON_STATES * i;
            let es = crate::propulsion::EngineState {
                omega_radps: aux[k],
                blade_angle_rad: aux[k + 1],
                governor_integral_rad: aux[k + 2],
            };
            let ein = crate::propulsion::EngineInputs {
                throttle: controls.throttle[i],
                prop_lever: controls.prop_lever[i],
                running: controls.engine_running[i],
                feather: controls.feather[i],
                air: air.air,
                v_axial_mps: inst.axial_airspeed_mps(
                    &v_air_body_mps,
                    &omega_air_body_radps,
                    &model.cg_m,
                ),
            };
            let (d, out) = crate::propulsion::derivative_hinted(
                pm,
                &ein,
                &es,
                &air_factors,
                &mut scratch.engine_hints[i],
            );
            aux_dot[k] = d.d_omega_radps2;
            aux_dot[k + 1] = d.d_blade_angle_radps;
            aux_dot[k + 2] = d.d_governor_integral_radps;
            let loads = crate::propulsion::installed_forces(inst, &out, &model.cg_m);
            f_prop_body_n += loads.f_body_n;
            m_prop_at_nm += loads.m_body_nm;
            h_rotors_body += loads.h_body_kgm2ps;
            engines[i] = out;
        }
    }
    if let Propulsion::DaveMl(e) = &model.propulsion {
        let command_pct = 100.0 * controls.throttle[0];
        power_pct = match e.spool {
            crate::aircraft::Spool::Instant => command_pct,
            spool => {
                aux_dot[0] = spool.power_rate_pct_s(aux[0], command_pct);
                aux[0]
            }
        };
        let run = |st: &mut crate::daveml::DaveState| {
            st.set(e.power_pct, power_pct);
            if let Some((i, k)) = e.alt {
                st.set(i, pos.alt_m * k);
            }
            if let Some(i) = e.mach {
                st.set(i, mach);
            }
            e.model.evaluate(st);
            let o = &e.outputs;
            (
                Vector3::new(st.get(o[0]), st.get(o[1]), st.get(o[2])) * e.force_to_n,
                Vector3::new(st.get(o[3]), st.get(o[4]), st.get(o[5])) * e.moment_to_nm,
            )
        };
        (f_prop_body_n, m_prop_at_nm) = match scratch.propulsion.as_mut() {
            Some(st) => run(st),
            None => run(&mut e.model.new_state()),
        };
        prop_point_m = e.position_m;
    }

    // 7. Landing gear on the (flat) terrain.
    let mut f_gear_body_n = Vector3::zeros();
    let mut m_gear_body_nm = Vector3::zeros();
    let mut gear_out = None;
    if let Some(g) = &model.gear
        && g.clear_of_level_ground(pos.alt_m - cfg.terrain_elevation_m, &model.cg_m)
    {
        // High above the (flat) terrain: what `gear::evaluate` would return, without
        // building its inputs.
        if FULL {
            gear_out = Some(crate::gear::GearOutputs::airborne(g));
        }
    } else if let Some(g) = &model.gear {
        // The stage's own position (`pos` has only its height in the stages).
        let pos = if FULL {
            pos
        } else {
            stage_position(cfg, body, anchor)
        };
        let c_ned_to_body = c_ecef_to_body * pos.c_ecef_to_ned().transpose();
        let terrain = crate::gear::FlatTerrain {
            elevation_m: cfg.terrain_elevation_m,
        };
        // Latitude and longitude place the wheels on uneven terrain only: on level
        // terrain (the flat terrain here) they are not read, so the two atan2 are spared.
        let (lat_rad, lon_rad) = if crate::gear::Terrain::level_elevation_m(&terrain).is_some() {
            (0.0, 0.0)
        } else {
            (
                pos.sin_lat.atan2(pos.cos_lat),
                pos.sin_lon.atan2(pos.cos_lon),
            )
        };
        let gi = crate::gear::GearInputs {
            lat_rad,
            lon_rad,
            cg_height_m: pos.alt_m,
            c_ned_to_body,
            v_body_mps,
            omega_body_radps: omega_be_body_radps,
            cg_m: model.cg_m,
            brake_left: controls.brakes[0],
            brake_right: controls.brakes[1],
            steering: controls.steering,
        };
        let out = crate::gear::evaluate(g, &terrain, &gi);
        f_gear_body_n = out.f_body_n;
        m_gear_body_nm = out.m_body_nm;
        gear_out = Some(out);
    }

    // 8. Forces and moments about the CG (and the rotors' gyroscopic moment).
    let m_aero_body_nm = m_aero_mrc_nm + (r.mrc_m - model.cg_m).cross(&f_aero_body_n);
    let m_prop_body_nm = m_prop_at_nm + (prop_point_m - model.cg_m).cross(&f_prop_body_n);
    let f_body_n = f_aero_body_n + f_prop_body_n + f_gear_body_n;
    let m_body_nm = m_aero_body_nm + m_prop_body_nm + m_gear_body_nm
        - body.omega_body_radps.cross(&h_rotors_body);

    // 9. Equations of motion.
    let gravitation_ecef_mps2 = if FULL {
        cfg.earth.gravitation_ecef_mps2(&body.pos_ecef_m)
    } else {
        Vector3::zeros()
    };
    let d_body = rigid_body_derivative(
        body,
        &c_ecef_to_body,
        &model.mass,
        &f_body_n,
        &m_body_nm,
        &cfg.earth,
    );
    // Flow-angle rates, from the body acceleration relative to the earth (the air mass
    // is taken as unaccelerated over a step).
    let mut flow_rates_radps = [0.0; 2];
    if FULL || model.flow_rates_needed {
        let w_be = body.omega_body_radps - w_ie_body;
        let a_body =
            kin::body_accelerations(&c_ecef_to_body, &d_body.d_v_ecef_mps2, &w_be, &v_body_mps);
        flow_rates_radps = [
            kin::alpha_dot(&v_air_body_mps, &a_body),
            kin::beta_dot(&v_air_body_mps, &a_body),
        ];
    }
    Evaluation {
        t_s,
        pos,
        c_ecef_to_body,
        c_ecef_to_ned,
        air,
        v_body_mps,
        v_air_body_mps,
        tas_mps,
        alpha_rad,
        beta_rad,
        mach,
        qbar_pa,
        omega_air_body_radps,
        coefficients,
        lift_n,
        drag_n,
        side_force_n,
        f_aero_body_n,
        m_aero_body_nm,
        f_prop_body_n,
        m_prop_body_nm,
        power_pct,
        engines,
        f_gear_body_n,
        m_gear_body_nm,
        gear: gear_out,
        gravitation_ecef_mps2,
        derivative: VehicleDerivative {
            body: d_body,
            aux: aux_dot,
            flow_rates_radps,
        },
    }
}

/// Finds the first stage whose output is non-finite in a full evaluation.
fn diagnose(e: &Evaluation, rk_stage: usize) -> Option<StepError> {
    let d = &e.derivative;
    let derivative_ok = finite3(&d.body.d_pos_ecef_mps)
        && finite3(&d.body.d_v_ecef_mps2)
        && d.body.d_q.is_finite()
        && finite3(&d.body.d_omega_body_radps2)
        && d.aux.iter().all(|x| x.is_finite());
    if derivative_ok {
        return None;
    }
    let (stage, what) = if !e.pos.alt_m.is_finite() || !e.pos.sin_lat.is_finite() {
        ("position", "geodetic position")
    } else if !e.air.air.density_kgm3.is_finite() || !finite3(&e.air.wind_ned_mps) {
        ("environment", "air sample")
    } else if !e.tas_mps.is_finite() || !e.alpha_rad.is_finite() || !e.beta_rad.is_finite() {
        ("air-relative kinematics", "airspeed or flow angle")
    } else if !e
        .coefficients
        .force
        .iter()
        .chain(&e.coefficients.moment)
        .all(|c| c.is_finite())
    {
        ("aerodynamic coefficients", "coefficient")
    } else if !finite3(&e.f_aero_body_n) || !finite3(&e.m_aero_body_nm) {
        ("aerodynamic forces", "force or moment")
    } else if !finite3(&e.f_prop_body_n) || !finite3(&e.m_prop_body_nm) || !e.power_pct.is_finite()
    {
        ("propulsion", "thrust, moment or engine state")
    } else if !finite3(&e.gravitation_ecef_mps2) {
        ("gravitation", "gravitational acceleration")
    } else {
        ("equations of motion", "state derivative")
    };
    Some(StepError {
        stage,
        what,
        t_s: e.t_s,
        rk_stage,
    })
}

/// Initial conditions in the terms pilots and check cases use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InitialCondition {
    /// Geodetic position of the CG.
    pub position: Geodetic,
    /// Velocity relative to the earth, NED axes, m/s.
    pub v_ned_mps: Vector3<f64>,
    /// Attitude relative to the local NED frame.
    pub euler: Euler,
    /// Body rates, body axes, rad/s.
    pub omega_body_radps: Vector3<f64>,
    /// Whether `omega_body_radps` is relative to inertial space (true) or to the earth.
    pub omega_is_inertial: bool,
}

impl InitialCondition {
    /// The rigid-body state of these initial conditions on an earth model.
    pub fn to_state(&self, earth: &EarthModel) -> RigidBodyState {
        let g = &self.position;
        let pos_ecef_m = earth.geodetic_to_ecef(g);
        let trig = earth.ecef_to_geodetic_trig(&pos_ecef_m);
        let c_ecef_to_ned = trig.c_ecef_to_ned();
        let q_ecef_to_ned = Quat::from_dcm(&c_ecef_to_ned);
        let q_ecef_to_body = q_ecef_to_ned
            .then(&Quat::from_euler(self.euler))
            .normalized();
        let omega_body_radps = if self.omega_is_inertial {
            self.omega_body_radps
        } else {
            self.omega_body_radps + q_ecef_to_body.to_dcm() * earth.omega_ecef_radps()
        };
        RigidBodyState {
            pos_ecef_m,
            v_ecef_mps: c_ecef_to_ned.transpose() * self.v_ned_mps,
            q_ecef_to_body,
            omega_body_radps,
        }
    }
}

/// What a step's stages integrate: the whole [`VehicleState`], or, for a vehicle without
/// integrated states of its own ([`Propulsion::state_count`] 0), the rigid body alone
/// ([`BodyOnly`]), which spares carrying and combining [`MAX_AUX`] unused states in every
/// stage (a tenth of the NESC brick's step).
trait StageState: OdeState + Copy {
    /// Whether the vehicle may have integrated engine states.
    const ENGINE_STATES: bool;
    /// The rigid body and the auxiliary states the evaluation reads.
    fn parts(&self) -> (&RigidBodyState, &[f64; MAX_AUX]);
    /// The part of a vehicle's derivative this state integrates.
    fn rates(d: VehicleDerivative) -> Self::Derivative;
}

impl StageState for VehicleState {
    const ENGINE_STATES: bool = true;
    #[inline]
    fn parts(&self) -> (&RigidBodyState, &[f64; MAX_AUX]) {
        (&self.body, &self.aux)
    }
    #[inline]
    fn rates(d: VehicleDerivative) -> VehicleDerivative {
        d
    }
}

/// The rigid body of a vehicle whose auxiliary states are not integrated (they are held,
/// unread, for the step).
#[derive(Clone, Copy)]
struct BodyOnly<'a> {
    body: RigidBodyState,
    aux: &'a [f64; MAX_AUX],
}

/// The derivative of a [`BodyOnly`] state, with the flow-angle rates the next step's
/// α̇/β̇ terms read.
#[derive(Clone, Copy)]
struct BodyRates {
    body: RigidBodyDerivative,
    flow_rates_radps: [f64; 2],
}

impl OdeState for BodyOnly<'_> {
    type Derivative = BodyRates;
    #[inline]
    fn add_scaled(&self, d: &BodyRates, k: f64) -> Self {
        Self {
            body: self.body.add_scaled(&d.body, k),
            aux: self.aux,
        }
    }
    #[inline]
    fn accumulate(acc: &mut BodyRates, d: &BodyRates, w: f64) {
        RigidBodyDerivative::accumulate(&mut acc.body, &d.body, w);
    }
    #[inline]
    fn renormalize(&mut self) {
        self.body.renormalize();
    }
}

impl StageState for BodyOnly<'_> {
    const ENGINE_STATES: bool = false;
    #[inline]
    fn parts(&self) -> (&RigidBodyState, &[f64; MAX_AUX]) {
        (&self.body, self.aux)
    }
    #[inline]
    fn rates(d: VehicleDerivative) -> BodyRates {
        BodyRates {
            body: d.body,
            flow_rates_radps: d.flow_rates_radps,
        }
    }
}

/// What a step's stages share: model, configuration, environment, inputs, anchor.
type StageParts<'a, E> = (
    &'a VehicleModel,
    &'a SimConfig,
    &'a E,
    &'a StepInputs,
    Option<&'a Anchor>,
);

/// One integrator step of the stages from `x` at `t0`: the new state, the first stage's
/// derivative and the first stage's height and airspeed.
#[inline]
fn integrate<E: Environment, S: StageState>(
    (model, cfg, env, inputs, anchor): StageParts<'_, E>,
    t0: f64,
    x: &S,
    scratch: &mut Scratch,
) -> (S, S::Derivative, Option<(f64, f64)>) {
    let mut start: Option<(f64, f64)> = None;
    let (next, k1) = cfg.integrator.step(x, t0, cfg.dt_s, |_, t, x| {
        let (body, aux) = x.parts();
        let e = evaluate_impl::<E, false>(
            model,
            cfg,
            env,
            inputs,
            t,
            body,
            aux,
            S::ENGINE_STATES,
            anchor,
            scratch,
        );
        start.get_or_insert((e.pos.alt_m, e.tas_mps));
        S::rates(e.derivative)
    });
    (next, k1, start)
}

/// A vehicle flying through an environment: model, configuration, controls, state, time.
#[derive(Debug, Clone)]
pub struct Simulation<E: Environment> {
    /// The vehicle.
    pub model: VehicleModel,
    /// How it is stepped.
    pub config: SimConfig,
    /// Where its air comes from.
    pub environment: E,
    /// The current control positions.
    pub controls: Controls,
    /// The current state.
    pub state: VehicleState,
    /// α̇ and β̇ from the last step's first stage, for the α̇/β̇ terms (rad/s).
    pub flow_rates_radps: [f64; 2],
    /// Dryden turbulence, when on: updated once per step (it is stochastic, so it is
    /// not part of the integrated state) and held through the step's stages.
    pub turbulence: Option<crate::environment::turbulence::Dryden>,
    /// The gust in force during the current step.
    pub gust: crate::environment::turbulence::Gust,
    /// Airspeed and height above the terrain at the last step's start, for the turbulence.
    last_tas_alt: (f64, f64),
    /// Where the last steps' evaluations were anchored ([`Anchor`]).
    anchor: Option<Anchor>,
    scratch: Scratch,
    steps: u64,
}

impl<E: Environment> Simulation<E> {
    /// A simulation starting at `state` at t = 0 with neutral controls.
    pub fn new(
        model: VehicleModel,
        config: SimConfig,
        environment: E,
        state: VehicleState,
    ) -> Self {
        let scratch = model.scratch();
        Self {
            model,
            config,
            environment,
            controls: Controls::default(),
            state,
            flow_rates_radps: [0.0; 2],
            turbulence: None,
            gust: Default::default(),
            last_tas_alt: (0.0, 0.0),
            anchor: None,
            scratch,
            steps: 0,
        }
    }

    /// Turns Dryden turbulence on at a severity (repeatable from `seed`), or off.
    pub fn set_turbulence(
        &mut self,
        severity: Option<crate::environment::turbulence::Severity>,
        seed: u64,
    ) {
        let span = if self.model.reference.span_m > 0.0 {
            self.model.reference.span_m
        } else {
            1.0
        };
        self.turbulence =
            severity.map(|s| crate::environment::turbulence::Dryden::new(s, span, seed));
        if self.turbulence.is_none() {
            self.gust = Default::default();
        }
    }

    /// The inputs of the next evaluation.
    pub fn inputs(&self) -> StepInputs {
        StepInputs {
            controls: self.controls,
            flow_rates_radps: self.flow_rates_radps,
            gust: self.gust,
        }
    }

    /// Simulation time, s (`steps × dt`, so it does not drift).
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.config.dt_s
    }

    /// Simulation time, ns.
    pub fn sim_time_ns(&self) -> i64 {
        (self.time_s() * 1e9).round() as i64
    }

    /// Steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Evaluates the current state: the outputs at the current time. Like the steps'
    /// evaluations, it starts from the last steps' [`Anchor`] while that is near (the
    /// exact conversions otherwise), so the outputs are the numbers the step integrated.
    pub fn evaluate(&mut self) -> Evaluation {
        let t = self.time_s();
        let inputs = self.inputs();
        evaluate_impl::<E, true>(
            &self.model,
            &self.config,
            &self.environment,
            &inputs,
            t,
            &self.state.body,
            &self.state.aux,
            true,
            self.anchor.as_ref(),
            &mut self.scratch,
        )
    }

    /// Stages 1 to 4 of [`Self::evaluate`] at the current state: the same attitude,
    /// position, air and air-relative kinematics, without the forces.
    pub fn kinematics(&self) -> AirKinematics {
        air_kinematics(
            &self.config,
            &self.environment,
            &self.gust,
            self.time_s(),
            &self.state.body,
            self.anchor.as_ref(),
            true,
        )
    }

    /// Advances one fixed step with the current controls. On error the state is left as
    /// it was before the step and the error names the stage that produced the first
    /// non-finite value.
    pub fn step(&mut self) -> Result<(), StepError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked above).
            return unsafe { self.step_avx2() };
        }
        self.step_impl()
    }

    /// [`Self::step`] compiled for AVX2: the VEX encoding of the same IEEE operations
    /// (nothing is contracted into fused multiply-adds), so the same numbers bit for bit
    /// (tested). What is compiled so is the step's own code, the integrator's
    /// combinations and the checks; the stages' evaluation stays out of line and
    /// portable. Measured on the NESC brick: 311–317 ns a step against 330–369 ns for the
    /// portable step (A/B, five rounds).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self) -> Result<(), StepError> {
        self.step_impl()
    }

    #[inline(always)]
    fn step_impl(&mut self) -> Result<(), StepError> {
        let t0 = self.time_s();
        if let Some(d) = self.turbulence.as_mut() {
            let (tas, agl) = self.last_tas_alt;
            self.gust = d.update(self.config.dt_s, tas, agl);
        }
        let inputs = self.inputs();
        let (model, cfg, env) = (&self.model, &self.config, &self.environment);
        // Every stage converts its position from the anchor; a new one is made when the
        // step starts out of its reach (or on another earth model).
        let r0 = &self.state.body.pos_ecef_m;
        if !self
            .anchor
            .as_ref()
            .is_some_and(|a| a.geodetic.serves(&cfg.earth, r0))
        {
            self.anchor = Some(Anchor::new(&cfg.earth, env, r0));
        }
        // Borrowed, not copied, by the stages.
        let anchor = self.anchor.as_ref();
        let scratch = &mut self.scratch;
        let parts = (model, cfg, env, &inputs, anchor);
        // The check after the step: branch-free while it passes (on every step), the
        // failing part found by the slower search only when it does not. A vehicle
        // without engine states integrates the rigid body alone, so only that is checked.
        let (next, flow_rates_radps, start, finite) = if model.propulsion.state_count() == 0 {
            let x = BodyOnly {
                body: self.state.body,
                aux: &self.state.aux,
            };
            let (next, k1, start) = integrate(parts, t0, &x, scratch);
            let finite = next.body.is_finite();
            let next = VehicleState {
                body: next.body,
                aux: self.state.aux,
            };
            (next, k1.flow_rates_radps, start, finite)
        } else {
            let (next, k1, start) = integrate(parts, t0, &self.state, scratch);
            let finite = next.body.is_finite() && crate::math::all_finite(next.aux);
            (next, k1.flow_rates_radps, start, finite)
        };
        if let Some((alt_m, tas)) = start {
            self.last_tas_alt = (tas, alt_m - cfg.terrain_elevation_m);
        }
        if !finite {
            let what = next.non_finite_part().unwrap_or("state");
            return Err(self.diagnose_step(t0, what));
        }
        self.state = next;
        if self.model.flow_rates_needed {
            self.flow_rates_radps = flow_rates_radps;
        }
        self.steps += 1;
        Ok(())
    }

    /// Re-runs a failed step with full evaluations to find the first stage that produced
    /// a non-finite value (only on the error path).
    #[cold]
    #[inline(never)]
    fn diagnose_step(&mut self, t0: f64, what: &'static str) -> StepError {
        let inputs = self.inputs();
        let (model, cfg, env) = (&self.model, &self.config, &self.environment);
        let scratch = &mut self.scratch;
        // The stages after the first failing one run on (on non-finite values, which
        // every stage takes without failing) but are not looked at.
        let mut first = None;
        cfg.integrator
            .step(&self.state, t0, cfg.dt_s, |stage, t, x| {
                let e = evaluate(model, cfg, env, &inputs, t, x, scratch);
                if first.is_none() {
                    first = diagnose(&e, stage);
                }
                e.derivative
            });
        first.unwrap_or(StepError {
            stage: "integration",
            what,
            t_s: t0 + cfg.dt_s,
            rk_stage: 4,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::environment::{Severity, StandardEnvironment, WindField};

    /// The P68B trimmed in straight and level flight at its trim condition, in `env`.
    fn trimmed_p68b(env: StandardEnvironment) -> Simulation<StandardEnvironment> {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tables/p68b/aircraft.toml");
        let model = crate::aircraft::load(&path, &Default::default()).unwrap();
        let cfg = SimConfig::default();
        let (alt_m, tas_mps) = model.trim_condition.unwrap();
        let target = crate::trim::TrimTarget::straight(
            Geodetic::from_deg(36.0, -75.0, alt_m),
            tas_mps,
            0.0,
            0.0,
        );
        let t = crate::trim::trim(&model, &cfg, &env, &target).unwrap();
        let mut sim = Simulation::new(model, cfg, env, t.state);
        sim.controls = t.controls;
        sim
    }

    /// The NESC brick (no engine states), tumbling at 9 km in `env`.
    fn tumbling_brick<E: Environment>(env: E) -> Simulation<E> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tables/brick.toml");
        let model = crate::aircraft::load(&path, &Default::default()).unwrap();
        let ic = InitialCondition {
            position: Geodetic::from_deg(36.0, -75.7, 9144.0),
            v_ned_mps: Vector3::new(120.0, 10.0, -5.0),
            euler: Euler::default(),
            omega_body_radps: Vector3::new(0.5, -0.3, 0.2),
            omega_is_inertial: false,
        };
        let state = VehicleState::from_body(ic.to_state(&EarthModel::wgs84()));
        Simulation::new(model, SimConfig::default(), env, state)
    }

    /// Raises the terrain under `sim` until its wheels carry weight, then 5 cm more.
    fn touch_down<E: Environment>(sim: &mut Simulation<E>) {
        let alt_m = sim.evaluate().pos.alt_m;
        let mut h_m = 3.0;
        while {
            sim.config.terrain_elevation_m = alt_m - h_m;
            !sim.evaluate().on_ground()
        } {
            h_m -= 0.01;
            assert!(h_m > 0.0, "the wheels never touch");
        }
        sim.config.terrain_elevation_m += 0.05;
        println!("wheels touch with the CG {h_m:.2} m above the terrain");
    }

    /// `non_finite_part` names the part with a NaN or an infinity, and passes huge
    /// finite values.
    #[test]
    fn non_finite_parts_are_named() {
        let earth = EarthModel::wgs84();
        let ic = InitialCondition {
            position: Geodetic::from_deg(36.0, -75.7, 3000.0),
            v_ned_mps: Vector3::new(60.0, 0.0, 0.0),
            euler: Euler::default(),
            omega_body_radps: Vector3::new(0.1, 0.0, 0.0),
            omega_is_inertial: false,
        };
        let good = VehicleState::from_body(ic.to_state(&earth));
        assert_eq!(good.non_finite_part(), None);
        let mut huge = good;
        huge.body.pos_ecef_m.x = f64::MAX;
        huge.body.v_ecef_mps.x = f64::MAX;
        huge.aux = [f64::MAX; MAX_AUX];
        assert_eq!(huge.non_finite_part(), None);
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            type Spoil = fn(&mut VehicleState, f64);
            let cases: [(Spoil, &str); 6] = [
                (|s, x| s.body.pos_ecef_m.z = x, "position"),
                (|s, x| s.body.v_ecef_mps.y = x, "velocity"),
                (|s, x| s.body.q_ecef_to_body.z = x, "attitude quaternion"),
                (|s, x| s.body.q_ecef_to_body.w = x, "attitude quaternion"),
                (|s, x| s.body.omega_body_radps.x = x, "angular velocity"),
                (|s, x| s.aux[MAX_AUX - 1] = x, "engine state"),
            ];
            for (set, name) in cases {
                let mut s = good;
                set(&mut s, bad);
                assert_eq!(s.non_finite_part(), Some(name), "{bad} in the {name}");
            }
        }
    }

    /// A step that would leave a non-finite state fails, naming the first stage (and RK
    /// stage) that produced one, and leaves the state as it was.
    #[test]
    fn a_non_finite_state_is_an_error_naming_the_stage() {
        let mut sim = trimmed_p68b(StandardEnvironment::default());
        sim.step().unwrap();
        let flying = sim.clone();

        sim.state.body.v_ecef_mps.y = f64::NAN;
        let before = sim.state.body.pos_ecef_m;
        let err = sim.step().unwrap_err();
        assert_eq!((err.stage, err.rk_stage), ("air-relative kinematics", 0));
        assert_eq!(err.t_s, flying.time_s());
        assert_eq!(sim.steps(), 1, "the failed step is not counted");
        assert_eq!(
            sim.state.body.pos_ecef_m, before,
            "the state is left as it was"
        );

        let mut sim = flying;
        sim.controls.throttle[1] = f64::NAN;
        let err = sim.step().unwrap_err();
        assert_eq!((err.stage, err.rk_stage), ("propulsion", 0));
        assert_eq!(sim.steps(), 1);

        // A vehicle without engine states (the brick) integrates and checks the rigid
        // body alone: an infinite rate is caught there too.
        let mut brick = tumbling_brick(StandardEnvironment::default());
        assert_eq!(brick.model.propulsion.state_count(), 0);
        brick.step().unwrap();
        brick.state.body.omega_body_radps.z = f64::INFINITY;
        let before = brick.state;
        let err = brick.step().unwrap_err();
        assert_eq!(err.rk_stage, 0, "{err}");
        assert_eq!(brick.steps(), 1);
        assert_eq!(brick.state, before, "the state is left as it was");
    }

    /// An environment whose wind depends on latitude (not height-only), for the stages'
    /// positions.
    #[derive(Debug, Clone)]
    struct JetStream(StandardEnvironment);

    impl Environment for JetStream {
        fn air_at(&self, pos: &GeodeticTrig, t_s: f64) -> AirSample {
            let mut air = self.0.air_at(pos, t_s);
            // 20 m/s eastwards per unit sine of latitude: 3e-6 m/s per metre north.
            air.wind_ned_mps = Vector3::new(0.0, 20.0 * pos.sin_lat, 0.0);
            air
        }
        fn atmosphere_anchor(&self, alt_m: f64) -> Option<AtmosphereAnchor> {
            self.0.atmosphere_anchor(alt_m)
        }
        fn air_near(&self, pos: &GeodeticTrig, t_s: f64, a: &AtmosphereAnchor) -> AirSample {
            let mut air = self.0.air_near(pos, t_s, a);
            air.wind_ned_mps = Vector3::new(0.0, 20.0 * pos.sin_lat, 0.0);
            air
        }
    }

    /// The step's stages (anchored series, height-only shortcuts, the rigid body alone for
    /// a vehicle without engine states) integrate what the full evaluation from exact
    /// conversions integrates: one second of the brick (no engine states) and of the
    /// P68B (engine states, near the ground with its gear), in calm air, in a wind and in
    /// a wind varying with latitude, agree with RK4 over `evaluate` without an anchor.
    #[test]
    fn the_stages_integrate_the_full_evaluation() {
        fn compare<E: Environment + Clone>(name: &str, mut sim: Simulation<E>, dq_max: f64) {
            let mut x = sim.state;
            let (model, cfg, env) = (sim.model.clone(), sim.config, sim.environment.clone());
            let mut scratch = model.scratch();
            for _ in 0..120 {
                let inputs = sim.inputs();
                let t0 = sim.time_s();
                x = cfg
                    .integrator
                    .step(&x, t0, cfg.dt_s, |_, t, s| {
                        evaluate(&model, &cfg, &env, &inputs, t, s, &mut scratch).derivative
                    })
                    .0;
                sim.step().unwrap();
            }
            let (a, b) = (&sim.state.body, &x.body);
            let dp = (a.pos_ecef_m - b.pos_ecef_m).norm();
            let dv = (a.v_ecef_mps - b.v_ecef_mps).norm();
            let dq = (a.q_ecef_to_body.to_dcm() - b.q_ecef_to_body.to_dcm()).norm();
            let dw = (a.omega_body_radps - b.omega_body_radps).norm();
            let daux = (0..MAX_AUX)
                .map(|i| (sim.state.aux[i] - x.aux[i]).abs())
                .fold(0.0, f64::max);
            println!("{name}: {dp:.1e} m {dv:.1e} m/s {dq:.1e} {dw:.1e} rad/s {daux:.1e}");
            // The anchored conversions agree with the exact ones to 1e-8 m and 1e-14
            // of the air: over a second, the states agree to rounding amplified by the
            // dynamics, far below what a stage at the anchor's latitude (3e-6 m/s of
            // wind per metre of the 200 m anchor radius) or any missing force would do.
            // On the ground the gear's stiffness amplifies the height's 1e-8 m into the
            // attitude (3e-11 seen), hence `dq_max` 1e-9 there against 1e-11 in the air.
            // Gear forces turned in the anchor's NED frame instead of the stage's differ
            // by 3e-7 in the attitude and 1.5e-5 m/s (tried).
            assert!(dp < 1e-7 && dv < 1e-8, "{name}: {dp} m, {dv} m/s");
            assert!(
                dq < dq_max && dw < 1e-9,
                "{name}: {dq} attitude, {dw} rad/s"
            );
            assert!(daux < 1e-6, "{name}: engine states {daux}");
        }
        let windy = StandardEnvironment {
            wind: WindField::from_direction(240.0, 15.0),
            ..Default::default()
        };
        for (name, env) in [("calm", StandardEnvironment::default()), ("wind", windy)] {
            let sim = tumbling_brick(env.clone());
            let model = &sim.model;
            assert_eq!(model.propulsion.state_count(), 0);
            // Its damping moments read none of these, so its stages leave them out.
            assert!(!model.aero_forces_needed && !model.mach_needed);
            assert!(!model.height_over_span_needed && !model.flow_angles_needed);
            compare(&format!("brick, {name}"), sim, 1e-11);
            let sim = tumbling_brick(JetStream(env.clone()));
            compare(&format!("brick, {name}, jet stream"), sim, 1e-11);
            let mut p68b = trimmed_p68b(env.clone());
            assert!(p68b.model.propulsion.state_count() > 0);
            assert!(p68b.model.aero_forces_needed && p68b.model.flow_angles_needed);
            compare(&format!("P68B, {name}"), p68b.clone(), 1e-11);
            let mut jet =
                Simulation::new(p68b.model.clone(), p68b.config, JetStream(env), p68b.state);
            jet.controls = p68b.controls;
            compare(&format!("P68B, {name}, jet stream"), jet, 1e-11);
            // On the ground: the gear's stage reads the stage's own position.
            touch_down(&mut p68b);
            compare(&format!("P68B, {name}, touching down"), p68b, 1e-9);
        }
    }

    /// The AVX2-encoded step computes the portable step's numbers bit for bit (the P68B
    /// with engines, turbulence and its wheels on the ground; the brick without engine
    /// states).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx2_step_is_the_portable_step() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            assert!(std::env::var_os("CI").is_none(), "CI machines have AVX2");
            println!("SKIP: this CPU has no AVX2");
            return;
        }
        let windy = StandardEnvironment {
            wind: WindField::from_direction(240.0, 15.0),
            ..Default::default()
        };
        let mut p68b = trimmed_p68b(windy);
        p68b.set_turbulence(Some(Severity::Moderate), 7);
        // 1.5 m below the CG the wheels do not touch yet: raised until they do.
        touch_down(&mut p68b);
        assert!(p68b.evaluate().on_ground());
        let brick = tumbling_brick(StandardEnvironment::default());
        for (name, mut a) in [("P68B", p68b), ("brick", brick)] {
            let mut b = a.clone();
            for _ in 0..240 {
                a.step_impl().unwrap();
                // SAFETY: the CPU has AVX2 (checked above).
                unsafe { b.step_avx2() }.unwrap();
            }
            assert_eq!(a.state, b.state, "{name}");
            assert_eq!(a.evaluate(), b.evaluate(), "{name}");
        }
    }

    /// `Simulation::kinematics` is stages 1 to 4 of `evaluate`: the same numbers, in wind
    /// and turbulence, as the P68B flies (the autopilot measures with it).
    #[test]
    fn kinematics_are_the_evaluations_first_stages() {
        let mut sim = trimmed_p68b(StandardEnvironment {
            wind: WindField::Steady {
                wind_ned_mps: Vector3::new(5.0, -8.0, 0.5),
            },
            ..Default::default()
        });
        sim.set_turbulence(Some(Severity::Moderate), 7);
        for _ in 0..240 {
            sim.step().unwrap();
            let k = sim.kinematics();
            let e = sim.evaluate();
            assert_eq!(k.pos, e.pos);
            assert_eq!(k.c_ecef_to_body, e.c_ecef_to_body);
            assert_eq!(k.c_ecef_to_ned, e.c_ecef_to_ned);
            assert_eq!(k.air, e.air);
            assert_eq!(k.v_air_body_mps, e.v_air_body_mps);
            assert_eq!(
                (k.tas_mps, k.alpha_rad, k.beta_rad, k.qbar_pa, k.mach),
                (e.tas_mps, e.alpha_rad, e.beta_rad, e.qbar_pa, e.mach)
            );
            assert_eq!(k.omega_air_body_radps, e.omega_air_body_radps);
        }
        assert!(sim.gust.v_gust_body_mps.norm() > 0.0, "turbulence was on");
    }
}

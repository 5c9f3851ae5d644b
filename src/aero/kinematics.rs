//! Air-relative kinematics, one documented function per quantity.
//!
//! These are the Rust counterparts of the methods of the Tcl FDM in the paper aerofed
//! grew from (`computeAirspeed`, `computeAlpha`, ...); the README maps each one. Body
//! axes are FRD (x forward, y right, z down); `u, v, w` are body-axis components of the
//! velocity relative to the air mass. Angles in radians, speeds in m/s, forces in N.

use nalgebra::{Matrix3, Vector3};

/// Below this airspeed (m/s) the angles of attack and sideslip are taken as zero and the
/// rate derivatives as zero: the air-relative direction is undefined at rest.
pub const MIN_AIRSPEED_MPS: f64 = 1e-6;

/// Body aerodynamic velocities (`computeUAero/VAero/ZAero`): the velocity of the vehicle
/// relative to the air mass, body axes: `v_body - wind_body`.
#[inline]
pub fn body_aero_velocity(v_body_mps: &Vector3<f64>, wind_body_mps: &Vector3<f64>) -> Vector3<f64> {
    v_body_mps - wind_body_mps
}

/// True airspeed (`computeAirspeed`): `sqrt(u² + v² + w²)` of the air-relative velocity.
#[inline]
pub fn airspeed(v_air_body_mps: &Vector3<f64>) -> f64 {
    v_air_body_mps.norm()
}

/// Angle of attack (`computeAlpha`): `atan2(w, u)`, in (-π, π]; zero at rest.
#[inline]
pub fn alpha(v_air_body_mps: &Vector3<f64>) -> f64 {
    let (u, w) = (v_air_body_mps.x, v_air_body_mps.z);
    if u.abs() < MIN_AIRSPEED_MPS && w.abs() < MIN_AIRSPEED_MPS {
        0.0
    } else {
        w.atan2(u)
    }
}

/// Angle of attack of the wing (`computeAlphaWingIncidence`): the body angle of attack
/// plus the wing's incidence (setting angle) relative to the body x axis.
#[inline]
pub fn alpha_wing(alpha_rad: f64, wing_incidence_rad: f64) -> f64 {
    alpha_rad + wing_incidence_rad
}

/// Sideslip angle (`computeBeta`): `asin(v / V)`; zero at rest.
#[inline]
pub fn beta(v_air_body_mps: &Vector3<f64>) -> f64 {
    let vt = airspeed(v_air_body_mps);
    if vt < MIN_AIRSPEED_MPS {
        0.0
    } else {
        (v_air_body_mps.y / vt).clamp(-1.0, 1.0).asin()
    }
}

/// Rate of the angle of attack (`computeAlphaDot`): `(u ẇ - w u̇) / (u² + w²)`, rad/s.
#[inline]
pub fn alpha_dot(v_air_body_mps: &Vector3<f64>, a_air_body_mps2: &Vector3<f64>) -> f64 {
    let (u, w) = (v_air_body_mps.x, v_air_body_mps.z);
    let uw2 = u * u + w * w;
    if uw2 < MIN_AIRSPEED_MPS * MIN_AIRSPEED_MPS {
        0.0
    } else {
        (u * a_air_body_mps2.z - w * a_air_body_mps2.x) / uw2
    }
}

/// Rate of the sideslip angle (`computeBetaDot`):
/// `(v̇ V - v V̇) / (V sqrt(u² + w²))` with `V̇ = (u u̇ + v v̇ + w ẇ) / V`, rad/s.
#[inline]
pub fn beta_dot(v_air_body_mps: &Vector3<f64>, a_air_body_mps2: &Vector3<f64>) -> f64 {
    let vt = airspeed(v_air_body_mps);
    let (u, v, w) = (v_air_body_mps.x, v_air_body_mps.y, v_air_body_mps.z);
    let uw = (u * u + w * w).sqrt();
    if vt < MIN_AIRSPEED_MPS || uw < MIN_AIRSPEED_MPS {
        return 0.0;
    }
    let vt_dot = v_air_body_mps.dot(a_air_body_mps2) / vt;
    (a_air_body_mps2.y * vt - v * vt_dot) / (vt * uw)
}

/// Dynamic pressure `½ ρ V²`, Pa.
#[inline]
pub fn dynamic_pressure(density_kgm3: f64, tas_mps: f64) -> f64 {
    0.5 * density_kgm3 * tas_mps * tas_mps
}

/// Mach number `V / a`.
#[inline]
pub fn mach(tas_mps: f64, speed_of_sound_mps: f64) -> f64 {
    tas_mps / speed_of_sound_mps
}

/// Calibrated airspeed from Mach number and static pressure (subsonic compressible
/// relation, isentropic impact pressure; supersonic flight uses the Rayleigh pitot
/// formula): `qc = p·((1 + 0.2 M²)^3.5 − 1)`, `CAS = a0·√(5·((qc/p0 + 1)^(2/7) − 1))`,
/// with the sea-level standard `a0 = 340.294 m/s`, `p0 = 101 325 Pa`.
pub fn calibrated_airspeed(mach: f64, pressure_pa: f64) -> f64 {
    const A0: f64 = 340.294;
    const P0: f64 = 101_325.0;
    let qc = if mach <= 1.0 {
        pressure_pa * ((1.0 + 0.2 * mach * mach).powf(3.5) - 1.0)
    } else {
        // Rayleigh pitot tube formula.
        let m2 = mach * mach;
        pressure_pa * (166.921_58 * m2.powi(3) * mach / (7.0 * m2 - 1.0).powf(2.5) - 1.0)
    };
    A0 * (5.0 * ((qc / P0 + 1.0).powf(2.0 / 7.0) - 1.0))
        .max(0.0)
        .sqrt()
}

/// Lift (`computeLift`): `q̄ S C_L`, N, perpendicular to the air-relative velocity in the
/// plane of symmetry (positive "up" in wind axes).
#[inline]
pub fn lift(qbar_pa: f64, area_m2: f64, cl: f64) -> f64 {
    qbar_pa * area_m2 * cl
}

/// Drag (`computeDrag`): `q̄ S C_D`, N, opposite to the air-relative velocity.
#[inline]
pub fn drag(qbar_pa: f64, area_m2: f64, cd: f64) -> f64 {
    qbar_pa * area_m2 * cd
}

/// Side force (`computeSideForce`): `q̄ S C_Y`, N, along the wind-axis y (to the right).
#[inline]
pub fn side_force(qbar_pa: f64, area_m2: f64, cy: f64) -> f64 {
    qbar_pa * area_m2 * cy
}

/// The flow angles and their sines and cosines, from the air-relative velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowAngles {
    /// Angle of attack, rad ([`alpha`]).
    pub alpha_rad: f64,
    /// Sideslip, rad ([`beta`]).
    pub beta_rad: f64,
    /// sin(alpha).
    pub sin_alpha: f64,
    /// cos(alpha).
    pub cos_alpha: f64,
    /// sin(beta).
    pub sin_beta: f64,
    /// cos(beta).
    pub cos_beta: f64,
}

/// Airspeed and the sines and cosines of the flow angles, without the angles themselves
/// (no inverse trigonometric call: what turning forces between wind and body axes needs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowTrig {
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// sin(alpha).
    pub sin_alpha: f64,
    /// cos(alpha).
    pub cos_alpha: f64,
    /// sin(beta).
    pub sin_beta: f64,
    /// cos(beta).
    pub cos_beta: f64,
}

impl FlowTrig {
    /// The wind-axes rotation (alpha and beta left at 0: only the sines and cosines are
    /// used by [`FlowAngles::c_wind_to_body`]).
    #[inline]
    pub fn wind_axes(&self) -> FlowAngles {
        FlowAngles {
            alpha_rad: 0.0,
            beta_rad: 0.0,
            sin_alpha: self.sin_alpha,
            cos_alpha: self.cos_alpha,
            sin_beta: self.sin_beta,
            cos_beta: self.cos_beta,
        }
    }
}

/// The airspeed of [`flow_trig`] (the same number) without the flow angles' sines and
/// cosines (left at zero angles), for a step whose vehicle turns no force through them.
#[inline]
pub fn flow_airspeed_only(v_air_body_mps: &Vector3<f64>) -> FlowTrig {
    let (u, v, w) = (v_air_body_mps.x, v_air_body_mps.y, v_air_body_mps.z);
    FlowTrig {
        tas_mps: ((u * u + w * w) + v * v).sqrt(),
        sin_alpha: 0.0,
        cos_alpha: 1.0,
        sin_beta: 0.0,
        cos_beta: 1.0,
    }
}

/// Airspeed and flow-angle sines and cosines from the air-relative velocity
/// (`cos α = u / √(u²+w²)`, `sin β = v / V`, ...). At rest: zero angles.
#[inline]
pub fn flow_trig(v_air_body_mps: &Vector3<f64>) -> FlowTrig {
    let (u, v, w) = (v_air_body_mps.x, v_air_body_mps.y, v_air_body_mps.z);
    // Both roots from the components, side by side rather than one after the other.
    let uw2 = u * u + w * w;
    let uw = uw2.sqrt();
    let vt = (uw2 + v * v).sqrt();
    if vt < MIN_AIRSPEED_MPS {
        return FlowTrig {
            tas_mps: vt,
            sin_alpha: 0.0,
            cos_alpha: 1.0,
            sin_beta: 0.0,
            cos_beta: 1.0,
        };
    }
    let (sin_alpha, cos_alpha) = if uw < MIN_AIRSPEED_MPS {
        (0.0, 1.0)
    } else {
        (w / uw, u / uw)
    };
    FlowTrig {
        tas_mps: vt,
        sin_alpha,
        cos_alpha,
        sin_beta: v / vt,
        cos_beta: uw / vt,
    }
}

/// Alpha and beta with their sines and cosines. The sines and cosines come straight from
/// the velocity components (`cos α = u / √(u²+w²)`, `sin β = v / V`, ...), so turning
/// forces between wind and body axes needs no trigonometric call.
#[inline]
pub fn flow_angles(v_air_body_mps: &Vector3<f64>) -> FlowAngles {
    let (u, v, w) = (v_air_body_mps.x, v_air_body_mps.y, v_air_body_mps.z);
    let uw = (u * u + w * w).sqrt();
    let vt = (uw * uw + v * v).sqrt();
    if vt < MIN_AIRSPEED_MPS {
        return FlowAngles {
            alpha_rad: 0.0,
            beta_rad: 0.0,
            sin_alpha: 0.0,
            cos_alpha: 1.0,
            sin_beta: 0.0,
            cos_beta: 1.0,
        };
    }
    let (sin_alpha, cos_alpha) = if uw < MIN_AIRSPEED_MPS {
        (0.0, 1.0)
    } else {
        (w / uw, u / uw)
    };
    FlowAngles {
        alpha_rad: alpha(v_air_body_mps),
        beta_rad: beta(v_air_body_mps),
        sin_alpha,
        cos_alpha,
        sin_beta: v / vt,
        cos_beta: uw / vt,
    }
}

impl FlowAngles {
    /// The flow angles of given alpha and beta (sines and cosines by trigonometry).
    pub fn from_angles(alpha_rad: f64, beta_rad: f64) -> Self {
        let (sin_alpha, cos_alpha) = alpha_rad.sin_cos();
        let (sin_beta, cos_beta) = beta_rad.sin_cos();
        Self {
            alpha_rad,
            beta_rad,
            sin_alpha,
            cos_alpha,
            sin_beta,
            cos_beta,
        }
    }

    /// The DCM from wind axes to body axes (see [`c_wind_to_body`]).
    #[inline]
    pub fn c_wind_to_body(&self) -> Matrix3<f64> {
        let (sa, ca, sb, cb) = (self.sin_alpha, self.cos_alpha, self.sin_beta, self.cos_beta);
        Matrix3::new(ca * cb, -ca * sb, -sa, sb, cb, 0.0, sa * cb, -sa * sb, ca)
    }
}

/// The DCM from wind axes to body axes: `C_wind_to_body = (R3(β) R2(-α))ᵀ`, i.e. the wind
/// frame is reached from the body frame by turning `-α` about body y then `β` about the
/// new z (Stevens & Lewis).
#[inline]
pub fn c_wind_to_body(alpha_rad: f64, beta_rad: f64) -> Matrix3<f64> {
    let (sa, ca) = alpha_rad.sin_cos();
    let (sb, cb) = beta_rad.sin_cos();
    Matrix3::new(ca * cb, -ca * sb, -sa, sb, cb, 0.0, sa * cb, -sa * sb, ca)
}

/// Body-frame aerodynamic force (`computeBodyFrameForceFx/Fy/Fz`): drag `D`, side force
/// `Y` and lift `L` (wind axes, as above) turned into body axes:
/// `F_body = C_wind_to_body · (-D, Y, -L)`.
#[inline]
pub fn wind_to_body_force(
    flow: &FlowAngles,
    drag_n: f64,
    side_n: f64,
    lift_n: f64,
) -> Vector3<f64> {
    flow.c_wind_to_body() * Vector3::new(-drag_n, side_n, -lift_n)
}

/// The inverse of [`wind_to_body_force`]: `(D, Y, L)` of a body-axis force.
#[inline]
pub fn body_to_wind_force(flow: &FlowAngles, f_body_n: &Vector3<f64>) -> [f64; 3] {
    let f_w = flow.c_wind_to_body().transpose() * f_body_n;
    [-f_w.x, f_w.y, -f_w.z]
}

/// Body accelerations (`computeUDot/VDot/WDot`): the rate of the body-axis velocity
/// relative to the earth as seen in the body frame,
/// `[u̇, v̇, ẇ] = C_earth_to_body · a_earth − ω_b/e × v_body`, where `a_earth` is the
/// acceleration relative to the earth (ECEF axes). In the flat-earth limit this is the
/// textbook `u̇ = r v − q w + X/m + g_x` and so on.
#[inline]
pub fn body_accelerations(
    c_ecef_to_body: &Matrix3<f64>,
    a_rel_earth_ecef_mps2: &Vector3<f64>,
    omega_body_wrt_earth_radps: &Vector3<f64>,
    v_body_mps: &Vector3<f64>,
) -> Vector3<f64> {
    c_ecef_to_body * a_rel_earth_ecef_mps2 - omega_body_wrt_earth_radps.cross(v_body_mps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles() {
        let v = Vector3::new(100.0, 5.0, 10.0);
        assert!((alpha(&v) - (0.1f64).atan()).abs() < 1e-15);
        assert!((beta(&v) - (5.0 / v.norm()).asin()).abs() < 1e-15);
        assert_eq!(alpha(&Vector3::zeros()), 0.0);
        assert_eq!(beta(&Vector3::zeros()), 0.0);
        assert!((alpha_wing(0.05, 0.018) - 0.068).abs() < 1e-15);
    }

    #[test]
    fn wind_axes_round_trip_and_directions() {
        let (a, b) = (0.1, -0.05);
        let flow = FlowAngles::from_angles(a, b);
        let f = wind_to_body_force(&flow, 100.0, 20.0, 1000.0);
        let [d, y, l] = body_to_wind_force(&flow, &f);
        assert!((d - 100.0).abs() < 1e-9 && (y - 20.0).abs() < 1e-9 && (l - 1000.0).abs() < 1e-9);
        // The wind x axis is the air-relative velocity direction: drag opposes it.
        let v = Vector3::new(a.cos() * b.cos(), b.sin(), a.sin() * b.cos());
        let fd = wind_to_body_force(&flow, 1.0, 0.0, 0.0);
        assert!((fd + v).norm() < 1e-15);
        // Lift is perpendicular to the velocity and, at small alpha, mostly along -z.
        let fl = wind_to_body_force(&flow, 0.0, 0.0, 1.0);
        assert!(fl.dot(&v).abs() < 1e-15 && fl.z < -0.99);
        // The trigonometry-free flow angles agree with the angles.
        let fv = flow_angles(&(v * 77.0));
        let ft = FlowAngles::from_angles(fv.alpha_rad, fv.beta_rad);
        assert!((fv.c_wind_to_body() - ft.c_wind_to_body()).abs().max() < 1e-15);
        assert!((fv.alpha_rad - a).abs() < 1e-15 && (fv.beta_rad - b).abs() < 1e-15);
    }

    #[test]
    fn calibrated_airspeed_at_sea_level_equals_true() {
        let cas = calibrated_airspeed(100.0 / 340.294, 101_325.0);
        assert!((cas - 100.0).abs() < 1e-9, "{cas}");
        // At 10 000 ft standard, 300 kt TAS: EAS = TAS·√σ = 257.8 kt, and CAS exceeds EAS
        // by the compressibility correction (~2.5 kt at M 0.47): about 260 kt.
        let p = 69_681.7;
        let a = 328.385;
        let cas_kt = calibrated_airspeed(300.0 * 0.514_444 / a, p) / 0.514_444;
        assert!((cas_kt - 260.3).abs() < 1.0, "{cas_kt}");
    }

    #[test]
    fn rates_match_finite_differences() {
        let v0 = Vector3::new(80.0, 3.0, 6.0);
        let a = Vector3::new(-1.0, 2.0, 4.0);
        let h = 1e-6;
        let v1 = v0 + a * h;
        let ad = (alpha(&v1) - alpha(&v0)) / h;
        let bd = (beta(&v1) - beta(&v0)) / h;
        assert!((alpha_dot(&v0, &a) - ad).abs() < 1e-6);
        assert!((beta_dot(&v0, &a) - bd).abs() < 1e-6);
    }
}

//! Rigid-body equations of motion over a rotating earth, and fixed-step integrators.
//!
//! # State
//! [`RigidBodyState`] holds position and velocity in ECEF (the velocity *relative to the
//! earth*, ECEF axes), the attitude `q_ecef_to_body`, and the body angular velocity
//! relative to **inertial** space in body axes (the NESC `bodyAngularRateWrtEi`).
//!
//! # Equations (ECEF formulation)
//! ```text
//! ṙ_e = v_e
//! v̇_e = C_body_to_ecef · F_body / m + g_e(r) − 2 ω_ie × v_e − ω_ie × (ω_ie × r_e)
//! q̇   = ½ q ⊗ ω_b/e,   ω_b/e = ω_b/i − C_ecef_to_body · ω_ie
//! I ω̇_b/i = M_body − ω_b/i × (I ω_b/i)
//! ```
//! `F_body` is every non-gravitational force (aero, thrust, gear), `M_body` the moments
//! about the centre of mass, `g_e` gravitation (see [`crate::earth`]). The Coriolis and
//! centripetal terms make the earth-relative equations exact in the rotating frame.
//! The quaternion is renormalised after every step ([`RigidBodyState::renormalize`]).

pub mod integrator;

pub use integrator::{Integrator, OdeState};

use crate::earth::EarthModel;
use crate::math::Quat;
use nalgebra::{Matrix3, Vector3};

/// The rigid-body state of a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyState {
    /// Position of the centre of mass, ECEF, m.
    pub pos_ecef_m: Vector3<f64>,
    /// Velocity of the centre of mass relative to the earth, ECEF axes, m/s.
    pub v_ecef_mps: Vector3<f64>,
    /// Attitude: the rotation from ECEF axes to body axes.
    pub q_ecef_to_body: Quat,
    /// Angular velocity of the body relative to inertial space, body axes, rad/s.
    pub omega_body_radps: Vector3<f64>,
}

/// The time derivative of a [`RigidBodyState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyDerivative {
    /// `ṙ`, m/s.
    pub d_pos_ecef_mps: Vector3<f64>,
    /// `v̇` relative to the earth, ECEF axes, m/s².
    pub d_v_ecef_mps2: Vector3<f64>,
    /// `q̇`.
    pub d_q: Quat,
    /// `ω̇_b/i`, body axes, rad/s².
    pub d_omega_body_radps2: Vector3<f64>,
}

impl RigidBodyState {
    /// Rescales the attitude quaternion to unit norm.
    #[inline]
    pub fn renormalize(&mut self) {
        self.q_ecef_to_body = self.q_ecef_to_body.renormalized();
    }

    /// True when every component is finite (the step's check: [`Self::non_finite_part`]
    /// names the part when it is not).
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        let (r, v, q, w) = (
            &self.pos_ecef_m,
            &self.v_ecef_mps,
            &self.q_ecef_to_body,
            &self.omega_body_radps,
        );
        crate::math::all_finite([
            r.x, r.y, r.z, v.x, v.y, v.z, q.w, q.x, q.y, q.z, w.x, w.y, w.z,
        ])
    }

    /// The first non-finite part of the state, if any (for the step's check).
    pub fn non_finite_part(&self) -> Option<&'static str> {
        if !self.pos_ecef_m.iter().all(|x| x.is_finite()) {
            Some("position")
        } else if !self.v_ecef_mps.iter().all(|x| x.is_finite()) {
            Some("velocity")
        } else if !self.q_ecef_to_body.is_finite() {
            Some("attitude quaternion")
        } else if !self.omega_body_radps.iter().all(|x| x.is_finite()) {
            Some("angular velocity")
        } else {
            None
        }
    }

    /// `self + k · d`, for the integrators.
    #[inline]
    pub fn add_scaled(&self, d: &RigidBodyDerivative, k: f64) -> Self {
        Self {
            pos_ecef_m: self.pos_ecef_m + d.d_pos_ecef_mps * k,
            v_ecef_mps: self.v_ecef_mps + d.d_v_ecef_mps2 * k,
            q_ecef_to_body: self.q_ecef_to_body.add_scaled(&d.d_q, k),
            omega_body_radps: self.omega_body_radps + d.d_omega_body_radps2 * k,
        }
    }
}

impl RigidBodyDerivative {
    /// `self + w · d`, for the integrators' weighted sums of stage derivatives.
    #[inline(always)]
    pub fn accumulate(&mut self, d: &Self, w: f64) {
        self.d_pos_ecef_mps += d.d_pos_ecef_mps * w;
        self.d_v_ecef_mps2 += d.d_v_ecef_mps2 * w;
        self.d_q = self.d_q.add_scaled(&d.d_q, w);
        self.d_omega_body_radps2 += d.d_omega_body_radps2 * w;
    }
}

/// Mass and inertia of a rigid body about its centre of mass, body axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Inertia tensor about the CG, body axes, kg·m² (products of inertia enter with a
    /// minus sign: `[[Ixx, -Ixy, -Ixz], [-Ixy, Iyy, -Iyz], [-Ixz, -Iyz, Izz]]`).
    pub inertia_kgm2: Matrix3<f64>,
    /// Inverse of the inertia tensor.
    pub inertia_inv: Matrix3<f64>,
}

/// Why mass properties were rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MassError {
    /// The mass is not positive and finite.
    #[error("mass must be positive and finite, got {0} kg")]
    BadMass(f64),
    /// The inertia tensor is not positive definite or breaks the triangle inequality.
    #[error("the inertia tensor is not physical ({0})")]
    BadInertia(String),
}

impl MassProperties {
    /// Mass properties from the mass, the principal-axis moments and the products of
    /// inertia (`Ixy = ∫xy dm` etc., the positive-integral convention used by DAVE-ML
    /// and JSBSim). Checks that the tensor is physical.
    pub fn new(
        mass_kg: f64,
        ixx: f64,
        iyy: f64,
        izz: f64,
        ixy: f64,
        ixz: f64,
        iyz: f64,
    ) -> Result<Self, MassError> {
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(MassError::BadMass(mass_kg));
        }
        let inertia = Matrix3::new(ixx, -ixy, -ixz, -ixy, iyy, -iyz, -ixz, -iyz, izz);
        if !inertia.iter().all(|x| x.is_finite()) {
            return Err(MassError::BadInertia("a component is not finite".into()));
        }
        let tol = 1e-9 * (ixx + iyy + izz).abs();
        if ixx + iyy < izz - tol || iyy + izz < ixx - tol || izz + ixx < iyy - tol {
            return Err(MassError::BadInertia(format!(
                "principal moments {ixx}, {iyy}, {izz} kg·m² break the triangle inequality"
            )));
        }
        let eig = inertia.symmetric_eigenvalues();
        if eig.iter().any(|&l| l <= 0.0) {
            return Err(MassError::BadInertia(format!(
                "not positive definite (eigenvalues {:.6e}, {:.6e}, {:.6e} kg·m²)",
                eig[0], eig[1], eig[2]
            )));
        }
        let inertia_inv = inertia
            .try_inverse()
            .ok_or_else(|| MassError::BadInertia("singular".into()))?;
        Ok(Self {
            mass_kg,
            inertia_kgm2: inertia,
            inertia_inv,
        })
    }
}

/// The rigid-body equations of motion (see the module docs).
///
/// `f_body_n`: every non-gravitational force on the body (body axes, N);
/// `m_body_nm`: the moments about the centre of mass (body axes, N·m);
/// `c_ecef_to_body`: the DCM of `state.q_ecef_to_body` (passed in because the caller
/// has already computed it).
#[inline(always)]
pub fn rigid_body_derivative(
    state: &RigidBodyState,
    c_ecef_to_body: &Matrix3<f64>,
    mass: &MassProperties,
    f_body_n: &Vector3<f64>,
    m_body_nm: &Vector3<f64>,
    earth: &EarthModel,
) -> RigidBodyDerivative {
    let w = earth.omega_radps;
    let r = &state.pos_ecef_m;
    let v = &state.v_ecef_mps;
    let specific_force_ecef = c_ecef_to_body.tr_mul(f_body_n) / mass.mass_kg;
    // Coriolis -2 ω × v and centripetal -ω × (ω × r) with ω = (0, 0, Ω).
    let coriolis = Vector3::new(2.0 * w * v.y, -2.0 * w * v.x, 0.0);
    let a_ecef = specific_force_ecef
        + earth.gravitation_ecef_mps2(r)
        + coriolis
        + earth.centripetal_ecef_mps2(r);
    let w_bi = &state.omega_body_radps;
    // The earth's rate in body axes: C · (0, 0, Ω) is Ω times the third column.
    let w_be = w_bi - c_ecef_to_body.column(2) * w;
    let h = mass.inertia_kgm2 * w_bi;
    let d_omega = mass.inertia_inv * (m_body_nm - w_bi.cross(&h));
    RigidBodyDerivative {
        d_pos_ecef_mps: *v,
        d_v_ecef_mps2: a_ecef,
        d_q: state.q_ecef_to_body.derivative(&w_be),
        d_omega_body_radps2: d_omega,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::earth::Geodetic;

    fn brick() -> MassProperties {
        // NESC brick, SI.
        let k = crate::units::KGM2_PER_SLUGFT2;
        MassProperties::new(
            0.155_404_754 * crate::units::KG_PER_SLUG,
            0.001_894_22 * k,
            0.006_211_019 * k,
            0.007_194_665 * k,
            0.0,
            0.0,
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn mass_properties_are_checked() {
        assert!(MassProperties::new(0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0).is_err());
        assert!(MassProperties::new(1.0, 1.0, 1.0, 5.0, 0.0, 0.0, 0.0).is_err());
        assert!(MassProperties::new(1.0, 1.0, 1.0, 1.0, 2.0, 0.0, 0.0).is_err());
        assert!(MassProperties::new(1.0, f64::NAN, 1.0, 1.0, 0.0, 0.0, 0.0).is_err());
        let m = MassProperties::new(2.0, 3.0, 4.0, 5.0, 0.1, 0.2, 0.3).unwrap();
        assert!(
            (m.inertia_kgm2 * m.inertia_inv - Matrix3::identity())
                .abs()
                .max()
                < 1e-14
        );
    }

    #[test]
    fn torque_free_tumbling_conserves_energy_and_momentum() {
        let m = brick();
        let earth = EarthModel::sphere(6.371e6, false);
        let mut s = RigidBodyState {
            pos_ecef_m: Vector3::new(7e6, 0.0, 0.0),
            v_ecef_mps: Vector3::zeros(),
            q_ecef_to_body: Quat::IDENTITY,
            omega_body_radps: Vector3::new(10.0, 20.0, 30.0).map(f64::to_radians),
        };
        let energy = |s: &RigidBodyState| {
            0.5 * s
                .omega_body_radps
                .dot(&(m.inertia_kgm2 * s.omega_body_radps))
        };
        let h_inertial = |s: &RigidBodyState| {
            let c = s.q_ecef_to_body.to_dcm();
            c.transpose() * (m.inertia_kgm2 * s.omega_body_radps)
        };
        let (e0, h0) = (energy(&s), h_inertial(&s));
        let dt = 0.01;
        let f = |s: &RigidBodyState| {
            let c = s.q_ecef_to_body.to_dcm();
            rigid_body_derivative(s, &c, &m, &Vector3::zeros(), &Vector3::zeros(), &earth)
        };
        for _ in 0..3000 {
            let k1 = f(&s);
            let k2 = f(&s.add_scaled(&k1, dt / 2.0));
            let k3 = f(&s.add_scaled(&k2, dt / 2.0));
            let k4 = f(&s.add_scaled(&k3, dt));
            let mut d = k1;
            for (k, w) in [(&k2, 2.0), (&k3, 2.0), (&k4, 1.0)] {
                d.accumulate(k, w);
            }
            s = s.add_scaled(&d, dt / 6.0);
            s.renormalize();
        }
        assert!(((energy(&s) - e0) / e0).abs() < 1e-8);
        assert!((h_inertial(&s) - h0).norm() / h0.norm() < 1e-8);
    }

    #[test]
    fn object_at_rest_on_a_rotating_earth_feels_plumb_line_gravity() {
        let earth = EarthModel::wgs84();
        let g = Geodetic::from_deg(45.0, 10.0, 0.0);
        let r = earth.geodetic_to_ecef(&g);
        let s = RigidBodyState {
            pos_ecef_m: r,
            v_ecef_mps: Vector3::zeros(),
            q_ecef_to_body: Quat::IDENTITY,
            omega_body_radps: Vector3::zeros(),
        };
        let m = brick();
        let d = rigid_body_derivative(
            &s,
            &Matrix3::identity(),
            &m,
            &Vector3::zeros(),
            &Vector3::zeros(),
            &earth,
        );
        // Plumb-line gravity at 45° is about 9.806 m/s² and points (almost exactly)
        // along the ellipsoid normal.
        let a_ned = crate::earth::c_ecef_to_ned(g.lat_rad, g.lon_rad) * d.d_v_ecef_mps2;
        assert!((a_ned.z - 9.806).abs() < 0.001, "{a_ned:?}");
        assert!(a_ned.x.abs() < 1e-4 && a_ned.y.abs() < 1e-12, "{a_ned:?}");
    }
}

//! Rotations: quaternions, direction cosine matrices and Z-Y-X Euler angles.
//!
//! # Convention (read this once)
//! A rotation is named after the two frames it relates: `q_a_to_b` / `c_a_to_b`.
//! Its direction cosine matrix **transforms vector components from frame A to frame B**:
//! `v_b = c_a_to_b * v_a` (a "passive" or frame rotation, as in Stevens & Lewis and
//! JSBSim's `Tl2b`). The quaternion `q_a_to_b` is the one whose [`Quat::to_dcm`] is
//! `c_a_to_b`; composition follows the frames: `q_a_to_c = q_a_to_b.then(q_b_to_c)`, and
//! `c_a_to_c = c_b_to_c * c_a_to_b`.
//!
//! Euler angles are the aerospace Z-Y-X sequence (yaw `psi`, pitch `theta`, roll `phi`):
//! `c_a_to_b = R1(phi) * R2(theta) * R3(psi)`. At pitch ±90° (gimbal lock) only
//! `psi - phi` (or `psi + phi`) is defined; [`dcm_to_euler`] then reports `phi = 0` and
//! puts the whole rotation into `psi`, so the result is always finite and round-trips
//! to the same DCM.

use nalgebra::{Matrix3, Vector3};

/// A unit quaternion `w + xi + yj + zk` describing a frame rotation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quat {
    /// Scalar part.
    pub w: f64,
    /// Vector part, i.
    pub x: f64,
    /// Vector part, j.
    pub y: f64,
    /// Vector part, k.
    pub z: f64,
}

/// Z-Y-X Euler angles, radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Euler {
    /// Roll (rotation about the final x axis), rad.
    pub phi_rad: f64,
    /// Pitch (rotation about the intermediate y axis), rad.
    pub theta_rad: f64,
    /// Yaw (rotation about the original z axis), rad.
    pub psi_rad: f64,
}

impl Euler {
    /// Euler angles from degrees (edge helper).
    pub fn from_deg(phi_deg: f64, theta_deg: f64, psi_deg: f64) -> Self {
        Self {
            phi_rad: phi_deg.to_radians(),
            theta_rad: theta_deg.to_radians(),
            psi_rad: psi_deg.to_radians(),
        }
    }
}

impl Default for Quat {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Quat {
    /// The identity rotation.
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };

    /// Builds a quaternion from its four components (not normalised).
    pub const fn new(w: f64, x: f64, y: f64, z: f64) -> Self {
        Self { w, x, y, z }
    }

    /// The frame rotation by `angle_rad` about the x, y or z axis (`axis` 0, 1, 2).
    pub fn about_axis(axis: usize, angle_rad: f64) -> Self {
        let (s, c) = (0.5 * angle_rad).sin_cos();
        match axis {
            0 => Self::new(c, s, 0.0, 0.0),
            1 => Self::new(c, 0.0, s, 0.0),
            _ => Self::new(c, 0.0, 0.0, s),
        }
    }

    /// The paper's Euler-to-quaternion: `q_a_to_b` for Z-Y-X Euler angles of B relative to A.
    pub fn from_euler(e: Euler) -> Self {
        let (sp, cp) = (0.5 * e.phi_rad).sin_cos();
        let (st, ct) = (0.5 * e.theta_rad).sin_cos();
        let (ss, cs) = (0.5 * e.psi_rad).sin_cos();
        Self {
            w: cp * ct * cs + sp * st * ss,
            x: sp * ct * cs - cp * st * ss,
            y: cp * st * cs + sp * ct * ss,
            z: cp * ct * ss - sp * st * cs,
        }
    }

    /// Squared norm.
    #[inline]
    pub fn norm_squared(&self) -> f64 {
        self.w * self.w + self.x * self.x + self.y * self.y + self.z * self.z
    }

    /// This quaternion scaled to unit norm.
    #[inline]
    pub fn normalized(&self) -> Self {
        let k = 1.0 / self.norm_squared().sqrt();
        Self::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// This quaternion scaled to unit norm, for one already near it (after an integration
    /// step): within 1e-6 of unit squared norm by the series of `1/√(1+δ)` to δ² (the
    /// first neglected term, 5/16·δ³, is below 4e-19), which spares the square root and
    /// the division on the step's critical path; [`Self::normalized`] farther away.
    #[inline]
    pub fn renormalized(&self) -> Self {
        let n2 = self.norm_squared();
        let d = n2 - 1.0;
        let k = if d.abs() < 1e-6 {
            1.0 + d * (-0.5 + 0.375 * d)
        } else {
            1.0 / n2.sqrt()
        };
        Self::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }

    /// The inverse rotation (`q_b_to_a` from `q_a_to_b`), for a unit quaternion.
    #[inline]
    pub fn conjugate(&self) -> Self {
        Self::new(self.w, -self.x, -self.y, -self.z)
    }

    /// Hamilton product `self ⊗ r`.
    #[inline]
    pub fn mul(&self, r: &Quat) -> Quat {
        let p = self;
        Quat {
            w: p.w * r.w - p.x * r.x - p.y * r.y - p.z * r.z,
            x: p.w * r.x + p.x * r.w + p.y * r.z - p.z * r.y,
            y: p.w * r.y - p.x * r.z + p.y * r.w + p.z * r.x,
            z: p.w * r.z + p.x * r.y - p.y * r.x + p.z * r.w,
        }
    }

    /// Composition by frames: `q_a_to_b.then(q_b_to_c) == q_a_to_c`.
    #[inline]
    pub fn then(&self, q_b_to_c: &Quat) -> Quat {
        self.mul(q_b_to_c)
    }

    /// The direction cosine matrix `c_a_to_b` of `q_a_to_b`.
    #[inline]
    pub fn to_dcm(&self) -> Matrix3<f64> {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        let (ww, xx, yy, zz) = (w * w, x * x, y * y, z * z);
        Matrix3::new(
            ww + xx - yy - zz,
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
            2.0 * (x * y - w * z),
            ww - xx + yy - zz,
            2.0 * (y * z + w * x),
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            ww - xx - yy + zz,
        )
    }

    /// The quaternion of a direction cosine matrix (Shepperd's method: always uses the
    /// largest of the four candidate pivots, so it is accurate for every rotation).
    /// The result has `w >= 0`.
    pub fn from_dcm(c: &Matrix3<f64>) -> Quat {
        let tr = c[(0, 0)] + c[(1, 1)] + c[(2, 2)];
        let cands = [tr, c[(0, 0)], c[(1, 1)], c[(2, 2)]];
        let mut k = 0;
        for i in 1..4 {
            if cands[i] > cands[k] {
                k = i;
            }
        }
        let q = match k {
            0 => {
                let s = 2.0 * (1.0 + tr).sqrt();
                Quat::new(
                    0.25 * s,
                    (c[(1, 2)] - c[(2, 1)]) / s,
                    (c[(2, 0)] - c[(0, 2)]) / s,
                    (c[(0, 1)] - c[(1, 0)]) / s,
                )
            }
            1 => {
                let s = 2.0 * (1.0 + 2.0 * c[(0, 0)] - tr).sqrt();
                Quat::new(
                    (c[(1, 2)] - c[(2, 1)]) / s,
                    0.25 * s,
                    (c[(0, 1)] + c[(1, 0)]) / s,
                    (c[(2, 0)] + c[(0, 2)]) / s,
                )
            }
            2 => {
                let s = 2.0 * (1.0 + 2.0 * c[(1, 1)] - tr).sqrt();
                Quat::new(
                    (c[(2, 0)] - c[(0, 2)]) / s,
                    (c[(0, 1)] + c[(1, 0)]) / s,
                    0.25 * s,
                    (c[(1, 2)] + c[(2, 1)]) / s,
                )
            }
            _ => {
                let s = 2.0 * (1.0 + 2.0 * c[(2, 2)] - tr).sqrt();
                Quat::new(
                    (c[(0, 1)] - c[(1, 0)]) / s,
                    (c[(2, 0)] + c[(0, 2)]) / s,
                    (c[(1, 2)] + c[(2, 1)]) / s,
                    0.25 * s,
                )
            }
        };
        let q = q.normalized();
        if q.w < 0.0 {
            Quat::new(-q.w, -q.x, -q.y, -q.z)
        } else {
            q
        }
    }

    /// Z-Y-X Euler angles of this rotation (see [`dcm_to_euler`]).
    pub fn to_euler(&self) -> Euler {
        dcm_to_euler(&self.to_dcm())
    }

    /// Transforms components from frame A to frame B: `v_b = c_a_to_b * v_a`.
    #[inline]
    pub fn transform(&self, v_a: &Vector3<f64>) -> Vector3<f64> {
        self.to_dcm() * v_a
    }

    /// Quaternion kinematics: the rate of `q_a_to_b` when frame B turns relative to frame A
    /// at `omega_b_wrt_a_b_radps` (components in B): `q̇ = ½ q ⊗ (0, ω)`.
    #[inline]
    pub fn derivative(&self, omega_b_wrt_a_b_radps: &Vector3<f64>) -> Quat {
        let (p, q, r) = (
            omega_b_wrt_a_b_radps.x,
            omega_b_wrt_a_b_radps.y,
            omega_b_wrt_a_b_radps.z,
        );
        Quat {
            w: 0.5 * (-self.x * p - self.y * q - self.z * r),
            x: 0.5 * (self.w * p + self.y * r - self.z * q),
            y: 0.5 * (self.w * q + self.z * p - self.x * r),
            z: 0.5 * (self.w * r + self.x * q - self.y * p),
        }
    }

    /// `self + k * d`, component-wise (integrator helper).
    #[inline]
    pub fn add_scaled(&self, d: &Quat, k: f64) -> Quat {
        Quat::new(
            self.w + k * d.w,
            self.x + k * d.x,
            self.y + k * d.y,
            self.z + k * d.z,
        )
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
}

/// True when every one of `xs` is finite, in one pass without a branch per value: a
/// value is infinite or NaN exactly when its exponent bits are all ones, and adding one
/// unit of the exponent's lowest bit to those bits carries into bit 63 exactly then. The
/// results are or-ed, so the compiler may combine them in any order (and in vector
/// registers), unlike a chain of `&&`. For the step's check, which passes on every step;
/// the part that failed is named by a slower search only when it does not.
#[inline(always)]
pub fn all_finite<const N: usize>(xs: [f64; N]) -> bool {
    const EXPONENT: u64 = 0x7ff0_0000_0000_0000;
    const EXPONENT_LSB: u64 = 0x0010_0000_0000_0000;
    xs.iter().fold(0u64, |acc, x| {
        acc | ((x.to_bits() & EXPONENT) + EXPONENT_LSB)
    }) >> 63
        == 0
}

/// The DCM `c_a_to_b` of Z-Y-X Euler angles, `R1(phi) R2(theta) R3(psi)`.
pub fn euler_to_dcm(e: Euler) -> Matrix3<f64> {
    let (sf, cf) = e.phi_rad.sin_cos();
    let (st, ct) = e.theta_rad.sin_cos();
    let (ss, cs) = e.psi_rad.sin_cos();
    Matrix3::new(
        ct * cs,
        ct * ss,
        -st,
        sf * st * cs - cf * ss,
        sf * st * ss + cf * cs,
        sf * ct,
        cf * st * cs + sf * ss,
        cf * st * ss - sf * cs,
        cf * ct,
    )
}

/// Z-Y-X Euler angles of the DCM `c_a_to_b`: `phi, psi` in (-π, π], `theta` in [-π/2, π/2].
///
/// Pitch comes from `atan2(-c13, hypot(c23, c33))`, accurate right up to ±90°. When
/// `cos(theta)` falls below 1e-12 the roll and yaw axes coincide; the function then
/// returns `phi = 0` and the combined angle in `psi`.
pub fn dcm_to_euler(c: &Matrix3<f64>) -> Euler {
    let c13 = c[(0, 2)].clamp(-1.0, 1.0);
    let cos_theta = c[(1, 2)].hypot(c[(2, 2)]);
    let theta = (-c13).atan2(cos_theta);
    if cos_theta < 1e-12 {
        // Gimbal lock: C = R2(±90°) R3(psi - or + phi). With phi = 0,
        // c21 = -sin(psi), c22 = cos(psi).
        Euler {
            phi_rad: 0.0,
            theta_rad: theta,
            psi_rad: (-c[(1, 0)]).atan2(c[(1, 1)]),
        }
    } else {
        Euler {
            phi_rad: c[(1, 2)].atan2(c[(2, 2)]),
            theta_rad: theta,
            psi_rad: c[(0, 1)].atan2(c[(0, 0)]),
        }
    }
}

/// Wraps an angle to (-π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a % two_pi;
    if r > std::f64::consts::PI {
        r -= two_pi;
    } else if r <= -std::f64::consts::PI {
        r += two_pi;
    }
    r
}

/// Wraps an angle to [0, 2π).
pub fn wrap_two_pi(a: f64) -> f64 {
    let r = a.rem_euclid(std::f64::consts::TAU);
    if r >= std::f64::consts::TAU { 0.0 } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close_m(a: &Matrix3<f64>, b: &Matrix3<f64>, tol: f64) -> bool {
        (a - b).abs().max() < tol
    }

    /// A small deterministic generator so the sweep is repeatable without extra crates.
    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn elementary_rotations_match_textbook_matrices() {
        // A frame rotation by psi about z: v_b = R3(psi) v_a.
        let psi = 0.3f64;
        let c = Quat::about_axis(2, psi).to_dcm();
        let r3 = Matrix3::new(
            psi.cos(),
            psi.sin(),
            0.0,
            -psi.sin(),
            psi.cos(),
            0.0,
            0.0,
            0.0,
            1.0,
        );
        assert!(close_m(&c, &r3, 1e-15));
        // Heading 90° (nose east): the north axis appears as -y in body axes... and
        // east appears as +x (forward).
        let q = Quat::from_euler(Euler::from_deg(0.0, 0.0, 90.0));
        let east_b = q.transform(&Vector3::new(0.0, 1.0, 0.0));
        assert!((east_b - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
    }

    #[test]
    fn euler_quat_dcm_round_trips() {
        let mut seed = 7u64;
        for _ in 0..2000 {
            let e = Euler {
                phi_rad: (lcg(&mut seed) * 2.0 - 1.0) * 3.13,
                theta_rad: (lcg(&mut seed) * 2.0 - 1.0) * 1.57,
                psi_rad: (lcg(&mut seed) * 2.0 - 1.0) * 3.13,
            };
            let q = Quat::from_euler(e);
            assert!((q.norm_squared() - 1.0).abs() < 1e-14);
            let c = euler_to_dcm(e);
            assert!(close_m(&q.to_dcm(), &c, 1e-14));
            let q2 = Quat::from_dcm(&c);
            let same =
                (q2.w - q.w).abs() + (q2.x - q.x).abs() + (q2.y - q.y).abs() + (q2.z - q.z).abs();
            let flip =
                (q2.w + q.w).abs() + (q2.x + q.x).abs() + (q2.y + q.y).abs() + (q2.z + q.z).abs();
            assert!(same.min(flip) < 1e-13);
            let e2 = dcm_to_euler(&c);
            assert!((e2.phi_rad - e.phi_rad).abs() < 1e-12);
            assert!((e2.theta_rad - e.theta_rad).abs() < 1e-12);
            assert!((e2.psi_rad - e.psi_rad).abs() < 1e-12);
        }
    }

    #[test]
    fn composition_follows_frames() {
        let q_ab = Quat::from_euler(Euler::from_deg(10.0, 20.0, 30.0));
        let q_bc = Quat::from_euler(Euler::from_deg(-40.0, 5.0, 100.0));
        let q_ac = q_ab.then(&q_bc);
        assert!(close_m(
            &q_ac.to_dcm(),
            &(q_bc.to_dcm() * q_ab.to_dcm()),
            1e-14
        ));
        let back = q_ac.then(&q_bc.conjugate());
        assert!(close_m(&back.to_dcm(), &q_ab.to_dcm(), 1e-14));
    }

    #[test]
    fn pitch_plus_minus_90_is_well_defined() {
        for theta in [FRAC_PI_2, -FRAC_PI_2] {
            for (phi, psi) in [(0.0, 0.7), (0.4, 0.7), (-1.0, 2.0)] {
                let e = Euler {
                    phi_rad: phi,
                    theta_rad: theta,
                    psi_rad: psi,
                };
                let c = euler_to_dcm(e);
                let e2 = dcm_to_euler(&c);
                assert!(e2.phi_rad.is_finite() && e2.psi_rad.is_finite());
                assert_eq!(e2.phi_rad, 0.0);
                assert!((e2.theta_rad - theta).abs() < 1e-7);
                assert!(close_m(&euler_to_dcm(e2), &c, 1e-12), "{e:?} -> {e2:?}");
            }
        }
        // Just short of the lock the ordinary branch is still used and exact.
        let e = Euler {
            phi_rad: 0.3,
            theta_rad: FRAC_PI_2 - 1e-6,
            psi_rad: -0.2,
        };
        let e2 = dcm_to_euler(&euler_to_dcm(e));
        assert!((e2.phi_rad - 0.3).abs() < 1e-8 && (e2.psi_rad + 0.2).abs() < 1e-8);
    }

    #[test]
    fn kinematics_integrates_a_constant_rate() {
        // Spin at 0.5 rad/s about body z for 2 s: yaw 1 rad.
        let omega = Vector3::new(0.0, 0.0, 0.5);
        let mut q = Quat::IDENTITY;
        let dt = 1e-3;
        for _ in 0..2000 {
            // RK4 on q̇ = ½ q ⊗ ω with constant ω.
            let k1 = q.derivative(&omega);
            let k2 = q.add_scaled(&k1, 0.5 * dt).derivative(&omega);
            let k3 = q.add_scaled(&k2, 0.5 * dt).derivative(&omega);
            let k4 = q.add_scaled(&k3, dt).derivative(&omega);
            q = Quat::new(
                q.w + dt / 6.0 * (k1.w + 2.0 * k2.w + 2.0 * k3.w + k4.w),
                q.x + dt / 6.0 * (k1.x + 2.0 * k2.x + 2.0 * k3.x + k4.x),
                q.y + dt / 6.0 * (k1.y + 2.0 * k2.y + 2.0 * k3.y + k4.y),
                q.z + dt / 6.0 * (k1.z + 2.0 * k2.z + 2.0 * k3.z + k4.z),
            )
            .normalized();
        }
        let e = q.to_euler();
        assert!((e.psi_rad - 1.0).abs() < 1e-12, "{e:?}");
    }

    /// `all_finite` is `is_finite` over the values, at the edges of the exponent too.
    #[test]
    fn all_finite_is_every_value_finite() {
        let edges = [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 4.0,
            -f64::MAX,
            f64::MAX,
            1.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
        ];
        for &a in &edges {
            for &b in &edges {
                let xs = [1.5, a, -2.0, b, 3.0];
                assert_eq!(all_finite(xs), xs.iter().all(|x| x.is_finite()), "{a} {b}");
            }
            assert_eq!(all_finite([a]), a.is_finite(), "{a}");
        }
        assert!(all_finite::<0>([]));
    }

    /// Near unit norm (where an integration step leaves an attitude quaternion) the
    /// series renormalisation is the exact one to within an ulp; farther away it is the
    /// exact one.
    #[test]
    fn renormalized_is_normalized() {
        let q = Quat::from_euler(Euler {
            phi_rad: 0.3,
            theta_rad: -1.1,
            psi_rad: 2.5,
        });
        let mut worst: f64 = 0.0;
        for k in [
            1.0,
            1.0 + 1e-15,
            1.0 - 3e-13,
            1.0 + 2e-9,
            1.0 - 4.9e-7,
            1.0 + 4.9e-7,
        ] {
            let p = Quat::new(q.w * k, q.x * k, q.y * k, q.z * k);
            let (a, b) = (p.renormalized(), p.normalized());
            for (x, y) in [(a.w, b.w), (a.x, b.x), (a.y, b.y), (a.z, b.z)] {
                worst = worst.max((x - y).abs());
            }
            assert!((a.norm_squared() - 1.0).abs() < 4.0 * f64::EPSILON, "{k}");
        }
        assert!(worst <= 2.0 * f64::EPSILON, "worst difference {worst:e}");
        let far = Quat::new(q.w * 3.0, q.x * 3.0, q.y * 3.0, q.z * 3.0);
        assert_eq!(far.renormalized(), far.normalized());
    }

    #[test]
    fn wrapping() {
        assert!((wrap_pi(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_pi(-0.1) + 0.1).abs() < 1e-15);
        assert!((wrap_two_pi(-0.1) - (std::f64::consts::TAU - 0.1)).abs() < 1e-15);
    }
}

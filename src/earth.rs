//! The earth: WGS-84 (or a sphere), geodetic <-> ECEF, the local NED frame, rotation and gravity.
//!
//! Frames: **ECEF** (earth-centred, earth-fixed; +x through 0°N 0°E, +z through the North
//! Pole, rotating with the earth at [`EarthModel::omega_radps`] about +z) and **NED** (north,
//! east, down at a point: down along the ellipsoid normal, so "geodetic" NED).
//!
//! Gravity is *gravitation* only (the attraction of the earth's mass). The centripetal
//! term of the rotating frame is kept apart, in the equations of motion, so that
//! `gravitation + centripetal` is the plumb-line gravity an observer on the earth feels.

use crate::math::Quat;
use nalgebra::{Matrix3, Vector3};

/// A reference ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// Semi-major axis, m.
    pub a_m: f64,
    /// Semi-minor axis, m.
    pub b_m: f64,
    /// First eccentricity squared.
    pub e2: f64,
    /// Second eccentricity squared.
    pub ep2: f64,
}

impl Ellipsoid {
    /// An ellipsoid from its semi-major axis and flattening.
    pub const fn from_a_f(a_m: f64, f: f64) -> Self {
        let b_m = a_m * (1.0 - f);
        let e2 = f * (2.0 - f);
        Self {
            a_m,
            b_m,
            e2,
            ep2: e2 / (1.0 - e2),
        }
    }
}

/// WGS-84 semi-major axis, m.
pub const WGS84_A_M: f64 = 6_378_137.0;
/// WGS-84 flattening.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// WGS-84 ellipsoid.
pub const WGS84: Ellipsoid = Ellipsoid::from_a_f(WGS84_A_M, WGS84_F);
/// WGS-84 earth rotation rate, rad/s.
pub const WGS84_OMEGA_RADPS: f64 = 7.292_115e-5;
/// WGS-84 gravitational constant GM (with the atmosphere), m³/s².
pub const WGS84_GM_M3PS2: f64 = 3.986_004_418e14;
/// Second zonal harmonic J2 as the NESC check cases use it (WGS-84, unnormalised).
pub const WGS84_J2: f64 = 1.082_629_82e-3;
/// The spherical earth of NESC check cases 4 and 5: 6 371 007.1809 m (20 902 254.53 ft),
/// the WGS-84 authalic radius.
///
/// The check-case summary quotes 20 902 255.199 ft, but every reference tool's trajectory
/// starts at ECEF x = 20 932 254.5305 ft with altitude 30 000 ft and gravity
/// 32.12631207 ft/s² (= GM/r² with the WGS-84 GM at exactly that radius): the tools
/// computed with 6 371 007.1809 m, 0.67 ft below the quoted figure. aerofed follows the
/// data ([`NESC_SPHERE_RADIUS_QUOTED_FT`] keeps the quoted value for reference).
pub const NESC_SPHERE_RADIUS_M: f64 = 6_371_007.180_9;
/// The spherical-earth radius as the check-case summary quotes it, ft (see
/// [`NESC_SPHERE_RADIUS_M`]).
pub const NESC_SPHERE_RADIUS_QUOTED_FT: f64 = 20_902_255.199;

/// A geodetic position: latitude and longitude in radians, height above the ellipsoid in m.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Geodetic {
    /// Geodetic latitude, rad (+north).
    pub lat_rad: f64,
    /// Longitude, rad (+east), in (-π, π].
    pub lon_rad: f64,
    /// Height above the ellipsoid (or sphere), m.
    pub alt_m: f64,
}

impl Geodetic {
    /// From degrees and metres (edge helper).
    pub fn from_deg(lat_deg: f64, lon_deg: f64, alt_m: f64) -> Self {
        Self {
            lat_rad: lat_deg.to_radians(),
            lon_rad: lon_deg.to_radians(),
            alt_m,
        }
    }
}

/// The sines and cosines of a geodetic position, with its height: what the step needs
/// of a position, computed without any inverse trigonometric function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodeticTrig {
    /// sin(latitude).
    pub sin_lat: f64,
    /// cos(latitude), >= 0.
    pub cos_lat: f64,
    /// sin(longitude) (0 on the polar axis).
    pub sin_lon: f64,
    /// cos(longitude) (1 on the polar axis).
    pub cos_lon: f64,
    /// Height above the ellipsoid (or sphere), m.
    pub alt_m: f64,
}

impl GeodeticTrig {
    /// The angles themselves.
    pub fn to_geodetic(&self) -> Geodetic {
        Geodetic {
            lat_rad: self.sin_lat.atan2(self.cos_lat),
            lon_rad: self.sin_lon.atan2(self.cos_lon),
            alt_m: self.alt_m,
        }
    }

    /// The DCM from ECEF to the NED frame at this point.
    #[inline]
    pub fn c_ecef_to_ned(&self) -> Matrix3<f64> {
        let (sf, cf, sl, cl) = (self.sin_lat, self.cos_lat, self.sin_lon, self.cos_lon);
        Matrix3::new(
            -sf * cl,
            -sf * sl,
            cf,
            -sl,
            cl,
            0.0,
            -cf * cl,
            -cf * sl,
            -sf,
        )
    }
}

/// A point whose geodetic position was converted exactly, with what converting points
/// near it needs ([`EarthModel::geodetic_anchor`],
/// [`EarthModel::ecef_to_geodetic_trig_anchored`]). The integrator keeps one per vehicle
/// and renews it when the vehicle has moved farther than [`Self::RADIUS_M`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodeticAnchor {
    /// The anchor point, ECEF, m.
    pub pos_ecef_m: Vector3<f64>,
    /// Its exact geodetic position.
    pub trig: GeodeticTrig,
    c_ecef_to_ned: Matrix3<f64>,
    /// 1 / (M + h), 1 / (N + h), 1 / p (p = (N + h) cos φ, the distance from the polar
    /// axis), tan φ at the anchor.
    inv_m: f64,
    inv_n: f64,
    inv_p: f64,
    tan_lat: f64,
    /// The square of the radius it serves (negative: serves no point).
    radius2_m2: f64,
    /// The earth shape it was made on.
    shape: Shape,
}

impl GeodeticAnchor {
    /// How far from the anchor points are converted from it, m.
    pub const RADIUS_M: f64 = 200.0;

    /// Whether [`EarthModel::ecef_to_geodetic_trig_anchored`] converts `r_ecef_m` from
    /// this anchor on `earth`.
    #[inline]
    pub fn serves(&self, earth: &EarthModel, r_ecef_m: &Vector3<f64>) -> bool {
        (r_ecef_m - self.pos_ecef_m).norm_squared() <= self.radius2_m2 && earth.shape == self.shape
    }
}

/// A point near a [`GeodeticAnchor`]: its north, east and down offsets in the anchor's NED
/// frame and its height ([`EarthModel::anchored_offset`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchoredOffset {
    /// North offset, m.
    pub n_m: f64,
    /// East offset, m.
    pub e_m: f64,
    /// Down offset, m.
    pub d_m: f64,
    /// Height above the ellipsoid (or sphere), m.
    pub alt_m: f64,
}

impl AnchoredOffset {
    /// The point's latitude and longitude (sines and cosines) from the anchor it was
    /// offset from, to third order in offset / earth radius:
    ///
    /// ```text
    /// Δφ = n/(M+h) · (1 + d/(M+h)) − tan φ · e² / (2 (M+h)(N+h))
    /// Δλ = atan(e / (p − n sin φ − d cos φ))            (exact; by its series)
    /// ```
    ///
    /// (see [`EarthModel::ecef_to_geodetic_trig_anchored`]).
    #[inline(always)]
    pub fn trig(&self, anchor: &GeodeticAnchor) -> GeodeticTrig {
        let (n, e, d) = (self.n_m, self.e_m, self.d_m);
        let (im, inn) = (anchor.inv_m, anchor.inv_n);
        let dlat = n * im * (1.0 + d * im) - 0.5 * anchor.tan_lat * e * e * im * inn;
        // e / (p − n sin φ − d cos φ) = g0 / (1 − q), to q³; then atan to g³.
        let t = &anchor.trig;
        let q = (n * t.sin_lat + d * t.cos_lat) * anchor.inv_p;
        let g = e * anchor.inv_p * (1.0 + q * (1.0 + q));
        let dlon = g * (1.0 - g * g / 3.0);
        // sin and cos of the angle sums: |Δφ| < 4e-5 rad and |Δλ| < 1e-3 rad (the anchor
        // serves nothing nearer the axis), so the series stop at Δ³ (cos: Δ⁴/24 < 5e-14).
        let (sd, cd) = (dlat * (1.0 - dlat * dlat / 6.0), 1.0 - 0.5 * dlat * dlat);
        let (sl, cl) = (dlon * (1.0 - dlon * dlon / 6.0), 1.0 - 0.5 * dlon * dlon);
        GeodeticTrig {
            sin_lat: t.sin_lat * cd + t.cos_lat * sd,
            cos_lat: t.cos_lat * cd - t.sin_lat * sd,
            sin_lon: t.sin_lon * cl + t.cos_lon * sl,
            cos_lon: t.cos_lon * cl - t.sin_lon * sl,
            alt_m: self.alt_m,
        }
    }
}

/// The DCM from ECEF to NED at a latitude and longitude.
pub fn c_ecef_to_ned(lat_rad: f64, lon_rad: f64) -> Matrix3<f64> {
    let (sin_lat, cos_lat) = lat_rad.sin_cos();
    let (sin_lon, cos_lon) = lon_rad.sin_cos();
    GeodeticTrig {
        sin_lat,
        cos_lat,
        sin_lon,
        cos_lon,
        alt_m: 0.0,
    }
    .c_ecef_to_ned()
}

/// The quaternion from ECEF to NED at a latitude and longitude:
/// a rotation by `lon` about z, then by `-(lat + 90°)` about the new y.
pub fn q_ecef_to_ned(lat_rad: f64, lon_rad: f64) -> Quat {
    Quat::about_axis(2, lon_rad).then(&Quat::about_axis(
        1,
        -(lat_rad + std::f64::consts::FRAC_PI_2),
    ))
}

/// The shape of the earth model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// An oblate ellipsoid; positions are geodetic.
    Ellipsoid(Ellipsoid),
    /// A sphere of the given radius; "latitude" is geocentric and height is above the sphere.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
}

/// The gravitation model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gravitation {
    /// Point mass plus the J2 zonal term (WGS-84 as used by the NESC check cases).
    J2 {
        /// GM, m³/s².
        gm_m3ps2: f64,
        /// J2 (unnormalised).
        j2: f64,
        /// Reference radius for J2, m.
        a_m: f64,
    },
    /// Inverse-square point mass, GM/r².
    PointMass {
        /// GM, m³/s².
        gm_m3ps2: f64,
    },
    /// A uniform field of constant magnitude along the local down direction (the
    /// ellipsoid normal). The F-16 package's published trim was computed with 32.174 ft/s².
    Uniform {
        /// Magnitude, m/s².
        g_mps2: f64,
    },
}

/// An earth model: shape, gravitation and rotation rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarthModel {
    /// The shape used for geodetic positions and the NED frame.
    pub shape: Shape,
    /// The gravitation model.
    pub gravitation: Gravitation,
    /// Rotation rate about ECEF +z, rad/s (0 for a non-rotating earth).
    pub omega_radps: f64,
}

impl Default for EarthModel {
    fn default() -> Self {
        Self::wgs84()
    }
}

impl EarthModel {
    /// The rotating WGS-84 ellipsoid with J2 gravitation.
    pub const fn wgs84() -> Self {
        Self {
            shape: Shape::Ellipsoid(WGS84),
            gravitation: Gravitation::J2 {
                gm_m3ps2: WGS84_GM_M3PS2,
                j2: WGS84_J2,
                a_m: WGS84_A_M,
            },
            omega_radps: WGS84_OMEGA_RADPS,
        }
    }

    /// A sphere with GM/r² gravitation, rotating at the WGS-84 rate or not.
    pub const fn sphere(radius_m: f64, rotating: bool) -> Self {
        Self {
            shape: Shape::Sphere { radius_m },
            gravitation: Gravitation::PointMass {
                gm_m3ps2: WGS84_GM_M3PS2,
            },
            omega_radps: if rotating { WGS84_OMEGA_RADPS } else { 0.0 },
        }
    }

    /// The earth's angular velocity relative to inertial space, ECEF axes, rad/s.
    #[inline]
    pub fn omega_ecef_radps(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.omega_radps)
    }

    /// ECEF position of a geodetic point, m.
    pub fn geodetic_to_ecef(&self, g: &Geodetic) -> Vector3<f64> {
        let (sf, cf) = g.lat_rad.sin_cos();
        let (sl, cl) = g.lon_rad.sin_cos();
        match self.shape {
            Shape::Ellipsoid(e) => {
                let n = e.a_m / (1.0 - e.e2 * sf * sf).sqrt();
                Vector3::new(
                    (n + g.alt_m) * cf * cl,
                    (n + g.alt_m) * cf * sl,
                    (n * (1.0 - e.e2) + g.alt_m) * sf,
                )
            }
            Shape::Sphere { radius_m } => {
                let r = radius_m + g.alt_m;
                Vector3::new(r * cf * cl, r * cf * sl, r * sf)
            }
        }
    }

    /// Geodetic position of an ECEF point.
    pub fn ecef_to_geodetic(&self, r_ecef_m: &Vector3<f64>) -> Geodetic {
        self.ecef_to_geodetic_trig(r_ecef_m).to_geodetic()
    }

    /// Sines and cosines of the geodetic position of an ECEF point, and its height.
    ///
    /// For the ellipsoid: Bowring's (1976) starting value refined by one fixed-point
    /// iteration of `tan φ = (z + e² N sin φ) / p`, carried in tangent form so that no
    /// trigonometric function is called; the height is `p cos φ + z sin φ − a·w`, which
    /// is well conditioned at every latitude. Round trip better than 1e-6 m and 1e-11°
    /// from pole to pole and from -1 km to 100 km (see the tests).
    #[inline]
    pub fn ecef_to_geodetic_trig(&self, r: &Vector3<f64>) -> GeodeticTrig {
        let p = (r.x * r.x + r.y * r.y).sqrt();
        let (sin_lon, cos_lon) = if p > 0.0 {
            (r.y / p, r.x / p)
        } else {
            (0.0, 1.0)
        };
        match self.shape {
            Shape::Sphere { radius_m } => {
                let rn = r.norm();
                GeodeticTrig {
                    sin_lat: r.z / rn,
                    cos_lat: p / rn,
                    sin_lon,
                    cos_lon,
                    alt_m: rn - radius_m,
                }
            }
            Shape::Ellipsoid(e) => {
                let z = r.z;
                if p < 1e-9 * e.a_m {
                    // On (or within nanometres of) the polar axis.
                    let sign = if z >= 0.0 { 1.0 } else { -1.0 };
                    return GeodeticTrig {
                        sin_lat: sign,
                        cos_lat: 0.0,
                        sin_lon,
                        cos_lon,
                        alt_m: z.abs() - e.b_m,
                    };
                }
                // Bowring's starting value through the parametric latitude beta.
                let tb = (z * e.a_m) / (p * e.b_m);
                let cb = 1.0 / (1.0 + tb * tb).sqrt();
                let sb = tb * cb;
                let mut t = (z + e.ep2 * e.b_m * sb * sb * sb) / (p - e.e2 * e.a_m * cb * cb * cb);
                // One fixed-point refinement: Bowring alone is within 0.1 mm and 1e-9°
                // over -1 km..100 km; one iteration brings it to 1e-6 m and 1e-11°.
                {
                    let s = t / (1.0 + t * t).sqrt();
                    let n = e.a_m / (1.0 - e.e2 * s * s).sqrt();
                    t = (z + e.e2 * n * s) / p;
                }
                let cf = 1.0 / (1.0 + t * t).sqrt();
                let sf = t * cf;
                let w = (1.0 - e.e2 * sf * sf).sqrt();
                GeodeticTrig {
                    sin_lat: sf,
                    cos_lat: cf,
                    sin_lon,
                    cos_lon,
                    alt_m: p * cf + z * sf - e.a_m * w,
                }
            }
        }
    }

    /// An anchor at an ECEF point: its exact geodetic position (by
    /// [`ecef_to_geodetic_trig`](Self::ecef_to_geodetic_trig)) and what
    /// [`ecef_to_geodetic_trig_anchored`](Self::ecef_to_geodetic_trig_anchored) needs to
    /// convert points near it without square roots or divisions.
    pub fn geodetic_anchor(&self, r_ecef_m: &Vector3<f64>) -> GeodeticAnchor {
        let trig = self.ecef_to_geodetic_trig(r_ecef_m);
        // Radii of curvature in the meridian (M) and the prime vertical (N).
        let (m, n) = match self.shape {
            Shape::Ellipsoid(e) => {
                let w2 = 1.0 - e.e2 * trig.sin_lat * trig.sin_lat;
                let n = e.a_m / w2.sqrt();
                (n * (1.0 - e.e2) / w2, n)
            }
            Shape::Sphere { radius_m } => (radius_m, radius_m),
        };
        let inv_m = 1.0 / (m + trig.alt_m);
        let inv_n = 1.0 / (n + trig.alt_m);
        // Distance from the polar axis: near the poles the longitude's series would need
        // more terms, so within 1000 anchor radii of the axis (about 1.8° of latitude)
        // there is no anchored conversion.
        let p_m = (n + trig.alt_m) * trig.cos_lat;
        let usable = p_m > 1000.0 * GeodeticAnchor::RADIUS_M;
        GeodeticAnchor {
            pos_ecef_m: *r_ecef_m,
            trig,
            c_ecef_to_ned: trig.c_ecef_to_ned(),
            inv_m,
            inv_n,
            inv_p: if usable { 1.0 / p_m } else { 0.0 },
            tan_lat: if usable {
                trig.sin_lat / trig.cos_lat
            } else {
                0.0
            },
            radius2_m2: if usable {
                GeodeticAnchor::RADIUS_M * GeodeticAnchor::RADIUS_M
            } else {
                -1.0
            },
            shape: self.shape,
        }
    }

    /// The geodetic position of a point within [`GeodeticAnchor::RADIUS_M`] of `anchor`,
    /// from its north, east and down offsets `(n, e, d)` in the anchor's NED frame, to
    /// third order in offset / earth radius:
    ///
    /// ```text
    /// Δφ = n/(M+h) · (1 + d/(M+h)) − tan φ · e² / (2 (M+h)(N+h))
    /// Δλ = atan(e / (p − n sin φ − d cos φ))            (exact; by its series)
    /// Δh = −d + n²/(2(M+h)) · (1 + d/(M+h)) + e²/(2(N+h)) · (1 + d/(N+h))
    /// ```
    ///
    /// (M, N: the radii of curvature at the anchor, p = (N+h) cos φ its distance from the
    /// polar axis). The neglected terms are of order `e²·(D/R)²` and `(D/R)³`: within
    /// 200 m, 1e-11 in the sines and cosines and 1e-8 m in height, finer than the exact
    /// conversion's own 1e-6 m (see the tests). `None` when the point is farther than the
    /// anchor's radius, the anchor is within 1.8° of a pole, or the earth model is not the
    /// anchor's: the caller then converts exactly.
    #[inline(always)]
    pub fn ecef_to_geodetic_trig_anchored(
        &self,
        r_ecef_m: &Vector3<f64>,
        anchor: &GeodeticAnchor,
    ) -> Option<GeodeticTrig> {
        self.anchored_offset(r_ecef_m, anchor)
            .map(|o| o.trig(anchor))
    }

    /// The first half of
    /// [`ecef_to_geodetic_trig_anchored`](Self::ecef_to_geodetic_trig_anchored): the
    /// point's offsets in the anchor's NED frame and its height (the `Δh` series), for a
    /// caller that needs the height before, or without, the latitude and longitude
    /// ([`AnchoredOffset::trig`]). `None` as there.
    #[inline(always)]
    pub fn anchored_offset(
        &self,
        r_ecef_m: &Vector3<f64>,
        anchor: &GeodeticAnchor,
    ) -> Option<AnchoredOffset> {
        if !anchor.serves(self, r_ecef_m) {
            return None;
        }
        let dr = r_ecef_m - anchor.pos_ecef_m;
        let ned = anchor.c_ecef_to_ned * dr;
        let (n, e, d) = (ned.x, ned.y, ned.z);
        let (im, inn) = (anchor.inv_m, anchor.inv_n);
        let dalt = -d + 0.5 * n * n * im * (1.0 + d * im) + 0.5 * e * e * inn * (1.0 + d * inn);
        Some(AnchoredOffset {
            n_m: n,
            e_m: e,
            d_m: d,
            alt_m: anchor.trig.alt_m + dalt,
        })
    }

    /// Gravitational acceleration at an ECEF point, ECEF axes, m/s².
    #[inline]
    pub fn gravitation_ecef_mps2(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let r2 = r.norm_squared();
        let rn = r2.sqrt();
        match self.gravitation {
            Gravitation::Uniform { g_mps2 } => {
                let t = self.ecef_to_geodetic_trig(r);
                // Down along the normal, in ECEF: -(cos φ cos λ, cos φ sin λ, sin φ).
                -Vector3::new(t.cos_lat * t.cos_lon, t.cos_lat * t.sin_lon, t.sin_lat) * g_mps2
            }
            Gravitation::PointMass { gm_m3ps2 } => -r * (gm_m3ps2 / (r2 * rn)),
            Gravitation::J2 { gm_m3ps2, j2, a_m } => {
                let k = 1.5 * j2 * a_m * a_m / r2;
                let zr2 = r.z * r.z / r2;
                let g = gm_m3ps2 / (r2 * rn);
                Vector3::new(
                    -g * r.x * (1.0 + k * (1.0 - 5.0 * zr2)),
                    -g * r.y * (1.0 + k * (1.0 - 5.0 * zr2)),
                    -g * r.z * (1.0 + k * (3.0 - 5.0 * zr2)),
                )
            }
        }
    }

    /// Centripetal acceleration `-ω × (ω × r)` of a point fixed to the earth, ECEF axes, m/s².
    #[inline]
    pub fn centripetal_ecef_mps2(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let w2 = self.omega_radps * self.omega_radps;
        Vector3::new(w2 * r.x, w2 * r.y, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_points() {
        let e = EarthModel::wgs84();
        let r = e.geodetic_to_ecef(&Geodetic::from_deg(0.0, 0.0, 0.0));
        assert!((r - Vector3::new(WGS84_A_M, 0.0, 0.0)).norm() < 1e-9);
        let r = e.geodetic_to_ecef(&Geodetic::from_deg(90.0, 0.0, 0.0));
        assert!((r.z - WGS84.b_m).abs() < 1e-9 && r.x.abs() < 1e-6);
        assert!((WGS84.b_m - 6_356_752.314_245).abs() < 1e-6);
        // NESC case 1 initial position: 30 000 ft over 0°N 0°E is x = 2.09556463253E7 ft.
        let r = e.geodetic_to_ecef(&Geodetic::from_deg(0.0, 0.0, 30_000.0 * 0.3048));
        assert!((r.x / 0.3048 - 2.095_564_632_53e7).abs() < 1e-3);
    }

    #[test]
    fn geodetic_round_trip_over_the_whole_domain() {
        let e = EarthModel::wgs84();
        let mut worst_m: f64 = 0.0;
        let mut worst_deg: f64 = 0.0;
        let mut lat = -90.0;
        while lat <= 90.0 {
            for lon in [-180.0, -179.9, -45.0, 0.0, 0.001, 33.3, 120.0, 179.99] {
                for alt in [-1000.0, 0.0, 1.0, 3048.0, 11_000.0, 50_000.0, 100_000.0] {
                    let g = Geodetic::from_deg(lat, lon, alt);
                    let r = e.geodetic_to_ecef(&g);
                    let g2 = e.ecef_to_geodetic(&r);
                    let r2 = e.geodetic_to_ecef(&g2);
                    worst_m = worst_m.max((r2 - r).norm()).max((g2.alt_m - alt).abs());
                    worst_deg = worst_deg.max((g2.lat_rad - g.lat_rad).abs().to_degrees());
                    if lat.abs() < 90.0 {
                        let dl = crate::math::wrap_pi(g2.lon_rad - g.lon_rad);
                        worst_deg = worst_deg.max(dl.abs().to_degrees());
                    }
                }
            }
            lat += 0.25;
        }
        assert!(worst_m < 1e-6, "worst position error {worst_m} m");
        assert!(worst_deg < 1e-11, "worst angle error {worst_deg} deg");
    }

    /// Anchored conversion vs the exact one for points up to the anchor's radius away,
    /// in every direction, from pole to pole (outside 1.8° of the poles, where the
    /// anchor declines) and from -1 km to 100 km, on the ellipsoid and the sphere.
    #[test]
    fn anchored_conversion_matches_the_exact_one() {
        let (mut worst_alt_m, mut worst_trig): (f64, f64) = (0.0, 0.0);
        for e in [
            EarthModel::wgs84(),
            EarthModel::sphere(NESC_SPHERE_RADIUS_M, true),
        ] {
            for lat in [
                -89.9, -88.0, -60.0, -30.0, 0.0, 0.5, 36.0, 60.0, 85.0, 88.0, 89.9,
            ] {
                for alt in [-1000.0, 0.0, 3000.0, 12_000.0, 100_000.0] {
                    let r0 = e.geodetic_to_ecef(&Geodetic::from_deg(lat, -75.0, alt));
                    let anchor = e.geodetic_anchor(&r0);
                    if f64::abs(lat) > 88.3 {
                        // Within 1.8° of a pole the anchor serves no point.
                        assert!(e.ecef_to_geodetic_trig_anchored(&r0, &anchor).is_none());
                        continue;
                    }
                    for k in 0..26 {
                        // The 26 neighbours of a cube, scaled to the anchor's radius.
                        let k = if k >= 13 { k + 1 } else { k };
                        let dir = Vector3::new(
                            (k % 3) as f64 - 1.0,
                            ((k / 3) % 3) as f64 - 1.0,
                            (k / 9) as f64 - 1.0,
                        )
                        .normalize();
                        for dist in [0.3, 10.0, GeodeticAnchor::RADIUS_M * 0.999] {
                            let r = r0 + dir * dist;
                            let exact = e.ecef_to_geodetic_trig(&r);
                            let fast = e.ecef_to_geodetic_trig_anchored(&r, &anchor).unwrap();
                            worst_alt_m = worst_alt_m.max((fast.alt_m - exact.alt_m).abs());
                            for (a, b) in [
                                (fast.sin_lat, exact.sin_lat),
                                (fast.cos_lat, exact.cos_lat),
                                (fast.sin_lon, exact.sin_lon),
                                (fast.cos_lon, exact.cos_lon),
                            ] {
                                worst_trig = worst_trig.max((a - b).abs());
                            }
                        }
                    }
                    // Beyond the radius the anchor declines.
                    let far = r0 + Vector3::new(0.0, 0.0, GeodeticAnchor::RADIUS_M * 1.01);
                    assert!(e.ecef_to_geodetic_trig_anchored(&far, &anchor).is_none());
                }
            }
            // An anchor on another earth model declines.
            let r0 = e.geodetic_to_ecef(&Geodetic::from_deg(10.0, 0.0, 0.0));
            let other = EarthModel::sphere(6.0e6, false);
            assert!(
                other
                    .ecef_to_geodetic_trig_anchored(&r0, &e.geodetic_anchor(&r0))
                    .is_none()
            );
        }
        println!("worst: alt {worst_alt_m:e} m, sin/cos {worst_trig:e}");
        assert!(worst_alt_m < 2e-8, "worst altitude error {worst_alt_m} m");
        assert!(worst_trig < 1e-11, "worst sin/cos error {worst_trig}");
    }

    #[test]
    fn ned_frame_and_quaternion_agree() {
        for (lat, lon) in [(0.0, 0.0), (45.0, -75.0), (-89.0, 170.0), (90.0, 0.0)] {
            let (la, lo) = (f64::to_radians(lat), f64::to_radians(lon));
            let c = c_ecef_to_ned(la, lo);
            let cq = q_ecef_to_ned(la, lo).to_dcm();
            assert!((c - cq).abs().max() < 1e-14);
        }
        // At 0°N 0°E: north is +z ECEF, east is +y, down is -x.
        let c = c_ecef_to_ned(0.0, 0.0);
        assert!((c * Vector3::new(0.0, 0.0, 1.0) - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-15);
        assert!((c * Vector3::new(0.0, 1.0, 0.0) - Vector3::new(0.0, 1.0, 0.0)).norm() < 1e-15);
        assert!((c * Vector3::new(1.0, 0.0, 0.0) - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-15);
    }

    #[test]
    fn j2_gravitation_matches_the_nesc_reference() {
        // NESC case 1 at t = 0, 30 000 ft over 0°N 0°E: localGravity_ft_s2 = 32.1065359519
        // (sim_03 to sim_06 agree to 1e-10; sim_01 gives 32.1065364).
        let e = EarthModel::wgs84();
        let r = e.geodetic_to_ecef(&Geodetic::from_deg(0.0, 0.0, 30_000.0 * 0.3048));
        let g_fps2 = e.gravitation_ecef_mps2(&r).norm() / 0.3048;
        assert!((g_fps2 - 32.106_535_951_9).abs() < 1e-9, "{g_fps2}");
    }

    #[test]
    fn sphere_is_geocentric() {
        let e = EarthModel::sphere(NESC_SPHERE_RADIUS_M, false);
        let g = Geodetic::from_deg(30.0, 10.0, 1000.0);
        let r = e.geodetic_to_ecef(&g);
        assert!((r.norm() - NESC_SPHERE_RADIUS_M - 1000.0).abs() < 1e-6);
        let g2 = e.ecef_to_geodetic(&r);
        assert!((g2.lat_rad - g.lat_rad).abs() < 1e-14 && (g2.alt_m - 1000.0).abs() < 1e-7);
        let grav = e.gravitation_ecef_mps2(&r);
        assert!((grav.norm() - WGS84_GM_M3PS2 / r.norm_squared()).abs() < 1e-12);
        assert_eq!(e.omega_radps, 0.0);
    }
}

//! Landing gear as ground-contact points (a fixed tricycle gear, or any set of up to
//! [`MAX_CONTACTS`] points: tail bumper, wing tips).
//!
//! Each contact is the bottom of an uncompressed tyre, a point fixed in the structural
//! frame, sprung against a terrain surface that comes in through the [`Terrain`] trait.
//! [`evaluate`] is a pure function of the rigid-body state and the pilot's brake and
//! steering commands: it holds no state, so it can be called at every RK4 stage.
//!
//! # Geometry
//! For a contact at `r` from the CG (body axes), with `C = c_ned_to_body`:
//!
//! ```text
//! r_ned   = Cᵀ r,   h_point = h_cg − r_ned,z               (NED z points down)
//! δ       = (h_terrain(lat, lon) − h_point) (−n_z)          compression along the normal
//! v_point = Cᵀ (v_body + ω_body × r)                         NED, relative to the ground
//! δ̇       = −v_point · n                                     compression rate
//! ```
//!
//! with `n` the terrain's upward unit normal (NED). The terrain is sampled under each
//! contact (latitude and longitude offset from the CG's on a sphere of radius
//! [`EARTH_RADIUS_M`], which is ample for a footprint of a few metres), and each
//! contact is worked in a ground frame whose z axis is `−n`. Level terrain
//! ([`Terrain::level_elevation_m`], e.g. [`FlatTerrain`]) skips the sampling, and
//! when the CG is higher above it than any contact can reach the evaluation returns
//! at once.
//!
//! # Normal force (strut and tyre as one spring-damper, JSBSim "BOGEY" style)
//! ```text
//! F_n = max(0, k δ + k_b max(δ − s_max, 0) + c(δ̇) min(δ/δ_ramp, 1) δ̇)
//! ```
//! `c` is the compression or rebound damping by the sign of `δ̇`. The damping is faded
//! in over the first `δ_ramp` of compression so the force is continuous at touchdown
//! (the point Hunt & Crossley, ASME J. Appl. Mech. 42, 1975, make about linear contact
//! damping). Past the strut travel `s_max` a bump stop of stiffness `k_b` (default
//! 10 k) acts: a hard landing shows as a force spike, not a pass-through.
//!
//! # Friction (regularised Coulomb, no hidden state)
//! The wheel's rolling direction `ŵ` is the body x-axis turned by the steering angle
//! about body z, projected on the ground plane; `ŝ = ŵ × n` points to its right.
//! With the contact point's slip velocities `v_x = v·ŵ`, `v_y = v·ŝ`:
//!
//! ```text
//! F_x = −μ_x F_n v_x / √(v_x² + ε²),        μ_x = min(μ_roll + b μ_brake, μ_s)
//! F_y = −μ_y F_n v_y / √(v_y² + (ε + |v_x| tan α_sat)²)
//! μ_y = μ_d + (μ_s − μ_d) / (1 + (v_y / v_s)²)
//! |F_t| ≤ μ_s F_n                                        (friction circle)
//! ```
//!
//! `b` is the brake command of the wheel's group (left or right main) in [0, 1]. The
//! side force of a rolling tyre is linear in the slip angle (`tan α = v_y/|v_x|`) with
//! a cornering stiffness `μ_y F_n / tan α_sat`, saturating at `μ_y F_n` — the linear
//! region of a brush tyre model (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. 2012,
//! ch. 3) — and becomes plain regularised Coulomb friction when the wheel does not
//! roll. A side-skidding tyre's coefficient falls from static to dynamic with the slip
//! speed (a Stribeck-like curve of characteristic speed `v_s`).
//!
//! **Creep bound.** Regularisation replaces stiction by a steep viscous law of
//! coefficient `μ F_n / ε` near zero slip. A tangential load `F_t` below the friction
//! limit is therefore held by a creep velocity, not zero velocity:
//!
//! ```text
//! v_creep = ε r / √(1 − r²),   r = F_t / (μ F_n) < 1        (≈ ε r for small r)
//! ```
//!
//! With no tangential load (level runway, no thrust) the creep is exactly zero; with
//! 300 N of idle thrust against full brakes on a 1960 kg twin (`r` ≈ 0.035) and the
//! default `ε` = 0.02 m/s it is 0.71 mm/s (a test checks both against this bound).
//! Smaller `ε` means less creep and a stiffer equation: the slip modes decay with time
//! constants `m ε / (μ W)`, the fastest being side slip at `μ = μ_s` (≈ 2.5 ms for
//! the defaults), and RK4 is stable for steps up to 2.79 of them (≈ 7 ms); the tests
//! use 1–5 ms.
//!
//! # Wiring into the step
//! At each derivative evaluation build a [`GearInputs`] from the state (geodetic
//! position and height of the CG, `c_ned_to_body`, the earth-relative velocity and
//! body rates in body axes, the CG in the structural frame, brake and steering
//! commands) and add [`GearOutputs::f_body_n`] and [`GearOutputs::m_body_nm`] to the
//! body force and the moment about the CG. There is no gear state to integrate.
//! Use a step of at most ~5 ms on the ground with the default creep speed (above).

pub mod file;

use nalgebra::{Matrix3, Vector3};

/// The largest number of contact points.
pub const MAX_CONTACTS: usize = 8;

/// Radius of the sphere used to offset the terrain look-up from the CG to each
/// contact, m (mean earth radius).
pub const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// The ground under the aircraft. Implementations must be pure (no I/O or interior
/// mutability): the gear is evaluated at every integrator stage.
pub trait Terrain {
    /// Terrain height at a geodetic latitude and longitude (rad), m, in the same height
    /// reference as the CG height given to [`evaluate`] (for the crate's step: height
    /// above the WGS-84 ellipsoid).
    fn elevation_m(&self, lat_rad: f64, lon_rad: f64) -> f64;

    /// The terrain's upward unit normal there, local NED axes (level ground: `(0, 0, −1)`).
    fn normal_ned(&self, _lat_rad: f64, _lon_rad: f64) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -1.0)
    }

    /// `Some(elevation)` when the terrain is level at one elevation everywhere (a flat
    /// runway): the gear then skips the per-contact look-ups. Default `None`.
    fn level_elevation_m(&self) -> Option<f64> {
        None
    }
}

/// A flat, level runway at one elevation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatTerrain {
    /// Elevation, m (same reference as the CG height).
    pub elevation_m: f64,
}

impl Terrain for FlatTerrain {
    #[inline]
    fn elevation_m(&self, _lat_rad: f64, _lon_rad: f64) -> f64 {
        self.elevation_m
    }

    #[inline]
    fn level_elevation_m(&self) -> Option<f64> {
        Some(self.elevation_m)
    }
}

/// Which brake command a wheel follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeGroup {
    /// No brake.
    None,
    /// The left brake command.
    Left,
    /// The right brake command.
    Right,
}

/// One contact point (SI).
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Name (for reports and errors).
    pub name: String,
    /// Bottom of the uncompressed tyre, structural frame (body axes FRD from the
    /// datum), m.
    pub position_m: Vector3<f64>,
    /// Spring stiffness, N/m.
    pub stiffness_npm: f64,
    /// Damping while compressing, N·s/m.
    pub damping_compression_nspm: f64,
    /// Damping while extending (rebound), N·s/m.
    pub damping_rebound_nspm: f64,
    /// Strut (plus tyre) travel before the bump stop, m.
    pub max_travel_m: f64,
    /// Stiffness of the bump stop past `max_travel_m`, N/m.
    pub bump_stiffness_npm: f64,
    /// Rolling-resistance coefficient.
    pub rolling_friction: f64,
    /// Static (peak) friction coefficient.
    pub static_friction: f64,
    /// Dynamic (sliding) friction coefficient.
    pub dynamic_friction: f64,
    /// Brake group.
    pub brake: BrakeGroup,
    /// Braking friction coefficient at full brake command.
    pub max_brake_coefficient: f64,
    /// Steering angle at full steering command, rad (0: not steerable).
    pub max_steer_rad: f64,
}

/// Why a gear model was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GearError {
    /// Too many or no contacts.
    #[error("{0} contacts: between 1 and {MAX_CONTACTS} are supported")]
    ContactCount(usize),
    /// A contact parameter is out of range.
    #[error("contact `{contact}`: {field}: {problem}")]
    BadParameter {
        /// The contact.
        contact: String,
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// A model-wide parameter is out of range.
    #[error("{field}: {problem}")]
    BadSetting {
        /// The parameter.
        field: &'static str,
        /// What is wrong.
        problem: String,
    },
}

/// Default regularisation (creep) speed `ε`, m/s.
pub const DEFAULT_CREEP_SPEED_MPS: f64 = 0.02;
/// Default slip angle at which the side force saturates, rad (8°).
pub const DEFAULT_SLIP_SATURATION_RAD: f64 = 8.0 * std::f64::consts::PI / 180.0;
/// Default characteristic speed of the static-to-dynamic friction fall, m/s.
pub const DEFAULT_STRIBECK_SPEED_MPS: f64 = 1.0;
/// Default compression over which the damping is faded in, m.
pub const DEFAULT_DAMPING_RAMP_M: f64 = 0.01;

/// A landing gear: its contacts and the friction settings they share.
#[derive(Debug, Clone, PartialEq)]
pub struct GearModel {
    contacts: Vec<Contact>,
    /// Regularisation speed `ε` of the friction, m/s (see the creep bound).
    creep_speed_mps: f64,
    /// Slip angle at which a rolling tyre's side force saturates, rad.
    slip_saturation_rad: f64,
    /// Characteristic slip speed of the static-to-dynamic friction fall, m/s.
    stribeck_speed_mps: f64,
    /// Compression over which damping fades in, m.
    damping_ramp_m: f64,
    tan_slip_saturation: f64,
    inv_damping_ramp: f64,
    inv_stribeck_speed: f64,
    /// The largest distance of a contact from the structural origin, m.
    reach_m: f64,
}

impl GearModel {
    /// Builds a gear model with the default friction settings, checking every contact.
    pub fn new(contacts: Vec<Contact>) -> Result<Self, GearError> {
        Self::with_settings(
            contacts,
            DEFAULT_CREEP_SPEED_MPS,
            DEFAULT_SLIP_SATURATION_RAD,
            DEFAULT_STRIBECK_SPEED_MPS,
            DEFAULT_DAMPING_RAMP_M,
        )
    }

    /// Builds a gear model with explicit friction settings.
    pub fn with_settings(
        contacts: Vec<Contact>,
        creep_speed_mps: f64,
        slip_saturation_rad: f64,
        stribeck_speed_mps: f64,
        damping_ramp_m: f64,
    ) -> Result<Self, GearError> {
        if contacts.is_empty() || contacts.len() > MAX_CONTACTS {
            return Err(GearError::ContactCount(contacts.len()));
        }
        let pos = |v: f64| v.is_finite() && v > 0.0;
        let setting = |field, ok: bool, problem: &str| {
            if ok {
                Ok(())
            } else {
                Err(GearError::BadSetting {
                    field,
                    problem: problem.into(),
                })
            }
        };
        setting("creep_speed", pos(creep_speed_mps), "must be positive")?;
        setting(
            "slip_saturation",
            pos(slip_saturation_rad) && slip_saturation_rad < 1.4,
            "must be between 0 and 80 degrees",
        )?;
        setting(
            "stribeck_speed",
            pos(stribeck_speed_mps),
            "must be positive",
        )?;
        setting("damping_ramp", pos(damping_ramp_m), "must be positive")?;
        for c in &contacts {
            let bad = |field, problem: &str| {
                Err(GearError::BadParameter {
                    contact: c.name.clone(),
                    field,
                    problem: problem.into(),
                })
            };
            let nonneg = |v: f64| v.is_finite() && v >= 0.0;
            if !c.position_m.iter().all(|x| x.is_finite()) {
                return bad("position", "must be finite");
            }
            if !pos(c.stiffness_npm) {
                return bad("stiffness", "must be positive");
            }
            if !nonneg(c.damping_compression_nspm) || !nonneg(c.damping_rebound_nspm) {
                return bad("damping", "must not be negative");
            }
            if !pos(c.max_travel_m) {
                return bad("max_travel", "must be positive");
            }
            if !nonneg(c.bump_stiffness_npm) {
                return bad("bump_stiffness", "must not be negative");
            }
            if !nonneg(c.rolling_friction) || !nonneg(c.max_brake_coefficient) {
                return bad("friction", "coefficients must not be negative");
            }
            if !(pos(c.static_friction)
                && pos(c.dynamic_friction)
                && c.dynamic_friction <= c.static_friction)
            {
                return bad(
                    "static_friction/dynamic_friction",
                    "need 0 < dynamic <= static",
                );
            }
            if !(c.max_steer_rad.is_finite() && c.max_steer_rad.abs() < 1.5) {
                return bad("max_steer", "must be less than 86 degrees");
            }
        }
        Ok(Self {
            creep_speed_mps,
            slip_saturation_rad,
            stribeck_speed_mps,
            damping_ramp_m,
            tan_slip_saturation: slip_saturation_rad.tan(),
            inv_damping_ramp: 1.0 / damping_ramp_m,
            inv_stribeck_speed: 1.0 / stribeck_speed_mps,
            reach_m: contacts
                .iter()
                .map(|c| c.position_m.norm())
                .fold(0.0, f64::max),
            contacts,
        })
    }

    /// The contacts, in the order the outputs report them.
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// Whether no contact can touch level ground with the CG `height_m` above it, the CG
    /// at `cg_m` from the structural origin: every contact is within `reach + |cg|` of
    /// the CG. [`evaluate`] then returns [`GearOutputs::airborne`], so a caller may skip
    /// it.
    #[inline]
    pub fn clear_of_level_ground(&self, height_m: f64, cg_m: &Vector3<f64>) -> bool {
        height_m > self.reach_m + cg_m.norm()
    }

    /// Regularisation speed `ε` of the friction, m/s (see the creep bound).
    pub fn creep_speed_mps(&self) -> f64 {
        self.creep_speed_mps
    }

    /// Slip angle at which a rolling tyre's side force saturates, rad.
    pub fn slip_saturation_rad(&self) -> f64 {
        self.slip_saturation_rad
    }

    /// Characteristic slip speed of the static-to-dynamic friction fall, m/s.
    pub fn stribeck_speed_mps(&self) -> f64 {
        self.stribeck_speed_mps
    }

    /// Compression over which damping fades in, m.
    pub fn damping_ramp_m(&self) -> f64 {
        self.damping_ramp_m
    }
}

/// The gear's inputs at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearInputs {
    /// Geodetic latitude of the CG, rad (read on uneven terrain only: level terrain,
    /// [`Terrain::level_elevation_m`], needs no position).
    pub lat_rad: f64,
    /// Longitude of the CG, rad (as `lat_rad`).
    pub lon_rad: f64,
    /// Height of the CG, m (the terrain's reference).
    pub cg_height_m: f64,
    /// Local NED to body DCM.
    pub c_ned_to_body: Matrix3<f64>,
    /// Velocity of the CG relative to the ground (earth), body axes, m/s.
    pub v_body_mps: Vector3<f64>,
    /// Angular velocity of the body relative to the earth, body axes, rad/s.
    pub omega_body_radps: Vector3<f64>,
    /// CG, structural frame, m.
    pub cg_m: Vector3<f64>,
    /// Left brake command, 0..1 (clamped).
    pub brake_left: f64,
    /// Right brake command, 0..1 (clamped).
    pub brake_right: f64,
    /// Nose-wheel steering command, −1 (left) .. +1 (right) (clamped).
    pub steering: f64,
}

/// One contact's state at one instant (kept small: the step copies it).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactOutput {
    /// Compression along the terrain normal, m (0 when airborne).
    pub compression_m: f64,
    /// Normal force, N.
    pub normal_force_n: f64,
    /// Weight on this wheel (in contact with a positive normal force).
    pub weight_on_wheel: bool,
    /// Compressed past the strut travel (on the bump stop).
    pub bottomed: bool,
}

/// Everything the gear produces at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearOutputs {
    /// Total gear force, body axes, N.
    pub f_body_n: Vector3<f64>,
    /// Total gear moment about the CG, body axes, N·m.
    pub m_body_nm: Vector3<f64>,
    /// Per contact, in the model's order (the first [`GearOutputs::count`] are valid).
    pub contacts: [ContactOutput; MAX_CONTACTS],
    /// Number of contacts.
    pub count: usize,
}

impl GearOutputs {
    /// The outputs with no contact touching: no force, nothing compressed.
    pub fn airborne(model: &GearModel) -> Self {
        Self {
            f_body_n: Vector3::zeros(),
            m_body_nm: Vector3::zeros(),
            contacts: [ContactOutput::default(); MAX_CONTACTS],
            count: model.contacts.len(),
        }
    }

    /// Whether any wheel carries weight.
    pub fn weight_on_wheels(&self) -> bool {
        self.contacts[..self.count]
            .iter()
            .any(|c| c.weight_on_wheel)
    }
}

/// The rotation from local NED to a *ground frame* whose z axis is the terrain's
/// downward normal (`−n`): the identity on level ground, else the smallest rotation
/// taking `n` to `(0, 0, −1)` (Rodrigues).
#[inline]
fn ned_to_ground(n: &Vector3<f64>) -> Matrix3<f64> {
    let up = Vector3::new(0.0, 0.0, -1.0);
    let axis = n.cross(&up);
    let s = axis.norm();
    let c = n.dot(&up);
    if s < 1e-12 {
        return if c > 0.0 {
            Matrix3::identity()
        } else {
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
        };
    }
    let k = axis / s;
    let kx = Matrix3::new(0.0, -k.z, k.y, k.z, 0.0, -k.x, -k.y, k.x, 0.0);
    // Active rotation R n = up; as a frame change, v_ground = R v_ned.
    Matrix3::identity() + kx * s + kx * kx * (1.0 - c)
}

/// The gear's forces and moments about the CG (module docs). Pure; no allocation.
///
/// Each contact is worked in its ground frame (z along the terrain's downward normal):
/// on level terrain ([`Terrain::level_elevation_m`]) that is the NED frame itself and
/// the terrain is not sampled per contact.
#[inline]
pub fn evaluate<T: Terrain + ?Sized>(
    model: &GearModel,
    terrain: &T,
    inp: &GearInputs,
) -> GearOutputs {
    let mut out = GearOutputs::airborne(model);
    let c_n2b = &inp.c_ned_to_body;
    let level = terrain.level_elevation_m();
    let cos_lat = if level.is_none() {
        inp.lat_rad.cos().max(1e-6)
    } else {
        1.0
    };
    // High above level ground no contact can touch: |r| <= reach + |cg|.
    if let Some(e) = level
        && model.clear_of_level_ground(inp.cg_height_m - e, &inp.cg_m)
    {
        return out;
    }
    let eps = model.creep_speed_mps;
    let steer_cmd = inp.steering.clamp(-1.0, 1.0);
    // The unsteered wheels' heading on level ground, shared: body x in NED, levelled.
    let level_heading = unit2(c_n2b[(0, 0)], c_n2b[(0, 1)]);
    for (i, c) in model.contacts.iter().enumerate() {
        let r = c.position_m - inp.cg_m;
        let steer = c.max_steer_rad * steer_cmd;
        // Height of the point, terrain under it, and the body-to-ground rotation.
        // (c_n2b row j is body axis j in NED: c_b2n column j.)
        let down = r.dot(&c_n2b.column(2));
        let h_point = inp.cg_height_m - down;
        let (elev, c_b2g, n_vertical) = match level {
            Some(e) => (e, None, 1.0),
            None => {
                let north = r.dot(&c_n2b.column(0));
                let east = r.dot(&c_n2b.column(1));
                let lat = inp.lat_rad + north / EARTH_RADIUS_M;
                let lon = inp.lon_rad + east / (EARTH_RADIUS_M * cos_lat);
                let n = terrain.normal_ned(lat, lon);
                (
                    terrain.elevation_m(lat, lon),
                    Some(ned_to_ground(&n) * c_n2b.transpose()),
                    -n.z,
                )
            }
        };
        let delta = (elev - h_point) * n_vertical;
        if delta.is_nan() || delta <= 0.0 {
            if delta.is_nan() {
                out.contacts[i].compression_m = f64::NAN;
            }
            continue;
        }
        let v_body = inp.v_body_mps + inp.omega_body_radps.cross(&r);
        let v_g = match &c_b2g {
            None => c_n2b.tr_mul(&v_body),
            Some(m) => m * v_body,
        };
        let delta_dot = v_g.z;
        let damping = if delta_dot > 0.0 {
            c.damping_compression_nspm
        } else {
            c.damping_rebound_nspm
        };
        let bottom = (delta - c.max_travel_m).max(0.0);
        let f_n = (c.stiffness_npm * delta
            + c.bump_stiffness_npm * bottom
            + damping * (delta * model.inv_damping_ramp).min(1.0) * delta_dot)
            .max(0.0);
        // Wheel heading on the ground plane (unit, ground x-y), and its right-hand side.
        let (wx, wy) = if steer == 0.0 && c_b2g.is_none() {
            level_heading
        } else {
            let (ss, cs) = if steer == 0.0 {
                (0.0, 1.0)
            } else {
                steer.sin_cos()
            };
            let w_body = Vector3::new(cs, ss, 0.0);
            let w_g = match &c_b2g {
                None => c_n2b.tr_mul(&w_body),
                Some(m) => m * w_body,
            };
            unit2(w_g.x, w_g.y)
        };
        let vx = v_g.x * wx + v_g.y * wy;
        let vy = v_g.y * wx - v_g.x * wy;
        let brake = match c.brake {
            BrakeGroup::None => 0.0,
            BrakeGroup::Left => inp.brake_left.clamp(0.0, 1.0),
            BrakeGroup::Right => inp.brake_right.clamp(0.0, 1.0),
        };
        let mu_x = (c.rolling_friction + brake * c.max_brake_coefficient).min(c.static_friction);
        let fx = -mu_x * f_n * vx / (vx * vx + eps * eps).sqrt();
        let vs = vy * model.inv_stribeck_speed;
        let mu_y = c.dynamic_friction + (c.static_friction - c.dynamic_friction) / (1.0 + vs * vs);
        let ky = eps + vx.abs() * model.tan_slip_saturation;
        let fy = -mu_y * f_n * vy / (vy * vy + ky * ky).sqrt();
        let ft2 = fx * fx + fy * fy;
        let limit = c.static_friction * f_n;
        let scale = if ft2 > limit * limit {
            limit / ft2.sqrt()
        } else {
            1.0
        };
        let (fx, fy) = (fx * scale, fy * scale);
        // Ground frame: x along the wheel, y to its right, z down the normal.
        let f_g = Vector3::new(fx * wx - fy * wy, fx * wy + fy * wx, -f_n);
        let (f_body, up_body) = match &c_b2g {
            None => (c_n2b * f_g, -c_n2b.column(2)),
            Some(m) => (m.tr_mul(&f_g), -m.row(2).transpose()),
        };
        // The force acts at the tyre's footprint: the contact point moved up the normal.
        let r_contact = r + up_body * delta;
        out.f_body_n += f_body;
        out.m_body_nm += r_contact.cross(&f_body);
        out.contacts[i] = ContactOutput {
            compression_m: delta,
            normal_force_n: f_n,
            weight_on_wheel: f_n > 0.0,
            bottomed: bottom > 0.0,
        };
    }
    out
}

/// `(x, y)` scaled to unit length; `(1, 0)` when it has none (the wheel's heading is
/// along the terrain normal: any ground direction will do).
#[inline]
fn unit2(x: f64, y: f64) -> (f64, f64) {
    let n2 = x * x + y * y;
    if n2 > 1e-18 {
        let k = 1.0 / n2.sqrt();
        (x * k, y * k)
    } else {
        (1.0, 0.0)
    }
}

#[cfg(test)]
pub(crate) mod tests;

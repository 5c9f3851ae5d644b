//! Dead reckoning (pure): DIS extrapolation of an entity's spatial state, and the
//! publishing policy of the object model.
//!
//! # Extrapolation (IEEE 1278.1 Annex E, world-coordinate algorithms)
//! With `dt = t − t0` (s) from the sample's time of validity:
//!
//! | algorithm | position | orientation |
//! |---|---|---|
//! | DRM_STATIC (1) | `p0` | `q0` |
//! | DRM_FPW (2) | `p0 + v0 dt` | `q0` |
//! | DRM_RPW (3) | `p0 + v0 dt` | `q0` turned by `ω dt` |
//! | DRM_RVW (4) | `p0 + v0 dt + ½ a0 dt²` | `q0` turned by `ω dt` |
//! | DRM_FVW (5) | `p0 + v0 dt + ½ a0 dt²` | `q0` |
//!
//! "Turned by `ω dt`" is the exact solution of the attitude kinematics for a constant
//! body rate: `q_ecef→body(t) = q0 ⊗ (cos(|ω| dt / 2), ω̂ sin(|ω| dt / 2))` (the DIS
//! DR matrix `[R] = ... · R0` written as a quaternion). `ω` is the body rate relative to
//! the earth, as on the wire. A frozen entity (`is_frozen`) is not extrapolated.
//! Algorithm "Other" (0) and the body-coordinate algorithms (6–9), which aerofed does
//! not publish, are extrapolated as DRM_STATIC (documented fallback).
//!
//! # Publishing policy (object model, "Publishing policy")
//! - [`PublishPolicy::EveryFrame`]: a sample every `divider` frames.
//! - [`PublishPolicy::DeadReckoning`]: a sample when the extrapolation of the *last
//!   published* record (as every receiver computes it, from the `f32` wire values) is
//!   off the current state by more than 1 m in position or 3° in orientation, when
//!   the 5 s heartbeat has passed, or when a non-spatial attribute changed.
//!
//! In both policies the first record is always published, and so is a record whose
//! simulation time went backwards (a reset). [`EntityPublisher`] is deterministic: the
//! time it judges by is passed in.

use nalgebra::Vector3;

use super::mapping::{EntityKinematics, kinematics_from_aircraft};
use super::wire::{self, Aircraft};
use crate::math::Quat;

/// A DIS dead-reckoning algorithm that aerofed extrapolates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DrAlgorithm {
    /// DRM_STATIC (1): does not move.
    Static,
    /// DRM(F, P, W) (2): fixed orientation, constant velocity.
    Fpw,
    /// DRM(R, P, W) (3): constant body rate, constant velocity.
    Rpw,
    /// DRM(R, V, W) (4): constant body rate, constant acceleration (aerofed publishes this).
    Rvw,
    /// DRM(F, V, W) (5): fixed orientation, constant acceleration.
    Fvw,
}

impl DrAlgorithm {
    /// The algorithm of a wire value; "Other" (0), the body-coordinate algorithms
    /// and unknown values extrapolate as [`DrAlgorithm::Static`].
    pub fn from_wire(value: u8) -> Self {
        match value {
            Aircraft::DRM_FPW => Self::Fpw,
            Aircraft::DRM_RPW => Self::Rpw,
            Aircraft::DRM_RVW => Self::Rvw,
            Aircraft::DRM_FVW => Self::Fvw,
            _ => Self::Static,
        }
    }

    /// The wire value (`Aircraft::DRM_*`).
    pub fn to_wire(self) -> u8 {
        match self {
            Self::Static => Aircraft::DRM_STATIC,
            Self::Fpw => Aircraft::DRM_FPW,
            Self::Rpw => Aircraft::DRM_RPW,
            Self::Rvw => Aircraft::DRM_RVW,
            Self::Fvw => Aircraft::DRM_FVW,
        }
    }

    fn moves(self) -> bool {
        self != Self::Static
    }

    fn rotates(self) -> bool {
        matches!(self, Self::Rpw | Self::Rvw)
    }

    fn accelerates(self) -> bool {
        matches!(self, Self::Rvw | Self::Fvw)
    }
}

/// An extrapolated spatial state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrPose {
    /// Time the pose is for, ns.
    pub sim_time_ns: i64,
    /// Position of the CG, ECEF, m.
    pub pos_ecef_m: Vector3<f64>,
    /// Velocity relative to the earth, ECEF axes, m/s.
    pub v_ecef_mps: Vector3<f64>,
    /// Attitude ECEF -> body.
    pub q_ecef_to_body: Quat,
}

/// The frame rotation by `omega * dt_s` about the body axis along `omega` (exact for
/// a constant rate), as the quaternion `body(t0) -> body(t0 + dt)`.
pub fn body_rotation(omega_body_radps: &Vector3<f64>, dt_s: f64) -> Quat {
    let rate = omega_body_radps.norm();
    let half = 0.5 * rate * dt_s;
    // sin(half) / rate, with its series near rate = 0 (relative error < 1e-17 when
    // half < 1e-4).
    let k = if half.abs() < 1e-4 {
        0.5 * dt_s * (1.0 - half * half / 6.0)
    } else {
        half.sin() / rate
    };
    Quat::new(
        half.cos(),
        omega_body_radps.x * k,
        omega_body_radps.y * k,
        omega_body_radps.z * k,
    )
}

/// Extrapolates `k` to `t_ns` with `algorithm` (see the module docs). `t_ns` may be
/// before `k.sim_time_ns` (the formulas run backwards).
pub fn extrapolate(k: &EntityKinematics, algorithm: DrAlgorithm, t_ns: i64) -> DrPose {
    let dt = (t_ns.saturating_sub(k.sim_time_ns)) as f64 * 1e-9;
    let (pos, v) = if !algorithm.moves() {
        (k.pos_ecef_m, Vector3::zeros())
    } else if algorithm.accelerates() {
        (
            k.pos_ecef_m + k.v_ecef_mps * dt + k.a_ecef_mps2 * (0.5 * dt * dt),
            k.v_ecef_mps + k.a_ecef_mps2 * dt,
        )
    } else {
        (k.pos_ecef_m + k.v_ecef_mps * dt, k.v_ecef_mps)
    };
    let q = if algorithm.rotates() {
        k.q_ecef_to_body
            .then(&body_rotation(&k.omega_body_wrt_ecef_radps, dt))
            .normalized()
    } else {
        k.q_ecef_to_body
    };
    DrPose {
        sim_time_ns: t_ns,
        pos_ecef_m: pos,
        v_ecef_mps: v,
        q_ecef_to_body: q,
    }
}

/// What a receiver shows of a received record at `t_ns`: the record's own algorithm,
/// and no motion at all while the entity is frozen.
pub fn extrapolate_record(record: &Aircraft, t_ns: i64) -> DrPose {
    let k = kinematics_from_aircraft(record);
    if record.is_frozen {
        return DrPose {
            sim_time_ns: t_ns,
            pos_ecef_m: k.pos_ecef_m,
            v_ecef_mps: Vector3::zeros(),
            q_ecef_to_body: k.q_ecef_to_body,
        };
    }
    extrapolate(
        &k,
        DrAlgorithm::from_wire(record.dead_reckoning_algorithm),
        t_ns,
    )
}

/// The angle of the rotation between two attitudes, rad, in [0, π].
pub fn rotation_angle_between(q1: &Quat, q2: &Quat) -> f64 {
    let rel = q1.conjugate().then(q2);
    let s = (rel.x * rel.x + rel.y * rel.y + rel.z * rel.z).sqrt();
    2.0 * s.atan2(rel.w.abs())
}

/// The DIS thresholds of [`PublishPolicy::DeadReckoning`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrThresholds {
    /// Position error that forces an update, m (object model: 1 m).
    pub position_m: f64,
    /// Orientation error that forces an update, rad (object model: 3°).
    pub orientation_rad: f64,
    /// Longest time between two updates, ns (object model: 5 s heartbeat).
    pub heartbeat_ns: i64,
}

impl Default for DrThresholds {
    /// The object model's values.
    fn default() -> Self {
        Self {
            position_m: wire::DR_POSITION_THRESHOLD_M,
            orientation_rad: wire::DR_ORIENTATION_THRESHOLD_RAD,
            heartbeat_ns: (wire::HEARTBEAT_PERIOD_S * 1e9) as i64,
        }
    }
}

/// When an entity's record is published.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PublishPolicy {
    /// Every `divider`-th frame (1 = every frame; 0 is taken as 1).
    EveryFrame {
        /// Publish one frame in this many.
        divider: u32,
    },
    /// The DIS rule with these thresholds.
    DeadReckoning(DrThresholds),
}

impl Default for PublishPolicy {
    /// The object model's default: every frame.
    fn default() -> Self {
        Self::EveryFrame { divider: 1 }
    }
}

/// Why a record is to be published.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PublishReason {
    /// Nothing was published yet.
    First,
    /// [`PublishPolicy::EveryFrame`]: this frame's turn.
    Frame,
    /// The extrapolated position was off by more than the threshold.
    Position,
    /// The extrapolated orientation was off by more than the threshold.
    Orientation,
    /// The heartbeat period passed.
    Heartbeat,
    /// A non-spatial attribute changed (type, marking, force, damage, frozen,
    /// dead-reckoning algorithm).
    Attributes,
    /// Simulation time went backwards (reset): the last record no longer applies.
    TimeJump,
}

/// The spatial error of the receivers' extrapolation against the current state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DrError {
    /// Position error, m.
    pub position_m: f64,
    /// Orientation error, rad.
    pub orientation_rad: f64,
}

/// The position and orientation error of `published` extrapolated (as a receiver
/// does) to the time of `current`, against `current`.
pub fn dr_error(published: &Aircraft, current: &Aircraft) -> DrError {
    let dr = extrapolate_record(published, current.sim_time_ns);
    let now = kinematics_from_aircraft(current);
    DrError {
        position_m: (dr.pos_ecef_m - now.pos_ecef_m).norm(),
        orientation_rad: rotation_angle_between(&dr.q_ecef_to_body, &now.q_ecef_to_body),
    }
}

/// Whether a non-spatial attribute differs (the DIS rule publishes then, whatever the
/// dead-reckoning error; the WebLVC gateway's server dead reckoning uses it too).
pub(crate) fn non_spatial_differs(a: &Aircraft, b: &Aircraft) -> bool {
    a.entity_id != b.entity_id
        || a.entity_type != b.entity_type
        || a.marking != b.marking
        || a.force_id != b.force_id
        || a.damage_state != b.damage_state
        || a.is_frozen != b.is_frozen
        || a.dead_reckoning_algorithm != b.dead_reckoning_algorithm
}

/// The publishing decision for one entity: remembers the last published record.
///
/// Per frame: `if let Some(reason) = p.decide(&record, now_ns) { writer.publish(record.clone())?; p.published(record) }`.
/// If the write fails, do not call [`Self::published`]: the next frame decides
/// against the record receivers really have.
#[derive(Debug, Clone, PartialEq)]
pub struct EntityPublisher {
    policy: PublishPolicy,
    last: Option<Aircraft>,
    /// Heartbeat clock at the last publication, ns.
    last_ns: i64,
    frames_since: u32,
}

impl EntityPublisher {
    /// A publisher with nothing published yet.
    pub fn new(policy: PublishPolicy) -> Self {
        Self {
            policy,
            last: None,
            last_ns: 0,
            frames_since: 0,
        }
    }

    /// The policy.
    pub fn policy(&self) -> PublishPolicy {
        self.policy
    }

    /// The record receivers have (the last one passed to [`Self::published`]).
    pub fn last_published(&self) -> Option<&Aircraft> {
        self.last.as_ref()
    }

    /// Whether `record` is to be published this frame, and why; call once per
    /// frame. `now_ns` is the heartbeat clock: normally `record.sim_time_ns`; while
    /// the simulation clock is stopped (frozen without RunInternalSimulationClock),
    /// pass a clock that keeps running (the frame time), so the heartbeat keeps
    /// receivers from timing the entity out.
    pub fn decide(&mut self, record: &Aircraft, now_ns: i64) -> Option<PublishReason> {
        self.frames_since = self.frames_since.saturating_add(1);
        let Some(last) = &self.last else {
            return Some(PublishReason::First);
        };
        if record.sim_time_ns < last.sim_time_ns || now_ns < self.last_ns {
            return Some(PublishReason::TimeJump);
        }
        if non_spatial_differs(last, record) {
            return Some(PublishReason::Attributes);
        }
        match self.policy {
            PublishPolicy::EveryFrame { divider } => {
                (self.frames_since >= divider.max(1)).then_some(PublishReason::Frame)
            }
            PublishPolicy::DeadReckoning(t) => {
                let e = dr_error(last, record);
                if e.position_m > t.position_m {
                    Some(PublishReason::Position)
                } else if e.orientation_rad > t.orientation_rad {
                    Some(PublishReason::Orientation)
                } else if now_ns.saturating_sub(self.last_ns) >= t.heartbeat_ns {
                    Some(PublishReason::Heartbeat)
                } else {
                    None
                }
            }
        }
    }

    /// Records that `record` went out at heartbeat time `now_ns`.
    pub fn published(&mut self, record: Aircraft, now_ns: i64) {
        self.last = Some(record);
        self.last_ns = now_ns;
        self.frames_since = 0;
    }

    /// Forgets the last record (the next one is published as [`PublishReason::First`]).
    pub fn reset(&mut self) {
        self.last = None;
        self.frames_since = 0;
    }
}

#[cfg(test)]
mod tests;

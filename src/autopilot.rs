//! An autopilot that holds heading, altitude, airspeed and vertical speed.
//!
//! A classic cascade, run once per frame (discrete, with its integrators as explicit
//! state; pure: the caller passes the time step):
//!
//! - **Lateral**: heading error → bank command (limited) → aileron from the bank error
//!   (PI) with roll-rate damping; rudder from a washed-out yaw-rate damper and a sideslip
//!   term (PI: the integral trims out a steady yaw, such as an engine out) for
//!   coordination.
//! - **Vertical**: altitude error → vertical-speed command (limited); vertical-speed
//!   error → pitch command (PI, around the trimmed pitch, raised in a bank by the load
//!   factor); pitch error → elevator (PI) with pitch-rate damping.
//! - **Speed**: airspeed error → throttle (PI around the trimmed throttle). When the
//!   throttle is at a stop (full and still slow, or idle and still fast) the vertical
//!   loop gives way: the vertical-speed command is limited to the present vertical
//!   speed corrected by the speed error, so the airspeed is held with the pitch and the
//!   aircraft climbs at what its power allows (a single-engine climb at the commanded
//!   speed). Altitude hold keeps the altitude first: it gives way only below a speed
//!   floor, 1.2 × the clean stall speed ([`AutopilotGains::with_stall_speed`]), so gusts
//!   and downdrafts pass as speed changes.
//!
//! Surface gains are scheduled with dynamic pressure (`qbar_ref / qbar`, limited) so one
//! set serves the envelope. Sign conventions are those of [`crate::aircraft::Controls`]:
//! elevator +TED (nose down), aileron +LWD, rudder +TEL (nose left).

use crate::aircraft::{Controls, MAX_ENGINES};
use crate::math::wrap_pi;

/// Autopilot gains (SI: rad, m, s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AutopilotGains {
    /// Elevator per pitch error (rad/rad) at `qbar_ref_pa`.
    pub theta_kp: f64,
    /// Elevator per integrated pitch error (rad/(rad·s)).
    pub theta_ki: f64,
    /// Elevator per pitch rate (rad per rad/s).
    pub q_kd: f64,
    /// Pitch command per vertical-speed error (rad per m/s).
    pub vs_kp: f64,
    /// Pitch command per integrated vertical-speed error (rad per m).
    pub vs_ki: f64,
    /// Vertical-speed command per altitude error (1/s).
    pub alt_kp: f64,
    /// Largest commanded vertical speed, m/s.
    pub vs_max_mps: f64,
    /// Largest commanded pitch change from trim, rad.
    pub theta_max_rad: f64,
    /// Aileron per bank error (rad/rad) at `qbar_ref_pa`.
    pub phi_kp: f64,
    /// Aileron per integrated bank error (rad/(rad·s)).
    pub phi_ki: f64,
    /// Aileron per roll rate (rad per rad/s).
    pub p_kd: f64,
    /// Bank command per heading error (rad/rad).
    pub hdg_kp: f64,
    /// Largest commanded bank, rad.
    pub phi_max_rad: f64,
    /// Rudder per (washed-out) yaw rate (rad per rad/s).
    pub r_kd: f64,
    /// Rudder per sideslip (rad/rad).
    pub beta_k: f64,
    /// Rudder per integrated sideslip (rad/(rad·s)).
    pub beta_ki: f64,
    /// Throttle per airspeed error (1 per m/s).
    pub speed_kp: f64,
    /// Throttle per integrated airspeed error (1 per m).
    pub speed_ki: f64,
    /// Dynamic pressure at which the surface gains apply, Pa.
    pub qbar_ref_pa: f64,
    /// Vertical speed given up per unit of airspeed deficit when the throttle is at a
    /// stop ((m/s)/(m/s)).
    pub vs_per_speed: f64,
    /// In altitude hold, the lowest dynamic pressure (Pa) the autopilot accepts with the
    /// throttle at full before it gives up altitude for speed: above it, gusts, downdrafts
    /// and wind shifts are ridden out as speed changes, as an altitude hold does; below
    /// it the aircraft is near the stall and descends instead. 0 = never (the entity
    /// sets it from the model's stall speed: [`Self::with_stall_speed`]).
    pub alt_hold_min_qbar_pa: f64,
}

impl Default for AutopilotGains {
    /// Gains for a light twin around 80 m/s (the P68B).
    fn default() -> Self {
        Self {
            theta_kp: 1.5,
            theta_ki: 0.3,
            q_kd: 0.6,
            vs_kp: 0.04,
            vs_ki: 0.004,
            alt_kp: 0.4,
            vs_max_mps: 5.0,
            theta_max_rad: 12f64.to_radians(),
            phi_kp: 1.2,
            phi_ki: 0.1,
            p_kd: 0.3,
            hdg_kp: 1.0,
            phi_max_rad: 25f64.to_radians(),
            r_kd: 0.5,
            beta_k: 0.5,
            beta_ki: 0.5,
            speed_kp: 0.08,
            speed_ki: 0.01,
            qbar_ref_pa: 3500.0,
            vs_per_speed: 1.0,
            alt_hold_min_qbar_pa: 0.0,
        }
    }
}

impl AutopilotGains {
    /// Sea-level density of the standard atmosphere, kg/m³.
    const RHO0_KGM3: f64 = 1.225;

    /// These gains with the altitude-hold speed floor at 1.2 × `stall_eas_mps` (the
    /// clean, power-off stall speed, equivalent airspeed).
    pub fn with_stall_speed(mut self, stall_eas_mps: f64) -> Self {
        if stall_eas_mps.is_finite() && stall_eas_mps > 0.0 {
            self.alt_hold_min_qbar_pa = 0.5 * Self::RHO0_KGM3 * (1.2 * stall_eas_mps).powi(2);
        }
        self
    }
}

/// Which loops are engaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Modes {
    /// Hold the heading target.
    pub heading: bool,
    /// Hold the altitude target (the vertical speed follows from it).
    pub altitude: bool,
    /// Hold the vertical-speed target (ignored when altitude hold is engaged).
    pub vertical_speed: bool,
    /// Hold the airspeed target with the throttle.
    pub airspeed: bool,
}

impl Modes {
    /// Every loop engaged.
    pub const ALL: Modes = Modes {
        heading: true,
        altitude: true,
        vertical_speed: false,
        airspeed: true,
    };

    /// True when any loop is engaged.
    pub fn any(&self) -> bool {
        self.heading || self.altitude || self.vertical_speed || self.airspeed
    }

    /// The loops engaged in both `self` and `other`.
    pub fn and(&self, other: &Modes) -> Modes {
        Modes {
            heading: self.heading && other.heading,
            altitude: self.altitude && other.altitude,
            vertical_speed: self.vertical_speed && other.vertical_speed,
            airspeed: self.airspeed && other.airspeed,
        }
    }
}

/// Targets of the loops.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Targets {
    /// True heading, rad.
    pub heading_rad: f64,
    /// Altitude above mean sea level, m.
    pub alt_msl_m: f64,
    /// Airspeed, m/s (true).
    pub tas_mps: f64,
    /// Vertical speed, m/s (+ up).
    pub vs_mps: f64,
}

/// What the autopilot measures (from the evaluation of the current state).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurements {
    /// Heading, rad.
    pub psi_rad: f64,
    /// Pitch, rad.
    pub theta_rad: f64,
    /// Bank, rad.
    pub phi_rad: f64,
    /// Body rates relative to the earth, rad/s.
    pub pqr_radps: [f64; 3],
    /// Sideslip, rad.
    pub beta_rad: f64,
    /// Altitude, m.
    pub alt_msl_m: f64,
    /// Vertical speed, m/s (+ up).
    pub vs_mps: f64,
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Dynamic pressure, Pa.
    pub qbar_pa: f64,
}

/// The autopilot: gains, engaged modes, targets and the loops' state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Autopilot {
    /// Gains.
    pub gains: AutopilotGains,
    /// Engaged loops.
    pub modes: Modes,
    /// Targets.
    pub targets: Targets,
    /// Trimmed controls, the loops' operating point.
    pub trim: Controls,
    /// Trimmed pitch, rad.
    pub trim_theta_rad: f64,
    theta_int: f64,
    vs_int: f64,
    phi_int: f64,
    speed_int: f64,
    r_washout: f64,
    beta_int: f64,
}

impl Autopilot {
    /// An autopilot holding the trimmed condition (all targets at the current values).
    pub fn new(
        gains: AutopilotGains,
        trim: Controls,
        trim_theta_rad: f64,
        m: &Measurements,
    ) -> Self {
        Self {
            gains,
            modes: Modes::default(),
            targets: Targets {
                heading_rad: m.psi_rad,
                alt_msl_m: m.alt_msl_m,
                tas_mps: m.tas_mps,
                vs_mps: 0.0,
            },
            trim,
            trim_theta_rad,
            theta_int: 0.0,
            vs_int: 0.0,
            phi_int: 0.0,
            speed_int: 0.0,
            r_washout: 0.0,
            beta_int: 0.0,
        }
    }

    /// Disengages the loops set in `modes` (the others stay as they are) and clears
    /// their integrators, so that a later engagement starts afresh: what a pilot's
    /// control input does to the modes it overrides (control-wheel steering).
    pub fn release(&mut self, modes: Modes) {
        if modes.heading {
            self.modes.heading = false;
            self.phi_int = 0.0;
            self.beta_int = 0.0;
        }
        if modes.altitude || modes.vertical_speed {
            self.modes.altitude &= !modes.altitude;
            self.modes.vertical_speed &= !modes.vertical_speed;
            if !(self.modes.altitude || self.modes.vertical_speed) {
                self.theta_int = 0.0;
                self.vs_int = 0.0;
            }
        }
        if modes.airspeed {
            self.modes.airspeed = false;
            self.speed_int = 0.0;
        }
    }

    /// Clears the integrators (on engagement).
    pub fn reset(&mut self) {
        self.theta_int = 0.0;
        self.vs_int = 0.0;
        self.phi_int = 0.0;
        self.speed_int = 0.0;
        self.beta_int = 0.0;
    }

    /// One frame: the control commands for the measured state. Loops that are not
    /// engaged leave their controls at `manual`'s values.
    pub fn update(&mut self, m: &Measurements, manual: &Controls, dt_s: f64) -> Controls {
        let g = self.gains;
        let mut out = *manual;
        // Gain schedule: surfaces need less deflection at higher dynamic pressure.
        let k = (g.qbar_ref_pa / m.qbar_pa.max(1.0)).clamp(0.1, 4.0);
        let [p, q, r] = m.pqr_radps;
        if self.modes.heading {
            let phi_cmd = (g.hdg_kp * wrap_pi(self.targets.heading_rad - m.psi_rad))
                .clamp(-g.phi_max_rad, g.phi_max_rad);
            let e = phi_cmd - m.phi_rad;
            self.phi_int = (self.phi_int + e * dt_s).clamp(-0.5, 0.5);
            out.aileron_rad = self.trim.aileron_rad - k * (g.phi_kp * e + g.phi_ki * self.phi_int)
                + k * g.p_kd * p;
            // Washout (2 s) so the damper does not fight a steady turn.
            let tau = 2.0;
            self.r_washout += (r - self.r_washout) * (dt_s / tau).min(1.0);
            let r_hp = r - self.r_washout;
            // Sideslip integral: the rudder trims out a steady yawing moment (an engine
            // out) so the aircraft flies with the ball centred instead of sideslipping.
            self.beta_int = (self.beta_int + m.beta_rad * dt_s).clamp(-1.0, 1.0);
            out.rudder_rad = self.trim.rudder_rad
                + k * (g.r_kd * r_hp - g.beta_k * m.beta_rad - g.beta_ki * self.beta_int);
        }
        // Speed first: whether the throttle is at a stop decides the vertical law.
        let mut power_limit = 0.0;
        if self.modes.airspeed {
            let e = self.targets.tas_mps - m.tas_mps;
            let thr_unlimited =
                self.trim.throttle[0] + g.speed_kp * e + g.speed_ki * self.speed_int;
            // Anti-windup: the integrator stops while the throttle is at a stop and the
            // error would push it further.
            let at_stop = (thr_unlimited >= 1.0 && e > 0.0) || (thr_unlimited <= 0.0 && e < 0.0);
            if !at_stop {
                self.speed_int = (self.speed_int + e * dt_s)
                    .clamp(-1.0 / g.speed_ki.max(1e-9), 1.0 / g.speed_ki.max(1e-9));
            } else {
                power_limit = e;
            }
            out.throttle = [thr_unlimited.clamp(0.0, 1.0); MAX_ENGINES];
        }
        let vertical = self.modes.altitude || self.modes.vertical_speed;
        if vertical {
            let mut vs_cmd = if self.modes.altitude {
                (g.alt_kp * (self.targets.alt_msl_m - m.alt_msl_m))
                    .clamp(-g.vs_max_mps, g.vs_max_mps)
            } else {
                self.targets.vs_mps.clamp(-g.vs_max_mps, g.vs_max_mps)
            };
            // Out of power (full throttle and slow, or idle and fast): the vertical
            // speed gives way to the airspeed, as a pilot or a TECS autopilot does: the
            // command becomes the present vertical speed corrected by the speed error,
            // so in steady flight the airspeed is held and the aircraft climbs (or
            // descends) at the rate its power allows.
            // In altitude hold the altitude comes first: it is given up only when
            // the throttle is at full and the speed has fallen below the floor
            // (`alt_hold_min_qbar_pa`), by the deficit below the floor.
            if self.modes.altitude {
                if power_limit > 0.0 && m.qbar_pa < g.alt_hold_min_qbar_pa {
                    let deficit =
                        m.tas_mps * ((g.alt_hold_min_qbar_pa / m.qbar_pa.max(1.0)).sqrt() - 1.0);
                    vs_cmd = vs_cmd.min(m.vs_mps - g.vs_per_speed * deficit);
                }
            } else if power_limit > 0.0 {
                vs_cmd = vs_cmd.min(m.vs_mps - g.vs_per_speed * power_limit);
            } else if power_limit < 0.0 {
                vs_cmd = vs_cmd.max(m.vs_mps - g.vs_per_speed * power_limit);
            }
            let evs = vs_cmd - m.vs_mps;
            self.vs_int = (self.vs_int + evs * dt_s).clamp(
                -g.theta_max_rad / g.vs_ki.max(1e-9),
                g.theta_max_rad / g.vs_ki.max(1e-9),
            );
            // In a bank the wing must carry 1/cos(phi) g: raise the pitch accordingly.
            let bank = (1.0 / m.phi_rad.cos().max(0.5) - 1.0) * 0.05;
            let theta_cmd = self.trim_theta_rad
                + (g.vs_kp * evs + g.vs_ki * self.vs_int + bank)
                    .clamp(-g.theta_max_rad, g.theta_max_rad);
            let e = theta_cmd - m.theta_rad;
            self.theta_int = (self.theta_int + e * dt_s).clamp(-0.5, 0.5);
            out.elevator_rad = self.trim.elevator_rad
                - k * (g.theta_kp * e + g.theta_ki * self.theta_int)
                + k * g.q_kd * q;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn signs_follow_the_conventions() {
        let m = Measurements {
            qbar_pa: 3500.0,
            tas_mps: 80.0,
            ..Default::default()
        };
        let mut ap = Autopilot::new(AutopilotGains::default(), Controls::default(), 0.0, &m);
        ap.modes = Modes::ALL;
        // Target heading to the right, higher and faster.
        ap.targets.heading_rad = 0.5;
        ap.targets.alt_msl_m = 100.0;
        ap.targets.tas_mps = 90.0;
        let c = ap.update(&m, &Controls::default(), 0.01);
        assert!(
            c.aileron_rad < 0.0,
            "roll right needs right aileron up (negative)"
        );
        assert!(
            c.elevator_rad < 0.0,
            "nose up needs trailing edge up (negative)"
        );
        assert!(c.throttle[0] > 0.0);
    }

    #[test]
    fn release_disengages_only_the_given_loops_and_clears_their_integrators() {
        let m = Measurements {
            qbar_pa: 3500.0,
            tas_mps: 80.0,
            ..Default::default()
        };
        let mut ap = Autopilot::new(AutopilotGains::default(), Controls::default(), 0.0, &m);
        ap.modes = Modes::ALL;
        ap.targets.heading_rad = 0.5;
        ap.targets.alt_msl_m = 100.0;
        ap.targets.tas_mps = 90.0;
        for _ in 0..100 {
            ap.update(&m, &Controls::default(), 0.01);
        }
        assert!(ap.theta_int != 0.0 && ap.phi_int != 0.0 && ap.speed_int != 0.0);
        ap.release(Modes {
            altitude: true,
            vertical_speed: true,
            ..Modes::default()
        });
        assert_eq!(
            ap.modes,
            Modes {
                heading: true,
                airspeed: true,
                ..Modes::default()
            }
        );
        assert_eq!((ap.theta_int, ap.vs_int), (0.0, 0.0));
        assert!(ap.phi_int != 0.0 && ap.speed_int != 0.0);
        // The released axis is the pilot's: the elevator is what `manual` says.
        let manual = Controls {
            elevator_rad: -0.2,
            ..Controls::default()
        };
        assert_eq!(ap.update(&m, &manual, 0.01).elevator_rad, -0.2);
        ap.release(Modes::ALL);
        assert!(!ap.modes.any());
        assert_eq!((ap.phi_int, ap.beta_int, ap.speed_int), (0.0, 0.0, 0.0));
    }

    /// One update from level flight at the target altitude, throttle at full and
    /// `tas_mps` against a 60 m/s target; returns the elevator.
    fn elevator_when_slow(modes: Modes, tas_mps: f64) -> f64 {
        let gains = AutopilotGains::default().with_stall_speed(33.0);
        let trim = Controls {
            throttle: [1.0; MAX_ENGINES],
            ..Controls::default()
        };
        let m = Measurements {
            qbar_pa: 0.5 * 1.225 * tas_mps * tas_mps,
            tas_mps,
            alt_msl_m: 1000.0,
            ..Default::default()
        };
        let mut ap = Autopilot::new(gains, trim, 0.0, &m);
        ap.modes = modes;
        ap.targets.alt_msl_m = 1000.0;
        ap.targets.tas_mps = 60.0;
        ap.targets.vs_mps = 0.0;
        ap.update(&m, &trim, 0.01).elevator_rad
    }

    /// With the throttle at full and the aircraft slow, vertical-speed mode trades
    /// height for speed (nose down: elevator trailing edge down, positive), altitude hold
    /// keeps the altitude while the speed is above 1.2 Vs (elevator at trim) and gives
    /// way below it.
    #[test]
    fn out_of_power_altitude_hold_gives_way_only_near_the_stall() {
        let vs = Modes {
            vertical_speed: true,
            airspeed: true,
            ..Modes::default()
        };
        let alt = Modes {
            altitude: true,
            airspeed: true,
            ..Modes::default()
        };
        // 50 m/s: 10 m/s slow, above 1.2 x 33 = 39.6 m/s.
        assert!(elevator_when_slow(vs, 50.0) > 1e-3);
        assert!(elevator_when_slow(alt, 50.0).abs() < 1e-12);
        // 38 m/s: below the floor, altitude hold gives way too.
        assert!(elevator_when_slow(alt, 38.0) > 1e-3);
    }
}

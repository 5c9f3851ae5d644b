//! Wind fields: the velocity of the air mass relative to the earth.

use nalgebra::Vector3;

/// A wind field as a function of geometric altitude. The velocity is the direction the
/// air moves *towards* (a wind "from the west" has a positive east component).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum WindField {
    /// No wind.
    #[default]
    Calm,
    /// The same wind everywhere.
    Steady {
        /// Air-mass velocity, NED axes, m/s.
        wind_ned_mps: Vector3<f64>,
    },
    /// Wind varying linearly with altitude between two points (a 2-D shear), and
    /// extrapolated linearly outside them (NESC check case 8 defines the shear this way).
    LinearShear {
        /// Lower reference altitude, m.
        alt0_m: f64,
        /// Wind at `alt0_m`, NED, m/s.
        wind0_ned_mps: Vector3<f64>,
        /// Upper reference altitude, m (must differ from `alt0_m`).
        alt1_m: f64,
        /// Wind at `alt1_m`, NED, m/s.
        wind1_ned_mps: Vector3<f64>,
    },
    /// Wind layers: horizontal wind interpolated linearly between altitudes (strictly
    /// increasing), held constant below the first and above the last. This is what the
    /// atmosphere federate's wind-layer configuration feeds.
    Layers {
        /// Layer altitudes, m, strictly increasing.
        alt_m: Vec<f64>,
        /// Air-mass velocity at each altitude, NED axes, m/s.
        wind_ned_mps: Vec<Vector3<f64>>,
    },
}

impl WindField {
    /// A steady wind from a direction (degrees true, where it blows *from*) at a speed.
    pub fn from_direction(from_deg: f64, speed_mps: f64) -> Self {
        WindField::Steady {
            wind_ned_mps: from_direction_ned(from_deg, speed_mps),
        }
    }

    /// The air-mass velocity at a geometric altitude, NED axes, m/s. Calm and steady
    /// winds are inlined where the step reads them; a wind varying with height is
    /// interpolated out of line ([`Self::wind_ned_mps_out_of_line`]).
    #[inline(always)]
    pub fn wind_ned_mps(&self, alt_m: f64) -> Vector3<f64> {
        match self {
            WindField::Calm => Vector3::zeros(),
            WindField::Steady { wind_ned_mps } => *wind_ned_mps,
            _ => self.wind_ned_mps_out_of_line(alt_m),
        }
    }

    /// [`Self::wind_ned_mps`], all of it, out of line (called for the winds that vary
    /// with height).
    #[inline(never)]
    fn wind_ned_mps_out_of_line(&self, alt_m: f64) -> Vector3<f64> {
        match self {
            WindField::Calm => Vector3::zeros(),
            WindField::Steady { wind_ned_mps } => *wind_ned_mps,
            WindField::LinearShear {
                alt0_m,
                wind0_ned_mps,
                alt1_m,
                wind1_ned_mps,
            } => {
                let f = (alt_m - alt0_m) / (alt1_m - alt0_m);
                wind0_ned_mps + (wind1_ned_mps - wind0_ned_mps) * f
            }
            WindField::Layers {
                alt_m: alts,
                wind_ned_mps: winds,
            } => {
                let n = alts.len().min(winds.len());
                if n == 0 {
                    return Vector3::zeros();
                }
                if alt_m <= alts[0] || n == 1 {
                    return winds[0];
                }
                if alt_m >= alts[n - 1] {
                    return winds[n - 1];
                }
                let i = alts[..n].partition_point(|&a| a <= alt_m) - 1;
                let f = (alt_m - alts[i]) / (alts[i + 1] - alts[i]);
                winds[i] + (winds[i + 1] - winds[i]) * f
            }
        }
    }
}

/// The NED air-mass velocity of a wind blowing *from* `from_deg` (true) at `speed_mps`.
pub fn from_direction_ned(from_deg: f64, speed_mps: f64) -> Vector3<f64> {
    let (s, c) = from_deg.to_radians().sin_cos();
    Vector3::new(-speed_mps * c, -speed_mps * s, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions() {
        let w = WindField::from_direction(270.0, 10.0).wind_ned_mps(0.0);
        assert!((w - Vector3::new(0.0, 10.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn shear_and_layers() {
        let s = WindField::LinearShear {
            alt0_m: 0.0,
            wind0_ned_mps: Vector3::new(0.0, -20.0, 0.0),
            alt1_m: 100.0,
            wind1_ned_mps: Vector3::new(0.0, 70.0, 0.0),
        };
        assert!((s.wind_ned_mps(50.0).y - 25.0).abs() < 1e-12);
        let l = WindField::Layers {
            alt_m: vec![0.0, 1000.0, 3000.0],
            wind_ned_mps: vec![
                Vector3::new(1.0, 0.0, 0.0),
                Vector3::new(3.0, 0.0, 0.0),
                Vector3::new(3.0, 4.0, 0.0),
            ],
        };
        assert_eq!(l.wind_ned_mps(-10.0).x, 1.0);
        assert_eq!(l.wind_ned_mps(500.0).x, 2.0);
        assert_eq!(l.wind_ned_mps(2000.0).y, 2.0);
        assert_eq!(l.wind_ned_mps(9000.0).y, 4.0);
    }
}

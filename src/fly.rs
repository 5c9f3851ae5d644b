//! Single-aircraft runs: trim, then fly headless as fast as possible, recording a CSV
//! (an edge module: it writes files).

use crate::aircraft::VehicleModel;
use crate::environment::Environment;
use crate::sim::{Evaluation, SimConfig, Simulation, StepError};
use crate::trim::{TrimError, TrimResult, TrimTarget, trim};
use crate::units::G0_MPS2;
use std::io::Write;

/// The columns of a flight record, in order (unit-suffixed names).
pub const FLY_COLUMNS: [&str; 27] = [
    "time_s",
    "lat_deg",
    "lon_deg",
    "alt_msl_m",
    "tas_mps",
    "alpha_deg",
    "beta_deg",
    "phi_deg",
    "theta_deg",
    "psi_deg",
    "p_deg_s",
    "q_deg_s",
    "r_deg_s",
    "lift_n",
    "drag_n",
    "side_force_n",
    "thrust_n",
    "weight_n",
    "nz_g",
    "mach",
    "qbar_pa",
    "vs_mps",
    "ground_speed_mps",
    "elevator_deg",
    "aileron_deg",
    "rudder_deg",
    "throttle",
];

/// One row of [`FLY_COLUMNS`] for the evaluation of the current state.
///
/// Body rates are relative to the earth (body axes); `weight_n` is mass times the local
/// plumb-line gravity (gravitation and the earth's centripetal term); `thrust_n` is the
/// propulsive force along body x; `nz_g` the load factor along body −z.
pub fn fly_row<E: Environment>(sim: &Simulation<E>, e: &Evaluation) -> [f64; FLY_COLUMNS.len()] {
    let s = &sim.state.body;
    let g = e.geodetic();
    let eu = e.euler_ned_to_body();
    let earth = &sim.config.earth;
    let w_be = s.omega_body_radps - e.c_ecef_to_body.column(2) * earth.omega_radps;
    let plumb = e.gravitation_ecef_mps2 + earth.centripetal_ecef_mps2(&s.pos_ecef_m);
    let v_ned = e.v_ned_mps(s);
    let m = sim.model.mass.mass_kg;
    let c = &sim.controls;
    [
        sim.time_s(),
        g.lat_rad.to_degrees(),
        g.lon_rad.to_degrees(),
        g.alt_m,
        e.tas_mps,
        e.alpha_rad.to_degrees(),
        e.beta_rad.to_degrees(),
        eu.phi_rad.to_degrees(),
        eu.theta_rad.to_degrees(),
        eu.psi_rad.to_degrees(),
        w_be.x.to_degrees(),
        w_be.y.to_degrees(),
        w_be.z.to_degrees(),
        e.lift_n,
        e.drag_n,
        e.side_force_n,
        e.f_prop_body_n.x,
        m * plumb.norm(),
        e.nz_g(m),
        e.mach,
        e.qbar_pa,
        -v_ned.z,
        v_ned.x.hypot(v_ned.y),
        c.elevator_rad.to_degrees(),
        c.aileron_rad.to_degrees(),
        c.rudder_rad.to_degrees(),
        c.throttle[0],
    ]
}

/// Errors of a single-aircraft run.
#[derive(Debug, thiserror::Error)]
pub enum FlyError {
    /// The initial condition could not be trimmed.
    #[error(transparent)]
    Trim(#[from] TrimError),
    /// The simulation produced a non-finite value.
    #[error(transparent)]
    Step(#[from] StepError),
    /// The CSV could not be written.
    #[error("{path}: cannot write: {source}")]
    Write {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct FlySummary {
    /// The trim it started from.
    pub trim: TrimResult,
    /// Steps flown.
    pub steps: u64,
    /// First and last rows.
    pub first: [f64; FLY_COLUMNS.len()],
    /// Last row.
    pub last: [f64; FLY_COLUMNS.len()],
    /// Largest |altitude − initial altitude|, m.
    pub max_alt_dev_m: f64,
    /// Largest |TAS − initial TAS|, m/s.
    pub max_tas_dev_mps: f64,
}

/// Trims at `target`, then flies for `duration_s` with the trimmed controls, calling
/// `record` with every row (one per step, and one at t = 0).
pub fn fly<E: Environment>(
    model: VehicleModel,
    config: SimConfig,
    env: E,
    target: &TrimTarget,
    duration_s: f64,
    mut record: impl FnMut(&[f64; FLY_COLUMNS.len()]) -> Result<(), FlyError>,
) -> Result<FlySummary, FlyError> {
    let t = trim(&model, &config, &env, target)?;
    let mut sim = Simulation::new(model, config, env, t.state);
    sim.controls = t.controls;
    let steps = (duration_s / config.dt_s).round() as u64;
    let e = sim.evaluate();
    let first = fly_row(&sim, &e);
    record(&first)?;
    let (mut max_alt, mut max_tas) = (0.0f64, 0.0f64);
    let mut last = first;
    for _ in 0..steps {
        sim.step()?;
        let e = sim.evaluate();
        last = fly_row(&sim, &e);
        max_alt = max_alt.max((last[3] - first[3]).abs());
        max_tas = max_tas.max((last[4] - first[4]).abs());
        record(&last)?;
    }
    Ok(FlySummary {
        trim: t,
        steps,
        first,
        last,
        max_alt_dev_m: max_alt,
        max_tas_dev_mps: max_tas,
    })
}

/// Exact powers of ten (every one up to 10^22 is a double).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Appends `v` exactly as `format!("{v:.9e}")` writes it (ten significant digits,
/// correctly rounded), at a fraction of its cost: the CSV files of a fast exercise
/// format millions of values.
///
/// The ten digits come from one scaling by an exact power of ten, `m = |v|·10^(9−e)`,
/// which rounds once (relative error ≤ 2⁻⁵³, so `m` ∈ [10⁹, 10¹⁰) is within 1.2·10⁻⁶
/// of the exact value). Rounding `m` to an integer is then certain unless its fraction
/// is within 10⁻⁵ of one half; those values (exact ties among them), zeros, non-finite
/// values and magnitudes outside 10⁻¹³..10³¹ go to the standard formatter. A test
/// compares the two on millions of values.
pub fn push_sci9(out: &mut Vec<u8>, v: f64) {
    let a = v.abs();
    if let Some((digits, e)) = sci9_digits(a) {
        if v.is_sign_negative() {
            out.push(b'-');
        }
        let mut d = [0u8; 10];
        let mut n = digits;
        for slot in d.iter_mut().rev() {
            *slot = b'0' + (n % 10) as u8;
            n /= 10;
        }
        out.push(d[0]);
        out.push(b'.');
        out.extend_from_slice(&d[1..]);
        out.push(b'e');
        if e < 0 {
            out.push(b'-');
        }
        let ue = e.unsigned_abs();
        if ue >= 10 {
            out.push(b'0' + (ue / 10) as u8);
        }
        out.push(b'0' + (ue % 10) as u8);
    } else {
        let _ = write!(out, "{v:.9e}");
    }
}

/// The ten significant digits of `a > 0` (as an integer in [10⁹, 10¹⁰)) and its decimal
/// exponent, where the rounding is certain; `None` where the standard formatter must
/// decide (see [`push_sci9`]).
#[inline]
fn sci9_digits(a: f64) -> Option<(u64, i32)> {
    if !(1e-13..1e31).contains(&a) {
        return None;
    }
    // log10 of the binary exponent's power, then corrected by at most one.
    let mut e = a.log10().floor() as i32;
    for _ in 0..2 {
        let k = 9 - e;
        if k.unsigned_abs() as usize >= POW10.len() {
            return None;
        }
        let m = if k >= 0 {
            a * POW10[k as usize]
        } else {
            a / POW10[(-k) as usize]
        };
        if m < 1e9 {
            e -= 1;
            continue;
        }
        if m >= 1e10 {
            e += 1;
            continue;
        }
        let q = m.floor();
        let frac = m - q;
        if (frac - 0.5).abs() < 1e-5 {
            return None;
        }
        let mut digits = q as u64 + u64::from(frac > 0.5);
        if digits == 10_000_000_000 {
            digits = 1_000_000_000;
            e += 1;
        }
        return Some((digits, e));
    }
    None
}

/// A CSV writer for flight records (header of [`FLY_COLUMNS`]).
pub struct CsvRecorder {
    path: String,
    out: std::io::BufWriter<std::fs::File>,
}

impl CsvRecorder {
    /// Creates the file and writes the header.
    pub fn create(path: &std::path::Path) -> Result<Self, FlyError> {
        let p = path.display().to_string();
        let werr = |source| FlyError::Write {
            path: p.clone(),
            source,
        };
        let f = std::fs::File::create(path).map_err(werr)?;
        let mut out = std::io::BufWriter::new(f);
        writeln!(out, "{}", FLY_COLUMNS.join(",")).map_err(werr)?;
        Ok(Self { path: p, out })
    }

    /// Appends a row (each value as `{:.9e}` formats it).
    pub fn write(&mut self, row: &[f64]) -> Result<(), FlyError> {
        let mut line = Vec::with_capacity(row.len() * 17 + 1);
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            push_sci9(&mut line, *v);
        }
        line.push(b'\n');
        self.out.write_all(&line).map_err(|source| FlyError::Write {
            path: self.path.clone(),
            source,
        })
    }

    /// Flushes the file.
    pub fn finish(mut self) -> Result<(), FlyError> {
        self.out.flush().map_err(|source| FlyError::Write {
            path: self.path.clone(),
            source,
        })
    }
}

/// Standard gravity, for load factors in reports.
pub const G0: f64 = G0_MPS2;

#[cfg(test)]
mod tests {
    use super::*;

    fn check(v: f64) {
        let mut out = Vec::new();
        push_sci9(&mut out, v);
        assert_eq!(
            String::from_utf8(out).unwrap(),
            format!("{v:.9e}"),
            "bits {:#x}",
            v.to_bits()
        );
    }

    /// `push_sci9` writes what `{:.9e}` writes: at edges (powers of ten, the ends of its
    /// fast range, values that round up to the next power, ties, zeros, non-finite
    /// values) and on random values over the whole range of doubles and over the range
    /// flight records use.
    #[test]
    fn sci9_matches_the_standard_formatter() {
        let mut edges = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1e-13,
            1e31,
            9.9999999995,
            9.99999999949999,
            0.5,
            1.25,
            123456789.05,
            1234567890.5,
            9999999999.5,
        ];
        for p in -30..40 {
            let x = 10f64.powi(p);
            edges.extend([x, x.next_up(), x.next_down(), -x, 9.9999999995 * x]);
        }
        for v in edges {
            check(v);
        }
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..300_000 {
            check(f64::from_bits(next()));
        }
        for _ in 0..700_000 {
            let r = next();
            let mantissa = (r >> 11) as f64 / (1u64 << 53) as f64;
            let exponent = (r % 60) as i32 - 20;
            let sign = if r & 1024 == 0 { 1.0 } else { -1.0 };
            check(sign * (1.0 + mantissa) * 10f64.powi(exponent));
        }
    }
}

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

    /// Appends a row.
    pub fn write(&mut self, row: &[f64]) -> Result<(), FlyError> {
        let mut line = String::with_capacity(row.len() * 14);
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            // Formatted in place: no string per value.
            let _ = std::fmt::Write::write_fmt(&mut line, format_args!("{v:.9e}"));
        }
        writeln!(self.out, "{line}").map_err(|source| FlyError::Write {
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

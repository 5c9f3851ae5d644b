//! Step-cost measurement (an edge module: it reads the clock). The hot paths also have
//! criterion benches in `benches/`; this is what `aerofed bench step` runs.

pub mod federate;
pub mod weblvc;

use crate::environment::Environment;
use crate::sim::{Simulation, StepError};
use std::time::Instant;

/// The result of a step benchmark.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StepBench {
    /// The model's name.
    pub model: String,
    /// Median over the repeats of the mean time of one step, µs.
    pub us_per_step_median: f64,
    /// Fastest repeat, µs per step.
    pub us_per_step_min: f64,
    /// Slowest repeat, µs per step.
    pub us_per_step_max: f64,
    /// The integrator.
    pub integrator: String,
    /// The step, s.
    pub dt_s: f64,
    /// Repeats timed.
    pub repeats: usize,
    /// Steps per repeat.
    pub steps_per_repeat: usize,
}

/// Times `repeats` runs of `steps` steps from the simulation's state (each repeat starts
/// again from it, so the flight stays near the trimmed condition), after one warm-up
/// repeat.
pub fn bench_steps<E: Environment + Clone>(
    sim: &Simulation<E>,
    steps: usize,
    repeats: usize,
) -> Result<StepBench, StepError> {
    let mut per_step = Vec::with_capacity(repeats);
    for r in 0..=repeats {
        let mut s = sim.clone();
        let t0 = Instant::now();
        for _ in 0..steps {
            s.step()?;
        }
        let dt = t0.elapsed().as_secs_f64();
        std::hint::black_box(&s.state);
        if r > 0 {
            per_step.push(dt / steps as f64 * 1e6);
        }
    }
    per_step.sort_by(|a, b| a.total_cmp(b));
    let median = if per_step.len() % 2 == 1 {
        per_step[per_step.len() / 2]
    } else {
        0.5 * (per_step[per_step.len() / 2 - 1] + per_step[per_step.len() / 2])
    };
    Ok(StepBench {
        model: sim.model.name.clone(),
        us_per_step_median: median,
        us_per_step_min: per_step[0],
        us_per_step_max: per_step[per_step.len() - 1],
        integrator: sim.config.integrator.name().to_string(),
        dt_s: sim.config.dt_s,
        repeats,
        steps_per_repeat: steps,
    })
}

//! The NESC case-3 brick's step timed over many short batches, for A/B comparisons of
//! builds on a shared, noisy host. It prints the minimum and the median of BATCHES
//! (default 20 000) batches of 200 steps each, in ns a step. A neighbour's load lengthens
//! some batches but never shortens one; here the median moved by 1-3% between runs of
//! one build, where criterion's A/B rounds moved by 5-10% (session of 2026-12-13).
//! Criterion (`cargo bench --bench core`) stays the measurement quoted; this is for
//! telling two builds apart. `NO_AERO=1` flies the brick with its aerodynamics off (what
//! the aerodynamics' part of the step costs).
//!
//! It is also the fixed workload for profilers and instruction counters (each batch adds
//! one clock read and one push to its 200 steps); build it with debug information for
//! them (the release profile has none):
//!
//! ```text
//! cargo build --release --example brick_min && ./target/release/examples/brick_min
//! CARGO_PROFILE_RELEASE_DEBUG=1 CARGO_PROFILE_RELEASE_STRIP=none \
//!     cargo build --release --example brick_min
//! BATCHES=30000 perf record ./target/release/examples/brick_min
//! BATCHES=100 valgrind --tool=callgrind ./target/release/examples/brick_min
//! ```
use aerofed::environment::StandardEnvironment;
use aerofed::sim::{SimConfig, Simulation};
use aerofed::verify::nesc;
use std::time::Instant;

fn main() {
    let case = nesc::cases().into_iter().find(|c| c.id == "03").unwrap();
    let model = nesc::vehicle(case.vehicle, std::path::Path::new(".")).unwrap();
    let config = SimConfig {
        earth: case.earth,
        dt_s: 0.005,
        aero_enabled: std::env::var("NO_AERO").is_err(),
        ..SimConfig::default()
    };
    let state = aerofed::sim::VehicleState::from_body(case.ic.to_state(&case.earth));
    let batches: usize = std::env::var("BATCHES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(20_000);
    const STEPS: u32 = 200;
    let mut sim = Simulation::new(model.clone(), config, StandardEnvironment::default(), state);
    let mut ns = Vec::with_capacity(batches);
    let mut acc = 0.0;
    for _ in 0..batches {
        if sim.steps() >= 6000 {
            // Keep the brick in its 30 s flight envelope.
            sim = Simulation::new(model.clone(), config, StandardEnvironment::default(), state);
        }
        let t = Instant::now();
        for _ in 0..STEPS {
            sim.step().unwrap();
            acc += std::hint::black_box(&sim.state).body.v_ecef_mps.x;
        }
        ns.push(t.elapsed().as_nanos() as f64 / STEPS as f64);
    }
    ns.sort_by(f64::total_cmp);
    println!(
        "min {:.1} ns  median {:.1} ns  ({} batches of {STEPS}; checksum {acc:.3})",
        ns[0],
        ns[ns.len() / 2],
        ns.len()
    );
}

//! aerofed: a table-driven 6-DOF flight dynamics model and HLA/RPR-style federate over DDS.
//!
//! # Data flow (one frame of one aircraft)
//!
//! ```text
//!  tables/ (vehicle files, DAVE-ML) --load+validate once--> VehicleModel (immutable)
//!  inputs: Controls (pilot / autopilot)      Environment (US 1976 + wind, or external)
//!                     |                                  |
//!  state(t) --> attitude, geodetic position, NED frame
//!           --> air-relative kinematics (airspeed, alpha, beta, qbar, Mach, rates)
//!           --> aero coefficients (tables / DAVE-ML) --> forces and moments
//!           --> propulsion --> sum about the CG
//!           --> equations of motion over the rotating earth (gravitation, Coriolis,
//!               centripetal), quaternion kinematics
//!           --> fixed-step integrator (RK4) --> state(t + dt)
//!           --> outputs: geodetic position, NED velocity, Euler angles, DCM
//!                     |
//!  federation mapping (pure) --> DDS (edge: ros2-client / RustDDS)
//! ```
//!
//! [`sim`] wires the stages in that order; everything up to the federation mapping is
//! pure: no I/O, clock, threads, global state or allocation in the step. The edges
//! ([`dds`], [`verify`], [`fly`], [`mod@bench`], the launch configs of [`exercise`],
//! the CLI) depend on the core, never the reverse; the exercise scripts and guidance
//! are pure too.
//!
//! # Frames
//!
//! - **ECEF**: earth-centred, earth-fixed; +x through 0°N 0°E, +z through the North Pole;
//!   it turns about +z at [`earth::WGS84_OMEGA_RADPS`] relative to inertial space.
//! - **NED**: north, east, down at a point, down along the ellipsoid normal.
//! - **Body**: FRD, x forward, y right wing, z down; origin at the centre of mass.
//! - **Wind**: x along the velocity relative to the air.
//! - **Structural**: body axes from the vehicle's datum (positions in vehicle files).
//!
//! A rotation is named `q_<from>_to_<to>` / `c_<from>_to_<to>`; its DCM transforms
//! components from the first frame to the second: `v_body = c_ecef_to_body * v_ecef`
//! ([`math`]).
//!
//! # Units
//!
//! SI inside (m, kg, s, N, rad, K, Pa); every other unit appears only at the edges (files,
//! the NESC CSVs, the command line, wire messages) and in a name that carries it (`alt_ft`,
//! `tas_kt`). Names carry their frame and unit: `v_ecef_mps`, `f_aero_body_n`,
//! `omega_body_radps`, `alt_msl_m`.
//!
//! # Time
//!
//! Time enters the core as the step `dt_s` and the simulation time `steps × dt`
//! ([`sim::Simulation::time_s`], [`sim::Simulation::sim_time_ns`]); the core never
//! reads a clock. The types cannot tell one aircraft's body frame from another's, or one
//! tick's NED frame from the next: callers must not mix them.

pub mod aero;
pub mod aircraft;
pub mod autopilot;
pub mod bench;
pub mod daveml;
pub mod dds;
pub mod dynamics;
pub mod earth;
pub mod environment;
pub mod exercise;
pub mod federate;
pub mod federation;
pub mod fly;
pub mod gear;
pub mod input;
pub mod math;
pub mod performance;
pub mod propulsion;
pub mod realtime;
pub mod record;
pub mod sim;
pub mod start;
pub mod tables;
pub mod trim;
pub mod units;
pub mod verify;
pub mod weblvc;

#![warn(missing_docs)]

//! The federation object model as plain data: wire types, topic names and QoS rules.
//!
//! This module is pure (no I/O, no clock, no tasks). It holds the Rust side of the
//! contract in `shared/design/object-model.md` and `idl/aerofed_msgs/msg/*.idl`:
//!
//! - [`wire`]: one Rust struct per IDL struct, field for field (same names, order and
//!   types; `tests/idl_matches_wire.rs` fails on any drift), the topic names, the DDS
//!   type names and the DIS/RPR enumeration values used on the wire.
//! - [`qos`]: which QoS each topic gets, as data; `crate::dds` turns it into RustDDS
//!   policies.
//! - [`ros_msgs`]: the standard ROS 2 messages aerofed mirrors its state to
//!   (`nav_msgs/Odometry`, `sensor_msgs/NavSatFix`, `tf2_msgs/TFMessage`).
//! - [`mapping`]: FDM kinematics <-> wire records (DIS orientation from the DCM,
//!   ECEF vectors, FlightData), the local pose of remote entities, and the ROS
//!   mirrors (ENU `map`, FLU `base_link`).
//! - [`dead_reckoning`]: DRM extrapolation and the publishing policy
//!   (`every_frame`, or DIS thresholds 1 m / 3° / 5 s heartbeat).
//! - [`validate`]: checks of every received message type, [`validate::Valid`]
//!   and the rate-limited [`validate::DropCounter`].
//! - [`atmosphere`]: the atmosphere federate's configuration file and samples (US
//!   1976 with offsets, wind layers, MIL-F-8785C turbulence scale lengths).
//!
//! # QoS choices and why
//!
//! The rules follow the object model's QoS table and the measured pitfalls in
//! `shared/design/dds-notes.md`:
//!
//! - **Every writer is RELIABLE.** A BEST_EFFORT writer never matches a RELIABLE
//!   reader, and DDS drops that match silently (the writer's subscription count even
//!   counts the reader). A RELIABLE writer matches readers of either kind, so a peer
//!   can never pick a reader QoS that hears nothing from us.
//! - **Stream readers (aircraft, flight data, atmosphere, pilot input) are
//!   BEST_EFFORT**: the newest sample is what matters, a lost frame is replaced by
//!   the next, and such a reader matches any writer.
//! - **Command readers (autopilot and simulation management) are RELIABLE**: a
//!   lost StopFreeze or CreateEntity is not replaced by a later sample.
//! - **Autopilot, StartResume and StopFreeze are TRANSIENT_LOCAL** so that a late
//!   joiner gets the command currently in force; everything else is VOLATILE.
//! - **History is KEEP_LAST, sized from the expected number of instances.** RustDDS
//!   keeps reader history per topic, not per instance (default cap 64 samples), so a
//!   depth of 1 with 100 aircraft loses samples: streams get at least 2 x instances,
//!   commands at least 1 x instances, SIMAN request/response topics 100. KEEP_ALL
//!   is avoided (a KEEP_ALL flood lost half its samples in the measurements).
//! - **Only XCDR1-compatible types** (`@final`, no optional, no mutable): RustDDS
//!   speaks XCDR1 only, a peer forcing XCDR2 exchanges nothing with it.
//! - **Samples are small** (all well under 1 KB, checked by a unit test): RustDDS has
//!   open issues with fragmented samples against Cyclone DDS.
//! - **Do not rely on the very first sample arriving** (RustDDS issues #301/#302):
//!   streams are full-state and repeated; commands carry a request id or sequence
//!   number and are answered with an Acknowledge.

pub mod atmosphere;
pub mod dead_reckoning;
pub mod keyless;
pub mod mapping;
pub mod qos;
pub mod ros_msgs;
pub mod validate;
pub mod wire;

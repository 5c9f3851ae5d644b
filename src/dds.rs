#![warn(missing_docs)]

//! The asynchronous DDS edge of the federate: one participant per process, typed
//! writers and readers for the `/fom/*` topics, and ROS 2 mirror publishers.
//!
//! Built on RustDDS 0.15 and ros2-client 0.12 (see `shared/design/dds-notes.md`
//! for what was measured with them):
//!
//! - [`Federation::join`] builds the participant with
//!   `rustdds::DomainParticipantBuilder::new(domain)` and wraps it in a ros2-client
//!   `Context` (`Context::from_domain_participant`). Neither crate reads
//!   `ROS_DOMAIN_ID`; [`domain_id_from_env`] does, and rejects garbage with a
//!   [`DomainIdError`] instead of silently joining domain 0.
//! - Keyed topics (aircraft, flight data, atmosphere, pilot input, autopilot) use
//!   RustDDS `with_key` writers/readers on that participant, because ros2-client's
//!   `Publisher` is always keyless. The key is the RPR `EntityIdentifier`; a
//!   dispose (HLA delete) arrives as [`Received::Disposed`].
//! - Keyless SIMAN topics use RustDDS `no_key` writers/readers; the ROS mirrors
//!   (`nav_msgs/Odometry`, `sensor_msgs/NavSatFix`, `tf2_msgs/TFMessage`) use
//!   ros2-client publishers ([`Federation::ros_publisher`]).
//! - Names follow ROS 2: `/fom/aircraft` is DDS topic `rt/fom/aircraft` with type
//!   `aerofed_msgs::msg::dds_::Aircraft_`.
//!
//! # QoS (object model table; reasons in [`crate::federation`])
//!
//! | topic | writer | reader | durability | KEEP_LAST depth |
//! |---|---|---|---|---|
//! | aircraft, flight_data, atmosphere, pilot_input | RELIABLE, blocks <= 5 ms | BEST_EFFORT | VOLATILE | max(2 x instances, 8) |
//! | autopilot, start_resume, stop_freeze | RELIABLE, blocks <= 100 ms | RELIABLE | TRANSIENT_LOCAL | max(instances, 8) |
//! | create_entity, remove_entity, acknowledge | RELIABLE, blocks <= 100 ms | RELIABLE | VOLATILE | 100 |
//!
//! Pitfalls this layout avoids (dds-notes): a BEST_EFFORT writer never reaches a
//! RELIABLE reader and nobody is told, so no writer here is best-effort; reader
//! history is per topic in RustDDS, so depth scales with the instance count;
//! RustDDS speaks XCDR1 only, so every type is `@final`; large (fragmented)
//! samples misbehave against Cyclone, so every sample is well under 1 KB; the very
//! first sample after discovery may be missed, so streams repeat full state and
//! commands are acknowledged.
//!
//! # One host
//! Without multicast on `lo`, RustDDS discovers peers on the same host by unicast
//! to 127.0.0.1 for participant slots 0–11 only (12 participants per host and
//! domain). Cyclone DDS peers need a unicast-on-loopback config to find us
//! quickly (`tests/cyclonedds-lo.xml`).

mod endpoint;
mod error;
pub mod network;
mod node;
mod qos;

pub use endpoint::{
    DisposeReason, KeyedReader, KeyedWriter, Reader, Received, SampleMeta, Writer,
    timestamp_from_ns, timestamp_to_ns,
};
pub use error::{DomainIdError, EndpointError, JoinError, PublishError, ReceiveError};
pub use node::{
    Federation, MAX_DOMAIN_ID, MIRROR_QOS, ROS_DOMAIN_ID_ENV, domain_id_from_env, mirror_topic,
    parse_domain_id,
};

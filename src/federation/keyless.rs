//! Keyless mirrors of the keyed topics, for ROS 2 nodes that cannot use the keys
//! (*extension*).
//!
//! ROS 2 Humble's rosidl ignores `@key`: a stock Humble node built from `idl/` registers
//! `aerofed_msgs` types *without* a key, and DDS never matches a keyless endpoint with a
//! keyed one (Fast DDS, ROS 2's default middleware, refuses the match silently). `@key`
//! reached ROS 2 only with Jazzy (2024). One topic name cannot carry both kinds either:
//! two topics of one name and different kinds conflict. So with `--ros2-keyless` (or
//! `ros2_keyless = true` in a launch config's `[federation]`) a federate **also** uses
//! keyless mirror topics, the same types and samples under `/fom_keyless/`:
//!
//! | keyed topic | keyless mirror | direction (aircraft federate) |
//! |---|---|---|
//! | `/fom/aircraft` | `/fom_keyless/aircraft` | published, each sample also on the mirror |
//! | `/fom/flight_data` | `/fom_keyless/flight_data` | published |
//! | `/fom/pilot_input` | `/fom_keyless/pilot_input` | read, obeyed like `/fom/pilot_input` |
//! | `/fom/autopilot` | `/fom_keyless/autopilot` | read, obeyed like `/fom/autopilot` |
//!
//! The SIMAN interactions (`/fom/stop_freeze`, `/fom/start_resume`,
//! `/fom/remove_entity`, `/fom/create_entity`, `/fom/acknowledge`) have no key: a Humble
//! node uses them as they are. The QoS is that of the keyed topic (object model).
//!
//! What a keyless reader cannot see is a dispose (a dispose is an instance operation).
//! It takes the object model's other rules instead: an entity whose samples stopped for
//! 12 s is gone (RPR/DIS timeout), an entity removed by `RemoveEntity` is answered by an
//! `Acknowledge` (ACK_REMOVE_ENTITY, keyless already) before it goes, and a federate that
//! stops leaves the ROS graph (its participant goes away).

/// The namespace of the keyless mirror topics.
pub const KEYLESS_NAMESPACE: &str = "/fom_keyless";

/// The keyless mirror of ROS 2 topic `topic`: `/fom/x` -> `/fom_keyless/x`. A topic
/// outside `/fom/` is returned under the mirror namespace as a whole
/// (`/other` -> `/fom_keyless/other`).
pub fn mirror_of(topic: &str) -> String {
    match topic.strip_prefix("/fom/") {
        Some(leaf) => format!("{KEYLESS_NAMESPACE}/{leaf}"),
        None => format!("{KEYLESS_NAMESPACE}/{}", topic.trim_start_matches('/')),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::federation::wire::{
        Aircraft, AutopilotCommand, FlightData, FomTopic, PilotInput, dds_topic_name,
    };

    #[test]
    fn mirror_names() {
        assert_eq!(mirror_of(Aircraft::TOPIC), "/fom_keyless/aircraft");
        assert_eq!(mirror_of(FlightData::TOPIC), "/fom_keyless/flight_data");
        assert_eq!(mirror_of(PilotInput::TOPIC), "/fom_keyless/pilot_input");
        assert_eq!(mirror_of(AutopilotCommand::TOPIC), "/fom_keyless/autopilot");
        assert_eq!(
            dds_topic_name(&mirror_of(Aircraft::TOPIC)),
            "rt/fom_keyless/aircraft"
        );
        assert_eq!(mirror_of("/x"), "/fom_keyless/x");
    }
}

//! The federation's DDS participant: one per process.

use std::collections::HashMap;
use std::sync::Mutex;

use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use rustdds::{DomainParticipant, DomainParticipantBuilder, Topic, TopicKind};
use tracing::{debug, info, warn};

use super::endpoint::{KeyedReader, KeyedWriter, Reader, Writer};
use super::error::{DomainIdError, EndpointError, JoinError};
use super::qos::{reader_qos, writer_qos};
use crate::federation::ros_msgs::RosMessage;
use crate::federation::wire::{FomTopic, KeyedFomTopic};

/// Environment variable ROS 2 uses for the domain id.
pub const ROS_DOMAIN_ID_ENV: &str = "ROS_DOMAIN_ID";

/// Largest domain id the default RTPS port mapping (7400 + 250 x domain + ...)
/// leaves room for.
pub const MAX_DOMAIN_ID: u16 = 232;

/// Parses a domain id as written in `ROS_DOMAIN_ID` (surrounding blanks allowed).
///
/// Ids 102..=214 are accepted with a warning: on Linux their ports fall into the
/// ephemeral range, which ROS 2 advises against.
pub fn parse_domain_id(text: &str) -> Result<u16, DomainIdError> {
    let t = text.trim();
    if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
        return Err(DomainIdError::NotANumber {
            value: text.to_owned(),
        });
    }
    let value: u64 = t.parse().map_err(|_| DomainIdError::OutOfRange {
        value: u64::MAX,
        max: MAX_DOMAIN_ID,
    })?;
    let id = u16::try_from(value)
        .ok()
        .filter(|v| *v <= MAX_DOMAIN_ID)
        .ok_or(DomainIdError::OutOfRange {
            value,
            max: MAX_DOMAIN_ID,
        })?;
    if (102..=214).contains(&id) {
        warn!(
            domain_id = id,
            "domain id in 102..=214 may collide with ephemeral ports on Linux"
        );
    }
    Ok(id)
}

/// The domain id from `ROS_DOMAIN_ID`; 0 when it is unset or empty (ROS 2 default).
pub fn domain_id_from_env() -> Result<u16, DomainIdError> {
    match std::env::var(ROS_DOMAIN_ID_ENV) {
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => parse_domain_id(&v),
        Err(std::env::VarError::NotPresent) => Ok(0),
        Err(std::env::VarError::NotUnicode(v)) => Err(DomainIdError::NotANumber {
            value: v.to_string_lossy().into_owned(),
        }),
    }
}

/// QoS of the ROS mirror publishers (ROS 2 default publisher profile: reliable,
/// volatile, keep last 10).
pub const MIRROR_QOS: QosProfile = QosProfile::publisher_default();

/// One federate's membership in the federation: a DDS participant on the
/// federation's domain with a ROS 2 context and node on it.
///
/// Keyed `/fom/*` topics go through RustDDS directly on the shared participant
/// (ros2-client's publisher is always keyless); the ROS mirrors go through
/// ros2-client's node. Create one per process and put every entity of the
/// process on it (a participant costs 2 threads and ~5 MB).
pub struct Federation {
    // Fields drop in declaration order: the node and the endpoints' factories go before
    // the participant they belong to (otherwise RustDDS logs "Cannot remove Writer GUID"
    // errors at every exit).
    node: Node,
    topics: Mutex<HashMap<String, Topic>>,
    publisher: rustdds::Publisher,
    subscriber: rustdds::Subscriber,
    participant: DomainParticipant,
    context: Context,
}

impl Federation {
    /// Joins domain `domain_id` as ROS 2 node `/<node_name>`.
    pub fn join(domain_id: u16, node_name: &str) -> Result<Self, JoinError> {
        let network = super::network::current();
        let mut builder = DomainParticipantBuilder::new(domain_id)
            .participant_announcement_period(super::network::ANNOUNCEMENT_PERIOD);
        if !network.only_networks.is_empty() {
            builder = builder.with_only_networks(network.only_networks.iter().copied());
        }
        let participant = builder
            .build()
            .map_err(|source| JoinError::Participant { domain_id, source })?;
        let context =
            Context::from_domain_participant(participant.clone()).map_err(|e| JoinError::Ros {
                reason: e.to_string(),
            })?;
        let default_qos = rustdds::QosPolicies::qos_none();
        let publisher = participant
            .create_publisher(&default_qos)
            .map_err(|source| JoinError::Participant { domain_id, source })?;
        let subscriber = participant
            .create_subscriber(&default_qos)
            .map_err(|source| JoinError::Participant { domain_id, source })?;
        let name = NodeName::new("/", node_name).map_err(|e| JoinError::Ros {
            reason: format!("node name {node_name:?}: {e}"),
        })?;
        let node = context
            .new_node(name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| JoinError::Ros {
                reason: e.to_string(),
            })?;
        info!(domain_id, node = node_name, "joined federation");
        Ok(Self {
            context,
            participant,
            publisher,
            subscriber,
            node,
            topics: Mutex::new(HashMap::new()),
        })
    }

    /// Waits until the discovery of the peers already on the domain has settled, so
    /// that the first samples written after it reach them: a participant that joins
    /// last otherwise writes its first frames before its writers have matched the
    /// readers of the peers (reported against Fast DDS: about a second, 60 samples;
    /// measured against Cyclone in `tests/multihost.rs`: 5 of the first 300).
    ///
    /// Returns when the count of remote readers known on the `/fom/*` and ROS topics has
    /// not changed for `quiet`, but not before `min` (one SPDP and SEDP exchange with
    /// peers that answer at once) nor after `max`. Returns the count. Blocks the calling
    /// thread (call it before the frame clock starts).
    pub fn settle_discovery(
        &self,
        min: std::time::Duration,
        quiet: std::time::Duration,
        max: std::time::Duration,
    ) -> usize {
        let own = rustdds::RTPSEntity::guid(&self.participant).prefix;
        let count = || {
            self.participant
                .discovered_readers()
                .iter()
                .filter(|r| r.reader_proxy.remote_reader_guid.prefix != own)
                .filter(|r| r.subscription_topic_data.topic_name().starts_with("rt/"))
                .count()
        };
        let start = std::time::Instant::now();
        let mut last = count();
        let mut last_change = start;
        loop {
            std::thread::sleep(std::time::Duration::from_millis(20));
            let now = std::time::Instant::now();
            let n = count();
            if n != last {
                last = n;
                last_change = now;
            }
            let waited = now - start;
            if waited >= max || (waited >= min && now - last_change >= quiet) {
                debug!(
                    readers = last,
                    waited_ms = waited.as_millis() as u64,
                    "discovery settled"
                );
                return last;
            }
        }
    }

    /// Joins the domain named by `ROS_DOMAIN_ID` (0 if unset).
    pub fn join_from_env(node_name: &str) -> Result<Self, JoinError> {
        Self::join(domain_id_from_env()?, node_name)
    }

    /// The DDS domain id.
    pub fn domain_id(&self) -> u16 {
        self.participant.domain_id()
    }

    /// The ROS 2 context (for ROS 2 features beyond this module).
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// The DDS participant (for DDS features beyond this module).
    pub fn participant(&self) -> &DomainParticipant {
        &self.participant
    }

    /// The ROS 2 node (for ROS 2 features beyond this module).
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    fn topic<T: FomTopic>(
        &self,
        kind: TopicKind,
        expected_instances: usize,
    ) -> Result<Topic, EndpointError> {
        self.topic_named::<T>(T::dds_topic_name(), kind, expected_instances)
    }

    fn topic_named<T: FomTopic>(
        &self,
        name: String,
        kind: TopicKind,
        expected_instances: usize,
    ) -> Result<Topic, EndpointError> {
        let mut topics = self
            .topics
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(t) = topics.get(&name) {
            return Ok(t.clone());
        }
        let qos = writer_qos(&T::CLASS.qos(expected_instances));
        let topic = self
            .participant
            .create_topic(name.clone(), T::dds_type_name(), &qos, kind)
            .map_err(|source| EndpointError::Dds {
                what: "topic",
                topic: name.clone(),
                source,
            })?;
        debug!(topic = %name, type_name = %T::dds_type_name(), "created topic");
        topics.insert(name, topic.clone());
        Ok(topic)
    }

    fn check_keyed<T: FomTopic>(requested_keyed: bool) -> Result<(), EndpointError> {
        let keyed = !T::KEY_FIELDS.is_empty();
        if keyed == requested_keyed {
            return Ok(());
        }
        let word = |k| if k { "keyed" } else { "keyless" };
        Err(EndpointError::WrongKind {
            type_name: T::TYPE_NAME,
            actual: word(keyed),
            requested: word(requested_keyed),
        })
    }

    /// A writer for keyed topic `T`, with QoS sized for `expected_instances`
    /// instances (entities this writer and its peers publish).
    pub fn keyed_writer<T: KeyedFomTopic>(
        &self,
        expected_instances: usize,
    ) -> Result<KeyedWriter<T>, EndpointError> {
        Self::check_keyed::<T>(true)?;
        let topic = self.topic::<T>(TopicKind::WithKey, expected_instances)?;
        let qos = writer_qos(&T::CLASS.qos(expected_instances));
        let inner = self
            .publisher
            .create_datawriter_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "writer",
                topic: T::dds_topic_name(),
                source,
            })?;
        Ok(KeyedWriter {
            inner,
            topic: T::dds_topic_name(),
        })
    }

    /// A reader for keyed topic `T`, with history for `expected_instances`
    /// instances (RustDDS keeps history per topic, not per instance).
    pub fn keyed_reader<T: KeyedFomTopic>(
        &self,
        expected_instances: usize,
    ) -> Result<KeyedReader<T>, EndpointError> {
        Self::check_keyed::<T>(true)?;
        let topic = self.topic::<T>(TopicKind::WithKey, expected_instances)?;
        let qos = reader_qos(&T::CLASS.qos(expected_instances));
        let reader = self
            .subscriber
            .create_datareader_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "reader",
                topic: T::dds_topic_name(),
                source,
            })?;
        Ok(KeyedReader::new(reader, T::dds_topic_name()))
    }

    /// A writer for keyless topic `T` (SIMAN interactions). For the command
    /// topics `expected_receivers` sizes the transient-local history.
    pub fn writer<T: FomTopic>(
        &self,
        expected_receivers: usize,
    ) -> Result<Writer<T>, EndpointError> {
        Self::check_keyed::<T>(false)?;
        let topic = self.topic::<T>(TopicKind::NoKey, expected_receivers)?;
        let qos = writer_qos(&T::CLASS.qos(expected_receivers));
        let inner = self
            .publisher
            .create_datawriter_no_key_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "writer",
                topic: T::dds_topic_name(),
                source,
            })?;
        Ok(Writer {
            inner,
            topic: T::dds_topic_name(),
        })
    }

    /// A reader for keyless topic `T`.
    pub fn reader<T: FomTopic>(
        &self,
        expected_receivers: usize,
    ) -> Result<Reader<T>, EndpointError> {
        Self::check_keyed::<T>(false)?;
        let topic = self.topic::<T>(TopicKind::NoKey, expected_receivers)?;
        let qos = reader_qos(&T::CLASS.qos(expected_receivers));
        let reader = self
            .subscriber
            .create_datareader_no_key_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "reader",
                topic: T::dds_topic_name(),
                source,
            })?;
        Ok(Reader {
            stream: reader.async_sample_stream(),
            topic: T::dds_topic_name(),
        })
    }

    // ---- keyless mirrors of keyed topics (ROS 2 Humble peers), see
    // crate::federation::keyless.

    /// A keyless (NoKey) writer of `T`, keyed or not, on the keyless mirror topic of
    /// `T` ([`crate::federation::keyless::mirror_of`]: `/fom/aircraft` ->
    /// `/fom_keyless/aircraft`), with `T`'s QoS. For peers that register the type
    /// without its key (ROS 2 Humble ignores `@key`): DDS matches no keyless endpoint
    /// with a keyed one, and one topic name cannot have both kinds.
    pub fn keyless_mirror_writer<T: FomTopic>(
        &self,
        expected_instances: usize,
    ) -> Result<Writer<T>, EndpointError> {
        let name = crate::federation::wire::dds_topic_name(&crate::federation::keyless::mirror_of(
            T::TOPIC,
        ));
        let topic = self.topic_named::<T>(name.clone(), TopicKind::NoKey, expected_instances)?;
        let qos = writer_qos(&T::CLASS.qos(expected_instances));
        let inner = self
            .publisher
            .create_datawriter_no_key_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "writer",
                topic: name.clone(),
                source,
            })?;
        Ok(Writer { inner, topic: name })
    }

    /// A keyless (NoKey) reader of `T` on its keyless mirror topic (see
    /// [`Self::keyless_mirror_writer`]).
    pub fn keyless_mirror_reader<T: FomTopic>(
        &self,
        expected_instances: usize,
    ) -> Result<Reader<T>, EndpointError> {
        let name = crate::federation::wire::dds_topic_name(&crate::federation::keyless::mirror_of(
            T::TOPIC,
        ));
        let topic = self.topic_named::<T>(name.clone(), TopicKind::NoKey, expected_instances)?;
        let qos = reader_qos(&T::CLASS.qos(expected_instances));
        let reader = self
            .subscriber
            .create_datareader_no_key_cdr::<T>(&topic, Some(qos))
            .map_err(|source| EndpointError::Dds {
                what: "reader",
                topic: name.clone(),
                source,
            })?;
        Ok(Reader {
            stream: reader.async_sample_stream(),
            topic: name,
        })
    }

    /// A ros2-client (keyless) publisher of ROS message `M` on ROS 2 topic
    /// `ros_topic` (absolute, e.g. `/aerofed/VIPER1/odom` or `/tf`), QoS
    /// [`MIRROR_QOS`].
    pub fn ros_publisher<M: RosMessage>(
        &mut self,
        ros_topic: &str,
    ) -> Result<ros2_client::Publisher<M>, EndpointError> {
        let name = Name::parse(ros_topic).map_err(|e| EndpointError::BadName {
            name: ros_topic.to_owned(),
            reason: e.to_string(),
        })?;
        if !name.is_absolute() {
            return Err(EndpointError::BadName {
                name: ros_topic.to_owned(),
                reason: "must be absolute (start with /)".into(),
            });
        }
        let ros_err = |e: &dyn std::fmt::Display| EndpointError::Ros {
            topic: ros_topic.to_owned(),
            reason: e.to_string(),
        };
        let topic = self
            .node
            .create_topic(
                &name,
                MessageTypeName::new(M::PACKAGE, M::NAME),
                &MIRROR_QOS,
            )
            .map_err(|e| ros_err(&e))?;
        self.node
            .create_publisher::<M>(&topic, None)
            .map_err(|e| ros_err(&e))
    }

    /// The ROS 2 node's spinner (ROS graph discovery, parameters). Spawn it on
    /// the runtime (`tokio::spawn(spinner.spin())`) if ROS tools should see the
    /// node; the `/fom/*` topics work without it. Fails if taken twice.
    pub fn ros_spinner(&mut self) -> Result<ros2_client::Spinner, EndpointError> {
        self.node.spinner().map_err(|e| EndpointError::Ros {
            topic: "(spinner)".into(),
            reason: e.to_string(),
        })
    }
}

/// The ROS 2 topic of a per-aircraft mirror: `/aerofed/<marking>/<leaf>`
/// (`leaf` = `odom` or `fix`). Fails if the marking is not a valid ROS 2 name
/// token (letters, digits, underscores; not starting with a digit).
pub fn mirror_topic(marking: &str, leaf: &str) -> Result<String, EndpointError> {
    let full = format!("/aerofed/{marking}/{leaf}");
    let valid = |s: &str| {
        !s.is_empty()
            && s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
            && !s.as_bytes()[0].is_ascii_digit()
    };
    if !valid(marking) || !valid(leaf) {
        return Err(EndpointError::BadName {
            name: full,
            reason: "marking and leaf must be ROS 2 name tokens ([A-Za-z_][A-Za-z0-9_]*)".into(),
        });
    }
    Name::parse(&full).map_err(|e| EndpointError::BadName {
        name: full.clone(),
        reason: e.to_string(),
    })?;
    Ok(full)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_id_parsing() {
        assert_eq!(parse_domain_id("0"), Ok(0));
        assert_eq!(parse_domain_id(" 42 "), Ok(42));
        assert_eq!(parse_domain_id("232"), Ok(232));
        assert!(matches!(
            parse_domain_id("233"),
            Err(DomainIdError::OutOfRange { value: 233, .. })
        ));
        assert!(matches!(
            parse_domain_id("99999999999999999999999"),
            Err(DomainIdError::OutOfRange { .. })
        ));
        assert!(matches!(
            parse_domain_id("-1"),
            Err(DomainIdError::NotANumber { .. })
        ));
        assert!(matches!(
            parse_domain_id("abc"),
            Err(DomainIdError::NotANumber { .. })
        ));
        assert!(matches!(
            parse_domain_id(""),
            Err(DomainIdError::NotANumber { .. })
        ));
        assert!(matches!(
            parse_domain_id("4 2"),
            Err(DomainIdError::NotANumber { .. })
        ));
    }

    #[test]
    fn ros_name_mapping_matches_wire_constants() {
        use crate::federation::wire::{Aircraft, FomTopic};
        let node = NodeName::new("/", "x").unwrap_or_else(|e| panic!("{e}"));
        let name = Name::parse(Aircraft::TOPIC).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            name.to_dds_name("rt", &node, ""),
            Aircraft::dds_topic_name()
        );
        assert_eq!(
            MessageTypeName::new("aerofed_msgs", "Aircraft").dds_msg_type(),
            Aircraft::dds_type_name()
        );
    }

    #[test]
    fn mirror_topics() {
        assert_eq!(
            mirror_topic("VIPER1", "odom").ok().as_deref(),
            Some("/aerofed/VIPER1/odom")
        );
        assert!(mirror_topic("VIPER 1", "odom").is_err());
        assert!(mirror_topic("1VIPER", "fix").is_err());
        assert!(mirror_topic("", "fix").is_err());
    }
}

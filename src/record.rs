#![warn(missing_docs)]

//! Recording, replay and pictures: the federation's traffic in an MCAP file.
//!
//! # What a recording holds
//!
//! An MCAP file (profile `ros2`) with one channel per topic:
//!
//! | channel topic | schema name | schema encoding | message encoding |
//! |---|---|---|---|
//! | `/fom/aircraft`, `/fom/flight_data`, ... (every `/fom/*` topic written) | `aerofed_msgs/msg/Aircraft`, ... | `ros2msg` | `cdr` |
//! | `/aerofed/<marking>/odom`, `/aerofed/<marking>/fix`, `/tf` (ROS mirrors, optional) | `nav_msgs/msg/Odometry`, `sensor_msgs/msg/NavSatFix`, `tf2_msgs/msg/TFMessage` | `ros2msg` | `cdr` |
//!
//! - **Message bytes** are what goes on the DDS wire: the 4-byte RTPS encapsulation
//!   header `00 01 00 00` (CDR, little endian; XCDR1) followed by the plain-CDR body that
//!   the same serde types produce for RustDDS.
//! - **Schemas** are `ros2msg` (concatenated `.msg` definitions, see [`schema`]), not
//!   `ros2idl`: Foxglove reads both, `ros2 bag` writes `ros2msg` for every `.msg` type,
//!   and the Python `mcap-ros2-support` decoder reads only `ros2msg`. The `.msg` text is
//!   generated from the Rust wire types, so it cannot disagree with the bytes.
//! - **Times**: `log_time` is what the caller passes to [`Recorder::write`] — aerofed uses
//!   the sample's simulation time of validity (`sim_time_ns`), or the receive time for
//!   samples without one — and `publish_time` is the same value. Both are u64 ns; a
//!   replay paces itself on `log_time` ([`replay`]).
//! - **Channel metadata**: `aerofed.dds_topic` (`rt/fom/aircraft`), `aerofed.dds_type`
//!   (`aerofed_msgs::msg::dds_::Aircraft_`) and `aerofed.key` (the `@key` fields).
//! - **Metadata records**: `aerofed.waypoints` ([`Recorder::write_waypoints`]) for the
//!   pictures; anything else the caller adds with [`Recorder::write_metadata`].
//! - Chunks (1 MiB, zstd by default) with message indexes, and a summary section with
//!   schemas, channels, statistics and chunk indexes, so indexed readers (Foxglove, the
//!   `mcap` CLI and Python reader) open it without a full scan.
//!
//! # Finishing the file
//!
//! The summary section and footer are written by [`Recorder::finish`], which also
//! returns a [`RecordingSummary`]. Dropping a `Recorder` finishes the file too (errors
//! are then only logged), which covers early returns and panics that unwind. What
//! neither covers is the process being killed: the default SIGINT/SIGTERM action ends
//! the process without running destructors. A caller that records therefore
//!
//! 1. installs a signal handler that only sets a flag (the CLI's `shutdown_flag()`, or
//!    `tokio::signal::ctrl_c()`), so that Ctrl-C ends its loop instead of the process;
//! 2. calls [`Recorder::finish`] after the loop (or lets the recorder drop);
//! 3. optionally calls [`Recorder::flush`] every few seconds: that closes the current
//!    chunk, so a hard kill (SIGKILL, power loss) loses at most what came after.
//!
//! A file cut short that way has no summary; [`read_recording`] still reads every
//! complete chunk and then reports [`RecordError::Truncated`], and `mcap recover` can
//! rebuild its index.
//!
//! # Parts
//!
//! - [`Recorder`]: the writer.
//! - [`read_recording`] / [`RecordingReader`]: streams a recording back, decoded into the
//!   wire types ([`RecordedPayload`]).
//! - [`replay`]: republishes a recording on DDS with its original timing.
//! - [`capture`]: records what a DDS domain carries (`aerofed record`), for federates
//!   in other processes.
//! - [`plot`]: `tracks.png` and `profiles.png` from a recording or from tracks in memory.

pub mod capture;
pub mod plot;
mod reader;
pub mod replay;
pub mod schema;

use std::any::TypeId;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use byteorder::LittleEndian;
use mcap::records::MessageHeader;
use serde::Serialize;
use tracing::{debug, error, warn};

use crate::federation::ros_msgs::RosMessage;
use crate::federation::wire::FomTopic;

pub use reader::{RecordedMessage, RecordedPayload, RecordingReader, read_recording};

/// The RTPS encapsulation header of a plain-CDR (XCDR1), little-endian payload.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// The RTPS encapsulation header of a plain-CDR (XCDR1), big-endian payload.
pub const CDR_BE_HEADER: [u8; 4] = [0x00, 0x00, 0x00, 0x00];
/// The MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "cdr";
/// The MCAP profile of a recording.
pub const PROFILE: &str = "ros2";
/// Name of the metadata record that holds the exercise's waypoints.
pub const WAYPOINTS_METADATA: &str = "aerofed.waypoints";

/// Recording, or reading a recording, failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The file could not be created, written, opened or read.
    #[error("{}: {what}: {cause}", path.display())]
    Io {
        /// The recording.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The I/O error.
        cause: std::io::Error,
    },
    /// The MCAP layer refused a record or found the file malformed (bad magic, CRC
    /// mismatch, a record pointing at an unknown channel, ...).
    #[error("{}: MCAP: {cause}", path.display())]
    Mcap {
        /// The recording.
        path: PathBuf,
        /// The MCAP library's reason.
        cause: mcap::McapError,
    },
    /// A message could not be serialised to CDR (a bounded string over its bound, ...).
    #[error("{}: cannot encode a message for {topic}: {reason}", path.display())]
    Encode {
        /// The recording.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The serialiser's reason.
        reason: String,
    },
    /// A recorded message could not be decoded as its schema's type.
    #[error(
        "{}: message {sequence} on {topic} (log time {log_time_ns} ns) does not decode as {schema}: {reason}",
        path.display()
    )]
    Decode {
        /// The recording.
        path: PathBuf,
        /// The channel's topic.
        topic: String,
        /// The channel's schema name.
        schema: String,
        /// The message's sequence number.
        sequence: u32,
        /// The message's log time.
        log_time_ns: u64,
        /// The deserialiser's reason.
        reason: String,
    },
    /// No schema could be made for a type (a wire type with a field `.msg` cannot say).
    #[error("{}: {cause}", path.display())]
    Schema {
        /// The recording.
        path: PathBuf,
        /// Which type and why.
        cause: schema::SchemaError,
    },
    /// [`Recorder::write_ros`] was given a ROS message type the recorder has no
    /// definition for.
    #[error("{}: no ros2msg definition known for {package}/{name}", path.display())]
    UnknownRosType {
        /// The recording.
        path: PathBuf,
        /// ROS package.
        package: &'static str,
        /// ROS message name.
        name: &'static str,
    },
    /// A topic was written with two different types.
    #[error("{}: topic {topic} is recorded as {existing}, cannot also record {requested}", path.display())]
    TopicConflict {
        /// The recording.
        path: PathBuf,
        /// The topic.
        topic: String,
        /// The type already on it.
        existing: String,
        /// The type asked for.
        requested: String,
    },
    /// The file ends before its data-end record (the recorder was killed, the disk
    /// filled up): every message before the cut was delivered.
    #[error("{}: the recording is cut short after {messages} messages (not finished; `mcap recover` can rebuild it)", path.display())]
    Truncated {
        /// The recording.
        path: PathBuf,
        /// Messages read before the cut.
        messages: u64,
    },
    /// The waypoints metadata is not what [`Recorder::write_waypoints`] writes.
    #[error("{}: metadata {name}: {reason}", path.display())]
    BadMetadata {
        /// The recording.
        path: PathBuf,
        /// The metadata record.
        name: String,
        /// What is wrong.
        reason: String,
    },
}

/// How a recording is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecorderOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Compression level (0: the library's default, zstd 3). The default, zstd level 1,
    /// makes flight recordings only 1.7 % larger than level 3 at about half the cost:
    /// racetrack-20's 600 s are 297 MB raw, 161 MB at level 3, 164 MB at level 1; its
    /// one-core fast run took 7.4 s at level 3, 7.1 s at level 1 and 6.4 s uncompressed
    /// (compression 1.0 s against 0.7 s).
    pub compression_level: u32,
    /// Target uncompressed chunk size, bytes (a chunk is closed once it is larger).
    pub chunk_size: u64,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            compression_level: 1,
            chunk_size: 1024 * 1024,
        }
    }
}

/// Chunk compression of a recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// Zstandard (the default: flight recordings come out about 1.8x smaller than raw).
    Zstd,
    /// LZ4 (faster, larger).
    Lz4,
    /// No compression.
    None,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingSummary {
    /// The file.
    pub path: PathBuf,
    /// Messages written.
    pub messages: u64,
    /// Messages per channel topic.
    pub per_topic: BTreeMap<String, u64>,
    /// Smallest and largest log time written, ns (`None` for an empty recording).
    pub log_time_range_ns: Option<(u64, u64)>,
    /// Size of the finished file, bytes.
    pub file_bytes: u64,
    /// Total size of the CDR payloads written (with their encapsulation headers), bytes.
    pub payload_bytes: u64,
}

/// One channel of the recording.
struct ChannelInfo {
    id: u16,
    sequence: u32,
    /// The schema name (for conflict messages).
    schema: String,
}

/// Writes an MCAP recording (see the module docs for its layout and for how to make sure
/// it is finished).
pub struct Recorder {
    path: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    /// Object-model channels by wire type.
    fom: HashMap<TypeId, ChannelInfo>,
    /// ROS mirror channels by topic.
    ros: HashMap<String, ChannelInfo>,
    per_topic: BTreeMap<String, u64>,
    messages: u64,
    payload_bytes: u64,
    time_range: Option<(u64, u64)>,
    /// Reused serialisation buffer.
    buf: Vec<u8>,
}

impl Recorder {
    /// Creates (or truncates) the recording `path` with the default options (zstd level 1
    /// chunks of 1 MiB).
    pub fn create(path: &Path) -> Result<Self, RecordError> {
        Self::create_with(path, &RecorderOptions::default())
    }

    /// Creates (or truncates) the recording `path`.
    pub fn create_with(path: &Path, options: &RecorderOptions) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.to_owned(),
            what: "creating the recording",
            cause: source,
        })?;
        let compression = match options.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        let writer = mcap::WriteOptions::new()
            .profile(PROFILE)
            .library(concat!("aerofed ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_level(options.compression_level)
            .chunk_size(Some(options.chunk_size.max(1024)))
            // Compress in the writing thread: zstd's worker threads would compete with
            // the frame loop on a 2-core machine for no gain at these rates.
            .compression_threads(0)
            .create(BufWriter::with_capacity(256 * 1024, file))
            .map_err(|source| RecordError::Mcap {
                path: path.to_owned(),
                cause: source,
            })?;
        debug!(path = %path.display(), "recording started");
        Ok(Self {
            path: path.to_owned(),
            writer: Some(writer),
            fom: HashMap::new(),
            ros: HashMap::new(),
            per_topic: BTreeMap::new(),
            messages: 0,
            payload_bytes: 0,
            time_range: None,
            buf: Vec::with_capacity(1024),
        })
    }

    /// The recording's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Messages written so far.
    pub fn messages(&self) -> u64 {
        self.messages
    }

    fn mcap_err(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            cause: source,
        }
    }

    fn writer(&mut self) -> &mut mcap::Writer<BufWriter<File>> {
        // `writer` is only taken by `finish` and `drop`, which consume or end the recorder.
        self.writer
            .as_mut()
            .unwrap_or_else(|| unreachable!("aerofed internal bug: recorder used after finish"))
    }

    /// Adds a schema and a channel; returns the channel id.
    fn add_channel(
        &mut self,
        schema_name: &str,
        definition: &str,
        topic: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<u16, RecordError> {
        let w = self.writer();
        let schema_id = w
            .add_schema(schema_name, schema::SCHEMA_ENCODING, definition.as_bytes())
            .map_err(|e| self.mcap_err(e))?;
        let w = self.writer();
        let id = w
            .add_channel(schema_id, topic, MESSAGE_ENCODING, metadata)
            .map_err(|e| self.mcap_err(e))?;
        debug!(
            topic,
            schema = schema_name,
            channel = id,
            "recording channel"
        );
        Ok(id)
    }

    fn register_fom<T: FomTopic>(&mut self) -> Result<ChannelInfo, RecordError> {
        let schema_name = schema::fom_schema_name::<T>();
        if let Some(c) = self.ros.get(T::TOPIC) {
            return Err(RecordError::TopicConflict {
                path: self.path.clone(),
                topic: T::TOPIC.to_owned(),
                existing: c.schema.clone(),
                requested: schema_name,
            });
        }
        let definition = schema::fom_definition::<T>().map_err(|source| RecordError::Schema {
            path: self.path.clone(),
            cause: source,
        })?;
        let metadata = BTreeMap::from([
            ("aerofed.dds_topic".to_owned(), T::dds_topic_name()),
            ("aerofed.dds_type".to_owned(), T::DDS_TYPE_NAME.to_owned()),
            ("aerofed.key".to_owned(), T::KEY_FIELDS.join(",")),
        ]);
        let id = self.add_channel(&schema_name, &definition, T::TOPIC, &metadata)?;
        Ok(ChannelInfo {
            id,
            sequence: 0,
            schema: schema_name,
        })
    }

    /// Serialises `msg` into `self.buf` (encapsulation header + CDR).
    fn encode<M: Serialize>(&mut self, topic: &str, msg: &M) -> Result<(), RecordError> {
        self.buf.clear();
        self.buf.extend_from_slice(&CDR_LE_HEADER);
        cdr_encoding::to_writer::<M, LittleEndian, _>(&mut self.buf, msg).map_err(|e| {
            RecordError::Encode {
                path: self.path.clone(),
                topic: topic.to_owned(),
                reason: e.to_string(),
            }
        })
    }

    fn write_buf(
        &mut self,
        channel_id: u16,
        sequence: u32,
        topic: &str,
        log_time_ns: u64,
    ) -> Result<(), RecordError> {
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        let Some(w) = self.writer.as_mut() else {
            unreachable!("aerofed internal bug: recorder used after finish")
        };
        if let Err(source) = w.write_to_known_channel(&header, &self.buf) {
            return Err(self.mcap_err(source));
        }
        self.messages += 1;
        self.payload_bytes += self.buf.len() as u64;
        self.time_range = Some(match self.time_range {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        match self.per_topic.get_mut(topic) {
            Some(n) => *n += 1,
            None => {
                self.per_topic.insert(topic.to_owned(), 1);
            }
        }
        Ok(())
    }

    /// Records `msg` on its object-model topic (`T::TOPIC`) at `log_time_ns` (also its
    /// publish time). The schema and channel are added on the first message of `T`.
    pub fn write<T: FomTopic>(&mut self, log_time_ns: u64, msg: &T) -> Result<(), RecordError> {
        let key = TypeId::of::<T>();
        if !self.fom.contains_key(&key) {
            let info = self.register_fom::<T>()?;
            self.fom.insert(key, info);
        }
        self.encode(T::TOPIC, msg)?;
        let (id, seq) = match self.fom.get_mut(&key) {
            Some(c) => {
                c.sequence = c.sequence.wrapping_add(1);
                (c.id, c.sequence)
            }
            None => unreachable!("aerofed internal bug: channel registered above"),
        };
        self.write_buf(id, seq, T::TOPIC, log_time_ns)
    }

    /// Records a ROS 2 message (the mirrors: `nav_msgs/Odometry`, `sensor_msgs/NavSatFix`,
    /// `tf2_msgs/TFMessage`) on `topic` at `log_time_ns`. Fails with
    /// [`RecordError::UnknownRosType`] for a type [`schema::ros_definition`] does not know
    /// and with [`RecordError::TopicConflict`] if `topic` already carries another type.
    pub fn write_ros<M: RosMessage + Serialize>(
        &mut self,
        topic: &str,
        log_time_ns: u64,
        msg: &M,
    ) -> Result<(), RecordError> {
        let schema_name = format!("{}/msg/{}", M::PACKAGE, M::NAME);
        match self.ros.get(topic) {
            Some(c) if c.schema != schema_name => {
                return Err(RecordError::TopicConflict {
                    path: self.path.clone(),
                    topic: topic.to_owned(),
                    existing: c.schema.clone(),
                    requested: schema_name,
                });
            }
            Some(_) => {}
            None => {
                if topic.starts_with("/fom/") {
                    return Err(RecordError::TopicConflict {
                        path: self.path.clone(),
                        topic: topic.to_owned(),
                        existing: "the object model".into(),
                        requested: schema_name,
                    });
                }
                let definition = schema::ros_definition(M::PACKAGE, M::NAME).ok_or(
                    RecordError::UnknownRosType {
                        path: self.path.clone(),
                        package: M::PACKAGE,
                        name: M::NAME,
                    },
                )?;
                let metadata = BTreeMap::from([
                    (
                        "aerofed.dds_topic".to_owned(),
                        crate::federation::wire::dds_topic_name(topic),
                    ),
                    ("aerofed.dds_type".to_owned(), M::dds_type_name()),
                ]);
                let id = self.add_channel(&schema_name, &definition, topic, &metadata)?;
                self.ros.insert(
                    topic.to_owned(),
                    ChannelInfo {
                        id,
                        sequence: 0,
                        schema: schema_name,
                    },
                );
            }
        }
        self.encode(topic, msg)?;
        let (id, seq) = match self.ros.get_mut(topic) {
            Some(c) => {
                c.sequence = c.sequence.wrapping_add(1);
                (c.id, c.sequence)
            }
            None => unreachable!("aerofed internal bug: channel registered above"),
        };
        self.write_buf(id, seq, topic, log_time_ns)
    }

    /// Adds an MCAP metadata record `name` with string key/value pairs.
    pub fn write_metadata(
        &mut self,
        name: &str,
        entries: BTreeMap<String, String>,
    ) -> Result<(), RecordError> {
        let m = mcap::records::Metadata {
            name: name.to_owned(),
            metadata: entries,
        };
        let r = self.writer().write_metadata(&m);
        r.map_err(|e| self.mcap_err(e))
    }

    /// Stores the exercise's waypoints (metadata [`WAYPOINTS_METADATA`]: key = index with
    /// 4 digits, value = JSON `{"name", "lat_deg", "lon_deg"}`), which
    /// [`plot::tracks_from_recording`] returns and `aerofed plot` draws.
    pub fn write_waypoints(&mut self, waypoints: &[plot::Waypoint]) -> Result<(), RecordError> {
        let mut entries = BTreeMap::new();
        for (i, w) in waypoints.iter().enumerate() {
            let json = serde_json::to_string(w).map_err(|e| RecordError::Encode {
                path: self.path.clone(),
                topic: WAYPOINTS_METADATA.into(),
                reason: e.to_string(),
            })?;
            entries.insert(format!("{i:04}"), json);
        }
        self.write_metadata(WAYPOINTS_METADATA, entries)
    }

    /// Closes the current chunk and flushes it to the file: everything written so far
    /// survives a hard kill (see the module docs).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let r = self.writer().flush();
        r.map_err(|e| self.mcap_err(e))
    }

    /// Writes the summary section and footer, closes the file and says what it holds.
    pub fn finish(mut self) -> Result<RecordingSummary, RecordError> {
        let Some(writer) = self.writer.take() else {
            unreachable!("aerofed internal bug: recorder finished twice")
        };
        Self::close(&self.path, writer)?;
        let file_bytes = std::fs::metadata(&self.path)
            .map(|m| m.len())
            .map_err(|source| RecordError::Io {
                path: self.path.clone(),
                what: "reading the size of the finished recording",
                cause: source,
            })?;
        debug!(path = %self.path.display(), messages = self.messages, file_bytes, "recording finished");
        Ok(RecordingSummary {
            path: self.path.clone(),
            messages: self.messages,
            per_topic: std::mem::take(&mut self.per_topic),
            log_time_range_ns: self.time_range,
            file_bytes,
            payload_bytes: self.payload_bytes,
        })
    }

    fn close(path: &Path, mut writer: mcap::Writer<BufWriter<File>>) -> Result<(), RecordError> {
        writer.finish().map_err(|source| RecordError::Mcap {
            path: path.to_owned(),
            cause: source,
        })?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| RecordError::Io {
                path: path.to_owned(),
                what: "flushing the recording",
                cause: e.into_error(),
            })?;
        file.sync_all().map_err(|source| RecordError::Io {
            path: path.to_owned(),
            what: "syncing the recording to disk",
            cause: source,
        })
    }
}

impl Drop for Recorder {
    /// Finishes the file if [`Recorder::finish`] was not called (early return, unwinding
    /// panic); errors can only be logged here.
    fn drop(&mut self) {
        if let Some(writer) = self.writer.take() {
            warn!(path = %self.path.display(), "recorder dropped without finish(): finishing the file now");
            if let Err(e) = Self::close(&self.path, writer) {
                error!("{e}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recorder_and_reader_can_move_to_another_thread() {
        fn send<T: Send>() {}
        send::<Recorder>();
        send::<RecordingReader>();
        send::<RecordedMessage>();
    }

    #[test]
    fn payload_starts_with_the_encapsulation_header() {
        let dir = std::env::temp_dir().join(format!("aerofed_rec_unit_{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("unit.mcap");
        let mut rec = Recorder::create(&path).unwrap_or_else(|e| panic!("{e}"));
        let a = crate::federation::wire::Aircraft::default();
        rec.write(5, &a).unwrap_or_else(|e| panic!("{e}"));
        // The RTPS encapsulation header, then exactly what RustDDS's CDR adapter sends.
        assert_eq!(&rec.buf[..4], &CDR_LE_HEADER);
        let body = cdr_encoding::to_vec::<_, LittleEndian>(&a).unwrap_or_default();
        assert_eq!(&rec.buf[4..], &body[..]);
        let s = rec.finish().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(s.messages, 1);
        assert_eq!(s.log_time_range_ns, Some((5, 5)));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

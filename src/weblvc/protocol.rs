//! WebLVC messages (pure): what a client may send, parsed and checked with errors that
//! name the message and the field, and the JSON of what the server sends.
//!
//! One JSON object per WebSocket text frame; its string member `MessageKind` says what
//! it is. On input, attributes and parameters may sit at the top level (drafts 0.4/0.5,
//! the known browser clients) or in an `Object` / `Interaction` member (the 2022 form
//! one public server uses): such a member, when it is a JSON object, is merged into
//! the top level. On output the flat form is used.
//!
//! # Choices where the public sources are silent (see `shared/design/weblvc.md`)
//! - `ObjectName` of an aircraft is its RPR entity id written `"SITE.APP.NUM"`.
//! - `TimestampFormat` 0: the DIS absolute timestamp (time past the hour in units of
//!   3600 s / 2^31, low bit 1) of the sample's simulation time, as 8 hex digits; 1:
//!   seconds of simulation time since the gateway's epoch (the exercise's start time
//!   in `exercise --weblvc`, else the simulation time of the first sample it heard), a
//!   double; 2: milliseconds since 1970-01-01 of the simulation time (aerofed's
//!   real-time federates run on the Unix clock), an integer.
//! - `urn:ogc:def:crs:EPSG::4978` (default, also `EPSG:4978`): `Coordinates` as DIS
//!   world coordinates — `WorldLocation` [x, y, z] m ECEF, `VelocityVector` m/s and
//!   `AccelerationVector` m/s² ECEF axes, `Orientation` [psi, theta, phi] rad (DIS Euler
//!   angles ECEF -> body), `AngularVelocity` rad/s body axes, `DeadReckoningAlgorithm`
//!   (IEEE 1278.1, aerofed sends 4 = DRM_RVW).
//! - `urn:ogc:def:crs:EPSG::4326` (also `EPSG:4326`): `WorldLocation` [latitude deg,
//!   longitude deg, height above the WGS-84 ellipsoid m] (the order the known Cesium
//!   client reads), `VelocityVector` [north, east, down] m/s, `Orientation` [heading,
//!   pitch, roll] rad (local NED Euler angles), `DeadReckoningAlgorithm`.
//! - `ServerDeadReckoning`: `PositionThreshold` in metres, `MaximumRate` in Hz.

use std::fmt;

use serde::Serialize;
use serde_json::{Map, Value};

use crate::federation::wire::EntityIdentifier;

/// The version of the protocol this server answers with in `ConnectResponse`.
pub const WEBLVC_VERSION: f64 = 1.0;
/// The object type of aircraft.
pub const PHYSICAL_ENTITY: &str = "WebLVC:PhysicalEntity";
/// Largest text frame / message accepted, bytes (64 KiB).
pub const MAX_MESSAGE_BYTES: usize = 64 * 1024;

/// Message kinds a client may send.
pub const CLIENT_KINDS: [&str; 10] = [
    "Connect",
    "Configure",
    "SubscribeObject",
    "UnsubscribeObject",
    "SubscribeInteraction",
    "UnsubscribeInteraction",
    "AttributeUpdate",
    "ObjectDeleted",
    "Interaction",
    "StatusLogRequest",
];

/// Why a client's message was not understood. The display names the message and the
/// field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    /// Not JSON at all.
    #[error("message is not JSON: {0}")]
    NotJson(String),
    /// JSON, but not an object.
    #[error("message is not a JSON object (it is {0})")]
    NotAnObject(&'static str),
    /// No `MessageKind`.
    #[error("message has no MessageKind")]
    NoKind,
    /// `MessageKind` is not a string.
    #[error("MessageKind must be a string, not {0}")]
    KindNotString(&'static str),
    /// A kind this server does not know (or one only servers send).
    #[error("unknown MessageKind {0:?}")]
    UnknownKind(String),
    /// A field is missing or has the wrong type or value.
    #[error("{kind}.{field}: {problem}")]
    Field {
        /// The message kind.
        kind: String,
        /// The field.
        field: String,
        /// What is wrong.
        problem: String,
    },
}

impl ProtocolError {
    /// A field error.
    pub fn field(kind: &str, field: &str, problem: impl Into<String>) -> Self {
        Self::Field {
            kind: kind.to_owned(),
            field: field.to_owned(),
            problem: problem.into(),
        }
    }
}

/// The JSON type of a value, for error messages.
pub fn json_type(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A client's message, its kind checked, with the `Object`/`Interaction` member merged
/// into the top level.
#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    /// `MessageKind`.
    pub kind: String,
    /// Every member (including `MessageKind`).
    pub body: Map<String, Value>,
}

/// Parses one text frame.
pub fn parse_text(text: &str) -> Result<Envelope, ProtocolError> {
    let v: Value = serde_json::from_str(text).map_err(|e| ProtocolError::NotJson(e.to_string()))?;
    envelope(v)
}

/// Checks a parsed message's kind and merges a nested `Object` / `Interaction` member.
pub fn envelope(v: Value) -> Result<Envelope, ProtocolError> {
    let Value::Object(mut body) = v else {
        return Err(ProtocolError::NotAnObject(json_type(&v)));
    };
    let kind = match body.get("MessageKind") {
        None => return Err(ProtocolError::NoKind),
        Some(Value::String(s)) => s.clone(),
        Some(other) => return Err(ProtocolError::KindNotString(json_type(other))),
    };
    if !CLIENT_KINDS.contains(&kind.as_str()) {
        return Err(ProtocolError::UnknownKind(kind));
    }
    for member in ["Object", "Interaction"] {
        if matches!(body.get(member), Some(Value::Object(_)))
            && let Some(Value::Object(inner)) = body.remove(member)
        {
            for (k, v) in inner {
                body.entry(k).or_insert(v);
            }
        }
    }
    Ok(Envelope { kind, body })
}

impl Envelope {
    /// A required string member.
    pub fn string(&self, field: &str) -> Result<&str, ProtocolError> {
        match self.body.get(field) {
            Some(Value::String(s)) => Ok(s),
            None => Err(ProtocolError::field(&self.kind, field, "missing")),
            Some(v) => Err(ProtocolError::field(
                &self.kind,
                field,
                format!("must be a string, not {}", json_type(v)),
            )),
        }
    }

    /// An optional non-negative integer member.
    pub fn opt_count(&self, field: &str) -> Result<Option<usize>, ProtocolError> {
        match self.body.get(field) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Number(n)) if n.as_u64().is_some() => {
                Ok(n.as_u64().map(|v| v.min(usize::MAX as u64) as usize))
            }
            Some(v) => Err(ProtocolError::field(
                &self.kind,
                field,
                format!("must be a non-negative integer, not {v}"),
            )),
        }
    }
}

// ---------------------------------------------------------------------------
// Names

/// The `ObjectName` of an entity: `"SITE.APP.NUM"`.
pub fn object_name(id: &EntityIdentifier) -> String {
    format!("{}.{}.{}", id.site, id.application, id.entity)
}

/// Parses `"SITE.APP.NUM"` (each 0..=65535; the role checks are validation's).
pub fn parse_object_name(s: &str) -> Option<EntityIdentifier> {
    let mut it = s.split('.');
    let mut next = || it.next().and_then(|p| p.trim().parse::<u16>().ok());
    let (site, app, num) = (next()?, next()?, next()?);
    if s.split('.').count() != 3 {
        return None;
    }
    Some(EntityIdentifier::new(site, app, num))
}

// ---------------------------------------------------------------------------
// Coordinate reference systems and timestamps

/// The coordinate reference system of a client's `Coordinates`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Crs {
    /// EPSG:4978, geocentric (DIS world coordinates).
    #[default]
    Ecef,
    /// EPSG:4326, WGS-84 geodetic.
    Geodetic,
}

impl Crs {
    /// Parses an OGC URN (`urn:ogc:def:crs:EPSG::4978`), `EPSG:4978` or the OGC http
    /// form (`http://www.opengis.net/def/crs/EPSG/0/4978`).
    pub fn parse(s: &str) -> Option<Self> {
        let code = s
            .strip_prefix("urn:ogc:def:crs:EPSG::")
            .or_else(|| s.strip_prefix("urn:ogc:def:crs:EPSG:"))
            .or_else(|| s.strip_prefix("EPSG:"))
            .or_else(|| s.strip_prefix("http://www.opengis.net/def/crs/EPSG/0/"))?;
        match code {
            "4978" => Some(Self::Ecef),
            "4326" => Some(Self::Geodetic),
            _ => None,
        }
    }

    /// The URN.
    pub fn urn(self) -> &'static str {
        match self {
            Self::Ecef => "urn:ogc:def:crs:EPSG::4978",
            Self::Geodetic => "urn:ogc:def:crs:EPSG::4326",
        }
    }
}

/// `TimestampFormat` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TimestampFormat {
    /// 0: DIS timestamp as hex.
    #[default]
    DisHex,
    /// 1: seconds since the epoch of the simulation, double.
    SimulationSeconds,
    /// 2: milliseconds since 1970, integer.
    UnixMillis,
}

impl TimestampFormat {
    /// From the number in `Configure`.
    pub fn from_number(n: u64) -> Option<Self> {
        match n {
            0 => Some(Self::DisHex),
            1 => Some(Self::SimulationSeconds),
            2 => Some(Self::UnixMillis),
            _ => None,
        }
    }
}

/// A `Timestamp` value.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Timestamp {
    /// Format 0.
    Hex(String),
    /// Format 1.
    Seconds(f64),
    /// Format 2.
    Millis(i64),
}

/// The DIS absolute timestamp of `unix_ns`: time past the hour in units of
/// 3600 s / 2^31, shifted left by one, low bit 1 (absolute).
pub fn dis_timestamp(unix_ns: i64) -> u32 {
    let past_hour_ns = unix_ns.rem_euclid(3_600_000_000_000);
    let units = ((past_hour_ns as i128) << 31) / 3_600_000_000_000;
    ((units as u32) << 1) | 1
}

/// The `Timestamp` of simulation time `sim_ns` in `format`, with `epoch_ns` the
/// simulation's start (format 1).
pub fn timestamp(format: TimestampFormat, sim_ns: i64, epoch_ns: i64) -> Timestamp {
    match format {
        TimestampFormat::DisHex => Timestamp::Hex(format!("{:08X}", dis_timestamp(sim_ns))),
        TimestampFormat::SimulationSeconds => {
            Timestamp::Seconds(sim_ns.saturating_sub(epoch_ns) as f64 * 1e-9)
        }
        TimestampFormat::UnixMillis => Timestamp::Millis(sim_ns.div_euclid(1_000_000)),
    }
}

/// ISO 8601 UTC with milliseconds (`2024-01-01T00:00:00.000Z`) of `unix_ns`.
pub fn iso8601(unix_ns: i64) -> String {
    let secs = unix_ns.div_euclid(1_000_000_000);
    let ms = unix_ns.rem_euclid(1_000_000_000) / 1_000_000;
    let days = secs.div_euclid(86_400);
    let sod = secs.rem_euclid(86_400);
    // Civil date from days since 1970-01-01 (proleptic Gregorian; H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{ms:03}Z",
        sod / 3600,
        (sod / 60) % 60,
        sod % 60
    )
}

// ---------------------------------------------------------------------------
// Server messages

/// One entry of a client's status log.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatusEntry {
    /// When, ISO 8601 UTC.
    #[serde(rename = "Timestamp")]
    pub timestamp: String,
    /// Counts from 0 over the session.
    #[serde(rename = "Index")]
    pub index: u64,
    /// What happened.
    #[serde(rename = "Message")]
    pub message: String,
}

/// `ConnectResponse`.
pub fn connect_response(errors: &[StatusEntry]) -> String {
    let mut m = Map::new();
    m.insert("MessageKind".into(), "ConnectResponse".into());
    m.insert("Connected".into(), true.into());
    m.insert("WebLVCVersion".into(), WEBLVC_VERSION.into());
    if !errors.is_empty() {
        m.insert(
            "Errors".into(),
            serde_json::to_value(errors).unwrap_or(Value::Null),
        );
    }
    Value::Object(m).to_string()
}

/// `ConfigureResponse`: each key of the `Configure` with whether it was accepted.
pub fn configure_response(accepted: &[(String, bool)]) -> String {
    let mut m = Map::new();
    m.insert("MessageKind".into(), "ConfigureResponse".into());
    for (k, ok) in accepted {
        m.insert(k.clone(), (*ok).into());
    }
    Value::Object(m).to_string()
}

/// `StatusLogResponse`.
pub fn status_log_response(entries: &[StatusEntry]) -> String {
    #[derive(Serialize)]
    struct Out<'a> {
        #[serde(rename = "MessageKind")]
        kind: &'static str,
        #[serde(rename = "Status")]
        status: &'a [StatusEntry],
    }
    serde_json::to_string(&Out {
        kind: "StatusLogResponse",
        status: entries,
    })
    .unwrap_or_default()
}

/// `ObjectDeleted`.
pub fn object_deleted(name: &str, ts: Option<&Timestamp>) -> String {
    #[derive(Serialize)]
    struct Out<'a> {
        #[serde(rename = "MessageKind")]
        kind: &'static str,
        #[serde(rename = "ObjectName")]
        name: &'a str,
        #[serde(rename = "Timestamp", skip_serializing_if = "Option::is_none")]
        ts: Option<&'a Timestamp>,
    }
    serde_json::to_string(&Out {
        kind: "ObjectDeleted",
        name,
        ts,
    })
    .unwrap_or_default()
}

/// `Coordinates` of a PhysicalEntity, in the client's CRS (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Coordinates {
    /// Position.
    #[serde(rename = "WorldLocation")]
    pub world_location: [f64; 3],
    /// Velocity.
    #[serde(rename = "VelocityVector")]
    pub velocity: [f64; 3],
    /// Acceleration (ECEF only).
    #[serde(rename = "AccelerationVector", skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<[f64; 3]>,
    /// Orientation.
    #[serde(rename = "Orientation")]
    pub orientation: [f64; 3],
    /// Body rates (ECEF only).
    #[serde(rename = "AngularVelocity", skip_serializing_if = "Option::is_none")]
    pub angular_velocity: Option<[f64; 3]>,
    /// IEEE 1278.1 dead-reckoning algorithm.
    #[serde(rename = "DeadReckoningAlgorithm")]
    pub dead_reckoning_algorithm: u8,
}

/// An `AttributeUpdate` of a PhysicalEntity; `None` members are left out (a partial
/// update carries only what changed).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AttributeUpdate<'a> {
    /// Always `AttributeUpdate`.
    #[serde(rename = "MessageKind")]
    pub kind: &'static str,
    /// `"SITE.APP.NUM"`.
    #[serde(rename = "ObjectName")]
    pub object_name: &'a str,
    /// On the first update of an object.
    #[serde(rename = "ObjectType", skip_serializing_if = "Option::is_none")]
    pub object_type: Option<&'static str>,
    /// Time of validity.
    #[serde(rename = "Timestamp", skip_serializing_if = "Option::is_none")]
    pub timestamp: Option<Timestamp>,
    /// [site, application, entity].
    #[serde(rename = "EntityIdentifier", skip_serializing_if = "Option::is_none")]
    pub entity_identifier: Option<[u16; 3]>,
    /// The DIS entity type, 7 numbers.
    #[serde(rename = "EntityType", skip_serializing_if = "Option::is_none")]
    pub entity_type: Option<[u16; 7]>,
    /// Call sign.
    #[serde(rename = "Marking", skip_serializing_if = "Option::is_none")]
    pub marking: Option<&'a str>,
    /// RPR ForceIdentifier.
    #[serde(rename = "ForceIdentifier", skip_serializing_if = "Option::is_none")]
    pub force_identifier: Option<u8>,
    /// RPR DamageState.
    #[serde(rename = "DamageState", skip_serializing_if = "Option::is_none")]
    pub damage_state: Option<u32>,
    /// RPR IsFrozen.
    #[serde(rename = "IsFrozen", skip_serializing_if = "Option::is_none")]
    pub is_frozen: Option<bool>,
    /// Spatial.
    #[serde(rename = "Coordinates", skip_serializing_if = "Option::is_none")]
    pub coordinates: Option<&'a Coordinates>,
    /// Extension: true airspeed, m/s (from `/fom/flight_data`).
    #[serde(
        rename = "aerofed:TrueAirspeed",
        skip_serializing_if = "Option::is_none"
    )]
    pub true_airspeed_mps: Option<f64>,
    /// Extension: calibrated airspeed, m/s (from `/fom/flight_data`).
    #[serde(
        rename = "aerofed:CalibratedAirspeed",
        skip_serializing_if = "Option::is_none"
    )]
    pub calibrated_airspeed_mps: Option<f64>,
    /// Extension: height above mean sea level, m (from `/fom/flight_data`).
    #[serde(
        rename = "aerofed:AltitudeMsl",
        skip_serializing_if = "Option::is_none"
    )]
    pub alt_msl_m: Option<f64>,
    /// Extension: on the ground (from `/fom/flight_data`).
    #[serde(rename = "aerofed:OnGround", skip_serializing_if = "Option::is_none")]
    pub on_ground: Option<bool>,
}

impl fmt::Display for Crs {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.urn())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn envelope_checks_kind_and_merges_nested_members() {
        assert!(matches!(parse_text("{"), Err(ProtocolError::NotJson(_))));
        assert_eq!(
            parse_text("[1]"),
            Err(ProtocolError::NotAnObject("an array"))
        );
        assert_eq!(parse_text("{}"), Err(ProtocolError::NoKind));
        assert_eq!(
            parse_text(r#"{"MessageKind":2}"#),
            Err(ProtocolError::KindNotString("a number"))
        );
        assert_eq!(
            parse_text(r#"{"MessageKind":"ConnectResponse"}"#),
            Err(ProtocolError::UnknownKind("ConnectResponse".into()))
        );
        let e = parse_text(
            r#"{"MessageKind":"Interaction","Interaction":{"InteractionType":"X","A":1},"A":2}"#,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(e.kind, "Interaction");
        assert_eq!(e.string("InteractionType"), Ok("X"));
        // The top level wins where both have a member.
        assert_eq!(e.body.get("A"), Some(&Value::from(2)));
        assert!(!e.body.contains_key("Interaction"));
        let err = e.string("Missing").unwrap_err().to_string();
        assert_eq!(err, "Interaction.Missing: missing");
    }

    #[test]
    fn names_round_trip() {
        let id = EntityIdentifier::new(1, 2, 65535);
        assert_eq!(object_name(&id), "1.2.65535");
        assert_eq!(parse_object_name("1.2.65535"), Some(id));
        assert_eq!(parse_object_name("1.2"), None);
        assert_eq!(parse_object_name("1.2.3.4"), None);
        assert_eq!(parse_object_name("1.2.70000"), None);
        assert_eq!(parse_object_name("a.b.c"), None);
    }

    #[test]
    fn crs_forms() {
        assert_eq!(Crs::parse("urn:ogc:def:crs:EPSG::4978"), Some(Crs::Ecef));
        assert_eq!(Crs::parse("EPSG:4326"), Some(Crs::Geodetic));
        assert_eq!(
            Crs::parse("http://www.opengis.net/def/crs/EPSG/0/4326"),
            Some(Crs::Geodetic)
        );
        assert_eq!(Crs::parse("EPSG:3857"), None);
        assert_eq!(Crs::parse("4326"), None);
    }

    #[test]
    fn timestamps() {
        // 30 minutes past the hour: half of 2^31 units, shifted, absolute bit.
        let t = 1_700_000_000_000_000_000_i64 - 1_700_000_000_000_000_000 % 3_600_000_000_000
            + 1_800_000_000_000;
        assert_eq!(dis_timestamp(t), (1u32 << 30 << 1) | 1);
        assert_eq!(
            timestamp(TimestampFormat::DisHex, t, 0),
            Timestamp::Hex("80000001".into())
        );
        assert_eq!(
            timestamp(TimestampFormat::UnixMillis, 1_234_567_890_123_456_789, 0),
            Timestamp::Millis(1_234_567_890_123)
        );
        assert_eq!(
            timestamp(
                TimestampFormat::SimulationSeconds,
                12_500_000_000,
                2_000_000_000
            ),
            Timestamp::Seconds(10.5)
        );
        assert_eq!(iso8601(0), "1970-01-01T00:00:00.000Z");
        assert_eq!(
            iso8601(1_748_768_400_123_000_000),
            "2025-06-01T09:00:00.123Z"
        );
        assert_eq!(iso8601(951_782_400_000_000_000), "2000-02-29T00:00:00.000Z");
    }

    #[test]
    fn server_messages() {
        let v: Value = serde_json::from_str(&configure_response(&[
            ("TimestampFormat".into(), true),
            ("Bogus".into(), false),
        ]))
        .unwrap_or_default();
        assert_eq!(v["MessageKind"], "ConfigureResponse");
        assert_eq!(v["TimestampFormat"], true);
        assert_eq!(v["Bogus"], false);
        let v: Value = serde_json::from_str(&object_deleted("1.2.3", None)).unwrap_or_default();
        assert_eq!(
            v,
            serde_json::json!({"MessageKind":"ObjectDeleted","ObjectName":"1.2.3"})
        );
    }
}

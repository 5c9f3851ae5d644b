//! WebLVC interactions <-> the object model's DDS interactions (pure).
//!
//! | InteractionType | DDS topic | parameters |
//! |---|---|---|
//! | `WebLVC:StartResume` | `/fom/start_resume` | `OriginatingEntity`, `ReceivingEntity`, `RequestIdentifier`, `RealWorldTime` (ns since 1970, 0 = now), `SimulationTime` (ns) |
//! | `WebLVC:StopFreeze` | `/fom/stop_freeze` | `OriginatingEntity`, `ReceivingEntity`, `RequestIdentifier`, `RealWorldTime` (ns), `Reason`, `ReflectValues`, `RunInternalSimulationClock`, `UpdateAttributes` |
//! | `aerofed:AutopilotCommand` | `/fom/autopilot` | the IDL fields in PascalCase: `Target`, `SimTimeNs`, `SequenceNumber`, `HeadingEngaged`, `HeadingTrueRad`, `AltitudeEngaged`, `AltMslM`, `AirspeedEngaged`, `AirspeedKind`, `AirspeedMps`, `VerticalSpeedEngaged`, `VerticalSpeedMps` |
//! | `aerofed:PilotInput` | `/fom/pilot_input` | `Target`, `SimTimeNs`, `SequenceNumber`, `StickRollNorm`, `StickPitchNorm`, `PedalsNorm`, `ThrottleNorm` [4], `FlapsNorm`, `GearDown`, `BrakeLeftNorm`, `BrakeRightNorm`, `PitchTrimNorm` |
//! | `aerofed:CreateEntity` | `/fom/create_entity` | `OriginatingEntity`, `ReceivingEntity`, `RequestId`, `NewEntityId`, `EntityType` [7], `Marking`, `ForceId`, `Model`, `LatitudeDeg`, `LongitudeDeg`, `AltMslM`, `HeadingTrueRad`, `TasMps` |
//! | `aerofed:RemoveEntity` | `/fom/remove_entity` | `OriginatingEntity`, `ReceivingEntity`, `RequestId` |
//! | `aerofed:Acknowledge` | `/fom/acknowledge` | `OriginatingEntity`, `ReceivingEntity`, `RequestId`, `AcknowledgeFlag`, `ResponseFlag` |
//!
//! Units are the IDL's (the unit is in the name). An entity id is written as an object
//! name `"SITE.APP.NUM"` (as sent), or as `[site, app, num]`; an entity type as 7
//! numbers. A parameter left out takes the IDL default (0, false, empty), except
//! `OriginatingEntity`, which defaults to the gateway's simulation address, and the
//! request id, which the gateway numbers when it is left out. An unknown parameter is
//! an error (a misspelt one would otherwise be silently 0). The interaction is then
//! validated by [`crate::federation::validate::validate`], the function every DDS
//! sample goes through.

use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

use super::protocol::{json_type, object_name, parse_object_name};
use crate::federation::validate::{Validate, validate};
use crate::federation::wire::{
    Acknowledge, AutopilotCommand, CreateEntity, EntityIdentifier, PilotInput, RemoveEntity,
    StartResume, StopFreeze,
};

/// The simulation address the gateway sends client interactions from when the client
/// names none (site 65534, application 65533, entity 0: the application itself).
pub const GATEWAY_ADDRESS: EntityIdentifier = EntityIdentifier::new(65_534, 65_533, 0);

/// Interaction types this gateway maps.
pub const INTERACTION_TYPES: [&str; 7] = [
    "WebLVC:StartResume",
    "WebLVC:StopFreeze",
    "aerofed:AutopilotCommand",
    "aerofed:PilotInput",
    "aerofed:CreateEntity",
    "aerofed:RemoveEntity",
    "aerofed:Acknowledge",
];

/// One of the object model's interactions.
#[derive(Debug, Clone, PartialEq)]
pub enum FedInteraction {
    /// `/fom/start_resume`.
    StartResume(StartResume),
    /// `/fom/stop_freeze`.
    StopFreeze(StopFreeze),
    /// `/fom/autopilot`.
    Autopilot(AutopilotCommand),
    /// `/fom/pilot_input`.
    PilotInput(PilotInput),
    /// `/fom/create_entity`.
    CreateEntity(CreateEntity),
    /// `/fom/remove_entity`.
    RemoveEntity(RemoveEntity),
    /// `/fom/acknowledge`.
    Acknowledge(Acknowledge),
}

/// Why a client's interaction was not forwarded: the parameter (as the client named
/// it) and the reason.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("Interaction {interaction_type}: {parameter}: {reason}")]
pub struct InteractionError {
    /// `InteractionType`.
    pub interaction_type: String,
    /// The parameter (`HeadingTrueRad`), or `InteractionType`.
    pub parameter: String,
    /// What is wrong (for a validation failure, the validator's message, which names
    /// the IDL field).
    pub reason: String,
}

/// Parameter names that differ from the PascalCase of the IDL field, per type.
fn aliases(interaction_type: &str) -> &'static [(&'static str, &'static str)] {
    match interaction_type {
        "WebLVC:StartResume" => &[
            ("request_id", "RequestIdentifier"),
            ("real_world_time_ns", "RealWorldTime"),
            ("sim_time_ns", "SimulationTime"),
        ],
        "WebLVC:StopFreeze" => &[
            ("request_id", "RequestIdentifier"),
            ("real_world_time_ns", "RealWorldTime"),
        ],
        _ => &[],
    }
}

/// `heading_true_rad` -> `HeadingTrueRad`.
pub fn pascal_case(snake: &str) -> String {
    snake
        .split('_')
        .map(|w| {
            let mut c = w.chars();
            match c.next() {
                Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

fn param_name(interaction_type: &str, field: &str) -> String {
    aliases(interaction_type)
        .iter()
        .find(|(f, _)| *f == field)
        .map(|(_, p)| (*p).to_string())
        .unwrap_or_else(|| pascal_case(field))
}

fn is_entity_id(v: &Value) -> bool {
    matches!(v, Value::Object(m) if m.len() == 3 && m.contains_key("site") && m.contains_key("application") && m.contains_key("entity"))
}

fn is_entity_type(v: &Value) -> bool {
    matches!(v, Value::Object(m) if m.contains_key("kind") && m.contains_key("country"))
}

const ENTITY_TYPE_FIELDS: [&str; 7] = [
    "kind",
    "domain",
    "country",
    "category",
    "subcategory",
    "specific",
    "extra",
];

/// A client's entity id (`"S.A.N"`, `[s, a, n]`) in the wire's JSON shape.
fn entity_id_in(v: &Value) -> Result<Value, String> {
    let id = match v {
        Value::String(s) => parse_object_name(s)
            .ok_or_else(|| format!("{s:?} is not an entity id \"SITE.APP.NUM\" (0-65535 each)"))?,
        Value::Array(a) if a.len() == 3 => {
            let n: Vec<Option<u16>> = a
                .iter()
                .map(|x| x.as_u64().and_then(|x| u16::try_from(x).ok()))
                .collect();
            match (n[0], n[1], n[2]) {
                (Some(s), Some(ap), Some(e)) => EntityIdentifier::new(s, ap, e),
                _ => return Err(format!("{v} is not [site, app, num] with 0-65535 each")),
            }
        }
        _ => {
            return Err(format!(
                "must be an entity id \"SITE.APP.NUM\" or [site, app, num], not {}",
                json_type(v)
            ));
        }
    };
    Ok(serde_json::json!({"site": id.site, "application": id.application, "entity": id.entity}))
}

fn entity_type_in(v: &Value) -> Result<Value, String> {
    let Value::Array(a) = v else {
        return Err(format!(
            "must be an array of 7 numbers, not {}",
            json_type(v)
        ));
    };
    if a.len() != 7 || a.iter().any(|x| x.as_u64().is_none()) {
        return Err(format!("{v} is not 7 non-negative integers"));
    }
    let mut m = Map::new();
    for (k, x) in ENTITY_TYPE_FIELDS.iter().zip(a) {
        m.insert((*k).to_string(), x.clone());
    }
    Ok(Value::Object(m))
}

/// Parses a wire type from a client's parameters (see the module docs).
fn from_params<T: Serialize + DeserializeOwned + Default + Validate>(
    interaction_type: &str,
    params: &Map<String, Value>,
    defaults: &[(&str, Value)],
) -> Result<T, InteractionError> {
    let fail = |parameter: &str, reason: String| InteractionError {
        interaction_type: interaction_type.to_owned(),
        parameter: parameter.to_owned(),
        reason,
    };
    let Ok(Value::Object(mut base)) = serde_json::to_value(T::default()) else {
        return Err(fail("InteractionType", "internal: no default".into()));
    };
    for (field, v) in defaults {
        if base.contains_key(*field) {
            base.insert((*field).to_string(), v.clone());
        }
    }
    let fields: Vec<(String, String)> = base
        .keys()
        .map(|f| (param_name(interaction_type, f), f.clone()))
        .collect();
    for (name, value) in params {
        if matches!(
            name.as_str(),
            "MessageKind" | "InteractionType" | "Timestamp"
        ) {
            continue;
        }
        let Some((_, field)) = fields.iter().find(|(p, _)| p == name) else {
            let known: Vec<&str> = fields.iter().map(|(p, _)| p.as_str()).collect();
            return Err(fail(
                name,
                format!("unknown parameter (known: {})", known.join(", ")),
            ));
        };
        let shape = &base[field.as_str()];
        let converted = if is_entity_id(shape) {
            entity_id_in(value).map_err(|r| fail(name, r))?
        } else if is_entity_type(shape) {
            entity_type_in(value).map_err(|r| fail(name, r))?
        } else {
            value.clone()
        };
        // Check this one parameter's type against the IDL type, so the error names it.
        let mut probe = base.clone();
        probe.insert(field.clone(), converted.clone());
        if let Err(e) = serde_json::from_value::<T>(Value::Object(probe)) {
            return Err(fail(name, format!("{e} (given {value})")));
        }
        base.insert(field.clone(), converted);
    }
    let msg: T = serde_json::from_value(Value::Object(base))
        .map_err(|e| fail("InteractionType", e.to_string()))?;
    match validate(msg) {
        Ok(v) => Ok(v.into_inner()),
        Err(e) => {
            let top = e.field.split(['.', '[']).next().unwrap_or(e.field);
            Err(fail(&param_name(interaction_type, top), e.to_string()))
        }
    }
}

/// Parses and validates a client's `Interaction`. `request_id` is used where the
/// client gives no request id.
pub fn from_client(
    interaction_type: &str,
    params: &Map<String, Value>,
    request_id: u32,
) -> Result<FedInteraction, InteractionError> {
    let origin = serde_json::json!({
        "site": GATEWAY_ADDRESS.site,
        "application": GATEWAY_ADDRESS.application,
        "entity": GATEWAY_ADDRESS.entity,
    });
    let d = [
        ("originating_entity", origin),
        ("request_id", Value::from(request_id)),
    ];
    Ok(match interaction_type {
        "WebLVC:StartResume" => {
            FedInteraction::StartResume(from_params(interaction_type, params, &d)?)
        }
        "WebLVC:StopFreeze" => {
            FedInteraction::StopFreeze(from_params(interaction_type, params, &d)?)
        }
        "aerofed:AutopilotCommand" => {
            FedInteraction::Autopilot(from_params(interaction_type, params, &d)?)
        }
        "aerofed:PilotInput" => {
            FedInteraction::PilotInput(from_params(interaction_type, params, &d)?)
        }
        "aerofed:CreateEntity" => {
            FedInteraction::CreateEntity(from_params(interaction_type, params, &d)?)
        }
        "aerofed:RemoveEntity" => {
            FedInteraction::RemoveEntity(from_params(interaction_type, params, &d)?)
        }
        "aerofed:Acknowledge" => {
            FedInteraction::Acknowledge(from_params(interaction_type, params, &d)?)
        }
        other => {
            return Err(InteractionError {
                interaction_type: other.to_owned(),
                parameter: "InteractionType".into(),
                reason: format!(
                    "not an interaction this gateway maps (it maps {})",
                    INTERACTION_TYPES.join(", ")
                ),
            });
        }
    })
}

fn to_params<T: Serialize>(interaction_type: &str, msg: &T) -> Map<String, Value> {
    let mut out = Map::new();
    let Ok(Value::Object(m)) = serde_json::to_value(msg) else {
        return out;
    };
    for (field, v) in m {
        let v = if is_entity_id(&v) {
            let n = |k: &str| {
                v[k].as_u64()
                    .and_then(|x| u16::try_from(x).ok())
                    .unwrap_or(0)
            };
            Value::from(object_name(&EntityIdentifier::new(
                n("site"),
                n("application"),
                n("entity"),
            )))
        } else if is_entity_type(&v) {
            Value::Array(ENTITY_TYPE_FIELDS.iter().map(|k| v[*k].clone()).collect())
        } else {
            v
        };
        out.insert(param_name(interaction_type, &field), v);
    }
    out
}

impl FedInteraction {
    /// The WebLVC `InteractionType`.
    pub fn interaction_type(&self) -> &'static str {
        match self {
            Self::StartResume(_) => "WebLVC:StartResume",
            Self::StopFreeze(_) => "WebLVC:StopFreeze",
            Self::Autopilot(_) => "aerofed:AutopilotCommand",
            Self::PilotInput(_) => "aerofed:PilotInput",
            Self::CreateEntity(_) => "aerofed:CreateEntity",
            Self::RemoveEntity(_) => "aerofed:RemoveEntity",
            Self::Acknowledge(_) => "aerofed:Acknowledge",
        }
    }

    /// Its simulation time, where the type carries one.
    pub fn sim_time_ns(&self) -> Option<i64> {
        match self {
            Self::Autopilot(c) if c.sim_time_ns > 0 => Some(c.sim_time_ns),
            Self::PilotInput(p) if p.sim_time_ns > 0 => Some(p.sim_time_ns),
            Self::StartResume(s) if s.sim_time_ns > 0 => Some(s.sim_time_ns),
            _ => None,
        }
    }

    /// The parameters as a client reads them (the inverse of [`from_client`]).
    pub fn to_params(&self) -> Map<String, Value> {
        let t = self.interaction_type();
        match self {
            Self::StartResume(m) => to_params(t, m),
            Self::StopFreeze(m) => to_params(t, m),
            Self::Autopilot(m) => to_params(t, m),
            Self::PilotInput(m) => to_params(t, m),
            Self::CreateEntity(m) => to_params(t, m),
            Self::RemoveEntity(m) => to_params(t, m),
            Self::Acknowledge(m) => to_params(t, m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn params(v: Value) -> Map<String, Value> {
        match v {
            Value::Object(m) => m,
            _ => Map::new(),
        }
    }

    #[test]
    fn autopilot_from_client_and_back() {
        let p = params(
            json!({"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand",
            "Target":"1.2.3","HeadingEngaged":true,"HeadingTrueRad":1.5,"AltitudeEngaged":true,
            "AltMslM":1500.0,"AirspeedEngaged":true,"AirspeedMps":70.0,"SequenceNumber":7}),
        );
        let i = from_client("aerofed:AutopilotCommand", &p, 1).unwrap_or_else(|e| panic!("{e}"));
        let FedInteraction::Autopilot(c) = &i else {
            panic!("{i:?}")
        };
        assert_eq!(c.target, EntityIdentifier::new(1, 2, 3));
        assert!(c.heading_engaged && c.altitude_engaged && c.airspeed_engaged);
        assert_eq!(
            (c.heading_true_rad, c.alt_msl_m, c.airspeed_mps),
            (1.5, 1500.0, 70.0)
        );
        assert_eq!(c.sequence_number, 7);
        let back = i.to_params();
        assert_eq!(back["Target"], "1.2.3");
        assert_eq!(back["HeadingTrueRad"], 1.5);
        assert_eq!(back["AltMslM"], 1500.0);
        let again =
            from_client("aerofed:AutopilotCommand", &back, 1).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(again, i);
    }

    #[test]
    fn siman_names_defaults_and_entity_forms() {
        let p = params(json!({"ReceivingEntity":[1,2,65535],"Reason":6,"RequestIdentifier":42}));
        let i = from_client("WebLVC:StopFreeze", &p, 9).unwrap_or_else(|e| panic!("{e}"));
        let FedInteraction::StopFreeze(s) = &i else {
            panic!("{i:?}")
        };
        assert_eq!(s.receiving_entity, EntityIdentifier::new(1, 2, 65535));
        assert_eq!(s.originating_entity, GATEWAY_ADDRESS);
        assert_eq!((s.request_id, s.reason), (42, 6));
        let back = i.to_params();
        assert_eq!(back["RequestIdentifier"], 42);
        assert_eq!(back["OriginatingEntity"], "65534.65533.0");
        // The gateway numbers a request without an id.
        let p = params(json!({"ReceivingEntity":"1.2.3"}));
        let FedInteraction::StartResume(s) =
            from_client("WebLVC:StartResume", &p, 9).unwrap_or_else(|e| panic!("{e}"))
        else {
            panic!()
        };
        assert_eq!(s.request_id, 9);
        let p = params(json!({"NewEntityId":"1.2.9","EntityType":[1,2,225,1,3,0,0],
            "ReceivingEntity":"1.2.65535","Marking":"NEW1","Model":"p68b","LatitudeDeg":52.0,
            "LongitudeDeg":10.0,"AltMslM":1000.0,"TasMps":60.0,"ForceId":1}));
        let FedInteraction::CreateEntity(c) =
            from_client("aerofed:CreateEntity", &p, 1).unwrap_or_else(|e| panic!("{e}"))
        else {
            panic!()
        };
        assert_eq!(c.entity_type.country, 225);
        assert_eq!(c.marking.as_str(), "NEW1");
    }

    #[test]
    fn errors_name_the_parameter() {
        let cases = [
            (
                json!({"Target":"1.2.3","HeadingEngaged":true,"HeadingTrueRad":7.0}),
                "HeadingTrueRad",
                "outside",
            ),
            (
                json!({"Target":"1.2.3","HeadingTrueRad":"north"}),
                "HeadingTrueRad",
                "invalid type",
            ),
            (json!({"Target":"1.2"}), "Target", "not an entity id"),
            (json!({"Target":"0.2.3"}), "Target", "0 (none)"),
            (
                json!({"Target":"1.2.3","Heading":1.0}),
                "Heading",
                "unknown parameter",
            ),
            (
                json!({"Target":"1.2.3","AirspeedKind":5}),
                "AirspeedKind",
                "not a defined value",
            ),
            (
                json!({"Target":"1.2.3","SequenceNumber":-1}),
                "SequenceNumber",
                "invalid value",
            ),
        ];
        for (p, param, reason) in cases {
            let e = from_client("aerofed:AutopilotCommand", &params(p.clone()), 1).unwrap_err();
            assert_eq!(e.parameter, param, "{p}: {e}");
            assert!(e.reason.contains(reason), "{p}: {e}");
        }
        let e = from_client("WebLVC:WeaponFire", &Map::new(), 1).unwrap_err();
        assert_eq!(e.parameter, "InteractionType");
        let e = from_client(
            "aerofed:PilotInput",
            &params(json!({"Target":"1.2.3","ThrottleNorm":[0.5,0.5,2.0,0.0]})),
            1,
        )
        .unwrap_err();
        assert_eq!(e.parameter, "ThrottleNorm");
        assert!(e.reason.contains("throttle_norm[2]"), "{e}");
        let e = from_client(
            "aerofed:CreateEntity",
            &params(json!({"Marking":"WAY-TOO-LONG-MARKING"})),
            1,
        )
        .unwrap_err();
        assert_eq!(e.parameter, "Marking");
    }
}

//! The gateway core (pure: no socket, no clock — times come in as Unix ns).
//!
//! It holds the federation's aircraft (the latest `/fom/aircraft` record of each, with
//! airspeeds from `/fom/flight_data`), ends an entity on dispose or after 12 s of
//! silence (object model), and for each client keeps its session: `Connect` first,
//! settings from `Configure`, subscriptions, status log, and a **bounded queue**:
//!
//! - object updates are **coalesced**: the queue keeps at most one pending entry per
//!   object (its latest state, or its deletion), so however long a client stalls, its
//!   queue never holds more than one entry per object; the DDS side never waits for a
//!   client;
//! - other messages (responses, interactions) go into a FIFO of at most
//!   [`GatewayConfig::max_control_queue`] entries; a client that lets it fill is closed
//!   ("too slow") and its queue freed.
//!
//! What a client receives is decided when a state arrives ([`Gateway::update_aircraft`]):
//! subscribed object type and filter, `WorldBounds`, `ObjectBounds`, and with
//! `ServerDeadReckoning` the threshold on the error of the client's own extrapolation
//! (DRM of the last state it was given) and the maximum rate; an object that leaves
//! what the client asked for is sent as `ObjectDeleted`. What goes on the wire is made
//! when the client's task takes its queue ([`Gateway::drain`] then [`Renderer`]):
//! the first update of an object is complete, later ones carry only the attributes that
//! changed since the last one sent, in the client's coordinate system and timestamp
//! format.

use std::collections::{HashMap, VecDeque};
use std::sync::{Arc, Mutex, OnceLock};

use serde::Serialize;
use serde_json::{Map, Value};
use tokio::sync::Notify;

use super::filter::{Filter, WorldBounds, has_filter_members};
use super::interaction::{FedInteraction, INTERACTION_TYPES, from_client};
use super::protocol::{
    AttributeUpdate, Coordinates, Crs, Envelope, PHYSICAL_ENTITY, ProtocolError, StatusEntry,
    Timestamp, TimestampFormat, configure_response, connect_response, iso8601, object_deleted,
    object_name, parse_object_name, parse_text, status_log_response, timestamp,
};
use crate::earth::{EarthModel, Geodetic, c_ecef_to_ned};
use crate::federation::dead_reckoning::extrapolate_record;
use crate::federation::mapping::local_euler_from_dis;
use crate::federation::validate::validate;
use crate::federation::wire::{
    Aircraft, ENTITY_TIMEOUT_S, EntityIdentifier, FlightData, HEARTBEAT_PERIOD_S,
};

/// A client of the gateway.
pub type ClientId = u64;

/// The gateway shared between the DDS side (or the exercise) and the client tasks.
pub type SharedGateway = Arc<Mutex<Gateway>>;

/// Locks the shared gateway (a panicked holder leaves consistent data: every method
/// completes its changes before it can panic, and none is expected to).
pub fn lock(g: &SharedGateway) -> std::sync::MutexGuard<'_, Gateway> {
    g.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Limits and settings of a gateway.
#[derive(Debug, Clone, PartialEq)]
pub struct GatewayConfig {
    /// Most clients at once (`--max-clients`).
    pub max_clients: usize,
    /// Most subscriptions (object and interaction) per client.
    pub max_subscriptions: usize,
    /// Most non-object messages queued for a client before it is closed as too slow.
    pub max_control_queue: usize,
    /// Entries kept in a client's status log.
    pub status_log_len: usize,
    /// Most objects the gateway tracks.
    pub max_objects: usize,
    /// Most client interactions waiting to be published.
    pub max_outbox: usize,
    /// Epoch of `TimestampFormat` 1 (simulation time, ns); `None`: the first sample's.
    pub sim_epoch_ns: Option<i64>,
}

impl Default for GatewayConfig {
    fn default() -> Self {
        Self {
            max_clients: 32,
            max_subscriptions: 64,
            max_control_queue: 1024,
            status_log_len: 256,
            max_objects: 10_000,
            max_outbox: 1024,
            sim_epoch_ns: None,
        }
    }
}

/// Airspeeds and the like from `/fom/flight_data`, sent as `aerofed:*` attributes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightExtras {
    /// True airspeed, m/s.
    pub tas_mps: f64,
    /// Calibrated airspeed, m/s.
    pub cas_mps: f64,
    /// Height above mean sea level, m.
    pub alt_msl_m: f64,
    /// Weight on wheels.
    pub on_ground: bool,
}

/// One state of an object, shared by every client queue it is in.
#[derive(Debug)]
pub struct ObjectSnapshot {
    /// The (validated) record.
    pub record: Aircraft,
    /// From `/fom/flight_data`, when heard.
    pub extras: Option<FlightExtras>,
    /// When the gateway received it (Unix ns, the gateway's clock).
    pub received_ns: i64,
    name: String,
    attrs: OnceLock<Map<String, Value>>,
    geodetic: OnceLock<Geodetic>,
}

impl ObjectSnapshot {
    fn new(record: Aircraft, extras: Option<FlightExtras>, received_ns: i64) -> Self {
        Self {
            name: object_name(&record.entity_id),
            record,
            extras,
            received_ns,
            attrs: OnceLock::new(),
            geodetic: OnceLock::new(),
        }
    }

    /// `ObjectName`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Its geodetic position (WGS-84).
    pub fn geodetic(&self) -> Geodetic {
        *self.geodetic.get_or_init(|| {
            let p = &self.record.world_location_ecef_m;
            EarthModel::wgs84().ecef_to_geodetic(&nalgebra::Vector3::new(p.x, p.y, p.z))
        })
    }

    /// Its complete attributes (ECEF), as filters see them.
    pub fn attributes(&self) -> &Map<String, Value> {
        self.attrs.get_or_init(|| {
            let coords = coordinates(&self.record, Crs::Ecef);
            let u = full_update(self, &coords, None);
            match serde_json::to_value(&u) {
                Ok(Value::Object(m)) => m,
                _ => Map::new(),
            }
        })
    }
}

/// The `Coordinates` of a record in `crs`.
pub fn coordinates(r: &Aircraft, crs: Crs) -> Coordinates {
    let p = &r.world_location_ecef_m;
    let v = &r.velocity_ecef_mps;
    let o = &r.orientation;
    match crs {
        Crs::Ecef => {
            let a = &r.acceleration_ecef_mps2;
            let w = &r.angular_velocity_body_radps;
            Coordinates {
                world_location: [p.x, p.y, p.z],
                velocity: [f64::from(v.x), f64::from(v.y), f64::from(v.z)],
                acceleration: Some([f64::from(a.x), f64::from(a.y), f64::from(a.z)]),
                orientation: [
                    f64::from(o.psi_rad),
                    f64::from(o.theta_rad),
                    f64::from(o.phi_rad),
                ],
                angular_velocity: Some([f64::from(w.x), f64::from(w.y), f64::from(w.z)]),
                dead_reckoning_algorithm: r.dead_reckoning_algorithm,
            }
        }
        Crs::Geodetic => {
            let g = EarthModel::wgs84().ecef_to_geodetic(&nalgebra::Vector3::new(p.x, p.y, p.z));
            let v_ned = c_ecef_to_ned(g.lat_rad, g.lon_rad)
                * nalgebra::Vector3::new(f64::from(v.x), f64::from(v.y), f64::from(v.z));
            let e = local_euler_from_dis(g.lat_rad, g.lon_rad, o);
            Coordinates {
                world_location: [g.lat_rad.to_degrees(), g.lon_rad.to_degrees(), g.alt_m],
                velocity: [v_ned.x, v_ned.y, v_ned.z],
                acceleration: None,
                orientation: [e.psi_rad, e.theta_rad, e.phi_rad],
                angular_velocity: None,
                dead_reckoning_algorithm: r.dead_reckoning_algorithm,
            }
        }
    }
}

fn entity_type_array(r: &Aircraft) -> [u16; 7] {
    let t = &r.entity_type;
    [
        u16::from(t.kind),
        u16::from(t.domain),
        t.country,
        u16::from(t.category),
        u16::from(t.subcategory),
        u16::from(t.specific),
        u16::from(t.extra),
    ]
}

fn full_update<'a>(
    s: &'a ObjectSnapshot,
    coords: &'a Coordinates,
    ts: Option<Timestamp>,
) -> AttributeUpdate<'a> {
    let r = &s.record;
    AttributeUpdate {
        kind: "AttributeUpdate",
        object_name: &s.name,
        object_type: Some(PHYSICAL_ENTITY),
        timestamp: ts,
        entity_identifier: Some([
            r.entity_id.site,
            r.entity_id.application,
            r.entity_id.entity,
        ]),
        entity_type: Some(entity_type_array(r)),
        marking: Some(r.marking.as_str()),
        force_identifier: Some(r.force_id),
        damage_state: Some(r.damage_state),
        is_frozen: Some(r.is_frozen),
        coordinates: Some(coords),
        true_airspeed_mps: s.extras.map(|e| e.tas_mps),
        calibrated_airspeed_mps: s.extras.map(|e| e.cas_mps),
        alt_msl_m: s.extras.map(|e| e.alt_msl_m),
        on_ground: s.extras.map(|e| e.on_ground),
    }
}

/// `ServerDeadReckoning` of a client.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServerDr {
    /// Send when the client's extrapolation is off by more than this, m.
    pub position_threshold_m: f64,
    /// At least this long between two updates of an object, ns (from `MaximumRate`).
    pub min_interval_ns: i64,
}

/// A client's settings.
#[derive(Debug, Clone, Default)]
pub struct ClientSettings {
    /// `CoordinateReferenceSystem`.
    pub crs: Crs,
    /// `TimestampFormat`.
    pub timestamp_format: TimestampFormat,
    /// `ServerDeadReckoning`, when enabled.
    pub server_dr: Option<ServerDr>,
    /// `WorldBounds`.
    pub world_bounds: Option<WorldBounds>,
    /// `ObjectBounds`: (ObjectName, Range m).
    pub object_bounds: Option<(String, f64)>,
}

#[derive(Debug, Clone)]
struct Subscription {
    kind: String,
    filter: Filter,
}

/// What a client has been given of an object (server dead reckoning's reference).
#[derive(Debug, Clone)]
struct Given {
    last: Arc<ObjectSnapshot>,
    at_ns: i64,
    /// Due but held back by `MaximumRate`.
    held: bool,
}

/// A pending object entry of a client's queue.
#[derive(Debug, Clone)]
pub enum Pending {
    /// Its latest state.
    Update(Arc<ObjectSnapshot>),
    /// It is gone (or left the client's filter or bounds).
    Deleted,
}

/// Counters of one client.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct ClientCounters {
    /// Object updates queued.
    pub updates_queued: u64,
    /// Object updates replaced in the queue by a later state before they were sent.
    pub updates_coalesced: u64,
    /// Deletions queued.
    pub deletions_queued: u64,
    /// Updates left out by server dead reckoning.
    pub updates_held_by_dr: u64,
    /// Interactions forwarded to DDS.
    pub interactions_forwarded: u64,
    /// Interactions rejected (status log).
    pub interactions_rejected: u64,
    /// Messages that were not understood (status log).
    pub bad_messages: u64,
}

struct Client {
    connected: bool,
    name: String,
    settings: ClientSettings,
    object_subs: Vec<Subscription>,
    interaction_subs: Vec<Subscription>,
    given: HashMap<EntityIdentifier, Given>,
    control: VecDeque<String>,
    pending: HashMap<EntityIdentifier, Pending>,
    status: VecDeque<StatusEntry>,
    status_next: u64,
    notify: Arc<Notify>,
    close: Option<String>,
    counters: ClientCounters,
}

/// Why a client was not taken.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refused {
    /// `--max-clients` reached.
    #[error("the gateway has its maximum of {0} clients")]
    Full(usize),
}

/// What the client's task does after a message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Outcome {
    /// Go on.
    Continue,
    /// Close the connection with this reason.
    Close(String),
}

/// What a client's task takes from its queue.
#[derive(Debug, Default)]
pub struct Batch {
    /// Texts to send first, in order.
    pub control: Vec<String>,
    /// Object entries (coalesced).
    pub objects: Vec<(EntityIdentifier, Pending)>,
    /// The client's coordinate system and timestamp format now.
    pub crs: Crs,
    /// Timestamp format.
    pub timestamp_format: TimestampFormat,
    /// Epoch of timestamp format 1.
    pub epoch_ns: i64,
    /// Close after sending, with this reason.
    pub close: Option<String>,
}

/// Counters of the gateway.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct GatewayCounters {
    /// Aircraft records received.
    pub aircraft_received: u64,
    /// Aircraft records rejected by validation.
    pub aircraft_invalid: u64,
    /// Objects dropped because `max_objects` were tracked.
    pub objects_refused: u64,
    /// Objects ended by dispose.
    pub objects_disposed: u64,
    /// Objects ended by the 12 s timeout.
    pub objects_timed_out: u64,
    /// Clients accepted.
    pub clients_accepted: u64,
    /// Clients refused (limit).
    pub clients_refused: u64,
    /// Clients closed as too slow.
    pub clients_closed_slow: u64,
    /// Client interactions queued for DDS.
    pub interactions_from_clients: u64,
    /// Federation interactions delivered to clients (per client).
    pub interactions_to_clients: u64,
}

/// The gateway core (see the module docs).
pub struct Gateway {
    config: GatewayConfig,
    objects: HashMap<EntityIdentifier, Arc<ObjectSnapshot>>,
    extras: HashMap<EntityIdentifier, FlightExtras>,
    clients: HashMap<ClientId, Client>,
    next_client: ClientId,
    outbox: VecDeque<(ClientId, FedInteraction)>,
    next_request: u32,
    epoch_ns: Option<i64>,
    overlay: Value,
    counters: GatewayCounters,
}

/// How long an object lives without a sample, ns (object model: 12 s).
pub const TIMEOUT_NS: i64 = (ENTITY_TIMEOUT_S * 1e9) as i64;
const HEARTBEAT_NS: i64 = (HEARTBEAT_PERIOD_S * 1e9) as i64;

impl Gateway {
    /// An empty gateway.
    pub fn new(config: GatewayConfig) -> Self {
        Self {
            epoch_ns: config.sim_epoch_ns,
            config,
            objects: HashMap::new(),
            extras: HashMap::new(),
            clients: HashMap::new(),
            next_client: 1,
            outbox: VecDeque::new(),
            next_request: 1,
            overlay: Value::Object(Map::new()),
            counters: GatewayCounters::default(),
        }
    }

    /// An empty gateway, shared.
    pub fn shared(config: GatewayConfig) -> SharedGateway {
        Arc::new(Mutex::new(Self::new(config)))
    }

    /// The configuration.
    pub fn config(&self) -> &GatewayConfig {
        &self.config
    }

    /// Counters.
    pub fn counters(&self) -> GatewayCounters {
        self.counters
    }

    /// A client's counters.
    pub fn client_counters(&self, id: ClientId) -> Option<ClientCounters> {
        self.clients.get(&id).map(|c| c.counters)
    }

    /// Every client's counters.
    pub fn all_client_counters(&self) -> Vec<(ClientId, ClientCounters)> {
        self.clients
            .iter()
            .map(|(id, c)| (*id, c.counters))
            .collect()
    }

    /// The longest object queue of any client (at most one entry per object).
    pub fn max_pending(&self) -> usize {
        self.clients
            .values()
            .map(|c| c.pending.len())
            .max()
            .unwrap_or(0)
    }

    /// Clients connected to the socket (whether or not they sent `Connect`).
    pub fn client_count(&self) -> usize {
        self.clients.len()
    }

    /// Objects known.
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// The latest state of an object.
    pub fn object(&self, id: &EntityIdentifier) -> Option<&Arc<ObjectSnapshot>> {
        self.objects.get(id)
    }

    /// What the live view draws besides the aircraft (routes, holds): any JSON.
    pub fn set_overlay(&mut self, overlay: Value) {
        self.overlay = overlay;
    }

    /// See [`Self::set_overlay`].
    pub fn overlay(&self) -> &Value {
        &self.overlay
    }

    // -----------------------------------------------------------------------
    // Clients

    /// A new connection (before its `Connect`).
    pub fn add_client(&mut self) -> Result<(ClientId, Arc<Notify>), Refused> {
        if self.clients.len() >= self.config.max_clients {
            self.counters.clients_refused += 1;
            return Err(Refused::Full(self.config.max_clients));
        }
        let id = self.next_client;
        self.next_client += 1;
        let notify = Arc::new(Notify::new());
        self.clients.insert(
            id,
            Client {
                connected: false,
                name: String::new(),
                settings: ClientSettings::default(),
                object_subs: Vec::new(),
                interaction_subs: Vec::new(),
                given: HashMap::new(),
                control: VecDeque::new(),
                pending: HashMap::new(),
                status: VecDeque::new(),
                status_next: 0,
                notify: notify.clone(),
                close: None,
                counters: ClientCounters::default(),
            },
        );
        self.counters.clients_accepted += 1;
        Ok((id, notify))
    }

    /// The connection ended.
    pub fn remove_client(&mut self, id: ClientId) {
        self.clients.remove(&id);
    }

    /// The client's name from its `Connect`.
    pub fn client_name(&self, id: ClientId) -> Option<&str> {
        self.clients.get(&id).map(|c| c.name.as_str())
    }

    /// Takes what is queued for a client; `None` for an unknown client.
    pub fn drain(&mut self, id: ClientId) -> Option<Batch> {
        let epoch = self.epoch_ns.unwrap_or(0);
        let c = self.clients.get_mut(&id)?;
        Some(Batch {
            control: c.control.drain(..).collect(),
            objects: c.pending.drain().collect(),
            crs: c.settings.crs,
            timestamp_format: c.settings.timestamp_format,
            epoch_ns: epoch,
            close: c.close.clone(),
        })
    }

    /// The client's status log (oldest first).
    pub fn status_log(&self, id: ClientId) -> Vec<StatusEntry> {
        self.clients
            .get(&id)
            .map(|c| c.status.iter().cloned().collect())
            .unwrap_or_default()
    }

    fn log(&mut self, id: ClientId, now_ns: i64, message: String) {
        let max = self.config.status_log_len;
        if let Some(c) = self.clients.get_mut(&id) {
            tracing::debug!(client = id, name = %c.name, "status: {message}");
            c.status.push_back(StatusEntry {
                timestamp: iso8601(now_ns),
                index: c.status_next,
                message,
            });
            c.status_next += 1;
            while c.status.len() > max {
                c.status.pop_front();
            }
        }
    }

    fn push_control(&mut self, id: ClientId, text: String) {
        let max = self.config.max_control_queue;
        let Some(c) = self.clients.get_mut(&id) else {
            return;
        };
        if c.close.is_some() {
            return;
        }
        if c.control.len() >= max {
            c.control.clear();
            c.pending.clear();
            c.close = Some(format!(
                "client too slow: more than {max} messages waited to be sent"
            ));
            self.counters.clients_closed_slow += 1;
        } else {
            c.control.push_back(text);
        }
        c.notify.notify_one();
    }

    /// A text frame from a client.
    pub fn handle_text(&mut self, id: ClientId, text: &str, now_ns: i64) -> Outcome {
        let connected = match self.clients.get(&id) {
            Some(c) => c.connected,
            None => return Outcome::Close("unknown client".into()),
        };
        if text.trim() == "heartbeat" {
            return Outcome::Continue;
        }
        let env = parse_text(text);
        if !connected {
            return match env {
                Ok(e) if e.kind == "Connect" => {
                    self.connect(id, e, now_ns);
                    Outcome::Continue
                }
                Ok(e) => {
                    Outcome::Close(format!("the first message must be Connect, not {}", e.kind))
                }
                Err(e) => Outcome::Close(format!("the first message must be Connect: {e}")),
            };
        }
        match env {
            Ok(e) => self.handle(id, e, now_ns),
            Err(e) => self.bad(id, now_ns, e),
        }
        Outcome::Continue
    }

    fn bad(&mut self, id: ClientId, now_ns: i64, e: ProtocolError) {
        if let Some(c) = self.clients.get_mut(&id) {
            c.counters.bad_messages += 1;
        }
        self.log(id, now_ns, e.to_string());
    }

    fn connect(&mut self, id: ClientId, e: Envelope, now_ns: i64) {
        let mut errors = Vec::new();
        let name = match e.body.get("ClientName") {
            Some(Value::String(s)) => s.clone(),
            None => String::new(),
            Some(v) => {
                errors.push(format!("Connect.ClientName: must be a string, not {v}"));
                String::new()
            }
        };
        if let Some(v) = e.body.get("WebLVCVersion")
            && !v.is_number()
        {
            errors.push(format!("Connect.WebLVCVersion: must be a number, not {v}"));
        }
        let messages = match e.body.get("Messages") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Array(a)) => a.clone(),
            Some(v) => {
                errors.push(format!("Connect.Messages: must be an array, not {v}"));
                Vec::new()
            }
        };
        if let Some(c) = self.clients.get_mut(&id) {
            c.connected = true;
            c.name = name.clone();
        }
        for m in &errors {
            self.log(id, now_ns, m.clone());
        }
        let entries: Vec<StatusEntry> = self
            .clients
            .get(&id)
            .map(|c| c.status.iter().cloned().collect())
            .unwrap_or_default();
        self.push_control(id, connect_response(&entries));
        tracing::info!(client = id, name = %name, "WebLVC client connected");
        for (i, m) in messages.into_iter().enumerate() {
            match super::protocol::envelope(m) {
                Ok(env) if env.kind == "Connect" => self.log(
                    id,
                    now_ns,
                    format!("Connect.Messages[{i}]: a Connect inside Connect"),
                ),
                Ok(env) => self.handle(id, env, now_ns),
                Err(err) => self.log(id, now_ns, format!("Connect.Messages[{i}]: {err}")),
            }
        }
    }

    fn handle(&mut self, id: ClientId, e: Envelope, now_ns: i64) {
        match e.kind.as_str() {
            "Connect" => self.log(id, now_ns, "Connect: already connected".into()),
            "Configure" => self.configure(id, &e, now_ns),
            "SubscribeObject" | "SubscribeInteraction" => self.subscribe(id, &e, now_ns),
            "UnsubscribeObject" | "UnsubscribeInteraction" => self.unsubscribe(id, &e, now_ns),
            "AttributeUpdate" | "ObjectDeleted" => {
                let err = ProtocolError::field(
                    &e.kind,
                    "ObjectName",
                    "this gateway does not take objects from clients (nothing was sent to the federation)",
                );
                self.bad(id, now_ns, err);
            }
            "Interaction" => self.client_interaction(id, &e, now_ns),
            "StatusLogRequest" => self.status_request(id, &e, now_ns),
            _ => {}
        }
    }

    fn configure(&mut self, id: ClientId, e: &Envelope, now_ns: i64) {
        let Some(c) = self.clients.get(&id) else {
            return;
        };
        let mut s = c.settings.clone();
        let mut accepted = Vec::new();
        let mut problems = Vec::new();
        let mut membership_changed = false;
        for (key, v) in &e.body {
            if key == "MessageKind" {
                continue;
            }
            let r: Result<(), String> = match key.as_str() {
                "TimestampFormat" => match v.as_u64().and_then(TimestampFormat::from_number) {
                    Some(f) => {
                        s.timestamp_format = f;
                        Ok(())
                    }
                    None => Err(format!("{v}: must be 0, 1 or 2")),
                },
                "CoordinateReferenceSystem" => match v.as_str().and_then(Crs::parse) {
                    Some(crs) => {
                        s.crs = crs;
                        Ok(())
                    }
                    None => Err(format!(
                        "{v}: must be urn:ogc:def:crs:EPSG::4978 (ECEF) or urn:ogc:def:crs:EPSG::4326 (WGS-84)"
                    )),
                },
                "ServerDeadReckoning" => parse_server_dr(v).map(|dr| {
                    s.server_dr = dr;
                }),
                "WorldBounds" => {
                    membership_changed = true;
                    if v.is_null() {
                        s.world_bounds = None;
                        Ok(())
                    } else {
                        WorldBounds::from_geojson(v)
                            .map(|b| s.world_bounds = Some(b))
                            .map_err(|e| e.to_string())
                    }
                }
                "ObjectBounds" => {
                    membership_changed = true;
                    parse_object_bounds(v).map(|b| s.object_bounds = b)
                }
                _ => Err("not a setting this gateway knows".into()),
            };
            match r {
                Ok(()) => accepted.push((key.clone(), true)),
                Err(why) => {
                    accepted.push((key.clone(), false));
                    problems.push(format!("Configure.{key}: {why}"));
                }
            }
        }
        let dr_changed = self
            .clients
            .get(&id)
            .is_some_and(|c| c.settings.server_dr != s.server_dr);
        if let Some(c) = self.clients.get_mut(&id) {
            c.settings = s;
            if dr_changed {
                for g in c.given.values_mut() {
                    g.held = false;
                }
            }
        }
        for p in problems {
            if let Some(c) = self.clients.get_mut(&id) {
                c.counters.bad_messages += 1;
            }
            self.log(id, now_ns, p);
        }
        self.push_control(id, configure_response(&accepted));
        if membership_changed {
            self.refresh(id, now_ns);
        }
    }

    fn subscribe(&mut self, id: ClientId, e: &Envelope, now_ns: i64) {
        let object = e.kind == "SubscribeObject";
        let key = if object {
            "ObjectType"
        } else {
            "InteractionType"
        };
        let kind = match e.string(key) {
            Ok(k) => k.to_owned(),
            Err(err) => return self.bad(id, now_ns, err),
        };
        let filter = match Filter::from_subscription(&e.body) {
            Ok(f) => f,
            Err(err) => {
                return self.bad(
                    id,
                    now_ns,
                    ProtocolError::field(&e.kind, &err.path, err.problem),
                );
            }
        };
        let max = self.config.max_subscriptions;
        let Some(c) = self.clients.get_mut(&id) else {
            return;
        };
        if c.object_subs.len() + c.interaction_subs.len() >= max {
            let err = ProtocolError::field(
                &e.kind,
                key,
                format!("{kind}: more than {max} subscriptions; unsubscribe first"),
            );
            return self.bad(id, now_ns, err);
        }
        let sub = Subscription {
            kind: kind.clone(),
            filter,
        };
        if object {
            c.object_subs.push(sub);
            if kind != PHYSICAL_ENTITY {
                self.log(
                    id,
                    now_ns,
                    format!("SubscribeObject: this gateway has no objects of type {kind:?} (it has {PHYSICAL_ENTITY})"),
                );
            }
            self.refresh(id, now_ns);
        } else {
            c.interaction_subs.push(sub);
            if !INTERACTION_TYPES.contains(&kind.as_str()) {
                self.log(
                    id,
                    now_ns,
                    format!(
                        "SubscribeInteraction: this gateway has no interactions of type {kind:?} (it has {})",
                        INTERACTION_TYPES.join(", ")
                    ),
                );
            }
        }
    }

    fn unsubscribe(&mut self, id: ClientId, e: &Envelope, now_ns: i64) {
        let object = e.kind == "UnsubscribeObject";
        let key = if object {
            "ObjectType"
        } else {
            "InteractionType"
        };
        let kind = match e.string(key) {
            Ok(k) => k.to_owned(),
            Err(err) => return self.bad(id, now_ns, err),
        };
        let Some(c) = self.clients.get_mut(&id) else {
            return;
        };
        let list = if object {
            &mut c.object_subs
        } else {
            &mut c.interaction_subs
        };
        let before = list.len();
        list.retain(|s| s.kind != kind);
        if list.len() == before {
            self.log(
                id,
                now_ns,
                format!("{}: not subscribed to {kind:?}", e.kind),
            );
        } else if object {
            self.refresh(id, now_ns);
        }
    }

    fn status_request(&mut self, id: ClientId, e: &Envelope, now_ns: i64) {
        let (offset, length) = match (e.opt_count("Offset"), e.opt_count("Length")) {
            (Ok(o), Ok(l)) => (o.unwrap_or(0), l),
            (Err(err), _) | (_, Err(err)) => return self.bad(id, now_ns, err),
        };
        let Some(c) = self.clients.get(&id) else {
            return;
        };
        let entries: Vec<StatusEntry> = c
            .status
            .iter()
            .filter(|s| s.index >= offset as u64)
            .take(length.unwrap_or(usize::MAX))
            .cloned()
            .collect();
        self.push_control(id, status_log_response(&entries));
    }

    fn client_interaction(&mut self, id: ClientId, e: &Envelope, now_ns: i64) {
        let kind = match e.string("InteractionType") {
            Ok(k) => k.to_owned(),
            Err(err) => return self.bad(id, now_ns, err),
        };
        let request = self.next_request;
        match from_client(&kind, &e.body, request) {
            Ok(i) => {
                self.next_request = self.next_request.wrapping_add(1).max(1);
                if self.outbox.len() >= self.config.max_outbox {
                    if let Some(c) = self.clients.get_mut(&id) {
                        c.counters.interactions_rejected += 1;
                    }
                    self.log(
                        id,
                        now_ns,
                        format!(
                            "Interaction {kind}: not sent, {} interactions wait to be published",
                            self.config.max_outbox
                        ),
                    );
                    return;
                }
                if let Some(c) = self.clients.get_mut(&id) {
                    c.counters.interactions_forwarded += 1;
                }
                self.counters.interactions_from_clients += 1;
                tracing::info!(client = id, interaction = %kind, "client interaction forwarded");
                self.deliver_interaction(&i, Some(id));
                self.outbox.push_back((id, i));
            }
            Err(err) => {
                if let Some(c) = self.clients.get_mut(&id) {
                    c.counters.interactions_rejected += 1;
                }
                tracing::info!(client = id, error = %err, "client interaction rejected");
                self.log(id, now_ns, format!("{err} (not sent to the federation)"));
            }
        }
    }

    /// Client interactions waiting to be published on DDS (validated), oldest first.
    pub fn take_outbox(&mut self) -> Vec<(ClientId, FedInteraction)> {
        self.outbox.drain(..).collect()
    }

    /// An interaction heard on the federation: to every client subscribed to its type
    /// whose filter its parameters match.
    pub fn federation_interaction(&mut self, i: &FedInteraction) {
        self.deliver_interaction(i, None);
    }

    fn deliver_interaction(&mut self, i: &FedInteraction, except: Option<ClientId>) {
        let kind = i.interaction_type();
        let params = i.to_params();
        let epoch = self.epoch_ns.unwrap_or(0);
        let targets: Vec<(ClientId, TimestampFormat)> = self
            .clients
            .iter()
            .filter(|(cid, c)| {
                Some(**cid) != except
                    && c.connected
                    && c.interaction_subs
                        .iter()
                        .any(|s| s.kind == kind && s.filter.matches(&params))
            })
            .map(|(cid, c)| (*cid, c.settings.timestamp_format))
            .collect();
        for (cid, fmt) in targets {
            let mut m = Map::new();
            m.insert("MessageKind".into(), "Interaction".into());
            m.insert("InteractionType".into(), kind.into());
            if let Some(t) = i.sim_time_ns() {
                m.insert(
                    "Timestamp".into(),
                    serde_json::to_value(timestamp(fmt, t, epoch)).unwrap_or(Value::Null),
                );
            }
            for (k, v) in &params {
                m.insert(k.clone(), v.clone());
            }
            self.counters.interactions_to_clients += 1;
            self.push_control(cid, Value::Object(m).to_string());
        }
    }

    // -----------------------------------------------------------------------
    // Objects

    /// A `/fom/aircraft` record received at `now_ns`. It is validated here as every
    /// DDS sample is; an invalid one is counted and dropped.
    pub fn update_aircraft(&mut self, record: Aircraft, now_ns: i64) {
        self.counters.aircraft_received += 1;
        let record = match validate(record) {
            Ok(v) => v.into_inner(),
            Err(e) => {
                self.counters.aircraft_invalid += 1;
                tracing::debug!(error = %e, "aircraft record dropped");
                return;
            }
        };
        let id = record.entity_id;
        if !self.objects.contains_key(&id) && self.objects.len() >= self.config.max_objects {
            self.counters.objects_refused += 1;
            return;
        }
        if self.epoch_ns.is_none() {
            self.epoch_ns = Some(record.sim_time_ns);
        }
        let snap = Arc::new(ObjectSnapshot::new(
            record,
            self.extras.get(&id).copied(),
            now_ns,
        ));
        self.objects.insert(id, snap.clone());
        let ids: Vec<ClientId> = self.clients.keys().copied().collect();
        for cid in ids {
            self.offer(cid, &snap, now_ns, false);
        }
    }

    /// A `/fom/flight_data` sample: its airspeeds go out with the next aircraft update.
    pub fn update_flight_data(&mut self, fd: &FlightData) {
        let e = FlightExtras {
            tas_mps: f64::from(fd.tas_mps),
            cas_mps: f64::from(fd.cas_mps),
            alt_msl_m: fd.alt_msl_m,
            on_ground: fd.on_ground,
        };
        if [e.tas_mps, e.cas_mps, e.alt_msl_m]
            .iter()
            .all(|v| v.is_finite())
        {
            self.extras.insert(fd.entity_id, e);
        }
    }

    /// An object ended (disposed, or its writers gone).
    pub fn remove_object(&mut self, id: &EntityIdentifier) -> bool {
        self.extras.remove(id);
        if self.objects.remove(id).is_none() {
            return false;
        }
        self.counters.objects_disposed += 1;
        self.forget(id);
        true
    }

    fn forget(&mut self, id: &EntityIdentifier) {
        for c in self.clients.values_mut() {
            if c.given.remove(id).is_some() && c.close.is_none() {
                c.pending.insert(*id, Pending::Deleted);
                c.counters.deletions_queued += 1;
                c.notify.notify_one();
            }
        }
    }

    /// Periodic work (call it every 50-200 ms): objects silent for 12 s end; updates
    /// held back by `MaximumRate` go out when due; `ObjectBounds` are re-evaluated
    /// (the reference object moves).
    pub fn tick(&mut self, now_ns: i64) {
        let gone: Vec<EntityIdentifier> = self
            .objects
            .iter()
            .filter(|(_, s)| now_ns.saturating_sub(s.received_ns) > TIMEOUT_NS)
            .map(|(k, _)| *k)
            .collect();
        for id in gone {
            tracing::info!(entity = %id, "aircraft timed out (12 s without a sample)");
            self.objects.remove(&id);
            self.extras.remove(&id);
            self.counters.objects_timed_out += 1;
            self.forget(&id);
        }
        let ids: Vec<ClientId> = self.clients.keys().copied().collect();
        for cid in ids {
            let Some(c) = self.clients.get(&cid) else {
                continue;
            };
            let held: Vec<EntityIdentifier> = match c.settings.server_dr {
                Some(dr) => c
                    .given
                    .iter()
                    .filter(|(_, g)| g.held && now_ns - g.at_ns >= dr.min_interval_ns)
                    .map(|(k, _)| *k)
                    .collect(),
                None => Vec::new(),
            };
            let bounds = c.settings.object_bounds.is_some();
            for id in held {
                if let Some(s) = self.objects.get(&id).cloned() {
                    self.offer(cid, &s, now_ns, true);
                }
            }
            if bounds {
                self.refresh(cid, now_ns);
            }
        }
    }

    fn in_view(&self, c: &Client, s: &ObjectSnapshot) -> bool {
        if !c.connected
            || !c
                .object_subs
                .iter()
                .any(|sub| sub.kind == PHYSICAL_ENTITY && sub.filter.matches_snapshot(s))
        {
            return false;
        }
        if let Some(b) = &c.settings.world_bounds {
            let g = s.geodetic();
            if !b.contains(g.lat_rad.to_degrees(), g.lon_rad.to_degrees()) {
                return false;
            }
        }
        if let Some((name, range)) = &c.settings.object_bounds {
            let Some(r) = parse_object_name(name).and_then(|id| self.objects.get(&id)) else {
                return false;
            };
            let a = &s.record.world_location_ecef_m;
            let b = &r.record.world_location_ecef_m;
            let d2 = (a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2);
            if d2 > range * range {
                return false;
            }
        }
        true
    }

    /// Re-evaluates which objects a client should have: sends the new ones (complete),
    /// deletes the ones that left.
    fn refresh(&mut self, cid: ClientId, now_ns: i64) {
        let snaps: Vec<Arc<ObjectSnapshot>> = self.objects.values().cloned().collect();
        for s in snaps {
            let Some(c) = self.clients.get(&cid) else {
                return;
            };
            let inside = self.in_view(c, &s);
            let given = c.given.contains_key(&s.record.entity_id);
            if inside != given {
                self.offer(cid, &s, now_ns, false);
            }
        }
    }

    fn offer(&mut self, cid: ClientId, s: &Arc<ObjectSnapshot>, now_ns: i64, flush_held: bool) {
        let Some(c) = self.clients.get(&cid) else {
            return;
        };
        if c.close.is_some() {
            return;
        }
        let inside = self.in_view(c, s);
        let Some(c) = self.clients.get_mut(&cid) else {
            return;
        };
        let id = s.record.entity_id;
        if !inside {
            if c.given.remove(&id).is_some() {
                c.pending.insert(id, Pending::Deleted);
                c.counters.deletions_queued += 1;
                c.notify.notify_one();
            }
            return;
        }
        if let (Some(dr), Some(g)) = (c.settings.server_dr, c.given.get_mut(&id)) {
            let due =
                flush_held || g.held || dr_due(&g.last.record, &s.record, dr, now_ns - g.at_ns);
            if !due {
                c.counters.updates_held_by_dr += 1;
                return;
            }
            if now_ns - g.at_ns < dr.min_interval_ns {
                g.held = true;
                c.counters.updates_held_by_dr += 1;
                return;
            }
        }
        c.given.insert(
            id,
            Given {
                last: s.clone(),
                at_ns: now_ns,
                held: false,
            },
        );
        if let Some(Pending::Update(_)) = c.pending.insert(id, Pending::Update(s.clone())) {
            c.counters.updates_coalesced += 1;
        }
        c.counters.updates_queued += 1;
        c.notify.notify_one();
    }
}

/// Whether server dead reckoning sends `now` given `last` (what the client has).
fn dr_due(last: &Aircraft, now: &Aircraft, dr: ServerDr, since_ns: i64) -> bool {
    if since_ns >= HEARTBEAT_NS || crate::federation::dead_reckoning::non_spatial_differs(last, now)
    {
        return true;
    }
    let p = extrapolate_record(last, now.sim_time_ns).pos_ecef_m;
    let q = &now.world_location_ecef_m;
    let err = ((p.x - q.x).powi(2) + (p.y - q.y).powi(2) + (p.z - q.z).powi(2)).sqrt();
    err > dr.position_threshold_m
}

fn parse_server_dr(v: &Value) -> Result<Option<ServerDr>, String> {
    let Value::Object(m) = v else {
        return Err(format!(
            "must be an object {{Enable, PositionThreshold, MaximumRate}}, not {v}"
        ));
    };
    if let Some(k) = m
        .keys()
        .find(|k| !["Enable", "PositionThreshold", "MaximumRate"].contains(&k.as_str()))
    {
        return Err(format!(
            "{k}: unknown member (Enable, PositionThreshold, MaximumRate)"
        ));
    }
    let enable = match m.get("Enable") {
        Some(Value::Bool(b)) => *b,
        None => true,
        Some(v) => return Err(format!("Enable: must be true or false, not {v}")),
    };
    let positive = |key: &str, default: f64| -> Result<f64, String> {
        match m.get(key) {
            None => Ok(default),
            Some(v) => match v.as_f64() {
                Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                _ => Err(format!("{key}: must be a positive number, not {v}")),
            },
        }
    };
    let threshold = positive(
        "PositionThreshold",
        crate::federation::wire::DR_POSITION_THRESHOLD_M,
    )?;
    let rate = positive("MaximumRate", 1e9)?;
    Ok(enable.then(|| ServerDr {
        position_threshold_m: threshold,
        min_interval_ns: (1e9 / rate) as i64,
    }))
}

fn parse_object_bounds(v: &Value) -> Result<Option<(String, f64)>, String> {
    match v {
        Value::Null => Ok(None),
        Value::Object(m) => {
            let name = match m.get("ObjectName") {
                Some(Value::String(s)) if parse_object_name(s).is_some() => s.clone(),
                Some(other) => {
                    return Err(format!(
                        "ObjectName: {other} is not an object name \"SITE.APP.NUM\""
                    ));
                }
                None => return Err("ObjectName: missing".into()),
            };
            match m.get("Range").and_then(Value::as_f64) {
                Some(r) if r.is_finite() && r >= 0.0 => Ok(Some((name, r))),
                _ => Err(format!(
                    "Range: must be a number of metres >= 0, not {}",
                    m.get("Range").map_or("nothing".into(), |v| v.to_string())
                )),
            }
        }
        other => Err(format!(
            "must be {{ObjectName, Range}} or null, not {other}"
        )),
    }
}

impl Filter {
    fn matches_snapshot(&self, s: &ObjectSnapshot) -> bool {
        matches!(self, Filter::True) || self.matches(s.attributes())
    }
}

/// Whether a subscription message carries a filter (for logs).
pub fn subscription_has_filter(m: &Map<String, Value>) -> bool {
    has_filter_members(m)
}

// ---------------------------------------------------------------------------
// Rendering (in the client's task)

#[derive(Debug, Clone)]
struct Sent {
    record: Aircraft,
    coords: Option<Coordinates>,
    extras: Option<FlightExtras>,
}

/// Turns a client's [`Batch`] into text frames, remembering what the client was sent
/// so that later updates carry only what changed.
#[derive(Debug, Default)]
pub struct Renderer {
    sent: HashMap<EntityIdentifier, Sent>,
    crs: Crs,
}

impl Renderer {
    /// A renderer for a new client.
    pub fn new() -> Self {
        Self::default()
    }

    /// The frames of `batch`, in order (control messages first).
    pub fn render(&mut self, batch: Batch) -> Vec<String> {
        if batch.crs != self.crs {
            self.crs = batch.crs;
            for s in self.sent.values_mut() {
                s.coords = None;
            }
        }
        let mut out = batch.control;
        out.reserve(batch.objects.len());
        for (id, p) in batch.objects {
            match p {
                Pending::Deleted => {
                    if let Some(s) = self.sent.remove(&id) {
                        let ts =
                            timestamp(batch.timestamp_format, s.record.sim_time_ns, batch.epoch_ns);
                        out.push(object_deleted(&object_name(&id), Some(&ts)));
                    }
                }
                Pending::Update(snap) => {
                    let ts = timestamp(
                        batch.timestamp_format,
                        snap.record.sim_time_ns,
                        batch.epoch_ns,
                    );
                    let coords = coordinates(&snap.record, batch.crs);
                    let text = match self.sent.get(&id) {
                        None => serde_json::to_string(&full_update(&snap, &coords, Some(ts))),
                        Some(prev) => {
                            let r = &snap.record;
                            let p = &prev.record;
                            let ex = snap.extras;
                            let pe = prev.extras;
                            let changed =
                                |a: Option<f64>, b: Option<f64>| (a != b).then_some(a).flatten();
                            let u = AttributeUpdate {
                                kind: "AttributeUpdate",
                                object_name: snap.name(),
                                object_type: None,
                                timestamp: Some(ts),
                                entity_identifier: None,
                                entity_type: (r.entity_type != p.entity_type)
                                    .then(|| entity_type_array(r)),
                                marking: (r.marking != p.marking).then(|| r.marking.as_str()),
                                force_identifier: (r.force_id != p.force_id).then_some(r.force_id),
                                damage_state: (r.damage_state != p.damage_state)
                                    .then_some(r.damage_state),
                                is_frozen: (r.is_frozen != p.is_frozen).then_some(r.is_frozen),
                                coordinates: (prev.coords.as_ref() != Some(&coords))
                                    .then_some(&coords),
                                true_airspeed_mps: changed(
                                    ex.map(|e| e.tas_mps),
                                    pe.map(|e| e.tas_mps),
                                ),
                                calibrated_airspeed_mps: changed(
                                    ex.map(|e| e.cas_mps),
                                    pe.map(|e| e.cas_mps),
                                ),
                                alt_msl_m: changed(
                                    ex.map(|e| e.alt_msl_m),
                                    pe.map(|e| e.alt_msl_m),
                                ),
                                on_ground: ex
                                    .map(|e| e.on_ground)
                                    .filter(|g| pe.map(|e| e.on_ground) != Some(*g)),
                            };
                            serde_json::to_string(&u)
                        }
                    };
                    if let Ok(t) = text {
                        out.push(t);
                    }
                    self.sent.insert(
                        id,
                        Sent {
                            record: snap.record.clone(),
                            coords: Some(coords),
                            extras: snap.extras,
                        },
                    );
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::federation::wire::{Marking, Vector3d, Vector3f};
    use serde_json::json;

    const T0: i64 = 1_748_768_400_000_000_000;

    fn aircraft(entity: u16, lat: f64, lon: f64, t_ns: i64) -> Aircraft {
        let earth = EarthModel::wgs84();
        let g = Geodetic::from_deg(lat, lon, 1500.0);
        let p = earth.geodetic_to_ecef(&g);
        // 100 m/s north.
        let v = c_ecef_to_ned(g.lat_rad, g.lon_rad).transpose()
            * nalgebra::Vector3::new(100.0, 0.0, 0.0);
        let o = crate::federation::mapping::dis_orientation_from_local(
            g.lat_rad,
            g.lon_rad,
            crate::math::Euler {
                phi_rad: 0.0,
                theta_rad: 0.0,
                psi_rad: 0.0,
            },
        );
        Aircraft {
            entity_id: EntityIdentifier::new(1, 2, entity),
            sim_time_ns: t_ns,
            entity_type: crate::federation::wire::EntityType {
                kind: 1,
                domain: 2,
                country: 225,
                ..Default::default()
            },
            marking: Marking::new(&format!("AC{entity}")).unwrap_or_default(),
            force_id: 1,
            dead_reckoning_algorithm: Aircraft::DRM_RVW,
            world_location_ecef_m: Vector3d {
                x: p.x,
                y: p.y,
                z: p.z,
            },
            orientation: o,
            velocity_ecef_mps: Vector3f {
                x: v.x as f32,
                y: v.y as f32,
                z: v.z as f32,
            },
            ..Default::default()
        }
    }

    fn send(g: &mut Gateway, id: ClientId, v: Value) -> Outcome {
        g.handle_text(id, &v.to_string(), T0)
    }

    fn frames(g: &mut Gateway, r: &mut Renderer, id: ClientId) -> Vec<Value> {
        let b = g.drain(id).unwrap_or_default();
        r.render(b)
            .iter()
            .map(|t| serde_json::from_str(t).unwrap_or(Value::Null))
            .collect()
    }

    fn connected(g: &mut Gateway, extra: Value) -> (ClientId, Renderer) {
        let (id, _) = g.add_client().unwrap_or_else(|e| panic!("{e}"));
        let mut msgs = vec![json!({"MessageKind":"SubscribeObject","ObjectType":PHYSICAL_ENTITY})];
        if !extra.is_null() {
            msgs.insert(0, extra);
        }
        assert_eq!(
            send(
                g,
                id,
                json!({"MessageKind":"Connect","ClientName":"t","Messages":msgs})
            ),
            Outcome::Continue
        );
        (id, Renderer::new())
    }

    #[test]
    fn first_message_must_be_connect() {
        let mut g = Gateway::new(GatewayConfig::default());
        let (id, _) = g.add_client().unwrap_or_else(|e| panic!("{e}"));
        let o = send(&mut g, id, json!({"MessageKind":"Configure"}));
        assert!(
            matches!(o, Outcome::Close(ref r) if r.contains("Connect")),
            "{o:?}"
        );
        let (id, _) = g.add_client().unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(
            g.handle_text(id, "not json", T0),
            Outcome::Close(_)
        ));
    }

    #[test]
    fn complete_first_then_deltas_and_coalescing() {
        let mut g = Gateway::new(GatewayConfig::default());
        let (id, mut r) = connected(&mut g, Value::Null);
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0]["MessageKind"], "ConnectResponse");
        assert_eq!(f[0]["Connected"], true);
        // Three states before the client reads: one update, the latest.
        for k in 0..3 {
            g.update_aircraft(aircraft(3, 52.0, 10.0 + k as f64 * 1e-4, T0 + k), T0);
        }
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f.len(), 1, "{f:?}");
        let u = &f[0];
        assert_eq!(u["ObjectName"], "1.2.3");
        assert_eq!(u["ObjectType"], PHYSICAL_ENTITY);
        assert_eq!(u["EntityIdentifier"], json!([1, 2, 3]));
        assert_eq!(u["EntityType"], json!([1, 2, 225, 0, 0, 0, 0]));
        assert_eq!(u["Marking"], "AC3");
        assert_eq!(u["IsFrozen"], false);
        assert_eq!(u["Coordinates"]["DeadReckoningAlgorithm"], 4);
        let want = aircraft(3, 52.0, 10.0002, 0).world_location_ecef_m;
        assert!(
            (u["Coordinates"]["WorldLocation"][0].as_f64().unwrap_or(0.0) - want.x).abs() < 1e-6
        );
        assert_eq!(g.client_counters(id).map(|c| c.updates_coalesced), Some(2));
        // The next carries only what changed.
        let mut a = aircraft(3, 52.0, 10.0003, T0 + 10);
        a.is_frozen = true;
        g.update_aircraft(a, T0);
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f.len(), 1);
        assert!(f[0].get("ObjectType").is_none() && f[0].get("Marking").is_none());
        assert_eq!(f[0]["IsFrozen"], true);
        assert!(f[0].get("Coordinates").is_some());
        // Removal.
        assert!(g.remove_object(&EntityIdentifier::new(1, 2, 3)));
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0]["MessageKind"], "ObjectDeleted");
        assert_eq!(f[0]["ObjectName"], "1.2.3");
    }

    #[test]
    fn filters_bounds_and_leaving_them() {
        let mut g = Gateway::new(GatewayConfig::default());
        let (id, _) = g.add_client().unwrap_or_else(|e| panic!("{e}"));
        let mut r = Renderer::new();
        send(&mut g, id, json!({"MessageKind":"Connect"}));
        send(
            &mut g,
            id,
            json!({"MessageKind":"SubscribeObject","ObjectType":PHYSICAL_ENTITY,"all":{"Marking":["AC1","AC2"]}}),
        );
        send(
            &mut g,
            id,
            json!({"MessageKind":"Configure","WorldBounds":{"type":"Polygon","coordinates":[[[9.0,51.0],[11.0,51.0],[11.0,53.0],[9.0,53.0],[9.0,51.0]]]}}),
        );
        frames(&mut g, &mut r, id);
        g.update_aircraft(aircraft(1, 52.0, 10.0, T0), T0);
        g.update_aircraft(aircraft(2, 54.0, 10.0, T0), T0); // outside the bounds
        g.update_aircraft(aircraft(3, 52.0, 10.0, T0), T0); // not in the filter
        let f = frames(&mut g, &mut r, id);
        let names: Vec<&str> = f.iter().filter_map(|v| v["ObjectName"].as_str()).collect();
        assert_eq!(names, vec!["1.2.1"]);
        // AC1 leaves the bounds: deleted; AC2 enters: complete update.
        g.update_aircraft(aircraft(1, 50.0, 10.0, T0 + 1), T0);
        g.update_aircraft(aircraft(2, 52.5, 10.0, T0 + 1), T0);
        let mut f = frames(&mut g, &mut r, id);
        f.sort_by_key(|v| v["ObjectName"].as_str().unwrap_or("").to_string());
        assert_eq!(f.len(), 2);
        assert_eq!(f[0]["MessageKind"], "ObjectDeleted");
        assert_eq!(f[1]["ObjectType"], PHYSICAL_ENTITY);
        // Object bounds: within 5 km of AC2.
        send(
            &mut g,
            id,
            json!({"MessageKind":"Configure","WorldBounds":null,"ObjectBounds":{"ObjectName":"1.2.2","Range":5000}}),
        );
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f[0]["MessageKind"], "ConfigureResponse");
        assert_eq!(f[0]["ObjectBounds"], true);
        g.update_aircraft(aircraft(1, 52.52, 10.0, T0 + 2), T0); // ~2.2 km from AC2
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0]["ObjectName"], "1.2.1");
        g.update_aircraft(aircraft(1, 52.6, 10.0, T0 + 3), T0); // ~11 km
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f[0]["MessageKind"], "ObjectDeleted");
    }

    #[test]
    fn server_dead_reckoning_threshold_and_rate() {
        let mut g = Gateway::new(GatewayConfig::default());
        let (id, mut r) = connected(
            &mut g,
            json!({"MessageKind":"Configure","ServerDeadReckoning":{"Enable":true,"PositionThreshold":5.0,"MaximumRate":2.0}}),
        );
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f[1]["ServerDeadReckoning"], true, "{f:?}");
        // Flying exactly as extrapolated: after the first, nothing until the heartbeat.
        let a0 = aircraft(1, 52.0, 10.0, T0);
        g.update_aircraft(a0.clone(), T0);
        assert_eq!(frames(&mut g, &mut r, id).len(), 1);
        let at = |dt_s: f64, off_m: f64| {
            let t = T0 + (dt_s * 1e9) as i64;
            let p = extrapolate_record(&a0, t).pos_ecef_m;
            let mut a = a0.clone();
            a.sim_time_ns = t;
            a.world_location_ecef_m = Vector3d {
                x: p.x + off_m,
                y: p.y,
                z: p.z,
            };
            (a, t)
        };
        for k in 1..50 {
            let (a, t) = at(k as f64 * 0.05, 0.0);
            g.update_aircraft(a, t);
        }
        assert_eq!(frames(&mut g, &mut r, id).len(), 0, "within the threshold");
        // 4 m off: still within 5 m.
        let (a, t) = at(2.6, 4.0);
        g.update_aircraft(a, t);
        assert_eq!(frames(&mut g, &mut r, id).len(), 0);
        // 6 m off: sent.
        let (a, t) = at(2.65, 6.0);
        g.update_aircraft(a, t);
        assert_eq!(frames(&mut g, &mut r, id).len(), 1);
        // 20 m off 0.1 s later: due, but MaximumRate 2 Hz holds it for 0.5 s.
        let (a, t) = at(2.75, 20.0);
        g.update_aircraft(a, t);
        assert_eq!(frames(&mut g, &mut r, id).len(), 0);
        g.tick(T0 + 3_000_000_000);
        assert_eq!(frames(&mut g, &mut r, id).len(), 0, "0.35 s after the last");
        g.tick(T0 + 3_200_000_000);
        assert_eq!(frames(&mut g, &mut r, id).len(), 1, "0.55 s after the last");
        // Heartbeat: 5 s after the last update even when on track.
        let (a, _) = at(2.75, 20.0);
        let mut b = a.clone();
        b.sim_time_ns = a.sim_time_ns;
        g.update_aircraft(b, T0 + 8_300_000_000);
        assert_eq!(frames(&mut g, &mut r, id).len(), 1);
    }

    #[test]
    fn bad_messages_go_to_the_status_log_and_timeout_deletes() {
        let mut g = Gateway::new(GatewayConfig::default());
        let (id, mut r) = connected(&mut g, Value::Null);
        for bad in [
            "{oops",
            r#"{"MessageKind":"Frobnicate"}"#,
            r#"{"MessageKind":"SubscribeObject","ObjectType":5}"#,
            r#"{"MessageKind":"Configure","TimestampFormat":7,"Colour":"red"}"#,
            r#"{"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand","Target":"1.2.3","HeadingEngaged":true,"HeadingTrueRad":9}"#,
            r#"{"MessageKind":"AttributeUpdate","ObjectName":"x"}"#,
        ] {
            assert_eq!(g.handle_text(id, bad, T0), Outcome::Continue, "{bad}");
        }
        assert!(g.take_outbox().is_empty());
        send(
            &mut g,
            id,
            json!({"MessageKind":"StatusLogRequest","Offset":1,"Length":10}),
        );
        let f = frames(&mut g, &mut r, id);
        let log = &f.last().unwrap_or(&Value::Null)["Status"];
        let msgs: Vec<String> = log
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| e["Message"].as_str().unwrap_or("").to_string())
                    .collect()
            })
            .unwrap_or_default();
        assert!(msgs[0].contains("unknown MessageKind"), "{msgs:?}");
        assert!(
            msgs.iter()
                .any(|m| m.contains("SubscribeObject.ObjectType")),
            "{msgs:?}"
        );
        assert!(
            msgs.iter().any(|m| m.contains("Configure.TimestampFormat")),
            "{msgs:?}"
        );
        assert!(
            msgs.iter().any(|m| m.contains("Configure.Colour")),
            "{msgs:?}"
        );
        assert!(
            msgs.iter()
                .any(|m| m.contains("HeadingTrueRad") && m.contains("outside")),
            "{msgs:?}"
        );
        assert_eq!(log[0]["Index"], 1);
        // A valid interaction reaches the outbox.
        send(
            &mut g,
            id,
            json!({"MessageKind":"Interaction","InteractionType":"WebLVC:StopFreeze","ReceivingEntity":"1.2.3"}),
        );
        assert_eq!(g.take_outbox().len(), 1);
        // 12 s of silence.
        g.update_aircraft(aircraft(1, 52.0, 10.0, T0), T0);
        frames(&mut g, &mut r, id);
        g.tick(T0 + TIMEOUT_NS);
        assert!(frames(&mut g, &mut r, id).is_empty());
        g.tick(T0 + TIMEOUT_NS + 1);
        let f = frames(&mut g, &mut r, id);
        assert_eq!(f[0]["MessageKind"], "ObjectDeleted");
    }

    #[test]
    fn queue_is_bounded_and_a_stalled_client_is_closed() {
        let mut g = Gateway::new(GatewayConfig {
            max_control_queue: 10,
            max_clients: 2,
            ..Default::default()
        });
        let (id, _) = connected(&mut g, Value::Null);
        let (other, _) = g.add_client().unwrap_or_else(|e| panic!("{e}"));
        assert!(g.add_client().is_err(), "client limit");
        for k in 0..100u16 {
            for t in 0..10 {
                g.update_aircraft(aircraft(k + 1, 52.0, 10.0, T0 + t), T0);
            }
        }
        let b = g.drain(id).unwrap_or_default();
        assert_eq!(b.objects.len(), 100, "one entry per object");
        for _ in 0..20 {
            send(&mut g, id, json!({"MessageKind":"StatusLogRequest"}));
        }
        let b = g.drain(id).unwrap_or_default();
        assert!(b.close.is_some_and(|r| r.contains("too slow")));
        assert!(b.control.is_empty());
        assert_eq!(g.counters().clients_closed_slow, 1);
        g.remove_client(other);
    }

    #[test]
    fn geodetic_coordinates() {
        let a = aircraft(1, 52.0, 10.0, T0);
        let c = coordinates(&a, Crs::Geodetic);
        assert!((c.world_location[0] - 52.0).abs() < 1e-9);
        assert!((c.world_location[1] - 10.0).abs() < 1e-9);
        assert!((c.world_location[2] - 1500.0).abs() < 1e-6);
        assert!((c.velocity[0] - 100.0).abs() < 1e-3 && c.velocity[1].abs() < 1e-3);
        // Heading north (0 or, rounded through f32, just under 2π), level.
        let h = c.orientation[0];
        assert!(
            h.min(std::f64::consts::TAU - h) < 1e-6,
            "{:?}",
            c.orientation
        );
        assert!(
            c.orientation[1..].iter().all(|x| x.abs() < 1e-6),
            "{:?}",
            c.orientation
        );
        assert!(c.acceleration.is_none());
    }
}

//! The aircraft federate (edge: DDS, clock, threads): one or many [`AircraftEntity`]s in
//! one process with one DDS participant.
//!
//! Every frame, [`FederateNode::frame`]:
//! 1. drains the readers: `/fom/pilot_input`, `/fom/autopilot`, `/fom/atmosphere` and the
//!    SIMAN interactions (`/fom/stop_freeze`, `/fom/start_resume`, `/fom/remove_entity`);
//!    every sample is validated ([`crate::federation::validate`]) and an invalid one is
//!    dropped and counted with a rate-limited warning naming the field — it never reaches
//!    an FDM;
//! 2. routes each sample to the entities it addresses (wildcards allowed where the object
//!    model allows them) and answers SIMAN requests with `/fom/acknowledge`;
//! 3. advances every entity over the frame (whole physics steps inside it);
//! 4. publishes `/fom/aircraft` (every frame or by the DIS dead-reckoning rule) and
//!    `/fom/flight_data`, and, with the ROS mirror on, `nav_msgs/Odometry`,
//!    `sensor_msgs/NavSatFix` and `/tf`.
//!
//! With [`FederateNode::enable_ros2_keyless`] (`--ros2-keyless`) the same samples also go
//! out on the keyless `/fom_keyless/aircraft` and `/fom_keyless/flight_data`, and
//! `/fom_keyless/pilot_input` and `/fom_keyless/autopilot` are read like their keyed
//! topics ([`crate::federation::keyless`]: ROS 2 Humble nodes).
//!
//! [`run`] paces frames with absolute deadlines ([`FrameScheduler`], no drift) on the
//! calling thread, counts deadline overruns and keeps the step-time and jitter
//! histograms. Simulation time is the wall-clock time of each frame's release (ns since
//! the Unix epoch), so receivers can compare it with their own clocks.
//!
//! On shutdown (or when every entity has been removed) each instance is disposed
//! [`DISPOSE_ROUNDS`] times over [`DISPOSE_LINGER`] (a best-effort reader can miss a
//! single dispose).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use serde::Serialize;
use tracing::{debug, info, warn};

use crate::dds::{
    EndpointError, Federation, JoinError, KeyedReader, KeyedWriter, PublishError, Reader, Received,
    Writer,
};
use crate::earth::EarthModel;
use crate::federate::entity::{AircraftEntity, EntityError};
use crate::federation::mapping::{
    MapFrame, base_link_frame, nav_sat_fix, odometry, transform_stamped,
};
use crate::federation::ros_msgs::{nav_msgs, sensor_msgs, tf2_msgs};
use crate::federation::validate::{DropCounter, accept};
use crate::federation::wire::{
    Acknowledge, Aircraft, AtmosphereSample, AutopilotCommand, EntityIdentifier, FlightData,
    PilotInput, RemoveEntity, StartResume, StopFreeze,
};
use crate::realtime::{
    FramePeriod, FrameScheduler, MonotonicClock, OverrunPolicy, RealtimeError, StatsReport,
};
use crate::sim::StepError;

/// Before its first frame the federate waits for the discovery of the peers already on
/// the domain (at least this long, ...
pub const START_DISCOVERY_MIN: Duration = Duration::from_millis(400);
/// ... until no new remote reader was discovered for this long, ...
pub const START_DISCOVERY_QUIET: Duration = Duration::from_millis(300);
/// ... and at most this long).
pub const START_DISCOVERY_MAX: Duration = Duration::from_secs(3);
/// How long the federate keeps disposing its instances on shutdown.
pub const DISPOSE_LINGER: Duration = Duration::from_millis(300);
/// How many times each instance is disposed on shutdown.
pub const DISPOSE_ROUNDS: u32 = 3;
/// The id this federate uses as the originator of its acknowledgements' answers when it
/// has no entity of its own left (site/application of the first entity, entity 0).
const FEDERATE_ENTITY: u16 = 0;

/// Errors of the aircraft federate.
#[derive(Debug, thiserror::Error)]
pub enum AircraftFederateError {
    /// Joining the domain failed.
    #[error("aircraft federate: {0}")]
    Join(#[from] JoinError),
    /// Creating a reader or writer failed.
    #[error("aircraft federate: {0}")]
    Endpoint(#[from] EndpointError),
    /// The frame rate is not usable.
    #[error("aircraft federate: {0}")]
    Rate(#[from] RealtimeError),
    /// An entity could not be created.
    #[error("aircraft federate: {0}")]
    Entity(#[from] EntityError),
    /// An FDM produced a non-finite state (the entity is removed, the others go on).
    #[error("aircraft federate: {marking}: {source}")]
    Step {
        /// The entity.
        marking: String,
        /// The step error.
        source: StepError,
    },
}

/// Options of a federate node.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// DDS domain.
    pub domain: u16,
    /// ROS 2 node name.
    pub node_name: String,
    /// Expected number of entities (sizes the readers' and writers' histories).
    pub expected_entities: usize,
    /// Publish the ROS mirrors (Odometry, NavSatFix, /tf).
    pub ros_mirror: bool,
    /// Publish `/fom/flight_data` every this many frames (1 = every frame).
    pub flight_data_divider: u32,
    /// Origin of the ROS `map` frame (ENU tangent plane).
    pub map_origin: Option<crate::earth::Geodetic>,
}

/// Counters of a run.
#[derive(Debug, Clone, Default, Serialize)]
pub struct NodeCounters {
    /// Frames run.
    pub frames: u64,
    /// `/fom/aircraft` samples written.
    pub aircraft_published: u64,
    /// `/fom/flight_data` samples written.
    pub flight_data_published: u64,
    /// Pilot inputs applied.
    pub pilot_inputs: u64,
    /// Autopilot commands applied.
    pub autopilot_commands: u64,
    /// Atmosphere samples applied.
    pub atmosphere_samples: u64,
    /// SIMAN requests answered.
    pub siman_requests: u64,
    /// Received samples dropped as invalid.
    pub dropped_invalid: u64,
    /// Publish errors.
    pub publish_errors: u64,
    /// Entities removed (RemoveEntity or a failed step).
    pub entities_removed: u64,
}

/// The keyless mirror endpoints of `--ros2-keyless` ([`crate::federation::keyless`]).
struct KeylessEndpoints {
    aircraft_w: Writer<Aircraft>,
    flight_w: Writer<FlightData>,
    pilot_r: Reader<PilotInput>,
    ap_r: Reader<AutopilotCommand>,
}

struct Mirror {
    odom: ros2_client::Publisher<nav_msgs::Odometry>,
    fix: ros2_client::Publisher<sensor_msgs::NavSatFix>,
}

/// A federate node: the DDS participant, its endpoints, and the entities it simulates.
pub struct FederateNode {
    aircraft_w: KeyedWriter<Aircraft>,
    flight_w: KeyedWriter<FlightData>,
    ack_w: Writer<Acknowledge>,
    pilot_r: KeyedReader<PilotInput>,
    ap_r: KeyedReader<AutopilotCommand>,
    atmo_r: KeyedReader<AtmosphereSample>,
    freeze_r: Reader<StopFreeze>,
    resume_r: Reader<StartResume>,
    remove_r: Reader<RemoveEntity>,
    tf_w: Option<ros2_client::Publisher<tf2_msgs::TFMessage>>,
    keyless: Option<KeylessEndpoints>,
    mirrors: Vec<Option<Mirror>>,
    map: Option<MapFrame>,
    /// The entities.
    pub entities: Vec<AircraftEntity>,
    removed: Vec<EntityIdentifier>,
    drops: DropCounter,
    options: NodeOptions,
    /// Counters.
    pub counters: NodeCounters,
    /// The participant: declared last so that it is dropped after its endpoints.
    fed: Federation,
}

impl FederateNode {
    /// Joins the domain and creates the endpoints.
    pub fn join(options: NodeOptions) -> Result<Self, AircraftFederateError> {
        let mut fed = Federation::join(options.domain, &options.node_name)?;
        let n = options.expected_entities.max(1);
        let aircraft_w = fed.keyed_writer::<Aircraft>(n)?;
        let flight_w = fed.keyed_writer::<FlightData>(n)?;
        let ack_w = fed.writer::<Acknowledge>(n)?;
        let pilot_r = fed.keyed_reader::<PilotInput>(n)?;
        let ap_r = fed.keyed_reader::<AutopilotCommand>(n)?;
        let atmo_r = fed.keyed_reader::<AtmosphereSample>(n + 1)?;
        let freeze_r = fed.reader::<StopFreeze>(n)?;
        let resume_r = fed.reader::<StartResume>(n)?;
        let remove_r = fed.reader::<RemoveEntity>(n)?;
        let tf_w = if options.ros_mirror {
            Some(fed.ros_publisher::<tf2_msgs::TFMessage>(crate::federation::ros_msgs::TOPIC_TF)?)
        } else {
            None
        };
        Ok(Self {
            fed,
            aircraft_w,
            flight_w,
            ack_w,
            pilot_r,
            ap_r,
            atmo_r,
            freeze_r,
            resume_r,
            remove_r,
            tf_w,
            keyless: None,
            mirrors: Vec::new(),
            map: options
                .map_origin
                .map(|o| MapFrame::new(o, &EarthModel::wgs84())),
            entities: Vec::new(),
            removed: Vec::new(),
            drops: DropCounter::new(5_000_000_000),
            options,
            counters: NodeCounters::default(),
        })
    }

    /// Also publishes `/fom_keyless/aircraft` and `/fom_keyless/flight_data` (each
    /// sample of the keyed topics again, on a keyless topic) and obeys
    /// `/fom_keyless/pilot_input` and `/fom_keyless/autopilot`: the federation for ROS 2
    /// Humble nodes, which register the types without their keys
    /// ([`crate::federation::keyless`]). Idempotent.
    pub fn enable_ros2_keyless(&mut self) -> Result<(), AircraftFederateError> {
        if self.keyless.is_some() {
            return Ok(());
        }
        let n = self.options.expected_entities.max(1);
        self.keyless = Some(KeylessEndpoints {
            aircraft_w: self.fed.keyless_mirror_writer::<Aircraft>(n)?,
            flight_w: self.fed.keyless_mirror_writer::<FlightData>(n)?,
            pilot_r: self.fed.keyless_mirror_reader::<PilotInput>(n)?,
            ap_r: self.fed.keyless_mirror_reader::<AutopilotCommand>(n)?,
        });
        info!(
            "keyless mirrors on {}/*",
            crate::federation::keyless::KEYLESS_NAMESPACE
        );
        Ok(())
    }

    /// The DDS federation (participant) of this node.
    pub fn federation(&mut self) -> &mut Federation {
        &mut self.fed
    }

    /// Adds an entity.
    pub fn add_entity(&mut self, e: AircraftEntity) -> Result<(), AircraftFederateError> {
        if self.map.is_none() {
            self.map = Some(MapFrame::new(
                e.evaluation().geodetic(),
                &EarthModel::wgs84(),
            ));
        }
        let mirror = if self.options.ros_mirror {
            let m = e.identity.marking.as_str().to_string();
            Some(Mirror {
                odom: self
                    .fed
                    .ros_publisher(&crate::dds::mirror_topic(&m, "odom")?)?,
                fix: self
                    .fed
                    .ros_publisher(&crate::dds::mirror_topic(&m, "fix")?)?,
            })
        } else {
            None
        };
        self.mirrors.push(mirror);
        self.entities.push(e);
        Ok(())
    }

    /// Removes an entity (disposing its instances); `None` if it is not here.
    pub fn remove_entity(&mut self, id: &EntityIdentifier) -> Option<AircraftEntity> {
        let i = self
            .entities
            .iter()
            .position(|e| e.identity.entity_id == *id)?;
        let e = self.entities.remove(i);
        self.mirrors.remove(i);
        self.dispose(id);
        self.removed.push(*id);
        self.counters.entities_removed += 1;
        Some(e)
    }

    /// Whether any entity is left.
    pub fn has_entities(&self) -> bool {
        !self.entities.is_empty()
    }

    fn ack(
        &mut self,
        from: EntityIdentifier,
        to: EntityIdentifier,
        request_id: u32,
        flag: u16,
        response: u16,
    ) {
        let a = Acknowledge {
            originating_entity: from,
            receiving_entity: to,
            request_id,
            acknowledge_flag: flag,
            response_flag: response,
        };
        if let Err(e) = self.ack_w.publish(a) {
            self.counters.publish_errors += 1;
            debug!(error = %e, "acknowledge not written");
        }
        self.counters.siman_requests += 1;
    }

    /// The originator id of this federate's answers to a request for `target`.
    fn answering_id(&self, target: &EntityIdentifier) -> EntityIdentifier {
        self.entities
            .iter()
            .find(|e| target.addresses(&e.identity.entity_id))
            .map(|e| e.identity.entity_id)
            .unwrap_or_else(|| {
                let first = self
                    .entities
                    .first()
                    .map(|e| e.identity.entity_id)
                    .unwrap_or(*target);
                EntityIdentifier::new(first.site, first.application, FEDERATE_ENTITY)
            })
    }

    /// Drains and applies every received sample (step 1 and 2 of the module docs).
    fn poll_inputs(&mut self, now_ns: i64) {
        // Samples this participant wrote itself (an exercise runner in the same
        // process applies its commands directly and also publishes them) are not
        // inputs: they would be applied twice.
        let own = rustdds::RTPSEntity::guid(self.fed.participant()).prefix;
        let foreign = |m: &crate::dds::SampleMeta| m.writer.prefix != own;
        let drops = &mut self.drops;
        let before = drops.total();
        // Pilot inputs and autopilot commands from the keyed topics, then from the
        // keyless mirrors (`--ros2-keyless`), each in arrival order.
        let mut pilots = Vec::new();
        let mut commands = Vec::new();
        while let Ok(Some(r)) = self.pilot_r.try_recv() {
            if let Received::Sample { value, meta, .. } = r
                && foreign(&meta)
                && let Some(v) = accept(value, drops, now_ns)
            {
                pilots.push(v.into_inner());
            }
        }
        while let Ok(Some(r)) = self.ap_r.try_recv() {
            if let Received::Sample { value, meta, .. } = r
                && foreign(&meta)
                && let Some(v) = accept(value, drops, now_ns)
            {
                commands.push(v.into_inner());
            }
        }
        if let Some(k) = &mut self.keyless {
            while let Ok(Some((value, meta))) = k.pilot_r.try_recv() {
                if foreign(&meta)
                    && let Some(v) = accept(value, drops, now_ns)
                {
                    pilots.push(v.into_inner());
                }
            }
            while let Ok(Some((value, meta))) = k.ap_r.try_recv() {
                if foreign(&meta)
                    && let Some(v) = accept(value, drops, now_ns)
                {
                    commands.push(v.into_inner());
                }
            }
        }
        for p in pilots {
            {
                for e in self
                    .entities
                    .iter_mut()
                    .filter(|e| p.target.addresses(&e.identity.entity_id))
                {
                    e.pilot_input(&p, now_ns);
                    self.counters.pilot_inputs += 1;
                }
            }
        }
        for c in commands {
            {
                for e in self
                    .entities
                    .iter_mut()
                    .filter(|e| c.target.addresses(&e.identity.entity_id))
                {
                    e.autopilot_command(&c);
                    self.counters.autopilot_commands += 1;
                }
            }
        }
        while let Ok(Some(r)) = self.atmo_r.try_recv() {
            if let Received::Sample { value, meta, .. } = r
                && foreign(&meta)
                && let Some(v) = accept(value, drops, now_ns)
            {
                let s = v.into_inner();
                for e in self
                    .entities
                    .iter_mut()
                    .filter(|e| s.entity_id.addresses(&e.identity.entity_id))
                {
                    e.atmosphere_sample(&s, now_ns);
                    self.counters.atmosphere_samples += 1;
                }
            }
        }
        let mut siman: Vec<(u16, EntityIdentifier, EntityIdentifier, u32)> = Vec::new();
        while let Ok(Some((m, meta))) = self.freeze_r.try_recv() {
            if !foreign(&meta) {
                continue;
            }
            if let Some(v) = accept(m, drops, now_ns) {
                let m = v.into_inner();
                siman.push((
                    Acknowledge::ACK_STOP_FREEZE,
                    m.receiving_entity,
                    m.originating_entity,
                    m.request_id,
                ));
            }
        }
        while let Ok(Some((m, meta))) = self.resume_r.try_recv() {
            if !foreign(&meta) {
                continue;
            }
            if let Some(v) = accept(m, drops, now_ns) {
                let m = v.into_inner();
                siman.push((
                    Acknowledge::ACK_START_RESUME,
                    m.receiving_entity,
                    m.originating_entity,
                    m.request_id,
                ));
            }
        }
        while let Ok(Some((m, meta))) = self.remove_r.try_recv() {
            if !foreign(&meta) {
                continue;
            }
            if let Some(v) = accept(m, drops, now_ns) {
                let m = v.into_inner();
                siman.push((
                    Acknowledge::ACK_REMOVE_ENTITY,
                    m.receiving_entity,
                    m.originating_entity,
                    m.request_id,
                ));
            }
        }
        self.counters.dropped_invalid += drops.total() - before;
        for (kind, target, origin, request_id) in siman {
            let mine: Vec<usize> = (0..self.entities.len())
                .filter(|&i| target.addresses(&self.entities[i].identity.entity_id))
                .collect();
            if mine.is_empty() {
                continue;
            }
            let from = self.answering_id(&target);
            match kind {
                Acknowledge::ACK_STOP_FREEZE | Acknowledge::ACK_START_RESUME => {
                    let frozen = kind == Acknowledge::ACK_STOP_FREEZE;
                    for &i in &mine {
                        self.entities[i].set_frozen(frozen);
                    }
                    info!(target = %target, frozen, "simulation management");
                }
                _ => {
                    for &i in mine.iter().rev() {
                        let e = self.entities.remove(i);
                        self.mirrors.remove(i);
                        info!(entity = %e.identity.marking.as_str(), "removed by RemoveEntity");
                        self.dispose(&e.identity.entity_id);
                        self.removed.push(e.identity.entity_id);
                        self.counters.entities_removed += 1;
                    }
                }
            }
            self.ack(
                from,
                origin,
                request_id,
                kind,
                Acknowledge::RESPONSE_ABLE_TO_COMPLY,
            );
        }
    }

    fn dispose(&mut self, id: &EntityIdentifier) {
        if let Err(e) = self.aircraft_w.dispose(id) {
            debug!(error = %e, "dispose of /fom/aircraft failed");
        }
        if let Err(e) = self.flight_w.dispose(id) {
            debug!(error = %e, "dispose of /fom/flight_data failed");
        }
    }

    /// One frame at simulation time `now_ns` covering `frame_dt_s` (steps 1-4 of the
    /// module docs). An entity whose FDM fails is removed (and disposed), the others go
    /// on; the failures are returned.
    pub fn frame(&mut self, now_ns: i64, frame_dt_s: f64) -> Vec<AircraftFederateError> {
        self.poll_inputs(now_ns);
        let mut failures = Vec::new();
        let mut i = 0;
        while i < self.entities.len() {
            match self.entities[i].advance(frame_dt_s, now_ns) {
                Ok(_) => i += 1,
                Err(source) => {
                    let e = self.entities.remove(i);
                    self.mirrors.remove(i);
                    warn!(entity = %e.identity.marking.as_str(), error = %source, "FDM failed: entity removed");
                    self.dispose(&e.identity.entity_id);
                    self.counters.entities_removed += 1;
                    failures.push(AircraftFederateError::Step {
                        marking: e.identity.marking.as_str().to_string(),
                        source,
                    });
                }
            }
        }
        let fd_now = self.counters.frames % u64::from(self.options.flight_data_divider.max(1)) == 0;
        let mut tf = Vec::new();
        for (i, e) in self.entities.iter_mut().enumerate() {
            let record = e.aircraft(now_ns);
            if e.should_publish(&record, now_ns).is_some() {
                if let Some(k) = &self.keyless
                    && let Err(err) = k.aircraft_w.publish(record.clone())
                {
                    note_error(&mut self.counters, "keyless aircraft", &err);
                }
                match self.aircraft_w.publish(record.clone()) {
                    Ok(()) => {
                        e.mark_published(record, now_ns);
                        self.counters.aircraft_published += 1;
                    }
                    Err(err) => note_error(&mut self.counters, "aircraft", &err),
                }
            }
            if fd_now {
                let fd = e.flight_data(now_ns);
                if let Some(k) = &self.keyless
                    && let Err(err) = k.flight_w.publish(fd.clone())
                {
                    note_error(&mut self.counters, "keyless flight_data", &err);
                }
                match self.flight_w.publish(fd) {
                    Ok(()) => self.counters.flight_data_published += 1,
                    Err(err) => note_error(&mut self.counters, "flight_data", &err),
                }
            }
            if let (Some(m), Some(map)) = (&self.mirrors[i], &self.map) {
                let k = e.kinematics(now_ns);
                let child = base_link_frame(e.identity.marking.as_str());
                let _ = m.odom.publish(odometry(map, &k, &child));
                let _ = m.fix.publish(nav_sat_fix(&k, &child, &EarthModel::wgs84()));
                tf.push(transform_stamped(map, &k, &child));
            }
        }
        if let Some(w) = &self.tf_w
            && !tf.is_empty()
        {
            let _ = w.publish(tf2_msgs::TFMessage { transforms: tf });
        }
        self.counters.frames += 1;
        failures
    }

    /// Disposes every remaining instance ([`DISPOSE_ROUNDS`] times over
    /// [`DISPOSE_LINGER`]).
    pub fn shutdown(mut self) -> NodeCounters {
        let ids: Vec<EntityIdentifier> = self
            .entities
            .iter()
            .map(|e| e.identity.entity_id)
            .chain(self.removed.iter().copied())
            .collect();
        for round in 0..DISPOSE_ROUNDS {
            for id in &ids {
                self.dispose(id);
            }
            if round + 1 < DISPOSE_ROUNDS {
                std::thread::sleep(DISPOSE_LINGER / DISPOSE_ROUNDS);
            }
        }
        self.counters.clone()
    }
}

fn note_error(c: &mut NodeCounters, what: &str, e: &PublishError) {
    c.publish_errors += 1;
    if c.publish_errors.is_power_of_two() {
        warn!(topic = what, error = %e, count = c.publish_errors, "publish failed");
    }
}

/// What a run did.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Counters.
    pub counters: NodeCounters,
    /// Frame timing: step-time and jitter percentiles and overruns.
    pub timing: StatsReport,
}

/// Wall-clock now, ns since the Unix epoch.
pub fn unix_now_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

/// Runs `node` in real time at `rate_hz` until `shutdown` is set, every entity is gone,
/// or `max_frames` frames have run. Simulation time is wall-clock time (ns since the
/// Unix epoch) at each frame's release.
pub fn run(
    node: FederateNode,
    rate_hz: f64,
    shutdown: Arc<AtomicBool>,
    max_frames: Option<u64>,
) -> Result<RunSummary, AircraftFederateError> {
    run_with(node, rate_hz, shutdown, max_frames, |_, _, _| {})
}

/// [`run`], calling `after_frame(node, frame_index, t_s)` after every frame (`t_s`:
/// seconds since the run started), e.g. to write a CSV file.
pub fn run_with(
    mut node: FederateNode,
    rate_hz: f64,
    shutdown: Arc<AtomicBool>,
    max_frames: Option<u64>,
    mut after_frame: impl FnMut(&FederateNode, u64, f64),
) -> Result<RunSummary, AircraftFederateError> {
    let period = FramePeriod::from_hz(rate_hz)?;
    let frame_dt_s = period.nominal_ns() * 1e-9;
    // Peers that were there first get the first frame (see Federation::settle_discovery).
    let readers = node.fed.settle_discovery(
        START_DISCOVERY_MIN,
        START_DISCOVERY_QUIET,
        START_DISCOVERY_MAX,
    );
    info!(
        remote_readers = readers,
        "discovery settled; the frame clock starts"
    );
    let clock = MonotonicClock::new();
    let mut sched =
        FrameScheduler::start(clock, period, OverrunPolicy::CatchUp { max_late_frames: 2 });
    let epoch0 = unix_now_ns();
    let mut frames = 0u64;
    while !shutdown.load(Ordering::Relaxed)
        && node.has_entities()
        && max_frames.is_none_or(|m| frames < m)
    {
        let frame = sched.wait();
        let now_ns = epoch0 + frame.offset_ns as i64;
        for f in node.frame(now_ns, frame_dt_s) {
            warn!("{f}");
        }
        after_frame(&node, frames, frame.offset_ns as f64 * 1e-9);
        sched.finish(&frame);
        frames += 1;
    }
    let timing = sched.report();
    let counters = node.shutdown();
    Ok(RunSummary { counters, timing })
}

//! The exercise runner: one launch config flown end to end.
//!
//! # What runs where
//! By default everything runs in this process with one DDS participant (the
//! embedded default: nothing to install or start):
//!
//! - the **aircraft** of the launch config, as [`AircraftEntity`]s of one
//!   [`FederateNode`] (trimmed at their airborne start, or at rest on their gear);
//! - the **atmosphere federate**: every 0.1 s an `/fom/atmosphere` sample for each
//!   aircraft at its position (and for aircraft of other federates that joined), from
//!   the launch config's atmosphere, changed by the script's wind and turbulence events;
//! - the **exercise manager**: the [`ScriptEngine`] with its route and formation
//!   guidance. Each of its actions is applied to the local aircraft directly (once,
//!   deterministically: the node ignores what its own participant writes) and goes out
//!   as the object model's interaction — `AutopilotCommand`, `PilotInput`, `StopFreeze`,
//!   `StartResume`, `CreateEntity`, `RemoveEntity` — so an external controller could do
//!   the same, and aircraft of other federates obey it;
//! - the **recorder**: every sample of the run, as written on the wire, into
//!   `OUT/recording.mcap` (and what other federates publish), plus one CSV per aircraft
//!   (the `fly` columns) and the pictures `OUT/tracks.png`, `OUT/profiles.png`.
//!
//! # Pacing
//! - [`Pacing::RealTime`]: fixed frames at the federation's rate on absolute deadlines
//!   (overruns are counted); simulation time is the launch config's `start_time` (or
//!   the wall clock at start) plus frames × period. Other federates can join: their
//!   aircraft appear in the table, the recording and the summary.
//! - [`Pacing::Fast`]: as fast as the machine goes, **without DDS traffic** (nothing
//!   outside can keep up with a run faster than real time); the interactions are still
//!   recorded on their topics, so the recording is the same kind of file.
//!
//! Engine failures have no interaction in the object model yet (see
//! [`super::script::EngineFailureCommand`]): they are applied to local aircraft only.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;
use tracing::{info, warn};

use super::AircraftObservation;
use super::config::{AircraftSpec, ExerciseSpec, StartSpec};
use super::route::{RouteProgress, distance_m};
use super::script::{ScriptAction, ScriptEngine, ScriptSummary, WireInteraction};
use crate::aircraft::{LoadOptions, VehicleModel};
use crate::autopilot::AutopilotGains;
use crate::dds::{KeyedReader, KeyedWriter, Received, Writer};
use crate::earth::Geodetic;
use crate::federate::aircraft::{AircraftFederateError, FederateNode, NodeOptions};
use crate::federate::entity::{AircraftEntity, EntityConfig, EntityError, FrameRecords};
use crate::federation::atmosphere::AtmosphereConfig;
use crate::federation::mapping::EntityIdentity;
use crate::federation::wire::{
    Aircraft, AtmosphereSample, AutopilotCommand, CreateEntity, EntityIdentifier, EntityType,
    FlightData, PilotInput, RemoveEntity, StartResume, StopFreeze,
};
use crate::fly::{CsvRecorder, FlyError};
use crate::input::InputError;
use crate::realtime::{
    FramePeriod, FrameScheduler, MonotonicClock, OverrunPolicy, RealtimeError, StatsReport,
};
use crate::record::plot::{self, PlotError, Track, TrackSample};
use crate::record::{RecordError, Recorder, RecordingSummary};

/// The simulation address the exercise manager sends its interactions from.
pub const MANAGER_ID: EntityIdentifier = EntityIdentifier::new(65_534, 65_534, 0);

/// How often the in-process atmosphere federate sends samples, Hz.
pub const ATMOSPHERE_RATE_HZ: f64 = 10.0;

/// How the exercise is paced.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pacing {
    /// Frames on wall-clock deadlines, on DDS.
    RealTime,
    /// As fast as possible, no DDS traffic.
    Fast,
}

/// How to run an exercise.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOptions {
    /// Pacing.
    pub pacing: Pacing,
    /// How long to run, s (overrides the launch config's duration).
    pub duration_s: Option<f64>,
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Rows per second in the per-aircraft CSV files (and track samples of the
    /// pictures).
    pub csv_rate_hz: f64,
    /// Physics step, s (frames are divided into whole steps).
    pub physics_dt_s: f64,
    /// DDS domain (overrides the launch config's).
    pub domain: Option<u16>,
    /// Draw `tracks.png` and `profiles.png` at the end.
    pub pictures: bool,
    /// Real time: print the live table every second.
    pub live_table: bool,
    /// Fast: print a progress bar.
    pub progress: bool,
    /// The launch config's aircraft and atmosphere are flown by federate processes of
    /// their own (`--spawn`, [`super::spawn`]): this process makes no entities for them
    /// and publishes no atmosphere; it waits for them to appear before starting.
    pub spawned: bool,
    /// Fast: a helper thread on a second core advances aircraft beside the frame loop
    /// ([`super::split`]). The results are the same either way.
    pub two_cores: bool,
    /// Real time: also publish and obey the keyless `/fom_keyless/*` mirrors (ROS 2
    /// Humble nodes); on when this or the launch config's `federation.ros2_keyless` is.
    pub ros2_keyless: bool,
    /// Real time: serve the exercise to web browsers and WebLVC clients on this
    /// address (`--weblvc`, [`crate::weblvc`]).
    pub weblvc: Option<String>,
}

impl RunOptions {
    /// The defaults for `pacing`, writing to `out_dir`.
    pub fn new(pacing: Pacing, out_dir: impl Into<PathBuf>) -> Self {
        Self {
            pacing,
            duration_s: None,
            out_dir: out_dir.into(),
            csv_rate_hz: 10.0,
            physics_dt_s: 1.0 / 120.0,
            domain: None,
            pictures: true,
            live_table: false,
            progress: false,
            spawned: false,
            two_cores: true,
            ros2_keyless: false,
            weblvc: None,
        }
    }
}

/// Why an exercise could not run (or finish).
#[derive(Debug, thiserror::Error)]
pub enum ExerciseError {
    /// An aircraft's model does not load.
    #[error("{file}: aircraft {marking}: model {model}: {source}")]
    Model {
        /// The launch config.
        file: String,
        /// The aircraft.
        marking: String,
        /// The model's path.
        model: String,
        /// Why.
        source: Box<InputError>,
    },
    /// An aircraft cannot be started (trim, ground start).
    #[error("{file}: {source}")]
    Entity {
        /// The launch config.
        file: String,
        /// Why.
        source: Box<EntityError>,
    },
    /// The federation cannot be joined or an endpoint created.
    #[error("{0}")]
    Federation(#[from] AircraftFederateError),
    /// A bad option.
    #[error("{0}")]
    Options(String),
    /// The frame rate.
    #[error("{0}")]
    Timing(#[from] RealtimeError),
    /// Writing an output file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Writing a CSV file.
    #[error("{0}")]
    Csv(#[from] FlyError),
    /// Writing the recording.
    #[error("recording: {0}")]
    Record(#[from] RecordError),
    /// Drawing the pictures.
    #[error("pictures: {0}")]
    Plot(#[from] PlotError),
}

/// One aircraft's record of the run.
#[derive(Debug, Clone, Serialize)]
pub struct AircraftSummary {
    /// Marking.
    pub marking: String,
    /// Entity id (`site.application.entity`).
    pub entity_id: String,
    /// Simulated by another federate (joined the exercise).
    pub external: bool,
    /// Distance flown over the ground, km.
    pub distance_km: f64,
    /// Highest altitude, m MSL.
    pub max_alt_m: f64,
    /// Lowest altitude, m MSL.
    pub min_alt_m: f64,
    /// Highest normal load factor, g.
    pub max_nz_g: f64,
    /// Lowest normal load factor, g.
    pub min_nz_g: f64,
    /// Route progress at the end, when it flew a route.
    pub route: Option<RouteProgress>,
    /// Largest route path error after capture (the first waypoint passed), m.
    pub max_path_error_m: Option<f64>,
    /// Removed during the run (RemoveEntity, or its FDM failed).
    pub removed: bool,
    /// Deadline overruns of the frames it was in (the process's frames: one loop
    /// runs every local aircraft).
    pub overruns: u64,
}

/// What an exercise did.
#[derive(Debug, Clone, Serialize)]
pub struct ExerciseSummary {
    /// The exercise's name.
    pub name: String,
    /// The launch config.
    pub file: String,
    /// `realtime` or `fast`.
    pub pacing: &'static str,
    /// Exercise time run, s.
    pub duration_s: f64,
    /// Frames run.
    pub frames: u64,
    /// Wall-clock time, s.
    pub wall_s: f64,
    /// Exercise seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Frames that missed their deadline (real time).
    pub overruns: u64,
    /// Frame timing (real time).
    pub timing: Option<StatsReport>,
    /// Every aircraft seen.
    pub aircraft: Vec<AircraftSummary>,
    /// What the scripts did.
    pub script: ScriptSummary,
    /// The recording.
    pub recording: RecordingSummary,
    /// Output files.
    pub files: Vec<PathBuf>,
    /// Aircraft whose FDM failed (they were removed; the exercise went on).
    pub failures: Vec<String>,
    /// Fast mode: aircraft-frames advanced by the helper thread on the second core (0:
    /// the run used one core).
    pub helper_aircraft_frames: u64,
    /// Aircraft of other federates joining, leaving (disposed), lost (nothing heard for
    /// the object model's 12 s) and rejoining, in order.
    pub federation_events: Vec<FederationEvent>,
}

/// What happened to an aircraft of another federate (real time on DDS).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FederationEvent {
    /// Exercise time, s.
    pub t_s: f64,
    /// Entity id (`site.application.entity`).
    pub entity_id: String,
    /// Marking.
    pub marking: String,
    /// `joined`, `left` (its federate disposed it), `lost` (its federate crashed or the
    /// network failed: nothing heard of it for 12 s, or its federate's DDS lease ran
    /// out, 10 s for aerofed's) or `rejoined`.
    pub event: &'static str,
}

/// Per-aircraft bookkeeping of the runner.
struct Tracked {
    marking: String,
    external: bool,
    track: Track,
    distance_m: f64,
    last_pos: Option<Geodetic>,
    max_alt_m: f64,
    min_alt_m: f64,
    max_nz_g: f64,
    min_nz_g: f64,
    max_path_error_m: Option<f64>,
    captured: bool,
    removed: bool,
    overruns: u64,
    last: Option<FlightData>,
    /// An external aircraft: when its last `/fom/aircraft` sample arrived (exercise ns);
    /// `None` before the first.
    last_heard_ns: Option<i64>,
}

impl Tracked {
    fn new(marking: &str, external: bool) -> Self {
        Self {
            marking: marking.to_string(),
            external,
            track: Track {
                marking: marking.to_string(),
                samples: Vec::new(),
            },
            distance_m: 0.0,
            last_pos: None,
            max_alt_m: f64::NEG_INFINITY,
            min_alt_m: f64::INFINITY,
            max_nz_g: f64::NEG_INFINITY,
            min_nz_g: f64::INFINITY,
            max_path_error_m: None,
            captured: false,
            removed: false,
            overruns: 0,
            last: None,
            last_heard_ns: None,
        }
    }

    /// Takes a flight-data record into the statistics (every frame).
    fn observe(&mut self, fd: &FlightData) {
        self.max_alt_m = self.max_alt_m.max(fd.alt_msl_m);
        self.min_alt_m = self.min_alt_m.min(fd.alt_msl_m);
        let nz = f64::from(fd.load_factor_g);
        self.max_nz_g = self.max_nz_g.max(nz);
        self.min_nz_g = self.min_nz_g.min(nz);
        self.last = Some(fd.clone());
    }

    /// A track sample (at the CSV rate).
    fn sample(&mut self, t_s: f64, fd: &FlightData) {
        let p = Geodetic::from_deg(fd.latitude_deg, fd.longitude_deg, fd.alt_msl_m);
        if let Some(q) = &self.last_pos {
            self.distance_m += distance_m(q, &p);
        }
        self.last_pos = Some(p);
        self.track.samples.push(TrackSample {
            t_s,
            lat_deg: fd.latitude_deg,
            lon_deg: fd.longitude_deg,
            alt_m: fd.alt_msl_m,
            tas_mps: f64::from(fd.tas_mps),
            nz_g: f64::from(fd.load_factor_g),
        });
    }

    fn summary(&self, id: &EntityIdentifier, route: Option<RouteProgress>) -> AircraftSummary {
        let fin = |x: f64| if x.is_finite() { x } else { f64::NAN };
        AircraftSummary {
            marking: self.marking.clone(),
            entity_id: format!("{}.{}.{}", id.site, id.application, id.entity),
            external: self.external,
            distance_km: self.distance_m / 1000.0,
            max_alt_m: fin(self.max_alt_m),
            min_alt_m: fin(self.min_alt_m),
            max_nz_g: fin(self.max_nz_g),
            min_nz_g: fin(self.min_nz_g),
            route,
            max_path_error_m: self.max_path_error_m,
            removed: self.removed,
            overruns: self.overruns,
        }
    }
}

/// The DDS side of a real-time run.
struct Dds {
    node: FederateNode,
    atmosphere_w: KeyedWriter<AtmosphereSample>,
    autopilot_w: KeyedWriter<AutopilotCommand>,
    pilot_w: KeyedWriter<PilotInput>,
    freeze_w: Writer<StopFreeze>,
    resume_w: Writer<StartResume>,
    create_w: Writer<CreateEntity>,
    remove_w: Writer<RemoveEntity>,
    aircraft_r: KeyedReader<Aircraft>,
    flight_r: KeyedReader<FlightData>,
    /// This participant's GUID (the prefix identifies what it wrote itself).
    own: rustdds::GUID,
}

enum Backend {
    Local(Vec<AircraftEntity>),
    Dds(Box<Dds>),
}

impl Backend {
    fn entities(&self) -> &[AircraftEntity] {
        match self {
            Backend::Local(v) => v,
            Backend::Dds(d) => &d.node.entities,
        }
    }

    fn entities_mut(&mut self) -> &mut [AircraftEntity] {
        match self {
            Backend::Local(v) => v,
            Backend::Dds(d) => &mut d.node.entities,
        }
    }

    fn entity_mut(&mut self, id: &EntityIdentifier) -> Option<&mut AircraftEntity> {
        self.entities_mut()
            .iter_mut()
            .find(|e| e.identity.entity_id == *id)
    }

    fn add(&mut self, e: AircraftEntity) -> Result<(), ExerciseError> {
        match self {
            Backend::Local(v) => v.push(e),
            Backend::Dds(d) => d.node.add_entity(e)?,
        }
        Ok(())
    }

    fn remove(&mut self, id: &EntityIdentifier) -> bool {
        match self {
            Backend::Local(v) => {
                let n = v.len();
                v.retain(|e| e.identity.entity_id != *id);
                v.len() != n
            }
            Backend::Dds(d) => d.node.remove_entity(id).is_some(),
        }
    }
}

/// An exercise being run (see the module docs). [`Self::run`] drives it; tests may
/// call [`Self::frame`] themselves.
pub struct Exercise {
    spec: ExerciseSpec,
    options: RunOptions,
    backend: Backend,
    engine: ScriptEngine,
    atmosphere: AtmosphereConfig,
    /// The recording and the CSV files; `None` while lent to the helper thread.
    sink: Option<RecordSink>,
    /// Records of this frame not yet handed to the sink.
    queue: Vec<Queued>,
    tracked: BTreeMap<EntityIdentifier, Tracked>,
    frame_index: u64,
    period_ns: u64,
    frame_dt_s: f64,
    start_ns: i64,
    request_id: u32,
    csv_divider: u64,
    atmosphere_divider: u64,
    failures: Vec<String>,
    federation_events: Vec<FederationEvent>,
    files: Vec<PathBuf>,
    supervisor: Option<super::spawn::Supervisor>,
    /// Fast mode's helper thread, while a fast run is on.
    splitter: Option<super::split::FrameSplitter<RecordSink>>,
    /// What the helper thread advanced, once it has stopped.
    helper_aircraft_frames: u64,
    /// The WebLVC gateway (`--weblvc`).
    weblvc: Option<WebLvcLink>,
}

/// The exercise's WebLVC gateway: fed with every aircraft's records each frame; the
/// interactions its clients send are applied like the script's.
struct WebLvcLink {
    gateway: crate::weblvc::SharedGateway,
    server: crate::weblvc::WebLvcServer,
    /// Local aircraft given to the gateway last frame (to end the ones removed).
    local: Vec<EntityIdentifier>,
}

/// A recorded message other than the local aircraft's records (atmosphere samples,
/// interactions, external aircraft), with its log time.
trait Recordable: Send {
    fn write_to(
        &self,
        r: &mut Recorder,
        log_time_ns: u64,
    ) -> Result<(), crate::record::RecordError>;
}

impl<T: crate::federation::wire::FomTopic + Send + 'static> Recordable for T {
    fn write_to(
        &self,
        r: &mut Recorder,
        log_time_ns: u64,
    ) -> Result<(), crate::record::RecordError> {
        r.write(log_time_ns, self)
    }
}

/// Records the frame loop queues while the helper thread is still writing the last
/// queue, before it waits for the helper (a few hundred frames of 20 aircraft).
const MAX_QUEUED_RECORDS: usize = 8192;

/// One entry of the record queue, written in order.
// The queue is a reused `Vec`: the large variant is the common one, and boxing it
// would allocate for every record.
#[allow(clippy::large_enum_variant)]
enum Queued {
    /// A local aircraft's records of one frame, at its frame time (ns).
    Entity(EntityIdentifier, i64, FrameRecords),
    /// Any other message, at its log time (ns).
    Message(u64, Box<dyn Recordable>),
    /// A new aircraft's CSV file (created by the frame loop, written from here on).
    Csv(EntityIdentifier, CsvRecorder),
}

/// Where the records go: the recording and one CSV file per local aircraft. The frame
/// loop queues each frame's records ([`Queued`]) and hands the queue over once a frame;
/// on a fast run the sink is lent to the helper thread, which writes the queue while
/// the frame loop runs the next frame's scripts (see [`super::split`]).
struct RecordSink {
    recorder: Option<Recorder>,
    csv: BTreeMap<EntityIdentifier, CsvRecorder>,
    queue: Vec<Queued>,
    /// The first error writing a CSV file (the frame loop stops the run with it).
    error: Option<ExerciseError>,
}

impl RecordSink {
    /// Writes the queue (and empties it): each record to the recording, each row to its
    /// aircraft's CSV file. A recording error is logged and the run goes on (the CSV
    /// files still hold the flight); a CSV error is kept for the frame loop.
    fn write_queue(&mut self) {
        let Self {
            recorder,
            csv,
            queue,
            error,
        } = self;
        for q in queue.drain(..) {
            match q {
                Queued::Entity(id, now_ns, p) => {
                    if let Some(r) = recorder.as_mut() {
                        let t = now_ns.max(0) as u64;
                        if let Err(e) = r
                            .write(t, &p.aircraft)
                            .and_then(|_| r.write(t, &p.flight_data))
                        {
                            warn!(error = %e, "recording: sample not written");
                        }
                    }
                    if let Some(row) = p.row
                        && let Some(c) = csv.get_mut(&id)
                        && let Err(e) = c.write(&row)
                    {
                        error.get_or_insert(e.into());
                    }
                }
                Queued::Message(t, m) => {
                    if let Some(r) = recorder.as_mut()
                        && let Err(e) = m.write_to(r, t)
                    {
                        warn!(error = %e, "recording: sample not written");
                    }
                }
                Queued::Csv(id, c) => {
                    csv.insert(id, c);
                }
            }
        }
    }

    /// Takes `queue`'s entries (leaving it empty, with this sink's spare capacity).
    fn take_queue(&mut self, queue: &mut Vec<Queued>) {
        debug_assert!(self.queue.is_empty());
        std::mem::swap(&mut self.queue, queue);
    }

    /// The first CSV error, if any.
    fn check(&mut self) -> Result<(), ExerciseError> {
        self.error.take().map_or(Ok(()), Err)
    }
}

impl super::split::SideWork for RecordSink {
    fn run(&mut self) {
        self.write_queue();
    }
}

/// A loaded model and the autopilot gains for it (with its altitude-hold speed floor),
/// kept per model file for the life of the process: aircraft of one model share its tables
/// (clones share table data) and the stall-speed search runs once.
type CachedModel = (VehicleModel, AutopilotGains);

fn model_cache() -> &'static std::sync::Mutex<BTreeMap<PathBuf, CachedModel>> {
    static CACHE: std::sync::OnceLock<std::sync::Mutex<BTreeMap<PathBuf, CachedModel>>> =
        std::sync::OnceLock::new();
    CACHE.get_or_init(Default::default)
}

fn model_of(spec: &ExerciseSpec, a: &AircraftSpec) -> Result<CachedModel, ExerciseError> {
    let path = &a.model.path;
    if let Ok(cache) = model_cache().lock()
        && let Some(m) = cache.get(path)
    {
        return Ok(m.clone());
    }
    let model = crate::aircraft::load(path, &LoadOptions::default()).map_err(|source| {
        ExerciseError::Model {
            file: spec.path.display().to_string(),
            marking: a.marking.as_str().to_string(),
            model: path.display().to_string(),
            source: Box::new(source),
        }
    })?;
    let gains = crate::federate::entity::with_stall_floor(AutopilotGains::default(), &model);
    let entry = (model, gains);
    if let Ok(mut cache) = model_cache().lock() {
        cache.insert(path.clone(), entry.clone());
    }
    Ok(entry)
}

fn entity_type(m: &VehicleModel) -> EntityType {
    let t = m.dis_entity_type;
    EntityType {
        kind: t[0] as u8,
        domain: t[1] as u8,
        country: t[2],
        category: t[3] as u8,
        subcategory: t[4] as u8,
        specific: t[5] as u8,
        extra: t[6] as u8,
    }
}

/// Makes the entity of an aircraft of the launch config.
pub fn make_entity(
    spec: &ExerciseSpec,
    a: &AircraftSpec,
    physics_dt_s: f64,
) -> Result<AircraftEntity, ExerciseError> {
    let (model, gains) = model_of(spec, a)?;
    let identity = EntityIdentity {
        entity_id: a.entity_id,
        entity_type: entity_type(&model),
        marking: a.marking.clone(),
        force_id: a.force_id,
    };
    let config = EntityConfig {
        dt_s: physics_dt_s,
        // The script sends held inputs every 0.1 s; an external controller that falls
        // silent lets go of the stick and pedals after 2 s (no autopilot engages).
        input_hold_s: 2.0,
        ..EntityConfig::default()
    };
    let file = spec.path.display().to_string();
    let e = match &a.start {
        StartSpec::Airborne { .. } => {
            let init = a
                .initial_flight()
                .ok_or_else(|| ExerciseError::Options("airborne start without a flight".into()))?;
            AircraftEntity::new(identity, model, &init, config, gains)
        }
        StartSpec::OnGround {
            position,
            heading_rad,
            ..
        } => AircraftEntity::on_ground(identity, model, *position, *heading_rad, config, gains),
    };
    e.map_err(|source| ExerciseError::Entity {
        file,
        source: Box::new(source),
    })
}

/// Gives a new aircraft its atmosphere sample and starts it moving with the wind there.
pub fn start_in_air_mass(atmosphere: &AtmosphereConfig, e: &mut AircraftEntity, now_ns: i64) {
    let p = e.evaluation().geodetic();
    let s = atmosphere.sample_at(e.identity.entity_id, &p, now_ns);
    e.start_in_air_mass(&s, now_ns);
}

impl Exercise {
    /// Prepares `spec`: loads and trims (or grounds) every aircraft present at the
    /// start, joins the federation (real time), creates the output directory, the
    /// recording and the CSV files.
    pub fn new(spec: ExerciseSpec, options: RunOptions) -> Result<Self, ExerciseError> {
        if !(options.csv_rate_hz.is_finite() && options.csv_rate_hz > 0.0) {
            return Err(ExerciseError::Options(format!(
                "CSV rate {} Hz must be positive",
                options.csv_rate_hz
            )));
        }
        if let Some(d) = options.duration_s
            && !(d.is_finite() && d > 0.0)
        {
            return Err(ExerciseError::Options(format!(
                "--duration {d} s must be positive"
            )));
        }
        let period = FramePeriod::from_hz(spec.federation.rate_hz)?;
        let period_ns = period.offset_ns(1);
        let frame_dt_s = period_ns as f64 * 1e-9;
        if options.physics_dt_s > frame_dt_s * 1.000_001 {
            return Err(ExerciseError::Options(format!(
                "physics step {} s is longer than a frame ({frame_dt_s} s)",
                options.physics_dt_s
            )));
        }
        std::fs::create_dir_all(&options.out_dir).map_err(|source| ExerciseError::Io {
            path: options.out_dir.clone(),
            source,
        })?;
        let start_ns = spec.federation.start_time_unix_ns.unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_nanos() as i64)
                .unwrap_or(0)
        });
        let mut entities = Vec::with_capacity(spec.aircraft.len());
        if options.spawned && options.pacing == Pacing::Fast {
            return Err(ExerciseError::Options(
                "spawned federates run in real time: --spawn and --fast exclude each other".into(),
            ));
        }
        for a in spec.aircraft.iter().filter(|_| !options.spawned) {
            let mut e = make_entity(&spec, a, options.physics_dt_s)?;
            start_in_air_mass(&spec.atmosphere, &mut e, start_ns);
            entities.push(e);
        }
        let backend = match options.pacing {
            Pacing::Fast => Backend::Local(entities),
            Pacing::RealTime => {
                let domain = match options.domain.or(spec.federation.domain) {
                    Some(d) => d,
                    None => crate::dds::domain_id_from_env()
                        .map_err(|e| ExerciseError::Options(format!("ROS_DOMAIN_ID: {e}")))?,
                };
                let n = spec.all_aircraft().count().max(1) + 8;
                let mut node = FederateNode::join(NodeOptions {
                    domain,
                    node_name: format!(
                        "aerofed_exercise_{}",
                        sanitize(&spec.federation.name).replace('-', "_")
                    ),
                    expected_entities: n,
                    ros_mirror: false,
                    flight_data_divider: 1,
                    map_origin: Some(spec.federation.origin),
                })?;
                for e in entities {
                    node.add_entity(e)?;
                }
                if options.ros2_keyless || spec.federation.ros2_keyless {
                    node.enable_ros2_keyless()?;
                }
                let fed = node.federation();
                let map = |e: crate::dds::EndpointError| AircraftFederateError::from(e);
                let own = rustdds::RTPSEntity::guid(fed.participant());
                let dds = Dds {
                    atmosphere_w: fed.keyed_writer(n).map_err(map)?,
                    autopilot_w: fed.keyed_writer(n).map_err(map)?,
                    pilot_w: fed.keyed_writer(n).map_err(map)?,
                    freeze_w: fed.writer(n).map_err(map)?,
                    resume_w: fed.writer(n).map_err(map)?,
                    create_w: fed.writer(n).map_err(map)?,
                    remove_w: fed.writer(n).map_err(map)?,
                    aircraft_r: fed.keyed_reader(n).map_err(map)?,
                    flight_r: fed.keyed_reader(n).map_err(map)?,
                    own,
                    node,
                };
                Backend::Dds(Box::new(dds))
            }
        };
        let recording = options.out_dir.join("recording.mcap");
        let mut recorder = Recorder::create(&recording)?;
        let waypoints = waypoints(&spec);
        recorder.write_waypoints(&waypoints)?;
        let mut meta = BTreeMap::new();
        meta.insert("exercise".to_string(), spec.federation.name.clone());
        meta.insert("launch_config".to_string(), spec.path.display().to_string());
        recorder.write_metadata("aerofed.exercise", meta)?;
        let rate = spec.federation.rate_hz;
        let mut ex = Self {
            engine: ScriptEngine::new(&spec),
            atmosphere: spec.atmosphere.clone(),
            backend,
            sink: Some(RecordSink {
                recorder: Some(recorder),
                csv: BTreeMap::new(),
                queue: Vec::new(),
                error: None,
            }),
            queue: Vec::new(),
            tracked: BTreeMap::new(),
            frame_index: 0,
            period_ns,
            frame_dt_s,
            start_ns,
            request_id: 0,
            csv_divider: (rate / options.csv_rate_hz).round().max(1.0) as u64,
            atmosphere_divider: (rate / ATMOSPHERE_RATE_HZ).round().max(1.0) as u64,
            failures: Vec::new(),
            federation_events: Vec::new(),
            files: vec![recording],
            supervisor: None,
            splitter: None,
            helper_aircraft_frames: 0,
            weblvc: None,
            options,
            spec,
        };
        if let Some(addr) = ex.options.weblvc.clone() {
            if ex.options.pacing != Pacing::RealTime {
                return Err(ExerciseError::Options(
                    "--weblvc serves a real-time exercise: it excludes --fast".into(),
                ));
            }
            let gateway = crate::weblvc::Gateway::shared(crate::weblvc::GatewayConfig {
                sim_epoch_ns: Some(ex.start_ns),
                ..Default::default()
            });
            crate::weblvc::gateway::lock(&gateway).set_overlay(weblvc_overlay(&ex.spec));
            let server = crate::weblvc::WebLvcServer::start(
                &addr,
                gateway.clone(),
                crate::weblvc::ServerConfig::default(),
            )
            .map_err(|e| ExerciseError::Options(format!("--weblvc {addr}: {e}")))?;
            info!(url = %server.url(), "WebLVC gateway serving the exercise");
            ex.weblvc = Some(WebLvcLink {
                gateway,
                server,
                local: Vec::new(),
            });
        }
        let ids: Vec<(EntityIdentifier, String)> = ex
            .backend
            .entities()
            .iter()
            .map(|e| {
                (
                    e.identity.entity_id,
                    e.identity.marking.as_str().to_string(),
                )
            })
            .collect();
        for (id, m) in ids {
            ex.track(id, &m, false)?;
        }
        if ex.options.spawned {
            let spawned: Vec<(EntityIdentifier, String)> = ex
                .spec
                .aircraft
                .iter()
                .map(|a| (a.entity_id, a.marking.as_str().to_string()))
                .collect();
            for (id, m) in spawned {
                ex.track(id, &m, true)?;
                // Written by the federate process itself.
                let csv = ex.options.out_dir.join(super::spawn::csv_name(&m));
                ex.files.push(csv);
            }
        }
        Ok(ex)
    }

    fn track(
        &mut self,
        id: EntityIdentifier,
        marking: &str,
        external: bool,
    ) -> Result<(), ExerciseError> {
        if self.tracked.contains_key(&id) {
            return Ok(());
        }
        let name = format!(
            "{}{}.csv",
            sanitize(marking),
            if external { "-external" } else { "" }
        );
        let path = self.options.out_dir.join(name);
        if !external {
            let c = CsvRecorder::create(&path)?;
            self.files.push(path);
            self.queue.push(Queued::Csv(id, c));
        }
        self.tracked.insert(id, Tracked::new(marking, external));
        Ok(())
    }

    /// Hands the exercise the federate processes it supervises (`--spawn`): they are
    /// polled while it runs (an exit is reported and counted as a failure; the exercise
    /// goes on) and stopped when it ends.
    pub fn supervise(&mut self, s: super::spawn::Supervisor) {
        self.supervisor = Some(s);
    }

    /// The launch config.
    pub fn spec(&self) -> &ExerciseSpec {
        &self.spec
    }

    /// The script engine (its guidance state, fired events).
    pub fn engine(&self) -> &ScriptEngine {
        &self.engine
    }

    /// The local aircraft.
    pub fn entities(&self) -> &[AircraftEntity] {
        self.backend.entities()
    }

    /// Exercise time of the next frame, s.
    pub fn time_s(&self) -> f64 {
        self.frame_index as f64 * self.frame_dt_s
    }

    /// The run's duration, s, if it has one.
    pub fn duration_s(&self) -> Option<f64> {
        self.options.duration_s.or(self.spec.federation.duration_s)
    }

    fn next_request(&mut self) -> u32 {
        self.request_id = self.request_id.wrapping_add(1);
        self.request_id
    }

    fn record<T: crate::federation::wire::FomTopic + Clone + Send + 'static>(
        &mut self,
        now_ns: i64,
        msg: &T,
    ) {
        self.queue
            .push(Queued::Message(now_ns.max(0) as u64, Box::new(msg.clone())));
    }

    /// Hands this frame's queue to the sink: written here, or lent to the helper
    /// thread on a fast run on two cores (to be written while this thread goes on).
    /// Reports a CSV error of the queue written before.
    fn hand_over_records(&mut self) -> Result<(), ExerciseError> {
        let lent = match self.splitter.as_mut() {
            Some(s) if s.is_lent() => {
                // The helper may still be writing (zstd compresses a whole chunk at
                // once): records queue up here meanwhile, up to a bound.
                match s.try_reclaim() {
                    Some(sink) => Some(sink),
                    None if self.queue.len() < MAX_QUEUED_RECORDS => return Ok(()),
                    None => s.reclaim(),
                }
            }
            _ => None,
        };
        let mut sink = match lent.or_else(|| self.sink.take()) {
            Some(s) => s,
            None => return Err(ExerciseError::Options("recording already finished".into())),
        };
        let checked = sink.check();
        sink.take_queue(&mut self.queue);
        match self.splitter.as_mut() {
            Some(s) if checked.is_ok() => s.lend(sink),
            _ => {
                sink.write_queue();
                self.sink = Some(sink);
            }
        }
        checked
    }

    /// Takes the sink back from the helper thread (waiting for its writing) and stops
    /// the helper.
    fn stop_helper(&mut self) {
        if let Some(mut s) = self.splitter.take() {
            if let Some(sink) = s.reclaim() {
                self.sink = Some(sink);
            }
            self.helper_aircraft_frames = s.helper_aircraft_frames();
        }
    }

    /// One frame at exercise time [`Self::time_s`]: inputs from other federates,
    /// the aircraft advanced, records published and recorded, the atmosphere sent,
    /// the scripts run and their actions applied. Returns the aircraft whose FDM
    /// failed this frame (they are removed).
    pub fn frame(&mut self) -> Result<Vec<String>, ExerciseError> {
        let t_s = self.time_s();
        let now_ns = self.start_ns + (self.frame_index * self.period_ns) as i64;
        let csv_now = self.frame_index % self.csv_divider == 0;
        // 1. The aircraft (external inputs first, on DDS), and their records (local
        // aircraft: made by whichever core advanced them).
        let mut failed = Vec::new();
        let mut records = Vec::with_capacity(self.backend.entities().len());
        match &mut self.backend {
            Backend::Local(v) => {
                let outcomes: Vec<super::split::Outcome> = match self.splitter.as_mut() {
                    Some(s) => s.advance(v, self.frame_dt_s, now_ns, csv_now),
                    None => v
                        .iter_mut()
                        .map(|e| Some(e.advance_and_record(self.frame_dt_s, now_ns, csv_now)))
                        .collect(),
                };
                let mut outcomes = outcomes.into_iter();
                v.retain(|x| match outcomes.next().flatten() {
                    Some(Ok(r)) => {
                        records.push((x.identity.entity_id, r));
                        true
                    }
                    Some(Err(e)) => {
                        failed.push(format!("{}: {e}", x.identity.marking.as_str()));
                        false
                    }
                    None => unreachable!("aerofed internal bug: an aircraft was not advanced"),
                });
            }
            Backend::Dds(d) => {
                for f in d.node.frame(now_ns, self.frame_dt_s) {
                    failed.push(f.to_string());
                }
                records.extend(
                    d.node
                        .entities
                        .iter()
                        .map(|e| (e.identity.entity_id, e.records(now_ns, csv_now))),
                );
            }
        }
        for f in &failed {
            warn!("{f}: removed from the exercise");
        }
        self.failures.extend(failed.iter().cloned());
        // The last frame's records go to the sink (on a fast run, to the helper thread,
        // which writes them while this thread goes on with the frame).
        self.hand_over_records()?;
        // 2. Records of the local aircraft: recorded, observed, sampled.
        let mut observations = Vec::with_capacity(self.tracked.len());
        let present: Vec<EntityIdentifier> = records.iter().map(|r| r.0).collect();
        for (id, t) in self.tracked.iter_mut() {
            if !t.external && !t.removed && !present.contains(id) {
                t.removed = true;
            }
        }
        for (id, mut r) in records {
            let fd = &r.flight_data;
            observations.push(AircraftObservation::from_flight_data(fd));
            if let Some(t) = self.tracked.get_mut(&id) {
                t.observe(fd);
                if let Some(row) = r.row.as_mut() {
                    row[0] = t_s;
                    t.sample(t_s, fd);
                }
            }
            if let Some(w) = self.weblvc.as_mut() {
                let mut g = crate::weblvc::gateway::lock(&w.gateway);
                g.update_flight_data(&r.flight_data);
                g.update_aircraft(r.aircraft.clone(), crate::federate::aircraft::unix_now_ns());
            }
            self.queue.push(Queued::Entity(id, now_ns, r));
        }
        if let Some(w) = self.weblvc.as_mut() {
            let mut g = crate::weblvc::gateway::lock(&w.gateway);
            for id in w.local.iter().filter(|id| !present.contains(id)) {
                g.remove_object(id);
            }
            w.local.clone_from(&present);
        }
        // 3. Aircraft of other federates.
        self.poll_external(now_ns, t_s, csv_now)?;
        for (id, t) in &self.tracked {
            if t.external
                && !t.removed
                && let Some(fd) = &t.last
                && !present.contains(id)
            {
                observations.push(AircraftObservation::from_flight_data(fd));
            }
        }
        // 4. The atmosphere federate.
        if self.frame_index % self.atmosphere_divider == 0 && !self.options.spawned {
            self.send_atmosphere(now_ns);
        }
        // 5. The scripts.
        let actions = self.engine.tick(t_s, &observations);
        for a in actions {
            self.apply(a, now_ns)?;
        }
        // 6. What the WebLVC clients sent (validated by the gateway).
        self.weblvc_frame(now_ns)?;
        for (id, t) in self.tracked.iter_mut() {
            if let Some(err) = self.engine.path_error_m(id) {
                let captured = self
                    .engine
                    .route_progress(id)
                    .is_some_and(|p| p.legs_completed > 0);
                t.captured |= captured;
                if t.captured {
                    let m = t.max_path_error_m.get_or_insert(0.0);
                    *m = m.max(err.abs());
                }
            }
        }
        self.frame_index += 1;
        Ok(failed)
    }

    fn poll_external(&mut self, now_ns: i64, t_s: f64, csv_now: bool) -> Result<(), ExerciseError> {
        let Backend::Dds(d) = &mut self.backend else {
            return Ok(());
        };
        let own = d.own.prefix;
        let mut aircraft = Vec::new();
        let mut flights = Vec::new();
        let mut gone = Vec::new();
        while let Ok(Some(r)) = d.aircraft_r.try_recv() {
            match r {
                Received::Sample { value, meta, .. } if meta.writer.prefix != own => {
                    aircraft.push(value)
                }
                Received::Disposed { key, meta, reason } if meta.writer.prefix != own => {
                    gone.push((key, reason))
                }
                _ => {}
            }
        }
        while let Ok(Some(r)) = d.flight_r.try_recv() {
            if let Received::Sample { value, meta, .. } = r
                && meta.writer.prefix != own
            {
                flights.push(value);
            }
        }
        if let Some(w) = self.weblvc.as_ref() {
            let mut g = crate::weblvc::gateway::lock(&w.gateway);
            let wall = crate::federate::aircraft::unix_now_ns();
            for fd in &flights {
                g.update_flight_data(fd);
            }
            for a in &aircraft {
                g.update_aircraft(a.clone(), wall);
            }
            for (id, _) in &gone {
                g.remove_object(id);
            }
        }
        for a in aircraft {
            self.record(now_ns, &a);
            if crate::federation::validate::Validate::check(&a).is_err() {
                continue;
            }
            let id = a.entity_id;
            match self.tracked.get_mut(&id) {
                None => {
                    info!(entity = %id, marking = %a.marking.as_str(), "an aircraft of another federate joined");
                    self.track(id, a.marking.as_str(), true)?;
                    if let Some(t) = self.tracked.get_mut(&id) {
                        t.last_heard_ns = Some(now_ns);
                    }
                    self.federation_event(t_s, id, a.marking.as_str(), "joined");
                }
                Some(t) if t.external => {
                    t.last_heard_ns = Some(now_ns);
                    if t.removed {
                        t.removed = false;
                        info!(entity = %id, marking = %a.marking.as_str(), "an aircraft of another federate rejoined");
                        self.federation_event(t_s, id, a.marking.as_str(), "rejoined");
                    }
                }
                Some(_) => {}
            }
        }
        for fd in flights {
            self.record(now_ns, &fd);
            if !flight_data_plausible(&fd) {
                continue;
            }
            if let Some(t) = self.tracked.get_mut(&fd.entity_id)
                && t.external
            {
                t.observe(&fd);
                if csv_now {
                    t.sample(t_s, &fd);
                }
            }
        }
        for (id, reason) in gone {
            if let Some(t) = self.tracked.get_mut(&id)
                && t.external
                && !t.removed
            {
                t.removed = true;
                let marking = t.marking.clone();
                if reason == crate::dds::DisposeReason::Disposed {
                    info!(entity = %id, marking = %marking, "an aircraft of another federate left");
                    self.federation_event(t_s, id, &marking, "left");
                } else {
                    warn!(entity = %id, marking = %marking, "an aircraft of another federate was lost: its federate is gone from DDS");
                    self.federation_event(t_s, id, &marking, "lost");
                }
            }
        }
        // Nothing heard for the object model's entity timeout: the federate crashed or
        // the network failed. A later sample brings the aircraft back ("rejoined").
        let timeout_ns = (crate::federation::wire::ENTITY_TIMEOUT_S * 1e9) as i64;
        let lost: Vec<(EntityIdentifier, String)> = self
            .tracked
            .iter_mut()
            .filter(|(_, t)| {
                t.external && !t.removed && t.last_heard_ns.is_some_and(|h| now_ns - h > timeout_ns)
            })
            .map(|(id, t)| {
                t.removed = true;
                (*id, t.marking.clone())
            })
            .collect();
        for (id, marking) in lost {
            warn!(entity = %id, marking = %marking, "an aircraft of another federate was lost: nothing heard of it for 12 s");
            self.federation_event(t_s, id, &marking, "lost");
        }
        Ok(())
    }

    fn federation_event(
        &mut self,
        t_s: f64,
        id: EntityIdentifier,
        marking: &str,
        event: &'static str,
    ) {
        self.federation_events.push(FederationEvent {
            t_s,
            entity_id: format!("{}.{}.{}", id.site, id.application, id.entity),
            marking: marking.to_string(),
            event,
        });
    }

    fn send_atmosphere(&mut self, now_ns: i64) {
        let mut samples = Vec::new();
        for e in self.backend.entities() {
            let p = e.evaluation().geodetic();
            samples.push(self.atmosphere.sample_at(e.identity.entity_id, &p, now_ns));
        }
        for (id, t) in &self.tracked {
            if t.external
                && !t.removed
                && let Some(fd) = &t.last
            {
                let p = Geodetic::from_deg(fd.latitude_deg, fd.longitude_deg, fd.alt_msl_m);
                samples.push(self.atmosphere.sample_at(*id, &p, now_ns));
            }
        }
        samples.push(self.atmosphere.global_sample(now_ns));
        for s in samples {
            if let Some(e) = self.backend.entity_mut(&s.entity_id) {
                e.atmosphere_sample(&s, now_ns);
            }
            if let Backend::Dds(d) = &self.backend
                && let Err(e) = d.atmosphere_w.publish(s.clone())
            {
                warn!(error = %e, "atmosphere sample not written");
            }
            self.record(now_ns, &s);
        }
    }

    /// Applies one script action: directly to a local aircraft, and as its
    /// interaction on DDS and in the recording.
    fn apply(&mut self, action: ScriptAction, now_ns: i64) -> Result<(), ExerciseError> {
        if action.apply_to_atmosphere(&mut self.atmosphere) {
            if self.options.spawned {
                warn!(
                    ?action,
                    "not applied: the atmosphere federate is a process of its own and no \
                     interaction of the object model carries a weather change"
                );
            } else {
                info!(?action, "atmosphere changed");
            }
            return Ok(());
        }
        if let ScriptAction::AddAircraft(a) = &action {
            let mut e = make_entity(&self.spec, a, self.options.physics_dt_s)?;
            start_in_air_mass(&self.atmosphere, &mut e, now_ns);
            info!(entity = %a.entity_id, marking = %a.marking.as_str(), "aircraft added");
            self.backend.add(e)?;
            self.track(a.entity_id, a.marking.as_str(), false)?;
        }
        let request = self.next_request();
        let Some(wire) = action.to_wire(MANAGER_ID, request, now_ns) else {
            return Ok(());
        };
        self.apply_wire(wire, now_ns)
    }

    /// Applies one interaction: to the local aircraft it addresses, on DDS, in the
    /// recording.
    fn apply_wire(&mut self, wire: WireInteraction, now_ns: i64) -> Result<(), ExerciseError> {
        let dds = match &self.backend {
            Backend::Dds(d) => Some(d),
            Backend::Local(_) => None,
        };
        let mut sent: Result<(), crate::dds::PublishError> = Ok(());
        match &wire {
            WireInteraction::Autopilot(c) => {
                if let Some(d) = dds {
                    sent = d.autopilot_w.publish(c.clone());
                }
                if let Some(e) = self.backend.entity_mut(&c.target) {
                    e.autopilot_command(c);
                }
                self.record(now_ns, c);
            }
            WireInteraction::PilotInput(p) => {
                if let Some(d) = dds {
                    sent = d.pilot_w.publish(p.clone());
                }
                if let Some(e) = self.backend.entity_mut(&p.target) {
                    e.pilot_input(p, now_ns);
                }
                self.record(now_ns, p);
            }
            WireInteraction::StopFreeze(m) => {
                if let Some(d) = dds {
                    sent = d.freeze_w.publish(m.clone());
                }
                for e in self.backend.entities_mut() {
                    if m.receiving_entity.addresses(&e.identity.entity_id) {
                        e.set_frozen(true);
                    }
                }
                self.record(now_ns, m);
            }
            WireInteraction::StartResume(m) => {
                if let Some(d) = dds {
                    sent = d.resume_w.publish(m.clone());
                }
                for e in self.backend.entities_mut() {
                    if m.receiving_entity.addresses(&e.identity.entity_id) {
                        e.set_frozen(false);
                    }
                }
                self.record(now_ns, m);
            }
            WireInteraction::CreateEntity(m) => {
                if let Some(d) = dds {
                    sent = d.create_w.publish(m.clone());
                }
                self.record(now_ns, m);
            }
            WireInteraction::RemoveEntity(m) => {
                if let Some(d) = dds {
                    sent = d.remove_w.publish(m.clone());
                }
                if self.backend.remove(&m.receiving_entity) {
                    info!(entity = %m.receiving_entity, "aircraft removed");
                    if let Some(t) = self.tracked.get_mut(&m.receiving_entity) {
                        t.removed = true;
                    }
                }
                self.record(now_ns, m);
            }
            WireInteraction::EngineFailure(c) => {
                let idx = usize::from(c.engine_index);
                match self.backend.entity_mut(&c.target) {
                    Some(e) => {
                        if !e.set_engine(idx, !c.failed, c.feather) {
                            warn!(entity = %c.target, engine = idx + 1, "no such engine");
                        } else {
                            info!(entity = %c.target, engine = idx + 1, failed = c.failed, feather = c.feather, "engine");
                        }
                    }
                    None => warn!(
                        entity = %c.target,
                        "engine failure for an aircraft of another federate: no interaction carries it yet"
                    ),
                }
            }
        }
        if let Err(e) = sent {
            warn!(error = %e, "interaction not written");
        }
        Ok(())
    }

    /// The live view's URL when the exercise serves WebLVC (`--weblvc`).
    pub fn weblvc_url(&self) -> Option<String> {
        self.weblvc.as_ref().map(|w| w.server.url())
    }

    /// Gives the gateway its periodic work and applies what its clients sent.
    fn weblvc_frame(&mut self, now_ns: i64) -> Result<(), ExerciseError> {
        use crate::weblvc::interaction::FedInteraction;
        let Some(w) = self.weblvc.as_ref() else {
            return Ok(());
        };
        let outbox = {
            let mut g = crate::weblvc::gateway::lock(&w.gateway);
            if self.frame_index % 6 == 0 {
                g.tick(crate::federate::aircraft::unix_now_ns());
            }
            g.take_outbox()
        };
        for (client, i) in outbox {
            info!(
                client,
                interaction = i.interaction_type(),
                "WebLVC client interaction"
            );
            let wire = match i {
                FedInteraction::Autopilot(c) => WireInteraction::Autopilot(c),
                FedInteraction::PilotInput(p) => WireInteraction::PilotInput(p),
                FedInteraction::StopFreeze(m) => WireInteraction::StopFreeze(m),
                FedInteraction::StartResume(m) => WireInteraction::StartResume(m),
                FedInteraction::CreateEntity(m) => WireInteraction::CreateEntity(m),
                FedInteraction::RemoveEntity(m) => WireInteraction::RemoveEntity(m),
                FedInteraction::Acknowledge(m) => {
                    // The exercise asks nothing a client could answer: recorded only.
                    self.record(now_ns, &m);
                    continue;
                }
            };
            self.apply_wire(wire, now_ns)?;
        }
        Ok(())
    }

    /// Runs frames until the duration has passed or `shutdown` is set, then
    /// finishes the outputs.
    pub fn run(mut self, shutdown: &Arc<AtomicBool>) -> Result<ExerciseSummary, ExerciseError> {
        let duration = self.duration_s();
        if self.options.pacing == Pacing::Fast && duration.is_none() {
            return Err(ExerciseError::Options(
                "--fast needs a duration (--duration, or duration in [federation])".into(),
            ));
        }
        let frames_total = duration.map(|d| (d / self.frame_dt_s).round() as u64);
        let wall0 = std::time::Instant::now();
        let mut timing = None;
        let mut last_flush = wall0;
        let mut last_screen = wall0;
        let mut table_lines = 0usize;
        match self.options.pacing {
            Pacing::Fast => {
                // A helper that spins only pays where it has a core of its own.
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                if self.options.two_cores && cores >= 2 && matches!(self.backend, Backend::Local(_))
                {
                    match super::split::FrameSplitter::start() {
                        Ok(s) => self.splitter = Some(s),
                        Err(e) => warn!(error = %e, "no helper thread: fast mode on one core"),
                    }
                }
                while frames_total.is_none_or(|n| self.frame_index < n)
                    && !shutdown.load(Ordering::Relaxed)
                {
                    self.frame()?;
                    if self.frame_index % 64 == 0 {
                        let now = std::time::Instant::now();
                        if self.options.progress
                            && now.duration_since(last_screen).as_secs_f64() > 0.25
                        {
                            progress_bar(self.time_s(), duration, wall0.elapsed().as_secs_f64());
                            last_screen = now;
                        }
                    }
                }
                // The helper spins while it waits: stop it before the pictures (once it
                // has written what it holds).
                self.stop_helper();
                if self.options.progress {
                    progress_bar(self.time_s(), duration, wall0.elapsed().as_secs_f64());
                    eprintln!();
                }
            }
            Pacing::RealTime => {
                if self.options.spawned {
                    self.wait_for_spawned(shutdown);
                } else if let Backend::Dds(d) = &mut self.backend {
                    // Peers that were there first get the first frame.
                    use crate::federate::aircraft as fa;
                    let readers = d.node.federation().settle_discovery(
                        fa::START_DISCOVERY_MIN,
                        fa::START_DISCOVERY_QUIET,
                        fa::START_DISCOVERY_MAX,
                    );
                    info!(
                        remote_readers = readers,
                        "discovery settled; the clock starts"
                    );
                }
                let period = FramePeriod::from_ns(self.period_ns)?;
                let mut sched = FrameScheduler::start(
                    MonotonicClock::new(),
                    period,
                    OverrunPolicy::CatchUp { max_late_frames: 2 },
                );
                while frames_total.is_none_or(|n| self.frame_index < n)
                    && !shutdown.load(Ordering::Relaxed)
                {
                    let f = sched.wait();
                    // Simulation time follows the frame count (skipped releases are
                    // not simulated twice: the exercise runs late, not wrong).
                    self.frame()?;
                    let end = sched.finish(&f);
                    if end.overrun {
                        for t in self
                            .tracked
                            .values_mut()
                            .filter(|t| !t.external && !t.removed)
                        {
                            t.overruns += 1;
                        }
                    }
                    let now = std::time::Instant::now();
                    if self.frame_index % 30 == 0
                        && let Some(sup) = self.supervisor.as_mut()
                    {
                        for m in sup.poll() {
                            warn!("{m}; the exercise goes on");
                            self.failures.push(m);
                        }
                    }
                    if now.duration_since(last_flush).as_secs_f64() > 5.0 {
                        if let Some(r) = self.sink.as_mut().and_then(|s| s.recorder.as_mut())
                            && let Err(e) = r.flush()
                        {
                            warn!(error = %e, "recording: flush failed");
                        }
                        last_flush = now;
                    }
                    if self.options.live_table
                        && now.duration_since(last_screen).as_secs_f64() >= 1.0
                    {
                        let text = self.table(sched.report().overruns);
                        table_lines = redraw(&text, table_lines);
                        last_screen = now;
                    }
                }
                timing = Some(sched.report());
            }
        }
        let wall_s = wall0.elapsed().as_secs_f64();
        if let Some(mut sup) = self.supervisor.take() {
            let exited = sup.poll();
            let stopped = sup.stop(std::time::Duration::from_secs(5));
            for m in exited.into_iter().chain(stopped) {
                warn!("{m}");
                self.failures.push(m);
            }
        }
        self.finish(wall_s, timing)
    }

    /// Before the clock starts: waits (up to 60 s: model load, trim and DDS discovery)
    /// until every spawned aircraft has published its flight data, so the scripts'
    /// time zero is the same for all of them.
    fn wait_for_spawned(&mut self, shutdown: &Arc<AtomicBool>) {
        let t0 = std::time::Instant::now();
        let now_ns = self.start_ns;
        loop {
            if let Err(e) = self.poll_external(now_ns, 0.0, false) {
                warn!(error = %e, "reading the spawned federates");
            }
            let missing: Vec<String> = self
                .tracked
                .values()
                .filter(|t| t.external && t.last.is_none())
                .map(|t| t.marking.clone())
                .collect();
            if missing.is_empty() {
                info!(
                    wait_s = t0.elapsed().as_secs_f64(),
                    "every spawned aircraft is up"
                );
                return;
            }
            if let Some(sup) = self.supervisor.as_mut() {
                for m in sup.poll() {
                    warn!("{m}");
                    self.failures.push(m);
                }
            }
            if t0.elapsed().as_secs_f64() > 60.0 || shutdown.load(Ordering::Relaxed) {
                let m = format!(
                    "spawned aircraft not heard from within 60 s: {}; starting without them",
                    missing.join(", ")
                );
                warn!("{m}");
                self.failures.push(m);
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
    }

    /// The live table: one row per aircraft.
    pub fn table(&self, overruns: u64) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}  t = {:8.1} s  overruns {}",
            self.spec.federation.name,
            self.time_s(),
            overruns
        );
        let _ = writeln!(
            s,
            "{:<12} {:<12} {:>9} {:>8} {:>7} {:<16} {:>8}",
            "entity", "marking", "alt ft", "KTAS", "hdg", "autopilot", "overruns"
        );
        for (id, t) in &self.tracked {
            let Some(fd) = &t.last else { continue };
            let mode = if t.external {
                "(external)".to_string()
            } else if t.removed {
                "(removed)".to_string()
            } else {
                self.backend
                    .entities()
                    .iter()
                    .find(|e| e.identity.entity_id == *id)
                    .map(|e| {
                        let m = e.autopilot.modes;
                        let mut v = Vec::new();
                        if self.engine.route_progress(id).is_some() {
                            v.push("RTE");
                        } else if self.engine.station_error(id).is_some() {
                            v.push("FORM");
                        }
                        if m.heading {
                            v.push("HDG");
                        }
                        if m.altitude {
                            v.push("ALT");
                        } else if m.vertical_speed {
                            v.push("VS");
                        }
                        if m.airspeed {
                            v.push("SPD");
                        }
                        if e.appearance.is_frozen {
                            v.push("FROZEN");
                        }
                        if v.is_empty() {
                            "manual".to_string()
                        } else {
                            v.join(" ")
                        }
                    })
                    .unwrap_or_default()
            };
            let _ = writeln!(
                s,
                "{:<12} {:<12} {:>9.0} {:>8.1} {:>7.1} {:<16} {:>8}",
                format!("{}.{}.{}", id.site, id.application, id.entity),
                t.marking,
                fd.alt_msl_m / crate::units::M_PER_FT,
                f64::from(fd.tas_mps) / crate::units::MPS_PER_KT,
                f64::from(fd.heading_true_rad)
                    .to_degrees()
                    .rem_euclid(360.0),
                mode,
                t.overruns
            );
        }
        s
    }

    fn finish(
        mut self,
        wall_s: f64,
        timing: Option<StatsReport>,
    ) -> Result<ExerciseSummary, ExerciseError> {
        self.stop_helper();
        self.hand_over_records()?;
        let Some(mut sink) = self.sink.take() else {
            return Err(ExerciseError::Options("recording already finished".into()));
        };
        sink.check()?;
        let recording = match sink.recorder.take() {
            Some(r) => r.finish()?,
            None => return Err(ExerciseError::Options("recording already finished".into())),
        };
        for c in std::mem::take(&mut sink.csv).into_values() {
            c.finish()?;
        }
        let mut aircraft = Vec::new();
        let mut tracks = Vec::new();
        for (id, t) in self.tracked.iter_mut() {
            aircraft.push(t.summary(id, self.engine.route_progress(id)));
            tracks.push(t.track.clone());
        }
        if self.options.pictures && tracks.iter().any(|t| !t.samples.is_empty()) {
            let tp = self.options.out_dir.join("tracks.png");
            let pp = self.options.out_dir.join("profiles.png");
            plot::draw_tracks(&tp, &tracks, &waypoints(&self.spec))?;
            plot::draw_profiles(&pp, &tracks)?;
            self.files.push(tp);
            self.files.push(pp);
        }
        let duration_s = self.time_s();
        let overruns = timing.as_ref().map_or(0, |t| t.overruns);
        let summary = ExerciseSummary {
            name: self.spec.federation.name.clone(),
            file: self.spec.path.display().to_string(),
            pacing: match self.options.pacing {
                Pacing::Fast => "fast",
                Pacing::RealTime => "realtime",
            },
            duration_s,
            frames: self.frame_index,
            wall_s,
            real_time_factor: if wall_s > 0.0 {
                duration_s / wall_s
            } else {
                f64::INFINITY
            },
            overruns,
            timing,
            aircraft,
            script: self.engine.summary(),
            recording,
            files: self.files.clone(),
            failures: self.failures.clone(),
            helper_aircraft_frames: self.helper_aircraft_frames,
            federation_events: self.federation_events.clone(),
        };
        let path = self.options.out_dir.join("summary.json");
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| ExerciseError::Options(format!("summary: {e}")))?;
        std::fs::write(&path, json).map_err(|source| ExerciseError::Io {
            path: path.clone(),
            source,
        })?;
        let mut summary = summary;
        summary.files.push(path);
        if let Backend::Dds(d) = self.backend {
            // The exercise's own endpoints go first, while their participant (in the
            // node) still runs; then the node disposes its aircraft and leaves.
            let Dds {
                node,
                atmosphere_w,
                autopilot_w,
                pilot_w,
                freeze_w,
                resume_w,
                create_w,
                remove_w,
                aircraft_r,
                flight_r,
                own: _,
            } = *d;
            drop((atmosphere_w, autopilot_w, pilot_w, freeze_w, resume_w));
            drop((create_w, remove_w, aircraft_r, flight_r));
            node.shutdown();
        }
        Ok(summary)
    }
}

/// Whether another federate's flight data can be shown and used by the guidance
/// (finite, on the earth; the rest of the record is only displayed).
fn flight_data_plausible(fd: &FlightData) -> bool {
    fd.latitude_deg.is_finite()
        && fd.latitude_deg.abs() <= 90.0
        && fd.longitude_deg.is_finite()
        && fd.longitude_deg.abs() <= 180.0
        && fd.alt_msl_m.is_finite()
        && fd.alt_msl_m.abs() < 1.0e6
        && fd.tas_mps.is_finite()
        && fd.heading_true_rad.is_finite()
        && fd.roll_rad.is_finite()
        && fd.load_factor_g.is_finite()
        && [
            fd.velocity_ned_mps.x,
            fd.velocity_ned_mps.y,
            fd.velocity_ned_mps.z,
        ]
        .iter()
        .all(|v| v.is_finite())
}

/// What the live view draws besides the aircraft: the routes (not the holds' own) and
/// the holds as racetracks.
pub fn weblvc_overlay(spec: &ExerciseSpec) -> serde_json::Value {
    use serde_json::json;
    let holds: Vec<&str> = spec.holds.iter().map(|h| h.name.as_str()).collect();
    let routes: Vec<serde_json::Value> = spec
        .routes
        .iter()
        .filter(|r| !holds.contains(&r.name.as_str()))
        .map(|r| {
            let wps: Vec<serde_json::Value> = r
                .waypoints
                .iter()
                .map(|w| {
                    let p = w.position();
                    json!({"name": w.name, "lat": p.lat_rad.to_degrees(), "lon": p.lon_rad.to_degrees()})
                })
                .collect();
            json!({"name": r.name, "closed": r.closed, "waypoints": wps})
        })
        .collect();
    let hold_list: Vec<serde_json::Value> = spec
        .holds
        .iter()
        .map(|h| {
            json!({
                "name": h.name,
                "lat": h.fix.lat_rad.to_degrees(),
                "lon": h.fix.lon_rad.to_degrees(),
                "inbound_deg": h.inbound_course_rad.to_degrees(),
                "leg_m": h.leg_m,
                "radius_m": h.radius_m,
                "right": h.turn == super::route::TurnDirection::Right,
            })
        })
        .collect();
    json!({"exercise": spec.federation.name, "routes": routes, "holds": hold_list})
}

/// The waypoints of every route and hold, for the track picture.
pub fn waypoints(spec: &ExerciseSpec) -> Vec<plot::Waypoint> {
    let mut out: Vec<plot::Waypoint> = Vec::new();
    for r in &spec.routes {
        for w in &r.waypoints {
            let p = w.position();
            if out
                .iter()
                .any(|o| o.name == w.name && (o.lat_deg - p.lat_rad.to_degrees()).abs() < 1e-9)
            {
                continue;
            }
            out.push(plot::Waypoint {
                name: w.name.clone(),
                lat_deg: p.lat_rad.to_degrees(),
                lon_deg: p.lon_rad.to_degrees(),
            });
        }
    }
    out
}

/// A file-name-safe version of a marking or name.
use super::spawn::sanitize;

fn progress_bar(t_s: f64, duration_s: Option<f64>, wall_s: f64) {
    use std::io::Write;
    let Some(d) = duration_s else { return };
    let f = (t_s / d).clamp(0.0, 1.0);
    let n = 30;
    let filled = (f * n as f64).round() as usize;
    let speed = if wall_s > 0.0 { t_s / wall_s } else { 0.0 };
    let mut err = std::io::stderr();
    let _ = write!(
        err,
        "\r[{}{}] {:5.1} %  t = {:7.1} / {:.0} s  {:7.1}x real time",
        "=".repeat(filled),
        " ".repeat(n - filled),
        100.0 * f,
        t_s,
        d,
        speed
    );
    let _ = err.flush();
}

/// Redraws `text` over the previous `lines` lines of the terminal; returns its lines.
fn redraw(text: &str, lines: usize) -> usize {
    use std::io::Write;
    let mut out = std::io::stdout();
    if lines > 0 {
        let _ = write!(out, "\x1b[{lines}A");
    }
    for l in text.lines() {
        let _ = writeln!(out, "\x1b[2K{l}");
    }
    let _ = out.flush();
    text.lines().count()
}

/// Writes the summary as a text table.
pub fn summary_text(s: &ExerciseSummary) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{}: {:.1} s of exercise in {:.1} s ({:.1}x real time, {}), {} frames, {} overruns",
        s.name, s.duration_s, s.wall_s, s.real_time_factor, s.pacing, s.frames, s.overruns
    );
    let _ = writeln!(
        o,
        "{:<12} {:<12} {:>9} {:>9} {:>9} {:>7} {:>7} {:>14} {:>8}",
        "marking",
        "entity",
        "dist km",
        "max alt m",
        "min alt m",
        "max nz",
        "min nz",
        "route",
        "overruns"
    );
    for a in &s.aircraft {
        let route = a
            .route
            .map(|r| {
                format!(
                    "{} legs{}",
                    r.legs_completed,
                    if r.laps > 0 {
                        format!(", {} laps", r.laps)
                    } else {
                        String::new()
                    }
                )
            })
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            o,
            "{:<12} {:<12} {:>9.2} {:>9.1} {:>9.1} {:>7.2} {:>7.2} {:>14} {:>8}{}{}",
            a.marking,
            a.entity_id,
            a.distance_km,
            a.max_alt_m,
            a.min_alt_m,
            a.max_nz_g,
            a.min_nz_g,
            route,
            a.overruns,
            if a.external { "  (external)" } else { "" },
            if a.removed { "  (removed)" } else { "" }
        );
    }
    for f in &s.failures {
        let _ = writeln!(o, "FDM failure: {f}");
    }
    let _ = writeln!(
        o,
        "events fired: {} of {}; recording: {} messages",
        s.script.fired.len(),
        s.script.fired.len() + s.script.not_fired.len(),
        s.recording.messages
    );
    for f in &s.files {
        let _ = writeln!(o, "  {}", f.display());
    }
    o
}

/// The launch config's path for messages.
pub fn display(p: &Path) -> String {
    p.display().to_string()
}

//! The `aerofed` command line: a thin shell over the library.

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "aerofed",
    version,
    about = "A table-driven 6-DOF flight dynamics model and DDS federate"
)]
struct Cli {
    /// Log filter (as RUST_LOG): error, warn, info, debug, trace.
    #[arg(long, global = true, default_value = "warn")]
    log: String,
    /// The network DDS uses: an interface address or name (repeatable; default: every
    /// interface). For a host with several networks, or a test network namespace.
    #[arg(long = "dds-network", global = true, value_name = "ADDR|IFACE")]
    dds_network: Vec<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Runs an exercise from a launch config (launch-configs/*.toml): its aircraft, the
    /// atmosphere, the scripted events and guidance, the recorder — real time (on DDS)
    /// or as fast as possible. Writes OUT/recording.mcap, one CSV per aircraft,
    /// tracks.png, profiles.png and summary.json.
    Exercise(ExerciseArgs),
    /// Verification against independent references.
    #[command(subcommand)]
    Verify(VerifyCommand),
    /// Trims a model for a flight condition and prints the solution.
    Trim(TrimArgs),
    /// Trims, then flies one aircraft headless as fast as possible (CSV out).
    Fly(FlyArgs),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(BenchCommand),
    /// Model files.
    #[command(subcommand)]
    Model(ModelCommand),
    /// Point performance of an aircraft: maximum and cruise speeds, stall speeds, climb,
    /// single-engine climb, service ceiling, take-off ground roll.
    Performance {
        /// The vehicle file.
        #[arg(long)]
        model: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Federates that join a running federation.
    #[command(subcommand)]
    Federate(FederateCommand),
    /// Republishes a recording (MCAP) on DDS with its original timing, then disposes
    /// the instances it published. Stops cleanly on SIGINT/SIGTERM.
    Replay(ReplayArgs),
    /// Draws tracks.png and profiles.png from a recording (MCAP).
    Plot(PlotArgs),
    /// Records the /fom/* traffic of a DDS domain into an MCAP file until SIGINT/SIGTERM
    /// or --duration.
    Record(RecordArgs),
}

#[derive(Args)]
struct ExerciseArgs {
    /// The launch config (e.g. launch-configs/two-ship-formation.toml).
    file: PathBuf,
    /// Run as fast as possible (no DDS traffic; a progress bar).
    #[arg(long, conflicts_with = "realtime")]
    fast: bool,
    /// Run in real time on DDS (the default).
    #[arg(long)]
    realtime: bool,
    /// How long to run, s (default: the launch config's duration; real time without
    /// one: until SIGINT/SIGTERM).
    #[arg(long)]
    duration: Option<f64>,
    /// Output directory (default: out/<launch config name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Start the atmosphere and each aircraft federate as its own process, supervised.
    #[arg(long, conflicts_with = "fast")]
    spawn: bool,
    /// DDS domain id (default: the launch config's, else ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Rows per second of the per-aircraft CSV files.
    #[arg(long, default_value_t = 10.0)]
    csv_rate_hz: f64,
    /// Physics step, s.
    #[arg(long, default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// Do not draw tracks.png and profiles.png.
    #[arg(long)]
    no_pictures: bool,
    /// Fast mode: keep to one core (by default a helper thread on a second core
    /// advances aircraft beside the frame loop; the results are the same).
    #[arg(long, requires = "fast")]
    one_core: bool,
    /// Print summary.json to stdout instead of the text summary.
    #[arg(long)]
    json: bool,
    /// Real time: the aircraft also publish and obey the keyless /fom_keyless/* mirrors
    /// for ROS 2 Humble nodes (as `ros2_keyless = true` in the launch config's
    /// [federation], which is what --spawn's federates read).
    #[arg(long, conflicts_with_all = ["fast", "spawn"])]
    ros2_keyless: bool,
    /// Serve the exercise live to web browsers and WebLVC clients on this address
    /// (e.g. 127.0.0.1:8088): the live view at http://ADDR/, WebLVC at ws://ADDR/weblvc.
    #[arg(long, value_name = "ADDR", conflicts_with = "fast")]
    weblvc: Option<String>,
}

#[derive(Args)]
struct RecordArgs {
    /// The recording to write (e.g. OUT/recording.mcap).
    recording: PathBuf,
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Stop after this many seconds.
    #[arg(long)]
    duration: Option<f64>,
    /// Instances (aircraft) expected per topic (sizes the reader history).
    #[arg(long, default_value_t = 256)]
    instances: usize,
}

#[derive(Args)]
struct ReplayArgs {
    /// The recording (e.g. OUT/recording.mcap).
    recording: PathBuf,
    /// Time scale: 1 = as recorded, 10 = ten times faster.
    #[arg(long, default_value_t = 1.0)]
    speed: f64,
    /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Longest wait for readers to be discovered before the clock starts, s.
    #[arg(long, default_value_t = 2.0)]
    wait_readers_s: f64,
    /// Readers to wait for on every topic before the clock starts.
    #[arg(long, default_value_t = 1)]
    min_readers: usize,
}

#[derive(Args)]
struct PlotArgs {
    /// The recording (e.g. OUT/recording.mcap).
    recording: PathBuf,
    /// Directory for the pictures (default: the recording's directory).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Subcommand)]
enum ModelCommand {
    /// Loads and validates a vehicle file and prints a summary.
    Check {
        /// The vehicle file (tables/*.toml or an aircraft directory holding aircraft.toml).
        path: PathBuf,
        /// CG position, % MAC (models whose mass model takes it).
        #[arg(long)]
        cg_pct_mac: Option<f64>,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Times the full trimmed-flight step of a model.
    Step(BenchStepArgs),
    /// N aircraft in one federate process at the frame rate, a reader in a second
    /// process: overruns, frame-time percentiles, samples/s delivered, latency, and
    /// pilot input to the first published state that reflects it.
    Federate(BenchFederateArgs),
    /// The WebLVC gateway under load: N aircraft at the rate on DDS, the gateway as its own
    /// process, M WebSocket clients: updates/s and latency per client (p50, p99),
    /// gateway CPU; then the same with one client stalled.
    Weblvc(BenchWeblvcArgs),
    /// The reader process of `bench federate` (started by it).
    #[command(hide = true)]
    FederateReader {
        #[arg(long)]
        domain: u16,
        #[arg(long)]
        aircraft: usize,
        #[arg(long)]
        rate_hz: f64,
        #[arg(long)]
        seconds: f64,
    },
}

#[derive(Args)]
struct BenchFederateArgs {
    /// Number of aircraft.
    #[arg(long, default_value_t = 100)]
    aircraft: usize,
    /// Frame rate, Hz.
    #[arg(long, default_value_t = 60.0)]
    rate_hz: f64,
    /// Seconds to measure.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// The aircraft model.
    #[arg(long, default_value = "tables/f16")]
    model: PathBuf,
    /// DDS domain id.
    #[arg(long, default_value_t = 99)]
    domain: u16,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

// ---- weblvc (issue 14) ----
#[derive(Args)]
struct BenchWeblvcArgs {
    /// Aircraft published.
    #[arg(long, default_value_t = 500)]
    aircraft: usize,
    /// WebSocket clients.
    #[arg(long, default_value_t = 8)]
    clients: usize,
    /// Seconds per phase (all reading; one stalled).
    #[arg(long, default_value_t = 30.0)]
    seconds: f64,
    /// Publishing rate, Hz.
    #[arg(long, default_value_t = 60.0)]
    rate_hz: f64,
    /// DDS domain id.
    #[arg(long, default_value_t = 97)]
    domain: u16,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}
// ---- end weblvc ----

/// A flight condition on the command line.
#[derive(Args, Clone)]
#[command(group = clap::ArgGroup::new("alt").required(false).multiple(false))]
#[command(group = clap::ArgGroup::new("tas").required(false).multiple(false))]
struct Condition {
    /// Altitude above mean sea level, m.
    #[arg(long, group = "alt")]
    alt_m: Option<f64>,
    /// Altitude above mean sea level, ft.
    #[arg(long, group = "alt")]
    alt_ft: Option<f64>,
    /// True airspeed, m/s.
    #[arg(long, group = "tas")]
    tas_mps: Option<f64>,
    /// True airspeed, ft/s.
    #[arg(long, group = "tas")]
    tas_fps: Option<f64>,
    /// True airspeed, kt.
    #[arg(long, group = "tas")]
    tas_kt: Option<f64>,
    /// Flight-path angle, deg (+ climb).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    gamma_deg: f64,
    /// Turn rate, deg/s (+ right; 0 = straight).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    turn_rate_deg_s: f64,
    /// True heading, deg.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    heading_deg: f64,
    /// Latitude, deg.
    #[arg(long, default_value_t = 36.019_166_67, allow_negative_numbers = true)]
    lat_deg: f64,
    /// Longitude, deg.
    #[arg(long, default_value_t = -75.674_444_44, allow_negative_numbers = true)]
    lon_deg: f64,
    /// CG position, % MAC (models whose mass model takes it, such as the F-16).
    #[arg(long)]
    cg_pct_mac: Option<f64>,
    /// Trim only alpha, elevator and throttle (wings level, no sideslip, lateral controls
    /// centred), as NASA's F-16 package trims.
    #[arg(long)]
    longitudinal_only: bool,
    /// Hold the throttle at this value (0-1) and solve for the flight-path angle instead.
    #[arg(long)]
    throttle: Option<f64>,
    /// Flap deflection, deg.
    #[arg(long, default_value_t = 0.0)]
    flap_deg: f64,
    /// Engine (0-based) that is failed and feathered.
    #[arg(long)]
    engine_out: Option<usize>,
}

#[derive(Args)]
struct TrimArgs {
    /// The vehicle file.
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    condition: Condition,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct FlyArgs {
    /// The vehicle file.
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    condition: Condition,
    /// Duration, s.
    #[arg(long)]
    duration: f64,
    /// Integration step, s.
    #[arg(long, default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// Write the flight record here (columns: time_s, lat_deg, ..., nz_g).
    #[arg(long)]
    csv: Option<PathBuf>,
}

#[derive(Args)]
struct BenchStepArgs {
    /// The vehicle file.
    #[arg(long)]
    model: PathBuf,
    #[command(flatten)]
    condition: Condition,
    /// Integration step, s.
    #[arg(long, default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// Steps per timed repeat.
    #[arg(long, default_value_t = 20_000)]
    steps: usize,
    /// Timed repeats (the median is reported).
    #[arg(long, default_value_t = 15)]
    repeats: usize,
    /// Time the step at rest on a runway (gear in contact, engines idling) instead of
    /// trimmed in the air.
    #[arg(long)]
    on_ground: bool,
    /// Dryden turbulence during the timed steps.
    #[arg(long, value_enum)]
    turbulence: Option<TurbulenceArg>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum TurbulenceArg {
    Light,
    Moderate,
    Severe,
}

impl From<TurbulenceArg> for aerofed::environment::turbulence::Severity {
    fn from(t: TurbulenceArg) -> Self {
        use aerofed::environment::turbulence::Severity;
        match t {
            TurbulenceArg::Light => Severity::Light,
            TurbulenceArg::Moderate => Severity::Moderate,
            TurbulenceArg::Severe => Severity::Severe,
        }
    }
}

#[derive(Subcommand)]
enum FederateCommand {
    /// The atmosphere federate: publishes /fom/atmosphere for every aircraft on
    /// /fom/aircraft, plus a global sample. Stops cleanly on SIGINT/SIGTERM.
    Atmosphere(AtmosphereArgs),
    /// An aircraft federate: trims at the initial condition, then flies in real time,
    /// publishing /fom/aircraft and /fom/flight_data and obeying /fom/pilot_input,
    /// /fom/autopilot, /fom/atmosphere and SIMAN. Stops cleanly on SIGINT/SIGTERM or
    /// RemoveEntity.
    Aircraft(AircraftArgs),
    /// One aircraft of a launch config as its own federate (what `aerofed exercise
    /// --spawn` starts): made exactly as the exercise makes it (start, autopilot,
    /// runway), flown in real time like `federate aircraft`, its CSV written alongside.
    ExerciseAircraft(ExerciseAircraftArgs),
    /// The WebLVC gateway: serves the federation to web browsers and WebLVC clients
    /// (JSON over WebSocket at ws://HOST:PORT/weblvc) and the live view at
    /// http://HOST:PORT/. Stops cleanly on SIGINT/SIGTERM.
    Weblvc(WeblvcArgs),
}

// ---- weblvc (issue 14) ----
#[derive(Args)]
struct WeblvcArgs {
    /// Address to listen on (loopback unless told otherwise).
    #[arg(long, default_value = "127.0.0.1:8088")]
    listen: String,
    /// DDS domain id (default: env ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Most WebSocket clients at once.
    #[arg(long, default_value_t = 32)]
    max_clients: usize,
    /// An origin allowed to open the WebSocket besides the page's own (e.g.
    /// http://sim.lan:8088; * allows any). Repeatable.
    #[arg(long = "allow-origin")]
    allow_origin: Vec<String>,
    /// Aircraft expected (sizes the DDS readers' history).
    #[arg(long, default_value_t = 256)]
    instances: usize,
}
// ---- end weblvc ----

#[derive(Args)]
struct ExerciseAircraftArgs {
    /// The launch config.
    #[arg(long)]
    exercise: PathBuf,
    /// The marking of the aircraft to fly (an [[aircraft]] of the launch config).
    #[arg(long)]
    aircraft: String,
    /// DDS domain id (default: the launch config's, else ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Physics step, s (whole steps per frame).
    #[arg(long, default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// Write the `fly` columns to this CSV file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Rows per second of the CSV file.
    #[arg(long, default_value_t = 10.0)]
    csv_rate_hz: f64,
    /// Stop after this many seconds (default: run until stopped).
    #[arg(long)]
    duration: Option<f64>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum PublishMode {
    /// One /fom/aircraft sample every frame.
    EveryFrame,
    /// The DIS rule: when the dead-reckoned position is off by 1 m or the orientation by
    /// 3°, or every 5 s.
    DeadReckoning,
}

#[derive(Args)]
struct AircraftArgs {
    /// The vehicle file.
    #[arg(long)]
    model: PathBuf,
    /// RPR EntityIdentifier, SITE.APP.NUM (each 1-65534).
    #[arg(long)]
    entity: String,
    /// DIS marking (call sign), up to 11 ASCII characters.
    #[arg(long)]
    marking: String,
    /// Initial latitude, deg.
    #[arg(long, allow_negative_numbers = true)]
    lat_deg: f64,
    /// Initial longitude, deg.
    #[arg(long, allow_negative_numbers = true)]
    lon_deg: f64,
    /// Initial altitude above mean sea level, m.
    #[arg(long, allow_negative_numbers = true)]
    alt_m: f64,
    /// Initial true heading, deg.
    #[arg(long, allow_negative_numbers = true)]
    heading_deg: f64,
    /// Initial true airspeed, m/s.
    #[arg(long)]
    tas_mps: f64,
    /// Frame rate, Hz.
    #[arg(long, default_value_t = 60.0)]
    rate_hz: f64,
    /// Physics step, s (whole steps per frame).
    #[arg(long, default_value_t = 1.0 / 120.0)]
    dt: f64,
    /// When /fom/aircraft is published.
    #[arg(long, value_enum, default_value = "every-frame")]
    publish: PublishMode,
    /// DDS domain id (default: env ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
    /// Also publish nav_msgs/Odometry, sensor_msgs/NavSatFix and /tf.
    #[arg(long)]
    ros_mirror: bool,
    /// Engage the autopilot on the initial heading, altitude and airspeed.
    #[arg(long)]
    autopilot: bool,
    /// How long the last pilot input stays in force without a new one, s; after that the
    /// stick and pedals are released to neutral (the autopilot is not engaged by it).
    #[arg(long, default_value_t = 2.0)]
    input_hold_s: f64,
    /// Also publish keyless mirrors /fom_keyless/aircraft and /fom_keyless/flight_data and
    /// obey /fom_keyless/pilot_input and /fom_keyless/autopilot: for ROS 2 Humble nodes,
    /// which register the aerofed_msgs types without their keys.
    #[arg(long)]
    ros2_keyless: bool,
    /// Stop after this many seconds (default: run until stopped).
    #[arg(long)]
    duration: Option<f64>,
    /// Print the federate's counters (frames, samples published, inputs and atmosphere
    /// samples received) to stderr every 10 s; frame-timing statistics are always
    /// printed on exit.
    #[arg(long)]
    stats: bool,
    /// CG position, % MAC (models whose mass model takes it).
    #[arg(long)]
    cg_pct_mac: Option<f64>,
}

#[derive(Args)]
struct AtmosphereArgs {
    /// Atmosphere configuration (TOML, see launch-configs/atmosphere-example.toml);
    /// default: standard day, calm, no turbulence.
    #[arg(long, conflicts_with = "exercise")]
    config: Option<PathBuf>,
    /// Take the atmosphere of this launch config (its [atmosphere], inline or by path).
    #[arg(long)]
    exercise: Option<PathBuf>,
    /// Samples per second (per aircraft).
    #[arg(long, default_value_t = aerofed::federate::atmosphere::DEFAULT_RATE_HZ)]
    rate_hz: f64,
    /// DDS domain id (default: env ROS_DOMAIN_ID, else 0).
    #[arg(long)]
    domain: Option<u16>,
}

#[derive(Subcommand)]
enum VerifyCommand {
    /// Runs the NASA/NESC 6-DOF check cases and compares them with the reference tools.
    Nesc(NescArgs),
}

#[derive(Args)]
struct NescArgs {
    /// The NESC data directory (holding Atmospheric_checkcases/).
    #[arg(long, default_value = "../shared/verification/nesc")]
    data: PathBuf,
    /// Where to write Atmos_NN_aerofed.csv.
    #[arg(long, default_value = "out/nesc")]
    out: PathBuf,
    /// Cases to run, comma separated (default: all).
    #[arg(long, value_delimiter = ',')]
    cases: Vec<String>,
    /// Integration step, s.
    #[arg(long, default_value_t = 0.005)]
    dt: f64,
    /// Also print the variables that pass (default: a summary line per case and every failure).
    #[arg(long)]
    all: bool,
}

/// Fixes the DDS networks of this process from `--dds-network` values or a launch
/// config's `federation.dds_networks` (`what` names the source in errors).
fn configure_dds_networks(specs: &[String], what: &str) -> Result<()> {
    use aerofed::dds::network;
    let mut only_networks = Vec::new();
    for spec in specs {
        only_networks.extend(network::resolve(spec).with_context(|| what.to_string())?);
    }
    network::configure(network::NetworkOptions { only_networks }).with_context(|| what.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // ros2-client warns on every start that ROS_DISTRO is unset: aerofed needs no ROS
    // installation, so that note is shown only when asked for by target.
    let filter = tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| {
        let quiet = if cli.log.contains("ros2_client") {
            String::new()
        } else {
            ",ros2_client::distributions=error".to_string()
        };
        tracing_subscriber::EnvFilter::new(format!("{}{quiet}", cli.log))
    });
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("aerofed: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    if !cli.dds_network.is_empty() {
        configure_dds_networks(&cli.dds_network, "--dds-network")?;
    }
    // --dds-network wins over a launch config's federation.dds_networks.
    let networks_given = !cli.dds_network.is_empty();
    match cli.command {
        Command::Exercise(a) => exercise_cmd(a, networks_given),
        Command::Verify(VerifyCommand::Nesc(a)) => verify_nesc(a),
        Command::Trim(a) => trim_cmd(a),
        Command::Fly(a) => fly_cmd(a),
        Command::Bench(BenchCommand::Step(a)) => bench_step(a),
        Command::Performance { model, json } => performance(&model, json),
        Command::Bench(BenchCommand::Federate(a)) => bench_federate(a),
        Command::Bench(BenchCommand::Weblvc(a)) => bench_weblvc(a),
        Command::Bench(BenchCommand::FederateReader {
            domain,
            aircraft,
            rate_hz,
            seconds,
        }) => {
            let r = aerofed::bench::federate::reader(domain, aircraft, rate_hz, seconds)
                .map_err(anyhow::Error::msg)?;
            println!("{}", serde_json::to_string(&r)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Model(ModelCommand::Check { path, cg_pct_mac }) => model_check(&path, cg_pct_mac),
        Command::Federate(FederateCommand::Atmosphere(a)) => federate_atmosphere(a),
        Command::Federate(FederateCommand::Aircraft(a)) => federate_aircraft(a),
        Command::Federate(FederateCommand::ExerciseAircraft(a)) => federate_exercise_aircraft(a),
        Command::Federate(FederateCommand::Weblvc(a)) => federate_weblvc(a),
        Command::Replay(a) => replay_cmd(a),
        Command::Plot(a) => plot_cmd(a),
        Command::Record(a) => record_cmd(a),
    }
}

fn exercise_cmd(a: ExerciseArgs, networks_given: bool) -> Result<ExitCode> {
    use aerofed::exercise::config::LaunchConfig;
    use aerofed::exercise::runner::{Exercise, Pacing, RunOptions, summary_text};
    use std::io::IsTerminal;
    let spec = LaunchConfig::from_file(&a.file)?;
    if !spec.federation.dds_networks.is_empty() && !a.fast && !networks_given {
        configure_dds_networks(
            &spec.federation.dds_networks,
            &format!("{}: federation.dds_networks", a.file.display()),
        )?;
    }
    let pacing = if a.fast {
        Pacing::Fast
    } else {
        Pacing::RealTime
    };
    let out = a.out.clone().unwrap_or_else(|| {
        let stem = a
            .file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "exercise".into());
        PathBuf::from("out").join(stem)
    });
    anyhow::ensure!(
        a.dt.is_finite() && a.dt > 0.0,
        "--dt {}: must be a positive number of seconds",
        a.dt
    );
    let mut options = RunOptions::new(pacing, out);
    options.duration_s = a.duration;
    options.domain = a.domain;
    options.csv_rate_hz = a.csv_rate_hz;
    options.physics_dt_s = a.dt;
    options.pictures = !a.no_pictures;
    options.live_table = pacing == Pacing::RealTime && std::io::stdout().is_terminal() && !a.json;
    options.progress = pacing == Pacing::Fast && std::io::stderr().is_terminal();
    options.spawned = a.spawn;
    options.two_cores = !a.one_core;
    options.ros2_keyless = a.ros2_keyless;
    options.weblvc = a.weblvc.clone();
    let shutdown = shutdown_flag()?;
    let supervisor = if a.spawn {
        let domain = match a.domain.or(spec.federation.domain) {
            Some(d) => d,
            None => aerofed::dds::domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
        };
        options.domain = Some(domain);
        std::fs::create_dir_all(&options.out_dir)
            .with_context(|| format!("creating {}", options.out_dir.display()))?;
        let program = std::env::current_exe().context("locating the aerofed binary")?;
        Some(aerofed::exercise::spawn::Supervisor::start(
            &program,
            &spec,
            domain,
            &options.out_dir,
            a.csv_rate_hz,
            a.dt,
        )?)
    } else {
        None
    };
    let mut ex = Exercise::new(spec, options)?;
    if let Some(url) = ex.weblvc_url() {
        // ---- weblvc (issue 14) ----
        println!(
            "live view: {url} (WebLVC: ws://{}weblvc)",
            url.trim_start_matches("http://")
        );
    }
    if let Some(s) = supervisor {
        ex.supervise(s);
    }
    let summary = ex.run(&shutdown)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print!("{}", summary_text(&summary));
    }
    Ok(if summary.failures.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// A vehicle file path: a file, or a directory holding `aircraft.toml`.
fn model_path(p: &Path) -> PathBuf {
    if p.is_dir() {
        p.join("aircraft.toml")
    } else {
        p.to_path_buf()
    }
}

fn load_model(p: &Path, cg_pct_mac: Option<f64>) -> Result<aerofed::aircraft::VehicleModel> {
    let opts = aerofed::aircraft::LoadOptions {
        cg_pct_mac,
        daveml_dir: None,
    };
    Ok(aerofed::aircraft::load(&model_path(p), &opts)?)
}

/// The trim target of a command line (defaults from the model's trim condition).
fn target(
    c: &Condition,
    model: &aerofed::aircraft::VehicleModel,
) -> Result<aerofed::trim::TrimTarget> {
    use aerofed::units::{M_PER_FT, MPS_PER_KT};
    let alt_m = match (c.alt_m, c.alt_ft, model.trim_condition) {
        (Some(m), _, _) => m,
        (_, Some(ft), _) => ft * M_PER_FT,
        (_, _, Some((alt, _))) => alt,
        _ => anyhow::bail!(
            "give the altitude (--alt-m or --alt-ft): the model has no trim_condition"
        ),
    };
    let tas_mps = match (c.tas_mps, c.tas_fps, c.tas_kt, model.trim_condition) {
        (Some(v), ..) => v,
        (_, Some(v), ..) => v * M_PER_FT,
        (_, _, Some(v), _) => v * MPS_PER_KT,
        (.., Some((_, tas))) => tas,
        _ => anyhow::bail!(
            "give the airspeed (--tas-mps, --tas-fps or --tas-kt): the model has no trim_condition"
        ),
    };
    for (name, v) in [
        ("altitude", alt_m),
        ("airspeed", tas_mps),
        ("--gamma-deg", c.gamma_deg),
        ("--turn-rate-deg-s", c.turn_rate_deg_s),
        ("--heading-deg", c.heading_deg),
        ("--lat-deg", c.lat_deg),
        ("--lon-deg", c.lon_deg),
    ] {
        anyhow::ensure!(v.is_finite(), "{name}: {v} is not a finite number");
    }
    anyhow::ensure!(
        (-90.0..=90.0).contains(&c.lat_deg),
        "--lat-deg {}: must be within ±90",
        c.lat_deg
    );
    anyhow::ensure!(
        (-1000.0..=80_000.0).contains(&alt_m),
        "altitude {alt_m} m: must be within -1000..80 000 m"
    );
    Ok(aerofed::trim::TrimTarget {
        position: aerofed::earth::Geodetic::from_deg(c.lat_deg, c.lon_deg, alt_m),
        tas_mps,
        gamma_rad: c.gamma_deg.to_radians(),
        heading_rad: c.heading_deg.to_radians(),
        turn_rate_radps: c.turn_rate_deg_s.to_radians(),
        longitudinal_only: c.longitudinal_only,
        base_controls: {
            let mut b = aerofed::aircraft::Controls {
                flap_rad: c.flap_deg.to_radians(),
                ..Default::default()
            };
            if let Some(i) = c.engine_out {
                anyhow::ensure!(
                    i < model.propulsion.engine_count(),
                    "--engine-out {i}: the model has {} engines",
                    model.propulsion.engine_count()
                );
                b.engine_running[i] = false;
                b.feather[i] = true;
            }
            b
        },
        fixed_throttle: match c.throttle {
            Some(t) => {
                anyhow::ensure!(
                    (0.0..=1.0).contains(&t),
                    "--throttle {t}: must be within 0-1"
                );
                Some(t)
            }
            None => None,
        },
        // An engine out is trimmed with the ball centred (bank toward the live engine).
        zero_sideslip: c.engine_out.is_some(),
    })
}

fn trim_cmd(a: TrimArgs) -> Result<ExitCode> {
    let model = load_model(&a.model, a.condition.cg_pct_mac)?;
    let t = target(&a.condition, &model)?;
    let cfg = aerofed::sim::SimConfig::default();
    let env = aerofed::environment::StandardEnvironment::default();
    let r = aerofed::trim::trim(&model, &cfg, &env, &t)
        .with_context(|| format!("trimming {}", a.model.display()))?;
    let c = &r.controls;
    let fields = [
        ("gamma_deg", r.gamma_rad.to_degrees()),
        ("alpha_deg", r.alpha_rad.to_degrees()),
        ("beta_deg", r.beta_rad.to_degrees()),
        ("theta_deg", r.theta_rad.to_degrees()),
        ("phi_deg", r.phi_rad.to_degrees()),
        ("elevator_deg", c.elevator_rad.to_degrees()),
        ("aileron_deg", c.aileron_rad.to_degrees()),
        ("rudder_deg", c.rudder_rad.to_degrees()),
        ("throttle", c.throttle[0]),
    ];
    let res = [
        ("u_dot_mps2", r.residuals[0]),
        ("v_dot_mps2", r.residuals[1]),
        ("w_dot_mps2", r.residuals[2]),
        ("p_dot_radps2", r.residuals[3]),
        ("q_dot_radps2", r.residuals[4]),
        ("r_dot_radps2", r.residuals[5]),
    ];
    if a.json {
        let mut o = serde_json::Map::new();
        o.insert("model".into(), model.name.clone().into());
        o.insert("alt_m".into(), t.position.alt_m.into());
        o.insert("tas_mps".into(), t.tas_mps.into());
        for (k, v) in fields {
            o.insert(k.into(), v.into());
        }
        let mut rm = serde_json::Map::new();
        for (k, v) in res {
            rm.insert(k.into(), v.into());
        }
        o.insert("residuals".into(), rm.into());
        o.insert("iterations".into(), r.iterations.into());
        println!("{}", serde_json::Value::Object(o));
    } else {
        println!(
            "{} trimmed at {:.1} m, {:.2} m/s TAS:",
            model.name, t.position.alt_m, t.tas_mps
        );
        for (k, v) in fields {
            println!("  {k:<14} {v:>12.6}");
        }
        println!("  residuals:");
        for (k, v) in res {
            println!("  {k:<14} {v:>12.3e}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn fly_cmd(a: FlyArgs) -> Result<ExitCode> {
    use aerofed::fly::{CsvRecorder, fly};
    let model = load_model(&a.model, a.condition.cg_pct_mac)?;
    let t = target(&a.condition, &model)?;
    anyhow::ensure!(
        a.duration.is_finite() && a.duration > 0.0,
        "--duration {}: must be positive",
        a.duration
    );
    anyhow::ensure!(
        a.dt.is_finite() && a.dt > 0.0 && a.dt <= 0.1,
        "--dt {}: must be in (0, 0.1] s",
        a.dt
    );
    let cfg = aerofed::sim::SimConfig {
        dt_s: a.dt,
        ..Default::default()
    };
    let env = aerofed::environment::StandardEnvironment::default();
    let mut csv = match &a.csv {
        Some(p) => Some(CsvRecorder::create(p)?),
        None => None,
    };
    let name = model.name.clone();
    let start = std::time::Instant::now();
    let summary = fly(model, cfg, env, &t, a.duration, |row| match csv.as_mut() {
        Some(c) => c.write(row),
        None => Ok(()),
    })?;
    if let Some(c) = csv {
        c.finish()?;
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{name}: flew {:.1} s ({} steps of {} s) in {:.3} s wall ({:.0}x real time); altitude {:.2} -> {:.2} m (max deviation {:.3} m), TAS {:.3} -> {:.3} m/s",
        a.duration,
        summary.steps,
        a.dt,
        wall,
        a.duration / wall.max(1e-9),
        summary.first[3],
        summary.last[3],
        summary.max_alt_dev_m,
        summary.first[4],
        summary.last[4]
    );
    if let Some(p) = &a.csv {
        println!("flight record: {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_step(a: BenchStepArgs) -> Result<ExitCode> {
    let model = load_model(&a.model, a.condition.cg_pct_mac)?;
    let t = target(&a.condition, &model)?;
    anyhow::ensure!(
        a.dt.is_finite() && a.dt > 0.0 && a.dt <= 0.1,
        "--dt {}: must be in (0, 0.1] s",
        a.dt
    );
    anyhow::ensure!(
        a.steps > 0 && a.repeats > 0,
        "--steps and --repeats must be positive"
    );
    let cfg = aerofed::sim::SimConfig {
        dt_s: a.dt,
        ..Default::default()
    };
    let env = aerofed::environment::StandardEnvironment::default();
    let tr = aerofed::trim::trim(&model, &cfg, &env, &t)?;
    let mut sim = aerofed::sim::Simulation::new(model, cfg, env, tr.state);
    sim.controls = tr.controls;
    let b = aerofed::bench::bench_steps(&sim, a.steps, a.repeats)?;
    if a.json {
        println!("{}", serde_json::to_string(&b)?);
    } else {
        println!(
            "{}: {:.3} µs per {} step (median of {} x {} steps; min {:.3}, max {:.3}), dt {} s",
            b.model,
            b.us_per_step_median,
            b.integrator,
            b.repeats,
            b.steps_per_repeat,
            b.us_per_step_min,
            b.us_per_step_max,
            b.dt_s
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn performance(path: &Path, json: bool) -> Result<ExitCode> {
    let model = load_model(path, None)?;
    let p = aerofed::performance::PerformanceModel::new(&model)
        .compute()
        .with_context(|| format!("performance of {}", path.display()))?;
    if json {
        println!("{}", serde_json::to_string(&p)?);
    } else {
        println!(
            "{} at {:.0} kg, ISA, no wind:",
            model.name, model.mass.mass_kg
        );
        println!(
            "  maximum level speed, sea level      {:8.1} kt TAS",
            p.vmax_sl_kt
        );
        println!(
            "  maximum level speed, 7500 ft        {:8.1} kt TAS",
            p.vmax_7500ft_kt
        );
        println!(
            "  cruise at 75 % power, 7500 ft       {:8.1} kt TAS",
            p.vcruise_75pct_kt
        );
        println!(
            "  stall speed, flaps up               {:8.1} kt",
            p.vs_clean_kt
        );
        println!(
            "  stall speed, full flaps             {:8.1} kt",
            p.vs_full_flaps_kt
        );
        println!(
            "  best rate of climb, sea level       {:8.0} ft/min at {:.0} kt (V_y)",
            p.roc_sl_fpm, p.vy_kt
        );
        println!(
            "  single-engine rate of climb, SL     {:8.0} ft/min at {:.0} kt (V_yse)",
            p.roc_single_engine_sl_fpm, p.vyse_kt
        );
        println!(
            "  service ceiling (100 ft/min)        {:8.0} ft",
            p.service_ceiling_ft
        );
        println!(
            "  take-off ground roll, SL            {:8.0} m",
            p.takeoff_ground_roll_m
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn bench_federate(a: BenchFederateArgs) -> Result<ExitCode> {
    anyhow::ensure!(
        a.aircraft > 0 && a.aircraft < 65_535,
        "--aircraft {}: must be 1-65534",
        a.aircraft
    );
    anyhow::ensure!(
        a.seconds.is_finite() && a.seconds > 0.0,
        "--seconds {}: must be positive",
        a.seconds
    );
    aerofed::realtime::FramePeriod::from_hz(a.rate_hz).with_context(|| "--rate-hz")?;
    let model = load_model(&a.model, None)?;
    let mut reader =
        std::process::Command::new(std::env::current_exe().context("finding this executable")?);
    reader.args([
        "bench",
        "federate-reader",
        "--domain",
        &a.domain.to_string(),
        "--aircraft",
        &a.aircraft.to_string(),
    ]);
    reader.args([
        "--rate-hz",
        &a.rate_hz.to_string(),
        "--seconds",
        &a.seconds.to_string(),
    ]);
    let r = aerofed::bench::federate::run_federate(
        &model, a.aircraft, a.rate_hz, a.seconds, a.domain, reader,
    )
    .map_err(anyhow::Error::msg)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        let d = &r.reader;
        println!(
            "{} x {} at {} Hz for {:.1} s: overruns {}",
            r.aircraft, r.model, r.rate_hz, r.seconds, r.overruns
        );
        println!(
            "  frame work p50 {:.0} µs, p99 {:.0} µs, p99.9 {:.0} µs, max {:.0} µs; wake-up jitter p99 {:.0} µs",
            r.frame_p50_us, r.frame_p99_us, r.frame_p999_us, r.frame_max_us, r.jitter_p99_us
        );
        println!(
            "  delivered {:.0} samples/s ({} aircraft + {} flight data from {} aircraft); aircraft samples missed {}",
            d.samples_per_s,
            d.aircraft_samples,
            d.flight_data_samples,
            d.aircraft_heard,
            d.aircraft_samples_missed
        );
        println!(
            "  latency p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
            d.latency_p50_us, d.latency_p99_us, d.latency_max_us
        );
        println!(
            "  pilot input to state: {} of {} answered, p50 {:.1} ms, p99 {:.1} ms ({:.2} frames), max {:.1} ms",
            d.pilot_responses,
            d.pilot_inputs_sent,
            d.input_to_state_p50_ms,
            d.input_to_state_p99_ms,
            d.input_to_state_p99_ms * r.rate_hz / 1e3,
            d.input_to_state_max_ms
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn model_check(path: &Path, cg_pct_mac: Option<f64>) -> Result<ExitCode> {
    let m = load_model(path, cg_pct_mac)?;
    let i = &m.mass.inertia_kgm2;
    println!("{}: {}", m.name, m.description.lines().next().unwrap_or(""));
    println!(
        "  mass {:.3} kg; Ixx {:.4} Iyy {:.4} Izz {:.4} Ixz {:.4} kg·m²",
        m.mass.mass_kg,
        i[(0, 0)],
        i[(1, 1)],
        i[(2, 2)],
        -i[(0, 2)]
    );
    println!(
        "  reference area {:.4} m², span {:.4} m, chord {:.4} m",
        m.reference.area_m2, m.reference.span_m, m.reference.chord_m
    );
    let aero = match &m.aero {
        aerofed::aircraft::AeroModel::None => "none".to_string(),
        aerofed::aircraft::AeroModel::Table(t) => format!("{} table terms", t.terms().len()),
        aerofed::aircraft::AeroModel::DaveMl(d) => format!("DAVE-ML {}", d.model.name()),
    };
    println!(
        "  aerodynamics: {aero}; engines: {}",
        m.propulsion.engine_count()
    );
    println!("ok");
    Ok(ExitCode::SUCCESS)
}

/// Parses `--entity SITE.APP.NUM`, an RPR EntityIdentifier of one specific entity (each number 1-65534; 0 means "none" and
/// 65535 "all" in DIS), parsed as launch configs parse `entity_id`.
fn parse_entity_id(s: &str) -> Result<aerofed::federation::wire::EntityIdentifier> {
    aerofed::exercise::config::parse_entity_id(s).map_err(|e| anyhow::anyhow!("--entity {e}"))
}

/// The DIS entity type of a model.
fn entity_type(m: &aerofed::aircraft::VehicleModel) -> aerofed::federation::wire::EntityType {
    let t = m.dis_entity_type;
    aerofed::federation::wire::EntityType {
        kind: t[0] as u8,
        domain: t[1] as u8,
        country: t[2],
        category: t[3] as u8,
        subcategory: t[4] as u8,
        specific: t[5] as u8,
        extra: t[6] as u8,
    }
}

/// A flag set by SIGINT/SIGTERM (a small tokio runtime on its own thread listens).
fn shutdown_flag() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let f = flag.clone();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the signal listener")?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            rt.block_on(shutdown_signal());
            f.store(true, std::sync::atomic::Ordering::Relaxed);
        })
        .context("starting the signal thread")?;
    Ok(flag)
}

fn federate_exercise_aircraft(a: ExerciseAircraftArgs) -> Result<ExitCode> {
    use aerofed::exercise::config::LaunchConfig;
    use aerofed::exercise::runner::{make_entity, start_in_air_mass};
    use aerofed::federate::aircraft::{FederateNode, NodeOptions, run_with};
    use aerofed::fly::CsvRecorder;
    anyhow::ensure!(
        a.dt.is_finite() && a.dt > 0.0 && a.dt <= 0.05,
        "--dt {}: must be in (0, 0.05] s",
        a.dt
    );
    anyhow::ensure!(
        a.csv_rate_hz.is_finite() && a.csv_rate_hz > 0.0,
        "--csv-rate-hz {}: must be a positive number",
        a.csv_rate_hz
    );
    let spec = LaunchConfig::from_file(&a.exercise)?;
    let Some(aircraft) = spec
        .aircraft
        .iter()
        .find(|x| x.marking.as_str() == a.aircraft)
    else {
        let known: Vec<&str> = spec.aircraft.iter().map(|x| x.marking.as_str()).collect();
        anyhow::bail!(
            "{}: --aircraft {:?}: no such aircraft (the launch config has {})",
            a.exercise.display(),
            a.aircraft,
            known.join(", ")
        );
    };
    let rate_hz = spec.federation.rate_hz;
    let period = aerofed::realtime::FramePeriod::from_hz(rate_hz)
        .with_context(|| format!("{}: federation.rate", a.exercise.display()))?;
    let domain = match a.domain.or(spec.federation.domain) {
        Some(d) => d,
        None => aerofed::dds::domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    let mut entity = make_entity(&spec, aircraft, a.dt)?;
    let now_ns = aerofed::federate::aircraft::unix_now_ns();
    start_in_air_mass(&spec.atmosphere, &mut entity, now_ns);
    let id = aircraft.entity_id;
    let mut csv = match &a.csv {
        Some(p) => Some(CsvRecorder::create(p)?),
        None => None,
    };
    let mut node = FederateNode::join(NodeOptions {
        domain,
        node_name: format!(
            "aerofed_aircraft_{}_{}_{}",
            id.site, id.application, id.entity
        ),
        expected_entities: 1,
        ros_mirror: false,
        flight_data_divider: 1,
        map_origin: Some(spec.federation.origin),
    })?;
    node.add_entity(entity)?;
    if spec.federation.ros2_keyless {
        node.enable_ros2_keyless()?;
    }
    tracing::info!(entity = %id, domain, "exercise aircraft {} running at {rate_hz} Hz", a.aircraft);
    let shutdown = shutdown_flag()?;
    let max_frames = a
        .duration
        .map(|d| (d * 1e9 / period.nominal_ns()).round() as u64);
    let divider = (rate_hz / a.csv_rate_hz).round().max(1.0) as u64;
    let mut csv_error = None;
    let summary = run_with(node, rate_hz, shutdown, max_frames, |node, frame, t_s| {
        if frame % divider != 0 || csv_error.is_some() {
            return;
        }
        if let (Some(c), Some(e)) = (csv.as_mut(), node.entities.first()) {
            let mut row = e.fly_row();
            row[0] = t_s;
            if let Err(err) = c.write(&row) {
                csv_error = Some(err);
            }
        }
    })?;
    if let Some(c) = csv {
        c.finish()?;
    }
    if let Some(e) = csv_error {
        return Err(e.into());
    }
    println!("{}", serde_json::to_string(&summary)?);
    Ok(ExitCode::SUCCESS)
}

fn federate_aircraft(a: AircraftArgs) -> Result<ExitCode> {
    use aerofed::federate::aircraft::{FederateNode, NodeOptions, run_with};
    use aerofed::federate::entity::{AircraftEntity, EntityConfig, InitialFlight};
    use aerofed::federation::dead_reckoning::{DrThresholds, PublishPolicy};
    use aerofed::federation::mapping::EntityIdentity;
    use aerofed::federation::wire::{Aircraft, Marking};
    let entity_id = parse_entity_id(&a.entity)?;
    let marking =
        Marking::new(&a.marking).map_err(|e| anyhow::anyhow!("--marking {:?}: {e}", a.marking))?;
    for (name, v) in [
        ("--lat-deg", a.lat_deg),
        ("--lon-deg", a.lon_deg),
        ("--alt-m", a.alt_m),
        ("--heading-deg", a.heading_deg),
        ("--tas-mps", a.tas_mps),
        ("--rate-hz", a.rate_hz),
        ("--dt", a.dt),
        ("--input-hold-s", a.input_hold_s),
    ] {
        anyhow::ensure!(v.is_finite(), "{name} {v}: not a finite number");
    }
    anyhow::ensure!(
        (-90.0..=90.0).contains(&a.lat_deg),
        "--lat-deg {}: must be within ±90",
        a.lat_deg
    );
    anyhow::ensure!(a.tas_mps > 0.0, "--tas-mps {}: must be positive", a.tas_mps);
    anyhow::ensure!(
        a.dt > 0.0 && a.dt <= 0.05,
        "--dt {}: must be in (0, 0.05] s",
        a.dt
    );
    anyhow::ensure!(
        a.input_hold_s >= 0.0,
        "--input-hold-s {}: must not be negative",
        a.input_hold_s
    );
    let period = aerofed::realtime::FramePeriod::from_hz(a.rate_hz).with_context(|| "--rate-hz")?;
    let domain = match a.domain {
        Some(d) => d,
        None => aerofed::dds::domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    let model = load_model(&a.model, a.cg_pct_mac)?;
    let identity = EntityIdentity {
        entity_id,
        entity_type: entity_type(&model),
        marking,
        force_id: Aircraft::FORCE_FRIENDLY,
    };
    let publish = match a.publish {
        PublishMode::EveryFrame => PublishPolicy::EveryFrame { divider: 1 },
        PublishMode::DeadReckoning => PublishPolicy::DeadReckoning(DrThresholds::default()),
    };
    let cfg = EntityConfig {
        dt_s: a.dt,
        input_hold_s: a.input_hold_s,
        publish,
        ..EntityConfig::default()
    };
    let init = InitialFlight {
        position: aerofed::earth::Geodetic::from_deg(a.lat_deg, a.lon_deg, a.alt_m),
        heading_rad: a.heading_deg.to_radians(),
        tas_mps: a.tas_mps,
        autopilot: a.autopilot,
    };
    let entity = AircraftEntity::new(
        identity,
        model,
        &init,
        cfg,
        aerofed::autopilot::AutopilotGains::default(),
    )?;
    let mut node = FederateNode::join(NodeOptions {
        domain,
        node_name: format!(
            "aerofed_aircraft_{}_{}_{}",
            entity_id.site, entity_id.application, entity_id.entity
        ),
        expected_entities: 1,
        ros_mirror: a.ros_mirror,
        flight_data_divider: 1,
        map_origin: Some(init.position),
    })?;
    node.add_entity(entity)?;
    if a.ros2_keyless {
        node.enable_ros2_keyless()?;
    }
    tracing::info!(entity = %entity_id, domain, "aircraft federate running at {} Hz", a.rate_hz);
    let shutdown = shutdown_flag()?;
    let max_frames = a
        .duration
        .map(|d| (d * 1e9 / period.nominal_ns()).round() as u64);
    let stats_every = (10.0 * a.rate_hz).round().max(1.0) as u64;
    let summary = run_with(node, a.rate_hz, shutdown, max_frames, |node, frame, t_s| {
        if a.stats && frame > 0 && frame % stats_every == 0 {
            let c = &node.counters;
            eprintln!(
                "t {t_s:.0} s: frames {} aircraft published {} flight data {} pilot inputs {} autopilot commands {} atmosphere samples {} dropped invalid {} publish errors {}",
                c.frames,
                c.aircraft_published,
                c.flight_data_published,
                c.pilot_inputs,
                c.autopilot_commands,
                c.atmosphere_samples,
                c.dropped_invalid,
                c.publish_errors
            );
        }
    })?;
    let t = &summary.timing;
    eprintln!(
        "frames {} overruns {} | step p50 {:.1} µs p99 {:.1} µs p99.9 {:.1} µs max {:.1} µs | jitter p50 {:.1} µs p99 {:.1} µs p99.9 {:.1} µs max {:.1} µs",
        t.frames,
        t.overruns,
        t.step.p50_ns as f64 / 1e3,
        t.step.p99_ns as f64 / 1e3,
        t.step.p999_ns as f64 / 1e3,
        t.step.max_ns as f64 / 1e3,
        t.jitter.p50_ns as f64 / 1e3,
        t.jitter.p99_ns as f64 / 1e3,
        t.jitter.p999_ns as f64 / 1e3,
        t.jitter.max_ns as f64 / 1e3
    );
    println!("{}", serde_json::to_string(&summary)?);
    Ok(ExitCode::SUCCESS)
}

fn federate_atmosphere(a: AtmosphereArgs) -> Result<ExitCode> {
    use aerofed::dds::{MAX_DOMAIN_ID, domain_id_from_env};
    use aerofed::federation::atmosphere::AtmosphereConfig;
    let (config, exercise_domain) = match (&a.config, &a.exercise) {
        (Some(path), _) => (AtmosphereConfig::from_file(path)?, None),
        (None, Some(path)) => {
            let spec = aerofed::exercise::config::LaunchConfig::from_file(path)?;
            (spec.atmosphere, spec.federation.domain)
        }
        (None, None) => (AtmosphereConfig::standard_day(), None),
    };
    let domain = match a.domain.or(exercise_domain) {
        Some(d) => d,
        None => domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    anyhow::ensure!(
        domain <= MAX_DOMAIN_ID,
        "--domain {domain}: the largest domain id is {MAX_DOMAIN_ID}"
    );
    // Check the rate before joining the domain.
    aerofed::realtime::FramePeriod::from_hz(a.rate_hz).with_context(|| "--rate-hz")?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let summary = rt.block_on(aerofed::federate::atmosphere::run(
        config,
        a.rate_hz,
        domain,
        shutdown_signal(),
    ))?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(ExitCode::SUCCESS)
}

// ---- weblvc (issue 14) ----
fn bench_weblvc(a: BenchWeblvcArgs) -> Result<ExitCode> {
    aerofed::realtime::FramePeriod::from_hz(a.rate_hz).with_context(|| "--rate-hz")?;
    anyhow::ensure!(
        a.domain <= aerofed::dds::MAX_DOMAIN_ID,
        "--domain {}: the largest domain id is {}",
        a.domain,
        aerofed::dds::MAX_DOMAIN_ID
    );
    let mut gw =
        std::process::Command::new(std::env::current_exe().context("finding this executable")?);
    gw.args([
        "federate",
        "weblvc",
        "--listen",
        "127.0.0.1:0",
        "--domain",
        &a.domain.to_string(),
    ]);
    gw.args([
        "--max-clients",
        &(a.clients + 4).to_string(),
        "--instances",
        &a.aircraft.max(1).to_string(),
    ]);
    let r = aerofed::bench::weblvc::run(a.aircraft, a.clients, a.rate_hz, a.seconds, a.domain, gw)
        .map_err(anyhow::Error::msg)?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "{} aircraft at {} Hz, {} WebSocket clients, {} s per phase",
            r.aircraft, r.rate_hz, r.clients, r.seconds
        );
        for p in [&r.all_reading, &r.one_stalled] {
            println!(
                "  {}: published {:.0}/s, gateway CPU {:.2} cores, slowest client {:.0} updates/s, p99 median {:.1} ms, worst {:.1} ms",
                p.phase,
                p.published_per_s,
                p.gateway_cpu_cores,
                p.min_updates_per_s,
                p.median_p99_ms,
                p.worst_p99_ms
            );
            for c in &p.clients {
                println!(
                    "    client {}: {:.0} updates/s, latency p50 {:.1} ms, p99 {:.1} ms, max {:.1} ms",
                    c.client, c.updates_per_s, c.latency_p50_ms, c.latency_p99_ms, c.latency_max_ms
                );
            }
        }
        println!(
            "  p99 with one client stalled: {:+.1} % (median over the others)",
            r.p99_change_pct
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn federate_weblvc(a: WeblvcArgs) -> Result<ExitCode> {
    use aerofed::dds::{MAX_DOMAIN_ID, domain_id_from_env};
    use aerofed::weblvc::federate::{FederateOptions, run};
    let domain = match a.domain {
        Some(d) => d,
        None => domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    anyhow::ensure!(
        domain <= MAX_DOMAIN_ID,
        "--domain {domain}: the largest domain id is {MAX_DOMAIN_ID}"
    );
    anyhow::ensure!(
        (1..=10_000).contains(&a.max_clients),
        "--max-clients {}: must be 1-10000",
        a.max_clients
    );
    anyhow::ensure!(
        (1..=65_534).contains(&a.instances),
        "--instances {}: must be 1-65534",
        a.instances
    );
    for o in &a.allow_origin {
        anyhow::ensure!(
            o == "*" || o.starts_with("http://") || o.starts_with("https://"),
            "--allow-origin {o:?}: must be an origin such as http://host:8088, or *"
        );
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let listener = rt
        .block_on(tokio::net::TcpListener::bind(&a.listen))
        .with_context(|| format!("--listen {}: cannot listen there", a.listen))?;
    let addr = listener.local_addr()?;
    println!(
        "WebLVC gateway on DDS domain {domain}: live view http://{addr}/ , WebSocket ws://{addr}/weblvc"
    );
    let options = FederateOptions {
        domain,
        expected_entities: a.instances,
        gateway: aerofed::weblvc::GatewayConfig {
            max_clients: a.max_clients,
            ..Default::default()
        },
        server: aerofed::weblvc::ServerConfig {
            allow_origins: a.allow_origin,
            ..Default::default()
        },
    };
    let summary = rt.block_on(run(options, listener, shutdown_signal()))?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(ExitCode::SUCCESS)
}
// ---- end weblvc ----

fn replay_cmd(a: ReplayArgs) -> Result<ExitCode> {
    use aerofed::record::replay::{ReplayOptions, replay_with};
    anyhow::ensure!(
        a.wait_readers_s.is_finite() && a.wait_readers_s >= 0.0,
        "--wait-readers-s {}: must be a number >= 0",
        a.wait_readers_s
    );
    let domain = match a.domain {
        Some(d) => d,
        None => aerofed::dds::domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    let options = ReplayOptions {
        discovery_wait: std::time::Duration::from_secs_f64(a.wait_readers_s),
        min_readers: a.min_readers,
        ..ReplayOptions::new(a.speed, domain)
    };
    let shutdown = shutdown_flag()?;
    let summary = replay_with(&a.recording, &options, &shutdown)?;
    eprintln!(
        "replayed {} messages ({} skipped, {} publish errors) of {:.1} s in {:.1} s, disposed {} instances{}{}",
        summary.published,
        summary.skipped,
        summary.publish_errors,
        summary.recorded_span_s,
        summary.wall_span_s,
        summary.disposed,
        if summary.stopped {
            "; stopped early"
        } else {
            ""
        },
        if summary.truncated {
            "; the recording is cut short"
        } else {
            ""
        },
    );
    println!("{}", serde_json::to_string(&summary)?);
    Ok(ExitCode::SUCCESS)
}

fn record_cmd(a: RecordArgs) -> Result<ExitCode> {
    use aerofed::record::capture::{CaptureOptions, capture};
    if let Some(d) = a.duration {
        anyhow::ensure!(
            d.is_finite() && d > 0.0,
            "--duration {d}: must be a number > 0"
        );
    }
    anyhow::ensure!(a.instances > 0, "--instances must be at least 1");
    let domain = match a.domain {
        Some(d) => d,
        None => aerofed::dds::domain_id_from_env().context("reading ROS_DOMAIN_ID")?,
    };
    let options = CaptureOptions {
        expected_instances: a.instances,
        duration: a.duration.map(std::time::Duration::from_secs_f64),
        ..CaptureOptions::new(domain)
    };
    let shutdown = shutdown_flag()?;
    let s = capture(&a.recording, &options, &shutdown)?;
    eprintln!(
        "recorded {} messages in {:.1} s to {} ({} bytes)",
        s.recording.messages,
        s.wall_s,
        s.recording.path.display(),
        s.recording.file_bytes
    );
    println!("{}", serde_json::to_string(&s)?);
    Ok(ExitCode::SUCCESS)
}

fn plot_cmd(a: PlotArgs) -> Result<ExitCode> {
    let s = aerofed::record::plot::draw_recording(&a.recording, a.out.as_deref())?;
    eprintln!(
        "drew {} aircraft ({} samples, {} waypoints): {} {}",
        s.aircraft,
        s.samples,
        s.waypoints,
        s.tracks_png.display(),
        s.profiles_png.display()
    );
    println!("{}", serde_json::to_string(&s)?);
    Ok(ExitCode::SUCCESS)
}

/// Completes on SIGINT (Ctrl-C) or SIGTERM.
async fn shutdown_signal() {
    use tokio::signal::unix::{SignalKind, signal};
    match signal(SignalKind::terminate()) {
        Ok(mut term) => {
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
        }
        Err(e) => {
            tracing::warn!(error = %e, "cannot listen for SIGTERM; stopping on Ctrl-C only");
            let _ = tokio::signal::ctrl_c().await;
        }
    }
    tracing::info!("shutdown signal received");
}

fn verify_nesc(a: NescArgs) -> Result<ExitCode> {
    use aerofed::verify::nesc;
    anyhow::ensure!(
        a.dt > 0.0 && a.dt <= 0.1 && (0.1 / a.dt - (0.1 / a.dt).round()).abs() < 1e-9,
        "--dt {}: the step must be positive and divide 0.1 s",
        a.dt
    );
    let opts = nesc::VerifyOptions {
        data_dir: a.data.clone(),
        out_dir: a.out.clone(),
        cases: a.cases,
        dt_s: a.dt,
    };
    let results =
        nesc::verify(&opts).with_context(|| format!("verifying against {}", a.data.display()))?;
    println!(
        "{:<4} {:<34} {:>13} {:>13} {:>13}  result",
        "case", "variable", "max_dev", "ref_spread", "tolerance"
    );
    let mut failed = 0;
    for r in &results {
        if !r.pass {
            failed += 1;
        }
        if a.all || !r.pass {
            println!(
                "{:<4} {:<34} {:>13.6e} {:>13.6e} {:>13.6e}  {}{}",
                r.case,
                r.comparison.variable,
                r.comparison.max_dev,
                r.comparison.spread(),
                r.tolerance,
                if r.pass { "pass" } else { "FAIL" },
                if r.pass {
                    String::new()
                } else {
                    format!(" (worst at t = {} s)", r.comparison.t_at_max_s)
                }
            );
        }
    }
    let mut cases: Vec<&str> = results.iter().map(|r| r.case.as_str()).collect();
    cases.dedup();
    for c in &cases {
        let n = results.iter().filter(|r| r.case == *c).count();
        let p = results.iter().filter(|r| r.case == *c && r.pass).count();
        println!("case {c}: {p}/{n} variables within tolerance");
    }
    println!(
        "{} of {} variables within tolerance; CSVs in {}",
        results.len() - failed,
        results.len(),
        a.out.display()
    );
    Ok(if failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

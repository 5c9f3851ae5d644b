//! `aerofed federate weblvc`: the gateway on a DDS participant (edge: DDS, tokio).
//!
//! Every [`POLL_PERIOD`] the loop takes what arrived on `/fom/aircraft` and
//! `/fom/flight_data` (in batches: the keyed readers are polled, which is what RustDDS
//! does cheaply under load) and on the interaction topics, hands it to the
//! [`Gateway`](super::Gateway) under one short lock, and publishes the client
//! interactions the gateway validated. It never waits for a client: the clients' tasks
//! take their own queues. Every [`TICK_PERIOD`] the gateway's periodic work runs (12 s
//! timeout, held dead-reckoning updates, object bounds).
//!
//! Interactions this participant wrote itself are not handed back to the gateway (it
//! gave them to its other clients when they came in).

use std::future::Future;
use std::time::Duration;

use serde::Serialize;
use tokio::net::TcpListener;
use tracing::{info, warn};

use super::gateway::{Gateway, GatewayConfig, GatewayCounters, SharedGateway, lock};
use super::interaction::FedInteraction;
use super::server::{ServerConfig, serve};
use crate::dds::{
    EndpointError, Federation, JoinError, KeyedReader, KeyedWriter, PublishError, Reader, Received,
    Writer,
};
use crate::federate::aircraft::unix_now_ns;
use crate::federation::wire::{
    Acknowledge, Aircraft, AutopilotCommand, CreateEntity, FlightData, PilotInput, RemoveEntity,
    StartResume, StopFreeze,
};

/// ROS 2 node name of the gateway.
pub const NODE_NAME: &str = "aerofed_weblvc";
/// How often the DDS readers are polled.
pub const POLL_PERIOD: Duration = Duration::from_millis(4);
/// How often the gateway's periodic work runs.
pub const TICK_PERIOD: Duration = Duration::from_millis(100);

/// Errors of the gateway federate.
#[derive(Debug, thiserror::Error)]
pub enum WebLvcFederateError {
    /// Joining the domain failed.
    #[error("weblvc federate: {0}")]
    Join(#[from] JoinError),
    /// A reader or writer could not be made.
    #[error("weblvc federate: {0}")]
    Endpoint(#[from] EndpointError),
    /// The listener's address is unknown.
    #[error("weblvc federate: {0}")]
    Io(#[from] std::io::Error),
}

/// Options of the gateway federate.
#[derive(Debug, Clone)]
pub struct FederateOptions {
    /// DDS domain.
    pub domain: u16,
    /// Aircraft expected (sizes the readers' history).
    pub expected_entities: usize,
    /// The gateway's limits.
    pub gateway: GatewayConfig,
    /// The server's settings.
    pub server: ServerConfig,
}

/// What a run did (printed as JSON by the CLI when it stops).
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// The DDS domain.
    pub domain_id: u16,
    /// Where it listened.
    pub listen: String,
    /// The gateway's counters.
    pub gateway: GatewayCounters,
    /// Client interactions published on DDS.
    pub interactions_published: u64,
    /// Client interactions that failed to publish.
    pub publish_errors: u64,
    /// Federation interactions handed to the gateway.
    pub interactions_received: u64,
}

struct Endpoints {
    aircraft: KeyedReader<Aircraft>,
    flight: KeyedReader<FlightData>,
    autopilot_r: KeyedReader<AutopilotCommand>,
    pilot_r: KeyedReader<PilotInput>,
    resume_r: Reader<StartResume>,
    freeze_r: Reader<StopFreeze>,
    create_r: Reader<CreateEntity>,
    remove_r: Reader<RemoveEntity>,
    ack_r: Reader<Acknowledge>,
    autopilot_w: KeyedWriter<AutopilotCommand>,
    pilot_w: KeyedWriter<PilotInput>,
    resume_w: Writer<StartResume>,
    freeze_w: Writer<StopFreeze>,
    create_w: Writer<CreateEntity>,
    remove_w: Writer<RemoveEntity>,
    ack_w: Writer<Acknowledge>,
}

impl Endpoints {
    fn new(fed: &Federation, n: usize) -> Result<Self, EndpointError> {
        Ok(Self {
            aircraft: fed.keyed_reader(n)?,
            flight: fed.keyed_reader(n)?,
            autopilot_r: fed.keyed_reader(n)?,
            pilot_r: fed.keyed_reader(n)?,
            resume_r: fed.reader(n)?,
            freeze_r: fed.reader(n)?,
            create_r: fed.reader(n)?,
            remove_r: fed.reader(n)?,
            ack_r: fed.reader(n)?,
            autopilot_w: fed.keyed_writer(n)?,
            pilot_w: fed.keyed_writer(n)?,
            resume_w: fed.writer(n)?,
            freeze_w: fed.writer(n)?,
            create_w: fed.writer(n)?,
            remove_w: fed.writer(n)?,
            ack_w: fed.writer(n)?,
        })
    }

    fn publish(&self, i: FedInteraction) -> Result<(), PublishError> {
        match i {
            FedInteraction::Autopilot(m) => self.autopilot_w.publish(m),
            FedInteraction::PilotInput(m) => self.pilot_w.publish(m),
            FedInteraction::StartResume(m) => self.resume_w.publish(m),
            FedInteraction::StopFreeze(m) => self.freeze_w.publish(m),
            FedInteraction::CreateEntity(m) => self.create_w.publish(m),
            FedInteraction::RemoveEntity(m) => self.remove_w.publish(m),
            FedInteraction::Acknowledge(m) => self.ack_w.publish(m),
        }
    }
}

/// What one poll took from DDS.
#[derive(Default)]
struct Polled {
    aircraft: Vec<Aircraft>,
    flight: Vec<FlightData>,
    gone: Vec<crate::federation::wire::EntityIdentifier>,
    interactions: Vec<FedInteraction>,
}

fn poll(e: &mut Endpoints, own_guid: rustdds::GUID, out: &mut Polled) {
    let own = own_guid.prefix;
    loop {
        match e.aircraft.try_recv() {
            Ok(Some(Received::Sample { value, .. })) => out.aircraft.push(value),
            Ok(Some(Received::Disposed { key, .. })) => out.gone.push(key),
            Ok(None) => break,
            Err(err) => {
                warn!(error = %err, "reading /fom/aircraft");
                break;
            }
        }
    }
    while let Ok(Some(r)) = e.flight.try_recv() {
        if let Received::Sample { value, .. } = r {
            out.flight.push(value);
        }
    }
    while let Ok(Some(r)) = e.autopilot_r.try_recv() {
        if let Received::Sample { value, meta, .. } = r
            && meta.writer.prefix != own
        {
            out.interactions.push(FedInteraction::Autopilot(value));
        }
    }
    while let Ok(Some(r)) = e.pilot_r.try_recv() {
        if let Received::Sample { value, meta, .. } = r
            && meta.writer.prefix != own
        {
            out.interactions.push(FedInteraction::PilotInput(value));
        }
    }
    macro_rules! keyless {
        ($reader:expr, $variant:ident) => {
            while let Ok(Some((value, meta))) = $reader.try_recv() {
                if meta.writer.prefix != own {
                    out.interactions.push(FedInteraction::$variant(value));
                }
            }
        };
    }
    keyless!(e.resume_r, StartResume);
    keyless!(e.freeze_r, StopFreeze);
    keyless!(e.create_r, CreateEntity);
    keyless!(e.remove_r, RemoveEntity);
    keyless!(e.ack_r, Acknowledge);
}

/// Runs the gateway federate on `listener` until `shutdown` completes.
pub async fn run(
    options: FederateOptions,
    listener: TcpListener,
    shutdown: impl Future<Output = ()>,
) -> Result<RunSummary, WebLvcFederateError> {
    let gateway: SharedGateway = Gateway::shared(options.gateway.clone());
    run_with(options, listener, gateway, shutdown).await
}

/// [`run`] with a gateway the caller holds too (the benchmark reads its counters).
pub async fn run_with(
    options: FederateOptions,
    listener: TcpListener,
    gateway: SharedGateway,
    shutdown: impl Future<Output = ()>,
) -> Result<RunSummary, WebLvcFederateError> {
    let listen = listener.local_addr()?.to_string();
    let fed = Federation::join(options.domain, NODE_NAME)?;
    let n = options.expected_entities.max(1);
    let mut e = Endpoints::new(&fed, n)?;
    let own = rustdds::RTPSEntity::guid(fed.participant());
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(serve(
        listener,
        gateway.clone(),
        options.server.clone(),
        async {
            let _ = stop_rx.await;
        },
    ));
    info!(domain = options.domain, %listen, "WebLVC gateway running: http://{listen}/");
    let mut summary = RunSummary {
        domain_id: options.domain,
        listen,
        gateway: GatewayCounters::default(),
        interactions_published: 0,
        publish_errors: 0,
        interactions_received: 0,
    };
    let mut poll_timer = tokio::time::interval(POLL_PERIOD);
    poll_timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    let mut last_tick = std::time::Instant::now();
    let mut polled = Polled::default();
    tokio::pin!(shutdown);
    loop {
        tokio::select! {
            biased;
            () = &mut shutdown => break,
            _ = poll_timer.tick() => {
                poll(&mut e, own, &mut polled);
                let now = unix_now_ns();
                let outbox = {
                    let mut g = lock(&gateway);
                    for fd in polled.flight.drain(..) {
                        g.update_flight_data(&fd);
                    }
                    for a in polled.aircraft.drain(..) {
                        g.update_aircraft(a, now);
                    }
                    for id in polled.gone.drain(..) {
                        if g.remove_object(&id) {
                            info!(entity = %id, "aircraft gone");
                        }
                    }
                    for i in &polled.interactions {
                        g.federation_interaction(i);
                    }
                    if last_tick.elapsed() >= TICK_PERIOD {
                        g.tick(now);
                        last_tick = std::time::Instant::now();
                    }
                    g.take_outbox()
                };
                summary.interactions_received += polled.interactions.len() as u64;
                polled.interactions.clear();
                for (client, i) in outbox {
                    let kind = i.interaction_type();
                    match e.publish(i) {
                        Ok(()) => summary.interactions_published += 1,
                        Err(err) => {
                            summary.publish_errors += 1;
                            warn!(client, interaction = kind, error = %err, "publishing a client interaction failed");
                        }
                    }
                }
            }
        }
    }
    let _ = stop_tx.send(());
    let _ = tokio::time::timeout(Duration::from_secs(2), server).await;
    summary.gateway = lock(&gateway).counters();
    info!(?summary, "WebLVC gateway stopped");
    Ok(summary)
}

//! WebLVC: the gateway that serves the federation to web clients (JSON over
//! WebSocket, after SISO-STD-017-2022 and its drafts 0.4/0.5; see
//! `shared/design/weblvc.md` for what the public sources say and leave open).
//!
//! ```text
//!  DDS /fom/aircraft, /fom/flight_data ──► Gateway (pure core) ──► per-client queues ──► WebSocket
//!  DDS interactions ◄──── validated client interactions (outbox) ◄──── WebSocket
//! ```
//!
//! - [`protocol`]: the messages (parsing of what a client sends, JSON of what the
//!   server sends), timestamps, coordinate reference systems — pure.
//! - [`filter`]: the `all` / `any` / `and` / `or` / `not` attribute filters with
//!   `min`/`max` ranges, and the GeoJSON world bounds — pure.
//! - [`interaction`]: WebLVC interactions <-> the object model's DDS interactions,
//!   validated by [`crate::federation::validate`] exactly as a DDS sample is — pure.
//! - [`gateway`]: the core: entity table (12 s timeout, dispose), client sessions
//!   (Connect first, Configure, subscriptions, status log), per-client filters, bounds,
//!   coordinate system and server dead reckoning, and a bounded per-client queue that
//!   keeps the latest state per object (coalescing), so a slow client never holds the
//!   federation back and never grows memory. It has no socket and no clock: it is
//!   driven by the DDS federate ([`federate`]) or in-process by the exercise runner.
//! - [`server`]: the tokio side: one listener serving `GET /` (the live view, embedded
//!   in the binary) and `ws://HOST:PORT/weblvc` (Origin check, 64 KiB frames, client
//!   limit), a task per client.
//! - [`federate`]: `aerofed federate weblvc`: the gateway on a DDS participant.

pub mod federate;
pub mod filter;
pub mod gateway;
pub mod interaction;
pub mod protocol;
pub mod server;

pub use gateway::{Gateway, GatewayConfig, SharedGateway};
pub use server::{ServerConfig, ServerError, WebLvcServer};

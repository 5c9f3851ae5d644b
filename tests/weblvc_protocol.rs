//! The WebLVC gateway with real WebSocket clients (tokio-tungstenite) and real DDS
//! traffic on loopback: connect, configure (both CRSs, timestamps, server dead
//! reckoning), subscribe with filters and bounds, updates against the published DDS
//! state, ObjectDeleted on dispose, interactions reaching a real aircraft federate,
//! bad messages, the origin check and client limit, and a stalled client beside a
//! reading one. Domains 40-44 (one per test). Every wait is bounded.

mod common;

use std::net::SocketAddr;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use aerofed::dds::Federation;
use aerofed::earth::{EarthModel, Geodetic, c_ecef_to_ned};
use aerofed::federation::mapping::dis_orientation_from_local;
use aerofed::federation::wire::*;
use aerofed::math::Euler;
use aerofed::weblvc::federate::{FederateOptions, run_with};
use aerofed::weblvc::{Gateway, GatewayConfig, ServerConfig, SharedGateway};
use common::ChildGuard;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio::net::TcpStream;
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;

const T0_NS: i64 = 1_748_768_400_000_000_000;
const LAT: f64 = 52.3;
const LON: f64 = 10.5;

struct Running {
    addr: SocketAddr,
    gateway: SharedGateway,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<()>,
}

impl Running {
    async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        let _ = tokio::time::timeout(Duration::from_secs(5), self.task).await;
    }
}

async fn gateway(domain: u16, config: GatewayConfig) -> Running {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let addr = listener.local_addr().expect("addr");
    let gateway = Gateway::shared(config.clone());
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let options = FederateOptions {
        domain,
        expected_entities: 64,
        gateway: config,
        server: ServerConfig::default(),
    };
    let g = gateway.clone();
    let task = tokio::spawn(async move {
        run_with(options, listener, g, async {
            let _ = rx.await;
        })
        .await
        .expect("gateway federate");
    });
    Running {
        addr,
        gateway,
        stop: Some(tx),
        task,
    }
}

struct Client {
    ws: WebSocketStream<TcpStream>,
}

async fn open(addr: SocketAddr, origin: Option<&str>) -> Result<Client, String> {
    let stream = TcpStream::connect(addr).await.map_err(|e| e.to_string())?;
    let mut req = format!("ws://{addr}/weblvc")
        .into_client_request()
        .map_err(|e| e.to_string())?;
    if let Some(o) = origin {
        req.headers_mut()
            .insert("Origin", o.parse().map_err(|_| "origin".to_string())?);
    }
    let (ws, _) = tokio_tungstenite::client_async(req, stream)
        .await
        .map_err(|e| e.to_string())?;
    Ok(Client { ws })
}

impl Client {
    async fn send(&mut self, v: Value) {
        self.ws
            .send(Message::text(v.to_string()))
            .await
            .expect("send");
    }

    async fn send_text(&mut self, t: &str) {
        self.ws
            .send(Message::text(t.to_owned()))
            .await
            .expect("send");
    }

    /// The next JSON message, or `None` at the deadline or when the connection ends.
    async fn next_until(&mut self, deadline: Instant) -> Option<Value> {
        loop {
            let left = deadline.checked_duration_since(Instant::now())?;
            match tokio::time::timeout(left, self.ws.next()).await {
                Ok(Some(Ok(Message::Text(t)))) => {
                    return Some(serde_json::from_str(t.as_str()).expect("server sent JSON"));
                }
                Ok(Some(Ok(Message::Close(f)))) => {
                    return Some(
                        json!({"closed": f.map(|f| (u16::from(f.code), f.reason.to_string()))}),
                    );
                }
                Ok(Some(Ok(_))) => continue,
                Ok(Some(Err(_))) | Ok(None) | Err(_) => return None,
            }
        }
    }

    async fn wait_for(&mut self, secs: f64, what: &str, pred: impl Fn(&Value) -> bool) -> Value {
        let deadline = Instant::now() + Duration::from_secs_f64(secs);
        while let Some(v) = self.next_until(deadline).await {
            if pred(&v) {
                return v;
            }
        }
        panic!("no {what} within {secs} s");
    }

    async fn connect(&mut self, messages: Value) -> Value {
        self.send(json!({"MessageKind":"Connect","ClientName":"test","WebLVCVersion":1.0,"Messages":messages}))
            .await;
        self.wait_for(5.0, "ConnectResponse", |v| {
            v["MessageKind"] == "ConnectResponse"
        })
        .await
    }
}

/// The state of test aircraft `entity` at `t_ns`: on a great circle of heading
/// `heading_deg` from (LAT, LON + entity·0.05°) at 100 m/s, level at 1500 m, wings
/// level, as the object model writes it.
fn state(entity: u16, t_ns: i64, heading_deg: f64, marking: &str) -> (Aircraft, Geodetic, f64) {
    let earth = EarthModel::wgs84();
    let dt = (t_ns - T0_NS) as f64 * 1e-9;
    let h = heading_deg.to_radians();
    // Short enough to treat as flat: the geodetic point dt seconds along.
    let d = 100.0 * dt;
    let lat = LAT + (d * h.cos() / 6_371_000.0).to_degrees();
    let lon = LON
        + f64::from(entity) * 0.05
        + (d * h.sin() / (6_371_000.0 * LAT.to_radians().cos())).to_degrees();
    let g = Geodetic::from_deg(lat, lon, 1500.0);
    let p = earth.geodetic_to_ecef(&g);
    let v = c_ecef_to_ned(g.lat_rad, g.lon_rad).transpose()
        * nalgebra::Vector3::new(100.0 * h.cos(), 100.0 * h.sin(), 0.0);
    let o = dis_orientation_from_local(
        g.lat_rad,
        g.lon_rad,
        Euler {
            phi_rad: 0.0,
            theta_rad: 0.0,
            psi_rad: h,
        },
    );
    let a = Aircraft {
        entity_id: EntityIdentifier::new(1, 2, entity),
        sim_time_ns: t_ns,
        entity_type: EntityType {
            kind: 1,
            domain: 2,
            country: 225,
            category: 1,
            subcategory: 3,
            specific: 0,
            extra: 0,
        },
        marking: Marking::new(marking).expect("marking"),
        force_id: Aircraft::FORCE_FRIENDLY,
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
    };
    (a, g, h)
}

/// Publishes aircraft on `domain` every `period` (sim time T0 + k·period) until stopped;
/// `jump_after` (frame, metres) shifts entity 1 east by that much from that frame on.
fn publisher(
    domain: u16,
    t0_ns: i64,
    entities: Vec<(u16, &'static str)>,
    period: Duration,
    jump: Option<(u64, f64)>,
    dispose_at: Option<u64>,
) -> (
    std::sync::Arc<std::sync::atomic::AtomicBool>,
    std::thread::JoinHandle<()>,
) {
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let s = stop.clone();
    let t = std::thread::spawn(move || {
        let fed = Federation::join(domain, "weblvc_test_publisher").expect("join");
        let w = fed.keyed_writer::<Aircraft>(64).expect("writer");
        let start = Instant::now();
        // t0 < 0: the wall clock now (ms), once the writer exists.
        let t0_ns = if t0_ns < 0 {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_millis() as i64 * 1_000_000)
                .unwrap_or(0)
        } else {
            t0_ns
        };
        let mut k: u64 = 0;
        let mut disposed = false;
        while !s.load(std::sync::atomic::Ordering::Relaxed)
            && start.elapsed() < Duration::from_secs(90)
        {
            let t_ns = T0_NS + (k as i64) * period.as_nanos() as i64;
            let stamp_ns = t0_ns + (k as i64) * period.as_nanos() as i64;
            for (e, m) in &entities {
                if disposed && *e == 1 {
                    continue;
                }
                let (mut a, _, _) = state(*e, t_ns, 0.0, m);
                a.sim_time_ns = stamp_ns;
                if let Some((from, metres)) = jump
                    && k >= from
                    && *e == 1
                {
                    let g = EarthModel::wgs84().ecef_to_geodetic(&nalgebra::Vector3::new(
                        a.world_location_ecef_m.x,
                        a.world_location_ecef_m.y,
                        a.world_location_ecef_m.z,
                    ));
                    let east = c_ecef_to_ned(g.lat_rad, g.lon_rad).transpose()
                        * nalgebra::Vector3::new(0.0, metres, 0.0);
                    a.world_location_ecef_m.x += east.x;
                    a.world_location_ecef_m.y += east.y;
                    a.world_location_ecef_m.z += east.z;
                }
                let _ = w.publish(a);
            }
            // Disposed three times, 50 ms apart, as the federates do (a best-effort
            // reader can miss one).
            if let Some(d) = dispose_at
                && (k == d || k == d + 1 || k == d + 2)
            {
                let _ = w.dispose(&EntityIdentifier::new(1, 2, 1));
                disposed = true;
            }
            k += 1;
            let next = start + period * (k as u32);
            if let Some(d) = next.checked_duration_since(Instant::now()) {
                std::thread::sleep(d);
            }
        }
        let _ = w.dispose(&EntityIdentifier::new(1, 2, 1));
    });
    (stop, t)
}

fn period_frame(ts_ms: i64, period_ms: i64) -> i64 {
    (ts_ms * 1_000_000 - T0_NS) / (period_ms * 1_000_000)
}

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn updates_match_dds_in_both_crs_with_filters_bounds_and_dispose() {
    let domain = 40;
    let g = gateway(domain, GatewayConfig::default()).await;
    // Entity 1 disposed after 6 s of 20 Hz.
    let (stop, pubt) = publisher(
        domain,
        T0_NS,
        vec![(1, "ALPHA"), (2, "BRAVO")],
        Duration::from_millis(50),
        None,
        Some(120),
    );
    // ECEF, Unix ms.
    let mut ecef = open(g.addr, None).await.expect("open");
    let r = ecef
        .connect(json!([
            {"MessageKind":"Configure","TimestampFormat":2,"CoordinateReferenceSystem":"urn:ogc:def:crs:EPSG::4978"},
            {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}
        ]))
        .await;
    assert_eq!(r["Connected"], true);
    assert!(r.get("Errors").is_none(), "{r}");
    // WGS-84 (nested 2022 form for the subscription), Unix ms.
    let mut geo = open(g.addr, None).await.expect("open");
    geo.connect(json!([])).await;
    geo.send(json!({"MessageKind":"Configure","TimestampFormat":2,"CoordinateReferenceSystem":"EPSG:4326"}))
        .await;
    let cr = geo
        .wait_for(5.0, "ConfigureResponse", |v| {
            v["MessageKind"] == "ConfigureResponse"
        })
        .await;
    assert_eq!(
        cr,
        json!({"MessageKind":"ConfigureResponse","TimestampFormat":true,"CoordinateReferenceSystem":true})
    );
    geo.send(
        json!({"MessageKind":"SubscribeObject","Object":{"ObjectType":"WebLVC:PhysicalEntity"}}),
    )
    .await;
    // Filtered (BRAVO only) and bounded (a box around entity 2's start only).
    let mut filt = open(g.addr, None).await.expect("open");
    filt.connect(json!([
        {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity",
         "any":{"Marking":["BRAVO","CHARLIE"]},"not":{"all":{"ForceIdentifier":[{"min":2}]}}}
    ]))
    .await;
    let mut bounded = open(g.addr, None).await.expect("open");
    let lon2 = LON + 0.1;
    bounded
        .connect(json!([
            {"MessageKind":"Configure","WorldBounds":{"type":"Polygon","coordinates":[[
                [lon2 - 0.02, LAT - 0.1],[lon2 + 0.02, LAT - 0.1],[lon2 + 0.02, LAT + 0.3],[lon2 - 0.02, LAT + 0.3],[lon2 - 0.02, LAT - 0.1]]]}},
            {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}
        ]))
        .await;

    // ECEF: complete first update, then partial ones; every position within 1 m and
    // every orientation within 0.1° of the published state of the same sim time.
    let first = ecef
        .wait_for(20.0, "AttributeUpdate of 1.2.1", |v| {
            v["MessageKind"] == "AttributeUpdate" && v["ObjectName"] == "1.2.1"
        })
        .await;
    assert_eq!(first["ObjectType"], "WebLVC:PhysicalEntity");
    assert_eq!(first["EntityIdentifier"], json!([1, 2, 1]));
    assert_eq!(first["EntityType"], json!([1, 2, 225, 1, 3, 0, 0]));
    assert_eq!(first["Marking"], "ALPHA");
    assert_eq!(first["ForceIdentifier"], 1);
    assert_eq!(first["DamageState"], 0);
    assert_eq!(first["IsFrozen"], false);
    assert_eq!(first["Coordinates"]["DeadReckoningAlgorithm"], 4);
    let mut checked = 0;
    let mut partial = 0;
    let deadline = Instant::now() + Duration::from_secs(3);
    let mut msgs = vec![first];
    while let Some(v) = ecef.next_until(deadline).await {
        msgs.push(v);
    }
    for v in &msgs {
        if v["MessageKind"] != "AttributeUpdate" || v["ObjectName"] != "1.2.1" {
            continue;
        }
        let k = period_frame(v["Timestamp"].as_i64().expect("ms timestamp"), 50);
        let (a, _, _) = state(1, T0_NS + k * 50_000_000, 0.0, "ALPHA");
        let c = &v["Coordinates"];
        let p = arr(&c["WorldLocation"]);
        let want = a.world_location_ecef_m;
        let err =
            ((p[0] - want.x).powi(2) + (p[1] - want.y).powi(2) + (p[2] - want.z).powi(2)).sqrt();
        assert!(err < 1.0, "position off by {err} m at frame {k}");
        let o = arr(&c["Orientation"]);
        let wo = a.orientation;
        for (got, w) in o.iter().zip([wo.psi_rad, wo.theta_rad, wo.phi_rad]) {
            assert!(
                (got - f64::from(w)).abs().to_degrees() < 0.1,
                "orientation {o:?} vs {wo:?}"
            );
        }
        let vel = arr(&c["VelocityVector"]);
        assert!((vel[0] - f64::from(a.velocity_ecef_mps.x)).abs() < 1e-3);
        if v.get("ObjectType").is_none() {
            partial += 1;
            assert!(
                v.get("Marking").is_none(),
                "a later update repeats the marking: {v}"
            );
        }
        checked += 1;
    }
    assert!(
        checked > 30,
        "only {checked} updates of 1.2.1 in 3 s at 20 Hz"
    );
    assert_eq!(partial, checked - 1);

    // WGS-84: [lat deg, lon deg, h m], NED velocity, heading/pitch/roll.
    let mut geo_checked = 0;
    let deadline = Instant::now() + Duration::from_secs(2);
    while let Some(v) = geo.next_until(deadline).await {
        if v["MessageKind"] != "AttributeUpdate"
            || v["ObjectName"] != "1.2.2"
            || v.get("Coordinates").is_none()
        {
            continue;
        }
        let k = period_frame(v["Timestamp"].as_i64().expect("ms"), 50);
        let (_, gd, h) = state(2, T0_NS + k * 50_000_000, 0.0, "BRAVO");
        let w = arr(&v["Coordinates"]["WorldLocation"]);
        let dn = (w[0] - gd.lat_rad.to_degrees()).to_radians() * 6.37e6;
        let de = (w[1] - gd.lon_rad.to_degrees()).to_radians() * 6.37e6 * LAT.to_radians().cos();
        let du = w[2] - gd.alt_m;
        assert!(
            (dn * dn + de * de + du * du).sqrt() < 1.0,
            "geodetic {w:?} vs {gd:?}"
        );
        let o = arr(&v["Coordinates"]["Orientation"]);
        let dh = (o[0] - h).rem_euclid(std::f64::consts::TAU);
        assert!(
            dh.min(std::f64::consts::TAU - dh).to_degrees() < 0.1,
            "heading {o:?}"
        );
        assert!(
            o[1].to_degrees().abs() < 0.1 && o[2].to_degrees().abs() < 0.1,
            "{o:?}"
        );
        let vel = arr(&v["Coordinates"]["VelocityVector"]);
        assert!(
            (vel[0] - 100.0).abs() < 0.01 && vel[1].abs() < 0.01 && vel[2].abs() < 0.01,
            "{vel:?}"
        );
        geo_checked += 1;
    }
    assert!(geo_checked > 10, "{geo_checked} geodetic updates");

    // The filtered and the bounded clients have only BRAVO.
    for (who, c) in [("filtered", &mut filt), ("bounded", &mut bounded)] {
        let deadline = Instant::now() + Duration::from_secs(1);
        let mut names = std::collections::BTreeSet::new();
        while let Some(v) = c.next_until(deadline).await {
            if v["MessageKind"] == "AttributeUpdate" {
                names.insert(v["ObjectName"].as_str().unwrap_or("").to_string());
            }
        }
        assert_eq!(
            names.into_iter().collect::<Vec<_>>(),
            vec!["1.2.2".to_string()],
            "{who}"
        );
    }

    // Dispose (frame 120, 6 s): ObjectDeleted, then nothing more of 1.2.1.
    let d = ecef
        .wait_for(15.0, "ObjectDeleted of 1.2.1", |v| {
            v["MessageKind"] == "ObjectDeleted"
        })
        .await;
    assert_eq!(d["ObjectName"], "1.2.1");
    let deadline = Instant::now() + Duration::from_millis(500);
    while let Some(v) = ecef.next_until(deadline).await {
        assert_ne!(v["ObjectName"], "1.2.1", "an update after the delete: {v}");
    }
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = pubt.join();
    g.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn server_dead_reckoning_honours_threshold_and_rate() {
    let domain = 41;
    let g = gateway(domain, GatewayConfig::default()).await;
    // 50 Hz, straight and level (DRM_RVW extrapolates it within centimetres); from frame
    // 300 (6 s) entity 1 is 20 m east of its track.
    let (stop, pubt) = publisher(
        domain,
        T0_NS,
        vec![(1, "ALPHA")],
        Duration::from_millis(20),
        Some((300, 20.0)),
        None,
    );
    let mut dr = open(g.addr, None).await.expect("open");
    let r = dr
        .connect(json!([
            {"MessageKind":"Configure","TimestampFormat":2,
             "ServerDeadReckoning":{"Enable":true,"PositionThreshold":5.0,"MaximumRate":4.0}},
            {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}
        ]))
        .await;
    assert_eq!(r["Connected"], true);
    let mut all = open(g.addr, None).await.expect("open");
    all.connect(
        json!([{"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"},
        {"MessageKind":"Configure","TimestampFormat":2}]),
    )
    .await;
    let first = dr
        .wait_for(20.0, "first update", |v| {
            v["MessageKind"] == "AttributeUpdate"
        })
        .await;
    let k0 = period_frame(first["Timestamp"].as_i64().expect("ms"), 20);
    assert!(
        k0 < 250,
        "the first update came too late to test (frame {k0})"
    );
    // Until the jump: on track, nothing (the heartbeat is 5 s: at most one).
    let mut before = Vec::new();
    let mut after = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    while let Some(v) = dr.next_until(deadline).await {
        if v["MessageKind"] != "AttributeUpdate" {
            continue;
        }
        let k = period_frame(v["Timestamp"].as_i64().expect("ms"), 20);
        if k < 300 {
            before.push(k);
        } else {
            after.push(k);
            break;
        }
    }
    let heartbeats = (300 - k0) / 250;
    assert!(
        before.len() as i64 <= heartbeats,
        "on track, yet updates at frames {before:?} (first {k0})"
    );
    assert!(!after.is_empty(), "no update after a 20 m jump");
    assert!(
        after[0] - 300 <= 25,
        "the jump was sent {} frames late",
        after[0] - 300
    );
    // The client without server dead reckoning gets every frame (minus coalescing).
    let mut n = 0;
    let deadline = Instant::now() + Duration::from_secs(2);
    while let Some(v) = all.next_until(deadline).await {
        if v["MessageKind"] == "AttributeUpdate" {
            n += 1;
        }
    }
    assert!(n > 60, "{n} updates in 2 s at 50 Hz");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = pubt.join();
    g.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_origin_and_limits() {
    let domain = 42;
    let g = gateway(
        domain,
        GatewayConfig {
            max_clients: 3,
            ..Default::default()
        },
    )
    .await;
    // A DDS reader of /fom/autopilot and /fom/stop_freeze: what reaches the federation.
    let fed = Federation::join(domain, "weblvc_test_reader").expect("join");
    let mut ap = fed.keyed_reader::<AutopilotCommand>(16).expect("reader");
    let mut sf = fed.reader::<StopFreeze>(16).expect("reader");

    // Before Connect: closed with a reason.
    let mut early = open(g.addr, None).await.expect("open");
    early
        .send(json!({"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}))
        .await;
    let c = early
        .wait_for(5.0, "close", |v| v.get("closed").is_some())
        .await;
    assert_eq!(c["closed"][0], 1008, "{c}");
    assert!(
        c["closed"][1].as_str().unwrap_or("").contains("Connect"),
        "{c}"
    );

    // A foreign origin is refused; the page's own (IP literal) is not.
    assert!(open(g.addr, Some("http://evil.example")).await.is_err());
    let own = format!("http://{}", g.addr);
    let mut c1 = open(g.addr, Some(&own)).await.expect("same origin");
    c1.connect(json!([])).await;
    for bad in [
        "{this is not json",
        r#"{"MessageKind":"Teleport"}"#,
        r#"{"MessageKind":7}"#,
        r#"[1,2,3]"#,
        r#"{"MessageKind":"Configure","TimestampFormat":"fast","CoordinateReferenceSystem":"EPSG:3857"}"#,
        r#"{"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity","all":{"Marking":{"min":true}}}"#,
        r#"{"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand","Target":"1.2.3","HeadingEngaged":true,"HeadingTrueRad":12.0}"#,
        r#"{"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand","Target":"1.2.3","HeadingTrueRad":"east"}"#,
        r#"{"MessageKind":"Interaction","InteractionType":"WebLVC:StopFreeze","ReceivingEntity":"0.0.0"}"#,
        r#"{"MessageKind":"Interaction","InteractionType":"aerofed:PilotInput","Target":"1.2.3","StickRollNorm":3}"#,
        r#"{"MessageKind":"AttributeUpdate","ObjectName":"1.2.3","Marking":"X"}"#,
    ] {
        c1.send_text(bad).await;
    }
    c1.send(json!({"MessageKind":"StatusLogRequest"})).await;
    let log = c1
        .wait_for(5.0, "StatusLogResponse", |v| {
            v["MessageKind"] == "StatusLogResponse"
        })
        .await;
    let msgs: Vec<String> = log["Status"]
        .as_array()
        .expect("Status")
        .iter()
        .map(|e| e["Message"].as_str().unwrap_or("").to_string())
        .collect();
    let expect = [
        "not JSON",
        "unknown MessageKind \"Teleport\"",
        "MessageKind must be a string",
        "not a JSON object",
        "Configure.TimestampFormat",
        "Configure.CoordinateReferenceSystem",
        "SubscribeObject.all.Marking",
        "HeadingTrueRad",
        "ReceivingEntity",
        "StickRollNorm",
        "AttributeUpdate.ObjectName",
    ];
    for e in expect {
        assert!(
            msgs.iter().any(|m| m.contains(e)),
            "no status entry with {e:?} in {msgs:#?}"
        );
    }
    assert!(
        msgs.iter()
            .any(|m| m.contains("AutopilotCommand.heading_true_rad = 12: outside")),
        "{msgs:#?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.contains("invalid type") && m.contains("HeadingTrueRad")),
        "{msgs:#?}"
    );
    // Entries are timestamped and counted from 0.
    assert_eq!(log["Status"][0]["Index"], 0);
    assert!(
        log["Status"][0]["Timestamp"]
            .as_str()
            .unwrap_or("")
            .ends_with('Z')
    );
    // Nothing reached DDS; a valid command then does (the connection stayed open).
    tokio::time::sleep(Duration::from_millis(1500)).await;
    assert!(
        ap.try_recv().ok().flatten().is_none(),
        "an invalid autopilot command reached DDS"
    );
    assert!(
        sf.try_recv().ok().flatten().is_none(),
        "an invalid StopFreeze reached DDS"
    );
    c1.send(
        json!({"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand",
        "Target":"1.2.3","HeadingEngaged":true,"HeadingTrueRad":1.0,"SequenceNumber":5}),
    )
    .await;
    let got = tokio::time::timeout(Duration::from_secs(10), ap.recv())
        .await
        .expect("the valid command within 10 s")
        .expect("read");
    let aerofed::dds::Received::Sample { value, .. } = got else {
        panic!("{got:?}")
    };
    assert_eq!(value.target, EntityIdentifier::new(1, 2, 3));
    assert!(value.heading_engaged && (value.heading_true_rad - 1.0).abs() < 1e-6);
    assert_eq!(value.sequence_number, 5);

    // A frame over 64 KiB ends the connection (code 1009); others are unaffected.
    let mut big = open(g.addr, None).await.expect("open");
    big.connect(json!([])).await;
    let huge = format!(
        r#"{{"MessageKind":"StatusLogRequest","Pad":"{}"}}"#,
        "x".repeat(70 * 1024)
    );
    let _ = big.ws.send(Message::text(huge)).await;
    let c = big
        .wait_for(5.0, "close", |v| v.get("closed").is_some())
        .await;
    assert_eq!(c["closed"][0], 1009, "{c}");
    // The client limit (3): c1, and two more; the fourth is refused (503).
    tokio::time::sleep(Duration::from_millis(300)).await;
    let _c2 = open(g.addr, None).await.expect("second");
    let _c3 = open(g.addr, None).await.expect("third");
    let r = open(g.addr, None).await;
    assert!(
        r.as_ref().is_err_and(|e| e.contains("503")),
        "{:?}",
        r.err()
    );
    c1.send(json!({"MessageKind":"StatusLogRequest","Offset":100}))
        .await;
    let l = c1
        .wait_for(5.0, "StatusLogResponse", |v| {
            v["MessageKind"] == "StatusLogResponse"
        })
        .await;
    assert_eq!(l["Status"], json!([]));
    drop(fed);
    g.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn interactions_reach_a_real_aircraft_federate() {
    let domain = 43;
    let repo = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let fed = Command::new(env!("CARGO_BIN_EXE_aerofed"))
        .args(["federate", "aircraft", "--model"])
        .arg(repo.join("tables/p68b"))
        .args([
            "--entity",
            "1.1.7",
            "--marking",
            "PAPA7",
            "--heading-deg",
            "0",
        ])
        .args([
            "--lat-deg",
            "52.3",
            "--lon-deg",
            "10.5",
            "--alt-m",
            "1500",
            "--tas-mps",
            "70",
        ])
        .args([
            "--autopilot",
            "--domain",
            &domain.to_string(),
            "--duration",
            "90",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawning the aircraft federate");
    let _fed = ChildGuard(Some(fed));
    let g = gateway(domain, GatewayConfig::default()).await;
    let mut c = open(g.addr, None).await.expect("open");
    c.connect(json!([
        {"MessageKind":"Configure","CoordinateReferenceSystem":"urn:ogc:def:crs:EPSG::4326","TimestampFormat":1},
        {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"},
        {"MessageKind":"SubscribeInteraction","InteractionType":"aerofed:Acknowledge"}
    ]))
    .await;
    let heading = |v: &Value| v["Coordinates"]["Orientation"][0].as_f64();
    let first = c
        .wait_for(60.0, "the aircraft", |v| {
            v["MessageKind"] == "AttributeUpdate" && v["ObjectName"] == "1.1.7"
        })
        .await;
    assert_eq!(first["Marking"], "PAPA7");
    assert!(first["Timestamp"].is_f64(), "format 1 is seconds: {first}");
    let h0 = heading(&first).expect("heading");
    assert!(
        h0.to_degrees()
            .rem_euclid(360.0)
            .min(360.0 - h0.to_degrees().rem_euclid(360.0))
            < 3.0,
        "{h0}"
    );
    // Turn to 090 at the same altitude and speed.
    c.send(json!({"MessageKind":"Interaction","InteractionType":"aerofed:AutopilotCommand",
        "Target":"1.1.7","SequenceNumber":1,"HeadingEngaged":true,"HeadingTrueRad":std::f64::consts::FRAC_PI_2,
        "AltitudeEngaged":true,"AltMslM":1500.0,"AirspeedEngaged":true,"AirspeedKind":0,"AirspeedMps":70.0}))
        .await;
    let turned = c
        .wait_for(60.0, "a heading past 060", |v| {
            v["ObjectName"] == "1.1.7"
                && heading(v).is_some_and(|h| h.to_degrees() > 60.0 && h.to_degrees() < 120.0)
        })
        .await;
    assert!(heading(&turned).is_some());
    // Freeze through WebLVC:StopFreeze; the aircraft acknowledges and reports IsFrozen.
    c.send(json!({"MessageKind":"Interaction","InteractionType":"WebLVC:StopFreeze",
        "ReceivingEntity":"1.1.7","RequestIdentifier":77,"Reason":1,"ReflectValues":true,"UpdateAttributes":true}))
        .await;
    let mut acked = false;
    let mut frozen = false;
    let deadline = Instant::now() + Duration::from_secs(15);
    while !(acked && frozen) {
        let Some(v) = c.next_until(deadline).await else {
            break;
        };
        if v["MessageKind"] == "Interaction"
            && v["InteractionType"] == "aerofed:Acknowledge"
            && v["RequestId"] == 77
        {
            assert_eq!(v["OriginatingEntity"], "1.1.7", "{v}");
            assert_eq!(v["ResponseFlag"], 1, "{v}");
            acked = true;
        }
        if v["ObjectName"] == "1.1.7" && v["IsFrozen"] == true {
            frozen = true;
        }
    }
    assert!(acked, "no Acknowledge of the StopFreeze");
    assert!(frozen, "IsFrozen never became true");
    c.send(json!({"MessageKind":"Interaction","InteractionType":"WebLVC:StartResume","ReceivingEntity":"1.1.7"}))
        .await;
    c.wait_for(15.0, "IsFrozen false", |v| {
        v["ObjectName"] == "1.1.7" && v["IsFrozen"] == false
    })
    .await;
    g.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_client_does_not_delay_another() {
    let domain = 44;
    let g = gateway(domain, GatewayConfig::default()).await;
    let ents: Vec<(u16, &'static str)> = (1..=40u16).map(|e| (e, "MANY")).collect();
    // Sim time = the wall clock (ms), so the reader can tell how late an update is.
    let (stop, pubt) = publisher(domain, -1, ents, Duration::from_micros(16_667), None, None);
    // The stalled client: a small receive buffer, subscribes, never reads again.
    let sock = tokio::net::TcpSocket::new_v4().expect("socket");
    sock.set_recv_buffer_size(4096).expect("rcvbuf");
    let stream = sock.connect(g.addr).await.expect("connect");
    let req = format!("ws://{}/weblvc", g.addr)
        .into_client_request()
        .expect("req");
    let (mut stalled, _) = tokio_tungstenite::client_async(req, stream)
        .await
        .expect("ws");
    stalled
        .send(Message::text(
            json!({"MessageKind":"Connect","Messages":[{"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}]})
                .to_string(),
        ))
        .await
        .expect("send");
    let mut reader = open(g.addr, None).await.expect("open");
    reader
        .connect(json!([{"MessageKind":"Configure","TimestampFormat":2},
            {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}]))
        .await;
    reader
        .wait_for(20.0, "updates", |v| v["MessageKind"] == "AttributeUpdate")
        .await;
    // Let the stalled client's socket fill (the reader keeps reading), then measure.
    let deadline = Instant::now() + Duration::from_secs(3);
    while reader.next_until(deadline).await.is_some() {}
    let mut lat_ms = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(4);
    while let Some(v) = reader.next_until(deadline).await {
        if v["MessageKind"] == "AttributeUpdate" {
            let now_ms = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_millis() as i64)
                .unwrap_or(0);
            lat_ms.push(now_ms - v["Timestamp"].as_i64().expect("ms"));
        }
    }
    // The publisher's sim time runs with its wall clock from T0: updates per second
    // and how far behind the newest sample the reader is.
    let n = lat_ms.len();
    assert!(
        n as f64 / 4.0 > 40.0 * 60.0 * 0.5,
        "the reader got {n} updates in 4 s (40 aircraft at 60 Hz)"
    );
    lat_ms.sort_unstable();
    let p99 = lat_ms[n * 99 / 100];
    // A sanity bound (timing is the benchmark's): the reader is not held back by the
    // stalled client (which would make it seconds late).
    assert!(p99 < 500, "the reader's p99 is {p99} ms behind the samples");
    eprintln!(
        "reader beside a stalled client: {n} updates in 4 s, p50 {} ms, p99 {p99} ms",
        lat_ms[n / 2]
    );
    let counters = aerofed::weblvc::gateway::lock(&g.gateway).all_client_counters();
    let coalesced: Vec<u64> = counters.iter().map(|(_, c)| c.updates_coalesced).collect();
    let max_coalesced = coalesced.iter().copied().max().unwrap_or(0);
    assert!(
        max_coalesced > 1000,
        "the stalled client's queue did not coalesce: {coalesced:?}"
    );
    // The stalled client's queue holds at most one entry per object.
    let pending = aerofed::weblvc::gateway::lock(&g.gateway).max_pending();
    assert!(pending <= 40, "{pending} pending entries for 40 objects");
    drop(stalled);
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = pubt.join();
    g.stop().await;
}

//! `aerofed bench weblvc`: the WebLVC gateway under load (an edge module: processes,
//! sockets, clocks).
//!
//! - **Gateway**: `aerofed federate weblvc` as a process of its own (so its CPU time is
//!   its own: `/proc/PID/stat` utime + stime over each phase, all its threads).
//! - **Publisher**: this process writes `--aircraft` aircraft on `/fom/aircraft` at
//!   `--rate-hz` (one RustDDS keyed writer, absolute deadlines), each sample stamped
//!   with the wall clock (its `sim_time_ns`), so a client can tell its age.
//! - **Clients**: `--clients` WebSocket clients in this process, each subscribed to
//!   `WebLVC:PhysicalEntity` with `TimestampFormat` 2 (Unix ms); a client counts the
//!   updates it receives and their latency, receive time minus the sample's time. The
//!   timestamps are whole milliseconds (truncated), so a latency can read up to 1 ms
//!   high; the reader scans the text for `"Timestamp":` instead of parsing the JSON,
//!   to keep the measuring cheap.
//! - **Phases**: `--seconds` with every client reading, then `--seconds` with client 0
//!   stalled (a 4 KiB receive buffer it stops reading): the others' figures are
//!   compared.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures::{SinkExt, StreamExt};
use serde::Serialize;

use crate::dds::Federation;
use crate::earth::{EarthModel, Geodetic};
use crate::federation::wire::{
    Aircraft, EntityIdentifier, EntityType, Marking, Vector3d, Vector3f,
};

/// One client's figures in one phase.
#[derive(Debug, Clone, Serialize)]
pub struct ClientFigures {
    /// Client index.
    pub client: usize,
    /// Updates received per second.
    pub updates_per_s: f64,
    /// Latency from the DDS sample's time to receipt, ms.
    pub latency_p50_ms: f64,
    /// 99th percentile.
    pub latency_p99_ms: f64,
    /// Largest.
    pub latency_max_ms: f64,
}

/// One phase.
#[derive(Debug, Clone, Serialize)]
pub struct PhaseFigures {
    /// `all reading` or `client 0 stalled`.
    pub phase: String,
    /// Samples published per second.
    pub published_per_s: f64,
    /// The gateway process's CPU time over the phase / its wall time (1.0 = one core).
    pub gateway_cpu_cores: f64,
    /// Per reading client.
    pub clients: Vec<ClientFigures>,
    /// Worst p99 over the reading clients, ms.
    pub worst_p99_ms: f64,
    /// Median of the reading clients' p99, ms.
    pub median_p99_ms: f64,
    /// Lowest updates/s of a reading client.
    pub min_updates_per_s: f64,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct WebLvcBenchReport {
    /// Aircraft published.
    pub aircraft: usize,
    /// Rate, Hz.
    pub rate_hz: f64,
    /// Clients.
    pub clients: usize,
    /// Seconds per phase.
    pub seconds: f64,
    /// Every client reading.
    pub all_reading: PhaseFigures,
    /// Client 0 stalled.
    pub one_stalled: PhaseFigures,
    /// Change of the median client p99 (stalled phase against the first), %.
    pub p99_change_pct: f64,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let i = ((v.len() - 1) as f64 * p).round() as usize;
    v[i.min(v.len() - 1)]
}

fn unix_ms_f64() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64() * 1e3)
        .unwrap_or(0.0)
}

fn proc_cpu_s(pid: u32) -> Option<f64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let rest = text.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    // After the command: state is field 3; utime 14, stime 15 (1-based in proc(5)).
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    // USER_HZ is 100 on Linux.
    Some((utime + stime) / 100.0)
}

fn timestamp_ms(text: &str) -> Option<i64> {
    let i = text.find("\"Timestamp\":")? + 12;
    let digits: String = text[i..]
        .chars()
        .take_while(|c| c.is_ascii_digit())
        .collect();
    digits.parse().ok()
}

/// Per-client counters shared with its task.
#[derive(Default)]
struct Tally {
    lat_ms: std::sync::Mutex<Vec<f64>>,
    count: AtomicU64,
}

async fn client_task(
    addr: String,
    index: usize,
    tally: Arc<Tally>,
    measuring: Arc<AtomicBool>,
    stall: Arc<AtomicBool>,
    done: Arc<AtomicBool>,
) -> Result<(), String> {
    use tokio_tungstenite::tungstenite::Message;
    use tokio_tungstenite::tungstenite::client::IntoClientRequest;
    let sock = tokio::net::TcpSocket::new_v4().map_err(|e| e.to_string())?;
    if index == 0 {
        sock.set_recv_buffer_size(4096).map_err(|e| e.to_string())?;
    }
    let sa: std::net::SocketAddr = addr.parse().map_err(|e| format!("{addr}: {e}"))?;
    let stream = sock.connect(sa).await.map_err(|e| e.to_string())?;
    let req = format!("ws://{addr}/weblvc")
        .into_client_request()
        .map_err(|e| e.to_string())?;
    let (mut ws, _) = tokio_tungstenite::client_async(req, stream)
        .await
        .map_err(|e| e.to_string())?;
    let hello = serde_json::json!({"MessageKind":"Connect","ClientName":format!("bench{index}"),
        "Messages":[{"MessageKind":"Configure","TimestampFormat":2},
                    {"MessageKind":"SubscribeObject","ObjectType":"WebLVC:PhysicalEntity"}]});
    ws.send(Message::text(hello.to_string()))
        .await
        .map_err(|e| e.to_string())?;
    let mut local = Vec::with_capacity(1 << 16);
    while !done.load(Ordering::Relaxed) {
        if stall.load(Ordering::Relaxed) {
            tokio::time::sleep(Duration::from_millis(50)).await;
            continue;
        }
        let m = match tokio::time::timeout(Duration::from_millis(200), ws.next()).await {
            Ok(Some(Ok(m))) => m,
            Ok(Some(Err(e))) => return Err(e.to_string()),
            Ok(None) => return Err("connection closed".into()),
            Err(_) => continue,
        };
        if let Message::Text(t) = m
            && measuring.load(Ordering::Relaxed)
            && let Some(ts) = timestamp_ms(t.as_str())
        {
            local.push(unix_ms_f64() - ts as f64);
            tally.count.fetch_add(1, Ordering::Relaxed);
            if local.len() >= 4096 {
                tally
                    .lat_ms
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .append(&mut local);
            }
        }
        if !measuring.load(Ordering::Relaxed) && !local.is_empty() {
            tally
                .lat_ms
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .append(&mut local);
        }
    }
    Ok(())
}

fn record(entity: u16, t_ns: i64, k: u64, rate_hz: f64, earth: &EarthModel) -> Aircraft {
    // Aircraft on a 40 x 25 grid 2 km apart, each flying east at 100 m/s.
    let i = f64::from(entity % 40);
    let j = f64::from(entity / 40);
    let t_s = k as f64 / rate_hz;
    let lat = 50.0 + j * 0.018;
    let lon =
        8.0 + i * 0.028 + (100.0 * t_s / (6_371_000.0 * 50f64.to_radians().cos())).to_degrees();
    let g = Geodetic::from_deg(lat, lon, 1500.0 + j * 30.0);
    let p = earth.geodetic_to_ecef(&g);
    let v = crate::earth::c_ecef_to_ned(g.lat_rad, g.lon_rad).transpose()
        * nalgebra::Vector3::new(0.0, 100.0, 0.0);
    Aircraft {
        entity_id: EntityIdentifier::new(9, 9, entity),
        sim_time_ns: t_ns,
        entity_type: EntityType {
            kind: 1,
            domain: 2,
            country: 225,
            ..Default::default()
        },
        marking: Marking::new(&format!("B{entity:04}")).unwrap_or_default(),
        force_id: Aircraft::FORCE_FRIENDLY,
        dead_reckoning_algorithm: Aircraft::DRM_RVW,
        world_location_ecef_m: Vector3d {
            x: p.x,
            y: p.y,
            z: p.z,
        },
        orientation: crate::federation::mapping::dis_orientation_from_local(
            g.lat_rad,
            g.lon_rad,
            crate::math::Euler {
                phi_rad: 0.0,
                theta_rad: 0.0,
                psi_rad: std::f64::consts::FRAC_PI_2,
            },
        ),
        velocity_ecef_mps: Vector3f {
            x: v.x as f32,
            y: v.y as f32,
            z: v.z as f32,
        },
        ..Default::default()
    }
}

/// Runs the benchmark (see the module docs). `gateway` is the command that starts
/// `aerofed federate weblvc --listen 127.0.0.1:0 --domain D` (the caller adds nothing).
pub fn run(
    aircraft: usize,
    clients: usize,
    rate_hz: f64,
    seconds: f64,
    domain: u16,
    mut gateway: Command,
) -> Result<WebLvcBenchReport, String> {
    if aircraft == 0 || aircraft > 60_000 {
        return Err(format!("--aircraft {aircraft}: must be 1-60000"));
    }
    if clients < 2 {
        return Err(format!(
            "--clients {clients}: at least 2 (one is stalled in the second phase)"
        ));
    }
    if !(seconds.is_finite() && seconds >= 1.0) {
        return Err(format!("--seconds {seconds}: must be at least 1"));
    }
    let mut child = gateway
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("starting the gateway: {e}"))?;
    let pid = child.id();
    let stdout = child.stdout.take().ok_or("the gateway's stdout")?;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(i) = line.find("ws://") {
                let addr = line[i + 5..].trim_end_matches("/weblvc").to_string();
                let _ = tx.send(addr);
            }
        }
    });
    let result = (|| {
        let addr = rx
            .recv_timeout(Duration::from_secs(30))
            .map_err(|_| "the gateway printed no address within 30 s".to_string())?;
        measure(&addr, pid, aircraft, clients, rate_hz, seconds, domain)
    })();
    // SIGTERM: the gateway stops cleanly; kill if it does not.
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(5) {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let _ = child.wait();
    result
}

fn measure(
    addr: &str,
    pid: u32,
    aircraft: usize,
    clients: usize,
    rate_hz: f64,
    seconds: f64,
    domain: u16,
) -> Result<WebLvcBenchReport, String> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| e.to_string())?;
    let measuring = Arc::new(AtomicBool::new(false));
    let done = Arc::new(AtomicBool::new(false));
    let stall = Arc::new(AtomicBool::new(false));
    let no_stall = Arc::new(AtomicBool::new(false));
    let tallies: Vec<Arc<Tally>> = (0..clients).map(|_| Arc::new(Tally::default())).collect();
    let mut tasks = Vec::new();
    for (i, t) in tallies.iter().enumerate() {
        let s = if i == 0 {
            stall.clone()
        } else {
            no_stall.clone()
        };
        tasks.push(rt.spawn(client_task(
            addr.to_string(),
            i,
            t.clone(),
            measuring.clone(),
            s,
            done.clone(),
        )));
    }
    // The publisher, on this thread.
    let fed =
        Federation::join(domain, "aerofed_bench_weblvc_publisher").map_err(|e| e.to_string())?;
    let w = fed
        .keyed_writer::<Aircraft>(aircraft)
        .map_err(|e| e.to_string())?;
    let earth = EarthModel::wgs84();
    let period = Duration::from_secs_f64(1.0 / rate_hz);
    let start = Instant::now();
    let warmup = Duration::from_secs(5);
    let phase = Duration::from_secs_f64(seconds);
    let mut k: u64 = 0;
    let mut published = [0u64; 2];
    let mut marks: Vec<(Instant, Option<f64>)> = Vec::new();
    let mut stage = 0; // 0 warm-up, 1 all reading, 2 settle, 3 stalled
    let mut phase_tallies: Vec<Vec<(u64, Vec<f64>)>> = Vec::new();
    let take = |tallies: &[Arc<Tally>]| -> Vec<(u64, Vec<f64>)> {
        tallies
            .iter()
            .map(|t| {
                let v = std::mem::take(
                    &mut *t
                        .lat_ms
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner),
                );
                (t.count.swap(0, Ordering::Relaxed), v)
            })
            .collect()
    };
    loop {
        let now = Instant::now();
        let el = now - start;
        match stage {
            0 if el >= warmup => {
                measuring.store(true, Ordering::Relaxed);
                marks.push((now, proc_cpu_s(pid)));
                stage = 1;
            }
            1 if el >= warmup + phase => {
                measuring.store(false, Ordering::Relaxed);
                marks.push((now, proc_cpu_s(pid)));
                std::thread::sleep(Duration::from_millis(300));
                phase_tallies.push(take(&tallies));
                stall.store(true, Ordering::Relaxed);
                stage = 2;
            }
            // Give the stalled client's socket 3 s to fill.
            2 if el >= warmup + phase + Duration::from_secs(3) => {
                measuring.store(true, Ordering::Relaxed);
                marks.push((Instant::now(), proc_cpu_s(pid)));
                stage = 3;
            }
            3 if el >= warmup + phase * 2 + Duration::from_secs(3) => {
                measuring.store(false, Ordering::Relaxed);
                marks.push((now, proc_cpu_s(pid)));
                std::thread::sleep(Duration::from_millis(300));
                phase_tallies.push(take(&tallies));
                break;
            }
            _ => {}
        }
        let t_ns = crate::federate::aircraft::unix_now_ns();
        for e in 0..aircraft {
            let entity = u16::try_from(e + 1).unwrap_or(u16::MAX);
            if w.publish(record(entity, t_ns, k, rate_hz, &earth)).is_ok() {
                match stage {
                    1 => published[0] += 1,
                    3 => published[1] += 1,
                    _ => {}
                }
            }
        }
        k += 1;
        let next = start + period.mul_f64(k as f64);
        if let Some(d) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(d);
        }
    }
    done.store(true, Ordering::Relaxed);
    for t in tasks {
        if let Ok(Err(e)) = rt.block_on(t) {
            tracing::warn!("bench client: {e}");
        }
    }
    let figures =
        |name: &str, tallies: &mut [(u64, Vec<f64>)], m0: usize, skip0: bool, pubs: u64| {
            let (t0, c0) = marks[m0];
            let (t1, c1) = marks[m0 + 1];
            let wall = (t1 - t0).as_secs_f64();
            let cpu = match (c0, c1) {
                (Some(a), Some(b)) => (b - a) / wall,
                _ => f64::NAN,
            };
            let mut out = Vec::new();
            for (i, (n, lat)) in tallies.iter_mut().enumerate() {
                if skip0 && i == 0 {
                    continue;
                }
                out.push(ClientFigures {
                    client: i,
                    updates_per_s: *n as f64 / wall,
                    latency_p50_ms: percentile(lat, 0.5),
                    latency_p99_ms: percentile(lat, 0.99),
                    latency_max_ms: percentile(lat, 1.0),
                });
            }
            let mut p99: Vec<f64> = out.iter().map(|c| c.latency_p99_ms).collect();
            let worst = p99.iter().copied().fold(f64::NAN, f64::max);
            let median = percentile(&mut p99, 0.5);
            let min_rate = out
                .iter()
                .map(|c| c.updates_per_s)
                .fold(f64::INFINITY, f64::min);
            PhaseFigures {
                phase: name.to_string(),
                published_per_s: pubs as f64 / wall,
                gateway_cpu_cores: cpu,
                clients: out,
                worst_p99_ms: worst,
                median_p99_ms: median,
                min_updates_per_s: min_rate,
            }
        };
    let mut t1 = phase_tallies.remove(0);
    let mut t2 = phase_tallies.remove(0);
    // Compare the same clients: 1.. in both phases.
    let all_reading = figures("all reading", &mut t1, 0, false, published[0]);
    let one_stalled = figures("client 0 stalled", &mut t2, 2, true, published[1]);
    let base: Vec<f64> = all_reading
        .clients
        .iter()
        .filter(|c| c.client != 0)
        .map(|c| c.latency_p99_ms)
        .collect();
    let mut base = base;
    let base_median = percentile(&mut base, 0.5);
    Ok(WebLvcBenchReport {
        aircraft,
        rate_hz,
        clients,
        seconds,
        p99_change_pct: (one_stalled.median_p99_ms / base_median - 1.0) * 100.0,
        all_reading,
        one_stalled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_scan_and_percentiles() {
        assert_eq!(
            timestamp_ms(
                r#"{"MessageKind":"AttributeUpdate","ObjectName":"1.2.3","Timestamp":1748768400123,"X":1}"#
            ),
            Some(1_748_768_400_123)
        );
        assert_eq!(timestamp_ms(r#"{"MessageKind":"ConnectResponse"}"#), None);
        let mut v = vec![3.0, 1.0, 2.0, 4.0, 5.0];
        assert_eq!(percentile(&mut v, 0.5), 3.0);
        assert_eq!(percentile(&mut v, 1.0), 5.0);
        assert!(proc_cpu_s(std::process::id()).is_some_and(|s| s >= 0.0));
    }
}

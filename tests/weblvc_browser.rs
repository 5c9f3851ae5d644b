//! The live view in a real browser: Debian's `chromium`, headless, driven over the
//! DevTools protocol (a WebSocket, with the same crate as the gateway). A real-time
//! exercise runs with `--weblvc 127.0.0.1:0` (domain 46); the page must show its
//! aircraft, the browser console must stay free of errors, and a heading typed into
//! the page and sent with its button must turn the aircraft, and its Freeze and Resume
//! buttons must freeze and resume it. The screenshot goes to
//! `target/weblvc-view.png`. Skipped when chromium is missing, except under CI.

mod common;

use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::ChildGuard;
use futures::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio::net::TcpStream;
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;

fn chromium() -> Option<PathBuf> {
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.is_file())
}

/// A minimal DevTools protocol client: commands by id, events kept.
struct Cdp {
    ws: WebSocketStream<TcpStream>,
    next_id: u64,
    events: Vec<Value>,
}

impl Cdp {
    async fn open(url: &str) -> Cdp {
        let req = url.into_client_request().expect("devtools url");
        let host = req.uri().authority().expect("authority").to_string();
        let stream = TcpStream::connect(host).await.expect("devtools port");
        let config = WebSocketConfig::default()
            .max_message_size(Some(64 << 20))
            .max_frame_size(Some(64 << 20));
        let (ws, _) = tokio_tungstenite::client_async_with_config(req, stream, Some(config))
            .await
            .expect("devtools websocket");
        Cdp {
            ws,
            next_id: 1,
            events: Vec::new(),
        }
    }

    async fn call(&mut self, method: &str, params: Value, session: Option<&str>) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        let mut msg = json!({"id": id, "method": method, "params": params});
        if let Some(s) = session {
            msg["sessionId"] = Value::from(s);
        }
        self.ws
            .send(Message::text(msg.to_string()))
            .await
            .expect("cdp send");
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let left = deadline
                .checked_duration_since(Instant::now())
                .unwrap_or_else(|| panic!("no answer to {method}"));
            let m = tokio::time::timeout(left, self.ws.next())
                .await
                .unwrap_or_else(|_| panic!("no answer to {method}"));
            let Some(Ok(Message::Text(t))) = m else {
                continue;
            };
            let v: Value = serde_json::from_str(t.as_str()).expect("cdp json");
            if v["id"] == id {
                if let Some(e) = v.get("error") {
                    panic!("{method}: {e}");
                }
                return v["result"].clone();
            }
            self.events.push(v);
        }
    }

    async fn eval(&mut self, session: &str, expr: &str) -> Value {
        let r = self
            .call(
                "Runtime.evaluate",
                json!({"expression": expr, "returnByValue": true, "awaitPromise": true}),
                Some(session),
            )
            .await;
        if let Some(e) = r.get("exceptionDetails") {
            panic!("{expr}: {e}");
        }
        r["result"]["value"].clone()
    }

    /// Console errors, uncaught exceptions and browser log errors seen so far.
    fn errors(&self) -> Vec<String> {
        self.events
            .iter()
            .filter_map(|e| match e["method"].as_str()? {
                "Runtime.exceptionThrown" => Some(e["params"]["exceptionDetails"].to_string()),
                "Runtime.consoleAPICalled" if e["params"]["type"] == "error" => {
                    Some(e["params"]["args"].to_string())
                }
                "Log.entryAdded" if e["params"]["entry"]["level"] == "error" => {
                    Some(e["params"]["entry"].to_string())
                }
                _ => None,
            })
            .collect()
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            _ => return None,
        } as u32)
    };
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let (mut acc, mut bits) = (0u32, 0);
    for c in s.bytes().filter_map(val) {
        acc = (acc << 6) | c;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    out
}

fn heading_deg_js() -> &'static str {
    "(() => { const a = [...window.aerofedView.aircraft.values()].find(x => x.t !== null); \
     return a ? ((a.hdg * 180 / Math.PI) % 360 + 360) % 360 : null; })()"
}

struct Session {
    cdp: Cdp,
    s: String,
    _ex: ChildGuard,
    _chrome: ChildGuard,
}

/// Starts `config` as a real-time exercise with `--weblvc 127.0.0.1:0` on `domain` and
/// opens its live view in headless chromium (DevTools session `s`).
async fn open_view(browser: &std::path::Path, config: &str, domain: u16, scratch: &str) -> Session {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = common::scratch(scratch);
    // The README's main command, served live.
    let mut ex = Command::new(env!("CARGO_BIN_EXE_aerofed"))
        .args(["exercise"])
        .arg(repo.join(config))
        .args([
            "--domain",
            &domain.to_string(),
            "--duration",
            "120",
            "--no-pictures",
            "--weblvc",
            "127.0.0.1:0",
            "--out",
        ])
        .arg(out.join("exercise"))
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("spawning the exercise");
    let stdout = ex.stdout.take().expect("stdout");
    let ex_guard = ChildGuard(Some(ex));
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Some(rest) = line.strip_prefix("live view: ") {
                let url = rest.split_whitespace().next().unwrap_or("").to_string();
                let _ = tx.send(url);
            }
        }
    });
    let url = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the exercise printed the live view's URL");
    assert!(
        url.starts_with("http://127.0.0.1:") && url.ends_with('/'),
        "{url}"
    );

    // Chromium, headless, DevTools on a port of its choosing.
    let profile = out.join("profile");
    std::fs::create_dir_all(&profile).expect("profile dir");
    let chrome = Command::new(browser)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-extensions",
            "--remote-debugging-port=0",
            "--window-size=1500,900",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("about:blank")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawning chromium");
    let chrome_guard = ChildGuard(Some(chrome));
    let port_file = profile.join("DevToolsActivePort");
    let t0 = Instant::now();
    let devtools = loop {
        if let Ok(text) = std::fs::read_to_string(&port_file) {
            let mut lines = text.lines();
            if let (Some(port), Some(path)) = (lines.next(), lines.next()) {
                break format!("ws://127.0.0.1:{}{}", port.trim(), path.trim());
            }
        }
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "chromium wrote no DevToolsActivePort"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let mut cdp = Cdp::open(&devtools).await;
    let target = cdp
        .call("Target.createTarget", json!({"url": "about:blank"}), None)
        .await;
    let target_id = target["targetId"].as_str().expect("targetId").to_string();
    let att = cdp
        .call(
            "Target.attachToTarget",
            json!({"targetId": target_id, "flatten": true}),
            None,
        )
        .await;
    let s = att["sessionId"].as_str().expect("sessionId").to_string();
    for m in ["Runtime.enable", "Log.enable", "Page.enable"] {
        cdp.call(m, json!({}), Some(&s)).await;
    }
    cdp.call(
        "Emulation.setDeviceMetricsOverride",
        json!({"width": 1500, "height": 900, "deviceScaleFactor": 1, "mobile": false}),
        Some(&s),
    )
    .await;
    cdp.call("Page.navigate", json!({"url": url}), Some(&s))
        .await;

    Session {
        cdp,
        s,
        _ex: ex_guard,
        _chrome: chrome_guard,
    }
}

async fn screenshot(cdp: &mut Cdp, s: &str, path: &std::path::Path) {
    let shot = cdp
        .call("Page.captureScreenshot", json!({"format": "png"}), Some(s))
        .await;
    let png = base64_decode(shot["data"].as_str().expect("png data"));
    assert!(png.starts_with(b"\x89PNG"), "not a PNG");
    std::fs::write(path, &png).expect("writing the screenshot");
    eprintln!("screenshot: {} ({} bytes)", path.display(), png.len());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn live_view_shows_the_exercise_and_turns_an_aircraft() {
    let Some(browser) = chromium() else {
        common::skip_or_fail("chromium is not installed (apt-get install chromium)");
        return;
    };
    let Session {
        mut cdp,
        s,
        _ex,
        _chrome,
    } = open_view(
        &browser,
        "launch-configs/p68b-level-49s.toml",
        46,
        "weblvc_browser",
    )
    .await;
    // The aircraft appears in the table.
    let t0 = Instant::now();
    loop {
        let rows = cdp
            .eval(
                &s,
                "[...document.querySelectorAll('#rows tr')].map(r => r.innerText)",
            )
            .await;
        if rows.as_array().is_some_and(|r| {
            r.iter()
                .any(|t| t.as_str().unwrap_or("").contains("VICTOR"))
        }) {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(40),
            "the page shows no VICTOR: {rows}"
        );
        tokio::time::sleep(Duration::from_millis(250)).await;
    }
    let conn = cdp
        .eval(&s, "document.getElementById('conn').textContent")
        .await;
    assert_eq!(conn, "open");
    let h0 = cdp
        .eval(&s, heading_deg_js())
        .await
        .as_f64()
        .expect("heading");
    // Select it in the table, type a heading 60° to the right and press Send.
    let target_deg = (h0 + 60.0).rem_euclid(360.0).round();
    let clicked = cdp
        .eval(
            &s,
            &format!(
                "(() => {{ const tr = [...document.querySelectorAll('#rows tr')].find(r => r.innerText.includes('VICTOR')); \
                 tr.click(); document.getElementById('hdg').value = '{target_deg}'; \
                 const b = document.getElementById('send'); if (b.disabled) return 'disabled'; b.click(); return 'sent'; }})()"
            ),
        )
        .await;
    assert_eq!(clicked, "sent");
    // It turns: within 5° of the new heading within 60 s (a standard-rate turn takes 20 s).
    let t0 = Instant::now();
    let mut h = h0;
    while t0.elapsed() < Duration::from_secs(60) {
        tokio::time::sleep(Duration::from_millis(500)).await;
        h = cdp.eval(&s, heading_deg_js()).await.as_f64().unwrap_or(h);
        let off = (h - target_deg).rem_euclid(360.0);
        if off.min(360.0 - off) < 5.0 {
            break;
        }
    }
    let off = (h - target_deg).rem_euclid(360.0);
    assert!(
        off.min(360.0 - off) < 5.0,
        "heading {h:.1}° after 60 s, commanded {target_deg}° (from {h0:.1}°)"
    );
    let log = cdp
        .eval(&s, "document.getElementById('log').innerText")
        .await;
    assert!(
        log.as_str().unwrap_or("").contains("autopilot to VICTOR"),
        "{log}"
    );
    // Freeze and Resume from the page: the table's frozen column follows IsFrozen.
    let frozen_cell = "(() => { const tr = [...document.querySelectorAll('#rows tr')].find(r => r.innerText.includes('VICTOR')); \
                       return tr ? tr.lastElementChild.textContent : null; })()";
    for (button, want) in [("freeze", "yes"), ("resume", "–")] {
        let clicked = cdp
            .eval(&s, &format!("(() => {{ const b = document.getElementById('{button}'); if (b.disabled) return 'disabled'; b.click(); return 'ok'; }})()"))
            .await;
        assert_eq!(clicked, "ok", "{button}");
        let t0 = Instant::now();
        loop {
            let cell = cdp.eval(&s, frozen_cell).await;
            if cell == want {
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(15),
                "after {button} the frozen column reads {cell}"
            );
            tokio::time::sleep(Duration::from_millis(250)).await;
        }
    }
    // Let the trail grow a little, then the picture.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .map(|p| p.join("weblvc-view.png"))
        .expect("target dir");
    screenshot(&mut cdp, &s, &path).await;
    // Drain pending events, then: no console errors.
    cdp.eval(&s, "1").await;
    let errors = cdp.errors();
    assert!(errors.is_empty(), "browser console errors: {errors:#?}");
}

/// The README's picture: 20 P68Bs in four holds (`racetrack-20.toml`) 40 s into the
/// exercise. Not run by default (`cargo test --release --test weblvc_browser --
/// --ignored` writes `target/weblvc-racetrack.png`).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore]
async fn racetrack_picture() {
    let Some(browser) = chromium() else {
        common::skip_or_fail("chromium is not installed (apt-get install chromium)");
        return;
    };
    let Session {
        mut cdp,
        s,
        _ex,
        _chrome,
    } = open_view(
        &browser,
        "launch-configs/racetrack-20.toml",
        47,
        "weblvc_racetrack",
    )
    .await;
    tokio::time::sleep(Duration::from_secs(40)).await;
    let n = cdp
        .eval(&s, "document.querySelectorAll('#rows tr').length")
        .await;
    assert_eq!(n, 20, "rows");
    cdp.eval(
        &s,
        "document.querySelector('#rows tr:nth-child(3)').click(); 1",
    )
    .await;
    tokio::time::sleep(Duration::from_secs(1)).await;
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .map(|p| p.join("weblvc-racetrack.png"))
        .expect("target dir");
    screenshot(&mut cdp, &s, &path).await;
    cdp.eval(&s, "1").await;
    let errors = cdp.errors();
    assert!(errors.is_empty(), "browser console errors: {errors:#?}");
}

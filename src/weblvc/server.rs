//! The WebLVC server (edge: sockets, tokio): one TCP listener for
//!
//! - `GET /` — the live view (HTML and JavaScript built into the binary; the page
//!   loads nothing from anywhere else, its Content-Security-Policy says so), `GET
//!   /view.js`, and `GET /overlay.json` (routes and holds of the exercise, if any);
//! - `GET /weblvc` with `Upgrade: websocket` — the WebLVC protocol (RFC 6455, no
//!   subprotocol), one JSON object per text frame.
//!
//! The request head is read and checked here (at most 16 KiB, 5 s): the `Origin`
//! header of a WebSocket request must be the page's own origin on an IP-literal or
//! `localhost` host (a named host could be a DNS-rebinding attack), or one given with
//! `--allow-origin` (`*` allows any); a request without `Origin` (not a browser) is
//! allowed. Frames and messages are limited to 64 KiB, clients to the gateway's
//! `max_clients` (503 beyond). Each client has one task that reads its frames into the
//! gateway and, when the gateway signals its queue, renders and sends what is queued;
//! a client that does not take its data within [`ServerConfig::send_timeout`] is
//! dropped. Nothing in a client's task holds the gateway's lock while it waits.

use std::future::Future;
use std::net::SocketAddr;
use std::time::Duration;

use futures::{SinkExt, StreamExt};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpListener, TcpStream};
use tokio_tungstenite::WebSocketStream;
use tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode;
use tokio_tungstenite::tungstenite::protocol::{CloseFrame, Role, WebSocketConfig};
use tokio_tungstenite::tungstenite::{Message, handshake::derive_accept_key};
use tracing::{debug, info, warn};

use super::gateway::{Outcome, Renderer, SharedGateway, lock};
use super::protocol::MAX_MESSAGE_BYTES;

/// The live view's page.
pub const VIEW_HTML: &str = include_str!("view.html");
/// The live view's script.
pub const VIEW_JS: &str = include_str!("view.js");
/// The WebSocket path.
pub const WS_PATH: &str = "/weblvc";
/// Largest request head accepted, bytes.
pub const MAX_HEAD_BYTES: usize = 16 * 1024;

/// Settings of the server.
#[derive(Debug, Clone, PartialEq)]
pub struct ServerConfig {
    /// Origins allowed besides the page's own (`--allow-origin`; `*` = any).
    pub allow_origins: Vec<String>,
    /// Longest time for a request head to arrive.
    pub head_timeout: Duration,
    /// Longest time a client may take to accept one batch of frames.
    pub send_timeout: Duration,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            allow_origins: Vec::new(),
            head_timeout: Duration::from_secs(5),
            send_timeout: Duration::from_secs(60),
        }
    }
}

/// Why the server could not start.
#[derive(Debug, thiserror::Error)]
pub enum ServerError {
    /// The address could not be bound.
    #[error("WebLVC server: cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// The runtime or thread could not be made.
    #[error("WebLVC server: {0}")]
    Runtime(std::io::Error),
}

/// Whether a WebSocket request from `origin` (its `Origin` header) to `host` (its
/// `Host` header) is allowed (see the module docs).
pub fn origin_allowed(origin: Option<&str>, host: Option<&str>, allow: &[String]) -> bool {
    let Some(origin) = origin else {
        return true;
    };
    if allow
        .iter()
        .any(|a| a == "*" || a.eq_ignore_ascii_case(origin))
    {
        return true;
    }
    let Some(host) = host else {
        return false;
    };
    if !origin.eq_ignore_ascii_case(&format!("http://{host}")) {
        return false;
    }
    let name = if let Some(rest) = host.strip_prefix('[') {
        rest.split(']').next().unwrap_or("")
    } else {
        host.rsplit_once(':').map_or(host, |(h, _)| h)
    };
    name.eq_ignore_ascii_case("localhost") || name.parse::<std::net::IpAddr>().is_ok()
}

fn http_response(status: &str, content_type: &str, body: &[u8], extra: &str) -> Vec<u8> {
    let mut out = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {content_type}\r\nContent-Length: {}\r\n\
         Cache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n{extra}\r\n",
        body.len()
    )
    .into_bytes();
    out.extend_from_slice(body);
    out
}

fn text_response(status: &str, body: &str) -> Vec<u8> {
    http_response(status, "text/plain; charset=utf-8", body.as_bytes(), "")
}

fn header<'a>(req: &'a httparse::Request<'_, '_>, name: &str) -> Option<&'a str> {
    req.headers
        .iter()
        .find(|h| h.name.eq_ignore_ascii_case(name))
        .and_then(|h| std::str::from_utf8(h.value).ok())
}

fn unix_now_ns() -> i64 {
    crate::federate::aircraft::unix_now_ns()
}

/// Serves `listener` until `shutdown` completes.
pub async fn serve(
    listener: TcpListener,
    gateway: SharedGateway,
    config: ServerConfig,
    shutdown: impl Future<Output = ()>,
) {
    tokio::pin!(shutdown);
    let config = std::sync::Arc::new(config);
    loop {
        tokio::select! {
            () = &mut shutdown => break,
            r = listener.accept() => match r {
                Ok((stream, peer)) => {
                    let g = gateway.clone();
                    let c = config.clone();
                    tokio::spawn(async move {
                        if let Err(e) = connection(stream, peer, g, &c).await {
                            debug!(%peer, error = %e, "connection ended");
                        }
                    });
                }
                Err(e) => {
                    warn!(error = %e, "accepting a connection failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
            },
        }
    }
}

async fn read_head(stream: &mut TcpStream) -> std::io::Result<Option<(Vec<u8>, usize)>> {
    let mut buf = Vec::with_capacity(2048);
    let mut chunk = [0u8; 2048];
    loop {
        let n = stream.read(&mut chunk).await?;
        if n == 0 {
            return Ok(None);
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(p) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            return Ok(Some((buf, p + 4)));
        }
        if buf.len() > MAX_HEAD_BYTES {
            return Ok(Some((buf, 0)));
        }
    }
}

async fn connection(
    mut stream: TcpStream,
    peer: SocketAddr,
    gateway: SharedGateway,
    config: &ServerConfig,
) -> std::io::Result<()> {
    let _ = stream.set_nodelay(true);
    let head = match tokio::time::timeout(config.head_timeout, read_head(&mut stream)).await {
        Ok(Ok(Some(h))) => h,
        Ok(Ok(None)) | Err(_) => return Ok(()),
        Ok(Err(e)) => return Err(e),
    };
    let (buf, head_len) = head;
    if head_len == 0 {
        let r = text_response(
            "431 Request Header Fields Too Large",
            "request head over 16 KiB\n",
        );
        return stream.write_all(&r).await;
    }
    let mut headers = [httparse::EMPTY_HEADER; 64];
    let mut req = httparse::Request::new(&mut headers);
    match req.parse(&buf[..head_len]) {
        Ok(httparse::Status::Complete(_)) => {}
        _ => {
            let r = text_response("400 Bad Request", "malformed HTTP request\n");
            return stream.write_all(&r).await;
        }
    }
    let method = req.method.unwrap_or("");
    let path = req.path.unwrap_or("/");
    let path = path.split('?').next().unwrap_or("/");
    if method != "GET" {
        let r = text_response("405 Method Not Allowed", "only GET\n");
        return stream.write_all(&r).await;
    }
    let host = header(&req, "Host").unwrap_or("");
    match path {
        "/" | "/index.html" => {
            let csp = format!(
                "Content-Security-Policy: default-src 'none'; script-src 'self'; style-src 'unsafe-inline'; \
                 img-src 'self' data:; connect-src 'self' ws://{host}\r\n"
            );
            let r = http_response(
                "200 OK",
                "text/html; charset=utf-8",
                VIEW_HTML.as_bytes(),
                &csp,
            );
            stream.write_all(&r).await
        }
        "/view.js" => {
            let r = http_response(
                "200 OK",
                "text/javascript; charset=utf-8",
                VIEW_JS.as_bytes(),
                "",
            );
            stream.write_all(&r).await
        }
        "/overlay.json" => {
            let body = lock(&gateway).overlay().to_string();
            let r = http_response("200 OK", "application/json", body.as_bytes(), "");
            stream.write_all(&r).await
        }
        "/favicon.ico" => {
            let r = http_response("204 No Content", "image/x-icon", b"", "");
            stream.write_all(&r).await
        }
        WS_PATH => {
            let upgrade =
                header(&req, "Upgrade").is_some_and(|v| v.eq_ignore_ascii_case("websocket"));
            let key = header(&req, "Sec-WebSocket-Key").map(str::to_owned);
            let version_ok =
                header(&req, "Sec-WebSocket-Version").is_some_and(|v| v.trim() == "13");
            let origin = header(&req, "Origin").map(str::to_owned);
            let (Some(key), true, true) = (key, upgrade, version_ok) else {
                let r = text_response(
                    "426 Upgrade Required",
                    "this is the WebLVC WebSocket endpoint (RFC 6455, version 13)\n",
                );
                return stream.write_all(&r).await;
            };
            if !origin_allowed(origin.as_deref(), Some(host), &config.allow_origins) {
                warn!(%peer, origin = origin.as_deref().unwrap_or(""), "WebSocket refused: origin not allowed");
                let r = text_response(
                    "403 Forbidden",
                    "origin not allowed (same origin on localhost or an IP address, or --allow-origin)\n",
                );
                return stream.write_all(&r).await;
            }
            let added = lock(&gateway).add_client();
            let (id, notify) = match added {
                Ok(x) => x,
                Err(e) => {
                    warn!(%peer, "WebSocket refused: {e}");
                    let r = text_response("503 Service Unavailable", &format!("{e}\n"));
                    return stream.write_all(&r).await;
                }
            };
            let resp = format!(
                "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                 Sec-WebSocket-Accept: {}\r\n\r\n",
                derive_accept_key(key.trim().as_bytes())
            );
            if let Err(e) = stream.write_all(resp.as_bytes()).await {
                lock(&gateway).remove_client(id);
                return Err(e);
            }
            let ws_config = WebSocketConfig::default()
                .max_message_size(Some(MAX_MESSAGE_BYTES))
                .max_frame_size(Some(MAX_MESSAGE_BYTES))
                .max_write_buffer_size(4 * 1024 * 1024);
            let leftover = buf[head_len..].to_vec();
            let ws = WebSocketStream::from_partially_read(
                stream,
                leftover,
                Role::Server,
                Some(ws_config),
            )
            .await;
            info!(%peer, client = id, "WebSocket client");
            session(ws, id, notify, &gateway, config).await;
            lock(&gateway).remove_client(id);
            info!(%peer, client = id, "WebSocket client gone");
            Ok(())
        }
        _ => {
            let r = text_response("404 Not Found", "not found\n");
            stream.write_all(&r).await
        }
    }
}

fn close_frame(code: CloseCode, reason: &str) -> Message {
    // A close reason is limited to 123 bytes.
    let mut r = reason.to_owned();
    while r.len() > 123 {
        r.pop();
    }
    Message::Close(Some(CloseFrame {
        code,
        reason: r.into(),
    }))
}

async fn session(
    ws: WebSocketStream<TcpStream>,
    id: super::gateway::ClientId,
    notify: std::sync::Arc<tokio::sync::Notify>,
    gateway: &SharedGateway,
    config: &ServerConfig,
) {
    let (mut sink, mut stream) = ws.split();
    let mut renderer = Renderer::new();
    loop {
        tokio::select! {
            biased;
            msg = stream.next() => match msg {
                Some(Ok(Message::Text(t))) => {
                    let o = lock(gateway).handle_text(id, t.as_str(), unix_now_ns());
                    if let Outcome::Close(reason) = o {
                        info!(client = id, %reason, "closing a client");
                        let _ = tokio::time::timeout(
                            Duration::from_secs(1),
                            sink.send(close_frame(CloseCode::Policy, &reason)),
                        )
                        .await;
                        return;
                    }
                }
                Some(Ok(Message::Binary(_))) => {
                    debug!(client = id, "binary frame ignored");
                }
                Some(Ok(Message::Close(_))) | None => return,
                Some(Ok(_)) => {}
                Some(Err(e)) => {
                    info!(client = id, error = %e, "client connection error");
                    if matches!(e, tokio_tungstenite::tungstenite::Error::Capacity(_)) {
                        let _ = tokio::time::timeout(
                            Duration::from_secs(1),
                            sink.send(close_frame(CloseCode::Size, "message over 64 KiB")),
                        )
                        .await;
                    }
                    return;
                }
            },
            () = notify.notified() => {
                let Some(batch) = lock(gateway).drain(id) else { return };
                let close = batch.close.clone();
                let frames = renderer.render(batch);
                let send = async {
                    for f in frames {
                        sink.feed(Message::text(f)).await?;
                    }
                    sink.flush().await
                };
                match tokio::time::timeout(config.send_timeout, send).await {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => {
                        debug!(client = id, error = %e, "sending failed");
                        return;
                    }
                    Err(_) => {
                        warn!(client = id, "client took no data for {:?}: dropped", config.send_timeout);
                        return;
                    }
                }
                if let Some(reason) = close {
                    warn!(client = id, %reason, "closing a client");
                    let _ = tokio::time::timeout(
                        Duration::from_secs(1),
                        sink.send(close_frame(CloseCode::Again, &reason)),
                    )
                    .await;
                    return;
                }
            }
        }
    }
}

/// A server running on a thread of its own (for a synchronous caller such as the
/// exercise runner). Stops when dropped.
pub struct WebLvcServer {
    local_addr: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl WebLvcServer {
    /// Binds `addr` and serves `gateway` on a new thread (tokio, one worker).
    pub fn start(
        addr: &str,
        gateway: SharedGateway,
        config: ServerConfig,
    ) -> Result<Self, ServerError> {
        let rt = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("weblvc")
            .enable_all()
            .build()
            .map_err(ServerError::Runtime)?;
        let listener =
            rt.block_on(TcpListener::bind(addr))
                .map_err(|source| ServerError::Bind {
                    addr: addr.to_owned(),
                    source,
                })?;
        let local_addr = listener.local_addr().map_err(ServerError::Runtime)?;
        let (tx, rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("weblvc-server".into())
            .spawn(move || {
                rt.block_on(serve(listener, gateway, config, async {
                    let _ = rx.await;
                }));
                rt.shutdown_timeout(Duration::from_millis(200));
            })
            .map_err(ServerError::Runtime)?;
        Ok(Self {
            local_addr,
            stop: Some(tx),
            thread: Some(thread),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.local_addr
    }

    /// The live view's URL.
    pub fn url(&self) -> String {
        format!("http://{}/", self.local_addr)
    }
}

impl Drop for WebLvcServer {
    fn drop(&mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origins() {
        let none: Vec<String> = Vec::new();
        assert!(origin_allowed(None, Some("127.0.0.1:8088"), &none));
        assert!(origin_allowed(
            Some("http://127.0.0.1:8088"),
            Some("127.0.0.1:8088"),
            &none
        ));
        assert!(origin_allowed(
            Some("http://localhost:8088"),
            Some("localhost:8088"),
            &none
        ));
        assert!(origin_allowed(
            Some("http://[::1]:8088"),
            Some("[::1]:8088"),
            &none
        ));
        assert!(!origin_allowed(
            Some("http://evil.example"),
            Some("127.0.0.1:8088"),
            &none
        ));
        // DNS rebinding: same origin, but a name that is not localhost.
        assert!(!origin_allowed(
            Some("http://evil.example:8088"),
            Some("evil.example:8088"),
            &none
        ));
        let allow = vec!["http://sim.lan:8088".to_string()];
        assert!(origin_allowed(
            Some("http://sim.lan:8088"),
            Some("sim.lan:8088"),
            &allow
        ));
        assert!(origin_allowed(Some("http://x"), None, &["*".to_string()]));
        assert!(!origin_allowed(Some("http://127.0.0.1:9"), None, &none));
    }

    #[test]
    fn the_page_loads_nothing_from_outside() {
        for text in [VIEW_HTML, VIEW_JS] {
            for bad in ["http://", "https://", "//cdn", "@import"] {
                assert!(!text.contains(bad), "{bad} in the page");
            }
        }
    }
}

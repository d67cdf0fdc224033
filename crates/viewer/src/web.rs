//! The web front: the page, its scripts and three.js (all compiled into the binary), the latest
//! frame over a WebSocket (`/ws`) or plain HTTP (`/state`), the log controls (`POST
//! /control`), and the page's report of what it draws (`POST /report`, `GET /report`; see
//! [`report`](crate::report)).
//!
//! Built on `tiny_http` (a small threaded HTTP server) and `tungstenite` (the WebSocket
//! protocol). Each request, and so each WebSocket, gets a thread of its own that waits for a newer frame in the
//! [`Latest`](crate::latest::Latest) slot and sends it; a tab that reads slowly only makes its own
//! thread skip frames.

use std::io::Read;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::Sender;
use std::time::Duration;

use base64::Engine;
use tiny_http::{Header, Method, Request, Response, Server, StatusCode};
use tungstenite::protocol::{Role, WebSocket};
use tungstenite::{Bytes, Message};

use crate::feed::FrameSlot;
use crate::replay::Control;
use crate::report::{MAX_REPORT_BYTES, ReportError, Reports};

/// The files of the page, served from the binary.
const FILES: &[(&str, &str, &[u8])] = &[
    (
        "/",
        "text/html; charset=utf-8",
        include_bytes!("../static/index.html"),
    ),
    (
        "/viewer.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../static/viewer.js"),
    ),
    (
        "/vendor/three/three.module.min.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../static/vendor/three/three.module.min.js"),
    ),
    (
        "/vendor/three/three.core.min.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../static/vendor/three/three.core.min.js"),
    ),
    (
        "/vendor/three/OrbitControls.js",
        "text/javascript; charset=utf-8",
        include_bytes!("../static/vendor/three/OrbitControls.js"),
    ),
    (
        "/vendor/three/LICENSE",
        "text/plain; charset=utf-8",
        include_bytes!("../static/vendor/three/LICENSE"),
    ),
];

/// The GUID every WebSocket accept key is derived with (RFC 6455, section 1.3).
const WEBSOCKET_GUID: &str = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";

/// The `Sec-WebSocket-Accept` value for a client's `Sec-WebSocket-Key`.
pub fn accept_key(key: &str) -> String {
    let mut sha = sha1_smol::Sha1::new();
    sha.update(key.trim().as_bytes());
    sha.update(WEBSOCKET_GUID.as_bytes());
    base64::engine::general_purpose::STANDARD.encode(sha.digest().bytes())
}

/// At most this many tabs are served at once (each has a thread); more are turned away with
/// 503 so that a flood of connections cannot exhaust the machine.
pub const MAX_TABS: usize = 64;

/// The web server, bound and ready to [`serve`](WebServer::serve).
pub struct WebServer {
    server: Server,
    handler: Arc<Handler>,
}

/// What every request thread shares.
struct Handler {
    slot: FrameSlot,
    controls: Option<Sender<Control>>,
    tabs: AtomicUsize,
    reports: Reports,
    /// Where to read the page's files first (`--page-dir`), if anywhere.
    page_dir: Option<PathBuf>,
}

impl WebServer {
    /// Binds `addr`. `controls` is where `POST /control` commands go (log playback only).
    pub fn bind(
        addr: SocketAddr,
        slot: FrameSlot,
        controls: Option<Sender<Control>>,
    ) -> anyhow::Result<WebServer> {
        let server = Server::http(addr).map_err(|e| {
            anyhow::anyhow!("cannot listen on http://{addr}/ ({e}); pick another --port")
        })?;
        Ok(WebServer {
            server,
            handler: Arc::new(Handler {
                slot,
                controls,
                tabs: AtomicUsize::new(0),
                reports: Reports::new(),
                page_dir: None,
            }),
        })
    }

    /// Serves the page's files from `dir` where it has them (same names: `index.html`,
    /// `viewer.js`, `vendor/three/...`), else the built-in ones: to work on the page, or to
    /// measure another version of it, without rebuilding. Only the page's own file names are
    /// looked up, so nothing else in `dir` is reachable.
    pub fn with_page_dir(mut self, dir: PathBuf) -> WebServer {
        if let Some(handler) = Arc::get_mut(&mut self.handler) {
            handler.page_dir = Some(dir);
        }
        self
    }

    /// The address it listens on (useful with port 0).
    pub fn addr(&self) -> Option<SocketAddr> {
        self.server.server_addr().to_ip()
    }

    /// Answers requests until the process ends. Each request is answered on a thread of its
    /// own, so a browser that stops reading in the middle of three.js holds up nobody else.
    pub fn serve(self) {
        for request in self.server.incoming_requests() {
            let handler = Arc::clone(&self.handler);
            let spawned = std::thread::Builder::new()
                .name("http".into())
                .spawn(move || handler.handle(request));
            if let Err(e) = spawned {
                tracing::warn!("cannot start a thread for a request: {e}");
            }
        }
    }
}

impl Handler {
    fn handle(&self, mut request: Request) {
        let path = request.url().split('?').next().unwrap_or("/").to_string();
        let method = request.method().clone();
        let result = match (method, path.as_str()) {
            (Method::Get, "/ws") => {
                self.upgrade(request);
                return;
            }
            (Method::Get, "/state") => {
                let (_, frame) = self.slot.get();
                request.respond(with_type(
                    Response::from_data(frame.as_bytes().to_vec()),
                    "application/json",
                ))
            }
            (Method::Post, "/control") => {
                let mut body = String::new();
                let read = request
                    .as_reader()
                    .take(256)
                    .read_to_string(&mut body)
                    .is_ok();
                let reply = match (
                    &self.controls,
                    read.then(|| Control::parse(&body)).flatten(),
                ) {
                    (None, _) => (409, "controls only work when playing a log (--log)"),
                    (Some(_), None) => (400, "unknown command: play, pause, speed X, seek T"),
                    (Some(tx), Some(control)) => match tx.send(control) {
                        Ok(()) => (200, "ok"),
                        Err(_) => (503, "playback has stopped"),
                    },
                };
                request.respond(Response::from_string(reply.1).with_status_code(reply.0))
            }
            (Method::Post, "/report") => {
                // One byte more than allowed, so a body that is too long is seen as such.
                let mut body = Vec::new();
                let read = request
                    .as_reader()
                    .take(MAX_REPORT_BYTES as u64 + 1)
                    .read_to_end(&mut body);
                let reply = match read.map(|_| self.reports.accept(&body)) {
                    Err(e) => (400, format!("the report could not be read: {e}")),
                    Ok(Ok(())) => (200, "ok".to_string()),
                    Ok(Err(e @ ReportError::TooLarge)) => (413, e.to_string()),
                    Ok(Err(e @ ReportError::Malformed(_))) => (400, e.to_string()),
                };
                request.respond(Response::from_string(reply.1).with_status_code(reply.0))
            }
            (Method::Get, "/report") => match self.reports.latest() {
                Some(report) => {
                    request.respond(with_type(Response::from_string(report), "application/json"))
                }
                None => request.respond(
                    Response::from_string("no report yet (open the page with ?report=1)")
                        .with_status_code(404),
                ),
            },
            (Method::Get, path) => match FILES
                .iter()
                .find(|(p, _, _)| *p == path || (path == "/index.html" && *p == "/"))
            {
                Some((name, content_type, body)) => {
                    let body = self.page_file(name).unwrap_or_else(|| body.to_vec());
                    request.respond(with_type(Response::from_data(body), content_type))
                }
                None => request.respond(Response::from_string("not found").with_status_code(404)),
            },
            _ => request.respond(Response::from_string("method not allowed").with_status_code(405)),
        };
        if let Err(e) = result {
            tracing::debug!("a browser went away before its answer was sent: {e}");
        }
    }

    /// The page file `name` (a path of [`FILES`]) from `--page-dir`, if it is there.
    fn page_file(&self, name: &str) -> Option<Vec<u8>> {
        let dir = self.page_dir.as_ref()?;
        let relative = if name == "/" {
            "index.html"
        } else {
            &name[1..]
        };
        std::fs::read(dir.join(relative)).ok()
    }

    fn upgrade(&self, request: Request) {
        let header = |name: &str| {
            request
                .headers()
                .iter()
                .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
                .map(|h| h.value.as_str().to_string())
        };
        let wants_websocket =
            header("Upgrade").is_some_and(|v| v.eq_ignore_ascii_case("websocket"));
        let Some(key) = header("Sec-WebSocket-Key").filter(|_| wants_websocket) else {
            let reply = Response::from_string("this address takes WebSocket connections only")
                .with_status_code(400);
            request.respond(reply).ok();
            return;
        };
        if self.tabs.fetch_add(1, Ordering::SeqCst) >= MAX_TABS {
            self.tabs.fetch_sub(1, Ordering::SeqCst);
            tracing::warn!("more than {MAX_TABS} tabs: one turned away");
            let reply = Response::from_string("too many viewer tabs").with_status_code(503);
            request.respond(reply).ok();
            return;
        }
        let response = Response::new_empty(StatusCode(101)).with_header(
            Header::from_bytes("Sec-WebSocket-Accept", accept_key(&key))
                .expect("an accept key is a valid header value"),
        );
        let stream = request.upgrade("websocket", response);
        tracing::debug!("a browser tab connected");
        send_frames(
            WebSocket::from_raw_socket(stream, Role::Server, None),
            &self.slot,
        );
        self.tabs.fetch_sub(1, Ordering::SeqCst);
    }
}

fn with_type<R: Read>(response: Response<R>, content_type: &str) -> Response<R> {
    match Header::from_bytes("Content-Type", content_type) {
        Ok(h) => response.with_header(h),
        Err(()) => response,
    }
}

/// Sends every newer frame to one tab until it goes away. With nothing new for a second it sends
/// a ping, so a tab that closed is noticed.
fn send_frames<S: std::io::Read + std::io::Write>(mut socket: WebSocket<S>, slot: &FrameSlot) {
    let mut seen = 0;
    // The current frame first, whatever its version.
    let (version, frame) = slot.get();
    if socket.send(Message::Text(frame)).is_err() {
        return;
    }
    seen = seen.max(version);
    loop {
        let message = match slot.wait_newer(seen, Duration::from_secs(1)) {
            Some((version, frame)) => {
                seen = version;
                Message::Text(frame)
            }
            None => Message::Ping(Bytes::new()),
        };
        if let Err(e) = socket.send(message) {
            tracing::debug!("a browser tab went away: {e}");
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accept_key_of_the_rfc_example() {
        assert_eq!(
            accept_key("dGhlIHNhbXBsZSBub25jZQ=="),
            "s3pPLMBiTxaQ9kYGzzhZRbK+xOo="
        );
    }
}

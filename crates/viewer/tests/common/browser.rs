//! Headless Chromium driven over the DevTools protocol (a WebSocket of JSON commands), with the
//! WebSocket client of these tests: no browser-driver crate needed.

use std::io::{BufRead, BufReader};
use std::net::{SocketAddr, TcpStream};
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use base64::Engine;
use tungstenite::protocol::WebSocket;

use super::{get, temp_dir, ws_connect_path};

/// The Chromium binary: `$CHROMIUM`, else `/usr/bin/chromium`. `None` (after printing why) when
/// there is none, which the tests take as a skip, except with `CI=true`, where `.ci/run`
/// installs Debian's `chromium` package first and its absence is a failure.
pub fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("CHROMIUM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/bin/chromium"));
    if path.is_file() {
        return Some(path);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "CI=true but there is no Chromium at {} (apt-get install chromium)",
            path.display()
        );
    }
    eprintln!(
        "skipping: no Chromium at {} (apt-get install chromium, or set CHROMIUM)",
        path.display()
    );
    None
}

/// One headless Chromium showing one page; killed when dropped.
pub struct Browser {
    child: Child,
    page: WebSocket<TcpStream>,
    next_id: u64,
    profile: PathBuf,
}

impl Browser {
    /// Starts `chromium` on `url` (a window of `width` x `height`) and attaches to its page.
    /// `$CHROMIUM_FLAGS` (split at spaces) is added to its command line.
    pub fn open(chromium: &std::path::Path, url: &str, width: u32, height: u32) -> Browser {
        let profile = temp_dir(&format!("chromium-{width}"));
        let mut child = Command::new(chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--no-first-run",
                "--disable-gpu-sandbox",
                // WebGL in software: no GPU on a build machine.
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                "--remote-debugging-port=0",
                &format!("--window-size={width},{height}"),
                &format!("--user-data-dir={}", profile.display()),
            ])
            // Extra flags for measurements (e.g. another GL backend: `--use-angle=gl`); a later
            // switch overrides an earlier one of the same name.
            .args(
                std::env::var("CHROMIUM_FLAGS")
                    .unwrap_or_default()
                    .split_whitespace(),
            )
            .arg(url)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("starting chromium");
        // "DevTools listening on ws://127.0.0.1:PORT/devtools/browser/..." on stderr.
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(rest) = line.split("ws://").nth(1) {
                    let addr = rest.split('/').next().unwrap_or_default().to_string();
                    tx.send(addr).ok();
                }
            }
        });
        let devtools: SocketAddr = rx
            .recv_timeout(Duration::from_secs(20))
            .expect("chromium printed no DevTools address")
            .parse()
            .unwrap();
        // The page target's WebSocket path.
        let mut path = None;
        for _ in 0..100 {
            let (_, body) = get(devtools, "/json/list");
            let targets: serde_json::Value = serde_json::from_slice(&body).unwrap_or_default();
            path = targets.as_array().and_then(|targets| {
                targets.iter().find_map(|t| {
                    let ws = t["webSocketDebuggerUrl"].as_str()?;
                    let (_, rest) = ws.split_once("//")?;
                    let (_, path) = rest.split_once('/')?;
                    (t["type"] == "page").then(|| format!("/{path}"))
                })
            });
            if path.is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        let page = ws_connect_path(devtools, &path.expect("no page target"));
        // A page busy drawing in software may take a while to answer.
        page.get_ref()
            .set_read_timeout(Some(Duration::from_secs(30)))
            .unwrap();
        Browser {
            child,
            page,
            next_id: 0,
            profile,
        }
    }

    /// Sends a DevTools command and returns its `result`.
    pub fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        self.next_id += 1;
        let id = self.next_id;
        let command = serde_json::json!({ "id": id, "method": method, "params": params });
        self.page
            .send(tungstenite::Message::text(command.to_string()))
            .unwrap();
        loop {
            let message = self.page.read().unwrap();
            let Ok(text) = message.to_text() else {
                continue;
            };
            let Ok(reply) = serde_json::from_str::<serde_json::Value>(text) else {
                continue;
            };
            if reply["id"] == id {
                assert!(reply["error"].is_null(), "{method}: {reply}");
                return reply["result"].clone();
            }
        }
    }

    /// Evaluates `expression` in the page and returns its value.
    pub fn eval(&mut self, expression: &str) -> serde_json::Value {
        let result = self.call(
            "Runtime.evaluate",
            serde_json::json!({ "expression": expression, "returnByValue": true }),
        );
        result["result"]["value"].clone()
    }

    /// The page's probe: what it draws (see `viewer.js`), as JSON.
    pub fn probe(&mut self) -> serde_json::Value {
        let text = self.eval("document.getElementById('probe').textContent");
        serde_json::from_str(text.as_str().unwrap_or("{}")).unwrap_or_default()
    }

    /// CPU seconds used so far by Chromium and all its descendant processes (the renderer, the
    /// GPU process with its software rasteriser, the utility processes), from Linux's `/proc`
    /// (user and system time in clock ticks of 1/100 s); `None` elsewhere. Processes that have
    /// already ended are not counted.
    pub fn cpu_seconds(&self) -> Option<f64> {
        let mut stats = Vec::new(); // (pid, parent, ticks)
        for entry in std::fs::read_dir("/proc").ok()?.flatten() {
            let Some(pid) = entry
                .file_name()
                .to_str()
                .and_then(|n| n.parse::<u32>().ok())
            else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
                continue;
            };
            // Fields after the command name, which is in parentheses and may hold spaces.
            let Some((_, rest)) = stat.rsplit_once(')') else {
                continue;
            };
            let fields: Vec<&str> = rest.split_whitespace().collect();
            let number = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
            if let (Some(parent), Some(user), Some(system)) = (number(1), number(11), number(12)) {
                stats.push((pid, parent as u32, user + system));
            }
        }
        let mut tree = vec![self.child.id()];
        let mut ticks = 0.0;
        while let Some(pid) = tree.pop() {
            for &(child, parent, t) in &stats {
                if child == pid {
                    ticks += t;
                }
                if parent == pid {
                    tree.push(child);
                }
            }
        }
        Some(ticks / 100.0)
    }

    /// A PNG of the page.
    pub fn screenshot(&mut self) -> Vec<u8> {
        let result = self.call(
            "Page.captureScreenshot",
            serde_json::json!({ "format": "png" }),
        );
        base64::engine::general_purpose::STANDARD
            .decode(result["data"].as_str().unwrap())
            .unwrap()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
        std::fs::remove_dir_all(&self.profile).ok();
    }
}

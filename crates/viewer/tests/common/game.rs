//! A real spark-server in this process (real-time mode, free ports) and raw agents that join it,
//! beam and then only read.

use std::net::{SocketAddr, TcpStream};
use std::thread::JoinHandle;
use std::time::Duration;

use server::{Server, ServerConfig};
use sexp::{FrameReader, FrameWriter};
use soccer::{SimConfig, Simulation};

/// A running server, stopped on drop.
pub struct Game {
    /// The agent port.
    pub agents: SocketAddr,
    /// The monitor port.
    pub monitors: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Game {
    /// Starts a real-time server (the stock mode: no agent is waited for) on free ports.
    pub fn start() -> Game {
        let (addrs_tx, addrs_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .unwrap();
            runtime.block_on(async move {
                let config = ServerConfig {
                    agent_port: 0,
                    monitor_port: 0,
                    ..ServerConfig::default()
                };
                let server = Server::bind(config).await.unwrap();
                addrs_tx
                    .send((server.agent_addr(), server.monitor_addr()))
                    .unwrap();
                let sim = Simulation::new(SimConfig {
                    seed: 7,
                    ..SimConfig::default()
                });
                server
                    .run(sim, async {
                        stop_rx.await.ok();
                    })
                    .await;
            });
        });
        let (agents, monitors) = addrs_rx.recv_timeout(Duration::from_secs(10)).unwrap();
        Game {
            agents,
            monitors,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    /// Stops the server (its connections close).
    pub fn stop(&mut self) {
        if let Some(stop) = self.stop.take() {
            stop.send(()).ok();
        }
        if let Some(thread) = self.thread.take() {
            thread.join().ok();
        }
    }

    /// A robot of `team` with number `unum` and NAO type `robot_type`, beamed to (`x`, `y`) in
    /// its own half's coordinates; it reads the server's messages until the server goes away.
    pub fn join(&self, team: &str, unum: u32, robot_type: u32, x: f64, y: f64) {
        let stream = TcpStream::connect(self.agents).unwrap();
        stream
            .set_read_timeout(Some(Duration::from_secs(10)))
            .unwrap();
        let mut writer = FrameWriter::new(stream.try_clone().unwrap());
        let mut reader = FrameReader::new(stream);
        let scene = format!("(scene rsg/agent/nao/nao_hetero.rsg {robot_type})");
        writer.write_frame(scene.as_bytes()).unwrap();
        reader.read_frame().unwrap();
        let init = format!("(init (unum {unum})(teamname {team}))");
        writer.write_frame(init.as_bytes()).unwrap();
        std::thread::spawn(move || {
            let beam = format!("(beam {x} {y} 0)");
            let mut replies = 0;
            loop {
                match reader.read_frame() {
                    Ok(Some(_)) => {}
                    Ok(None) | Err(_) => return,
                }
                // Beam with the first replies (the first may come before init took effect).
                if replies < 10 {
                    replies += 1;
                    if writer.write_frame(beam.as_bytes()).is_err() {
                        return;
                    }
                }
            }
        });
    }
}

impl Drop for Game {
    fn drop(&mut self) {
        self.stop();
    }
}

/// Two robots (Blue 3 of type 4 at (-3, 1), Red 5 of type 0 at (-2, 1)) on a fresh server, a viewer
/// watching it, and the viewer's `/state` once both are in it and standing still (before kick-off,
/// so a page and `/state` then see the same positions).
#[allow(dead_code)]
pub fn two_robots_watched() -> (Game, crate::common::ViewerProcess, serde_json::Value) {
    use crate::common::{ViewerProcess, state, wait_state};
    let game = Game::start();
    game.join("Blue", 3, 4, -3.0, 1.0);
    game.join("Red", 5, 0, -2.0, 1.0);
    let viewer = ViewerProcess::start(&["--server", &game.monitors.to_string()]);
    wait_state(viewer.addr, Duration::from_secs(10), "two robots", |f| {
        f["scene"]["robots"]
            .as_array()
            .is_some_and(|r| r.len() == 2)
    });
    std::thread::sleep(Duration::from_millis(500));
    let stream = state(viewer.addr);
    (game, viewer, stream)
}

/// The frame-rate measurements' game: 11 robots a team of mixed types on a fresh server, and a
/// viewer watching it; `$VIEWER_PAGE_DIR` makes the viewer serve another version of the page
/// (`spark-viewer --page-dir`), to measure it.
#[allow(dead_code)]
pub fn twenty_two_robots_watched() -> (Game, crate::common::ViewerProcess) {
    let game = Game::start();
    for unum in 1..=11 {
        let x = -1.0 - unum as f64;
        let y = (unum as f64 - 6.0) * 1.2;
        game.join("Blue", unum, unum % 5, x, y);
        game.join("Red", unum, (unum + 2) % 5, x, y);
    }
    let monitors = game.monitors.to_string();
    let mut args = vec!["--server", &monitors];
    let page_dir = std::env::var("VIEWER_PAGE_DIR").unwrap_or_default();
    if !page_dir.is_empty() {
        args.extend(["--page-dir", &page_dir]);
    }
    let viewer = crate::common::ViewerProcess::start(&args);
    (game, viewer)
}

/// Whether two JSON 3-vectors agree within a millimetre.
#[allow(dead_code)]
pub fn close(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    (0..3).all(|i| match (a[i].as_f64(), b[i].as_f64()) {
        (Some(x), Some(y)) => (x - y).abs() < 1e-3,
        _ => false,
    })
}

/// Checks that the page placed `robot`'s parts (from the stream) as the stream says: the corner
/// (+x, +y, +z) of the robot's first box, read back from the page's mesh (`boxCorner` of the
/// page's robot `drawn`), is that part's position plus its half size turned by its rotation
/// (`quat` as x, y, z, w), to a millimetre. This checks the page's own placing of vertices.
#[allow(dead_code)]
pub fn assert_box_corner(drawn: &serde_json::Value, robot: &serde_json::Value) {
    let corner = &drawn["boxCorner"];
    let index = corner["part"]
        .as_u64()
        .unwrap_or_else(|| panic!("no box corner in {drawn}")) as usize;
    let part = &robot["parts"][index];
    assert_eq!(part["shape"], "box", "{part}");
    let f = |v: &serde_json::Value, i: usize| v[i].as_f64().unwrap();
    let half = [0, 1, 2].map(|i| f(&part["size"], i) / 2.0);
    let q = [0, 1, 2].map(|i| f(&part["quat"], i));
    let w = f(&part["quat"], 3);
    // v + 2w (q x v) + 2 q x (q x v)
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(q, half);
    let u = cross(q, t);
    let expected: Vec<f64> = (0..3)
        .map(|i| f(&part["pos"], i) + half[i] + 2.0 * w * t[i] + 2.0 * u[i])
        .collect();
    assert!(
        close(&corner["at"], &serde_json::json!(expected)),
        "the page put the box corner at {}, the stream at {expected:?} (part {part})",
        corner["at"]
    );
}

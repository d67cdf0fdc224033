//! Shared helpers of the server integration tests: the real server on free ports in a thread of
//! its own, and raw blocking TCP clients.

#![allow(dead_code)]

use std::io::{ErrorKind, Write};
use std::net::{SocketAddr, TcpStream};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use server::{LoopStats, Server, ServerConfig};
use sexp::{FrameError, FrameReader};
use soccer::{SimConfig, Simulation};

/// The server on free ports in sync mode, as fast as agents answer (no real-time floor), with
/// this stall timeout.
pub fn sync_config(stall_timeout: Duration) -> ServerConfig {
    ServerConfig {
        agent_port: 0,
        monitor_port: 0,
        sync: true,
        real_time: false,
        stall_timeout: Some(stall_timeout),
        ..ServerConfig::default()
    }
}

/// The server on free ports in sync mode with sync mode's defaults: no stall timeout, so the
/// simulation waits for a silent agent however long.
pub fn sync_config_without_stall_timeout() -> ServerConfig {
    ServerConfig {
        stall_timeout: None,
        ..sync_config(Duration::ZERO)
    }
}

/// A trainer on the monitor port that only writes: the socket (to drop or read later) and a
/// framed writer on it. Its small writes go out at once: with Nagle's algorithm each would wait
/// for the ACK of the one before, which a peer whose buffers are full delays (the kernel's, not
/// ours).
pub fn connect_trainer(monitors: SocketAddr) -> (TcpStream, sexp::FrameWriter<TcpStream>) {
    let socket = TcpStream::connect(monitors).expect("the monitor port accepts");
    socket.set_nodelay(true).expect("TCP_NODELAY");
    let writer = sexp::FrameWriter::new(socket.try_clone().expect("a second handle"));
    (socket, writer)
}

/// A running server; stopped (and joined) on drop.
pub struct TestServer {
    /// Where agents connect.
    pub agents: SocketAddr,
    /// Where monitors connect.
    pub monitors: SocketAddr,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<JoinHandle<LoopStats>>,
}

impl TestServer {
    /// Starts `spark-server`'s server on free ports in sync mode with this stall timeout.
    pub fn start_sync(stall_timeout: Duration) -> TestServer {
        Self::start(sync_config(stall_timeout))
    }

    /// Starts the server with `config` (use ports 0) over the default game with seed 42.
    /// `SPARK_TEST_LOG=debug` shows its log.
    pub fn start(config: ServerConfig) -> TestServer {
        Self::start_with(
            config,
            SimConfig {
                seed: 42,
                ..SimConfig::default()
            },
        )
    }

    /// Starts the server with `config` (use ports 0) over a game configured by `game`.
    pub fn start_with(config: ServerConfig, game: SimConfig) -> TestServer {
        if let Ok(filter) = std::env::var("SPARK_TEST_LOG") {
            let _ = tracing_subscriber::fmt()
                .with_env_filter(tracing_subscriber::EnvFilter::new(filter))
                .with_test_writer()
                .try_init();
        }
        let (addrs_tx, addrs_rx) = std::sync::mpsc::channel();
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::spawn(move || {
            let runtime = tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
                .expect("runtime");
            runtime.block_on(async move {
                let server = Server::bind(config).await.expect("bind on free ports");
                addrs_tx
                    .send((server.agent_addr(), server.monitor_addr()))
                    .unwrap();
                let sim = Simulation::new(game);
                let (_, stats) = server
                    .run(sim, async {
                        let _ = stop_rx.await;
                    })
                    .await;
                stats
            })
        });
        let (agents, monitors) = addrs_rx
            .recv_timeout(Duration::from_secs(10))
            .expect("server started");
        TestServer {
            agents,
            monitors,
            stop: Some(stop_tx),
            thread: Some(thread),
        }
    }

    /// Stops the server and returns its counters.
    pub fn stop(mut self) -> LoopStats {
        self.shutdown().expect("server thread")
    }

    /// Waits until the server stopped by itself (killsim), up to `timeout`.
    pub fn wait_stopped(mut self, timeout: Duration) -> Option<LoopStats> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if self.thread.as_ref().is_some_and(|t| t.is_finished()) {
                return self.thread.take()?.join().ok();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        None
    }

    fn shutdown(&mut self) -> Option<LoopStats> {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        self.thread.take()?.join().ok()
    }
}

impl Drop for TestServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Why a client got no message.
#[derive(Debug)]
pub enum NoMessage {
    /// The server closed the connection (EOF or reset).
    Closed,
    /// Nothing within the read timeout.
    Timeout,
    /// Anything else.
    Other(String),
}

/// A raw agent or monitor connection.
pub struct Client {
    reader: FrameReader<TcpStream>,
    writer: TcpStream,
    /// Messages received so far.
    pub received: u64,
}

impl Client {
    /// Connects, with a read timeout of `timeout`.
    pub fn connect(addr: SocketAddr, timeout: Duration) -> Client {
        let stream = TcpStream::connect(addr).expect("connect");
        stream.set_nodelay(true).unwrap();
        stream.set_read_timeout(Some(timeout)).unwrap();
        Client {
            writer: stream.try_clone().unwrap(),
            reader: FrameReader::new(stream),
            received: 0,
        }
    }

    /// Sends one framed message.
    pub fn send(&mut self, payload: &[u8]) {
        let bytes = sexp::framed(payload).expect("a test message fits a frame");
        self.send_raw(&bytes);
    }

    /// Writes bytes as they are (no prefix added). Errors (a closed peer) are ignored.
    pub fn send_raw(&mut self, bytes: &[u8]) {
        let _ = self.writer.write_all(bytes);
    }

    /// The next message.
    pub fn recv(&mut self) -> Result<Vec<u8>, NoMessage> {
        match self.reader.read_frame() {
            Ok(Some(message)) => {
                self.received += 1;
                Ok(message.to_vec())
            }
            Ok(None) => Err(NoMessage::Closed),
            Err(FrameError::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) =>
            {
                Err(NoMessage::Timeout)
            }
            Err(FrameError::Io(e))
                if matches!(
                    e.kind(),
                    ErrorKind::ConnectionReset | ErrorKind::ConnectionAborted
                ) =>
            {
                Err(NoMessage::Closed)
            }
            Err(FrameError::Truncated { .. }) => Err(NoMessage::Closed),
            Err(e) => Err(NoMessage::Other(e.to_string())),
        }
    }

    /// The next message, which must come.
    pub fn expect(&mut self) -> Vec<u8> {
        self.recv()
            .unwrap_or_else(|e| panic!("expected a message, got {e:?}"))
    }

    /// Reads until the server closes the connection, up to `within`; false if it stays open.
    pub fn closed_within(&mut self, within: Duration) -> bool {
        let start = Instant::now();
        while start.elapsed() < within {
            match self.recv() {
                Ok(_) | Err(NoMessage::Timeout) => continue,
                Err(NoMessage::Closed) => return true,
                Err(NoMessage::Other(e)) => panic!("{e}"),
            }
        }
        false
    }

    /// A started type-`robot_type` robot: scene sent, init and beam in reply to messages 1 and 2,
    /// each with `(syn)`.
    pub fn start_robot(&mut self, robot_type: u8, unum: u8, team: &str, x: f32) -> Vec<Vec<u8>> {
        self.send(scene(robot_type).as_bytes());
        let first = self.expect();
        self.send(format!("(init (unum {unum})(teamname {team}))(syn)").as_bytes());
        let second = self.expect();
        self.send(format!("(beam {x} 0 0)(syn)").as_bytes());
        vec![first, second]
    }
}

/// The scene command of a NAO type.
pub fn scene(robot_type: u8) -> String {
    if robot_type == 0 {
        "(scene rsg/agent/nao/nao.rsg)".into()
    } else {
        format!("(scene rsg/agent/nao/nao_hetero.rsg {robot_type})")
    }
}

/// The names of the top-level predicates of a message, in order.
pub fn predicate_names(message: &[u8]) -> Vec<String> {
    let mut names = Vec::new();
    let mut cursor = sexp::Cursor::new(message);
    while let Some(head) = cursor.enter() {
        names.push(String::from_utf8_lossy(head.as_bytes()).into_owned());
        cursor.leave();
    }
    names
}

/// The angle of joint perceptor `name` in a message.
pub fn joint_angle(message: &[u8], name: &str) -> Option<f32> {
    let doc = sexp::parse(message).doc;
    doc.lists()
        .filter(|l| l.name() == Some("HJ"))
        .find(|l| l.value_of("n").and_then(|a| a.as_str()) == Some(name))
        .and_then(|l| l.value_of("ax"))
        .and_then(|a| a.as_f32())
}

/// The play mode of a message's GS.
pub fn play_mode(message: &[u8]) -> Option<String> {
    let doc = sexp::parse(message).doc;
    let gs = doc.find("GS")?;
    gs.value_of("pm")
        .and_then(|a| a.as_str())
        .map(|s| s.to_string())
}

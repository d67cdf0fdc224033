//! The trainer side of the TCP protocol (`protocol/trainer.md`): one blocking thread per runner connection,
//! all sharing one [`SharedTrainer`].
//!
//! A connection that breaks the protocol gets an `(error ...)` and is closed; its fault never reaches the
//! trainer's state or the other connections. Warnings about bad connections are rate-limited.

use crate::in_process::SharedTrainer;
use crate::protocol::{
    ErrorCode, MAX_MESSAGE, PROTOCOL_NAME, PROTOCOL_VERSION, ToRunner, ToTrainer,
};
use crate::trainer::{RunnerId, TrainerError};
use sexp::{FrameError, FrameReader, FrameWriter};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How the server checkpoints the trainer.
#[derive(Debug, Clone, Default)]
pub struct ServerOptions {
    /// Where to checkpoint (none: never).
    pub checkpoint: Option<PathBuf>,
    /// Checkpoint after every this-many reports (0: never).
    pub checkpoint_every: u64,
    /// At most this many runner connections at once; further ones get an error (0: 1024).
    pub max_connections: usize,
    /// How long a new connection may take to say hello before it is closed (zero: 10 s). After the hello
    /// there is no limit: a runner is silent for a whole episode.
    pub hello_timeout: Duration,
}

/// Warnings at most `PER_SECOND` a second; the rest are counted and summarised.
#[derive(Debug)]
struct RateLimitedLog {
    window: Mutex<(Instant, u32, u32)>,
}

impl RateLimitedLog {
    const PER_SECOND: u32 = 10;

    fn new() -> Self {
        RateLimitedLog {
            window: Mutex::new((Instant::now(), 0, 0)),
        }
    }

    fn warn(&self, message: std::fmt::Arguments<'_>) {
        let mut window = self.window.lock().unwrap_or_else(|p| p.into_inner());
        let (start, logged, suppressed) = &mut *window;
        if start.elapsed() >= Duration::from_secs(1) {
            if *suppressed > 0 {
                tracing::warn!("{suppressed} more connection warnings suppressed");
            }
            *start = Instant::now();
            *logged = 0;
            *suppressed = 0;
        }
        if *logged < Self::PER_SECOND {
            *logged += 1;
            tracing::warn!("{message}");
        } else {
            *suppressed += 1;
        }
    }
}

struct Shared {
    trainer: SharedTrainer,
    options: ServerOptions,
    log: RateLimitedLog,
    connections: AtomicUsize,
    stop: AtomicBool,
    /// Reports at the last checkpoint.
    last_checkpoint: Mutex<u64>,
}

/// A bound trainer server, not yet accepting.
pub struct TrainerServer {
    listener: TcpListener,
    shared: Arc<Shared>,
}

/// A server accepting on its own thread.
pub struct ServerHandle {
    address: SocketAddr,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl TrainerServer {
    /// Binds `address` for `trainer`.
    pub fn bind(
        address: impl ToSocketAddrs,
        trainer: SharedTrainer,
        mut options: ServerOptions,
    ) -> std::io::Result<TrainerServer> {
        if options.max_connections == 0 {
            options.max_connections = 1024;
        }
        if options.hello_timeout.is_zero() {
            options.hello_timeout = Duration::from_secs(10);
        }
        let last_checkpoint = Mutex::new(trainer.lock().counters().reported);
        Ok(TrainerServer {
            listener: TcpListener::bind(address)?,
            shared: Arc::new(Shared {
                trainer,
                options,
                log: RateLimitedLog::new(),
                connections: AtomicUsize::new(0),
                stop: AtomicBool::new(false),
                last_checkpoint,
            }),
        })
    }

    /// The bound address.
    pub fn local_addr(&self) -> std::io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// Accepts connections on this thread until the process ends.
    pub fn run(self) {
        accept_loop(self.listener, self.shared);
    }

    /// Accepts connections on a new thread.
    pub fn spawn(self) -> std::io::Result<ServerHandle> {
        let address = self.local_addr()?;
        let shared = self.shared.clone();
        let listener = self.listener;
        let thread = std::thread::Builder::new()
            .name("trainer-accept".into())
            .spawn(move || accept_loop(listener, shared))?;
        Ok(ServerHandle {
            address,
            shared: self.shared,
            thread: Some(thread),
        })
    }
}

impl ServerHandle {
    /// The address runners connect to.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The trainer being served.
    pub fn trainer(&self) -> &SharedTrainer {
        &self.shared.trainer
    }

    /// Runner connections open now.
    pub fn connections(&self) -> usize {
        self.shared.connections.load(Ordering::SeqCst)
    }

    /// Stops accepting (open connections finish on their own).
    pub fn stop(mut self) {
        self.shutdown();
    }

    fn shutdown(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept.
        let _ = TcpStream::connect_timeout(&self.address, Duration::from_secs(1));
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for ServerHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

fn accept_loop(listener: TcpListener, shared: Arc<Shared>) {
    for stream in listener.incoming() {
        if shared.stop.load(Ordering::SeqCst) {
            break;
        }
        let stream = match stream {
            Ok(s) => s,
            Err(e) => {
                shared.log.warn(format_args!("accept failed: {e}"));
                continue;
            }
        };
        let open = shared.connections.fetch_add(1, Ordering::SeqCst) + 1;
        if open > shared.options.max_connections {
            shared.connections.fetch_sub(1, Ordering::SeqCst);
            let mut writer = FrameWriter::new(stream);
            let _ = writer
                .write_frame(&error(ErrorCode::Internal, "too many runner connections").encode());
            continue;
        }
        let shared = shared.clone();
        let spawned = std::thread::Builder::new()
            .name("trainer-runner".into())
            .spawn({
                let shared = shared.clone();
                move || {
                    serve_connection(stream, &shared);
                    shared.connections.fetch_sub(1, Ordering::SeqCst);
                }
            });
        if let Err(e) = spawned {
            shared.connections.fetch_sub(1, Ordering::SeqCst);
            shared
                .log
                .warn(format_args!("cannot start a connection thread: {e}"));
        }
    }
}

fn error(code: ErrorCode, detail: &str) -> ToRunner {
    ToRunner::Error {
        code,
        detail: detail.to_owned(),
    }
}

/// Why a connection ends.
enum Close {
    /// The runner closed it, or the stream broke.
    Quiet,
    /// A protocol fault: this error is sent first.
    Fault(ToRunner),
}

fn serve_connection(stream: TcpStream, shared: &Shared) {
    let peer = stream
        .peer_addr()
        .map(|a| a.to_string())
        .unwrap_or_else(|_| "?".into());
    let _ = stream.set_nodelay(true);
    // A connection that never says hello must not hold its thread forever.
    let _ = stream.set_read_timeout(Some(shared.options.hello_timeout));
    let Ok(read_half) = stream.try_clone() else {
        return;
    };
    let mut reader = FrameReader::with_max_frame(read_half, MAX_MESSAGE);
    let mut writer = FrameWriter::new(stream);
    let mut runner: Option<RunnerId> = None;
    let close = loop {
        let payload = match reader.read_frame() {
            Ok(Some(p)) => p,
            Ok(None) => break Close::Quiet,
            Err(FrameError::FrameTooLarge { len, max }) => {
                break Close::Fault(error(
                    ErrorCode::Malformed,
                    &format!("frame of {len} bytes, over the maximum of {max}"),
                ));
            }
            Err(FrameError::Io(e))
                if runner.is_none()
                    && matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
            {
                break Close::Fault(error(ErrorCode::OutOfOrder, "no hello in time"));
            }
            Err(_) => break Close::Quiet,
        };
        let message = match ToTrainer::decode(payload) {
            Ok(m) => m,
            Err(e) => break Close::Fault(error(ErrorCode::Malformed, &e.0)),
        };
        let said_hello = runner.is_some();
        let answer = match handle(message, &mut runner, shared) {
            Ok(answer) => answer,
            Err(fault) => break Close::Fault(fault),
        };
        if !said_hello && runner.is_some() {
            let _ = reader.get_ref().set_read_timeout(None);
        }
        if writer.write_frame(&answer.encode()).is_err() {
            break Close::Quiet;
        }
    };
    if let Close::Fault(fault) = close {
        if let ToRunner::Error { code, detail } = &fault {
            shared.log.warn(format_args!(
                "runner {peer}: {} ({detail}); closing its connection",
                code.as_str()
            ));
        }
        let _ = writer.write_frame(&fault.encode());
    }
    if let Some(id) = runner {
        shared.trainer.disconnect(id);
    }
}

/// The answer to one message, or the error that ends the connection.
fn handle(
    message: ToTrainer,
    runner: &mut Option<RunnerId>,
    shared: &Shared,
) -> Result<ToRunner, ToRunner> {
    match (message, *runner) {
        (
            ToTrainer::Hello {
                protocol, version, ..
            },
            None,
        ) => {
            if protocol != PROTOCOL_NAME || version != PROTOCOL_VERSION {
                return Err(error(
                    ErrorCode::Version,
                    &format!(
                        "this trainer speaks {PROTOCOL_NAME} {PROTOCOL_VERSION}, not {protocol} {version}"
                    ),
                ));
            }
            let mut trainer = shared.trainer.lock();
            let id = trainer.connect();
            *runner = Some(id);
            Ok(ToRunner::Welcome {
                grid: trainer.grid().name.clone(),
                cells: trainer.grid().cells(),
                runner: id,
            })
        }
        (_, None) => Err(error(ErrorCode::OutOfOrder, "hello first")),
        (ToTrainer::Hello { .. }, Some(_)) => Err(error(ErrorCode::OutOfOrder, "a second hello")),
        (ToTrainer::Next, Some(id)) => {
            let issued = shared.trainer.next_task(id).map_err(fault)?;
            Ok(ToRunner::Task {
                id: issued.id,
                task: issued.task,
            })
        }
        (ToTrainer::Report { task, cell, reward }, Some(id)) => {
            let mut trainer = shared.trainer.lock();
            if let Some((held, held_cell)) = trainer.outstanding(id)
                && held == task
                && held_cell != cell
            {
                return Err(error(
                    ErrorCode::OutOfOrder,
                    &format!(
                        "report of task {task} for cell {cell}, but that task is cell {held_cell}"
                    ),
                ));
            }
            let reported = trainer.report(id, task, reward);
            drop(trainer);
            let reported = reported.map_err(fault)?;
            checkpoint_if_due(shared);
            Ok(ToRunner::Ok {
                task,
                episodes: reported.episodes,
            })
        }
    }
}

/// Checkpoints when `checkpoint_every` reports passed since the last checkpoint and the trainer can be
/// saved now (DDRL between decisions), so a due checkpoint is taken at the first report that allows it.
fn checkpoint_if_due(shared: &Shared) {
    let every = shared.options.checkpoint_every;
    let Some(path) = &shared.options.checkpoint else {
        return;
    };
    if every == 0 {
        return;
    }
    let trainer = shared.trainer.lock();
    let episodes = trainer.counters().reported;
    let mut last = shared
        .last_checkpoint
        .lock()
        .unwrap_or_else(|p| p.into_inner());
    if episodes >= *last + every && trainer.checkpointable() {
        match trainer.save(path) {
            Ok(()) => *last = episodes - episodes % every,
            Err(e) => tracing::error!("checkpoint failed: {e}"),
        }
    }
}

/// The protocol error for a trainer error.
fn fault(e: TrainerError) -> ToRunner {
    let code = match e {
        TrainerError::OutOfOrder(_) | TrainerError::UnknownRunner(_) => ErrorCode::OutOfOrder,
        TrainerError::BadValue(_) => ErrorCode::BadValue,
        TrainerError::Config(_) | TrainerError::Learner(_) | TrainerError::Checkpoint(_) => {
            ErrorCode::Internal
        }
    };
    error(code, &e.to_string())
}

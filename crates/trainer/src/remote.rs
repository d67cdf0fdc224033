//! The runner side of the TCP protocol: [`RemoteSource`], a [`TaskSource`] that asks a `spark-trainer
//! serve` process (the student's `--trainer host:port`).
//!
//! A broken connection (the trainer restarted from its checkpoint, a network cut) is not fatal: the call that
//! meets it returns the error, and the next `next_task` connects again (a new hello, as a new runner),
//! trying for up to [`RemoteSource::set_reconnect`]'s patience. A report that could not be delivered is lost
//! with its connection; the trainer counts that task as abandoned.

use crate::grid::Task;
use crate::protocol::{MAX_MESSAGE, PROTOCOL_NAME, PROTOCOL_VERSION, ToRunner, ToTrainer};
use crate::source::{TaskSource, TaskSourceError};
use sexp::{FrameError, FrameReader, FrameWriter};
use std::net::{SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

/// One runner's connection to a trainer process.
#[derive(Debug)]
pub struct RemoteSource {
    address: Vec<SocketAddr>,
    name: String,
    link: Option<Link>,
    outstanding: Option<(u64, Task)>,
    grid: String,
    cells: usize,
    runner: u64,
    patience: Duration,
}

#[derive(Debug)]
struct Link {
    reader: FrameReader<TcpStream>,
    writer: FrameWriter<TcpStream>,
}

fn frame_error(e: FrameError) -> TaskSourceError {
    match e {
        FrameError::Io(io) => TaskSourceError::Io(io),
        other => TaskSourceError::Protocol(other.to_string()),
    }
}

impl RemoteSource {
    /// Connects to the trainer at `address` and says hello as `name` (one try: a trainer that is not there
    /// is an error now, not a hang).
    pub fn connect(
        address: impl ToSocketAddrs,
        name: &str,
    ) -> Result<RemoteSource, TaskSourceError> {
        let mut source = RemoteSource {
            address: address.to_socket_addrs()?.collect(),
            name: name.into(),
            link: None,
            outstanding: None,
            grid: String::new(),
            cells: 0,
            runner: 0,
            patience: Duration::from_secs(30),
        };
        source.open()?;
        Ok(source)
    }

    /// How long `next_task` keeps trying to connect again after the connection broke (default 30 s).
    pub fn set_reconnect(&mut self, patience: Duration) {
        self.patience = patience;
    }

    /// Opens the connection and says hello.
    fn open(&mut self) -> Result<(), TaskSourceError> {
        let stream = TcpStream::connect(&self.address[..])?;
        stream.set_nodelay(true)?;
        self.link = Some(Link {
            reader: FrameReader::with_max_frame(stream.try_clone()?, MAX_MESSAGE),
            writer: FrameWriter::new(stream),
        });
        let hello = ToTrainer::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: PROTOCOL_VERSION,
            runner: Some(self.name.clone()),
        };
        match self.exchange(&hello)? {
            ToRunner::Welcome {
                grid,
                cells,
                runner,
            } => {
                self.grid = grid;
                self.cells = cells;
                self.runner = runner;
                Ok(())
            }
            other => {
                self.link = None;
                Err(unexpected(&other, "welcome"))
            }
        }
    }

    /// Connects again, retrying until the patience runs out.
    fn reopen(&mut self) -> Result<(), TaskSourceError> {
        let deadline = Instant::now() + self.patience;
        let mut wait = Duration::from_millis(50);
        loop {
            match self.open() {
                Ok(()) => {
                    tracing::info!("reconnected to the trainer as runner {}", self.runner);
                    return Ok(());
                }
                Err(e) if Instant::now() + wait > deadline => return Err(e),
                Err(_) => {
                    std::thread::sleep(wait);
                    wait = (wait * 2).min(Duration::from_secs(2));
                }
            }
        }
    }

    /// The trainer's grid name.
    pub fn grid_name(&self) -> &str {
        &self.grid
    }

    /// The trainer's number of cells.
    pub fn cells(&self) -> usize {
        self.cells
    }

    /// This runner's id in the trainer (of the current connection).
    pub fn runner_id(&self) -> u64 {
        self.runner
    }

    /// Sends one message and reads the answer; a broken stream drops the connection.
    fn exchange(&mut self, message: &ToTrainer) -> Result<ToRunner, TaskSourceError> {
        let link = self
            .link
            .as_mut()
            .ok_or_else(|| TaskSourceError::Protocol("not connected to the trainer".into()))?;
        let answer = link
            .writer
            .write_frame(&message.encode())
            .map_err(frame_error)
            .and_then(|()| {
                let payload = link
                    .reader
                    .read_frame()
                    .map_err(frame_error)?
                    .ok_or_else(|| {
                        TaskSourceError::Protocol("the trainer closed the connection".into())
                    })?;
                ToRunner::decode(payload).map_err(|e| TaskSourceError::Protocol(e.to_string()))
            });
        // After an error answer the trainer closes the connection; after a broken stream it is gone.
        if !matches!(
            answer,
            Ok(ToRunner::Welcome { .. } | ToRunner::Task { .. } | ToRunner::Ok { .. })
        ) {
            self.link = None;
        }
        answer
    }
}

fn unexpected(answer: &ToRunner, wanted: &str) -> TaskSourceError {
    match answer {
        ToRunner::Error { code, detail } => {
            TaskSourceError::Protocol(format!("trainer refused: {} ({detail})", code.as_str()))
        }
        other => TaskSourceError::Protocol(format!("expected {wanted}, got {other:?}")),
    }
}

impl TaskSource for RemoteSource {
    fn next_task(&mut self) -> Result<Task, TaskSourceError> {
        if self.link.is_none() {
            // The task held on the broken connection is abandoned by the trainer.
            self.outstanding = None;
            self.reopen()?;
        }
        match self.exchange(&ToTrainer::Next)? {
            ToRunner::Task { id, task } => {
                self.outstanding = Some((id, task));
                Ok(task)
            }
            other => Err(unexpected(&other, "task")),
        }
    }

    fn report(&mut self, task: &Task, reward: f64) -> Result<(), TaskSourceError> {
        let (id, _) = self.outstanding.ok_or_else(|| {
            TaskSourceError::Protocol("report without an outstanding task".into())
        })?;
        let message = ToTrainer::Report {
            task: id,
            cell: task.cell,
            reward,
        };
        match self.exchange(&message)? {
            ToRunner::Ok { task, .. } if task == id => {
                self.outstanding = None;
                Ok(())
            }
            other => Err(unexpected(&other, "ok")),
        }
    }
}

//! The runner side of the TCP protocol: [`RemoteSource`], a [`TaskSource`] that asks a `spark-trainer
//! serve` process (the student's `--trainer host:port`).

use crate::grid::Task;
use crate::protocol::{MAX_MESSAGE, PROTOCOL_NAME, PROTOCOL_VERSION, ToRunner, ToTrainer};
use crate::source::{TaskSource, TaskSourceError};
use sexp::{FrameError, FrameReader, FrameWriter};
use std::net::{TcpStream, ToSocketAddrs};

/// One runner's connection to a trainer process.
#[derive(Debug)]
pub struct RemoteSource {
    reader: FrameReader<TcpStream>,
    writer: FrameWriter<TcpStream>,
    outstanding: Option<(u64, Task)>,
    grid: String,
    cells: usize,
    runner: u64,
}

fn frame_error(e: FrameError) -> TaskSourceError {
    match e {
        FrameError::Io(io) => TaskSourceError::Io(io),
        other => TaskSourceError::Protocol(other.to_string()),
    }
}

impl RemoteSource {
    /// Connects to the trainer at `address` and says hello as `name`.
    pub fn connect(
        address: impl ToSocketAddrs,
        name: &str,
    ) -> Result<RemoteSource, TaskSourceError> {
        let stream = TcpStream::connect(address)?;
        stream.set_nodelay(true)?;
        let mut source = RemoteSource {
            reader: FrameReader::with_max_frame(stream.try_clone()?, MAX_MESSAGE),
            writer: FrameWriter::new(stream),
            outstanding: None,
            grid: String::new(),
            cells: 0,
            runner: 0,
        };
        let hello = ToTrainer::Hello {
            protocol: PROTOCOL_NAME.into(),
            version: PROTOCOL_VERSION,
            runner: Some(name.into()),
        };
        match source.exchange(&hello)? {
            ToRunner::Welcome {
                grid,
                cells,
                runner,
            } => {
                source.grid = grid;
                source.cells = cells;
                source.runner = runner;
                Ok(source)
            }
            other => Err(unexpected(&other, "welcome")),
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

    /// This runner's id in the trainer.
    pub fn runner_id(&self) -> u64 {
        self.runner
    }

    /// Sends one message and reads the answer.
    fn exchange(&mut self, message: &ToTrainer) -> Result<ToRunner, TaskSourceError> {
        self.writer
            .write_frame(&message.encode())
            .map_err(frame_error)?;
        let payload = self
            .reader
            .read_frame()
            .map_err(frame_error)?
            .ok_or_else(|| TaskSourceError::Protocol("the trainer closed the connection".into()))?;
        ToRunner::decode(payload).map_err(|e| TaskSourceError::Protocol(e.to_string()))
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

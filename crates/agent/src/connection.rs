//! A blocking TCP connection to the agent port of a SimSpark-compatible server.

use std::net::TcpStream;
use std::time::Duration;

use sexp::{FrameReader, FrameWriter};

use crate::commands::Commands;
use crate::error::ClientError;

/// One robot's connection: framed messages both ways (4-byte big-endian length prefix).
#[derive(Debug)]
pub struct Connection {
    reader: FrameReader<TcpStream>,
    writer: FrameWriter<TcpStream>,
}

impl Connection {
    /// Connects to `host:port` (rcssserver3d's agent port is 3100).
    pub fn connect(host: &str, port: u16) -> Result<Connection, ClientError> {
        let addr = format!("{host}:{port}");
        let stream = TcpStream::connect(&addr).map_err(|source| ClientError::Connect {
            addr: addr.clone(),
            source,
        })?;
        Connection::from_stream(stream)
    }

    /// Wraps an open stream.
    pub fn from_stream(stream: TcpStream) -> Result<Connection, ClientError> {
        // One small message per cycle each way: do not let Nagle hold them back.
        stream.set_nodelay(true)?;
        let writer = FrameWriter::new(stream.try_clone()?);
        Ok(Connection {
            reader: FrameReader::new(stream),
            writer,
        })
    }

    /// Sends one message (the payload; the prefix is added).
    pub fn send(&mut self, message: &[u8]) -> Result<(), ClientError> {
        Ok(self.writer.write_frame(message)?)
    }

    /// Sends the commands built for this cycle.
    pub fn send_commands(&mut self, commands: &Commands) -> Result<(), ClientError> {
        self.send(commands.as_bytes())
    }

    /// Waits for the next message from the server.
    pub fn receive(&mut self) -> Result<&[u8], ClientError> {
        self.reader.read_frame()?.ok_or(ClientError::Closed)
    }

    /// Limits how long [`receive`](Self::receive) waits (`None`: forever). A timed-out receive
    /// returns an I/O error of kind `WouldBlock` or `TimedOut` and may be retried.
    pub fn set_read_timeout(&self, timeout: Option<Duration>) -> Result<(), ClientError> {
        Ok(self.reader.get_ref().set_read_timeout(timeout)?)
    }
}

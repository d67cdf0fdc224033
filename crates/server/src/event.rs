//! What connection tasks tell the simulation task. Sockets only ever send these; they never
//! touch game state.

use std::fmt;
use std::net::SocketAddr;
use std::sync::Arc;

use bytes::BytesMut;
use tokio::sync::Semaphore;

use crate::outbox::Outbox;

/// The server's own number for a connection (unique over the server's lifetime, both ports).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ConnKey(pub u64);

impl fmt::Display for ConnKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}", self.0)
    }
}

/// Which port a connection came in on.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum ClientKind {
    /// The agent port (3100): a robot.
    Agent,
    /// The monitor port (3200): a monitor or trainer.
    Monitor,
}

impl fmt::Display for ClientKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ClientKind::Agent => "agent",
            ClientKind::Monitor => "monitor",
        })
    }
}

/// The simulation task's end of one connection.
#[derive(Debug)]
pub struct ClientHandle {
    /// The connection.
    pub key: ConnKey,
    /// Agent or monitor port.
    pub kind: ClientKind,
    /// The peer's address, for log lines.
    pub peer: SocketAddr,
    /// The sending side: direct non-blocking writes, a bounded backlog for the writer task.
    pub outbox: Outbox,
    /// Inbound byte budget: the reader takes permits per frame, the simulation returns them
    /// once the frame has been consumed by a step, so a flooding client only slows itself.
    pub budget: Arc<Semaphore>,
}

/// Why a connection ended.
#[derive(Debug)]
pub enum CloseReason {
    /// The peer closed the connection between frames.
    Eof,
    /// The peer closed the connection inside a frame.
    Truncated {
        /// Bytes of the unfinished frame that arrived.
        have: usize,
        /// Bytes that frame needed.
        need: usize,
    },
    /// The peer announced a frame above the maximum; the server closed the connection.
    FrameTooLarge {
        /// Announced payload length.
        len: u64,
        /// The maximum.
        max: usize,
    },
    /// A socket error while reading.
    Io(std::io::Error),
    /// Writing to the peer failed (it reset the connection).
    WriteFailed(std::io::Error),
    /// The peer took none of our bytes for the stall timeout while messages were waiting.
    NotReading,
    /// The server dropped the connection (shutdown).
    ServerClosed,
}

impl CloseReason {
    /// An end that says nothing is wrong: the peer closed between frames, reset the connection (a
    /// client that exits with our messages still unread in its socket resets it: Linux answers a
    /// close with unread data so), or the server shut down. Everything else is worth a warning.
    pub fn is_ordinary_leave(&self) -> bool {
        use std::io::ErrorKind::{BrokenPipe, ConnectionAborted, ConnectionReset};
        match self {
            CloseReason::Eof | CloseReason::ServerClosed => true,
            CloseReason::Io(e) | CloseReason::WriteFailed(e) => {
                matches!(e.kind(), ConnectionReset | BrokenPipe | ConnectionAborted)
            }
            CloseReason::Truncated { .. }
            | CloseReason::FrameTooLarge { .. }
            | CloseReason::NotReading => false,
        }
    }
}

impl fmt::Display for CloseReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CloseReason::Eof => f.write_str("closed by the peer"),
            CloseReason::Truncated { have, need } => write!(
                f,
                "closed by the peer inside a frame ({have} of {need} bytes received)"
            ),
            CloseReason::FrameTooLarge { len, max } => write!(
                f,
                "frame of {len} bytes announced, more than the maximum of {max} bytes (--max-frame): connection closed"
            ),
            CloseReason::Io(e) => write!(f, "socket error: {e}"),
            CloseReason::WriteFailed(e) => write!(f, "sending failed: {e}"),
            CloseReason::NotReading => f.write_str(
                "the peer read nothing for the write timeout (--stall-timeout) while messages waited: connection closed",
            ),
            CloseReason::ServerClosed => f.write_str("closed by the server"),
        }
    }
}

/// A message to the simulation task.
#[derive(Debug)]
pub enum Event {
    /// A connection was accepted.
    Connected(ClientHandle),
    /// A complete frame arrived (payload without its prefix, unparsed).
    Frame {
        /// From which connection.
        key: ConnKey,
        /// The payload.
        payload: BytesMut,
    },
    /// The client sent part of a frame and then nothing for the stuck-frame timeout (reported
    /// once per silence; the next bytes end it).
    StuckInFrame {
        /// Which connection.
        key: ConnKey,
        /// Bytes of the unfinished frame (prefix included) that arrived.
        have: usize,
    },
    /// The connection's reader ended.
    Closed {
        /// Which connection.
        key: ConnKey,
        /// Why.
        reason: CloseReason,
    },
    /// Stop the server (Ctrl-C).
    Shutdown,
}

#[cfg(test)]
mod tests {
    use super::CloseReason;
    use std::io::{Error, ErrorKind};

    #[test]
    fn a_reset_or_a_close_between_frames_is_an_ordinary_leave_and_bad_input_is_not() {
        assert!(CloseReason::Eof.is_ordinary_leave());
        assert!(CloseReason::ServerClosed.is_ordinary_leave());
        assert!(CloseReason::Io(Error::from(ErrorKind::ConnectionReset)).is_ordinary_leave());
        assert!(CloseReason::WriteFailed(Error::from(ErrorKind::BrokenPipe)).is_ordinary_leave());
        assert!(!CloseReason::Io(Error::from(ErrorKind::InvalidData)).is_ordinary_leave());
        assert!(!CloseReason::Truncated { have: 3, need: 10 }.is_ordinary_leave());
        assert!(
            !CloseReason::FrameTooLarge {
                len: 1 << 40,
                max: 1 << 20
            }
            .is_ordinary_leave()
        );
        assert!(!CloseReason::NotReading.is_ordinary_leave());
    }
}

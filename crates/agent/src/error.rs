//! The client's typed errors.

use thiserror::Error;

/// What can go wrong talking to a server.
#[derive(Debug, Error)]
pub enum ClientError {
    /// The TCP connection could not be opened.
    #[error("cannot connect to {addr}: {source} (is the server running, and is this its port?)")]
    Connect {
        /// The address tried.
        addr: String,
        /// The system's error.
        #[source]
        source: std::io::Error,
    },
    /// Reading or writing a frame failed.
    #[error("connection to the server failed: {0}")]
    Frame(#[from] sexp::FrameError),
    /// Another socket error.
    #[error("socket error: {0}")]
    Io(#[from] std::io::Error),
    /// The server closed the connection.
    #[error("the server closed the connection")]
    Closed,
}

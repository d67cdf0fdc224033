//! The two listening ports and their accept loops.

use std::io;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use tokio::net::TcpListener;
use tokio::sync::mpsc;

use crate::connection::{self, ConnectionLimits};
use crate::event::{ClientKind, ConnKey, Event};

/// A port that could not be opened.
#[derive(Debug, thiserror::Error)]
#[error("cannot listen for {kind}s on {addr} ({flag}): {source}{hint}")]
pub struct BindError {
    /// Which port.
    pub kind: ClientKind,
    /// The address asked for.
    pub addr: SocketAddr,
    /// The command-line flag that sets this port.
    pub flag: &'static str,
    /// The system's error.
    #[source]
    pub source: io::Error,
    /// What the user can do about it.
    pub hint: String,
}

/// Opens a listening socket, with an error that says which port and what to do.
pub async fn bind(
    addr: SocketAddr,
    kind: ClientKind,
    flag: &'static str,
) -> Result<TcpListener, BindError> {
    TcpListener::bind(addr).await.map_err(|source| {
        let hint = match source.kind() {
            io::ErrorKind::AddrInUse => format!(
                ". Another server (spark-server or rcssserver3d) is probably running on port {}: stop it, or pick another port with {flag} N",
                addr.port()
            ),
            io::ErrorKind::PermissionDenied => format!(
                ". Ports below 1024 need privileges: pick a higher one with {flag} N"
            ),
            io::ErrorKind::AddrNotAvailable => {
                ". That address is not one of this machine's: check --bind".to_string()
            }
            _ => String::new(),
        };
        BindError {
            kind,
            addr,
            flag,
            source,
            hint,
        }
    })
}

/// Accepts connections forever, giving each a key from `next_key` and its own tasks.
pub async fn accept_loop(
    listener: TcpListener,
    kind: ClientKind,
    limits: ConnectionLimits,
    next_key: Arc<AtomicU64>,
    events: mpsc::UnboundedSender<Event>,
) {
    loop {
        match listener.accept().await {
            Ok((stream, peer)) => {
                let key = ConnKey(next_key.fetch_add(1, Ordering::Relaxed));
                connection::spawn(stream, peer, key, kind, limits, &events);
                if events.is_closed() {
                    return;
                }
            }
            Err(e) => {
                // Out of file descriptors and the like: wait a little instead of spinning.
                tracing::warn!("accepting a {kind} connection failed: {e}");
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
    }
}

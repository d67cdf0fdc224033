//! Typed errors of the reader and of the framing.

use thiserror::Error;

/// What stopped the reader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParseErrorKind {
    /// A list was still open at the end of the input; that top-level list was dropped.
    UnclosedList,
    /// A `)` with no open list; the rest of the message was dropped.
    UnexpectedClose,
}

/// A fault in a message, with the byte offset where it was found.
///
/// For [`ParseErrorKind::UnclosedList`] the offset is the `(` of the dropped top-level list; for
/// [`ParseErrorKind::UnexpectedClose`] it is the stray `)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Error)]
#[error("{} at byte {offset}", match .kind {
    ParseErrorKind::UnclosedList => "unclosed list (dropped)",
    ParseErrorKind::UnexpectedClose => "unexpected ')' (rest of message dropped)",
})]
pub struct ParseError {
    /// What went wrong.
    pub kind: ParseErrorKind,
    /// Where, in bytes from the start of the message.
    pub offset: usize,
}

/// Errors of the length-prefix framing.
#[derive(Debug, Error)]
pub enum FrameError {
    /// The peer announced a frame longer than the configured maximum. Raised as soon as the
    /// 4-byte prefix is read, before any buffer of that size is allocated.
    #[error("frame of {len} bytes announced, more than the maximum of {max} bytes")]
    FrameTooLarge {
        /// The announced payload length.
        len: u64,
        /// The configured maximum payload length.
        max: usize,
    },
    /// The stream ended inside a frame (in the prefix or the payload).
    #[error("stream ended inside a frame: {have} of {need} bytes received")]
    Truncated {
        /// Bytes of the frame (prefix included) that arrived.
        have: usize,
        /// Bytes the frame needed (prefix included; 4 while the prefix itself is incomplete).
        need: usize,
    },
    /// An I/O error of the underlying stream.
    #[error("i/o error: {0}")]
    Io(#[from] std::io::Error),
}

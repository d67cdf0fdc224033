//! The pieces of the TCP conformance comparison: reading messages, replaying a recording over
//! TCP, comparing message by message.

pub mod compare;
pub mod message;
pub mod replay;

//! The vocabulary of the SimSpark protocol that server and clients share: the 21 play modes and
//! the two team sides, with the names and numbers the wire carries (see `docs/protocol/`).
//!
//! It is a crate of its own so that the simulator (`soccer`) and a client that only talks TCP
//! (`agent` without its in-process door) read and write the same table, not two copies of it.

mod play_mode;
mod side;

pub use play_mode::{ALL_PLAY_MODES, PlayMode};
pub use side::Side;

//! `(say MSG)`: broadcast a short message to players within 50 m.

use sexp::List;

use super::EffectorContext;
use crate::agent::Utterance;

/// Longest message that is delivered (longer ones are dropped silently, echo included).
pub const MAX_SAY_LENGTH: usize = 20;

/// The original's rule: printable ASCII without spaces or parentheses.
pub fn valid_say_message(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .all(|&b| (0x20..=0x7e).contains(&b) && b != b' ' && b != b'(' && b != b')')
}

/// Queues the message for this cycle's hearing.
pub fn realise(ctx: &mut EffectorContext<'_>, list: &List<'_, '_>) {
    let Some(atom) = list.atom_arg(0) else {
        tracing::error!(agent = ctx.agent.id.0, "say without a message ignored");
        return;
    };
    let bytes = atom.as_bytes();
    if !valid_say_message(bytes) {
        tracing::error!(
            agent = ctx.agent.id.0,
            "say rejected: the message must be printable ASCII"
        );
        return;
    }
    if bytes.len() > MAX_SAY_LENGTH {
        return;
    }
    ctx.agent.said = Some(Utterance {
        text: String::from_utf8_lossy(bytes).into_owned(),
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn say_rules() {
        assert!(valid_say_message(b"w0rld.-+"));
        assert!(valid_say_message(b"a;#'"));
        assert!(!valid_say_message(b"\xff\xfe"));
        assert!(!valid_say_message(b"a b"));
    }
}

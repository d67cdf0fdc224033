//! The ball as the monitor stream shows it, for the TCP door's trainer: the scene graph's
//! top-level node 35 (the ball, in the original's layout as in ours), its `SLT` matrix's
//! translation. Full states and updates both carry it; an update leaves it out when the ball
//! moved less than 5 mm since it was last sent.

use sexp::Cursor;

/// The index of the ball among the scene's top-level nodes.
pub const BALL_NODE: usize = 35;

/// The ball's position in one monitor message (field frame, m), if the message carries it.
pub fn ball_position(message: &[u8]) -> Option<[f64; 3]> {
    let mut c = Cursor::new(message);
    // The predicates, then `(RSG 0 1)` or `(RDS 0 1)`, then the scene's node list.
    let mut lists = 0;
    while let Some(head) = c.enter() {
        lists += 1;
        let scene = head.as_bytes().is_empty() && lists == 3;
        if scene {
            let mut index = 0;
            while let Some(node) = c.enter() {
                if node.as_bytes() == b"nd" && index == BALL_NODE {
                    return slt_translation(&mut c);
                }
                index += 1;
                c.leave();
            }
            return None;
        }
        c.leave();
    }
    None
}

/// Inside a node: the translation of its `SLT` (column-major 4x4: elements 12, 13, 14).
fn slt_translation(c: &mut Cursor<'_>) -> Option<[f64; 3]> {
    while c.atom().is_some() {}
    while let Some(head) = c.enter() {
        if head.as_bytes() == b"SLT" {
            let m = c.f32s::<16>();
            let (x, y, z) = (m[12]?, m[13]?, m[14]?);
            return Some([f64::from(x), f64::from(y), f64::from(z)]);
        }
        c.leave();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(ball: &str, full: bool) -> String {
        let mut s = String::from("((time 1.5)(play_mode 2))");
        s.push_str(if full { "(RSG 0 1)(" } else { "(RDS 0 1)(" });
        for _ in 0..BALL_NODE {
            s.push_str(if full {
                "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 9 9 9 1))"
            } else {
                "(nd)"
            });
        }
        s.push_str(ball);
        s.push_str("(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 7 7 7 1)))");
        s
    }

    #[test]
    fn finds_the_ball_in_full_states_and_updates() {
        let full = message(
            "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 1.5 -2 0.042 1) (nd StaticMesh (load x)))",
            true,
        );
        assert_eq!(
            ball_position(full.as_bytes()),
            Some([1.5, -2.0, 0.042f32 as f64])
        );
        let update = message("(nd (SLT 1 0 0 0 0 1 0 0 0 0 1 0 3 4 0.5 1))", false);
        assert_eq!(ball_position(update.as_bytes()), Some([3.0, 4.0, 0.5]));
        let still = message("(nd (nd))", false);
        assert_eq!(ball_position(still.as_bytes()), None);
        assert_eq!(ball_position(b"(garbage"), None);
        assert_eq!(ball_position(b""), None);
    }
}

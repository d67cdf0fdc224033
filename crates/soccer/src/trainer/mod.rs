//! Trainer commands from connections on the monitor port, case-sensitive like the original:
//! `agent`, `ball`, `playMode`, `kickOff`, `dropBall`, `select`, `kill`, `repos`, `time`, `score`,
//! `killsim`, `reqfullstate`, `getAck`. Unknown commands are skipped; malformed ones are logged.

mod agents;
mod ball;
mod game;

use sexp::List;

use crate::SimConfig;
use crate::simulation::SimState;

/// Realises one monitor-port frame: every command in order.
pub fn realise_message(state: &mut SimState, config: &SimConfig, payload: &[u8]) {
    let parsed = sexp::parse(payload);
    if let Some(error) = parsed.error {
        tracing::warn!(%error, "malformed trainer message; kept the commands before the fault");
    }
    for list in parsed.doc.lists() {
        dispatch(state, config, &list);
    }
}

fn dispatch(state: &mut SimState, config: &SimConfig, list: &List<'_, '_>) {
    match list.name() {
        Some("agent") => agents::agent(state, list),
        Some("select") => agents::select(state, list),
        Some("kill") => agents::kill(state, list),
        Some("repos") => agents::repos(state, config, list),
        Some("ball") => ball::ball(state, list),
        Some("dropBall") => ball::drop_ball(state),
        Some("playMode") => game::play_mode(state, list),
        Some("kickOff") => game::kick_off(state, list),
        Some("time") => game::time(state, list),
        Some("score") => game::score(state, list),
        Some("killsim") => state.quit_requested = true,
        Some("reqfullstate") => state.full_state_requested = true,
        Some("getAck") => state.ack_requested = true,
        other => tracing::debug!(command = ?other, "unknown trainer command ignored"),
    }
}

/// Reads `(name x y z ...)` as numbers; `None` unless all `N` are numbers.
fn numbers<const N: usize>(list: Option<List<'_, '_>>) -> Option<[f64; N]> {
    let list = list?;
    let mut out = [0.0; N];
    for (i, slot) in out.iter_mut().enumerate() {
        *slot = list.atom_arg(i)?.as_f64()?;
        if !slot.is_finite() {
            return None;
        }
    }
    Some(out)
}

//! `(init (unum N)(teamname NAME))`: join a team (sub-lists by name, in any order).

use sexp::List;

use super::EffectorContext;

/// Queues the team request for the next pre-physics phase.
pub fn realise(ctx: &mut EffectorContext<'_>, list: &List<'_, '_>) {
    let unum = list
        .value_of("unum")
        .and_then(|a| a.as_i32())
        .map(|n| n.max(0) as u32)
        .unwrap_or(0);
    let Some(team) = list.value_of("teamname").and_then(|a| a.as_str()) else {
        tracing::error!(
            agent = ctx.agent.id.0,
            "init without (teamname NAME) ignored"
        );
        return;
    };
    ctx.agent.deferred.init = Some((unum, team.to_string()));
}

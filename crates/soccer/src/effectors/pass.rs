//! `(pass)`: ask for pass mode; the referee grants it in the pre-physics phase if the rules allow.

use super::EffectorContext;

/// Queues the request.
pub fn realise(ctx: &mut EffectorContext<'_>) {
    ctx.agent.deferred.pass = true;
}

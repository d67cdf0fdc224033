//! `(syn)`: the agent is done with this cycle (sync mode waits for it; otherwise ignored).

use super::EffectorContext;

/// Marks the agent synced until its next percept.
pub fn realise(ctx: &mut EffectorContext<'_>) {
    ctx.agent.synced = true;
}

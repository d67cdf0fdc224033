//! Effectors: what an agent's message asks for, one file per predicate.
//!
//! A frame is read with `sexp`, then each top-level list is dispatched by its name. Joint
//! velocities and `syn` act at once (the original realises actions as soon as a message is
//! extracted); `scene`, `init`, `beam` and `pass` are deferred to the step's pre-physics phase,
//! where the last one of each kind in a cycle wins. Unknown names and bad arguments are logged
//! and skipped, as the original does.

mod beam;
mod hinge;
mod init;
mod pass;
mod say;
mod scene;
mod syn;

pub use beam::beam_pose;
pub use say::valid_say_message;
pub use scene::robot_type_of_scene;

use physics::World;
use sexp::List;

use crate::agent::AgentSlot;

/// What an effector may touch while a message is realised.
pub struct EffectorContext<'a> {
    /// The physics world (joint motors are set at once).
    pub world: &'a mut World,
    /// The agent that sent the message.
    pub agent: &'a mut AgentSlot,
}

/// Realises one agent frame: every predicate in order.
pub fn realise_message(ctx: &mut EffectorContext<'_>, payload: &[u8]) {
    let parsed = sexp::parse(payload);
    if let Some(error) = parsed.error {
        tracing::warn!(agent = ctx.agent.id.0, %error, "malformed message; kept the predicates before the fault");
    }
    if !parsed.skipped_atoms.is_empty() {
        tracing::warn!(
            agent = ctx.agent.id.0,
            count = parsed.skipped_atoms.len(),
            "bare atoms between predicates skipped"
        );
    }
    for list in parsed.doc.lists() {
        dispatch(ctx, &list);
    }
}

/// Sends one predicate to its effector.
fn dispatch(ctx: &mut EffectorContext<'_>, list: &List<'_, '_>) {
    let Some(name) = list.name() else {
        tracing::warn!(agent = ctx.agent.id.0, "predicate without a name skipped");
        return;
    };
    match name {
        "syn" => syn::realise(ctx),
        "scene" => scene::realise(ctx, list),
        "init" => init::realise(ctx, list),
        "beam" => beam::realise(ctx, list),
        "say" => say::realise(ctx, list),
        "pass" => pass::realise(ctx),
        _ => {
            if !hinge::realise(ctx, name, list) {
                tracing::warn!(agent = ctx.agent.id.0, predicate = name, "unknown effector");
            }
        }
    }
}

//! The simulation as the server sees it: the few calls of `soccer::Simulation` that the network
//! front needs, as a trait, so the loop can be tested against a small scripted engine and the
//! real game alike.

use std::fmt::Debug;

/// A synchronous game the server drives: connections in, frames in, one `step`, messages out.
///
/// The methods mirror `soccer::Simulation` one to one (see that crate for their exact meaning).
pub trait Engine {
    /// Handle of one agent connection.
    type Agent: Copy + Ord + Debug + Send + 'static;
    /// Handle of one monitor connection.
    type Monitor: Copy + Ord + Debug + Send + 'static;

    /// A connection on the agent port opened.
    fn connect_agent(&mut self) -> Self::Agent;
    /// That agent's connection closed; its robot leaves the game.
    fn disconnect_agent(&mut self, id: Self::Agent);
    /// One complete frame payload from an agent, unparsed; realised at the next `step`.
    fn push_agent_message(&mut self, id: Self::Agent, payload: &[u8]);
    /// A connection on the monitor port opened.
    fn connect_monitor(&mut self) -> Self::Monitor;
    /// That monitor's connection closed.
    fn disconnect_monitor(&mut self, id: Self::Monitor);
    /// One complete frame payload from a monitor (trainer commands), unparsed.
    fn push_monitor_message(&mut self, id: Self::Monitor, payload: &[u8]);
    /// One cycle of 0.02 s.
    fn step(&mut self);
    /// Makes the agents' messages of the coming `step` available now, if the engine builds
    /// them a step ahead (as `soccer::Simulation` does: a percept goes out one cycle after it
    /// was taken, as in rcssserver3d). Returns whether it did; the server then sends them
    /// before stepping, so the physics runs while the agents think. The default: no.
    fn release_percepts(&mut self) -> bool {
        false
    }
    /// The message for this agent after the last `step` (or `release_percepts`), if any.
    fn percept(&self, id: Self::Agent) -> Option<&[u8]>;
    /// The message for this monitor after the last `step`, if any.
    fn monitor_message(&self, id: Self::Monitor) -> Option<&[u8]>;
    /// That message could not be queued (the monitor is not reading): its next one must be a
    /// full state, since updates are diffs against what it got.
    fn monitor_message_dropped(&mut self, _id: Self::Monitor) {}
    /// Sync mode: the agent has sent `(syn)` since its last percept (or is in its free cycles).
    fn agent_synced(&self, id: Self::Agent) -> bool;
    /// Simulation time in seconds.
    fn time(&self) -> f64;
    /// Cycles stepped so far.
    fn cycle(&self) -> u64;
    /// A trainer asked the simulator to quit (`(killsim)`).
    fn quit_requested(&self) -> bool;
}

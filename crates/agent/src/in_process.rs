//! The in-process door (cargo feature `in-process`): one robot in a `soccer::Simulation` owned by
//! the caller, with the same message bytes a TCP connection would carry, only without a socket.
//!
//! The caller steps the simulation; in sync-mode terms, every `step` is one cycle in which the
//! robot's commands sent since the last step are realised.

use soccer::{AgentId, Simulation};

use crate::commands::Commands;

/// One robot's door into a simulation.
#[derive(Debug, Clone, Copy)]
pub struct InProcessAgent {
    id: AgentId,
}

impl InProcessAgent {
    /// Connects a new robot (as a TCP connect would).
    pub fn connect(sim: &mut Simulation) -> InProcessAgent {
        InProcessAgent {
            id: sim.connect_agent(),
        }
    }

    /// The robot's id in the simulation.
    pub fn id(&self) -> AgentId {
        self.id
    }

    /// Sends one message of commands (realised as the server would realise the frame).
    pub fn send(&self, sim: &mut Simulation, commands: &Commands) {
        sim.push_agent_message(self.id, commands.as_bytes());
    }

    /// The message the server would send now (after a step), if any.
    pub fn receive<'s>(&self, sim: &'s Simulation) -> Option<&'s [u8]> {
        sim.percept(self.id)
    }

    /// Leaves the game (as a TCP close would).
    pub fn disconnect(self, sim: &mut Simulation) {
        sim.disconnect_agent(self.id);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percept::Percept;

    #[test]
    fn the_same_percepts_as_over_tcp_without_a_socket() {
        let mut sim = Simulation::new(soccer::SimConfig::default());
        let agent = InProcessAgent::connect(&mut sim);
        let mut commands = Commands::new();
        agent.send(&mut sim, commands.nao_scene(0));
        sim.step();
        sim.step();
        let percept = Percept::from_bytes(agent.receive(&sim).expect("a percept after the scene"));
        assert!(percept.time.is_some());
        assert_eq!(percept.joints.len(), 22, "type 0 has 22 hinge joints");
        agent.disconnect(&mut sim);
        sim.step();
        assert_eq!(sim.agents().count(), 0);
    }
}

//! `soccer::Simulation` as the server's [`Engine`](crate::Engine): one call each, nothing added.

use soccer::{AgentId, MonitorId, Simulation};

use crate::engine::Engine;

impl Engine for Simulation {
    type Agent = AgentId;
    type Monitor = MonitorId;

    fn connect_agent(&mut self) -> AgentId {
        Simulation::connect_agent(self)
    }
    fn disconnect_agent(&mut self, id: AgentId) {
        Simulation::disconnect_agent(self, id)
    }
    fn push_agent_message(&mut self, id: AgentId, payload: &[u8]) {
        Simulation::push_agent_message(self, id, payload)
    }
    fn connect_monitor(&mut self) -> MonitorId {
        Simulation::connect_monitor(self)
    }
    fn disconnect_monitor(&mut self, id: MonitorId) {
        Simulation::disconnect_monitor(self, id)
    }
    fn push_monitor_message(&mut self, id: MonitorId, payload: &[u8]) {
        Simulation::push_monitor_message(self, id, payload)
    }
    fn step(&mut self) {
        Simulation::step(self)
    }
    fn release_percepts(&mut self) -> bool {
        Simulation::release_percepts(self);
        true
    }
    fn percept(&self, id: AgentId) -> Option<&[u8]> {
        Simulation::percept(self, id)
    }
    fn monitor_message(&self, id: MonitorId) -> Option<&[u8]> {
        Simulation::monitor_message(self, id)
    }
    fn monitor_message_dropped(&mut self, id: MonitorId) {
        Simulation::monitor_message_dropped(self, id)
    }
    fn agent_synced(&self, id: AgentId) -> bool {
        Simulation::agent_synced(self, id)
    }
    fn time(&self) -> f64 {
        Simulation::time(self)
    }
    fn cycle(&self) -> u64 {
        Simulation::cycle(self)
    }
    fn quit_requested(&self) -> bool {
        Simulation::quit_requested(self)
    }
}

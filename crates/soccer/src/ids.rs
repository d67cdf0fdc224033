//! Handles of the connections the simulation knows: agents (port 3100) and monitors (port 3200).

/// One agent connection, numbered from 1 in connection order (the original's `AgentAspect<id>`).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct AgentId(pub u32);

/// One monitor or trainer connection on the server port.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MonitorId(pub u32);

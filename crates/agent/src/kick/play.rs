//! `spark-agent kick`: one learned kick against a running server, to watch in a monitor.

use std::sync::Arc;

use anyhow::Context;
use trainer::{Task, TaskGrid, UniformSource};

use super::env::{KickCounters, KickEnv, KickOutcome};
use super::policy::KickPolicy;
use super::settings::KickSettings;
use super::tcp::{TcpOptions, TcpTransport};

/// Plays `task` with `policy` on the server of `options`; returns how it ended.
pub fn play_kick(
    policy: &mut KickPolicy,
    task: Task,
    options: &TcpOptions,
    settings: &KickSettings,
) -> anyhow::Result<KickOutcome> {
    let transport = TcpTransport::connect(options, settings).with_context(|| {
        format!(
            "connecting a robot to {}:{} (monitor port {}); start the server first, e.g. `spark-server --sync`",
            options.host, options.agent_port, options.monitor_port
        )
    })?;
    let mut env = KickEnv::new(
        settings.clone(),
        Box::new(transport),
        Box::new(UniformSource::new(TaskGrid::distance_direction(), 0)),
        Arc::new(KickCounters::default()),
    );
    Ok(env.run_episode(task, 0, |obs| policy.act(obs))?)
}

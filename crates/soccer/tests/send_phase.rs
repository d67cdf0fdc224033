//! The send phase on its own: a server that takes the messages with `release_percepts` before
//! the step (and so sends them while the physics runs) sees exactly what one that steps first
//! sees, and its agents' replies are realised in the same steps.

use soccer::{AgentId, SimConfig, Simulation};

/// Two robots whose joint commands follow what they were last sent (a closed loop, so any
/// difference in timing would show in later messages).
fn reply_to(message: &[u8]) -> Vec<u8> {
    let speed = (message.len() % 7) as f64 * 0.5 - 1.5;
    format!("(he1 {speed:.2})(lae3 {:.2})(rle4 {speed:.2})(syn)", -speed).into_bytes()
}

fn join_two(sim: &mut Simulation) -> [AgentId; 2] {
    let agents = [sim.connect_agent(), sim.connect_agent()];
    for &agent in &agents {
        sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao.rsg)");
    }
    sim.step();
    for (k, &agent) in agents.iter().enumerate() {
        let init = format!("(init (unum {})(teamname Alpha))(syn)", k + 1);
        sim.push_agent_message(agent, init.as_bytes());
    }
    sim.step();
    agents
}

#[test]
fn releasing_percepts_before_the_step_changes_nothing_an_agent_sees() {
    let config = SimConfig {
        seed: 11,
        ..SimConfig::default()
    };
    let mut step_first = Simulation::new(config.clone());
    let mut release_first = Simulation::new(config);
    let a = join_two(&mut step_first);
    let b = join_two(&mut release_first);
    let mut distinct = std::collections::BTreeSet::new();
    for cycle in 0..120 {
        // The server's order before: step, then send what the step left ready; the replies
        // arrive before the next step.
        step_first.step();
        let after: Vec<Option<Vec<u8>>> = a
            .iter()
            .map(|&x| step_first.percept(x).map(<[u8]>::to_vec))
            .collect();
        for (&x, message) in a.iter().zip(&after) {
            if let Some(message) = message {
                step_first.push_agent_message(x, &reply_to(message));
            }
        }
        // The server's order now: send what is ready, then step (the replies are read after
        // it: nothing is realised between the release and the step).
        release_first.release_percepts();
        let before: Vec<Option<Vec<u8>>> = b
            .iter()
            .map(|&y| release_first.percept(y).map(<[u8]>::to_vec))
            .collect();
        release_first.step();
        for (&y, message) in b.iter().zip(&before) {
            if let Some(message) = message {
                release_first.push_agent_message(y, &reply_to(message));
            }
        }
        assert_eq!(after, before, "cycle {cycle}: different messages");
        distinct.extend(after.into_iter().flatten());
        // Taking the messages early must not skip or repeat one.
        assert_eq!(step_first.cycle(), release_first.cycle());
    }
    assert!(
        distinct.len() > 200,
        "the messages change every cycle: {}",
        distinct.len()
    );
}

//! Snapshot and restore: a restored simulation replays the run that followed the snapshot bit for
//! bit; the typed trainer calls act like their monitor-port commands.

use physics::Vec3;
use soccer::{PlayMode, SimConfig, Simulation};

fn robot_on_field() -> (Simulation, soccer::AgentId) {
    let mut sim = Simulation::new(SimConfig::default());
    let agent = sim.connect_agent();
    sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 4)");
    sim.step();
    sim.push_agent_message(agent, b"(init (unum 1)(teamname snap))");
    sim.step();
    sim.push_agent_message(agent, b"(beam -5 0 0)");
    sim.step();
    sim.set_play_mode(PlayMode::PlayOn);
    for _ in 0..20 {
        sim.step();
    }
    (sim, agent)
}

/// Steps `n` cycles sending varying leg commands; returns every percept and the ball track.
fn run(sim: &mut Simulation, agent: soccer::AgentId, n: usize) -> (Vec<Vec<u8>>, Vec<[f64; 3]>) {
    let mut percepts = Vec::new();
    let mut ball = Vec::new();
    for k in 0..n {
        let v = ((k as f64) * 0.3).sin() * 3.0;
        let message = format!("(rle3 {v:.3})(rle4 {:.3})(lle2 {:.3})", -v, v / 2.0);
        sim.push_agent_message(agent, message.as_bytes());
        sim.step();
        percepts.push(sim.percept(agent).unwrap_or_default().to_vec());
        let p = sim.ball_position();
        ball.push([p.x, p.y, p.z]);
    }
    (percepts, ball)
}

#[test]
fn a_restored_snapshot_replays_the_run_bit_for_bit() {
    let (mut sim, agent) = robot_on_field();
    sim.place_ball(Vec3::new(-4.8, -0.05, 0.042), Vec3::new(1.0, 0.0, 0.0));
    let snapshot = sim.snapshot();
    let first = run(&mut sim, agent, 60);
    sim.restore(&snapshot);
    let second = run(&mut sim, agent, 60);
    assert_eq!(first, second);
    assert!(
        first.0.iter().any(|p| p.windows(3).any(|w| w == b"See")),
        "vision (with its noise) is part of what must repeat"
    );
    // Reseeding changes the noise of what follows (vision), not the physics.
    sim.restore(&snapshot);
    sim.reseed(12345);
    let third = run(&mut sim, agent, 60);
    assert_ne!(first.0, third.0, "another seed, other vision noise");
    assert_eq!(
        first.1, third.1,
        "the ball does not depend on perception noise"
    );
}

#[test]
fn place_ball_and_play_mode_act_like_the_trainer_commands() {
    let (mut typed, _) = robot_on_field();
    let (mut text, _) = robot_on_field();
    typed.place_ball(Vec3::new(1.0, 2.0, 0.042), Vec3::new(0.5, -0.25, 0.0));
    typed.set_play_mode(PlayMode::KickInLeft);
    let monitor = text.connect_monitor();
    text.push_monitor_message(
        monitor,
        b"(ball (pos 1 2 0.042) (vel 0.5 -0.25 0))(playMode KickIn_Left)",
    );
    text.disconnect_monitor(monitor);
    for _ in 0..5 {
        typed.step();
        text.step();
    }
    assert_eq!(typed.ball_position(), text.ball_position());
    assert_eq!(typed.game().play_mode, text.game().play_mode);
    assert_eq!(typed.game().play_mode, PlayMode::KickInLeft);
}

#[test]
fn typed_joint_velocities_act_like_the_effector_messages() {
    let (mut a, agent) = robot_on_field();
    let mut b = Simulation::new(SimConfig::default());
    b.restore(&a.snapshot());
    let model = a.robot(agent).unwrap().model();
    let joints: Vec<usize> = ["rle3", "rle4", "lle2"]
        .iter()
        .map(|e| model.joint_by_effector(e).unwrap())
        .collect();
    for k in 0..60 {
        let v = ((k as f64) * 0.3).sin() * 3.0;
        let (v0, v1, v2) = (v as f32, -v as f32, (v / 2.0) as f32);
        a.push_agent_message(
            agent,
            format!("(rle3 {v0})(rle4 {v1})(lle2 {v2})").as_bytes(),
        );
        let typed = [
            (joints[0], f64::from(v0)),
            (joints[1], f64::from(v1)),
            (joints[2], f64::from(v2)),
        ];
        assert!(b.set_joint_velocities(agent, &typed));
        a.step();
        b.step();
        assert_eq!(a.percept(agent), b.percept(agent), "cycle {k}");
    }
    assert!(!b.set_joint_velocities(soccer::AgentId(999), &[]));
}

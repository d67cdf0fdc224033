//! Rules of the game on hand-built situations (no reference data needed).

use sexp::parse;
use soccer::{AgentId, PlayMode, SimConfig, Simulation};

fn join(sim: &mut Simulation, robot_type: u8, team: &str, unum: u32) -> AgentId {
    let agent = sim.connect_agent();
    sim.push_agent_message(
        agent,
        format!("(scene rsg/agent/nao/nao_hetero.rsg {robot_type})").as_bytes(),
    );
    sim.step();
    sim.push_agent_message(
        agent,
        format!("(init (unum {unum})(teamname {team}))(syn)").as_bytes(),
    );
    sim.step();
    agent
}

/// Steps until the percept written after this step is out, and returns it.
fn next_message(sim: &mut Simulation, agent: AgentId) -> Vec<u8> {
    sim.step();
    sim.step();
    sim.percept(agent).expect("a robot gets messages").to_vec()
}

/// The torso centre of an agent's robot.
fn torso(sim: &Simulation, agent: AgentId) -> physics::Vec3 {
    sim.robot(agent)
        .expect("the agent has a robot")
        .torso_pose(sim.world())
        .translation
        .vector
}

fn gs_value(message: &[u8], key: &str) -> Option<String> {
    let parsed = parse(message);
    let gs = parsed.doc.find("GS")?;
    gs.value_of(key)?.as_str().map(str::to_string)
}

#[test]
fn init_takes_sides_by_arrival_and_numbers_from_one() {
    let mut sim = Simulation::new(SimConfig::default());
    let a = sim.connect_agent();
    let b = sim.connect_agent();
    let c = sim.connect_agent();
    for agent in [a, b, c] {
        sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao.rsg)");
    }
    sim.step();
    sim.push_agent_message(a, b"(init (unum 0)(teamname Alpha))");
    sim.push_agent_message(b, b"(init (teamname Beta)(unum 7))");
    sim.push_agent_message(c, b"(init (unum 0)(teamname Alpha))");
    sim.step();
    let announcements: Vec<(Option<String>, Option<String>)> = {
        sim.step();
        [a, b, c]
            .iter()
            .map(|id| {
                let m = sim.percept(*id).unwrap().to_vec();
                (gs_value(&m, "unum"), gs_value(&m, "team"))
            })
            .collect()
    };
    assert_eq!(
        announcements,
        vec![
            (Some("1".into()), Some("left".into())),
            (Some("7".into()), Some("right".into())),
            (Some("2".into()), Some("left".into())),
        ]
    );
    // Announced once only.
    let later = next_message(&mut sim, a);
    assert_eq!(gs_value(&later, "unum"), None);
    // Both teams' robots start at the automatic positions facing the opponents.
    let torso_a = torso(&sim, a);
    let torso_b = torso(&sim, b);
    assert!(
        (torso_a.x + 14.2).abs() < 0.1 && (torso_a.y - 9.2).abs() < 0.1,
        "{torso_a:?}"
    );
    assert!((torso_b.x - 14.2).abs() < 0.1, "{torso_b:?}");
}

#[test]
fn a_third_team_and_a_taken_number_are_refused() {
    let mut sim = Simulation::new(SimConfig::default());
    join(&mut sim, 0, "A", 3);
    join(&mut sim, 0, "B", 0);
    let third = join(&mut sim, 0, "C", 0);
    let taken = join(&mut sim, 0, "A", 3);
    for agent in [third, taken] {
        let m = next_message(&mut sim, agent);
        assert_eq!(gs_value(&m, "team"), None, "no team announced");
        let z = torso(&sim, agent).z;
        assert!(z > 5.0, "a refused agent waits at (0, 0, 10): z = {z}");
    }
}

#[test]
fn robot_type_limits_apply_per_team() {
    let mut sim = Simulation::new(SimConfig::default());
    let mut last = None;
    for _ in 0..8 {
        last = Some(join(&mut sim, 2, "Many", 0));
    }
    // The eighth robot of type 2 breaks MaxRobotTypeCount 7.
    let m = next_message(&mut sim, last.unwrap());
    assert_eq!(gs_value(&m, "team"), None);
}

#[test]
fn beam_acts_only_before_kick_off_and_after_goals() {
    let mut sim = Simulation::new(SimConfig::default());
    let agent = join(&mut sim, 0, "T", 1);
    sim.push_agent_message(agent, b"(beam -5 3 0)");
    sim.step();
    let position = torso(&sim, agent);
    assert!(
        (position.x + 5.0).abs() < 0.06 && (position.y - 3.0).abs() < 0.06,
        "{position:?}"
    );
    let monitor = sim.connect_monitor();
    sim.push_monitor_message(monitor, b"(playMode PlayOn)");
    sim.step();
    sim.push_agent_message(agent, b"(beam -10 -3 0)");
    sim.step();
    let position = torso(&sim, agent);
    assert!(
        (position.x + 5.0).abs() < 0.2,
        "no beam in PlayOn: {position:?}"
    );
}

#[test]
fn hearing_respects_capacity_and_message_length() {
    let mut sim = Simulation::new(SimConfig::default());
    let a = join(&mut sim, 0, "T", 1);
    let b = join(&mut sim, 0, "T", 2);
    let c = join(&mut sim, 0, "T", 3);
    sim.push_agent_message(a, b"(beam -2 0 0)");
    sim.push_agent_message(b, b"(beam -4 0 0)");
    sim.push_agent_message(c, b"(beam -6 0 0)");
    sim.step();
    // Two teammates speak in the same cycle: a listener hears one teammate per cycle.
    sim.push_agent_message(a, b"(say first)");
    sim.push_agent_message(b, b"(say second)");
    let m = next_message(&mut sim, c);
    let heard: Vec<String> = parse(&m)
        .doc
        .lists()
        .filter(|l| l.name() == Some("hear"))
        .map(|l| l.atom_arg(3).unwrap().as_str().unwrap().to_string())
        .collect();
    assert_eq!(heard, vec!["first".to_string()]);
    // The speaker hears itself.
    let m = sim.percept(a).unwrap().to_vec();
    assert!(String::from_utf8_lossy(&m).contains("(hear T 0.00 self first)"));
    // Over 20 characters: dropped, echo included.
    sim.push_agent_message(a, b"(say abcdefghijklmnopqrstu)");
    let m = next_message(&mut sim, a);
    assert!(!String::from_utf8_lossy(&m).contains("hear"));
}

#[test]
fn kick_off_turns_into_play_on_when_a_robot_touches_the_ball() {
    let mut sim = Simulation::new(SimConfig::default());
    let agent = join(&mut sim, 0, "T", 1);
    sim.push_agent_message(agent, b"(beam -0.25 0 0)");
    for _ in 0..30 {
        sim.step();
    }
    let monitor = sim.connect_monitor();
    sim.push_monitor_message(monitor, b"(kickOff Left)");
    sim.step();
    assert_eq!(sim.game().play_mode, PlayMode::KickOffLeft);
    // Roll the ball into the robot's feet.
    sim.push_monitor_message(monitor, b"(ball (pos 0.3 0 0.042) (vel -1 0 0))");
    for _ in 0..100 {
        sim.step();
        if sim.game().play_mode == PlayMode::PlayOn {
            return;
        }
    }
    panic!(
        "the touch never started play; ball at {:?}",
        sim.ball_position()
    );
}

#[test]
fn the_same_seed_gives_the_same_messages() {
    let run = |seed: u64| {
        let mut sim = Simulation::new(SimConfig {
            seed,
            ..SimConfig::default()
        });
        let a = join(&mut sim, 4, "T", 1);
        let b = join(&mut sim, 1, "U", 1);
        sim.push_agent_message(a, b"(beam -3 0 0)(he1 0.5)");
        sim.push_agent_message(b, b"(beam -3 1 0)(lle3 -1)");
        let mut all = Vec::new();
        for _ in 0..60 {
            sim.step();
            all.extend_from_slice(sim.percept(a).unwrap_or_default());
            all.extend_from_slice(sim.percept(b).unwrap_or_default());
        }
        all
    };
    assert_eq!(run(7), run(7));
    assert_ne!(run(7), run(8), "the seed drives the noise");
}

#[test]
fn disconnected_robots_are_recycled() {
    let mut sim = Simulation::new(SimConfig::default());
    let first = join(&mut sim, 3, "T", 1);
    let bodies_before = sim.world().body_count();
    sim.disconnect_agent(first);
    sim.step();
    assert_eq!(sim.agents().count(), 0);
    let second = join(&mut sim, 3, "T", 0);
    assert_eq!(
        sim.world().body_count(),
        bodies_before,
        "the parked robot was reused"
    );
    let m = next_message(&mut sim, second);
    assert!(m.starts_with(b"(time"));
}

#[test]
fn only_agents_with_a_robot_get_percepts() {
    let mut sim = Simulation::new(SimConfig::default());
    let silent = sim.connect_agent();
    let player = join(&mut sim, 0, "T", 1);
    sim.step();
    assert!(!sim.agent_has_robot(silent));
    assert!(sim.agent_has_robot(player));
    assert!(sim.percept(silent).is_none());
    assert!(sim.percept(player).is_some());
}

#[test]
fn a_self_collision_is_a_foul_that_freezes_the_parts_joints_then_thaws_them() {
    let mut sim = Simulation::new(SimConfig::default());
    let agent = join(&mut sim, 0, "Self", 2);
    let trainer = sim.connect_monitor();
    sim.push_monitor_message(trainer, b"(playMode PlayOn)");
    sim.step();
    assert!(sim.game().fouls.is_empty());
    // Push the left thigh into the right one (as a wild leg swing would).
    let robot = sim.robot(agent).unwrap().clone();
    let model = robot.model();
    let thigh = |name: &str| robot.bodies()[model.body_index(name).unwrap()];
    let world = &mut sim.state_mut().world;
    let right_pose = world.body_pose(thigh("rthigh"));
    let right = right_pose.translation.vector;
    // Turned, so that no axis of one thigh is parallel to the other's: the original's measure
    // never sees boxes with parallel axes collide.
    world.set_body_pose(
        thigh("lthigh"),
        physics::Iso3::from_parts(
            physics::Vec3::new(right.x, right.y + 0.01, right.z).into(),
            right_pose.rotation * physics::Quat::from_euler_angles(0.8, 0.33, 0.8),
        ),
    );
    sim.step();
    let fouls = &sim.game().fouls;
    assert_eq!(fouls.len(), 1, "{fouls:?}");
    assert_eq!(fouls[0].kind, soccer::FoulKind::SelfCollision);
    // The legs' commands count as 0 for 1 s, then come back over 2 s; the arms are free.
    let lle1 = model.joint_by_effector("lle1").unwrap();
    let rae1 = model.joint_by_effector("rae1").unwrap();
    let velocity = |sim: &Simulation, j: usize| {
        sim.world()
            .hinge_velocity(sim.robot(agent).unwrap().joints()[j])
    };
    sim.push_agent_message(agent, b"(lle1 1.0)(rae1 1.0)(syn)");
    sim.step();
    assert_eq!(velocity(&sim, lle1), 0.0);
    assert_eq!(velocity(&sim, rae1), 1.0);
    for _ in 0..60 {
        sim.step();
    }
    let thawing = velocity(&sim, lle1);
    assert!(thawing > 0.0 && thawing < 0.3, "thawing: {thawing}");
    for _ in 0..120 {
        sim.step();
    }
    assert_eq!(velocity(&sim, lle1), 1.0);
    assert_eq!(sim.game().fouls.len(), 1, "no second foul while frozen");
}

#[test]
fn before_kick_off_a_player_beamed_into_the_opponents_half_is_put_back_in_its_own() {
    // e_malformed's `(beam x y z)`: the arguments read as 0, the robot lands on the centre spot,
    // and the original puts it down 2.5 m inside its own half.
    let mut sim = Simulation::new(SimConfig::default());
    let agent = join(&mut sim, 4, "Test", 1);
    sim.push_agent_message(agent, b"(syn)(he1 abc)(beam x y z)");
    for _ in 0..5 {
        sim.step();
    }
    let x = torso(&sim, agent).x;
    assert!((x + 2.5).abs() < 0.1, "torso at x = {x}");
}

#[test]
fn robots_arriving_together_do_not_wait_inside_each_other() {
    let mut sim = Simulation::new(SimConfig::default());
    let agents: Vec<AgentId> = (0..3).map(|_| sim.connect_agent()).collect();
    for &a in &agents {
        sim.push_agent_message(a, b"(scene rsg/agent/nao/nao.rsg)");
    }
    sim.step();
    let spots: Vec<physics::Vec3> = agents.iter().map(|&a| torso(&sim, a)).collect();
    // The first takes the import spot, the others wait aside.
    assert!(spots[0].x.hypot(spots[0].y + 1.0) < 0.05, "{spots:?}");
    for i in 0..3 {
        for j in i + 1..3 {
            assert!((spots[i] - spots[j]).xy().norm() > 0.9, "{spots:?}");
        }
    }
}

/// `PenaltyShootout`: the right team's goalie concedes the goal by leaving its penalty area
/// forward; the shootout ends with it. Without the setting the same walk is no goal.
#[test]
fn a_shootout_goalie_leaving_its_area_concedes_the_goal() {
    for shootout in [true, false] {
        let mut sim = Simulation::new(SimConfig {
            penalty_shootout: shootout,
            ..SimConfig::default()
        });
        let striker = join(&mut sim, 0, "Strikers", 9);
        let goalie = join(&mut sim, 0, "Keepers", 1);
        sim.push_agent_message(striker, b"(beam -1 0 0)(syn)");
        // Right-team beams are in the team's own frame: (-14, 0) is in front of the right goal.
        sim.push_agent_message(goalie, b"(beam -14 0 0)(syn)");
        sim.step();
        let trainer = sim.connect_monitor();
        sim.push_monitor_message(trainer, b"(playMode PlayOn)");
        for _ in 0..10 {
            sim.step();
        }
        assert!(
            torso(&sim, goalie).x > 13.5,
            "the goalie stands in its area"
        );
        assert_eq!(sim.game().play_mode, PlayMode::PlayOn);
        assert_eq!(sim.state().referee.penalty_shootout(), shootout);
        sim.push_monitor_message(trainer, b"(agent (unum 1) (team Right) (pos 11 0 0.4))");
        sim.step();
        sim.step();
        if shootout {
            assert_eq!(sim.game().play_mode, PlayMode::GoalLeft);
            assert_eq!(sim.game().score, [1, 0]);
            assert!(
                !sim.state().referee.penalty_shootout(),
                "the first goal ends it"
            );
        } else {
            assert_eq!(sim.game().play_mode, PlayMode::PlayOn);
            assert_eq!(sim.game().score, [0, 0]);
        }
    }
}

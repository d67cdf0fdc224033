//! The settings tools set through the original's files (issue 15), each changing what the
//! simulation does: the cheat perceptors (`setSenseMyPos`, `setSenseMyOrien`,
//! `setSenseBallPos`) and their format, the view cones, the noise switch, the referee
//! (`SoccerRuleAspect`) and the monitor step.

use soccer::{AgentId, SimConfig, Simulation};

/// Two robots, one per team, past their scene and init; returns them left first.
fn two_robots(config: SimConfig) -> (Simulation, [AgentId; 2]) {
    let mut sim = Simulation::new(config);
    let agents = [sim.connect_agent(), sim.connect_agent()];
    for &agent in &agents {
        sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 0)");
    }
    sim.step();
    for (agent, team) in agents.iter().zip(["Gym", "Other"]) {
        let init = format!("(init (unum 1)(teamname {team}))");
        sim.push_agent_message(*agent, init.as_bytes());
    }
    sim.step();
    (sim, agents)
}

/// Steps until `agent`'s message has vision, and returns that `See` predicate.
fn next_see(sim: &mut Simulation, agent: AgentId) -> String {
    for _ in 0..6 {
        sim.step();
        let message = String::from_utf8_lossy(sim.percept(agent).unwrap_or_default()).into_owned();
        if let Some(start) = message.find("(See ") {
            return see_predicate(&message[start..]).to_string();
        }
    }
    panic!("no vision in six cycles");
}

/// The balanced predicate at the start of `text`.
fn see_predicate(text: &str) -> &str {
    let mut depth = 0;
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return &text[..=i];
                }
            }
            _ => {}
        }
    }
    text
}

/// The numbers of `(name a b c)` inside `see`.
fn numbers(see: &str, name: &str) -> Option<Vec<f64>> {
    let start = see.find(&format!("({name} "))? + name.len() + 2;
    let end = start + see[start..].find(')')?;
    Some(
        see[start..end]
            .split(' ')
            .map(|n| n.parse().expect("a number"))
            .collect(),
    )
}

fn cheats() -> SimConfig {
    SimConfig {
        sense_my_pos: true,
        sense_my_orien: true,
        sense_ball_pos: true,
        ..SimConfig::default()
    }
}

#[test]
fn the_cheat_perceptors_open_see_in_the_originals_format_in_the_teams_frame() {
    let (mut sim, [left, right]) = two_robots(cheats());
    let see_left = next_see(&mut sim, left);
    // The message was built at the end of the step before the last one: the head then.
    // Robots standing still after init barely move, so the current pose is within rounding.
    let head = |sim: &Simulation, id| {
        let robot = sim.robot(id).unwrap();
        let index = robot.model().body_index("head").unwrap();
        sim.world()
            .body_pose(robot.bodies()[index])
            .translation
            .vector
    };
    assert!(
        see_left.starts_with("(See (mypos "),
        "mypos comes first: {see_left}"
    );
    let order: Vec<usize> = ["(mypos ", "(myorien ", "(ballpos ", "(F"]
        .iter()
        .map(|p| see_left.find(p).unwrap_or(usize::MAX))
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{see_left}");
    // Two decimals, as every float the original sends.
    let mypos_text = &see_left[see_left.find("(mypos ").unwrap()..];
    let mypos_text = &mypos_text[..=mypos_text.find(')').unwrap()];
    assert!(
        mypos_text
            .trim_matches(['(', ')'])
            .split(' ')
            .skip(1)
            .all(|n| n.split_once('.').is_some_and(|(_, d)| d.len() == 2)),
        "{mypos_text}"
    );
    let h = head(&sim, left);
    let p = numbers(&see_left, "mypos").unwrap();
    assert!(
        (p[0] - h.x).abs() < 0.02 && (p[1] - h.y).abs() < 0.02 && (p[2] - h.z).abs() < 0.02,
        "{p:?} vs head {h:?}"
    );
    assert!(h.z > 0.3, "a standing robot's head is high: {h:?}");
    // Left robots start facing the opponents' goal: heading 0.
    let orien = numbers(&see_left, "myorien").unwrap()[0];
    assert!(orien.abs() < 5.0, "{orien}");
    let ball = numbers(&see_left, "ballpos").unwrap();
    assert_eq!(ball, vec![0.0, 0.0, 0.04]);

    // The right team's field is turned half round: its own x is the negated world x.
    let see_right = next_see(&mut sim, right);
    let h = head(&sim, right);
    let p = numbers(&see_right, "mypos").unwrap();
    assert!(h.x > 10.0, "the right robot starts on the right: {h:?}");
    assert!(
        (p[0] + h.x).abs() < 0.02 && (p[1] + h.y).abs() < 0.02 && (p[2] - h.z).abs() < 0.02,
        "{p:?} vs head {h:?}"
    );
    let orien = numbers(&see_right, "myorien").unwrap()[0];
    assert!(
        orien.abs() < 5.0,
        "it faces the left goal, its own forward: {orien}"
    );

    // Off by default.
    let (mut sim, [left, _]) = two_robots(SimConfig::default());
    let see = next_see(&mut sim, left);
    assert!(!see.contains("mypos") && !see.contains("myorien") && !see.contains("ballpos"));
}

#[test]
fn full_vision_sees_what_is_behind_the_head() {
    let landmarks = ["F1L", "F2L", "F1R", "F2R", "G1L", "G2L", "G1R", "G2R"];
    let (mut sim, [left, _]) = two_robots(SimConfig::default());
    let see = next_see(&mut sim, left);
    // At the left corner facing the right goal, the left flags are behind.
    assert!(!see.contains("(F1L ") && !see.contains("(F2L "), "{see}");
    let (mut sim, [left, _]) = two_robots(SimConfig {
        view_cone_horizontal: 360,
        view_cone_vertical: 360,
        ..SimConfig::default()
    });
    let see = next_see(&mut sim, left);
    for name in landmarks {
        assert!(see.contains(&format!("({name} ")), "{name} not seen: {see}");
    }
    assert!(see.contains("(B "), "{see}");
}

#[test]
fn without_noise_the_seed_no_longer_changes_what_is_seen() {
    let see_with = |noise: bool, seed: u64| {
        let (mut sim, [left, _]) = two_robots(SimConfig {
            vision_noise: noise,
            seed,
            ..SimConfig::default()
        });
        next_see(&mut sim, left)
    };
    assert_ne!(
        see_with(true, 1),
        see_with(true, 2),
        "noise depends on the seed"
    );
    assert_eq!(see_with(false, 1), see_with(false, 2));
}

#[test]
fn without_the_referee_a_trainers_ball_stays_where_it_was_put() {
    for rules in [true, false] {
        let (mut sim, _) = two_robots(SimConfig {
            soccer_rules: rules,
            ..SimConfig::default()
        });
        let trainer = sim.connect_monitor();
        sim.push_monitor_message(trainer, b"(ball (pos 3 2 0.042))");
        for _ in 0..5 {
            sim.step();
        }
        let ball = sim.ball_position();
        if rules {
            // BeforeKickOff: the referee holds the ball at the centre.
            assert!(ball.x.abs() < 1e-6 && ball.y.abs() < 1e-6, "{ball:?}");
        } else {
            assert!(
                (ball.x - 3.0).abs() < 0.01 && (ball.y - 2.0).abs() < 0.01,
                "{ball:?}"
            );
        }
    }
}

#[test]
fn the_monitor_step_sets_how_often_monitors_hear() {
    for (step, expected) in [(0.04, 10), (0.02, 20), (0.1, 4)] {
        let (mut sim, _) = two_robots(SimConfig {
            monitor_step: step,
            ..SimConfig::default()
        });
        let monitor = sim.connect_monitor();
        let mut messages = 0;
        for _ in 0..20 {
            sim.step();
            messages += usize::from(sim.monitor_message(monitor).is_some());
        }
        assert_eq!(messages, expected, "monitor step {step}");
    }
}

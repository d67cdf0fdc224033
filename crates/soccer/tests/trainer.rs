//! Trainer commands from the monitor port, replayed from `f_monitor_agent` / `f_monitor_monitor`:
//! each command is pushed where the recorder sent it (before the agent's reply to message N), and
//! its effect on the agent's messages must appear in message N+2 on our server (the original shows
//! it in N+1 or N+2: its monitor socket is read apart from the agent sync; we are exact).
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

use sexp::parse;
use soccer::{SimConfig, Simulation};
use sparkrl_tests::{Direction, Line, transcript};

/// `pm`, `t`, `sl`, `sr` of a message's GS.
type Gs = (String, f32, i32, i32);

/// `(pm ...)`, `t`, `sl`, `sr` of a message's GS.
fn game_state(payload: &[u8]) -> Gs {
    let parsed = parse(payload);
    let gs = parsed.doc.find("GS").expect("every message has GS");
    let atom = |k: &str| gs.value_of(k).expect("GS field");
    (
        atom("pm").as_str().unwrap().to_string(),
        atom("t").as_f32().unwrap(),
        atom("sl").as_i32().unwrap(),
        atom("sr").as_i32().unwrap(),
    )
}

#[test]
fn trainer_commands_act_in_the_second_message_after_they_are_sent() {
    let (Some(agent_lines), Some(monitor_lines)) = (
        transcript("f_monitor_agent"),
        transcript("f_monitor_monitor"),
    ) else {
        return;
    };
    let commands = sparkrl_tests::trainer_commands(&monitor_lines, &agent_lines);
    assert!(
        commands.len() >= 12,
        "the scenario's commands: {commands:?}"
    );
    let original: Vec<&Line> = agent_lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient)
        .collect();
    let replies: Vec<&Line> = agent_lines
        .iter()
        .filter(|l| l.dir == Direction::ClientToServer)
        .collect();

    let mut sim = Simulation::new(SimConfig::default());
    let agent = sim.connect_agent();
    let monitor = sim.connect_monitor();
    let mut ours: Vec<Vec<u8>> = Vec::new();
    let mut torso_after_move = None;
    let mut ball_after_kick = None;
    for line in replies.iter().filter(|l| l.cycle == 0) {
        sim.push_agent_message(agent, &line.payload);
    }
    while ours.len() < original.len() && !sim.quit_requested() {
        sim.step();
        let Some(message) = sim.percept(agent) else {
            continue;
        };
        ours.push(message.to_vec());
        let k = ours.len() as u32;
        if k == 75 {
            torso_after_move = sim
                .robot(agent)
                .map(|r| r.torso_pose(sim.world()).translation.vector);
        }
        if k == 95 {
            ball_after_kick = Some(sim.ball_position());
        }
        for (_, command) in commands.iter().filter(|(n, _)| *n == k) {
            sim.push_monitor_message(monitor, command);
        }
        for line in replies.iter().filter(|l| l.cycle == k) {
            sim.push_agent_message(agent, &line.payload);
        }
    }
    assert!(
        sim.quit_requested(),
        "(killsim) stops the simulation; (killSim) does not"
    );

    // Where each command's effect first shows: ours exactly at N+2, the original at N+1 or N+2.
    let check = |n: usize, what: &str, holds: &dyn Fn(&Gs) -> bool| {
        let at = |stream: &dyn Fn(usize) -> Vec<u8>, k: usize| holds(&game_state(&stream(k)));
        let ours_at = |k: usize| ours[k - 1].clone();
        let theirs_at = |k: usize| original[k - 1].payload.clone();
        assert!(
            !at(&ours_at, n + 1) && at(&ours_at, n + 2),
            "ours: {what} after command at {n}"
        );
        assert!(
            at(&theirs_at, n + 1) || at(&theirs_at, n + 2),
            "original: {what} after command at {n}"
        );
    };
    check(20, "PlayOn", &|gs| gs.0 == "PlayOn");
    check(100, "KickOff_Left", &|gs| gs.0 == "KickOff_Left");
    check(120, "PlayOn after dropBall", &|gs| gs.0 == "PlayOn");
    check(150, "BeforeKickOff", &|gs| gs.0 == "BeforeKickOff");
    check(160, "score 2:1", &|gs| (gs.2, gs.3) == (2, 1));
    check(170, "time 42.5", &|gs| (gs.1 - 42.5).abs() < 0.005);
    // An unknown mode changes nothing.
    assert_eq!(game_state(&ours[183 - 1]).0, "BeforeKickOff");
    // The game clock runs in PlayOn: 20 messages later it shows 20 cycles more.
    let t30 = game_state(&ours[30 - 1]).1;
    let t50 = game_state(&ours[50 - 1]).1;
    assert!((t50 - t30 - 0.4).abs() < 0.011, "{t30} -> {t50}");
    // `move` puts the torso upright at (-1, 0) (it then stands at its own height).
    let torso = torso_after_move.expect("the agent has a robot");
    assert!(
        (torso.x + 1.0).abs() < 0.05 && torso.y.abs() < 0.05,
        "{torso:?}"
    );
    // `ball (pos 0 0 0.042) (vel 2 0 0)` at 80: by message 95 the ball has rolled along +x.
    let ball = ball_after_kick.expect("recorded");
    assert!(ball.x > 0.2 && ball.y.abs() < 0.05, "{ball:?}");
}

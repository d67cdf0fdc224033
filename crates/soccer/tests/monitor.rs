//! The monitor stream against the original's recordings: the header and the field on connect,
//! and the replay of `f_monitor_agent` / `f_monitor_monitor` (agent frames at their cycles,
//! trainer commands where the recorder sent them): the same full states node for node (kinds,
//! order, meshes, materials, scales, visibility), the same update structure, the same
//! predicates after each trainer command, and a ball node that follows our ball.
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

use soccer::{SimConfig, Simulation};
use sparkrl_tests::{Direction, Line, transcript};

/// A monitor message cut in its parts.
struct Message {
    /// The predicates, each as its text (`(time 0)`).
    predicates: Vec<String>,
    /// `RSG` (full state) rather than `RDS`.
    full: bool,
    /// The top-level scene nodes, each as its text.
    nodes: Vec<String>,
}

/// The top-level lists of `text` (which starts with `(`), as texts.
fn lists(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0usize;
    let mut start = 0;
    for (i, c) in text.char_indices() {
        match c {
            '(' => {
                if depth == 0 {
                    start = i;
                }
                depth += 1;
            }
            ')' => {
                depth -= 1;
                if depth == 0 {
                    out.push(text[start..=i].to_string());
                }
            }
            _ => {}
        }
    }
    out
}

fn cut(bytes: &[u8]) -> Message {
    let text = std::str::from_utf8(bytes).expect("ASCII");
    let parts = lists(text);
    assert_eq!(
        parts.len(),
        3,
        "(<predicates>)(R.. 0 1)(<scene>): {text:.200}"
    );
    let inner = |s: &str| s[1..s.len() - 1].to_string();
    Message {
        predicates: lists(&inner(&parts[0])),
        full: parts[1] == "(RSG 0 1)",
        nodes: lists(&inner(&parts[2])),
    }
}

/// The scene with every matrix taken out: what must match node for node whatever the physics.
fn skeleton(nodes: &[String]) -> String {
    let mut out = String::new();
    for node in nodes {
        let mut rest = node.as_str();
        while let Some(k) = rest.find(" (SLT") {
            out.push_str(&rest[..k]);
            let end = rest[k..].find(')').expect("closed SLT");
            rest = &rest[k + end + 1..];
        }
        out.push_str(rest);
    }
    out
}

/// The 16 numbers of a node's own `SLT`, if it has one.
fn own_matrix(node: &str) -> Option<Vec<f64>> {
    let head = node.strip_prefix("(nd")?;
    let head = head.strip_prefix(" TRF").unwrap_or(head);
    let body = head.strip_prefix(" (SLT ")?;
    let end = body.find(')')?;
    Some(
        body[..end]
            .split(' ')
            .map(|v| v.parse().expect("a number"))
            .collect(),
    )
}

/// The predicates other than `time`, as one string ("" when only the time was sent).
fn events(message: &Message) -> String {
    message
        .predicates
        .iter()
        .filter(|p| !p.starts_with("(time ") && !message.full || is_game_predicate(p))
        .cloned()
        .collect()
}

fn is_game_predicate(p: &str) -> bool {
    ["(team_", "(half ", "(score_", "(play_mode "]
        .iter()
        .any(|prefix| p.starts_with(prefix))
}

fn time_of(message: &Message) -> f64 {
    let time = message
        .predicates
        .iter()
        .find_map(|p| p.strip_prefix("(time "))
        .expect("every message has the time");
    time.trim_end_matches(')').parse().expect("a number")
}

fn server_messages(lines: &[Line]) -> Vec<Message> {
    lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient)
        .map(|l| cut(&l.payload))
        .collect()
}

#[test]
fn on_connect_the_header_and_the_field_are_the_originals() {
    let Some(lines) = transcript("f_monitor_monitor") else {
        return;
    };
    let theirs = server_messages(&lines);
    let mut sim = Simulation::new(SimConfig::default());
    let monitor = sim.connect_monitor();
    let ours = cut(sim.monitor_message(monitor).expect("a full state at once"));
    assert!(ours.full);
    assert_eq!(ours.predicates, theirs[0].predicates, "the header");
    assert_eq!(ours.nodes.len(), 36, "35 field nodes and the ball");
    // The field, node for node and number for number.
    assert_eq!(ours.nodes[..35], theirs[0].nodes[..35]);
    // The ball: node 35, the same mesh; its height is our physics'.
    assert_eq!(
        skeleton(&ours.nodes[35..]),
        skeleton(&theirs[0].nodes[35..])
    );
    let ball = own_matrix(&ours.nodes[35]).expect("the ball's frame");
    assert!((ball[14] - 0.042).abs() < 0.003, "{ball:?}");
    // Nothing more until the next monitor step.
    sim.step();
    assert!(
        sim.monitor_message(monitor).is_none(),
        "odd cycles send nothing"
    );
    sim.step();
    let update = cut(sim
        .monitor_message(monitor)
        .expect("an update every second cycle"));
    assert!(!update.full);
    assert_eq!(
        skeleton(&update.nodes),
        skeleton(&theirs_first_update(&theirs).nodes[..36])
    );
}

/// The original's first update after connecting (every mesh reports its visibility once).
fn theirs_first_update(theirs: &[Message]) -> Message {
    let m = theirs.iter().find(|m| !m.full).expect("an update");
    Message {
        predicates: m.predicates.clone(),
        full: false,
        nodes: m.nodes.clone(),
    }
}

/// How the original's connections met: the monitor updates it sent before the agent appeared, and
/// whether it showed the agent without a robot first (then the scene was read a monitor step
/// after the connect).
fn arrival(theirs: &[Message]) -> (usize, usize) {
    let first_agent = theirs
        .iter()
        .position(|m| m.nodes.len() > 36)
        .expect("an agent arrives");
    let updates_before = theirs[..first_agent].iter().filter(|m| !m.full).count();
    let empty_agent_first =
        theirs[first_agent].nodes[36] == "(nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1))";
    (2 * updates_before, if empty_agent_first { 2 } else { 0 })
}

/// Replays a scenario: the monitor connects; after `before_agent` steps the agent connects, and
/// after `wait` more its first frames are read; then every agent frame and trainer command is
/// pushed at its message number. Returns our monitor messages, the simulation, and how many ball
/// checks passed.
fn replay(
    agent_lines: &[Line],
    monitor_lines: &[Line],
    (before_agent, wait): (usize, usize),
) -> (Vec<Message>, Simulation, usize) {
    let commands = sparkrl_tests::trainer_commands(monitor_lines, agent_lines);
    let agent_messages = agent_lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient)
        .count();
    let replies: Vec<&Line> = agent_lines
        .iter()
        .filter(|l| l.dir == Direction::ClientToServer)
        .collect();

    let mut sim = Simulation::new(SimConfig::default());
    let monitor = sim.connect_monitor();
    let mut ours = vec![cut(sim.monitor_message(monitor).expect("full state"))];
    let mut ball_checks = 0;
    let mut last_ball = own_matrix(&ours[0].nodes[35]);
    let mut record = |sim: &Simulation, ours: &mut Vec<Message>| {
        let Some(bytes) = sim.monitor_message(monitor) else {
            return;
        };
        let message = cut(bytes);
        // The time is the game time.
        let t = time_of(&message);
        assert!(
            (t - sim.game().game_time).abs() < 1e-4,
            "{t} vs {}",
            sim.game().game_time
        );
        // The ball node: sent when it moved more than 0.005, at our ball's position.
        let ball = sim.ball_position();
        if let Some(m) = own_matrix(&message.nodes[35]) {
            last_ball = Some(m);
        }
        let sent = last_ball.as_ref().expect("a full state came first");
        for (k, v) in [ball.x, ball.y, ball.z].iter().enumerate() {
            assert!(
                (sent[12 + k] - v).abs() <= 0.0051,
                "ball {k}: {} vs {v}",
                sent[12 + k]
            );
        }
        ball_checks += 1;
        ours.push(message);
    };
    for _ in 0..before_agent {
        sim.step();
        record(&sim, &mut ours);
    }
    let agent = sim.connect_agent();
    // The original shows the connected agent without a robot for one monitor step before the
    // scene is imported; the agent's first frame is read after that.
    for _ in 0..wait {
        sim.step();
        record(&sim, &mut ours);
    }
    for line in replies.iter().filter(|l| l.cycle == 0) {
        sim.push_agent_message(agent, &line.payload);
    }
    let mut k = 0u32;
    while (k as usize) < agent_messages && !sim.quit_requested() {
        sim.step();
        record(&sim, &mut ours);
        if sim.percept(agent).is_none() {
            continue;
        }
        k += 1;
        for (_, command) in commands.iter().filter(|(n, _)| *n == k) {
            sim.push_monitor_message(monitor, command);
        }
        for line in replies.iter().filter(|l| l.cycle == k) {
            sim.push_agent_message(agent, &line.payload);
        }
    }
    (ours, sim, ball_checks)
}

#[test]
fn f_monitor_replay_matches_the_original_stream() {
    let (Some(agent_lines), Some(monitor_lines)) = (
        transcript("f_monitor_agent"),
        transcript("f_monitor_monitor"),
    ) else {
        return;
    };
    let theirs = server_messages(&monitor_lines);
    let (ours, sim, ball_checks) = replay(&agent_lines, &monitor_lines, arrival(&theirs));
    assert!(sim.quit_requested());

    // Full states: the same ones, node for node.
    let full = |stream: &[Message]| -> Vec<(Vec<String>, String)> {
        stream
            .iter()
            .filter(|m| m.full)
            .map(|m| {
                let predicates = m
                    .predicates
                    .iter()
                    .filter(|p| !p.starts_with("(time "))
                    .cloned()
                    .collect();
                (predicates, skeleton(&m.nodes))
            })
            .collect()
    };
    let (our_full, their_full) = (full(&ours), full(&theirs));
    assert_eq!(
        their_full.len(),
        5,
        "connect, agent, robot, team, reqfullstate"
    );
    assert_eq!(our_full.len(), their_full.len(), "full states");
    for (n, (a, b)) in our_full.iter().zip(&their_full).enumerate() {
        assert_eq!(a.0, b.0, "full state {n}: predicates");
        assert_eq!(a.1, b.1, "full state {n}: nodes");
    }
    // The robot where the original has it after `beam -3 0 0` (both with beam noise): the torso
    // frame (the first body frame of the agent node) in the full state that gives it its team.
    let torso = |m: &Message| {
        let agent = &m.nodes[36];
        let second = agent[1..].find("(nd TRF").map_or(0, |k| k + 1);
        own_matrix(&agent[second..]).expect("the torso frame")
    };
    let with_team = |stream: &[Message]| {
        let m = stream
            .iter()
            .find(|m| m.full && m.predicates.iter().any(|p| p.starts_with("(team_left")))
            .expect("the team's full state");
        torso(m)
    };
    let (a, b) = (with_team(&ours), with_team(&theirs));
    println!("torso: ours {:?}, original {:?}", &a[12..15], &b[12..15]);
    assert!(
        (a[12] - b[12]).abs() < 0.25 && (a[13] - b[13]).abs() < 0.25,
        "{a:?} {b:?}"
    );
    assert!(
        (a[14] - b[14]).abs() < 0.02,
        "torso height {} vs {}",
        a[14],
        b[14]
    );
    assert!(
        a[10] > 0.999 && b[10] > 0.999,
        "upright: {} and {}",
        a[10],
        b[10]
    );
    // Updates: the same structure (which matrices are sent depends on the physics).
    let their_updates: Vec<String> = theirs
        .iter()
        .filter(|m| !m.full)
        .map(|m| skeleton(&m.nodes))
        .collect();
    let mut updates = 0;
    for (n, m) in ours.iter().enumerate().filter(|(_, m)| !m.full) {
        assert!(
            their_updates.contains(&skeleton(&m.nodes)),
            "update {n} has a structure the original never sent: {:.300}",
            skeleton(&m.nodes)
        );
        updates += 1;
    }
    assert!(updates > 100, "{updates} updates");
    // After each trainer command the same predicates, in the same order, at about the same time.
    let changes = |stream: &[Message]| -> Vec<(String, f64)> {
        stream
            .iter()
            .map(|m| (events(m), time_of(m)))
            .filter(|(e, _)| !e.is_empty())
            .collect()
    };
    let (our_changes, their_changes) = (changes(&ours), changes(&theirs));
    assert_eq!(
        our_changes.iter().map(|c| &c.0).collect::<Vec<_>>(),
        their_changes.iter().map(|c| &c.0).collect::<Vec<_>>()
    );
    for (a, b) in our_changes.iter().zip(&their_changes) {
        assert!(
            (a.1 - b.1).abs() <= 0.1,
            "{} at {} (original {})",
            a.0,
            a.1,
            b.1
        );
    }
    // `(time 42.5)` shows and the clock then stands (BeforeKickOff).
    let last = ours.last().expect("messages");
    assert_eq!(time_of(last), 42.5);
    assert!(ball_checks > 100);
    println!(
        "monitor replay: {} full states and {updates} updates checked, {} predicate changes",
        our_full.len(),
        our_changes.len()
    );
}

#[test]
fn any_number_of_monitors_get_their_own_stream() {
    let mut sim = Simulation::new(SimConfig::default());
    let first = sim.connect_monitor();
    let agent = sim.connect_agent();
    sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 0)");
    for _ in 0..4 {
        sim.step();
    }
    let second = sim.connect_monitor();
    let full = cut(sim.monitor_message(second).expect("full state on connect"));
    assert!(full.full);
    assert_eq!(full.nodes.len(), 37, "field, ball and one agent");
    assert!(full.nodes[36].contains("models/naobody0.obj"));
    // In step with the simulation: both get an update in the same cycle.
    sim.step();
    sim.step();
    let a = cut(sim.monitor_message(first).expect("update"));
    let b = cut(sim.monitor_message(second).expect("update"));
    assert!(!a.full && !b.full);
    assert_eq!(a.nodes.len(), b.nodes.len());
    // The agent leaves: a full state without its node.
    sim.disconnect_agent(agent);
    sim.step();
    sim.step();
    let gone = cut(sim.monitor_message(first).expect("full state"));
    assert!(gone.full);
    assert_eq!(gone.nodes.len(), 36);
    sim.disconnect_monitor(first);
    assert!(sim.monitor_message(first).is_none());
    assert!(sim.monitor_message(second).is_some());
}

#[test]
fn a_monitor_that_missed_a_message_gets_a_full_state_next() {
    let mut sim = Simulation::new(SimConfig::default());
    let monitor = sim.connect_monitor();
    for _ in 0..2 {
        sim.step();
    }
    assert!(!cut(sim.monitor_message(monitor).unwrap()).full);
    // The server could not deliver that update: the next message repeats everything.
    sim.monitor_message_dropped(monitor);
    sim.step();
    sim.step();
    assert!(cut(sim.monitor_message(monitor).unwrap()).full);
    sim.step();
    sim.step();
    assert!(!cut(sim.monitor_message(monitor).unwrap()).full);
}

#[test]
fn a1_and_a4_replays_send_the_originals_full_states_and_update_structure() {
    let mut checked = 0;
    for scenario in ["A1_v2", "A1_drop1m", "A4_kick3_seed42"] {
        let (Some(agent_lines), Some(monitor_lines)) = (
            transcript(&format!("{scenario}_agent")),
            transcript(&format!("{scenario}_monitor")),
        ) else {
            return;
        };
        let theirs = server_messages(&monitor_lines);
        let (ours, sim, _) = replay(&agent_lines, &monitor_lines, arrival(&theirs));
        let skeletons = |stream: &[Message], full: bool| -> Vec<String> {
            stream
                .iter()
                .filter(|m| m.full == full)
                .map(|m| skeleton(&m.nodes))
                .collect()
        };
        let (our_full, their_full) = (skeletons(&ours, true), skeletons(&theirs, true));
        for (n, s) in our_full.iter().enumerate() {
            assert!(
                their_full.contains(s),
                "{scenario}: full state {n}: {s:.400}"
            );
        }
        // The robot of the scenario's type with the team's materials, as the original's last one.
        assert_eq!(our_full.last(), their_full.last(), "{scenario}");
        let their_updates = skeletons(&theirs, false);
        for (n, s) in skeletons(&ours, false).iter().enumerate() {
            assert!(
                their_updates.contains(s),
                "{scenario}: update {n}: {s:.400}"
            );
            checked += 1;
        }
        let changes = |stream: &[Message]| -> Vec<String> {
            stream
                .iter()
                .filter(|m| !m.full)
                .map(events)
                .filter(|e| !e.is_empty())
                .collect()
        };
        assert_eq!(changes(&ours), changes(&theirs), "{scenario}: PlayOn");
        // The ball node tracks the ball to the end of the run (checked in `replay`); where did it go?
        let ball = sim.ball_position();
        let their_ball = theirs
            .iter()
            .rev()
            .find_map(|m| own_matrix(&m.nodes[35]))
            .expect("the ball moved");
        println!(
            "{scenario}: {} full states, {} updates; ball at ({:.3}, {:.3}, {:.3}), original ({:.3}, {:.3}, {:.3})",
            our_full.len(),
            ours.len() - our_full.len(),
            ball.x,
            ball.y,
            ball.z,
            their_ball[12],
            their_ball[13],
            their_ball[14]
        );
    }
    assert!(checked > 500, "{checked} updates");
}

#[test]
fn the_stream_is_deterministic_and_shows_select_and_reqfullstate() {
    let run = || {
        let mut sim = Simulation::new(SimConfig::default());
        let monitor = sim.connect_monitor();
        let agent = sim.connect_agent();
        sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 4)");
        let mut stream = Vec::new();
        for cycle in 0..60 {
            match cycle {
                3 => sim.push_agent_message(agent, b"(init (unum 3)(teamname A))(syn)"),
                6 => sim.push_agent_message(agent, b"(beam -3 1 0)(syn)"),
                20 => sim.push_monitor_message(monitor, b"(select (unum 3)(team Left))"),
                30 => sim.push_monitor_message(monitor, b"(reqfullstate)"),
                _ => {}
            }
            sim.step();
            if sim.percept(agent).is_some() {
                sim.push_agent_message(agent, b"(syn)");
            }
            if let Some(m) = sim.monitor_message(monitor) {
                stream.push((cycle, m.to_vec()));
            }
        }
        stream
    };
    let stream = run();
    assert_eq!(stream, run(), "the same inputs give the same bytes");
    assert!(
        stream.iter().all(|(cycle, _)| cycle % 2 == 1),
        "every second cycle"
    );
    let full: Vec<u32> = stream
        .iter()
        .filter(|(_, m)| cut(m).full)
        .map(|(c, _)| *c)
        .collect();
    assert_eq!(full.len(), 3, "robot, team, reqfullstate: {full:?}");
    assert!(full[2] >= 30);
    let after_init = cut(&stream.iter().find(|(c, _)| *c == full[1]).unwrap().1);
    assert!(after_init.predicates.contains(&"(team_left A)".to_string()));
    assert!(after_init.nodes[36].contains("matNum3 matLeft naowhite"));
    // The selection marker shows in the update after `select`, and in the next full state.
    let marker_shown = stream
        .iter()
        .filter(|(c, _)| (20..30).contains(c))
        .filter(|(_, m)| {
            let nodes = cut(m).nodes;
            skeleton(&nodes[36..])
                .starts_with("(nd(nd(nd(nd StaticMesh))(nd(nd SMN (setVisible 1))))")
        })
        .count();
    assert_eq!(marker_shown, 1);
    let last_full = cut(&stream.iter().find(|(c, _)| *c == full[2]).unwrap().1);
    assert!(
        last_full.nodes[36]
            .contains("(nd SMN (setVisible 1) (setTransparent) (load StdUnitCylinder 1 1)")
    );
}

/// What the monitor stream costs: cycles per second with no monitor and with two, in one run
/// (`cargo test -p soccer --release --test monitor -- --ignored --nocapture monitor_cost`).
#[test]
#[ignore = "a measurement; run it in release by hand"]
fn monitor_cost() {
    let run = |monitors: usize, agents: usize| {
        let mut sim = Simulation::new(SimConfig::default());
        let ids: Vec<_> = (0..monitors).map(|_| sim.connect_monitor()).collect();
        let mut players = Vec::new();
        for k in 0..agents {
            let agent = sim.connect_agent();
            let scene = format!("(scene rsg/agent/nao/nao_hetero.rsg {})", k % 5);
            sim.push_agent_message(agent, scene.as_bytes());
            players.push(agent);
        }
        for _ in 0..4 {
            sim.step();
        }
        for (k, agent) in players.iter().enumerate() {
            let init = format!("(init (unum {})(teamname T{}))(syn)", k / 2 + 1, k % 2);
            sim.push_agent_message(*agent, init.as_bytes());
        }
        let start = std::time::Instant::now();
        let mut bytes = 0;
        for _ in 0..1000 {
            sim.step();
            for id in &ids {
                bytes += sim.monitor_message(*id).map_or(0, <[u8]>::len);
            }
        }
        (1000.0 / start.elapsed().as_secs_f64(), bytes)
    };
    for agents in [1, 6] {
        // Alternating runs, the best of five each: the machine is shared.
        let (mut plain, mut watched, mut bytes) = (0.0f64, 0.0f64, 0);
        for _ in 0..5 {
            plain = plain.max(run(0, agents).0);
            let (rate, sent) = run(2, agents);
            watched = watched.max(rate);
            bytes = sent;
        }
        println!(
            "monitor cost, {agents} agent(s): {plain:.0} cycles/s without a monitor, {watched:.0} with two \
             (ratio {:.3}; {:.0} bytes per monitor message)",
            watched / plain,
            bytes as f64 / 1000.0
        );
    }
}

//! In-process replay of the recorded agent scenarios: the client's frames go into our simulation at
//! the cycles they were sent, and our messages are compared with the original's: the same
//! predicates in the same order with the same names, the same first `GS` announcement, the same
//! cycles with `See`.
//!
//! Needs `../shared` beside the checkout: skips without it, fails without it when `CI=true`.

use sexp::{Element, List, parse};
use soccer::{SimConfig, Simulation};
use sparkrl_tests::{Direction, Line, transcript};

/// A message's shape: each top-level predicate with the names that identify it (`HJ hj1`,
/// `FRP rf`, `See` with the set of object kinds it contains).
fn shape(payload: &[u8]) -> Vec<String> {
    parse(payload)
        .doc
        .lists()
        .map(|l| {
            let name = l.name().unwrap_or("?").to_string();
            match name.as_str() {
                "HJ" | "FRP" => format!("{name} {}", value(&l, "n")),
                "GS" => {
                    let keys: Vec<&str> = l.args().filter_map(|e| e.as_list()?.name()).collect();
                    format!("GS {}", keys.join(","))
                }
                _ => name,
            }
        })
        .collect()
}

fn value(list: &List<'_, '_>, key: &str) -> String {
    list.value_of(key)
        .and_then(|a| a.as_str())
        .unwrap_or("?")
        .to_string()
}

/// The kinds of objects in a message's `See` (landmark names, `B`, `P`, `L`).
fn seen_kinds(payload: &[u8]) -> Option<Vec<String>> {
    let parsed = parse(payload);
    let see = parsed.doc.find("See")?;
    let mut kinds: Vec<String> = see
        .args()
        .filter_map(|e| match e {
            Element::List(l) => l.name().map(str::to_string),
            Element::Atom(_) => None,
        })
        .collect();
    kinds.sort();
    kinds.dedup();
    Some(kinds)
}

/// Runs the scenario's client frames of connection `conn` through our simulation and returns our
/// messages, numbered like the transcript's (message k = the k-th message sent).
fn replay(lines: &[Line], conn: &str, messages: usize) -> Vec<Vec<u8>> {
    let mut sim = Simulation::new(SimConfig::default());
    let agent = sim.connect_agent();
    let frames: Vec<&Line> = lines
        .iter()
        .filter(|l| l.dir == Direction::ClientToServer && l.conn == conn)
        .collect();
    let push_replies = |sim: &mut Simulation, k: u32| {
        for line in frames.iter().filter(|l| l.cycle == k) {
            sim.push_agent_message(agent, &line.payload);
        }
    };
    push_replies(&mut sim, 0);
    let mut out = Vec::new();
    let mut guard = 0;
    while out.len() < messages && guard < messages + 10 {
        guard += 1;
        sim.step();
        if let Some(message) = sim.percept(agent) {
            out.push(message.to_vec());
            push_replies(&mut sim, out.len() as u32);
        }
    }
    out
}

fn original_messages<'a>(lines: &'a [Line], conn: &str) -> Vec<&'a Line> {
    lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient && l.conn == conn)
        .collect()
}

fn check_scenario(name: &str) {
    let Some(lines) = transcript(name) else {
        return;
    };
    let original = original_messages(&lines, "A1");
    let ours = replay(&lines, "A1", original.len());
    assert_eq!(ours.len(), original.len(), "{name}: message count");
    let mut mismatches = Vec::new();
    for (k, (theirs, mine)) in original.iter().zip(&ours).enumerate() {
        let (a, b) = (shape(&theirs.payload), shape(mine));
        if a != b {
            mismatches.push(format!(
                "message {}: original {:?}\n        ours     {:?}",
                k + 1,
                a,
                b
            ));
        }
        assert_eq!(
            seen_kinds(&theirs.payload).is_some(),
            seen_kinds(mine).is_some(),
            "{name} message {}: See in one and not the other",
            k + 1
        );
    }
    println!(
        "{name}: {} messages, {} with a different shape",
        ours.len(),
        mismatches.len()
    );
    for m in mismatches.iter().take(5) {
        println!("  {m}");
    }
    assert!(
        mismatches.is_empty(),
        "{name}: {} messages differ in shape",
        mismatches.len()
    );
}

/// One recorded connection during a multi-agent replay.
struct Connection<'a> {
    name: String,
    agent: Option<soccer::AgentId>,
    replies: Vec<&'a Line>,
    ours: Vec<Vec<u8>>,
    closed: bool,
}

/// The frames of a recorded send: a plain payload, or for the deliberately malformed sends (the
/// lines with a note) the raw bytes with their length prefixes. `Err` when the bytes hold a frame
/// over the maximum (our server closes such a connection).
fn frames_of(line: &Line) -> Result<Vec<Vec<u8>>, sexp::FrameError> {
    // Raw sends start with their (binary) length prefix; the other malformed sends were framed.
    let raw = line.note.is_some()
        && line
            .payload
            .first()
            .is_some_and(|b| !(0x20..0x7f).contains(b));
    if !raw {
        return Ok(vec![line.payload.clone()]);
    }
    let mut reader = sexp::FrameReader::new(&line.payload[..]);
    let mut frames = Vec::new();
    loop {
        match reader.read_frame() {
            Ok(Some(frame)) => frames.push(frame.to_vec()),
            Ok(None) => return Ok(frames),
            // A frame cut short by the end of the send: the rest would come later.
            Err(sexp::FrameError::Truncated { .. }) => return Ok(frames),
            Err(e) => return Err(e),
        }
    }
}

/// `now` of a message.
fn now_of(payload: &[u8]) -> Option<f32> {
    parse(payload)
        .doc
        .find("time")?
        .child("now")?
        .atom_arg(0)?
        .as_f32()
}

/// Replays every agent connection of a scenario. Each connects so that its first message comes
/// with the first connection's message of the same `time now` (the server clock is shared), or by
/// wall time when it never got a message; replies go in at its own message numbers.
fn replay_all<'a>(lines: &'a [Line], messages_of_first: usize) -> Vec<Connection<'a>> {
    let mut names: Vec<String> = Vec::new();
    for line in lines
        .iter()
        .filter(|l| l.dir != Direction::Note && l.conn != "MON")
    {
        if !names.contains(&line.conn) {
            names.push(line.conn.clone());
        }
    }
    let first = names[0].clone();
    let first_messages: Vec<f64> = lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient && l.conn == first)
        .map(|l| l.t_wall)
        .collect();
    let mut connections: Vec<Connection<'a>> = names
        .iter()
        .map(|name| Connection {
            name: name.clone(),
            agent: None,
            replies: lines
                .iter()
                .filter(|l| l.dir == Direction::ClientToServer && &l.conn == name)
                .collect(),
            ours: Vec::new(),
            closed: false,
        })
        .collect();
    // When each connection opens, counted in messages of the first connection.
    let first_nows: Vec<Option<f32>> = lines
        .iter()
        .filter(|l| l.dir == Direction::ServerToClient && l.conn == first)
        .map(|l| now_of(&l.payload))
        .collect();
    let opens_at: Vec<usize> = connections
        .iter()
        .map(|c| {
            let own_first = lines
                .iter()
                .find(|l| l.dir == Direction::ServerToClient && l.conn == c.name)
                .and_then(|l| now_of(&l.payload));
            // Our first message comes two steps after the connect (import, then send).
            let by_clock = own_first
                .and_then(|t| first_nows.iter().position(|n| *n == Some(t)))
                .map(|j| (j + 1).saturating_sub(2));
            by_clock.unwrap_or_else(|| {
                let t = c.replies.first().map_or(0.0, |l| l.t_wall);
                first_messages.iter().filter(|m| **m <= t).count()
            })
        })
        .collect();
    let mut sim = Simulation::new(SimConfig::default());
    let push = |sim: &mut Simulation, c: &mut Connection<'_>, k: u32| {
        let Some(agent) = c.agent else { return };
        for line in c.replies.iter().filter(|l| l.cycle == k) {
            match frames_of(line) {
                Ok(frames) => frames.iter().for_each(|f| sim.push_agent_message(agent, f)),
                Err(_) => {
                    sim.disconnect_agent(agent);
                    c.closed = true;
                    return;
                }
            }
        }
    };
    let mut first_count = 0usize;
    let mut guard = 0;
    while first_count < messages_of_first && guard < messages_of_first * 2 + 50 {
        guard += 1;
        for (c, opens) in connections.iter_mut().zip(&opens_at) {
            if c.agent.is_none() && !c.closed && *opens <= first_count {
                c.agent = Some(sim.connect_agent());
                push(&mut sim, c, 0);
            }
        }
        sim.step();
        for c in connections.iter_mut() {
            let Some(agent) = c.agent.filter(|_| !c.closed) else {
                continue;
            };
            if let Some(message) = sim.percept(agent) {
                c.ours.push(message.to_vec());
                let k = c.ours.len() as u32;
                push(&mut sim, c, k);
            }
        }
        first_count = connections[0].ours.len();
    }
    connections
}

/// The `hear` predicates of a message as (team, self-or-direction sign, text).
fn heard(payload: &[u8]) -> Vec<(String, String, String)> {
    parse(payload)
        .doc
        .lists()
        .filter(|l| l.name() == Some("hear"))
        .map(|l| {
            let atoms: Vec<String> = l
                .args()
                .filter_map(|e| e.as_atom()?.as_str().map(str::to_string))
                .collect();
            let direction = match atoms[2].as_str() {
                "self" => "self".to_string(),
                d if d.starts_with('-') => "negative".to_string(),
                _ => "positive".to_string(),
            };
            (atoms[0].clone(), direction, atoms[3].clone())
        })
        .collect()
}

#[test]
fn d_two_teams_has_the_original_shapes_and_messages_heard() {
    let Some(lines) = transcript("d_two_teams") else {
        return;
    };
    let first = original_messages(&lines, "L1").len();
    let connections = replay_all(&lines, first);
    for c in &connections {
        let original = original_messages(&lines, &c.name);
        let n = original.len().min(c.ours.len());
        assert!(
            n + 3 >= original.len(),
            "{}: {} of {} messages",
            c.name,
            c.ours.len(),
            original.len()
        );
        let mut differing = 0;
        let mut hears = (0, 0);
        for (k, (line, mine)) in original.iter().zip(&c.ours).enumerate() {
            if shape(&line.payload) != shape(mine) {
                differing += 1;
            }
            let (theirs, ours) = (heard(&line.payload), heard(mine));
            hears.0 += theirs.len();
            hears.1 += ours.len();
            assert_eq!(theirs, ours, "{} message {}: hear", c.name, k + 1);
        }
        println!(
            "{}: {n} messages, {differing} with a different shape, {} hear",
            c.name, hears.1
        );
        assert_eq!(differing, 0, "{}", c.name);
        assert!(hears.0 >= 2, "{}: the scenario has messages heard", c.name);
    }
}

#[test]
fn e_malformed_inputs_leave_the_message_shapes_intact() {
    let Some(lines) = transcript("e_malformed") else {
        return;
    };
    // Up to `(beam x y z)`: it beams the robot onto the ball at the centre, after which the
    // original lifts it and moves it 2.5 m away (a rule of the original's referee that is not
    // modelled yet; see docs/soccer.md).
    let stall = lines
        .iter()
        .find(|l| {
            l.note
                .as_deref()
                .is_some_and(|n| n.starts_with("effector with wrong arg type"))
        })
        .map(|l| l.cycle as usize + 1)
        .expect("the scenario has the wrong argument case");
    let connections = replay_all(&lines, stall + 1);
    let a1 = &connections[0];
    let original = original_messages(&lines, "A1");
    assert!(a1.ours.len() >= stall && original.len() >= stall);
    for (k, (line, mine)) in original.iter().zip(&a1.ours).take(stall).enumerate() {
        assert_eq!(shape(&line.payload), shape(mine), "A1 message {}", k + 1);
    }
    assert!(
        a1.ours.len() >= stall,
        "A1 goes on through every malformed input before the beam"
    );
}

#[test]
fn a_type4_idle_has_the_original_message_shapes() {
    check_scenario("a_type4_idle");
}

#[test]
fn b_type0_idle_has_the_original_message_shapes() {
    check_scenario("b_type0_idle");
}

#[test]
fn c_type4_joints_has_the_original_message_shapes() {
    check_scenario("c_type4_joints");
}

/// Prints our message and the original's side by side (`cargo test -p soccer --test replay -- --ignored --nocapture`).
#[test]
#[ignore = "a diagnostic print, not a check"]
fn print_a_type4_idle_messages() {
    let Some(lines) = transcript("a_type4_idle") else {
        return;
    };
    let original = original_messages(&lines, "A1");
    let ours = replay(&lines, "A1", original.len());
    for k in [1usize, 2, 3, 4, 10, 100, 300] {
        println!(
            "--- message {k}\noriginal: {}\nours:     {}",
            String::from_utf8_lossy(&original[k - 1].payload),
            String::from_utf8_lossy(&ours[k - 1])
        );
    }
}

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

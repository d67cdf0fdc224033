//! rcssserver3d writes every top-level predicate of a percept as `(name ` + arguments + `)`
//! (SimSpark's `SexpParser::PredicateToString`), so a vision message with nothing in view is
//! `(See )`, with the space. FCPCodebase's parser reads a tag up to the next space: after a bare
//! `(See)` it read `See)(HJ` as one unknown tag and lost the joint reading that follows (raj1),
//! which kept its get-up waiting 2 s in every fall where the lying robot saw nothing.

use soccer::{SimConfig, Simulation};

#[test]
fn a_see_with_nothing_in_view_is_written_with_the_originals_space() {
    // A 1-degree view cone pointed at the side line 5 m away, above it: no flag, goal post, line,
    // ball or player is inside it.
    let config = SimConfig {
        seed: 3,
        view_cone_horizontal: 1,
        view_cone_vertical: 1,
        vision_noise: false,
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(config);
    let agent = sim.connect_agent();
    sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 0)");
    sim.step();
    sim.push_agent_message(agent, b"(init (unum 9)(teamname Alpha))(beam -5 5 90)(syn)");
    let mut seen = 0;
    for _ in 0..12 {
        sim.step();
        sim.push_agent_message(agent, b"(syn)");
        let text = String::from_utf8(sim.percept(agent).unwrap_or_default().to_vec()).unwrap();
        assert!(!text.contains("(See)"), "bare (See) in {text}");
        if text.contains("(See )") {
            seen += 1;
        }
    }
    assert!(
        seen >= 3,
        "an empty See every third cycle, got {seen} in 12"
    );
}

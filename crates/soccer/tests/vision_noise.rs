//! The vision noise of rcssserver3d 0.7.3: its `RestrictedVisionPerceptor` constructor calls
//! `SetNoiseParams(0.0965, 0.1225, 0.1480, 0.005)`, whose parameters are
//! `(sigma_dist, sigma_phi, sigma_theta, cal_error_abs)`: the horizontal angle (theta) gets
//! Gaussian noise of 0.1480 degrees and the vertical angle (phi) 0.1225 degrees, not the other way
//! round. Measured on the original with a robot standing still (docs/dropin.md, "magmaRelease"):
//! standard deviations 0.151 (horizontal) and 0.119 degrees (vertical) over far landmarks.

use soccer::{SimConfig, Simulation};

/// Every `(NAME (pol D THETA PHI))` of a flag or goal post in a percept.
fn landmarks(text: &str) -> Vec<(String, [f64; 3])> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(" (pol ") {
        let name_start = rest[..i].rfind('(').map_or(0, |k| k + 1);
        let name = rest[name_start..i].to_string();
        let values = &rest[i + 6..];
        let end = values.find(')').unwrap_or(values.len());
        let v: Vec<f64> = values[..end]
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if (name.starts_with('F') || name.starts_with('G')) && v.len() == 3 {
            out.push((name, [v[0], v[1], v[2]]));
        }
        rest = &values[end..];
    }
    out
}

fn std_dev(v: &[f64]) -> f64 {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn horizontal_angles_get_the_larger_noise_as_in_the_original() {
    let config = SimConfig {
        seed: 7,
        beam_noise_xy: 0.0,
        beam_noise_angle: 0.0,
        ..SimConfig::default()
    };
    let mut sim = Simulation::new(config);
    let agent = sim.connect_agent();
    sim.push_agent_message(agent, b"(scene rsg/agent/nao/nao_hetero.rsg 4)");
    sim.step();
    // Looking at the right goal from (-3, 1): four landmarks 18-21 m away, in view all along.
    sim.push_agent_message(agent, b"(init (unum 9)(teamname Still))(beam -3 1 30)(syn)");
    let mut samples: std::collections::BTreeMap<String, (Vec<f64>, Vec<f64>)> = Default::default();
    for cycle in 0..2400 {
        sim.step();
        sim.push_agent_message(agent, b"(syn)");
        if cycle < 60 {
            continue; // the robot settles on its feet
        }
        let text = String::from_utf8(sim.percept(agent).unwrap_or_default().to_vec()).unwrap();
        for (name, [d, theta, phi]) in landmarks(&text) {
            if d > 10.0 {
                let e = samples.entry(name).or_default();
                e.0.push(theta);
                e.1.push(phi);
            }
        }
    }
    assert!(samples.len() >= 3, "far landmarks seen: {samples:?}");
    let (mut theta, mut phi, mut n) = (0.0, 0.0, 0);
    for (t, p) in samples.values() {
        assert!(t.len() > 600, "seen in most vision cycles: {}", t.len());
        theta += std_dev(t) * t.len() as f64;
        phi += std_dev(p) * p.len() as f64;
        n += t.len();
    }
    let (theta, phi) = (theta / n as f64, phi / n as f64);
    // About 3000 samples: each standard deviation is known to about 1.5%.
    assert!(
        (0.138..0.158).contains(&theta),
        "horizontal sigma {theta:.4} (the original's 0.1480)"
    );
    assert!(
        (0.113..0.132).contains(&phi),
        "vertical sigma {phi:.4} (the original's 0.1225)"
    );
}

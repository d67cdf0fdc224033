//! Fidelity against the original server's recordings, one test per scenario of the physics issue, with the
//! issue's tolerances (see `fidelity::scenarios`).
//!
//! The recordings live in `../shared/conformance/rcssserver3d-0.7.3/`, outside the project: without them each
//! test prints a skip line and passes, unless `CI=true`, where it fails.

use fidelity::scenarios::{Scenario, recordings_dir, run};

fn check(scenario: Scenario) {
    let Some(dir) = recordings_dir() else {
        return;
    };
    let report = run(scenario, &dir).unwrap_or_else(|e| panic!("{}: {e}", scenario.name()));
    for c in &report.checks {
        println!(
            "{} | {} | measured {:.4} | limit {} | {}",
            scenario.name(),
            c.what,
            c.measured,
            c.limit,
            if c.pass { "PASS" } else { "FAIL" }
        );
    }
    assert!(!report.checks.is_empty());
    let failed: Vec<_> = report.checks.iter().filter(|c| !c.pass).collect();
    assert!(
        failed.is_empty(),
        "{}: failed checks {failed:#?}",
        scenario.name()
    );
}

#[test]
fn a_type4_idle() {
    check(Scenario::IdleType4);
}

#[test]
fn b_type0_idle() {
    check(Scenario::IdleType0);
}

#[test]
fn c_type4_joints() {
    check(Scenario::JointsType4);
}

#[test]
fn a3_type1_joints_agent() {
    check(Scenario::JointsType1);
}

#[test]
fn a2_fall_type0_agent() {
    check(Scenario::FallType0);
}

#[test]
fn a1_ball_roll() {
    check(Scenario::BallRoll);
}

#[test]
fn a1_ball_drop() {
    check(Scenario::BallDrop);
}

#[test]
fn a4_kick3_seed42() {
    check(Scenario::Kick);
}

#[test]
fn d_two_teams_right_team_robot() {
    check(Scenario::IdleRightTeam);
}

/// The fast-motion knee chirp: within the slow scenarios' limits until the fall and within 3 degrees
/// through it.
#[test]
fn p1_type1_chirp_knees() {
    check(Scenario::ChirpKnees);
}

/// The hip and ankle pitch chirp: the same limits, through its fall.
#[test]
fn p2_type2_chirp_hips() {
    check(Scenario::ChirpHips);
}

/// The hip yaw-pitch chirp, which twists the robot on two foot corners: the same limits, through its
/// fall. It needs every joint row's CFM, the angular ones too (with those rows hard it parted at message
/// 137 by a contact decided by 0.06 mm: 1.45 deg in llj1, 22 deg/s in GYR).
#[test]
fn p3_type3_chirp_hipyaw() {
    check(Scenario::ChirpHipYaw);
}

/// The squat, whose first command comes in the step in which the robot falls asleep (and is lost, as in
/// the original): within every limit over all 300 messages.
#[test]
fn p5_type0_squat() {
    check(Scenario::Squat);
}

/// The toe and ankle-roll chirp, which stands on one foot for 40 messages and comes down on a heel at
/// message 171: within every limit over all 300 messages. It needs ODE's island wake (a body woken
/// through its island keeps its idle count, so the slow bodies are frozen again in the step after the
/// wake-up); with the count restarted the replay parted at message 25 and landed a step late at 171
/// (docs/fidelity-hiprec.md).
#[test]
fn p4_type4_chirp_toes() {
    check(Scenario::ChirpToes);
}

/// The landing after the beam below the printed digit, against the original instrumented to print 9
/// significant digits (docs/fidelity-hiprec.md, "Second pass"), with the original's placements: single
/// precision (`SoccerBase::MoveAndRotateAgent`) and the torso's drag kept over each placement (scene order).
/// P2 floats free in the step after `init` (message 3): its torso then turns at -9.800821e-4 deg/s about x,
/// and reads ACC z 1.2769699e-3 m/s2 in message 4 (the kept drag); a double-precision placement gives ~0 and
/// -1.2e-5, single precision without the kept drag -1.98e-4 deg/s. P3's landing yaw asymmetry (GYR z
/// -1.671710e-4 deg/s at message 4; 5e-14 in double precision) and its ACC z 29.4202614 m/s2 in message 3 (the
/// spawn's fall that `init` stops) come out as well.
fn original_placement_replay(name: &str, last: u32) -> Option<Vec<fidelity::harness::SimPercept>> {
    use fidelity::harness::{OriginalPlacement, Replay, ReplayOptions};
    use fidelity::transcript::Transcript;
    let dir = recordings_dir()?;
    let t = Transcript::read(&dir.join(format!("{name}.txt")), "A1").expect("transcript");
    let options = ReplayOptions {
        original_placement: Some(OriginalPlacement::seed42_first_left_agent()),
        ..ReplayOptions::default()
    };
    Some(
        Replay::new(&t, &options)
            .and_then(|mut r| r.run_until(last))
            .expect("replay"),
    )
}

#[test]
fn the_landing_follows_the_originals_placements_below_the_print() {
    let Some(p2) = original_placement_replay("P2_type2_chirp_hips", 7) else {
        return;
    };
    let at = |ours: &[fidelity::harness::SimPercept], k: u32| {
        ours.iter().find(|p| p.index == k).expect("message").clone()
    };
    let close = |what: &str, ours: f64, orig: f64, tol: f64| {
        assert!(
            (ours - orig).abs() <= tol,
            "{what}: ours {ours:e}, the original {orig:e}"
        );
    };
    close("P2 GYR x at 3", at(&p2, 3).gyr.x, -9.800_821e-4, 1e-9);
    close("P2 GYR y at 3", at(&p2, 3).gyr.y, -9.198_459e-6, 1e-10);
    close("P2 ACC z at 4", at(&p2, 4).acc.z, 1.276_969_9e-3, 1e-6);
    close("P2 GYR x at 7", at(&p2, 7).gyr.x, 1.932_743e-1, 1e-6);
    let Some(p3) = original_placement_replay("P3_type3_chirp_hipyaw", 4) else {
        return;
    };
    close(
        "P3 GYR z at 4",
        at(&p3, 4).gyr.z,
        -1.671_710e-4,
        0.05 * 1.671_710e-4,
    );
    close("P3 ACC z at 3", at(&p3, 3).acc.z, 29.420_261_4, 1e-4);
}

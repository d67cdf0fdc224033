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

/// P3's landing after the beam below the printed digit: the original, instrumented to print 9 significant
/// digits (docs/fidelity-hiprec.md, "Second pass"), turns its torso about z at -1.671710e-4 deg/s in message 4
/// and about x at 4.565241e-2 deg/s in message 7, and reads ACC z 29.4202614 m/s2 in message 3. The yaw comes
/// from the single-precision placement (a placement in double precision leaves the robot symmetric: yaw rate
/// 5e-14 deg/s, x rate off by 2e-4); the ACC from the spawn's fall that `init` stops.
#[test]
fn p3_landing_follows_the_originals_single_precision_placement() {
    use fidelity::harness::{OriginalPlacement, Replay, ReplayOptions};
    use fidelity::transcript::Transcript;
    let Some(dir) = recordings_dir() else {
        return;
    };
    let t = Transcript::read(&dir.join("P3_type3_chirp_hipyaw.txt"), "A1").expect("P3 transcript");
    let options = ReplayOptions {
        original_placement: Some(OriginalPlacement::seed42_first_left_agent()),
        ..ReplayOptions::default()
    };
    let ours = Replay::new(&t, &options)
        .and_then(|mut r| r.run_until(7))
        .expect("replay");
    let at = |k: u32| ours.iter().find(|p| p.index == k).expect("message");
    let yaw_rate = at(4).gyr.z;
    assert!(
        (yaw_rate - -1.671_710e-4).abs() < 0.05 * 1.671_710e-4,
        "GYR z at message 4: {yaw_rate:e} deg/s, the original -1.671710e-4"
    );
    let pitch_rate = at(7).gyr.x;
    assert!(
        (pitch_rate - 4.565_241e-2).abs() < 2e-6,
        "GYR x at message 7: {pitch_rate:e} deg/s, the original 4.565241e-2"
    );
    let acc = at(3).acc.z;
    assert!(
        (acc - 29.420_261_4).abs() < 1e-4,
        "ACC z at message 3: {acc}, the original 29.4202614"
    );
}

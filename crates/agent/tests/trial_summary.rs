//! The trial's summary rules on a synthetic monitor stream: one robot walks to the ball, touches
//! it, wobbles without falling, falls twice (once with a slow get-up through the hysteresis
//! band), commits a foul, its team scores, and it is beamed; every figure of the summary is
//! checked against what the stream was built to show.

use agent::trial::summary::Tracker;
use agent::trial::watch::{Side, Watcher};

/// The monitor step: a message every 0.04 s of game time.
const DT: f64 = 0.04;

/// What one synthetic message shows.
struct Shown {
    time: f64,
    /// Play mode number (0 BeforeKickOff, 3 PlayOn).
    mode: usize,
    score: [u32; 2],
    ball: [f64; 3],
    torso: [f64; 3],
    /// The torso's pitch (degrees).
    pitch: f64,
    foot: [f64; 3],
    /// A self-collision foul of left 9 in this message.
    foul: bool,
}

/// A full-state monitor message with the ball, and one robot (left 9) whose torso is at `torso`
/// pitched by `pitch` degrees, with its right foot at `foot`.
fn message(
    &Shown {
        time,
        mode,
        score,
        ball,
        torso,
        pitch,
        foot,
        foul,
    }: &Shown,
) -> Vec<u8> {
    let (s, c) = pitch.to_radians().sin_cos();
    let foul = if foul { "(foul 0 7 1 9)" } else { "" };
    format!(
        "((time {time:.2})(play_modes BeforeKickOff KickOff_Left KickOff_Right PlayOn)\
         (play_mode {mode})(team_left Alpha)(score_left {})(score_right {}){foul})(RSG 0 1)(\
         (nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 {} {} {} 1)\
           (nd StaticMesh (load models/soccerball.obj) (sSc 0.04 0.04 0.04)))\
         (nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1)\
           (nd TRF (SLT {c} 0 {} 0 0 1 0 0 {s} 0 {c} 0 {} {} {} 1)\
             (nd TRF (SLT -1 0 0 0 0 0 1 0 0 1 0 0 0 0 0 1)\
               (nd StaticMesh (load models/naobody4.obj) (sSc 0.1 0.1 0.1)\
                 (resetMaterials matNum9 matLeft naowhite))))\
           (nd TRF (SLT 1 0 0 0 0 1 0 0 0 0 1 0 {} {} {} 1)\
             (nd StaticMesh (load models/naorfoot.obj) (resetMaterials matLeft)))))",
        score[0],
        score[1],
        ball[0],
        ball[1],
        ball[2],
        -s,
        torso[0],
        torso[1],
        torso[2],
        foot[0],
        foot[1],
        foot[2]
    )
    .into_bytes()
}

#[test]
fn falls_goals_first_contact_distance_and_fouls_from_a_monitor_stream() {
    let mut watcher = Watcher::new();
    let mut tracker = Tracker::new();
    let mut feed = |m: Vec<u8>, wall: f64| {
        let frame = watcher.apply(&m).expect("the synthetic message applies");
        tracker.observe(&frame, wall);
        frame
    };
    let ball0 = [0.0, 0.0, 0.042];
    // Before kick-off: the clock stands at 0 and nothing counts, not even a lying robot.
    for _ in 0..30 {
        feed(
            message(&Shown {
                time: 0.0,
                mode: 0,
                score: [0, 0],
                ball: ball0,
                torso: [-1.0, 0.0, 0.35],
                pitch: 90.0,
                foot: [5.0; 3],
                foul: false,
            }),
            0.0,
        );
    }
    let mut ball = ball0;
    let mut x = -1.0;
    let mut score = [0, 0];
    for i in 0..=250 {
        let t = f64::from(i) * DT;
        // 0-2 s: walk 0.8 m to the ball; then stand there.
        if t < 2.0 - 1e-9 {
            x = -1.0 + 0.4 * t;
        } else if t <= 2.0 + 1e-9 {
            x = -0.2;
        }
        let foot = if (2.0..2.3).contains(&t) {
            [ball[0] - 0.08, ball[1], 0.03]
        } else {
            [x, -0.05, 0.03]
        };
        // From 2.12 s the ball rolls at 1.25 m/s.
        if t > 2.1 {
            ball[0] += 0.05;
        }
        let pitch = match t {
            t if (2.5..2.9).contains(&t) => 55.0, // wobbles in the band: no fall
            t if (3.0..5.0).contains(&t) => 80.0, // down
            t if (5.0..5.58).contains(&t) => 40.0, // getting up: still down (up_z 0.77)
            t if (7.0..8.0).contains(&t) => 95.0, // down again
            _ => 5.0,
        };
        // While down it slides 0.3 m: not walking.
        if (3.0..4.0).contains(&t) {
            x += 0.3 * DT;
        }
        // 9 s: beamed 3 m back.
        if (9.0 - 1e-9..9.0 + 1e-9).contains(&t) {
            x -= 3.0;
        }
        if t >= 6.0 - 1e-9 {
            score = [1, 0];
        }
        let foul = (4.0 - 1e-9..4.0 + 1e-9).contains(&t);
        feed(
            message(&Shown {
                time: t,
                mode: 3,
                score,
                ball,
                torso: [x, 0.0, 0.35],
                pitch,
                foot,
                foul,
            }),
            t * 0.5,
        );
    }
    let s = tracker.summary();
    assert!((s.game_seconds - 10.0).abs() < 1e-6, "{}", s.game_seconds);
    assert_eq!(s.cycles, 500);
    assert!(
        (s.cycles_per_second - 100.0).abs() < 1e-6,
        "{}",
        s.cycles_per_second
    );
    let contact = s.first_contact.as_ref().expect("a first contact");
    assert!((contact.time - 2.12).abs() < 1e-6, "{contact:?}");
    // One touch (the foot follows the ball for a few frames): the ball rolled on to the end.
    assert_eq!(s.touches.len(), 1, "{:?}", s.touches);
    assert!((s.touches[0].time - contact.time).abs() < 1e-9);
    assert!(
        (s.touches[0].travel - 198.0 * 0.05).abs() < 1e-6,
        "{:?}",
        s.touches
    );
    assert!((s.touches[0].top_speed - 0.05 / DT).abs() < 1e-6);
    assert_eq!(contact.robot.side, Side::Left);
    assert_eq!(contact.robot.unum, 9);
    assert_eq!(s.goals.len(), 1, "{:?}", s.goals);
    assert!((s.goals[0].time - 6.0).abs() < 1e-6);
    assert_eq!(s.goals[0].side, Side::Left);
    assert_eq!(s.goals[0].team, "Alpha");
    assert_eq!(s.score, [1, 0]);
    // The ball rolled 0.05 m a frame from 2.12 s to the end.
    let ball = s.ball.expect("the ball");
    assert!((ball[0] - 198.0 * 0.05).abs() < 1e-6, "{ball:?}");
    assert_eq!(s.fouls.len(), 1);
    assert_eq!(s.fouls[0].foul.kind, "SelfCollision");
    assert!((s.fouls[0].time - 4.0).abs() < 1e-6);
    assert_eq!(s.robots.len(), 1);
    let r = &s.robots[0];
    assert!(r.orientation_seen);
    assert_eq!(r.falls, 2, "{:?}", r.fall_list);
    assert!(
        (r.fall_list[0].start - 3.0).abs() < 1e-6,
        "{:?}",
        r.fall_list
    );
    assert_eq!(r.fall_list[0].end.map(|e| (e * 100.0).round()), Some(560.0));
    assert!((r.fall_list[1].start - 7.0).abs() < 1e-6);
    assert_eq!(r.fall_list[1].end.map(|e| (e * 100.0).round()), Some(800.0));
    assert!(
        (r.ground_seconds - 3.6).abs() < 1e-6,
        "{}",
        r.ground_seconds
    );
    // 0.8 m walked in steps of at least 0.1 m; the slide while down and the beam do not count.
    assert!(
        (0.7..=0.81).contains(&r.distance),
        "walked {:.3} m",
        r.distance
    );
}

#[test]
fn each_touch_measures_where_the_ball_went_until_the_next_touch_or_the_referee_moved_it() {
    let mut watcher = Watcher::new();
    let mut tracker = Tracker::new();
    let mut ball = [0.0, 0.0, 0.042];
    let mut foot = [-0.08, 0.0, 0.03];
    for i in 0..=60 {
        let t = f64::from(i) * DT;
        match i {
            // 11-20: the first kick, 0.1 m a frame; the foot stays behind (only frame 11 touches).
            11..=20 => ball[0] += 0.1,
            // 21-30: the ball slows to 0.05 m a frame, then rests at 1.5.
            21..=30 => ball[0] += 0.05,
            // 35: the foot comes to the resting ball; 36-40 a push of 0.02 m a frame.
            35 => foot = [1.42, 0.0, 0.03],
            36..=40 => ball[0] += 0.02,
            // 45: the referee puts the ball back at the centre; the foot is far from it.
            45 => {
                ball[0] = 0.0;
                foot = [5.0, 0.0, 0.03];
            }
            _ => {}
        }
        let frame = watcher
            .apply(&message(&Shown {
                time: t,
                mode: 3,
                score: [0, 0],
                ball,
                torso: [-5.0, 0.0, 0.35],
                pitch: 5.0,
                foot,
                foul: false,
            }))
            .expect("the synthetic message applies");
        tracker.observe(&frame, t);
    }
    let s = tracker.summary();
    assert_eq!(s.touches.len(), 2, "{:#?}", s.touches);
    let (kick, push) = (&s.touches[0], &s.touches[1]);
    assert!((kick.time - 11.0 * DT).abs() < 1e-9, "{kick:?}");
    assert_eq!(s.first_contact.as_ref().map(|c| c.time), Some(kick.time));
    assert_eq!(kick.from, [0.0, 0.0]);
    assert!(
        (kick.to[0] - 1.5).abs() < 1e-9 && (kick.travel - 1.5).abs() < 1e-9,
        "{kick:?}"
    );
    assert!((kick.top_speed - 0.1 / DT).abs() < 1e-9, "{kick:?}");
    assert!((push.time - 36.0 * DT).abs() < 1e-9, "{push:?}");
    assert!((push.from[0] - 1.5).abs() < 1e-9);
    // The referee's move of the ball is not part of the push.
    assert!(
        (push.to[0] - 1.6).abs() < 1e-9 && (push.travel - 0.1).abs() < 1e-9,
        "{push:?}"
    );
    assert!((push.top_speed - 0.02 / DT).abs() < 1e-9, "{push:?}");
}

#[test]
fn nothing_counts_before_kick_off_and_a_robot_down_at_kick_off_has_fallen_from_zero() {
    let mut watcher = Watcher::new();
    let mut tracker = Tracker::new();
    let ball = [0.0, 0.0, 0.042];
    for i in 0..20 {
        let m = message(&Shown {
            time: 0.0,
            mode: 0,
            score: [0, 0],
            ball,
            torso: [f64::from(i), 0.0, 0.35],
            pitch: 5.0,
            foot: [5.0; 3],
            foul: true,
        });
        tracker.observe(&watcher.apply(&m).unwrap(), 0.0);
    }
    assert!(!tracker.started());
    for i in 0..10 {
        let t = f64::from(i) * DT;
        let m = message(&Shown {
            time: t,
            mode: 3,
            score: [0, 0],
            ball,
            torso: [20.0, 0.0, 0.1],
            pitch: 90.0,
            foot: [5.0; 3],
            foul: false,
        });
        tracker.observe(&watcher.apply(&m).unwrap(), t);
    }
    let s = tracker.summary();
    assert!(
        s.fouls.is_empty(),
        "the foul before kick-off is not counted"
    );
    assert!(s.first_contact.is_none());
    let r = &s.robots[0];
    assert_eq!(r.falls, 1);
    assert_eq!(r.fall_list[0].start, 0.0);
    assert_eq!(r.fall_list[0].end, None);
    assert!(
        (r.ground_seconds - 0.36).abs() < 1e-6,
        "{}",
        r.ground_seconds
    );
    assert_eq!(r.distance, 0.0, "the walk before kick-off is not counted");
}

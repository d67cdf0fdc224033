//! The student's observation: only what the agent perceives (its own message, what it was told
//! about the task and the ball placement), never the server's true state, so the same policy runs
//! against any server. [`LAYOUT`] is the vector, in order; docs/kick.md has it as a table.

use trainer::Task;

use super::percept::{FOOT_SENSORS, KickPercept, LEG_JOINTS};
use crate::percept::Polar;

/// One block of the observation vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Block {
    /// What it holds.
    pub name: &'static str,
    /// How many numbers.
    pub len: usize,
    /// Units and scaling.
    pub unit: &'static str,
}

const fn b(name: &'static str, len: usize, unit: &'static str) -> Block {
    Block { name, len, unit }
}

/// The observation vector, block by block.
pub const LAYOUT: [Block; 12] = [
    b("leg joint angles llj1..llj7, rlj1..rlj7", LEG_JOINTS, "rad"),
    b(
        "leg joint rates (difference of the last two angles)",
        LEG_JOINTS,
        "rad/s / 10",
    ),
    b("gyroscope x, y, z (torso frame)", 3, "rad/s"),
    b("accelerometer x, y, z (torso frame)", 3, "g (9.81 m/s^2)"),
    b(
        "foot sensors lf, rf, lf1, rf1: force x, y, z and centre x, y (0 without contact)",
        5 * FOOT_SENSORS,
        "N / 50; m * 10",
    ),
    b(
        "up vector (torso frame; from the resting accelerometer at the start, then the gyroscope)",
        3,
        "unit vector",
    ),
    b(
        "ball position (robot frame at the start: x forward, y left; the placement, then vision)",
        2,
        "m",
    ),
    b(
        "ball seen: exp(-cycles since the ball was last seen / 25), 0 if not seen this episode",
        1,
        "1",
    ),
    b("desired distance", 1, "m / 10"),
    b("desired direction: cos, sin", 2, "1"),
    b(
        "robot position relative to the ball (task rel_x, rel_y)",
        2,
        "m * 5",
    ),
    b(
        "time in the kick: cycles since the kick began / kick cycles",
        1,
        "1",
    ),
];

/// Length of the observation vector.
pub const OBS_SIZE: usize = {
    let mut n = 0;
    let mut k = 0;
    while k < LAYOUT.len() {
        n += LAYOUT[k].len;
        k += 1;
    }
    n
};

/// One cycle (s).
const DT: f64 = 0.02;

/// What the agent knows, kept from message to message within an episode.
#[derive(Clone, Debug, Default)]
pub struct Observer {
    angles: [f32; LEG_JOINTS],
    rates: [f32; LEG_JOINTS],
    stand: [f32; LEG_JOINTS],
    gyr: [f32; 3],
    acc: [f32; 3],
    feet: [[f32; 5]; FOOT_SENSORS],
    up: [f64; 3],
    ball: [f64; 2],
    ball_age: Option<u32>,
}

impl Observer {
    /// Starts an episode from the first message, with the ball where the trainer placed it
    /// (robot frame). The robot stands at rest: its leg angles are the posture the stand
    /// controller holds, and the accelerometer gives the up vector.
    pub fn start(&mut self, p: &KickPercept, ball: [f64; 2]) {
        self.read(p);
        self.rates = [0.0; LEG_JOINTS];
        self.stand = self.angles;
        let a = p.acc.map(f64::from);
        let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        self.up = if norm > 1.0 {
            a.map(|x| x / norm)
        } else {
            [0.0, 0.0, 1.0]
        };
        self.ball = ball;
        self.ball_age = None;
        self.see_ball(p);
    }

    /// Takes in the next message.
    pub fn update(&mut self, p: &KickPercept) {
        let before = self.angles;
        self.read(p);
        for ((rate, now), was) in self.rates.iter_mut().zip(self.angles).zip(before) {
            *rate = ((f64::from(now) - f64::from(was)) / DT) as f32;
        }
        // The world's up vector as the rotating torso sees it: du/dt = -w x u.
        let w = p.gyr.map(|x| f64::from(x).to_radians());
        let u = self.up;
        let cross = [
            w[1] * u[2] - w[2] * u[1],
            w[2] * u[0] - w[0] * u[2],
            w[0] * u[1] - w[1] * u[0],
        ];
        let mut next = [0.0; 3];
        for k in 0..3 {
            next[k] = u[k] - cross[k] * DT;
        }
        let norm = (next[0] * next[0] + next[1] * next[1] + next[2] * next[2]).sqrt();
        if norm > 1e-9 {
            self.up = next.map(|x| x / norm);
        }
        self.ball_age = self.ball_age.map(|a| a.saturating_add(1));
        self.see_ball(p);
    }

    fn read(&mut self, p: &KickPercept) {
        for (angle, deg) in self.angles.iter_mut().zip(p.legs) {
            *angle = deg.to_radians();
        }
        self.gyr = p.gyr;
        self.acc = p.acc;
        for (slot, foot) in self.feet.iter_mut().zip(&p.feet) {
            *slot = match foot {
                Some(f) => [f.force[0], f.force[1], f.force[2], f.centre[0], f.centre[1]],
                None => [0.0; 5],
            };
        }
    }

    /// The ball, if this message saw it: from the camera into the robot frame with the head's
    /// yaw (hj1, positive left) and pitch (hj2, taken as positive up); the camera sits above
    /// the torso centre, so only the horizontal part counts, and the torso's tilt is neglected
    /// (it stands).
    fn see_ball(&mut self, p: &KickPercept) {
        if let Some(pol) = p.ball {
            self.ball = ball_in_robot_frame(pol, p.head);
            self.ball_age = Some(0);
        }
    }

    /// The robot's up vector as the agent estimates it (torso frame).
    pub fn up(&self) -> [f64; 3] {
        self.up
    }

    /// Whether the robot has fallen: its up vector's z below `up_z`.
    pub fn fallen(&self, up_z: f64) -> bool {
        self.up[2] < up_z
    }

    /// Leg joint angles (rad).
    pub fn leg_angles(&self) -> &[f32; LEG_JOINTS] {
        &self.angles
    }

    /// The standing posture of this episode (rad).
    pub fn stand_pose(&self) -> &[f32; LEG_JOINTS] {
        &self.stand
    }

    /// The ball as the agent knows it (robot frame, m).
    pub fn ball(&self) -> [f64; 2] {
        self.ball
    }

    /// Writes the observation ([`LAYOUT`]) into `out` (length [`OBS_SIZE`]).
    pub fn write(&self, task: &Task, cycle: u32, kick_cycles: u32, out: &mut [f32]) {
        let mut w = Writer { out, at: 0 };
        w.put_all(self.angles.iter().copied());
        w.put_all(self.rates.iter().map(|r| r / 10.0));
        w.put_all(self.gyr.iter().map(|g| g.to_radians()));
        w.put_all(self.acc.iter().map(|a| a / 9.81));
        for foot in &self.feet {
            w.put_all([
                foot[0] / 50.0,
                foot[1] / 50.0,
                foot[2] / 50.0,
                foot[3] * 10.0,
                foot[4] * 10.0,
            ]);
        }
        w.put_all(self.up.iter().map(|u| *u as f32));
        w.put_all(self.ball.iter().map(|b| *b as f32));
        w.put(
            self.ball_age
                .map_or(0.0, |a| (-f64::from(a) / 25.0).exp() as f32),
        );
        w.put((task.distance / 10.0) as f32);
        let (s, c) = task.direction_deg.to_radians().sin_cos();
        w.put_all([c as f32, s as f32]);
        w.put_all([(task.rel_x * 5.0) as f32, (task.rel_y * 5.0) as f32]);
        w.put((f64::from(cycle) / f64::from(kick_cycles.max(1))) as f32);
        debug_assert_eq!(w.at, OBS_SIZE);
    }
}

/// A seen ball in the robot frame (x forward, y left, m), projected on the ground plane.
pub fn ball_in_robot_frame(pol: Polar, head_deg: [f32; 2]) -> [f64; 2] {
    let [fwd, left, up] = pol.to_cartesian().map(f64::from);
    let (sp, cp) = f64::from(head_deg[1]).to_radians().sin_cos();
    let fwd = fwd * cp - up * sp;
    let (sy, cy) = f64::from(head_deg[0]).to_radians().sin_cos();
    [fwd * cy - left * sy, fwd * sy + left * cy]
}

struct Writer<'a> {
    out: &'a mut [f32],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, x: f32) {
        if let Some(slot) = self.out.get_mut(self.at) {
            *slot = if x.is_finite() { x } else { 0.0 };
        }
        self.at += 1;
    }

    fn put_all(&mut self, xs: impl IntoIterator<Item = f32>) {
        for x in xs {
            self.put(x);
        }
    }
}

/// Joint speeds (rad/s) that drive the legs back to the standing posture: `gain * error`,
/// clamped to `max_speed`.
pub fn stand_velocities(
    angles: &[f32; LEG_JOINTS],
    stand: &[f32; LEG_JOINTS],
    gain: f64,
    max_speed: f64,
) -> [f32; LEG_JOINTS] {
    let mut v = [0.0; LEG_JOINTS];
    for ((v, a), s) in v.iter_mut().zip(angles).zip(stand) {
        *v = (gain * f64::from(s - a)).clamp(-max_speed, max_speed) as f32;
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kick::percept::FootReading;

    fn task() -> Task {
        Task {
            cell: 3,
            distance: 5.0,
            direction_deg: 90.0,
            rel_x: -0.18,
            rel_y: 0.05,
        }
    }

    #[test]
    fn the_layout_adds_up_and_each_block_lands_where_the_table_says() {
        assert_eq!(OBS_SIZE, 66);
        let mut p = KickPercept::default();
        p.legs[0] = 90.0;
        p.legs[13] = -45.0;
        p.acc = [0.0, 0.0, 9.81];
        p.gyr = [180.0, 0.0, 0.0];
        p.feet[1] = Some(FootReading {
            centre: [0.01, -0.02, 0.0],
            force: [0.0, 5.0, 25.0],
        });
        let mut o = Observer::default();
        o.start(&p, [0.18, -0.05]);
        let mut out = vec![f32::NAN; OBS_SIZE];
        o.write(&task(), 9, 18, &mut out);
        let offset = |block: usize| LAYOUT[..block].iter().map(|b| b.len).sum::<usize>();
        assert!((out[0] - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert!((out[13] + std::f32::consts::FRAC_PI_4).abs() < 1e-6);
        assert_eq!(out[offset(1)], 0.0, "no rate at the start");
        assert!((out[offset(2)] - std::f32::consts::PI).abs() < 1e-5);
        assert!((out[offset(3) + 2] - 1.0).abs() < 1e-6);
        let rf = offset(4) + 5;
        for (got, want) in out[rf..rf + 5].iter().zip([0.0, 0.1, 0.5, 0.1, -0.2]) {
            assert!((got - want).abs() < 1e-6, "{:?}", &out[rf..rf + 5]);
        }
        assert_eq!(&out[offset(5)..offset(5) + 3], &[0.0, 0.0, 1.0]);
        assert_eq!(&out[offset(6)..offset(6) + 2], &[0.18, -0.05]);
        assert_eq!(out[offset(7)], 0.0, "the ball was not seen");
        assert_eq!(out[offset(8)], 0.5);
        assert!(out[offset(9)].abs() < 1e-6 && (out[offset(9) + 1] - 1.0).abs() < 1e-6);
        assert!((out[offset(10)] + 0.9).abs() < 1e-6 && (out[offset(10) + 1] - 0.25).abs() < 1e-6);
        assert_eq!(out[offset(11)], 0.5);
        assert!(out.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn rates_up_vector_and_the_seen_ball_follow_the_messages() {
        let mut p = KickPercept {
            acc: [0.0, 0.0, 9.81],
            ..KickPercept::default()
        };
        let mut o = Observer::default();
        o.start(&p, [0.2, 0.0]);
        // 1 degree in one cycle: 0.8727 rad/s.
        p.legs[3] = 1.0;
        // Rolling about the torso's x axis at 90 deg/s for 50 cycles: a quarter turn.
        p.gyr = [90.0, 0.0, 0.0];
        o.update(&p);
        let mut out = vec![0.0; OBS_SIZE];
        o.write(&task(), 1, 18, &mut out);
        assert!((out[LEG_JOINTS + 3] - 0.08727).abs() < 1e-4);
        for _ in 1..50 {
            o.update(&p);
        }
        let up = o.up();
        assert!(up[2].abs() < 0.02 && (up[1] - 1.0).abs() < 0.02, "{up:?}");
        assert!(o.fallen(0.5));
        // A ball seen 2 m straight ahead at eye level, head turned 90 degrees left: 2 m left.
        p.ball = Some(Polar {
            distance: 2.0,
            horizontal: 0.0,
            vertical: 0.0,
        });
        p.head = [90.0, 0.0];
        o.update(&p);
        let ball = o.ball();
        assert!(ball[0].abs() < 1e-6 && (ball[1] - 2.0).abs() < 1e-6);
        o.write(&task(), 1, 18, &mut out);
        assert_eq!(out[57..60], [ball[0] as f32, ball[1] as f32, 1.0]);
    }

    #[test]
    fn the_stand_controller_pulls_back_and_saturates() {
        let mut angles = [0.0; LEG_JOINTS];
        angles[2] = 0.1;
        angles[5] = -2.0;
        let v = stand_velocities(&angles, &[0.0; LEG_JOINTS], 8.0, 6.14);
        assert!((v[2] + 0.8).abs() < 1e-6);
        assert!((v[5] - 6.14).abs() < 1e-6);
        assert_eq!(v[0], 0.0);
    }
}

//! A small world model: what the agent knows after each percept (joint angles by name, inertial
//! sensors, feet, game state, where the ball and the robot are).

use std::collections::BTreeMap;

use crate::localise::{CameraPose, camera_pose};
use crate::percept::{FootForce, Percept, Polar};

/// The agent's belief, updated percept by percept.
#[derive(Clone, Debug, Default)]
pub struct WorldModel {
    /// Percepts seen so far.
    pub percepts: u64,
    /// Simulation time of the last percept.
    pub time: f32,
    /// Game time.
    pub game_time: f32,
    /// Play mode name.
    pub play_mode: String,
    /// Own uniform number, once the server told it.
    pub unum: Option<i32>,
    /// Own side (`left` / `right`), once the server told it.
    pub side: Option<String>,
    /// Goals (left, right).
    pub score: (i32, i32),
    /// Gyroscope, deg/s.
    pub gyr: [f32; 3],
    /// Accelerometer, m/s^2.
    pub acc: [f32; 3],
    /// Joint angles in degrees, by perceptor name.
    pub joints: BTreeMap<String, f32>,
    /// Feet in contact in the last percept.
    pub feet: Vec<FootForce>,
    /// The ball as last seen (camera frame) and the time it was seen.
    pub ball_seen: Option<(f32, Polar)>,
    /// The camera pose from the last vision with enough landmarks.
    pub camera: Option<(f32, CameraPose)>,
    /// The ball's field position from the last vision that saw it with a known camera pose.
    pub ball_field: Option<(f32, [f32; 3])>,
}

impl WorldModel {
    /// An empty model.
    pub fn new() -> Self {
        Self::default()
    }

    /// Takes in one percept.
    pub fn update(&mut self, p: &Percept) {
        self.percepts += 1;
        if let Some(t) = p.time {
            self.time = t;
        }
        if let Some(gs) = &p.game {
            self.game_time = gs.game_time;
            if self.play_mode != gs.play_mode {
                self.play_mode.clone_from(&gs.play_mode);
            }
            self.score = (gs.score_left, gs.score_right);
            if let Some(unum) = gs.unum {
                self.unum = Some(unum);
            }
            if let Some(team) = &gs.team {
                self.side = Some(team.clone());
            }
        }
        if let Some(gyr) = p.gyr {
            self.gyr = gyr;
        }
        if let Some(acc) = p.acc {
            self.acc = acc;
        }
        for joint in &p.joints {
            match self.joints.get_mut(&joint.name) {
                Some(angle) => *angle = joint.degrees,
                None => {
                    self.joints.insert(joint.name.clone(), joint.degrees);
                }
            }
        }
        self.feet.clone_from(&p.feet);
        if let Some(see) = &p.see {
            let ball = see.ball();
            if let Some(ball) = ball {
                self.ball_seen = Some((self.time, ball));
            }
            if let Some(pose) = camera_pose(see) {
                if let Some(ball) = ball {
                    self.ball_field = Some((self.time, pose.to_field(ball)));
                }
                self.camera = Some((self.time, pose));
            }
        }
    }

    /// A joint's angle in degrees.
    pub fn joint(&self, name: &str) -> Option<f32> {
        self.joints.get(name).copied()
    }

    /// True when the accelerometer says the torso is far from upright (gravity not along its z).
    pub fn has_fallen(&self) -> bool {
        let [x, y, z] = self.acc;
        let g = (x * x + y * y + z * z).sqrt();
        g > 5.0 && z < 0.5 * g
    }

    /// Total vertical force on the feet, newtons.
    pub fn foot_load(&self) -> f32 {
        self.feet.iter().map(|f| f.force[2]).sum()
    }
}

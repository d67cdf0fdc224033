//! `(See ...)`: the restricted vision of the NAO's head camera, with the 2020 noise model.
//!
//! Vectors from the head to each object are turned into the head frame, a fixed per-agent
//! calibration error is added, and an object is seen when its horizontal angle (0 straight ahead,
//! counter-clockwise positive) and vertical angle are both within +-60 degrees. Then distance
//! (sigma 0.0965 % of the distance), horizontal (0.1480 degrees) and vertical (0.1225 degrees)
//! Gaussian noise is added. No occlusion; own body parts can be seen. Lines are clipped to the view.

use super::{PerceptSink, WorldView};
use crate::agent::Body;
use crate::ids::AgentId;
use physics::{Iso3, Vec3};
use protocol::Side;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Half the default view cone of 120 degrees, horizontally and vertically (degrees).
pub const HALF_VIEW_ANGLE: f64 = 60.0;
/// Objects this close to the head are not reported (the own head among them).
pub const MIN_DISTANCE: f64 = 0.1;

/// The noise of the vision perceptor (`SetNoiseParams` defaults). The original's constructor calls
/// `SetNoiseParams(0.0965, 0.1225, 0.1480, 0.005)` and that function's parameters are
/// `(sigma_dist, sigma_phi, sigma_theta, cal_error_abs)`: 0.1225 degrees is the vertical angle's
/// sigma and 0.1480 the horizontal one's (measured on rcssserver3d 0.7.3: 0.151 and 0.119).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VisionNoise {
    /// Distance noise: sigma as a percentage of the distance.
    pub distance_percent: f64,
    /// Horizontal angle noise sigma (degrees).
    pub theta_deg: f64,
    /// Vertical angle noise sigma (degrees).
    pub phi_deg: f64,
    /// Calibration error per axis: U(-e, e) m, drawn once per agent.
    pub calibration: f64,
}

impl Default for VisionNoise {
    fn default() -> Self {
        VisionNoise {
            distance_percent: 0.0965,
            theta_deg: 0.1480,
            phi_deg: 0.1225,
            calibration: 0.005,
        }
    }
}

impl VisionNoise {
    /// Draws an agent's fixed calibration error.
    pub fn draw_calibration(&self, rng: &mut ChaCha8Rng) -> Vec3 {
        let e = self.calibration;
        Vec3::new(
            rng.random_range(-e..=e),
            rng.random_range(-e..=e),
            rng.random_range(-e..=e),
        )
    }
}

/// A player as others see it.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerView {
    /// The agent.
    pub agent: AgentId,
    /// Its team name.
    pub team: String,
    /// Its uniform number.
    pub unum: u32,
    /// The parts others see (`head`, `rlowerarm`, ...) and their world positions.
    pub parts: Vec<(&'static str, Vec3)>,
}

/// Distance, horizontal and vertical angle (degrees) of a head-frame vector.
fn polar(v: Vec3) -> [f64; 3] {
    let distance = v.norm();
    let mut theta = v.y.atan2(v.x).to_degrees() - 90.0;
    if theta <= -180.0 {
        theta += 360.0;
    }
    let phi = v.z.atan2(v.x.hypot(v.y)).to_degrees();
    [distance, theta, phi]
}

/// What the camera does with one head-frame vector: `None` if it is not seen.
struct Camera<'r> {
    head_inverse: Iso3,
    /// Half the horizontal and vertical view cones (degrees), as the original halves them:
    /// an integer shift.
    half_view: [f64; 2],
    calibration: Vec3,
    noise: Option<(Normal<f64>, Normal<f64>, Normal<f64>)>,
    rng: &'r mut ChaCha8Rng,
}

impl Camera<'_> {
    fn local(&self, world_point: Vec3) -> Vec3 {
        self.head_inverse
            .transform_point(&world_point.into())
            .coords
            + self.calibration
    }

    /// Whether the exact polar test can only say "not seen": a few multiplications instead of
    /// two `atan2` (most objects of a crowded field are outside the cone). The bounds lie a
    /// little outside the view (61 degrees, 0.0995 m), so every object they reject the exact
    /// test rejects too, and what is seen is exactly what it was without them.
    fn certainly_unseen(local: Vec3) -> bool {
        // Horizontal: seen only in front (y > 0) and within 60 degrees of straight ahead, where
        // |x| <= y tan(60) = 1.732 y.
        let (x2, y, z2) = (local.x * local.x, local.y, local.z * local.z);
        let horizontal2 = x2 + y * y;
        y <= 0.0
            || x2 > 3.3 * y * y
            || z2 > 3.3 * horizontal2
            || horizontal2 + z2 < (0.995 * MIN_DISTANCE).powi(2)
    }

    fn visible([distance, theta, phi]: [f64; 3], [half_h, half_v]: [f64; 2]) -> bool {
        distance > MIN_DISTANCE && theta.abs() <= half_h && phi.abs() <= half_v
    }

    fn measure(&mut self, local: Vec3) -> [f64; 3] {
        let exact = polar(local);
        self.add_noise(exact)
    }

    /// What [`Camera::measure`] draws from the random stream, without the measurement (for a sink
    /// that does not keep it): the noise does not depend on the value it is added to.
    fn skip_measure(&mut self) {
        self.add_noise([0.0; 3]);
    }

    fn add_noise(&mut self, [mut d, mut theta, mut phi]: [f64; 3]) -> [f64; 3] {
        if let Some((nd, nt, np)) = &self.noise {
            d += nd.sample(self.rng) * d / 100.0;
            theta += nt.sample(self.rng);
            phi += np.sample(self.rng);
        }
        [d, theta, phi]
    }

    /// The point as seen, or `None`.
    fn observe(&mut self, world_point: Vec3) -> Option<[f64; 3]> {
        let local = self.local(world_point);
        // The quick cull knows only the default cones.
        if self.half_view == [HALF_VIEW_ANGLE; 2] && Self::certainly_unseen(local) {
            return None;
        }
        let exact = polar(local);
        Self::visible(exact, self.half_view).then(|| self.add_noise(exact))
    }
}

/// The normals of the four planes of the view frustum in the head frame (inside: n·p <= 0),
/// for half cones below 90 degrees; wider cones are no convex frustum and clip nothing (with the
/// full vision of `setViewCones 360 360` every line is seen whole).
fn frustum_planes([half_h, half_v]: [f64; 2]) -> Option<[Vec3; 4]> {
    if half_h >= 90.0 || half_v >= 90.0 {
        return None;
    }
    let (sh, ch) = half_h.to_radians().sin_cos();
    let (sv, cv) = half_v.to_radians().sin_cos();
    Some([
        Vec3::new(ch, -sh, 0.0),
        Vec3::new(-ch, -sh, 0.0),
        Vec3::new(0.0, -sv, cv),
        Vec3::new(0.0, -sv, -cv),
    ])
}

/// Clips the segment a-b to the frustum of these planes ([`frustum_planes`]); `None` if nothing
/// of it is inside.
fn clip(mut a: Vec3, mut b: Vec3, planes: Option<&[Vec3; 4]>) -> Option<(Vec3, Vec3)> {
    for n in planes.into_iter().flatten() {
        let (da, db) = (n.dot(&a), n.dot(&b));
        match (da <= 0.0, db <= 0.0) {
            (true, true) => {}
            (false, false) => return None,
            (true, false) => b = a + (b - a) * (da / (da - db)),
            (false, true) => a = a + (b - a) * (da / (da - db)),
        }
    }
    Some((a, b))
}

/// A measurement as the wire prints it.
fn pol([d, theta, phi]: [f64; 3]) -> [f32; 3] {
    [d as f32, theta as f32, phi as f32]
}

/// A world vector as the team sees it: the right team's field is turned half round (the
/// original's `FlipView`).
fn team_frame(v: Vec3, side: Option<Side>) -> Vec3 {
    match side {
        Some(Side::Right) => Vec3::new(-v.x, -v.y, v.z),
        _ => v,
    }
}

/// The optional absolute readings that open `See` (`setSenseMyPos`, `setSenseMyOrien`,
/// `setSenseBallPos`), in the original's order: `(mypos X Y Z)` the head's position,
/// `(myorien DEG)` the heading of the head's forward axis, `(ballpos X Y Z)`, each in the
/// team's frame.
fn write_absolute(
    out: &mut impl PerceptSink,
    view: &WorldView<'_>,
    head: &Iso3,
    side: Option<Side>,
) {
    let config = view.config;
    if config.sense_my_pos {
        let p = team_frame(head.translation.vector, side);
        out.see_absolute("mypos", &[p.x as f32, p.y as f32, p.z as f32]);
    }
    if config.sense_my_orien {
        // The head looks along its local +y axis.
        let forward = team_frame(head.rotation * Vec3::y(), side);
        let degrees = forward.y.atan2(forward.x).to_degrees();
        out.see_absolute("myorien", &[degrees as f32]);
    }
    if config.sense_ball_pos {
        let b = team_frame(view.ball, side);
        out.see_absolute("ballpos", &[b.x as f32, b.y as f32, b.z as f32]);
    }
}

/// Writes the `See` predicate of the agent `me` (on `side`) with body `body`, seen from the
/// camera on part `camera` (index into the robot model's bodies; the head on the NAO).
pub fn write(
    out: &mut impl PerceptSink,
    view: &WorldView<'_>,
    me: AgentId,
    side: Option<Side>,
    body: &Body,
    camera: usize,
    rng: &mut ChaCha8Rng,
) {
    let robot = &body.robot;
    let noise = VisionNoise::default();
    let head_pose = view.world.body_pose(robot.bodies()[camera]);
    let half = |cone: u32| f64::from(cone >> 1);
    let half_view = [
        half(view.config.view_cone_horizontal),
        half(view.config.view_cone_vertical),
    ];
    let mut camera = Camera {
        head_inverse: head_pose.inverse(),
        half_view,
        calibration: if view.config.vision_noise {
            body.calibration
        } else {
            Vec3::zeros()
        },
        noise: view.config.vision_noise.then(|| {
            (
                Normal::new(0.0, noise.distance_percent).expect("finite sigma"),
                Normal::new(0.0, noise.theta_deg).expect("finite sigma"),
                Normal::new(0.0, noise.phi_deg).expect("finite sigma"),
            )
        }),
        rng,
    };
    let _ = me; // own parts are seen like any other player's
    out.vision_begin();
    write_absolute(out, view, &head_pose, side);
    for landmark in &view.marks.landmarks {
        if let Some(seen) = camera.observe(landmark.position) {
            out.see_landmark(landmark.name, pol(seen));
        }
    }
    if let Some(seen) = camera.observe(view.ball) {
        out.see_ball(pol(seen));
    }
    for player in view.players {
        // The player's header goes out with its first seen part (a player with none is left out).
        let mut any_seen = false;
        for (name, position) in &player.parts {
            let Some(seen) = camera.observe(*position) else {
                continue;
            };
            if !std::mem::replace(&mut any_seen, true) {
                out.see_player(&player.team, player.unum);
            }
            out.see_part(name, pol(seen));
        }
        if any_seen {
            out.see_player_end();
        }
    }
    let keep_lines = out.keeps_lines();
    let planes = frustum_planes(half_view);
    for line in &view.marks.lines {
        let (a, b) = (camera.local(line.begin), camera.local(line.end));
        if let Some((a, b)) = clip(a, b, planes.as_ref()) {
            if keep_lines {
                let (pa, pb) = (camera.measure(a), camera.measure(b));
                out.see_line(pol(pa), pol(pb));
            } else {
                camera.skip_measure();
                camera.skip_measure();
            }
        }
    }
    out.vision_end();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polar_angles_follow_the_head_frame() {
        let [d, theta, phi] = polar(Vec3::new(0.0, 2.0, 0.0));
        assert!((d - 2.0).abs() < 1e-12 && theta.abs() < 1e-12 && phi.abs() < 1e-12);
        let [_, theta, _] = polar(Vec3::new(-1.0, 1.0, 0.0));
        assert!((theta - 45.0).abs() < 1e-9, "left is positive");
        let [_, theta, _] = polar(Vec3::new(0.0, -1.0, 0.0));
        assert!((theta - 180.0).abs() < 1e-9);
        let [_, _, phi] = polar(Vec3::new(0.0, 1.0, -1.0));
        assert!((phi + 45.0).abs() < 1e-9);
    }

    #[test]
    fn the_quick_cull_rejects_only_what_the_exact_test_rejects() {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut culled = 0;
        for k in 0..200_000 {
            // Points everywhere, and points close to the cone's edges and the minimum distance.
            let p = if k % 2 == 0 {
                Vec3::new(
                    rng.random_range(-30.0..30.0),
                    rng.random_range(-30.0..30.0),
                    rng.random_range(-3.0..3.0),
                )
            } else {
                let theta = (90.0 + rng.random_range(-61.0..61.0_f64)).to_radians();
                let phi = rng.random_range(-61.0..61.0_f64).to_radians();
                let d = rng.random_range(0.09..0.2);
                Vec3::new(
                    d * phi.cos() * theta.cos(),
                    d * phi.cos() * theta.sin(),
                    d * phi.sin(),
                )
            };
            if Camera::certainly_unseen(p) {
                culled += 1;
                assert!(
                    !Camera::visible(polar(p), [HALF_VIEW_ANGLE; 2]),
                    "culled a visible point {p:?}"
                );
            }
        }
        assert!(culled > 60_000, "the cull rejects too little: {culled}");
    }

    #[test]
    fn lines_are_clipped_to_the_view() {
        // A line across the view from far left to far right, 5 m ahead.
        let cones = frustum_planes([HALF_VIEW_ANGLE; 2]);
        let cones = cones.as_ref();
        let (a, b) = clip(
            Vec3::new(-100.0, 5.0, -0.5),
            Vec3::new(100.0, 5.0, -0.5),
            cones,
        )
        .unwrap();
        let [_, ta, _] = polar(a);
        let [_, tb, _] = polar(b);
        assert!(
            (ta - 60.0).abs() < 1e-6 && (tb + 60.0).abs() < 1e-6,
            "{ta} {tb}"
        );
        assert!(clip(Vec3::new(-1.0, -5.0, 0.0), Vec3::new(1.0, -5.0, 0.0), cones).is_none());
        // Full vision clips nothing, even behind the head.
        let behind = (Vec3::new(-1.0, -5.0, 0.0), Vec3::new(1.0, -5.0, 0.0));
        let full = frustum_planes([180.0; 2]);
        assert_eq!(clip(behind.0, behind.1, full.as_ref()), Some(behind));
    }
}

//! The minimum of the soccer field a replay needs: the ground plane and the ball, with the original's values
//! (`soccer.rsg`, `ball.rsg`, `naosoccersim.rb`).

use physics::{
    BodyDesc, BodyId, GeomDesc, GeomId, Iso3, MassProps, Shape, SurfaceParams, Vec3, World,
};

/// Ball radius (m), `Soccer.BallRadius`.
pub const BALL_RADIUS: f64 = 0.042;
/// Ball mass (kg), `Soccer.BallMass`.
pub const BALL_MASS: f64 = 0.026;
/// Ball linear drag (N·s/m).
pub const BALL_LINEAR_DRAG: f64 = 0.01;
/// Ball angular drag (N·m·s/rad).
pub const BALL_ANGULAR_DRAG: f64 = 0.00005;

/// Adds the ground: the plane z = 0 with the field's contact surface.
pub fn add_ground(world: &mut World) -> GeomId {
    let mut ground = GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    ground.surface = SurfaceParams::rcss_ground();
    world.add_geom(ground)
}

/// A ball in the world.
#[derive(Debug, Clone, Copy)]
pub struct Ball {
    /// Its body.
    pub body: BodyId,
    /// Its collider.
    pub geom: GeomId,
}

impl Ball {
    /// Adds the ball with its centre at `position`, at rest.
    pub fn add(world: &mut World, position: Vec3) -> Ball {
        let mut desc = BodyDesc::new(
            Iso3::translation(position.x, position.y, position.z),
            MassProps::sphere(BALL_MASS, BALL_RADIUS),
        );
        desc.linear_drag = BALL_LINEAR_DRAG;
        desc.angular_drag = BALL_ANGULAR_DRAG;
        let body = world.add_body(desc);
        let mut geom = GeomDesc::attached(
            body,
            Shape::Sphere {
                radius: BALL_RADIUS,
            },
        );
        geom.surface = SurfaceParams::rcss_ball();
        let geom = world.add_geom(geom);
        Ball { body, geom }
    }

    /// Puts the ball at `position` with linear velocity `velocity` and no spin (the trainer's `ball` command).
    pub fn place(&self, world: &mut World, position: Vec3, velocity: Vec3) {
        world.set_body_pose(
            self.body,
            Iso3::translation(position.x, position.y, position.z),
        );
        world.set_body_velocity(self.body, velocity, Vec3::zeros());
    }

    /// The ball centre.
    pub fn position(&self, world: &World) -> Vec3 {
        world.body_pose(self.body).translation.vector
    }

    /// The ball's linear velocity.
    pub fn velocity(&self, world: &World) -> Vec3 {
        world.body_linvel(self.body)
    }
}

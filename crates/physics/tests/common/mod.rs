//! Shared scene builders of the physics tests.
#![allow(dead_code)]

use physics::{
    BodyDesc, BodyId, GeomDesc, GeomId, MassProps, Shape, SurfaceParams, Vec3, World, WorldParams,
    na,
};

/// rcssserver3d's ball radius and mass (naosoccersim.rb).
pub const BALL_RADIUS: f64 = 0.042;
/// Ball mass (kg).
pub const BALL_MASS: f64 = 0.026;

/// World parameters with auto-disable off, so that every step is solved.
pub fn awake_params() -> WorldParams {
    WorldParams {
        auto_disable: None,
        ..WorldParams::default()
    }
}

/// The field plane z = 0 with rcssserver3d's ground surface.
pub fn add_ground(world: &mut World) -> GeomId {
    let mut g = GeomDesc::static_geom(Shape::Plane {
        normal: Vec3::z(),
        d: 0.0,
    });
    g.surface = SurfaceParams::rcss_ground();
    world.add_geom(g)
}

/// rcssserver3d's ball at `pos` with its drag and surface.
pub fn add_ball(world: &mut World, pos: Vec3) -> (BodyId, GeomId) {
    let mut desc = BodyDesc::new(
        na::Isometry3::translation(pos.x, pos.y, pos.z),
        MassProps::sphere(BALL_MASS, BALL_RADIUS),
    );
    desc.linear_drag = 0.01;
    desc.angular_drag = 0.00005;
    let body = world.add_body(desc);
    let mut g = GeomDesc::attached(
        body,
        Shape::Sphere {
            radius: BALL_RADIUS,
        },
    );
    g.surface = SurfaceParams::rcss_ball();
    (body, world.add_geom(g))
}

pub mod nao_like;

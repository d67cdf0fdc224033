//! `(HJ (n NAME) (ax DEG))`: a hinge angle in degrees.

use nao::Robot;
use physics::World;

use super::PerceptSink;

/// Writes the angle of joint `index`.
pub fn write(out: &mut impl PerceptSink, world: &World, robot: &Robot, index: usize) {
    let name = &robot.model().joints()[index].perceptor;
    let angle = robot.joint_angle_deg(world, index);
    out.joint(index, name, angle as f32);
}

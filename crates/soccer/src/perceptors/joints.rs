//! `(HJ (n NAME) (ax DEG))`: a hinge angle in degrees.

use nao::Robot;
use physics::World;
use sexp::Writer;

/// Writes the angle of joint `index`.
pub fn write(out: &mut Writer, world: &World, robot: &Robot, index: usize) {
    let name = &robot.model().joints()[index].perceptor;
    let angle = robot.joint_angle_deg(world, index);
    out.open("HJ").child("n").atom(name).close();
    out.child("ax").fixed2(angle as f32).close().close();
}

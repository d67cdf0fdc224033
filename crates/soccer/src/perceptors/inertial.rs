//! `(GYR (n torso) (rt X Y Z))` in deg/s and `(ACC (n torso) (a X Y Z))` in m/s², torso frame.

use nao::Robot;
use physics::World;
use sexp::Writer;

/// Writes the gyroscope and the accelerometer.
pub fn write(out: &mut Writer, world: &World, robot: &Robot) {
    let rate = robot.gyro_deg(world);
    out.open("GYR").child("n").atom("torso").close().child("rt");
    out.fixed2(rate.x as f32)
        .fixed2(rate.y as f32)
        .fixed2(rate.z as f32);
    out.close().close();
    let acc = robot.accelerometer();
    out.open("ACC").child("n").atom("torso").close().child("a");
    out.fixed2(acc.x as f32)
        .fixed2(acc.y as f32)
        .fixed2(acc.z as f32);
    out.close().close();
}

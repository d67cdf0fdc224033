//! `(GYR (n NAME) (rt X Y Z))` in deg/s and `(ACC (n NAME) (a X Y Z))` in m/s², each in the frame
//! of the body it sits on (the torso on the NAO).

use nao::Robot;
use physics::World;

use super::PerceptSink;

/// Writes a gyroscope named `name` on body `body` (index into the robot model's bodies).
pub fn write_gyro(
    out: &mut impl PerceptSink,
    world: &World,
    robot: &Robot,
    name: &'static str,
    body: usize,
) {
    let rate = robot.gyro_deg_of(world, body);
    out.gyro(name, [rate.x as f32, rate.y as f32, rate.z as f32]);
}

/// Writes the robot's accelerometer of rank `rank` (among the model's accelerometers), named
/// `name`; nothing if the robot has no such accelerometer.
pub fn write_accelerometer(
    out: &mut impl PerceptSink,
    robot: &Robot,
    name: &'static str,
    rank: usize,
) {
    let Some(acc) = robot.accelerometer_reading(rank) else {
        return;
    };
    out.accelerometer(name, [acc.x as f32, acc.y as f32, acc.z as f32]);
}

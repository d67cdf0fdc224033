//! `(FRP (n rf) (c X Y Z) (f FX FY FZ))`: only in cycles when that foot or toe touches something.

use nao::Robot;

use super::PerceptSink;

/// Writes force sensor `index` if it has a reading.
pub fn write(out: &mut impl PerceptSink, robot: &Robot, index: usize) {
    let Some(value) = robot.frp(index) else {
        return;
    };
    let name = &robot.model().frps()[index].name;
    let (c, f) = (value.centre, value.force);
    out.foot(
        index,
        name,
        [c.x as f32, c.y as f32, c.z as f32],
        [f.x as f32, f.y as f32, f.z as f32],
    );
}

//! `(FRP (n rf) (c X Y Z) (f FX FY FZ))`: only in cycles when that foot or toe touches something.

use nao::Robot;
use sexp::Writer;

/// Writes force sensor `index` if it has a reading.
pub fn write(out: &mut Writer, robot: &Robot, index: usize) {
    let Some(value) = robot.frp(index) else {
        return;
    };
    let name = &robot.model().frps()[index].name;
    out.open("FRP").child("n").atom(name).close().child("c");
    out.fixed2(value.centre.x as f32)
        .fixed2(value.centre.y as f32)
        .fixed2(value.centre.z as f32)
        .close();
    out.child("f");
    out.fixed2(value.force.x as f32)
        .fixed2(value.force.y as f32)
        .fixed2(value.force.z as f32)
        .close()
        .close();
}

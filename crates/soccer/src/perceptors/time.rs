//! `(time (now T))`: the simulation time after the step.

use sexp::Writer;

/// Writes the time predicate.
pub fn write(out: &mut Writer, now: f64) {
    out.open("time")
        .child("now")
        .fixed2(now as f32)
        .close()
        .close();
}

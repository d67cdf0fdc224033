//! `(time (now T))`: the simulation time after the step.

use super::PerceptSink;

/// Writes the time predicate.
pub fn write(out: &mut impl PerceptSink, now: f64) {
    out.time(now as f32);
}

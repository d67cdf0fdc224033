//! Mass and inertia of uniform-density shapes with a given total mass (ODE's `dMassSet*Total`).

use crate::{Mat3, Vec3};
use std::f64::consts::PI;

/// Mass and inertia tensor about the centre of mass, in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProps {
    /// Total mass in kg.
    pub mass: f64,
    /// Inertia tensor about the centre of mass, body frame (kg m^2).
    pub inertia: Mat3,
}

impl MassProps {
    /// A uniform box of `total_mass` with the given half extents (like `dMassSetBoxTotal` with full lengths).
    pub fn cuboid(total_mass: f64, half_extents: Vec3) -> MassProps {
        let l = half_extents * 2.0;
        let k = total_mass / 12.0;
        MassProps {
            mass: total_mass,
            inertia: Mat3::from_diagonal(&Vec3::new(
                k * (l.y * l.y + l.z * l.z),
                k * (l.x * l.x + l.z * l.z),
                k * (l.x * l.x + l.y * l.y),
            )),
        }
    }

    /// Same as [`MassProps::cuboid`]; named after the contract (`MassProps::box`).
    pub fn r#box(total_mass: f64, half_extents: Vec3) -> MassProps {
        Self::cuboid(total_mass, half_extents)
    }

    /// A uniform solid sphere (`dMassSetSphereTotal`): I = 2/5 m r^2.
    pub fn sphere(total_mass: f64, radius: f64) -> MassProps {
        let i = 0.4 * total_mass * radius * radius;
        MassProps {
            mass: total_mass,
            inertia: Mat3::from_diagonal_element(i),
        }
    }

    /// A uniform capsule along the local z axis with cylinder half length `half_length` (the caps come on
    /// top), with ODE's `dMassSetCapsuleTotal` formula (cylinder plus the two caps treated as one sphere
    /// shifted along the axis).
    pub fn capsule(total_mass: f64, radius: f64, half_length: f64) -> MassProps {
        let length = 2.0 * half_length;
        let r2 = radius * radius;
        // Masses for unit density, rescaled to the total afterwards.
        let m_cyl = PI * r2 * length;
        let m_caps = 4.0 / 3.0 * PI * r2 * radius;
        let ia = m_cyl * (0.25 * r2 + length * length / 12.0)
            + m_caps * (0.4 * r2 + 0.375 * radius * length + 0.25 * length * length);
        let ib = (m_cyl * 0.5 + m_caps * 0.4) * r2;
        let scale = total_mass / (m_cyl + m_caps);
        MassProps {
            mass: total_mass,
            inertia: Mat3::from_diagonal(&Vec3::new(ia * scale, ia * scale, ib * scale)),
        }
    }

    /// A uniform solid cylinder along the local z axis (`dMassSetCylinderTotal`).
    pub fn cylinder(total_mass: f64, radius: f64, half_length: f64) -> MassProps {
        let length = 2.0 * half_length;
        let r2 = radius * radius;
        let ia = total_mass * (0.25 * r2 + length * length / 12.0);
        let ib = 0.5 * total_mass * r2;
        MassProps {
            mass: total_mass,
            inertia: Mat3::from_diagonal(&Vec3::new(ia, ia, ib)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_inertia_matches_formula() {
        let m = MassProps::cuboid(12.0, Vec3::new(0.5, 1.0, 1.5));
        assert!((m.inertia[(0, 0)] - (4.0 + 9.0)).abs() < 1e-12);
        assert!((m.inertia[(1, 1)] - (1.0 + 9.0)).abs() < 1e-12);
        assert!((m.inertia[(2, 2)] - (1.0 + 4.0)).abs() < 1e-12);
    }

    #[test]
    fn capsule_without_cylinder_is_a_sphere() {
        let c = MassProps::capsule(2.0, 0.1, 0.0);
        let s = MassProps::sphere(2.0, 0.1);
        assert!((c.inertia - s.inertia).norm() < 1e-12);
    }
}

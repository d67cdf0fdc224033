//! The original's agent placement in single precision.
//!
//! rcssserver3d moves a robot (`init`, `beam`, the trainer's agent move) with
//! `SoccerBase::MoveAndRotateAgent` (`rcssserver3d/plugin/soccer/soccerbase/soccerbase.cpp`), which does
//! all of its arithmetic in `float`: it reads every body's position and rotation through SimSpark's
//! `RigidBody::GetPosition` / `GetRotation` (ODE's doubles cast to `salt::Vector3f` / `salt::Matrix`),
//! builds `mat = RotationZ(gDegToRad(angle)) * transpose(torso rotation)`, and sets each body to
//! `pos + mat.Rotate(childPos - torsoPos)` with rotation `mat * childR`, all in `float`
//! (`salt/matrix.h`: the products are summed left to right, column-major storage). ODE then takes the
//! rotation matrix as given (`dBodySetRotation`: the quaternion of the matrix, normalised).
//!
//! So after a placement the bodies sit on the `float` grid of their world coordinates (2.4e-7 m at
//! |x| in [2, 4), 9.5e-7 m in [8, 16)): the joints' anchors no longer coincide exactly, and the first
//! steps pull them together (the joints' error reduction). This module reproduces that arithmetic (the
//! formulas, not the code); [`crate::Robot::move_and_rotate_single`] applies it.

use physics::{Iso3, Mat3, Quat, Vec3};

/// A 3x3 single-precision matrix, `m[row][col]`.
pub type Mat3f = [[f32; 3]; 3];

/// A rotation matrix as SimSpark reads it from ODE: each element cast to `float`.
pub fn mat_to_f32(r: &Mat3) -> Mat3f {
    let mut m = [[0.0f32; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = r[(i, j)] as f32;
        }
    }
    m
}

/// A vector cast to `float` element by element.
pub fn vec_to_f32(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// `salt::Matrix::RotationZ(gDegToRad(angle_deg))`: the angle converted in double and cast to `float`, its
/// cosine and sine computed in double and cast to `float` (`gCos`, `gSin`).
pub fn rotation_z_deg(angle_deg: f32) -> Mat3f {
    let rad = (f64::from(angle_deg) * (std::f64::consts::PI / 180.0)) as f32;
    let (s, c) = (f64::from(rad).sin() as f32, f64::from(rad).cos() as f32);
    [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
}

/// The transpose (the inverse of a rotation).
pub fn transpose(a: &Mat3f) -> Mat3f {
    let mut t = [[0.0f32; 3]; 3];
    for (i, row) in a.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            t[j][i] = *x;
        }
    }
    t
}

/// `a * b` in `float`, each element summed over k = 0, 1, 2 left to right (the fourth, homogeneous
/// term of salt's 4x4 product adds an exact zero).
pub fn mul(a: &Mat3f, b: &Mat3f) -> Mat3f {
    let mut r = [[0.0f32; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

/// `a.Rotate(v)` in `float`: row i is `v.x * a[i][0] + v.y * a[i][1] + v.z * a[i][2]`, left to right.
pub fn rotate(a: &Mat3f, v: [f32; 3]) -> [f32; 3] {
    let mut r = [0.0f32; 3];
    for (i, x) in r.iter_mut().enumerate() {
        *x = v[0] * a[i][0] + v[1] * a[i][1] + v[2] * a[i][2];
    }
    r
}

/// The unit quaternion ODE derives from a (nearly orthonormal) rotation matrix given in `float`
/// (`dBodySetRotation`: the matrix's quaternion in double, normalised).
pub fn quat_of(m: &Mat3f) -> Quat {
    let r = Mat3::from_fn(|i, j| f64::from(m[i][j]));
    let tr = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    // The usual branch on the largest of the trace and the diagonal, for accuracy.
    let (w, x, y, z) = if tr >= 0.0 {
        let s = (tr + 1.0).sqrt();
        let k = 0.5 / s;
        (
            0.5 * s,
            (r[(2, 1)] - r[(1, 2)]) * k,
            (r[(0, 2)] - r[(2, 0)]) * k,
            (r[(1, 0)] - r[(0, 1)]) * k,
        )
    } else if r[(0, 0)] >= r[(1, 1)] && r[(0, 0)] >= r[(2, 2)] {
        let s = (r[(0, 0)] - r[(1, 1)] - r[(2, 2)] + 1.0).sqrt();
        let k = 0.5 / s;
        (
            (r[(2, 1)] - r[(1, 2)]) * k,
            0.5 * s,
            (r[(0, 1)] + r[(1, 0)]) * k,
            (r[(2, 0)] + r[(0, 2)]) * k,
        )
    } else if r[(1, 1)] >= r[(2, 2)] {
        let s = (r[(1, 1)] - r[(0, 0)] - r[(2, 2)] + 1.0).sqrt();
        let k = 0.5 / s;
        (
            (r[(0, 2)] - r[(2, 0)]) * k,
            (r[(0, 1)] + r[(1, 0)]) * k,
            0.5 * s,
            (r[(1, 2)] + r[(2, 1)]) * k,
        )
    } else {
        let s = (r[(2, 2)] - r[(0, 0)] - r[(1, 1)] + 1.0).sqrt();
        let k = 0.5 / s;
        (
            (r[(1, 0)] - r[(0, 1)]) * k,
            (r[(2, 0)] + r[(0, 2)]) * k,
            (r[(1, 2)] + r[(2, 1)]) * k,
            0.5 * s,
        )
    };
    Quat::from_quaternion(physics::na::Quaternion::new(w, x, y, z))
}

/// The new poses of bodies at `poses` when the one at `poses[agent]` (the torso) is moved to
/// `position` and turned to the world yaw `angle_deg` (degrees), as `MoveAndRotateAgent` computes them.
pub fn move_and_rotate(
    poses: &[Iso3],
    agent: usize,
    position: [f32; 3],
    angle_deg: f32,
) -> Vec<Iso3> {
    let Some(torso) = poses.get(agent) else {
        return poses.to_vec();
    };
    let agent_pos = vec_to_f32(&torso.translation.vector);
    let body_r = mat_to_f32(torso.rotation.to_rotation_matrix().matrix());
    let mat = mul(&rotation_z_deg(angle_deg), &transpose(&body_r));
    poses
        .iter()
        .map(|pose| {
            let p = vec_to_f32(&pose.translation.vector);
            let child_r = mul(
                &mat,
                &mat_to_f32(pose.rotation.to_rotation_matrix().matrix()),
            );
            let rel = rotate(
                &mat,
                [
                    p[0] - agent_pos[0],
                    p[1] - agent_pos[1],
                    p[2] - agent_pos[2],
                ],
            );
            let new = [
                position[0] + rel[0],
                position[1] + rel[1],
                position[2] + rel[2],
            ];
            Iso3::from_parts(
                Vec3::new(f64::from(new[0]), f64::from(new[1]), f64::from(new[2])).into(),
                quat_of(&child_r),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The numbers the original set at `init` (the torso turned by -90 degrees to (-14.2, 9.2, 0.4)), read
    /// from its `dBodySetPosition` / `dBodySetRotation` calls (docs/fidelity-hiprec.md, "Second pass").
    #[test]
    fn init_placement_gives_the_originals_single_precision_numbers() {
        let rz = rotation_z_deg(-90.0);
        assert_eq!(f64::from(rz[0][0]), -4.371_138_828_673_793e-8);
        let q = quat_of(&rz);
        assert_eq!(q.w, 0.707_106_765_732_237_5);
        assert_eq!(q.k, -0.707_106_796_640_857_2);
        // A robot of two bodies at rest, facing +y, its torso at (0, -1, 1.5) and a leg 0.3 m lower.
        let torso = Iso3::translation(0.0, -1.0, 1.5);
        let leg = Iso3::translation(0.072_954_1, -1.01, 1.2);
        let moved = move_and_rotate(&[torso, leg], 0, [-14.2, 9.2, 0.4], -90.0);
        let p = moved[0].translation.vector;
        assert_eq!(
            (p.x, p.y, p.z),
            (
                -14.199_999_809_265_137,
                9.199_999_809_265_137,
                0.400_000_005_960_464_5
            )
        );
        // The leg on the float grid at |x| 14.2 (9.5e-7 m): rounded, not at the exact offset.
        let l = moved[1].translation.vector;
        assert_eq!(f64::from(l.x as f32), l.x);
        assert_eq!(f64::from(l.y as f32), l.y);
        let exact = (Iso3::from_parts(
            p.into(),
            Quat::from_axis_angle(&Vec3::z_axis(), -std::f64::consts::FRAC_PI_2),
        ) * torso.inverse()
            * leg)
            .translation
            .vector;
        assert!(
            (l - exact).norm() > 1e-8 && (l - exact).norm() < 2e-6,
            "{}",
            (l - exact).norm()
        );
    }
}

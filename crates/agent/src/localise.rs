//! Self-localisation from the vision perceptor: the camera's pose in field coordinates from the
//! seen flags and goal posts (a least-squares rigid fit, Kabsch), so seen objects can be placed on
//! the field.

use nalgebra::{Matrix3, Point3, Vector3};

use crate::percept::{Polar, Vision};

/// The field positions of the landmarks of the standard field (rcssserver3d 0.7.3: 30 x 20 m,
/// goal posts' top at 0.8 m and 1.05 m off the centre line).
pub fn landmark(name: &str) -> Option<[f32; 3]> {
    Some(match name {
        "F1L" => [-15.0, 10.0, 0.0],
        "F2L" => [-15.0, -10.0, 0.0],
        "F1R" => [15.0, 10.0, 0.0],
        "F2R" => [15.0, -10.0, 0.0],
        "G1L" => [-15.0, 1.05, 0.8],
        "G2L" => [-15.0, -1.05, 0.8],
        "G1R" => [15.0, 1.05, 0.8],
        "G2R" => [15.0, -1.05, 0.8],
        _ => return None,
    })
}

/// Where the camera is and how it is turned, in field coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// Camera frame to field frame.
    pub rotation: Matrix3<f32>,
    /// The camera's position on the field.
    pub position: Vector3<f32>,
    /// Root-mean-square fit error over the landmarks used, metres.
    pub residual: f32,
}

impl CameraPose {
    /// The field position of something seen at `pol`.
    pub fn to_field(&self, pol: Polar) -> [f32; 3] {
        let p = self.rotation * Vector3::from(pol.to_cartesian()) + self.position;
        [p.x, p.y, p.z]
    }
}

/// Largest fit error accepted (vision noise is centimetres; a wrong fit is metres).
const MAX_RESIDUAL: f32 = 0.5;

/// The camera pose from at least three seen landmarks, or `None` (too few, or a bad fit).
pub fn camera_pose(vision: &Vision) -> Option<CameraPose> {
    let mut seen = Vec::with_capacity(8);
    let mut field = Vec::with_capacity(8);
    for object in &vision.objects {
        if let Some(position) = landmark(&object.name) {
            seen.push(Point3::from(object.pol.to_cartesian()));
            field.push(Point3::from(position));
        }
    }
    if seen.len() < 3 {
        return None;
    }
    let n = seen.len() as f32;
    let seen_centre = seen.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let field_centre = field.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    let mut h = Matrix3::zeros();
    for (s, f) in seen.iter().zip(&field) {
        h += (s.coords - seen_centre) * (f.coords - field_centre).transpose();
    }
    let svd = h.svd(true, true);
    let (u, v_t) = (svd.u?, svd.v_t?);
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let rotation = v * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose();
    let position = field_centre - rotation * seen_centre;
    let residual = (seen
        .iter()
        .zip(&field)
        .map(|(s, f)| (rotation * s.coords + position - f.coords).norm_squared())
        .sum::<f32>()
        / n)
        .sqrt();
    (residual.is_finite() && residual < MAX_RESIDUAL).then_some(CameraPose {
        rotation,
        position,
        residual,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::percept::SeenObject;

    /// What a camera at `at`, turned by `yaw` degrees, sees of a field point.
    fn observe(at: [f32; 3], yaw_deg: f32, point: [f32; 3]) -> Polar {
        let (s, c) = yaw_deg.to_radians().sin_cos();
        let d = [point[0] - at[0], point[1] - at[1], point[2] - at[2]];
        let local = [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]];
        let horizontal = local[1].atan2(local[0]).to_degrees();
        let flat = (local[0] * local[0] + local[1] * local[1]).sqrt();
        let distance = (flat * flat + local[2] * local[2]).sqrt();
        Polar {
            distance,
            horizontal,
            vertical: local[2].atan2(flat).to_degrees(),
        }
    }

    #[test]
    fn recovers_the_camera_and_places_the_ball() {
        let at = [-0.2, 0.1, 0.45];
        let yaw = 10.0;
        let mut vision = Vision::default();
        for name in ["F1R", "F2R", "G1R", "G2R"] {
            vision.objects.push(SeenObject {
                name: name.into(),
                pol: observe(at, yaw, landmark(name).unwrap()),
            });
        }
        let pose = camera_pose(&vision).expect("four landmarks give a pose");
        assert!((pose.position - Vector3::from(at)).norm() < 1e-3);
        let ball = pose.to_field(observe(at, yaw, [0.0, -0.05, 0.042]));
        assert!((ball[0] - 0.0).abs() < 1e-3 && (ball[1] + 0.05).abs() < 1e-3);
        vision.objects.truncate(2);
        assert!(camera_pose(&vision).is_none());
    }
}

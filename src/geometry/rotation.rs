//! Rotations: axis-angle exponential map and its derivative.

use super::Vec3;
use nalgebra::Matrix3;

/// Skew-symmetric cross-product matrix `[v]×`, so that `[v]× w = v × w`.
pub fn skew(v: &Vec3) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation matrix of the axis-angle vector `r` (radians; Rodrigues' formula).
pub fn exp_so3(r: &Vec3) -> Matrix3<f64> {
    let theta2 = r.norm_squared();
    let k = skew(r);
    let (a, b) = if theta2 < 1e-12 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        let theta = theta2.sqrt();
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    Matrix3::identity() + k * a + k * k * b
}

/// Left Jacobian of SO(3) at `r`: for a small change `dr`,
/// `exp(r + dr) ≈ exp([J_l(r) dr]×) exp(r)`, so `d(exp(r) y)/dr = -[exp(r) y]× J_l(r)`.
pub fn left_jacobian_so3(r: &Vec3) -> Matrix3<f64> {
    let theta2 = r.norm_squared();
    let k = skew(r);
    let (a, b) = if theta2 < 1e-10 {
        (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
    } else {
        let theta = theta2.sqrt();
        (
            (1.0 - theta.cos()) / theta2,
            (theta - theta.sin()) / (theta2 * theta),
        )
    };
    Matrix3::identity() + k * a + k * k * b
}

/// Rotation by `angle` radians about the unit `axis`.
pub fn axis_angle(axis: &Vec3, angle: f64) -> Matrix3<f64> {
    exp_so3(&(axis * angle))
}

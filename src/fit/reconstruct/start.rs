//! Where each frame's fit starts: the person's height and side from the segmented points,
//! and a pose standing on the floor facing the sensor or away from it.

use super::*;

/// Root-joint height above the floor of the model's mean in its rest posture (mm).
fn root_height(model: &SScape) -> f64 {
    let mean = model.posed(&[], &model.zero_pose());
    let low = mean.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    model.joints(&[])[model.skeleton.root].z - low
}

/// Crown height above the soles of the model's mean in its rest posture (mm).
fn crown_height(model: &SScape) -> f64 {
    let mean = model.posed(&[], &model.zero_pose());
    let (lo, hi) = mean
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.z), b.max(p.z))
        });
    hi - lo
}

/// The starting pose for a frame: from its landmarks when at least 4 are given (see
/// [`pose_from_landmarks`]), else model up along the frame's up, facing the sensor (front)
/// or away from it (back), root above the floor under the centroid (without a floor, above
/// the lowest points; with the feet beyond the frame's edge, below the highest by the mean's
/// stature), 100 mm behind the visible surface.
pub fn initial_pose_with(
    model: &SScape,
    s: &Segmented,
    side: Side,
    landmarks: &[(u32, Vec3)],
) -> Result<Pose> {
    if landmarks.len() >= 4 {
        pose_from_landmarks(model, landmarks)
    } else {
        Ok(initial_pose(model, s, side))
    }
}

/// Whether a pose turns the model (which faces -y in its own frame) towards the sensor at
/// the origin of the frame `s`: its facing direction against the direction to the points'
/// centroid, across the vertical.
pub fn faces_sensor(pose: &Pose, s: &Segmented) -> bool {
    let n = s.points.len().max(1) as f64;
    let c = s.points.iter().fold(Vec3::zeros(), |a, p| a + p) / n;
    let u = s.up.normalize();
    let facing = Rotation3::from_scaled_axis(pose.rotation) * Vec3::new(0.0, -1.0, 0.0);
    let (f, v) = (facing - u * u.dot(&facing), c - u * u.dot(&c));
    f.dot(&v) < 0.0
}

/// The starting pose of a frame without landmarks (see [`initial_pose_with`]).
pub fn initial_pose(model: &SScape, s: &Segmented, side: Side) -> Pose {
    let n = s.points.len().max(1) as f64;
    let c = s.points.iter().fold(Vec3::zeros(), |a, p| a + p) / n;
    let u = s.up.normalize();
    let horiz = c - u * u.dot(&c);
    let vdir = if horiz.norm() > 1e-6 {
        horiz.normalize()
    } else {
        Vec3::new(0.0, 0.0, 1.0)
    };
    let face = if side == Side::Front { -vdir } else { vdir };
    let ex = (-face).cross(&u);
    let r = Matrix3::from_columns(&[ex, -face, u]);
    let rot = Rotation3::from_matrix(&r).scaled_axis();
    let heights: Vec<f64> = s.points.iter().map(|p| u.dot(p)).collect();
    let floor_level = match s.floor {
        Some((fu, d)) if fu.dot(&u) > 0.99 => d,
        // Feet beyond the frame's edge, the head in view: the crown places the body.
        _ if s.unseen == (true, false) => {
            let down: Vec<f64> = heights.iter().map(|h| -h).collect();
            -lowest_cluster(&down, 20, 30.0) - crown_height(model)
        }
        _ => lowest_cluster(&heights, 20, 30.0),
    };
    let target = c + u * (floor_level + root_height(model) - u.dot(&c)) + vdir * 100.0;
    let j0 = model.joints(&[])[model.skeleton.root];
    let mut p = model.zero_pose();
    p.rotation = rot;
    p.translation = target - j0;
    p
}

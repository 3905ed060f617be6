//! Landmarks on the data, shared by the depth fit and the laser-scan fit: which of them the
//! model knows, and the rigid starting pose they give.

use crate::error::Result;
use crate::geometry::Vec3;
use crate::model::{Pose, SScape};
use crate::sensor::lnd::Landmarks;
use nalgebra::Rotation3;

/// The model's landmarks among `lms` with a position: `(model vertex, position mm)`, in
/// vertex order, so that a fit does not depend on the order the landmarks come in (the
/// sums over them round differently). Names the model does not know are skipped.
pub fn landmark_pairs(model: &SScape, lms: &Landmarks) -> Vec<(u32, Vec3)> {
    let mut pairs: Vec<(u32, Vec3)> = lms
        .iter()
        .filter_map(|(n, p)| Some((model.landmark(n)?, (*p)?)))
        .collect();
    pairs.sort_by(|(v, p), (w, q)| {
        v.cmp(w)
            .then(p.x.total_cmp(&q.x))
            .then(p.y.total_cmp(&q.y))
            .then(p.z.total_cmp(&q.z))
    });
    pairs
}

/// The rigid pose (rotation about the root joint, translation; rest angles) that best
/// aligns the mean shape's landmark vertices with `pairs` (>= 3; least squares).
pub fn pose_from_landmarks(model: &SScape, pairs: &[(u32, Vec3)]) -> Result<Pose> {
    let mean = model.posed(&[], &model.zero_pose());
    let src: Vec<Vec3> = pairs.iter().map(|(v, _)| mean[*v as usize]).collect();
    let dst: Vec<Vec3> = pairs.iter().map(|(_, p)| *p).collect();
    // Rigid (the shape absorbs size): x -> R x + T.
    let sim = crate::geometry::align::absolute_orientation(&src, &dst, None, false)?;
    let j0 = model.joints(&[])[model.skeleton.root];
    let mut pose = model.zero_pose();
    pose.rotation = Rotation3::from_matrix(&sim.rotation).scaled_axis();
    pose.translation = sim.translation - j0 + sim.rotation * j0;
    Ok(pose)
}

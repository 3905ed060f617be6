//! Normals and smoothing of a frame's points over their nearest neighbours.

use super::*;

/// Normals of a point cloud from its 16 nearest neighbours, oriented towards the origin.
pub fn estimate_normals(points: &[Vec3]) -> Result<Vec<Vec3>> {
    Ok(local_planes(points, 16)?.into_iter().map(|p| p.1).collect())
}

/// Depth noise removed: each point (mm) moved along its local plane's normal onto the plane
/// fitted to its `k` nearest neighbours (itself included), and that normal (unit, towards
/// the origin: the sensor). Returns (points, normals), N each. With k = 8 on a 5 mm grid
/// (a Kinect v1 at 2.5 m) noise along the normal drops to about half while it is small
/// against the neighbourhood (3 mm: 0.52x), less once it is as wide (8 mm: 0.82x), and a
/// surface curved with radius R sinks by about r²/(4R) for a neighbourhood of radius r
/// (0.1 mm on a 150 mm sphere; `tests/reconstruct.rs`). `k` < 3 returns the points
/// unchanged with 16-neighbour normals.
pub fn smooth_points(points: &[Vec3], k: usize) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    smooth_onto_planes(points, k, |p, c, n| p - n * n.dot(&(p - c)))
}

/// Depth noise removed as a depth sensor makes it: each point (mm, in the sensor's camera
/// frame) moved along its own ray from the sensor (the origin) to the plane fitted to its
/// `k` nearest neighbours, with that plane's normal (unit, towards the sensor). A depth
/// sensor errs along the pixel's ray, its pixel's direction being right; moved along the
/// plane's normal instead ([`smooth_points`]), a point where the surface turns away from the
/// sensor (the body's sides) also moves across its ray, towards its neighbours' centroid, and
/// with more neighbours the fitted body came out narrower (BENCHMARKS.md, "Reconstruction
/// defaults"). A point whose plane lies within 15 degrees of its ray (beyond the sensor's
/// grazing limit) stays where it is; no point moves more than [`RAY_SMOOTH_MAX_MM`]. `k` < 3
/// returns the points unchanged with 16-neighbour normals.
pub fn smooth_points_along_rays(points: &[Vec3], k: usize) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    let grazing = 75f64.to_radians().cos();
    smooth_onto_planes(points, k, |p, c, n| {
        let ray = p.normalize();
        let along = n.dot(&ray);
        if !along.is_finite() || along.abs() < grazing {
            return *p;
        }
        p + ray * (n.dot(&(c - p)) / along).clamp(-RAY_SMOOTH_MAX_MM, RAY_SMOOTH_MAX_MM)
    })
}

/// Each point moved by `onto(point, plane centroid, plane normal)` onto the plane fitted to
/// its `k` nearest neighbours ([`local_planes`]), with that normal; `k` < 3 the points
/// unchanged with 16-neighbour normals.
pub(super) fn smooth_onto_planes(
    points: &[Vec3],
    k: usize,
    onto: impl Fn(&Vec3, Vec3, Vec3) -> Vec3,
) -> Result<(Vec<Vec3>, Vec<Vec3>)> {
    if k < 3 {
        return Ok((points.to_vec(), estimate_normals(points)?));
    }
    let planes = local_planes(points, k)?;
    Ok(points
        .iter()
        .zip(planes)
        .map(|(p, (c, n))| (onto(p, c, n), n))
        .unzip())
}

/// The farthest [`smooth_points_along_rays`] moves a point (mm): more than a Kinect v1's
/// depth step at 3.5 m (35 mm), against a plane fitted near a fold.
pub const RAY_SMOOTH_MAX_MM: f64 = 40.0;

/// The plane fitted to each point's `k` nearest neighbours: their centroid and the unit
/// normal (smallest principal axis) oriented towards the origin.
pub(super) fn local_planes(points: &[Vec3], k: usize) -> Result<Vec<(Vec3, Vec3)>> {
    let index = crate::geometry::nearest::PointIndex::new(points)?;
    Ok(points
        .iter()
        .map(|p| {
            let nb: Vec<Vec3> = index
                .nearest_n(p, k)
                .into_iter()
                .map(|(i, _)| points[i])
                .collect();
            let (c, e) = principal_axes(&nb, 1);
            let n = principal_axis(&e, true);
            (c, if n.dot(p) > 0.0 { -n } else { n })
        })
        .collect())
}

//! Planes of a frame found by RANSAC: the floor, and what the wall's search shares with it.

use super::*;

/// Points within this distance of the floor (mm) are removed with it.
pub const FLOOR_CUT_MM: f64 = 40.0;

/// A floor candidate with more than [`FLOOR_MAX_BELOW`] of the points this far (mm) below
/// it is not the floor.
pub const FLOOR_BELOW_MM: f64 = 80.0;
/// See [`FLOOR_BELOW_MM`].
pub const FLOOR_MAX_BELOW: f64 = 0.03;
/// The floor's inliers spread at least this far (s.d. across their second axis, mm; a
/// uniform strip 0.5 m wide has 144).
pub const FLOOR_MIN_SPREAD_MM: f64 = 150.0;

/// Fit the floor: the plane with most inliers (within 20 mm) among planes whose normal is
/// within 40 degrees of image-up (-y) and with almost nothing below it ([`FLOOR_BELOW_MM`]).
/// Returns (up, offset) or None when no plane holds 5% of the points or its inliers are not
/// spread as a floor's are ([`FLOOR_MIN_SPREAD_MM`]).
pub fn find_floor(points: &[Vec3], seed: u64) -> Option<(Vec3, f64)> {
    if points.len() < 100 {
        return None;
    }
    let image_up = Vec3::new(0.0, -1.0, 0.0);
    let sample = plane_sample(points);
    let (count, n, d) = best_plane(points, seed, |n, a| {
        let n = if n.dot(&image_up) < 0.0 { -n } else { n };
        if n.dot(&image_up) < 40f64.to_radians().cos() {
            return None;
        }
        let d = n.dot(&a);
        let (mut count, mut below) = (0, 0);
        for &i in &sample {
            let h = n.dot(&points[i]) - d;
            count += usize::from(h.abs() < 20.0);
            below += usize::from(h < -FLOOR_BELOW_MM);
        }
        // A floor has nothing under it: a plane with the legs below is inside the person
        // (a frame with its background removed has no floor to find).
        if below as f64 > FLOOR_MAX_BELOW * sample.len() as f64 {
            return None;
        }
        Some((count, n, d))
    })?;
    if count * 20 < sample.len() {
        return None;
    }
    // Refine by least squares over the inliers (the smallest principal axis).
    let (c, e) = plane_inliers_axes(points, n, d);
    // A floor is large: its inliers spread over a metre or more both ways (the soles of a
    // person whose background was removed are a plane a third of that).
    let spread = e.eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    let middle = e.eigenvalues.iter().sum::<f64>()
        - spread
        - e.eigenvalues.iter().copied().fold(0.0, f64::max);
    if middle.max(0.0).sqrt() < FLOOR_MIN_SPREAD_MM {
        return None;
    }
    let mut m = principal_axis(&e, true);
    if m.dot(&n) < 0.0 {
        m = -m;
    }
    Some((m, m.dot(&c)))
}

/// Every k-th of `points`, about 5,000 of them: what a candidate plane's inliers are
/// counted on.
pub(super) fn plane_sample(points: &[Vec3]) -> Vec<usize> {
    (0..points.len())
        .step_by((points.len() / 5000).max(1))
        .collect()
}

/// The best of 300 planes through three random `points` (RANSAC, seeded): `score` takes each
/// plane's unit normal (in either direction) and a point on it, and gives its inlier count
/// with the normal and offset it chose, or None to refuse it; the most inliers win, the
/// first of equals.
pub(super) fn best_plane(
    points: &[Vec3],
    seed: u64,
    mut score: impl FnMut(Vec3, Vec3) -> Option<(usize, Vec3, f64)>,
) -> Option<(usize, Vec3, f64)> {
    let mut rng = Rng::new(seed);
    let mut best: Option<(usize, Vec3, f64)> = None;
    for _ in 0..300 {
        let (a, b, c) = (
            points[rng.below(points.len())],
            points[rng.below(points.len())],
            points[rng.below(points.len())],
        );
        let n = (b - a).cross(&(c - a));
        if n.norm() < 1e-6 {
            continue;
        }
        if let Some(s) = score(n.normalize(), a) {
            if best.as_ref().is_none_or(|b| s.0 > b.0) {
                best = Some(s);
            }
        }
    }
    best
}

/// The centroid and principal axes of the points within 20 mm of the plane `n·p = d`.
pub(super) fn plane_inliers_axes(
    points: &[Vec3],
    n: Vec3,
    d: f64,
) -> (Vec3, nalgebra::SymmetricEigen<f64, nalgebra::U3>) {
    let inl: Vec<Vec3> = points
        .iter()
        .copied()
        .filter(|p| (n.dot(p) - d).abs() < 20.0)
        .collect();
    principal_axes(&inl, 1)
}

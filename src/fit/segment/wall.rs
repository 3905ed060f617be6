//! A wall close behind the person: found and removed when the person cannot be told from it.
//!
//! A depth sensor's flying pixels (readings between the person's edge and what lies behind
//! it) join the person to a wall a few hundred mm behind into one region on the pixel
//! grid; with the wall at a metre or more the gap is too wide for them to bridge. The wall
//! is the large plane facing the sensor behind the person: removed, the person stands
//! alone.

use super::*;

/// Points within this distance (mm) in front of the wall, and all behind it, go with it.
pub const WALL_CUT_MM: f64 = 40.0;

/// Fewest of the candidate points a wall holds (within 20 mm of its plane).
pub const WALL_MIN_SHARE: f64 = 0.2;

/// A wall is wider than a person: its inliers spread at least this far across (s.d. along
/// their widest axis, mm; a uniform strip 1.6 m wide has 462).
pub const WALL_MIN_SPREAD_MM: f64 = 460.0;

/// The wall among `points` (camera frame, mm; the candidates above the floor): the plane
/// with most inliers (within 20 mm) among planes within 30 degrees of vertical (`up` the
/// floor's normal or the image's up), holding [`WALL_MIN_SHARE`] of the points and spread
/// as a wall is ([`WALL_MIN_SPREAD_MM`]). Returns `(n, d)` with `n` towards the sensor:
/// a point's height in front of the wall is `n·p - d`.
pub fn find_wall(points: &[Vec3], up: Vec3, seed: u64) -> Option<(Vec3, f64)> {
    if points.len() < 100 {
        return None;
    }
    let sample = plane_sample(points);
    let (count, n, d) = best_plane(points, seed, |n, a| {
        // Towards the sensor at the origin, within 30 degrees of vertical.
        let n = if n.dot(&a) > 0.0 { -n } else { n };
        if n.dot(&up).abs() > 30f64.to_radians().sin() {
            return None;
        }
        let d = n.dot(&a);
        let count = sample
            .iter()
            .filter(|&&i| (n.dot(&points[i]) - d).abs() < 20.0)
            .count();
        Some((count, n, d))
    })?;
    if (count as f64) < WALL_MIN_SHARE * sample.len() as f64 {
        return None;
    }
    let (c, e) = plane_inliers_axes(points, n, d);
    let widest = e.eigenvalues.iter().copied().fold(0.0, f64::max);
    if widest.sqrt() < WALL_MIN_SPREAD_MM {
        return None;
    }
    let mut m = principal_axis(&e, true);
    if m.dot(&n) < 0.0 {
        m = -m;
    }
    Some((m, m.dot(&c)))
}

/// The person of grid `g` once the wall found among its points ([`find_wall`]) is removed:
/// the grid's pixel -> point map without the wall's points, the regions and person-sized
/// ones of what is left ([`person_candidates`]), and the warning that says so. None
/// without a wall, or with no person-sized region left.
pub(super) fn person_apart_from_wall(
    path: &Path,
    g: &Grid,
    up: Vec3,
) -> Option<(Vec<usize>, Candidates, String)> {
    let candidates: Vec<Vec3> = g
        .point_of
        .iter()
        .filter(|&&e| e != usize::MAX)
        .map(|&e| g.positions[e])
        .collect();
    let (n, d) = find_wall(&candidates, up, 23)?;
    let alone: Vec<usize> = g
        .point_of
        .iter()
        .map(|&e| {
            if e != usize::MAX && n.dot(&g.positions[e]) - d > WALL_CUT_MM {
                e
            } else {
                usize::MAX
            }
        })
        .collect();
    let found = person_candidates(&Grid::new(g.w, g.h, &alone, g.positions), up);
    if found.2.is_empty() {
        return None;
    }
    let said = format!(
        "{}: a wall {:.2} m from the sensor stood close behind the person and was removed (the points within {WALL_CUT_MM:.0} mm of its plane and behind it)",
        path.display(),
        d.abs() / 1000.0
    );
    Some((alone, found, said))
}

//! Plane sections of triangle meshes, planar convex hulls and enclosed volume: what a tape
//! measure and a water tank read off a body.
//!
//! Units are those of the inputs (mm for bodies).

use super::Vec3;
use std::collections::HashMap;

/// Volume enclosed by a closed, consistently oriented triangle mesh (unit³), by the
/// divergence theorem: the sum of the signed volumes of the tetrahedra from the origin to
/// each face. Positive for outward-facing triangles; for an open mesh it depends on the
/// origin, so measure closed meshes only.
pub fn enclosed_volume(positions: &[Vec3], faces: &[[u32; 3]]) -> f64 {
    faces
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            a.dot(&b.cross(&c)) / 6.0
        })
        .sum()
}

/// A plane: points `p` with `normal · p = offset` (`normal` of unit length).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionPlane {
    pub normal: Vec3,
    pub offset: f64,
}

impl SectionPlane {
    /// The plane through `point` with normal `normal` (normalised here).
    pub fn through(point: &Vec3, normal: &Vec3) -> SectionPlane {
        let n = normal.normalize();
        SectionPlane {
            normal: n,
            offset: n.dot(point),
        }
    }

    /// The horizontal plane `z = height`.
    pub fn horizontal(height: f64) -> SectionPlane {
        SectionPlane {
            normal: Vec3::new(0.0, 0.0, 1.0),
            offset: height,
        }
    }

    /// An orthonormal basis `(u, v)` of the plane's directions: for a horizontal plane
    /// `u` = x and `v` = y.
    pub fn axes(&self) -> (Vec3, Vec3) {
        let n = self.normal;
        let helper = if n.z.abs() > 0.9 {
            Vec3::new(1.0, 0.0, 0.0)
        } else {
            Vec3::new(0.0, 0.0, 1.0)
        };
        let u = (helper - n * n.dot(&helper)).normalize();
        (u, n.cross(&u))
    }

    /// 2D coordinates of `p` in the plane's [`SectionPlane::axes`].
    pub fn project(&self, p: &Vec3) -> [f64; 2] {
        let (u, v) = self.axes();
        [u.dot(p), v.dot(p)]
    }
}

/// One closed (or, on an open mesh, open) curve of a section: its points in order, and for
/// each point the mesh edge it lies on `(a, b)` with `a < b`.
#[derive(Clone, Debug, PartialEq)]
pub struct SectionLoop {
    pub points: Vec<Vec3>,
    pub edges: Vec<(u32, u32)>,
    /// True when the curve closes on itself (always, on a closed manifold mesh).
    pub closed: bool,
}

impl SectionLoop {
    /// Length of the curve (closed: including the closing segment).
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        let open: f64 = self.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        if self.closed && n > 2 {
            open + (self.points[0] - self.points[n - 1]).norm()
        } else {
            open
        }
    }
}

/// The section of a mesh by a plane, as curves that follow the mesh's connectivity: each
/// face that the plane crosses contributes a segment between two of its edges, and segments
/// sharing an edge are joined. Two parts of a body that touch without sharing surface (an
/// arm resting on the hip) give separate curves. Vertices exactly on the plane are nudged to
/// its positive side, so every crossing is on an edge.
pub fn plane_section(
    positions: &[Vec3],
    faces: &[[u32; 3]],
    plane: &SectionPlane,
) -> Vec<SectionLoop> {
    let above: Vec<bool> = positions
        .iter()
        .map(|q| plane.normal.dot(q) - plane.offset >= 0.0)
        .collect();
    let side = |i: u32| above[i as usize];
    let key = |a: u32, b: u32| if a < b { (a, b) } else { (b, a) };
    // Each crossed edge and the (at most two) faces whose segments end on it.
    let mut at_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    let mut segs: Vec<[(u32, u32); 2]> = Vec::new();
    for t in faces {
        if side(t[0]) == side(t[1]) && side(t[1]) == side(t[2]) {
            continue;
        }
        // A crossed face has exactly two edges with ends on both sides.
        let mut crossed = [(0, 0); 2];
        let mut n = 0;
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            if side(a) != side(b) {
                crossed[n] = key(a, b);
                n += 1;
            }
        }
        let s = segs.len();
        segs.push(crossed);
        for e in crossed {
            at_edge.entry(e).or_default().push(s);
        }
    }
    let point = |(a, b): (u32, u32)| {
        let (pa, pb) = (positions[a as usize], positions[b as usize]);
        let (da, db) = (
            plane.normal.dot(&pa) - plane.offset,
            plane.normal.dot(&pb) - plane.offset,
        );
        pa + (pb - pa) * (da / (da - db))
    };
    let mut used = vec![false; segs.len()];
    let mut loops = Vec::new();
    for start in 0..segs.len() {
        if used[start] {
            continue;
        }
        used[start] = true;
        // Walk forward from the segment's second edge, then backward from its first.
        let mut chain: Vec<(u32, u32)> = vec![segs[start][0], segs[start][1]];
        let mut closed = false;
        for dir in 0..2 {
            loop {
                let end = *chain.last().expect("chain has two edges");
                let next = at_edge[&end].iter().copied().find(|&s| !used[s]);
                let Some(s) = next else {
                    break;
                };
                used[s] = true;
                let [e0, e1] = segs[s];
                let other = if e0 == end { e1 } else { e0 };
                if other == chain[0] {
                    closed = true;
                    break;
                }
                chain.push(other);
            }
            if closed || dir == 1 {
                break;
            }
            chain.reverse();
        }
        loops.push(SectionLoop {
            points: chain.iter().map(|&e| point(e)).collect(),
            edges: chain,
            closed,
        });
    }
    loops
}

/// The convex hull of planar points, counter-clockwise, without repeated or collinear
/// points (Andrew's monotone chain). Fewer than three distinct points are returned as they
/// are (sorted).
pub fn convex_hull_2d(points: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut p: Vec<[f64; 2]> = points
        .iter()
        .copied()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .collect();
    p.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: &[f64; 2], a: &[f64; 2], b: &[f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for q in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(*q);
        }
        hull.pop();
    }
    hull
}

/// Perimeter of a closed planar polygon.
pub fn polygon_perimeter(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    if n < 2 {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
        })
        .sum()
}

/// Area of a closed planar polygon (positive counter-clockwise).
pub fn polygon_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_inner_and_collinear_points() {
        let pts = [
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
            [0.2, 0.7],
        ];
        let h = convex_hull_2d(&pts);
        assert_eq!(h.len(), 4, "{h:?}");
        assert!((polygon_perimeter(&h) - 4.0).abs() < 1e-12);
        assert!((polygon_area(&h) - 1.0).abs() < 1e-12);
    }
}

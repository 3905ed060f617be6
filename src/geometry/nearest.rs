//! Nearest-neighbour queries over point sets (a k-d tree, kiddo) and exact point-to-triangle
//! distances.

use super::Vec3;
use crate::error::{Error, Result};
use kiddo::{ImmutableKdTree, SquaredEuclidean};
use std::num::NonZero;

/// A k-d tree over N points (any unit).
pub struct PointIndex {
    tree: ImmutableKdTree<f64, 3>,
    len: usize,
}

impl PointIndex {
    /// Build over `points` (at least one, all finite).
    pub fn new(points: &[Vec3]) -> Result<PointIndex> {
        if points.is_empty() {
            return Err(Error::invalid("nearest-neighbour index over no points"));
        }
        let pts: Vec<[f64; 3]> = points.iter().map(|p| [p.x, p.y, p.z]).collect();
        let tree = ImmutableKdTree::new_from_slice(&pts)
            .map_err(|e| Error::invalid(format!("k-d tree: {e:?}")))?;
        Ok(PointIndex {
            tree,
            len: points.len(),
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// `(index, distance)` of the point nearest to `q`.
    pub fn nearest(&self, q: &Vec3) -> (usize, f64) {
        let r = self
            .tree
            .query(&[q.x, q.y, q.z])
            .nearest_one::<SquaredEuclidean<f64>>()
            .execute();
        (r.item as usize, r.distance.sqrt())
    }

    /// The `k` nearest points to `q`, nearest first, as `(index, distance)`.
    pub fn nearest_n(&self, q: &Vec3, k: usize) -> Vec<(usize, f64)> {
        let k = NonZero::new(k.clamp(1, self.len)).expect("k >= 1");
        self.tree
            .query(&[q.x, q.y, q.z])
            .nearest_n::<SquaredEuclidean<f64>>(k)
            .execute()
            .into_iter()
            .map(|r| (r.item as usize, r.distance.sqrt()))
            .collect()
    }
}

/// Which points are isolated: fewer than `k` other points within `radius` (the points'
/// unit). Stray returns in a scan or a segmented cloud (a speck of floor, a reflection, a
/// mis-segmented pixel) are isolated; a surface sampled more densely than `radius` is not.
pub fn isolated(points: &[Vec3], k: usize, radius: f64) -> Result<Vec<bool>> {
    let index = PointIndex::new(points)?;
    Ok(points
        .iter()
        .map(|p| {
            let nb = index.nearest_n(p, k + 1);
            nb.len() < k + 1 || nb[k].1 > radius
        })
        .collect())
}

/// The point of triangle `(a, b, c)` closest to `p` (Ericson, Real-Time Collision
/// Detection, 5.1.5).
pub fn closest_point_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// Distance from each query point to a triangle mesh's surface (same unit as the inputs),
/// searching the triangles around the `k` nearest mesh vertices of each query. Exact when
/// the closest triangle touches one of those vertices, which holds on finely and evenly
/// tessellated surfaces such as the body and the template (`k` = 16); an upper bound
/// otherwise.
pub fn distances_to_surface(
    queries: &[Vec3],
    positions: &[Vec3],
    faces: &[[u32; 3]],
    k: usize,
) -> Result<Vec<f64>> {
    let mut d = signed_distances_to_surface(queries, positions, faces, k)?;
    d.iter_mut().for_each(|x| *x = x.abs());
    Ok(d)
}

/// Signed distance from each query point to a closed triangle mesh's surface (as
/// [`distances_to_surface`]): positive outside, on the side the faces' counter-clockwise
/// normals point to. The side is that of the closest triangles' summed normals (at an edge
/// or a vertex, of every triangle that reaches the closest point).
pub fn signed_distances_to_surface(
    queries: &[Vec3],
    positions: &[Vec3],
    faces: &[[u32; 3]],
    k: usize,
) -> Result<Vec<f64>> {
    let index = PointIndex::new(positions)?;
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for (f, t) in faces.iter().enumerate() {
        for &v in t {
            incident[v as usize].push(f as u32);
        }
    }
    // Triangles this much (relative) farther than the closest still reach its point.
    const TIE: f64 = 1e-9;
    use rayon::prelude::*;
    Ok(queries
        .par_iter()
        .map(|q| {
            let mut best = f64::INFINITY;
            let mut normal = Vec3::zeros();
            let mut foot = *q;
            for (v, _) in index.nearest_n(q, k) {
                for &f in &incident[v] {
                    let t = faces[f as usize];
                    let (a, b, c) = (
                        positions[t[0] as usize],
                        positions[t[1] as usize],
                        positions[t[2] as usize],
                    );
                    let p = closest_point_on_triangle(q, &a, &b, &c);
                    let d = (p - q).norm();
                    let n = (b - a)
                        .cross(&(c - a))
                        .try_normalize(1e-12)
                        .unwrap_or_else(Vec3::zeros);
                    if d < best * (1.0 - TIE) - TIE {
                        (best, normal, foot) = (d, n, p);
                    } else if d <= best * (1.0 + TIE) + TIE {
                        normal += n;
                    }
                }
            }
            if (q - foot).dot(&normal) >= 0.0 {
                best
            } else {
                -best
            }
        })
        .collect())
}

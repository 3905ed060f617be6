//! Ray casting against triangle meshes with a bounding volume hierarchy (binned SAH build,
//! flattened nodes, Möller-Trumbore intersection).

use super::Vec3;

/// A ray hit: distance along the (unit) direction, triangle index, barycentrics (u, v).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub t: f64,
    pub tri: u32,
    pub u: f64,
    pub v: f64,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    lo: [f32; 3],
    hi: [f32; 3],
    /// Leaf: first triangle (into `order`); inner: index of the right child (left is next).
    start: u32,
    /// Leaf: triangle count (> 0); inner: 0.
    count: u32,
}

/// A BVH over a triangle mesh (positions in any unit; rays in the same unit).
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
    tris: Vec<[Vec3; 3]>,
}

const LEAF: usize = 4;

impl Bvh {
    /// Build over `faces` of `positions`.
    pub fn new(positions: &[Vec3], faces: &[[u32; 3]]) -> Bvh {
        let tris: Vec<[Vec3; 3]> = faces
            .iter()
            .map(|f| {
                [
                    positions[f[0] as usize],
                    positions[f[1] as usize],
                    positions[f[2] as usize],
                ]
            })
            .collect();
        let centroids: Vec<Vec3> = tris.iter().map(|t| (t[0] + t[1] + t[2]) / 3.0).collect();
        let mut order: Vec<u32> = (0..tris.len() as u32).collect();
        let mut nodes = Vec::with_capacity(2 * tris.len() / LEAF + 1);
        if !tris.is_empty() {
            build(&tris, &centroids, &mut order, 0, tris.len(), &mut nodes);
        }
        Bvh { nodes, order, tris }
    }

    /// Number of triangles.
    pub fn len(&self) -> usize {
        self.tris.len()
    }

    /// True when there are no triangles.
    pub fn is_empty(&self) -> bool {
        self.tris.is_empty()
    }

    /// The closest hit of the ray `origin + t dir` with `t` in `(t_min, t_max)`.
    pub fn intersect(&self, origin: &Vec3, dir: &Vec3, t_min: f64, t_max: f64) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = Vec3::new(1.0 / dir.x, 1.0 / dir.y, 1.0 / dir.z);
        let mut best: Option<Hit> = None;
        let mut t_best = t_max;
        let mut stack = [0u32; 64];
        let mut sp = 1;
        while sp > 0 {
            sp -= 1;
            let node_index = stack[sp];
            let n = &self.nodes[node_index as usize];
            if !slab(n, origin, &inv, t_min, t_best) {
                continue;
            }
            if n.count > 0 {
                for k in n.start..n.start + n.count {
                    let tri = self.order[k as usize];
                    if let Some((t, u, v)) = moller_trumbore(&self.tris[tri as usize], origin, dir)
                    {
                        if t > t_min && t < t_best {
                            t_best = t;
                            best = Some(Hit { t, tri, u, v });
                        }
                    }
                }
            } else if sp + 2 <= stack.len() {
                stack[sp] = n.start;
                stack[sp + 1] = node_index + 1;
                sp += 2;
            }
        }
        best
    }

    /// True when anything lies on the segment from `origin` to `origin + dir * t_max`.
    pub fn occluded(&self, origin: &Vec3, dir: &Vec3, t_min: f64, t_max: f64) -> bool {
        self.intersect(origin, dir, t_min, t_max).is_some()
    }
}

fn slab(n: &Node, o: &Vec3, inv: &Vec3, t0: f64, t1: f64) -> bool {
    let mut tmin = t0;
    let mut tmax = t1;
    for a in 0..3 {
        let lo = (n.lo[a] as f64 - o[a]) * inv[a];
        let hi = (n.hi[a] as f64 - o[a]) * inv[a];
        let (lo, hi) = if lo < hi { (lo, hi) } else { (hi, lo) };
        tmin = tmin.max(lo);
        tmax = tmax.min(hi);
        if tmin > tmax {
            return false;
        }
    }
    true
}

fn moller_trumbore(t: &[Vec3; 3], o: &Vec3, d: &Vec3) -> Option<(f64, f64, f64)> {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let u = s.dot(&p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(&e1);
    let v = d.dot(&q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((e2.dot(&q) * inv, u, v))
}

fn bounds_of(tris: &[[Vec3; 3]], order: &[u32]) -> ([f32; 3], [f32; 3]) {
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for &i in order {
        for p in &tris[i as usize] {
            for a in 0..3 {
                // Round outward so f32 boxes always contain their f64 triangles.
                lo[a] = lo[a].min(next_down(p[a] as f32));
                hi[a] = hi[a].max(next_up(p[a] as f32));
            }
        }
    }
    (lo, hi)
}

fn next_up(x: f32) -> f32 {
    x + x.abs() * 1e-6 + 1e-6
}

fn next_down(x: f32) -> f32 {
    x - x.abs() * 1e-6 - 1e-6
}

fn build(
    tris: &[[Vec3; 3]],
    c: &[Vec3],
    order: &mut [u32],
    start: usize,
    end: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let idx = nodes.len();
    let (lo, hi) = bounds_of(tris, &order[start..end]);
    nodes.push(Node {
        lo,
        hi,
        start: start as u32,
        count: (end - start) as u32,
    });
    if end - start <= LEAF {
        return idx;
    }
    // Split along the widest centroid axis at the median (robust and fast to build).
    let mut clo = Vec3::repeat(f64::INFINITY);
    let mut chi = Vec3::repeat(f64::NEG_INFINITY);
    for &i in &order[start..end] {
        clo = clo.inf(&c[i as usize]);
        chi = chi.sup(&c[i as usize]);
    }
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    if ext[axis] <= 0.0 {
        return idx;
    }
    let mid = (start + end) / 2;
    order[start..end].select_nth_unstable_by(mid - start, |&a, &b| {
        c[a as usize][axis].total_cmp(&c[b as usize][axis])
    });
    build(tris, c, order, start, mid, nodes);
    let right = build(tris, c, order, mid, end, nodes);
    nodes[idx].start = right as u32;
    nodes[idx].count = 0;
    idx
}

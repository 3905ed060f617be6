//! The kinematic skeleton of an S-SCAPE model and the rule that places its joints on a
//! shaped mesh.
//!
//! Every joint but the root has one rotation axis (a 3-DOF joint is a chain of three
//! co-located single-axis joints, as in the reference release). The root carries the
//! global rotation and translation.

use super::pose::Pose;
use crate::error::{Error, Result};
use crate::geometry::rotation::{axis_angle, exp_so3};
use crate::geometry::Vec3;
use nalgebra::Matrix3;

/// One joint of the skeleton.
///
/// - `parent`: index of the parent joint; None for the root (exactly one).
/// - `axis`: unit rotation axis in the rest frame (zero for the root).
/// - `rest`: position in the rest posture of the mean shape (mm).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    pub axis: Vec3,
    pub rest: Vec3,
}

/// A tree of joints with a parents-first traversal order.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub joints: Vec<Joint>,
    /// Joint indices, parents before children; `order[0]` is the root.
    pub order: Vec<usize>,
    /// Index of the root joint.
    pub root: usize,
}

impl Skeleton {
    /// Build a skeleton, checking that there is one root, that parents exist, that there
    /// are no cycles and that non-root axes are unit vectors.
    pub fn new(joints: Vec<Joint>) -> Result<Skeleton> {
        let n = joints.len();
        if n == 0 {
            return Err(Error::invalid("skeleton has no joints"));
        }
        let roots: Vec<usize> = (0..n).filter(|&j| joints[j].parent.is_none()).collect();
        if roots.len() != 1 {
            return Err(Error::invalid(format!(
                "skeleton needs exactly one root joint, found {}",
                roots.len()
            )));
        }
        for (j, jt) in joints.iter().enumerate() {
            if let Some(p) = jt.parent {
                if p >= n {
                    return Err(Error::invalid(format!(
                        "joint {j} ({}) has unknown parent {p}",
                        jt.name
                    )));
                }
                let len = jt.axis.norm();
                if !(len - 1.0).abs().lt(&1e-3) {
                    return Err(Error::invalid(format!(
                        "joint {j} ({}) has a rotation axis of length {len}, expected 1",
                        jt.name
                    )));
                }
            }
            if !crate::geometry::mesh::all_finite(&jt.rest) {
                return Err(Error::invalid(format!(
                    "joint {j} ({}) has a non-finite position",
                    jt.name
                )));
            }
        }
        let mut children = vec![Vec::new(); n];
        for (j, jt) in joints.iter().enumerate() {
            if let Some(p) = jt.parent {
                children[p].push(j);
            }
        }
        let mut order = vec![roots[0]];
        let mut k = 0;
        while k < order.len() {
            let j = order[k];
            order.extend(children[j].iter().copied());
            k += 1;
        }
        if order.len() != n {
            return Err(Error::invalid(
                "skeleton has a cycle (some joints are not reachable from the root)",
            ));
        }
        let root = roots[0];
        let joints = joints
            .into_iter()
            .map(|mut j| {
                if j.parent.is_some() {
                    j.axis /= j.axis.norm();
                }
                j
            })
            .collect();
        Ok(Skeleton {
            joints,
            order,
            root,
        })
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when there are no joints (never, for a constructed skeleton).
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Index of the joint called `name`.
    pub fn find(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The children of every joint.
    pub fn children(&self) -> Vec<Vec<usize>> {
        let mut c = vec![Vec::new(); self.len()];
        for (j, jt) in self.joints.iter().enumerate() {
            if let Some(p) = jt.parent {
                c[p].push(j);
            }
        }
        c
    }

    /// For each joint, itself and its non-root ancestors, nearest first.
    pub fn chains(&self) -> Vec<Vec<usize>> {
        (0..self.len())
            .map(|j| {
                let mut v = Vec::new();
                let mut k = Some(j);
                while let Some(i) = k {
                    if i == self.root {
                        break;
                    }
                    v.push(i);
                    k = self.joints[i].parent;
                }
                v
            })
            .collect()
    }
}

/// Sparse per-vertex skinning weights: vertex `i` is bound to
/// `joints[offsets[i]..offsets[i+1]]` with `weights[...]` (non-negative, summing to 1).
#[derive(Clone, Debug, PartialEq)]
pub struct SkinWeights {
    pub offsets: Vec<usize>,
    pub joints: Vec<u32>,
    pub weights: Vec<f64>,
}

impl SkinWeights {
    /// Build from per-vertex lists of `(joint, weight)`; zero weights are dropped and each
    /// vertex's weights are normalised to sum 1. Errors on a vertex with no positive weight,
    /// a negative or non-finite weight, or a joint index `>= n_joints`.
    pub fn from_lists(lists: &[Vec<(u32, f64)>], n_joints: usize) -> Result<SkinWeights> {
        let mut offsets = vec![0];
        let mut joints = Vec::new();
        let mut weights = Vec::new();
        for (i, l) in lists.iter().enumerate() {
            let mut sum = 0.0;
            let start = joints.len();
            for &(j, w) in l {
                if !w.is_finite() || w < 0.0 {
                    return Err(Error::invalid(format!(
                        "vertex {i} has a bad skinning weight {w}"
                    )));
                }
                if j as usize >= n_joints {
                    return Err(Error::invalid(format!(
                        "vertex {i} is bound to joint {j}, but there are only {n_joints} joints"
                    )));
                }
                if w > 0.0 {
                    if let Some(k) = joints[start..].iter().position(|&x| x == j) {
                        weights[start + k] += w;
                    } else {
                        joints.push(j);
                        weights.push(w);
                    }
                    sum += w;
                }
            }
            if sum <= 0.0 {
                return Err(Error::invalid(format!(
                    "vertex {i} has no positive skinning weight"
                )));
            }
            for w in &mut weights[start..] {
                *w /= sum;
            }
            offsets.push(joints.len());
        }
        Ok(SkinWeights {
            offsets,
            joints,
            weights,
        })
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there are no vertices.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(joint, weight)` pairs of vertex `i`.
    pub fn of(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.offsets[i]..self.offsets[i + 1];
        self.joints[r.clone()]
            .iter()
            .zip(&self.weights[r])
            .map(|(&j, &w)| (j as usize, w))
    }

    /// Weight of joint `j` on vertex `i` (0 when unbound).
    pub fn weight(&self, i: usize, j: usize) -> f64 {
        self.of(i)
            .find(|&(k, _)| k == j)
            .map(|x| x.1)
            .unwrap_or(0.0)
    }

    /// Largest number of influences on one vertex.
    pub fn max_influences(&self) -> usize {
        self.offsets
            .windows(2)
            .map(|w| w[1] - w[0])
            .max()
            .unwrap_or(0)
    }

    /// For each joint, whether any vertex is bound to it.
    pub fn weighted_joints(&self, n_joints: usize) -> Vec<bool> {
        let mut v = vec![false; n_joints];
        for &j in &self.joints {
            v[j as usize] = true;
        }
        v
    }

    /// The joint with the largest weight on vertex `i`.
    pub fn dominant(&self, i: usize) -> usize {
        self.of(i)
            .fold((0, -1.0), |b, (j, w)| if w > b.1 { (j, w) } else { b })
            .0
    }
}

/// Joint positions as a linear function of the shaped mesh:
/// `joint_j = offset_j + sum_k rows[j][k].1 * v[rows[j][k].0]`.
#[derive(Clone, Debug, PartialEq)]
pub struct JointRegressor {
    pub rows: Vec<Vec<(u32, f64)>>,
    pub offsets: Vec<Vec3>,
}

impl JointRegressor {
    /// The paper's min-weight rule, made explicit for single-axis chains:
    ///
    /// 1. the root: the weight-averaged centroid of its vertices (its stored position if it
    ///    has no weights);
    /// 2. a joint at the same rest position as its parent (a multi-axis chain): the parent's
    ///    centre;
    /// 3. any other joint, between its child bone `c` (itself if weighted, else the first
    ///    weighted joint down its chain) and parent bone `p` (nearest weighted ancestor):
    ///    `sum_i min(w_ic, w_ip) v_i / sum_i min(w_ic, w_ip)`;
    /// 4. when rule 3 finds no overlap of the two bones' weights: the stored rest position,
    ///    fixed (it does not follow the shape).
    pub fn min_weight_rule(skel: &Skeleton, w: &SkinWeights) -> JointRegressor {
        let nj = skel.len();
        let weighted = w.weighted_joints(nj);
        let children = skel.children();
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); nj];
        let mut offsets = vec![Vec3::zeros(); nj];
        let child_bone = |j: usize| -> Option<usize> {
            let mut frontier = vec![j];
            while !frontier.is_empty() {
                if let Some(&b) = frontier.iter().find(|&&b| weighted[b]) {
                    return Some(b);
                }
                frontier = frontier
                    .iter()
                    .flat_map(|&b| children[b].iter().copied())
                    .collect();
            }
            None
        };
        let parent_bone = |j: usize| -> Option<usize> {
            let mut k = skel.joints[j].parent;
            while let Some(i) = k {
                if weighted[i] {
                    return Some(i);
                }
                k = skel.joints[i].parent;
            }
            None
        };
        for &j in &skel.order {
            let jt = &skel.joints[j];
            if j == skel.root {
                let mut row = Vec::new();
                let mut sum = 0.0;
                for i in 0..w.len() {
                    let wi = w.weight(i, j);
                    if wi > 0.0 {
                        row.push((i as u32, wi));
                        sum += wi;
                    }
                }
                if sum > 0.0 {
                    rows[j] = row.into_iter().map(|(i, x)| (i, x / sum)).collect();
                } else {
                    offsets[j] = jt.rest;
                }
                continue;
            }
            let p = jt.parent.expect("non-root has a parent");
            if (jt.rest - skel.joints[p].rest).norm() < 1e-6 {
                rows[j] = rows[p].clone();
                offsets[j] = offsets[p];
                continue;
            }
            let mut row = Vec::new();
            let mut sum = 0.0;
            if let (Some(c), Some(pb)) = (child_bone(j), parent_bone(j)) {
                for i in 0..w.len() {
                    let m = w.weight(i, c).min(w.weight(i, pb));
                    if m > 0.0 {
                        row.push((i as u32, m));
                        sum += m;
                    }
                }
            }
            if sum > 1e-9 {
                rows[j] = row.into_iter().map(|(i, x)| (i, x / sum)).collect();
            } else {
                offsets[j] = jt.rest;
            }
        }
        JointRegressor { rows, offsets }
    }

    /// Joint positions (J) of a shaped mesh given as 3N interleaved coordinates (mm).
    pub fn apply(&self, v: &[f64]) -> Vec<Vec3> {
        self.rows
            .iter()
            .zip(&self.offsets)
            .map(|(row, off)| {
                let mut p = *off;
                for &(i, w) in row {
                    let i = i as usize * 3;
                    p += Vec3::new(v[i], v[i + 1], v[i + 2]) * w;
                }
                p
            })
            .collect()
    }
}

/// The world transform `(R_j, t_j)` of every joint for `pose`, with joint centres `joints`
/// (J, mm): a rest-posture point `x` bound to joint j moves to `R_j x + t_j` (before the
/// global scale and translation). The root rotates by the global axis-angle about its centre;
/// every other joint by its angle about its axis, about its centre, after its parent.
pub fn world_transforms(
    skel: &Skeleton,
    joints: &[Vec3],
    pose: &Pose,
) -> Vec<(Matrix3<f64>, Vec3)> {
    let mut g = vec![(Matrix3::identity(), Vec3::zeros()); skel.len()];
    for &j in &skel.order {
        let jt = &skel.joints[j];
        g[j] = match jt.parent {
            None => {
                let r = exp_so3(&pose.rotation);
                (r, joints[j] - r * joints[j])
            }
            Some(p) => {
                let (rp, tp) = g[p];
                let r = rp * axis_angle(&jt.axis, pose.angles[Pose::angle_index(skel.root, j)]);
                (r, tp + rp * joints[j] - r * joints[j])
            }
        };
    }
    g
}

/// Linear blend skinning of rest-posture vertices `rest` (3N interleaved, mm) with joint
/// centres `joints` (J): `p_i = s (sum_j w_ij (R_j v_i + t_j) - J_root) + J_root + t`.
/// Returns N posed vertices (mm).
pub fn skin(
    skel: &Skeleton,
    weights: &SkinWeights,
    rest: &[f64],
    joints: &[Vec3],
    pose: &Pose,
) -> Vec<Vec3> {
    let g = world_transforms(skel, joints, pose);
    let j0 = joints[skel.root];
    (0..rest.len() / 3)
        .map(|i| {
            let vi = Vec3::new(rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]);
            let y = weights.of(i).fold(Vec3::zeros(), |acc, (j, w)| {
                acc + (g[j].0 * vi + g[j].1) * w
            });
            (y - j0) * pose.scale + j0 + pose.translation
        })
        .collect()
}

//! The S-SCAPE body model: a PCA shape space over vertex coordinates, posed by linear
//! blend skinning (paper §2.2).
//!
//! Conventions: millimetres; z up, x the body's left, the body faces -y (the reference
//! release's frame). A shape vector `phi` has up to D coefficients in mm along unit
//! eigenvectors, with prior variance `eigenvalues[d]` (mm²).

use super::pose::Pose;
use super::skeleton::{JointRegressor, Skeleton, SkinWeights};
use crate::error::{Error, Result};
use crate::geometry::rotation::{left_jacobian_so3, skew};
use crate::geometry::{Mesh, Vec3};
use nalgebra::Matrix3;

/// Special regions of the template (the paper treats hands and the head specially).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Region {
    Body = 0,
    Head = 1,
    Hands = 2,
    Feet = 3,
}

impl Region {
    /// The four regions, in code order.
    pub const ALL: [Region; 4] = [Region::Body, Region::Head, Region::Hands, Region::Feet];

    /// Per-vertex `values` grouped by the vertices' `regions` (the same length), in code
    /// order; regions with no vertex left out.
    pub fn group<T: Copy>(regions: &[Region], values: &[T]) -> Vec<(Region, Vec<T>)> {
        Region::ALL
            .into_iter()
            .filter_map(|r| {
                let v: Vec<T> = regions
                    .iter()
                    .zip(values)
                    .filter(|(q, _)| **q == r)
                    .map(|(_, x)| *x)
                    .collect();
                (!v.is_empty()).then_some((r, v))
            })
            .collect()
    }

    /// The region with code `c` (see `Region as u8`).
    pub fn from_code(c: u8) -> Option<Region> {
        Some(match c {
            0 => Region::Body,
            1 => Region::Head,
            2 => Region::Hands,
            3 => Region::Feet,
            _ => return None,
        })
    }
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Region::Body => "body",
            Region::Head => "head",
            Region::Hands => "hands",
            Region::Feet => "feet",
        }
    }
}

/// Where a model came from and under what terms (written to the model file's JSON member).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ModelInfo {
    pub source: String,
    pub licence: String,
    #[serde(default)]
    pub notes: String,
}

/// An S-SCAPE model.
///
/// Arrays (N vertices, D components, J joints):
/// - `mean`: 3N, the mean shape in the rest posture, xyz interleaved per vertex (mm);
/// - `basis`: D x 3N row-major (component-major: entry `d * 3N + 3i + c`), unit eigenvectors,
///   stored as f32 (as in the model file; it halves the memory the forward pass streams);
/// - `eigenvalues`: D variances (mm², 1/N normalisation), descending;
/// - `faces`: F triangles; `skeleton`: J joints; `weights`: N sparse skinning weights;
/// - `landmarks`: named template vertices; `regions`: N region labels.
#[derive(Clone, Debug, PartialEq)]
pub struct SScape {
    pub mean: Vec<f64>,
    pub basis: Vec<f32>,
    pub eigenvalues: Vec<f64>,
    pub faces: Vec<[u32; 3]>,
    pub skeleton: Skeleton,
    pub weights: SkinWeights,
    pub landmarks: Vec<(String, u32)>,
    pub regions: Vec<Region>,
    pub info: ModelInfo,
    /// Joint positions as a function of the shaped mesh (derived).
    pub regressor: JointRegressor,
    /// True when the regressor was learned (stored in the file), false for the min-weight rule.
    pub regressor_learned: bool,
    joint_mean: Vec<Vec3>,
    /// J*3 x D row-major: derivative of joint positions with respect to shape.
    joint_basis: Vec<f64>,
    chains: Vec<Vec<usize>>,
}

/// The parts of a model, before validation (see [`SScape::new`]).
pub struct SScapeParts {
    pub mean: Vec<f64>,
    pub basis: Vec<f32>,
    pub eigenvalues: Vec<f64>,
    pub faces: Vec<[u32; 3]>,
    pub skeleton: Skeleton,
    pub weights: SkinWeights,
    pub landmarks: Vec<(String, u32)>,
    pub regions: Vec<Region>,
    pub info: ModelInfo,
    /// A learned joint regressor (rows over vertices, see [`JointRegressor`]); `None`: the
    /// paper's min-weight rule from the skinning weights.
    pub regressor: Option<JointRegressor>,
}

/// Jacobian of the posed vertices: `3N x P` row-major, row `3i + c` is coordinate `c` of
/// vertex `i`; columns are `[shape (K) | pose (6 + J - 1) | scale (1)]`, units mm per unit
/// of each parameter (mm/mm for shape, mm/rad for angles, mm/mm for translation).
#[derive(Clone, Debug, Default)]
pub struct Jacobian {
    pub rows: usize,
    pub cols: usize,
    pub data: Vec<f64>,
    /// Number of shape columns K.
    pub n_shape: usize,
}

impl Jacobian {
    /// Entry (row, col).
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.data[r * self.cols + c]
    }
}

/// The parts' per-vertex tables against `n` vertices: weights (naming joints of the
/// skeleton), regions, faces and landmarks.
fn check_topology(p: &SScapeParts, n: usize) -> Result<()> {
    if p.weights.len() != n {
        return Err(Error::invalid(format!(
            "{} skinning weight rows for {n} vertices",
            p.weights.len()
        )));
    }
    if let Some(&j) = p
        .weights
        .joints
        .iter()
        .find(|&&j| j as usize >= p.skeleton.len())
    {
        return Err(Error::invalid(format!(
            "skinning weights name unknown joint {j}"
        )));
    }
    if p.regions.len() != n {
        return Err(Error::invalid(format!(
            "{} region labels for {n} vertices",
            p.regions.len()
        )));
    }
    if let Some((f, t)) = p
        .faces
        .iter()
        .enumerate()
        .find(|(_, t)| t.iter().any(|&v| v as usize >= n))
    {
        return Err(Error::invalid(format!(
            "face {f} {t:?} refers to a vertex >= {n}"
        )));
    }
    if let Some((name, v)) = p.landmarks.iter().find(|(_, v)| *v as usize >= n) {
        return Err(Error::invalid(format!(
            "landmark {name} is vertex {v}, but there are {n} vertices"
        )));
    }
    Ok(())
}

/// A learned joint regressor checked against `nj` joints and `n` vertices.
fn check_regressor(r: JointRegressor, nj: usize, n: usize) -> Result<JointRegressor> {
    if r.rows.len() != nj || r.offsets.len() != nj {
        return Err(Error::invalid(format!(
            "joint regressor has {} rows for {nj} joints",
            r.rows.len()
        )));
    }
    if let Some(&(i, _)) = r
        .rows
        .iter()
        .flatten()
        .find(|(i, w)| *i as usize >= n || !w.is_finite())
    {
        return Err(Error::invalid(format!(
            "joint regressor names vertex {i} (of {n}) or holds a non-finite weight"
        )));
    }
    Ok(r)
}

impl SScape {
    /// Validate the parts and derive the joint regressor.
    pub fn new(p: SScapeParts) -> Result<SScape> {
        let n3 = p.mean.len();
        if n3 == 0 || !n3.is_multiple_of(3) {
            return Err(Error::invalid(format!(
                "mean has {n3} coordinates, not a positive multiple of 3"
            )));
        }
        let n = n3 / 3;
        let d = p.eigenvalues.len();
        if p.basis.len() != n3 * d {
            return Err(Error::invalid(format!(
                "basis has {} values, expected 3N x D = {} x {d}",
                p.basis.len(),
                n3
            )));
        }
        if let Some(x) = p.mean.iter().chain(&p.eigenvalues).find(|x| !x.is_finite()) {
            return Err(Error::invalid(format!(
                "model contains a non-finite value ({x})"
            )));
        }
        if let Some(x) = p.basis.iter().find(|x| !x.is_finite()) {
            return Err(Error::invalid(format!(
                "model basis contains a non-finite value ({x})"
            )));
        }
        if p.eigenvalues.iter().any(|&l| l < 0.0) {
            return Err(Error::invalid(
                "model has a negative eigenvalue (variances must be >= 0)",
            ));
        }
        check_topology(&p, n)?;
        let nj = p.skeleton.len();
        let regressor_learned = p.regressor.is_some();
        let regressor = match p.regressor {
            Some(r) => check_regressor(r, nj, n)?,
            None => JointRegressor::min_weight_rule(&p.skeleton, &p.weights),
        };
        let joint_mean = regressor.apply(&p.mean);
        let mut joint_basis = vec![0.0; nj * 3 * d];
        for (j, row) in regressor.rows.iter().enumerate() {
            for &(i, w) in row {
                for c in 0..3 {
                    let r = i as usize * 3 + c;
                    let dst = &mut joint_basis[(j * 3 + c) * d..(j * 3 + c + 1) * d];
                    for (q, a) in dst.iter_mut().enumerate() {
                        *a += w * f64::from(p.basis[q * n3 + r]);
                    }
                }
            }
        }
        let chains = p.skeleton.chains();
        Ok(SScape {
            mean: p.mean,
            basis: p.basis,
            eigenvalues: p.eigenvalues,
            faces: p.faces,
            skeleton: p.skeleton,
            weights: p.weights,
            landmarks: p.landmarks,
            regions: p.regions,
            info: p.info,
            regressor,
            regressor_learned,
            joint_mean,
            joint_basis,
            chains,
        })
    }

    /// Number of vertices N.
    pub fn n_vertices(&self) -> usize {
        self.mean.len() / 3
    }

    /// Number of shape components D.
    pub fn n_components(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Number of joints J.
    pub fn n_joints(&self) -> usize {
        self.skeleton.len()
    }

    /// Number of pose parameters (global rotation 3 + translation 3 + one angle per
    /// non-root joint), without the scale.
    pub fn n_pose(&self) -> usize {
        6 + self.n_joints() - 1
    }

    /// Number of bones that carry skinning weights.
    pub fn n_bones(&self) -> usize {
        self.weights
            .weighted_joints(self.n_joints())
            .iter()
            .filter(|&&b| b)
            .count()
    }

    /// The pose with every angle 0, no translation, scale 1.
    pub fn zero_pose(&self) -> Pose {
        Pose::zero(self.n_joints())
    }

    fn check_shape(&self, shape: &[f64]) {
        assert!(
            shape.len() <= self.n_components(),
            "shape has {} coefficients, the model {}",
            shape.len(),
            self.n_components()
        );
    }

    /// Step 1 of the forward pass: the shaped mesh in the rest posture,
    /// `mean + sum_q shape[q] basis[q]` (3N interleaved, mm). `shape` has K <= D entries.
    pub fn shaped(&self, shape: &[f64]) -> Vec<f64> {
        self.check_shape(shape);
        let n3 = self.mean.len();
        let mut v = self.mean.clone();
        // One axpy per component over contiguous memory (vectorises; no reductions).
        for (q, &phi) in shape.iter().enumerate() {
            let comp = &self.basis[q * n3..(q + 1) * n3];
            for (out, &b) in v.iter_mut().zip(comp) {
                *out += phi * f64::from(b);
            }
        }
        v
    }

    /// Step 2: joint positions (J, mm) of the shaped mesh, `joint_mean + joint_basis * shape`.
    pub fn joints(&self, shape: &[f64]) -> Vec<Vec3> {
        self.check_shape(shape);
        let d = self.n_components();
        (0..self.n_joints())
            .map(|j| {
                let mut p = self.joint_mean[j];
                for c in 0..3 {
                    let row = &self.joint_basis[(j * 3 + c) * d..(j * 3 + c) * d + shape.len()];
                    p[c] += dot(row, shape);
                }
                p
            })
            .collect()
    }

    /// Steps 3-4: the world transform `(R_j, t_j)` of every joint, mapping a rest-posture
    /// point bound to joint j to its posed position (before scale and translation).
    pub fn transforms(&self, joints: &[Vec3], pose: &Pose) -> Vec<(Matrix3<f64>, Vec3)> {
        super::skeleton::world_transforms(&self.skeleton, joints, pose)
    }

    /// The forward pass: posed vertices (N, mm) for `shape` (K <= D) and `pose`.
    ///
    /// 1. shape the mean: `v = mean + B phi`;
    /// 2. place the joints on the shaped mesh (min-weight rule);
    /// 3. per joint, a rotation: the global axis-angle at the root, `angle_j` about
    ///    `axis_j` elsewhere;
    /// 4. chain them from the root into world transforms `(R_j, t_j)`, each rotating about
    ///    its joint centre;
    /// 5. blend: `y_i = sum_j w_ij (R_j v_i + t_j)`;
    /// 6. scale about the root joint and translate: `p_i = s (y_i - J_root) + J_root + t`.
    pub fn posed(&self, shape: &[f64], pose: &Pose) -> Vec<Vec3> {
        let v = self.shaped(shape);
        let joints = self.joints(shape);
        self.posed_from(&v, &joints, pose)
    }

    /// Steps 3-6 of [`SScape::posed`] from a shaped mesh `v` ([`SScape::shaped`]) and its
    /// `joints` ([`SScape::joints`]): a fit whose shape is fixed for many poses shapes once.
    pub fn posed_from(&self, v: &[f64], joints: &[Vec3], pose: &Pose) -> Vec<Vec3> {
        super::skeleton::skin(&self.skeleton, &self.weights, v, joints, pose)
    }

    /// Posed vertices and their Jacobian with respect to `[shape | pose | scale]`
    /// (see [`Jacobian`] for the layout). Analytic: for a joint angle the derivative is the
    /// world axis crossed with the lever arm from the joint centre; for the global rotation
    /// it uses the SO(3) left Jacobian; for shape it includes the joints' movement with the
    /// shape (the regressor's derivative chained through every transform).
    pub fn posed_with_jacobian(&self, shape: &[f64], pose: &Pose) -> (Vec<Vec3>, Jacobian) {
        let mut jac = Jacobian::default();
        let posed = self.posed_with_jacobian_into(shape, pose, &mut jac);
        (posed, jac)
    }

    /// As [`SScape::posed_with_jacobian`], reusing the memory of `jac` (an iterative fit
    /// calls this every iteration; a 6.5k-vertex, 50-component Jacobian is 12 MB).
    pub fn posed_with_jacobian_into(
        &self,
        shape: &[f64],
        pose: &Pose,
        jac: &mut Jacobian,
    ) -> Vec<Vec3> {
        self.posed_with_jacobian_subset(shape, pose, None, jac)
    }

    /// As [`SScape::posed_with_jacobian_into`] for the vertices `subset` only (None: all):
    /// row `3 k + c` of the Jacobian and entry `k` of the result belong to `subset[k]`. An
    /// iterative fit that matches a few thousand vertices needs only their rows.
    pub fn posed_with_jacobian_subset(
        &self,
        shape: &[f64],
        pose: &Pose,
        subset: Option<&[u32]>,
        jac: &mut Jacobian,
    ) -> Vec<Vec3> {
        let v = self.shaped(shape);
        let joints = self.joints(shape);
        self.posed_with_jacobian_subset_from(shape, &v, &joints, pose, subset, jac)
    }

    /// As [`SScape::posed_with_jacobian_subset`] from the shaped mesh `v` and `joints` of
    /// `shape` ([`SScape::shaped`], [`SScape::joints`]), computed once by the caller.
    pub fn posed_with_jacobian_subset_from(
        &self,
        shape: &[f64],
        v: &[f64],
        joints: &[Vec3],
        pose: &Pose,
        subset: Option<&[u32]>,
        jac: &mut Jacobian,
    ) -> Vec<Vec3> {
        let n_all = self.n_vertices();
        let n = subset.map(|s| s.len()).unwrap_or(n_all);
        let vertex = |e: usize| subset.map(|s| s[e] as usize).unwrap_or(e);
        let d = self.n_components();
        let k = shape.len();
        let root = self.skeleton.root;
        let cols = k + self.n_pose() + 1;
        let g = self.transforms(joints, pose);
        let j0 = joints[root];
        let s = pose.scale;
        let (axis_w, centre_w) = self.world_axes(&g, joints);
        let jb = |j: usize, c: usize| &self.joint_basis[(j * 3 + c) * d..(j * 3 + c) * d + k];
        let tj = self.joint_shape_jacobians(&g, k);
        let jl = left_jacobian_so3(&pose.rotation);
        let angle_col = |j: usize| k + 6 + j - usize::from(j > root);
        let mut out = Vec::with_capacity(n);
        jac.rows = 3 * n;
        jac.cols = cols;
        jac.n_shape = k;
        // Every entry is written below (the translation's and the angles' columns zeroed per
        // row first), so the buffer is only sized, not cleared.
        jac.data.resize(3 * n * cols, 0.0);
        let data = &mut jac.data;
        let mut blend_t = vec![0.0; 3 * k];
        // The basis is component-major; copy it a tile of vertices at a time into vertex-major
        // order (tile[(local vertex * 3 + c) * k + q]) so the per-vertex loop reads it in rows.
        // With a subset, each vertex's rows are gathered into the tile's first slot instead.
        const TILE: usize = 64;
        let mut tile = vec![0.0f64; TILE * 3 * k];
        for e in 0..n {
            let i = vertex(e);
            let slot = if subset.is_some() { 0 } else { e % TILE };
            if k > 0 && (subset.is_some() || e % TILE == 0) {
                let count = if subset.is_some() { 1 } else { TILE.min(n - e) };
                self.fill_tile(&mut tile, i, count, k, subset.is_some());
            }
            let vi = Vec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
            let mut y = Vec3::zeros();
            let mut rbar = Matrix3::zeros();
            blend_t.iter_mut().for_each(|x| *x = 0.0);
            for (j, w) in self.weights.of(i) {
                y += (g[j].0 * vi + g[j].1) * w;
                rbar += g[j].0 * w;
                for (dst, src) in blend_t.iter_mut().zip(&tj[j]) {
                    *dst += w * src;
                }
            }
            out.push((y - j0) * s + j0 + pose.translation);
            let rows = &mut data[3 * e * cols..3 * (e + 1) * cols];
            for r in 0..3 {
                rows[r * cols + k + 3..(r + 1) * cols].fill(0.0);
            }
            // Shape: s (Rbar B_i + sum_j w_ij T_j) + (1 - s) JB_root.
            if k > 0 {
                let base = slot * 3 * k;
                let b0 = &tile[base..base + k];
                let b1 = &tile[base + k..base + 2 * k];
                let b2 = &tile[base + 2 * k..base + 3 * k];
                for r in 0..3 {
                    let row = &mut rows[r * cols..r * cols + k];
                    let (m0, m1, m2) = (rbar[(r, 0)], rbar[(r, 1)], rbar[(r, 2)]);
                    let jr = jb(root, r);
                    let bt = &blend_t[r * k..(r + 1) * k];
                    for q in 0..k {
                        row[q] =
                            s * (m0 * b0[q] + m1 * b1[q] + m2 * b2[q] + bt[q]) + (1.0 - s) * jr[q];
                    }
                }
            }
            // Global rotation: -s [y - J0]x J_l(r); translation: identity.
            let rot = -skew(&(y - j0)) * jl * s;
            for r in 0..3 {
                for c in 0..3 {
                    rows[r * cols + k + c] = rot[(r, c)];
                }
                rows[r * cols + k + 3 + r] = 1.0;
            }
            // Joint angles: s a_j x (sum_{b in subtree(j)} w_ib (R_b v + t_b) - W c_j).
            for (b, w) in self.weights.of(i) {
                let p = g[b].0 * vi + g[b].1;
                for &j in &self.chains[b] {
                    let dv = axis_w[j].cross(&(p - centre_w[j])) * (w * s);
                    let col = angle_col(j);
                    for r in 0..3 {
                        rows[r * cols + col] += dv[r];
                    }
                }
            }
            // Scale.
            let ds = y - j0;
            for r in 0..3 {
                rows[r * cols + cols - 1] = ds[r];
            }
        }
        out
    }

    /// World axes `a_j` and centres `c_j` of the non-root joints under the transforms `g`
    /// (zero for the root).
    fn world_axes(&self, g: &[(Matrix3<f64>, Vec3)], joints: &[Vec3]) -> (Vec<Vec3>, Vec<Vec3>) {
        let nj = self.n_joints();
        let mut axis_w = vec![Vec3::zeros(); nj];
        let mut centre_w = vec![Vec3::zeros(); nj];
        for j in 0..nj {
            if j != self.skeleton.root {
                axis_w[j] = g[j].0 * self.skeleton.joints[j].axis;
                centre_w[j] = g[j].0 * joints[j] + g[j].1;
            }
        }
        (axis_w, centre_w)
    }

    /// `T_j` (3 x K, row-major) for every joint: the derivative of its translation `t_j`
    /// with respect to the first `k` shape coefficients, `T_j = T_p + (R_p - R_j) JB_j` down
    /// the skeleton (`JB_j`: the joint regressor applied to the basis).
    fn joint_shape_jacobians(&self, g: &[(Matrix3<f64>, Vec3)], k: usize) -> Vec<Vec<f64>> {
        let d = self.n_components();
        let jb = |j: usize, c: usize| &self.joint_basis[(j * 3 + c) * d..(j * 3 + c) * d + k];
        let mut tj = vec![vec![0.0; 3 * k]; self.n_joints()];
        for &j in &self.skeleton.order {
            let (rp, base) = match self.skeleton.joints[j].parent {
                None => (Matrix3::identity(), vec![0.0; 3 * k]),
                Some(p) => (g[p].0, tj[p].clone()),
            };
            let m = rp - g[j].0;
            let mut t = base;
            for r in 0..3 {
                for c in 0..3 {
                    let mrc = m[(r, c)];
                    if mrc != 0.0 {
                        for (dst, src) in t[r * k..(r + 1) * k].iter_mut().zip(jb(j, c)) {
                            *dst += mrc * src;
                        }
                    }
                }
            }
            tj[j] = t;
        }
        tj
    }

    /// Copy the first `k` basis rows of `count` vertices from vertex `i` on into `tile` in
    /// vertex-major order (`tile[(local vertex * 3 + c) * k + q]`); `single`: vertex `i`
    /// alone, gathered into the first slot.
    fn fill_tile(&self, tile: &mut [f64], i: usize, count: usize, k: usize, single: bool) {
        let n3 = 3 * self.n_vertices();
        if single {
            for c in 0..3 {
                for q in 0..k {
                    tile[c * k + q] = f64::from(self.basis[q * n3 + 3 * i + c]);
                }
            }
            return;
        }
        let len = 3 * count;
        for q in 0..k {
            let src = &self.basis[q * n3 + 3 * i..q * n3 + 3 * i + len];
            for (x, &b) in src.iter().enumerate() {
                tile[x * k + q] = f64::from(b);
            }
        }
    }

    /// The mean shape's vertices as stored (N, mm; no pose, no skinning).
    pub fn mean_positions(&self) -> Vec<Vec3> {
        (0..self.n_vertices())
            .map(|i| Vec3::new(self.mean[3 * i], self.mean[3 * i + 1], self.mean[3 * i + 2]))
            .collect()
    }

    /// The shaped mean as a mesh in the rest posture (mm), with normals.
    pub fn mean_mesh(&self) -> Mesh {
        self.mesh_from(&self.posed(&[], &self.zero_pose()))
    }

    /// A mesh with the model's faces over `positions` (N), with area-weighted normals.
    pub fn mesh_from(&self, positions: &[Vec3]) -> Mesh {
        let mut m = Mesh::new(positions.to_vec(), self.faces.clone());
        m.compute_normals();
        m
    }

    /// Stature of a mesh of this model: the vertical (z) extent (mm).
    pub fn stature(positions: &[Vec3]) -> f64 {
        let (lo, hi) = crate::geometry::mesh::bounds(positions).unwrap_or_default();
        hi.z - lo.z
    }

    /// Cumulative explained variance of the first `k` components (fraction of the total
    /// variance stored in the model).
    pub fn explained_variance(&self, k: usize) -> f64 {
        let total: f64 = self.eigenvalues.iter().sum();
        if total <= 0.0 {
            return 0.0;
        }
        self.eigenvalues.iter().take(k).sum::<f64>() / total
    }

    /// Index of the landmark vertex called `name`.
    pub fn landmark(&self, name: &str) -> Option<u32> {
        self.landmarks.iter().find(|(n, _)| n == name).map(|x| x.1)
    }

    /// Keep only the first `k` shape components.
    pub fn truncated(&self, k: usize) -> Result<SScape> {
        let d = self.n_components();
        let k = k.min(d);
        let basis = self.basis[..self.mean.len() * k].to_vec();
        SScape::new(SScapeParts {
            mean: self.mean.clone(),
            basis,
            eigenvalues: self.eigenvalues[..k].to_vec(),
            faces: self.faces.clone(),
            skeleton: self.skeleton.clone(),
            weights: self.weights.clone(),
            landmarks: self.landmarks.clone(),
            regions: self.regions.clone(),
            info: self.info.clone(),
            regressor: None,
        })
    }
}

/// Dot product with four independent accumulators (so that it vectorises).
fn dot<T: Copy + Into<f64>>(a: &[T], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 4];
    let mut ca = a.chunks_exact(4);
    let mut cb = b.chunks_exact(4);
    for (x, y) in (&mut ca).zip(&mut cb) {
        for l in 0..4 {
            acc[l] += x[l].into() * y[l];
        }
    }
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| (*x).into() * y)
        .sum();
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

//! Non-rigid deformation (NRD, paper §3.1): one affine transformation per template vertex.
//!
//! Template vertex `p_i` (mm) moves to `v_i = A_i [p_i; 1]` where `A_i` is 3x4. The energy
//! for fixed correspondences is
//!
//! ```text
//! E(A) = a * sum_i w_i ||A_i p~_i - c_i||^2          data: c_i the vertex's target
//!      + b * sum_(i,j) in edges ||A_i - A_j||_F^2     smoothness over the template's edges
//!      + g * sum_k ||A_k p~_k - l_k||^2               landmarks: vertex k to scan landmark l_k
//! ```
//!
//! with `p~ = [p; 1]`; the target `c_i` is the matched scan point or, by default, the
//! current vertex projected onto that point's tangent plane (`pipeline::DataTerm`), so the
//! term stays linear in `A` either way. Writing the unknowns as `X` (4N x 3, block `i` is
//! `A_i^T`), `E` is a linear least-squares problem whose normal matrix
//! `M = a D^T W D + b (L (x) I_4) + g D_l^T D_l` (L the graph Laplacian) is the same for the
//! x, y and z columns: one sparse Cholesky factorisation gives all three. Its pattern (4x4
//! diagonal blocks, `I_4`-shaped edge blocks) never changes, so the symbolic analysis is done
//! once per template and reused for every pass and every scan. [`AffineSystem::solve`] is
//! exact; [`AffineSystem::solve_lbfgsb`] is the paper's L-BFGS-B on the same energy, for
//! comparison.

use crate::error::{Error, Result};
use crate::geometry::mesh::Vec3;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{MatMut, Side};

/// Weights of the three terms (`a`, `b`, `g` above).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct NrdWeights {
    pub data: f64,
    pub smooth: f64,
    pub landmark: f64,
}

/// The terms of one linear problem: per-vertex data weight `w_i` (0 for unmatched or
/// excluded vertices) and target `c_i` (mm); landmark constraints `(vertex, target mm)`.
#[derive(Clone, Debug, Default)]
pub struct NrdTerms {
    /// `(w_i, c_i)` per template vertex; `w_i = 0` leaves the vertex to smoothness.
    pub data: Vec<(f64, Vec3)>,
    /// `(vertex, target)`; weight `g` each.
    pub landmarks: Vec<(u32, Vec3)>,
}

/// One affine per vertex: `A_i` as 3 rows of 4 (`v = A [p; 1]`), the layout of `affines.npy`.
pub type Affine = [[f64; 4]; 3];

/// The identity affine.
pub const IDENTITY: Affine = [
    [1.0, 0.0, 0.0, 0.0],
    [0.0, 1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0, 0.0],
];

/// Apply an affine to a point (mm).
pub fn apply(a: &Affine, p: &Vec3) -> Vec3 {
    Vec3::new(
        a[0][0] * p.x + a[0][1] * p.y + a[0][2] * p.z + a[0][3],
        a[1][0] * p.x + a[1][1] * p.y + a[1][2] * p.z + a[1][3],
        a[2][0] * p.x + a[2][1] * p.y + a[2][2] * p.z + a[2][3],
    )
}

/// The normal equations of the NRD energy on one template: the sparsity pattern and its
/// symbolic Cholesky factorisation, built once, and the template's rest positions `p_i`.
pub struct AffineSystem {
    rest: Vec<Vec3>,
    edges: Vec<(u32, u32)>,
    degree: Vec<f64>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Position in the values of entry `(4i+r, 4i+c)`, `r <= c`, at `diag_pos[16 i + 4 r + c]`.
    diag_pos: Vec<usize>,
    /// Position of entry `(4j+k, 4i+k)` for edge `e = (j, i)`, `j < i`, at `edge_pos[4 e + k]`.
    edge_pos: Vec<usize>,
    symbolic: SymbolicLlt<usize>,
}

impl AffineSystem {
    /// Build the pattern for a template with vertex positions `rest` (N, mm) and the given
    /// undirected edges (each once, any order). Fails when an edge names a missing vertex.
    pub fn new(rest: &[Vec3], edges: &[(u32, u32)]) -> Result<AffineSystem> {
        let n = rest.len();
        let mut lower: Vec<Vec<(u32, usize)>> = vec![Vec::new(); n];
        let mut degree = vec![0.0; n];
        let mut es = Vec::with_capacity(edges.len());
        for &(a, b) in edges {
            let (j, i) = (a.min(b), a.max(b));
            if i as usize >= n || i == j {
                return Err(Error::Invalid(format!(
                    "NRD: edge ({a}, {b}) is not an edge of a {n}-vertex template"
                )));
            }
            lower[i as usize].push((j, es.len()));
            es.push((j, i));
            degree[i as usize] += 1.0;
            degree[j as usize] += 1.0;
        }
        let mut col_ptr = Vec::with_capacity(4 * n + 1);
        let mut row_idx = Vec::new();
        let mut diag_pos = vec![usize::MAX; 16 * n];
        let mut edge_pos = vec![usize::MAX; 4 * es.len()];
        col_ptr.push(0);
        for (i, nb) in lower.iter_mut().enumerate() {
            nb.sort_unstable();
            nb.dedup_by_key(|x| x.0);
            for c in 0..4 {
                for &(j, e) in nb.iter() {
                    edge_pos[4 * e + c] = row_idx.len();
                    row_idx.push(4 * j as usize + c);
                }
                for r in 0..=c {
                    diag_pos[16 * i + 4 * r + c] = row_idx.len();
                    row_idx.push(4 * i + r);
                }
                col_ptr.push(row_idx.len());
            }
        }
        // A duplicated edge left its second copy unplaced: point it at the first.
        for e in 0..es.len() {
            if edge_pos[4 * e] == usize::MAX {
                let first = es.iter().position(|x| *x == es[e]).expect("edge present");
                for c in 0..4 {
                    edge_pos[4 * e + c] = edge_pos[4 * first + c];
                }
            }
        }
        let sym = SymbolicSparseColMatRef::new_checked(4 * n, 4 * n, &col_ptr, None, &row_idx);
        let symbolic = SymbolicLlt::try_new(sym, Side::Upper)
            .map_err(|e| Error::Invalid(format!("NRD: symbolic factorisation failed: {e:?}")))?;
        Ok(AffineSystem {
            rest: rest.to_vec(),
            edges: es,
            degree,
            col_ptr,
            row_idx,
            diag_pos,
            edge_pos,
            symbolic,
        })
    }

    /// Number of template vertices.
    pub fn len(&self) -> usize {
        self.rest.len()
    }

    /// True for an empty template.
    pub fn is_empty(&self) -> bool {
        self.rest.is_empty()
    }

    /// Non-zeros in the upper triangle of the normal matrix.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// The template's rest positions (N, mm).
    pub fn rest(&self) -> &[Vec3] {
        &self.rest
    }

    /// Per-vertex quadratic terms: `Q_i = a w_i p~ p~^T + g sum p~ p~^T` (4x4) and the
    /// right-hand side `r_i = a w_i p~ c^T + g sum p~ l^T` (4x3).
    fn vertex_terms(&self, w: &NrdWeights, t: &NrdTerms) -> (Vec<[f64; 16]>, Vec<[f64; 12]>) {
        let n = self.len();
        let mut q = vec![[0.0; 16]; n];
        let mut r = vec![[0.0; 12]; n];
        let mut add = |i: usize, wt: f64, c: &Vec3, q: &mut Vec<[f64; 16]>| {
            let p = &self.rest[i];
            let ph = [p.x, p.y, p.z, 1.0];
            for a in 0..4 {
                for b in 0..4 {
                    q[i][4 * a + b] += wt * ph[a] * ph[b];
                }
                for d in 0..3 {
                    r[i][3 * a + d] += wt * ph[a] * c[d];
                }
            }
        };
        for (i, (wi, c)) in t.data.iter().enumerate().take(n) {
            if *wi > 0.0 && w.data > 0.0 {
                add(i, w.data * wi, c, &mut q);
            }
        }
        if w.landmark > 0.0 {
            for (k, l) in &t.landmarks {
                if (*k as usize) < n {
                    add(*k as usize, w.landmark, l, &mut q);
                }
            }
        }
        (q, r)
    }

    /// Minimise `E` exactly for fixed correspondences: assemble the normal matrix into the
    /// stored pattern, factorise it numerically (symbolic part reused) and solve for the
    /// three coordinate columns. Returns the N affines. Fails when the problem does not fix
    /// the affines (no data and fewer than 4 non-coplanar landmarks).
    pub fn solve(&self, w: &NrdWeights, t: &NrdTerms) -> Result<Vec<Affine>> {
        let n = self.len();
        let (q, r) = self.vertex_terms(w, t);
        let mut vals = vec![0.0; self.row_idx.len()];
        for i in 0..n {
            for a in 0..4 {
                for c in a..4 {
                    let mut v = q[i][4 * a + c];
                    if a == c {
                        v += w.smooth * self.degree[i];
                    }
                    vals[self.diag_pos[16 * i + 4 * a + c]] += v;
                }
            }
        }
        for e in 0..self.edges.len() {
            for k in 0..4 {
                vals[self.edge_pos[4 * e + k]] -= w.smooth;
            }
        }
        let sym =
            SymbolicSparseColMatRef::new_checked(4 * n, 4 * n, &self.col_ptr, None, &self.row_idx);
        let mat = SparseColMatRef::new(sym, &vals);
        let llt =
            Llt::try_new_with_symbolic(self.symbolic.clone(), mat, Side::Upper).map_err(|e| {
                Error::Invalid(format!(
                    "NRD: the normal matrix is not positive definite ({e:?}): too few data \
                     points or landmarks to fix the deformation"
                ))
            })?;
        let mut rhs = vec![0.0; 12 * n];
        for i in 0..n {
            for a in 0..4 {
                for d in 0..3 {
                    rhs[d * 4 * n + 4 * i + a] = r[i][3 * a + d];
                }
            }
        }
        llt.solve_in_place(MatMut::from_column_major_slice_mut(&mut rhs, 4 * n, 3));
        let mut out = vec![IDENTITY; n];
        for (i, o) in out.iter_mut().enumerate() {
            for d in 0..3 {
                for a in 0..4 {
                    o[d][a] = rhs[d * 4 * n + 4 * i + a];
                }
            }
        }
        if out.iter().flatten().flatten().any(|v| !v.is_finite()) {
            return Err(Error::Invalid(
                "NRD: the solve gave non-finite affines".into(),
            ));
        }
        Ok(out)
    }

    /// The energy `E` (mm^2) of the affines `x` for the given weights and terms.
    pub fn energy(&self, w: &NrdWeights, t: &NrdTerms, x: &[Affine]) -> f64 {
        let mut e = 0.0;
        if w.data > 0.0 {
            for (i, (wi, c)) in t.data.iter().enumerate() {
                if *wi > 0.0 {
                    e += w.data * wi * (apply(&x[i], &self.rest[i]) - c).norm_squared();
                }
            }
        }
        for &(j, i) in &self.edges {
            let (a, b) = (&x[i as usize], &x[j as usize]);
            for d in 0..3 {
                for k in 0..4 {
                    e += w.smooth * (a[d][k] - b[d][k]).powi(2);
                }
            }
        }
        if w.landmark > 0.0 {
            for (k, l) in &t.landmarks {
                e += w.landmark
                    * (apply(&x[*k as usize], &self.rest[*k as usize]) - l).norm_squared();
            }
        }
        e
    }

    /// Gradient of [`AffineSystem::energy`] with respect to the flattened affines
    /// (12 N, the `Affine` layout per vertex).
    pub fn gradient(&self, w: &NrdWeights, t: &NrdTerms, x: &[Affine]) -> Vec<f64> {
        let n = self.len();
        let mut g = vec![0.0; 12 * n];
        let point = |i: usize, wt: f64, target: &Vec3, g: &mut Vec<f64>| {
            let p = &self.rest[i];
            let ph = [p.x, p.y, p.z, 1.0];
            let res = apply(&x[i], p) - target;
            for d in 0..3 {
                for k in 0..4 {
                    g[12 * i + 4 * d + k] += 2.0 * wt * res[d] * ph[k];
                }
            }
        };
        if w.data > 0.0 {
            for (i, (wi, c)) in t.data.iter().enumerate() {
                if *wi > 0.0 {
                    point(i, w.data * wi, c, &mut g);
                }
            }
        }
        if w.landmark > 0.0 {
            for (k, l) in &t.landmarks {
                point(*k as usize, w.landmark, l, &mut g);
            }
        }
        for &(j, i) in &self.edges {
            let (i, j) = (i as usize, j as usize);
            for d in 0..3 {
                for k in 0..4 {
                    let diff = 2.0 * w.smooth * (x[i][d][k] - x[j][d][k]);
                    g[12 * i + 4 * d + k] += diff;
                    g[12 * j + 4 * d + k] -= diff;
                }
            }
        }
        g
    }

    /// The paper's solver: L-BFGS-B (basin 3.2, no bounds active) on the same energy from
    /// the starting affines `x0`, up to `max_iter` iterations. Slower than [`Self::solve`] by
    /// orders of magnitude on a full template; offered for comparison (`--solver lbfgsb`).
    pub fn solve_lbfgsb(
        &self,
        w: &NrdWeights,
        t: &NrdTerms,
        x0: &[Affine],
        max_iter: u64,
    ) -> Result<Vec<Affine>> {
        let m = 12 * self.len();
        let problem = LbfgsbProblem {
            sys: self,
            w: *w,
            t,
            lower: vec![f64::NEG_INFINITY; m],
            upper: vec![f64::INFINITY; m],
        };
        let start: Vec<f64> = x0.iter().flatten().flatten().copied().collect();
        let solver = basin::Lbfgsb::new()
            .with_m_capacity(20)
            .with_absolute_projected_gradient_tolerance(1e-9);
        let res = basin::Executor::new(problem, solver, basin::FirstOrderState::new(start))
            .max_iter(max_iter)
            .run()
            .map_err(|e| Error::Invalid(format!("NRD: L-BFGS-B failed: {e:?}")))?;
        Ok(unflatten(res.param()))
    }
}

fn unflatten(v: &[f64]) -> Vec<Affine> {
    v.chunks_exact(12)
        .map(|c| {
            let mut a = IDENTITY;
            for d in 0..3 {
                a[d].copy_from_slice(&c[4 * d..4 * d + 4]);
            }
            a
        })
        .collect()
}

struct LbfgsbProblem<'a> {
    sys: &'a AffineSystem,
    w: NrdWeights,
    t: &'a NrdTerms,
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl basin::CostFunction for LbfgsbProblem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    type Error = std::convert::Infallible;
    fn cost(&self, x: &Vec<f64>) -> std::result::Result<f64, Self::Error> {
        Ok(self.sys.energy(&self.w, self.t, &unflatten(x)))
    }
}

impl basin::Gradient for LbfgsbProblem<'_> {
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> std::result::Result<Vec<f64>, Self::Error> {
        Ok(self.sys.gradient(&self.w, self.t, &unflatten(x)))
    }
}

impl basin::Constraints for LbfgsbProblem<'_> {
    type Set = basin::ConstraintSet<basin::BoxBounds<Vec<f64>>>;
    fn constraints(&self) -> <Self::Set as basin::ConstraintDescription>::Borrowed<'_> {
        basin::ConstraintSet::new()
            .with_bounds(basin::BoxBounds::new(Some(&self.lower), Some(&self.upper)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::edges;

    /// A small grid surface (n x n vertices, mm) with its triangles.
    fn grid(n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        for y in 0..n {
            for x in 0..n {
                let (fx, fy) = (x as f64 * 10.0, y as f64 * 10.0);
                p.push(Vec3::new(fx, fy, 0.02 * (fx - 20.0).powi(2)));
            }
        }
        let mut f = Vec::new();
        for y in 0..n - 1 {
            for x in 0..n - 1 {
                let i = (y * n + x) as u32;
                let n = n as u32;
                f.push([i, i + 1, i + n]);
                f.push([i + 1, i + n + 1, i + n]);
            }
        }
        (p, f)
    }

    fn terms(p: &[Vec3]) -> NrdTerms {
        NrdTerms {
            data: p
                .iter()
                .enumerate()
                .map(|(i, q)| {
                    let w = if i % 3 == 0 { 0.0 } else { 1.0 };
                    (w, q + Vec3::new(2.0, -1.0, 0.5 * (q.x * 0.1).sin() * 3.0))
                })
                .collect(),
            landmarks: vec![(0, p[0] + Vec3::new(1.0, 1.0, 1.0)), (7, p[7])],
        }
    }

    #[test]
    fn exact_solve_is_a_minimum() {
        let (p, f) = grid(6);
        let sys = AffineSystem::new(&p, &edges(&f)).unwrap();
        let w = NrdWeights {
            data: 1.0,
            smooth: 50.0,
            landmark: 2.0,
        };
        let t = terms(&p);
        let x = sys.solve(&w, &t).unwrap();
        let g = sys.gradient(&w, &t, &x);
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(gmax < 1e-6, "gradient at the solution {gmax}");
        // Any perturbation raises the energy.
        let e0 = sys.energy(&w, &t, &x);
        let mut y = x.clone();
        y[5][1][2] += 1e-3;
        assert!(sys.energy(&w, &t, &y) > e0);
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let (p, f) = grid(4);
        let sys = AffineSystem::new(&p, &edges(&f)).unwrap();
        let w = NrdWeights {
            data: 1.0,
            smooth: 3.0,
            landmark: 0.5,
        };
        let t = terms(&p);
        let mut x = vec![IDENTITY; p.len()];
        x[3][0][1] = 0.01;
        x[9][2][3] = 1.5;
        let g = sys.gradient(&w, &t, &x);
        let flat: Vec<f64> = x.iter().flatten().flatten().copied().collect();
        for k in [0, 7, 13, 47, 119, 191] {
            let h = 1e-5;
            let (mut a, mut b) = (flat.clone(), flat.clone());
            a[k] += h;
            b[k] -= h;
            let fd = (sys.energy(&w, &t, &unflatten(&a)) - sys.energy(&w, &t, &unflatten(&b)))
                / (2.0 * h);
            assert!(
                (fd - g[k]).abs() <= 1e-5 * (1.0 + g[k].abs()),
                "{k}: {fd} vs {}",
                g[k]
            );
        }
    }

    #[test]
    fn lbfgsb_reaches_the_exact_energy() {
        let (p, f) = grid(5);
        let sys = AffineSystem::new(&p, &edges(&f)).unwrap();
        let w = NrdWeights {
            data: 1.0,
            smooth: 10.0,
            landmark: 1.0,
        };
        let t = terms(&p);
        let exact = sys.solve(&w, &t).unwrap();
        let lb = sys
            .solve_lbfgsb(&w, &t, &vec![IDENTITY; p.len()], 20000)
            .unwrap();
        let (e1, e2) = (sys.energy(&w, &t, &exact), sys.energy(&w, &t, &lb));
        assert!((e2 - e1).abs() <= 1e-6 * e1, "exact {e1} vs L-BFGS-B {e2}");
    }

    #[test]
    fn landmarks_alone_give_one_affine() {
        // Without data the smoothness leaves one global affine, fixed by 4 landmarks.
        let (p, f) = grid(5);
        let sys = AffineSystem::new(&p, &edges(&f)).unwrap();
        let shift = Vec3::new(5.0, -3.0, 2.0);
        let t = NrdTerms {
            data: vec![(0.0, Vec3::zeros()); p.len()],
            landmarks: [0usize, 4, 20, 12]
                .iter()
                .map(|&k| (k as u32, p[k] + shift))
                .collect(),
        };
        let w = NrdWeights {
            data: 0.0,
            smooth: 1e6,
            landmark: 1e-3,
        };
        let x = sys.solve(&w, &t).unwrap();
        for (i, q) in p.iter().enumerate() {
            let e = (apply(&x[i], q) - q - shift).norm();
            assert!(e < 1e-3, "{i}: {e}");
        }
        // Too few constraints: a clear error, not garbage.
        let t2 = NrdTerms {
            data: t.data.clone(),
            landmarks: t.landmarks[..2].to_vec(),
        };
        assert!(sys.solve(&w, &t2).is_err());
    }
}

//! The Gauss-Newton normal equations of the data terms at the current correspondences, the
//! energy they approximate, and the shaped-mesh cache both read.

use super::*;

/// The shaped mesh and joints of the last shape asked for ([`SScape::shaped`],
/// [`SScape::joints`]): a pose stage keeps its shape for every iteration and trial step,
/// and shaping 50 components over 6,500 vertices was an eighth of a reconstruction.
pub(super) struct Shaped {
    pub(super) shape: Vec<f64>,
    pub(super) v: Vec<f64>,
    pub(super) joints: Vec<Vec3>,
}

impl Shaped {
    pub(super) fn new() -> Shaped {
        Shaped {
            shape: Vec::new(),
            v: Vec::new(),
            joints: Vec::new(),
        }
    }

    /// Bring the cache to `shape`.
    pub(super) fn at(&mut self, model: &SScape, shape: &[f64]) -> &Shaped {
        if self.v.is_empty() || self.shape != shape {
            self.shape = shape.to_vec();
            self.v = model.shaped(shape);
            self.joints = model.joints(shape);
        }
        self
    }
}

/// Per frame, the memory [`normal_equations`] keeps across iterations: the Jacobian (a
/// 6.5k-vertex, 100-component one is 12 MB), the stacked rows M and the frame's MᵀM.
#[derive(Default)]
pub(super) struct FrameBuffers {
    pub(super) jac: Jacobian,
    pub(super) m: Vec<f64>,
    pub(super) hf: Vec<f64>,
    /// The frame's gradient, by its Jacobian's columns.
    pub(super) g: Vec<f64>,
}

/// The Gauss-Newton matrix and gradient of the data and landmark terms of every frame at
/// `state`, with the correspondences `pairs` held fixed (`lay.len()` square). The frames'
/// terms are formed in parallel and added in frame order (the same sums on any number of
/// threads).
#[allow(clippy::too_many_arguments)]
pub(super) fn normal_equations(
    model: &SScape,
    frames: &[FrameTarget],
    pairs: &[Pairs],
    state: &FitState,
    lay: &Layout,
    opts: &FitOptions,
    shaped: &mut Shaped,
    buffers: &mut [FrameBuffers],
    shape_free: bool,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = lay.len();
    // A stage that holds the shape needs no shape columns (hold_fixed would overwrite them):
    // the Jacobian is then taken against no coefficients and its columns start at the pose.
    let ks = if shape_free { state.shape.len() } else { 0 };
    let c = shaped.at(model, &state.shape);
    buffers
        .par_iter_mut()
        .zip(frames.par_iter().zip(pairs))
        .enumerate()
        .for_each(|(f, (buf, (fr, pr)))| {
            frame_normal_equations(model, fr, pr, state, f, opts, c, ks, buf);
        });
    let mut h = DMatrix::<f64>::zeros(n, n);
    let mut g = DVector::<f64>::zeros(n);
    for (f, buf) in buffers.iter().enumerate() {
        let cols = buf.g.len();
        let map: Vec<usize> = (0..cols).map(|c| lay.global(f, c + lay.k - ks)).collect();
        for (c, &x) in buf.g.iter().enumerate() {
            g[map[c]] += x;
        }
        for a in 0..cols {
            for b in 0..cols {
                h[(map[a], map[b])] += buf.hf[a + b * cols];
            }
        }
    }
    (h, g)
}

/// Frame `f`'s part of [`normal_equations`], by its Jacobian's columns (the first `ks`
/// shape coefficients, then the scale and the frame's pose): MᵀM into `buf.hf`, the
/// gradient into `buf.g`.
#[allow(clippy::too_many_arguments)]
pub(super) fn frame_normal_equations(
    model: &SScape,
    fr: &FrameTarget,
    pr: &Pairs,
    state: &FitState,
    f: usize,
    opts: &FitOptions,
    c: &Shaped,
    ks: usize,
    buf: &mut FrameBuffers,
) {
    let mut rows: Vec<u32> = pr.targets.iter().map(|t| t.0).collect();
    let mut quads: Vec<Quad> = pr.targets.iter().map(|t| t.1).collect();
    for &(v, l) in &fr.landmarks {
        rows.push(v);
        let mut q = Quad::zero();
        q.add(opts.landmark_weight, &l, &Vec3::zeros(), 1.0);
        quads.push(q);
    }
    let jac = &mut buf.jac;
    let pos = model.posed_with_jacobian_subset_from(
        &state.shape[..ks],
        &c.v,
        &c.joints,
        &state.pose_with_scale(f),
        Some(&rows),
        jac,
    );
    let cols = jac.cols;
    buf.g.clear();
    buf.g.resize(cols, 0.0);
    let g = &mut buf.g;
    // Each pair's term is |Lᵀ (v - A⁻¹b)|² with A = L Lᵀ (A is positive definite: every
    // pair has a point-to-point share), so the frame's Gauss-Newton matrix is MᵀM with M the
    // stacked rows Lᵀ J (3 per vertex): one matrix product.
    let rows3 = 3 * quads.len();
    // M column-major in a buffer kept across iterations (no fresh 10 MB each time); the loop
    // writes every entry, so the buffer is only sized, not cleared.
    let m = &mut buf.m;
    m.resize(rows3 * cols, 0.0);
    for (e, q) in quads.iter().enumerate() {
        let block = &jac.data[3 * e * cols..3 * (e + 1) * cols];
        let grad = q.a * pos[e] - q.b;
        let l =
            q.a.cholesky()
                .map(|c| c.l())
                .unwrap_or_else(nalgebra::Matrix3::zeros);
        for c in 0..cols {
            let (j0, j1, j2) = (block[c], block[cols + c], block[2 * cols + c]);
            let col = &mut m[c * rows3 + 3 * e..c * rows3 + 3 * e + 3];
            if j0 == 0.0 && j1 == 0.0 && j2 == 0.0 {
                col.fill(0.0);
                continue;
            }
            g[c] += j0 * grad.x + j1 * grad.y + j2 * grad.z;
            for (r, x) in col.iter_mut().enumerate() {
                *x = l[(0, r)] * j0 + l[(1, r)] * j1 + l[(2, r)] * j2;
            }
        }
    }
    gram(m, rows3, cols, &mut buf.hf);
}

/// `out` = MᵀM (`cols` square, column-major) of the column-major `rows` x `cols` matrix `m`.
/// The product is symmetric: only the blocks on and above the diagonal are multiplied
/// (matrixmultiply's dgemm on strided views), the rest is mirrored.
pub(super) fn gram(m: &[f64], rows: usize, cols: usize, out: &mut Vec<f64>) {
    const BLOCK: usize = 48;
    assert_eq!(m.len(), rows * cols);
    out.clear();
    out.resize(cols * cols, 0.0);
    for b0 in (0..cols).step_by(BLOCK) {
        let nb = BLOCK.min(cols - b0);
        for a0 in (0..=b0).step_by(BLOCK) {
            let na = BLOCK.min(cols - a0);
            // SAFETY: the views stay inside `m` (columns a0..a0+na and b0..b0+nb of `rows`
            // entries each) and `out` (rows a0.., columns b0.. of a cols x cols matrix).
            unsafe {
                matrixmultiply::dgemm(
                    na,
                    rows,
                    nb,
                    1.0,
                    m.as_ptr().add(a0 * rows),
                    rows as isize,
                    1,
                    m.as_ptr().add(b0 * rows),
                    1,
                    rows as isize,
                    0.0,
                    out.as_mut_ptr().add(a0 + b0 * cols),
                    1,
                    cols as isize,
                );
            }
        }
    }
    for b in 0..cols {
        for a in b + 1..cols {
            out[a + b * cols] = out[b + a * cols];
        }
    }
}

/// Hold the parameters that `free` (and `free_scale`) leave fixed: their rows and columns
/// of `h` become the identity's, their gradient 0, so the step leaves them.
pub(super) fn hold_fixed(
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
    lay: &Layout,
    free: Free,
    free_scale: bool,
) {
    let n = lay.len();
    let fixed: Vec<bool> = (0..n)
        .map(|i| match free {
            Free::All => i == lay.scale() && !free_scale,
            Free::Pose => i <= lay.scale(),
            Free::Rigid => !lay.is_rigid(i),
        })
        .collect();
    for i in 0..n {
        if fixed[i] {
            for j in 0..n {
                h[(i, j)] = 0.0;
                h[(j, i)] = 0.0;
            }
            h[(i, i)] = 1.0;
            g[i] = 0.0;
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn energy(
    model: &SScape,
    shaped: &mut Shaped,
    frames: &[FrameTarget],
    pairs: &[Pairs],
    s: &FitState,
    lay: &Layout,
    opts: &FitOptions,
    pw: &PriorWeights,
) -> f64 {
    let c = shaped.at(model, &s.shape);
    // Each frame's terms in parallel, added in frame order (the same sum on any number of
    // threads).
    let per_frame: Vec<f64> = frames
        .par_iter()
        .zip(pairs)
        .enumerate()
        .map(|(f, (fr, pr))| {
            let mut e = 0.0;
            let pos = model.posed_from(&c.v, &c.joints, &s.pose_with_scale(f));
            for (i, q) in &pr.targets {
                e += q.eval(&pos[*i as usize]);
            }
            for &(v, l) in &fr.landmarks {
                e += opts.landmark_weight * (pos[v as usize] - l).norm_squared();
            }
            for (&x, w) in s.poses[f].angles.iter().zip(&pw.angle) {
                e += w * x * x;
            }
            if f > 0 {
                for (&x0, &x1) in s.poses[f - 1].angles.iter().zip(&s.poses[f].angles) {
                    e += pw.coupling * (x1 - x0).powi(2);
                }
            }
            e
        })
        .collect();
    let mut e = 0.0;
    for x in per_frame {
        e += x;
    }
    for q in 0..lay.k {
        e += pw.shape[q] * s.shape[q] * s.shape[q];
    }
    e + pw.scale * (s.scale - 1.0).powi(2)
}

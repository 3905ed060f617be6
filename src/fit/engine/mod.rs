//! The fitting engine: Levenberg-Marquardt on the model's analytic Jacobians, inside an
//! iterative-closest-point loop.
//!
//! Energy, for frames f with poses θ_f, a shared shape φ (K components) and scale s:
//!
//! `E = Σ_f Σ_pairs ρ(|v_i(φ, s, θ_f) - q|²) + w_φ Σ_k φ_k² / λ_k + w_θ Σ angles² +
//!      ((s - 1) / σ_s)² + w_l Σ_landmarks |v_k - l|²`
//!
//! Pairs are model-to-data (each usable model vertex and its nearest data point) and
//! data-to-model (each data point and its nearest usable model vertex; this matters for
//! partial views); a pair counts only within the current distance gate and when normals
//! agree within 60 degrees. Usable vertices: a subsample of the template without the hands;
//! for a sensor frame also only those facing the sensor and not occluded (a splatted depth
//! buffer of the model's own vertices). ρ is a Geman-McClure-like reweighting (IRLS).
//! Pairs sharing a vertex are merged into one weighted residual (exact for the quadratic).

use crate::error::{Error, Result};
use crate::geometry::mesh::{Adjacency, VertexFaces};
use crate::geometry::nearest::PointIndex;
use crate::geometry::Vec3;
use crate::model::{Jacobian, Pose, Region, SScape};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

mod normal_equations;
mod options;
mod pairs;
mod priors;
mod silhouette;
mod target;
#[cfg(test)]
mod tests;

use normal_equations::*;
use pairs::*;
use priors::*;
use silhouette::*;

pub use options::{fit_space, FitOptions, FLOOR_BAND_MM};
pub use pairs::{usable_vertices, visible_from_origin, wrist_band, WRIST_BAND_MM};
pub use priors::{angle_limits, angle_sds, ANKLE_LIMIT_RAD};
pub use silhouette::{
    FREE_SPACE_EDGE_PX, FREE_SPACE_MARGIN_MM, FREE_SPACE_REACH_PX, OUTLINE_EDGE_PX,
    OUTLINE_GATE_PX, OUTLINE_SLACK_PX, OUTLINE_TRUNK_SLACK_PX,
};
pub use target::{depth_lattice_noise_mm, FrameTarget, PixelGrid};

/// What is being fitted: which parameter blocks are free.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Free {
    /// Global rotation and translation of each frame only.
    Rigid,
    /// Poses only (shape and scale fixed).
    Pose,
    /// Poses, shape and scale.
    All,
}

/// The parameters: a shared shape (K) and scale, one pose per frame.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FitState {
    pub shape: Vec<f64>,
    pub scale: f64,
    pub poses: Vec<Pose>,
}

impl FitState {
    fn pose_with_scale(&self, f: usize) -> Pose {
        Pose {
            scale: self.scale,
            ..self.poses[f].clone()
        }
    }
}

/// Summary of a fit.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FitReport {
    pub iterations: usize,
    pub energy: Vec<f64>,
    /// Mean distance (mm) of the matched model-to-data pairs at the end, per frame.
    pub mean_pair_mm: Vec<f64>,
    /// Matched pairs at the end, per frame.
    pub pairs: Vec<usize>,
    pub converged: bool,
    pub seconds: f64,
}

impl FitReport {
    /// `next`, a fit that went on from where this one stopped, appended: iterations, energies
    /// and times add up; the pairs and convergence are the last fit's.
    pub fn append(&mut self, next: FitReport) {
        self.iterations += next.iterations;
        self.energy.extend(next.energy);
        self.mean_pair_mm = next.mean_pair_mm;
        self.pairs = next.pairs;
        self.converged = next.converged;
        self.seconds += next.seconds;
    }
}

/// The parameter vector: `[shape (k) | scale | frame 0's pose (np) | frame 1's pose | ...]`,
/// each pose `[rotation (3) | translation (3) | angles]`.
struct Layout {
    k: usize,
    np: usize,
    frames: usize,
}

impl Layout {
    fn len(&self) -> usize {
        self.k + 1 + self.frames * self.np
    }
    /// Index of the scale.
    fn scale(&self) -> usize {
        self.k
    }
    /// Index of the first value of frame `f`'s pose (its rotation).
    fn pose(&self, f: usize) -> usize {
        self.k + 1 + f * self.np
    }
    /// Index of angle `a` of frame `f`'s pose.
    fn angle(&self, f: usize, a: usize) -> usize {
        self.pose(f) + 6 + a
    }
    /// Whether index `i` is a rotation or translation of some frame (the rigid part).
    fn is_rigid(&self, i: usize) -> bool {
        i > self.k && (i - self.pose(0)) % self.np < 6
    }
    /// Global index of local Jacobian column `c` of frame `f` (local: shape K | pose | scale).
    fn global(&self, f: usize, c: usize) -> usize {
        if c < self.k {
            c
        } else if c < self.k + self.np {
            self.pose(f) + (c - self.k)
        } else {
            self.scale()
        }
    }
}

/// Fit `state` to `frames` (one pose per frame, shared shape) in place.
pub fn fit(
    model: &SScape,
    frames: &[FrameTarget],
    state: &mut FitState,
    opts: &FitOptions,
    free: Free,
) -> Result<FitReport> {
    let t0 = std::time::Instant::now();
    if frames.len() != state.poses.len() {
        return Err(Error::invalid("one pose per frame is needed"));
    }
    let k = state.shape.len().min(model.n_components());
    state.shape.truncate(k);
    let np = model.n_pose();
    let lay = Layout {
        k,
        np,
        frames: frames.len(),
    };
    let usable = usable_vertices(model, opts.vertex_stride, opts.hands);
    let aids = PairAids::new(model, frames, &usable, opts, free);
    let pw = prior_weights(model, k, opts);
    let limits = angle_limits(model, opts);
    let mut report = FitReport::default();
    let mut mu = 1e-3;
    let mut last = f64::INFINITY;
    let mut shaped = Shaped::new();
    let mut buffers: Vec<FrameBuffers> = frames.iter().map(|_| FrameBuffers::default()).collect();
    for it in 0..opts.iterations.max(1) {
        let a = if opts.iterations > 1 {
            it as f64 / (opts.iterations - 1) as f64
        } else {
            1.0
        };
        let gate = opts.gate_start_mm + (opts.gate_end_mm - opts.gate_start_mm) * a;
        // 1. Correspondences for every frame at the current parameters.
        let c = shaped.at(model, &state.shape);
        let pairs: Vec<Pairs> = frames
            .par_iter()
            .enumerate()
            .map(|(f, fr)| {
                let pos = model.posed_from(&c.v, &c.joints, &state.pose_with_scale(f));
                correspondences(model, &pos, fr, &usable, gate, opts, &aids)
            })
            .collect();
        if pairs.iter().any(|p| p.targets.len() < 30) {
            return Err(Error::invalid(format!(
                "fit diverged or the data does not overlap the model: only {} matched vertices at iteration {it} (gate {gate:.0} mm)",
                pairs.iter().map(|p| p.targets.len()).min().unwrap_or(0)
            )));
        }
        // 2. Normal equations, the fixed parameters held.
        let (mut h, mut g) = normal_equations(
            model,
            frames,
            &pairs,
            state,
            &lay,
            opts,
            &mut shaped,
            &mut buffers,
            free == Free::All,
        );
        add_priors(&pw, state, &lay, &mut h, &mut g);
        hold_fixed(&mut h, &mut g, &lay, free, opts.free_scale);
        // 3. Levenberg-Marquardt step with the correspondences held fixed.
        let e0 = energy(model, &mut shaped, frames, &pairs, state, &lay, opts, &pw);
        let settings = crate::fit::lm::LmSettings {
            tries: 6,
            min_diag: 1e-6,
            ridge: 1e-9,
            min_mu: 1e-7,
            accept_equal: true,
        };
        let step = crate::fit::lm::lm_step(&h, &g, e0, &mut mu, &settings, |delta| {
            let trial = apply(state, delta, &lay, &limits);
            let e1 = energy(model, &mut shaped, frames, &pairs, &trial, &lay, opts, &pw);
            (trial, e1)
        });
        let accepted = step.is_some();
        if let Some((trial, e1)) = step {
            *state = trial;
            report.energy.push(e1);
        }
        report.iterations = it + 1;
        report.mean_pair_mm = pairs.iter().map(|p| p.mean_mm).collect();
        report.pairs = pairs.iter().map(|p| p.count).collect();
        let e = *report.energy.last().unwrap_or(&e0);
        if !accepted {
            report.energy.push(e0);
        }
        if it > 3 && (last - e).abs() < opts.tolerance * e.abs().max(1.0) && a >= 0.999 {
            report.converged = true;
            break;
        }
        last = e;
    }
    if !state
        .shape
        .iter()
        .chain(std::iter::once(&state.scale))
        .all(|x| x.is_finite())
    {
        return Err(Error::invalid("fit diverged: non-finite parameters"));
    }
    report.seconds = t0.elapsed().as_secs_f64();
    Ok(report)
}

fn apply(state: &FitState, d: &DVector<f64>, lay: &Layout, limits: &[f64]) -> FitState {
    let mut s = state.clone();
    for q in 0..lay.k {
        s.shape[q] += d[q];
    }
    s.scale += d[lay.scale()];
    for (f, p) in s.poses.iter_mut().enumerate() {
        let b = lay.pose(f);
        p.rotation += Vec3::new(d[b], d[b + 1], d[b + 2]);
        p.translation += Vec3::new(d[b + 3], d[b + 4], d[b + 5]);
        for (a, x) in p.angles.iter_mut().enumerate() {
            let l = limits.get(a).copied().unwrap_or(f64::INFINITY);
            *x = (*x + d[b + 6 + a]).clamp(-l, l);
        }
    }
    s
}

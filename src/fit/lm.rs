//! One Levenberg-Marquardt step, shared by the fit engine and the dense solver: damp the
//! Gauss-Newton matrix, solve, try the step, and raise the damping until one lowers the
//! energy.

use nalgebra::{DMatrix, DVector};

/// How a step is damped and accepted.
#[derive(Clone, Copy, Debug)]
pub struct LmSettings {
    /// Damped solves tried before giving up.
    pub tries: usize,
    /// The damping is `mu * max(H_ii, min_diag) + ridge` on each diagonal entry.
    pub min_diag: f64,
    pub ridge: f64,
    /// The smallest damping after an accepted step (`mu` shrinks by 0.3 then).
    pub min_mu: f64,
    /// Accept a step that keeps the energy equal (and finite), not only one that lowers it.
    pub accept_equal: bool,
}

/// One step from the linearisation `h`, `g` (Gauss-Newton matrix and gradient) at energy
/// `e0`: `trial(delta)` makes the trial parameters of a step and their energy. Returns the
/// accepted trial and its energy, or `None` when no damping in `s.tries` lowered it. `mu` is
/// raised tenfold after each rejected or unsolvable try and lowered after an accepted one.
pub fn lm_step<T>(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    e0: f64,
    mu: &mut f64,
    s: &LmSettings,
    mut trial: impl FnMut(&DVector<f64>) -> (T, f64),
) -> Option<(T, f64)> {
    for _ in 0..s.tries {
        let mut a = h.clone();
        for i in 0..a.nrows() {
            a[(i, i)] += *mu * h[(i, i)].max(s.min_diag) + s.ridge;
        }
        let Some(ch) = a.cholesky() else {
            *mu *= 10.0;
            continue;
        };
        let delta = ch.solve(&(-g));
        let (t, e1) = trial(&delta);
        let better = if s.accept_equal {
            e1.is_finite() && e1 <= e0
        } else {
            e1 < e0
        };
        if better {
            *mu = (*mu * 0.3).max(s.min_mu);
            return Some((t, e1));
        }
        *mu *= 10.0;
    }
    None
}

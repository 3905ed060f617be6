//! Solver comparison for the small dense fits: the engine's Levenberg-Marquardt (Gauss-Newton
//! normal equations on the analytic Jacobian) against argmin's L-BFGS (More-Thuente line
//! search) on the same energy, so that the choice of solver rests on figures
//! (`bodyfit bench`).

use crate::geometry::Vec3;
use crate::model::{Pose, SScape};
use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::{DMatrix, DVector};

/// Fit shape (in standard deviations) and pose to known target vertices (mm):
/// `E(x) = sum_i |v_i(x) - q_i|² + sum_k x_k²` over the shape coefficients.
pub struct DenseFit<'a> {
    pub model: &'a SScape,
    pub targets: Vec<Vec3>,
    pub k: usize,
}

impl DenseFit<'_> {
    fn unpack(&self, x: &[f64]) -> (Vec<f64>, Pose) {
        let shape: Vec<f64> = (0..self.k)
            .map(|q| x[q] * self.model.eigenvalues[q].sqrt())
            .collect();
        let pose = Pose::from_vec(&x[self.k..], 1.0).expect("finite");
        (shape, pose)
    }

    /// Energy at `x` = [shape sd (K) | pose (6 + J - 1)].
    pub fn energy(&self, x: &[f64]) -> f64 {
        let (s, p) = self.unpack(x);
        let v = self.model.posed(&s, &p);
        v.iter()
            .zip(&self.targets)
            .map(|(a, b)| (a - b).norm_squared())
            .sum::<f64>()
            + x[..self.k].iter().map(|z| z * z).sum::<f64>()
    }

    /// Energy, gradient and (when `with_h`) the Gauss-Newton matrix at `x`.
    pub fn linearise(&self, x: &[f64], with_h: bool) -> (f64, DVector<f64>, DMatrix<f64>) {
        let (s, p) = self.unpack(x);
        let (v, j) = self.model.posed_with_jacobian(&s, &p);
        let n = self.k + self.model.n_pose();
        let mut g = DVector::zeros(n);
        let mut h = if with_h {
            DMatrix::zeros(n, n)
        } else {
            DMatrix::zeros(0, 0)
        };
        let mut e = 0.0;
        let scale: Vec<f64> = (0..n)
            .map(|c| {
                if c < self.k {
                    self.model.eigenvalues[c].sqrt()
                } else {
                    1.0
                }
            })
            .collect();
        for (i, (a, b)) in v.iter().zip(&self.targets).enumerate() {
            let r = a - b;
            e += r.norm_squared();
            for row in 0..3 {
                let jr = &j.data[(3 * i + row) * j.cols..(3 * i + row + 1) * j.cols];
                for c in 0..n {
                    let jc = jr[c] * scale[c];
                    if jc == 0.0 {
                        continue;
                    }
                    g[c] += 2.0 * jc * r[row];
                    if with_h {
                        for d in c..n {
                            h[(c, d)] += 2.0 * jc * jr[d] * scale[d];
                        }
                    }
                }
            }
        }
        if with_h {
            for c in 0..n {
                for d in 0..c {
                    h[(c, d)] = h[(d, c)];
                }
            }
        }
        for q in 0..self.k {
            e += x[q] * x[q];
            g[q] += 2.0 * x[q];
            if with_h {
                h[(q, q)] += 2.0;
            }
        }
        (e, g, h)
    }

    /// The engine's way: damped Gauss-Newton steps until the energy stops falling.
    pub fn solve_lm(&self, x0: &[f64], max_iter: usize) -> (Vec<f64>, usize) {
        let mut x = x0.to_vec();
        let mut mu = 1e-3;
        let mut it = 0;
        while it < max_iter {
            it += 1;
            let (e, g, h) = self.linearise(&x, true);
            let settings = crate::fit::lm::LmSettings {
                tries: 8,
                min_diag: 1e-9,
                ridge: 0.0,
                min_mu: 1e-9,
                accept_equal: false,
            };
            let step = crate::fit::lm::lm_step(&h, &g, e, &mut mu, &settings, |d| {
                let trial: Vec<f64> = x.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
                let e1 = self.energy(&trial);
                (trial, e1)
            });
            let mut done = true;
            if let Some((trial, e1)) = step {
                done = (e - e1) < 1e-10 * e;
                x = trial;
            }
            if done {
                break;
            }
        }
        (x, it)
    }

    /// argmin's L-BFGS (memory 7, More-Thuente line search).
    pub fn solve_lbfgs(&self, x0: &[f64], max_iter: u64) -> (Vec<f64>, u64) {
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), 7);
        let res = Executor::new(Problem(self), solver)
            .configure(|s| s.param(x0.to_vec()).max_iters(max_iter))
            .run();
        match res {
            Ok(r) => {
                let it = r.state().get_iter();
                (
                    r.state()
                        .get_best_param()
                        .cloned()
                        .unwrap_or_else(|| x0.to_vec()),
                    it,
                )
            }
            Err(_) => (x0.to_vec(), 0),
        }
    }
}

struct Problem<'a, 'b>(&'a DenseFit<'b>);

impl CostFunction for Problem<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.0.energy(x))
    }
}

impl Gradient for Problem<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Vec<f64>) -> Result<Vec<f64>, argmin::core::Error> {
        Ok(self.0.linearise(x, false).1.iter().copied().collect())
    }
}

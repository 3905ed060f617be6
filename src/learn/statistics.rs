//! Shape-space statistics (Styner et al. 2003, paper §4.2): compactness, generalization and
//! specificity, each as a curve over the number of components.
//!
//! **Generalization** is leave-one-out: for each of the N aligned training meshes, the space
//! learned from the other N - 1 reconstructs it, and the error is its mean per-vertex
//! Euclidean distance (mm). Refitting N PCAs is O(N^4); instead, with the full data's PCA
//! scores `z_j` (coordinates in the eigenbasis `Q`, 3V x r), the covariance of the data
//! without sample i is, in those coordinates,
//!
//! ```text
//! S_-i = diag(g) - N/(N-1) z_i z_i^T          (g: the eigenvalues times N, i.e. Z^T Z)
//! ```
//!
//! a diagonal minus a rank-one term, whose eigenvalues solve the secular equation
//! `1 = c sum_p z_ip^2 / (g_p - mu)` (one root in each interval `[g_p+1, g_p]`, found by
//! bisection) with eigenvectors `(diag(g) - mu)^-1 z_i`. The left-out sample relative to the
//! reduced mean is `N/(N-1) z_i`; its residual after projecting on the leading k eigenvectors
//! is mapped back through `Q` for the per-vertex distances. Cost per sample: O(r K) for the
//! eigenpairs and one 3V x r x K product, so N = 1000 at K = 50 takes seconds, not days.
//!
//! **Specificity**: random shapes from the model's Gaussian (coefficients ~ N(0, lambda_k)),
//! each compared with its nearest training mesh (mean per-vertex distance, mm). The nearest
//! mesh is chosen by squared distance, computed exactly in PCA coordinates, and then scored
//! with the per-vertex metric.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::SScape;
use nalgebra::DMatrix;

/// The full PCA of aligned meshes, kept in the form the statistics need.
struct FullPca {
    /// Mean, 3V.
    mean: Vec<f64>,
    /// Eigenbasis Q, 3V x r (orthonormal columns), descending eigenvalues.
    q: DMatrix<f64>,
    /// Scores Z, N x r (`x_j - mean = Q z_j`).
    z: DMatrix<f64>,
    /// `g_p = sum_j z_jp^2` (N times the variance).
    g: Vec<f64>,
}

fn full_pca(meshes: &[Vec<Vec3>]) -> Result<FullPca> {
    let n = meshes.len();
    if n < 3 {
        return Err(Error::invalid("shape statistics need at least 3 meshes"));
    }
    let v = meshes[0].len();
    if meshes.iter().any(|m| m.len() != v) {
        return Err(Error::invalid("meshes differ in vertex count"));
    }
    let c = 3 * v;
    let mut x = DMatrix::<f64>::zeros(n, c);
    for (j, m) in meshes.iter().enumerate() {
        for (i, p) in m.iter().enumerate() {
            for d in 0..3 {
                x[(j, 3 * i + d)] = p[d];
            }
        }
    }
    let mean: Vec<f64> = (0..c).map(|k| x.column(k).mean()).collect();
    for (k, &m) in mean.iter().enumerate() {
        x.column_mut(k).add_scalar_mut(-m);
    }
    let gram = &x * x.transpose();
    let eig = nalgebra::SymmetricEigen::new(gram);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let top = eig.eigenvalues[order[0]].max(1e-300);
    let keep: Vec<usize> = order
        .into_iter()
        .filter(|&k| eig.eigenvalues[k] > 1e-10 * top)
        .collect();
    let r = keep.len();
    let mut vsel = DMatrix::<f64>::zeros(n, r);
    let mut g = Vec::with_capacity(r);
    for (col, &k) in keep.iter().enumerate() {
        vsel.set_column(col, &eig.eigenvectors.column(k));
        g.push(eig.eigenvalues[k]);
    }
    // Q = X^T V G^-1/2; Z = V G^1/2.
    let mut q = x.transpose() * &vsel;
    let mut z = vsel;
    for (col, &gp) in g.iter().enumerate() {
        let s = gp.sqrt();
        q.column_mut(col).scale_mut(1.0 / s);
        z.column_mut(col).scale_mut(s);
    }
    Ok(FullPca { mean, q, z, g })
}

/// Mean per-vertex Euclidean length of a 3V residual.
fn mean_vertex_norm(r: &[f64]) -> f64 {
    r.chunks_exact(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .sum::<f64>()
        / (r.len() / 3) as f64
}

/// Leading `k` eigenpairs of `diag(g) - c w w^T` (g descending, c > 0): eigenvalues
/// descending and unit eigenvectors (length r each).
fn downdated_eigenpairs(g: &[f64], w: &[f64], c: f64, k: usize) -> Vec<(f64, Vec<f64>)> {
    let r = g.len();
    let scale = g[0].abs().max(1e-300);
    let tiny = 1e-13 * scale;
    let mut out = Vec::with_capacity(k);
    for q in 0..k.min(r) {
        // Deflation: no coupling to this direction, or a repeated eigenvalue.
        if c * w[q] * w[q] <= tiny * 1e-6 {
            let mut e = vec![0.0; r];
            e[q] = 1.0;
            out.push((g[q], e));
            continue;
        }
        let f =
            |mu: f64| -> f64 { 1.0 - c * (0..r).map(|p| w[p] * w[p] / (g[p] - mu)).sum::<f64>() };
        // The root lies in (g[q+1], g[q]); f falls from +inf at g[q+1]+ to -inf at g[q]-.
        let lo0 = if q + 1 < r {
            g[q + 1]
        } else {
            g[q] - c * w.iter().map(|x| x * x).sum::<f64>()
        };
        let (mut lo, mut hi) = (lo0, g[q]);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if f(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let mu = 0.5 * (lo + hi);
        let mut e: Vec<f64> = (0..r)
            .map(|p| {
                let d = g[p] - mu;
                if d.abs() < 1e-300 {
                    0.0
                } else {
                    w[p] / d
                }
            })
            .collect();
        let n = e.iter().map(|x| x * x).sum::<f64>().sqrt();
        e.iter_mut().for_each(|x| *x /= n);
        out.push((mu, e));
    }
    out
}

/// Leave-one-out generalization of spaces learned from `meshes` (aligned, template
/// topology, mm): entry k (0..=max_k) is the mean per-vertex error (mm) of reconstructing
/// each mesh with k components of the space learned from the others, averaged over meshes.
pub fn generalization(meshes: &[Vec<Vec3>], max_k: usize) -> Result<Vec<f64>> {
    let p = full_pca(meshes)?;
    let n = meshes.len();
    let r = p.g.len();
    let kmax = max_k.min(r).min(n - 2);
    let c = n as f64 / (n as f64 - 1.0);
    use rayon::prelude::*;
    let per: Vec<Vec<f64>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let zi: Vec<f64> = (0..r).map(|q| p.z[(i, q)]).collect();
            let pairs = downdated_eigenpairs(&p.g, &zi, c, kmax);
            let y: Vec<f64> = zi.iter().map(|v| v * c).collect();
            // Residuals for k = 0..=kmax in Z coordinates (r x (kmax+1)), then through Q.
            let mut rho = DMatrix::<f64>::zeros(r, kmax + 1);
            let mut cur = y.clone();
            rho.set_column(0, &nalgebra::DVector::from_column_slice(&cur));
            for (k, (_, e)) in pairs.iter().enumerate() {
                let a: f64 = e.iter().zip(&y).map(|(u, v)| u * v).sum();
                for (cv, ev) in cur.iter_mut().zip(e) {
                    *cv -= a * ev;
                }
                rho.set_column(k + 1, &nalgebra::DVector::from_column_slice(&cur));
            }
            let res = &p.q * rho;
            (0..=kmax)
                .map(|k| mean_vertex_norm(res.column(k).as_slice()))
                .collect()
        })
        .collect();
    Ok((0..=kmax)
        .map(|k| per.iter().map(|v| v[k]).sum::<f64>() / n as f64)
        .collect())
}

/// Leave-one-out generalization by refitting a PCA for every left-out mesh (O(N^4); for
/// checking [`generalization`] on small sets).
pub fn generalization_brute_force(meshes: &[Vec<Vec3>], max_k: usize) -> Result<Vec<f64>> {
    let n = meshes.len();
    let kmax = max_k.min(n - 2);
    let mut sum = vec![0.0; kmax + 1];
    for i in 0..n {
        let rest: Vec<Vec<Vec3>> = (0..n)
            .filter(|&j| j != i)
            .map(|j| meshes[j].clone())
            .collect();
        let p = full_pca(&rest)?;
        let x: Vec<f64> = meshes[i].iter().flat_map(|v| v.iter().copied()).collect();
        let mut res: Vec<f64> = x.iter().zip(&p.mean).map(|(a, b)| a - b).collect();
        sum[0] += mean_vertex_norm(&res);
        for k in 0..kmax {
            let col = p.q.column(k);
            let a: f64 = col.iter().zip(&res).map(|(u, v)| u * v).sum();
            for (rv, u) in res.iter_mut().zip(col.iter()) {
                *rv -= a * u;
            }
            sum[k + 1] += mean_vertex_norm(&res);
        }
    }
    Ok(sum.into_iter().map(|s| s / n as f64).collect())
}

/// Specificity of `model`: `samples` random shapes per component count k = 1..=max_k (the
/// first k coefficients of one draw per sample, N(0, lambda)), each scored by its mean
/// per-vertex distance (mm) to the nearest of `meshes` (aligned to the model's mean).
/// Entry k - 1 is the mean over samples for k components.
pub fn specificity(
    model: &SScape,
    meshes: &[Vec<Vec3>],
    max_k: usize,
    samples: usize,
    seed: u64,
) -> Result<Vec<f64>> {
    let nv = model.n_vertices();
    let c = 3 * nv;
    let kmax = max_k.min(model.n_components());
    if meshes.is_empty() || meshes.iter().any(|m| m.len() != nv) {
        return Err(Error::invalid(format!(
            "specificity needs meshes of {nv} vertices"
        )));
    }
    // Training meshes relative to the model's mean, in its basis: coordinates (N x K) and
    // the squared norm of what the basis does not hold.
    let data: Vec<Vec<f64>> = meshes
        .iter()
        .map(|m| m.iter().flat_map(|p| p.iter().copied()).collect())
        .collect();
    let coords: Vec<(Vec<f64>, f64)> = data
        .iter()
        .map(|x| {
            let d: Vec<f64> = x.iter().zip(&model.mean).map(|(a, b)| a - b).collect();
            let a: Vec<f64> = (0..kmax)
                .map(|k| {
                    let b = &model.basis[k * c..(k + 1) * c];
                    b.iter().zip(&d).map(|(u, v)| f64::from(*u) * v).sum()
                })
                .collect();
            let total: f64 = d.iter().map(|v| v * v).sum();
            let held: f64 = a.iter().map(|v| v * v).sum();
            (a, (total - held).max(0.0))
        })
        .collect();
    use rayon::prelude::*;
    let per: Vec<Vec<f64>> = (0..samples)
        .into_par_iter()
        .map(|s| {
            let mut rng =
                crate::rng::Rng::new(seed ^ (s as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
            let a: Vec<f64> = (0..kmax)
                .map(|k| rng.normal() * model.eigenvalues[k].sqrt())
                .collect();
            let mut shape = model.mean.clone();
            // Squared distance to each training mesh, updated as components are added:
            // ||sum_q<k a_q b_q - d_j||^2 = sum_q<k (a_q - t_jq)^2 + sum_q>=k t_jq^2 + rest_j.
            let mut d2: Vec<f64> = coords
                .iter()
                .map(|(t, rest)| t.iter().map(|v| v * v).sum::<f64>() + rest)
                .collect();
            let mut out = Vec::with_capacity(kmax);
            for k in 0..kmax {
                let b = &model.basis[k * c..(k + 1) * c];
                for (sv, u) in shape.iter_mut().zip(b) {
                    *sv += a[k] * f64::from(*u);
                }
                for (dj, (t, _)) in d2.iter_mut().zip(&coords) {
                    *dj += (a[k] - t[k]).powi(2) - t[k] * t[k];
                }
                let j = (0..d2.len())
                    .min_by(|&x, &y| d2[x].total_cmp(&d2[y]))
                    .unwrap_or(0);
                let res: Vec<f64> = shape.iter().zip(&data[j]).map(|(u, v)| u - v).collect();
                out.push(mean_vertex_norm(&res));
            }
            out
        })
        .collect();
    Ok((0..kmax)
        .map(|k| per.iter().map(|v| v[k]).sum::<f64>() / samples.max(1) as f64)
        .collect())
}

/// Compactness: the fraction of the total variance held by the first k components, k = 1..=K.
pub fn compactness(model: &SScape) -> Vec<f64> {
    let total: f64 = model.eigenvalues.iter().sum::<f64>().max(1e-300);
    let mut acc = 0.0;
    model
        .eigenvalues
        .iter()
        .map(|l| {
            acc += l;
            acc / total
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meshes(n: usize, v: usize, seed: u64) -> Vec<Vec<Vec3>> {
        let mut rng = crate::rng::Rng::new(seed);
        let basis: Vec<Vec<Vec3>> = (0..6)
            .map(|_| {
                (0..v)
                    .map(|_| Vec3::new(rng.normal(), rng.normal(), rng.normal()))
                    .collect()
            })
            .collect();
        (0..n)
            .map(|_| {
                let a: Vec<f64> = (0..6)
                    .map(|k| rng.normal() * (6.0 - k as f64) * 5.0)
                    .collect();
                (0..v)
                    .map(|i| {
                        let mut p = Vec3::new(i as f64, (i * i % 7) as f64, 0.0);
                        for k in 0..6 {
                            p += basis[k][i] * a[k];
                        }
                        p + Vec3::new(rng.normal(), rng.normal(), rng.normal()) * 0.3
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn leave_one_out_equals_brute_force() {
        let m = meshes(14, 40, 5);
        let fast = generalization(&m, 12).unwrap();
        let slow = generalization_brute_force(&m, 12).unwrap();
        assert_eq!(fast.len(), slow.len());
        for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
            assert!((a - b).abs() <= 1e-6 * b.max(1e-9), "k={k}: {a} vs {b}");
        }
        // More components generalize better.
        assert!(fast[6] < 0.5 * fast[0]);
    }
}

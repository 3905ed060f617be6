//! Posture normalization, WSX variant (after Wuhrer, Shu & Xi 2012, "Posture invariant
//! statistical shape analysis using Laplace operator"; paper §3.4): the mean mesh is given the
//! registered mesh's *localized* (rotation-invariant, hence posture-invariant) coordinates,
//! which yields that body's shape in the mean's posture. Two formulations are implemented:
//!
//! **[`normalize_wsx`] (`normalize --method wsx`): per-triangle stretches, first order.**
//! For each triangle k, the deformation gradient from the mean's triangle to the body's,
//! `T_k = [e1' e2' n'] [e1 e2 n]^-1` (edges and scaled normal, as in deformation transfer),
//! is split by polar decomposition `T_k = R_k S_k`: `R_k` the local rotation (posture), `S_k`
//! the symmetric stretch (local shape), which is invariant to any rotation of the body's
//! triangle. The result x minimises
//! `sum_k sum_(i,j) in k |(x_j - x_i) - S_k (m_j - m_i)|^2 + lambda sum_i |x_i - m_i|^2`:
//! the mean's edges stretched as the body's, in the mean's orientation (posture).
//!
//! **[`normalize_wsx_laplacian`] (`--method wsx-laplacian`): localized Laplacian coordinates,
//! second order**, the representation of the paper's WSX: `(L x)_i = x_i - mean_j x_j` (uniform
//! Laplacian) expressed in a local frame per vertex (`[e1 e2 n]`: normal, first one-ring edge
//! in the tangent plane), `d_i = F_i(y)^T (L y)_i`; the result minimises
//! `sum_i |(L x)_i - F_i(m) d_i|^2 + lambda sum_i |x_i - m_i|^2`. Measured on a posed body
//! (tests/population.rs) it barely moves away from the mean: the rotated Laplacian field is
//! not the Laplacian of any mesh, and integrating it twice drifts at low frequencies unless
//! `lambda` holds it to the mean. The first-order form integrates once and is the default.
//!
//! Both are one sparse Cholesky (faer) for the three coordinates; the frames are the mean's
//! and are not re-estimated (re-estimating them converges back to the body's own posture).

use crate::error::{Error, Result};
use crate::geometry::mesh::{vertex_normals, Adjacency, Vec3};
use crate::learn::sparse::{
    check_same_topology, columns_to_points, solve_spd3, uniform_laplacian_at,
};

/// The checks both methods make: same vertex count, finite, a positive anchor weight.
fn check_inputs(mean: &[Vec3], mesh: &[Vec3], o: &WsxOptions) -> Result<()> {
    check_same_topology(mean.len(), mesh, "posture normalization (wsx)")?;
    if !(o.anchor_weight > 0.0 && o.anchor_weight.is_finite()) {
        return Err(Error::invalid("wsx: the anchor weight must be positive"));
    }
    Ok(())
}

/// Options of [`normalize_wsx`] and [`normalize_wsx_laplacian`].
#[derive(Clone, Debug)]
pub struct WsxOptions {
    /// Weight of the pull towards the mean mesh (per vertex, relative to the Laplacian rows).
    pub anchor_weight: f64,
}

impl Default for WsxOptions {
    fn default() -> Self {
        WsxOptions {
            anchor_weight: 1e-5,
        }
    }
}

/// The local frames `[e1, e2, n]` (columns) of every vertex of `x` (see the module docs).
pub fn local_frames(
    x: &[Vec3],
    faces: &[[u32; 3]],
    adj: &Adjacency,
) -> Vec<nalgebra::Matrix3<f64>> {
    let normals = vertex_normals(x, faces);
    (0..x.len())
        .map(|i| {
            let n = normals[i];
            let nb = adj.of(i);
            let mut e1 = Vec3::zeros();
            for &j in nb {
                let e = x[j as usize] - x[i];
                let t = e - n * n.dot(&e);
                if t.norm() > 1e-12 {
                    e1 = t.normalize();
                    break;
                }
            }
            if e1 == Vec3::zeros() || n.norm() < 0.5 {
                return nalgebra::Matrix3::identity();
            }
            let e2 = n.cross(&e1);
            nalgebra::Matrix3::from_columns(&[e1, e2, n])
        })
        .collect()
}

/// The body of `mesh` (N vertices, template topology, mm, any posture) in the posture of
/// `mean` (N, mm) with `faces` (F), by localized Laplacian coordinates (module docs).
pub fn normalize_wsx_laplacian(
    mean: &[Vec3],
    faces: &[[u32; 3]],
    mesh: &[Vec3],
    o: &WsxOptions,
) -> Result<Vec<Vec3>> {
    let n = mean.len();
    check_inputs(mean, mesh, o)?;
    let adj = Adjacency::from_faces(n, faces);
    let fb = local_frames(mesh, faces, &adj);
    let fm = local_frames(mean, faces, &adj);
    let lb: Vec<Vec3> = (0..n)
        .map(|i| uniform_laplacian_at(mesh, &adj, i))
        .collect();
    // Targets: the body's localized coordinates in the mean's frames.
    let target: Vec<Vec3> = (0..n)
        .map(|i| fm[i] * (fb[i].transpose() * lb[i]))
        .collect();
    // Normal equations (L^T L + lambda I) x = L^T target + lambda mean, from the rows of L.
    let mut trip = Vec::new();
    let mut b = vec![0.0; 3 * n];
    let lam = o.anchor_weight;
    for i in 0..n {
        let nb = adj.of(i);
        let mut row: Vec<(usize, f64)> = vec![(i, 1.0)];
        if !nb.is_empty() {
            let w = -1.0 / nb.len() as f64;
            row.extend(nb.iter().map(|&j| (j as usize, w)));
        }
        for &(c1, v1) in &row {
            for d in 0..3 {
                b[d * n + c1] += v1 * target[i][d];
            }
            for &(c2, v2) in &row {
                trip.push((c1, c2, v1 * v2));
            }
        }
        trip.push((i, i, lam));
        for d in 0..3 {
            b[d * n + i] += lam * mean[i][d];
        }
    }
    solve_spd3(n, &trip, &mut b, "posture normalization (wsx)")?;
    Ok(columns_to_points(&b))
}

/// The body of `mesh` (N vertices, template topology, mm, any posture) in the posture of
/// `mean` (N, mm) with `faces` (F), by per-triangle stretches (see the module docs).
pub fn normalize_wsx(
    mean: &[Vec3],
    faces: &[[u32; 3]],
    mesh: &[Vec3],
    o: &WsxOptions,
) -> Result<Vec<Vec3>> {
    use nalgebra::Matrix3;
    check_inputs(mean, mesh, o)?;
    let n = mean.len();
    let frame = |p: &[Vec3], f: &[u32; 3]| -> Option<Matrix3<f64>> {
        let (a, b, c) = (p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]);
        let (e1, e2) = (b - a, c - a);
        let nn = e1.cross(&e2);
        let l = nn.norm();
        (l > 1e-12).then(|| Matrix3::from_columns(&[e1, e2, nn / l.sqrt()]))
    };
    let mut trip = Vec::new();
    let mut b = vec![0.0; 3 * n];
    for f in faces {
        let (Some(vm), Some(vb)) = (frame(mean, f), frame(mesh, f)) else {
            continue;
        };
        let Some(vmi) = vm.try_inverse() else {
            continue;
        };
        let t = vb * vmi;
        let svd = t.svd(true, true);
        let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
            continue;
        };
        let mut sig = svd.singular_values;
        if (u * vt).determinant() < 0.0 {
            sig[2] = -sig[2];
        }
        let s = vt.transpose() * Matrix3::from_diagonal(&sig) * vt;
        for (i, j) in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
            let (i, j) = (i as usize, j as usize);
            let tgt = s * (mean[j] - mean[i]);
            // (x_j - x_i - tgt)^2
            trip.extend([(i, i, 1.0), (j, j, 1.0), (i, j, -1.0), (j, i, -1.0)]);
            for d in 0..3 {
                b[d * n + j] += tgt[d];
                b[d * n + i] -= tgt[d];
            }
        }
    }
    for (i, m) in mean.iter().enumerate() {
        trip.push((i, i, o.anchor_weight));
        for d in 0..3 {
            b[d * n + i] += o.anchor_weight * m[d];
        }
    }
    solve_spd3(n, &trip, &mut b, "posture normalization (wsx)")?;
    Ok(columns_to_points(&b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tube() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        // A closed cylinder-like tube (rings of 12 around z, capped).
        let (rings, k) = (20usize, 12usize);
        let mut p = Vec::new();
        for r in 0..rings {
            for s in 0..k {
                let a = s as f64 / k as f64 * std::f64::consts::TAU;
                let rad = 40.0 + 10.0 * (r as f64 * 0.4).sin();
                p.push(Vec3::new(rad * a.cos(), rad * a.sin(), r as f64 * 20.0));
            }
        }
        let mut f = Vec::new();
        for r in 0..rings - 1 {
            for s in 0..k {
                let (a, b) = ((r * k + s) as u32, (r * k + (s + 1) % k) as u32);
                let (c, d) = (a + k as u32, b + k as u32);
                f.push([a, b, d]);
                f.push([a, d, c]);
            }
        }
        let bottom = p.len() as u32;
        p.push(Vec3::new(0.0, 0.0, -10.0));
        let top = p.len() as u32;
        p.push(Vec3::new(0.0, 0.0, (rings - 1) as f64 * 20.0 + 10.0));
        for s in 0..k {
            let (a, b) = (s as u32, ((s + 1) % k) as u32);
            f.push([bottom, b, a]);
            let base = ((rings - 1) * k) as u32;
            f.push([top, base + a, base + b]);
        }
        (p, f)
    }

    type Method = fn(&[Vec3], &[[u32; 3]], &[Vec3], &WsxOptions) -> Result<Vec<Vec3>>;

    #[test]
    fn same_posture_returns_the_body_and_a_rigid_motion_is_undone() {
        for method in [normalize_wsx as Method, normalize_wsx_laplacian as Method] {
            check(method);
        }
    }

    fn check(normalize_wsx: Method) {
        let (mean, faces) = tube();
        let weak_anchor = WsxOptions {
            anchor_weight: 1e-6,
        };
        let run =
            |mean: &[Vec3], mesh: &[Vec3]| normalize_wsx(mean, &faces, mesh, &weak_anchor).unwrap();
        let distances = |a: &[Vec3], b: &[Vec3]| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| (p - q).norm()).collect()
        };
        let max = |d: Vec<f64>| d.into_iter().fold(0.0, f64::max);
        // A "body": the mean widened, in the same posture.
        let body: Vec<Vec3> = mean
            .iter()
            .map(|p| Vec3::new(p.x * 1.1, p.y * 0.95, p.z))
            .collect();
        let x = run(&mean, &body);
        let err = distances(&x, &body).iter().sum::<f64>() / x.len() as f64;
        // Not exact: the anisotropic widening itself turns the frames a little.
        assert!(err < 3.0, "same posture: {err} mm");
        // The same body rotated and moved: localized coordinates do not change, so the
        // result is the body in the mean's placement.
        let r = nalgebra::Rotation3::from_euler_angles(0.4, -0.3, 1.1);
        let moved: Vec<Vec3> = body
            .iter()
            .map(|p| r * p + Vec3::new(300.0, -50.0, 20.0))
            .collect();
        let diff = max(distances(&run(&mean, &moved), &x));
        assert!(
            diff < 1e-6,
            "a rigid motion of the body changes the result by {diff} mm"
        );
        // The body itself as the mean: returned unchanged.
        let err = max(distances(&run(&body, &moved), &body));
        assert!(err < 1e-6, "own posture: {err} mm");
        // Wrong sizes and non-finite input are errors.
        assert!(normalize_wsx(&mean, &faces, &body[1..], &WsxOptions::default()).is_err());
        let mut bad = body.clone();
        bad[3].x = f64::NAN;
        assert!(normalize_wsx(&mean, &faces, &bad, &WsxOptions::default()).is_err());
    }
}

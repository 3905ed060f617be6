//! Absolute orientation: the similarity or rigid transform that best maps one set of
//! corresponding points onto another (Kabsch/Horn/Umeyama).

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use nalgebra::{Matrix3, SVD};

/// A similarity transform `x -> s R x + t`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    pub rotation: Matrix3<f64>,
    pub translation: Vec3,
    pub scale: f64,
}

impl Similarity {
    /// Apply to a point.
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        self.rotation * p * self.scale + self.translation
    }
}

/// The similarity (or, without `with_scale`, rigid transform) minimising
/// `sum_i w_i |s R src_i + t - dst_i|²` (Umeyama 1991; Horn's absolute orientation).
/// `src`, `dst`: corresponding points (>= 3, not collinear); `weights`: None for all 1.
pub fn absolute_orientation(
    src: &[Vec3],
    dst: &[Vec3],
    weights: Option<&[f64]>,
    with_scale: bool,
) -> Result<Similarity> {
    if src.len() != dst.len() || src.len() < 3 {
        return Err(Error::invalid(format!(
            "alignment needs >= 3 point pairs, got {} and {}",
            src.len(),
            dst.len()
        )));
    }
    let w = |i: usize| weights.map(|w| w[i]).unwrap_or(1.0);
    let wsum: f64 = (0..src.len()).map(w).sum();
    if wsum <= 0.0 {
        return Err(Error::invalid("alignment weights sum to zero"));
    }
    let cs = (0..src.len()).fold(Vec3::zeros(), |a, i| a + src[i] * w(i)) / wsum;
    let cd = (0..dst.len()).fold(Vec3::zeros(), |a, i| a + dst[i] * w(i)) / wsum;
    let mut cov = Matrix3::zeros();
    let mut var_s = 0.0;
    for i in 0..src.len() {
        let a = src[i] - cs;
        let b = dst[i] - cd;
        cov += b * a.transpose() * w(i);
        var_s += w(i) * a.norm_squared();
    }
    let svd = SVD::new(cov, true, true);
    let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
    let mut d = Matrix3::identity();
    if (u * vt).determinant() < 0.0 {
        d[(2, 2)] = -1.0;
    }
    let rotation = u * d * vt;
    let scale = if with_scale {
        let tr: f64 = (0..3).map(|k| svd.singular_values[k] * d[(k, k)]).sum();
        if var_s <= 0.0 {
            return Err(Error::invalid("alignment source points are all the same"));
        }
        tr / var_s
    } else {
        1.0
    };
    if !rotation.iter().all(|x| x.is_finite()) || !scale.is_finite() {
        return Err(Error::invalid(
            "alignment is degenerate (collinear or repeated points)",
        ));
    }
    Ok(Similarity {
        rotation,
        translation: cd - rotation * cs * scale,
        scale,
    })
}

//! Learning S-SCAPE shape spaces from registered meshes (paper §2.2, §4): generalized
//! Procrustes alignment, then PCA via the Gram matrix.

pub mod evaluate;
pub mod joints;
pub mod normalize;
pub mod pca;
pub mod procrustes;
pub mod sparse;
pub mod statistics;
pub mod wsx;

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::humanshape::{release_skeleton, RELEASE_CHAIN_ROOT};
use crate::model::sscape::{ModelInfo, SScapeParts};
use crate::model::SScape;

pub use crate::model::TemplateRig;

/// Learn a model with `n_components` from meshes in template topology (each T vertices,
/// mm, standard posture): Procrustes-align them (rotation + translation), PCA, and rig the
/// mean with the template's weights; joints are recomputed from the mean (min-weight rule)
/// and the 25-joint release skeleton is laid on them.
pub fn learn(
    meshes: &[Vec<Vec3>],
    rig: &TemplateRig,
    n_components: usize,
    info: ModelInfo,
) -> Result<SScape> {
    Ok(learn_with_joints(meshes, None, rig, n_components, info)?.0)
}

/// [`learn`], and when the meshes' joint centres are known (`joints`: per mesh, 25 release
/// joints in the mesh's own frame, mm) a learned joint regressor
/// ([`joints::fit_joint_regressor`]) instead of the min-weight rule. Also returns the
/// regressor's training error (min-weight rule, learned; mean joint distance, mm).
pub fn learn_with_joints(
    meshes: &[Vec<Vec3>],
    joints: Option<&[Vec<Vec3>]>,
    rig: &TemplateRig,
    n_components: usize,
    info: ModelInfo,
) -> Result<(SScape, Option<(f64, f64)>)> {
    if meshes.len() < 2 {
        return Err(Error::invalid(format!(
            "learning needs at least 2 meshes, got {}",
            meshes.len()
        )));
    }
    let t = rig.weights.len();
    if let Some((i, m)) = meshes.iter().enumerate().find(|(_, m)| m.len() != t) {
        return Err(Error::invalid(format!(
            "mesh {i} has {} vertices, the template {t}",
            m.len()
        )));
    }
    let aligned = procrustes::generalized_procrustes(meshes, 10, 1e-6)?;
    let pca = pca::pca(&aligned, n_components)?;
    // Joints from the mean with the min-weight rule: build once with provisional joints,
    // regress, then lay the skeleton on the regressed centres.
    // Provisional centres only need the release's co-located chains to coincide.
    let provisional: Vec<Vec3> = RELEASE_CHAIN_ROOT
        .iter()
        .map(|&r| Vec3::new(r as f64, 0.0, 0.0))
        .collect();
    let parts = |skeleton, regressor| SScapeParts {
        mean: pca.mean.clone(),
        basis: pca.basis.clone(),
        eigenvalues: pca.eigenvalues.clone(),
        faces: rig.faces.clone(),
        skeleton,
        weights: rig.weights.clone(),
        landmarks: rig.landmarks.clone(),
        regions: rig.regions.clone(),
        info: info.clone(),
        regressor,
    };
    let first = SScape::new(parts(release_skeleton(&provisional), None))?;
    let (regressor, fit) = match joints {
        Some(js) => {
            let f = joints::fit_joint_regressor(
                &first.regressor,
                &first.skeleton,
                meshes,
                js,
                400,
                400,
            )?;
            (
                Some(f.regressor),
                Some((f.mean_error_min_weight_mm, f.mean_error_mm)),
            )
        }
        None => (None, None),
    };
    let second = SScape::new(parts(release_skeleton(&provisional), regressor.clone()))?;
    let centres = second.joints(&[]);
    Ok((
        SScape::new(parts(release_skeleton(&centres), regressor))?,
        fit,
    ))
}

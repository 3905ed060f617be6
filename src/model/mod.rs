//! The S-SCAPE body model (above geometry and I/O): shape space, skeleton, skinning, the
//! forward pass with analytic Jacobians, the model file, and the import of the authors'
//! published models.

pub mod file;
pub mod humanshape;
pub mod pose;
pub mod skeleton;
pub mod sscape;
pub mod synthetic;

pub use file::{read_model, write_model};
pub use pose::Pose;
pub use sscape::{Jacobian, Region, SScape};

/// What a learned model inherits from its template (topology, rig, landmarks, regions).
#[derive(Clone, Debug)]
pub struct TemplateRig {
    pub faces: Vec<[u32; 3]>,
    pub weights: skeleton::SkinWeights,
    pub landmarks: Vec<(String, u32)>,
    pub regions: Vec<Region>,
}

impl TemplateRig {
    /// Take the topology, weights, landmarks and regions of a model.
    pub fn from_model(m: &SScape) -> TemplateRig {
        TemplateRig {
            faces: m.faces.clone(),
            weights: m.weights.clone(),
            landmarks: m.landmarks.clone(),
            regions: m.regions.clone(),
        }
    }
}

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

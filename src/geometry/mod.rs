//! Geometry at the bottom of the stack: triangle meshes and point clouds, normals, adjacency.
//!
//! Positions are millimetres unless a function says otherwise.

pub mod align;
pub mod bvh;
pub mod mesh;
pub mod nearest;
pub mod normals;
pub mod pca;
pub mod rotation;
pub mod section;

pub use mesh::{Mesh, Vec3};

//! Pictures: a small software renderer for meshes with per-vertex colours and point clouds
//! (an orbit camera, z-buffer), a line plot for cumulative error curves, and a built-in
//! bitmap font, so that reports render the same everywhere with no system fonts or GPU. The
//! viewer draws its 3D view with the same renderer.

pub mod font;
pub mod pictures;
pub mod plot;
pub mod raster;
pub mod scene;

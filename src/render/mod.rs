//! Pictures: a small software rasteriser for meshes with per-vertex colours (heat maps), a
//! line plot for cumulative error curves, and a built-in bitmap font, so that reports render
//! the same everywhere with no system fonts or GPU.

pub mod font;
pub mod pictures;
pub mod plot;
pub mod raster;

//! bodyfit: statistical 3D human body shape spaces (S-SCAPE) and body reconstruction from
//! depth sensors, after Pishchulin et al., "Building Statistical Shape Spaces for 3D Human
//! Modeling" (Pattern Recognition 2017).
//!
//! Layers, bottom to top: [`geometry`] and [`io`]; the body [`model`]; sensing, fitting,
//! registration and learning; the workflows as operations ([`ops`]); the viewer, the command
//! line (`src/main.rs` over `src/cli/`) and the Python package on top (ARCHITECTURE.md).
//! Units are millimetres inside the model unless a function says otherwise.

pub mod bench;
pub mod error;
pub mod fit;
pub mod geometry;
pub mod io;
pub mod landmarks;
pub mod learn;
pub mod makehuman;
pub mod measure;
pub mod model;
pub mod ops;
pub mod population;
pub mod progress;
pub mod register;
pub mod render;
pub mod rng;
pub mod sensor;
pub mod stats;
pub mod view;

pub use error::{Error, Result};

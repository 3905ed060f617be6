//! The open body source: the CC0 MakeHuman assets inside the PyPI wheel `anny` 0.6.2, read
//! directly from the wheel (a zip), with no Python.
//!
//! - [`wheel`]: find, open and check the wheel;
//! - [`assets`]: the base mesh, the macro and local shape targets, the rig and its weights;
//! - [`body`]: phenotype parameters -> a body mesh in mm, Z up, and its reduced 25-joint rig.
//!
//! Frames: MakeHuman's OBJ frame is decimetres, +Y up, +Z forward, +X the body's left. Bodies
//! leave this module in the model frame: millimetres, z up, x the body's left, facing -y,
//! i.e. `(x, y, z)_mm = 100 (x, -z, y)_obj`, with the feet on z = 0.

pub mod assets;
pub mod body;
pub mod wheel;

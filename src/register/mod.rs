//! Scan registration (paper §3): fit a template mesh to a scan so that every scan gets the
//! template's vertices in correspondence.
//!
//! - [`nrd`]: the per-vertex affine deformation energy and its exact sparse solve;
//! - [`quality`](mod@quality): the paper's quality measure of any registration against its scan;
//! - [`pipeline`]: one registration (landmark alignment, S-SCAPE initialisation, NRD passes);
//! - [`batch`]: many registrations from a manifest, parallel, resumable, sharded.

pub mod batch;
pub mod nrd;
pub mod pipeline;
pub mod quality;

pub use pipeline::{
    register, DataTerm, Init, RegisterOptions, Registration, Scan, Schedule, Solver, Template,
};
pub use quality::{quality, Quality};

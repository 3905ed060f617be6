//! Fitting the S-SCAPE model to data (above the model): one engine serves the depth
//! reconstruction (partial views from a sensor) and the laser-scan fit (full scans).
//!
//! - [`engine`]: ICP-style Levenberg-Marquardt over shape, scale and one pose per frame,
//!   with visibility-aware two-way correspondences, gating, a robust loss and priors;
//! - [`landmarks`]: landmarks placed on the data (depth frames or laser scans) paired with
//!   the model's, and the starting pose they give;
//! - [`segment`]: floor removal and person extraction from raw depth frames;
//! - [`cloud_grid`]: a depth camera's point cloud put back on its pixel grid (its
//!   silhouette), from its points' projections or given intrinsics;
//! - [`reconstruct`]: the Helten et al. protocol (front and back frame, independent fits,
//!   then a joint fit with one shared shape);
//! - [`evaluate`]: the ground truth (the same model fitted to a laser scan) and per-vertex
//!   errors, with reports and pictures;
//! - [`truth`]: the fit against the true body (surface distance, volume, girths) beside a
//!   trivial baseline.

pub mod cloud_grid;
pub mod engine;
pub mod evaluate;
pub mod landmarks;
pub mod lm;
pub mod reconstruct;
pub mod segment;
pub mod solvers;
pub mod truth;

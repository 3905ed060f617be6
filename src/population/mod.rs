//! The open population: a template of about 6,500 vertices derived from the MakeHuman body,
//! seeded population samplers, and exactly registered template-topology bodies.

pub mod dataset;
pub mod posture;
pub mod sampler;
pub mod template;

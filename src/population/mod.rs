//! The open population: a template of about 6,500 vertices derived from the MakeHuman body,
//! seeded population samplers, exactly registered template-topology bodies, and the
//! recorder (`capture`) that films them with the virtual sensors (fixtures, validation).

pub mod ansur;
pub mod calibrate;
pub mod capture;
pub mod dataset;
pub mod posture;
pub mod sampler;
pub mod template;

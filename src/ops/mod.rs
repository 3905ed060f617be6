//! Workflows as library operations: typed inputs in, typed (serde) reports out, nothing
//! printed. Each operation that writes a result directory defines its layout (`files`)
//! next to its report type. The command line (`src/cli/`) and the Python package
//! (`python/`) call them and print or convert the results, so both give the same numbers.

pub mod ansur;
pub mod bootstrap;
pub mod demo;
pub mod evaluate;
pub mod experiment;
pub mod measure;
pub mod population;
pub mod reconstruct;
pub mod register;
pub mod validate;

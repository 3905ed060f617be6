//! Workflows as library operations: typed inputs in, typed results out, nothing printed or
//! written. The command line (`src/main.rs`, `src/cmd_*.rs`) and the Python package
//! (`python/`) call them and write, print or convert the results, so both give the same
//! numbers.

pub mod reconstruct;

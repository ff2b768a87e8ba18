//! Application edge: the command line, headless rendering and benchmarks.

pub mod bench;
pub mod cli;
pub mod headless;
pub mod profile_cmd;

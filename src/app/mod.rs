//! Application edge: CLI commands.

pub mod profile_cmd;

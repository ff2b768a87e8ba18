//! Application edge: CLI commands.

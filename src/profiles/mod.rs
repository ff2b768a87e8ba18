//! Physics on the CPU: diffusion profiles, sum-of-Gaussians fitting, Monte Carlo reference.
//! No Vulkan types here.

pub mod presets;
pub mod rd;

//! Lucent: a real-time renderer for translucent materials on Vulkan.

pub mod app;
pub mod profiles;
pub mod render;
pub mod scene;
pub mod vk;

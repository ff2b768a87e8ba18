//! The Vulkan layer: the only place with `unsafe`. Every object here has one owner that destroys
//! it in `Drop`; every child object holds an `Arc<Context>` so the device outlives it.

pub mod buffer;
pub mod commands;
pub mod context;
pub mod error;
pub mod image;
pub mod pipeline;
pub mod sync;

pub use ash::vk as raw;
pub use buffer::{Buffer, MemoryLocation};
pub use commands::{Descriptor, Frame, Recorder};
pub use context::{Context, ContextOptions, DeviceInfo, ValidationLog};
pub use error::{VkError, VkResult};
pub use image::{Image, ImageDesc, Sampler, SamplerKind};
pub use pipeline::{BindingKind, GraphicsDesc, Pipeline, PipelineLayout, VertexAttr};
pub use sync::{transition, ImageState, Transition, Usage};

/// SPIR-V of every shader in `glsl/`, compiled by build.rs.
pub mod shaders {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

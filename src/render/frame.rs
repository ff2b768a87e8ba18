//! Frames in flight and where a frame goes.
//!
//! Each of the `FRAMES_IN_FLIGHT` slots owns what the host writes or reads while the GPU may still
//! run the other slot's frame: a command buffer with its fence and timestamp pools (`vk::Frame`)
//! and the frame-uniform buffer. Intermediate images (HDR, depth, technique maps) are shared: the
//! pass runner's barriers order frame N+1's writes after frame N's reads on the one queue.
//!
//! A frame is drawn into a colour target: an offscreen image (headless rendering, tests,
//! benchmarks) or a borrowed swapchain image. What follows tone mapping is the output stage:
//! readback to host-visible buffers, or the transition for presentation.

use std::sync::Arc;

use super::gpu_types::FrameUniforms;
use super::graph::DynPass;
use super::passes::tonemap::LDR_FORMAT;
use crate::vk::{raw, Buffer, Context, Frame, Image, ImageDesc, MemoryLocation, SubmitSync, VkError, VkResult};

pub const FRAMES_IN_FLIGHT: usize = 2;

/// Where a frame drawn with `Output::Swapchain` first uses its swapchain image (the blit): the
/// submission waits for the acquire semaphore at this stage.
pub const SWAPCHAIN_WAIT_STAGE: raw::PipelineStageFlags = raw::PipelineStageFlags::TRANSFER;

/// What one frame in flight owns.
pub struct FrameSlot {
    pub frame: Frame,
    pub uniforms: Buffer,
    /// Each vertex's bounce irradiance (`render::bounce`, one vec4 per vertex in the layout of
    /// `GpuScene::bounce_layout`; zeros without interreflection), written by the host when it
    /// changed (`write_bounce`).
    pub bounce: Buffer,
    /// Which of the renderer's bounce results `bounce` holds (0: none yet).
    bounce_generation: u64,
}

impl FrameSlot {
    /// `bounce_bytes`: the size of the bounce buffer.
    pub fn new(ctx: &Arc<Context>, index: usize, bounce_bytes: u64) -> VkResult<Self> {
        Ok(FrameSlot {
            bounce: Buffer::new(
                ctx,
                bounce_bytes,
                raw::BufferUsageFlags::STORAGE_BUFFER,
                MemoryLocation::CpuToGpu,
                &format!("frame{index}.bounce"),
            )?,
            bounce_generation: 0,
            frame: Frame::new(ctx, &format!("frame{index}"))?,
            uniforms: Buffer::new(
                ctx,
                std::mem::size_of::<FrameUniforms>() as u64,
                raw::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
                &format!("frame{index}.uniforms"),
            )?,
        })
    }

    /// Copies the renderer's bounce irradiance (result number `generation`, counting from 1)
    /// into this slot's buffer unless it holds it already: it changes only with the lights.
    /// The slot's frame must have finished.
    pub fn write_bounce(&mut self, data: &[[f32; 4]], generation: u64) -> VkResult<()> {
        if self.bounce_generation != generation {
            self.bounce.write(0, bytemuck::cast_slice(data))?;
            self.bounce_generation = generation;
        }
        Ok(())
    }
}

/// A submitted frame: wait for it with `Renderer::finish`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[must_use = "finish the frame to read its timings"]
pub struct FrameTicket {
    pub(crate) slot: usize,
}

/// Host-visible copies of a frame's colour target (RGBA8) and HDR target (RGBA16F).
pub struct Readback {
    pub width: u32,
    pub height: u32,
    pub ldr: Buffer,
    pub hdr: Buffer,
}

impl Readback {
    pub fn new(ctx: &Arc<Context>, width: u32, height: u32, name: &str) -> VkResult<Self> {
        let px = width as u64 * height as u64;
        let usage = raw::BufferUsageFlags::TRANSFER_DST;
        Ok(Readback {
            width,
            height,
            ldr: Buffer::new(ctx, px * 4, usage, MemoryLocation::GpuToCpu, &format!("{name}.ldr"))?,
            hdr: Buffer::new(ctx, px * 8, usage, MemoryLocation::GpuToCpu, &format!("{name}.hdr"))?,
        })
    }

    /// The tone-mapped image, RGBA8, rows top to bottom (valid after the frame finished).
    pub fn ldr_rgba8(&self) -> VkResult<Vec<u8>> {
        let px = (self.width * self.height) as usize;
        Ok(self.ldr.mapped()?[..px * 4].to_vec())
    }

    /// The linear HDR radiance, RGBA f32 (valid after the frame finished).
    pub fn hdr_rgba32f(&self) -> VkResult<Vec<f32>> {
        let px = (self.width * self.height) as usize;
        let half: &[u16] = bytemuck::cast_slice(&self.hdr.mapped()?[..px * 8]);
        Ok(half.iter().map(|h| half::f16::from_bits(*h).to_f32()).collect())
    }
}

/// An offscreen colour target with its readback buffers: what headless frames render into.
pub struct OffscreenTarget {
    pub color: Image,
    pub readback: Readback,
}

impl OffscreenTarget {
    pub fn new(ctx: &Arc<Context>, width: u32, height: u32, name: &str) -> VkResult<Self> {
        if width == 0 || height == 0 {
            return Err(VkError::Other("cannot render at zero size".into()));
        }
        use raw::ImageUsageFlags as U;
        let color = Image::new(
            ctx,
            ImageDesc::new_2d(width, height, LDR_FORMAT, U::COLOR_ATTACHMENT | U::TRANSFER_SRC),
            &format!("{name}.color"),
        )?;
        Ok(OffscreenTarget { color, readback: Readback::new(ctx, width, height, &format!("{name}.readback"))? })
    }

    /// This target as a frame target that is read back.
    pub fn frame_target(&self) -> FrameTarget<'_> {
        FrameTarget {
            color: &self.color,
            output: Output::Readback(&self.readback),
            overlay: None,
            sync: SubmitSync::default(),
            acquired: false,
        }
    }
}

/// What follows tone mapping.
pub enum Output<'a> {
    /// Copy the colour and HDR targets into these buffers.
    Readback(&'a Readback),
    /// Transition the colour target (a swapchain image) for presentation.
    Present,
    /// Leave the colour target as the last pass left it.
    Keep,
    /// Blit the colour target into `image`, a swapchain image of any size (scaled with a linear
    /// filter and converted to its format, so the colour target may have a lower resolution
    /// than the window), draw the overlay into `image` instead of the colour target, copy
    /// `image` into `capture` when given (a screenshot, in `image`'s format, read after the
    /// frame's fence), and transition `image` for presentation. `FrameTarget::acquired` then
    /// refers to `image`, whose first use waits at `SWAPCHAIN_WAIT_STAGE`.
    Swapchain { image: &'a Image, capture: Option<&'a Buffer> },
}

/// Where and how one frame is drawn.
pub struct FrameTarget<'a> {
    /// The colour target, the size of the renderer's output.
    pub color: &'a Image,
    pub output: Output<'a>,
    /// Drawn into the colour target after tone mapping (e.g. a user interface).
    pub overlay: Option<&'a dyn DynPass>,
    /// Semaphores of the submission (acquire and render-complete for a swapchain).
    pub sync: SubmitSync,
    /// The colour target was just acquired from a swapchain: its contents are undefined and its
    /// first use waits for the acquire semaphore (at the colour-attachment stage).
    pub acquired: bool,
}

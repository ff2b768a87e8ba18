//! 2D images (optionally layered / mipmapped) with one default view, and samplers.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::context::Context;
use super::error::{Check, VkError, VkResult};

#[derive(Clone, Copy, Debug)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub mip_levels: u32,
}

impl ImageDesc {
    pub fn new_2d(width: u32, height: u32, format: vk::Format, usage: vk::ImageUsageFlags) -> Self {
        ImageDesc { width, height, format, usage, mip_levels: 1 }
    }
}

pub struct Image {
    ctx: Arc<Context>,
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    allocation: Option<Allocation>,
    pub desc: ImageDesc,
    pub name: String,
}

pub fn is_depth(format: vk::Format) -> bool {
    matches!(format, vk::Format::D32_SFLOAT | vk::Format::D16_UNORM | vk::Format::D24_UNORM_S8_UINT | vk::Format::D32_SFLOAT_S8_UINT)
}

impl Image {
    pub fn new(ctx: &Arc<Context>, desc: ImageDesc, name: &str) -> VkResult<Image> {
        if desc.width == 0 || desc.height == 0 {
            return Err(VkError::Other(format!("image {name:?} has zero size {}x{}", desc.width, desc.height)));
        }
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(desc.mip_levels)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info; destroyed in Drop or below on failure.
        let raw = unsafe { ctx.device.create_image(&info, None) }.check("vkCreateImage")?;
        let requirements = unsafe { ctx.device.get_image_memory_requirements(raw) };
        let alloc = ctx.allocator.lock().unwrap().as_mut().expect("allocator alive").allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match alloc {
            Ok(a) => a,
            Err(source) => {
                unsafe { ctx.device.destroy_image(raw, None) };
                return Err(VkError::Alloc { name: name.to_string(), source });
            }
        };
        let bind = unsafe { ctx.device.bind_image_memory(raw, allocation.memory(), allocation.offset()) }.check("vkBindImageMemory");
        let view = bind.and_then(|_| {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(desc.format)
                .subresource_range(full_range(desc.format, desc.mip_levels));
            unsafe { ctx.device.create_image_view(&view_info, None) }.check("vkCreateImageView")
        });
        let view = match view {
            Ok(v) => v,
            Err(e) => {
                unsafe { ctx.device.destroy_image(raw, None) };
                let _ = ctx.allocator.lock().unwrap().as_mut().unwrap().free(allocation);
                return Err(e);
            }
        };
        ctx.set_name(raw, name);
        ctx.set_name(view, &format!("{name}.view"));
        Ok(Image { ctx: ctx.clone(), raw, view, allocation: Some(allocation), desc, name: name.to_string() })
    }

    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.desc.width, height: self.desc.height }
    }

    pub fn handle(&self) -> vk::Image {
        self.raw
    }

    pub fn view(&self) -> vk::ImageView {
        self.view
    }

    pub fn aspect(&self) -> vk::ImageAspectFlags {
        aspect_of(self.desc.format)
    }
}

pub(crate) fn aspect_of(format: vk::Format) -> vk::ImageAspectFlags {
    if is_depth(format) {
        vk::ImageAspectFlags::DEPTH
    } else {
        vk::ImageAspectFlags::COLOR
    }
}

pub(crate) fn full_range(format: vk::Format, mips: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange { aspect_mask: aspect_of(format), base_mip_level: 0, level_count: mips, base_array_layer: 0, layer_count: 1 }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the GPU is done with the image (see Buffer::drop); view before image.
        unsafe {
            self.ctx.device.destroy_image_view(self.view, None);
            self.ctx.device.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            if let Some(alloc) = self.ctx.allocator.lock().unwrap().as_mut() {
                let _ = alloc.free(a);
            }
        }
    }
}

/// An owned sampler.
pub struct Sampler {
    ctx: Arc<Context>,
    pub(crate) raw: vk::Sampler,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SamplerKind {
    /// Bilinear, clamp to edge, trilinear mips.
    LinearClamp,
    /// Bilinear, repeat (material textures).
    LinearRepeat,
    /// Nearest, clamp.
    NearestClamp,
    /// Depth comparison (LESS_OR_EQUAL) with bilinear PCF, border = lit.
    ShadowCompare,
}

impl Sampler {
    pub fn new(ctx: &Arc<Context>, kind: SamplerKind, name: &str) -> VkResult<Sampler> {
        let (filter, mode) = match kind {
            SamplerKind::LinearClamp => (vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_EDGE),
            SamplerKind::LinearRepeat => (vk::Filter::LINEAR, vk::SamplerAddressMode::REPEAT),
            SamplerKind::NearestClamp => (vk::Filter::NEAREST, vk::SamplerAddressMode::CLAMP_TO_EDGE),
            SamplerKind::ShadowCompare => (vk::Filter::LINEAR, vk::SamplerAddressMode::CLAMP_TO_BORDER),
        };
        let mut info = vk::SamplerCreateInfo::default()
            .mag_filter(filter)
            .min_filter(filter)
            .mipmap_mode(if filter == vk::Filter::LINEAR { vk::SamplerMipmapMode::LINEAR } else { vk::SamplerMipmapMode::NEAREST })
            .address_mode_u(mode)
            .address_mode_v(mode)
            .address_mode_w(mode)
            .max_lod(vk::LOD_CLAMP_NONE)
            .border_color(vk::BorderColor::FLOAT_OPAQUE_WHITE);
        if kind == SamplerKind::ShadowCompare {
            info = info.compare_enable(true).compare_op(vk::CompareOp::LESS_OR_EQUAL).max_lod(0.0);
        }
        // SAFETY: valid create info; destroyed in Drop.
        let raw = unsafe { ctx.device.create_sampler(&info, None) }.check("vkCreateSampler")?;
        ctx.set_name(raw, name);
        Ok(Sampler { ctx: ctx.clone(), raw })
    }

    pub fn handle(&self) -> vk::Sampler {
        self.raw
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: no pending GPU work uses the sampler when its owner drops it.
        unsafe { self.ctx.device.destroy_sampler(self.raw, None) };
    }
}

//! Pipelines: push-descriptor set layouts, pipeline layouts, graphics (dynamic rendering) and
//! compute pipelines. Each struct owns its Vulkan objects and destroys them in `Drop`.

use std::sync::Arc;

use ash::vk;

use super::commands::Descriptor;
use super::context::Context;
use super::error::{Check, VkError, VkResult};
use super::reflect::ShaderInterface;
use super::sync::Stages;

/// The kind of one descriptor binding of set 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    Storage,
    /// Combined image sampler; `count` > 1 makes an array.
    Sampled {
        count: u32,
    },
    StorageImage,
}

impl BindingKind {
    pub(crate) fn vk_type(self) -> vk::DescriptorType {
        match self {
            BindingKind::Uniform => vk::DescriptorType::UNIFORM_BUFFER,
            BindingKind::Storage => vk::DescriptorType::STORAGE_BUFFER,
            BindingKind::Sampled { .. } => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
            BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        }
    }
    pub(crate) fn count(self) -> u32 {
        match self {
            BindingKind::Sampled { count } => count,
            _ => 1,
        }
    }
}

fn shader_stages(s: Stages) -> vk::ShaderStageFlags {
    let mut f = vk::ShaderStageFlags::empty();
    if s.pipeline_stages().contains(vk::PipelineStageFlags2::VERTEX_SHADER) {
        f |= vk::ShaderStageFlags::VERTEX;
    }
    if s.pipeline_stages().contains(vk::PipelineStageFlags2::FRAGMENT_SHADER) {
        f |= vk::ShaderStageFlags::FRAGMENT;
    }
    if s.pipeline_stages().contains(vk::PipelineStageFlags2::COMPUTE_SHADER) {
        f |= vk::ShaderStageFlags::COMPUTE;
    }
    f
}

/// A descriptor bound by its shader name: `Bind::new("albedo_tex", Descriptor::Sampled(..))`.
pub struct Bind<'a> {
    pub name: &'static str,
    pub descriptor: Descriptor<'a>,
    /// Skipped when the shaders do not declare it (shared binding sets such as the material's,
    /// of which each shader keeps only what it uses after optimisation).
    pub optional: bool,
}

impl<'a> Bind<'a> {
    /// A binding the shaders must declare.
    pub fn new(name: &'static str, descriptor: Descriptor<'a>) -> Self {
        Bind { name, descriptor, optional: false }
    }

    /// A binding used only if the shaders declare it.
    pub fn optional(name: &'static str, descriptor: Descriptor<'a>) -> Self {
        Bind { name, descriptor, optional: true }
    }
}

/// A pipeline layout with one push-descriptor set and an optional push-constant range, both as
/// the pipeline's shaders declare them (see `reflect`).
pub struct PipelineLayout {
    ctx: Arc<Context>,
    pub(crate) set_layout: vk::DescriptorSetLayout,
    pub(crate) raw: vk::PipelineLayout,
    pub interface: ShaderInterface,
    pub(crate) push_stages: vk::ShaderStageFlags,
    name: String,
}

impl PipelineLayout {
    /// The layout of a pipeline made of these shader stages, from their SPIR-V.
    pub fn reflected(ctx: &Arc<Context>, stages: &[(Stages, &[u8], &str)], name: &str) -> VkResult<Self> {
        let interface = ShaderInterface::reflect(stages).map_err(|e| VkError::Binding(format!("{name}: {e}")))?;
        let vk_bindings: Vec<_> = interface
            .bindings
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(b.kind.vk_type())
                    .descriptor_count(b.kind.count())
                    .stage_flags(shader_stages(b.stages))
            })
            .collect();
        let info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&vk_bindings);
        // SAFETY: valid create infos; destroyed in Drop or on the error path.
        let set_layout =
            unsafe { ctx.device.create_descriptor_set_layout(&info, None) }.check("vkCreateDescriptorSetLayout")?;
        let push_stages = interface.push_constant_stages.map(shader_stages).unwrap_or_default();
        let ranges =
            [vk::PushConstantRange { stage_flags: push_stages, offset: 0, size: interface.push_constant_size }];
        let set_layouts = [set_layout];
        let mut li = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if interface.push_constant_size > 0 {
            li = li.push_constant_ranges(&ranges);
        }
        // SAFETY: as above; `set_layout` is destroyed if this fails.
        let raw = match unsafe { ctx.device.create_pipeline_layout(&li, None) }.check("vkCreatePipelineLayout") {
            Ok(r) => r,
            Err(e) => {
                // SAFETY: created above, used by nothing.
                unsafe { ctx.device.destroy_descriptor_set_layout(set_layout, None) };
                return Err(e);
            }
        };
        ctx.set_name(set_layout, &format!("{name}.set0"));
        ctx.set_name(raw, name);
        Ok(PipelineLayout { ctx: ctx.clone(), set_layout, raw, interface, push_stages, name: name.to_string() })
    }

    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Drop for PipelineLayout {
    fn drop(&mut self) {
        // SAFETY: pipelines using this layout hold an Arc to it, so they are gone.
        unsafe {
            self.ctx.device.destroy_pipeline_layout(self.raw, None);
            self.ctx.device.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

struct ShaderModule<'a> {
    ctx: &'a Context,
    raw: vk::ShaderModule,
}

impl<'a> ShaderModule<'a> {
    fn new(ctx: &'a Context, spv: &[u8]) -> VkResult<Self> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spv))
            .map_err(|e| VkError::Other(format!("bad SPIR-V: {e}")))?;
        let info = vk::ShaderModuleCreateInfo::default().code(&words);
        // SAFETY: `words` is SPIR-V produced by shaderc at build time.
        let raw = unsafe { ctx.device.create_shader_module(&info, None) }.check("vkCreateShaderModule")?;
        Ok(ShaderModule { ctx, raw })
    }
}

impl Drop for ShaderModule<'_> {
    fn drop(&mut self) {
        // SAFETY: modules are only needed during pipeline creation.
        unsafe { self.ctx.device.destroy_shader_module(self.raw, None) };
    }
}

/// A vertex attribute: shader location, format, byte offset in the single interleaved binding.
#[derive(Clone, Copy, Debug)]
pub struct VertexAttr {
    pub location: u32,
    pub format: vk::Format,
    pub offset: u32,
}

#[derive(Clone, Debug)]
pub struct GraphicsDesc<'a> {
    pub name: &'a str,
    pub vertex_spv: &'a [u8],
    pub fragment_spv: Option<&'a [u8]>,
    pub vertex_stride: u32,
    pub attributes: Vec<VertexAttr>,
    pub color_formats: Vec<vk::Format>,
    pub depth_format: Option<vk::Format>,
    pub cull: vk::CullModeFlags,
    pub depth_test: bool,
    pub depth_write: bool,
    /// Constant and slope depth bias (shadow maps).
    pub depth_bias: Option<(f32, f32)>,
    /// Additive blending on every colour target.
    pub additive_blend: bool,
}

pub struct Pipeline {
    ctx: Arc<Context>,
    pub(crate) raw: vk::Pipeline,
    pub layout: Arc<PipelineLayout>,
    pub(crate) bind_point: vk::PipelineBindPoint,
}

impl Pipeline {
    /// A graphics pipeline for dynamic rendering; its layout comes from the shaders.
    pub fn graphics(ctx: &Arc<Context>, d: &GraphicsDesc) -> VkResult<Pipeline> {
        let mut stages_spv = vec![(Stages::VERTEX, d.vertex_spv, "vertex shader")];
        if let Some(f) = d.fragment_spv {
            stages_spv.push((Stages::FRAGMENT, f, "fragment shader"));
        }
        let layout = Arc::new(PipelineLayout::reflected(ctx, &stages_spv, &format!("{}.layout", d.name))?);
        let vs = ShaderModule::new(ctx, d.vertex_spv)?;
        let fs = match d.fragment_spv {
            Some(f) => Some(ShaderModule::new(ctx, f)?),
            None => None,
        };
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs.raw)
            .name(c"main")];
        if let Some(fs) = &fs {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs.raw)
                    .name(c"main"),
            );
        }
        let binding = [vk::VertexInputBindingDescription {
            binding: 0,
            stride: d.vertex_stride,
            input_rate: vk::VertexInputRate::VERTEX,
        }];
        let attrs: Vec<_> = d
            .attributes
            .iter()
            .map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding: 0,
                format: a.format,
                offset: a.offset,
            })
            .collect();
        let mut vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        if d.vertex_stride > 0 {
            vertex_input = vertex_input.vertex_binding_descriptions(&binding).vertex_attribute_descriptions(&attrs);
        }
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let mut rs = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(d.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if let Some((c, s)) = d.depth_bias {
            rs = rs.depth_bias_enable(true).depth_bias_constant_factor(c).depth_bias_slope_factor(s);
        }
        let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let ds = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(d.depth_test)
            .depth_write_enable(d.depth_write)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let blend: Vec<_> = d
            .color_formats
            .iter()
            .map(|_| {
                // Without a fragment shader there is no colour to write (a depth pre-pass in a
                // pass with colour targets): the targets keep what they hold.
                let mask = if d.fragment_spv.is_some() {
                    vk::ColorComponentFlags::RGBA
                } else {
                    vk::ColorComponentFlags::empty()
                };
                let b = vk::PipelineColorBlendAttachmentState::default().color_write_mask(mask);
                if d.additive_blend {
                    b.blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::ONE)
                        .dst_color_blend_factor(vk::BlendFactor::ONE)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ONE)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                        .alpha_blend_op(vk::BlendOp::ADD)
                } else {
                    b
                }
            })
            .collect();
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend);
        let dyn_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dyn_states);
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&d.color_formats)
            .depth_attachment_format(d.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dy)
            .layout(layout.raw)
            .push_next(&mut rendering);
        // SAFETY: all referenced state lives until the call returns.
        let raw = unsafe { ctx.device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) }
            .map_err(|(_, result)| VkError::Call { call: "vkCreateGraphicsPipelines", result })?[0];
        ctx.set_name(raw, d.name);
        Ok(Pipeline { ctx: ctx.clone(), raw, layout, bind_point: vk::PipelineBindPoint::GRAPHICS })
    }

    /// A compute pipeline; its layout comes from the shader.
    pub fn compute(ctx: &Arc<Context>, spv: &[u8], name: &str) -> VkResult<Pipeline> {
        Pipeline::compute_specialized(ctx, spv, name, &[])
    }

    /// A compute pipeline whose shader's specialisation constants `constant_id = i` take
    /// `constants[i]` (32-bit each: int, uint, or a float's bits); the others keep their
    /// defaults. The driver folds them like literals (branches on them vanish).
    pub fn compute_specialized(ctx: &Arc<Context>, spv: &[u8], name: &str, constants: &[u32]) -> VkResult<Pipeline> {
        let layout = Arc::new(PipelineLayout::reflected(
            ctx,
            &[(Stages::COMPUTE, spv, "compute shader")],
            &format!("{name}.layout"),
        )?);
        let cs = ShaderModule::new(ctx, spv)?;
        let entries: Vec<vk::SpecializationMapEntry> = (0..constants.len() as u32)
            .map(|i| vk::SpecializationMapEntry { constant_id: i, offset: 4 * i, size: 4 })
            .collect();
        let data: &[u8] = bytemuck::cast_slice(constants);
        let specialization = vk::SpecializationInfo::default().map_entries(&entries).data(data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(cs.raw)
            .name(c"main")
            .specialization_info(&specialization);
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw);
        // SAFETY: the module, the layout and the specialisation entries and data that `info`
        // references live until the call returns.
        let raw = unsafe { ctx.device.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) }
            .map_err(|(_, result)| VkError::Call { call: "vkCreateComputePipelines", result })?[0];
        ctx.set_name(raw, name);
        Ok(Pipeline { ctx: ctx.clone(), raw, layout, bind_point: vk::PipelineBindPoint::COMPUTE })
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: owners drop pipelines only after the GPU finished the frames that used them.
        unsafe { self.ctx.device.destroy_pipeline(self.raw, None) };
    }
}

//! Translucent shadow map pass (one per light): the subsurface objects seen from the light.
//! Reads: frame uniforms, shadow maps (opaque occluders), material textures.
//! Writes: position + distance (RGBA32F), UV + object (RGBA32F), normal (RGBA16F), entering flux
//! (RGBA16F) and a depth buffer, all at the light's shadow-map size.

use std::sync::Arc;

use super::surface::{material_layout, ShadingInputs};
use super::vertex_attributes;
use crate::render::graph::{Access, Pass};
use crate::vk::{raw, shaders, BindingKind, Context, Descriptor, GraphicsDesc, Image, ImageDesc, Pipeline, PipelineLayout, Recorder, Sampler, Usage, VkError, VkResult};

pub const POSITION_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const UV_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const NORMAL_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const FLUX_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

/// Levels of the TSM hierarchy the gather reads (level 0 = the map itself); must match
/// TSM_LEVELS in surface.frag.
pub const TSM_LEVELS: usize = 7;
pub const MIP_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;

pub struct TsmPipeline {
    pipeline: Pipeline,
    mip: Pipeline,
}

impl TsmPipeline {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        let layout = material_layout(ctx, &[], "tsm.layout")?;
        let (stride, attrs) = vertex_attributes();
        let pipeline = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                name: "tsm.pipeline",
                vertex_spv: shaders::TSM_VERT,
                fragment_spv: Some(shaders::TSM_FRAG),
                vertex_stride: stride,
                attributes: attrs,
                color_formats: vec![POSITION_FORMAT, UV_FORMAT, NORMAL_FORMAT, FLUX_FORMAT],
                depth_format: Some(DEPTH_FORMAT),
                cull: raw::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                depth_bias: None,
                additive_blend: false,
            },
        )?;
        let s1 = BindingKind::Sampled { count: 1 };
        let mip_layout = Arc::new(PipelineLayout::new(
            ctx,
            raw::ShaderStageFlags::COMPUTE,
            &[s1, s1, BindingKind::StorageImage, BindingKind::StorageImage],
            8,
            "tsm_mip.layout",
        )?);
        let mip = Pipeline::compute(ctx, &mip_layout, shaders::TSM_MIP_COMP, "tsm_mip.pipeline")?;
        Ok(TsmPipeline { pipeline, mip })
    }
}

/// The translucent shadow map of one light.
pub struct TsmPass {
    pub light_index: usize,
    pub size: u32,
    pub position: Image,
    pub uv_object: Image,
    pub normal: Image,
    pub flux: Image,
    depth: Image,
    /// Levels 1.. of the hierarchy for the stand-alone gather, side by side in one atlas each
    /// (flux, position; placement in glsl/common/tsm_atlas.glsl); `None` for tsd+tsm.
    pub atlas: Option<(Image, Image)>,
    /// Draw indices of the subsurface objects.
    pub objects: Vec<usize>,
    pipeline: Arc<TsmPipeline>,
}

impl TsmPass {
    pub fn new(ctx: &Arc<Context>, pipeline: &Arc<TsmPipeline>, light_index: usize, size: u32, objects: Vec<usize>, hierarchy: bool) -> VkResult<Self> {
        use raw::ImageUsageFlags as U;
        if hierarchy && size >> (TSM_LEVELS - 1) == 0 {
            return Err(VkError::Other(format!("light #{}: a translucent shadow map needs shadow_map_size >= {}", light_index + 1, 1 << (TSM_LEVELS - 1))));
        }
        let atlas = if hierarchy {
            let mk = |what: &str| Image::new(ctx, ImageDesc::new_2d(size * 3 / 4, size / 2, MIP_FORMAT, U::STORAGE | U::SAMPLED), &format!("tsm[{light_index}].{what}_levels"));
            Some((mk("flux")?, mk("position")?))
        } else {
            None
        };
        let color = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        let img = |format, what: &str| Image::new(ctx, ImageDesc::new_2d(size, size, format, color), &format!("tsm[{light_index}].{what}"));
        Ok(TsmPass {
            light_index,
            size,
            position: img(POSITION_FORMAT, "position")?,
            uv_object: img(UV_FORMAT, "uv_object")?,
            normal: img(NORMAL_FORMAT, "normal")?,
            flux: img(FLUX_FORMAT, "flux")?,
            depth: Image::new(ctx, ImageDesc::new_2d(size, size, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT), &format!("tsm[{light_index}].depth"))?,
            atlas,
            objects,
            pipeline: pipeline.clone(),
        })
    }
}

/// What a TSM pass reads; `object_push` gives each object's push constants (TSD or baseline).
pub struct TsmIo<'a> {
    pub shading: &'a ShadingInputs<'a>,
    pub pushes: Vec<crate::render::gpu_types::SurfacePush>,
}

impl Pass for TsmPass {
    type Io<'a> = TsmIo<'a>;

    fn name(&self) -> String {
        format!("tsm[{}]", self.light_index)
    }

    fn accesses<'a>(&'a self, io: &TsmIo<'a>) -> Vec<Access<'a>> {
        let mut v = io.shading.accesses();
        for i in [&self.position, &self.uv_object, &self.normal, &self.flux] {
            v.push(Access::write(i, Usage::ColorAttachment));
        }
        v.push(Access::write(&self.depth, Usage::DepthAttachment));
        v
    }

    fn record(&self, rec: &mut Recorder, io: &TsmIo) {
        let clear = Some([0.0; 4]);
        rec.begin_rendering(&[(&self.position, clear), (&self.uv_object, clear), (&self.normal, clear), (&self.flux, clear)], Some((&self.depth, Some(1.0))));
        let p = &self.pipeline.pipeline;
        rec.bind_pipeline(p);
        let s = io.shading.scene;
        for (k, &di) in self.objects.iter().enumerate() {
            let d = &s.draws[di];
            let m = &s.meshes[d.mesh];
            let mat = &s.materials[d.material];
            rec.push_descriptors(p, &io.shading.descriptors(mat));
            let mut push = io.pushes[k];
            push.extra[0] = self.light_index as u32;
            push.extra[1] = di as u32;
            rec.push_constants(p, bytemuck::bytes_of(&push));
            rec.bind_vertex_buffer(&m.vertices);
            rec.bind_index_buffer(&m.indices);
            rec.draw_indexed(m.index_count);
        }
        rec.end_rendering();
    }
}

/// Builds one level of a light's TSM hierarchy (compute): level `level` from `level - 1`,
/// summing flux and area and averaging positions by area.
/// Reads: the TSM's flux and position (level 1) or the atlases (SampledCompute / storage).
/// Writes: the level's region of the flux and position atlases.
pub struct TsmMipPass<'p> {
    pub tsm: &'p TsmPass,
    pub level: usize,
}

impl Pass for TsmMipPass<'_> {
    type Io<'a> = &'a Sampler;

    fn name(&self) -> String {
        format!("tsm.mip[{}].{}", self.tsm.light_index, self.level)
    }

    fn accesses<'a>(&'a self, _: &&'a Sampler) -> Vec<Access<'a>> {
        let (af, ap) = self.tsm.atlas.as_ref().expect("hierarchy");
        vec![
            Access::read(&self.tsm.flux, Usage::SampledCompute),
            Access::read(&self.tsm.position, Usage::SampledCompute),
            Access::modify(af, Usage::StorageWriteCompute),
            Access::modify(ap, Usage::StorageWriteCompute),
        ]
    }

    fn record(&self, rec: &mut Recorder, sampler: &&Sampler) {
        let p = &self.tsm.pipeline.mip;
        let (af, ap) = self.tsm.atlas.as_ref().expect("hierarchy");
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &[Descriptor::Sampled(&self.tsm.flux, sampler), Descriptor::Sampled(&self.tsm.position, sampler), Descriptor::StorageImage(af), Descriptor::StorageImage(ap)]);
        let push: [i32; 2] = [self.level as i32, self.tsm.size as i32];
        rec.push_constants(p, bytemuck::bytes_of(&push));
        let s = self.tsm.size >> self.level;
        rec.dispatch(s.div_ceil(8), s.div_ceil(8), 1);
    }
}

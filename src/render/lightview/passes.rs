//! The light-view passes:
//!
//! - `tsm[i]` (capture): the subsurface objects rendered from light i.
//!   Reads: frame uniforms, shadow maps (opaque occluders), material textures.
//!   Writes: position + distance (RGBA32F), UV + object + distance (RGBA32F), normal (RGBA16F)
//!   and entering flux (RGBA16F), or for the geometry only all but position and flux packed in
//!   one RGBA32UI; and a depth buffer, all at the map's size.
//! - `tsm.mip[i].l` (compute): level l of light i's hierarchy from level l - 1, summing flux and
//!   area and averaging positions by area.
//!   Reads: the capture's flux and position (SampledCompute). Writes: the level's region of the
//!   flux and position atlases (storage, read-modify-write).

use std::sync::Arc;

use super::LightView;
use crate::render::gpu_types::SurfacePush;
use crate::render::graph::{Access, Pass};
use crate::render::passes::vertex_attributes;
use crate::render::shading::ShadingInputs;
use crate::vk::{
    raw, shaders, Bind, Context, Descriptor, GraphicsDesc, Pipeline, Recorder, Sampler, Stages, Usage, VkResult,
};

pub const POSITION_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const UV_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const NORMAL_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const FLUX_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
/// The geometry-only maps' packed texel (glsl/common/tsm.glsl).
pub const GEOMETRY_FORMAT: raw::Format = raw::Format::R32G32B32A32_UINT;
pub(crate) const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

/// Levels of the hierarchy the gather reads (level 0 = the map itself); must match TSM_LEVELS
/// in surface.frag.
pub const TSM_LEVELS: usize = 7;
pub const MIP_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;

pub struct LightViewPipelines {
    capture: Pipeline,
    mip: Pipeline,
}

impl LightViewPipelines {
    /// `flux`: the capture also shades the entering flux (else it writes the geometry only).
    pub fn new(ctx: &Arc<Context>, flux: bool) -> VkResult<Self> {
        let (stride, mut attrs) = vertex_attributes();
        if !flux {
            // Position, normal and UV: the geometry-only capture reads no tangent.
            attrs.retain(|a| a.location <= 2);
        }
        // As capture.frag's outputs: the geometry-only capture writes one packed target.
        let color_formats =
            if flux { vec![POSITION_FORMAT, UV_FORMAT, NORMAL_FORMAT, FLUX_FORMAT] } else { vec![GEOMETRY_FORMAT] };
        let capture = Pipeline::graphics(
            ctx,
            &GraphicsDesc {
                name: if flux { "tsm.pipeline" } else { "tsm_geometry.pipeline" },
                vertex_spv: if flux { shaders::TSM_CAPTURE_VERT } else { shaders::TSM_CAPTURE_GEOMETRY_VERT },
                fragment_spv: Some(if flux { shaders::TSM_CAPTURE_FRAG } else { shaders::TSM_CAPTURE_GEOMETRY_FRAG }),
                vertex_stride: stride,
                attributes: attrs,
                color_formats,
                depth_format: Some(DEPTH_FORMAT),
                cull: raw::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                depth_bias: None,
                additive_blend: false,
            },
        )?;
        let mip = Pipeline::compute(ctx, shaders::TSM_MIP_COMP, "tsm_mip.pipeline")?;
        Ok(LightViewPipelines { capture, mip })
    }
}

/// What a capture pass reads: shading inputs and each object's push constants.
pub struct CaptureIo<'a> {
    pub shading: &'a ShadingInputs<'a>,
    pub pushes: &'a [SurfacePush],
    pub objects: &'a [usize],
}

/// Renders the subsurface objects from one light.
pub struct CapturePass<'p> {
    pub view: &'p LightView,
    pub pipelines: &'p LightViewPipelines,
}

impl Pass for CapturePass<'_> {
    type Io<'a> = CaptureIo<'a>;

    fn name(&self) -> String {
        format!("tsm[{}]", self.view.light_index)
    }

    fn accesses<'a>(&'a self, io: &CaptureIo<'a>) -> Vec<Access<'a>> {
        let v = self.view;
        let mut a = io.shading.accesses(Stages::GRAPHICS);
        a.extend(v.colour_targets().into_iter().map(|i| Access::write(i, Usage::ColorAttachment)));
        a.push(Access::write(&v.depth, Usage::DepthAttachment));
        a
    }

    fn record(&self, rec: &mut Recorder, io: &CaptureIo) -> VkResult<()> {
        let v = self.view;
        let clear = Some([0.0; 4]);
        let targets: Vec<_> = v.colour_targets().into_iter().map(|i| (i, clear)).collect();
        rec.begin_rendering(&targets, Some((&v.depth, Some(1.0))));
        let p = &self.pipelines.capture;
        rec.bind_pipeline(p);
        let s = io.shading.scene;
        for (k, &di) in io.objects.iter().enumerate() {
            let d = &s.draws[di];
            let m = &s.meshes[d.mesh];
            let mat = &s.materials[d.material];
            rec.push_descriptors(p, &io.shading.material_binds(mat))?;
            let mut push = io.pushes[k];
            push.extra[0] = v.light_index as u32;
            push.extra[1] = di as u32;
            rec.push_constants(p, bytemuck::bytes_of(&push))?;
            m.draw(rec);
        }
        rec.end_rendering();
        Ok(())
    }
}

/// Builds one level of a light's hierarchy.
pub struct MipPass<'p> {
    pub view: &'p LightView,
    pub level: usize,
    pub pipelines: &'p LightViewPipelines,
}

impl Pass for MipPass<'_> {
    type Io<'a> = &'a Sampler;

    fn name(&self) -> String {
        format!("tsm.mip[{}].{}", self.view.light_index, self.level)
    }

    fn accesses<'a>(&'a self, _: &&'a Sampler) -> Vec<Access<'a>> {
        let (af, ap) = self.view.atlas.as_ref().expect("hierarchy");
        vec![
            Access::read(self.view.flux(), Usage::SAMPLED_COMPUTE),
            Access::read(self.view.position(), Usage::SAMPLED_COMPUTE),
            Access::modify(af, Usage::STORAGE_WRITE_COMPUTE),
            Access::modify(ap, Usage::STORAGE_WRITE_COMPUTE),
        ]
    }

    fn record(&self, rec: &mut Recorder, sampler: &&Sampler) -> VkResult<()> {
        let p = &self.pipelines.mip;
        let v = self.view;
        let (af, ap) = v.atlas.as_ref().expect("hierarchy");
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("tsm_flux", Descriptor::Sampled(v.flux(), sampler)),
                Bind::new("tsm_position", Descriptor::Sampled(v.position(), sampler)),
                Bind::new("atlas_flux", Descriptor::StorageImage(af)),
                Bind::new("atlas_position", Descriptor::StorageImage(ap)),
            ],
        )?;
        let push: [i32; 2] = [self.level as i32, v.size as i32];
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        let s = v.size >> self.level;
        rec.dispatch(s.div_ceil(8), s.div_ceil(8), 1);
        Ok(())
    }
}

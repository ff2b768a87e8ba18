//! Baseline surface pass: Lambert diffuse + GGX specular, shadow-mapped, no subsurface scattering.
//! Reads: frame uniforms, shadow maps (SampledFragment), material textures.
//! Writes: the linear HDR colour target (ColorAttachment) and the depth target.

use std::sync::Arc;

use super::vertex_attributes;
use crate::render::gpu_scene::GpuScene;
use crate::render::gpu_types::MAX_LIGHTS;
use crate::render::graph::{Access, Pass};
use crate::vk::{raw, shaders, BindingKind, Buffer, Context, Descriptor, GraphicsDesc, Image, Pipeline, PipelineLayout, Recorder, Sampler, Usage, VkResult};

pub const HDR_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

pub struct SurfacePass {
    pipeline: Pipeline,
    pub clear_color: [f32; 4],
}

pub struct SurfaceIo<'a> {
    pub scene: &'a GpuScene,
    pub uniforms: &'a Buffer,
    /// One per light slot (a cleared dummy where a light has no shadow map).
    pub shadow_maps: [&'a Image; MAX_LIGHTS],
    pub shadow_sampler: &'a Sampler,
    pub hdr: &'a Image,
    pub depth: &'a Image,
}

impl SurfacePass {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        let bindings = [
            BindingKind::Uniform,
            BindingKind::Sampled { count: 1 },
            BindingKind::Sampled { count: 1 },
            BindingKind::Sampled { count: 1 },
            BindingKind::Sampled { count: 1 },
            BindingKind::Sampled { count: MAX_LIGHTS as u32 },
        ];
        let layout = Arc::new(PipelineLayout::new(
            ctx,
            raw::ShaderStageFlags::VERTEX | raw::ShaderStageFlags::FRAGMENT,
            &bindings,
            std::mem::size_of::<crate::render::gpu_types::SurfacePush>() as u32,
            "surface.layout",
        )?);
        let (stride, attrs) = vertex_attributes();
        let pipeline = Pipeline::graphics(
            ctx,
            &layout,
            &GraphicsDesc {
                name: "surface.pipeline",
                vertex_spv: shaders::SURFACE_VERT,
                fragment_spv: Some(shaders::SURFACE_FRAG),
                vertex_stride: stride,
                attributes: attrs,
                color_formats: vec![HDR_FORMAT],
                depth_format: Some(DEPTH_FORMAT),
                cull: raw::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                depth_bias: None,
                additive_blend: false,
            },
        )?;
        Ok(SurfacePass { pipeline, clear_color: [0.018, 0.02, 0.026, 1.0] })
    }
}

impl Pass for SurfacePass {
    type Io<'a> = SurfaceIo<'a>;

    fn name(&self) -> String {
        "surface".into()
    }

    fn accesses<'a>(&'a self, io: &SurfaceIo<'a>) -> Vec<Access<'a>> {
        let mut v: Vec<Access> = io.shadow_maps.iter().map(|s| Access::read(s, Usage::SampledFragment)).collect();
        v.push(Access::write(io.hdr, Usage::ColorAttachment));
        v.push(Access::write(io.depth, Usage::DepthAttachment));
        v
    }

    fn record(&self, rec: &mut Recorder, io: &SurfaceIo) {
        rec.begin_rendering(&[(io.hdr, Some(self.clear_color))], Some((io.depth, Some(1.0))));
        let p = &self.pipeline;
        rec.bind_pipeline(p);
        let s = io.scene;
        for d in &s.draws {
            let m = &s.meshes[d.mesh];
            let mat = &s.materials[d.material];
            rec.push_descriptors(
                p,
                &[
                    Descriptor::Uniform(io.uniforms),
                    Descriptor::Sampled(mat.albedo.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
                    Descriptor::Sampled(mat.normal.as_ref().unwrap_or(&s.defaults.flat_normal), &s.material_sampler),
                    Descriptor::Sampled(mat.roughness.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
                    Descriptor::Sampled(mat.specular.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
                    Descriptor::SampledArray(io.shadow_maps.iter().map(|i| (*i, io.shadow_sampler)).collect()),
                ],
            );
            rec.push_constants(p, bytemuck::bytes_of(&mat.push(d.model)));
            rec.bind_vertex_buffer(&m.vertices);
            rec.bind_index_buffer(&m.indices);
            rec.draw_indexed(m.index_count);
        }
        rec.end_rendering();
    }
}

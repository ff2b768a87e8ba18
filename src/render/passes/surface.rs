//! Surface pass from the camera. Baseline: Lambert diffuse + GGX specular, shadow-mapped, no
//! subsurface scattering. With texture-space diffusion, objects that have TSD maps are drawn with
//! the `tsd_final` pipeline, whose diffuse term is the weighted sum of their blurred irradiance
//! levels; other objects keep the baseline shading.
//! Reads: frame uniforms, shadow maps (SampledFragment), material textures, TSD levels
//! (SampledFragment). Writes: the linear HDR colour target and the depth target.

use std::sync::Arc;

use super::vertex_attributes;
use crate::render::gpu_scene::{GpuMaterial, GpuScene};
use crate::render::gpu_types::{SurfacePush, MAX_GAUSSIANS, MAX_LIGHTS};
use crate::render::graph::{Access, Pass};
use crate::render::tsd::{Subsurface, TsdMaps};
use crate::vk::{raw, shaders, BindingKind, Buffer, Context, Descriptor, GraphicsDesc, Image, Pipeline, PipelineLayout, Recorder, Sampler, Usage, VkResult};

pub const HDR_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

/// Bindings 0..=5 shared by every pass that shades a material: frame uniforms, albedo, normal,
/// roughness and specular textures, shadow maps.
pub const MATERIAL_BINDINGS: [BindingKind; 6] = [
    BindingKind::Uniform,
    BindingKind::Sampled { count: 1 },
    BindingKind::Sampled { count: 1 },
    BindingKind::Sampled { count: 1 },
    BindingKind::Sampled { count: 1 },
    BindingKind::Sampled { count: MAX_LIGHTS as u32 },
];

/// What material shading reads besides the material itself.
pub struct ShadingInputs<'a> {
    pub scene: &'a GpuScene,
    pub uniforms: &'a Buffer,
    /// One per light slot (a cleared dummy where a light has no shadow map).
    pub shadow_maps: [&'a Image; MAX_LIGHTS],
    pub shadow_sampler: &'a Sampler,
}

impl<'a> ShadingInputs<'a> {
    /// Descriptors for MATERIAL_BINDINGS.
    pub fn descriptors(&self, mat: &'a GpuMaterial) -> Vec<Descriptor<'a>> {
        let s = self.scene;
        vec![
            Descriptor::Uniform(self.uniforms),
            Descriptor::Sampled(mat.albedo.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
            Descriptor::Sampled(mat.normal.as_ref().unwrap_or(&s.defaults.flat_normal), &s.material_sampler),
            Descriptor::Sampled(mat.roughness.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
            Descriptor::Sampled(mat.specular.as_ref().unwrap_or(&s.defaults.white), &s.material_sampler),
            Descriptor::SampledArray(self.shadow_maps.iter().map(|i| (*i, self.shadow_sampler)).collect()),
        ]
    }

    pub fn accesses(&self) -> Vec<Access<'a>> {
        self.shadow_maps.iter().map(|s| Access::read(s, Usage::SampledFragment)).collect()
    }
}

pub fn material_layout(ctx: &Arc<Context>, extra: &[BindingKind], name: &str) -> VkResult<Arc<PipelineLayout>> {
    let mut bindings = MATERIAL_BINDINGS.to_vec();
    bindings.extend_from_slice(extra);
    Ok(Arc::new(PipelineLayout::new(
        ctx,
        raw::ShaderStageFlags::VERTEX | raw::ShaderStageFlags::FRAGMENT,
        &bindings,
        std::mem::size_of::<SurfacePush>() as u32,
        name,
    )?))
}

pub struct SurfacePass {
    baseline: Pipeline,
    tsd: Pipeline,
    tsd_tsm: Pipeline,
    tsm: Pipeline,
    pub clear_color: [f32; 4],
}

/// How one object is shaded.
#[derive(Clone, Copy)]
pub enum DrawMode<'a> {
    Baseline,
    Tsd(&'a TsdMaps),
    /// TSD plus light through thin parts from the translucent shadow maps.
    TsdTsm(&'a TsdMaps),
    /// Translucent shadow maps alone.
    Tsm(&'a Subsurface),
}

/// The translucent shadow maps, one slot per light (a dummy where a light has none).
pub struct TsmInputs<'a> {
    pub position: [&'a Image; MAX_LIGHTS],
    pub uv_object: [&'a Image; MAX_LIGHTS],
    pub normal: [&'a Image; MAX_LIGHTS],
    /// The stand-alone gather's inputs: level 0 flux, and the atlases of levels 1..
    pub flux: [&'a Image; MAX_LIGHTS],
    pub flux_atlas: [&'a Image; MAX_LIGHTS],
    pub position_atlas: [&'a Image; MAX_LIGHTS],
}

pub struct SurfaceIo<'a> {
    pub shading: ShadingInputs<'a>,
    /// Per draw.
    pub modes: Vec<DrawMode<'a>>,
    pub tsm: TsmInputs<'a>,
    pub level_sampler: &'a Sampler,
    pub nearest_sampler: &'a Sampler,
    pub hdr: &'a Image,
    pub depth: &'a Image,
}

fn camera_pipeline(ctx: &Arc<Context>, layout: &Arc<PipelineLayout>, name: &str, frag: &[u8]) -> VkResult<Pipeline> {
    let (stride, attrs) = vertex_attributes();
    Pipeline::graphics(
        ctx,
        layout,
        &GraphicsDesc {
            name,
            vertex_spv: shaders::SURFACE_VERT,
            fragment_spv: Some(frag),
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
    )
}

impl SurfacePass {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        let base_layout = material_layout(ctx, &[], "surface.layout")?;
        let one = BindingKind::Sampled { count: 1 };
        let tsd_bindings = [BindingKind::Sampled { count: MAX_GAUSSIANS as u32 }, BindingKind::Uniform, one, one];
        let tsd_layout = material_layout(ctx, &tsd_bindings, "tsd_final.layout")?;
        let lights = BindingKind::Sampled { count: MAX_LIGHTS as u32 };
        let tsd_tsm_layout = material_layout(ctx, &[&tsd_bindings[..], &[lights, lights, lights]].concat(), "tsd_tsm_final.layout")?;
        let tsm_layout = material_layout(ctx, &[BindingKind::Uniform, lights, lights, lights, lights], "tsm_final.layout")?;
        Ok(SurfacePass {
            baseline: camera_pipeline(ctx, &base_layout, "surface.pipeline", shaders::SURFACE_FRAG)?,
            tsd: camera_pipeline(ctx, &tsd_layout, "tsd_final.pipeline", shaders::TSD_FINAL_FRAG)?,
            tsd_tsm: camera_pipeline(ctx, &tsd_tsm_layout, "tsd_tsm_final.pipeline", shaders::TSD_TSM_FINAL_FRAG)?,
            tsm: camera_pipeline(ctx, &tsm_layout, "tsm_final.pipeline", shaders::TSM_FINAL_FRAG)?,
            clear_color: [0.018, 0.02, 0.026, 1.0],
        })
    }
}

fn tsd_descriptors<'a>(desc: &mut Vec<Descriptor<'a>>, maps: &'a TsdMaps, linear: &'a Sampler, nearest: &'a Sampler) {
    let mut levels: Vec<(&Image, &Sampler)> = maps.levels.iter().map(|l| (l, linear)).collect();
    while levels.len() < MAX_GAUSSIANS {
        levels.push(levels[0]);
    }
    desc.push(Descriptor::SampledArray(levels));
    desc.push(Descriptor::Uniform(&maps.sss.uniforms));
    desc.push(Descriptor::Sampled(&maps.stretch_dilated, linear));
    desc.push(Descriptor::Sampled(&maps.foreign_distance, nearest));
}

fn tsm_array<'a>(imgs: &[&'a Image; MAX_LIGHTS], sampler: &'a Sampler) -> Descriptor<'a> {
    Descriptor::SampledArray(imgs.iter().map(|i| (*i, sampler)).collect())
}

impl Pass for SurfacePass {
    type Io<'a> = SurfaceIo<'a>;

    fn name(&self) -> String {
        "surface".into()
    }

    fn accesses<'a>(&'a self, io: &SurfaceIo<'a>) -> Vec<Access<'a>> {
        let mut v = io.shading.accesses();
        let mut uses_tsm = false;
        for mode in &io.modes {
            match mode {
                DrawMode::Tsd(maps) | DrawMode::TsdTsm(maps) => {
                    v.extend(maps.levels.iter().map(|l| Access::read(l, Usage::SampledFragment)));
                    v.push(Access::read(&maps.stretch_dilated, Usage::SampledFragment));
                    uses_tsm |= matches!(mode, DrawMode::TsdTsm(_));
                }
                DrawMode::Tsm(_) => uses_tsm = true,
                DrawMode::Baseline => {}
            }
        }
        if uses_tsm {
            let t = &io.tsm;
            for i in t.position.iter().chain(&t.uv_object).chain(&t.normal).chain(&t.flux).chain(&t.flux_atlas).chain(&t.position_atlas) {
                v.push(Access::read(i, Usage::SampledFragment));
            }
        }
        v.push(Access::write(io.hdr, Usage::ColorAttachment));
        v.push(Access::write(io.depth, Usage::DepthAttachment));
        v
    }

    fn record(&self, rec: &mut Recorder, io: &SurfaceIo) {
        rec.begin_rendering(&[(io.hdr, Some(self.clear_color))], Some((io.depth, Some(1.0))));
        let s = io.shading.scene;
        for (di, d) in s.draws.iter().enumerate() {
            let m = &s.meshes[d.mesh];
            let mat = &s.materials[d.material];
            let mut desc = io.shading.descriptors(mat);
            let (p, push) = match io.modes[di] {
                DrawMode::Tsd(maps) => {
                    tsd_descriptors(&mut desc, maps, io.level_sampler, io.nearest_sampler);
                    (&self.tsd, maps.push(mat, d.model))
                }
                DrawMode::TsdTsm(maps) => {
                    tsd_descriptors(&mut desc, maps, io.level_sampler, io.nearest_sampler);
                    desc.push(tsm_array(&io.tsm.position, io.nearest_sampler));
                    desc.push(tsm_array(&io.tsm.uv_object, io.nearest_sampler));
                    desc.push(tsm_array(&io.tsm.normal, io.nearest_sampler));
                    (&self.tsd_tsm, maps.push(mat, d.model))
                }
                DrawMode::Tsm(sss) => {
                    desc.push(Descriptor::Uniform(&sss.uniforms));
                    desc.push(tsm_array(&io.tsm.flux, io.nearest_sampler));
                    desc.push(tsm_array(&io.tsm.position, io.nearest_sampler));
                    desc.push(tsm_array(&io.tsm.flux_atlas, io.nearest_sampler));
                    desc.push(tsm_array(&io.tsm.position_atlas, io.nearest_sampler));
                    (&self.tsm, sss.push(mat, d.model))
                }
                DrawMode::Baseline => (&self.baseline, mat.push(d.model)),
            };
            rec.bind_pipeline(p);
            rec.push_descriptors(p, &desc);
            rec.push_constants(p, bytemuck::bytes_of(&push));
            rec.bind_vertex_buffer(&m.vertices);
            rec.bind_index_buffer(&m.indices);
            rec.draw_indexed(m.index_count);
        }
        rec.end_rendering();
    }
}

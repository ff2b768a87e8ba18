//! Surface pass from the camera. Baseline: Lambert diffuse + GGX specular, shadow-mapped, no
//! subsurface scattering. Objects of the active technique are drawn with the technique's
//! variant of `glsl/surface.frag` and its extra bindings (`SubsurfaceTechnique::surface_draw`);
//! every other object keeps the baseline shading. Every draw's vertex shader also reads its
//! vertices' bounce irradiance (`render::bounce`; `surface.vert` BOUNCE). A depth pre-pass (`surface.vert` alone) draws
//! every object first, so the shading draws run their fragment shaders only for the nearest
//! surface: meshes are drawn two-sided in file order, and the translucency terms are costly.
//! Reads: frame uniforms, shadow maps (SampledFragment), material textures, what the technique
//! declares (`surface_accesses`). Writes: the linear HDR colour target and the depth target.

use std::sync::Arc;

use super::vertex_attributes;
use crate::render::graph::{Access, Pass};
use crate::render::shading::ShadingInputs;
use crate::render::technique::SubsurfaceTechnique;
use crate::vk::{raw, shaders, Context, GraphicsDesc, Image, Pipeline, Recorder, Stages, Usage, VkResult};

pub const HDR_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;

/// A camera-view pipeline with `surface.vert` and the given fragment shader, drawing into the
/// HDR and depth targets.
pub fn camera_pipeline(ctx: &Arc<Context>, name: &str, frag: &[u8]) -> VkResult<Pipeline> {
    camera_pipeline_of(ctx, name, Some(frag))
}

/// `surface.vert` with `frag`, or alone (`None`: the depth only, colour writes masked).
fn camera_pipeline_of(ctx: &Arc<Context>, name: &str, frag: Option<&[u8]>) -> VkResult<Pipeline> {
    let (stride, attrs) = vertex_attributes();
    Pipeline::graphics(
        ctx,
        &GraphicsDesc {
            name,
            vertex_spv: shaders::SURFACE_BOUNCE_VERT,
            fragment_spv: frag,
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

pub struct SurfacePass {
    baseline: Pipeline,
    /// The depth pre-pass: `surface.vert` alone, so each pixel is shaded once (the mesh is drawn
    /// two-sided, in no particular order, and a technique's fragment shader can be costly).
    depth_only: Pipeline,
    pub clear_color: [f32; 4],
}

pub struct SurfaceIo<'a> {
    pub shading: ShadingInputs<'a>,
    pub technique: Option<&'a dyn SubsurfaceTechnique>,
    pub hdr: &'a Image,
    pub depth: &'a Image,
}

impl SurfacePass {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        Ok(SurfacePass {
            baseline: camera_pipeline(ctx, "surface.pipeline", shaders::SURFACE_FRAG)?,
            depth_only: camera_pipeline_of(ctx, "surface_depth.pipeline", None)?,
            // Alpha 0: the HDR target's alpha is coverage (1 where an object was drawn).
            clear_color: [0.018, 0.02, 0.026, 0.0],
        })
    }
}

impl Pass for SurfacePass {
    type Io<'a> = SurfaceIo<'a>;

    fn name(&self) -> String {
        "surface".into()
    }

    fn accesses<'a>(&'a self, io: &SurfaceIo<'a>) -> Vec<Access<'a>> {
        let mut v = io.shading.accesses(Stages::GRAPHICS);
        v.push(Access::read(io.shading.bounce, Usage::StorageRead(Stages::VERTEX)));
        if let Some(t) = io.technique {
            v.extend(t.surface_accesses());
        }
        v.push(Access::write(io.hdr, Usage::ColorAttachment));
        v.push(Access::write(io.depth, Usage::DepthAttachment));
        v
    }

    fn record(&self, rec: &mut Recorder, io: &SurfaceIo) -> VkResult<()> {
        rec.begin_rendering(&[(io.hdr, Some(self.clear_color))], Some((io.depth, Some(1.0))));
        let s = io.shading.scene;
        // Depth first; the shading draws then pass the depth test (less or equal) only where
        // they are the nearest surface.
        // The vertex shader reads the frame uniforms (bound once) and the model matrix.
        let p = &self.depth_only;
        rec.bind_pipeline(p);
        for (di, d) in s.draws.iter().enumerate() {
            rec.push_descriptors(p, &[io.shading.frame_bind(), io.shading.bounce_bind(di)])?;
            rec.push_constants(p, bytemuck::bytes_of(&s.materials[d.material].push(d.model)))?;
            s.meshes[d.mesh].draw(rec);
        }
        for (di, d) in s.draws.iter().enumerate() {
            let m = &s.meshes[d.mesh];
            let mat = &s.materials[d.material];
            let mut binds = io.shading.material_binds(mat);
            binds.push(io.shading.bounce_bind(di));
            let draw = io.technique.and_then(|t| t.surface_draw(di, mat, d.model, io.shading.samplers));
            let (p, push) = match draw {
                Some(sd) => {
                    binds.extend(sd.binds);
                    (sd.pipeline, sd.push)
                }
                None => (&self.baseline, mat.push(d.model)),
            };
            rec.bind_pipeline(p);
            rec.push_descriptors(p, &binds)?;
            rec.push_constants(p, bytemuck::bytes_of(&push))?;
            m.draw(rec);
        }
        rec.end_rendering();
        Ok(())
    }
}

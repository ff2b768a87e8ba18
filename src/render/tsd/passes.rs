//! Texture-space diffusion passes (d'Eon, Luebke and Enderton 2007), one object's maps each:
//!
//! - `tsd.stretch[o]`: UV-space raster of mm-per-texel along u and v (once, at load);
//! - `tsd.irradiance[o]`: UV-space raster of transmitted irradiance;
//! - `tsd.dilate[o]` / `tsd.stretch_dilate[o]`: fill chart gutters from the nearest chart texel;
//! - `tsd.blur[o].L.u` / `.v`: separable Gaussian blur of level L-1 into level L;
//! - `tsd.copy[o]`: a plain copy of one map, the bandwidth reference for the blurs (bench only).
//!
//! Each pass declares its reads and writes in `accesses`.

use std::sync::Arc;

use super::maps::MAP_FORMAT;
use crate::render::gpu_types::MAX_GAUSSIANS;
use crate::render::gpu_types::{BlurPush, SurfacePush};
use crate::render::graph::{Access, Pass};
use crate::render::lightview::LightViewMaps;
use crate::render::passes::vertex_attributes;
use crate::render::shading::{Samplers, ShadingInputs};
use crate::render::technique::PassContext;
use crate::vk::{
    raw, shaders, Bind, Buffer, Context, Descriptor, GraphicsDesc, Image, Pipeline, Recorder, Sampler, Stages, Usage,
    VkError, VkResult,
};

/// Pipelines shared by every object's TSD passes.
pub struct TsdPipelines {
    stretch: Pipeline,
    irradiance: Pipeline,
    dilate: Pipeline,
    blur: Pipeline,
    copy: Pipeline,
}

/// `locations`: the vertex attributes the vertex shader reads.
fn uv_pipeline(ctx: &Arc<Context>, name: &str, vert: &[u8], frag: &[u8], locations: &[u32]) -> VkResult<Pipeline> {
    uv_pipeline_into(ctx, name, vert, frag, locations, vec![MAP_FORMAT])
}

/// A UV-space raster pipeline with the given colour targets.
fn uv_pipeline_into(
    ctx: &Arc<Context>,
    name: &str,
    vert: &[u8],
    frag: &[u8],
    locations: &[u32],
    color_formats: Vec<raw::Format>,
) -> VkResult<Pipeline> {
    let (stride, mut attrs) = vertex_attributes();
    attrs.retain(|a| locations.contains(&a.location));
    Pipeline::graphics(
        ctx,
        &GraphicsDesc {
            name,
            vertex_spv: vert,
            fragment_spv: Some(frag),
            vertex_stride: stride,
            attributes: attrs,
            color_formats,
            depth_format: None,
            cull: raw::CullModeFlags::NONE,
            depth_test: false,
            depth_write: false,
            depth_bias: None,
            additive_blend: false,
        },
    )
}

impl TsdPipelines {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        Ok(TsdPipelines {
            stretch: uv_pipeline(
                ctx,
                "tsd_stretch.pipeline",
                shaders::TSD_STRETCH_VERT,
                shaders::TSD_STRETCH_FRAG,
                &[0, 2],
            )?,
            irradiance: uv_pipeline(
                ctx,
                "tsd_irradiance.pipeline",
                shaders::TSD_UV_VERT,
                shaders::TSD_IRRADIANCE_FRAG,
                &[0, 1, 2, 3],
            )?,
            dilate: Pipeline::compute(ctx, shaders::TSD_DILATE_COMP, "tsd_dilate.pipeline")?,
            blur: Pipeline::compute(ctx, shaders::TSD_BLUR_COMP, "tsd_blur.pipeline")?,
            copy: Pipeline::compute(ctx, shaders::TSD_COPY_COMP, "tsd_copy.pipeline")?,
        })
    }
}

fn dispatch_over(rec: &mut Recorder, img: &Image) {
    let e = img.extent();
    rec.dispatch(e.width.div_ceil(8), e.height.div_ceil(8), 1);
}

/// What a UV-space raster of one object reads and writes.
pub struct UvIo<'a> {
    pub shading: &'a ShadingInputs<'a>,
    /// The target (the `raw` map of the object's maps).
    pub raw: &'a Image,
    pub push: SurfacePush,
}

/// Rasterises one object in UV space into its `raw` map, with the stretch or irradiance shader.
pub struct UvRasterPass<'p> {
    pub pipelines: &'p TsdPipelines,
    pub object: usize,
    pub irradiance: bool,
}

impl Pass for UvRasterPass<'_> {
    type Io<'a> = UvIo<'a>;

    fn name(&self) -> String {
        format!("tsd.{}[{}]", if self.irradiance { "irradiance" } else { "stretch" }, self.object)
    }

    fn accesses<'a>(&'a self, io: &UvIo<'a>) -> Vec<Access<'a>> {
        let mut v = if self.irradiance { io.shading.accesses(Stages::FRAGMENT) } else { vec![] };
        v.push(Access::write(io.raw, Usage::ColorAttachment));
        v
    }

    fn record(&self, rec: &mut Recorder, io: &UvIo) -> VkResult<()> {
        let s = io.shading.scene;
        let d = &s.draws[self.object];
        let m = &s.meshes[d.mesh];
        let mat = &s.materials[d.material];
        let p = if self.irradiance { &self.pipelines.irradiance } else { &self.pipelines.stretch };
        rec.begin_rendering(&[(io.raw, Some([0.0; 4]))], None);
        rec.bind_pipeline(p);
        if self.irradiance {
            rec.push_descriptors(p, &io.shading.material_binds(mat))?;
        }
        rec.push_constants(p, bytemuck::bytes_of(&io.push))?;
        m.draw(rec);
        rec.end_rendering();
        Ok(())
    }
}

/// Reads and writes of a compute pass over one object's maps.
pub struct MapIo<'a> {
    pub src: &'a Image,
    pub dst: &'a Image,
    /// Blur: the stretch map for tap spacing. Dilate: the nearest-texel map.
    pub aux: Option<&'a Image>,
    pub samplers: &'a Samplers,
}

/// A per-texel pass from one map into another.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapOp {
    /// Keep covered texels, fill gutter texels from the nearest chart texel (`aux`: the
    /// nearest-texel map).
    Dilate,
    /// A plain copy: the bandwidth reference for the blur passes.
    Copy,
}

/// `src` -> `dst` with one `MapOp`.
pub struct MapPass<'p> {
    pub pipelines: &'p TsdPipelines,
    pub name: String,
    pub op: MapOp,
}

impl Pass for MapPass<'_> {
    type Io<'a> = MapIo<'a>;
    fn name(&self) -> String {
        self.name.clone()
    }
    fn accesses<'a>(&'a self, io: &MapIo<'a>) -> Vec<Access<'a>> {
        vec![Access::read(io.src, Usage::SAMPLED_COMPUTE), Access::write(io.dst, Usage::STORAGE_WRITE_COMPUTE)]
    }
    fn record(&self, rec: &mut Recorder, io: &MapIo) -> VkResult<()> {
        let nearest = &io.samplers.nearest;
        let (p, binds) = match self.op {
            MapOp::Dilate => {
                let map = io.aux.expect("dilate needs the nearest-texel map");
                (
                    &self.pipelines.dilate,
                    vec![
                        Bind::new("raw_map", Descriptor::Sampled(io.src, nearest)),
                        Bind::new("nearest", Descriptor::Sampled(map, nearest)),
                        Bind::new("dst", Descriptor::StorageImage(io.dst)),
                    ],
                )
            }
            MapOp::Copy => (
                &self.pipelines.copy,
                vec![
                    Bind::new("src", Descriptor::Sampled(io.src, nearest)),
                    Bind::new("dst", Descriptor::StorageImage(io.dst)),
                ],
            ),
        };
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &binds)?;
        dispatch_over(rec, io.dst);
        Ok(())
    }
}

/// One separable blur of `sigma_mm`: u from `src` into `temp`, then v into `dst`, both reading
/// the stretch map `stretch`; the passes are named `NAME.u` and `NAME.v`.
pub fn record_separable_blur(
    cx: &mut PassContext,
    pipelines: &TsdPipelines,
    name: &str,
    (src, temp, dst): (&Image, &Image, &Image),
    stretch: &Image,
    push: BlurPush,
) -> VkResult<()> {
    for (dir, d, from, to) in [("u", [1.0, 0.0], src, temp), ("v", [0.0, 1.0], temp, dst)] {
        let pass = BlurPass { pipelines, name: format!("{name}.{dir}"), push: BlurPush { direction: d, ..push } };
        let io = MapIo { src: from, dst: to, aux: Some(stretch), samplers: cx.samplers };
        cx.runner.run(cx.rec, &pass, &io)?;
    }
    Ok(())
}

/// One direction of one Gaussian blur.
pub struct BlurPass<'p> {
    pub pipelines: &'p TsdPipelines,
    pub name: String,
    pub push: BlurPush,
}

impl Pass for BlurPass<'_> {
    type Io<'a> = MapIo<'a>;
    fn name(&self) -> String {
        self.name.clone()
    }
    fn accesses<'a>(&'a self, io: &MapIo<'a>) -> Vec<Access<'a>> {
        let mut v = vec![Access::read(io.src, Usage::SAMPLED_COMPUTE)];
        if let Some(s) = io.aux {
            v.push(Access::read(s, Usage::SAMPLED_COMPUTE));
        }
        v.push(Access::write(io.dst, Usage::STORAGE_WRITE_COMPUTE));
        v
    }
    fn record(&self, rec: &mut Recorder, io: &MapIo) -> VkResult<()> {
        let p = &self.pipelines.blur;
        let stretch = io.aux.expect("blur needs a stretch map");
        let linear = &io.samplers.linear;
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("src", Descriptor::Sampled(io.src, linear)),
                Bind::new("stretch", Descriptor::Sampled(stretch, linear)),
                Bind::new("dst", Descriptor::StorageImage(io.dst)),
            ],
        )?;
        rec.push_constants(p, bytemuck::bytes_of(&self.push))?;
        dispatch_over(rec, io.dst);
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// The optimised path (src/render/tsd/adaptive.rs, plan.rs): culled, tiled, multiresolution.
//
// - `tsd.visibility` (graphics): every object from the camera at a fraction of the camera's
//   size, writing map coordinate + object, footprint and, with translucency, world position
//   (visibility.rs).
// - `tsd.gbuffer[o]` (graphics, once per size class): the texture-space G-buffer.
// - `tsd.cull[o].*` (compute): mark the cells of the visibility grid the camera sees (and the
//   back points of the translucency term), their distance field, the tile lists of this frame.
// - `tsd.irradiance[o]` (compute): the dilated irradiance map and the per-light shadow factors
//   over the lit tiles, at the frame's size class.
// - `tsd.blur[o].clear` (transfer): zeroes the chain's levels (taps beyond a list's margin read
//   zeros, so a frame never depends on the previous ones).
// - `tsd.blur[o].L.u|v`, `tsd.final[o]` (compute, indirect over tile lists).
// ---------------------------------------------------------------------------------------------

/// Format of the translucency inputs (back point's map coordinate, weight, coverage).
pub const BACK_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;

/// Pipelines of the optimised path.
pub struct FastPipelines {
    pub gbuffer: Pipeline,
    pub irradiance: Pipeline,
    /// The chain's passes for outputs 1, 2, 4 and 8 input texels apart (chain.comp's STRIDE).
    pub chain: [Pipeline; 4],
    /// The final pass per blur plan shape: (Gaussian count, narrow mask) as specialisation
    /// constants (final.comp), one pipeline for each shape an object's size class has.
    finals: Vec<((u32, u32), Pipeline)>,
    pub visibility: Pipeline,
    pub scatter: Pipeline,
    /// tsd+tsm: the back points' cells (cull_scatter_tsm.comp, on 2x2 pixel blocks).
    pub scatter_back: Option<Pipeline>,
    pub distance: Pipeline,
    pub lists: Pipeline,
}

/// Formats of the texture-space G-buffer: world position and coverage, shading normal and
/// specular scale, pre-scatter albedo and roughness.
pub const GBUFFER_FORMATS: [raw::Format; 3] =
    [raw::Format::R32G32B32A32_SFLOAT, raw::Format::R16G16B16A16_SFLOAT, raw::Format::R16G16B16A16_SFLOAT];
/// Per-light shadow factors of each texel (for the surface pass's specular).
pub const SHADOW_FORMAT: raw::Format = raw::Format::R8G8B8A8_UNORM;

impl FastPipelines {
    /// `translucency`: tsd+tsm, whose culling also marks the back points' cells;
    /// `texture_space`: its translucency term in texture space (inputs in the irradiance pass,
    /// the transmitted term in the final pass).
    /// `final_shapes`: the (Gaussian count, narrow mask) of every size class of every object
    /// (`ClassPlan::final_shape`); `lights`: the frame's light count (frame.glsl, light_count),
    /// which the passes that loop over the lights are specialised for.
    pub fn new(
        ctx: &Arc<Context>,
        translucency: bool,
        texture_space: bool,
        final_shapes: &[(u32, u32)],
        lights: u32,
    ) -> VkResult<Self> {
        let gbuffer = uv_pipeline_into(
            ctx,
            "tsd_gbuffer.pipeline",
            shaders::TSD_UV_VERT,
            shaders::TSD_GBUFFER_FRAG,
            &[0, 1, 2, 3],
            GBUFFER_FORMATS.to_vec(),
        )?;
        let (stride, mut attrs) = vertex_attributes();
        attrs.retain(|a| a.location == 0 || a.location == 2);
        let visibility = Pipeline::graphics(
            ctx,
            &GraphicsDesc {
                name: "tsd_visibility.pipeline",
                vertex_spv: if translucency {
                    shaders::TSD_CULL_GBUFFER_WORLD_VERT
                } else {
                    shaders::TSD_CULL_GBUFFER_VERT
                },
                fragment_spv: Some(if translucency {
                    shaders::TSD_CULL_GBUFFER_WORLD_FRAG
                } else {
                    shaders::TSD_CULL_GBUFFER_FRAG
                }),
                vertex_stride: stride,
                attributes: attrs,
                color_formats: super::visibility::colour_formats(translucency),
                depth_format: Some(super::visibility::DEPTH_FORMAT),
                cull: raw::CullModeFlags::NONE,
                depth_test: true,
                depth_write: true,
                depth_bias: None,
                additive_blend: false,
            },
        )?;
        let (irradiance, final_spv) = if texture_space {
            (shaders::TSD_IRRADIANCE_TSM_COMP, shaders::TSD_FINAL_TSM_COMP)
        } else {
            (shaders::TSD_IRRADIANCE_COMP, shaders::TSD_FINAL_COMP)
        };
        let scatter_back = if translucency {
            let spv = shaders::TSD_CULL_SCATTER_TSM_COMP;
            Some(Pipeline::compute_specialized(ctx, spv, "tsd_cull_scatter_back.pipeline", &[lights])?)
        } else {
            None
        };
        let mut finals: Vec<((u32, u32), Pipeline)> = Vec::new();
        for &shape in final_shapes {
            if !finals.iter().any(|(s, _)| *s == shape) {
                let name = format!("tsd_final[{}, {:#x}].pipeline", shape.0, shape.1);
                finals.push((shape, Pipeline::compute_specialized(ctx, final_spv, &name, &[shape.0, shape.1])?));
            }
        }
        Ok(FastPipelines {
            gbuffer,
            irradiance: Pipeline::compute_specialized(ctx, irradiance, "tsd_irradiance_tiled.pipeline", &[lights])?,
            chain: [
                Pipeline::compute(ctx, shaders::TSD_CHAIN_COMP, "tsd_chain.pipeline")?,
                Pipeline::compute(ctx, shaders::TSD_CHAIN_S2_COMP, "tsd_chain_s2.pipeline")?,
                Pipeline::compute(ctx, shaders::TSD_CHAIN_S4_COMP, "tsd_chain_s4.pipeline")?,
                Pipeline::compute(ctx, shaders::TSD_CHAIN_S8_COMP, "tsd_chain_s8.pipeline")?,
            ],
            finals,
            visibility,
            scatter: Pipeline::compute(ctx, shaders::TSD_CULL_SCATTER_COMP, "tsd_cull_scatter.pipeline")?,
            scatter_back,
            distance: Pipeline::compute(ctx, shaders::TSD_CULL_DISTANCE_COMP, "tsd_cull_distance.pipeline")?,
            lists: Pipeline::compute(ctx, shaders::TSD_CULL_LISTS_COMP, "tsd_cull_lists.pipeline")?,
        })
    }

    /// The final pass of a plan shape given to `new`.
    pub fn final_for(&self, shape: (u32, u32)) -> VkResult<&Pipeline> {
        self.finals
            .iter()
            .find(|(s, _)| *s == shape)
            .map(|(_, p)| p)
            .ok_or_else(|| VkError::Other(format!("no final pipeline for the blur plan shape {shape:?}")))
    }
}

/// The texture-space G-buffer of one object at one size class (once, at load).
pub struct GBufferPass<'p> {
    pub pipelines: &'p FastPipelines,
    pub object: usize,
}

/// The G-buffer's targets and the draw's push constants.
pub struct GBufferIo<'a> {
    pub shading: &'a ShadingInputs<'a>,
    pub targets: [&'a Image; 3],
    pub push: SurfacePush,
}

impl Pass for GBufferPass<'_> {
    type Io<'a> = GBufferIo<'a>;
    fn name(&self) -> String {
        format!("tsd.gbuffer[{}]", self.object)
    }
    fn accesses<'a>(&'a self, io: &GBufferIo<'a>) -> Vec<Access<'a>> {
        io.targets.iter().map(|i| Access::write(*i, Usage::ColorAttachment)).collect()
    }
    fn record(&self, rec: &mut Recorder, io: &GBufferIo) -> VkResult<()> {
        let s = io.shading.scene;
        let d = &s.draws[self.object];
        let m = &s.meshes[d.mesh];
        let p = &self.pipelines.gbuffer;
        let clear = Some([0.0; 4]);
        rec.begin_rendering(&[(io.targets[0], clear), (io.targets[1], clear), (io.targets[2], clear)], None);
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &io.shading.material_binds(&s.materials[d.material]))?;
        rec.push_constants(p, bytemuck::bytes_of(&io.push))?;
        m.draw(rec);
        rec.end_rendering();
        Ok(())
    }
}

/// One tile list of this frame: its tiles in `tiles` from `offset`, its dispatch arguments in
/// `args` at `args_offset` bytes.
#[derive(Clone, Copy)]
pub struct TileList<'a> {
    pub tiles: &'a Buffer,
    pub args: &'a Buffer,
    pub offset: u32,
    pub args_offset: u64,
}

impl<'a> TileList<'a> {
    fn accesses(&self) -> [Access<'a>; 2] {
        [Access::read(self.args, Usage::IndirectArgs), Access::read(self.tiles, Usage::STORAGE_READ_COMPUTE)]
    }
}

/// What the tiled irradiance pass reads and writes.
pub struct IrradianceIo<'a> {
    pub shading: &'a ShadingInputs<'a>,
    pub gbuffer: [&'a Image; 3],
    pub nearest: &'a Image,
    /// The dilated irradiance map and the per-light shadow factors.
    pub dst: &'a Image,
    pub shadow: &'a Image,
    /// tsd+tsm: the translucency inputs' target, and the light-view maps they read.
    pub back: Option<(&'a Image, &'a LightViewMaps)>,
    pub list: TileList<'a>,
    /// The object's push constants (`extra[3]` takes the tile offset).
    pub push: SurfacePush,
}

/// The irradiance map of one object at this frame's size class, over the culled tiles.
pub struct IrradiancePass<'p> {
    pub pipelines: &'p FastPipelines,
    pub object: usize,
}

impl Pass for IrradiancePass<'_> {
    type Io<'a> = IrradianceIo<'a>;

    fn name(&self) -> String {
        format!("tsd.irradiance[{}]", self.object)
    }

    fn accesses<'a>(&'a self, io: &IrradianceIo<'a>) -> Vec<Access<'a>> {
        let mut v = vec![Access::read(io.shading.uniforms, Usage::Uniform(Stages::COMPUTE))];
        v.extend(io.shading.shadow_maps.iter().map(|s| Access::read(*s, Usage::SAMPLED_COMPUTE)));
        v.extend(io.gbuffer.iter().map(|i| Access::read(*i, Usage::SAMPLED_COMPUTE)));
        v.push(Access::read(io.nearest, Usage::SAMPLED_COMPUTE));
        v.push(Access::modify(io.dst, Usage::STORAGE_WRITE_COMPUTE));
        v.push(Access::modify(io.shadow, Usage::STORAGE_WRITE_COMPUTE));
        if let Some((back, t)) = io.back {
            v.push(Access::modify(back, Usage::STORAGE_WRITE_COMPUTE));
            v.extend(t.slots(|l| l.geometry.as_ref()).into_iter().map(|i| Access::read(i, Usage::SAMPLED_COMPUTE)));
        }
        v.extend(io.list.accesses());
        v
    }

    fn record(&self, rec: &mut Recorder, io: &IrradianceIo) -> VkResult<()> {
        let p = &self.pipelines.irradiance;
        let nearest = &io.shading.samplers.nearest;
        let mut binds = vec![io.shading.frame_bind(), io.shading.shadow_bind()];
        binds.extend([
            Bind::new("gbuffer_position", Descriptor::Sampled(io.gbuffer[0], nearest)),
            Bind::new("gbuffer_normal", Descriptor::Sampled(io.gbuffer[1], nearest)),
            Bind::new("gbuffer_albedo", Descriptor::Sampled(io.gbuffer[2], nearest)),
            Bind::new("nearest", Descriptor::Sampled(io.nearest, nearest)),
            Bind::new("dst", Descriptor::StorageImage(io.dst)),
            Bind::new("shadow_dst", Descriptor::StorageImage(io.shadow)),
            Bind::new("Tiles", Descriptor::Storage(io.list.tiles)),
        ]);
        if let Some((back, t)) = io.back {
            binds.push(t.bind("tsm_geometry", nearest, |l| l.geometry.as_ref()));
            binds.push(Bind::new("back_dst", Descriptor::StorageImage(back)));
        }
        let mut push = io.push;
        push.extra[3] = io.list.offset;
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &binds)?;
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.dispatch_indirect(io.list.args, io.list.args_offset);
        Ok(())
    }
}

/// Zeroes images (transfer clears).
pub struct ClearPass<'a> {
    pub name: String,
    pub images: Vec<&'a Image>,
}

impl Pass for ClearPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        self.name.clone()
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        self.images.iter().map(|i| Access::write(*i, Usage::TransferDst)).collect()
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        for i in &self.images {
            rec.clear_color_image(i, [0.0; 4]);
        }
        Ok(())
    }
}

/// A tiled compute pass from one map into another (over the tiles of `list`).
pub struct TiledIo<'a> {
    pub src: &'a Image,
    pub dst: &'a Image,
    /// The stretch map.
    pub aux: &'a Image,
    pub list: TileList<'a>,
    pub samplers: &'a Samplers,
}

/// Push constants of `glsl/tsd/chain.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ChainPush {
    pub direction: [f32; 2],
    pub v_out: f32,
    pub v_in: f32,
    pub out_scale: f32,
    pub in_scale: f32,
    pub class_scale: f32,
    pub tile_offset: u32,
    /// Above 0: the atlas's mean mm per texel at the largest resolution instead of the stretch map
    /// (`TsdSettings::stretch_correction` off).
    pub uniform_mm_per_texel: f32,
}

/// One axis of one level of the optimised chain.
pub struct ChainPass<'p> {
    pub pipelines: &'p FastPipelines,
    pub name: String,
    pub push: ChainPush,
}

impl Pass for ChainPass<'_> {
    type Io<'a> = TiledIo<'a>;
    fn name(&self) -> String {
        self.name.clone()
    }
    fn accesses<'a>(&'a self, io: &TiledIo<'a>) -> Vec<Access<'a>> {
        let mut v = vec![
            Access::read(io.src, Usage::SAMPLED_COMPUTE),
            Access::read(io.aux, Usage::SAMPLED_COMPUTE),
            Access::modify(io.dst, Usage::STORAGE_WRITE_COMPUTE),
        ];
        v.extend(io.list.accesses());
        v
    }
    fn record(&self, rec: &mut Recorder, io: &TiledIo) -> VkResult<()> {
        // Input texels between neighbouring outputs (the plan's shifts: powers of two).
        let stride = (self.push.out_scale / self.push.in_scale).round() as u32;
        let p = match stride {
            1 => &self.pipelines.chain[0],
            2 => &self.pipelines.chain[1],
            4 => &self.pipelines.chain[2],
            8 => &self.pipelines.chain[3],
            _ => return Err(VkError::Other(format!("{}: no chain pipeline for stride {stride}", self.name))),
        };
        let linear = &io.samplers.linear;
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("src", Descriptor::Sampled(io.src, linear)),
                Bind::new("stretch", Descriptor::Sampled(io.aux, linear)),
                Bind::new("dst", Descriptor::StorageImage(io.dst)),
                Bind::new("Tiles", Descriptor::Storage(io.list.tiles)),
            ],
        )?;
        let push = ChainPush { tile_offset: io.list.offset, ..self.push };
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.dispatch_indirect(io.list.args, io.list.args_offset);
        Ok(())
    }
}

/// Push constants of `glsl/tsd/final.comp`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FinalPush {
    pub tile_offset: u32,
    pub class_scale: f32,
    /// As `ChainPush::uniform_mm_per_texel`.
    pub uniform_mm_per_texel: f32,
}

/// What the texture-space final pass reads and writes.
pub struct FinalIo<'a> {
    pub irradiance: &'a Image,
    /// One per Gaussian (narrow ones: the irradiance map, unused).
    pub levels: Vec<&'a Image>,
    pub stretch: &'a Image,
    pub foreign_distance: &'a Image,
    pub uniforms: &'a Buffer,
    pub dst: &'a Image,
    pub list: TileList<'a>,
    /// tsd+tsm: the translucency inputs (dilated by the irradiance pass).
    pub back: Option<&'a Image>,
    pub samplers: &'a Samplers,
}

/// The texture-space final pass of one object: its exitance over the seen tiles.
pub struct FinalPass<'p> {
    pub pipelines: &'p FastPipelines,
    pub object: usize,
    /// The class plan's `ClassPlan::final_shape`.
    pub shape: (u32, u32),
    pub push: FinalPush,
}

impl Pass for FinalPass<'_> {
    type Io<'a> = FinalIo<'a>;
    fn name(&self) -> String {
        format!("tsd.final[{}]", self.object)
    }
    fn accesses<'a>(&'a self, io: &FinalIo<'a>) -> Vec<Access<'a>> {
        let mut v = vec![
            Access::read(io.irradiance, Usage::SAMPLED_COMPUTE),
            Access::read(io.stretch, Usage::SAMPLED_COMPUTE),
            Access::read(io.foreign_distance, Usage::SAMPLED_COMPUTE),
            Access::read(io.uniforms, Usage::Uniform(Stages::COMPUTE)),
            Access::modify(io.dst, Usage::STORAGE_WRITE_COMPUTE),
        ];
        for l in &io.levels {
            if l.id() != io.irradiance.id() {
                v.push(Access::read(*l, Usage::SAMPLED_COMPUTE));
            }
        }
        if let Some(b) = io.back {
            v.push(Access::read(b, Usage::SAMPLED_COMPUTE));
        }
        v.extend(io.list.accesses());
        v
    }
    fn record(&self, rec: &mut Recorder, io: &FinalIo) -> VkResult<()> {
        let p = self.pipelines.final_for(self.shape)?;
        let (linear, nearest) = (&io.samplers.linear, &io.samplers.nearest);
        let mut levels: Vec<(&Image, &Sampler)> = io.levels.iter().map(|l| (*l, linear)).collect();
        while levels.len() < MAX_GAUSSIANS {
            levels.push(levels[0]);
        }
        let mut binds = vec![
            Bind::new("irradiance", Descriptor::Sampled(io.irradiance, linear)),
            Bind::new("levels", Descriptor::SampledArray(levels)),
            Bind::new("stretch", Descriptor::Sampled(io.stretch, linear)),
            Bind::new("foreign_distance", Descriptor::Sampled(io.foreign_distance, nearest)),
            Bind::new("TsdBlock", Descriptor::Uniform(io.uniforms)),
            Bind::new("dst", Descriptor::StorageImage(io.dst)),
            Bind::new("Tiles", Descriptor::Storage(io.list.tiles)),
        ];
        if let Some(b) = io.back {
            binds.push(Bind::new("back", Descriptor::Sampled(b, nearest)));
        }
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &binds)?;
        let push = FinalPush { tile_offset: io.list.offset, ..self.push };
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.dispatch_indirect(io.list.args, io.list.args_offset);
        Ok(())
    }
}

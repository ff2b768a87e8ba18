//! The splat passes, in frame order:
//!
//! - `splat.reset`: the indirect arguments back to no instances. Writes: both argument buffers
//!   (TransferDst).
//! - `splat.leaves[i]` (compute): level 0 of light i's hierarchy from its light-view maps.
//!   Reads: position, UV/object, normal, flux maps (SampledCompute). Writes: light i's node buffer.
//! - `splat.build[i].l` (compute, `splat-hier`): level l from level l - 1. Reads and writes the
//!   light's node buffer (storage, read-modify-write).
//! - `splat.gbuffer` (graphics): every object's surface position and index from the camera,
//!   with the near field also the irradiance entering there (shaded like the light-view
//!   samples). Reads: frame uniforms, with the near field the shadow maps. Writes: the G-buffer
//!   (and the entry target; ColorAttachment) and its depth.
//! - `splat.near_h`, `splat.near` (compute, `splat-hier`'s near field): the narrow Gaussians
//!   gathered per pixel, along the rows into one part target per Gaussian, then down the
//!   columns. Read: the G-buffer and the entry target or the parts (SampledCompute), materials
//!   (storage), frame uniforms. Write: the parts, then the near-field target (storage images).
//! - `splat.cut[i]` (compute): the cut into the splat buffers and their indirect arguments.
//!   Reads: nodes, materials (storage), frame uniforms, the G-buffer (which samples the near
//!   field sees). Writes: splats and arguments (atomics).
//! - `splat.gbuffer_low` (compute, with low resolution): the half-resolution G-buffer.
//! - `splat.draw` / `splat.draw_low` (graphics, indirect, instanced): the splats, additively.
//!   Reads: arguments (IndirectArgs), splats and materials (vertex and fragment storage), the
//!   G-buffer, frame uniforms. Writes: the accumulation target (ColorAttachment, cleared).
//! - `splat.stats`: copies both argument blocks for `lucent bench`. Reads: arguments
//!   (TransferSrc). Writes: the host-visible stats buffer, then a host-read barrier.

use std::sync::Arc;

use super::{Forest, ACCUM_FORMAT, ARGS_BYTES, ENTRY_FORMAT, GBUFFER_FORMAT, NEAR_PARTS};
use crate::render::gpu_types::SurfacePush;
use crate::render::graph::{Access, Pass};
use crate::render::lightview::LightView;
use crate::render::passes::surface::DEPTH_FORMAT;
use crate::render::passes::vertex_attributes;
use crate::render::shading::ShadingInputs;
use crate::vk::{
    raw, shaders, Bind, Buffer, Context, Descriptor, GraphicsDesc, Image, Pipeline, Recorder, Sampler, Stages, Usage,
    VkResult,
};

pub struct SplatPipelines {
    leaves: Pipeline,
    build: Pipeline,
    cut: Pipeline,
    gbuffer: Pipeline,
    /// The G-buffer with the entering irradiance (`surface.vert` and entry.frag).
    entry: Pipeline,
    near_h: Pipeline,
    near: Pipeline,
    downsample: Pipeline,
    draw: Pipeline,
}

impl SplatPipelines {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        let (stride, all_attrs) = vertex_attributes();
        let mut attrs = all_attrs.clone();
        attrs.retain(|a| a.location == 0);
        let graphics = |name: &str, vs, fs, color: &[raw::Format], depth: bool, blend: bool, stride: u32, attrs| {
            Pipeline::graphics(
                ctx,
                &GraphicsDesc {
                    name,
                    vertex_spv: vs,
                    fragment_spv: Some(fs),
                    vertex_stride: stride,
                    attributes: attrs,
                    color_formats: color.to_vec(),
                    depth_format: depth.then_some(DEPTH_FORMAT),
                    cull: raw::CullModeFlags::NONE,
                    depth_test: depth,
                    depth_write: depth,
                    depth_bias: None,
                    additive_blend: blend,
                },
            )
        };
        Ok(SplatPipelines {
            leaves: Pipeline::compute(ctx, shaders::SPLAT_LEAVES_COMP, "splat_leaves.pipeline")?,
            build: Pipeline::compute(ctx, shaders::SPLAT_BUILD_COMP, "splat_build.pipeline")?,
            cut: Pipeline::compute(ctx, shaders::SPLAT_CUT_COMP, "splat_cut.pipeline")?,
            gbuffer: graphics(
                "splat_gbuffer.pipeline",
                shaders::SPLAT_GBUFFER_VERT,
                shaders::SPLAT_GBUFFER_FRAG,
                &[GBUFFER_FORMAT],
                true,
                false,
                stride,
                attrs,
            )?,
            entry: graphics(
                "splat_entry.pipeline",
                shaders::SURFACE_VERT,
                shaders::SPLAT_ENTRY_FRAG,
                &[GBUFFER_FORMAT, ENTRY_FORMAT],
                true,
                false,
                stride,
                all_attrs,
            )?,
            near_h: Pipeline::compute(ctx, shaders::SPLAT_NEAR_H_COMP, "splat_near_h.pipeline")?,
            near: Pipeline::compute(ctx, shaders::SPLAT_NEAR_COMP, "splat_near.pipeline")?,
            downsample: Pipeline::compute(ctx, shaders::SPLAT_DOWNSAMPLE_COMP, "splat_downsample.pipeline")?,
            draw: graphics(
                "splat_draw.pipeline",
                shaders::SPLAT_SPLAT_VERT,
                shaders::SPLAT_SPLAT_FRAG,
                &[ACCUM_FORMAT],
                false,
                true,
                0,
                vec![],
            )?,
        })
    }
}

/// The arguments with no instances yet (six vertices per splat).
pub struct ResetPass<'p> {
    pub args: &'p [Buffer; 2],
}

impl Pass for ResetPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        "splat.reset".into()
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        self.args.iter().map(|a| Access::write(a, Usage::TransferDst)).collect()
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        let mut empty = [0u32; (ARGS_BYTES / 4) as usize];
        empty[0] = 6;
        for a in self.args {
            rec.update_buffer(a, 0, bytemuck::cast_slice(&empty))?;
        }
        Ok(())
    }
}

pub struct LeavesPass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub view: &'p LightView,
    pub forest: &'p Forest,
    pub nodes: &'p Buffer,
}

impl Pass for LeavesPass<'_> {
    type Io<'a> = &'a Sampler;
    fn name(&self) -> String {
        format!("splat.leaves[{}]", self.view.light_index)
    }
    fn accesses<'a>(&'a self, _: &&'a Sampler) -> Vec<Access<'a>> {
        let v = self.view;
        let mut a: Vec<Access> = [v.position(), v.uv_object(), v.normal(), v.flux()]
            .iter()
            .map(|i| Access::read(*i, Usage::SAMPLED_COMPUTE))
            .collect();
        a.push(Access::write(self.nodes, Usage::STORAGE_WRITE_COMPUTE));
        a
    }
    fn record(&self, rec: &mut Recorder, sampler: &&Sampler) -> VkResult<()> {
        let p = &self.pipelines.leaves;
        let v = self.view;
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("tsm_position", Descriptor::Sampled(v.position(), sampler)),
                Bind::new("tsm_uv_object", Descriptor::Sampled(v.uv_object(), sampler)),
                Bind::new("tsm_normal", Descriptor::Sampled(v.normal(), sampler)),
                Bind::new("tsm_flux", Descriptor::Sampled(v.flux(), sampler)),
                Bind::new("Nodes", Descriptor::Storage(self.nodes)),
            ],
        )?;
        rec.push_constants(p, bytemuck::bytes_of(&self.forest.size0))?;
        rec.dispatch(self.forest.size0.div_ceil(8), self.forest.size0.div_ceil(8), 1);
        Ok(())
    }
}

pub struct BuildPass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub forest: &'p Forest,
    pub level: u32,
    pub nodes: &'p Buffer,
}

impl Pass for BuildPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        format!("splat.build[{}].{}", self.forest.view, self.level)
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        vec![Access::modify(self.nodes, Usage::STORAGE_WRITE_COMPUTE)]
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        let p = &self.pipelines.build;
        let size = self.forest.size0 >> self.level;
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &[Bind::new("Nodes", Descriptor::Storage(self.nodes))])?;
        let push = [size, self.forest.level_offset(self.level), self.forest.level_offset(self.level - 1)];
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.dispatch(size.div_ceil(8), size.div_ceil(8), 1);
        Ok(())
    }
}

pub struct CutPass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub forest: &'p Forest,
    pub nodes: &'p Buffer,
    pub materials: &'p Buffer,
    pub args: &'p [Buffer; 2],
    pub splats: &'p [Buffer; 2],
    pub capacity: u32,
    pub threshold: f32,
    pub hierarchical: bool,
    pub low_factor: f32,
    pub hard_cut: bool,
    /// The narrow Gaussians are gathered in the near field (`NearPass`), not splatted.
    pub near: bool,
    /// `SplatSettings::cutoff` (for the splats' reach).
    pub cutoff: f32,
    /// Splats whose reach lies outside the view are not drawn (`SplatSettings::cull`).
    pub cull: bool,
    /// `SplatSettings::spacing_divisor`.
    pub spacing_divisor: f32,
    pub uniforms: &'p Buffer,
    /// The camera's G-buffer (with the near field: which samples it sees).
    pub gbuffer: &'p Image,
    pub sampler: &'p Sampler,
}

/// Push constants of glsl/splat/cut.comp.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CutPush {
    levels: u32,
    size0: u32,
    capacity: u32,
    threshold: f32,
    low_factor: f32,
    low_sigma: f32,
    flat_splats: u32,
    hard_cut: u32,
    near: u32,
    cutoff: f32,
    cull: u32,
    spacing_scale: f32,
}

/// A Gaussian goes to the low-resolution target when its sigma spans this many of its pixels.
const LOW_SIGMA_PIXELS: f32 = 2.0;

impl Pass for CutPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        format!("splat.cut[{}]", self.forest.view)
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        vec![
            Access::read(self.uniforms, Usage::Uniform(Stages::COMPUTE)),
            Access::read(self.nodes, Usage::STORAGE_READ_COMPUTE),
            Access::read(self.materials, Usage::STORAGE_READ_COMPUTE),
            Access::modify(&self.args[0], Usage::STORAGE_WRITE_COMPUTE),
            Access::modify(&self.args[1], Usage::STORAGE_WRITE_COMPUTE),
            Access::modify(&self.splats[0], Usage::STORAGE_WRITE_COMPUTE),
            Access::modify(&self.splats[1], Usage::STORAGE_WRITE_COMPUTE),
            Access::read(self.gbuffer, Usage::SAMPLED_COMPUTE),
        ]
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        let p = &self.pipelines.cut;
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("frame", Descriptor::Uniform(self.uniforms)),
                Bind::new("Nodes", Descriptor::Storage(self.nodes)),
                Bind::new("Materials", Descriptor::Storage(self.materials)),
                Bind::new("FullArgs", Descriptor::Storage(&self.args[0])),
                Bind::new("FullSplats", Descriptor::Storage(&self.splats[0])),
                Bind::new("LowArgs", Descriptor::Storage(&self.args[1])),
                Bind::new("LowSplats", Descriptor::Storage(&self.splats[1])),
                Bind::new("gbuffer", Descriptor::Sampled(self.gbuffer, self.sampler)),
            ],
        )?;
        let push = CutPush {
            levels: self.forest.levels,
            size0: self.forest.size0,
            capacity: self.capacity,
            threshold: self.threshold,
            low_factor: self.low_factor,
            low_sigma: LOW_SIGMA_PIXELS,
            flat_splats: (!self.hierarchical) as u32,
            hard_cut: self.hard_cut as u32,
            near: self.near as u32,
            cutoff: self.cutoff,
            cull: self.cull as u32,
            spacing_scale: 1.0 / (self.spacing_divisor * self.spacing_divisor),
        };
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.dispatch(self.forest.nodes.div_ceil(64), 1, 1);
        Ok(())
    }
}

/// Every object's surface position from the camera; with `entry`, also the irradiance entering
/// there, each object drawn with `pushes` (its material, and the subsurface objects' pre-scatter
/// albedo mix).
pub struct GBufferPass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub gbuffer: &'p Image,
    pub depth: &'p Image,
    pub entry: Option<(&'p Image, &'p [SurfacePush])>,
}

impl Pass for GBufferPass<'_> {
    type Io<'a> = ShadingInputs<'a>;
    fn name(&self) -> String {
        "splat.gbuffer".into()
    }
    fn accesses<'a>(&'a self, io: &ShadingInputs<'a>) -> Vec<Access<'a>> {
        let mut v = match self.entry {
            Some((e, _)) => {
                let mut v = io.accesses(Stages::GRAPHICS);
                v.push(Access::write(e, Usage::ColorAttachment));
                v
            }
            None => vec![Access::read(io.uniforms, Usage::Uniform(Stages::GRAPHICS))],
        };
        v.push(Access::write(self.gbuffer, Usage::ColorAttachment));
        v.push(Access::write(self.depth, Usage::DepthAttachment));
        v
    }
    fn record(&self, rec: &mut Recorder, io: &ShadingInputs) -> VkResult<()> {
        let Some((entry, pushes)) = self.entry else {
            let p = &self.pipelines.gbuffer;
            rec.begin_rendering(&[(self.gbuffer, Some([0.0; 4]))], Some((self.depth, Some(1.0))));
            rec.bind_pipeline(p);
            rec.push_descriptors(p, &[Bind::new("frame", Descriptor::Uniform(io.uniforms))])?;
            io.scene.draw_with_ids(rec, p)?;
            rec.end_rendering();
            return Ok(());
        };
        let p = &self.pipelines.entry;
        rec.begin_rendering(&[(self.gbuffer, Some([0.0; 4])), (entry, Some([0.0; 4]))], Some((self.depth, Some(1.0))));
        rec.bind_pipeline(p);
        let s = io.scene;
        for (d, push) in s.draws.iter().zip(pushes) {
            rec.push_descriptors(p, &io.material_binds(&s.materials[d.material]))?;
            rec.push_constants(p, bytemuck::bytes_of(push))?;
            s.meshes[d.mesh].draw(rec);
        }
        rec.end_rendering();
        Ok(())
    }
}

/// One direction of the near field's separable gather: along the rows from the entering
/// irradiance into the parts (`horizontal`), or down the columns from the parts into the
/// near-field exitance.
pub struct NearPass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub horizontal: bool,
    pub gbuffer: &'p Image,
    pub entry: &'p Image,
    pub parts: &'p [Image; NEAR_PARTS],
    pub near: &'p Image,
    pub materials: &'p Buffer,
    pub uniforms: &'p Buffer,
    pub cutoff: f32,
}

/// The near field's gather radius cap, in pixels: the widest gathered Gaussian (5 pixels,
/// splat.glsl `near_share`) falls to 1 % of its peak at 3 of its sigmas.
const NEAR_MAX_RADIUS: u32 = 15;

impl Pass for NearPass<'_> {
    type Io<'a> = &'a Sampler;
    fn name(&self) -> String {
        if self.horizontal {
            "splat.near_h".into()
        } else {
            "splat.near".into()
        }
    }
    fn accesses<'a>(&'a self, _: &&'a Sampler) -> Vec<Access<'a>> {
        let mut v = vec![
            Access::read(self.uniforms, Usage::Uniform(Stages::COMPUTE)),
            Access::read(self.gbuffer, Usage::SAMPLED_COMPUTE),
            Access::read(self.materials, Usage::STORAGE_READ_COMPUTE),
        ];
        if self.horizontal {
            v.push(Access::read(self.entry, Usage::SAMPLED_COMPUTE));
            v.extend(self.parts.iter().map(|i| Access::write(i, Usage::STORAGE_WRITE_COMPUTE)));
        } else {
            v.extend(self.parts.iter().map(|i| Access::read(i, Usage::SAMPLED_COMPUTE)));
            v.push(Access::write(self.near, Usage::STORAGE_WRITE_COMPUTE));
        }
        v
    }
    fn record(&self, rec: &mut Recorder, sampler: &&Sampler) -> VkResult<()> {
        let p = if self.horizontal { &self.pipelines.near_h } else { &self.pipelines.near };
        rec.bind_pipeline(p);
        let mut binds = vec![
            Bind::new("frame", Descriptor::Uniform(self.uniforms)),
            Bind::new("gbuffer", Descriptor::Sampled(self.gbuffer, sampler)),
            Bind::new("Materials", Descriptor::Storage(self.materials)),
        ];
        const PARTS: [&str; NEAR_PARTS] = ["part0", "part1", "part2", "part3", "part4", "part5"];
        if self.horizontal {
            binds.push(Bind::new("entry", Descriptor::Sampled(self.entry, sampler)));
            binds.extend(PARTS.iter().zip(self.parts).map(|(n, i)| Bind::new(n, Descriptor::StorageImage(i))));
        } else {
            binds.extend(PARTS.iter().zip(self.parts).map(|(n, i)| Bind::new(n, Descriptor::Sampled(i, sampler))));
            binds.push(Bind::new("near", Descriptor::StorageImage(self.near)));
        }
        rec.push_descriptors(p, &binds)?;
        let push: [u32; 2] = [self.cutoff.to_bits(), NEAR_MAX_RADIUS];
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        let e = self.near.extent();
        rec.dispatch(e.width.div_ceil(8), e.height.div_ceil(8), 1);
        Ok(())
    }
}

pub struct DownsamplePass<'p> {
    pub pipelines: &'p SplatPipelines,
    pub full: &'p Image,
    pub low: &'p Image,
    pub factor: u32,
}

impl Pass for DownsamplePass<'_> {
    type Io<'a> = &'a Sampler;
    fn name(&self) -> String {
        "splat.gbuffer_low".into()
    }
    fn accesses<'a>(&'a self, _: &&'a Sampler) -> Vec<Access<'a>> {
        vec![Access::read(self.full, Usage::SAMPLED_COMPUTE), Access::write(self.low, Usage::STORAGE_WRITE_COMPUTE)]
    }
    fn record(&self, rec: &mut Recorder, sampler: &&Sampler) -> VkResult<()> {
        let p = &self.pipelines.downsample;
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("gbuffer", Descriptor::Sampled(self.full, sampler)),
                Bind::new("low", Descriptor::StorageImage(self.low)),
            ],
        )?;
        rec.push_constants(p, bytemuck::bytes_of(&(self.factor as i32)))?;
        let e = self.low.extent();
        rec.dispatch(e.width.div_ceil(8), e.height.div_ceil(8), 1);
        Ok(())
    }
}

/// The splats of one resolution, additively into its accumulation target.
pub struct DrawPass<'p> {
    pub pipelines: &'p SplatPipelines,
    /// 0: full resolution, 1: low.
    pub which: usize,
    pub args: &'p Buffer,
    pub splats: &'p Buffer,
    pub materials: &'p Buffer,
    pub uniforms: &'p Buffer,
    pub gbuffer_sampler: &'p Sampler,
    /// scale, cutoff, focal_y, aspect.
    pub push: [f32; 4],
    pub capacity: u32,
    /// Every quad covers the whole target (`SplatSettings::whole_quads`).
    pub whole: bool,
    pub gbuffer: &'p Image,
    pub accum: &'p Image,
}

/// Push constants of glsl/splat/splat.vert and .frag.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawPush {
    scale: f32,
    cutoff: f32,
    focal_y: f32,
    aspect: f32,
    capacity: u32,
    whole: u32,
}

impl Pass for DrawPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        if self.which == 0 {
            "splat.draw".into()
        } else {
            "splat.draw_low".into()
        }
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        let d = self;
        vec![
            Access::read(d.uniforms, Usage::Uniform(Stages::GRAPHICS)),
            Access::read(d.args, Usage::IndirectArgs),
            Access::read(d.splats, Usage::StorageRead(Stages::GRAPHICS)),
            Access::read(d.materials, Usage::StorageRead(Stages::GRAPHICS)),
            Access::read(self.gbuffer, Usage::SAMPLED_FRAGMENT),
            Access::write(self.accum, Usage::ColorAttachment),
        ]
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        let d = self;
        let p = &d.pipelines.draw;
        rec.begin_rendering(&[(self.accum, Some([0.0; 4]))], None);
        rec.bind_pipeline(p);
        rec.push_descriptors(
            p,
            &[
                Bind::new("frame", Descriptor::Uniform(d.uniforms)),
                Bind::new("Splats", Descriptor::Storage(d.splats)),
                Bind::new("Materials", Descriptor::Storage(d.materials)),
                Bind::new("gbuffer", Descriptor::Sampled(self.gbuffer, d.gbuffer_sampler)),
            ],
        )?;
        let push = DrawPush {
            scale: d.push[0],
            cutoff: d.push[1],
            focal_y: d.push[2],
            aspect: d.push[3],
            capacity: d.capacity,
            whole: d.whole as u32,
        };
        rec.push_constants(p, bytemuck::bytes_of(&push))?;
        rec.draw_indirect(d.args, 0, 1, ARGS_BYTES as u32);
        rec.end_rendering();
        Ok(())
    }
}

/// Copies the argument blocks for the host (the splat counts of `lucent bench`).
pub struct StatsPass<'p> {
    pub args: &'p [Buffer; 2],
    pub stats: &'p Buffer,
}

impl Pass for StatsPass<'_> {
    type Io<'a> = ();
    fn name(&self) -> String {
        "splat.stats".into()
    }
    fn accesses<'a>(&'a self, _: &()) -> Vec<Access<'a>> {
        vec![
            Access::read(&self.args[0], Usage::TransferSrc),
            Access::read(&self.args[1], Usage::TransferSrc),
            Access::write(self.stats, Usage::TransferDst),
        ]
    }
    fn record(&self, rec: &mut Recorder, _: &()) -> VkResult<()> {
        rec.copy_buffer(&self.args[0], 0, self.stats, 0, ARGS_BYTES);
        rec.copy_buffer(&self.args[1], 0, self.stats, ARGS_BYTES, ARGS_BYTES);
        Ok(())
    }
}

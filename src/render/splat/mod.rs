//! Splatting of light-view irradiance samples.
//!
//! - `--technique splat` (Shah, Konttinen and Pattanaik 2009): every covered light-view texel of a
//!   subsurface object is an irradiance sample (position, normal, object, flux = irradiance x
//!   texel area). Each draws one screen-aligned quad covering the footprint of a sphere of radius
//!   `r_max` (where the material's sum of Gaussians falls below `cutoff` of its peak, in mm); each
//!   covered pixel of the same object adds `R(|x_o - x_i|) flux_i` into a float target. The
//!   distance is 3D, so light through thin parts arrives with no extra term.
//! - `--technique splat-hier` (after Chen, Peers, Zhang and Tong 2012, multiresolution
//!   splatting): the samples form a hierarchy rebuilt on the GPU every frame (summed flux,
//!   flux-weighted position and spread, normal coherence, bounding radius, flux-density range).
//!   A compute pass selects, per Gaussian of the material, a soft cut through it into
//!   indirect-draw buffers: nodes small against the Gaussian (or the pixel footprint) and
//!   coherent stand for their children, with weights that sum to one along every chain, so each
//!   sample's energy is counted exactly once and the cut blends as the light moves. Gaussians
//!   up to about four pixels wide are not splatted: the near field gathers them per pixel from
//!   the irradiance entering the pixels around it (glsl/splat/near.comp). Wide
//!   Gaussians go to a half-resolution target that the resolve upsamples with weights from the
//!   surface positions (no bleeding across objects or silhouettes). One knob,
//!   `SplatSettings::threshold` (`--cluster-threshold`, scene key `cluster_threshold`), trades error
//!   for speed.
//!
//! The resolve is the surface pass's `SPLAT` variant of glsl/surface.frag: boundary terms,
//! albedo and the specular layer, as the other techniques.

pub mod passes;

use std::sync::Arc;

use glam::Mat4;

use super::gpu_scene::GpuMaterial;
use super::gpu_types::{FrameUniforms, TsdUniforms, MAX_GAUSSIANS};
use super::graph::Access;
use super::lightview::LightViewMaps;
use super::passes::output::host_reads;
use super::passes::surface::{camera_pipeline, DEPTH_FORMAT};
use super::shading::{Samplers, ShadingInputs};
use super::subsurface::{subsurface_objects, Subsurface, SubsurfaceSettings};
use super::technique::{PassContext, Setup, SubsurfaceTechnique, SurfaceDraw, Tunable};
use super::Technique;
use crate::scene::Light;
use crate::vk::{
    raw, shaders, Bind, Buffer, Context, Descriptor, Image, ImageDesc, MemoryLocation, Pipeline, Stages, Usage,
    VkError, VkResult,
};
use passes::{
    BuildPass, CutPass, DownsamplePass, DrawPass, GBufferPass, LeavesPass, NearPass, ResetPass, SplatPipelines,
    StatsPass,
};

/// Bytes of one hierarchy node (glsl/splat/splat.glsl `Node`).
pub const NODE_BYTES: u64 = 80;
/// Bytes of one splat (`Splat`).
pub const SPLAT_BYTES: u64 = 80;
/// Bytes of the indirect arguments (`SplatArgs`).
pub const ARGS_BYTES: u64 = 16 + 16 * 4;
/// Exitance accumulation format (additive blending of many small contributions).
pub const ACCUM_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const GBUFFER_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
/// Entering irradiance per pixel (the near field's input).
pub const ENTRY_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
/// The near field's exitance (a storage image).
pub const NEAR_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
/// Its row sums, one target per gathered Gaussian (glsl/splat/splat.glsl `NEAR_GAUSSIANS`).
pub const NEAR_PARTS: usize = 6;
pub const NEAR_PART_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
/// The low-resolution target's pixel size in camera-target pixels.
pub const LOW_FACTOR: u32 = 2;

/// The largest storage-buffer range every Vulkan device binds (the spec's minimum of
/// `maxStorageBufferRange`): each light's nodes live in a buffer of their own within it, and the
/// splat buffers hold at most this many bytes (the cut reports splats over their capacity).
pub const STORAGE_RANGE: u64 = 1 << 27;

/// Splats the splat buffers hold for `nodes` nodes in all: one per node, within STORAGE_RANGE.
pub fn splat_capacity(nodes: u64) -> u32 {
    nodes.clamp(1, STORAGE_RANGE / SPLAT_BYTES) as u32
}

/// The default cluster threshold.
pub const DEFAULT_THRESHOLD: f32 = 1.0;

/// Settings of the splat techniques.
#[derive(Clone, Debug)]
pub struct SplatSettings {
    /// Cluster threshold of `splat-hier`: how large a node may be against the Gaussian it
    /// splats (as a fraction of its variance, the Gaussian taken as at least a pixel wide) and
    /// how much normal and flux variation it may hold. 0 keeps every sample; larger is faster
    /// and coarser.
    pub threshold: f32,
    /// Light-view map size for the splat techniques (default: the light's shadow-map size, at
    /// most 512: every texel is a sample).
    pub resolution: Option<u32>,
    /// A Gaussian's splat ends where it falls below this fraction of its peak (the cut-off part
    /// is renormalised, so no energy is lost).
    pub cutoff: f32,
    /// Accumulate wide Gaussians at half resolution (`splat-hier` only).
    pub low_resolution: bool,
    /// Accept nodes all or nothing instead of blending them in (`splat-hier`; only for
    /// showing the flicker that the blending removes).
    pub hard_cut: bool,
    /// `splat-hier`: Gaussians up to about four pixels wide are not splatted; the near field
    /// gathers them per pixel from the irradiance that entered the pixels around it (computed
    /// there as the light-view samples compute it), which is what their splats would add up to.
    pub near_field: bool,
    /// Skip splats whose reach lies wholly outside the camera's view (they add to no pixel).
    /// Off only to check that culling changes nothing.
    pub cull: bool,
    /// Offset of the light-view sample grid, in texels (`LightViewMaps::with_jitter`; zero
    /// but for the splat sweep's supersampled reference).
    pub light_view_jitter: [f32; 2],
    /// N where this render is one of N x N whose light-view grids are offset by 1/N texel and
    /// whose mean is taken (the splat sweep's reference), else 1: the samples' spacing floor
    /// (splat.glsl `Splat::misc`) and each leaf's spread over its texel are then those of the
    /// grids' union, whose samples lie 1/N as far apart, so that the mean is flat splatting of
    /// the union's samples.
    pub spacing_divisor: f32,
    /// Draw every splat's quad over the whole target instead of its reach. Only to check that
    /// the reach (splat.glsl `splat_quad_reach`) drops no fragment that adds anything.
    pub whole_quads: bool,
}

impl Default for SplatSettings {
    fn default() -> Self {
        SplatSettings {
            threshold: DEFAULT_THRESHOLD,
            resolution: None,
            cutoff: 0.01,
            low_resolution: true,
            hard_cut: false,
            near_field: true,
            cull: true,
            light_view_jitter: [0.0; 2],
            spacing_divisor: 1.0,
            whole_quads: false,
        }
    }
}

/// One light's hierarchy, in a node buffer of its own: level 0 first, then each coarser level.
#[derive(Clone, Copy, Debug)]
pub struct Forest {
    pub view: usize,
    pub size0: u32,
    pub levels: u32,
    /// Nodes of all levels.
    pub nodes: u32,
}

impl Forest {
    /// The first node of level `l`.
    pub fn level_offset(&self, l: u32) -> u32 {
        (0..l).map(|i| (self.size0 >> i) * (self.size0 >> i)).sum::<u32>()
    }
}

/// Targets at the camera passes' size.
pub struct SplatTargets {
    pub gbuffer: Image,
    pub depth: Image,
    pub accum: Image,
    /// Half resolution (hierarchical splatting with `low_resolution`).
    pub low: Option<(Image, Image)>,
    /// The near field's targets (`near_field`).
    pub near: Option<NearTargets>,
}

/// The near field's: the entering irradiance, the row sums per Gaussian, the exitance.
pub struct NearTargets {
    pub entry: Image,
    pub parts: [Image; NEAR_PARTS],
    pub near: Image,
}

pub struct SplatTechnique {
    hierarchical: bool,
    settings: SplatSettings,
    objects: Vec<Subsurface>,
    maps: LightViewMaps,
    forests: Vec<Forest>,
    /// `TsdParams` per draw index (storage).
    materials: Buffer,
    /// One per light (forest).
    nodes: Vec<Buffer>,
    /// Full- and low-resolution indirect arguments and splats.
    args: [Buffer; 2],
    splats: [Buffer; 2],
    capacity: u32,
    /// Host-visible copy of both argument blocks, for `stats`.
    stats: Buffer,
    /// `SplatView` of the resolve.
    view_uniform: Buffer,
    pipelines: SplatPipelines,
    surface: Pipeline,
    targets: Option<SplatTargets>,
}

impl SplatTechnique {
    /// `None` when no object has a subsurface material.
    pub fn new(setup: &mut Setup, hierarchical: bool) -> VkResult<Option<Self>> {
        let name = if hierarchical { "splat-hier" } else { "splat" };
        let sss = subsurface_objects(setup.scene, name);
        if sss.is_empty() {
            return Ok(None);
        }
        let ctx = setup.ctx;
        let o = setup.options;
        let mut objects = Vec::new();
        for (i, g) in sss {
            let obj = &setup.scene.objects[i];
            objects.push(Subsurface::new(ctx, i, obj, &setup.scene.materials[obj.material], g, &o.subsurface, 0)?);
        }
        let draws: Vec<usize> = objects.iter().map(|s| s.object).collect();
        let resolution = o.splat.resolution.or(o.tsm.resolution);
        let default_res = setup.scene.lights.iter().map(|l| l.shadow_map_size.min(512)).max().unwrap_or(512);
        let maps = LightViewMaps::new(
            ctx,
            setup.upload,
            setup.scene,
            setup.gpu,
            draws,
            Technique::Splat.light_view_contents().expect("splatting has light-view maps"),
            Some(resolution.unwrap_or(default_res)),
        )?
        .with_jitter(&setup.scene.lights, o.splat.light_view_jitter.into());
        let materials = Buffer::with_data(
            ctx,
            bytemuck::cast_slice(&draw_params(&objects, setup.scene.objects.len())),
            raw::BufferUsageFlags::STORAGE_BUFFER,
            "splat.materials",
        )?;
        use raw::BufferUsageFlags as B;
        let mut forests = Vec::new();
        let mut nodes = Vec::new();
        for (k, v) in maps.views.iter().enumerate() {
            let levels = if hierarchical { v.size.trailing_zeros() + 1 } else { 1 };
            let count: u32 = (0..levels).map(|l| (v.size >> l) * (v.size >> l)).sum();
            let bytes = count as u64 * NODE_BYTES;
            if bytes > STORAGE_RANGE {
                return Err(VkError::Other(format!(
                    "{name} at {}² light-view texels: light #{}'s nodes need {} MiB, over the {} MiB that every \
                     Vulkan device can bind as one storage buffer; use --light-view-resolution {} or less",
                    v.size,
                    v.light_index + 1,
                    bytes >> 20,
                    STORAGE_RANGE >> 20,
                    v.size / 2
                )));
            }
            forests.push(Forest { view: k, size0: v.size, levels, nodes: count });
            nodes.push(Buffer::new(
                ctx,
                bytes.max(NODE_BYTES),
                B::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "splat.nodes",
            )?);
        }
        let capacity = splat_capacity(forests.iter().map(|f| f.nodes as u64).sum());
        let args_usage = B::STORAGE_BUFFER | B::INDIRECT_BUFFER | B::TRANSFER_DST | B::TRANSFER_SRC;
        let args = [
            Buffer::new(ctx, ARGS_BYTES, args_usage, MemoryLocation::GpuOnly, "splat.args.full")?,
            Buffer::new(ctx, ARGS_BYTES, args_usage, MemoryLocation::GpuOnly, "splat.args.low")?,
        ];
        let splat_bytes = capacity as u64 * SPLAT_BYTES;
        let splats = [
            Buffer::new(ctx, splat_bytes, B::STORAGE_BUFFER, MemoryLocation::GpuOnly, "splat.splats.full")?,
            Buffer::new(
                ctx,
                if hierarchical { splat_bytes } else { SPLAT_BYTES },
                B::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                "splat.splats.low",
            )?,
        ];
        let stats = Buffer::new(ctx, 2 * ARGS_BYTES, B::TRANSFER_DST, MemoryLocation::GpuToCpu, "splat.stats")?;
        let low = hierarchical && o.splat.low_resolution;
        let view = view_uniforms(low, hierarchical && o.splat.near_field);
        let view_uniform = Buffer::with_data(ctx, bytemuck::bytes_of(&view), B::UNIFORM_BUFFER, "splat.view")?;
        Ok(Some(SplatTechnique {
            hierarchical,
            settings: o.splat.clone(),
            objects,
            maps,
            forests,
            materials,
            nodes,
            args,
            splats,
            capacity,
            stats,
            view_uniform,
            pipelines: SplatPipelines::new(ctx)?,
            surface: camera_pipeline(ctx, "splat_final.pipeline", shaders::SPLAT_FINAL_FRAG)?,
            targets: None,
        }))
    }

    fn sss_of(&self, object: usize) -> Option<&Subsurface> {
        self.objects.iter().find(|s| s.object == object)
    }

    fn low(&self) -> bool {
        self.hierarchical && self.settings.low_resolution
    }

    fn near(&self) -> bool {
        self.hierarchical && self.settings.near_field
    }
}

/// The resolve's `SplatView` (glsl/surface.frag `splat_view`).
fn view_uniforms(low: bool, near: bool) -> [f32; 4] {
    [if low { LOW_FACTOR as f32 } else { 0.0 }, if near { 1.0 } else { 0.0 }, 0.0, 0.0]
}

/// Per-draw materials: the subsurface objects' TsdParams, zero elsewhere.
fn draw_params(objects: &[Subsurface], draws: usize) -> Vec<TsdUniforms> {
    let mut params = vec![TsdUniforms::default(); draws.max(1)];
    for s in objects {
        params[s.object] = s.params;
    }
    params
}

/// The key of the cluster threshold in `tunables` (as the scene file and the command line spell it).
const CLUSTER_THRESHOLD: &str = "cluster_threshold";

impl SubsurfaceTechnique for SplatTechnique {
    fn name(&self) -> &'static str {
        if self.hierarchical {
            "splat-hier"
        } else {
            "splat"
        }
    }

    fn frame_uniforms(&self, u: &mut FrameUniforms) {
        self.maps.frame_uniforms(u);
    }

    fn set_lights(&mut self, lights: &[Light]) {
        self.maps.set_lights(lights);
    }

    fn set_subsurface(&mut self, settings: &SubsurfaceSettings) -> VkResult<()> {
        for s in &mut self.objects {
            s.apply(settings)?;
        }
        let draws = self.materials.size as usize / std::mem::size_of::<TsdUniforms>();
        self.materials.write(0, bytemuck::cast_slice(&draw_params(&self.objects, draws)))
    }

    /// Hierarchical splatting's cluster threshold (the flat technique keeps every sample).
    fn tunables(&self) -> Vec<Tunable> {
        if !self.hierarchical {
            return Vec::new();
        }
        vec![Tunable {
            name: CLUSTER_THRESHOLD,
            label: "splat clustering threshold",
            value: self.settings.threshold,
            min: 0.0,
            max: 16384.0,
        }]
    }

    fn set_tunable(&mut self, name: &str, value: f32) -> VkResult<()> {
        if !(self.hierarchical && name == CLUSTER_THRESHOLD) {
            return Err(VkError::Other(format!("technique {} has no setting {name:?}", self.name())));
        }
        if !(value.is_finite() && value >= 0.0) {
            return Err(VkError::Other(format!("cluster threshold {value} must be a number >= 0")));
        }
        self.settings.threshold = value;
        Ok(())
    }

    fn resize(&mut self, ctx: &Arc<Context>, width: u32, height: u32) -> VkResult<()> {
        use raw::ImageUsageFlags as U;
        let color = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        let img = |w: u32, h: u32, f, usage, name: &str| Image::new(ctx, ImageDesc::new_2d(w, h, f, usage), name);
        let low = if self.low() {
            let (lw, lh) = (width.div_ceil(LOW_FACTOR), height.div_ceil(LOW_FACTOR));
            Some((
                img(lw, lh, GBUFFER_FORMAT, U::STORAGE | U::SAMPLED, "splat.gbuffer_low")?,
                img(lw, lh, ACCUM_FORMAT, color, "splat.accum_low")?,
            ))
        } else {
            None
        };
        let near = if self.near() {
            let storage = U::STORAGE | U::SAMPLED | U::TRANSFER_SRC;
            let part = |k: usize| img(width, height, NEAR_PART_FORMAT, storage, &format!("splat.near_part{k}"));
            Some(NearTargets {
                entry: img(width, height, ENTRY_FORMAT, color, "splat.entry")?,
                parts: [part(0)?, part(1)?, part(2)?, part(3)?, part(4)?, part(5)?],
                near: img(width, height, NEAR_FORMAT, storage, "splat.near")?,
            })
        } else {
            None
        };
        self.targets = Some(SplatTargets {
            gbuffer: img(width, height, GBUFFER_FORMAT, color, "splat.gbuffer")?,
            depth: img(width, height, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT, "splat.depth")?,
            accum: img(width, height, ACCUM_FORMAT, color, "splat.accum")?,
            low,
            near,
        });
        Ok(())
    }

    fn record(&self, cx: &mut PassContext, shading: &ShadingInputs) -> VkResult<()> {
        let t = self.targets.as_ref().expect("resized at creation");
        let s = shading.scene;
        let pushes: Vec<_> = self
            .maps
            .objects
            .iter()
            .map(|&o| {
                let d = &s.draws[o];
                self.sss_of(o).expect("splat objects are subsurface").push(&s.materials[d.material], d.model)
            })
            .collect();
        self.maps.record(cx, shading, &pushes)?;
        let p = &self.pipelines;
        cx.runner.run(cx.rec, &ResetPass { args: &self.args }, &())?;
        for f in &self.forests {
            let v = &self.maps.views[f.view];
            cx.runner.run(
                cx.rec,
                &LeavesPass { pipelines: p, view: v, forest: f, nodes: &self.nodes[f.view] },
                &&cx.samplers.nearest,
            )?;
            for l in 1..f.levels {
                let build = BuildPass { pipelines: p, forest: f, level: l, nodes: &self.nodes[f.view] };
                cx.runner.run(cx.rec, &build, &())?;
            }
        }
        // With the near field every object is shaded with its material (the subsurface ones with
        // their pre-scatter albedo mix, as the light-view samples are).
        let entry_pushes: Vec<_> = match t.near {
            Some(_) => (0..s.draws.len())
                .map(|di| match self.sss_of(di) {
                    Some(sss) => sss.push(&s.materials[s.draws[di].material], s.draws[di].model),
                    None => s.push_with_id(di),
                })
                .collect(),
            None => Vec::new(),
        };
        let gbuffer = GBufferPass {
            pipelines: p,
            gbuffer: &t.gbuffer,
            depth: &t.depth,
            entry: t.near.as_ref().map(|n| (&n.entry, &entry_pushes[..])),
        };
        cx.runner.run(cx.rec, &gbuffer, shading)?;
        if let Some(n) = &t.near {
            for horizontal in [true, false] {
                let pass = NearPass {
                    pipelines: p,
                    horizontal,
                    gbuffer: &t.gbuffer,
                    entry: &n.entry,
                    parts: &n.parts,
                    near: &n.near,
                    materials: &self.materials,
                    uniforms: shading.uniforms,
                    cutoff: self.settings.cutoff,
                };
                cx.runner.run(cx.rec, &pass, &&cx.samplers.nearest)?;
            }
        }
        // The cut after the G-buffer: with the near field it reads which samples the camera sees.
        for f in &self.forests {
            let cut = CutPass {
                pipelines: p,
                forest: f,
                nodes: &self.nodes[f.view],
                materials: &self.materials,
                args: &self.args,
                splats: &self.splats,
                capacity: self.capacity,
                threshold: if self.hierarchical { self.settings.threshold } else { 0.0 },
                hierarchical: self.hierarchical,
                low_factor: if self.low() { LOW_FACTOR as f32 } else { 0.0 },
                hard_cut: self.settings.hard_cut,
                near: self.near(),
                cutoff: self.settings.cutoff,
                cull: self.settings.cull,
                spacing_divisor: self.settings.spacing_divisor,
                uniforms: shading.uniforms,
                gbuffer: &t.gbuffer,
                sampler: &cx.samplers.nearest,
            };
            cx.runner.run(cx.rec, &cut, &())?;
        }
        if let Some((gl, _)) = &t.low {
            cx.runner.run(
                cx.rec,
                &DownsamplePass { pipelines: p, full: &t.gbuffer, low: gl, factor: LOW_FACTOR },
                &&cx.samplers.nearest,
            )?;
        }
        let focal_y = 1.0 / (cx.view.camera.fov_y_deg.to_radians() * 0.5).tan();
        let aspect = cx.view.width as f32 / cx.view.height as f32;
        let push = |scale: f32| [scale, self.settings.cutoff, focal_y, aspect];
        let full = DrawPass {
            pipelines: p,
            which: 0,
            args: &self.args[0],
            splats: &self.splats[0],
            materials: &self.materials,
            uniforms: shading.uniforms,
            gbuffer_sampler: &cx.samplers.nearest,
            push: push(1.0),
            capacity: self.capacity,
            whole: self.settings.whole_quads,
            gbuffer: &t.gbuffer,
            accum: &t.accum,
        };
        cx.runner.run(cx.rec, &full, &())?;
        if let Some((gl, al)) = &t.low {
            let low = DrawPass {
                which: 1,
                args: &self.args[1],
                splats: &self.splats[1],
                push: push(LOW_FACTOR as f32),
                gbuffer: gl,
                accum: al,
                ..full
            };
            cx.runner.run(cx.rec, &low, &())?;
        }
        cx.runner.run(cx.rec, &StatsPass { args: &self.args, stats: &self.stats }, &())?;
        cx.runner.prepare(cx.rec, "splat.stats.host", &host_reads(&[&self.stats]))
    }

    fn surface_accesses(&self) -> Vec<Access<'_>> {
        let t = self.targets.as_ref().expect("resized at creation");
        let mut v: Vec<Access> =
            self.objects.iter().map(|s| Access::read(&s.uniforms, Usage::Uniform(Stages::FRAGMENT))).collect();
        v.push(Access::read(&self.view_uniform, Usage::Uniform(Stages::FRAGMENT)));
        v.push(Access::read(&t.accum, Usage::SAMPLED_FRAGMENT));
        v.push(Access::read(&t.gbuffer, Usage::SAMPLED_FRAGMENT));
        if let Some((gl, al)) = &t.low {
            v.push(Access::read(gl, Usage::SAMPLED_FRAGMENT));
            v.push(Access::read(al, Usage::SAMPLED_FRAGMENT));
        }
        if let Some(n) = &t.near {
            v.push(Access::read(&n.near, Usage::SAMPLED_FRAGMENT));
        }
        v
    }

    fn surface_draw<'a>(
        &'a self,
        object: usize,
        mat: &GpuMaterial,
        model: Mat4,
        samplers: &'a Samplers,
    ) -> Option<SurfaceDraw<'a>> {
        let sss = self.sss_of(object)?;
        let t = self.targets.as_ref()?;
        let n = &samplers.nearest;
        let (gl, al) = t.low.as_ref().map(|(g, a)| (g, a)).unwrap_or((&t.gbuffer, &t.accum));
        let binds = vec![
            Bind::new("SssBlock", Descriptor::Uniform(&sss.uniforms)),
            Bind::new("SplatView", Descriptor::Uniform(&self.view_uniform)),
            Bind::new("splat_full", Descriptor::Sampled(&t.accum, n)),
            Bind::new("splat_low", Descriptor::Sampled(al, n)),
            Bind::new("gbuffer_full", Descriptor::Sampled(&t.gbuffer, n)),
            Bind::new("gbuffer_low", Descriptor::Sampled(gl, n)),
            // (Without the near field the resolve reads nothing here.)
            Bind::new("splat_near", Descriptor::Sampled(t.near.as_ref().map(|x| &x.near).unwrap_or(&t.accum), n)),
        ];
        Some(SurfaceDraw { pipeline: &self.surface, binds, push: sss.push(mat, model) })
    }

    fn debug_images(&self) -> Vec<(String, &Image)> {
        let mut v = self.maps.debug_images();
        if let Some(t) = &self.targets {
            v.push(("splat.accum".into(), &t.accum));
            v.push(("splat.gbuffer".into(), &t.gbuffer));
            if let Some((g, a)) = &t.low {
                v.push(("splat.gbuffer_low".into(), g));
                v.push(("splat.accum_low".into(), a));
            }
            if let Some(n) = &t.near {
                v.push(("splat.entry".into(), &n.entry));
                v.push(("splat.near".into(), &n.near));
            }
        }
        v
    }

    fn stats(&self) -> Vec<(String, f64)> {
        let Ok(bytes) = self.stats.mapped() else { return Vec::new() };
        let words: &[u32] = bytemuck::cast_slice(&bytes[..2 * ARGS_BYTES as usize]);
        let stride = (ARGS_BYTES / 4) as usize;
        let (full, low) = (words[1].min(self.capacity), words[stride + 1].min(self.capacity));
        let mut v = vec![("splats".to_string(), (full + low) as f64), ("splats.full".to_string(), full as f64)];
        if self.low() {
            v.push(("splats.low".to_string(), low as f64));
        }
        let samples: u32 = self.forests.iter().map(|f| f.size0 * f.size0).sum();
        v.push(("light-view texels".to_string(), samples as f64));
        if self.hierarchical {
            let levels: Vec<u32> = (0..16).map(|l| words[4 + l] + words[stride + 4 + l]).collect();
            let used = levels.iter().rposition(|c| *c != 0).map(|i| i + 1).unwrap_or(0);
            let list: Vec<String> = levels[..used].iter().map(|c| c.to_string()).collect();
            v.push((format!("splats per level 0.. [{}]", list.join(", ")), (full + low) as f64));
        }
        if words[1] > self.capacity || words[stride + 1] > self.capacity {
            let over = words[1].saturating_sub(self.capacity) + words[stride + 1].saturating_sub(self.capacity);
            v.push(("splats dropped (over capacity)".to_string(), over as f64));
        }
        v
    }
}

/// Number of Gaussians a material's `TsdParams` holds.
pub fn gaussian_count(p: &TsdUniforms) -> usize {
    (p.params[0] as usize).min(MAX_GAUSSIANS)
}

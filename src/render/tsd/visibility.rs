//! Culling for the optimised texture-space diffusion: which texels of each object's maps the
//! camera can see this frame, as tile lists of the passes that need them.
//!
//! 1. `tsd.visibility`: every object drawn from the camera at 1/[`VIS_FACTOR`] of the camera's
//!    size with its depth test, writing each pixel's map coordinate and object (and world
//!    position): the surface points it holds are exactly those in the frustum, facing the camera
//!    and not occluded. At the camera's own size (VIS_FACTOR 1) they are exactly the points
//!    the surface pass shades.
//! 2. Per object (`tsd.cull[o].*`): clear its visibility grid (cells of
//!    [`plan::CELL_TEXELS`]² texels of its largest map) and the dispatch arguments; mark the
//!    cells of its seen pixels, and with translucency the cells of their back points (the
//!    light-facing surface behind them in each translucent shadow map, which the final pass reads
//!    there); the Chebyshev distance of every cell to a marked one, in two separable passes;
//!    then one tile list per culled pass: the tiles of its output with a cell within its margin
//!    ([`plan::ClassPlan`]), counted into indirect dispatch arguments.

use std::sync::Arc;

use super::passes::FastPipelines;
use super::plan::{self, ClassPlan, TILE};
use crate::render::gpu_scene::upload_image;
use crate::render::graph::{Access, Pass};
use crate::render::lightview::LightViewMaps;
use crate::render::passes::output::host_reads;
use crate::render::shading::{Samplers, ShadingInputs};
use crate::render::technique::PassContext;
use crate::vk::{
    raw, Bind, Buffer, Context, Descriptor, Frame, Image, ImageDesc, MemoryLocation, Recorder, Stages, Usage, VkError,
    VkResult,
};

/// The visibility pre-pass renders at 1/VIS_FACTOR of the camera passes' size per axis. At 2
/// it missed slivers a pixel wide (skin-backlit: the inside of the open neck seen past its
/// rim), whose texels then stayed unlit and rendered black: tsd+tsm 2.2 % from the reference at
/// 640x360. At 1 the pre-pass costs 16 ms instead of 7 at 1280x720, and marks fewer cells (its
/// footprints are smaller): the tsd frame was no slower.
pub const VIS_FACTOR: u32 = 1;
pub const MAP_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const WORLD_FORMAT: raw::Format = raw::Format::R32G32B32A32_SFLOAT;
pub const FOOTPRINT_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;
pub const DEPTH_FORMAT: raw::Format = raw::Format::D32_SFLOAT;
/// Cells of the visibility grid, their distances and covered texels.
pub const CELL_FORMAT: raw::Format = raw::Format::R32_UINT;

/// The pre-pass targets (made at the camera passes' size by `resize`).
pub struct VisibilityTargets {
    /// Map coordinate t, object index + 1, coverage.
    pub map: Image,
    /// World position (mm); only with translucency (the back points' culling reads it).
    pub world: Option<Image>,
    /// The map coordinate's derivatives (the map area each pixel spans).
    pub footprint: Image,
    pub depth: Image,
}

impl VisibilityTargets {
    /// `world`: also the world position target (tsd+tsm).
    pub fn new(ctx: &Arc<Context>, width: u32, height: u32, world: bool) -> VkResult<Self> {
        let (w, h) = target_size(width, height);
        use raw::ImageUsageFlags as U;
        let color = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        Ok(VisibilityTargets {
            map: Image::new(ctx, ImageDesc::new_2d(w, h, MAP_FORMAT, color), "tsd.visibility.map")?,
            world: if world {
                Some(Image::new(ctx, ImageDesc::new_2d(w, h, WORLD_FORMAT, color), "tsd.visibility.world")?)
            } else {
                None
            },
            footprint: Image::new(ctx, ImageDesc::new_2d(w, h, FOOTPRINT_FORMAT, color), "tsd.visibility.footprint")?,
            depth: Image::new(
                ctx,
                ImageDesc::new_2d(w, h, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT),
                "tsd.visibility.depth",
            )?,
        })
    }

    /// The colour targets in attachment order ([`colour_formats`]).
    fn colour(&self) -> Vec<&Image> {
        [&self.map].into_iter().chain(&self.world).chain([&self.footprint]).collect()
    }
}

/// The pre-pass's colour formats in attachment order: the world position only with
/// translucency (as `VisibilityTargets::new` makes them, and the shader variants write them).
pub fn colour_formats(world: bool) -> Vec<raw::Format> {
    [MAP_FORMAT].into_iter().chain(world.then_some(WORLD_FORMAT)).chain([FOOTPRINT_FORMAT]).collect()
}

/// The pre-pass size for camera passes of `width` x `height`.
pub fn target_size(width: u32, height: u32) -> (u32, u32) {
    (width.div_ceil(VIS_FACTOR).max(1), height.div_ceil(VIS_FACTOR).max(1))
}

/// Every object from the camera into the visibility targets.
pub struct VisibilityPass<'p> {
    pub pipelines: &'p FastPipelines,
    pub targets: &'p VisibilityTargets,
}

impl Pass for VisibilityPass<'_> {
    type Io<'a> = ShadingInputs<'a>;
    fn name(&self) -> String {
        "tsd.visibility".into()
    }
    fn accesses<'a>(&'a self, io: &ShadingInputs<'a>) -> Vec<Access<'a>> {
        let t = self.targets;
        let mut v = vec![Access::read(io.uniforms, Usage::Uniform(Stages::GRAPHICS))];
        v.extend(t.colour().into_iter().map(|i| Access::write(i, Usage::ColorAttachment)));
        v.push(Access::write(&t.depth, Usage::DepthAttachment));
        v
    }
    fn record(&self, rec: &mut Recorder, io: &ShadingInputs) -> VkResult<()> {
        let p = &self.pipelines.visibility;
        let t = self.targets;
        let clear = Some([0.0; 4]);
        let targets: Vec<_> = t.colour().into_iter().map(|i| (i, clear)).collect();
        rec.begin_rendering(&targets, Some((&t.depth, Some(1.0))));
        rec.bind_pipeline(p);
        rec.push_descriptors(p, &[Bind::new("frame", Descriptor::Uniform(io.uniforms))])?;
        io.scene.draw_with_ids(rec, p)?;
        rec.end_rendering();
        Ok(())
    }
}

/// The passes of one size class that run over culled tile lists, in list order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ListKind {
    /// The irradiance pass (lit tiles).
    Irradiance,
    Final,
    /// The U pass of wide level k (its output: the level's width, the input's height).
    ChainU(usize),
    /// The V pass of wide level k.
    ChainV(usize),
}

/// One list's geometry: its pass's output size, the cells a tile covers, its margin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ListSpec {
    pub kind: ListKind,
    pub width: u32,
    pub height: u32,
    pub margin_cells: u32,
}

impl ListSpec {
    pub fn tiles(&self) -> (u32, u32) {
        (self.width.div_ceil(TILE), self.height.div_ceil(TILE))
    }
}

/// The tile lists of one size class of an object whose largest map is `max_res`.
pub fn list_specs(p: &ClassPlan, stats: &plan::AtlasStats, max_res: u32) -> Vec<ListSpec> {
    let cells = |mm: f32| plan::margin_cells(mm, stats, max_res);
    let r = p.res;
    let mut v = vec![
        ListSpec { kind: ListKind::Irradiance, width: r, height: r, margin_cells: cells(p.irradiance_margin) },
        // The final pass: the seen tiles and one tile (of the class) around them.
        ListSpec { kind: ListKind::Final, width: r, height: r, margin_cells: cells(0.0) + max_res / r },
    ];
    for k in p.wide() {
        let (w, h) = (r >> p.shift(k), r >> p.input_shift(k));
        v.push(ListSpec { kind: ListKind::ChainU(k), width: w, height: h, margin_cells: cells(p.temp_margin[k]) });
        v.push(ListSpec { kind: ListKind::ChainV(k), width: w, height: w, margin_cells: cells(p.level_margin[k]) });
    }
    v
}

/// Bytes of one list's dispatch arguments (x, y, z, pad).
const ARGS_STRIDE: u64 = 16;
/// Counters after the lists' arguments: covered texels of seen cells, of lit cells.
const COUNTERS: u64 = 2;

/// `glsl/tsd/cull_lists.comp`'s `List`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuList {
    tiles_x: u32,
    tiles_y: u32,
    cells_x: u32,
    cells_y: u32,
    margin: u32,
    offset: u32,
    pad: [u32; 2],
}

/// One size class's lists on the GPU: the specs buffer and where each list's tiles start.
pub struct ClassLists {
    pub specs: Vec<ListSpec>,
    pub offsets: Vec<u32>,
    buffer: Buffer,
    max_tiles: (u32, u32),
}

/// The culling state of one object: its visibility grid, distance field, lists and counters.
pub struct Culling {
    /// Edge of the visibility grid (cells).
    pub grid: u32,
    pub cells: Image,
    pub distance_x: Image,
    pub distance: Image,
    /// Covered texels (of the largest map) per cell, from the CPU (left readable by every stage).
    pub covered: Image,
    pub covered_total: u64,
    pub classes: Vec<ClassLists>,
    /// Dispatch arguments of every list of a class, then the counters.
    pub args: Buffer,
    pub tiles: Buffer,
    /// Host-visible copy of `args` (for `stats`).
    pub stats: Buffer,
    /// The irradiance pass's margin (cells) per class.
    pub irradiance_margin: Vec<u32>,
    max_lists: usize,
}

/// The bytes `Culling::new` allocates for an object (the memory estimate).
pub fn culling_bytes(max_res: u32, class_specs: &[Vec<ListSpec>]) -> u64 {
    let grid = (max_res / plan::CELL_TEXELS).max(1) as u64;
    let images = 4 * grid * grid * 4;
    let max_lists = class_specs.iter().map(|s| s.len()).max().unwrap_or(0) as u64;
    let args = (max_lists * ARGS_STRIDE + COUNTERS * 4).max(4);
    let tiles = class_specs.iter().map(|s| total_tiles(s) as u64).max().unwrap_or(0).max(1) * 4;
    let specs: u64 = class_specs.iter().map(|s| (s.len() as u64 * 32).max(4)).sum();
    images + 2 * args + tiles + specs
}

fn total_tiles(specs: &[ListSpec]) -> u32 {
    specs.iter().map(|s| s.tiles().0 * s.tiles().1).sum()
}

impl Culling {
    /// `covered`: per texel of the largest map (`max_res`²), whether a chart covers it.
    pub fn new(
        ctx: &Arc<Context>,
        upload: &mut Frame,
        name: &str,
        max_res: u32,
        covered: &[bool],
        classes: Vec<(Vec<ListSpec>, u32)>,
    ) -> VkResult<Culling> {
        use raw::BufferUsageFlags as B;
        use raw::ImageUsageFlags as U;
        let grid = (max_res / plan::CELL_TEXELS).max(1);
        let cell_image = |usage, what: &str| {
            Image::new(ctx, ImageDesc::new_2d(grid, grid, CELL_FORMAT, usage), &format!("tsd[{name}].{what}"))
        };
        let mut per_cell = vec![0u32; (grid * grid) as usize];
        for (i, c) in covered.iter().enumerate() {
            if *c {
                let (x, y) = (i as u32 % max_res, i as u32 / max_res);
                let cell = (y / plan::CELL_TEXELS).min(grid - 1) * grid + (x / plan::CELL_TEXELS).min(grid - 1);
                per_cell[cell as usize] += 1;
            }
        }
        let covered_image = upload_image(
            ctx,
            upload,
            ImageDesc::new_2d(grid, grid, CELL_FORMAT, U::SAMPLED | U::TRANSFER_DST),
            bytemuck::cast_slice(&per_cell),
            &format!("tsd[{name}].covered_cells"),
        )?;
        let max_lists = classes.iter().map(|c| c.0.len()).max().unwrap_or(0);
        let max_tiles = classes.iter().map(|c| total_tiles(&c.0)).max().unwrap_or(0).max(1);
        let args_bytes = max_lists as u64 * ARGS_STRIDE + COUNTERS * 4;
        let mut lists = Vec::new();
        let mut irradiance_margin = Vec::new();
        for (specs, irr) in classes {
            let mut offsets = Vec::new();
            let mut gpu = Vec::new();
            let mut offset = 0;
            for s in &specs {
                let (tx, ty) = s.tiles();
                offsets.push(offset);
                gpu.push(GpuList {
                    tiles_x: tx,
                    tiles_y: ty,
                    cells_x: (max_res / s.width).max(1),
                    cells_y: (max_res / s.height).max(1),
                    margin: s.margin_cells,
                    offset,
                    pad: [0; 2],
                });
                offset += tx * ty;
            }
            let max_tiles = specs.iter().fold((1, 1), |m, s| (m.0.max(s.tiles().0), m.1.max(s.tiles().1)));
            // Host-visible, written once: the submission makes it visible to the device.
            let buffer = Buffer::with_data(
                ctx,
                bytemuck::cast_slice(&gpu),
                raw::BufferUsageFlags::STORAGE_BUFFER,
                &format!("tsd[{name}].lists"),
            )?;
            lists.push(ClassLists { specs, offsets, buffer, max_tiles });
            irradiance_margin.push(irr);
        }
        Ok(Culling {
            grid,
            cells: cell_image(U::STORAGE | U::TRANSFER_DST, "cells")?,
            distance_x: cell_image(U::STORAGE, "cell_distance_x")?,
            distance: cell_image(U::STORAGE | U::SAMPLED, "cell_distance")?,
            covered: covered_image,
            covered_total: covered.iter().filter(|c| **c).count() as u64,
            classes: lists,
            args: Buffer::new(
                ctx,
                args_bytes,
                B::STORAGE_BUFFER | B::INDIRECT_BUFFER | B::TRANSFER_DST | B::TRANSFER_SRC,
                MemoryLocation::GpuOnly,
                &format!("tsd[{name}].tile_args"),
            )?,
            tiles: Buffer::new(
                ctx,
                max_tiles as u64 * 4,
                B::STORAGE_BUFFER,
                MemoryLocation::GpuOnly,
                &format!("tsd[{name}].tiles"),
            )?,
            stats: Buffer::new(
                ctx,
                args_bytes,
                B::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                &format!("tsd[{name}].stats"),
            )?,
            irradiance_margin,
            max_lists,
        })
    }

    /// List `i` of class `c` for this frame.
    pub fn list(&self, c: usize, i: usize) -> super::passes::TileList<'_> {
        super::passes::TileList {
            tiles: &self.tiles,
            args: &self.args,
            offset: self.classes[c].offsets[i],
            args_offset: i as u64 * ARGS_STRIDE,
        }
    }

    /// The index of list `kind` of class `c`.
    pub fn index(&self, c: usize, kind: ListKind) -> usize {
        self.classes[c].specs.iter().position(|s| s.kind == kind).expect("a list for every culled pass")
    }

    /// Records this frame's culling of object `object` at class `c`.
    #[allow(clippy::too_many_arguments)]
    pub fn record(
        &self,
        cx: &mut PassContext,
        pipelines: &FastPipelines,
        object: usize,
        c: usize,
        targets: &VisibilityTargets,
        shading: &ShadingInputs,
        translucency: Option<&LightViewMaps>,
        sigma_max: f32,
    ) -> VkResult<()> {
        let io = CullIo {
            culling: self,
            object,
            class: c,
            targets,
            shading,
            translucency,
            sigma_max,
            samplers: cx.samplers,
        };
        use CullStep::*;
        let back = translucency.is_some().then_some(ScatterBack);
        let steps = [Some(Reset), Some(Scatter), back, Some(DistanceX), Some(DistanceY), Some(Lists), Some(Stats)];
        for step in steps.into_iter().flatten() {
            cx.runner.run(cx.rec, &CullPass { pipelines, step, object }, &io)?;
        }
        cx.runner.prepare(cx.rec, "tsd.cull.stats.host", &host_reads(&[&self.stats]))
    }

    /// The last finished frame's counters: covered texels of the seen cells and of the lit ones.
    pub fn counters(&self) -> Option<(u64, u64)> {
        let bytes = self.stats.mapped().ok()?;
        let words: &[u32] = bytemuck::cast_slice(bytes);
        let at = self.max_lists * (ARGS_STRIDE as usize / 4);
        Some((*words.get(at)? as u64, *words.get(at + 1)? as u64))
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum CullStep {
    Reset,
    Scatter,
    /// tsd+tsm: the back points' cells.
    ScatterBack,
    DistanceX,
    DistanceY,
    Lists,
    Stats,
}

struct CullIo<'a> {
    culling: &'a Culling,
    object: usize,
    class: usize,
    targets: &'a VisibilityTargets,
    shading: &'a ShadingInputs<'a>,
    translucency: Option<&'a LightViewMaps>,
    /// The object's widest Gaussian (mm): back points too deep to show through are not marked.
    sigma_max: f32,
    samplers: &'a Samplers,
}

struct CullPass<'p> {
    pipelines: &'p FastPipelines,
    step: CullStep,
    object: usize,
}

impl Pass for CullPass<'_> {
    type Io<'a> = CullIo<'a>;

    fn name(&self) -> String {
        let what = match self.step {
            CullStep::Reset => "reset",
            CullStep::Scatter => "scatter",
            CullStep::ScatterBack => "scatter_back",
            CullStep::DistanceX => "distance.x",
            CullStep::DistanceY => "distance.y",
            CullStep::Lists => "lists",
            CullStep::Stats => "stats",
        };
        format!("tsd.cull[{}].{what}", self.object)
    }

    fn accesses<'a>(&'a self, io: &CullIo<'a>) -> Vec<Access<'a>> {
        let c = io.culling;
        match self.step {
            CullStep::Reset => {
                vec![Access::write(&c.cells, Usage::TransferDst), Access::write(&c.args, Usage::TransferDst)]
            }
            CullStep::Scatter | CullStep::ScatterBack => {
                let mut v = vec![
                    Access::read(&io.targets.map, Usage::SAMPLED_COMPUTE),
                    Access::read(&io.targets.footprint, Usage::SAMPLED_COMPUTE),
                    Access::modify(&c.cells, Usage::STORAGE_WRITE_COMPUTE),
                ];
                if let (CullStep::ScatterBack, Some(t)) = (self.step, io.translucency) {
                    v.push(Access::read(io.shading.uniforms, Usage::Uniform(Stages::COMPUTE)));
                    // (Made with translucency; without it, the record fails.)
                    v.extend(io.targets.world.iter().map(|w| Access::read(w, Usage::SAMPLED_COMPUTE)));
                    v.extend(
                        t.slots(|l| l.geometry.as_ref()).into_iter().map(|i| Access::read(i, Usage::SAMPLED_COMPUTE)),
                    );
                }
                v
            }
            CullStep::DistanceX => vec![
                Access::read(&c.cells, Usage::STORAGE_READ_COMPUTE),
                Access::write(&c.distance_x, Usage::STORAGE_WRITE_COMPUTE),
                Access::read(&c.covered, Usage::SAMPLED_COMPUTE),
                // Bound (the shader's counters), not written by this pass.
                Access::read(&c.args, Usage::STORAGE_READ_COMPUTE),
            ],
            CullStep::DistanceY => vec![
                Access::read(&c.distance_x, Usage::STORAGE_READ_COMPUTE),
                Access::write(&c.distance, Usage::STORAGE_WRITE_COMPUTE),
                Access::read(&c.covered, Usage::SAMPLED_COMPUTE),
                Access::modify(&c.args, Usage::STORAGE_WRITE_COMPUTE),
            ],
            CullStep::Lists => vec![
                Access::read(&c.classes[io.class].buffer, Usage::STORAGE_READ_COMPUTE),
                Access::read(&c.distance, Usage::SAMPLED_COMPUTE),
                Access::modify(&c.args, Usage::STORAGE_WRITE_COMPUTE),
                Access::write(&c.tiles, Usage::STORAGE_WRITE_COMPUTE),
            ],
            CullStep::Stats => {
                vec![Access::read(&c.args, Usage::TransferSrc), Access::write(&c.stats, Usage::TransferDst)]
            }
        }
    }

    fn record(&self, rec: &mut Recorder, io: &CullIo) -> VkResult<()> {
        let c = io.culling;
        let p = self.pipelines;
        let nearest = &io.samplers.nearest;
        let grid_groups = c.grid.div_ceil(8);
        match self.step {
            CullStep::Reset => {
                rec.clear_color_image(&c.cells, [0.0; 4]);
                let mut words = Vec::with_capacity(c.max_lists * 4 + COUNTERS as usize);
                for _ in 0..c.max_lists {
                    words.extend_from_slice(&[0u32, 1, 1, 0]);
                }
                words.extend_from_slice(&[0u32; COUNTERS as usize]);
                rec.update_buffer(&c.args, 0, bytemuck::cast_slice(&words))?;
            }
            CullStep::Scatter | CullStep::ScatterBack => {
                let mut binds = vec![
                    Bind::new("gbuffer_map", Descriptor::Sampled(&io.targets.map, nearest)),
                    Bind::new("gbuffer_footprint", Descriptor::Sampled(&io.targets.footprint, nearest)),
                    Bind::new("cells", Descriptor::StorageImage(&c.cells)),
                ];
                let e = io.targets.map.extent();
                let (pipeline, groups) = match (self.step, io.translucency, &p.scatter_back) {
                    (CullStep::ScatterBack, Some(t), Some(back)) => {
                        binds.push(Bind::new("frame", Descriptor::Uniform(io.shading.uniforms)));
                        let world = io.targets.world.as_ref().ok_or_else(|| {
                            VkError::Other("back-point culling without the world position target".into())
                        })?;
                        binds.push(Bind::new("gbuffer_world", Descriptor::Sampled(world, nearest)));
                        binds.push(t.bind("tsm_geometry", nearest, |l| l.geometry.as_ref()));
                        // One invocation per 2x2 block of pre-pass pixels.
                        (back, (e.width.div_ceil(16), e.height.div_ceil(16)))
                    }
                    (CullStep::ScatterBack, ..) => {
                        return Err(VkError::Other("back-point culling without translucent shadow maps".into()))
                    }
                    _ => (&p.scatter, (e.width.div_ceil(8), e.height.div_ceil(8))),
                };
                rec.bind_pipeline(pipeline);
                rec.push_descriptors(pipeline, &binds)?;
                let push: [u32; 2] = [io.object as u32, io.sigma_max.to_bits()];
                rec.push_constants(pipeline, bytemuck::cast_slice(&push))?;
                rec.dispatch(groups.0, groups.1, 1);
            }
            CullStep::DistanceX | CullStep::DistanceY => {
                let (src, dst) = if self.step == CullStep::DistanceX {
                    (&c.cells, &c.distance_x)
                } else {
                    (&c.distance_x, &c.distance)
                };
                rec.bind_pipeline(&p.distance);
                rec.push_descriptors(
                    &p.distance,
                    &[
                        Bind::new("src", Descriptor::StorageImage(src)),
                        Bind::new("dst", Descriptor::StorageImage(dst)),
                        Bind::new("covered", Descriptor::Sampled(&c.covered, nearest)),
                        Bind::new("Counters", Descriptor::Storage(&c.args)),
                    ],
                )?;
                let push: [u32; 4] = [
                    (self.step == CullStep::DistanceY) as u32,
                    plan::MAX_MARGIN_CELLS,
                    c.irradiance_margin[io.class],
                    (c.max_lists * 4) as u32,
                ];
                rec.push_constants(&p.distance, bytemuck::bytes_of(&push))?;
                rec.dispatch(grid_groups, grid_groups, 1);
            }
            CullStep::Lists => {
                let l = &c.classes[io.class];
                rec.bind_pipeline(&p.lists);
                rec.push_descriptors(
                    &p.lists,
                    &[
                        Bind::new("Lists", Descriptor::Storage(&l.buffer)),
                        Bind::new("distance", Descriptor::Sampled(&c.distance, nearest)),
                        Bind::new("Args", Descriptor::Storage(&c.args)),
                        Bind::new("Tiles", Descriptor::Storage(&c.tiles)),
                    ],
                )?;
                rec.dispatch(l.max_tiles.0.div_ceil(8), l.max_tiles.1.div_ceil(8), l.specs.len() as u32);
            }
            CullStep::Stats => rec.copy_buffer(&c.args, 0, &c.stats, 0, c.args.size),
        }
        Ok(())
    }
}

//! One object's maps on the optimised path: culled irradiance, the map resolution from screen
//! coverage (size classes allocated at creation), the multiresolution chain and the final pass
//! in texture space (plan.rs has the rules, visibility.rs the culling).
//!
//! Per frame, at the size class the camera needs: cull (tile lists), the irradiance raster
//! (texels beyond the margin discarded), zero the chain's levels, dilate, the wide levels' U and
//! V passes over their lists, and the final pass over the seen tiles, which writes the exitance
//! that the surface pass reads. The stretch map and its blurred chain exist once, at the largest
//! resolution, and serve every class (their texel size scales with the class).

use std::cell::Cell;
use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::atlas;
use super::maps::MAP_FORMAT;
use super::passes::{
    record_separable_blur, ChainPass, ChainPush, ClearPass, FastPipelines, FinalIo, FinalPass, FinalPush, GBufferIo,
    GBufferPass, IrradianceIo, IrradiancePass, MapIo, MapOp, MapPass, TiledIo, TsdPipelines, UvIo, UvRasterPass,
    BACK_FORMAT, GBUFFER_FORMATS, SHADOW_FORMAT,
};
use super::plan::{self, AtlasStats, ClassPlan};
use super::visibility::{self, Culling, ListKind, VisibilityTargets};
use super::TsdSettings;
use crate::render::gpu_scene::{upload_image, GpuMaterial};
use crate::render::gpu_types::{BlurPush, SurfacePush};
use crate::render::graph::Resource;
use crate::render::lightview::LightViewMaps;
use crate::render::memory::texel_bytes;
use crate::render::shading::ShadingInputs;
use crate::render::subsurface::Subsurface;
use crate::render::technique::{PassContext, View};
use crate::scene::Object;
use crate::vk::{raw, Context, Frame, Image, ImageDesc, Usage, VkError, VkResult};

/// One image of a size class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    /// The texture-space G-buffer: position, shading normal and specular scale, pre-scatter
    /// albedo.
    GBuffer(usize),
    Back,
    Dilated,
    Shadow,
    Exitance,
    Level(usize),
    /// The U pass output of wide level k.
    Temp(usize),
    Nearest,
    Foreign,
}

#[derive(Clone, Copy, Debug)]
struct Spec {
    role: Role,
    width: u32,
    height: u32,
    format: raw::Format,
}

/// The images of one size class.
fn class_specs(p: &ClassPlan, texture_space: bool) -> Vec<Spec> {
    let r = p.res;
    let sq = |role, format| Spec { role, width: r, height: r, format };
    let mut v: Vec<Spec> = GBUFFER_FORMATS.iter().enumerate().map(|(i, f)| sq(Role::GBuffer(i), *f)).collect();
    v.extend([sq(Role::Dilated, MAP_FORMAT), sq(Role::Shadow, SHADOW_FORMAT), sq(Role::Exitance, MAP_FORMAT)]);
    if texture_space {
        v.push(sq(Role::Back, BACK_FORMAT));
    }
    v.push(sq(Role::Nearest, raw::Format::R32_UINT));
    v.push(sq(Role::Foreign, raw::Format::R32_UINT));
    for k in p.wide() {
        let w = r >> p.shift(k);
        v.push(Spec { role: Role::Level(k), width: w, height: w, format: MAP_FORMAT });
        v.push(Spec { role: Role::Temp(k), width: w, height: r >> p.input_shift(k), format: MAP_FORMAT });
    }
    v
}

/// The size classes' plans of an object.
fn plans(variances: &[f32], max_res: u32, stats: &AtlasStats, fixed: bool) -> Vec<ClassPlan> {
    plan::class_resolutions(max_res, fixed).into_iter().map(|r| ClassPlan::new(variances, r, stats)).collect()
}

/// What the optimised maps of an object allocate, bytes (the memory estimate).
/// `texture_space`: tsd+tsm with the translucency term in texture space (its inputs' maps).
pub fn memory_bytes(object: &Object, variances: &[f32], settings: &TsdSettings, texture_space: bool) -> u64 {
    let Some(uvs) = object.mesh.uvs.as_ref() else { return 0 };
    let max_res = settings.map_resolution.unwrap_or(object.map_resolution);
    let stats = AtlasStats::of_mesh(&object.mesh.positions, uvs, &object.mesh.indices, object.transform);
    let plans = plans(variances, max_res, &stats, settings.map_resolution.is_some());
    let img = |s: &Spec| s.width as u64 * s.height as u64 * texel_bytes(s.format);
    let classes: u64 = plans.iter().flat_map(|p| class_specs(p, texture_space)).map(|s| img(&s)).sum();
    let stretch = (1 + variances.len() as u64) * max_res as u64 * max_res as u64 * texel_bytes(MAP_FORMAT);
    let specs: Vec<_> = plans.iter().map(|p| visibility::list_specs(p, &stats, max_res)).collect();
    classes + stretch + visibility::culling_bytes(max_res, &specs)
}

pub struct ClassMaps {
    pub plan: ClassPlan,
    /// World position (coverage in w), shading normal and specular scale, pre-scatter albedo
    /// per texel (gbuffer.frag).
    pub gbuffer: [Image; 3],
    /// tsd+tsm with the translucency term in texture space: its inputs (irradiance.comp).
    pub back: Option<Image>,
    /// The dilated irradiance map, and per texel each light's shadow factor.
    pub dilated: Image,
    pub shadow: Image,
    /// The exitance the surface pass reads (tsd/final.comp).
    pub exitance: Image,
    /// Per Gaussian: the wide levels' images.
    pub levels: Vec<Option<Image>>,
    pub temps: Vec<Option<Image>>,
    /// R32_UINT from the CPU: nearest covered texel, texels to another chart (as TsdMaps).
    pub nearest: Image,
    pub foreign_distance: Image,
}

impl ClassMaps {
    /// Per Gaussian, its wide level, or the irradiance map for a narrow one (which the final
    /// pass evaluates as a 3x3 kernel of it, and whose slot the shaders bind regardless).
    fn levels_or_irradiance(&self) -> Vec<&Image> {
        self.levels.iter().map(|l| l.as_ref().unwrap_or(&self.dilated)).collect()
    }
}

/// The optimised per-object maps.
pub struct AdaptiveMaps {
    pub sss: Subsurface,
    /// The largest resolution (the object's `map_resolution`, or the fixed one).
    pub max_res: u32,
    pub stats: AtlasStats,
    pub stretch_dilated: Image,
    pub stretch_levels: Vec<Image>,
    pub classes: Vec<ClassMaps>,
    pub culling: Culling,
    /// The size class of the last recorded frame.
    pub class: Cell<usize>,
    /// World-space bounding sphere (centre, radius), for the class choice.
    bounds: (Vec3, f32),
    stretch_correction: bool,
    mean_mm_per_texel: f32,
}

impl AdaptiveMaps {
    pub fn new(
        ctx: &Arc<Context>,
        upload: &mut Frame,
        sss: Subsurface,
        object: &Object,
        settings: &TsdSettings,
        texture_space: bool,
        bounds: (Vec3, f32),
    ) -> VkResult<AdaptiveMaps> {
        let n = &object.name;
        let uvs = object.mesh.uvs.as_ref().ok_or_else(|| {
            VkError::Other(format!(
                "object {n:?} has no UVs, which texture-space diffusion needs: make a UV set with `.venv/bin/python tools/unwrap.py IN.obj OUT.obj --scale MM_PER_UNIT`, or use --technique tsm (needs no UVs)"
            ))
        })?;
        let max_res = sss.map_resolution;
        let fixed = settings.map_resolution.is_some();
        let stats = AtlasStats::of_mesh(&object.mesh.positions, uvs, &object.mesh.indices, object.transform);
        let variances: Vec<f32> = sss.gaussians.iter().map(|g| g.variance).collect();
        let plans = plans(&variances, max_res, &stats, fixed);
        use raw::ImageUsageFlags as U;
        let map = |w: u32, h: u32, format, usage: U, what: &str| {
            Image::new(
                ctx,
                ImageDesc::new_2d(w, h, format, usage | U::SAMPLED | U::TRANSFER_SRC),
                &format!("tsd[{n}].{what}"),
            )
        };
        let tri_charts = atlas::triangle_charts(&object.mesh.indices, object.mesh.positions.len());
        let mut classes = Vec::new();
        let mut covered_max = Vec::new();
        let mut lists = Vec::new();
        for p in plans {
            let r = p.res;
            let progress = crate::progress::step(format!("seam and atlas maps of \"{n}\" ({r}x{r})"));
            let charts = atlas::charts_raster(uvs, &object.mesh.indices, &tri_charts, r);
            let covered: Vec<bool> = charts.iter().map(|c| *c != atlas::NONE).collect();
            let nearest_idx = atlas::nearest_covered(&covered, r, r);
            let foreign = atlas::foreign_chart_distance(&nearest_idx, &charts, r, r);
            drop(progress);
            let mut gbuffer: [Option<Image>; 3] = [None, None, None];
            let mut back = None;
            let mut dilated = None;
            let mut shadow = None;
            let mut exitance = None;
            let mut nearest = None;
            let mut foreign_distance = None;
            let mut levels: Vec<Option<Image>> = (0..variances.len()).map(|_| None).collect();
            let mut temps: Vec<Option<Image>> = (0..variances.len()).map(|_| None).collect();
            let storage = U::STORAGE | U::TRANSFER_DST;
            for s in class_specs(&p, texture_space) {
                let (w, h) = (s.width, s.height);
                match s.role {
                    Role::GBuffer(i) => {
                        gbuffer[i] = Some(map(w, h, s.format, U::COLOR_ATTACHMENT, &format!("gbuffer{i}@{r}"))?)
                    }
                    Role::Back => back = Some(map(w, h, s.format, storage, &format!("back@{r}"))?),
                    Role::Dilated => dilated = Some(map(w, h, s.format, storage, &format!("dilated@{r}"))?),
                    Role::Shadow => shadow = Some(map(w, h, s.format, storage, &format!("shadow@{r}"))?),
                    // Also the stretch map's raster target at load (largest class).
                    Role::Exitance => {
                        exitance = Some(map(w, h, s.format, storage | U::COLOR_ATTACHMENT, &format!("exitance@{r}"))?)
                    }
                    Role::Level(k) => levels[k] = Some(map(w, h, s.format, storage, &format!("level{k}@{r}"))?),
                    Role::Temp(k) => temps[k] = Some(map(w, h, s.format, storage, &format!("temp{k}@{r}"))?),
                    Role::Nearest | Role::Foreign => {
                        let (data, what) = if s.role == Role::Nearest {
                            (&nearest_idx, "nearest")
                        } else {
                            (&foreign, "foreign_distance")
                        };
                        let img = upload_image(
                            ctx,
                            upload,
                            ImageDesc::new_2d(w, h, s.format, U::SAMPLED | U::TRANSFER_DST),
                            bytemuck::cast_slice(data),
                            &format!("tsd[{n}].{what}@{r}"),
                        )?;
                        if s.role == Role::Nearest {
                            nearest = Some(img);
                        } else {
                            foreign_distance = Some(img);
                        }
                    }
                }
            }
            if r == max_res {
                covered_max = covered;
            }
            let irr = plan::margin_cells(p.irradiance_margin, &stats, max_res);
            lists.push((visibility::list_specs(&p, &stats, max_res), irr));
            let missing = || VkError::Other("size class image missing".into());
            let [g0, g1, g2] = gbuffer;
            classes.push(ClassMaps {
                plan: p,
                gbuffer: [g0.ok_or_else(missing)?, g1.ok_or_else(missing)?, g2.ok_or_else(missing)?],
                back,
                dilated: dilated.ok_or_else(missing)?,
                shadow: shadow.ok_or_else(missing)?,
                exitance: exitance.ok_or_else(missing)?,
                levels,
                temps,
                nearest: nearest.ok_or_else(missing)?,
                foreign_distance: foreign_distance.ok_or_else(missing)?,
            });
        }
        let culling = Culling::new(ctx, upload, n, max_res, &covered_max, lists)?;
        let covered_count = covered_max.iter().filter(|c| **c).count().max(1) as f32;
        let area = super::maps::world_area(&object.mesh.positions, &object.mesh.indices, object.transform);
        let st = U::STORAGE;
        Ok(AdaptiveMaps {
            stretch_dilated: map(max_res, max_res, MAP_FORMAT, st, "stretch_dilated")?,
            stretch_levels: (0..variances.len())
                .map(|i| map(max_res, max_res, MAP_FORMAT, st, &format!("stretch{i}")))
                .collect::<VkResult<Vec<_>>>()?,
            sss,
            max_res,
            stats,
            classes,
            culling,
            class: Cell::new(0),
            bounds,
            stretch_correction: settings.stretch_correction,
            mean_mm_per_texel: (area / covered_count).sqrt(),
        })
    }

    /// The chain's texel size without stretch correction (0: from the stretch map).
    fn uniform_mm_per_texel(&self) -> f32 {
        if self.stretch_correction {
            0.0
        } else {
            self.mean_mm_per_texel
        }
    }

    fn draw_push(&self, shading: &ShadingInputs) -> SurfacePush {
        let d = &shading.scene.draws[self.sss.object];
        self.push(&shading.scene.materials[d.material], d.model)
    }

    pub fn push(&self, mat: &GpuMaterial, model: Mat4) -> SurfacePush {
        self.sss.push(mat, model)
    }

    /// The size class for this view: the smallest whose typical texel is no larger than a pixel
    /// at the object's centre.
    pub fn choose_class(&self, view: &View) -> usize {
        let cam = &view.camera;
        let dist = (cam.position - self.bounds.0).length().max(1e-3);
        let pixel_mm = 2.0 * (cam.fov_y_deg.to_radians() * 0.5).tan() / view.height.max(1) as f32 * dist;
        plan::choose_class(
            self.stats.median / self.max_res as f32,
            plan::TEXELS_PER_PIXEL * pixel_mm,
            self.classes.len(),
        )
    }

    /// The maps the surface pass reads this frame.
    pub fn current(&self) -> &ClassMaps {
        &self.classes[self.class.get()]
    }

    /// Static work, once: the texture-space G-buffer (geometry and material) of every size
    /// class, the stretch map and its blurred chain (at the largest resolution, with the
    /// reference path's passes), and the first contents of the maps that passes write only in
    /// part.
    pub fn record_once<'a>(
        &'a self,
        cx: &mut PassContext,
        pipelines: &TsdPipelines,
        fast: &FastPipelines,
        shading: &'a ShadingInputs<'a>,
    ) -> VkResult<()> {
        for c in &self.classes {
            cx.runner.assume(Resource::from(&c.nearest).key(), Usage::SAMPLED_ANY);
            cx.runner.assume(Resource::from(&c.foreign_distance).key(), Usage::SAMPLED_ANY);
        }
        cx.runner.assume(Resource::from(&self.culling.covered).key(), Usage::SAMPLED_ANY);
        let o = self.sss.object;
        let push = self.draw_push(shading);
        for c in &self.classes {
            let targets = [&c.gbuffer[0], &c.gbuffer[1], &c.gbuffer[2]];
            cx.runner.run(
                cx.rec,
                &GBufferPass { pipelines: fast, object: o },
                &GBufferIo { shading, targets, push },
            )?;
        }
        let top = &self.classes[0];
        cx.runner.run(
            cx.rec,
            &UvRasterPass { pipelines, object: o, irradiance: false },
            &UvIo { shading, raw: &top.exitance, push },
        )?;
        let io =
            MapIo { src: &top.exitance, dst: &self.stretch_dilated, aux: Some(&top.nearest), samplers: cx.samplers };
        cx.runner.run(
            cx.rec,
            &MapPass { pipelines, name: format!("tsd.stretch_dilate[{o}]"), op: MapOp::Dilate },
            &io,
        )?;
        let mut prev_v = 0.0f32;
        for (i, g) in self.sss.gaussians.iter().enumerate() {
            let dv = (g.variance - prev_v).max(0.0);
            prev_v = g.variance;
            let src = if i == 0 { &self.stretch_dilated } else { &self.stretch_levels[i - 1] };
            // The largest class's irradiance map is free until the first frame.
            let temp = &top.dilated;
            record_separable_blur(
                cx,
                pipelines,
                &format!("tsd.stretch_blur[{o}].{i}"),
                (src, temp, &self.stretch_levels[i]),
                src,
                BlurPush::separable(dv.sqrt(), self.stretch_correction, self.mean_mm_per_texel),
            )?;
        }
        let mut first: Vec<&Image> = Vec::new();
        for c in &self.classes {
            first.extend([&c.dilated, &c.shadow, &c.exitance]);
            first.extend(c.back.as_ref());
        }
        cx.runner.run(cx.rec, &ClearPass { name: format!("tsd.init[{o}]"), images: first }, &())
    }

    /// One frame: culling, irradiance, chain and final pass at this view's size class.
    #[allow(clippy::too_many_arguments)]
    pub fn record<'a>(
        &'a self,
        cx: &mut PassContext,
        pipelines: &FastPipelines,
        common: &TsdPipelines,
        shading: &'a ShadingInputs<'a>,
        vis: &VisibilityTargets,
        translucency: Option<&LightViewMaps>,
        reference_copy: bool,
    ) -> VkResult<()> {
        let c = self.choose_class(&cx.view);
        self.class.set(c);
        let o = self.sss.object;
        let cul = &self.culling;
        let sigma_max = self.sss.gaussians.iter().map(|g| g.variance).fold(0.0f32, f32::max).sqrt();
        cul.record(cx, pipelines, o, c, vis, shading, translucency, sigma_max)?;
        let m = &self.classes[c];
        let p = &m.plan;
        let list = |kind| cul.list(c, cul.index(c, kind));
        let io = IrradianceIo {
            shading,
            gbuffer: [&m.gbuffer[0], &m.gbuffer[1], &m.gbuffer[2]],
            nearest: &m.nearest,
            dst: &m.dilated,
            shadow: &m.shadow,
            back: m.back.as_ref().zip(translucency),
            list: list(ListKind::Irradiance),
            push: self.draw_push(shading),
        };
        cx.runner.run(cx.rec, &IrradiancePass { pipelines, object: o }, &io)?;
        if reference_copy {
            // The bandwidth reference: one copy of a whole map at the largest resolution.
            let top = &self.classes[0];
            let io = MapIo { src: &top.dilated, dst: &top.exitance, aux: None, samplers: cx.samplers };
            cx.runner.run(
                cx.rec,
                &MapPass { pipelines: common, name: format!("tsd.copy[{o}]"), op: MapOp::Copy },
                &io,
            )?;
            if c != 0 {
                // The copy overwrote a map the largest class's final pass writes only in part.
                cx.runner.run(
                    cx.rec,
                    &ClearPass { name: format!("tsd.copy[{o}].clear"), images: vec![&top.exitance] },
                    &(),
                )?;
            }
        }
        let clears: Vec<&Image> = m.levels.iter().chain(&m.temps).flatten().collect();
        if !clears.is_empty() {
            cx.runner.run(cx.rec, &ClearPass { name: format!("tsd.clear[{o}]"), images: clears }, &())?;
        }
        let variances: Vec<f32> = self.sss.gaussians.iter().map(|g| g.variance).collect();
        let scale = |shift: u32| (1u32 << (c as u32 + shift)) as f32;
        for k in p.wide() {
            let (src, v_in) = if p.from_irradiance(k) {
                (&m.dilated, 0.0)
            } else {
                (m.levels[k - 1].as_ref().expect("wide level"), variances[k - 1])
            };
            let stretch = if k == 0 { &self.stretch_dilated } else { &self.stretch_levels[k - 1] };
            let temp = m.temps[k].as_ref().expect("wide level's temp");
            let level = m.levels[k].as_ref().expect("wide level");
            let base = ChainPush {
                direction: [1.0, 0.0],
                v_out: variances[k],
                v_in,
                out_scale: scale(p.shift(k)),
                in_scale: scale(p.input_shift(k)),
                class_scale: scale(0),
                tile_offset: 0,
                uniform_mm_per_texel: self.uniform_mm_per_texel(),
            };
            for (dir, d, from, to, kind) in
                [("u", [1.0, 0.0], src, temp, ListKind::ChainU(k)), ("v", [0.0, 1.0], temp, level, ListKind::ChainV(k))]
            {
                let pass = ChainPass {
                    pipelines,
                    name: format!("tsd.blur[{o}].{k}.{dir}"),
                    push: ChainPush { direction: d, ..base },
                };
                let io = TiledIo { src: from, dst: to, aux: stretch, list: list(kind), samplers: cx.samplers };
                cx.runner.run(cx.rec, &pass, &io)?;
            }
        }
        let levels = m.levels_or_irradiance();
        let fp = FinalPass {
            pipelines,
            object: o,
            shape: p.final_shape(),
            push: FinalPush {
                tile_offset: 0,
                class_scale: scale(0),
                uniform_mm_per_texel: self.uniform_mm_per_texel(),
            },
        };
        let io = FinalIo {
            irradiance: &m.dilated,
            levels,
            stretch: &self.stretch_dilated,
            foreign_distance: &m.foreign_distance,
            uniforms: &self.sss.uniforms,
            dst: &m.exitance,
            list: list(ListKind::Final),
            back: if translucency.is_some() { m.back.as_ref() } else { None },
            samplers: cx.samplers,
        };
        cx.runner.run(cx.rec, &fp, &io)
    }

    /// The final pass's plan shapes of the size classes (`ClassPlan::final_shape`).
    pub fn final_shapes(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.classes.iter().map(|c| c.plan.final_shape())
    }

    /// Per Gaussian, what the per-pixel translucency term reads at the back point, of the last
    /// frame's class (`ClassMaps::levels_or_irradiance`): for the narrow Gaussians the
    /// irradiance map, whose transmission, t_i exp(-d^2 / 2 v_i) with d at least the fit's
    /// thinnest slab, is negligible; the reference's narrow levels differ from it by under a
    /// texel of blur.
    pub fn translucency_levels(&self) -> Vec<&Image> {
        self.current().levels_or_irradiance()
    }

    /// Images for tests and debugging, of the last frame's class.
    pub fn debug_images(&self, k: usize) -> Vec<(String, &Image)> {
        let m = self.current();
        let mut v = vec![
            (format!("tsd[{k}].dilated"), &m.dilated),
            (format!("tsd[{k}].exitance"), &m.exitance),
            (format!("tsd[{k}].gbuffer_position"), &m.gbuffer[0]),
        ];
        if let Some(b) = &m.back {
            v.push((format!("tsd[{k}].back"), b));
        }
        for (l, i) in m.levels.iter().enumerate() {
            if let Some(i) = i {
                v.push((format!("tsd[{k}].level{l}"), i));
            }
        }
        for (l, i) in self.stretch_levels.iter().enumerate() {
            v.push((format!("tsd[{k}].stretch{l}"), i));
        }
        v
    }

    /// Counters for `lucent bench`: the chosen resolution and the fractions of the covered
    /// texels (of the largest map) in seen cells and in lit cells (within the irradiance margin).
    pub fn stats(&self, k: usize) -> Vec<(String, f64)> {
        let mut v = vec![(format!("tsd[{k}].map_resolution"), self.current().plan.res as f64)];
        if let Some((seen, lit)) = self.culling.counters() {
            let total = self.culling.covered_total.max(1) as f64;
            v.push((format!("tsd[{k}].visible_texel_fraction"), seen as f64 / total));
            v.push((format!("tsd[{k}].lit_texel_fraction"), lit as f64 / total));
        }
        v
    }
}

//! Texture-space diffusion (d'Eon, Luebke and Enderton 2007; GPU Gems 3 ch. 14), `--technique
//! tsd`: per-object UV maps of stretch and irradiance, blurred by the material's sum of
//! Gaussians; the surface pass sums the blurred levels. With translucency (`tsd+tsm`), the
//! light-view maps add light through thin parts (d'Eon's modified translucent shadow maps).
//!
//! Two paths:
//! - **optimised** (the default; `adaptive.rs`, `plan.rs`, `visibility.rs`): after Jimenez and
//!   Gutierrez 2008, only the texels the camera can see (and, with translucency, the back points
//!   the translucency term reads) are lit and blurred, within a margin of the widest Gaussian;
//!   the map resolution follows the object's size on screen (size classes allocated at
//!   creation); wide Gaussians are blurred at half, quarter or eighth resolution with exact
//!   variance accounting; the weighted sum of the levels is evaluated in texture space, and the
//!   surface pass reads one texel. With translucency, the surface pass adds the light through
//!   thin parts per pixel from the optimised levels, as the reference does
//!   (`TsdSettings::texture_space_translucency` evaluates it per texel in the irradiance and
//!   final passes instead, as d'Eon et al. do, which is further from the reference).
//! - **reference** (`TsdSettings::reference`, `--tsd-reference`; `maps.rs`): every texel lit
//!   and blurred at the full resolution, the levels summed and the translucency gathered (5x5
//!   light-view texels) per pixel in the surface pass.

pub mod adaptive;
pub mod atlas;
pub mod maps;
pub mod passes;
pub mod plan;
pub mod visibility;

use std::sync::Arc;

use glam::Mat4;

use super::gpu_scene::GpuMaterial;
use super::gpu_types::{FrameUniforms, SurfacePush, MAX_GAUSSIANS};
use super::graph::Access;
use super::lighting::frame_light_count;
use super::lightview::LightViewMaps;
use super::passes::surface::camera_pipeline;
use super::shading::{Samplers, ShadingInputs};
use super::subsurface::{subsurface_objects, Subsurface, SubsurfaceSettings};
use super::technique::{PassContext, Setup, SubsurfaceTechnique, SurfaceDraw};
use super::Technique;
use crate::scene::Light;
use crate::vk::{shaders, Bind, Context, Descriptor, Image, Pipeline, Sampler, Stages, Usage, VkError, VkResult};
use adaptive::AdaptiveMaps;
use maps::TsdMaps;
use passes::{FastPipelines, TsdPipelines};
use visibility::{VisibilityPass, VisibilityTargets};

/// Settings of texture-space diffusion.
#[derive(Clone, Debug)]
pub struct TsdSettings {
    /// Fixes every object's map resolution (tests use small maps). `None`: the optimised path
    /// chooses it per frame from the object's size on screen, at most the object's
    /// `map_resolution` (the reference path uses that).
    pub map_resolution: Option<u32>,
    /// Space blur taps by the stretch map (true) or by the atlas's mean mm-per-texel (false;
    /// only for showing what stretch correction does).
    pub stretch_correction: bool,
    /// Also time a plain copy of one map per object (`tsd.copy[o]`), the bandwidth reference.
    pub reference_copy: bool,
    /// The unoptimised path: every texel lit and blurred at full resolution, the levels summed
    /// per pixel (`--tsd-reference`; the optimised path is compared with it).
    pub reference: bool,
    /// On the optimised path with translucency (`tsd+tsm`), evaluate the translucency term in
    /// texture space (d'Eon et al.: the back point in the irradiance pass, the term summed in
    /// the final pass) instead of per pixel in the surface pass. Off by default: the back point
    /// changes fast along a thin rim, and the map's texels there are coarser than the pixels,
    /// so on skin-backlit at 1280x720 it is 5.0 % relative RMSE from the reference (at the
    /// ear's rim; the per-pixel term: 1.5 %), over the 2 % the optimisation may cost
    /// (`examples/tsd_paths.rs`).
    pub texture_space_translucency: bool,
}

impl Default for TsdSettings {
    fn default() -> Self {
        TsdSettings {
            map_resolution: None,
            stretch_correction: true,
            reference_copy: false,
            reference: false,
            texture_space_translucency: false,
        }
    }
}

/// Settings of the translucent shadow maps (light-view maps), used by `tsd+tsm` and `tsm`.
#[derive(Clone, Debug, Default)]
pub struct TsmSettings {
    /// Overrides the maps' size (default: the light's shadow-map size, at most 2048).
    pub resolution: Option<u32>,
}

pub struct TsdTechnique {
    objects: Objects,
    /// tsd+tsm on the optimised path: the surface pass adds the translucency term per pixel.
    per_pixel_translucency: bool,
    pipelines: TsdPipelines,
    /// The surface variant: `tsd_final`, `tsd_tsm_final` (reference), `tsd_texture_final` or
    /// `tsd_texture_tsm_final` (optimised, with the per-pixel translucency term).
    surface: Pipeline,
    translucency: Option<LightViewMaps>,
    reference_copy: bool,
}

/// The per-object maps of the active path.
enum Objects {
    Reference(Vec<TsdMaps>),
    Optimised(Box<Optimised>),
}

struct Optimised {
    maps: Vec<AdaptiveMaps>,
    pipelines: FastPipelines,
    /// The visibility pre-pass targets (at the camera passes' size, from `resize`).
    visibility: Option<VisibilityTargets>,
    /// The scattering-width scale the chain was planned for.
    width_scale: f32,
}

impl TsdTechnique {
    /// `None` when no object has a subsurface material.
    pub fn new(setup: &mut Setup, translucency: bool) -> VkResult<Option<Self>> {
        let name = if translucency { "tsd+tsm" } else { "tsd" };
        let sss = subsurface_objects(setup.scene, name);
        if sss.is_empty() {
            return Ok(None);
        }
        let o = setup.options;
        let reference = o.tsd.reference;
        let texture_space = translucency && o.tsd.texture_space_translucency;
        let draws: Vec<usize> = sss.iter().map(|(i, _)| *i).collect();
        let mut subsurface = Vec::new();
        for (i, g) in sss {
            let obj = &setup.scene.objects[i];
            let res = o.tsd.map_resolution.unwrap_or(obj.map_resolution);
            let s = Subsurface::new(setup.ctx, i, obj, &setup.scene.materials[obj.material], g, &o.subsurface, res)?;
            subsurface.push((obj, s));
        }
        let objects = if reference {
            let mut v = Vec::new();
            for (obj, s) in subsurface {
                v.push(TsdMaps::new(setup.ctx, setup.upload, s, obj, &o.tsd)?);
            }
            Objects::Reference(v)
        } else {
            let mut v = Vec::new();
            for (obj, s) in subsurface {
                let b = setup.gpu.bounds_of(&[s.object]);
                v.push(AdaptiveMaps::new(setup.ctx, setup.upload, s, obj, &o.tsd, texture_space, b)?);
            }
            let shapes: Vec<(u32, u32)> = v.iter().flat_map(|m| m.final_shapes()).collect();
            let light_count = frame_light_count(setup.scene) as u32;
            Objects::Optimised(Box::new(Optimised {
                maps: v,
                pipelines: FastPipelines::new(setup.ctx, translucency, texture_space, &shapes, light_count)?,
                visibility: None,
                width_scale: o.subsurface.width_scale,
            }))
        };
        let translucency = if translucency {
            Some(LightViewMaps::new(
                setup.ctx,
                setup.upload,
                setup.scene,
                setup.gpu,
                draws,
                Technique::TsdTsm.light_view_contents().expect("tsd+tsm has light-view maps"),
                o.tsm.resolution,
            )?)
        } else {
            None
        };
        let surface = match (&objects, translucency.is_some()) {
            (Objects::Optimised(_), true) if !texture_space => {
                camera_pipeline(setup.ctx, "tsd_texture_tsm_final.pipeline", shaders::TSD_TEXTURE_TSM_FINAL_FRAG)?
            }
            (Objects::Optimised(_), _) => {
                camera_pipeline(setup.ctx, "tsd_texture_final.pipeline", shaders::TSD_TEXTURE_FINAL_FRAG)?
            }
            (_, true) => camera_pipeline(setup.ctx, "tsd_tsm_final.pipeline", shaders::TSD_TSM_FINAL_FRAG)?,
            (_, false) => camera_pipeline(setup.ctx, "tsd_final.pipeline", shaders::TSD_FINAL_FRAG)?,
        };
        Ok(Some(TsdTechnique {
            per_pixel_translucency: translucency.is_some() && !reference && !texture_space,
            objects,
            pipelines: TsdPipelines::new(setup.ctx)?,
            surface,
            translucency,
            reference_copy: o.tsd.reference_copy,
        }))
    }

    /// The push constants of object `object`'s draws (with its subsurface albedo factor and mix).
    fn push_of(&self, object: usize, mat: &GpuMaterial, model: Mat4) -> Option<SurfacePush> {
        match &self.objects {
            Objects::Reference(v) => v.iter().find(|m| m.sss.object == object).map(|m| m.push(mat, model)),
            Objects::Optimised(o) => o.maps.iter().find(|m| m.sss.object == object).map(|m| m.push(mat, model)),
        }
    }
}

impl SubsurfaceTechnique for TsdTechnique {
    fn name(&self) -> &'static str {
        if self.translucency.is_some() {
            "tsd+tsm"
        } else {
            "tsd"
        }
    }

    fn frame_uniforms(&self, u: &mut FrameUniforms) {
        if let Some(t) = &self.translucency {
            t.frame_uniforms(u);
        }
    }

    fn resize(&mut self, ctx: &Arc<Context>, width: u32, height: u32) -> VkResult<()> {
        if let Objects::Optimised(o) = &mut self.objects {
            o.visibility = Some(VisibilityTargets::new(ctx, width, height, self.translucency.is_some())?);
        }
        Ok(())
    }

    /// The reference path's maps depend on the lights only; the optimised path culls and sizes
    /// its maps by what the camera sees.
    fn view_independent(&self) -> bool {
        matches!(self.objects, Objects::Reference(_))
    }

    fn set_lights(&mut self, lights: &[Light]) {
        if let Some(t) = &mut self.translucency {
            t.set_lights(lights);
        }
    }

    fn takes_subsurface_live(&self, settings: &SubsurfaceSettings) -> bool {
        match &self.objects {
            Objects::Reference(_) => true,
            Objects::Optimised(o) => settings.width_scale == o.width_scale,
        }
    }

    /// The blur widths follow the new variances; the stretch chain is blurred again by
    /// `record_once`. The optimised path planned its chain (which Gaussians are narrow, each
    /// level's resolution, the culling margins) and allocated its levels for the widths at
    /// creation: a new width scale there is an error, the other settings apply.
    fn set_subsurface(&mut self, settings: &SubsurfaceSettings) -> VkResult<()> {
        match &mut self.objects {
            Objects::Reference(v) => {
                for m in v {
                    m.sss.apply(settings)?;
                }
            }
            Objects::Optimised(o) => {
                settings.validate().map_err(VkError::Other)?;
                if settings.width_scale != o.width_scale {
                    return Err(VkError::Other(format!(
                        "the optimised texture-space diffusion planned its blur chain for a scattering-width scale of {}; make a new renderer for {} (or use --tsd-reference, which takes it live)",
                        o.width_scale, settings.width_scale
                    )));
                }
                for m in &mut o.maps {
                    m.sss.apply(settings)?;
                }
            }
        }
        Ok(())
    }

    fn record_once(&self, cx: &mut PassContext, shading: &ShadingInputs) -> VkResult<()> {
        match &self.objects {
            Objects::Reference(v) => {
                for m in v {
                    m.record_stretch(cx, &self.pipelines, shading)?;
                }
            }
            Objects::Optimised(o) => {
                for m in &o.maps {
                    m.record_once(cx, &self.pipelines, &o.pipelines, shading)?;
                }
            }
        }
        Ok(())
    }

    fn record(&self, cx: &mut PassContext, shading: &ShadingInputs) -> VkResult<()> {
        if let Some(t) = &self.translucency {
            let s = shading.scene;
            let pushes: Vec<_> = t
                .objects
                .iter()
                .map(|&o| {
                    let d = &s.draws[o];
                    self.push_of(o, &s.materials[d.material], d.model).expect("translucent objects have maps")
                })
                .collect();
            t.record(cx, shading, &pushes)?;
        }
        match &self.objects {
            Objects::Reference(v) => {
                for m in v {
                    m.record_irradiance(cx, &self.pipelines, shading, self.reference_copy)?;
                }
            }
            Objects::Optimised(o) => {
                let vis = o.visibility.as_ref().expect("resized at creation");
                let pipelines = &o.pipelines;
                cx.runner.run(cx.rec, &VisibilityPass { pipelines, targets: vis }, shading)?;
                for m in &o.maps {
                    m.record(
                        cx,
                        pipelines,
                        &self.pipelines,
                        shading,
                        vis,
                        self.translucency.as_ref(),
                        self.reference_copy,
                    )?;
                }
            }
        }
        Ok(())
    }

    fn surface_accesses(&self) -> Vec<Access<'_>> {
        let mut v = Vec::new();
        match &self.objects {
            Objects::Reference(maps) => {
                for m in maps {
                    v.extend(m.levels.iter().map(|l| Access::read(l, Usage::SAMPLED_FRAGMENT)));
                    v.push(Access::read(&m.stretch_dilated, Usage::SAMPLED_FRAGMENT));
                    v.push(Access::read(&m.sss.uniforms, Usage::Uniform(Stages::FRAGMENT)));
                }
                if let Some(t) = &self.translucency {
                    v.extend(t.fragment_reads(&[&|l| l.geometry.as_ref()]));
                }
            }
            Objects::Optimised(o) => {
                for m in &o.maps {
                    v.push(Access::read(&m.current().exitance, Usage::SAMPLED_FRAGMENT));
                    v.push(Access::read(&m.sss.uniforms, Usage::Uniform(Stages::FRAGMENT)));
                    v.push(Access::read(&m.current().shadow, Usage::SAMPLED_FRAGMENT));
                    if self.per_pixel_translucency {
                        v.extend(m.translucency_levels().into_iter().map(|l| Access::read(l, Usage::SAMPLED_FRAGMENT)));
                        v.push(Access::read(&m.stretch_dilated, Usage::SAMPLED_FRAGMENT));
                    }
                }
                if let (true, Some(t)) = (self.per_pixel_translucency, &self.translucency) {
                    v.extend(t.fragment_reads(&[&|l| l.geometry.as_ref()]));
                }
            }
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
        match &self.objects {
            Objects::Reference(maps) => {
                let m = maps.iter().find(|m| m.sss.object == object)?;
                let mut binds = tsd_binds(m, &samplers.linear, &samplers.nearest);
                if let Some(t) = &self.translucency {
                    binds.push(t.bind("tsm_geometry", &samplers.nearest, |l| l.geometry.as_ref()));
                }
                Some(SurfaceDraw { pipeline: &self.surface, binds, push: m.push(mat, model) })
            }
            Objects::Optimised(o) => {
                let m = o.maps.iter().find(|m| m.sss.object == object)?;
                let mut binds = vec![
                    Bind::new("tsd_exitance", Descriptor::Sampled(&m.current().exitance, &samplers.linear)),
                    Bind::new("TsdBlock", Descriptor::Uniform(&m.sss.uniforms)),
                    Bind::new("tsd_shadow", Descriptor::Sampled(&m.current().shadow, &samplers.linear)),
                ];
                if let (true, Some(t)) = (self.per_pixel_translucency, &self.translucency) {
                    let mut levels: Vec<(&Image, &Sampler)> =
                        m.translucency_levels().into_iter().map(|l| (l, &samplers.linear)).collect();
                    while levels.len() < MAX_GAUSSIANS {
                        levels.push(levels[0]);
                    }
                    binds.push(Bind::new("levels", Descriptor::SampledArray(levels)));
                    binds.push(Bind::new("stretch_map", Descriptor::Sampled(&m.stretch_dilated, &samplers.linear)));
                    binds.push(t.bind("tsm_geometry", &samplers.nearest, |l| l.geometry.as_ref()));
                }
                Some(SurfaceDraw { pipeline: &self.surface, binds, push: m.push(mat, model) })
            }
        }
    }

    fn debug_images(&self) -> Vec<(String, &Image)> {
        let mut v = Vec::new();
        match &self.objects {
            Objects::Reference(maps) => {
                for (k, m) in maps.iter().enumerate() {
                    v.push((format!("tsd[{k}].raw"), &m.raw));
                    v.push((format!("tsd[{k}].dilated"), &m.dilated));
                    for (l, i) in m.levels.iter().enumerate() {
                        v.push((format!("tsd[{k}].level{l}"), i));
                    }
                    for (l, i) in m.stretch_levels.iter().enumerate() {
                        v.push((format!("tsd[{k}].stretch{l}"), i));
                    }
                }
            }
            Objects::Optimised(o) => {
                for (k, m) in o.maps.iter().enumerate() {
                    v.extend(m.debug_images(k));
                }
            }
        }
        if let Some(t) = &self.translucency {
            v.extend(t.debug_images());
        }
        v
    }

    fn stats(&self) -> Vec<(String, f64)> {
        match &self.objects {
            Objects::Reference(_) => Vec::new(),
            Objects::Optimised(o) => o.maps.iter().flat_map(|m| m.stats(m.sss.object)).collect(),
        }
    }
}

/// The TSD bindings of the final pass: the blurred levels (padded to MAX_GAUSSIANS), the
/// scattering parameters, the stretch map and the seam distances.
fn tsd_binds<'a>(maps: &'a TsdMaps, linear: &'a Sampler, nearest: &'a Sampler) -> Vec<Bind<'a>> {
    let mut levels: Vec<(&Image, &Sampler)> = maps.levels.iter().map(|l| (l, linear)).collect();
    while levels.len() < MAX_GAUSSIANS {
        levels.push(levels[0]);
    }
    vec![
        Bind::new("levels", Descriptor::SampledArray(levels)),
        Bind::new("TsdBlock", Descriptor::Uniform(&maps.sss.uniforms)),
        Bind::new("stretch_map", Descriptor::Sampled(&maps.stretch_dilated, linear)),
        Bind::new("foreign_distance", Descriptor::Sampled(&maps.foreign_distance, nearest)),
    ]
}

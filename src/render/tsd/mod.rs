//! Texture-space diffusion (d'Eon, Luebke and Enderton 2007; GPU Gems 3 ch. 14): per-object UV
//! maps of stretch and irradiance, blurred by the material's sum of Gaussians.
//!
//! Level i of the chain holds the irradiance blurred by G(v_i): level 0 is the dilated
//! irradiance blurred by v_0, level i is level i-1 blurred by v_i - v_(i-1) (U pass, V pass),
//! using G(a) * G(b) = G(a + b). The stretch map is blurred by the same chain once at load, and
//! blur i spaces its taps by the stretch of its input level, so the blur has the stated width in
//! millimetres on the surface.

pub mod atlas;

use std::sync::Arc;

use glam::{Mat4, Vec3};

use crate::profiles::presets::Gaussian;
use crate::render::gpu_scene::{upload_image, GpuMaterial};
use crate::render::gpu_types::{BlurPush, SurfacePush, TsdUniforms, MAX_GAUSSIANS};
use crate::render::graph::PassRunner;
use crate::render::passes::surface::ShadingInputs;
use crate::render::passes::tsd::{BlurPass, MapIo, MapOp, MapPass, TsdPipelines, UvIo, UvRasterPass};
use crate::scene::{Material, Object};
use crate::vk::{raw, Buffer, Context, Frame, Image, ImageDesc, Recorder, Sampler, Usage, VkError, VkResult};

/// Format of every TSD map. 16-bit float storage: the energy and profile tests bound its error.
pub const MAP_FORMAT: raw::Format = raw::Format::R16G16B16A16_SFLOAT;

/// Settings of the technique.
#[derive(Clone, Debug)]
pub struct TsdSettings {
    /// Overrides every object's map resolution (tests use small maps).
    pub map_resolution: Option<u32>,
    /// Space blur taps by the stretch map (true) or by the atlas's mean mm-per-texel (false;
    /// only for showing what stretch correction does).
    pub stretch_correction: bool,
    /// Pre-scatter albedo mix: the irradiance map is multiplied by albedo^mix, the final pass by
    /// albedo^(1-mix).
    pub albedo_mix: f32,
    /// Also time a plain copy of one map per object (`tsd.copy[o]`), the bandwidth reference.
    pub reference_copy: bool,
    /// Overrides the translucent shadow maps' size (default: the light's shadow-map size, at
    /// most 2048).
    pub tsm_resolution: Option<u32>,
}

impl Default for TsdSettings {
    fn default() -> Self {
        TsdSettings { map_resolution: None, stretch_correction: true, albedo_mix: 0.5, reference_copy: false, tsm_resolution: None }
    }
}

/// Whether a set of Gaussians only gives the profile's shape (each channel's weights sum to 1,
/// like the published skin set), so the colour must come from the albedo.
pub fn is_normalized(g: &[Gaussian]) -> bool {
    let s = g.iter().fold(Vec3::ZERO, |a, g| a + g.weight);
    (s - Vec3::ONE).abs().max_element() < 0.02
}

/// The per-object maps and parameters of texture-space diffusion.
pub struct TsdMaps {
    pub sss: Subsurface,
    pub res: u32,
    /// UV-space raster target (stretch once, irradiance each frame).
    pub raw: Image,
    pub dilated: Image,
    pub temp: Image,
    /// levels[i] = irradiance blurred by G(v_i).
    pub levels: Vec<Image>,
    pub stretch_dilated: Image,
    pub stretch_levels: Vec<Image>,
    /// R32_UINT: index of the nearest covered texel (gutter dilation), from the CPU.
    pub nearest: Image,
    /// R32_UINT: texels to the nearest texel owned by another chart; the final pass falls back to
    /// narrower levels where a blur's footprint would reach that far (seams).
    pub foreign_distance: Image,
    /// Mean mm per texel over the atlas (surface area / covered texels), for the uncorrected blur.
    pub mean_mm_per_texel: f32,
    pub stretch_correction: bool,
}

fn map_image(ctx: &Arc<Context>, res: u32, usage: raw::ImageUsageFlags, name: &str) -> VkResult<Image> {
    Image::new(ctx, ImageDesc::new_2d(res, res, MAP_FORMAT, usage | raw::ImageUsageFlags::SAMPLED | raw::ImageUsageFlags::TRANSFER_SRC), name)
}

impl TsdMaps {
    pub fn new(
        ctx: &Arc<Context>,
        upload: &mut Frame,
        sss: Subsurface,
        object: &Object,
        settings: &TsdSettings,
    ) -> VkResult<TsdMaps> {
        let n = &object.name;
        let uvs = object.mesh.uvs.as_ref().ok_or_else(|| {
            VkError::Other(format!(
                "object {n:?} has no UVs, which texture-space diffusion needs: make a UV set with `.venv/bin/python tools/unwrap.py IN.obj OUT.obj --scale MM_PER_UNIT`, or use --technique tsm (needs no UVs)"
            ))
        })?;
        let res = sss.map_resolution;
        use raw::ImageUsageFlags as U;
        let st = U::STORAGE;
        let levels = (0..sss.gaussians.len()).map(|i| map_image(ctx, res, st, &format!("tsd[{n}].level{i}"))).collect::<VkResult<Vec<_>>>()?;
        let stretch_levels = (0..sss.gaussians.len()).map(|i| map_image(ctx, res, st, &format!("tsd[{n}].stretch{i}"))).collect::<VkResult<Vec<_>>>()?;

        // On the CPU: the gutter dilation map, each texel's distance to another chart's texels,
        // and the atlas's mean texel size.
        let tri_charts = atlas::triangle_charts(&object.mesh.indices, object.mesh.positions.len());
        let charts = atlas::charts_raster(uvs, &object.mesh.indices, &tri_charts, res);
        let covered: Vec<bool> = charts.iter().map(|c| *c != atlas::NONE).collect();
        let nearest_idx = atlas::nearest_covered(&covered, res, res);
        let foreign = atlas::foreign_chart_distance(&nearest_idx, &charts, res, res);
        let u32_map = ImageDesc::new_2d(res, res, raw::Format::R32_UINT, U::SAMPLED | U::TRANSFER_DST);
        let nearest = upload_image(ctx, upload, u32_map, bytemuck::cast_slice(&nearest_idx), &format!("tsd[{n}].nearest"))?;
        let foreign_distance = upload_image(ctx, upload, u32_map, bytemuck::cast_slice(&foreign), &format!("tsd[{n}].foreign_distance"))?;
        let covered_count = covered.iter().filter(|c| **c).count().max(1) as f32;
        let area = world_area(&object.mesh.positions, &object.mesh.indices, object.transform);
        let mean_mm_per_texel = (area / covered_count).sqrt();

        Ok(TsdMaps {
            sss,
            res,
            raw: map_image(ctx, res, U::COLOR_ATTACHMENT, &format!("tsd[{n}].raw"))?,
            dilated: map_image(ctx, res, st, &format!("tsd[{n}].dilated"))?,
            temp: map_image(ctx, res, st, &format!("tsd[{n}].temp"))?,
            levels,
            stretch_dilated: map_image(ctx, res, st, &format!("tsd[{n}].stretch_dilated"))?,
            stretch_levels,
            nearest,
            foreign_distance,
            mean_mm_per_texel,
            stretch_correction: settings.stretch_correction,
        })
    }

    pub fn push(&self, mat: &GpuMaterial, model: Mat4) -> SurfacePush {
        self.sss.push(mat, model)
    }

    /// Records the blur chain from `src0` into `out` (one level per Gaussian). `stretch_of(i)`
    /// is the stretch map for blur i (that of its input level).
    fn record_chain<'a>(
        &'a self,
        runner: &mut PassRunner,
        rec: &mut Recorder,
        pipelines: &TsdPipelines,
        samplers: &TsdSamplers<'a>,
        what: &str,
        src0: &'a Image,
        out: &'a [Image],
        stretch_of: &dyn Fn(usize) -> &'a Image,
    ) -> VkResult<()> {
        let mut prev_v = 0.0f32;
        for (i, g) in self.sss.gaussians.iter().enumerate() {
            let dv = (g.variance - prev_v).max(0.0);
            prev_v = g.variance;
            let src = if i == 0 { src0 } else { &out[i - 1] };
            let stretch = stretch_of(i);
            for (dir, d, from, to) in [("u", [1.0, 0.0], src, &self.temp), ("v", [0.0, 1.0], &self.temp, &out[i])] {
                let pass = BlurPass {
                    pipelines,
                    name: format!("tsd.{what}[{}].{i}.{dir}", self.sss.object),
                    push: BlurPush {
                        direction: d,
                        sigma_mm: dv.sqrt(),
                        stretch_correction: if self.stretch_correction { 1.0 } else { 0.0 },
                        uniform_mm_per_texel: self.mean_mm_per_texel,
                    },
                };
                let io = MapIo { src: from, dst: to, aux: Some(stretch), sampler: samplers.linear, nearest_sampler: samplers.nearest };
                runner.run(rec, &pass, &io)?;
            }
        }
        Ok(())
    }

    /// Stretch map and its blurred levels: recorded once, when geometry is uploaded.
    pub fn record_stretch<'a>(&'a self, runner: &mut PassRunner, rec: &mut Recorder, pipelines: &TsdPipelines, shading: &'a ShadingInputs<'a>, samplers: &TsdSamplers<'a>) -> VkResult<()> {
        runner.assume(&self.nearest, Usage::SampledAny);
        runner.assume(&self.foreign_distance, Usage::SampledAny);
        runner.run(rec, &UvRasterPass { pipelines, object: self.sss.object, irradiance: false }, &UvIo { shading, maps: self })?;
        let io = MapIo { src: &self.raw, dst: &self.stretch_dilated, aux: Some(&self.nearest), sampler: samplers.linear, nearest_sampler: samplers.nearest };
        runner.run(rec, &MapPass { pipelines, name: format!("tsd.stretch_dilate[{}]", self.sss.object), op: MapOp::Dilate }, &io)?;
        self.record_chain(runner, rec, pipelines, samplers, "stretch_blur", &self.stretch_dilated, &self.stretch_levels, &|i| {
            if i == 0 {
                &self.stretch_dilated
            } else {
                &self.stretch_levels[i - 1]
            }
        })
    }

    /// Irradiance, dilation and the blur chain: recorded every frame.
    pub fn record_irradiance<'a>(
        &'a self,
        runner: &mut PassRunner,
        rec: &mut Recorder,
        pipelines: &TsdPipelines,
        shading: &'a ShadingInputs<'a>,
        samplers: &TsdSamplers<'a>,
        reference_copy: bool,
    ) -> VkResult<()> {
        runner.run(rec, &UvRasterPass { pipelines, object: self.sss.object, irradiance: true }, &UvIo { shading, maps: self })?;
        let io = MapIo { src: &self.raw, dst: &self.dilated, aux: Some(&self.nearest), sampler: samplers.linear, nearest_sampler: samplers.nearest };
        runner.run(rec, &MapPass { pipelines, name: format!("tsd.dilate[{}]", self.sss.object), op: MapOp::Dilate }, &io)?;
        if reference_copy {
            let io = MapIo { src: &self.dilated, dst: &self.temp, aux: None, sampler: samplers.linear, nearest_sampler: samplers.nearest };
            runner.run(rec, &MapPass { pipelines, name: format!("tsd.copy[{}]", self.sss.object), op: MapOp::Copy }, &io)?;
        }
        self.record_chain(runner, rec, pipelines, samplers, "blur", &self.dilated, &self.levels, &|i| {
            if i == 0 {
                &self.stretch_dilated
            } else {
                &self.stretch_levels[i - 1]
            }
        })
    }
}

/// A subsurface object's scattering parameters, shared by every technique: its Gaussian set (as
/// used), the albedo factor the SSS shaders use, the pre-scatter mix, and the uniform block
/// (weights, variances, translucency weights).
pub struct Subsurface {
    /// Index of the object (and its draw) in the scene.
    pub object: usize,
    pub gaussians: Vec<Gaussian>,
    pub albedo_factor: Vec3,
    pub mix: f32,
    /// Resolution of the object's texture-space maps.
    pub map_resolution: u32,
    pub uniforms: Buffer,
}

impl Subsurface {
    pub fn new(ctx: &Arc<Context>, object_index: usize, object: &Object, material: &Material, gaussians: Vec<Gaussian>, settings: &TsdSettings) -> VkResult<Self> {
        let mix = settings.albedo_mix;
        let res = settings.map_resolution.unwrap_or(object.map_resolution);
        let n = &object.name;
        if gaussians.is_empty() || gaussians.len() > MAX_GAUSSIANS {
            return Err(VkError::Other(format!("object {n:?}: {} Gaussians; subsurface techniques take 1 to {MAX_GAUSSIANS}", gaussians.len())));
        }
        let settings_mix = mix;
        // Colour: a normalized (shape-only) set takes it from the albedo texture or, without one,
        // from the material's R_d; a physical set (weights = R_d) only takes the albedo tint.
        // A textured material uses its texture as the colour, so a physical set is normalized.
        let normalized = is_normalized(&gaussians);
        let mut g = gaussians.clone();
        if material.albedo_texture.is_some() && !normalized {
            let s = g.iter().fold(Vec3::ZERO, |a, g| a + g.weight).max(Vec3::splat(1e-6));
            for x in &mut g {
                x.weight /= s;
            }
        }
        let albedo_factor = if material.albedo_texture.is_some() {
            material.albedo
        } else if normalized {
            material.diffuse_albedo()
        } else {
            material.albedo
        };
        let transmit = translucency_weights(material, &g);
        let mut u = TsdUniforms::default();
        for (i, x) in g.iter().enumerate() {
            u.weights[i] = [x.weight.x, x.weight.y, x.weight.z, x.variance];
            u.transmit[i] = [transmit[i].x, transmit[i].y, transmit[i].z, 0.0];
        }
        let phys = material.physical();
        let d_min = if phys.validate().is_ok() { crate::profiles::translucency::min_valid_thickness(&phys) } else { 0.0 };
        u.params = [g.len() as f32, settings_mix, res as f32, d_min];
        let uniforms = Buffer::with_data(ctx, bytemuck::bytes_of(&u), raw::BufferUsageFlags::UNIFORM_BUFFER, &format!("tsd[{n}].uniforms"))?;
        Ok(Subsurface { object: object_index, gaussians: g, albedo_factor, mix, map_resolution: res, uniforms })
    }

    /// Push constants for the SSS shaders: the material's, with the SSS albedo factor, the mix
    /// and the object index.
    pub fn push(&self, mat: &GpuMaterial, model: Mat4) -> SurfacePush {
        let mut p = mat.push(model);
        p.albedo = [self.albedo_factor.x, self.albedo_factor.y, self.albedo_factor.z, 1.0];
        p.params[3] = self.mix;
        p.extra[1] = self.object as u32;
        p
    }
}

/// Translucency weights for a Gaussian set (see `profiles::translucency`): fitted so that light
/// through a uniformly lit slab follows the multipole's T(d), relative to the set's own scale (a
/// physical set's weights are R_d; a normalized set's colour comes from the albedo, so its
/// target is T(d) / R_d).
pub fn translucency_weights(material: &Material, g: &[Gaussian]) -> Vec<Vec3> {
    use crate::profiles::{translucency, Model};
    let m = material.physical();
    if m.validate().is_err() {
        return vec![Vec3::ZERO; g.len()];
    }
    let scale = if is_normalized(g) { Model::BetterDipole.total(&m).max(Vec3::splat(1e-4)).recip() } else { Vec3::ONE };
    let v: Vec<f32> = g.iter().map(|g| g.variance).collect();
    translucency::fit_weights(&m, &v, scale)
}

/// Samplers the TSD passes use.
pub struct TsdSamplers<'a> {
    pub linear: &'a Sampler,
    pub nearest: &'a Sampler,
}

fn world_area(positions: &[[f32; 3]], indices: &[u32], m: Mat4) -> f32 {
    indices
        .chunks_exact(3)
        .map(|t| {
            let p = |i: u32| m.transform_point3(Vec3::from(positions[i as usize]));
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}


//! The subsurface data every technique shares: per object, its Gaussian set (as used), the
//! albedo factor the SSS shaders use, the pre-scatter mix, and the uniform block `TsdParams`
//! (weights, variances, translucency weights).

use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::gpu_scene::GpuMaterial;
use super::gpu_types::{SurfacePush, TsdUniforms, MAX_GAUSSIANS};
use crate::profiles::presets::Gaussian;
use crate::scene::{Material, Object, Scene};
use crate::vk::{raw, Buffer, Context, VkError, VkResult};

/// Settings every subsurface technique shares. They can change between frames
/// (`Renderer::set_subsurface`).
#[derive(Clone, Debug, PartialEq)]
pub struct SubsurfaceSettings {
    /// Pre-scatter albedo mix: irradiance is multiplied by albedo^mix before scattering, the
    /// exitance by albedo^(1-mix) after.
    pub albedo_mix: f32,
    /// Scattering-width scale: every Gaussian's variance is multiplied by it (1: the material's
    /// profile; an artistic control, not physical).
    pub width_scale: f32,
    /// Translucency strength: the translucency weights (light through thin parts) are multiplied
    /// by it (1: fitted to the slab model).
    pub translucency_scale: f32,
}

impl Default for SubsurfaceSettings {
    fn default() -> Self {
        SubsurfaceSettings { albedo_mix: 0.5, width_scale: 1.0, translucency_scale: 1.0 }
    }
}

impl SubsurfaceSettings {
    /// Checks the ranges; returns the problem.
    pub fn validate(&self) -> Result<(), String> {
        if !(0.0..=1.0).contains(&self.albedo_mix) {
            return Err(format!("albedo mix {} must be between 0 and 1", self.albedo_mix));
        }
        if !(self.width_scale.is_finite() && self.width_scale > 0.0) {
            return Err(format!("scattering-width scale {} must be a positive number", self.width_scale));
        }
        if !(self.translucency_scale.is_finite() && self.translucency_scale >= 0.0) {
            return Err(format!("translucency strength {} must be a number >= 0", self.translucency_scale));
        }
        Ok(())
    }
}

/// Whether a set of Gaussians only gives the profile's shape (each channel's weights sum to 1,
/// like the published skin set), so the colour must come from the albedo.
pub fn is_normalized(g: &[Gaussian]) -> bool {
    let s = g.iter().fold(Vec3::ZERO, |a, g| a + g.weight);
    (s - Vec3::ONE).abs().max_element() < 0.02
}

/// A subsurface object's scattering parameters.
pub struct Subsurface {
    /// Index of the object (and its draw) in the scene.
    pub object: usize,
    /// The Gaussians as used (variances scaled by the settings' width scale).
    pub gaussians: Vec<Gaussian>,
    /// The Gaussians and translucency weights before the settings' scales.
    base_gaussians: Vec<Gaussian>,
    base_transmit: Vec<Vec3>,
    /// Thinnest thickness (mm) the translucency weights were fitted for.
    d_min: f32,
    pub albedo_factor: Vec3,
    pub mix: f32,
    /// Resolution of the object's texture-space maps (0 where the technique has none).
    pub map_resolution: u32,
    /// The uniform block's contents (techniques that gather every object's parameters into one
    /// buffer copy them).
    pub params: TsdUniforms,
    pub uniforms: Buffer,
}

impl Subsurface {
    /// `map_resolution`: the object's texture-space map size for techniques that have one (it
    /// goes into the uniform block), else 0.
    pub fn new(
        ctx: &Arc<Context>,
        object_index: usize,
        object: &Object,
        material: &Material,
        gaussians: Vec<Gaussian>,
        settings: &SubsurfaceSettings,
        map_resolution: u32,
    ) -> VkResult<Self> {
        let mix = settings.albedo_mix;
        let n = &object.name;
        if gaussians.is_empty() || gaussians.len() > MAX_GAUSSIANS {
            return Err(VkError::Other(format!(
                "object {n:?}: {} Gaussians; subsurface techniques take 1 to {MAX_GAUSSIANS}",
                gaussians.len()
            )));
        }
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
        let d_min = translucency_min_thickness(material);
        let uniforms = Buffer::new(
            ctx,
            std::mem::size_of::<TsdUniforms>() as u64,
            // Storage too: the optimised TSD final pass reads it as a storage buffer.
            raw::BufferUsageFlags::UNIFORM_BUFFER | raw::BufferUsageFlags::STORAGE_BUFFER,
            crate::vk::MemoryLocation::CpuToGpu,
            &format!("sss[{n}].uniforms"),
        )?;
        let mut s = Subsurface {
            object: object_index,
            gaussians: g.clone(),
            base_gaussians: g,
            base_transmit: transmit,
            d_min,
            albedo_factor,
            mix,
            map_resolution,
            params: TsdUniforms::default(),
            uniforms,
        };
        s.apply(settings)?;
        Ok(s)
    }

    /// Applies the settings (albedo mix, width and translucency scales) and rewrites the uniform
    /// block. No frame in flight may read it.
    pub fn apply(&mut self, settings: &SubsurfaceSettings) -> VkResult<()> {
        settings.validate().map_err(VkError::Other)?;
        self.mix = settings.albedo_mix;
        self.gaussians = self
            .base_gaussians
            .iter()
            .map(|g| Gaussian { variance: g.variance * settings.width_scale, ..*g })
            .collect();
        let mut u = TsdUniforms::default();
        for (i, (x, t)) in self.gaussians.iter().zip(&self.base_transmit).enumerate() {
            let t = *t * settings.translucency_scale;
            u.weights[i] = [x.weight.x, x.weight.y, x.weight.z, x.variance];
            u.transmit[i] = [t.x, t.y, t.z, 0.0];
        }
        u.params = [self.gaussians.len() as f32, self.mix, self.map_resolution as f32, self.d_min];
        self.params = u;
        self.uniforms.write(0, bytemuck::bytes_of(&u))
    }

    /// Push constants for the SSS shaders: the material's, with the SSS albedo factor, the mix
    /// and the object index.
    pub fn push(&self, mat: &GpuMaterial, model: Mat4) -> SurfacePush {
        let mut p = mat.push(model);
        p.albedo = [self.albedo_factor.x, self.albedo_factor.y, self.albedo_factor.z, p.albedo[3]];
        p.params[3] = self.mix;
        p.extra[1] = self.object as u32;
        p
    }
}

/// The scene's objects whose material has Gaussians, as `(object index, Gaussians)`; a warning
/// when there are none.
pub fn subsurface_objects(scene: &Scene, technique: &str) -> Vec<(usize, Vec<Gaussian>)> {
    let v: Vec<_> = scene
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, o)| scene.materials[o.material].sog.as_ref().map(|g| (i, g.clone())))
        .collect();
    if v.is_empty() {
        log::warn!("--technique {technique}: no material names `gaussians`, so every object uses the baseline shading");
    }
    v
}

/// The thinnest thickness (mm) the translucency weights are fitted for, below which the shaders
/// do not extrapolate them (`profiles::translucency::min_valid_thickness`; 0 for a material
/// whose coefficients are not valid, which gets no weights).
pub fn translucency_min_thickness(material: &Material) -> f32 {
    let phys = material.physical();
    if phys.validate().is_ok() {
        crate::profiles::translucency::min_valid_thickness(&phys)
    } else {
        0.0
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

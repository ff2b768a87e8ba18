//! The scene's lights as the shaders see them, and their shadow maps (one pass each, plus a
//! cleared 1x1 dummy bound in the slots of lights without one).

use std::sync::Arc;

use super::gpu_scene::GpuScene;
use super::gpu_types::{GpuLight, MAX_LIGHTS};
use super::graph::PassRunner;
use super::lights;
use super::passes::shadow::{dummy_shadow, ClearDepthPass, ShadowPass, ShadowPipeline};
use crate::scene::{Light, Scene};
use crate::vk::{Context, Image, Recorder, VkError, VkResult};

pub struct Lighting {
    shadows: Vec<ShadowPass>,
    dummy: Image,
    /// `FrameUniforms::lights` (techniques add their light-view matrices per frame).
    pub lights: [GpuLight; MAX_LIGHTS],
    /// Lights in the uniform block: the scene's first MAX_LIGHTS, whatever their intensity.
    pub count: usize,
    /// The scene's bounding sphere (centre, radius in mm), which the shadow maps cover.
    bounds: (glam::Vec3, f32),
    /// The scene's lights as last given.
    scene_lights: Vec<Light>,
}

/// The lights the frame uniforms hold (the first MAX_LIGHTS of the scene's); fixed for a
/// renderer (`Lighting::set_lights` keeps the rig), so passes may be specialised for it.
pub fn frame_light_count(scene: &Scene) -> usize {
    scene.lights.len().min(MAX_LIGHTS)
}

impl Lighting {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, gpu: &GpuScene) -> VkResult<Self> {
        let (centre, radius) = gpu.bounds;
        if scene.lights.len() > MAX_LIGHTS {
            log::warn!("scene has {} lights; only the first {MAX_LIGHTS} are used", scene.lights.len());
        }
        let pipeline = Arc::new(ShadowPipeline::new(ctx)?);
        let mut shadows = Vec::new();
        let mut gpu_lights = [GpuLight::default(); MAX_LIGHTS];
        for (i, (gl, m)) in lights::gpu_lights(&scene.lights, centre, radius).into_iter().enumerate() {
            gpu_lights[i] = gl;
            if let Some(m) = m {
                shadows.push(ShadowPass::new(ctx, &pipeline, i, scene.lights[i].shadow_map_size, m)?);
            }
        }
        Ok(Lighting {
            shadows,
            dummy: dummy_shadow(ctx)?,
            lights: gpu_lights,
            count: frame_light_count(scene),
            bounds: (centre, radius),
            scene_lights: scene.lights.clone(),
        })
    }

    /// New positions, directions, colours or intensities for the lights (e.g. a light the user
    /// drags), with their shadow-map matrices; the next frame uses them. The lights must be the
    /// scene's in number, kind, shadow casting and shadow-map size (their maps exist already).
    /// A light whose shadow map cannot cover the scene any more (a point light moved inside the
    /// bounds) casts no shadow until it can again.
    pub fn set_lights(&mut self, lights: &[Light]) -> VkResult<()> {
        check_same_rig(&self.scene_lights, lights)?;
        let (centre, radius) = self.bounds;
        for (i, (mut gl, m)) in lights::gpu_lights(lights, centre, radius).into_iter().enumerate() {
            match (self.shadows.iter_mut().find(|s| s.light_index == i), m) {
                (Some(pass), Some(m)) => pass.light_clip = m,
                _ => gl.shadow_params[0] = 0.0,
            }
            self.lights[i] = gl;
        }
        self.scene_lights = lights.to_vec();
        Ok(())
    }

    /// The lights of the next frame.
    pub fn scene_lights(&self) -> &[Light] {
        &self.scene_lights
    }

    /// The dummy's clear and every shadow map.
    pub fn record(&self, runner: &mut PassRunner, rec: &mut Recorder, scene: &GpuScene) -> VkResult<()> {
        runner.run(rec, &ClearDepthPass { image: &self.dummy }, &())?;
        for s in &self.shadows {
            runner.run(rec, s, &scene)?;
        }
        Ok(())
    }

    /// One shadow map per light slot (the dummy where a light has none).
    pub fn shadow_maps(&self) -> [&Image; MAX_LIGHTS] {
        let mut m = [&self.dummy; MAX_LIGHTS];
        for s in &self.shadows {
            m[s.light_index] = &s.depth;
        }
        m
    }
}

/// Lights that `set_lights` may replace `old` with: as many, each of the same kind, shadow
/// casting and shadow-map size.
pub fn check_same_rig(old: &[Light], new: &[Light]) -> VkResult<()> {
    if old.len() != new.len() {
        return Err(VkError::Other(format!(
            "set_lights: {} lights given, the scene has {}; recreate the renderer to add or remove lights",
            new.len(),
            old.len()
        )));
    }
    for (i, (a, b)) in old.iter().zip(new).enumerate() {
        if std::mem::discriminant(&a.kind) != std::mem::discriminant(&b.kind)
            || a.cast_shadows != b.cast_shadows
            || a.shadow_map_size != b.shadow_map_size
        {
            return Err(VkError::Other(format!(
                "set_lights: light #{} changes its kind, shadow casting or shadow-map size; recreate the renderer for that",
                i + 1
            )));
        }
        b.validate().map_err(|e| VkError::Other(format!("set_lights: light #{}: {e}", i + 1)))?;
    }
    Ok(())
}

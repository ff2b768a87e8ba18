//! What every pass that shades a material reads besides the material itself: the frame
//! uniforms, the shadow maps and the samplers. Techniques and the shared passes take these from
//! here, so no technique depends on another for them.

use std::sync::Arc;

use super::gpu_scene::{GpuMaterial, GpuScene};
use super::gpu_types::MAX_LIGHTS;
use super::graph::Access;
use crate::vk::{Bind, Buffer, BufferRange, Context, Descriptor, Image, Sampler, SamplerKind, Stages, Usage, VkResult};

/// The binding names of `material_binds`, in its order.
pub const MATERIAL_BINDINGS: [&str; 6] =
    ["frame", "albedo_tex", "normal_tex", "roughness_tex", "specular_tex", "shadow_maps"];

/// Samplers shared by every pass.
pub struct Samplers {
    /// Bilinear, clamp to edge.
    pub linear: Sampler,
    /// Nearest, clamp.
    pub nearest: Sampler,
    /// Depth comparison with PCF (shadow maps).
    pub shadow: Sampler,
}

impl Samplers {
    pub fn new(ctx: &Arc<Context>) -> VkResult<Self> {
        Ok(Samplers {
            linear: Sampler::new(ctx, SamplerKind::LinearClamp, "linear.sampler")?,
            nearest: Sampler::new(ctx, SamplerKind::NearestClamp, "nearest.sampler")?,
            shadow: Sampler::new(ctx, SamplerKind::ShadowCompare, "shadow.sampler")?,
        })
    }
}

/// The inputs of material shading for one frame.
pub struct ShadingInputs<'a> {
    pub scene: &'a GpuScene,
    /// This frame's uniform block (`FrameUniforms`).
    pub uniforms: &'a Buffer,
    /// One per light slot (a cleared dummy where a light has no shadow map).
    pub shadow_maps: [&'a Image; MAX_LIGHTS],
    /// This frame's per-vertex bounce irradiance (`surface.vert` BOUNCE reads draw d's range).
    pub bounce: &'a Buffer,
    pub samplers: &'a Samplers,
}

impl<'a> ShadingInputs<'a> {
    /// The bindings of `glsl/common/material.glsl` and `frame.glsl`: frame uniforms, the material's
    /// textures (or the defaults), the shadow maps. Optional: each shader keeps the ones it uses
    /// (`material_binds_match_the_surface_shader` checks the names against surface.frag).
    pub fn material_binds(&self, mat: &'a GpuMaterial) -> Vec<Bind<'a>> {
        let s = self.scene;
        let [_, albedo, normal, roughness, specular, _] = MATERIAL_BINDINGS;
        let tex = |t: &'a Option<Image>, default: &'a Image| {
            Descriptor::Sampled(t.as_ref().unwrap_or(default), &s.material_sampler)
        };
        vec![
            self.frame_bind(),
            Bind::optional(albedo, tex(&mat.albedo, &s.defaults.white)),
            Bind::optional(normal, tex(&mat.normal, &s.defaults.flat_normal)),
            Bind::optional(roughness, tex(&mat.roughness, &s.defaults.white)),
            Bind::optional(specular, tex(&mat.specular, &s.defaults.white)),
            self.shadow_bind(),
        ]
    }

    /// The frame uniforms alone (what `surface.vert` reads).
    pub fn frame_bind(&self) -> Bind<'a> {
        Bind::optional(MATERIAL_BINDINGS[0], Descriptor::Uniform(self.uniforms))
    }

    /// Draw `d`'s range of the bounce buffer, for the vertex shader of the surface pass.
    pub fn bounce_bind(&self, d: usize) -> Bind<'a> {
        let (offset, size) = self.scene.bounce_layout.range(d);
        Bind::new("Bounce", Descriptor::StorageRange(BufferRange { buffer: self.bounce, offset, size }))
    }

    pub fn shadow_bind(&self) -> Bind<'a> {
        Bind::optional(
            MATERIAL_BINDINGS[5],
            Descriptor::SampledArray(self.shadow_maps.iter().map(|i| (*i, &self.samplers.shadow)).collect()),
        )
    }

    /// What material shading reads: the uniforms and the shadow maps (material textures are
    /// static: uploaded once and left readable by every stage).
    pub fn accesses(&self, stages: Stages) -> Vec<Access<'a>> {
        let mut v = vec![Access::read(self.uniforms, Usage::Uniform(stages))];
        v.extend(self.shadow_maps.iter().map(|s| Access::read(*s, Usage::Sampled(Stages::FRAGMENT))));
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vk::{shaders, ShaderInterface};

    /// The material bindings are optional per shader, so their names are checked here against
    /// the shader that uses all of them.
    #[test]
    fn material_binds_match_the_surface_shader() {
        let i = ShaderInterface::reflect(&[
            (Stages::VERTEX, shaders::SURFACE_VERT, "surface.vert"),
            (Stages::FRAGMENT, shaders::SURFACE_FRAG, "surface.frag"),
        ])
        .unwrap();
        for name in MATERIAL_BINDINGS {
            assert!(i.binding(name).is_some(), "surface.frag declares no {name:?} (it has {})", i.names());
        }
    }
}

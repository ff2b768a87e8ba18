//! Subsurface techniques as modules. A technique owns its maps, passes and pipelines; the
//! renderer calls it at fixed points of the frame and asks it how to shade its objects in the
//! surface pass. Adding a technique means a module implementing [`SubsurfaceTechnique`], a
//! `Technique` value and an arm in [`create`]; no other technique changes.

use std::sync::Arc;

use glam::Mat4;

use super::gpu_scene::{GpuMaterial, GpuScene};
use super::gpu_types::{FrameUniforms, SurfacePush};
use super::graph::{Access, PassRunner};
use super::shading::{Samplers, ShadingInputs};
use super::subsurface::SubsurfaceSettings;
use super::{RenderOptions, Technique};
use crate::scene::{Camera, Light, Scene};
use crate::vk::{Bind, Context, Frame, Image, Pipeline, Recorder, VkError, VkResult};

/// What a technique records with: the pass runner, the recorder, the shared samplers and the
/// view.
pub struct PassContext<'r, 'f> {
    pub runner: &'r mut PassRunner,
    pub rec: &'r mut Recorder<'f>,
    pub samplers: &'r Samplers,
    pub view: View,
}

/// The camera of the frame and the size of the camera passes' targets (the output size times
/// the supersampling factor).
#[derive(Clone, Copy, Debug)]
pub struct View {
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
}

/// How the surface pass draws one object with a technique's shading: the pipeline (a variant of
/// `glsl/surface.frag`), the bindings beyond the material's, and the push constants.
pub struct SurfaceDraw<'a> {
    pub pipeline: &'a Pipeline,
    pub binds: Vec<Bind<'a>>,
    pub push: SurfacePush,
}

/// Everything a technique needs to set itself up.
pub struct Setup<'a> {
    pub ctx: &'a Arc<Context>,
    pub scene: &'a Scene,
    pub gpu: &'a GpuScene,
    pub options: &'a RenderOptions,
    /// For uploads at creation (submitted and waited for).
    pub upload: &'a mut Frame,
}

/// A technique's own setting that may change between frames, which a user interface shows as a
/// slider (e.g. splatting's cluster threshold). Techniques list theirs in `tunables`.
#[derive(Clone, Debug, PartialEq)]
pub struct Tunable {
    /// The key for `set_tunable`, e.g. `cluster_threshold`.
    pub name: &'static str,
    /// What a user reads, e.g. `splat clustering threshold`.
    pub label: &'static str,
    pub value: f32,
    pub min: f32,
    pub max: f32,
}

pub trait SubsurfaceTechnique {
    /// The technique's name as the command line spells it.
    fn name(&self) -> &'static str;

    /// Fills the technique's part of the frame uniforms (e.g. light-view matrices).
    fn frame_uniforms(&self, _u: &mut FrameUniforms) {}

    /// Work that depends only on the geometry, the materials and the subsurface settings,
    /// recorded once after creation and after `set_subsurface` (e.g. stretch maps).
    fn record_once(&self, _cx: &mut PassContext, _shading: &ShadingInputs) -> VkResult<()> {
        Ok(())
    }

    /// The technique's passes of one frame, recorded after the shadow maps and before the
    /// surface pass.
    fn record(&self, cx: &mut PassContext, shading: &ShadingInputs) -> VkResult<()>;

    /// What the surface pass reads on behalf of this technique's draws.
    fn surface_accesses(&self) -> Vec<Access<'_>>;

    /// How the surface pass draws object `object`, or `None` for the baseline shading.
    fn surface_draw<'a>(
        &'a self,
        object: usize,
        mat: &GpuMaterial,
        model: Mat4,
        samplers: &'a Samplers,
    ) -> Option<SurfaceDraw<'a>>;

    /// Whether `record` reads nothing of the camera (its maps depend on the lights, the scene
    /// and the settings only), so that a frame where only the camera moved may reuse them
    /// (`Renderer::set_reuse_light_work`). Default false: a technique with screen-space passes
    /// stays correct without thinking about it.
    fn view_independent(&self) -> bool {
        false
    }

    /// The scene's lights moved (the same lights as at creation, see `Renderer::set_lights`):
    /// refit what depends on them, e.g. light-view matrices. Frames recorded after this use them.
    fn set_lights(&mut self, _lights: &[Light]) {}

    /// Whether `set_subsurface` can take these settings without a new renderer (the optimised
    /// texture-space diffusion allocates its blur chain for the widths at creation).
    fn takes_subsurface_live(&self, _settings: &SubsurfaceSettings) -> bool {
        true
    }

    /// New shared subsurface settings (`Renderer::set_subsurface`): rewrite the per-object
    /// parameters. No frame is in flight; `record_once` runs again afterwards.
    fn set_subsurface(&mut self, _settings: &SubsurfaceSettings) -> VkResult<()> {
        Ok(())
    }

    /// The technique's own live settings (none by default).
    fn tunables(&self) -> Vec<Tunable> {
        Vec::new()
    }

    /// Sets one of `tunables` by name. No frame is in flight.
    fn set_tunable(&mut self, name: &str, _value: f32) -> VkResult<()> {
        Err(VkError::Other(format!("technique {} has no setting {name:?}", self.name())))
    }

    /// Images worth reading back for tests and debugging, by name (e.g. `tsd[0].level2`).
    fn debug_images(&self) -> Vec<(String, &Image)> {
        Vec::new()
    }

    /// Makes the targets that follow the camera passes' size (called at creation and on resize,
    /// with no frame in flight).
    fn resize(&mut self, _ctx: &Arc<Context>, _width: u32, _height: u32) -> VkResult<()> {
        Ok(())
    }

    /// Counters of the last finished frame (e.g. splats drawn), for `lucent bench`.
    fn stats(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
}

/// The technique module for `technique` (`None` for the baseline, or when no object has a
/// subsurface material).
pub fn create(technique: Technique, setup: &mut Setup) -> VkResult<Option<Box<dyn SubsurfaceTechnique>>> {
    Ok(match technique {
        Technique::Baseline => None,
        Technique::Tsd | Technique::TsdTsm => super::tsd::TsdTechnique::new(setup, technique == Technique::TsdTsm)?
            .map(|t| Box::new(t) as Box<dyn SubsurfaceTechnique>),
        Technique::Tsm => super::tsm::TsmTechnique::new(setup)?.map(|t| Box::new(t) as Box<dyn SubsurfaceTechnique>),
        Technique::Splat | Technique::SplatHier => {
            super::splat::SplatTechnique::new(setup, technique == Technique::SplatHier)?
                .map(|t| Box::new(t) as Box<dyn SubsurfaceTechnique>)
        }
    })
}

//! Translucent shadow maps alone (Dachsbacher & Stamminger 2003), `--technique tsm`: the
//! subsurface objects' light-view maps with a flux/position hierarchy, gathered per pixel in the
//! surface pass (`glsl/tsm/gather.frag`). Needs no UVs.

use glam::Mat4;

use super::gpu_scene::GpuMaterial;
use super::gpu_types::FrameUniforms;
use super::graph::Access;
use super::lightview::LightViewMaps;
use super::passes::surface::camera_pipeline;
use super::shading::{Samplers, ShadingInputs};
use super::subsurface::{subsurface_objects, Subsurface, SubsurfaceSettings};
use super::technique::{PassContext, Setup, SubsurfaceTechnique, SurfaceDraw};
use super::Technique;
use crate::scene::Light;
use crate::vk::{shaders, Bind, Descriptor, Image, Pipeline, Stages, Usage, VkResult};

pub struct TsmTechnique {
    objects: Vec<Subsurface>,
    maps: LightViewMaps,
    gather: Pipeline,
}

impl TsmTechnique {
    /// `None` when no object has a subsurface material.
    pub fn new(setup: &mut Setup) -> VkResult<Option<Self>> {
        let sss = subsurface_objects(setup.scene, "tsm");
        if sss.is_empty() {
            return Ok(None);
        }
        let mut objects = Vec::new();
        for (i, g) in sss {
            let obj = &setup.scene.objects[i];
            let res = setup.options.tsd.map_resolution.unwrap_or(obj.map_resolution);
            objects.push(Subsurface::new(
                setup.ctx,
                i,
                obj,
                &setup.scene.materials[obj.material],
                g,
                &setup.options.subsurface,
                res,
            )?);
        }
        let draws = objects.iter().map(|s| s.object).collect();
        let maps = LightViewMaps::new(
            setup.ctx,
            setup.upload,
            setup.scene,
            setup.gpu,
            draws,
            Technique::Tsm.light_view_contents().expect("tsm has light-view maps"),
            setup.options.tsm.resolution,
        )?;
        let gather = camera_pipeline(setup.ctx, "tsm_final.pipeline", shaders::TSM_GATHER_FRAG)?;
        Ok(Some(TsmTechnique { objects, maps, gather }))
    }

    fn sss_of(&self, object: usize) -> Option<&Subsurface> {
        self.objects.iter().find(|s| s.object == object)
    }
}

impl SubsurfaceTechnique for TsmTechnique {
    fn name(&self) -> &'static str {
        "tsm"
    }

    fn frame_uniforms(&self, u: &mut FrameUniforms) {
        self.maps.frame_uniforms(u);
    }

    /// Texture-space irradiance and blurs, the light-view maps and their hierarchy depend on the
    /// lights only.
    fn view_independent(&self) -> bool {
        true
    }

    fn set_lights(&mut self, lights: &[Light]) {
        self.maps.set_lights(lights);
    }

    fn set_subsurface(&mut self, settings: &SubsurfaceSettings) -> VkResult<()> {
        for s in &mut self.objects {
            s.apply(settings)?;
        }
        Ok(())
    }

    fn record(&self, cx: &mut PassContext, shading: &ShadingInputs) -> VkResult<()> {
        let s = shading.scene;
        let pushes: Vec<_> = self
            .maps
            .objects
            .iter()
            .map(|&o| {
                let d = &s.draws[o];
                self.sss_of(o).expect("TSM objects are subsurface").push(&s.materials[d.material], d.model)
            })
            .collect();
        self.maps.record(cx, shading, &pushes)
    }

    fn surface_accesses(&self) -> Vec<Access<'_>> {
        let mut v: Vec<Access> =
            self.objects.iter().map(|s| Access::read(&s.uniforms, Usage::Uniform(Stages::FRAGMENT))).collect();
        v.extend(self.maps.fragment_reads(&[
            &|l| l.flux.as_ref(),
            &|l| l.position.as_ref(),
            &|l| l.atlas.as_ref().map(|a| &a.0),
            &|l| l.atlas.as_ref().map(|a| &a.1),
        ]));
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
        let n = &samplers.nearest;
        let binds = vec![
            Bind::new("SssBlock", Descriptor::Uniform(&sss.uniforms)),
            self.maps.bind("tsm_flux0", n, |l| l.flux.as_ref()),
            self.maps.bind("tsm_pos0", n, |l| l.position.as_ref()),
            self.maps.bind("tsm_flux_atlas", n, |l| l.atlas.as_ref().map(|a| &a.0)),
            self.maps.bind("tsm_pos_atlas", n, |l| l.atlas.as_ref().map(|a| &a.1)),
        ];
        Some(SurfaceDraw { pipeline: &self.gather, binds, push: sss.push(mat, model) })
    }

    fn debug_images(&self) -> Vec<(String, &Image)> {
        self.maps.debug_images()
    }
}

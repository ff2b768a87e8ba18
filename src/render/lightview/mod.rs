//! Light-view maps of the subsurface objects (translucent shadow maps, Dachsbacher & Stamminger
//! 2003): per directional or spot light, the light-facing surface's position and distance, UV
//! and object, normal, and entering flux, optionally with a flux/position hierarchy. Texture-space
//! diffusion reads them for light through thin parts, the stand-alone TSM gather for all of its
//! scattering, and splatting as its irradiance samples.

pub mod passes;

use std::sync::Arc;

use super::gpu_scene::GpuScene;
use super::gpu_types::{FrameUniforms, SurfacePush, MAX_LIGHTS};
use super::graph::Access;
use super::lights;
use super::shading::ShadingInputs;
use super::technique::PassContext;
use crate::scene::{Light, LightKind, Scene};
use crate::vk::{raw, Bind, Context, Descriptor, Frame, Image, ImageDesc, Sampler, Stages, Usage, VkError, VkResult};
use passes::{CaptureIo, CapturePass, LightViewPipelines, MipPass};

pub use passes::{FLUX_FORMAT, GEOMETRY_FORMAT, MIP_FORMAT, NORMAL_FORMAT, POSITION_FORMAT, TSM_LEVELS, UV_FORMAT};

/// The maps of one light.
pub struct LightView {
    pub light_index: usize,
    pub size: u32,
    /// World position (mm) and distance to the light; `None` for maps of the geometry only
    /// (`Contents::Geometry`, whose geometry image carries the distance).
    pub position: Option<Image>,
    /// Map coordinate (u, 1 - v), object index + 1 (0: no surface), distance to the light;
    /// `None` for maps of the geometry only (`geometry` packs it).
    pub uv_object: Option<Image>,
    /// Light-facing geometric normal, its cosine; `None` for maps of the geometry only.
    pub normal: Option<Image>,
    /// The geometry-only maps' one image (`GEOMETRY_FORMAT`: map coordinate, object, distance
    /// and normal packed as glsl/common/tsm.glsl describes); `None` for the others.
    pub geometry: Option<Image>,
    /// rgb: entering flux (irradiance x texel area), a: area (mm^2); `None` for maps of the
    /// geometry only (`Contents::Geometry`).
    pub flux: Option<Image>,
    pub(crate) depth: Image,
    /// Levels 1.. of the hierarchy, side by side in one atlas each (flux, position; placement in
    /// glsl/common/tsm_atlas.glsl); `None` without a hierarchy.
    pub atlas: Option<(Image, Image)>,
    /// World -> light clip space, fitted to the subsurface objects.
    pub matrix: glam::Mat4,
}

/// What the light-view maps hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contents {
    /// UV, object and distance, normal: what texture-space diffusion's translucency term reads.
    /// The capture shades nothing, which halves its cost, writes no position, and packs the
    /// rest in one image (`LightView::geometry`).
    Geometry,
    /// Also the entering flux (splatting's samples).
    Flux,
    /// Also the flux/position hierarchy (the stand-alone TSM gather).
    FluxHierarchy,
}

/// The light-view maps of every directional or spot light that casts shadows.
pub struct LightViewMaps {
    pub views: Vec<LightView>,
    /// Draw indices of the subsurface objects.
    pub objects: Vec<usize>,
    /// 1x1 image bound in the slots of lights without maps (of the maps' numeric type).
    dummy: Image,
    pipelines: Arc<LightViewPipelines>,
    /// Bounding sphere of `objects` (centre, radius in mm), which the maps are fitted to.
    bounds: (glam::Vec3, f32),
    /// Offset of every map's texel grid, in texels (`with_jitter`).
    jitter: glam::Vec2,
}

impl LightViewMaps {
    /// Maps for the scene's lights covering `objects`, holding `contents`;
    /// `resolution`: overrides each light's shadow-map size (at most 2048 by default). A point
    /// light is an error: its light-view map would need a cube map.
    pub fn new(
        ctx: &Arc<Context>,
        upload: &mut Frame,
        scene: &Scene,
        gpu: &GpuScene,
        objects: Vec<usize>,
        contents: Contents,
        resolution: Option<u32>,
    ) -> VkResult<Self> {
        let pipelines = Arc::new(LightViewPipelines::new(ctx, contents != Contents::Geometry)?);
        let (c, r) = gpu.bounds_of(&objects);
        let mut views = Vec::new();
        for (i, l) in scene.lights.iter().enumerate().take(MAX_LIGHTS) {
            if let LightKind::Point { .. } = l.kind {
                return Err(VkError::Other(format!(
                    "light #{} is a point light: translucent shadow maps support directional and spot lights only; use a spot light, or --technique tsd",
                    i + 1
                )));
            }
            if !l.cast_shadows {
                continue;
            }
            let Some(m) = lights::shadow_matrix(l, c, r) else { continue };
            let size = resolution.unwrap_or(l.shadow_map_size.min(2048));
            views.push(LightView::new(ctx, i, size, contents, m)?);
        }
        // Of the maps' numeric type: the geometry-only maps' is unsigned (zero: no surface).
        let (format, zeros): (_, &[u8]) = if contents == Contents::Geometry {
            (GEOMETRY_FORMAT, &[0; 16])
        } else {
            (raw::Format::R16G16B16A16_SFLOAT, &[0; 8])
        };
        let dummy = super::gpu_scene::upload_image(
            ctx,
            upload,
            ImageDesc::new_2d(1, 1, format, raw::ImageUsageFlags::SAMPLED),
            zeros,
            "lightview.dummy",
        )?;
        Ok(LightViewMaps { views, objects, dummy, pipelines, bounds: (c, r), jitter: glam::Vec2::ZERO })
    }

    /// The same maps with their texel grids offset by `texels` (a fraction of a texel): the mean
    /// of renders whose grids are offset by 1/N-texel steps samples the surface as one map N
    /// times as fine would, where a single map that fine cannot be bound (`lucent bench
    /// --splat-sweep`'s reference).
    pub fn with_jitter(mut self, lights: &[Light], texels: glam::Vec2) -> Self {
        self.jitter = texels;
        self.set_lights(lights);
        self
    }

    /// Light `l`'s matrix fitted to the objects, with the jitter.
    fn fit(&self, l: &Light, size: u32) -> Option<glam::Mat4> {
        let (c, r) = self.bounds;
        // A translation in clip space (scaled by w, so also exact for a spot's perspective):
        // NDC spans 2 over `size` texels.
        let offset = glam::Mat4::from_translation((self.jitter * 2.0 / size as f32).extend(0.0));
        lights::shadow_matrix(l, c, r).map(|m| offset * m)
    }

    /// Refits every map's matrix to moved lights (the same lights as at creation, see
    /// `Lighting::set_lights`); a map whose light cannot be fitted any more keeps its matrix.
    pub fn set_lights(&mut self, lights: &[Light]) {
        let fitted: Vec<_> =
            self.views.iter().map(|v| lights.get(v.light_index).and_then(|l| self.fit(l, v.size))).collect();
        for (v, m) in self.views.iter_mut().zip(fitted) {
            if let Some(m) = m {
                v.matrix = m;
            }
        }
    }

    /// Marks the lights that have maps and gives the shaders their matrices.
    pub fn frame_uniforms(&self, u: &mut FrameUniforms) {
        for v in &self.views {
            u.lights[v.light_index].tsm_matrix = v.matrix.to_cols_array_2d();
            u.lights[v.light_index].shadow_params[3] = 1.0;
        }
    }

    /// Records the capture (and hierarchy) passes. `pushes[k]`: push constants of object
    /// `objects[k]` (its subsurface albedo factor and mix).
    pub fn record(&self, cx: &mut PassContext, shading: &ShadingInputs, pushes: &[SurfacePush]) -> VkResult<()> {
        for v in &self.views {
            let io = CaptureIo { shading, pushes, objects: &self.objects };
            cx.runner.run(cx.rec, &CapturePass { view: v, pipelines: &self.pipelines }, &io)?;
            if v.atlas.is_some() {
                for level in 1..TSM_LEVELS {
                    cx.runner.run(
                        cx.rec,
                        &MipPass { view: v, level, pipelines: &self.pipelines },
                        &&cx.samplers.nearest,
                    )?;
                }
            }
        }
        Ok(())
    }

    /// One image per light slot, `pick` choosing which map (the dummy where a light has none).
    pub fn slots<'a>(&'a self, pick: impl Fn(&'a LightView) -> Option<&'a Image>) -> [&'a Image; MAX_LIGHTS] {
        let mut s = [&self.dummy; MAX_LIGHTS];
        for v in &self.views {
            if let Some(i) = pick(v) {
                s[v.light_index] = i;
            }
        }
        s
    }

    /// A binding of one map per light slot.
    pub fn bind<'a>(
        &'a self,
        name: &'static str,
        sampler: &'a Sampler,
        pick: impl Fn(&'a LightView) -> Option<&'a Image>,
    ) -> Bind<'a> {
        Bind::new(name, Descriptor::SampledArray(self.slots(pick).iter().map(|i| (*i, sampler)).collect()))
    }

    /// Reads of the given maps by the surface pass's fragment shaders.
    pub fn fragment_reads<'a>(&'a self, picks: &[&dyn Fn(&'a LightView) -> Option<&'a Image>]) -> Vec<Access<'a>> {
        let mut v = Vec::new();
        for pick in picks {
            for i in self.slots(pick) {
                v.push(Access::read(i, Usage::Sampled(Stages::FRAGMENT)));
            }
        }
        v
    }

    pub fn debug_images(&self) -> Vec<(String, &Image)> {
        let mut v = Vec::new();
        for l in &self.views {
            let i = l.light_index;
            if let Some(p) = &l.position {
                v.push((format!("tsm[{i}].position"), p));
            }
            if let Some(u) = &l.uv_object {
                v.push((format!("tsm[{i}].uv_object"), u));
            }
            if let Some(n) = &l.normal {
                v.push((format!("tsm[{i}].normal"), n));
            }
            if let Some(g) = &l.geometry {
                v.push((format!("tsm[{i}].geometry"), g));
            }
            if let Some(f) = &l.flux {
                v.push((format!("tsm[{i}].flux"), f));
            }
        }
        v
    }
}

impl LightView {
    /// The position map, which every technique but texture-space diffusion's translucency asks
    /// for.
    pub fn position(&self) -> &Image {
        self.position.as_ref().expect("light-view maps made with Contents::Flux or FluxHierarchy")
    }

    /// The capture's colour targets in attachment order (what the maps have of position, UV and
    /// object, normal, geometry and flux), as `LightViewPipelines::new`'s formats and
    /// capture.frag's outputs.
    pub(crate) fn colour_targets(&self) -> Vec<&Image> {
        [&self.position, &self.uv_object, &self.normal, &self.geometry, &self.flux].into_iter().flatten().collect()
    }

    /// The UV and object map, which every technique but texture-space diffusion's translucency
    /// asks for.
    pub fn uv_object(&self) -> &Image {
        self.uv_object.as_ref().expect("light-view maps made with Contents::Flux or FluxHierarchy")
    }

    /// The normal map, which every technique but texture-space diffusion's translucency asks for.
    pub fn normal(&self) -> &Image {
        self.normal.as_ref().expect("light-view maps made with Contents::Flux or FluxHierarchy")
    }

    /// The flux map, which every technique but texture-space diffusion's translucency asks for.
    pub fn flux(&self) -> &Image {
        self.flux.as_ref().expect("light-view maps made with Contents::Flux or FluxHierarchy")
    }

    fn new(
        ctx: &Arc<Context>,
        light_index: usize,
        size: u32,
        contents: Contents,
        matrix: glam::Mat4,
    ) -> VkResult<Self> {
        let hierarchy = contents == Contents::FluxHierarchy;
        use raw::ImageUsageFlags as U;
        if hierarchy && size >> (TSM_LEVELS - 1) == 0 {
            return Err(VkError::Other(format!(
                "light #{}: a translucent shadow map needs shadow_map_size >= {}",
                light_index + 1,
                1 << (TSM_LEVELS - 1)
            )));
        }
        let atlas = if hierarchy {
            let mk = |what: &str| {
                Image::new(
                    ctx,
                    ImageDesc::new_2d(size * 3 / 4, size / 2, MIP_FORMAT, U::STORAGE | U::SAMPLED),
                    &format!("tsm[{light_index}].{what}_levels"),
                )
            };
            Some((mk("flux")?, mk("position")?))
        } else {
            None
        };
        let color = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        let img = |format, what: &str| {
            Image::new(ctx, ImageDesc::new_2d(size, size, format, color), &format!("tsm[{light_index}].{what}"))
        };
        let geometry_only = contents == Contents::Geometry;
        let unless_geometry = |format, what: &str| if geometry_only { Ok(None) } else { img(format, what).map(Some) };
        Ok(LightView {
            light_index,
            size,
            position: unless_geometry(POSITION_FORMAT, "position")?,
            uv_object: unless_geometry(UV_FORMAT, "uv_object")?,
            normal: unless_geometry(NORMAL_FORMAT, "normal")?,
            geometry: if geometry_only { Some(img(GEOMETRY_FORMAT, "geometry")?) } else { None },
            flux: unless_geometry(FLUX_FORMAT, "flux")?,
            depth: Image::new(
                ctx,
                ImageDesc::new_2d(size, size, passes::DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT),
                &format!("tsm[{light_index}].depth"),
            )?,
            atlas,
            matrix,
        })
    }
}

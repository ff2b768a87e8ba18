//! The renderer: uploads a scene, owns the passes and targets, and renders frames.
//!
//! A frame is one plain function (`Renderer::record_frame`) that lists the passes in order; the
//! `PassRunner` adds barriers, labels and timestamps around each.

pub mod gpu_scene;
pub mod gpu_types;
pub mod graph;
pub mod lights;
pub mod output;
pub mod passes;
pub mod tsd;

use std::sync::Arc;

use glam::Vec3;

use crate::scene::Scene;
use crate::vk::{raw, Buffer, Context, Frame, Image, ImageDesc, MemoryLocation, Sampler, SamplerKind, VkError, VkResult};
use gpu_scene::GpuScene;
use gpu_types::{FrameUniforms, MAX_LIGHTS};
use graph::PassRunner;
use passes::copy::{ReadbackIo, ReadbackPass};
use passes::shadow::{dummy_shadow, ClearDepthPass, ShadowPass, ShadowPipeline};
use passes::surface::{SurfaceIo, SurfacePass, DEPTH_FORMAT, HDR_FORMAT};
use passes::surface::ShadingInputs;
use passes::tonemap::{TonemapIo, TonemapPass, LDR_FORMAT};
use passes::tsd::TsdPipelines;
use crate::scene::LightKind;
use gpu_scene::upload_image;
use passes::surface::{DrawMode, TsmInputs};
use passes::tsm::{TsmIo, TsmMipPass, TsmPass, TsmPipeline, TSM_LEVELS};
use tsd::{Subsurface, TsdMaps, TsdSamplers, TsdSettings};

/// Rendering technique.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Technique {
    /// Lambert + GGX without subsurface scattering: the reference every technique is compared with.
    Baseline,
    /// Texture-space diffusion (d'Eon et al. 2007) for objects whose material has Gaussians.
    Tsd,
    /// Texture-space diffusion plus light through thin parts from translucent shadow maps
    /// (d'Eon's modified TSM).
    #[value(name = "tsd+tsm")]
    TsdTsm,
    /// Translucent shadow maps alone (Dachsbacher & Stamminger 2003): scattering gathered from
    /// the light-view maps, hierarchically; needs no UVs.
    Tsm,
}

impl Technique {
    /// Whether meshes need UVs for this technique.
    pub fn needs_uvs(self) -> bool {
        self.uses_tsd()
    }
    pub fn uses_tsd(self) -> bool {
        matches!(self, Technique::Tsd | Technique::TsdTsm)
    }
    pub fn uses_tsm(self) -> bool {
        matches!(self, Technique::TsdTsm | Technique::Tsm)
    }
}

#[derive(Clone, Debug)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    pub exposure: f32,
    /// Uniform ambient radiance (linear RGB), so that shadowed areas are not pitch black.
    pub ambient: Vec3,
    pub technique: Technique,
    pub tsd: TsdSettings,
    /// Submit and wait around every pass and report host wall-clock times per pass instead of
    /// GPU timestamps (benchmarks on lavapipe, whose timestamps miss compute work).
    pub serialize_passes: bool,
}

impl RenderOptions {
    pub fn for_scene(scene: &Scene) -> Self {
        RenderOptions {
            width: scene.width,
            height: scene.height,
            exposure: 1.0,
            ambient: Vec3::new(0.02, 0.022, 0.028),
            technique: Technique::Baseline,
            tsd: TsdSettings::default(),
            serialize_passes: false,
        }
    }
}

/// Which TSD map `Renderer::read_tsd_map` reads.
#[derive(Clone, Copy, Debug)]
pub enum TsdMapKind {
    Level(usize),
    StretchLevel(usize),
    Dilated,
    Raw,
}

/// A rendered frame read back to the host.
pub struct RenderedImage {
    pub width: u32,
    pub height: u32,
    /// Tone-mapped sRGB, RGBA8, rows top to bottom.
    pub ldr_rgba8: Vec<u8>,
    /// Linear HDR radiance, RGBA f32.
    pub hdr_rgba32f: Vec<f32>,
    /// GPU time per pass (timestamps), ms, in execution order; host wall-clock time per pass
    /// when `RenderOptions::serialize_passes` is set.
    pub timings: Vec<(String, f64)>,
}

/// Colour, depth and output images at the output size, plus their readback buffers.
struct Targets {
    hdr: Image,
    depth: Image,
    ldr: Image,
    ldr_readback: Buffer,
    hdr_readback: Buffer,
}

impl Targets {
    fn new(ctx: &Arc<Context>, w: u32, h: u32) -> VkResult<Self> {
        use raw::ImageUsageFlags as U;
        let hdr = Image::new(ctx, ImageDesc::new_2d(w, h, HDR_FORMAT, U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC), "target.hdr")?;
        let depth = Image::new(ctx, ImageDesc::new_2d(w, h, DEPTH_FORMAT, U::DEPTH_STENCIL_ATTACHMENT), "target.depth")?;
        let ldr = Image::new(ctx, ImageDesc::new_2d(w, h, LDR_FORMAT, U::STORAGE | U::TRANSFER_SRC), "target.ldr")?;
        let px = w as u64 * h as u64;
        let ldr_readback = Buffer::new(ctx, px * 4, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "readback.ldr")?;
        let hdr_readback = Buffer::new(ctx, px * 8, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "readback.hdr")?;
        Ok(Targets { hdr, depth, ldr, ldr_readback, hdr_readback })
    }
}

pub struct Renderer {
    // Drop order = field order: the frame (which waits for the GPU) goes first.
    frame: Frame,
    runner: PassRunner,
    targets: Targets,
    surface: SurfacePass,
    tonemap: TonemapPass,
    shadows: Vec<ShadowPass>,
    dummy_shadow: Image,
    uniforms: Buffer,
    tsd_maps: Vec<TsdMaps>,
    tsd_pipelines: Option<TsdPipelines>,
    /// Subsurface objects of the TSM-only technique (with TSD they live in `tsd_maps`).
    subsurface: Vec<Subsurface>,
    tsm_passes: Vec<TsmPass>,
    /// 1x1 image bound in unused TSM slots.
    dummy_map: Image,
    shadow_sampler: Sampler,
    linear_sampler: Sampler,
    nearest_sampler: Sampler,
    scene: GpuScene,
    frame_data: FrameUniforms,
    /// Lights in the uniform block (the scene's first MAX_LIGHTS).
    light_count: usize,
    camera: crate::scene::Camera,
    options: RenderOptions,
    ctx: Arc<Context>,
}

impl Renderer {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, options: RenderOptions) -> VkResult<Renderer> {
        if options.width == 0 || options.height == 0 || options.width > 16384 || options.height > 16384 {
            return Err(VkError::Other(format!("output size {}x{} must be between 1 and 16384", options.width, options.height)));
        }
        let gpu_scene = GpuScene::new(ctx, scene)?;
        let (centre, radius) = gpu_scene.bounds;
        let lights = lights::gpu_lights(&scene.lights, centre, radius);
        if scene.lights.len() > MAX_LIGHTS {
            log::warn!("scene has {} lights; only the first {MAX_LIGHTS} are used", scene.lights.len());
        }
        let shadow_pipeline = Arc::new(ShadowPipeline::new(ctx)?);
        let mut shadows = Vec::new();
        let mut frame_data = FrameUniforms::default();
        for (i, (gl, m)) in lights.iter().enumerate() {
            frame_data.lights[i] = *gl;
            if let Some(m) = m {
                shadows.push(ShadowPass::new(ctx, &shadow_pipeline, i, scene.lights[i].shadow_map_size, *m)?);
            }
        }
        frame_data.ambient = [options.ambient.x, options.ambient.y, options.ambient.z, 0.0];
        let uniforms = Buffer::new(
            ctx,
            std::mem::size_of::<FrameUniforms>() as u64,
            raw::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
            "frame.uniforms",
        )?;
        let technique = options.technique;
        let mut upload = Frame::new(ctx, 1, "upload")?;
        let mut tsd_maps = Vec::new();
        let mut subsurface = Vec::new();
        let mut sss_draws = Vec::new();
        if technique != Technique::Baseline {
            for (i, obj) in scene.objects.iter().enumerate() {
                let mat = &scene.materials[obj.material];
                if let Some(g) = &mat.sog {
                    let sss = Subsurface::new(ctx, i, obj, mat, g.clone(), &options.tsd)?;
                    sss_draws.push(i);
                    if technique.uses_tsd() {
                        tsd_maps.push(TsdMaps::new(ctx, &mut upload, sss, obj, &options.tsd)?);
                    } else {
                        subsurface.push(sss);
                    }
                }
            }
            if sss_draws.is_empty() {
                log::warn!("--technique {technique:?}: no material names `gaussians`, so every object uses the baseline shading");
            }
        }
        let mut tsm_passes = Vec::new();
        if technique.uses_tsm() && !sss_draws.is_empty() {
            let tsm_pipeline = Arc::new(TsmPipeline::new(ctx)?);
            // The TSM only holds the subsurface objects: fit its frustum to them.
            let (c, r) = gpu_scene.bounds_of(&sss_draws);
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
                frame_data.lights[i].tsm_matrix = m.to_cols_array_2d();
                let hierarchy = technique == Technique::Tsm;
                let size = options.tsd.tsm_resolution.unwrap_or(l.shadow_map_size.min(2048));
                tsm_passes.push(TsmPass::new(ctx, &tsm_pipeline, i, size, sss_draws.clone(), hierarchy)?);
                frame_data.lights[i].shadow_params[3] = 1.0;
            }
        }
        let dummy_map = upload_image(ctx, &mut upload, ImageDesc::new_2d(1, 1, raw::Format::R16G16B16A16_SFLOAT, raw::ImageUsageFlags::SAMPLED), &[0u8; 8], "dummy.map")?;
        drop(upload);
        let tsd_pipelines = if tsd_maps.is_empty() { None } else { Some(TsdPipelines::new(ctx)?) };
        let max_scopes = 16 + (1 + TSM_LEVELS as u32) * tsm_passes.len() as u32 + tsd_maps.iter().map(|m| 4 + 4 * m.sss.gaussians.len() as u32).sum::<u32>();
        let mut r = Renderer {
            frame: Frame::new(ctx, max_scopes, "frame")?,
            runner: PassRunner::new(),
            targets: Targets::new(ctx, options.width, options.height)?,
            surface: SurfacePass::new(ctx)?,
            tonemap: TonemapPass::new(ctx, options.exposure)?,
            shadows,
            dummy_shadow: dummy_shadow(ctx)?,
            uniforms,
            tsd_maps,
            tsd_pipelines,
            subsurface,
            tsm_passes,
            dummy_map,
            shadow_sampler: Sampler::new(ctx, SamplerKind::ShadowCompare, "shadow.sampler")?,
            linear_sampler: Sampler::new(ctx, SamplerKind::LinearClamp, "linear.sampler")?,
            nearest_sampler: Sampler::new(ctx, SamplerKind::NearestClamp, "nearest.sampler")?,
            scene: gpu_scene,
            frame_data,
            light_count: scene.lights.len().min(MAX_LIGHTS),
            camera: scene.camera.clone(),
            options,
            ctx: ctx.clone(),
        };
        r.record_geometry_maps()?;
        r.frame.serialize_scopes = r.options.serialize_passes;
        Ok(r)
    }

    /// Maps that depend only on geometry (TSD stretch), recorded once after upload.
    fn record_geometry_maps(&mut self) -> VkResult<()> {
        if self.tsd_pipelines.is_none() {
            return Ok(());
        }
        self.update_uniforms()?;
        let pipelines = self.tsd_pipelines.as_ref().unwrap();
        let mut rec = self.frame.record()?;
        let shading = ShadingInputs {
            scene: &self.scene,
            uniforms: &self.uniforms,
            shadow_maps: [&self.dummy_shadow; MAX_LIGHTS],
            shadow_sampler: &self.shadow_sampler,
        };
        let samplers = TsdSamplers { linear: &self.linear_sampler, nearest: &self.nearest_sampler };
        for m in &self.tsd_maps {
            m.record_stretch(&mut self.runner, &mut rec, pipelines, &shading, &samplers)?;
        }
        rec.finish()?;
        self.frame.submit_and_wait()
    }

    /// Recreates the size-dependent targets.
    pub fn resize(&mut self, width: u32, height: u32) -> VkResult<()> {
        if width == 0 || height == 0 {
            return Err(VkError::Other("cannot render at zero size".into()));
        }
        self.frame.wait()?;
        let targets = Targets::new(&self.ctx, width, height)?;
        for old in [&self.targets.hdr, &self.targets.depth, &self.targets.ldr] {
            self.runner.forget(old);
        }
        self.targets = targets;
        self.options.width = width;
        self.options.height = height;
        Ok(())
    }

    fn update_uniforms(&mut self) -> VkResult<()> {
        let aspect = self.options.width as f32 / self.options.height as f32;
        let vp = self.camera.proj(aspect) * self.camera.view();
        self.frame_data.view_proj = vp.to_cols_array_2d();
        let c = self.camera.position;
        self.frame_data.camera_position = [c.x, c.y, c.z, self.light_count as f32];
        let data = self.frame_data;
        self.uniforms.write(0, bytemuck::bytes_of(&data))
    }

    /// Records the frame's passes in order.
    fn record_frame(&mut self) -> VkResult<()> {
        let tsm_pushes: Vec<Vec<_>> = self
            .tsm_passes
            .iter()
            .map(|t| {
                t.objects
                    .iter()
                    .map(|&o| {
                        let d = &self.scene.draws[o];
                        self.sss_of(o).expect("TSM objects are subsurface").push(&self.scene.materials[d.material], d.model)
                    })
                    .collect()
            })
            .collect();
        let mut rec = self.frame.record()?;
        let runner = &mut self.runner;
        runner.run(&mut rec, &ClearDepthPass { image: &self.dummy_shadow }, &())?;
        for s in &self.shadows {
            runner.run(&mut rec, s, &&self.scene)?;
        }
        let mut shadow_maps = [&self.dummy_shadow; MAX_LIGHTS];
        for s in &self.shadows {
            shadow_maps[s.light_index] = &s.depth;
        }
        let t = &self.targets;
        let shading = ShadingInputs { scene: &self.scene, uniforms: &self.uniforms, shadow_maps, shadow_sampler: &self.shadow_sampler };
        let samplers = TsdSamplers { linear: &self.linear_sampler, nearest: &self.nearest_sampler };
        let mut modes: Vec<DrawMode> = vec![DrawMode::Baseline; self.scene.draws.len()];
        for (t, pushes) in self.tsm_passes.iter().zip(tsm_pushes) {
            runner.run(&mut rec, t, &TsmIo { shading: &shading, pushes })?;
            if t.atlas.is_some() {
                for level in 1..TSM_LEVELS {
                    runner.run(&mut rec, &TsmMipPass { tsm: t, level }, &&self.nearest_sampler)?;
                }
            }
        }
        if let Some(pipelines) = &self.tsd_pipelines {
            for m in &self.tsd_maps {
                m.record_irradiance(runner, &mut rec, pipelines, &shading, &samplers, self.options.tsd.reference_copy)?;
                modes[m.sss.object] = if self.options.technique == Technique::TsdTsm { DrawMode::TsdTsm(m) } else { DrawMode::Tsd(m) };
            }
        }
        for s in &self.subsurface {
            modes[s.object] = DrawMode::Tsm(s);
        }
        let mut tsm = TsmInputs {
            position: [&self.dummy_map; MAX_LIGHTS],
            uv_object: [&self.dummy_map; MAX_LIGHTS],
            normal: [&self.dummy_map; MAX_LIGHTS],
            flux: [&self.dummy_map; MAX_LIGHTS],
            flux_atlas: [&self.dummy_map; MAX_LIGHTS],
            position_atlas: [&self.dummy_map; MAX_LIGHTS],
        };
        for t in &self.tsm_passes {
            tsm.position[t.light_index] = &t.position;
            tsm.uv_object[t.light_index] = &t.uv_object;
            tsm.normal[t.light_index] = &t.normal;
            tsm.flux[t.light_index] = &t.flux;
            if let Some((f, p)) = &t.atlas {
                tsm.flux_atlas[t.light_index] = f;
                tsm.position_atlas[t.light_index] = p;
            }
        }
        let surface_io = SurfaceIo { shading, modes, tsm, level_sampler: &self.linear_sampler, nearest_sampler: &self.nearest_sampler, hdr: &t.hdr, depth: &t.depth };
        runner.run(&mut rec, &self.surface, &surface_io)?;
        runner.run(&mut rec, &self.tonemap, &TonemapIo { hdr: &t.hdr, ldr: &t.ldr, sampler: &self.linear_sampler })?;
        runner.run(&mut rec, &ReadbackPass, &ReadbackIo { copies: vec![(&t.ldr, &t.ldr_readback), (&t.hdr, &t.hdr_readback)] })?;
        rec.finish()
    }

    /// Renders one frame and reads it back.
    pub fn render(&mut self) -> VkResult<RenderedImage> {
        self.update_uniforms()?;
        self.record_frame()?;
        self.frame.submit_and_wait()?;
        let timings = if self.options.serialize_passes { self.frame.host_timings() } else { self.frame.timings()? };
        let (w, h) = (self.options.width, self.options.height);
        let px = (w * h) as usize;
        let ldr_rgba8 = self.targets.ldr_readback.mapped()?[..px * 4].to_vec();
        let hdr_half: &[u16] = bytemuck::cast_slice(&self.targets.hdr_readback.mapped()?[..px * 8]);
        let hdr_rgba32f = hdr_half.iter().map(|h| half::f16::from_bits(*h).to_f32()).collect();
        Ok(RenderedImage { width: w, height: h, ldr_rgba8, hdr_rgba32f, timings })
    }

    /// Reads back one TSD map of the `index`-th TSD object as RGBA f32 (for tests and debugging):
    /// `level` < gaussian count selects a blurred irradiance level; `MapKind` picks others.
    pub fn read_tsd_map(&mut self, index: usize, kind: TsdMapKind) -> VkResult<(u32, Vec<f32>)> {
        let m = self.tsd_maps.get(index).ok_or_else(|| VkError::Other(format!("no TSD object #{index}")))?;
        let img = match kind {
            TsdMapKind::Level(l) => m.levels.get(l),
            TsdMapKind::StretchLevel(l) => m.stretch_levels.get(l),
            TsdMapKind::Dilated => Some(&m.dilated),
            TsdMapKind::Raw => Some(&m.raw),
        }
        .ok_or_else(|| VkError::Other(format!("no such map {kind:?}")))?;
        let res = m.res;
        let buf = Buffer::new(&self.ctx, res as u64 * res as u64 * 8, raw::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu, "readback.tsd")?;
        let mut rec = self.frame.record()?;
        self.runner.run(&mut rec, &ReadbackPass, &ReadbackIo { copies: vec![(img, &buf)] })?;
        rec.finish()?;
        self.frame.submit_and_wait()?;
        let half: &[u16] = bytemuck::cast_slice(buf.mapped()?);
        Ok((res, half.iter().map(|h| half::f16::from_bits(*h).to_f32()).collect()))
    }

    /// The subsurface parameters of draw `object`, whatever the technique.
    fn sss_of(&self, object: usize) -> Option<&Subsurface> {
        self.tsd_maps.iter().map(|m| &m.sss).chain(self.subsurface.iter()).find(|s| s.object == object)
    }

    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }
}

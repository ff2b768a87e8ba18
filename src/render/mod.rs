//! The renderer: uploads a scene, holds the active technique, and records frames into a target.
//!
//! A frame is one plain function (`Renderer::record`) that lists the passes in order: shadow
//! maps, the technique's passes, the surface pass, tone mapping into the target, an optional
//! overlay, and the output stage. The `PassRunner` adds barriers, labels and timestamps around
//! each. Headless rendering (`Renderer::render`) is a thin wrapper that draws into an offscreen
//! target and reads it back; a window draws into swapchain images with the same function.
//! See docs/ARCHITECTURE.md.

pub mod bounce;
pub mod frame;
pub mod gpu_scene;
pub mod gpu_types;
pub mod graph;
pub mod lighting;
pub mod lights;
pub mod lightview;
pub mod memory;
pub mod output;
pub mod passes;
pub mod shading;
pub mod splat;
pub mod subsurface;
pub mod technique;
pub mod tsd;
pub mod tsm;

use std::sync::Arc;

use glam::Vec3;

use crate::scene::{Camera, Light, Scene};
use crate::vk::{raw, Buffer, Context, Frame, Image, MemoryLocation, VkError, VkResult};
use bounce::{Interreflection, DEFAULT_BOUNCES, DEFAULT_RAYS};
use frame::{FrameSlot, FrameTarget, OffscreenTarget, Output, FRAMES_IN_FLIGHT};
use gpu_scene::GpuScene;
use gpu_types::FrameUniforms;
use graph::{PassRunner, Resource};
use lighting::Lighting;
use passes::output::{host_reads, BlitIo, BlitPass, PresentPass, ReadbackIo, ReadbackPass};
use passes::resolve::{ResolveIo, ResolvePass};
use passes::surface::{SurfaceIo, SurfacePass, DEPTH_FORMAT, HDR_FORMAT};
use passes::tonemap::{TonemapIo, TonemapPass};
use shading::{Samplers, ShadingInputs};
use technique::{PassContext, Setup, SubsurfaceTechnique};

pub use frame::FrameTicket;
pub use splat::SplatSettings;
pub use subsurface::SubsurfaceSettings;
pub use technique::Tunable;
pub use tsd::{TsdSettings, TsmSettings};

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
    /// Splatting of light-view irradiance samples (Shah, Konttinen and Pattanaik 2009): every
    /// sample draws one screen-aligned splat of the whole profile; needs no UVs.
    Splat,
    /// Hierarchical adaptive splatting (after Chen, Peers, Zhang and Tong 2012): a cut through a
    /// per-frame sample hierarchy, per Gaussian, coarse splats at lower resolution.
    #[value(name = "splat-hier")]
    SplatHier,
}

impl Technique {
    /// Whether meshes need UVs for this technique.
    pub fn needs_uvs(self) -> bool {
        self.uses_tsd()
    }
    pub fn uses_tsd(self) -> bool {
        matches!(self, Technique::Tsd | Technique::TsdTsm)
    }
    /// What the technique's light-view (translucent shadow) maps hold, `None` without them: the
    /// one place the techniques (which make the maps) and the memory estimate read it from.
    pub fn light_view_contents(self) -> Option<lightview::Contents> {
        use lightview::Contents;
        match self {
            Technique::Baseline | Technique::Tsd => None,
            Technique::TsdTsm => Some(Contents::Geometry),
            Technique::Tsm => Some(Contents::FluxHierarchy),
            Technique::Splat | Technique::SplatHier => Some(Contents::Flux),
        }
    }
    /// The name as the command line spells it.
    pub fn name(self) -> &'static str {
        match self {
            Technique::Baseline => "baseline",
            Technique::Tsd => "tsd",
            Technique::TsdTsm => "tsd+tsm",
            Technique::Tsm => "tsm",
            Technique::Splat => "splat",
            Technique::SplatHier => "splat-hier",
        }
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
    pub subsurface: SubsurfaceSettings,
    pub tsd: TsdSettings,
    pub tsm: TsmSettings,
    pub splat: SplatSettings,
    /// Submit and wait around every pass and report host wall-clock times per pass instead of
    /// GPU timestamps (benchmarks on lavapipe, whose timestamps miss compute work).
    pub serialize_passes: bool,
    /// Supersampling factor (1: none): the camera passes render at `supersample` times the
    /// output size per axis and a resolve pass box-filters down, so pixels integrate over their
    /// area like a path tracer's box filter.
    pub supersample: u32,
}

impl RenderOptions {
    pub fn for_scene(scene: &Scene) -> Self {
        RenderOptions {
            width: scene.width,
            height: scene.height,
            exposure: 1.0,
            ambient: scene.ambient.unwrap_or(crate::scene::DEFAULT_AMBIENT),
            technique: Technique::Baseline,
            subsurface: SubsurfaceSettings::default(),
            tsd: TsdSettings::default(),
            tsm: TsmSettings::default(),
            splat: SplatSettings {
                threshold: scene.cluster_threshold.unwrap_or(splat::DEFAULT_THRESHOLD),
                ..SplatSettings::default()
            },
            serialize_passes: false,
            supersample: 1,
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

/// The HDR colour target at the output size, and the camera passes' targets (the depth target,
/// and with supersampling an HDR target `ss` times larger per axis).
struct Targets {
    hdr: Image,
    depth: Image,
    /// The supersampled HDR target the surface pass draws into (`None` without supersampling).
    hdr_ss: Option<Image>,
}

impl Targets {
    fn new(ctx: &Arc<Context>, w: u32, h: u32, ss: u32) -> VkResult<Self> {
        use crate::vk::ImageDesc;
        use raw::ImageUsageFlags as U;
        let hdr_usage = U::COLOR_ATTACHMENT | U::SAMPLED | U::TRANSFER_SRC;
        let hdr = Image::new(ctx, ImageDesc::new_2d(w, h, HDR_FORMAT, hdr_usage), "target.hdr")?;
        let (cw, ch) = (w * ss, h * ss);
        let depth_usage = U::DEPTH_STENCIL_ATTACHMENT | U::SAMPLED;
        let depth = Image::new(ctx, ImageDesc::new_2d(cw, ch, DEPTH_FORMAT, depth_usage), "target.depth")?;
        let hdr_ss = if ss > 1 {
            Some(Image::new(ctx, ImageDesc::new_2d(cw, ch, HDR_FORMAT, hdr_usage), "target.hdr_ss")?)
        } else {
            None
        };
        Ok(Targets { hdr, depth, hdr_ss })
    }

    /// What the surface pass draws into.
    fn camera_hdr(&self) -> &Image {
        self.hdr_ss.as_ref().unwrap_or(&self.hdr)
    }

    fn forget(&self, runner: &mut PassRunner) {
        runner.forget(&self.hdr);
        runner.forget(&self.depth);
        if let Some(i) = &self.hdr_ss {
            runner.forget(i);
        }
    }
}

fn check_size(width: u32, height: u32, supersample: u32) -> VkResult<()> {
    if width == 0 || height == 0 || width > 16384 || height > 16384 {
        return Err(VkError::Other(format!("output size {width}x{height} must be between 1 and 16384")));
    }
    if !(1..=8).contains(&supersample) || width * supersample > 16384 || height * supersample > 16384 {
        return Err(VkError::Other(format!(
            "supersampling factor {supersample} must be 1 to 8, with {width}x{height} times it at most 16384 per side"
        )));
    }
    Ok(())
}

pub struct Renderer {
    // Drop order = field order: the frames (which wait for the GPU) go first.
    frames: Vec<FrameSlot>,
    next_slot: usize,
    runner: PassRunner,
    technique: Option<Box<dyn SubsurfaceTechnique>>,
    targets: Targets,
    /// Headless `render()`'s target, made on first use at the output size.
    offscreen: Option<OffscreenTarget>,
    surface: SurfacePass,
    resolve: Option<ResolvePass>,
    tonemap: TonemapPass,
    lighting: Lighting,
    samplers: Samplers,
    scene: GpuScene,
    camera: Camera,
    options: RenderOptions,
    reuse: ReuseLightWork,
    /// The transfer of light between surfaces, where the scene asks for it.
    interreflection: Option<Interreflection>,
    /// Each vertex's bounce irradiance for the current lights (zeros without interreflection),
    /// in the bounce buffers' layout, and which result it is (the frame slots copy it when
    /// theirs is older).
    bounce: Vec<[f32; 4]>,
    bounce_generation: u64,
    ctx: Arc<Context>,
}

/// Whether a frame may reuse the previous frame's shadow maps and technique maps, which depend
/// on the lights, the scene and the settings but not on the camera (`Renderer::set_reuse_light_work`).
#[derive(Clone, Copy, Debug, Default)]
struct ReuseLightWork {
    /// Allowed (off by default: headless frames, benchmarks and tests run every pass).
    enabled: bool,
    /// The maps hold the current lights' and settings' results.
    valid: bool,
    /// The last recorded frame reused them.
    last: bool,
}

impl Renderer {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, options: RenderOptions) -> VkResult<Renderer> {
        check_size(options.width, options.height, options.supersample)?;
        let gpu = GpuScene::new(ctx, scene)?;
        let lighting = Lighting::new(ctx, scene, &gpu)?;
        let mut upload = Frame::new(ctx, "upload")?;
        let technique = technique::create(
            options.technique,
            &mut Setup { ctx, scene, gpu: &gpu, options: &options, upload: &mut upload },
        )?;
        drop(upload);
        let bounce_bytes = gpu.bounce_layout.len as u64 * 16;
        let frames =
            (0..FRAMES_IN_FLIGHT).map(|i| FrameSlot::new(ctx, i, bounce_bytes)).collect::<VkResult<Vec<_>>>()?;
        let interreflection = scene.interreflection.then(|| {
            let _progress = crate::progress::step("tracing the interreflection transfer".to_string());
            Interreflection::new(scene, options.technique != Technique::Baseline, DEFAULT_RAYS, DEFAULT_BOUNCES)
        });
        let bounce = match &interreflection {
            Some(i) => gpu.bounce_layout.pack(&i.vertex_irradiance(&scene.lights)),
            None => vec![[0.0; 4]; gpu.bounce_layout.len],
        };
        let mut r = Renderer {
            frames,
            interreflection,
            bounce,
            bounce_generation: 1,
            next_slot: 0,
            runner: PassRunner::new(),
            technique,
            targets: Targets::new(ctx, options.width, options.height, options.supersample)?,
            offscreen: None,
            surface: SurfacePass::new(ctx)?,
            resolve: if options.supersample > 1 { Some(ResolvePass::new(ctx, options.supersample)?) } else { None },
            tonemap: TonemapPass::new(ctx, options.exposure)?,
            lighting,
            samplers: Samplers::new(ctx)?,
            scene: gpu,
            camera: scene.camera,
            options,
            reuse: ReuseLightWork::default(),
            ctx: ctx.clone(),
        };
        for s in &mut r.frames {
            s.frame.serialize_scopes = r.options.serialize_passes;
        }
        let v = r.view();
        if let Some(t) = &mut r.technique {
            t.resize(ctx, v.width, v.height)?;
        }
        r.record_once()?;
        Ok(r)
    }

    /// Work that depends only on the geometry, the materials and the subsurface settings (TSD
    /// stretch maps, the optimised path's texture-space G-buffer), recorded once after upload.
    fn record_once(&mut self) -> VkResult<()> {
        let view = self.view();
        let Some(t) = &self.technique else { return Ok(()) };
        let slot = &mut self.frames[0];
        let uniforms = frame_uniforms(&self.camera, &self.options, &self.lighting, t.as_ref());
        slot.uniforms.write(0, bytemuck::bytes_of(&uniforms))?;
        slot.write_bounce(&self.bounce, self.bounce_generation)?;
        let mut rec = slot.frame.record()?;
        let shading = ShadingInputs {
            scene: &self.scene,
            uniforms: &slot.uniforms,
            bounce: &slot.bounce,
            shadow_maps: self.lighting.shadow_maps(),
            samplers: &self.samplers,
        };
        t.record_once(
            &mut PassContext { runner: &mut self.runner, rec: &mut rec, samplers: &self.samplers, view },
            &shading,
        )?;
        rec.finish()?;
        slot.frame.submit_and_wait()
    }

    /// Recreates the size-dependent targets. Waits for the frames in flight.
    pub fn resize(&mut self, width: u32, height: u32) -> VkResult<()> {
        if width == 0 || height == 0 {
            return Err(VkError::Other("cannot render at zero size".into()));
        }
        check_size(width, height, self.options.supersample)?;
        self.wait_idle()?;
        let targets = Targets::new(&self.ctx, width, height, self.options.supersample)?;
        self.targets.forget(&mut self.runner);
        if let Some(o) = self.offscreen.take() {
            self.runner.forget(&o.color);
            self.runner.forget(&o.readback.ldr);
            self.runner.forget(&o.readback.hdr);
        }
        self.targets = targets;
        self.options.width = width;
        self.options.height = height;
        let v = self.view();
        if let Some(t) = &mut self.technique {
            t.resize(&self.ctx, v.width, v.height)?;
        }
        Ok(())
    }

    /// Frames submitted and not yet waited for (at most `FRAMES_IN_FLIGHT`).
    pub fn frames_in_flight(&self) -> usize {
        self.frames.iter().filter(|s| s.frame.is_pending()).count()
    }

    /// Waits for every frame in flight.
    pub fn wait_idle(&mut self) -> VkResult<()> {
        for s in &mut self.frames {
            s.frame.wait()?;
        }
        Ok(())
    }

    /// The output size.
    pub fn size(&self) -> (u32, u32) {
        (self.options.width, self.options.height)
    }

    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The camera of the next frames.
    pub fn set_camera(&mut self, camera: Camera) {
        self.camera = camera;
    }

    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// The exposure of the next frames.
    pub fn set_exposure(&mut self, exposure: f32) {
        self.tonemap.exposure = exposure;
        self.options.exposure = exposure;
    }

    /// The active technique's counters of the last finished frame (e.g. splats drawn).
    pub fn technique_stats(&self) -> Vec<(String, f64)> {
        self.technique.as_ref().map(|t| t.stats()).unwrap_or_default()
    }

    /// The active technique's name (`baseline` without one).
    pub fn technique_name(&self) -> &'static str {
        self.technique.as_ref().map(|t| t.name()).unwrap_or("baseline")
    }

    /// Records and submits one frame into `target`, in the next frame slot (waiting for that
    /// slot's previous frame first). The colour target must have the output size. Returns at
    /// once; `finish` waits for the frame and returns its pass timings.
    pub fn render_into(&mut self, target: &FrameTarget) -> VkResult<FrameTicket> {
        let (w, h) = (self.options.width, self.options.height);
        let e = target.color.extent();
        if (e.width, e.height) != (w, h) {
            return Err(VkError::Other(format!(
                "colour target is {}x{}, the renderer renders {w}x{h}",
                e.width, e.height
            )));
        }
        if let Output::Readback(rb) = &target.output {
            if (rb.width, rb.height) != (w, h) {
                return Err(VkError::Other(format!(
                    "readback buffers are {}x{}, the renderer renders {w}x{h}",
                    rb.width, rb.height
                )));
            }
        }
        if let Output::Swapchain { image, capture: Some(buf) } = &target.output {
            let need = image.desc.width as u64 * image.desc.height as u64 * 4;
            if buf.size < need {
                return Err(VkError::Other(format!(
                    "capture buffer of {} bytes for a {}x{} image ({need} bytes)",
                    buf.size, image.desc.width, image.desc.height
                )));
            }
        }
        let index = self.next_slot;
        self.next_slot = (self.next_slot + 1) % self.frames.len();
        self.frames[index].frame.wait()?;
        let uniforms = match &self.technique {
            Some(t) => frame_uniforms(&self.camera, &self.options, &self.lighting, t.as_ref()),
            None => frame_uniforms_baseline(&self.camera, &self.options, &self.lighting),
        };
        self.frames[index].uniforms.write(0, bytemuck::bytes_of(&uniforms))?;
        self.frames[index].write_bounce(&self.bounce, self.bounce_generation)?;
        if target.acquired {
            match &target.output {
                // SWAPCHAIN_WAIT_STAGE (TRANSFER) is ALL_TRANSFER in synchronization2.
                Output::Swapchain { image, .. } => {
                    self.runner.acquired(Resource::from(*image).key(), raw::PipelineStageFlags2::ALL_TRANSFER)
                }
                _ => self
                    .runner
                    .acquired(Resource::from(target.color).key(), raw::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT),
            }
        }
        self.record(index, target)?;
        self.frames[index].frame.submit(&target.sync)?;
        Ok(FrameTicket { slot: index })
    }

    /// The camera and the camera passes' target size.
    fn view(&self) -> technique::View {
        let ss = self.options.supersample;
        technique::View { camera: self.camera, width: self.options.width * ss, height: self.options.height * ss }
    }

    /// The frame function: every pass of one frame, in order.
    fn record(&mut self, index: usize, target: &FrameTarget) -> VkResult<()> {
        let view = self.view();
        let slot = &mut self.frames[index];
        let mut rec = slot.frame.record()?;
        let runner = &mut self.runner;
        let technique = self.technique.as_deref();
        let r = &mut self.reuse;
        r.last = r.enabled && r.valid && technique.is_none_or(|t| t.view_independent());
        if !r.last {
            self.lighting.record(runner, &mut rec, &self.scene)?;
        }
        let shading = ShadingInputs {
            scene: &self.scene,
            uniforms: &slot.uniforms,
            bounce: &slot.bounce,
            shadow_maps: self.lighting.shadow_maps(),
            samplers: &self.samplers,
        };
        if let Some(t) = technique.filter(|_| !r.last) {
            t.record(&mut PassContext { runner, rec: &mut rec, samplers: &self.samplers, view }, &shading)?;
        }
        r.valid = true;
        let t = &self.targets;
        runner.run(&mut rec, &self.surface, &SurfaceIo { shading, technique, hdr: t.camera_hdr(), depth: &t.depth })?;
        if let (Some(r), Some(ss)) = (&self.resolve, &t.hdr_ss) {
            runner.run(&mut rec, r, &ResolveIo { src: ss, dst: &t.hdr, samplers: &self.samplers })?;
        }
        runner.run(
            &mut rec,
            &self.tonemap,
            &TonemapIo { hdr: &t.hdr, target: target.color, samplers: &self.samplers },
        )?;
        if let Output::Swapchain { image, .. } = &target.output {
            runner.run(&mut rec, &BlitPass, &BlitIo { src: target.color, dst: image })?;
        }
        if let Some(o) = target.overlay {
            runner.run_dyn(&mut rec, o)?;
        }
        match &target.output {
            Output::Readback(rb) => {
                runner.run(
                    &mut rec,
                    &ReadbackPass,
                    &ReadbackIo { copies: vec![(target.color, &rb.ldr), (&t.hdr, &rb.hdr)] },
                )?;
                runner.prepare(&mut rec, "readback.host", &host_reads(&[&rb.ldr, &rb.hdr]))?;
            }
            Output::Present => runner.run(&mut rec, &PresentPass, &target.color)?,
            Output::Keep => {}
            Output::Swapchain { image, capture } => {
                if let Some(buf) = capture {
                    runner.run(&mut rec, &ReadbackPass, &ReadbackIo { copies: vec![(image, buf)] })?;
                    runner.prepare(&mut rec, "readback.host", &host_reads(&[buf]))?;
                }
                runner.run(&mut rec, &PresentPass, image)?;
            }
        }
        rec.finish()
    }

    /// Without blocking: whether a submitted frame has finished (then `finish` returns at once).
    pub fn poll(&mut self, ticket: FrameTicket) -> VkResult<bool> {
        self.frames[ticket.slot].frame.poll()
    }

    /// Forgets an image that is about to be destroyed (a recreated swapchain's images).
    pub fn forget(&mut self, image: &Image) {
        self.runner.forget(image);
    }

    /// The lights of the next frames, with their shadow-map and light-view matrices refitted
    /// (e.g. a light the user moves). They must be the scene's lights in number, kind, shadow
    /// casting and shadow-map size; positions, directions, cones, colours and intensities may
    /// change. Frames in flight keep what they were recorded with.
    pub fn set_lights(&mut self, lights: &[Light]) -> VkResult<()> {
        if lights == self.lighting.scene_lights() {
            return Ok(());
        }
        self.lighting.set_lights(lights)?;
        self.reuse.valid = false;
        if let Some(i) = &self.interreflection {
            self.bounce = self.scene.bounce_layout.pack(&i.vertex_irradiance(lights));
            self.bounce_generation += 1;
        }
        if let Some(t) = &mut self.technique {
            t.set_lights(lights);
        }
        Ok(())
    }

    /// The lights of the next frames (the scene's, or as last set).
    pub fn lights(&self) -> &[Light] {
        self.lighting.scene_lights()
    }

    /// Whether `set_subsurface` takes these settings live; otherwise it refuses them and a new
    /// renderer made with them shows them.
    pub fn takes_subsurface_live(&self, settings: &SubsurfaceSettings) -> bool {
        self.technique.as_ref().is_none_or(|t| t.takes_subsurface_live(settings))
    }

    /// New shared subsurface settings (albedo mix, scattering-width and translucency scales)
    /// without recreating the renderer: waits for the frames in flight, rewrites the technique's
    /// per-object parameters and redoes its static work (the stretch maps are blurred with the
    /// scattering widths; the optimised TSD G-buffer bakes albedo^mix).
    pub fn set_subsurface(&mut self, settings: &SubsurfaceSettings) -> VkResult<()> {
        settings.validate().map_err(VkError::Other)?;
        if *settings == self.options.subsurface {
            return Ok(());
        }
        self.wait_idle()?;
        if let Some(t) = &mut self.technique {
            t.set_subsurface(settings)?;
        }
        self.options.subsurface = settings.clone();
        self.reuse.valid = false;
        self.record_once()
    }

    /// Lets frames reuse the previous frame's shadow maps and technique maps while only the
    /// camera (or the exposure, or the output) changes: `set_lights`, `set_subsurface` and
    /// `set_tunable` make the next frame render them again. Only techniques whose passes do not
    /// depend on the camera (`SubsurfaceTechnique::view_independent`) reuse. Off by default:
    /// headless frames, benchmarks and tests run every pass.
    pub fn set_reuse_light_work(&mut self, on: bool) {
        self.reuse.enabled = on;
    }

    /// Whether the last recorded frame reused the previous frame's shadow and technique maps
    /// (its timings then lack those passes).
    pub fn reused_light_work(&self) -> bool {
        self.reuse.last
    }

    /// The active technique's own live settings (e.g. splatting's cluster threshold); empty
    /// when it has none.
    pub fn tunables(&self) -> Vec<Tunable> {
        self.technique.as_ref().map(|t| t.tunables()).unwrap_or_default()
    }

    /// Sets one of `tunables` by name (waits for the frames in flight first).
    pub fn set_tunable(&mut self, name: &str, value: f32) -> VkResult<()> {
        self.wait_idle()?;
        self.reuse.valid = false;
        match &mut self.technique {
            Some(t) => t.set_tunable(name, value),
            None => Err(VkError::Other(format!("the baseline has no setting {name:?}"))),
        }
    }

    /// Waits for a submitted frame; returns its time per pass (GPU timestamps, or host times
    /// with `serialize_passes`), in ms, in execution order.
    pub fn finish(&mut self, ticket: FrameTicket) -> VkResult<Vec<(String, f64)>> {
        let f = &mut self.frames[ticket.slot].frame;
        if self.options.serialize_passes {
            f.wait()?;
            Ok(f.host_timings())
        } else {
            f.timings()
        }
    }

    /// Renders one frame headless and reads it back.
    pub fn render(&mut self) -> VkResult<RenderedImage> {
        let (w, h) = (self.options.width, self.options.height);
        let target = match self.offscreen.take() {
            Some(t) => t,
            None => OffscreenTarget::new(&self.ctx, w, h, "offscreen")?,
        };
        let result = self.render_into(&target.frame_target()).and_then(|ticket| self.finish(ticket));
        let out = result.and_then(|timings| {
            Ok(RenderedImage {
                width: w,
                height: h,
                ldr_rgba8: target.readback.ldr_rgba8()?,
                hdr_rgba32f: target.readback.hdr_rgba32f()?,
                timings,
            })
        });
        self.offscreen = Some(target);
        out
    }

    /// Names of the technique's images that `read_image` reads (e.g. `tsd[0].level2`).
    pub fn debug_image_names(&self) -> Vec<String> {
        self.technique.as_ref().map(|t| t.debug_images().into_iter().map(|(n, _)| n).collect()).unwrap_or_default()
    }

    /// Reads back one of the technique's images (RGBA16F or RGBA32F) as RGBA f32 (for tests and
    /// debugging): (width, height, texels). A geometry-only light-view map (RGBA32UI, packed as
    /// glsl/common/tsm.glsl describes) reads as the map coordinate, object index + 1 and
    /// distance to the light of each texel (its normal left out).
    pub fn read_image(&mut self, name: &str) -> VkResult<(u32, u32, Vec<f32>)> {
        self.wait_idle()?;
        let t = self.technique.as_ref().ok_or_else(|| VkError::Other("the baseline has no technique images".into()))?;
        let images = t.debug_images();
        let img = images.iter().find(|(n, _)| n == name).map(|(_, i)| *i).ok_or_else(|| {
            VkError::Other(format!(
                "no image {name:?}; there are: {}",
                images.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ")
            ))
        })?;
        let (w, h) = (img.desc.width, img.desc.height);
        let texel = match img.desc.format {
            raw::Format::R16G16B16A16_SFLOAT => 8,
            raw::Format::R32G32B32A32_SFLOAT | raw::Format::R32G32B32A32_UINT => 16,
            f => return Err(VkError::Other(format!("cannot read back {name:?} of format {f:?}"))),
        };
        let buf = Buffer::new(
            &self.ctx,
            w as u64 * h as u64 * texel,
            raw::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
            "readback.debug",
        )?;
        let slot = &mut self.frames[0];
        let mut rec = slot.frame.record()?;
        self.runner.run(&mut rec, &ReadbackPass, &ReadbackIo { copies: vec![(img, &buf)] })?;
        self.runner.prepare(&mut rec, "readback.host", &host_reads(&[&buf]))?;
        rec.finish()?;
        slot.frame.submit_and_wait()?;
        let bytes = buf.mapped()?;
        let texels = if texel == 8 {
            bytemuck::cast_slice::<u8, u16>(bytes).iter().map(|h| half::f16::from_bits(*h).to_f32()).collect()
        } else if img.desc.format == raw::Format::R32G32B32A32_UINT {
            let unorm = |v: u32| v as f32 / 65535.0;
            bytemuck::cast_slice::<u8, [u32; 4]>(bytes)
                .iter()
                .flat_map(|g| [unorm(g[0] & 0xffff), unorm(g[0] >> 16), g[1] as f32, f32::from_bits(g[2])])
                .collect()
        } else {
            bytemuck::cast_slice::<u8, f32>(bytes).to_vec()
        };
        self.runner.forget(&buf);
        Ok((w, h, texels))
    }

    /// Reads back one TSD map of the `index`-th TSD object as RGBA f32 (for tests and debugging).
    pub fn read_tsd_map(&mut self, index: usize, kind: TsdMapKind) -> VkResult<(u32, Vec<f32>)> {
        let name = match kind {
            TsdMapKind::Level(l) => format!("tsd[{index}].level{l}"),
            TsdMapKind::StretchLevel(l) => format!("tsd[{index}].stretch{l}"),
            TsdMapKind::Dilated => format!("tsd[{index}].dilated"),
            TsdMapKind::Raw => format!("tsd[{index}].raw"),
        };
        let (w, _, px) = self.read_image(&name)?;
        Ok((w, px))
    }

    pub fn context(&self) -> &Arc<Context> {
        &self.ctx
    }
}

/// The frame uniforms for the camera, options and lights, with the technique's additions.
fn frame_uniforms(
    camera: &Camera,
    options: &RenderOptions,
    lighting: &Lighting,
    technique: &dyn SubsurfaceTechnique,
) -> FrameUniforms {
    let mut u = frame_uniforms_baseline(camera, options, lighting);
    technique.frame_uniforms(&mut u);
    u
}

/// Millimetres per camera-target pixel per millimetre of depth: 2 tan(fov_y / 2) / height.
pub fn pixel_footprint(camera: &Camera, options: &RenderOptions) -> f32 {
    2.0 * (camera.fov_y_deg.to_radians() * 0.5).tan() / (options.height * options.supersample) as f32
}

fn frame_uniforms_baseline(camera: &Camera, options: &RenderOptions, lighting: &Lighting) -> FrameUniforms {
    let aspect = options.width as f32 / options.height as f32;
    // Supersampling scales both axes, so the aspect (and the projection) is the output's.
    let c = camera.position;
    FrameUniforms {
        view_proj: (camera.proj(aspect) * camera.view()).to_cols_array_2d(),
        camera_position: [c.x, c.y, c.z, lighting.count as f32],
        // w: the camera target's pixel size per mm of depth.
        ambient: [options.ambient.x, options.ambient.y, options.ambient.z, pixel_footprint(camera, options)],
        lights: lighting.lights,
    }
}

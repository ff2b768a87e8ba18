//! `lucent render`: load a scene, render one frame headless, write PNG/EXR, report pass times.

use std::time::Instant;

use anyhow::{bail, Context as _, Result};

use super::cli::RenderArgs;
use super::common::{
    check_memory, check_validation, load_scene, open_device, warn_coarse_bounce, warn_framing, warn_uvs,
};
use crate::render::memory::format_bytes;
use crate::render::{output, RenderOptions, RenderedImage, Renderer};
use crate::scene::Scene;
use crate::vk::Context;

/// Renders `scene` once with a fresh renderer; also returns the technique's counters.
pub fn render_scene(
    ctx: &std::sync::Arc<Context>,
    scene: &Scene,
    options: RenderOptions,
) -> Result<(RenderedImage, Vec<(String, f64)>)> {
    let mut renderer = Renderer::new(ctx, scene, options).context("cannot set up the renderer")?;
    let img = renderer.render()?;
    Ok((img, renderer.technique_stats()))
}

/// `-o` is a tone-mapped PNG and `--exr` the linear image: a name that says otherwise is an
/// error before anything renders (the image crate would pick the format from the extension and
/// fail only after the render, with a message about colour types).
fn check_output_names(args: &RenderArgs) -> Result<()> {
    let ext = |p: &std::path::Path| p.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if ext(&args.output).as_deref() != Some("png") {
        bail!(
            "-o {} must name a .png file (the tone-mapped image); for the linear image use --exr FILE.exr",
            args.output.display()
        );
    }
    if let Some(exr) = &args.exr {
        if ext(exr).as_deref() != Some("exr") {
            bail!("--exr {} must name a .exr file (the linear OpenEXR image)", exr.display());
        }
    }
    Ok(())
}

pub fn run(args: &RenderArgs) -> Result<()> {
    let t0 = Instant::now();
    check_output_names(args)?;
    let scene = match &args.mesh {
        Some(mesh) => crate::scene::quick::mesh_scene(mesh, &args.material, args.scale)?,
        None => load_scene(args.scene.as_deref(), args.assets.as_deref(), args.technique)?,
    };
    let mut options = RenderOptions::for_scene(&scene);
    options.width = args.width.unwrap_or(options.width);
    options.height = args.height.unwrap_or(options.height);
    options.exposure = args.exposure;
    options.technique = args.technique;
    options.supersample = args.supersample;
    if !(0.0..=1.0).contains(&args.albedo_mix) {
        bail!("--albedo-mix must be between 0 and 1, got {}", args.albedo_mix);
    }
    options.subsurface.albedo_mix = args.albedo_mix;
    options.tsd.map_resolution = args.map_resolution.fixed();
    options.tsd.reference = args.tsd_reference;
    if !(options.exposure.is_finite() && options.exposure > 0.0) {
        bail!("--exposure must be a positive number, got {}", args.exposure);
    }
    warn_framing(&scene, options.width, options.height);
    warn_uvs(&scene, options.technique);
    warn_coarse_bounce(&scene);
    let ctx = open_device(&args.device)?;
    let log = ctx.validation_log();
    let t_load = t0.elapsed();
    if let Some(t) = args.cluster_threshold {
        if !(t.is_finite() && t >= 0.0) {
            bail!("--cluster-threshold must be a number >= 0, got {t}");
        }
        options.splat.threshold = t;
    }
    if let Some(n) = args.light_view_resolution {
        if !(64..=8192).contains(&n) {
            bail!("--light-view-resolution must be in 64..=8192, got {n}");
        }
        options.tsm.resolution = Some(n);
        options.splat.resolution = Some(n);
    }
    let estimate = check_memory(&ctx, &scene, &options)?;
    let (img, allocated, stats) = {
        let _progress = crate::progress::step(format!(
            "rendering {} ({}x{}, {}, {} of GPU memory)",
            scene.name,
            options.width,
            options.height,
            options.technique.name(),
            format_bytes(estimate.total())
        ));
        let mut renderer = Renderer::new(&ctx, &scene, options).context("cannot set up the renderer")?;
        let img = renderer.render()?;
        (img, ctx.allocation_stats().allocated_bytes, renderer.technique_stats())
    };
    output::write_png(&img, &args.output)?;
    if let Some(exr) = &args.exr {
        output::write_exr(&img, exr)?;
    }
    println!("device: {}", ctx.info.name);
    println!(
        "scene: {} ({} objects, {} lights), {}x{}, technique {:?}",
        scene.name,
        scene.objects.len(),
        scene.lights.len(),
        img.width,
        img.height,
        args.technique
    );
    println!(
        "memory: estimated {} of GPU memory (budget {}), allocated {}",
        format_bytes(estimate.total()),
        format_bytes(ctx.memory_budget().bytes),
        format_bytes(allocated)
    );
    for (name, ms) in &img.timings {
        println!("  gpu {name:<16} {ms:9.3} ms");
    }
    for (name, v) in &stats {
        println!("  {name}: {v}");
    }
    if ctx.info.device_type == crate::vk::raw::PhysicalDeviceType::CPU {
        println!("  (CPU device: its timestamps miss compute passes; `lucent bench --serialize` times every pass)");
    }
    drop(ctx);
    println!(
        "wrote {} (scene + device {:.2} s, total {:.2} s)",
        args.output.display(),
        t_load.as_secs_f64(),
        t0.elapsed().as_secs_f64()
    );
    check_validation(&log)
}

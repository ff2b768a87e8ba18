//! `lucent bench SCENE --splat-sweep T,T,...`: hierarchical splatting against flat splatting at
//! matched error.
//!
//! The reference is flat splatting with denser samples than one light-view map can hold (the
//! nodes of a 2048² map need more than the 128 MiB a storage buffer is sure to bind): the mean
//! of N x N flat renders at the dense size (`--dense-resolution`) whose light-view grids are
//! offset from each other by 1/N texel (`--reference-jitter`), which together sample every
//! surface as one (N x dense)² map would. Each takes that finer grid's spacing floor and texel
//! spread (`SplatSettings::spacing_divisor`), so their mean is flat splatting of its samples.
//! One dense map is not converged: on the skin scene, flat splatting of 1024² samples is 2.2 %
//! in relative RMSE from the 2048² reference (and 3.4 % from texture-space diffusion's
//! reference path, where splat-hier, whose near field shades every pixel, is 1.7 %); as the
//! reference, the dense run's own sampling error counted against splat-hier. Flat splatting is
//! then run at the dense size and with coarser sample sets (the dense size / 2, / 4, / 8), and
//! splat-hier at the dense size with each cluster threshold. For every run: relative RMSE of the
//! linear image against the reference over the covered pixels, splats drawn, and the splat
//! passes' time (median over the timed frames of `splat.draw` + `splat.draw_low` and, for
//! splat-hier, the near field's `splat.near_h` + `splat.near`; time every pass with
//! `--serialize`, since lavapipe's timestamps miss compute work). At matched error means: for each flat run,
//! the cheapest hierarchical run whose error is no larger.

use std::path::Path;

use anyhow::{bail, Context as _, Result};
use serde::Serialize;

use super::bench::{is_splatting_pass, Stats};
use super::cli::BenchArgs;
use super::common::{check_validation, load_scene, open_device};
use super::compare::{mask, metrics, Linear};
use crate::render::{RenderOptions, Renderer, Technique};
use crate::scene::Scene;
use crate::vk::Context;

#[derive(Serialize, Clone, Debug)]
pub struct SweepPoint {
    pub technique: String,
    /// Light-view map size (samples per side).
    pub resolution: u32,
    /// Cluster threshold (splat-hier).
    pub threshold: Option<f32>,
    pub splats: f64,
    pub splat_ms: Stats,
    pub frame_ms: Stats,
    pub rel_rmse: f64,
}

struct Run {
    image: Linear,
    splats: f64,
    splat_ms: Vec<f64>,
    frame_ms: Vec<f64>,
}

/// What one run renders.
#[derive(Clone, Copy)]
struct RunSpec {
    technique: Technique,
    /// Light-view map size.
    resolution: u32,
    threshold: f32,
    /// Of the light-view grid, in texels.
    jitter: [f32; 2],
    /// `SplatSettings::spacing_divisor`: N for one of the reference's N x N renders.
    divisor: u32,
}

impl RunSpec {
    fn new(technique: Technique, resolution: u32, threshold: f32) -> Self {
        RunSpec { technique, resolution, threshold, jitter: [0.0; 2], divisor: 1 }
    }
}

/// Renders `spec`: with `timed`, the bench's warm-up and timed frames, else one frame (the
/// reference, whose time is not reported).
fn render_run(
    ctx: &std::sync::Arc<Context>,
    scene: &Scene,
    args: &BenchArgs,
    spec: RunSpec,
    timed: bool,
) -> Result<Run> {
    let RunSpec { technique, resolution, threshold, jitter, divisor } = spec;
    let mut o = RenderOptions::for_scene(scene);
    o.width = args.width.unwrap_or(o.width);
    o.height = args.height.unwrap_or(o.height);
    o.technique = technique;
    o.splat.resolution = Some(resolution);
    o.splat.threshold = threshold;
    o.splat.light_view_jitter = jitter;
    o.splat.spacing_divisor = divisor as f32;
    let mut r = Renderer::new(ctx, scene, o).with_context(|| format!("cannot set up {technique:?}"))?;
    let (warmup, frames) = if timed { (args.warmup, args.frames.max(1)) } else { (0, 1) };
    for _ in 0..warmup {
        r.render()?;
    }
    let (mut splat_ms, mut frame_ms) = (Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..frames {
        let img = r.render()?;
        splat_ms.push(img.timings.iter().filter(|(n, _)| is_splatting_pass(n)).map(|(_, ms)| ms).sum());
        frame_ms.push(img.timings.iter().map(|(_, ms)| ms).sum());
        last = Some(img);
    }
    let img = last.expect("at least one frame");
    let splats = r.technique_stats().iter().find(|(n, _)| n == "splats").map(|(_, v)| *v).unwrap_or(0.0);
    Ok(Run {
        image: Linear { width: img.width, height: img.height, rgba: img.hdr_rgba32f },
        splats,
        splat_ms,
        frame_ms,
    })
}

/// The chart: relative RMSE against splat-pass time, one line per technique.
fn plot(points: &[SweepPoint], path: &Path, title: &str) -> Result<()> {
    use super::profile_cmd::{plot_err, register_font};
    use plotters::prelude::*;
    register_font()?;
    let (w, h) = (900u32, 600u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let max_t = points.iter().map(|p| p.splat_ms.median_ms).fold(1.0, f64::max) * 1.1;
        let max_e = points.iter().map(|p| p.rel_rmse).fold(1e-3, f64::max) * 1.15;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.0..max_t, 0.0..max_e)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .x_desc("splat passes, ms (median)")
            .y_desc("relative RMSE vs the supersampled flat reference")
            .draw()
            .map_err(plot_err)?;
        for (name, color) in [("splat", RED), ("splat-hier", BLUE)] {
            let mut pts: Vec<(f64, f64, String)> = points
                .iter()
                .filter(|p| p.technique == name)
                .map(|p| {
                    let label = match p.threshold {
                        Some(t) => format!("t={t}"),
                        None => format!("{}²", p.resolution),
                    };
                    (p.splat_ms.median_ms, p.rel_rmse, label)
                })
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), color.stroke_width(2)))
                .map_err(plot_err)?
                .label(name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
            chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, color.filled()))).map_err(plot_err)?;
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Text::new(p.2.clone(), (p.0, p.1), ("sans-serif", 14).into_font().color(&color))),
                )
                .map_err(plot_err)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    image::save_buffer(path, &buf, w, h, image::ExtendedColorType::Rgb8)
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

pub fn run(args: &BenchArgs) -> Result<()> {
    if args.splat_sweep.iter().any(|t| !(t.is_finite() && *t >= 0.0)) {
        bail!("--splat-sweep takes cluster thresholds >= 0");
    }
    let dense = args.dense_resolution;
    if !(64..=8192).contains(&dense) || !dense.is_power_of_two() {
        bail!("--dense-resolution must be a power of two in 64..=8192, got {dense}");
    }
    let scene = load_scene(args.scene.as_deref(), args.assets.as_deref(), Technique::Splat)?;
    let ctx = open_device(&args.device)?;
    let log = ctx.validation_log();
    let n = args.reference_jitter;
    println!(
        "reference: flat splatting, {}² light-view samples ({n} x {n} renders of {dense}² offset by 1/{n} texel)",
        n * dense
    );
    let mut reference: Option<Linear> = None;
    for j in 0..n * n {
        let offset = |i: u32| (i as f32 + 0.5) / n as f32 - 0.5;
        let spec = RunSpec {
            jitter: [offset(j % n), offset(j / n)],
            divisor: n,
            ..RunSpec::new(Technique::Splat, dense, 0.0)
        };
        let run = render_run(&ctx, &scene, args, spec, false)?;
        match &mut reference {
            None => reference = Some(run.image),
            Some(acc) => acc.rgba.iter_mut().zip(&run.image.rgba).for_each(|(a, b)| *a += b),
        }
    }
    let mut reference = reference.expect("at least one reference render");
    // The mean; alpha (coverage) is the same in every render, so it stays a mask.
    reference.rgba.iter_mut().for_each(|v| *v /= (n * n) as f32);
    let m = mask(&reference);
    let mut points = Vec::new();
    let mut push = |technique: &str, resolution: u32, threshold: Option<f32>, run: &Run| {
        let e = metrics(&run.image, &reference, None, &m);
        let p = SweepPoint {
            technique: technique.into(),
            resolution,
            threshold,
            splats: run.splats,
            splat_ms: Stats::of(&run.splat_ms),
            frame_ms: Stats::of(&run.frame_ms),
            rel_rmse: e.rel_rmse,
        };
        println!(
            "  {:<10} {:>5}² {:>8} splats {:>10.0}  splat passes {:>9.2} ms  frame {:>9.2} ms  rel. RMSE {:.4}",
            p.technique,
            p.resolution,
            threshold.map(|t| format!("t={t}")).unwrap_or_default(),
            p.splats,
            p.splat_ms.median_ms,
            p.frame_ms.median_ms,
            p.rel_rmse
        );
        points.push(p);
    };
    for div in [1, 2, 4, 8] {
        if dense / div >= 64 {
            let r = render_run(&ctx, &scene, args, RunSpec::new(Technique::Splat, dense / div, 0.0), true)?;
            push("splat", dense / div, None, &r);
        }
    }
    for &t in &args.splat_sweep {
        let r = render_run(&ctx, &scene, args, RunSpec::new(Technique::SplatHier, dense, t), true)?;
        push("splat-hier", dense, Some(t), &r);
    }
    println!("\nat matched error (the cheapest splat-hier run with no larger error than each flat run):");
    let flat: Vec<&SweepPoint> = points.iter().filter(|p| p.technique == "splat").collect();
    for f in flat {
        let best = points
            .iter()
            .filter(|p| p.technique == "splat-hier" && p.rel_rmse <= f.rel_rmse)
            .min_by(|a, b| a.splat_ms.median_ms.total_cmp(&b.splat_ms.median_ms));
        match best {
            Some(h) => println!(
                "  flat {}² (error {:.4}): splat-hier t={} (error {:.4}) draws {:.1}x fewer splats in {:.1}x less splat time",
                f.resolution,
                f.rel_rmse,
                h.threshold.unwrap_or(0.0),
                h.rel_rmse,
                f.splats / h.splats.max(1.0),
                f.splat_ms.median_ms / h.splat_ms.median_ms.max(1e-6)
            ),
            None => println!("  flat {}² (error {:.4}): no splat-hier run is as accurate", f.resolution, f.rel_rmse),
        }
    }
    if let Some(path) = &args.sweep_plot {
        plot(&points, path, &format!("{}: error against splat time", scene.name))
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&points)? + "\n")
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    drop(ctx);
    check_validation(&log)
}

//! `lucent bench`: time every pass over many frames, per technique, and report statistics.
//!
//! One renderer per technique; `warmup` untimed frames first (llvmpipe JIT-compiles a shader
//! variant at its first draw: 55-125 ms cold, measured on Mesa 22.3.6), then `frames` timed frames. Per pass: median,
//! min and max GPU time (timestamps). The TSD copy pass (`tsd.copy[o]`, always on here) is the
//! bandwidth reference: each blur pass is reported as a multiple of it. It is left out of the
//! frame total, which is the technique's.

use std::io::IsTerminal as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context as _, Result};
use clap::ValueEnum as _;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;

use super::cli::BenchArgs;
pub use super::common::group_of;
use super::common::{
    check_memory, check_validation, load_scene, open_device, warn_coarse_bounce, warn_framing, warn_uvs,
};
use crate::render::memory::format_bytes;
use crate::render::{RenderOptions, Renderer, Technique};
use crate::scene::Scene;

/// Median, min and max of a set of samples, ms.
#[derive(Serialize, Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    pub median_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
}

impl Stats {
    /// Panics on an empty slice (callers time at least one frame).
    pub fn of(samples: &[f64]) -> Stats {
        assert!(!samples.is_empty(), "statistics of no samples");
        let mut s = samples.to_vec();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n % 2 == 1 { s[n / 2] } else { 0.5 * (s[n / 2 - 1] + s[n / 2]) };
        Stats { median_ms: median, min_ms: s[0], max_ms: s[n - 1] }
    }
}

#[derive(Serialize, Debug)]
pub struct PassStats {
    pub name: String,
    #[serde(flatten)]
    pub stats: Stats,
    /// Per timed frame, in order.
    pub samples_ms: Vec<f64>,
}

/// Passes sharing a prefix `name[o]` followed by `.`, e.g. every `tsd.blur[0].L.u|v`.
#[derive(Serialize, Debug)]
pub struct GroupStats {
    pub name: String,
    pub passes: usize,
    /// Statistics of the per-frame sum over the group's passes.
    #[serde(flatten)]
    pub stats: Stats,
}

#[derive(Serialize, Debug)]
pub struct BlurRatio {
    pub name: String,
    pub median_ms: f64,
    /// This blur pass's median over the copy pass's median.
    pub ratio_to_copy: f64,
}

/// The blur chain of one TSD object against its copy pass.
#[derive(Serialize, Debug)]
pub struct TsdObjectStats {
    /// Index of the object in the scene (as in the pass names).
    pub object: usize,
    pub name: String,
    pub map_resolution: u32,
    pub copy_median_ms: f64,
    pub blurs: Vec<BlurRatio>,
    /// Per-frame sum of the chain's passes.
    pub chain_total: Stats,
    /// Chain total median over frame total median.
    pub chain_share_of_frame: f64,
}

#[derive(Serialize, Debug)]
pub struct TechniqueRun {
    pub technique: String,
    pub passes: Vec<PassStats>,
    pub groups: Vec<GroupStats>,
    /// Per-frame sum of all passes' GPU time.
    pub frame_gpu: Stats,
    /// Host wall-clock time of `Renderer::render` (submit, wait, readback, conversion).
    pub frame_wall: Stats,
    /// frame_gpu median over frame_wall median. Far below 1 means the timestamps miss work
    /// (lavapipe: compute dispatches read near zero), so per-pass times are not to be trusted.
    pub gpu_coverage_of_wall: f64,
    pub tsd_objects: Vec<TsdObjectStats>,
    /// The technique's counters of the last frame (e.g. splats drawn).
    pub counters: Vec<(String, f64)>,
    /// GPU memory estimated before the renderer was made (`render::memory`), bytes.
    pub memory_estimated_bytes: u64,
    /// What the allocator held with the renderer alive, bytes.
    pub memory_allocated_bytes: u64,
}

#[derive(Serialize, Debug)]
pub struct BenchReport {
    /// "gpu-timestamps", or "host-serialized" (--serialize: each pass submitted and waited for
    /// alone, timed by the host's wall clock).
    pub timing: String,
    pub lucent_version: String,
    pub device: String,
    pub scene: String,
    pub width: u32,
    pub height: u32,
    /// `null`: each object's own resolution.
    pub map_resolution: Option<u32>,
    pub warmup: u32,
    pub frames: u32,
    pub runs: Vec<TechniqueRun>,
}

/// Below this share of the wall-clock frame, the table warns that the timestamps miss work.
const LOW_COVERAGE: f64 = 0.7;

fn technique_name(t: Technique) -> String {
    t.to_possible_value().map(|v| v.get_name().to_string()).unwrap_or_else(|| format!("{t:?}"))
}

/// `tsd.copy[3]` -> `Some(3)`.
fn copy_object(name: &str) -> Option<usize> {
    name.strip_prefix("tsd.copy[")?.strip_suffix(']')?.parse().ok()
}

/// Statistics of one technique from per-frame timings (each frame: passes in execution order).
pub fn analyse(
    technique: &str,
    frames: &[Vec<(String, f64)>],
    wall_ms: &[f64],
    scene: &Scene,
    map_resolution: Option<u32>,
) -> Result<TechniqueRun> {
    let Some(first) = frames.first() else { bail!("no timed frames") };
    let names: Vec<&str> = first.iter().map(|(n, _)| n.as_str()).collect();
    for (i, f) in frames.iter().enumerate() {
        if f.len() != names.len() || f.iter().zip(&names).any(|((a, _), b)| a != b) {
            bail!("technique {technique}: frame {i} ran different passes than frame 0");
        }
    }
    let column = |j: usize| frames.iter().map(|f| f[j].1).collect::<Vec<f64>>();
    let passes: Vec<PassStats> = (0..names.len())
        .map(|j| {
            let samples_ms = column(j);
            PassStats { name: names[j].to_string(), stats: Stats::of(&samples_ms), samples_ms }
        })
        .collect();
    // Per-frame sums over the members of a set of passes.
    let sum_of = |member: &dyn Fn(&str) -> bool| -> Vec<f64> {
        frames.iter().map(|f| f.iter().filter(|(n, _)| member(n)).map(|(_, ms)| ms).sum()).collect()
    };
    let mut groups = Vec::new();
    for name in &names {
        if let Some(g) = group_of(name) {
            if !groups.iter().any(|x: &GroupStats| x.name == g) {
                let count = names.iter().filter(|n| group_of(n) == Some(g)).count();
                groups.push(GroupStats {
                    name: g.to_string(),
                    passes: count,
                    stats: Stats::of(&sum_of(&|n| group_of(n) == Some(g))),
                });
            }
        }
    }
    // The copy reference is the bench's own yardstick, not part of the technique's frame.
    let frame_gpu = Stats::of(&sum_of(&|n| !n.starts_with("tsd.copy[")));
    let mut tsd_objects = Vec::new();
    for p in &passes {
        let Some(o) = copy_object(&p.name) else { continue };
        let chain = format!("tsd.blur[{o}]");
        let blurs: Vec<BlurRatio> = passes
            .iter()
            .filter(|b| group_of(&b.name) == Some(chain.as_str()))
            .map(|b| BlurRatio {
                name: b.name.clone(),
                median_ms: b.stats.median_ms,
                ratio_to_copy: b.stats.median_ms / p.stats.median_ms,
            })
            .collect();
        let chain_total = Stats::of(&sum_of(&|n| group_of(n) == Some(chain.as_str())));
        let object = scene.objects.get(o);
        tsd_objects.push(TsdObjectStats {
            object: o,
            name: object.map(|x| x.name.clone()).unwrap_or_default(),
            map_resolution: map_resolution.or(object.map(|x| x.map_resolution)).unwrap_or(0),
            copy_median_ms: p.stats.median_ms,
            blurs,
            chain_total,
            chain_share_of_frame: chain_total.median_ms / frame_gpu.median_ms,
        });
    }
    let frame_wall = Stats::of(wall_ms);
    let gpu_coverage_of_wall = frame_gpu.median_ms / frame_wall.median_ms;
    Ok(TechniqueRun {
        technique: technique.to_string(),
        passes,
        groups,
        frame_gpu,
        frame_wall,
        gpu_coverage_of_wall,
        tsd_objects,
        counters: Vec::new(),
        memory_estimated_bytes: 0,
        memory_allocated_bytes: 0,
    })
}

/// The human-readable report.
pub fn format_table(r: &BenchReport, scene: &Scene) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let maps = r.map_resolution.map(|m| format!("{m}² TSD maps")).unwrap_or_else(|| "scene's TSD map sizes".into());
    let _ = writeln!(s, "device: {}", r.device);
    let _ = writeln!(
        s,
        "scene: {}, {} objects, {} lights, {}x{}, {maps}",
        r.scene,
        scene.objects.len(),
        scene.lights.len(),
        r.width,
        r.height
    );
    let how =
        if r.timing == "host-serialized" { "each pass submitted alone, host wall clock" } else { "GPU timestamps" };
    let _ = writeln!(s, "{} warm-up + {} timed frames per technique; {how}, ms", r.warmup, r.frames);
    let row = |s: &mut String, label: &str, st: &Stats| {
        let _ = writeln!(s, "  {label:<34} {:>9.3} {:>9.3} {:>9.3}", st.median_ms, st.min_ms, st.max_ms);
    };
    for run in &r.runs {
        let _ = writeln!(s, "\ntechnique {}", run.technique);
        let _ = writeln!(s, "  {:<34} {:>9} {:>9} {:>9}", "pass", "median", "min", "max");
        for (i, p) in run.passes.iter().enumerate() {
            row(&mut s, &p.name, &p.stats);
            // After a group's last member, its summary line.
            if let Some(g) = group_of(&p.name) {
                if run.passes.get(i + 1).and_then(|n| group_of(&n.name)) != Some(g) {
                    if let Some(gs) = run.groups.iter().find(|x| x.name == g) {
                        row(&mut s, &format!("= {g} total ({} passes)", gs.passes), &gs.stats);
                    }
                }
            }
        }
        let splat: Vec<&PassStats> = run.passes.iter().filter(|p| is_splatting_pass(&p.name)).collect();
        if !splat.is_empty() {
            let med: f64 = splat.iter().map(|p| p.stats.median_ms).sum();
            let _ = writeln!(s, "  {:<34} {med:>9.3}   (sum of the medians)", "splatting (splat.draw*, splat.near*)");
        }
        if run.memory_estimated_bytes > 0 {
            let _ = writeln!(
                s,
                "  GPU memory: estimated {}, allocated {}",
                format_bytes(run.memory_estimated_bytes),
                format_bytes(run.memory_allocated_bytes)
            );
        }
        row(&mut s, "frame total (sum of passes)", &run.frame_gpu);
        if !run.tsd_objects.is_empty() {
            let _ = writeln!(s, "    (less the copy reference tsd.copy[o], which only the bench runs)");
        }
        row(&mut s, "frame wall-clock (host)", &run.frame_wall);
        if run.gpu_coverage_of_wall < LOW_COVERAGE && r.timing != "host-serialized" {
            let _ = writeln!(
                s,
                "  warning: the passes' GPU times sum to only {:.0} % of the wall-clock frame: the timestamps miss\n  \
                 work (on lavapipe compute passes read near zero), so per-pass times and blur/copy ratios are unreliable",
                100.0 * run.gpu_coverage_of_wall
            );
        }
        for (name, v) in &run.counters {
            let _ = writeln!(s, "  {name}: {v}");
        }
        for o in &run.tsd_objects {
            let _ = writeln!(
                s,
                "  tsd object {} ({}, {}² map): copy reference tsd.copy[{}] {:.3} ms",
                o.object, o.name, o.map_resolution, o.object, o.copy_median_ms
            );
            let _ = writeln!(s, "    {:<32} {:>9} {:>11}", "blur pass", "median", "blur/copy");
            for b in &o.blurs {
                let _ = writeln!(s, "    {:<32} {:>9.3} {:>10.2}x", b.name, b.median_ms, b.ratio_to_copy);
            }
            let _ = writeln!(
                s,
                "    blur chain total ({} passes)      {:>9.3} ms = {:.1} % of the frame's pass time",
                o.blurs.len(),
                o.chain_total.median_ms,
                100.0 * o.chain_share_of_frame
            );
        }
    }
    if r.runs.len() > 1 {
        let _ = writeln!(s, "\nsummary (medians, ms)");
        let _ = writeln!(s, "  {:<12} {:>10} {:>12}", "technique", "frame GPU", "wall-clock");
        for run in &r.runs {
            let _ = writeln!(
                s,
                "  {:<12} {:>10.3} {:>12.3}",
                run.technique, run.frame_gpu.median_ms, run.frame_wall.median_ms
            );
        }
    }
    s
}

fn progress_bar(len: u64) -> ProgressBar {
    if !std::io::stdout().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stdout());
    if let Ok(style) = ProgressStyle::with_template("bench {msg:<18} {bar:30} {pos}/{len} frames") {
        b.set_style(style);
    }
    b
}

fn write_json(report: &BenchReport, path: &Path) -> Result<()> {
    let text = serde_json::to_string_pretty(report)?;
    std::fs::write(path, text + "\n").with_context(|| format!("cannot write JSON {}", path.display()))
}

pub fn run(args: &BenchArgs) -> Result<()> {
    if !args.splat_sweep.is_empty() {
        return super::splat_sweep::run(args);
    }
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let mut techniques: Vec<Technique> = Vec::new();
    for t in if args.technique.is_empty() { Technique::value_variants().to_vec() } else { args.technique.clone() } {
        if !techniques.contains(&t) {
            techniques.push(t);
        }
    }
    // Load once, with UVs required if any technique needs them.
    let strictest = techniques.iter().copied().find(|t| t.needs_uvs()).unwrap_or(techniques[0]);
    let scene = load_scene(args.scene.as_deref(), args.assets.as_deref(), strictest)?;
    warn_framing(&scene, args.width.unwrap_or(scene.width), args.height.unwrap_or(scene.height));
    warn_uvs(&scene, strictest);
    warn_coarse_bounce(&scene);
    let ctx = open_device(&args.device)?;
    let log = ctx.validation_log();

    let per_technique = u64::from(args.warmup) + u64::from(args.frames);
    let bar = progress_bar(per_technique * techniques.len() as u64);
    let mut runs = Vec::new();
    let (mut width, mut height) = (0, 0);
    for &t in &techniques {
        let name = technique_name(t);
        bar.set_message(name.clone());
        let mut options = RenderOptions::for_scene(&scene);
        options.width = args.width.unwrap_or(options.width);
        options.height = args.height.unwrap_or(options.height);
        options.technique = t;
        options.tsd.map_resolution = args.map_resolution.fixed();
        options.tsd.reference = args.tsd_reference;
        options.tsd.reference_copy = true;
        options.serialize_passes = args.serialize;
        if let Some(t) = args.cluster_threshold {
            options.splat.threshold = t;
        }
        (width, height) = (options.width, options.height);
        let estimate = check_memory(&ctx, &scene, &options)?;
        let mut renderer = Renderer::new(&ctx, &scene, options)
            .with_context(|| format!("cannot set up the renderer for technique {name}"))?;
        for _ in 0..args.warmup {
            renderer.render()?;
            bar.inc(1);
        }
        let mut frames = Vec::with_capacity(args.frames as usize);
        let mut wall = Vec::with_capacity(args.frames as usize);
        for _ in 0..args.frames {
            let t0 = Instant::now();
            let img = renderer.render()?;
            wall.push(t0.elapsed().as_secs_f64() * 1e3);
            frames.push(img.timings);
            bar.inc(1);
        }
        let counters = renderer.technique_stats();
        let allocated = ctx.allocation_stats().allocated_bytes;
        drop(renderer);
        let mut run = analyse(&name, &frames, &wall, &scene, args.map_resolution.fixed())?;
        (run.memory_estimated_bytes, run.memory_allocated_bytes) = (estimate.total(), allocated);
        run.counters = counters;
        runs.push(run);
    }
    bar.finish_and_clear();

    let report = BenchReport {
        timing: if args.serialize { "host-serialized".into() } else { "gpu-timestamps".into() },
        lucent_version: env!("CARGO_PKG_VERSION").into(),
        device: ctx.info.name.clone(),
        scene: args
            .scene
            .as_ref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| format!("{} (built-in)", scene.name)),
        width,
        height,
        map_resolution: args.map_resolution.fixed(),
        warmup: args.warmup,
        frames: args.frames,
        runs,
    };
    print!("{}", format_table(&report, &scene));
    if let Some(path) = &args.json {
        write_json(&report, path)?;
        println!("wrote {}", path.display());
    }
    drop(ctx);
    check_validation(&log)
}

/// The passes that a splat technique's splatting time sums: the splat draws and, for
/// hierarchical splatting, the near field's gathers, which take the narrow Gaussians' part.
pub fn is_splatting_pass(name: &str) -> bool {
    name.starts_with("splat.draw") || name.starts_with("splat.near")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_min_max() {
        assert_eq!(Stats::of(&[3.0, 1.0, 2.0]), Stats { median_ms: 2.0, min_ms: 1.0, max_ms: 3.0 });
        assert_eq!(Stats::of(&[4.0, 1.0, 2.0, 10.0]).median_ms, 3.0);
        assert_eq!(Stats::of(&[5.0]), Stats { median_ms: 5.0, min_ms: 5.0, max_ms: 5.0 });
    }

    #[test]
    fn groups_and_copy_names() {
        assert_eq!(group_of("tsd.blur[0].3.u"), Some("tsd.blur[0]"));
        assert_eq!(group_of("tsd.blur[12].0.v"), Some("tsd.blur[12]"));
        assert_eq!(group_of("tsd.copy[0]"), None);
        assert_eq!(group_of("shadow[1]"), None);
        assert_eq!(group_of("surface"), None);
        assert_eq!(copy_object("tsd.copy[2]"), Some(2));
        assert_eq!(copy_object("tsd.dilate[2]"), None);
    }

    #[test]
    fn analyse_computes_chain_ratios_and_share() {
        let scene = Scene::default_scene();
        let frame = |k: f64| -> Vec<(String, f64)> {
            [
                ("shadow[0]", 1.0),
                ("tsd.copy[0]", 2.0),
                ("tsd.blur[0].0.u", 4.0),
                ("tsd.blur[0].0.v", 6.0),
                ("surface", 7.0),
            ]
            .iter()
            .map(|(n, ms)| (n.to_string(), ms * k))
            .collect()
        };
        let frames = vec![frame(1.0), frame(2.0), frame(1.5)];
        let r = analyse("tsd", &frames, &[10.0, 30.0, 20.0], &scene, Some(256)).unwrap();
        assert_eq!(r.frame_gpu.median_ms, 27.0, "the copy reference is not part of the frame");
        assert_eq!(r.frame_wall.median_ms, 20.0);
        assert_eq!(r.groups.len(), 1);
        assert_eq!(
            (r.groups[0].name.as_str(), r.groups[0].passes, r.groups[0].stats.median_ms),
            ("tsd.blur[0]", 2, 15.0)
        );
        let o = &r.tsd_objects[0];
        assert_eq!((o.object, o.name.as_str(), o.map_resolution), (0, "sphere", 256));
        assert_eq!(o.blurs.iter().map(|b| b.ratio_to_copy).collect::<Vec<_>>(), vec![2.0, 3.0]);
        assert!((o.chain_share_of_frame - 15.0 / 27.0).abs() < 1e-12);
        assert!((r.gpu_coverage_of_wall - 27.0 / 20.0).abs() < 1e-12);
        let mut odd = frames.clone();
        odd[1].pop();
        assert!(analyse("tsd", &odd, &[1.0; 3], &scene, None).is_err());
    }
}

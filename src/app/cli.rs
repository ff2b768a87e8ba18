//! Command-line interface: the argument types of every command (and nothing else, so that the
//! command modules depend on this one and never on each other).

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
use glam::Vec3;

use crate::profiles::material::DEFAULT_ETA;
use crate::profiles::Material;
use crate::render::Technique;

#[derive(Parser, Debug)]
#[command(name = "lucent", version, about = "Real-time renderer for translucent materials (Vulkan)")]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Render a scene (or the built-in default scene) headless to PNG and optionally EXR.
    Render(RenderArgs),
    /// Tabulate (and optionally plot) a diffusion profile R(r).
    Profile(ProfileArgs),
    /// Fit a sum of Gaussians to a profile and write a fit file.
    Fit(FitArgs),
    /// Time every pass over many frames per technique (median/min/max GPU ms, optional JSON).
    Bench(BenchArgs),
    /// Write the scene for Mitsuba 3 (XML + PLY meshes), to path-trace a reference with
    /// tools/reference.py.
    ExportMitsuba(ExportArgs),
    /// Render every technique and compare it with a path-traced reference (EXR with alpha):
    /// relative RMSE, bias, FLIP, time; writes report/index.md and side-by-side images.
    Compare(CompareArgs),
    /// Open a window on a scene: move the camera and the light, switch techniques and scenes,
    /// tune the scattering, read each pass's GPU time.
    #[cfg(feature = "window")]
    Demo(DemoArgs),
}

/// Options shared by everything that opens a Vulkan device.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct DeviceArgs {
    /// Use the Vulkan device whose name contains NAME (default: a discrete GPU, else lavapipe).
    #[arg(long, value_name = "NAME")]
    pub device: Option<String>,
    /// Enable the Khronos validation layer; validation warnings or errors make the command fail.
    #[arg(long)]
    pub validation: bool,
}

#[derive(clap::Args, Debug)]
pub struct RenderArgs {
    /// Scene file (TOML, millimetres). Without it, the built-in default scene is rendered.
    pub scene: Option<PathBuf>,
    /// Render one OBJ file instead of a scene (units taken as mm): the camera frames it, a key
    /// and a rim light light it, in the `--material` preset.
    #[arg(long, value_name = "OBJ", conflicts_with = "scene")]
    pub mesh: Option<PathBuf>,
    /// Jensen 2001 material for `--mesh` (marble, skin1, skin2, ketchup, apple, potato, cream,
    /// skimmilk, wholemilk, chicken1), with Gaussians fitted at load time.
    #[arg(long, value_name = "PRESET", default_value = "marble", requires = "mesh")]
    pub material: String,
    /// Millimetres per unit of the `--mesh` file (scattering is physical: a 2-unit bunny is 2 mm
    /// unless scaled, e.g. --scale 50 for a 100 mm bunny).
    #[arg(long, value_name = "MM", default_value_t = 1.0, requires = "mesh", allow_negative_numbers = true)]
    pub scale: f32,
    /// Output PNG (tone-mapped sRGB).
    #[arg(short, long, default_value = "lucent.png")]
    pub output: PathBuf,
    /// Also write the linear HDR image as OpenEXR.
    #[arg(long, value_name = "FILE")]
    pub exr: Option<PathBuf>,
    /// Output width in pixels (default: the scene's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Output height in pixels (default: the scene's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Exposure multiplier applied before tone mapping.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Pre-scatter albedo mix for texture-space diffusion: the irradiance map takes albedo^mix,
    /// the final pass albedo^(1 - mix) (0: all after scattering, 1: all before).
    #[arg(long, value_name = "MIX", default_value_t = 0.5)]
    pub albedo_mix: f32,
    /// Rendering technique.
    #[arg(long, value_enum, default_value_t = Technique::Tsd)]
    pub technique: Technique,
    /// Supersampling factor per axis (1 to 8): the camera passes render N x N samples per pixel,
    /// box-filtered (anti-aliasing, as a path tracer's box pixel filter).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub supersample: u32,
    /// Cluster threshold of --technique splat-hier (default: the scene's `cluster_threshold`,
    /// else 1): larger is faster and coarser, 0 splats every sample.
    #[arg(long, value_name = "T")]
    pub cluster_threshold: Option<f32>,
    /// Light-view (translucent shadow) map size for tsd+tsm, tsm and the splat techniques
    /// (default: each light's shadow-map size, at most 2048, and 512 for splatting).
    #[arg(long, value_name = "N")]
    pub light_view_resolution: Option<u32>,
    /// Texture-space map resolution: `auto` (the optimised path chooses it per frame from the
    /// object's size on screen, at most the object's `map_resolution`) or a fixed N.
    #[arg(long, value_name = "auto|N", default_value = "auto", value_parser = parse_map_resolution)]
    pub map_resolution: MapResolution,
    /// Texture-space diffusion's unoptimised path: every texel lit and blurred at full
    /// resolution, the levels summed per pixel (the optimised path is compared with it).
    #[arg(long)]
    pub tsd_reference: bool,
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// `--map-resolution auto|N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MapResolution {
    Auto,
    Fixed(u32),
}

impl MapResolution {
    /// The fixed size, `None` for `auto`.
    pub fn fixed(self) -> Option<u32> {
        match self {
            MapResolution::Auto => None,
            MapResolution::Fixed(n) => Some(n),
        }
    }
}

fn parse_map_resolution(s: &str) -> Result<MapResolution, String> {
    if s.eq_ignore_ascii_case("auto") {
        return Ok(MapResolution::Auto);
    }
    match s.parse::<u32>() {
        Ok(n) if (16..=8192).contains(&n) => Ok(MapResolution::Fixed(n)),
        Ok(n) => Err(format!("{n} is outside 16..=8192")),
        Err(_) => Err(format!("expected `auto` or a size in texels, got {s:?}")),
    }
}

#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Scene file (TOML, millimetres). Without it, the built-in default scene is timed.
    pub scene: Option<PathBuf>,
    /// Technique(s) to time; repeat or comma-separate to compare (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub technique: Vec<Technique>,
    /// Output width in pixels (default: the scene's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Output height in pixels (default: the scene's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Texture-space map resolution: `auto` (per frame from the object's size on screen, at
    /// most the object's own; the reference path uses the object's) or a fixed N.
    #[arg(long, value_name = "auto|N", default_value = "auto", value_parser = parse_map_resolution)]
    pub map_resolution: MapResolution,
    /// Time texture-space diffusion's unoptimised path (every texel lit and blurred at full
    /// resolution, the levels summed per pixel).
    #[arg(long)]
    pub tsd_reference: bool,
    /// Untimed frames per technique before timing (shader JIT on lavapipe).
    #[arg(long, default_value_t = 3)]
    pub warmup: u32,
    /// Timed frames per technique.
    #[arg(long, default_value_t = 10)]
    pub frames: u32,
    /// Also write the statistics as JSON, for comparing runs.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    /// Submit and wait around every pass and time it on the host (wall clock) instead of with
    /// GPU timestamps. Use on lavapipe, whose timestamps miss compute dispatches.
    #[arg(long)]
    pub serialize: bool,
    /// Cluster threshold for splat-hier (default: the scene's, else 1).
    #[arg(long, value_name = "T")]
    pub cluster_threshold: Option<f32>,
    /// Instead of timing techniques: sweep splat-hier over these cluster thresholds and flat
    /// splatting over the dense and coarser sample sets, each against a supersampled flat
    /// reference (`--reference-jitter`; error, splats, splat-pass time), and compare the two at
    /// matched error.
    #[arg(long, value_name = "T,T,...", value_delimiter = ',')]
    pub splat_sweep: Vec<f32>,
    /// Light-view map size of the sweep's dense flat run (and of splat-hier).
    #[arg(long, value_name = "N", default_value_t = 1024)]
    pub dense_resolution: u32,
    /// The sweep's reference: the mean of N x N flat renders at the dense size whose light-view
    /// grids are offset by 1/N texel from each other, as flat splatting of (N x dense)² samples
    /// (1: the dense flat run itself).
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    pub reference_jitter: u32,
    /// Chart of the sweep (PNG): relative RMSE against splat-pass time.
    #[arg(long, value_name = "PNG")]
    pub sweep_plot: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// `lucent demo`: the interactive window.
#[derive(clap::Args, Debug, Clone)]
pub struct DemoArgs {
    /// Scene file (TOML, millimetres) to start with; without it, the built-in default scene. The
    /// scene switcher also offers the example skin and marble scenes.
    pub scene: Option<PathBuf>,
    /// Technique to start with (number keys or the panel switch).
    #[arg(long, value_enum, default_value_t = Technique::Tsd)]
    pub technique: Technique,
    /// Window width in pixels (default: the scene's output width).
    #[arg(long)]
    pub width: Option<u32>,
    /// Window height in pixels (default: the scene's output height).
    #[arg(long)]
    pub height: Option<u32>,
    /// Present without waiting for vertical blank (IMMEDIATE or MAILBOX where available).
    #[arg(long)]
    pub no_vsync: bool,
    /// Internal resolution over the window's, 0.1 to 1 (the frame is scaled up to the window).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub render_scale: f32,
    /// Internal resolution while the camera or the light moves, 0.1 to 1 (1: off).
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    pub interactive_scale: f32,
    /// Render only when something changes, not continuously.
    #[arg(long)]
    pub on_demand: bool,
    /// Texture-space diffusion's culled, multiresolution path (as `render` and `bench` use):
    /// 1.7x faster when the light moves, but its maps follow the camera, so orbiting redoes
    /// them. Default: the unculled path, whose maps frames that only move the camera reuse
    /// (3x faster to orbit on lavapipe).
    #[arg(long)]
    pub tsd_optimised: bool,
    /// Frames in flight, 1 or 2 (default: 1 on CPU devices such as lavapipe, which run frames one
    /// after another, so a second frame only adds latency; else 2).
    #[arg(long, value_name = "N")]
    pub frames_in_flight: Option<usize>,
    /// Exit after N presented frames.
    #[arg(long, value_name = "N")]
    pub frames: Option<u64>,
    /// Run a script of timed steps (camera, light, technique, scene, window size, minimise and
    /// restore, screenshots), then exit; see docs/DEMO.md.
    #[arg(long, value_name = "FILE")]
    pub script: Option<PathBuf>,
    /// Where screenshots (F12, P, script `screenshot`) go.
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub screenshot_dir: PathBuf,
    /// Start with the panel hidden (H or F1 toggles it).
    #[arg(long)]
    pub hide_ui: bool,
    /// Exposure multiplier applied before tone mapping.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

/// Which profile `lucent profile` tabulates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelArg {
    Dipole,
    BetterDipole,
    Burley,
    /// A sum of Gaussians (`--sog`, default: a fit of the better dipole).
    Sog,
    /// The Monte Carlo reference (multiple scattering).
    Mc,
}

/// Which target `lucent fit` fits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FitModelArg {
    Dipole,
    BetterDipole,
    Burley,
    Mc,
}

/// The material: a Jensen 2001 preset or explicit coefficients.
#[derive(clap::Args, Clone, Debug)]
pub struct MaterialArgs {
    /// Jensen et al. 2001 material (marble, skin1, skin2, ketchup, apple, potato, cream,
    /// skimmilk, wholemilk, chicken1).
    #[arg(long, conflicts_with_all = ["sigma_a", "sigma_s_prime"])]
    pub material: Option<String>,
    /// Absorption coefficient R,G,B in mm^-1.
    #[arg(long, value_parser = parse_rgb, requires = "sigma_s_prime", allow_hyphen_values = true)]
    pub sigma_a: Option<Vec3>,
    /// Reduced scattering coefficient R,G,B in mm^-1.
    #[arg(long = "sigma-s-prime", value_parser = parse_rgb, requires = "sigma_a", allow_hyphen_values = true)]
    pub sigma_s_prime: Option<Vec3>,
    /// Relative index of refraction of the medium (default 1.3, as in Jensen et al.).
    #[arg(long, allow_hyphen_values = true)]
    pub eta: Option<f32>,
}

impl MaterialArgs {
    pub fn material(&self) -> Result<Material> {
        let eta = self.eta.unwrap_or(DEFAULT_ETA);
        Ok(match (&self.material, self.sigma_a, self.sigma_s_prime) {
            (Some(name), _, _) => Material::jensen(name, eta)?,
            (None, Some(a), Some(s)) => Material::new(a, s, eta)?,
            _ => bail!("give a material: --material NAME, or --sigma-a R,G,B --sigma-s-prime R,G,B [--eta E]"),
        })
    }

    pub fn label(&self) -> String {
        match &self.material {
            Some(n) => n.clone(),
            None => format!(
                "sigma_a={:?} sigma_s'={:?}",
                self.sigma_a.unwrap_or_default().to_array(),
                self.sigma_s_prime.unwrap_or_default().to_array()
            ),
        }
    }
}

fn parse_rgb(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> =
        s.split(',').map(|p| p.trim().parse::<f32>().map_err(|e| format!("{p:?}: {e}"))).collect::<Result<_, _>>()?;
    match v.as_slice() {
        [x] => Ok(Vec3::splat(*x)),
        [r, g, b] => Ok(Vec3::new(*r, *g, *b)),
        _ => Err(format!("expected R,G,B (three numbers), got {s:?}")),
    }
}

/// Monte Carlo options shared by both commands.
#[derive(clap::Args, Clone, Debug)]
pub struct McArgs {
    /// Monte Carlo photons per colour channel.
    #[arg(long, default_value_t = 200_000)]
    pub photons: u64,
    /// Monte Carlo seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Henyey–Greenstein anisotropy for the Monte Carlo walk (sigma_s = sigma_s' / (1 - g)).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub g: f32,
}

/// `lucent profile`: tabulate R(r) to CSV (`r_mm,R_r,R_g,R_b`, mm^-2, multiple scattering
/// only, at ring centres) and optionally plot r R(r) of all models against Monte Carlo.
#[derive(clap::Args, Clone, Debug)]
pub struct ProfileArgs {
    /// Profile to tabulate.
    #[arg(long, value_enum)]
    pub model: ModelArg,
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Largest radius, mm (default: where the widest channel has decayed).
    #[arg(long)]
    pub r_max: Option<f32>,
    /// Number of radial samples (ring centres (i + 0.5) r_max / bins).
    #[arg(long, default_value_t = 200)]
    pub bins: usize,
    /// CSV output (default: standard output).
    #[arg(short = 'o', long)]
    pub output: Option<PathBuf>,
    /// PNG plot of r R(r): the chosen model against the others and Monte Carlo.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Gaussian set for `--model sog`: a preset name or a fit file (default: fit the better
    /// dipole with `--gaussians`).
    #[arg(long)]
    pub sog: Option<String>,
    /// Number of Gaussians when `--model sog` fits on the fly.
    #[arg(long, default_value_t = 6)]
    pub gaussians: usize,
    #[command(flatten)]
    pub mc: McArgs,
}

/// `lucent fit`: fit K Gaussians and write a fit file.
#[derive(clap::Args, Clone, Debug)]
pub struct FitArgs {
    #[command(flatten)]
    pub material: MaterialArgs,
    /// Number of Gaussians (1..=8).
    #[arg(long)]
    pub gaussians: usize,
    /// Target profile.
    #[arg(long, value_enum, default_value = "better-dipole")]
    pub model: FitModelArg,
    /// Fit range, mm (default: where the widest channel has decayed).
    #[arg(long)]
    pub r_max: Option<f32>,
    /// Fit file to write (TOML, `[[gaussian]]` tables).
    #[arg(short = 'o', long)]
    pub output: PathBuf,
    #[command(flatten)]
    pub mc: McArgs,
}

/// `lucent export-mitsuba`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// Scene file (TOML, millimetres). Without it, the built-in default scene.
    pub scene: Option<PathBuf>,
    /// The XML to write; meshes go to `meshes/` beside it.
    #[arg(short, long, value_name = "DIR/scene.xml")]
    pub output: PathBuf,
    /// Film width in pixels (default: the scene's).
    #[arg(long)]
    pub width: Option<u32>,
    /// Film height in pixels (default: the scene's).
    #[arg(long)]
    pub height: Option<u32>,
    /// Samples per pixel written into the XML (tools/reference.py --spp overrides it).
    #[arg(long, default_value_t = 64)]
    pub spp: u32,
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
}

/// `lucent compare`.
#[derive(clap::Args, Debug)]
pub struct CompareArgs {
    /// Scene file (TOML, millimetres), the one the reference was exported from (default: the
    /// built-in scene).
    pub scene: Option<PathBuf>,
    /// The path-traced reference (linear RGBA EXR; alpha = coverage), e.g. from tools/reference.py.
    #[arg(long, value_name = "EXR")]
    pub reference: PathBuf,
    /// The reference's per-pixel standard error (default: REF.noise.exr beside it, if present).
    #[arg(long, value_name = "EXR")]
    pub noise: Option<PathBuf>,
    /// Techniques to compare (default: all).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub techniques: Vec<Technique>,
    /// Report directory (index.md, EXRs, PNGs).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Supersampling factor per axis for Lucent's renders (the reference integrates each pixel
    /// with a box filter).
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub supersample: u32,
    /// Exposure of the report's PNGs.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

//! Command-line interface.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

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
    Profile(crate::app::profile_cmd::ProfileArgs),
    /// Fit a sum of Gaussians to a profile and write a fit file.
    Fit(crate::app::profile_cmd::FitArgs),
    /// Time every pass over many frames per technique (median/min/max GPU ms, optional JSON).
    Bench(crate::app::bench::BenchArgs),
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
    /// Asset directory for `@assets/` paths (default: $LUCENT_ASSETS, else ./assets).
    #[arg(long, value_name = "DIR")]
    pub assets: Option<PathBuf>,
    #[command(flatten)]
    pub device: DeviceArgs,
}

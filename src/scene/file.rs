//! The scene file as written (serde), before validation. Every table denies unknown keys,
//! so a typo is an error with toml's line and column.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Optional display name; defaults to the file stem.
    pub name: Option<String>,
    /// Uniform ambient radiance, linear RGB (W mm^-2 sr^-1); default: a faint sky.
    pub ambient: Option<[f32; 3]>,
    /// Cluster threshold of hierarchical splatting (the one quality knob).
    pub cluster_threshold: Option<f32>,
    /// Light bounced between surfaces (render/bounce.rs); default false.
    pub interreflection: Option<bool>,
    pub camera: CameraFile,
    pub output: Option<OutputFile>,
    #[serde(default, rename = "material")]
    pub materials: Vec<MaterialFile>,
    #[serde(default, rename = "object")]
    pub objects: Vec<ObjectFile>,
    #[serde(default, rename = "light")]
    pub lights: Vec<LightFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraFile {
    pub position: [f32; 3],
    pub target: [f32; 3],
    pub up: Option<[f32; 3]>,
    pub fov_y: f32,
    pub near: Option<f32>,
    pub far: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputFile {
    pub width: u32,
    pub height: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialFile {
    pub name: String,
    /// A plain opaque Lambertian material with this albedo (no scattering coefficients).
    pub diffuse: Option<[f32; 3]>,
    /// GGX specular strength of a `diffuse` material (0 = pure Lambert, the default).
    pub specular: Option<f32>,
    pub preset: Option<String>,
    pub sigma_a: Option<[f32; 3]>,
    pub sigma_s_prime: Option<[f32; 3]>,
    pub eta: Option<f32>,
    pub roughness: Option<f32>,
    pub albedo: Option<[f32; 3]>,
    pub albedo_texture: Option<String>,
    pub normal_texture: Option<String>,
    pub roughness_texture: Option<String>,
    pub specular_texture: Option<String>,
    pub gaussians: Option<GaussiansFile>,
}

#[derive(Debug, Deserialize)]
#[serde(
    untagged,
    expecting = "a Gaussian preset name, a path to a fit .toml file, or a table { fit = \"better-dipole\", count = 6 }"
)]
pub enum GaussiansFile {
    Name(String),
    Fit(FitFile),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FitFile {
    pub fit: String,
    pub count: Option<u32>,
}

#[derive(Debug, Deserialize, Clone, Copy)]
#[serde(untagged, expecting = "a number (uniform scale) or an array [x, y, z]")]
pub enum ScaleFile {
    Uniform(f32),
    PerAxis([f32; 3]),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectFile {
    pub name: String,
    pub mesh: Option<String>,
    pub shape: Option<ShapeFile>,
    pub material: String,
    pub translate: Option<[f32; 3]>,
    pub rotate_deg: Option<[f32; 3]>,
    pub scale: Option<ScaleFile>,
    pub map_resolution: Option<u32>,
}

/// `shape = { type = "...", ... }`; which keys apply depends on `type` (checked in procedural.rs).
#[derive(Debug, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ShapeFile {
    #[serde(rename = "type")]
    pub kind: String,
    pub radius: Option<f32>,
    pub segments: Option<u32>,
    pub size: Option<ScaleFile>,
    pub size_x: Option<f32>,
    pub size_z: Option<f32>,
    pub u_scale: Option<f32>,
    pub v_scale: Option<f32>,
    pub thickness: Option<f32>,
    pub length: Option<f32>,
    pub width: Option<f32>,
    pub t0: Option<f32>,
    pub t1: Option<f32>,
    pub major_radius: Option<f32>,
    pub minor_radius: Option<f32>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightFile {
    #[serde(rename = "type")]
    pub kind: String,
    pub direction: Option<[f32; 3]>,
    pub position: Option<[f32; 3]>,
    pub color: Option<[f32; 3]>,
    pub intensity: f32,
    pub inner_cone_deg: Option<f32>,
    pub outer_cone_deg: Option<f32>,
    pub shadow_map_size: Option<u32>,
    pub cast_shadows: Option<bool>,
}

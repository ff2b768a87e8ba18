//! Scene description: TOML scene files in millimetres, meshes, materials, lights, camera.
//! Pure CPU; the renderer consumes [`Scene`].
//!
//! # Scene file (`scenes/*.toml`)
//!
//! Every table rejects unknown keys. Lengths in mm, coefficients in mm^-1, angles in degrees.
//!
//! ```toml
//! name = "optional display name"          # default: file stem
//! ambient = [0.02, 0.022, 0.028]         # optional uniform ambient radiance (linear RGB); default shown
//! cluster_threshold = 1.0                # optional: hierarchical splatting's quality knob (0 = every sample)
//! interreflection = true                 # optional: light bounced between surfaces (two bounces); default false
//! [camera]
//! position = [0.0, 40.0, 250.0]
//! target = [0.0, 20.0, 0.0]
//! up = [0.0, 1.0, 0.0]                   # optional
//! fov_y = 30.0                           # vertical, degrees, in (1, 179)
//! near = 1.0                             # optional, mm; default: fitted to the objects in view
//! far = 10000.0                          # optional, mm; default: fitted to the objects in view
//! [output]                               # optional, default 800 x 600
//! width = 256
//! height = 256
//! [[material]]
//! name = "marble"
//! preset = "marble"                      # Jensen 2001 name, OR both of:
//! # sigma_a = [r, g, b]; sigma_s_prime = [r, g, b]   (mm^-1; sigma_a >= 0, sigma_s_prime > 0)
//! eta = 1.4                              # optional, default 1.4
//! roughness = 0.4                        # optional, perceptual in (0, 1], GGX alpha = roughness^2
//! albedo = [1, 1, 1]                     # optional multiplier in [0, 1]
//! albedo_texture = "@assets/..."         # optional, sRGB
//! normal_texture = "..."                 # optional, linear, tangent space (OpenGL +Y)
//! roughness_texture = "..."              # optional, linear
//! specular_texture = "..."               # optional, linear specular intensity
//! gaussians = "skin-deon-2007"           # optional: preset | "fit.toml" | { fit = "better-dipole", count = 6 }
//! [[material]]                           # a plain opaque material instead of coefficients:
//! name = "floor"
//! diffuse = [0.5, 0.5, 0.5]              # Lambertian albedo in [0, 1]
//! specular = 0.0                         # optional GGX strength in [0, 1], default 0 (pure Lambert)
//! [[object]]
//! name = "bust"
//! mesh = "@assets/marble-bust-01/marble_bust_01.obj"  # OR shape = { type = "sphere", radius = 30.0 }
//! material = "marble"
//! translate = [0, 0, 0]                  # optional
//! rotate_deg = [0, 0, 0]                 # optional: about world X, then Y, then Z (R = Rz Ry Rx)
//! scale = 1000.0                         # optional: number or [x, y, z], > 0
//! map_resolution = 1024                  # optional texture-space map size, power of two 64..=8192
//! [[light]]
//! type = "directional"                   # "directional" | "point" | "spot"
//! direction = [-1, -1, -1]               # directional, spot: the way the light travels
//! position = [0, 100, 100]               # point, spot
//! color = [1, 1, 1]                      # optional
//! intensity = 3.0                        # see light.rs for units
//! inner_cone_deg = 20.0                  # spot, optional (default outer - 5)
//! outer_cone_deg = 25.0                  # spot, required
//! shadow_map_size = 1024                 # optional, power of two 64..=8192
//! cast_shadows = true                    # optional
//! ```
//!
//! Shapes: see [`procedural`]. Object transform = translate * rotate * scale.
//!
//! # Paths
//! Relative paths resolve against the scene file's folder. A path starting with `@assets/` resolves
//! against the asset directory: [`LoadOptions::assets_dir`] (the CLI's `--assets DIR`), else the
//! environment variable `LUCENT_ASSETS`, else `assets/` in the current directory.

// SceneError carries the file, field and fix as strings; it is built once per failed load.
#![allow(clippy::result_large_err)]

pub mod camera;
mod default_scene;
pub mod error;
pub mod file;
pub mod framing;
pub mod light;
pub mod material;
pub mod mesh;
pub mod procedural;
pub mod quick;

pub use camera::Camera;
pub use error::SceneError;
pub use light::{Light, LightKind};
pub use material::{GaussianSpec, Material, Texture};
pub use mesh::{Bounds, Mesh};
pub use procedural::Shape;

use file::{GaussiansFile, ScaleFile, SceneFile};
use glam::{EulerRot, Mat4, Quat, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub const DEFAULT_MAP_RESOLUTION: u32 = 1024;
pub const DEFAULT_MAX_TEXTURE_SIZE: u32 = 2048;
pub const DEFAULT_WIDTH: u32 = 800;
pub const DEFAULT_HEIGHT: u32 = 600;

/// How to load a scene.
#[derive(Clone, Debug)]
pub struct LoadOptions {
    /// Asset directory for `@assets/` paths (`--assets DIR`); `None`: `LUCENT_ASSETS`, else `assets/`.
    pub assets_dir: Option<PathBuf>,
    /// Set by the technique: meshes of subsurface materials (those with `gaussians`) must have
    /// UVs (texture-space diffusion). Independently, a mesh whose material has a texture always
    /// needs UVs.
    pub require_uvs: bool,
    /// Textures larger than this (either side) are downscaled on load.
    pub max_texture_size: u32,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions { assets_dir: None, require_uvs: false, max_texture_size: DEFAULT_MAX_TEXTURE_SIZE }
    }
}

/// The asset directory: `explicit`, else `$LUCENT_ASSETS`, else `assets` (relative to the current directory).
pub fn resolve_assets_dir(explicit: Option<&Path>) -> PathBuf {
    if let Some(p) = explicit {
        return p.to_path_buf();
    }
    match std::env::var_os("LUCENT_ASSETS") {
        Some(v) if !v.is_empty() => PathBuf::from(v),
        _ => PathBuf::from("assets"),
    }
}

/// One instance of a mesh in the scene.
#[derive(Clone, Debug)]
pub struct Object {
    pub name: String,
    /// Shared between objects that use the same OBJ file.
    pub mesh: Arc<Mesh>,
    /// Object to world (mm): translate * rotate * scale.
    pub transform: Mat4,
    /// Index into [`Scene::materials`].
    pub material: usize,
    /// Edge of this object's texture-space maps (irradiance, stretch), texels.
    pub map_resolution: u32,
    /// The OBJ file, if the mesh came from one.
    pub mesh_path: Option<PathBuf>,
    /// The procedural shape, if the mesh is procedural.
    pub shape: Option<Shape>,
}

/// How far from the origin (mm) an object may reach: a kilometre-scale scene still keeps squared
/// distances and products of coordinates far inside f32's range.
pub const MAX_WORLD_MM: f32 = 1e9;

impl Object {
    /// Checks that the transformed mesh lies within [`MAX_WORLD_MM`] of the origin; returns the
    /// problem (with the fix) if not.
    pub fn check_extent(&self) -> Result<(), String> {
        let b = self.world_bounds();
        let reach = b.min.abs().max(b.max.abs()).max_element();
        if reach.is_nan() || reach > MAX_WORLD_MM {
            return Err(format!(
                "the transformed mesh reaches {reach:e} mm from the origin; Lucent works in millimetres up to {MAX_WORLD_MM:e} mm (1000 km): check scale and translate"
            ));
        }
        Ok(())
    }

    /// World-space bounds (of the transformed box corners).
    pub fn world_bounds(&self) -> Bounds {
        let b = self.mesh.bounds();
        let mut min = Vec3::splat(f32::INFINITY);
        let mut max = Vec3::splat(f32::NEG_INFINITY);
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 { b.min.x } else { b.max.x },
                if i & 2 == 0 { b.min.y } else { b.max.y },
                if i & 4 == 0 { b.min.z } else { b.max.z },
            );
            let w = self.transform.transform_point3(c);
            min = min.min(w);
            max = max.max(w);
        }
        Bounds { min, max }
    }
}

#[derive(Clone, Debug)]
pub struct Scene {
    pub name: String,
    /// The scene file, `None` for the built-in default.
    pub source: Option<PathBuf>,
    pub camera: Camera,
    pub width: u32,
    pub height: u32,
    pub materials: Vec<Material>,
    pub objects: Vec<Object>,
    pub lights: Vec<Light>,
    /// Uniform ambient radiance (linear RGB) the scene sets, if any.
    pub ambient: Option<Vec3>,
    /// The scene's cluster threshold for hierarchical splatting, if it sets one.
    pub cluster_threshold: Option<f32>,
    /// Light bounced between surfaces (`render::bounce`), for every technique.
    pub interreflection: bool,
}

/// Ambient radiance where a scene sets none (a faint sky, so that shadows are not pitch black).
/// Comparisons with a path tracer use 0 unless the scene sets it.
pub const DEFAULT_AMBIENT: Vec3 = Vec3::new(0.02, 0.022, 0.028);

impl Scene {
    /// The built-in default scene (procedural, no files).
    pub fn default_scene() -> Scene {
        default_scene::build()
    }

    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    pub fn material_of(&self, object: &Object) -> &Material {
        &self.materials[object.material]
    }

    /// World-space bounds of all objects.
    pub fn bounds(&self) -> Bounds {
        let mut it = self.objects.iter().map(|o| o.world_bounds());
        let first = it.next().unwrap_or(Bounds { min: Vec3::ZERO, max: Vec3::ZERO });
        it.fold(first, |a, b| Bounds { min: a.min.min(b.min), max: a.max.max(b.max) })
    }

    /// Checks that every object's mesh has UVs (for techniques that need them) — useful for the
    /// built-in scene or a scene loaded with `require_uvs = false`.
    pub fn check_uvs(&self, reason: &str) -> Result<(), SceneError> {
        for o in &self.objects {
            if o.mesh.uvs.is_none() {
                return Err(missing_uvs(&self.display_name(), o, reason));
            }
        }
        Ok(())
    }

    fn display_name(&self) -> String {
        self.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in scene>".into())
    }

    /// Loads and validates a scene file. Bad input gives a [`SceneError`], never a panic.
    pub fn load(path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path)
            .map_err(|source| SceneError::ReadScene { path: path.to_path_buf(), source })?;
        Loader::new(path, opts).load(&text)
    }

    /// Parses a scene from a string; `path` names it in errors and anchors relative paths.
    pub fn from_toml_str(text: &str, path: &Path, opts: &LoadOptions) -> Result<Scene, SceneError> {
        Loader::new(path, opts).load(text)
    }
}

fn missing_uvs(file: &str, o: &Object, reason: &str) -> SceneError {
    let mesh = o.mesh_path.clone().unwrap_or_else(|| PathBuf::from(&o.name));
    let stem = mesh.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "mesh".into());
    let suggested = mesh.with_file_name(format!("{stem}_uv.obj"));
    SceneError::MissingUvs { file: file.into(), object: o.name.clone(), mesh, suggested, reason: reason.into() }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let col = offset - before.iter().rposition(|&b| b == b'\n').map(|p| p + 1).unwrap_or(0) + 1;
    (line, col)
}

struct Loader<'a> {
    file: String,
    scene_dir: PathBuf,
    assets_dir: PathBuf,
    opts: &'a LoadOptions,
    path: &'a Path,
    textures: HashMap<(PathBuf, bool), Arc<Texture>>,
    meshes: HashMap<PathBuf, Arc<Mesh>>,
}

impl<'a> Loader<'a> {
    fn new(path: &'a Path, opts: &'a LoadOptions) -> Self {
        let scene_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Loader {
            file: path.display().to_string(),
            scene_dir,
            assets_dir: resolve_assets_dir(opts.assets_dir.as_deref()),
            opts,
            path,
            textures: HashMap::new(),
            meshes: HashMap::new(),
        }
    }

    fn invalid(&self, context: impl Into<String>, message: impl Into<String>) -> SceneError {
        SceneError::invalid(&self.file, context, message)
    }

    /// Resolves a path written in the scene; errors if the file does not exist.
    fn existing(&self, context: &str, field: &str, written: &str) -> Result<PathBuf, SceneError> {
        let (path, is_asset) = match written.strip_prefix("@assets/") {
            Some(rest) => (self.assets_dir.join(rest), true),
            None => (self.scene_dir.join(written), false),
        };
        if path.is_file() {
            return Ok(path);
        }
        let hint = if is_asset {
            format!(
                "install the assets with `.venv/bin/python tools/fetch_assets.py`, or point --assets DIR / LUCENT_ASSETS at them (asset directory now: {})",
                self.assets_dir.display()
            )
        } else {
            format!(
                "relative paths are resolved against the scene file's folder ({}); fix the path, or write @assets/... for fetched assets",
                if self.scene_dir.as_os_str().is_empty() { ".".into() } else { self.scene_dir.display().to_string() }
            )
        };
        Err(SceneError::MissingFile {
            file: self.file.clone(),
            context: context.into(),
            field: field.into(),
            written: written.into(),
            path,
            hint,
        })
    }

    fn load(mut self, text: &str) -> Result<Scene, SceneError> {
        let raw: SceneFile = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((0, 0));
            let message = e.message().trim().replace('\n', " ");
            let fix = if message.contains("unknown field") {
                "remove or rename the key (the schema is documented in src/scene/mod.rs)".to_string()
            } else if message.contains("missing field") {
                "add the key (the schema is documented in src/scene/mod.rs)".to_string()
            } else {
                "fix the value (numbers, [x, y, z] arrays, quoted strings; see src/scene/mod.rs)".to_string()
            };
            SceneError::Parse { file: self.file.clone(), line, column, message, fix }
        })?;

        let c = &raw.camera;
        let mut camera = Camera {
            position: Vec3::from(c.position),
            target: Vec3::from(c.target),
            up: c.up.map(Vec3::from).unwrap_or(Vec3::Y),
            fov_y_deg: c.fov_y,
            // Stand-ins for validation; unset ones are fitted to the objects below.
            near: c.near.unwrap_or(camera::DEFAULT_NEAR_MM),
            far: c.far.unwrap_or(camera::DEFAULT_FAR_MM.max(c.near.unwrap_or(0.0) * 2.0)),
        };
        camera.validate().map_err(|m| self.invalid("[camera]", m))?;

        let (width, height) =
            raw.output.as_ref().map(|o| (o.width, o.height)).unwrap_or((DEFAULT_WIDTH, DEFAULT_HEIGHT));
        for (k, v) in [("width", width), ("height", height)] {
            if !(1..=16384).contains(&v) {
                return Err(self.invalid("[output]", format!("{k} = {v} must be in 1..=16384 pixels")));
            }
        }

        let mut materials = Vec::with_capacity(raw.materials.len());
        for (i, m) in raw.materials.iter().enumerate() {
            let mat = self.material(i, m)?;
            if materials.iter().any(|x: &Material| x.name == mat.name) {
                return Err(self.invalid(
                    format!("material \"{}\"", mat.name),
                    "the name is defined twice; give each [[material]] a unique name",
                ));
            }
            materials.push(mat);
        }

        if raw.objects.is_empty() {
            return Err(self.invalid(
                "scene",
                "no [[object]] tables; add at least one object with mesh = \"...\" or shape = { ... }",
            ));
        }
        let mut objects = Vec::with_capacity(raw.objects.len());
        for o in &raw.objects {
            objects.push(self.object(o, &materials)?);
        }

        framing::apply_clip_range(&mut camera, width as f32 / height as f32, &objects, c.near, c.far);

        let mut lights = Vec::with_capacity(raw.lights.len());
        for (i, l) in raw.lights.iter().enumerate() {
            lights.push(self.light(i, l)?);
        }
        if lights.is_empty() {
            log::warn!("{}: no [[light]]: the scene will render black", self.file);
        }

        let name = raw.name.clone().unwrap_or_else(|| {
            self.path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "scene".into())
        });
        let ambient = raw.ambient.map(Vec3::from);
        if let Some(a) = ambient {
            if !a.is_finite() || a.min_element() < 0.0 {
                return Err(self.invalid("ambient", format!("ambient = {a} must be a radiance >= 0 per channel")));
            }
        }
        if let Some(t) = raw.cluster_threshold {
            if !(t.is_finite() && t >= 0.0) {
                return Err(self.invalid(
                    "cluster_threshold",
                    format!("cluster_threshold = {t} must be a number >= 0 (1 by default; larger is coarser)"),
                ));
            }
        }
        Ok(Scene {
            cluster_threshold: raw.cluster_threshold,
            interreflection: raw.interreflection.unwrap_or(false),
            name,
            source: Some(self.path.to_path_buf()),
            camera,
            width,
            height,
            materials,
            objects,
            lights,
            ambient,
        })
    }

    fn material(&mut self, index: usize, m: &file::MaterialFile) -> Result<Material, SceneError> {
        let ctx = format!("material \"{}\"", m.name);
        if m.name.trim().is_empty() {
            return Err(self.invalid(
                format!("material #{}", index + 1),
                "name is empty; give the material a name objects can refer to",
            ));
        }
        if m.specular.is_some() && m.diffuse.is_none() {
            return Err(self.invalid(ctx, "specular applies to diffuse = [r, g, b] materials only; remove it"));
        }
        let mut mat = match (&m.preset, m.sigma_a, m.sigma_s_prime) {
            _ if m.diffuse.is_some() => {
                if m.preset.is_some() || m.sigma_a.is_some() || m.sigma_s_prime.is_some() {
                    return Err(self.invalid(
                        ctx,
                        "diffuse = [r, g, b] is a plain opaque material: remove preset, sigma_a and sigma_s_prime, or remove diffuse",
                    ));
                }
                let mut d = Material::plain_diffuse(&m.name, Vec3::from(m.diffuse.unwrap()));
                d.specular = m.specular.unwrap_or(0.0);
                d
            }
            (Some(p), None, None) => Material::from_preset(&m.name, p).ok_or_else(|| SceneError::UnknownPreset {
                file: self.file.clone(),
                material: m.name.clone(),
                name: p.clone(),
                valid: crate::profiles::presets::jensen_names().join(", "),
            })?,
            (None, Some(a), Some(s)) => Material::new(&m.name, Vec3::from(a), Vec3::from(s)),
            (Some(_), _, _) => {
                return Err(self.invalid(ctx, "give either preset = \"...\" or sigma_a and sigma_s_prime, not both"))
            }
            (None, _, _) => {
                return Err(self.invalid(
                    ctx,
                    "needs preset = \"<Jensen 2001 name>\", both sigma_a = [r, g, b] and sigma_s_prime = [r, g, b] (mm^-1), or diffuse = [r, g, b] for a plain opaque material",
                ))
            }
        };
        if let Some(e) = m.eta {
            mat.eta = e;
        }
        if let Some(r) = m.roughness {
            mat.roughness = r;
        }
        if let Some(a) = m.albedo {
            mat.albedo = Vec3::from(a);
        }
        mat.gaussians = match &m.gaussians {
            None => None,
            Some(GaussiansFile::Name(s)) if s.ends_with(".toml") || s.contains('/') || s.contains('\\') => {
                Some(GaussianSpec::File(self.existing(&ctx, "gaussians", s)?))
            }
            Some(GaussiansFile::Name(s)) => Some(GaussianSpec::Preset(s.clone())),
            Some(GaussiansFile::Fit(f)) => {
                Some(GaussianSpec::Fit { model: f.fit.clone(), count: f.count.unwrap_or(6) })
            }
        };
        mat.validate().map_err(|msg| self.invalid(ctx.clone(), msg))?;
        mat.resolve_gaussians().map_err(|msg| self.invalid(ctx.clone(), msg))?;

        let slots: [(&str, &Option<String>, bool); 4] = [
            ("albedo_texture", &m.albedo_texture, true),
            ("normal_texture", &m.normal_texture, false),
            ("roughness_texture", &m.roughness_texture, false),
            ("specular_texture", &m.specular_texture, false),
        ];
        let mut loaded = Vec::new();
        for (field, written, srgb) in slots {
            let tex = match written {
                None => None,
                Some(w) => Some(self.texture(&ctx, field, w, srgb)?),
            };
            loaded.push(tex);
        }
        let mut it = loaded.into_iter();
        mat.albedo_texture = it.next().flatten();
        mat.normal_texture = it.next().flatten();
        mat.roughness_texture = it.next().flatten();
        mat.specular_texture = it.next().flatten();
        Ok(mat)
    }

    fn texture(&mut self, ctx: &str, field: &str, written: &str, srgb: bool) -> Result<Arc<Texture>, SceneError> {
        let path = self.existing(ctx, field, written)?;
        if let Some(t) = self.textures.get(&(path.clone(), srgb)) {
            return Ok(t.clone());
        }
        let tex =
            material::load_texture(&path, srgb, self.opts.max_texture_size).map_err(|message| SceneError::Texture {
                file: self.file.clone(),
                context: ctx.into(),
                field: field.into(),
                path: path.clone(),
                message,
            })?;
        let tex = Arc::new(tex);
        self.textures.insert((path, srgb), tex.clone());
        Ok(tex)
    }

    fn object(&mut self, o: &file::ObjectFile, materials: &[Material]) -> Result<Object, SceneError> {
        let ctx = format!("object \"{}\"", o.name);
        let material =
            materials.iter().position(|m| m.name == o.material).ok_or_else(|| SceneError::UnknownMaterial {
                file: self.file.clone(),
                object: o.name.clone(),
                name: o.material.clone(),
                defined: if materials.is_empty() {
                    "none".into()
                } else {
                    materials.iter().map(|m| format!("\"{}\"", m.name)).collect::<Vec<_>>().join(", ")
                },
            })?;

        let (mesh, mesh_path, shape) = match (&o.mesh, &o.shape) {
            (Some(written), None) => {
                let path = self.existing(&ctx, "mesh", written)?;
                let mesh = match self.meshes.get(&path) {
                    Some(m) => m.clone(),
                    None => {
                        let m = Arc::new(Mesh::load_obj(&path).map_err(|p| SceneError::Mesh {
                            file: self.file.clone(),
                            context: ctx.clone(),
                            mesh: path.clone(),
                            message: p.0,
                        })?);
                        self.meshes.insert(path.clone(), m.clone());
                        m
                    }
                };
                (mesh, Some(path), None)
            }
            (None, Some(s)) => {
                let shape = Shape::from_file(s).map_err(|m| self.invalid(ctx.clone(), m))?;
                let mesh = shape.mesh();
                mesh.validate().map_err(|p| self.invalid(ctx.clone(), format!("shape: the mesh {}", p.0)))?;
                (Arc::new(mesh), None, Some(shape))
            }
            _ => {
                return Err(self.invalid(
                    ctx,
                    "give exactly one of mesh = \"file.obj\" or shape = { type = \"sphere\", radius = 30.0 }",
                ))
            }
        };

        let translate = Vec3::from(o.translate.unwrap_or([0.0; 3]));
        let rot = Vec3::from(o.rotate_deg.unwrap_or([0.0; 3]));
        let scale = match o.scale {
            None => Vec3::ONE,
            Some(ScaleFile::Uniform(s)) => Vec3::splat(s),
            Some(ScaleFile::PerAxis(a)) => Vec3::from(a),
        };
        if !translate.is_finite() {
            return Err(self.invalid(ctx, format!("translate = {translate} must be finite (mm)")));
        }
        if !rot.is_finite() {
            return Err(self.invalid(ctx, format!("rotate_deg = {rot} must be finite (degrees)")));
        }
        if !scale.is_finite() || scale.min_element() <= 0.0 {
            return Err(self.invalid(
                ctx,
                format!("scale = {scale} must be positive and finite (e.g. 1000 for a mesh in metres)"),
            ));
        }
        let map_resolution = o.map_resolution.unwrap_or(DEFAULT_MAP_RESOLUTION);
        if !(64..=8192).contains(&map_resolution) || !map_resolution.is_power_of_two() {
            return Err(self.invalid(
                ctx,
                format!("map_resolution = {map_resolution} must be a power of two in 64..=8192, e.g. 1024"),
            ));
        }
        let obj = Object {
            name: o.name.clone(),
            mesh,
            transform: object_transform(translate, rot, scale),
            material,
            map_resolution,
            mesh_path,
            shape,
        };
        obj.check_extent().map_err(|m| self.invalid(ctx.clone(), m))?;
        if obj.mesh.uvs.is_none() {
            if self.opts.require_uvs && materials[material].gaussians.is_some() {
                let why = format!(
                    "its subsurface material \"{}\" is rendered with texture-space diffusion",
                    materials[material].name
                );
                return Err(missing_uvs(&self.file, &obj, &why));
            }
            if materials[material].has_textures() {
                return Err(missing_uvs(
                    &self.file,
                    &obj,
                    &format!("its textured material \"{}\"", materials[material].name),
                ));
            }
        }
        Ok(obj)
    }

    fn light(&self, index: usize, l: &file::LightFile) -> Result<Light, SceneError> {
        let kind_name = l.kind.to_ascii_lowercase();
        let ctx = format!("light #{} ({})", index + 1, l.kind);
        let forbid = |field: &str, present: bool| -> Result<(), SceneError> {
            if present {
                Err(self.invalid(ctx.clone(), format!("{field} is not used by type = \"{kind_name}\"; remove it")))
            } else {
                Ok(())
            }
        };
        let need = |field: &str, v: Option<[f32; 3]>| -> Result<Vec3, SceneError> {
            v.map(Vec3::from).ok_or_else(|| {
                self.invalid(ctx.clone(), format!("{field} = [x, y, z] is required for type = \"{kind_name}\""))
            })
        };
        let kind = match kind_name.as_str() {
            "directional" => {
                forbid("position", l.position.is_some())?;
                forbid("inner_cone_deg", l.inner_cone_deg.is_some())?;
                forbid("outer_cone_deg", l.outer_cone_deg.is_some())?;
                LightKind::Directional { direction: need("direction", l.direction)? }
            }
            "point" => {
                forbid("direction", l.direction.is_some())?;
                forbid("inner_cone_deg", l.inner_cone_deg.is_some())?;
                forbid("outer_cone_deg", l.outer_cone_deg.is_some())?;
                LightKind::Point { position: need("position", l.position)? }
            }
            "spot" => {
                let outer = l.outer_cone_deg.ok_or_else(|| {
                    self.invalid(
                        ctx.clone(),
                        "outer_cone_deg is required for type = \"spot\" (cone half-angle in degrees)",
                    )
                })?;
                LightKind::Spot {
                    position: need("position", l.position)?,
                    direction: need("direction", l.direction)?,
                    inner_cone_deg: l.inner_cone_deg.unwrap_or((outer - 5.0).max(0.0)),
                    outer_cone_deg: outer,
                }
            }
            _ => {
                return Err(self.invalid(
                    ctx,
                    format!("type = \"{}\" is unknown; use \"directional\", \"point\" or \"spot\"", l.kind),
                ))
            }
        };
        let mut light = Light {
            kind,
            color: l.color.map(Vec3::from).unwrap_or(Vec3::ONE),
            intensity: l.intensity,
            shadow_map_size: l.shadow_map_size.unwrap_or(light::DEFAULT_SHADOW_MAP_SIZE),
            cast_shadows: l.cast_shadows.unwrap_or(true),
        };
        light.validate().map_err(|m| self.invalid(ctx.clone(), m))?;
        match &mut light.kind {
            LightKind::Directional { direction } | LightKind::Spot { direction, .. } => {
                *direction = (*direction / direction.abs().max_element()).normalize()
            }
            LightKind::Point { .. } => {}
        }
        Ok(light)
    }
}

/// translate * rotate * scale, with `rotate_deg` applied about world X, then Y, then Z (R = Rz Ry Rx).
pub fn object_transform(translate: Vec3, rotate_deg: Vec3, scale: Vec3) -> Mat4 {
    let r = Quat::from_euler(
        EulerRot::ZYX,
        rotate_deg.z.to_radians(),
        rotate_deg.y.to_radians(),
        rotate_deg.x.to_radians(),
    );
    Mat4::from_scale_rotation_translation(scale, r, translate)
}

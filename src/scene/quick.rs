//! A scene made around one mesh file, for `lucent render --mesh FILE`: the camera frames the
//! mesh, a key light and a rim spot light it, and it gets a Jensen preset material with
//! Gaussians fitted at load time (cached), so a user can look at their own mesh at once.

use std::path::Path;
use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::error::SceneError;
use super::material::{GaussianSpec, Material};
use super::mesh::Mesh;
use super::{Camera, Light, LightKind, Object, Scene};

/// The scene for `mesh`, scaled by `scale` mm per unit, in the Jensen 2001 material `preset`.
pub fn mesh_scene(mesh: &Path, preset: &str, scale: f32) -> Result<Scene, SceneError> {
    let file = mesh.display().to_string();
    if !(scale.is_finite() && scale > 0.0) {
        return Err(SceneError::invalid(
            &file,
            "--scale",
            format!("--scale = {scale} must be a positive number of mm per unit"),
        ));
    }
    let m = Mesh::load_obj(mesh).map_err(|p| SceneError::Mesh {
        file: file.clone(),
        context: "--mesh".into(),
        mesh: mesh.to_path_buf(),
        message: p.0,
    })?;
    let mut material = Material::from_preset("mesh", preset).ok_or_else(|| SceneError::UnknownPreset {
        file: file.clone(),
        material: "--material".into(),
        name: preset.into(),
        valid: crate::profiles::presets::jensen_names().join(", "),
    })?;
    material.gaussians = Some(GaussianSpec::Fit { model: "better-dipole".into(), count: 6 });
    material.resolve_gaussians().map_err(|message| SceneError::invalid(&file, "--material", message))?;

    let transform = Mat4::from_scale(Vec3::splat(scale));
    let b = m.bounds();
    let centre = b.center() * scale;
    let radius = (b.size().length() * 0.5 * scale).max(1e-3);
    let fov: f32 = 30.0;
    let distance = radius / (fov.to_radians() * 0.5).tan() * 1.15;
    let view_dir = Vec3::new(0.35, 0.3, 1.0).normalize();
    let camera = Camera::new(centre + view_dir * distance, centre, fov);
    let rim_pos = centre + Vec3::new(-0.8, 0.6, -1.0).normalize() * (3.0 * radius);
    let lights = vec![
        Light {
            kind: LightKind::Directional { direction: Vec3::new(0.5, -0.6, -0.6).normalize() },
            color: Vec3::new(1.0, 0.97, 0.92),
            intensity: 3.0,
            shadow_map_size: 2048,
            cast_shadows: true,
        },
        Light {
            kind: LightKind::Spot {
                position: rim_pos,
                direction: (centre - rim_pos).normalize(),
                inner_cone_deg: 25.0,
                outer_cone_deg: 35.0,
            },
            color: Vec3::new(0.8, 0.9, 1.0),
            // About 1 at the mesh: E = I / d^2.
            intensity: (3.0 * radius).powi(2),
            shadow_map_size: 1024,
            cast_shadows: true,
        },
    ];
    let name = mesh.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_else(|| "mesh".into());
    let mut scene = Scene {
        name: name.clone(),
        source: Some(mesh.to_path_buf()),
        camera,
        width: 800,
        height: 600,
        materials: vec![material],
        objects: vec![Object {
            name,
            mesh: Arc::new(m),
            transform,
            material: 0,
            map_resolution: 1024,
            mesh_path: Some(mesh.to_path_buf()),
            shape: None,
        }],
        lights,
        ambient: None,
        interreflection: false,
        cluster_threshold: None,
    };
    scene.objects[0].check_extent().map_err(|m| SceneError::invalid(&file, "--scale", m))?;
    // Near and far from the mesh's size (a 1 mm gem and a 10 m statue both fit).
    let aspect = scene.aspect();
    super::framing::apply_clip_range(&mut scene.camera, aspect, &scene.objects, None, None);
    Ok(scene)
}

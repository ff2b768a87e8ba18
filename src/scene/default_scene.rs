//! The built-in default scene: a skin sphere and a warm marble box on a grey ground plane,
//! a key light with shadows and a cooler fill/rim light. Procedural, needs no files.

use super::*;

pub(super) fn build() -> Scene {
    let mut skin = Material::from_preset("skin", "skin1").expect("skin1 is a Jensen preset");
    skin.albedo = Vec3::new(1.0, 0.95, 0.9);
    skin.roughness = 0.45;
    skin.gaussians = Some(GaussianSpec::Preset("skin-deon-2007".into()));
    skin.sog = Some(crate::profiles::presets::skin_deon_2007());

    let mut marble = Material::from_preset("marble", "marble").expect("marble is a Jensen preset");
    marble.albedo = Vec3::new(1.0, 0.9, 0.75);
    marble.eta = 1.5;
    marble.roughness = 0.3;

    // Short mean free path (0.1 mm): looks like a plain diffuse surface.
    let mut ground = Material::new("ground", Vec3::splat(1.0), Vec3::splat(9.0));
    ground.albedo = Vec3::splat(0.6);
    ground.roughness = 0.8;

    let sphere = Shape::Sphere { radius: 30.0, segments: 64 };
    let cube = Shape::Box { size: Vec3::splat(24.0) };
    let floor = Shape::Plane { size_x: 400.0, size_z: 400.0, u_scale: 1.0, v_scale: 1.0, segments: 1 };
    let obj = |name: &str, shape: Shape, transform: Mat4, material: usize, res: u32| Object {
        name: name.into(),
        mesh: Arc::new(shape.mesh()),
        transform,
        material,
        map_resolution: res,
        mesh_path: None,
        shape: Some(shape),
    };
    let objects = vec![
        obj("sphere", sphere, object_transform(Vec3::new(-22.0, 30.0, 0.0), Vec3::ZERO, Vec3::ONE), 0, 1024),
        obj("box", cube, object_transform(Vec3::new(32.0, 12.0, 20.0), Vec3::new(0.0, 30.0, 0.0), Vec3::ONE), 1, 512),
        obj("ground", floor, Mat4::IDENTITY, 2, 512),
    ];
    let lights = vec![
        Light {
            kind: LightKind::Directional { direction: Vec3::new(0.5, -0.8, -0.6).normalize() },
            color: Vec3::new(1.0, 0.97, 0.92),
            intensity: 3.0,
            shadow_map_size: 2048,
            cast_shadows: true,
        },
        Light {
            // Behind and to the right: rim light and light shining through the sphere's edge
            // (a spot, so translucent shadow maps can use it).
            kind: LightKind::Spot {
                position: Vec3::new(90.0, 70.0, -130.0),
                direction: (Vec3::new(-22.0, 30.0, 0.0) - Vec3::new(90.0, 70.0, -130.0)).normalize(),
                inner_cone_deg: 25.0,
                outer_cone_deg: 35.0,
            },
            color: Vec3::new(0.8, 0.9, 1.0),
            // About 0.8 irradiance at the sphere (d ~ 170 mm): I = E d^2.
            intensity: 0.8 * 170.0 * 170.0,
            shadow_map_size: 1024,
            cast_shadows: true,
        },
    ];
    let mut scene = Scene {
        name: "default".into(),
        source: None,
        camera: Camera::new(Vec3::new(0.0, 80.0, 220.0), Vec3::new(5.0, 22.0, 0.0), 30.0),
        width: 800,
        height: 600,
        materials: vec![skin, marble, ground],
        objects,
        lights,
        ambient: None,
        interreflection: false,
        cluster_threshold: None,
    };
    let aspect = scene.aspect();
    framing::apply_clip_range(&mut scene.camera, aspect, &scene.objects, None, None);
    scene
}

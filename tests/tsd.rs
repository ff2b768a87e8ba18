//! Physical tests of texture-space diffusion, in millimetres: the radial profile under a narrow
//! spot matches the material's sum of Gaussians, also with a 2:1 stretched UV layout (and fails
//! without stretch correction), and a uniformly lit plane returns its diffuse albedo.

mod common;

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lucent::profiles::presets::Gaussian;
use lucent::render::{RenderOptions, RenderedImage, Renderer, Technique, TsdMapKind};
use lucent::scene::procedural::Shape;
use lucent::scene::{Camera, Light, LightKind, Material, Object, Scene};

/// A physical (not normalized) set: weights are R_d per channel, variances ~x4 apart.
fn test_gaussians() -> Vec<Gaussian> {
    vec![
        Gaussian { variance: 0.25, weight: Vec3::new(0.20, 0.25, 0.30) },
        Gaussian { variance: 1.0, weight: Vec3::new(0.25, 0.20, 0.15) },
        Gaussian { variance: 4.0, weight: Vec3::new(0.25, 0.15, 0.05) },
    ]
}

const SLAB_MM: f32 = 80.0;
const SPOT_HEIGHT: f32 = 50.0;
const SPOT_INTENSITY: f32 = 25_000.0; // E = I / h^2 = 10 at the centre
const SPOT_OUTER: f32 = 3.0;
const SPOT_INNER: f32 = 1.0;

/// eta = 1 (no Fresnel, no specular), white albedo, no textures: the final diffuse radiance,
/// divided by the exit model's angular factor (`common::divide_exit_model`), is exactly
/// (1/pi) * sum_i w_i (G(v_i) * E)(x).
fn slab_scene(v_scale: f32, light: LightKind, intensity: f32) -> Scene {
    let mut m = Material::new("slab", Vec3::splat(0.01), Vec3::splat(1.0));
    m.eta = 1.0;
    m.roughness = 0.5;
    m.sog = Some(test_gaussians());
    let shape = Shape::Plane { size_x: SLAB_MM, size_z: SLAB_MM, u_scale: 1.0, v_scale, segments: 1 };
    let object = Object {
        name: "slab".into(),
        mesh: Arc::new(shape.mesh()),
        transform: Mat4::IDENTITY,
        material: 0,
        map_resolution: 512,
        mesh_path: None,
        shape: Some(shape),
    };
    let mut camera = Camera::new(Vec3::new(0.0, 200.0, 0.0), Vec3::ZERO, 12.0);
    camera.up = -Vec3::Z;
    Scene {
        name: "tsd-slab".into(),
        source: None,
        camera,
        width: 256,
        height: 256,
        materials: vec![m],
        objects: vec![object],
        lights: vec![Light { kind: light, color: Vec3::ONE, intensity, shadow_map_size: 256, cast_shadows: false }],
        ambient: None,
        interreflection: false,
        cluster_threshold: None,
    }
}

fn spot() -> LightKind {
    LightKind::Spot {
        position: Vec3::new(0.0, SPOT_HEIGHT, 0.0),
        direction: Vec3::new(0.0, -1.0, 0.0),
        inner_cone_deg: SPOT_INNER,
        outer_cone_deg: SPOT_OUTER,
    }
}

fn render(scene: &Scene, stretch_correction: bool) -> RenderedImage {
    let mut o = RenderOptions::for_scene(scene);
    o.technique = Technique::Tsd;
    o.ambient = Vec3::ZERO;
    o.tsd.stretch_correction = stretch_correction;
    let mut img = common::render_validated(scene, o);
    common::divide_exit_model(&mut img, scene, 0, Vec3::Y);
    img
}

/// The world point on the y = 0 plane seen through pixel (x, y).
fn pixel_to_plane(cam: &Camera, w: u32, h: u32, x: u32, y: u32) -> Vec3 {
    let (a, dir) = common::pixel_ray(cam, w, h, x, y);
    a - dir * (a.y / dir.y)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Incident irradiance on the plane from the spot, as the shader computes it: I / d^2 * cone * N.L.
fn spot_irradiance(x: f32, z: f32) -> f32 {
    let d2 = x * x + z * z + SPOT_HEIGHT * SPOT_HEIGHT;
    let c = SPOT_HEIGHT / d2.sqrt();
    SPOT_INTENSITY / d2 * smoothstep(SPOT_OUTER.to_radians().cos(), SPOT_INNER.to_radians().cos(), c) * c
}

/// Expected radiance at distance r from the spot's centre: (1/pi) sum_i w_i (G_i * E)(r),
/// integrated numerically over the spot's support (radius 50 tan 3 deg = 2.6 mm) on a 0.04 mm grid.
fn expected_radiance(r: f32) -> Vec3 {
    let step = 0.04f32;
    let reach = SPOT_HEIGHT * (SPOT_OUTER + 0.1).to_radians().tan();
    let n = (reach / step).ceil() as i32;
    let mut sum = Vec3::ZERO;
    for j in -n..=n {
        for i in -n..=n {
            let (x, z) = (i as f32 * step, j as f32 * step);
            let e = spot_irradiance(x, z);
            if e == 0.0 {
                continue;
            }
            let d2 = (x - r) * (x - r) + z * z;
            for g in test_gaussians() {
                let gv = (-d2 / (2.0 * g.variance)).exp() / (2.0 * std::f32::consts::PI * g.variance);
                sum += g.weight * (gv * e * step * step);
            }
        }
    }
    sum / std::f32::consts::PI
}

/// Mean rendered radiance (RGB) in rings of `bin` mm around the centre, along an axis
/// (`axis` = Some(0): pixels within 1 mm of the x axis, Some(2): of the z axis, None: all).
fn radial_profile(img: &RenderedImage, cam: &Camera, bin: f32, bins: usize, axis: Option<usize>) -> Vec<(f32, Vec3)> {
    let mut acc = vec![(0.0f32, Vec3::ZERO, 0u32); bins];
    for y in 0..img.height {
        for x in 0..img.width {
            let p = pixel_to_plane(cam, img.width, img.height, x, y);
            let off = match axis {
                Some(0) => p.z.abs(),
                Some(_) => p.x.abs(),
                None => 0.0,
            };
            if off > 1.0 {
                continue;
            }
            let r = (p.x * p.x + p.z * p.z).sqrt();
            let b = (r / bin) as usize;
            if b < bins {
                let i = ((y * img.width + x) * 4) as usize;
                let c = Vec3::new(img.hdr_rgba32f[i], img.hdr_rgba32f[i + 1], img.hdr_rgba32f[i + 2]);
                acc[b].0 += r;
                acc[b].1 += c;
                acc[b].2 += 1;
            }
        }
    }
    acc.into_iter().filter(|a| a.2 > 0).map(|(r, c, n)| (r / n as f32, c / n as f32)).collect()
}

/// Compares the profile with the expectation over 0..8 mm (where r R(r) carries most of the
/// energy of these Gaussians: 8 mm is 4 sigma of the widest). Returns the worst error relative
/// to the expected peak.
fn profile_error(profile: &[(f32, Vec3)]) -> (f32, String) {
    let peak = expected_radiance(0.0).max_element();
    let mut worst = 0.0f32;
    let mut report = String::new();
    for (r, got) in profile.iter().filter(|(r, _)| *r <= 8.0) {
        let want = expected_radiance(*r);
        let err = (got - want).abs().max_element() / peak;
        worst = worst.max(err);
        report += &format!(
            "r {r:5.2} mm: got {:.4} {:.4} {:.4}  want {:.4} {:.4} {:.4}  err {:.3}\n",
            got.x, got.y, got.z, want.x, want.y, want.z, err
        );
    }
    (worst, report)
}

/// Tolerance for the radial profiles, relative to the peak radiance: 2.5%. Measured on lavapipe:
/// 0.7% (plain) and about 1% (2:1 stretched UVs) on the reference path (`--tsd-reference`);
/// 1.5% and 2.2% on the optimised path these tests render (its levels are stored at a half to
/// an eighth of the resolution, which moves the rings' averages). What the margin covers: the irradiance map
/// samples the 2.6 mm spot at 0.156 mm texels, the blurs sample with bilinear taps (adding up to
/// 0.25 texel^2 of variance per pass, about 3% of the narrowest Gaussian's variance, ~1% in its
/// peak), 16-bit float maps (0.1%), and 1 mm wide rings of 0.27 mm pixels averaging a profile
/// that falls steeply. Wrong conventions land far outside: blurring by sigma = v instead of
/// sqrt(v) mm gives 6%, exp(-r^2/v) instead of exp(-r^2/2v) halves every variance (>20%).
const PROFILE_TOL: f32 = 0.025;

#[test]
fn spot_profile_matches_sum_of_gaussians() {
    let scene = slab_scene(1.0, spot(), SPOT_INTENSITY);
    let img = render(&scene, true);
    let profile = radial_profile(&img, &scene.camera, 0.5, 20, None);
    let (err, report) = profile_error(&profile);
    eprintln!("{report}plain: error {err:.4}");
    assert!(err < PROFILE_TOL, "radial profile off by {err:.3} of the peak (tolerance {PROFILE_TOL}):\n{report}");
}

#[test]
fn stretched_uvs_give_the_same_profile_in_mm() {
    // v covers [0, 0.5]: the map has half as many texels per mm along v as along u.
    let scene = slab_scene(0.5, spot(), SPOT_INTENSITY);
    let img = render(&scene, true);
    for axis in [0, 2] {
        let profile = radial_profile(&img, &scene.camera, 0.5, 20, Some(axis));
        let (err, report) = profile_error(&profile);
        eprintln!("stretched, axis {axis}: error {err:.4}");
        assert!(
            err < PROFILE_TOL,
            "axis {axis}: profile off by {err:.3} of the peak with stretch correction:\n{report}"
        );
    }
    // Without stretch correction the blurs use the atlas's mean texel size, which is wrong in
    // both directions here, so at least one axis must fail the same tolerance.
    let img = render(&scene, false);
    let worst = [0, 2].map(|axis| profile_error(&radial_profile(&img, &scene.camera, 0.5, 20, Some(axis))).0);
    eprintln!("without stretch correction: errors {worst:?}");
    assert!(
        worst.iter().any(|e| *e > PROFILE_TOL),
        "without stretch correction the profile should be wrong, errors {worst:?}"
    );
}

#[test]
fn uniformly_lit_plane_returns_its_diffuse_albedo() {
    // Directional light at normal incidence, E = 2: the blur chain must conserve energy, so the
    // radiance is E * sum(w) / pi. Tolerance 1%: 16-bit float maps hold about 3 significant
    // digits (0.05% per level) and the plane's centre is far (>= 30 mm) from its border, where
    // dilated gutter texels could leak in.
    let e = 2.0;
    let scene = slab_scene(1.0, LightKind::Directional { direction: Vec3::new(0.0, -1.0, 0.0) }, e);
    let img = render(&scene, true);
    let total: Vec3 = test_gaussians().iter().map(|g| g.weight).sum();
    let (w, h) = (img.width, img.height);
    for (x, y) in [(w / 2, h / 2), (w / 4, h / 3), (3 * w / 4, 2 * h / 3)] {
        let i = ((y * w + x) * 4) as usize;
        let got =
            Vec3::new(img.hdr_rgba32f[i], img.hdr_rgba32f[i + 1], img.hdr_rgba32f[i + 2]) * std::f32::consts::PI / e;
        let rel = ((got - total) / total).abs().max_element();
        assert!(rel < 0.01, "pixel ({x},{y}): albedo {got:?}, expected {total:?} (rel. error {rel:.4})");
    }
    // And every blurred level holds the same uniform irradiance.
    let ctx = common::validated_context();
    let mut o = RenderOptions::for_scene(&scene);
    o.technique = Technique::Tsd;
    o.ambient = Vec3::ZERO;
    let mut r = Renderer::new(&ctx, &scene, o).unwrap();
    r.render().unwrap();
    for l in 0..3 {
        let (res, px) = r.read_tsd_map(0, TsdMapKind::Level(l)).unwrap();
        let c = ((res / 2 * res + res / 2) * 4) as usize;
        assert!((px[c] - e).abs() / e < 0.005, "level {l}: centre irradiance {} != {e}", px[c]);
    }
}

//! The Mitsuba round trip against closed forms (CI-sized): `lucent export-mitsuba`, then
//! `tools/reference.py` (Mitsuba 3 from the tools venv, which tools/setup.sh installs), then:
//!
//! - a Lambertian plane under each light type: the reference matches the analytic radiance
//!   `albedo / pi * E(x)`, and so does Lucent's baseline render of the same scene;
//! - a thick slab of marble and one of skin (grey, red-channel coefficients) under a directional
//!   light at normal and at oblique incidence: the reference's radiance matches the shaders'
//!   boundary model (Fresnel entry with the medium's oblique gain, exit shape) around R, the total
//!   diffuse reflectance (single + multiple scattering) from Lucent's own Monte Carlo.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::Vec3;
use lucent::profiles::mc::{simulate, McConfig};
use lucent::render::{RenderOptions, Technique};
use lucent::scene::{LoadOptions, Scene};

fn python() -> PathBuf {
    let p = common::repo().join(".venv/bin/python");
    assert!(
        p.is_file(),
        "{} not found: run `bash tools/setup.sh` (it installs Mitsuba into the tools venv)",
        p.display()
    );
    p
}

fn scratch(name: &str) -> PathBuf {
    let d = common::output_dir().join("mitsuba").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes the scene, exports it and renders the reference; returns the scene and the reference.
fn reference(dir: &Path, toml: &str, spp: u32) -> (Scene, Vec<f32>, Vec<f32>) {
    let scene_path = dir.join("scene.toml");
    std::fs::write(&scene_path, toml).unwrap();
    let xml = dir.join("scene.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_lucent"))
        .arg("export-mitsuba")
        .arg(&scene_path)
        .arg("-o")
        .arg(&xml)
        .output()
        .unwrap();
    assert!(out.status.success(), "export-mitsuba: {}", String::from_utf8_lossy(&out.stderr));
    let exr = dir.join("ref.exr");
    let out = Command::new(python())
        .arg(common::repo().join("tools/reference.py"))
        .arg(&xml)
        .arg("-o")
        .arg(&exr)
        .arg("--spp")
        .arg(spp.to_string())
        .arg("--seeds")
        .arg("2")
        .arg("--quiet")
        .env(
            "DRJIT_LIBLLVM_PATH",
            std::env::var("DRJIT_LIBLLVM_PATH").unwrap_or("/usr/lib/x86_64-linux-gnu/libLLVM-19.so".into()),
        )
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "reference.py: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let load = |p: &Path| image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgba32f().into_raw();
    let scene = Scene::load(&scene_path, &LoadOptions::default()).unwrap();
    (scene, load(&exr), load(&dir.join("ref.noise.exr")))
}

/// Lucent's baseline render of `scene` with the ambient term off, as the exported scene has none.
fn baseline(scene: &Scene) -> lucent::render::RenderedImage {
    let mut o = RenderOptions::for_scene(scene);
    o.technique = Technique::Baseline;
    o.ambient = Vec3::ZERO;
    common::render_validated(scene, o)
}

fn px(img: &[f32], w: u32, x: u32, y: u32) -> Vec3 {
    let i = ((y * w + x) * 4) as usize;
    Vec3::new(img[i], img[i + 1], img[i + 2])
}

/// The world point on the y = 0 plane seen through the centre of pixel (x, y).
fn plane_point(scene: &Scene, x: u32, y: u32) -> Vec3 {
    let (a, dir) = common::pixel_ray(&scene.camera, scene.width, scene.height, x, y);
    a - dir * (a.y / dir.y)
}

const PLANE: &str = r#"
ambient = [0.0, 0.0, 0.0]
[camera]
position = [0.0, 300.0, 0.0]
target = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov_y = 20.0
[output]
width = 24
height = 24
[[material]]
name = "floor"
diffuse = [0.5, 0.5, 0.5]
[[object]]
name = "plane"
shape = { type = "plane", size_x = 400.0, size_z = 400.0 }
material = "floor"
"#;

/// Analytic irradiance of the plane at x for each light of the test.
fn irradiance(light: &str, x: Vec3) -> f32 {
    match light {
        // E = 2 at normal incidence, arriving 30 degrees off the normal.
        "directional" => 2.0 * 30f32.to_radians().cos(),
        "point" | "spot" => {
            let p = Vec3::new(20.0, 150.0, -10.0);
            let d = p - x;
            5.0e4 * (d.y / d.length()) / d.length_squared()
        }
        _ => unreachable!(),
    }
}

fn light_table(light: &str) -> &'static str {
    match light {
        "directional" => "[[light]]\ntype = \"directional\"\ndirection = [0.5, -0.8660254, 0.0]\nintensity = 2.0\ncast_shadows = false\n",
        "point" => "[[light]]\ntype = \"point\"\nposition = [20.0, 150.0, -10.0]\nintensity = 5.0e4\ncast_shadows = false\n",
        // The view lies inside the inner cone, where both renderers give the full intensity.
        "spot" => "[[light]]\ntype = \"spot\"\nposition = [20.0, 150.0, -10.0]\ndirection = [0.0, -1.0, 0.0]\ninner_cone_deg = 40.0\nouter_cone_deg = 45.0\nintensity = 5.0e4\ncast_shadows = false\n",
        _ => unreachable!(),
    }
}

/// Each light type in mm and W: the reference within 1 % of albedo/pi E(x) per pixel (Mitsuba
/// integrates each pixel with a box filter: E changes by under 0.3 % across a 6 mm pixel here;
/// direct light from a delta light has no other noise), and Lucent's baseline within 0.5 %
/// (it evaluates the same closed form at the pixel centre; 16-bit float target: 0.05 %).
#[test]
fn lambertian_plane_under_each_light_matches_the_closed_form() {
    for light in ["directional", "point", "spot"] {
        let dir = scratch(&format!("plane-{light}"));
        let (scene, refimg, _) = reference(&dir, &format!("{PLANE}{}", light_table(light)), 16);
        let lucent = baseline(&scene);
        let (w, h) = (scene.width, scene.height);
        let (mut worst_ref, mut worst_lucent) = (0.0f32, 0.0f32);
        for y in 0..h {
            for x in 0..w {
                let want = 0.5 / std::f32::consts::PI * irradiance(light, plane_point(&scene, x, y));
                let r = px(&refimg, w, x, y);
                let l = px(&lucent.hdr_rgba32f, w, x, y);
                worst_ref = worst_ref.max(((r - Vec3::splat(want)) / want).abs().max_element());
                worst_lucent = worst_lucent.max(((l - Vec3::splat(want)) / want).abs().max_element());
            }
        }
        eprintln!("{light}: reference within {:.3} %, Lucent within {:.3} %", 100.0 * worst_ref, 100.0 * worst_lucent);
        assert!(worst_ref < 0.01, "{light}: the reference is off the closed form by {:.2} %", 100.0 * worst_ref);
        assert!(
            worst_lucent < 0.005,
            "{light}: Lucent's baseline is off the closed form by {:.2} %",
            100.0 * worst_lucent
        );
    }
}

/// The shaders' exit factor (glsl/common/sss.glsl), red channel: the Fresnel-shaped exit times
/// the medium's oblique gain, normalised.
fn exit_factor(m: &lucent::profiles::Material, cos_o: f64) -> f64 {
    use lucent::profiles::oblique;
    oblique::exit_factor(oblique::slopes(m), m.eta, 1.0, cos_o as f32).x as f64
}

/// A thick slab (400 x 400 x 120 mm: semi-infinite for these media) under a directional light:
/// the reference's mean radiance over the centre pixels matches
/// `(1 - F(theta_f)) gain(theta_i) R E cos(theta_i) exit(theta_o) / pi` (glsl/common/sss.glsl),
/// R the total reflectance from Lucent's own Monte Carlo at normal incidence, theta_f the rough
/// boundary's entry angle (`fresnel::rough_entry_cosine`). Marble and skin lit at normal
/// incidence and seen 30 degrees off the normal; skin lit and seen at 75 degrees, where the
/// oblique gain matters (without it, entry and exit, the model is 9.7 % low there; with it
/// 0.8 %); and skin lit at 81.4 degrees (cos 0.15) through a GGX alpha 0.05 boundary, where the
/// smooth Fresnel lets in 5.5 % too little (the rough entry: 0.5 %). Tolerance: 2.5 % plus three
/// standard errors of the reference's mean. What the
/// 2.5 % holds: the gain's table and linear form (1 %, `profiles::oblique`), the exit shape (the
/// model is within 1 % of references at 0-75 degrees in and out for skin1's red channel), the
/// GGX boundary's energy loss (0.4-0.5 % at alpha 0.01, under 2 % at 0.05: REFERENCE.md), the
/// rough entry's fit (1 % at cos 0.15 and alpha 0.05), Lucent's Monte Carlo (0.1 % standard error
/// at 2e5 photons) and its radial cut at r_max. The oblique cases render 16x16 pixels so their
/// standard errors (0.5-0.6 %) leave the missing gain and the smooth entry outside the tolerance.
#[test]
fn thick_slabs_reflect_what_the_monte_carlo_gives() {
    let cases = [
        ("marble", 0.0021f32, 2.19f32, 1.5f32, 0.1f32, 0.0f32, 30.0f32, 96u32, 8u32),
        ("skin", 0.032, 0.74, 1.5, 0.1, 0.0, 30.0, 64, 8),
        ("skin-oblique", 0.032, 0.74, 1.4, 0.1, 75.0, 75.0, 128, 16),
        ("skin-grazing", 0.032, 0.74, 1.4, 0.2236, 81.37, 30.0, 128, 16),
    ];
    for (name, sigma_a, sigma_s, eta, roughness, light_deg, view_deg, spp, size) in cases {
        let (li, vo) = (light_deg.to_radians(), view_deg.to_radians());
        // Camera and light on the same side (-x), in the x-y plane; the slab's top face is y = 0.
        let (cx, cy) = (-400.0 * vo.sin(), 400.0 * vo.cos());
        let (lx, ly) = (li.sin(), -li.cos());
        let fov = 0.5 * size as f32;
        let toml = format!(
            r#"
ambient = [0.0, 0.0, 0.0]
[camera]
position = [{cx}, {cy}, 0.001]
target = [0.0, 0.0, 0.0]
fov_y = {fov}
[output]
width = {size}
height = {size}
[[material]]
name = "m"
sigma_a = [{sigma_a}, {sigma_a}, {sigma_a}]
sigma_s_prime = [{sigma_s}, {sigma_s}, {sigma_s}]
eta = {eta}
roughness = {roughness}
[[object]]
name = "slab"
shape = {{ type = "slab", size_x = 600.0, size_z = 600.0, thickness = 120.0 }}
material = "m"
translate = [0.0, -120.0, 0.0]
[[light]]
type = "directional"
direction = [{lx}, {ly}, 0.0]
intensity = 1.0
cast_shadows = false
"#
        );
        let dir = scratch(&format!("slab-{name}"));
        let (scene, refimg, noise) = reference(&dir, &toml, spp);
        let m = scene.materials[0].physical();
        let cfg = McConfig { photons: 200_000, r_max: 60.0, bins: 60, seed: 7, ..Default::default() };
        let mc = simulate(&m, &cfg).unwrap();
        let r_total = (mc.total_multiple + mc.total_single).x as f64;
        let cos_i = li.cos();
        let alpha = (roughness * roughness) as f64;
        let cos_f = lucent::profiles::fresnel::rough_entry_cosine(cos_i as f64, alpha);
        let entry = (1.0 - lucent::profiles::fresnel::dielectric(cos_f, 1.0, eta as f64))
            * lucent::profiles::oblique::factor(lucent::profiles::oblique::slopes(&m), eta, cos_i).x as f64;
        let want = entry * r_total * cos_i as f64 * exit_factor(&m, vo.cos() as f64) / std::f64::consts::PI;
        let (w, h) = (scene.width, scene.height);
        let (mut sum, mut var, mut n) = (0.0f64, 0.0f64, 0.0f64);
        for y in 2..h - 2 {
            for x in 2..w - 2 {
                sum += px(&refimg, w, x, y).x as f64;
                var += (px(&noise, w, x, y).x as f64).powi(2);
                n += 1.0;
            }
        }
        let (mean, se) = (sum / n, var.sqrt() / n);
        let rel = (mean - want).abs() / want;
        eprintln!(
            "{name}: reference {mean:.5} +- {se:.5}, Monte Carlo x boundary model {want:.5} ({:+.2} %)",
            100.0 * (mean / want - 1.0)
        );
        assert!(rel < 0.025 + 3.0 * se / want, "{name}: reference {mean:.5} +- {se:.5} vs model {want:.5}");
    }
}

/// The specular lobe alone, against Mitsuba's `roughdielectric`: a plane of absorbing medium
/// (single-scattering albedo 5e-4, and Lucent's albedo 0, so nothing scatters back out) under a
/// directional light at 55 degrees, seen at the mirror angle, so the highlight's v.h is about
/// cos 55 = 0.57. There Schlick's approximation is 23 % below the exact Fresnel reflectance for
/// eta 1.4, which Mitsuba uses. What the tolerances hold besides the reference's noise: Lucent's
/// height-correlated Smith term against Mitsuba's separable one (0.1 % at these angles for GGX
/// alpha 0.25) and evaluating at the pixel centre instead of over its box (under 0.5 % for this
/// broad lobe), so 0.6 %. The mean over the image within 1 % (its standard error is about
/// 0.03 %), and each pixel within 0.6 % plus five of its standard errors (the largest is 0.8 %
/// at 2 x 64 spp; five keeps a chance failure among 576 pixels below 1e-3).
#[test]
fn a_rough_boundary_reflects_what_the_path_tracer_reflects() {
    let toml = r#"
ambient = [0.0, 0.0, 0.0]
[camera]
position = [245.7, 172.1, 0.0]
target = [0.0, 0.0, 0.0]
fov_y = 20.0
[output]
width = 24
height = 24
[[material]]
name = "absorbing"
sigma_a = [20.0, 20.0, 20.0]
sigma_s_prime = [0.01, 0.01, 0.01]
albedo = [0.0, 0.0, 0.0]
eta = 1.4
roughness = 0.5
[[object]]
name = "plane"
shape = { type = "plane", size_x = 400.0, size_z = 400.0 }
material = "absorbing"
[[light]]
type = "directional"
direction = [0.81915204, -0.57357644, 0.0]
intensity = 2.0
cast_shadows = false
"#;
    let dir = scratch("specular-lobe");
    let (scene, refimg, noise) = reference(&dir, toml, 64);
    let lucent = baseline(&scene);
    let (w, h) = (scene.width, scene.height);
    let (mut sum_l, mut sum_r, mut worst) = (0.0f64, 0.0f64, 0.0f32);
    for y in 0..h {
        for x in 0..w {
            let r = px(&refimg, w, x, y).x;
            let l = px(&lucent.hdr_rgba32f, w, x, y).x;
            let se = px(&noise, w, x, y).x;
            // The lobe covers the whole image: its dimmest corner is a quarter of its peak.
            assert!(r > 0.05, "pixel ({x}, {y}): the reference's highlight is {r}, not the lobe");
            assert!(se < 0.015 * r, "pixel ({x}, {y}): the reference is too noisy for the test: {se} of {r}");
            let off = (l - r).abs();
            assert!(
                off < 0.006 * r + 5.0 * se,
                "pixel ({x}, {y}): Lucent's specular {l} against the path tracer's {r} +- {se}"
            );
            worst = worst.max(off / r);
            sum_l += l as f64;
            sum_r += r as f64;
        }
    }
    let mean = sum_l / sum_r;
    eprintln!("specular lobe: Lucent's mean {mean:.4} of the path tracer's, worst pixel {:.2} % off", 100.0 * worst);
    assert!((mean - 1.0).abs() < 0.01, "Lucent's specular lobe is {mean:.4} of the path tracer's");
}

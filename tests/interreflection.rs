//! Interreflection (`render::bounce`) against closed forms, through the whole renderer with
//! validation on: a Lambertian floor beside a lit Lambertian wall, where the floor sees only
//! the wall's light.

mod common;

use glam::{Vec3, Vec4};
use lucent::render::{RenderOptions, Technique};
use lucent::scene::{LoadOptions, Scene};

const WALL_H: f32 = 100.0;
const WALL_W: f32 = 300.0;
const FLOOR_ALBEDO: f32 = 0.5;
const WALL_ALBEDO: [f32; 3] = [0.8, 0.4, 0.2];
const E_WALL: f32 = 2.0;

/// The floor: x from 0 to 300 mm, z across the wall's width, normal +Y, in 5 mm quads. The
/// wall: x = 0, y from 0 to 100 mm, facing +X. A directional light along -X lights the wall
/// at normal incidence and grazes the floor (n.l = 0): the floor's only light is the wall's.
fn scene(interreflection: bool) -> Scene {
    let text = format!(
        r#"
interreflection = {interreflection}
ambient = [0, 0, 0]
[camera]
position = [150.0, 700.0, 0.0]
target = [150.0, 0.0, 0.0]
up = [1.0, 0.0, 0.0]
fov_y = 30.0
[output]
width = 128
height = 128
[[material]]
name = "floor"
diffuse = [{FLOOR_ALBEDO}, {FLOOR_ALBEDO}, {FLOOR_ALBEDO}]
[[material]]
name = "wall"
diffuse = [{}, {}, {}]
[[object]]
name = "floor"
shape = {{ type = "plane", size_x = 300.0, size_z = {WALL_W}, segments = 60 }}
material = "floor"
translate = [150.0, 0.0, 0.0]
[[object]]
name = "wall"
shape = {{ type = "plane", size_x = {WALL_H}, size_z = {WALL_W}, segments = 60 }}
material = "wall"
rotate_deg = [0.0, 0.0, -90.0]
translate = [0.0, {}, 0.0]
[[light]]
type = "directional"
direction = [-1.0, 0.0, 0.0]
intensity = {E_WALL}
"#,
        WALL_ALBEDO[0],
        WALL_ALBEDO[1],
        WALL_ALBEDO[2],
        WALL_H / 2.0
    );
    Scene::from_toml_str(&text, std::path::Path::new("floor-and-wall.toml"), &LoadOptions::default()).unwrap()
}

/// The form factor from a floor element at (x, 0, z0) to the wall: the integral of
/// x y / (pi r^4) over the wall's rectangle (midpoint rule, fine grid).
fn form_factor(x: f32, z0: f32) -> f32 {
    let (ny, nz) = (200, 400);
    let (x, z0, h, w) = (x as f64, z0 as f64, WALL_H as f64, WALL_W as f64);
    let mut sum = 0.0;
    for iy in 0..ny {
        let y = (iy as f64 + 0.5) * h / ny as f64;
        for iz in 0..nz {
            let z = -w / 2.0 + (iz as f64 + 0.5) * w / nz as f64 - z0;
            let r2 = x * x + y * y + z * z;
            sum += x * y / (std::f64::consts::PI * r2 * r2);
        }
    }
    (sum * (h / ny as f64) * (w / nz as f64)) as f32
}

/// Floor points (x, 0, z) sampled across the wall's middle, |z| <= 60 mm.
const ZS: std::ops::RangeInclusive<i32> = -12..=12;

/// Mean HDR radiance of the pixels where the floor points (x, 0, z) land, z in ZS * 5 mm.
fn floor_radiance(scene: &Scene, hdr: &[f32], x: f32) -> Vec3 {
    let (w, h) = (scene.width as usize, scene.height as usize);
    let vp = scene.camera.view_proj(w as f32 / h as f32);
    let mut sum = Vec3::ZERO;
    let mut n = 0;
    for k in ZS {
        let c = vp * Vec4::new(x, 0.0, k as f32 * 5.0, 1.0);
        let ndc = c.truncate() / c.w;
        let px = (((ndc.x * 0.5 + 0.5) * w as f32) as usize).min(w - 1);
        let py = (((ndc.y * 0.5 + 0.5) * h as f32) as usize).min(h - 1); // Vulkan clip space: y down
        let i = (py * w + px) * 4;
        sum += Vec3::new(hdr[i], hdr[i + 1], hdr[i + 2]);
        n += 1;
    }
    sum / n as f32
}

#[test]
fn a_floor_beside_a_lit_wall_gets_the_walls_light_by_its_form_factor() {
    let options = |s: &Scene| RenderOptions { technique: Technique::Baseline, ..RenderOptions::for_scene(s) };
    let on = scene(true);
    let img = common::render_validated(&on, options(&on));
    let off = scene(false);
    let dark = common::render_validated(&off, options(&off));
    if let Ok(dir) = std::env::var("LUCENT_TEST_DUMP") {
        image::RgbaImage::from_raw(on.width, on.height, img.ldr_rgba8.clone())
            .unwrap()
            .save(format!("{dir}/floor-wall.png"))
            .unwrap();
    }
    let m_wall = Vec3::from(WALL_ALBEDO) * E_WALL;
    for x in [15.0, 30.0, 50.0, 80.0, 120.0] {
        let ff = ZS.map(|k| form_factor(x, k as f32 * 5.0)).sum::<f32>() / ZS.count() as f32;
        let want = FLOOR_ALBEDO / std::f32::consts::PI * m_wall * ff;
        let got = floor_radiance(&on, &img.hdr_rgba32f, x);
        // Each vertex's bounce light comes from 144 stratified rays: a few per cent of noise
        // where the wall fills a tenth to a half of the floor's hemisphere (the form factor
        // here is 0.10-0.42). The 25 pixels span about 25 vertices, whose noise averages to
        // about 1 %; the light varies linearly between vertices 5 mm apart, which a curve this
        // smooth barely notices. Measured: 0.4-1.9 %. 5 % is over twice the worst.
        let rel = ((got - want) / want).abs().max_element();
        assert!(rel < 0.05, "floor {x} mm from the wall: radiance {got} against the form factor's {want} ({rel:.3})");
        // Without interreflection the floor gets no light at all.
        let none = floor_radiance(&off, &dark.hdr_rgba32f, x);
        assert!(
            none.max_element() < want.min_element() * 0.01,
            "floor {x} mm from the wall without interreflection: {none}"
        );
    }
}

/// The bounce light follows `set_lights`: after the wall's light is turned up, two frames (one
/// per frame slot, each with its own copy of the bounce buffer) equal a renderer made with the
/// brighter light; turned back, they equal the first render again.
#[test]
fn the_bounce_light_follows_moved_lights_in_every_frame_slot() {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let scene = scene(true);
    let o = RenderOptions { technique: Technique::Baseline, ..RenderOptions::for_scene(&scene) };
    let mut live = lucent::render::Renderer::new(&ctx, &scene, o.clone()).unwrap();
    let first = live.render().unwrap();
    let mut brighter = scene.lights.clone();
    brighter[0].intensity *= 2.0;
    live.set_lights(&brighter).unwrap();
    let mut fresh_scene = scene.clone();
    fresh_scene.lights = brighter.clone();
    let expected = lucent::render::Renderer::new(&ctx, &fresh_scene, o).unwrap().render().unwrap();
    let x = 30.0;
    let (a, b) = (floor_radiance(&scene, &first.hdr_rgba32f, x), floor_radiance(&scene, &expected.hdr_rgba32f, x));
    assert!((b - 2.0 * a).abs().max_element() < 1e-3 * b.max_element(), "twice the light: {a} -> {b}");
    for slot in 0..2 {
        let after = live.render().unwrap();
        assert!(
            after.hdr_rgba32f == expected.hdr_rgba32f,
            "frame {slot} after set_lights differs from a fresh renderer"
        );
    }
    live.set_lights(&scene.lights).unwrap();
    for slot in 0..2 {
        assert!(live.render().unwrap().hdr_rgba32f == first.hdr_rgba32f, "frame {slot} after setting the lights back");
    }
    drop(live);
    drop(ctx);
    let msgs = log.messages();
    assert!(msgs.is_empty(), "{} validation message(s):\n{}", msgs.len(), msgs.join("\n"));
}

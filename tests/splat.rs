//! Splatting (flat and hierarchical) against closed forms in millimetres: energy, the radial
//! profile under a narrow spot, and a uniformly lit plane. Validation on.

mod common;

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lucent::profiles::presets::Gaussian;
use lucent::render::{RenderOptions, RenderedImage, Renderer, Technique};
use lucent::scene::{Camera, Light, LightKind, Material, Object, Scene, Shape};

fn test_gaussians() -> Vec<Gaussian> {
    vec![
        Gaussian { variance: 0.25, weight: Vec3::new(0.20, 0.25, 0.30) },
        Gaussian { variance: 1.0, weight: Vec3::new(0.25, 0.20, 0.15) },
        Gaussian { variance: 4.0, weight: Vec3::new(0.25, 0.15, 0.05) },
    ]
}

fn total_weight() -> Vec3 {
    test_gaussians().iter().map(|g| g.weight).sum()
}

const SLAB_MM: f32 = 80.0;
const SPOT_HEIGHT: f32 = 50.0;
const SPOT_INTENSITY: f32 = 25_000.0; // E = I / h^2 = 10 at the centre
const SPOT_OUTER: f32 = 3.0;
const SPOT_INNER: f32 = 1.0;

/// eta = 1 (no Fresnel, no specular), white albedo: the splatted exitance is exactly
/// sum_i w_i (G(v_i) * E)(x) for the plane's irradiance E.
fn slab_scene(light: LightKind, intensity: f32) -> Scene {
    let mut m = Material::new("slab", Vec3::splat(0.01), Vec3::splat(1.0));
    m.eta = 1.0;
    m.roughness = 0.5;
    m.sog = Some(test_gaussians());
    let shape = Shape::Plane { size_x: SLAB_MM, size_z: SLAB_MM, u_scale: 1.0, v_scale: 1.0, segments: 1 };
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
        name: "splat-slab".into(),
        source: None,
        camera,
        width: 256,
        height: 256,
        materials: vec![m],
        objects: vec![object],
        lights: vec![Light { kind: light, color: Vec3::ONE, intensity, shadow_map_size: 256, cast_shadows: true }],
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

fn options(scene: &Scene, technique: Technique) -> RenderOptions {
    let mut o = RenderOptions::for_scene(scene);
    o.technique = technique;
    o.ambient = Vec3::ZERO;
    // 64^2 light-view texels over the spot's frustum (0.12 mm at the plane): ~1500 samples.
    o.splat.resolution = Some(64);
    o
}

/// The rendered image, the exitance (RGBA f32 per pixel) and the samples' total flux. With
/// eta = 1 and a white albedo the radiance is the exitance / pi times the exit model's angular
/// factor (`common::divide_exit_model`, 0.95-0.96 towards this camera: no Fresnel, and no
/// specular towards a camera above a light from above), so the exitance is read from the final
/// image, divided by that factor at each pixel's view angle: it holds both resolutions of
/// hierarchical splatting. The spot's light arrives within 3 degrees of the normal, where the
/// entry gain differs from 1 by under 0.1 %.
fn render(scene: &Scene, technique: Technique) -> (RenderedImage, Vec<f32>, Vec3) {
    render_sized(scene, technique, scene.width)
}

/// `render` at `size` x `size` pixels.
fn render_sized(scene: &Scene, technique: Technique, size: u32) -> (RenderedImage, Vec<f32>, Vec3) {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let out = {
        let mut o = options(scene, technique);
        (o.width, o.height) = (size, size);
        let mut r = Renderer::new(&ctx, scene, o).unwrap();
        let mut img = r.render().unwrap();
        common::divide_exit_model(&mut img, scene, 0, Vec3::Y);
        let accum: Vec<f32> = img.hdr_rgba32f.iter().map(|v| v * std::f32::consts::PI).collect();
        let (_, _, flux) = r.read_image("tsm[0].flux").unwrap();
        let total = flux.chunks(4).fold(Vec3::ZERO, |a, t| a + Vec3::new(t[0], t[1], t[2]));
        (img, accum, total)
    };
    drop(ctx);
    let msgs = log.messages();
    assert!(msgs.is_empty(), "{}", msgs.join("\n"));
    out
}

/// The world point on the y = 0 plane seen through pixel (x, y).
fn pixel_to_plane(cam: &Camera, w: u32, h: u32, x: u32, y: u32) -> Vec3 {
    let (a, dir) = common::pixel_ray(cam, w, h, x, y);
    a - dir * (a.y / dir.y)
}

/// Each pixel's area on the plane (mm^2), from its neighbours' plane points.
fn pixel_area(cam: &Camera, w: u32, h: u32, x: u32, y: u32) -> f32 {
    let p = pixel_to_plane(cam, w, h, x, y);
    let px = pixel_to_plane(cam, w, h, x + 1, y);
    let py = pixel_to_plane(cam, w, h, x, y + 1);
    (px - p).cross(py - p).length()
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Irradiance on the plane from the spot, as the shaders compute it: I / d^2 * cone * N.L.
fn spot_irradiance(x: f32, z: f32) -> f32 {
    let d2 = x * x + z * z + SPOT_HEIGHT * SPOT_HEIGHT;
    let c = SPOT_HEIGHT / d2.sqrt();
    SPOT_INTENSITY / d2 * smoothstep(SPOT_OUTER.to_radians().cos(), SPOT_INNER.to_radians().cos(), c) * c
}

/// Expected exitance at distance r from the spot's centre: sum_i w_i (G_i * E)(r), integrated
/// numerically over the spot's support (radius 2.6 mm) on a 0.04 mm grid.
fn expected_exitance(r: f32) -> Vec3 {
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
    sum
}

fn exitance_at(accum: &[f32], w: u32, x: u32, y: u32) -> Vec3 {
    let i = ((y * w + x) * 4) as usize;
    Vec3::new(accum[i], accum[i + 1], accum[i + 2])
}

/// Energy: the exitance integrated over the plane equals sum(w) times the flux of the samples.
/// Tolerance 1.5 %: the light-view flux is stored in 16-bit floats (0.05 % per sample), the
/// Gaussians are cut at 1 % of their peak and renormalised exactly, the pixels (0.16 mm) sample
/// Gaussians of at least 0.5 mm sigma (Poisson-summation error below 1e-6), and the spot and its
/// 4 sigma = 8 mm reach lie far inside the 80 mm plane and the 42 mm view. A splat that lost its
/// Gaussians' normalisation or counted a sample twice (a cut that is not a partition) is off by
/// far more.
const ENERGY_TOL: f32 = 0.015;

fn check_energy(technique: Technique) {
    check_energy_sized(technique, 256, ENERGY_TOL);
}

fn check_energy_sized(technique: Technique, size: u32, tol: f32) {
    let scene = slab_scene(spot(), SPOT_INTENSITY);
    let (img, accum, flux) = render_sized(&scene, technique, size);
    let (w, h) = (img.width, img.height);
    let mut sum = Vec3::ZERO;
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            sum += exitance_at(&accum, w, x, y) * pixel_area(&scene.camera, w, h, x, y);
        }
    }
    let want = total_weight() * flux;
    let rel = ((sum - want) / want).abs().max_element();
    eprintln!("{technique:?} at {size}^2: splatted flux {sum:?} W, samples' flux x sum(w) {want:?} W");
    assert!(
        rel < tol,
        "{technique:?}: splatted flux {sum:?} W, samples' flux x sum(w) {want:?} W (rel. error {rel:.4})"
    );
}

#[test]
fn flat_splats_conserve_the_samples_energy() {
    check_energy(Technique::Splat);
}

#[test]
fn hierarchical_splats_conserve_the_samples_energy() {
    check_energy(Technique::SplatHier);
}

/// Radial exitance under the narrow spot against the sum of Gaussians convolved with the spot,
/// over 0..8 mm (4 sigma of the widest Gaussian), relative to the peak. Tolerance: flat 3 %,
/// hierarchical 5 %. Flat: the 0.12 mm samples each widen their Gaussians by their texel
/// (area / 12 of variance, < 1 % of the narrowest), 16-bit flux, 1 mm rings of 0.16 mm pixels
/// averaging a steep profile. Hierarchical adds the clusters' moment-matched spread (at most
/// half the threshold's share of a Gaussian's variance where a cluster is accepted, second order
/// in the profile) and the half-resolution accumulation of the widest Gaussian, upsampled.
/// exp(-r^2 / v) instead of exp(-r^2 / 2v) halves every variance and lands far outside.
fn check_profile(technique: Technique, tol: f32) {
    check_profile_sized(technique, 256, tol);
}

fn check_profile_sized(technique: Technique, size: u32, tol: f32) {
    let scene = slab_scene(spot(), SPOT_INTENSITY);
    let (img, accum, _) = render_sized(&scene, technique, size);
    let (w, h) = (img.width, img.height);
    let bin = 1.0f32;
    let mut acc = vec![(0.0f32, Vec3::ZERO, 0u32); 9];
    for y in 0..h {
        for x in 0..w {
            let p = pixel_to_plane(&scene.camera, w, h, x, y);
            let r = (p.x * p.x + p.z * p.z).sqrt();
            let b = (r / bin) as usize;
            if b < acc.len() {
                acc[b].0 += r;
                acc[b].1 += exitance_at(&accum, w, x, y);
                acc[b].2 += 1;
            }
        }
    }
    let peak = expected_exitance(0.0).max_element();
    let mut worst = 0.0f32;
    let mut report = String::new();
    for (r, m, n) in acc.into_iter().filter(|a| a.2 > 0) {
        let (r, got) = (r / n as f32, m / n as f32);
        let want = expected_exitance(r);
        let err = (got - want).abs().max_element() / peak;
        worst = worst.max(err);
        report += &format!("r {r:5.2} mm: got {got:.4} want {want:.4} err {err:.3}\n");
    }
    eprintln!("{technique:?} at {size}^2:\n{report}");
    assert!(worst < tol, "{technique:?}: radial exitance off by {worst:.3} of the peak (tolerance {tol}):\n{report}");
}

#[test]
fn flat_splat_profile_in_mm_matches_the_gaussians() {
    check_profile(Technique::Splat, 0.03);
}

#[test]
fn hierarchical_splat_profile_in_mm_matches_the_gaussians() {
    check_profile(Technique::SplatHier, 0.05);
}

/// The near field alone: at 64 x 64 the pixels are 0.66 mm, so all three Gaussians (0.76, 1.5
/// and 3 pixels) are gathered from the entering irradiance (splat.glsl `near_share`: up to 4
/// pixels) and none is splatted. Tolerance 3 % of the peak (measured 1.8 %): the exitance is
/// sampled at 0.66 mm pixels, so a 1 mm ring holds one or two pixels across a steep profile,
/// and the gather samples the spot's 2.6 mm disc of irradiance at those pixels. Gathering with
/// half the variance is off by 18 %.
#[test]
fn near_field_profile_in_mm_matches_the_gaussians() {
    check_profile_sized(Technique::SplatHier, 64, 0.03);
}

/// The near field's energy at 64 x 64 (as above), within ENERGY_TOL (measured 0.2 %): the gather
/// is normalised per pixel, which conserves the flux where the pixels' areas on the plane are
/// equal (within 0.2 % over the spot, the camera looking straight down). At 256 x 256 the
/// narrowest Gaussian is gathered and the others splatted, which the energy test above checks.
#[test]
fn near_field_conserves_the_entering_energy() {
    check_energy_sized(Technique::SplatHier, 64, ENERGY_TOL);
}

/// A uniformly lit plane returns E sum(w) as its exitance (away from its edges), and the final
/// radiance E sum(w) / pi (eta = 1: no Fresnel, no specular). Tolerance 1.5 %, as for energy;
/// the directional light's 1.8 mm samples are sparse for the 0.5 mm Gaussian, which the
/// variance floor keeps from aliasing (4 % low without it).
#[test]
fn uniformly_lit_plane_returns_its_total_reflectance() {
    let e = 2.0;
    for technique in [Technique::Splat, Technique::SplatHier] {
        let scene = slab_scene(LightKind::Directional { direction: Vec3::new(0.0, -1.0, 0.0) }, e);
        let (img, accum, _) = render(&scene, technique);
        let (w, h) = (img.width, img.height);
        for (x, y) in [(w / 2, h / 2), (w / 4, h / 3), (3 * w / 4, 2 * h / 3)] {
            let m = exitance_at(&accum, w, x, y) / e;
            let rel = ((m - total_weight()) / total_weight()).abs().max_element();
            assert!(rel < ENERGY_TOL, "{technique:?} pixel ({x},{y}): pi L / E = {m:?}, want {:?}", total_weight());
        }
    }
}

/// Renders of the default scene as the key light turns by `step_deg` per frame.
fn frames_under_a_turning_light(
    technique: Technique,
    threshold: f32,
    hard_cut: bool,
    step_deg: f32,
    frames: usize,
) -> Vec<Vec<f32>> {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let base = Scene::default_scene();
    let mut images: Vec<Vec<f32>> = Vec::new();
    for f in 0..frames {
        let mut scene = base.clone();
        let a = (f as f32 * step_deg).to_radians();
        if let LightKind::Directional { direction } = &mut scene.lights[0].kind {
            *direction = glam::Quat::from_rotation_y(a) * *direction;
        }
        let mut o = RenderOptions::for_scene(&scene);
        (o.width, o.height, o.technique) = (128, 96, technique);
        o.splat.resolution = Some(256);
        o.splat.hard_cut = hard_cut;
        o.splat.threshold = threshold;
        // At this size the near field would take every Gaussian (it has no cut to pop: each
        // pixel's gather follows the light continuously); without it the cut carries them all.
        o.splat.near_field = false;
        let mut r = Renderer::new(&ctx, &scene, o).unwrap();
        images.push(r.render().unwrap().hdr_rgba32f);
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
    images
}

/// How much the clustering's error (hierarchical minus flat splatting of the same samples)
/// changes from one frame to the next, relative to the mean radiance: what flickers when the cut
/// pops. The samples themselves move with the light in both, so they cancel.
fn cut_jumps(flat: &[Vec<f32>], hier: &[Vec<f32>]) -> Vec<f64> {
    let err: Vec<Vec<f64>> =
        flat.iter().zip(hier).map(|(f, h)| f.iter().zip(h).map(|(a, b)| (*b - *a) as f64).collect()).collect();
    let mean = flat[0].chunks(4).map(|p| (p[0] + p[1] + p[2]) as f64 / 3.0).sum::<f64>() / (flat[0].len() / 4) as f64;
    err.windows(2)
        .map(|w| {
            let se: f64 = w[0]
                .chunks(4)
                .zip(w[1].chunks(4))
                .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).powi(2)).sum::<f64>())
                .sum();
            (se / (w[0].len() / 4 * 3) as f64).sqrt() / mean
        })
        .collect()
}

/// Stability: with the light turning slowly (0.25 degrees per frame) at a coarse threshold (8),
/// the clustering's error changes by at most 0.3 % of the mean radiance per frame (below an
/// 8-bit output step at mid-grey); measured 0.25 %. The cut's nodes blend in and out (weights
/// s(node) - s(parent)) and stand for their children with moment-matched spread. An
/// all-or-nothing cut (`SplatSettings::hard_cut`) jumps by 0.33 % at threshold 8 and 1.0 % at 64,
/// and fails this. The near field is off here: at this size it would take every Gaussian, and
/// it has no cut to pop.
#[test]
fn hierarchical_splats_do_not_flicker_as_the_light_moves() {
    let flat = frames_under_a_turning_light(Technique::Splat, 0.0, false, 0.25, 6);
    let hier = frames_under_a_turning_light(Technique::SplatHier, 8.0, false, 0.25, 6);
    let jumps = cut_jumps(&flat, &hier);
    eprintln!("frame-to-frame change of the clustering error (relative to the mean radiance): {jumps:.5?}");
    let worst = jumps.iter().cloned().fold(0.0, f64::max);
    assert!(worst < 0.003, "the clustering's error jumps by {worst:.4} of the mean radiance between frames");
}

/// Relative RMSE of `a` against `b` (RGB, pixels `b` covers), as `lucent compare` computes it.
fn rel_rmse(a: &[f32], b: &[f32]) -> f64 {
    let (mut se, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for (x, r) in a.chunks(4).zip(b.chunks(4)) {
        if r[3] < 0.99 {
            continue;
        }
        for c in 0..3 {
            se += ((x[c] - r[c]) as f64).powi(2);
            sum += r[c] as f64;
        }
        n += 3;
    }
    (se / n as f64).sqrt() / (sum / n as f64)
}

fn render_with(scene: &Scene, technique: Technique, w: u32, h: u32, samples: u32) -> Vec<f32> {
    let mut o = RenderOptions::for_scene(scene);
    (o.width, o.height, o.technique) = (w, h, technique);
    o.splat.resolution = Some(samples);
    o.tsd.map_resolution = Some(512);
    common::render_validated(scene, o).hdr_rgba32f
}

/// Agreement on the marble bust (192 x 256, 2.7 mm per pixel): hierarchical splatting at its
/// default threshold and flat splatting of the same 512^2 samples agree within 7 % relative RMSE
/// (measured: 5.0 %). At this size every Gaussian of the marble (6.5 mm at most) is within the
/// near field's 4 pixels, so splat-hier gathers the camera's pixels where flat splatting sums
/// the light's samples: they differ at silhouettes (the gather extrapolates the seen side over
/// the rim) and in how each samples shadow edges and the normal map. Each is as far from the
/// texture-space reference path (`lucent render --technique tsd --tsd-reference` at this size:
/// 5.7 % flat, 6.0 % hierarchical) as from the other. Splatting the near field's Gaussians
/// twice (near field and splats) is 109 % off and fails.
#[test]
fn hierarchical_and_flat_splats_agree_on_the_marble_bust() {
    let scene = common::load_scene_with_uvs("scenes/marble.toml");
    let flat = render_with(&scene, Technique::Splat, 192, 256, 512);
    let hier = render_with(&scene, Technique::SplatHier, 192, 256, 512);
    let e = rel_rmse(&hier, &flat);
    eprintln!("marble bust: splat-hier against flat splatting, relative RMSE {e:.4}");
    assert!(e < 0.07, "splat-hier and splat differ by {e:.4} relative RMSE");
}

/// On convex, front-lit spheres (no ground), both splat techniques agree with texture-space
/// diffusion: flat within 3 % relative RMSE (measured 0.8 %), hierarchical within 1.7 %
/// (measured 1.3 %). The three compute the same sum of Gaussians from the same irradiance; they
/// differ in where they measure distance (3D against along the surface: on a 20 mm sphere the
/// chord is shorter than the arc by under 1 % within the widest Gaussian's 3 sigma), in
/// sampling (light-view texels against UV texels, or splat-hier's near field gathering camera
/// pixels) and at the silhouette, where splats see a grazing light-view surface. Towards the
/// silhouette a pixel covers ever more of the sphere; a near field that counted every pixel
/// alike instead of by the area it covers (near.comp) is 2.1 % off and fails.
#[test]
fn splats_agree_with_texture_space_diffusion_on_convex_spheres() {
    let mut scene = common::load_scene("scenes/spheres.toml");
    scene.objects.retain(|o| o.name != "ground");
    let tsd = render_with(&scene, Technique::Tsd, 128, 128, 512);
    for t in [Technique::Splat, Technique::SplatHier] {
        let img = render_with(&scene, t, 128, 128, 512);
        let e = rel_rmse(&img, &tsd);
        eprintln!("spheres: {t:?} against tsd, relative RMSE {e:.4}");
        let tol = if t == Technique::Splat { 0.03 } else { 0.017 };
        assert!(e < tol, "{t:?} and tsd differ by {e:.4} relative RMSE on convex spheres (tolerance {tol})");
    }
}

/// The marble bust's face at 0.9 mm per pixel in 192 x 256 (as the full-size scene sees the
/// bust): pixels finer than the samples, most of the bust off screen.
fn marble_face() -> Scene {
    let mut scene = common::load_scene_with_uvs("scenes/marble.toml");
    scene.camera.fov_y_deg = 10.0;
    scene.camera.target = Vec3::new(0.0, 400.0, 0.0);
    scene
}

/// A 192 x 256 render with `samples`^2 light-view samples, and its splat count.
fn render_counting(
    ctx: &Arc<lucent::vk::Context>,
    scene: &Scene,
    technique: Technique,
    samples: u32,
    tweak: impl Fn(&mut RenderOptions),
) -> (Vec<f32>, f64) {
    let mut o = RenderOptions::for_scene(scene);
    (o.width, o.height, o.technique) = (192, 256, technique);
    o.splat.resolution = Some(samples);
    o.tsd.map_resolution = Some(512);
    tweak(&mut o);
    let mut r = Renderer::new(ctx, scene, o).unwrap();
    let img = r.render().unwrap().hdr_rgba32f;
    let splats = r.technique_stats().iter().find(|(n, _)| n == "splats").map(|(_, v)| *v).unwrap();
    (img, splats)
}

/// The cluster threshold is a knob with reach. On the marble bust's face (192 x 256 at 0.9 mm per
/// pixel, as the full-size scene; 512^2 samples, 1.3 mm apart) threshold 16 draws under 0.65 of
/// the default threshold's splats (measured: 0.17, 2,284 of 13,826; both counts are of the splats
/// in view: the face alone draws under half of the bust's) within 8 % relative RMSE of flat
/// splatting of the same samples (measured: 5.1 %; the full-size sweep, `lucent bench
/// scenes/marble.toml --splat-sweep`, puts flat splatting of a quarter of the samples at 7.5 %).
/// Only the marble's widest Gaussian is splatted here (the near field takes the others), so the
/// threshold moves its clusters alone.
#[test]
fn a_coarse_cluster_threshold_draws_far_fewer_splats() {
    let scene = marble_face();
    let flat = render_with(&scene, Technique::Splat, 192, 256, 512);
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let run =
        |threshold: f32| render_counting(&ctx, &scene, Technique::SplatHier, 512, |o| o.splat.threshold = threshold);
    let (_, fine) = run(1.0);
    let (coarse_img, coarse) = run(16.0);
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
    let e = rel_rmse(&coarse_img, &flat);
    eprintln!("marble bust: threshold 1 draws {fine} splats, 16 draws {coarse} (relative RMSE against flat {e:.4})");
    assert!(coarse < 0.65 * fine, "threshold 16 draws {coarse} splats, threshold 1 {fine}");
    assert!(e < 0.08, "threshold 16 differs from flat splatting by {e:.4} relative RMSE");
}

/// Mean of an RGBA image's colour channels.
fn mean_rgb(img: &[f32]) -> f64 {
    img.chunks(4).map(|p| (p[0] + p[1] + p[2]) as f64).sum::<f64>() / (img.len() / 4 * 3) as f64
}

/// The largest difference between two images, in half-float units in the last place: 2^(e - 10)
/// for a value in [2^e, 2^(e + 1)), 2^-24 below the normal range. (2^-10 of the value itself
/// would be up to two ulps.)
fn worst_half_ulps(a: &[f32], b: &[f32]) -> f64 {
    let ulp = |v: f32| 2f64.powf((v.abs() as f64).log2().floor() - 10.0).max(2f64.powi(-24));
    a.iter().zip(b).map(|(x, y)| (x - y).abs() as f64 / ulp(x.max(*y))).fold(0.0, f64::max)
}

/// Splats whose reach lies outside the view add to no pixel, so the cut drops them: on the marble
/// bust's face (192 x 256; most of the bust is off screen) both techniques render the same image
/// with and without the culling, and draw under 0.6 of the splats (measured: 0.50 flat, 0.48
/// hierarchical). "The same" is to one unit in the last place of the half-float HDR target
/// (2^(e - 10) for a value in [2^e, 2^(e + 1))): the cut emits splats through atomic counters,
/// so under load their order changes, and the fp32 sum's rounding can tip the final rounding to
/// half float (measured under load: 4 of 196,608 values of flat splatting, each by one such
/// unit). Culling at a fifth of the reach leaves edges of 10 %.
#[test]
fn splats_out_of_view_are_not_drawn_and_change_nothing() {
    let scene = marble_face();
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    for technique in [Technique::Splat, Technique::SplatHier] {
        let run = |cull: bool| render_counting(&ctx, &scene, technique, 256, |o| o.splat.cull = cull);
        let (all, all_n) = run(false);
        let (culled, culled_n) = run(true);
        let (mean, worst) = (mean_rgb(&all), worst_half_ulps(&all, &culled));
        eprintln!("{technique:?}: {culled_n} of {all_n} splats in view, largest difference {worst:.2} half-float ulps");
        assert!(mean > 0.01, "{technique:?}: the face is dark (mean {mean})");
        assert!(worst <= 1.0, "{technique:?}: culling changes a value by {worst:.2} half-float ulps");
        assert!(culled_n < 0.6 * all_n, "{technique:?}: {culled_n} of {all_n} splats drawn with culling");
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

/// A splat's quad covers the screen footprint of the sphere outside which it adds nothing
/// (splat.glsl `splat_quad_reach`, splat.vert): drawing every quad over the whole target instead
/// gives the same image, for both techniques (flat splatting splats every Gaussian, the narrow
/// ones at the pixel-footprint floor, whose reach grows with the pixel's distance; splat-hier the
/// wide ones at half resolution), with 64^2 samples, on the marble bust's face at 96 x 128 and on
/// a 90 degree view close to it at 192 x 256. Culling is off in both, since it uses the same
/// reach. "The same" is to one half-float unit in the last place, as for culling above. A quad
/// reach of 0.85 of the Gaussians' cut-off radius passes the energy and profile tests but fails
/// here. Two things are derived, not caught at these sizes (each off by at most one unit without
/// it): the footprint's widening off the view axis and the low-resolution G-buffer's margin.
#[test]
fn splat_quads_cover_everything_their_splats_add_to() {
    // Also a 90 degree view close to the bust, which it fills nearly to the edges.
    let mut wide = common::load_scene_with_uvs("scenes/marble.toml");
    wide.camera.fov_y_deg = 90.0;
    wide.camera.position = Vec3::new(0.0, 380.0, 260.0);
    wide.camera.target = Vec3::new(0.0, 380.0, 0.0);
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    for (scene, technique, (w, h)) in [
        (marble_face(), Technique::Splat, (96, 128)),
        (marble_face(), Technique::SplatHier, (96, 128)),
        (wide.clone(), Technique::Splat, (192, 256)),
        (wide, Technique::SplatHier, (192, 256)),
    ] {
        let run = |whole: bool| {
            let tweak = |o: &mut RenderOptions| {
                (o.width, o.height) = (w, h);
                o.splat.cull = false;
                o.splat.whole_quads = whole;
            };
            render_counting(&ctx, &scene, technique, 64, tweak).0
        };
        let (tight, whole) = (run(false), run(true));
        let (mean, worst) = (mean_rgb(&tight), worst_half_ulps(&tight, &whole));
        let view = scene.camera.fov_y_deg;
        eprintln!("{technique:?}, {view} degree view: whole-target quads change a value by at most {worst:.2} half-float ulps");
        assert!(mean > 0.01, "{technique:?}, {view} degree view: the bust is dark (mean {mean})");
        assert!(worst <= 1.0, "{technique:?}, {view} degree view: the quads' reach drops {worst:.2} half-float ulps");
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

/// `light_view_jitter` (the splat sweep's supersampled reference averages renders offset by
/// fractions of a texel) moves the light-view grid by that fraction of a texel on the surface:
/// with the slab lit straight from above, every texel's sample point moves by -0.5 of the
/// spacing between neighbouring texels' points for an offset of +0.5 texel along x (the image
/// moves by +0.5, so a texel sees what lay half a texel before it). Tolerance 1 % of the spacing
/// (the positions are 32-bit floats; the spacing is 80 mm / 64 texels). A jitter forgotten, or
/// taken in NDC units instead of texels (a shift of 0.25 texel), lands far outside.
#[test]
fn light_view_jitter_offsets_the_samples_by_that_fraction_of_a_texel() {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let scene = slab_scene(LightKind::Directional { direction: Vec3::new(0.0, -1.0, 0.0) }, 2.0);
    let positions = |jitter: [f32; 2]| {
        let mut o = options(&scene, Technique::Splat);
        (o.width, o.height) = (64, 64);
        o.splat.light_view_jitter = jitter;
        let mut r = Renderer::new(&ctx, &scene, o).unwrap();
        r.render().unwrap();
        let (w, _, p) = r.read_image("tsm[0].position").unwrap();
        let (_, _, uv_object) = r.read_image("tsm[0].uv_object").unwrap();
        // Texels without a surface: NaN (uv_object's z is the object index + 1, 0 for none).
        let p: Vec<f32> = p
            .chunks(4)
            .zip(uv_object.chunks(4))
            .flat_map(|(p, u)| if u[2] > 0.5 { p.to_vec() } else { vec![f32::NAN; 4] })
            .collect();
        (w as usize, p)
    };
    let (w, base) = positions([0.0; 2]);
    let (_, moved) = positions([0.5, 0.0]);
    let at = |p: &[f32], i: usize| (!p[4 * i].is_nan()).then(|| Vec3::new(p[4 * i], p[4 * i + 1], p[4 * i + 2]));
    let mut checked = 0;
    for y in 0..w {
        for x in 0..w - 1 {
            let i = y * w + x;
            let (Some(a), Some(b), Some(m)) = (at(&base, i), at(&base, i + 1), at(&moved, i)) else { continue };
            let spacing = b - a;
            let off = (m - a + 0.5 * spacing).length() / spacing.length();
            assert!(off < 0.01, "texel ({x},{y}): moved by {:?}, want {:?}", m - a, -0.5 * spacing);
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} texels on the slab");
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

/// The splat sweep's supersampled reference: the mean of 2 x 2 flat renders with 16^2
/// light-view samples whose grids are offset by -1/4 and +1/4 texel, each with `spacing_divisor`
/// 2, is flat splatting of 32^2 samples: the four grids' texel centres are the finer grid's,
/// each sample's flux is its irradiance times a texel area four times the finer one's, and each
/// leaf spreads over the finer grid's texel (and takes its spacing floor). Under the narrow spot
/// the coarse texels are 0.49 mm wide, so a leaf's spread over its own texel (a / 12 = 0.02
/// mm^2 per axis) widens the narrowest Gaussian (0.25 mm^2) by 8 %: with divisor 1 the mean is
/// 4.3 % off, about as far as one 16^2 render (4.7 %). Tolerance 0.5 % relative RMSE (measured
/// 0.2 %; 32^2 and 64^2 differ by 1.0 %).
#[test]
fn offset_renders_average_to_the_finer_grid() {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let scene = slab_scene(spot(), SPOT_INTENSITY);
    let render = |samples: u32, jitter: [f32; 2], divisor: f32| {
        let mut o = options(&scene, Technique::Splat);
        (o.width, o.height) = (128, 128);
        o.splat.resolution = Some(samples);
        o.splat.light_view_jitter = jitter;
        o.splat.spacing_divisor = divisor;
        Renderer::new(&ctx, &scene, o).unwrap().render().unwrap().hdr_rgba32f
    };
    let fine = render(32, [0.0; 2], 1.0);
    let mut mean = vec![0.0f32; fine.len()];
    for (jx, jy) in [(-0.25, -0.25), (0.25, -0.25), (-0.25, 0.25), (0.25, 0.25)] {
        let img = render(16, [jx, jy], 2.0);
        mean.iter_mut().zip(&img).for_each(|(m, v)| *m += 0.25 * v);
    }
    let e = rel_rmse(&mean, &fine);
    eprintln!("mean of four offset 16^2 renders against 32^2: relative RMSE {e:.5}");
    assert!(mean_rgb(&fine) > 1e-3, "the slab is dark");
    assert!(e < 5e-3, "mean of four offset 16^2 renders differs from 32^2 by {e:.5} relative RMSE");
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

//! Translucent shadow maps, physically: a wedge whose thickness rises linearly from 0.5 to 10 mm,
//! lit from behind; the transmitted radiance read along it in millimetres follows the slab
//! transmittance target, and an opaque plate between light and wedge removes it.

mod common;

use std::sync::Arc;

use glam::{Mat4, Vec3};
use lucent::profiles::{sog, translucency, Material as Phys};
use lucent::render::{RenderOptions, RenderedImage, Technique};
use lucent::scene::procedural::Shape;
use lucent::scene::{Camera, Light, LightKind, Material, Object, Scene};

const LENGTH: f32 = 100.0;
const WIDTH: f32 = 40.0;
const T0: f32 = 0.5;
const T1: f32 = 10.0;
const E: f32 = 2.0;

fn marble() -> Phys {
    // eta = 1: no Fresnel and no specular, so the radiance, divided by the exit model's angular
    // factor (`common::divide_exit_model`), is the transmitted exitance / pi.
    Phys::jensen("marble", 1.0).unwrap()
}

fn object(name: &str, shape: Shape, transform: Mat4, material: usize) -> Object {
    Object {
        name: name.into(),
        mesh: Arc::new(shape.mesh()),
        transform,
        material,
        map_resolution: 512,
        mesh_path: None,
        shape: Some(shape),
    }
}

fn wedge_scene(with_plate: bool) -> Scene {
    let m = marble_material();
    let mut plate_mat = Material::new("plate", Vec3::splat(1.0), Vec3::splat(9.0));
    plate_mat.eta = 1.0;
    let mut objects =
        vec![object("wedge", Shape::Wedge { length: LENGTH, width: WIDTH, t0: T0, t1: T1 }, Mat4::IDENTITY, 0)];
    if with_plate {
        let plate = Shape::Box { size: Vec3::new(160.0, 2.0, 80.0) };
        objects.push(object("plate", plate, Mat4::from_translation(Vec3::new(0.0, -30.0, 0.0)), 1));
    }
    back_lit("wedge", Vec3::new(0.0, 5.0, 0.0), 24.0, vec![m, plate_mat], objects)
}

/// A 256 x 256 view from straight above `target`, lit with irradiance E from straight below
/// (at normal incidence on the objects' flat bottom faces).
fn back_lit(name: &str, target: Vec3, fov_y_deg: f32, materials: Vec<Material>, objects: Vec<Object>) -> Scene {
    let mut camera = Camera::new(Vec3::new(0.0, 300.0, 0.0), target, fov_y_deg);
    camera.up = -Vec3::Z;
    Scene {
        name: name.into(),
        source: None,
        camera,
        width: 256,
        height: 256,
        materials,
        objects,
        lights: vec![Light {
            kind: LightKind::Directional { direction: Vec3::Y },
            color: Vec3::ONE,
            intensity: E,
            shadow_map_size: 1024,
            cast_shadows: true,
        }],
        ambient: None,
        interreflection: false,
        cluster_threshold: None,
    }
}

/// Jensen's marble at eta = 1 with six Gaussians fitted to the better dipole.
fn marble_material() -> Material {
    let p = marble();
    let mut m = Material::new("marble", p.sigma_a, p.sigma_s_prime);
    m.eta = 1.0;
    m.sog = Some(sog::fit_cached("better-dipole", 6, &p, &sog::cache_dir()).unwrap());
    m
}

fn render(scene: &Scene) -> RenderedImage {
    let mut o = RenderOptions::for_scene(scene);
    o.technique = Technique::TsdTsm;
    o.ambient = Vec3::ZERO;
    let mut img = common::render_validated(scene, o);
    common::divide_exit_model(&mut img, scene, 0, Vec3::Y);
    img
}

fn thickness(x: f32) -> f32 {
    T0 + (T1 - T0) * (x + LENGTH / 2.0) / LENGTH
}

/// Where the ray through pixel (px, py) meets the wedge's sloped top face.
fn top_face_point(cam: &Camera, w: u32, h: u32, px: u32, py: u32) -> Vec3 {
    let (a, dir) = common::pixel_ray(cam, w, h, px, py);
    // y(s) = thickness(x(s)), linear in s.
    let k = (T1 - T0) / LENGTH;
    let s = (T0 + k * (a.x + LENGTH / 2.0) - a.y) / (dir.y - k * dir.x);
    a + dir * s
}

/// (thickness mm, pi L / E) along the wedge's centre line, away from its ends and sides.
fn transmission_along_wedge(img: &RenderedImage, cam: &Camera) -> Vec<(f32, Vec3)> {
    let mut bins: Vec<(f32, Vec3, u32)> = vec![(0.0, Vec3::ZERO, 0); 20];
    for y in 0..img.height {
        for x in 0..img.width {
            let p = top_face_point(cam, img.width, img.height, x, y);
            if p.z.abs() > 3.0 || p.x.abs() > LENGTH / 2.0 - 5.0 {
                continue;
            }
            let b = (((p.x + LENGTH / 2.0) / LENGTH) * 20.0) as usize;
            let i = ((y * img.width + x) * 4) as usize;
            let c = Vec3::new(img.hdr_rgba32f[i], img.hdr_rgba32f[i + 1], img.hdr_rgba32f[i + 2]);
            bins[b.min(19)].0 += thickness(p.x);
            bins[b.min(19)].1 += c * std::f32::consts::PI / E;
            bins[b.min(19)].2 += 1;
        }
    }
    bins.into_iter().filter(|b| b.2 > 0).map(|(d, c, n)| (d / n as f32, c / n as f32)).collect()
}

/// The transmitted fraction must follow the multipole slab's T(d) within 15% relative or 0.02
/// absolute. What it covers: the translucency weights fit T(d) within 10% / 0.025 (unit test in
/// profiles::translucency; the worst is the thick end, where Gaussians in d fall faster than the
/// slab's exponential tail); the 5x5 thickness filter averages the sloped face over +-2 TSM
/// texels (0.2 mm of thickness); 16-bit maps. Getting the convention or units wrong lands far
/// outside: exp(-d^2/v) instead of exp(-d^2/2v) loses 20-60% beyond 2 mm (checked in the unit
/// test), and a thickness in other units than mm (or along the wrong axis) misses by more.
#[test]
fn wedge_transmission_follows_the_slab_target() {
    let scene = wedge_scene(false);
    let img = render(&scene);
    let along = transmission_along_wedge(&img, &scene.camera);
    assert!(along.len() >= 15, "too few samples along the wedge: {}", along.len());
    let m = marble();
    let mut report = String::new();
    let mut worst = 0.0f32;
    for (d, got) in &along {
        let want = translucency::target(&m, *d);
        let err = (*got - want).abs();
        let ok = err.cmple(want * 0.15).all() || err.max_element() < 0.02;
        report += &format!(
            "d {d:5.2} mm: got {:.4} {:.4} {:.4}  slab {:.4} {:.4} {:.4} {}\n",
            got.x,
            got.y,
            got.z,
            want.x,
            want.y,
            want.z,
            if ok { "" } else { "<-- off" }
        );
        if !ok {
            worst = worst.max(err.max_element());
        }
    }
    eprintln!("{report}");
    assert!(worst == 0.0, "transmission off the target:\n{report}");
    // And it falls with thickness: the thin end transmits several times the thick end.
    assert!(along.first().unwrap().1.x > 3.0 * along.last().unwrap().1.x, "{report}");
}

/// An opaque plate between the light and the wedge: no light may come through.
#[test]
fn occluder_removes_transmitted_light() {
    let scene = wedge_scene(true);
    let img = render(&scene);
    let along = transmission_along_wedge(&img, &scene.camera);
    assert!(along.len() >= 15);
    for (d, got) in &along {
        assert!(got.max_element() < 0.005, "light leaks through the plate at d = {d:.2} mm: {got:?}");
    }
}

/// The translucency term reads the back faces' normals from the light-view map (packed, with
/// the map coordinate and distance, in one texel: glsl/common/tsm.glsl). The wedge's back face
/// has the normal (0, -1, 0), which a decode that swaps or drops components leaves alone, so the
/// whole scene (wedge, light and camera) turned about a skew axis must transmit as the upright
/// one. Tolerance 2 % relative RMSE away from the silhouette: the turned light-view and shadow
/// maps lay their texels differently over the wedge (measured: 0.22 %); a decode returning the
/// normal's components in z, y, x order gives 25 %, an encode with the octahedral coordinates
/// swapped 206x.
#[test]
fn a_turned_wedge_transmits_as_the_upright_one() {
    let upright = wedge_scene(false);
    let turn = Mat4::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
    let mut turned = upright.clone();
    for o in &mut turned.objects {
        o.transform = turn * o.transform;
    }
    let c = &mut turned.camera;
    (c.position, c.target, c.up) =
        (turn.transform_point3(c.position), turn.transform_point3(c.target), turn.transform_vector3(c.up));
    turned.lights[0].kind = LightKind::Directional { direction: turn.transform_vector3(Vec3::Y) };
    let options = |s: &Scene| {
        let mut o = RenderOptions::for_scene(s);
        o.technique = Technique::TsdTsm;
        o.ambient = Vec3::ZERO;
        o
    };
    let a = common::render_validated(&upright, options(&upright));
    let b = common::render_validated(&turned, options(&turned));
    // Over the pixels both images cover with their four neighbours: a silhouette pixel's
    // coverage can flip between two renders of the same view transformed in float.
    let (w, h) = (a.width as usize, a.height as usize);
    let covered = |img: &RenderedImage, x: usize, y: usize| img.hdr_rgba32f[(y * w + x) * 4 + 3] >= 0.999;
    let (mut se, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let inside = |img| {
                [(0, 0), (1, 0), (0, 1), (2, 1), (1, 2)].iter().all(|(dx, dy)| covered(img, x + dx - 1, y + dy - 1))
            };
            if !(inside(&a) && inside(&b)) {
                continue;
            }
            for c in 0..3 {
                let (pa, pb) = (a.hdr_rgba32f[(y * w + x) * 4 + c] as f64, b.hdr_rgba32f[(y * w + x) * 4 + c] as f64);
                se += (pa - pb) * (pa - pb);
                sum += pa;
            }
            n += 3;
        }
    }
    assert!(n > 10_000 && sum > 0.0, "the wedge is not in view or transmits nothing ({n} values)");
    let e = (se / n as f64).sqrt() / (sum / n as f64);
    eprintln!("turned against upright: relative RMSE {e:.4} over {} pixels", n / 3);
    assert!(e < 0.02, "the turned wedge transmits differently: relative RMSE {e:.4}");
}

/// The stand-alone TSM (no UVs) is an independent estimate: it integrates the material's
/// profile over the light-facing surface at 3D distance, so through the wedge it must give
/// E/pi sum_i w_i exp(-d^2 / 2 v_i) (the profile of a semi-infinite medium evaluated across the
/// thickness, which is below the slab's T(d) at several mm: the far face is not modelled).
/// Tolerance 10% relative or 0.01 (measured: within 5%): the hierarchy's coarse levels stand for 2^l x 2^l texels by
/// their mean position and widened Gaussians, and the finite map reach (about 15 mm at the top
/// level) clips the widest Gaussian's tail (sigma 6 mm) beyond 2.5 sigma.
#[test]
fn standalone_tsm_gives_the_profile_across_the_thickness() {
    let scene = wedge_scene(false);
    let mut o = RenderOptions::for_scene(&scene);
    o.technique = Technique::Tsm;
    o.ambient = Vec3::ZERO;
    let mut img = common::render_validated(&scene, o);
    common::divide_exit_model(&mut img, &scene, 0, Vec3::Y);
    let along = transmission_along_wedge(&img, &scene.camera);
    let g = scene.materials[0].sog.clone().unwrap();
    let mut report = String::new();
    let mut bad = 0;
    for (d, got) in &along {
        let want: Vec3 = g.iter().map(|g| g.weight * (-d * d / (2.0 * g.variance)).exp()).sum();
        let err = (*got - want).abs();
        let ok = err.cmple(want * 0.10).all() || err.max_element() < 0.01;
        bad += (!ok) as usize;
        report += &format!(
            "d {d:5.2} mm: got {:.4} {:.4} {:.4}  sog(d) {:.4} {:.4} {:.4} {}\n",
            got.x,
            got.y,
            got.z,
            want.x,
            want.y,
            want.z,
            if ok { "" } else { "<-- off" }
        );
    }
    eprintln!("{report}");
    assert!(along.len() >= 15 && bad == 0, "stand-alone TSM off:\n{report}");
}

/// The stand-alone TSM on a uniformly lit plane conserves energy: the radiance is E sum(w) / pi
/// (2%: the gather reaches about 4 top-level texels, where the widest Gaussian's tail is cut).
/// A lit plane's exitance is E cos_i times the Gaussians' total and the oblique gain, at normal
/// and at grazing incidence (n.l 0.3). The gather widens each light-view sample's Gaussians by
/// its footprint, which at grazing incidence is a rectangle 1 / cos_i as long along the light as
/// across it: widened isotropically, the gather came out up to 5 % too bright at n.l 0.3, where
/// tsd, splatting and the baseline's model agree.
#[test]
fn standalone_tsm_conserves_energy_on_a_lit_plane() {
    let plane = Shape::Plane { size_x: 120.0, size_z: 120.0, u_scale: 1.0, v_scale: 1.0, segments: 1 };
    let mut camera = Camera::new(Vec3::new(0.0, 200.0, 0.0), Vec3::ZERO, 12.0);
    camera.up = -Vec3::Z;
    // Skin's narrow Gaussians are where the footprint's shape matters: with the isotropic
    // widening, skin1 (its comparison scenes' mc-total fit) was 4.8 % too bright at n.l 0.3 on
    // this 2048² map, marble 1.7 %.
    let skin = Phys::jensen("skin1", 1.0).unwrap();
    let mut skin_m = Material::new("skin", skin.sigma_a, skin.sigma_s_prime);
    skin_m.eta = 1.0;
    skin_m.sog = Some(sog::fit_cached("mc-total", 6, &skin, &sog::cache_dir()).unwrap());
    for (m, phys) in [(marble_material(), marble()), (skin_m, skin)] {
        let total: Vec3 = m.sog.as_ref().unwrap().iter().map(|g| g.weight).sum();
        let k = lucent::profiles::oblique::slopes(&phys);
        for cos_i in [1.0f32, 0.3] {
            let direction = Vec3::new((1.0 - cos_i * cos_i).sqrt(), -cos_i, 0.0);
            let scene = Scene {
                name: "plane".into(),
                source: None,
                camera,
                width: 64,
                height: 64,
                materials: vec![m.clone()],
                objects: vec![object("plane", plane.clone(), Mat4::IDENTITY, 0)],
                lights: vec![Light {
                    kind: LightKind::Directional { direction },
                    color: Vec3::ONE,
                    intensity: E,
                    shadow_map_size: 2048,
                    cast_shadows: true,
                }],
                ambient: None,
                interreflection: false,
                cluster_threshold: None,
            };
            let mut o = RenderOptions::for_scene(&scene);
            o.technique = Technique::Tsm;
            o.ambient = Vec3::ZERO;
            let mut img = common::render_validated(&scene, o);
            common::divide_exit_model(&mut img, &scene, 0, Vec3::Y);
            let want = total * cos_i * lucent::profiles::oblique::factor(k, 1.0, cos_i);
            let i = ((32 * 64 + 32) * 4) as usize;
            let got = Vec3::new(img.hdr_rgba32f[i], img.hdr_rgba32f[i + 1], img.hdr_rgba32f[i + 2])
                * std::f32::consts::PI
                / E;
            // The sum over light-view samples of Gaussians widened by their footprints: within 1 %
            // (observed 0.2-0.9 %, both materials, both angles); 2 %.
            let rel = ((got - want) / want).abs().max_element();
            assert!(rel < 0.02, "{} n.l {cos_i}: exitance {got:?} / E, expected {want:?} ({rel:.4})", m.name);
        }
    }
}

/// The splat techniques on the same back-lit wedge, reported against the slab model (the
/// issue asks for the figures, not a match: splats carry light through with the reflectance
/// profile at 3D distance, R(sqrt(r^2 + d^2)), which is not the slab's transmittance). Checked:
/// light arrives, and it falls with thickness.
#[test]
fn splat_transmission_through_the_wedge_is_reported() {
    let scene = wedge_scene(false);
    let m = marble();
    for t in [Technique::Splat, Technique::SplatHier] {
        let mut o = RenderOptions::for_scene(&scene);
        o.technique = t;
        o.ambient = Vec3::ZERO;
        o.splat.resolution = Some(256);
        let mut img = common::render_validated(&scene, o);
        common::divide_exit_model(&mut img, &scene, 0, Vec3::Y);
        let along = transmission_along_wedge(&img, &scene.camera);
        let mut report = format!("{t:?} on the wedge (pi L / E against the slab model T(d)):\n");
        for (d, got) in &along {
            let want = translucency::target(&m, *d);
            report += &format!(
                "d {d:5.2} mm: {:.4} {:.4} {:.4}  slab {:.4} {:.4} {:.4}  ratio {:.2}\n",
                got.x,
                got.y,
                got.z,
                want.x,
                want.y,
                want.z,
                got.x / want.x.max(1e-6)
            );
        }
        eprintln!("{report}");
        let (thin, thick) = (along.first().unwrap().1, along.last().unwrap().1);
        assert!(thin.x > 0.05, "{t:?}: no light through the thin end:\n{report}");
        assert!(thin.x > 2.0 * thick.x, "{t:?}: transmission does not fall with thickness:\n{report}");
    }
}

/// A plate of `thickness` mm, folded over at x = +half_len: its top face, the cap at the fold and
/// its bottom face are one UV chart (arc length along the strip, then z), so a point on the top
/// s mm from the fold lies 2 s + thickness along the surface from the point below it. Open at
/// x = -half_len and at the sides (the light and the camera see neither).
fn folded_plate(half_len: f32, half_width: f32, thickness: f32) -> lucent::scene::Mesh {
    let (x0, x1, z0, z1, d) = (-half_len, half_len, -half_width, half_width, thickness);
    let span = 2.0 * (x1 - x0) + d;
    let size = span.max(z1 - z0);
    let mut m = lucent::scene::Mesh {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Some(Vec::new()),
        tangents: None,
        indices: Vec::new(),
    };
    // A quad from its corners at arc lengths a0 (p0, p3) and a1 (p1, p2); p0 and p1 at z0.
    let mut quad = |p: [Vec3; 4], a0: f32, a1: f32, n: Vec3| {
        let base = m.positions.len() as u32;
        let uv = [(a0, z0), (a1, z0), (a1, z1), (a0, z1)];
        for (p, (a, z)) in p.iter().zip(uv) {
            m.positions.push(p.to_array());
            m.normals.push(n.to_array());
            m.uvs.as_mut().unwrap().push([a / size, (z - z0) / size]);
        }
        let ccw = (p[1] - p[0]).cross(p[2] - p[0]).dot(n) > 0.0;
        let tri: [u32; 6] = if ccw { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
        m.indices.extend(tri.iter().map(|i| base + i));
    };
    let top = |x: f32, z: f32| Vec3::new(x, d, z);
    let bottom = |x: f32, z: f32| Vec3::new(x, 0.0, z);
    let (l, c) = (x1 - x0, x1 - x0 + d);
    quad([top(x0, z0), top(x1, z0), top(x1, z1), top(x0, z1)], 0.0, l, Vec3::Y);
    quad([top(x1, z0), bottom(x1, z0), bottom(x1, z1), top(x1, z1)], l, c, Vec3::X);
    quad([bottom(x1, z0), bottom(x0, z0), bottom(x0, z1), bottom(x1, z1)], c, span, -Vec3::Y);
    m.compute_tangents();
    m
}

/// Around a thin rim the light that the blur brings round it (the fold lies inside one UV chart)
/// must not take away the light that goes straight through. A 2 mm marble plate folded over at
/// one end, lit uniformly from below; on its top face, in 2 mm bins of the distance s from the
/// fold, relative to the interior (20-26 mm), the radiance must lie between two closed forms
/// of the same Gaussians:
/// - below: the light through the half plate alone, sum_i t_i' Phi(s / sigma_i) / sum_i t_i'
///   (t_i' the transmit weights at 2 mm; the plate ends at the fold, so each Gaussian reaches
///   only the sources on its side), less 12 %: the 5x5 thickness filter and back-UV average lose
///   their taps past the edge within 4 TSM texels of it, and the first bin straddles the edge;
/// - above: that plus all that the blur brings round the fold from 2 s + 2 mm along the surface,
///   sum_i w_i Q((2 s + 2) / sigma_i), plus 5 % (counting both is the double count).
///
/// Measured: 0.91 of the lower bound in the first bin, within 1 % beyond. Subtracting the
/// Gaussian's value at the UV distance (w_i exp(-u^2 / 2 v_i)) instead of the tail the blur
/// carries gives 0.73 there, and fading each Gaussian out within 3 sigma (tsd+tsm before) 0.30.
#[test]
fn transmitted_light_does_not_dip_around_a_folded_rim() {
    const HALF_LEN: f32 = 30.0;
    let mesh = folded_plate(HALF_LEN, 20.0, 2.0);
    let plate = Object {
        name: "plate".into(),
        mesh: Arc::new(mesh),
        transform: Mat4::IDENTITY,
        material: 0,
        map_resolution: 512,
        mesh_path: None,
        shape: None,
    };
    let scene = back_lit("folded plate", Vec3::new(0.0, 2.0, 0.0), 16.0, vec![marble_material()], vec![plate]);
    let img = render(&scene);
    // pi L / E on the top face (y = 2) near z = 0, in 2 mm bins of distance from the fold.
    let mut bins = vec![(Vec3::ZERO, 0u32); 15];
    for y in 0..img.height {
        for x in 0..img.width {
            let (a, dir) = common::pixel_ray(&scene.camera, img.width, img.height, x, y);
            let hit = a + dir * ((2.0 - a.y) / dir.y);
            let s = HALF_LEN - hit.x;
            if hit.z.abs() > 4.0 || !(0.0..30.0).contains(&s) {
                continue;
            }
            let i = ((y * img.width + x) * 4) as usize;
            let c = Vec3::new(img.hdr_rgba32f[i], img.hdr_rgba32f[i + 1], img.hdr_rgba32f[i + 2]);
            let b = &mut bins[(s / 2.0) as usize];
            (b.0, b.1) = (b.0 + c * std::f32::consts::PI / E, b.1 + 1);
        }
    }
    let along: Vec<Vec3> = bins.iter().map(|(c, n)| *c / (*n).max(1) as f32).collect();
    assert!(bins.iter().all(|b| b.1 > 0), "a bin saw no pixel: {bins:?}");
    let interior = (along[10] + along[11] + along[12]) / 3.0;
    let pm = marble();
    let g = scene.materials[0].sog.clone().unwrap();
    let v: Vec<f32> = g.iter().map(|g| g.variance).collect();
    let d = 2.0f32.max(translucency::min_valid_thickness(&pm));
    let t: Vec<Vec3> = translucency::fit_weights(&pm, &v, Vec3::ONE)
        .iter()
        .zip(&v)
        .map(|(t, v)| *t * (-d * d / (2.0 * v)).exp())
        .collect();
    let total: Vec3 = t.iter().sum();
    // Bin averages (8 points per 2 mm bin) of the light through the half plate alone, and of that
    // plus all the light the blur brings round the fold (2 s + d along the surface).
    let avg = |i: usize, f: &dyn Fn(f32) -> Vec3| {
        (0..8).map(|j| f(2.0 * i as f32 + (j as f32 + 0.5) / 4.0)).sum::<Vec3>() / 8.0
    };
    let through = |s: f32| t.iter().zip(&v).map(|(t, v)| *t * phi(s / v.sqrt())).sum::<Vec3>() / total;
    let around =
        |s: f32| g.iter().map(|g| g.weight * (1.0 - phi((2.0 * s + 2.0) / g.variance.sqrt()))).sum::<Vec3>() / total;
    let mut bounds = String::new();
    for (i, c) in along.iter().enumerate().take(8) {
        let (lo, hi) = (avg(i, &through) * 0.88, avg(i, &|s| through(s) + around(s)) * 1.05);
        let got = *c / interior;
        let ok = got.cmpge(lo).all() && got.cmple(hi).all();
        bounds += &format!(
            "s {:2}-{:2} mm: {got:.3?} in [{lo:.3?}, {hi:.3?}] {}\n",
            2 * i,
            2 * i + 2,
            if ok { "" } else { "<-- off" }
        );
    }
    let report: String =
        along.iter().enumerate().map(|(i, c)| format!("s {:2}-{:2} mm: {:.4?}\n", 2 * i, 2 * i + 2, c)).collect();
    eprintln!("{report}interior (20-26 mm): {interior:.4?}");
    assert!(interior.min_element() > 0.02, "no light through the plate: {interior:?}");
    eprintln!("{bounds}");
    assert!(!bounds.contains("off"), "the light around the fold is off its bounds:\n{bounds}");
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26, error below 1.5e-7).
fn phi(x: f32) -> f32 {
    let z = (x.abs() / std::f32::consts::SQRT_2) as f64;
    let k = 1.0 / (1.0 + 0.3275911 * z);
    let poly = k * (0.254829592 + k * (-0.284496736 + k * (1.421413741 + k * (-1.453152027 + k * 1.061405429))));
    let erf = 1.0 - poly * (-z * z).exp();
    (0.5 * (1.0 + if x >= 0.0 { erf } else { -erf })) as f32
}

/// The translucency term skips its light-view filter where the centre tap's thickness bounds
/// the light through below 0.1 % of what entered the back (glsl/common/tsm.glsl,
/// TSM_OPAQUE_SIGMAS), and the culling marks no back point there. The bound, in closed form: with u = (m_c - 2 mm) / sigma_max, the term is
/// at most max over g in (0, 1] of S(g) exp(-(u g)^2 / 2), S the graze smoothstep(0.05, 0.3, g)
/// (g = |n_back . l|, d >= m g). Checks that the shader's constant keeps it under 1e-3, and is
/// not far past where it does (a cut much later would skip little).
#[test]
fn the_opaque_cut_of_the_translucency_filter_keeps_its_bound() {
    let src = std::fs::read_to_string("glsl/common/tsm.glsl").unwrap();
    let line = src.lines().find(|l| l.starts_with("const float TSM_OPAQUE_SIGMAS")).expect("constant");
    let u: f64 = line.split('=').nth(1).unwrap().trim().trim_end_matches(';').parse().unwrap();
    let smooth = |g: f64| {
        let x = ((g - 0.05) / 0.25).clamp(0.0, 1.0);
        x * x * (3.0 - 2.0 * x)
    };
    let bound = |u: f64| {
        (1..=20000).map(|i| i as f64 / 20000.0).map(|g| smooth(g) * (-(u * g).powi(2) / 2.0).exp()).fold(0.0, f64::max)
    };
    assert!(bound(u) <= 1e-3, "at {u} sigma the term may reach {:.2e} of the back's light", bound(u));
    assert!(bound(0.9 * u) > 1e-3, "the cut at {u} sigma could be 10 % earlier");
}

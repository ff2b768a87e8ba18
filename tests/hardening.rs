//! Hardening: a user's own meshes at any size, objects the camera cannot show, no Vulkan
//! driver, GPU memory (estimate, budget, allocation failures), progress lines, degenerate
//! geometry in the GPU passes. Validation on wherever a device is used.

mod common;

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use lucent::render::{memory, RenderOptions, Renderer, Technique};
use lucent::scene::{framing, quick, LoadOptions, Scene};
use lucent::vk::{raw, Buffer, MemoryLocation, VkError};

fn out_dir() -> PathBuf {
    let d = common::repo().join("tests/output/hardening");
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn lucent() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lucent"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs a command, killing it after `limit` (a hang fails the test instead of stalling CI).
fn run_bounded(mut cmd: Command, limit: Duration) -> Output {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > limit {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!("still running after {limit:?}; stderr: {}", String::from_utf8_lossy(&o.stderr));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().unwrap()
}

/// A UV-less sphere of radius 1 unit as OBJ (the `--mesh` framing test's object).
fn unit_sphere_obj() -> PathBuf {
    let p = out_dir().join("unit_sphere.obj");
    let m = lucent::scene::Shape::Sphere { radius: 1.0, segments: 24 }.mesh();
    let mut s = String::new();
    for v in &m.positions {
        s += &format!("v {} {} {}\n", v[0], v[1], v[2]);
    }
    for t in m.indices.chunks(3) {
        s += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(&p, s).unwrap();
    p
}

/// Fraction of pixels that differ from the corner pixel (the background).
fn coverage(ldr: &[u8]) -> f64 {
    let bg = &ldr[..4];
    let n = ldr.chunks(4).filter(|p| p[..3].iter().zip(bg).any(|(a, b)| a.abs_diff(*b) > 12)).count();
    n as f64 / (ldr.len() / 4) as f64
}

/// `--mesh` frames any size: a 1 mm gem and a 10 m statue both cover a sensible part of the
/// frame, nothing is cut by near/far. (Before the camera range came from the scene, the
/// statue's framed camera stood past the fixed 10 m far plane: an empty image.)
#[test]
fn mesh_frames_a_1mm_gem_and_a_10m_statue() {
    let obj = unit_sphere_obj();
    for (what, scale) in [("1 mm gem", 0.5f32), ("10 m statue", 5000.0)] {
        let mut scene = quick::mesh_scene(&obj, "marble", scale).unwrap();
        for l in &mut scene.lights {
            l.shadow_map_size = 256;
        }
        let w = framing::check(&scene.camera, 64.0 / 48.0, &scene.objects);
        assert!(w.is_empty(), "{what}: {w:?}");
        for t in [Technique::Baseline, Technique::Tsm] {
            let mut o = RenderOptions::for_scene(&scene);
            (o.width, o.height, o.technique) = (64, 48, t);
            o.tsm.resolution = Some(128);
            let img = common::render_validated(&scene, o);
            let c = coverage(&img.ldr_rgba8);
            assert!((0.05..0.8).contains(&c), "{what} with {t:?}: covers {:.1}% of the frame", c * 100.0);
        }
    }
}

/// The issue's example: the Stanford dragon at 300 mm per unit (4.2 m wide) renders the dragon,
/// not only the background.
#[test]
fn dragon_at_scale_300_is_rendered() {
    let dragon = lucent::scene::resolve_assets_dir(None).join("stanford-dragon/dragon.obj");
    assert!(dragon.exists(), "{} missing: run tools/fetch_assets.py (tools/setup.sh does)", dragon.display());
    let png = out_dir().join("dragon-300.png");
    let mut cmd = lucent();
    cmd.args(["render", "--mesh"]).arg(&dragon);
    cmd.args(["--scale", "300", "--technique", "tsm", "--width", "64", "--height", "48", "--validation", "-o"])
        .arg(&png);
    let o = run_bounded(cmd, Duration::from_secs(300));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    let c = coverage(img.as_raw());
    assert!(c > 0.08, "the dragon covers only {:.1}% of the frame", c * 100.0);
}

/// Objects the camera cannot show get one warning line each, naming them; the render still runs.
#[test]
fn objects_outside_the_view_or_the_clip_range_are_named() {
    let dir = out_dir();
    let scene = dir.join("unseen.toml");
    std::fs::write(
        &scene,
        r#"[camera]
position = [0.0, 0.0, 200.0]
target = [0.0, 0.0, 0.0]
fov_y = 30.0
far = 1000.0
[output]
width = 48
height = 32
[[material]]
name = "m"
preset = "marble"
[[object]]
name = "seen"
shape = { type = "sphere", radius = 20.0 }
material = "m"
[[object]]
name = "behind-the-camera"
shape = { type = "sphere", radius = 20.0 }
material = "m"
translate = [0.0, 0.0, 400.0]
[[object]]
name = "past-the-far-plane"
shape = { type = "sphere", radius = 50.0 }
material = "m"
translate = [0.0, 0.0, -1500.0]
[[light]]
type = "directional"
direction = [0.0, -1.0, -1.0]
intensity = 3.0
shadow_map_size = 256
"#,
    )
    .unwrap();
    let mut cmd = lucent();
    cmd.arg("render").arg(&scene).args(["--technique", "baseline", "-o"]).arg(dir.join("unseen.png"));
    let o = run_bounded(cmd, Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
    assert_eq!(warnings.len(), 2, "{stderr}");
    assert!(warnings.iter().any(|w| w.contains("\"behind-the-camera\"") && w.contains("outside the camera's view")));
    assert!(warnings.iter().any(|w| w.contains("\"past-the-far-plane\"") && w.contains("far plane")));
    assert!(warnings.iter().all(|w| w.contains("unseen.toml") && !w.contains("\"seen\"")), "{stderr}");
}

/// Texture-space diffusion's maps hold the unit square of UV space only: an object whose UVs
/// reach outside it (tiled or offset UVs) renders without its scattered light there, so it gets
/// one warning line naming the file and the object; UVs inside [0, 1] and techniques that read
/// no UVs get none.
#[test]
fn uvs_outside_the_unit_square_are_named_for_texture_space_diffusion() {
    let dir = out_dir().join("uv-range");
    std::fs::create_dir_all(&dir).unwrap();
    let quad = |name: &str, t: f32| {
        let obj = format!(
            "v 0 0 0\nv 40 0 0\nv 40 0 -40\nv 0 0 -40\nvt 0 0\nvt {t} 0\nvt {t} {t}\nvt 0 {t}\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"
        );
        std::fs::write(dir.join(format!("{name}.obj")), obj).unwrap();
    };
    quad("tiled", 2.0);
    quad("unit", 1.0);
    let scene = dir.join("uv-range.toml");
    std::fs::write(
        &scene,
        r#"[camera]
position = [20.0, 80.0, 20.0]
target = [20.0, 0.0, -20.0]
fov_y = 60.0
[output]
width = 48
height = 32
[[material]]
name = "m"
preset = "marble"
gaussians = { fit = "better-dipole", count = 4 }
[[object]]
name = "tiled"
mesh = "tiled.obj"
material = "m"
[[object]]
name = "unit"
mesh = "unit.obj"
material = "m"
translate = [0.0, 0.0, 1.0]
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
intensity = 3.0
shadow_map_size = 256
"#,
    )
    .unwrap();
    for (technique, expected) in [("tsd", 1), ("baseline", 0)] {
        let mut cmd = lucent();
        cmd.arg("render").arg(&scene).args(["--technique", technique, "-o"]).arg(dir.join(format!("{technique}.png")));
        let o = run_bounded(cmd, Duration::from_secs(120));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
        assert_eq!(warnings.len(), expected, "{technique}: {stderr}");
        if let Some(w) = warnings.first() {
            assert!(w.contains("uv-range.toml") && w.contains("\"tiled\"") && w.contains("outside [0, 1]"), "{w}");
            assert!(w.contains("100 %") && w.contains("tools/unwrap.py"), "{w}");
        }
    }
}

/// Interreflection's bounce light varies linearly between vertices: an object mostly in
/// triangles wider than a tenth of the scene is named in one warning (with the fix), and the
/// same plane in 40 x 40 quads is not.
#[test]
fn coarse_meshes_are_named_for_interreflection() {
    let dir = out_dir().join("coarse-bounce");
    std::fs::create_dir_all(&dir).unwrap();
    for (segments, expected) in [(1, 1), (40, 0)] {
        let scene = dir.join(format!("coarse-{segments}.toml"));
        std::fs::write(
            &scene,
            format!(
                r#"interreflection = true
[camera]
position = [0.0, 150.0, 250.0]
target = [0.0, 20.0, 0.0]
fov_y = 40.0
[output]
width = 48
height = 32
[[material]]
name = "grey"
diffuse = [0.5, 0.5, 0.5]
[[object]]
name = "ground"
shape = {{ type = "plane", size_x = 300.0, size_z = 300.0, segments = {segments} }}
material = "grey"
[[object]]
name = "ball"
shape = {{ type = "sphere", radius = 20.0, segments = 32 }}
material = "grey"
translate = [0.0, 20.0, 0.0]
[[light]]
type = "directional"
direction = [0.3, -1.0, 0.2]
intensity = 3.0
shadow_map_size = 256
"#
            ),
        )
        .unwrap();
        let mut cmd = lucent();
        cmd.arg("render").arg(&scene).arg("-o").arg(dir.join(format!("coarse-{segments}.png")));
        let o = run_bounded(cmd, Duration::from_secs(120));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{stderr}");
        let warnings: Vec<&str> = stderr.lines().filter(|l| l.starts_with("warning: ")).collect();
        assert_eq!(warnings.len(), expected, "segments = {segments}: {stderr}");
        if let Some(w) = warnings.first() {
            assert!(w.contains(&format!("coarse-{segments}.toml")) && w.contains("\"ground\""), "{w}");
            assert!(w.contains("100 %") && w.contains("interreflection") && w.contains("segments"), "{w}");
        }
    }
}

/// With no Vulkan driver (the loader pointed at an empty ICD list), one line says what is
/// missing and how to install lavapipe on Debian.
#[test]
fn no_vulkan_driver_is_one_clear_line() {
    let empty_dir = out_dir().join("no-icd");
    std::fs::create_dir_all(&empty_dir).unwrap();
    let empty_list = out_dir().join("no-icd.json");
    std::fs::write(&empty_list, "[]\n").unwrap();
    for icd in [&empty_dir, &empty_list] {
        let mut cmd = lucent();
        cmd.args(["render", "--width", "16", "--height", "16", "-o", "tests/output/hardening/never.png"]);
        cmd.env("VK_ICD_FILENAMES", icd).env("VK_DRIVER_FILES", icd).env_remove("VK_ADD_DRIVER_FILES");
        let o = run_bounded(cmd, Duration::from_secs(60));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{}: {stderr}", icd.display());
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{}: expected one line: {stderr}", icd.display());
        for part in ["error: ", "no Vulkan driver", "Vulkan 1.3", "apt-get install mesa-vulkan-drivers", "lavapipe"] {
            assert!(lines[0].contains(part), "{}: {part:?} missing in: {}", icd.display(), lines[0]);
        }
    }
}

/// The estimate is what the renderer allocates (within 1 % and 128 KiB: the driver's alignment
/// and the small buffers counted as one item), for every technique.
#[test]
fn memory_estimate_matches_the_allocations() {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let scene = Scene::default_scene();
    for (t, ss) in
        <Technique as clap::ValueEnum>::value_variants().iter().map(|t| (*t, 1)).chain([(Technique::SplatHier, 2)])
    {
        let mut o = RenderOptions::for_scene(&scene);
        (o.width, o.height, o.technique, o.supersample) = (64, 48, t, ss);
        o.tsd.map_resolution = Some(256);
        o.tsm.resolution = Some(512);
        o.splat.resolution = Some(128);
        let estimate = memory::estimate(&scene, &o).total();
        let before = ctx.allocation_stats().allocated_bytes;
        let mut r = Renderer::new(&ctx, &scene, o).unwrap();
        r.render().unwrap();
        let actual = ctx.allocation_stats().allocated_bytes - before;
        drop(r);
        let diff = estimate.abs_diff(actual);
        eprintln!("{t:?} x{ss}: estimated {estimate} B, allocated {actual} B");
        assert!(diff <= actual / 100 + 128 * 1024, "{t:?} x{ss}: estimated {estimate} B, allocated {actual} B");
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

/// A scene far over any device's memory is refused before anything is allocated: one line
/// with the figure, the budget and what to lower. (Without the estimate, the renderer would
/// start allocating 40 objects' 8192² maps and building their atlas maps on the CPU.)
#[test]
fn a_scene_over_the_memory_budget_is_refused_before_allocating() {
    let dir = out_dir();
    let scene = dir.join("huge-maps.toml");
    let mut text = String::from(
        "[camera]\nposition = [0.0, 0.0, 400.0]\ntarget = [0.0, 0.0, 0.0]\nfov_y = 40.0\n\
         [[material]]\nname = \"skin\"\npreset = \"skin1\"\ngaussians = \"skin-deon-2007\"\n\
         [[light]]\ntype = \"directional\"\ndirection = [0.0, 0.0, -1.0]\nintensity = 3.0\n",
    );
    for i in 0..40 {
        text += &format!(
            "[[object]]\nname = \"ball{i}\"\nshape = {{ type = \"sphere\", radius = 5.0, segments = 8 }}\n\
             material = \"skin\"\ntranslate = [{}.0, 0.0, 0.0]\nmap_resolution = 8192\n",
            (i % 8) * 12
        );
    }
    std::fs::write(&scene, text).unwrap();
    let mut cmd = lucent();
    cmd.arg("render").arg(&scene).args(["--width", "32", "--height", "32", "-o"]).arg(dir.join("never.png"));
    let o = run_bounded(cmd, Duration::from_secs(120));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    for part in ["huge-maps.toml", "GPU memory", "GiB", "tsd maps of", "lower map_resolution"] {
        assert!(lines[0].contains(part), "{part:?} missing in: {}", lines[0]);
    }
}

/// An allocation the device cannot hold is an error naming the resource, not a panic, and
/// leaves nothing behind (validation on, leaks counted at shutdown).
#[test]
fn allocation_failure_names_the_resource() {
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    let heap = ctx.memory_budget().bytes;
    // Larger than the heap (the allocator refuses it before asking the driver) but within
    // lavapipe's 4 GiB buffer size limit.
    let size = heap + (64 << 20);
    if size > u32::MAX as u64 {
        eprintln!("skipped: the heap ({heap} B) is larger than a buffer may be");
    } else {
        match Buffer::new(&ctx, size, raw::BufferUsageFlags::STORAGE_BUFFER, MemoryLocation::GpuOnly, "test.huge") {
            Ok(_) => panic!("a buffer larger than the heap was allocated"),
            Err(e @ VkError::Alloc { .. }) => assert!(e.to_string().contains("\"test.huge\""), "{e}"),
            Err(e) => panic!("expected an allocation error naming the buffer, got {e}"),
        }
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

/// Progress lines: drawn on a terminal (a pseudo-terminal made with `script`), nothing when
/// standard error is a pipe.
#[test]
fn progress_shows_on_a_terminal_and_is_quiet_otherwise() {
    let bin = env!("CARGO_BIN_EXE_lucent");
    let png = out_dir().join("progress.png");
    let args = format!("render --technique tsd --width 48 --height 32 -o {}", png.display());
    // Piped: stderr stays empty.
    let mut cmd = lucent();
    cmd.args(args.split(' '));
    let o = run_bounded(cmd, Duration::from_secs(120));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "stderr is not a terminal, yet: {}", String::from_utf8_lossy(&o.stderr));
    // On a terminal: the atlas maps and the render show a line.
    let Ok(script) = which("script") else {
        eprintln!("skipped the terminal half: no `script` (util-linux)");
        return;
    };
    let mut cmd = Command::new(script);
    cmd.args(["-qec", &format!("{bin} {args}"), "/dev/null"]).current_dir(env!("CARGO_MANIFEST_DIR"));
    let o = run_bounded(cmd, Duration::from_secs(120));
    let all = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{all}");
    for part in ["seam and atlas maps of \"sphere\"", "rendering default (48x32, tsd"] {
        assert!(all.contains(part), "{part:?} not shown on the terminal: {all}");
    }
}

fn which(name: &str) -> Result<PathBuf, ()> {
    std::env::var_os("PATH")
        .and_then(|p| std::env::split_paths(&p).map(|d| d.join(name)).find(|p| p.is_file()))
        .ok_or(())
}

/// Zero-area UV triangles, a UV sliver, a UV island of one texel, a zero-area triangle and
/// flipped winding (tests/fixtures/valid/degenerate.obj): finite stretch, irradiance, blurred
/// levels and output with every technique.
#[test]
fn degenerate_geometry_gives_finite_maps_and_images() {
    let scene = Scene::load(
        &common::repo().join("tests/fixtures/valid/degenerate.toml"),
        &LoadOptions { require_uvs: true, ..Default::default() },
    )
    .unwrap();
    let ctx = common::validated_context();
    let log = ctx.validation_log();
    for t in [Technique::Tsd, Technique::TsdTsm, Technique::Tsm, Technique::Baseline] {
        let mut o = RenderOptions::for_scene(&scene);
        o.technique = t;
        o.tsm.resolution = Some(128);
        let mut r = Renderer::new(&ctx, &scene, o).unwrap();
        let img = r.render().unwrap();
        let bad = img.hdr_rgba32f.iter().filter(|v| !v.is_finite()).count();
        assert_eq!(bad, 0, "{t:?}: {bad} non-finite output values");
        assert!(coverage(&img.ldr_rgba8) > 0.05, "{t:?}: the object is not in the image");
        for name in r.debug_image_names() {
            let (_, _, px) = r.read_image(&name).unwrap();
            let bad = px.iter().filter(|v| !v.is_finite()).count();
            assert_eq!(bad, 0, "{t:?}: {bad} non-finite values in {name}");
            if name == "tsd[0].stretch0" {
                // The sliver reached the map: its stretch is at the top of the half-float range.
                let max = px.iter().fold(0.0f32, |a, b| a.max(*b));
                assert!(max > 30_000.0, "{t:?}: the sliver's stretch is missing (max {max} mm per texel)");
            }
        }
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

//! The `lucent` binary on good and broken input: broken scenes print one clear error and exit
//! non-zero without a panic; the default render writes a PNG and an EXR.

use std::path::PathBuf;
use std::process::Command;

fn lucent() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_lucent"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/output/cli");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `lucent render <fixture>` and returns stderr after checking the failure is clean.
fn render_broken(fixture: &str) -> String {
    let out = out_dir().join(format!("{fixture}.png"));
    let _ = std::fs::remove_file(&out);
    let o =
        lucent().args(["render", &format!("tests/fixtures/broken/{fixture}.toml"), "-o"]).arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{fixture}: expected exit 1, got {:?}; stderr: {stderr}", o.status);
    assert!(!stderr.contains("panicked"), "{fixture}: panicked: {stderr}");
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "{fixture}: expected one error line, got: {stderr}");
    assert!(lines[0].starts_with("error: "), "{fixture}: {stderr}");
    assert!(lines[0].contains(&format!("{fixture}.toml")), "{fixture}: error does not name the scene file: {stderr}");
    assert!(!out.exists(), "{fixture}: no image may be written for a broken scene");
    stderr
}

#[test]
fn missing_mesh_is_a_clear_error() {
    let e = render_broken("missing_mesh");
    assert!(e.contains("mesh"), "{e}");
}

#[test]
fn negative_sigma_a_is_a_clear_error() {
    let e = render_broken("negative_sigma_a");
    assert!(e.contains("sigma_a"), "{e}");
}

#[test]
fn mesh_without_uvs_points_to_the_unwrap_tool() {
    let e = render_broken("no_uvs");
    assert!(e.contains("tools/unwrap.py"), "{e}");
}

#[test]
fn unknown_key_is_a_clear_error() {
    render_broken("unknown_key");
}

#[test]
fn missing_scene_file_is_a_clear_error() {
    let o = lucent().args(["render", "does/not/exist.toml", "-o", "tests/output/cli/never.png"]).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("does/not/exist.toml") && !stderr.contains("panicked"), "{stderr}");
}

#[test]
fn default_scene_renders_png_and_exr_with_validation() {
    let png = out_dir().join("default.png");
    let exr = out_dir().join("default.exr");
    let _ = std::fs::remove_file(&png);
    let _ = std::fs::remove_file(&exr);
    let o = lucent()
        .args(["render", "--validation", "--width", "160", "--height", "120", "-o"])
        .arg(&png)
        .arg("--exr")
        .arg(&exr)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for pass in ["shadow[0]", "surface", "tonemap"] {
        assert!(stdout.contains(pass), "pass {pass} not timed: {stdout}");
    }
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (160, 120));
    let hdr = image::open(&exr).unwrap().to_rgba32f();
    assert_eq!(hdr.dimensions(), (160, 120));
    // Linear HDR: the lit sphere must be brighter than the background and all values finite.
    assert!(hdr.pixels().all(|p| p.0.iter().all(|v| v.is_finite())));
    let max = hdr.pixels().map(|p| p[0]).fold(0.0f32, f32::max);
    assert!(max > 0.2, "EXR looks black: max red {max}");
}

/// `--mesh` renders one OBJ as a user would first try it: framed, lit, in a preset material.
#[test]
fn mesh_renders_with_a_preset_material() {
    let png = out_dir().join("mesh.png");
    let _ = std::fs::remove_file(&png);
    let o = lucent()
        .args([
            "render",
            "--mesh",
            "tests/fixtures/valid/quad.obj",
            "--scale",
            "5",
            "--material",
            "skin1",
            "--width",
            "96",
            "--height",
            "64",
            "--validation",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (96, 64));
    let lit = img.pixels().filter(|p| p[0] > 60).count();
    assert!(lit > 96 * 64 / 20, "the quad should fill part of the frame, {lit} lit pixels");
}

/// A mesh without UVs under texture-space diffusion: one clear error with both ways out.
#[test]
fn mesh_without_uvs_under_tsd_names_both_fixes() {
    let o = lucent()
        .args(["render", "--mesh", "tests/fixtures/broken/no_uvs.obj", "-o", "tests/output/cli/never.png"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("tools/unwrap.py") && stderr.contains("--technique tsm") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().filter(|l| !l.trim().is_empty()).count(), 1, "{stderr}");
}

/// A light-view map whose sample nodes would not fit one storage buffer (128 MiB, what every
/// Vulkan device binds) is refused with one line naming the limit and the size that fits; at
/// 2048^2 each light's hierarchy is 5.6 million nodes. (Before, such a map was bound past the
/// device's limit, which only the validation layer reported.)
#[test]
fn a_light_view_map_too_large_for_splatting_is_a_clear_error() {
    let o = lucent()
        .args(["render", "scenes/spheres.toml", "--technique", "splat-hier", "--light-view-resolution", "2048"])
        .args(["-o", "tests/output/cli/never.png"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("128 MiB") && stderr.contains("--light-view-resolution 1024"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.lines().filter(|l| !l.trim().is_empty()).count(), 1, "{stderr}");
}

/// Output names whose extension is not the format written are refused before rendering, with
/// one line naming the file and the option that writes the other format.
#[test]
fn output_names_must_match_their_formats() {
    for (args, needle) in [
        (vec!["-o", "tests/output/cli/never.exr"], "--exr FILE.exr"),
        (vec!["-o", "tests/output/cli/never_exr.png", "--exr", "tests/output/cli/never.png"], "must name a .exr"),
    ] {
        // Files a run that did write them left behind would make the last check pass or fail
        // for the wrong reason.
        let outputs: Vec<&str> = args.iter().copied().filter(|a| a.starts_with("tests/output/")).collect();
        for f in &outputs {
            let _ = std::fs::remove_file(f);
        }
        let o = lucent().args(["render"]).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle) && stderr.contains("never.") && !stderr.contains("panicked"),
            "{args:?}: {stderr}"
        );
        for f in &outputs {
            assert!(!std::path::Path::new(f).exists(), "{args:?}: nothing is written ({f})");
        }
    }
}

/// Bad `--mesh` arguments are one clear error each.
#[test]
fn mesh_arguments_are_checked() {
    for (args, needle) in [
        (vec!["render", "--mesh", "tests/fixtures/valid/quad.obj", "--scale", "-1"], "--scale"),
        (vec!["render", "--mesh", "tests/fixtures/valid/quad.obj", "--material", "jade"], "jade"),
        (vec!["render", "--mesh", "tests/fixtures/broken/nonfinite.obj"], "non-finite"),
        (vec!["render", "--mesh", "does/not/exist.obj"], "exist.obj"),
    ] {
        let o = lucent().args(&args).args(["-o", "tests/output/cli/never.png"]).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(needle) && !stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

//! Golden-image tests: headless renders on lavapipe with validation on, compared with committed
//! references in tests/golden/. Re-bless with `LUCENT_BLESS=1 cargo test --test golden` after
//! looking at the new images in tests/output/ (or the goldens' git diff).

mod common;

use common::*;
use lucent::render::{RenderOptions, Technique};
use lucent::scene::Scene;

/// lavapipe renders bit-identically across runs and thread counts (measured), so the goldens
/// were made on Mesa 22.3.6 llvmpipe and hold exactly there. The tolerance leaves room for other
/// drivers and Mesa versions: rasterisation rules at silhouette edges and shadow-map PCF can move
/// a few edge pixels (allow 0.5% of pixels beyond 12/255), and transcendental precision can shift
/// smooth shading by a level or two (mean error under 1/255).
const BASELINE: Tolerance = Tolerance { pixel_threshold: 12, max_fraction: 0.005, max_mean_error: 1.0 };

fn small(scene: &Scene) -> RenderOptions {
    let mut o = RenderOptions::for_scene(scene);
    o.width = 256;
    o.height = 256;
    o
}

#[test]
fn default_scene_baseline() {
    let scene = Scene::default_scene();
    let img = render_validated(&scene, small(&scene));
    check_golden("default-baseline", &img, BASELINE);
}

#[test]
fn spheres_baseline() {
    let scene = load_scene("scenes/spheres.toml");
    let img = render_validated(&scene, small(&scene));
    check_golden("spheres-baseline", &img, BASELINE);
}

/// Texture-space diffusion: 512^2 maps keep the test cheap on lavapipe. Same tolerance reasoning
/// as BASELINE; the blur chain is deterministic too.
const TSD: Tolerance = BASELINE;

fn small_tsd(scene: &Scene) -> RenderOptions {
    let mut o = small(scene);
    o.technique = Technique::Tsd;
    o.tsd.map_resolution = Some(512);
    o
}

/// Scenes from the asset pack; `tools/setup.sh` installs it (CI always has it).
fn asset_scene(rel: &str) -> Scene {
    let dir = lucent::scene::resolve_assets_dir(None);
    assert!(
        dir.join("lee-perry-smith").is_dir(),
        "asset pack not found in {}: run `bash tools/setup.sh` (or set LUCENT_ASSETS)",
        dir.display()
    );
    let opts = lucent::scene::LoadOptions { require_uvs: true, ..Default::default() };
    Scene::load(&repo().join(rel), &opts).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn spheres_tsd() {
    let scene = load_scene("scenes/spheres.toml");
    let img = render_validated(&scene, small_tsd(&scene));
    check_golden("spheres-tsd", &img, TSD);
}

#[test]
fn skin_tsd() {
    let scene = asset_scene("scenes/skin.toml");
    let img = render_validated(&scene, small_tsd(&scene));
    check_golden("skin-tsd", &img, TSD);
}

#[test]
fn marble_tsd() {
    let scene = asset_scene("scenes/marble.toml");
    let img = render_validated(&scene, small_tsd(&scene));
    check_golden("marble-tsd", &img, TSD);
}

/// The Stanford bunny with the UV atlas that tools/unwrap.py made in setup (the original has no
/// UVs): texture-space diffusion across its 39 charts must show no seams.
#[test]
fn bunny_tsd() {
    let scene = asset_scene("scenes/bunny.toml");
    let img = render_validated(&scene, small_tsd(&scene));
    check_golden("bunny-tsd", &img, TSD);
}

fn small_technique(scene: &Scene, technique: Technique) -> RenderOptions {
    let mut o = small_tsd(scene);
    o.technique = technique;
    o.tsm.resolution = Some(1024);
    o
}

/// Translucent shadow maps on the back-lit test views (1024^2 TSMs): the ear glows red, and
/// light comes through the bust's ear. Same tolerance reasoning as BASELINE.
const TSM: Tolerance = BASELINE;

#[test]
fn skin_backlit_tsd_tsm() {
    let scene = asset_scene("scenes/skin-backlit.toml");
    let img = render_validated(&scene, small_technique(&scene, Technique::TsdTsm));
    check_golden("skin-backlit-tsd-tsm", &img, TSM);
}

#[test]
fn marble_backlit_tsd_tsm() {
    let scene = asset_scene("scenes/marble-backlit.toml");
    let img = render_validated(&scene, small_technique(&scene, Technique::TsdTsm));
    check_golden("marble-backlit-tsd-tsm", &img, TSM);
}

#[test]
fn skin_backlit_tsm() {
    let scene = asset_scene("scenes/skin-backlit.toml");
    let img = render_validated(&scene, small_technique(&scene, Technique::Tsm));
    check_golden("skin-backlit-tsm", &img, TSM);
}

/// Splatting on the head and the bust (256^2 light-view samples, default cluster threshold).
/// Same tolerance reasoning as BASELINE: the splats add up in a fixed order per pixel only up to
/// the rasteriser's ordering of instances, which lavapipe keeps; float addition order elsewhere
/// moves a level at most.
fn small_splat(scene: &Scene, technique: Technique) -> RenderOptions {
    let mut o = small(scene);
    o.technique = technique;
    o.splat.resolution = Some(256);
    o
}

#[test]
fn skin_splat() {
    let scene = asset_scene("scenes/skin.toml");
    check_golden("skin-splat", &render_validated(&scene, small_splat(&scene, Technique::Splat)), BASELINE);
}

#[test]
fn skin_splat_hier() {
    let scene = asset_scene("scenes/skin.toml");
    check_golden("skin-splat-hier", &render_validated(&scene, small_splat(&scene, Technique::SplatHier)), BASELINE);
}

#[test]
fn marble_backlit_splat() {
    let scene = asset_scene("scenes/marble-backlit.toml");
    check_golden("marble-backlit-splat", &render_validated(&scene, small_splat(&scene, Technique::Splat)), BASELINE);
}

#[test]
fn marble_backlit_splat_hier() {
    let scene = asset_scene("scenes/marble-backlit.toml");
    check_golden(
        "marble-backlit-splat-hier",
        &render_validated(&scene, small_splat(&scene, Technique::SplatHier)),
        BASELINE,
    );
}

/// The comparator must catch a deliberate change: paint a square into the committed golden and
/// check that the comparison fails and writes the diff image.
#[test]
fn changed_golden_fails_and_writes_diff() {
    let golden = repo().join("tests/golden/spheres-baseline.png");
    let mut changed = image::open(&golden).expect("committed golden").to_rgba8();
    for y in 100..130 {
        for x in 100..130 {
            changed.put_pixel(x, y, image::Rgba([255, 0, 255, 255]));
        }
    }
    let diff = output_dir().join("changed-golden-diff.png");
    let _ = std::fs::remove_file(&diff);
    let r = compare_with_file("changed-golden", &changed, &golden, &BASELINE);
    assert!(r.is_err(), "a 30x30 magenta square must fail the comparison: {r:?}");
    assert!(diff.exists(), "diff image not written");
    // And the unchanged golden passes against itself.
    let same = image::open(&golden).unwrap().to_rgba8();
    assert!(compare_with_file("same-golden", &same, &golden, &BASELINE).is_ok());
}

#[test]
fn black_image_is_rejected() {
    let black = image::RgbaImage::from_pixel(64, 64, image::Rgba([0, 0, 0, 255]));
    let r = std::panic::catch_unwind(|| assert_has_content(&black, "black"));
    assert!(r.is_err(), "a black image must not count as content");
}

/// The optimised texture-space diffusion (culling, per-frame resolution, multiresolution chain,
/// per-pixel translucency from its levels) against the unoptimised path (`--tsd-reference`), on
/// the four skin and marble scenes with their own maps: issue 13 allows the optimisation 2 %
/// relative RMSE on linear radiance. It measures at 1280x720; a quarter of the pixels gives the
/// same figures within 0.1 points (`examples/tsd_paths.rs --size`: 0.5-1.6 %). Smaller views or
/// maps are not the setting the bound is for (at 256² with 512² maps the culled chain's coarse
/// texels give 0.8-2.6 %). With the half-size visibility pre-pass this failed on skin-backlit
/// (tsd+tsm 2.2 %: black pixels where the camera sees into the open neck through a sliver the
/// pre-pass missed).
#[test]
fn the_optimised_path_stays_within_two_percent_of_the_reference() {
    let ctx = validated_context();
    let log = ctx.validation_log();
    let mut report = Vec::new();
    for path in ["scenes/skin.toml", "scenes/skin-backlit.toml", "scenes/marble.toml", "scenes/marble-backlit.toml"] {
        let scene = asset_scene(path);
        for technique in [Technique::Tsd, Technique::TsdTsm] {
            let run = |reference: bool| {
                let mut o = RenderOptions::for_scene(&scene);
                (o.width, o.height, o.technique) = (640, 360, technique);
                o.tsd.reference = reference;
                lucent::render::Renderer::new(&ctx, &scene, o).unwrap().render().unwrap().hdr_rgba32f
            };
            let (optimised, reference) = (run(false), run(true));
            let e = lucent::app::compare::rel_rmse(&optimised, &reference, 640, 360);
            report.push((format!("{path} {technique:?}: {:.2} %", 100.0 * e), e));
        }
    }
    let lines: Vec<&str> = report.iter().map(|(l, _)| l.as_str()).collect();
    eprintln!("{}", lines.join("\n"));
    for (line, e) in &report {
        assert!(*e < 0.02, "optimised against the reference path, over 2 %: {line}");
    }
    drop(ctx);
    assert!(log.messages().is_empty(), "{}", log.messages().join("\n"));
}

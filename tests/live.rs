//! What the desktop demo changes between frames without recreating the renderer (moved lights,
//! subsurface sliders), and the swapchain output stage (blit, capture, present), headless with
//! validation on.

mod common;

use glam::Vec3;
use lucent::render::frame::{FrameTarget, Output};
use lucent::render::{RenderOptions, Renderer, SubsurfaceSettings, Technique};
use lucent::scene::{LightKind, Scene};
use lucent::vk::{raw, Buffer, Context, ContextOptions, Image, ImageDesc, MemoryLocation, SubmitSync};

fn options(scene: &Scene, technique: Technique) -> RenderOptions {
    let mut o = RenderOptions::for_scene(scene);
    o.width = 96;
    o.height = 72;
    o.technique = technique;
    o.tsd.map_resolution = Some(128);
    o.tsm.resolution = Some(128);
    o
}

/// The demo's default options: texture-space diffusion on its unculled path, whose maps depend
/// on the lights only (frames that only move the camera reuse them) and which takes a new
/// scattering width live.
fn demo_options(scene: &Scene, technique: Technique) -> RenderOptions {
    let mut o = options(scene, technique);
    o.tsd.reference = true;
    o
}

fn check_log(ctx: std::sync::Arc<Context>) {
    let log = ctx.validation_log();
    drop(ctx);
    let msgs = log.messages();
    assert!(msgs.is_empty(), "{} validation message(s):\n{}", msgs.len(), msgs.join("\n"));
}

/// The scene's lights with the key light (directional) from behind the objects and the spot
/// moved around, as the demo's light controls give them.
fn moved_lights(scene: &Scene) -> Vec<lucent::scene::Light> {
    let mut lights = scene.lights.clone();
    lights[0].kind = LightKind::Directional { direction: Vec3::new(-0.3, -0.4, 0.85).normalize() };
    if let LightKind::Spot { position, inner_cone_deg, outer_cone_deg, .. } = lights[1].kind {
        let p = position + Vec3::new(-120.0, 20.0, 40.0);
        let target = Vec3::new(-22.0, 30.0, 0.0);
        lights[1].kind =
            LightKind::Spot { position: p, direction: (target - p).normalize(), inner_cone_deg, outer_cone_deg };
    }
    lights[1].intensity *= 1.5;
    lights
}

/// `set_lights` refits the shadow maps and the light-view (TSM) matrices: the frame equals the
/// one a renderer made with those lights gives. Breaking the refit (e.g. keeping the shadow
/// matrix of creation) makes the images differ.
#[test]
fn moved_lights_render_like_a_renderer_made_with_them() {
    let ctx = common::validated_context();
    {
        let scene = Scene::default_scene();
        let moved = moved_lights(&scene);
        let mut fresh_scene = scene.clone();
        fresh_scene.lights = moved.clone();
        // tsd+tsm and splatting keep light-view maps; every technique has shadow maps.
        for technique in [Technique::TsdTsm, Technique::SplatHier] {
            let mut live = Renderer::new(&ctx, &scene, options(&scene, technique)).unwrap();
            let before = live.render().unwrap();
            live.set_lights(&moved).unwrap();
            assert_eq!(live.lights(), &moved[..]);
            let after = live.render().unwrap();
            assert_ne!(before.ldr_rgba8, after.ldr_rgba8, "{technique:?}: moving the lights changes the image");
            let mut fresh = Renderer::new(&ctx, &fresh_scene, options(&fresh_scene, technique)).unwrap();
            let expected = fresh.render().unwrap();
            assert!(
                after.ldr_rgba8 == expected.ldr_rgba8,
                "{technique:?}: set_lights differs from a renderer made with those lights"
            );

            // Lights that need new maps are refused with a clear error, and the renderer still works.
            let e = live.set_lights(&moved[..1]).unwrap_err().to_string();
            assert!(e.contains("1 lights given, the scene has 2"), "{e}");
            let mut point = moved.clone();
            point[0].kind = LightKind::Point { position: Vec3::new(0.0, 300.0, 0.0) };
            assert!(live.set_lights(&point).unwrap_err().to_string().contains("changes its kind"));
            assert!(live.render().unwrap().ldr_rgba8 == expected.ldr_rgba8);
        }
    }
    check_log(ctx);
}

/// Hierarchical splatting's cluster threshold is a tunable: the panel shows it, and setting it
/// renders what a renderer made with that threshold renders. The other techniques have none.
/// (Without the near field: at 96 x 72 it would gather every Gaussian, and the cut, which the
/// threshold moves, would splat none.)
#[test]
fn the_cluster_threshold_is_a_live_setting_of_hierarchical_splatting() {
    let ctx = common::validated_context();
    {
        let scene = Scene::default_scene();
        let splat_hier = || {
            let mut o = options(&scene, Technique::SplatHier);
            o.splat.near_field = false;
            o
        };
        let mut live = Renderer::new(&ctx, &scene, splat_hier()).unwrap();
        let t = live.tunables();
        assert_eq!(t.len(), 1, "{t:?}");
        assert_eq!((t[0].name, t[0].value), ("cluster_threshold", lucent::render::splat::DEFAULT_THRESHOLD));
        let before = live.render().unwrap();
        live.set_tunable("cluster_threshold", 3.0).unwrap();
        assert_eq!(live.tunables()[0].value, 3.0);
        let after = live.render().unwrap();
        assert_ne!(before.ldr_rgba8, after.ldr_rgba8, "a coarser cut changes the image");
        let mut o = splat_hier();
        o.splat.threshold = 3.0;
        let expected = Renderer::new(&ctx, &scene, o).unwrap().render().unwrap();
        assert!(after.ldr_rgba8 == expected.ldr_rgba8, "the live threshold differs from a new renderer's");
        assert!(live.set_tunable("cluster_threshold", -1.0).unwrap_err().to_string().contains(">= 0"));
        assert!(live.set_tunable("sharpness", 1.0).unwrap_err().to_string().contains("no setting \"sharpness\""));
        for technique in [Technique::Baseline, Technique::Tsd, Technique::TsdTsm, Technique::Tsm, Technique::Splat] {
            let r = Renderer::new(&ctx, &scene, options(&scene, technique)).unwrap();
            assert!(r.tunables().is_empty(), "{technique:?}");
        }
    }
    check_log(ctx);
}

/// Renders with `o`, applies `settings` live, and checks the image changed and equals that of a
/// renderer made with them; returns the live renderer and that image.
fn apply_live(
    ctx: &std::sync::Arc<Context>,
    scene: &Scene,
    o: RenderOptions,
    settings: &SubsurfaceSettings,
    what: &str,
) -> (Renderer, Vec<u8>) {
    let mut live = Renderer::new(ctx, scene, o.clone()).unwrap();
    let before = live.render().unwrap();
    live.set_subsurface(settings).unwrap();
    let after = live.render().unwrap();
    assert_ne!(before.ldr_rgba8, after.ldr_rgba8, "{what}: the settings change the image");
    let expected =
        Renderer::new(ctx, scene, RenderOptions { subsurface: settings.clone(), ..o }).unwrap().render().unwrap();
    assert!(after.ldr_rgba8 == expected.ldr_rgba8, "{what}: live settings differ from a new renderer's");
    (live, expected.ldr_rgba8)
}

/// The sliders that live in the per-object uniform blocks (scattering-width scale,
/// translucency strength, albedo mix) apply without a new renderer and give what a renderer
/// made with them gives, for texture-space diffusion (whose stretch maps are blurred again) and
/// translucent shadow maps; on the optimised texture-space path all but the width scale.
#[test]
fn subsurface_settings_apply_live_like_a_renderer_made_with_them() {
    let ctx = common::validated_context();
    {
        let mut scene = Scene::default_scene();
        scene.lights = moved_lights(&scene);
        let settings = SubsurfaceSettings { albedo_mix: 0.2, width_scale: 2.5, translucency_scale: 3.0 };
        for technique in [Technique::TsdTsm, Technique::Tsm, Technique::SplatHier] {
            let o = demo_options(&scene, technique);
            let (mut live, expected) = apply_live(&ctx, &scene, o, &settings, &format!("{technique:?}"));
            let bad = SubsurfaceSettings { width_scale: 0.0, ..settings.clone() };
            assert!(live.set_subsurface(&bad).unwrap_err().to_string().contains("scattering-width scale"));
            // A setting the technique does not have is an error naming it; the renderer still works.
            let e = live.set_tunable("sharpness", 0.5).unwrap_err().to_string();
            assert!(e.contains("no setting \"sharpness\""), "{e}");
            assert!(live.render().unwrap().ldr_rgba8 == expected);
        }
        // The optimised path bakes the pre-scatter albedo albedo^mix into its texture-space
        // G-buffer at load; a new mix must bake it again (the width scale is fixed there).
        let settings = SubsurfaceSettings { albedo_mix: 0.2, width_scale: 1.0, translucency_scale: 3.0 };
        for technique in [Technique::Tsd, Technique::TsdTsm] {
            apply_live(&ctx, &scene, options(&scene, technique), &settings, &format!("{technique:?} optimised"));
        }
    }
    check_log(ctx);
}

/// The window's output stage without a window: the frame is blitted into a BGRA image (what
/// X11 swapchains have), copied into a capture buffer and transitioned for presentation. At the
/// renderer's size the capture is the headless image with red and blue swapped; at twice the
/// size it is scaled up.
#[test]
fn the_swapchain_output_blits_captures_and_presents() {
    // VK_KHR_surface needs no display; it lets the device enable VK_KHR_swapchain, whose
    // presentation layout the output stage uses.
    let ctx = Context::new(&ContextOptions {
        validation: true,
        device: std::env::var("LUCENT_TEST_DEVICE").ok(),
        surface_extensions: vec![c"VK_KHR_surface".to_owned()],
    })
    .unwrap();
    {
        let scene = Scene::default_scene();
        let mut r = Renderer::new(&ctx, &scene, options(&scene, Technique::Baseline)).unwrap();
        let headless = r.render().unwrap();
        use raw::ImageUsageFlags as U;
        let color = Image::new(
            &ctx,
            ImageDesc::new_2d(96, 72, raw::Format::R8G8B8A8_UNORM, U::COLOR_ATTACHMENT | U::TRANSFER_SRC),
            "color",
        )
        .unwrap();
        for (w, h) in [(96u32, 72u32), (192, 144)] {
            let usage = U::COLOR_ATTACHMENT | U::TRANSFER_DST | U::TRANSFER_SRC;
            let fake = Image::new(&ctx, ImageDesc::new_2d(w, h, raw::Format::B8G8R8A8_UNORM, usage), "fake-swapchain")
                .unwrap();
            let capture = Buffer::new(
                &ctx,
                w as u64 * h as u64 * 4,
                raw::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                "capture",
            )
            .unwrap();
            let target = FrameTarget {
                color: &color,
                output: Output::Swapchain { image: &fake, capture: Some(&capture) },
                overlay: None,
                sync: SubmitSync::default(),
                acquired: false,
            };
            let ticket = r.render_into(&target).unwrap();
            let names: Vec<String> = r.finish(ticket).unwrap().into_iter().map(|(n, _)| n).collect();
            assert!(names.ends_with(&["blit".into(), "readback".into(), "present".into()]), "{names:?}");
            let bgra = &capture.mapped().unwrap()[..(w * h * 4) as usize];
            if w == 96 {
                let rgba: Vec<u8> = bgra.chunks(4).flat_map(|p| [p[2], p[1], p[0], p[3]]).collect();
                assert!(rgba == headless.ldr_rgba8, "a 1:1 blit is the headless image");
            } else {
                // Pixel (2x, 2y) of the upscaled image is close to pixel (x, y).
                let (x, y) = (40usize, 30usize);
                let src = &headless.ldr_rgba8[(y * 96 + x) * 4..][..3];
                let dst = &bgra[((2 * y) * 192 + 2 * x) * 4..][..3];
                let d = (0..3).map(|c| (src[c] as i32 - dst[2 - c] as i32).abs()).max().unwrap();
                assert!(d < 40, "upscaled pixel {dst:?} vs {src:?}");
            }
            r.forget(&fake);
        }
    }
    check_log(ctx);
}

/// With reuse on (the demo), a frame where only the camera moved keeps the shadow maps and the
/// technique's maps of the frame before (they depend on the lights, not the camera) and still
/// renders exactly what a renderer running every pass renders; moving the lights makes the
/// next frame run them again.
#[test]
fn frames_that_only_move_the_camera_reuse_the_light_work() {
    let ctx = common::validated_context();
    {
        let scene = Scene::default_scene();
        let mut camera = scene.camera;
        camera.position = camera.target + (camera.position - camera.target) * 1.3 + Vec3::new(40.0, 0.0, 0.0);
        let moved = moved_lights(&scene);
        for technique in [Technique::TsdTsm, Technique::Tsm] {
            let mut live = Renderer::new(&ctx, &scene, demo_options(&scene, technique)).unwrap();
            let mut full = Renderer::new(&ctx, &scene, demo_options(&scene, technique)).unwrap();
            live.set_reuse_light_work(true);
            let first = live.render().unwrap();
            assert!(!live.reused_light_work(), "the first frame renders every map");
            assert!(first.timings.iter().any(|(n, _)| n.starts_with("shadow[")));
            live.set_camera(camera);
            full.set_camera(camera);
            let reused = live.render().unwrap();
            assert!(live.reused_light_work(), "{technique:?}: only the camera moved");
            assert!(!reused.timings.iter().any(|(n, _)| n.starts_with("shadow[") || n.starts_with("tsm[")));
            assert!(reused.ldr_rgba8 == full.render().unwrap().ldr_rgba8, "{technique:?}: reused maps differ");

            live.set_lights(&moved).unwrap();
            full.set_lights(&moved).unwrap();
            let relit = live.render().unwrap();
            assert!(!live.reused_light_work(), "moved lights render the maps again");
            assert!(relit.ldr_rgba8 == full.render().unwrap().ldr_rgba8, "{technique:?}: after the lights moved");
        }
    }
    check_log(ctx);
}

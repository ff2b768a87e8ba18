//! Which part of splat-hier's error at coarse cluster thresholds comes from what: each run
//! switches one part off (the low-resolution target, the near field, the blended cut) and
//! prints the splat count and the relative RMSE against flat splatting of the same 1024^2
//! samples. The issue-11 closing note quotes its output.
//!
//! `cargo run --release --example splat_parts -- scenes/marble.toml`
use lucent::app::compare::rel_rmse;
use lucent::render::{RenderOptions, Renderer, Technique};
use lucent::scene::{LoadOptions, Scene};

type Tweak = fn(&mut RenderOptions);

fn main() -> anyhow::Result<()> {
    let path = std::env::args().nth(1).unwrap_or_else(|| "scenes/marble.toml".into());
    let scene = Scene::load(std::path::Path::new(&path), &LoadOptions::default())?;
    let ctx = lucent::vk::Context::new(&Default::default())?;
    let (w, h) = (scene.width, scene.height);
    let run = |technique: Technique, threshold: f32, tweak: Tweak| -> anyhow::Result<(Vec<f32>, f64)> {
        let mut o = RenderOptions::for_scene(&scene);
        o.technique = technique;
        o.splat.resolution = Some(1024);
        o.splat.threshold = threshold;
        tweak(&mut o);
        let mut r = Renderer::new(&ctx, &scene, o)?;
        let img = r.render()?;
        let splats = r.technique_stats().iter().find(|(n, _)| n == "splats").map(|(_, v)| *v).unwrap_or(0.0);
        Ok((img.hdr_rgba32f, splats))
    };
    let (flat, _) = run(Technique::Splat, 0.0, |_| {})?;
    let parts: [(&str, Tweak); 4] = [
        ("default", |_| {}),
        ("no low-resolution target", |o| o.splat.low_resolution = false),
        ("no near field", |o| o.splat.near_field = false),
        ("hard cut (no blending)", |o| o.splat.hard_cut = true),
    ];
    for threshold in [4.0f32, 16.0] {
        for (name, tweak) in parts {
            let (img, splats) = run(Technique::SplatHier, threshold, tweak)?;
            println!("t={threshold} {name}: {splats} splats, relative RMSE {:.4}", rel_rmse(&img, &flat, w, h));
        }
    }
    Ok(())
}

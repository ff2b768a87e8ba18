//! Debug helper: renders a scene with TSD and writes each map of the first TSD object as PNG.
//! `cargo run --example dump_tsd -- [scene.toml] OUT_DIR`
use lucent::render::{RenderOptions, Renderer, Technique, TsdMapKind};
use lucent::scene::{LoadOptions, Scene};
use lucent::vk::{Context, ContextOptions};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (scene, out) = match args.as_slice() {
        [out] => (Scene::default_scene(), out.clone()),
        [s, out] => (Scene::load(s.as_ref(), &LoadOptions { require_uvs: true, ..Default::default() })?, out.clone()),
        _ => anyhow::bail!("usage: dump_tsd [scene.toml] OUT_DIR"),
    };
    std::fs::create_dir_all(&out)?;
    let ctx = Context::new(&ContextOptions::default())?;
    let mut o = RenderOptions::for_scene(&scene);
    o.technique = Technique::Tsd;
    let mut r = Renderer::new(&ctx, &scene, o)?;
    r.render()?;
    let mut kinds = vec![TsdMapKind::Raw, TsdMapKind::Dilated];
    for l in 0..8 {
        kinds.push(TsdMapKind::Level(l));
        kinds.push(TsdMapKind::StretchLevel(l));
    }
    for k in kinds {
        let Ok((res, px)) = r.read_tsd_map(0, k) else { continue };
        let max = px.chunks(4).map(|p| p[0].max(p[1]).max(p[2])).fold(1e-6f32, f32::max);
        let img = image::RgbImage::from_fn(res, res, |x, y| {
            let p = &px[((y * res + x) * 4) as usize..][..3];
            image::Rgb([0, 1, 2].map(|c| (p[c] / max * 255.0).clamp(0.0, 255.0) as u8))
        });
        let name = format!("{out}/{k:?}.png").replace(['(', ')'], "");
        img.save(&name)?;
        println!("{name}: max {max}");
    }
    Ok(())
}

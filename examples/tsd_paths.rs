//! The optimised texture-space diffusion against its reference path (`TsdSettings::reference`):
//! tsd, and tsd+tsm with the translucency term per pixel (the default) and in texture space
//! (`TsdSettings::texture_space_translucency`). Relative RMSE of the linear images per scene;
//! the issue-13 closing note quotes its output (the optimisation may cost 2 %).
//!
//! `cargo run --release --example tsd_paths -- [--size 1280x720] [--map-resolution N]
//! scenes/skin-backlit.toml ...` (default: each scene's own size; `--map-resolution` fixes the
//! optimised path's maps at N, to see what a smaller size class costs; the reference path keeps
//! the object's own `map_resolution`).
use lucent::app::compare::rel_rmse;
use lucent::render::{RenderOptions, Renderer, Technique};
use lucent::scene::{LoadOptions, Scene};

/// With `LUCENT_DUMP=DIR`: both images (Reinhard-mapped PNG) and their difference (red: the
/// optimised path brighter, blue: darker; full scale at 10 % of the reference's mean).
fn dump(dir: &std::path::Path, scene: &str, name: &str, a: &[f32], b: &[f32], w: u32, h: u32) -> anyhow::Result<()> {
    let stem = std::path::Path::new(scene).file_stem().and_then(|s| s.to_str()).unwrap_or("scene");
    let tone = |v: f32| ((v / (1.0 + v)).powf(1.0 / 2.2) * 255.0) as u8;
    let (mut sum, mut n) = (0.0f64, 0usize);
    for p in b.chunks(4).filter(|p| p[3] > 0.0) {
        sum += f64::from(p[0] + p[1] + p[2]) / 3.0;
        n += 1;
    }
    let scale = 0.1 * (sum / n.max(1) as f64) as f32;
    let mut ia = image::RgbImage::new(w, h);
    let mut ib = image::RgbImage::new(w, h);
    let mut id = image::RgbImage::new(w, h);
    for (i, (pa, pb)) in a.chunks(4).zip(b.chunks(4)).enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        ia.put_pixel(x, y, image::Rgb([tone(pa[0]), tone(pa[1]), tone(pa[2])]));
        ib.put_pixel(x, y, image::Rgb([tone(pb[0]), tone(pb[1]), tone(pb[2])]));
        let d = ((pa[0] + pa[1] + pa[2]) - (pb[0] + pb[1] + pb[2])) / 3.0 / scale;
        let c = (d.abs().min(1.0) * 255.0) as u8;
        id.put_pixel(x, y, if d > 0.0 { image::Rgb([c, 0, 0]) } else { image::Rgb([0, 0, c]) });
    }
    std::fs::create_dir_all(dir)?;
    ia.save(dir.join(format!("{stem}-{name}.png")))?;
    ib.save(dir.join(format!("{stem}-reference.png")))?;
    id.save(dir.join(format!("{stem}-{name}-diff.png")))?;
    if std::env::var_os("LUCENT_DUMP_RAW").is_some() {
        std::fs::write(dir.join(format!("{stem}-{name}.f32")), bytemuck::cast_slice(a))?;
        std::fs::write(dir.join(format!("{stem}-reference.f32")), bytemuck::cast_slice(b))?;
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let ctx = lucent::vk::Context::new(&Default::default())?;
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut size = None;
    if let Some(i) = args.iter().position(|a| a == "--size") {
        let v = args.get(i + 1).ok_or_else(|| anyhow::anyhow!("--size needs WxH"))?.clone();
        let (w, h) = v.split_once('x').ok_or_else(|| anyhow::anyhow!("--size {v}: expected WxH"))?;
        size = Some((w.parse::<u32>()?, h.parse::<u32>()?));
        args.drain(i..i + 2);
    }
    let mut map_resolution = None;
    if let Some(i) = args.iter().position(|a| a == "--map-resolution") {
        let v = args.get(i + 1).ok_or_else(|| anyhow::anyhow!("--map-resolution needs N"))?.clone();
        map_resolution =
            Some(v.parse::<u32>().map_err(|_| anyhow::anyhow!("--map-resolution {v}: expected a number"))?);
        args.drain(i..i + 2);
    }
    for path in args {
        let opts = LoadOptions { require_uvs: true, ..Default::default() };
        let mut scene = Scene::load(std::path::Path::new(&path), &opts)?;
        if let Some((w, h)) = size {
            (scene.width, scene.height) = (w, h);
        }
        let run = |technique: Technique, reference: bool, texture_space: bool| -> anyhow::Result<Vec<f32>> {
            let mut o = RenderOptions::for_scene(&scene);
            o.technique = technique;
            o.tsd.reference = reference;
            o.tsd.texture_space_translucency = texture_space;
            if !reference {
                o.tsd.map_resolution = map_resolution;
            }
            Ok(Renderer::new(&ctx, &scene, o)?.render()?.hdr_rgba32f)
        };
        let b = run(Technique::Tsd, true, false)?;
        let a = run(Technique::Tsd, false, false)?;
        let e = rel_rmse(&a, &b, scene.width, scene.height);
        println!("{path}: tsd, optimised against the reference path: relative RMSE {e:.4}");
        let b = run(Technique::TsdTsm, true, false)?;
        for (texture_space, name) in [(false, "per-pixel"), (true, "texture-space")] {
            let a = run(Technique::TsdTsm, false, texture_space)?;
            let e = rel_rmse(&a, &b, scene.width, scene.height);
            println!(
                "{path}: tsd+tsm, optimised with {name} translucency against the reference path: relative RMSE {e:.4}"
            );
            if let Some(dir) = std::env::var_os("LUCENT_DUMP") {
                dump(std::path::Path::new(&dir), &path, name, &a, &b, scene.width, scene.height)?;
            }
        }
    }
    Ok(())
}

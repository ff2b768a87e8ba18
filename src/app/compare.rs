//! `lucent compare SCENE --reference ref.exr -o report/`: every technique against a path-traced
//! reference, on the object mask, in linear radiance.
//!
//! Each technique renders headless at the reference's size (supersampled, ambient as the scene
//! sets it or 0) to linear EXR. On the pixels the reference covers fully (its alpha >= 0.99):
//!
//! - relative RMSE = RMSE over pixels and channels / mean reference radiance (a normalised
//!   RMSE: stable on dark pixels, unlike a per-pixel relative error);
//! - the same with the reference's own noise removed: `sqrt(max(0, MSE - mean(se^2)))`, where
//!   `se` is the reference's per-pixel standard error (`ref.noise.exr`, from its seeds);
//! - bias per channel: mean render / mean reference;
//! - mean FLIP (HDR-FLIP from NVIDIA's `flip-evaluator`, through the tools venv) when available;
//! - milliseconds per frame (wall clock, after a warm-up frame).
//!
//! It writes `index.md` with the table, per technique `<t>.exr`, a side-by-side `<t>.png`
//! (render, reference, error map) and `<t>-worst.png` (the window with the largest squared
//! error, enlarged, render beside reference).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context as _, Result};
use glam::Vec3;

use super::cli::CompareArgs;
use super::common::{check_validation, load_scene, open_device};
use crate::render::{RenderOptions, Renderer, Technique};

/// A linear RGBA image.
#[derive(Clone)]
pub struct Linear {
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<f32>,
}

impl Linear {
    pub fn load(path: &Path) -> Result<Linear> {
        let img = image::open(path).with_context(|| format!("{}: cannot read the image", path.display()))?.to_rgba32f();
        Ok(Linear { width: img.width(), height: img.height(), rgba: img.into_raw() })
    }

    pub fn save_exr(&self, path: &Path) -> Result<()> {
        let buf = image::Rgba32FImage::from_raw(self.width, self.height, self.rgba.clone()).context("image size")?;
        image::DynamicImage::ImageRgba32F(buf)
            .save_with_format(path, image::ImageFormat::OpenExr)
            .with_context(|| format!("cannot write {}", path.display()))
    }

    fn px(&self, i: usize) -> Vec3 {
        Vec3::new(self.rgba[4 * i], self.rgba[4 * i + 1], self.rgba[4 * i + 2])
    }

    fn alpha(&self, i: usize) -> f32 {
        self.rgba[4 * i + 3]
    }
}

/// Error figures of one render against the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// Pixels in the mask.
    pub pixels: usize,
    pub rel_rmse: f64,
    /// With the reference's noise removed (None without a noise image).
    pub rel_rmse_corrected: Option<f64>,
    /// Mean render / mean reference per channel.
    pub bias: [f64; 3],
    /// The reference's relative noise, sqrt(mean se^2) / mean reference.
    pub ref_noise: Option<f64>,
    /// Mean radiance of the render and the reference over the mask (all channels).
    pub mean_render: f64,
    pub mean_reference: f64,
}

/// The pixels the reference covers fully.
pub fn mask(reference: &Linear) -> Vec<bool> {
    (0..(reference.width * reference.height) as usize).map(|i| reference.alpha(i) >= 0.99).collect()
}

/// Relative RMSE of two linear RGBA images of `width` x `height` (rows of f32, as
/// `RenderedImage::hdr_rgba32f`) over the pixels `reference` covers: what `compare` reports,
/// without a noise estimate.
pub fn rel_rmse(render: &[f32], reference: &[f32], width: u32, height: u32) -> f64 {
    let (x, r) = (Linear { width, height, rgba: render.to_vec() }, Linear { width, height, rgba: reference.to_vec() });
    metrics(&x, &r, None, &mask(&r)).rel_rmse
}

/// Compares `render` with `reference` on `mask`; `noise` holds the reference's per-pixel standard
/// error (RGB).
pub fn metrics(render: &Linear, reference: &Linear, noise: Option<&Linear>, mask: &[bool]) -> Metrics {
    let (mut se, mut n) = (0.0f64, 0usize);
    let (mut sum_r, mut sum_x) = ([0.0f64; 3], [0.0f64; 3]);
    let mut noise_var = 0.0f64;
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, r) = (render.px(i), reference.px(i));
        for c in 0..3 {
            let d = (x[c] - r[c]) as f64;
            se += d * d;
            sum_r[c] += r[c] as f64;
            sum_x[c] += x[c] as f64;
        }
        if let Some(nz) = noise {
            let e = nz.px(i);
            noise_var += (e.x * e.x + e.y * e.y + e.z * e.z) as f64;
        }
        n += 1;
    }
    let samples = (3 * n.max(1)) as f64;
    let mean_r = (sum_r.iter().sum::<f64>() / samples).max(1e-12);
    let mean_x = sum_x.iter().sum::<f64>() / samples;
    let mse = se / samples;
    let nv = noise_var / samples;
    Metrics {
        pixels: n,
        rel_rmse: mse.sqrt() / mean_r,
        rel_rmse_corrected: noise.map(|_| (mse - nv).max(0.0).sqrt() / mean_r),
        bias: [0, 1, 2].map(|c| sum_x[c] / sum_r[c].max(1e-12)),
        ref_noise: noise.map(|_| nv.sqrt() / mean_r),
        mean_render: mean_x,
        mean_reference: mean_r,
    }
}

/// The square window (side `size`) with the largest summed squared error, as its top-left corner.
pub fn worst_window(render: &Linear, reference: &Linear, mask: &[bool], size: u32) -> (u32, u32) {
    let (w, h) = (render.width, render.height);
    let size = size.min(w).min(h).max(1);
    let err: Vec<f64> = (0..(w * h) as usize)
        .map(|i| if mask[i] { (render.px(i) - reference.px(i)).length_squared() as f64 } else { 0.0 })
        .collect();
    // Summed-area table.
    let mut sat = vec![0.0f64; ((w + 1) * (h + 1)) as usize];
    for y in 0..h {
        for x in 0..w {
            let i = ((y + 1) * (w + 1) + x + 1) as usize;
            sat[i] = err[(y * w + x) as usize] + sat[i - 1] + sat[i - (w + 1) as usize] - sat[i - (w + 2) as usize];
        }
    }
    let at = |x: u32, y: u32| sat[(y * (w + 1) + x) as usize];
    let mut best = (0.0, 0, 0);
    for y in 0..=(h - size) {
        for x in 0..=(w - size) {
            let s = at(x + size, y + size) - at(x, y + size) - at(x + size, y) + at(x, y);
            if s > best.0 {
                best = (s, x, y);
            }
        }
    }
    (best.1, best.2)
}

/// Lucent's tone curve (glsl/tonemap.frag): ACES fit, then sRGB encoding, to 8 bits.
pub fn tonemap(c: Vec3, exposure: f32) -> [u8; 3] {
    let aces = |x: f32| ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0);
    let srgb = |c: f32| if c < 0.0031308 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    let v = c * exposure;
    [v.x, v.y, v.z].map(|x| (srgb(aces(x)) * 255.0 + 0.5).clamp(0.0, 255.0) as u8)
}

/// A heat colour for a relative error in [0, 1] (black, red, yellow, white).
fn heat(t: f32) -> [u8; 3] {
    let t = t.clamp(0.0, 1.0);
    let r = (t * 3.0).min(1.0);
    let g = (t * 3.0 - 1.0).clamp(0.0, 1.0);
    let b = (t * 3.0 - 2.0).clamp(0.0, 1.0);
    [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
}

/// Render, reference and error map (|render - reference| / (0.5 mean reference), outside the
/// mask dark blue) side by side.
fn side_by_side(render: &Linear, reference: &Linear, mask: &[bool], mean_ref: f64, exposure: f32) -> image::RgbImage {
    let (w, h) = (render.width, render.height);
    let mut out = image::RgbImage::new(3 * w, h);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            out.put_pixel(x, y, image::Rgb(tonemap(render.px(i), exposure)));
            out.put_pixel(w + x, y, image::Rgb(tonemap(reference.px(i), exposure)));
            let e = if mask[i] {
                heat(((render.px(i) - reference.px(i)).abs().max_element() as f64 / (0.5 * mean_ref)) as f32)
            } else {
                [10, 10, 40]
            };
            out.put_pixel(2 * w + x, y, image::Rgb(e));
        }
    }
    out
}

fn crop_pair(
    render: &Linear,
    reference: &Linear,
    at: (u32, u32),
    size: u32,
    zoom: u32,
    exposure: f32,
) -> image::RgbImage {
    let mut out = image::RgbImage::new(2 * size * zoom + zoom, size * zoom);
    for y in 0..size * zoom {
        for x in 0..size * zoom {
            let (sx, sy) = (at.0 + x / zoom, at.1 + y / zoom);
            let i = (sy * render.width + sx) as usize;
            out.put_pixel(x, y, image::Rgb(tonemap(render.px(i), exposure)));
            out.put_pixel(size * zoom + zoom + x, y, image::Rgb(tonemap(reference.px(i), exposure)));
        }
    }
    out
}

/// Mean HDR-FLIP over the mask, from `tools/flip_mean.py` in the tools venv (None if it is not
/// installed).
fn flip_mean(reference: &Path, test: &Path, mask: &Path) -> Option<f64> {
    let repo = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let python = repo.join(".venv/bin/python");
    let script = repo.join("tools/flip_mean.py");
    if !python.is_file() || !script.is_file() {
        return None;
    }
    let out = std::process::Command::new(python).arg(script).arg(reference).arg(test).arg(mask).output().ok()?;
    if !out.status.success() {
        log::warn!("flip_mean.py: {}", String::from_utf8_lossy(&out.stderr).trim());
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

/// A NumPy `.npy` file (format 1.0) of raw little-endian data.
fn write_npy(path: &Path, descr: &str, shape: &[usize], data: &[u8]) -> Result<()> {
    let dims = shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ");
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': ({dims},), }}");
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(data);
    std::fs::write(path, out).with_context(|| format!("cannot write {}", path.display()))
}

/// The RGB channels of a linear image as a float32 H x W x 3 array.
fn write_npy_rgb(img: &Linear, path: &Path) -> Result<()> {
    let rgb: Vec<f32> = img.rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    write_npy(path, "<f4", &[img.height as usize, img.width as usize, 3], bytemuck::cast_slice(&rgb))
}

fn technique_name(t: Technique) -> &'static str {
    t.name()
}

pub fn run(args: &CompareArgs) -> Result<()> {
    let reference = Linear::load(&args.reference)?;
    if reference.width == 0 || reference.height == 0 {
        bail!("{}: the reference is empty", args.reference.display());
    }
    let noise_path = args.noise.clone().unwrap_or_else(|| args.reference.with_extension("noise.exr"));
    let noise = if noise_path.is_file() { Some(Linear::load(&noise_path)?) } else { None };
    if let Some(n) = &noise {
        if (n.width, n.height) != (reference.width, reference.height) {
            bail!(
                "{}: {}x{}, but the reference is {}x{}",
                noise_path.display(),
                n.width,
                n.height,
                reference.width,
                reference.height
            );
        }
    }
    let techniques: Vec<Technique> = if args.techniques.is_empty() {
        <Technique as clap::ValueEnum>::value_variants().to_vec()
    } else {
        args.techniques.clone()
    };
    let strictest = techniques.iter().copied().find(|t| t.needs_uvs()).unwrap_or(techniques[0]);
    let scene = load_scene(args.scene.as_deref(), args.assets.as_deref(), strictest)?;
    let mask = mask(&reference);
    let covered = mask.iter().filter(|m| **m).count();
    if covered == 0 {
        bail!(
            "{}: no pixel is fully covered (alpha >= 0.99): is it a Mitsuba render with pixel_format rgba?",
            args.reference.display()
        );
    }
    std::fs::create_dir_all(&args.output).with_context(|| format!("cannot create {}", args.output.display()))?;
    let ref_copy = args.output.join("reference.exr");
    reference.save_exr(&ref_copy)?;
    let flip_dir = args.output.join("flip");
    std::fs::create_dir_all(&flip_dir).with_context(|| format!("cannot create {}", flip_dir.display()))?;
    let (ref_npy, mask_npy) = (flip_dir.join("reference.npy"), flip_dir.join("mask.npy"));
    write_npy_rgb(&reference, &ref_npy)?;
    let mask_bytes: Vec<u8> = mask.iter().map(|m| *m as u8).collect();
    write_npy(&mask_npy, "|u1", &[reference.height as usize, reference.width as usize], &mask_bytes)?;
    let ctx = open_device(&args.device)?;
    let log = ctx.validation_log();
    let mut rows = Vec::new();
    for &t in &techniques {
        let name = technique_name(t);
        let mut o = RenderOptions::for_scene(&scene);
        o.width = reference.width;
        o.height = reference.height;
        o.technique = t;
        o.ambient = scene.ambient.unwrap_or(Vec3::ZERO);
        o.supersample = args.supersample;
        let mut r =
            Renderer::new(&ctx, &scene, o).with_context(|| format!("technique {name}: cannot set up the renderer"))?;
        r.render()?;
        let t0 = Instant::now();
        let img = r.render()?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        drop(r);
        let render = Linear { width: img.width, height: img.height, rgba: img.hdr_rgba32f };
        let m = metrics(&render, &reference, noise.as_ref(), &mask);
        let file = |suffix: &str| args.output.join(format!("{}{suffix}", name.replace('+', "-")));
        render.save_exr(&file(".exr"))?;
        side_by_side(&render, &reference, &mask, m.mean_reference, args.exposure).save(file(".png"))?;
        let size = (reference.width.min(reference.height) / 6).max(8);
        let at = worst_window(&render, &reference, &mask, size);
        let zoom = (256 / size).max(1);
        crop_pair(&render, &reference, at, size, zoom, args.exposure).save(file("-worst.png"))?;
        let test_npy = flip_dir.join(format!("{}.npy", name.replace('+', "-")));
        write_npy_rgb(&render, &test_npy)?;
        let flip = flip_mean(&ref_npy, &test_npy, &mask_npy);
        println!(
            "{name:<10} rel RMSE {:.3}{}  bias {:.3} {:.3} {:.3}  FLIP {}  {:.0} ms/frame",
            m.rel_rmse,
            m.rel_rmse_corrected.map(|c| format!(" (noise-corrected {c:.3})")).unwrap_or_default(),
            m.bias[0],
            m.bias[1],
            m.bias[2],
            flip.map(|f| format!("{f:.3}")).unwrap_or_else(|| "n/a".into()),
            ms
        );
        rows.push((name, m, flip, ms, at, size));
    }
    drop(ctx);
    check_validation(&log)?;

    use std::fmt::Write as _;
    let mut md = String::new();
    writeln!(md, "# {} against {}\n", scene.name, args.reference.display())?;
    writeln!(
        md,
        "{}x{}, {} fully covered pixels, supersampling {}x{}, ambient {}. Reference noise: {}.\n",
        reference.width,
        reference.height,
        covered,
        args.supersample,
        args.supersample,
        scene.ambient.unwrap_or(Vec3::ZERO),
        rows.first()
            .and_then(|r| r.1.ref_noise)
            .map(|n| format!(
                "{:.2} % relative (sqrt of the mean per-pixel variance over the mean radiance)",
                100.0 * n
            ))
            .unwrap_or_else(|| "unknown (no noise image)".into())
    )?;
    writeln!(md, "| technique | rel. RMSE | noise-corrected | bias R | bias G | bias B | mean FLIP | ms/frame |")?;
    writeln!(md, "|---|---|---|---|---|---|---|---|")?;
    for (name, m, flip, ms, _, _) in &rows {
        writeln!(
            md,
            "| {name} | {:.3} | {} | {:.3} | {:.3} | {:.3} | {} | {:.0} |",
            m.rel_rmse,
            m.rel_rmse_corrected.map(|c| format!("{c:.3}")).unwrap_or_else(|| "-".into()),
            m.bias[0],
            m.bias[1],
            m.bias[2],
            flip.map(|f| format!("{f:.3}")).unwrap_or_else(|| "n/a".into()),
            ms
        )?;
    }
    writeln!(md, "\nRelative RMSE: RMSE over the masked pixels and channels divided by the mean reference radiance. Bias: mean render / mean reference. Images: render | reference | error (|difference| / half the mean reference radiance, black to white).\n")?;
    for (name, _, _, _, at, size) in &rows {
        let f = name.replace('+', "-");
        writeln!(md, "## {name}\n\n![{name}]({f}.png)\n\nWorst {size}x{size} window at ({}, {}), render | reference:\n\n![{name} worst]({f}-worst.png)\n", at.0, at.1)?;
    }
    let index = args.output.join("index.md");
    std::fs::write(&index, md).with_context(|| format!("cannot write {}", index.display()))?;
    println!("wrote {}", index.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn img(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Linear {
        let mut rgba = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba.extend_from_slice(&f(x, y));
            }
        }
        Linear { width: w, height: h, rgba }
    }

    #[test]
    fn metrics_of_a_scaled_image() {
        let r = img(8, 8, |x, _| if x < 4 { [1.0, 2.0, 3.0, 1.0] } else { [0.0; 4] });
        let x = img(8, 8, |x, _| if x < 4 { [1.1, 2.2, 3.3, 1.0] } else { [5.0; 4] });
        let m = mask(&r);
        assert_eq!(m.iter().filter(|v| **v).count(), 32, "only covered pixels count");
        let e = metrics(&x, &r, None, &m);
        for b in e.bias {
            assert!((b - 1.1).abs() < 1e-6, "{b}");
        }
        // RMSE of 10 % errors on values 1, 2, 3: sqrt((0.01 + 0.04 + 0.09) / 3) / 2.
        assert!((e.rel_rmse - (0.14f64 / 3.0).sqrt() / 2.0).abs() < 1e-6, "{}", e.rel_rmse);
        assert_eq!(metrics(&r, &r, None, &m).rel_rmse, 0.0);
    }

    #[test]
    fn noise_correction_removes_the_reference_variance() {
        let r = img(4, 4, |_, _| [1.0, 1.0, 1.0, 1.0]);
        let x = img(4, 4, |_, _| [1.1, 1.1, 1.1, 1.0]);
        let noise = img(4, 4, |_, _| [0.1, 0.1, 0.1, 0.0]);
        let e = metrics(&x, &r, Some(&noise), &mask(&r));
        assert!(e.rel_rmse_corrected.unwrap() < 1e-3, "an error as large as the noise is explained by it");
        assert!((e.ref_noise.unwrap() - 0.1).abs() < 1e-6);
    }

    #[test]
    fn worst_window_finds_the_error() {
        let r = img(32, 32, |_, _| [1.0, 1.0, 1.0, 1.0]);
        let x = img(32, 32, |x, y| {
            if (20..24).contains(&x) && (5..9).contains(&y) {
                [3.0, 1.0, 1.0, 1.0]
            } else {
                [1.0, 1.0, 1.0, 1.0]
            }
        });
        assert_eq!(worst_window(&x, &r, &mask(&r), 4), (20, 5));
    }

    #[test]
    fn tone_curve_matches_the_shader_at_its_ends() {
        assert_eq!(tonemap(Vec3::ZERO, 1.0), [0, 0, 0]);
        assert_eq!(tonemap(Vec3::splat(100.0), 1.0), [255, 255, 255]);
    }
}

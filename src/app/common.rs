//! What every command that renders needs: loading the scene, opening the device, checking the
//! validation log at the end.

use std::path::Path;
use std::sync::Arc;

use anyhow::{bail, Context as _, Result};

use super::cli::DeviceArgs;
use crate::render::memory::{self, MemoryEstimate};
use crate::render::{RenderOptions, Technique};
use crate::scene::{LoadOptions, Scene};
use crate::vk::{Context, ContextOptions, ValidationLog};

/// Loads the scene named on the command line, or the built-in default.
pub fn load_scene(path: Option<&Path>, assets: Option<&Path>, technique: Technique) -> Result<Scene> {
    match path {
        None => Ok(Scene::default_scene()),
        Some(p) => {
            let opts = LoadOptions {
                assets_dir: assets.map(|a| a.to_path_buf()),
                require_uvs: technique.needs_uvs(),
                ..Default::default()
            };
            Ok(Scene::load(p, &opts)?)
        }
    }
}

/// Prints one warning line per object the camera cannot show (wholly outside the view, or cut
/// by the near or far plane) at the output size `width` x `height`; returns how many.
pub fn warn_framing(scene: &Scene, width: u32, height: u32) -> usize {
    let file = scene.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in scene>".into());
    let warnings = crate::scene::framing::check(&scene.camera, width as f32 / height.max(1) as f32, &scene.objects);
    for w in &warnings {
        eprintln!("warning: {file}: {w}");
    }
    warnings.len()
}

/// With a technique that needs UVs (texture-space diffusion), prints one warning line per
/// subsurface object whose UVs reach outside [0, 1]: its maps cover the unit square only, so
/// that surface would get no scattered light and no error would say why. Returns how many.
pub fn warn_uvs(scene: &Scene, technique: Technique) -> usize {
    if !technique.needs_uvs() {
        return 0;
    }
    let file = scene.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in scene>".into());
    let mut n = 0;
    for o in scene.objects.iter().filter(|o| scene.materials[o.material].sog.is_some()) {
        if let Some(f) = o.mesh.uv_area_outside_unit_square().filter(|f| *f > 0.0) {
            eprintln!(
                "warning: {file}: object {:?}: {:.0} % of its UV area is in triangles that reach outside [0, 1], where texture-space diffusion's maps hold nothing (that surface renders without its scattered light); make a UV atlas with `.venv/bin/python tools/unwrap.py IN.obj OUT.obj --scale MM_PER_UNIT`",
                o.name,
                (f * 100.0).max(1.0)
            );
            n += 1;
        }
    }
    n
}

/// With interreflection on, prints one warning line per object whose bounce light would be
/// coarse (`render::bounce::coarse_objects`: it is interpolated between the corners of large
/// triangles). Returns how many.
pub fn warn_coarse_bounce(scene: &Scene) -> usize {
    if !scene.interreflection {
        return 0;
    }
    let file = scene.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in scene>".into());
    let coarse = crate::render::bounce::coarse_objects(scene);
    for c in &coarse {
        eprintln!(
            "warning: {file}: object {:?}: {:.0} % of it is in triangles up to {:.0} mm across ({:.0} % of the scene), between whose corners interreflection interpolates its bounce light, so that light is coarse there; subdivide the mesh (a procedural plane takes `segments`)",
            c.name,
            100.0 * c.area_fraction,
            c.longest_mm,
            100.0 * c.longest_mm / c.scene_mm
        );
    }
    coarse.len()
}

/// Estimates the GPU memory of rendering `scene` with `options` and refuses it (before anything
/// is allocated) when it exceeds the device's budget.
pub fn check_memory(ctx: &Context, scene: &Scene, options: &RenderOptions) -> Result<MemoryEstimate> {
    let estimate = memory::estimate(scene, options);
    if let Err(msg) = memory::check_budget(&estimate, &ctx.memory_budget()) {
        let file = scene.source.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<built-in scene>".into());
        bail!("{file}: technique {}: {msg}", options.technique.name());
    }
    Ok(estimate)
}

/// Creates a context; with `--validation`, read its log with `check_validation` at the end.
pub fn open_device(args: &DeviceArgs) -> Result<Arc<Context>> {
    Context::new(&ContextOptions { validation: args.validation, device: args.device.clone(), ..Default::default() })
        .context("cannot initialise Vulkan")
}

/// Fails (after printing them) if the validation layer reported warnings or errors. Call it
/// after the context is dropped, so messages from destruction (and GPU memory leaks) count.
pub fn check_validation(log: &ValidationLog) -> Result<()> {
    let msgs = log.messages();
    if !msgs.is_empty() {
        for m in &msgs {
            eprintln!("validation: {m}");
        }
        bail!("{} validation message(s) of severity warning or error", msgs.len());
    }
    Ok(())
}

/// The group of a pass name: `tsd.blur[0].3.u` -> `Some("tsd.blur[0]")` (passes of one chain);
/// names without a `].` suffix are in no group.
pub fn group_of(name: &str) -> Option<&str> {
    let close = name.find(']')?;
    let rest = &name[close + 1..];
    (rest.len() > 1 && rest.starts_with('.')).then(|| &name[..=close])
}

/// Pass timings with each group's passes summed into one row (`tsd.blur[0] (12 passes)`), in
/// order; a group of one pass keeps its own name.
pub fn grouped_timings(timings: &[(String, f64)]) -> Vec<(String, f64)> {
    // (first pass's name, group, summed ms, passes)
    let mut rows: Vec<(String, Option<&str>, f64, usize)> = Vec::new();
    for (name, ms) in timings {
        let g = group_of(name);
        match rows.last_mut() {
            Some(last) if g.is_some() && last.1 == g => {
                last.2 += ms;
                last.3 += 1;
            }
            _ => rows.push((name.clone(), g, *ms, 1)),
        }
    }
    rows.into_iter()
        .map(|(name, g, ms, k)| match g {
            Some(g) if k > 1 => (format!("{g} ({k} passes)"), ms),
            _ => (name, ms),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_sum_into_one_row() {
        let t: Vec<(String, f64)> = [
            ("shadow[0]", 1.0),
            ("tsd.blur[0].0.u", 2.0),
            ("tsd.blur[0].0.v", 3.0),
            ("tsm.mip[0].1", 0.5),
            ("surface", 4.0),
        ]
        .iter()
        .map(|(n, ms)| (n.to_string(), *ms))
        .collect();
        assert_eq!(
            grouped_timings(&t),
            vec![
                ("shadow[0]".to_string(), 1.0),
                ("tsd.blur[0] (2 passes)".to_string(), 5.0),
                ("tsm.mip[0].1".to_string(), 0.5),
                ("surface".to_string(), 4.0)
            ]
        );
    }
}

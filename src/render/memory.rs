//! How much GPU memory a scene will take, before anything is allocated: the output targets, the
//! shadow maps, the texture-space maps, the light-view maps (with the TSM atlases), meshes and
//! textures. `Renderer` allocates exactly these (plus small uniform buffers and 1x1 defaults,
//! counted as one item), so the estimate is the sum of the allocations' sizes without the
//! driver's alignment; `check_budget` refuses a scene that does not fit the device's heap budget.

use super::gpu_types::{Vertex, MAX_LIGHTS};
use super::lightview::{FLUX_FORMAT, GEOMETRY_FORMAT, MIP_FORMAT, NORMAL_FORMAT, POSITION_FORMAT, UV_FORMAT};
use super::passes::shadow::SHADOW_FORMAT;
use super::passes::surface::{DEPTH_FORMAT, HDR_FORMAT};
use super::passes::tonemap::LDR_FORMAT;
use super::tsd::maps::MAP_FORMAT;
use super::{lights, RenderOptions};
use crate::scene::{LightKind, Scene};
use crate::vk::{raw, MemoryBudget};

/// Bytes per texel of the formats the renderer allocates.
pub fn texel_bytes(format: raw::Format) -> u64 {
    use raw::Format as F;
    match format {
        F::R32G32B32A32_SFLOAT | F::R32G32B32A32_UINT => 16,
        F::R16G16B16A16_SFLOAT => 8,
        F::R8G8B8A8_UNORM | F::R8G8B8A8_SRGB | F::D32_SFLOAT | F::R32_UINT => 4,
        _ => 4,
    }
}

fn image(w: u32, h: u32, format: raw::Format) -> u64 {
    w as u64 * h as u64 * texel_bytes(format)
}

/// One resource (or a group of alike ones) and its size.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryItem {
    pub name: String,
    pub bytes: u64,
}

/// The GPU memory a scene needs with given options, by resource.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    pub items: Vec<MemoryItem>,
}

impl MemoryEstimate {
    pub fn total(&self) -> u64 {
        self.items.iter().map(|i| i.bytes).sum()
    }

    /// The largest items first.
    pub fn largest(&self, n: usize) -> Vec<&MemoryItem> {
        let mut v: Vec<&MemoryItem> = self.items.iter().collect();
        v.sort_by_key(|i| std::cmp::Reverse(i.bytes));
        v.truncate(n);
        v
    }
}

/// `1.5 GiB`, `12.0 MiB`, `512 KiB`.
pub fn format_bytes(b: u64) -> String {
    const K: f64 = 1024.0;
    let b = b as f64;
    if b >= K * K * K {
        format!("{:.2} GiB", b / (K * K * K))
    } else if b >= K * K {
        format!("{:.1} MiB", b / (K * K))
    } else {
        format!("{:.0} KiB", (b / K).ceil())
    }
}

/// The estimate for rendering `scene` with `options` (the technique, sizes and map overrides).
pub fn estimate(scene: &Scene, options: &RenderOptions) -> MemoryEstimate {
    let mut items = Vec::new();
    let mut push = |name: String, bytes: u64| items.push(MemoryItem { name, bytes });
    let (w, h) = (options.width, options.height);
    let ss = options.supersample.max(1);
    let (cw, ch) = (w * ss, h * ss);
    push(
        format!("targets {w}x{h} (HDR, depth, colour, readback)"),
        image(w, h, HDR_FORMAT) + image(cw, ch, DEPTH_FORMAT) + 2 * image(w, h, LDR_FORMAT) + image(w, h, HDR_FORMAT),
    );
    if ss > 1 {
        push(format!("supersampled HDR target {cw}x{ch}"), image(cw, ch, HDR_FORMAT));
    }

    // Meshes (shared between objects that use the same one) and textures (with mips: 4/3).
    let mut seen = Vec::new();
    for o in &scene.objects {
        let key = std::sync::Arc::as_ptr(&o.mesh);
        if seen.contains(&key) {
            continue;
        }
        seen.push(key);
        let bytes =
            o.mesh.positions.len() as u64 * std::mem::size_of::<Vertex>() as u64 + o.mesh.indices.len() as u64 * 4;
        push(format!("mesh of \"{}\" ({} triangles)", o.name, o.mesh.triangle_count()), bytes);
    }
    for m in &scene.materials {
        let t: u64 = [&m.albedo_texture, &m.normal_texture, &m.roughness_texture, &m.specular_texture]
            .iter()
            .filter_map(|t| t.as_ref())
            .map(|t| t.width as u64 * t.height as u64 * 4 * 4 / 3)
            .sum();
        if t > 0 {
            push(format!("textures of material \"{}\"", m.name), t);
        }
    }

    // Shadow maps, as `Lighting` makes them.
    let b = scene.bounds();
    let (centre, radius) = (b.center(), (b.size() * 0.5).length().max(1e-3));
    for (i, l) in scene.lights.iter().enumerate().take(MAX_LIGHTS) {
        if l.cast_shadows && lights::shadow_matrix(l, centre, radius).is_some() {
            let s = l.shadow_map_size;
            push(format!("shadow map of light #{} ({s}²)", i + 1), image(s, s, SHADOW_FORMAT));
        }
    }

    // The technique's maps.
    let t = options.technique;
    let sss: Vec<usize> =
        (0..scene.objects.len()).filter(|&i| scene.materials[scene.objects[i].material].sog.is_some()).collect();
    if t.uses_tsd() {
        for &i in &sss {
            let o = &scene.objects[i];
            let res = options.tsd.map_resolution.unwrap_or(o.map_resolution);
            let k = scene.materials[o.material].sog.as_ref().map(|g| g.len()).unwrap_or(0) as u64;
            if options.tsd.reference {
                let maps = (2 * k + 4) * image(res, res, MAP_FORMAT) + 2 * image(res, res, raw::Format::R32_UINT);
                push(format!("tsd maps of \"{}\" ({} maps of {res}², 2 index maps)", o.name, 2 * k + 4), maps);
            } else {
                // The optimised path: every size class's maps, levels and tile lists.
                let variances: Vec<f32> =
                    scene.materials[o.material].sog.iter().flatten().map(|g| g.variance).collect();
                let texture_space = t == super::Technique::TsdTsm && options.tsd.texture_space_translucency;
                let maps = super::tsd::adaptive::memory_bytes(o, &variances, &options.tsd, texture_space);
                push(format!("tsd maps of \"{}\" (size classes up to {res}²)", o.name), maps);
            }
        }
    }
    if t.uses_tsd() && !options.tsd.reference && !sss.is_empty() {
        use super::tsd::visibility::{
            target_size, DEPTH_FORMAT as VDEPTH, FOOTPRINT_FORMAT, MAP_FORMAT as VMAP, WORLD_FORMAT,
        };
        let (vw, vh) = target_size(cw, ch);
        // The world position only with translucency.
        let world = (t == super::Technique::TsdTsm).then_some(WORLD_FORMAT);
        let bytes = [VMAP, FOOTPRINT_FORMAT, VDEPTH].into_iter().chain(world).map(|f| image(vw, vh, f)).sum();
        push(format!("tsd visibility targets {vw}x{vh}"), bytes);
    }
    let splatting = matches!(t, super::Technique::Splat | super::Technique::SplatHier);
    let splat_size = options
        .splat
        .resolution
        .or(options.tsm.resolution)
        .unwrap_or_else(|| scene.lights.iter().map(|l| l.shadow_map_size.min(512)).max().unwrap_or(512));
    if let (Some(contents), false) = (t.light_view_contents(), sss.is_empty()) {
        use super::lightview::Contents;
        let hierarchy = contents == Contents::FluxHierarchy;
        for (i, l) in scene.lights.iter().enumerate().take(MAX_LIGHTS) {
            if !l.cast_shadows || matches!(l.kind, LightKind::Point { .. }) {
                continue;
            }
            let s = if splatting { splat_size } else { options.tsm.resolution.unwrap_or(l.shadow_map_size.min(2048)) };
            let flux = contents != Contents::Geometry;
            // (The geometry-only maps pack all they have in one image.)
            let colour: &[_] =
                if flux { &[POSITION_FORMAT, UV_FORMAT, NORMAL_FORMAT, FLUX_FORMAT] } else { &[GEOMETRY_FORMAT] };
            let mut bytes = colour.iter().chain(&[DEPTH_FORMAT]).map(|f| image(s, s, *f)).sum::<u64>();
            if hierarchy {
                bytes += 2 * image(s * 3 / 4, s / 2, MIP_FORMAT);
            }
            let what = if hierarchy { "light-view maps and TSM atlases" } else { "light-view maps" };
            push(format!("{what} of light #{} ({s}²)", i + 1), bytes);
        }
    }
    if splatting && !sss.is_empty() {
        // As render::splat allocates them: the nodes of every light's forest (all levels with
        // the hierarchy), the splat buffers (full and low resolution) with one splat per node at
        // most, and the camera-size G-buffers and accumulation targets.
        use super::splat::{
            ACCUM_FORMAT, ENTRY_FORMAT, GBUFFER_FORMAT, LOW_FACTOR, NEAR_FORMAT, NEAR_PARTS, NEAR_PART_FORMAT,
            NODE_BYTES, SPLAT_BYTES,
        };
        let hier = t == super::Technique::SplatHier;
        let forests = scene
            .lights
            .iter()
            .take(MAX_LIGHTS)
            .filter(|l| l.cast_shadows && !matches!(l.kind, LightKind::Point { .. }))
            .count() as u64;
        let levels = if hier { splat_size.trailing_zeros() + 1 } else { 1 };
        let nodes = forests * (0..levels).map(|l| ((splat_size >> l) as u64).pow(2)).sum::<u64>();
        let capacity = super::splat::splat_capacity(nodes) as u64;
        let splats = capacity * SPLAT_BYTES * if hier { 2 } else { 1 } + if hier { 0 } else { SPLAT_BYTES };
        push(format!("splat nodes and splats ({nodes} nodes)"), nodes.max(1) * NODE_BYTES + splats);
        let mut targets = image(cw, ch, GBUFFER_FORMAT) + image(cw, ch, DEPTH_FORMAT) + image(cw, ch, ACCUM_FORMAT);
        if hier && options.splat.low_resolution {
            let (lw, lh) = (cw.div_ceil(LOW_FACTOR), ch.div_ceil(LOW_FACTOR));
            targets += image(lw, lh, GBUFFER_FORMAT) + image(lw, lh, ACCUM_FORMAT);
        }
        if hier && options.splat.near_field {
            targets += image(cw, ch, ENTRY_FORMAT)
                + NEAR_PARTS as u64 * image(cw, ch, NEAR_PART_FORMAT)
                + image(cw, ch, NEAR_FORMAT);
        }
        push(format!("splat G-buffer and accumulation targets {cw}x{ch}"), targets);
    }
    // Uniform buffers, 1x1 defaults and dummies: a few KiB.
    push("uniforms and defaults".into(), 64 * 1024);
    MemoryEstimate { items }
}

/// Refuses an estimate over the device's budget: one line with the figures and the largest items.
pub fn check_budget(estimate: &MemoryEstimate, budget: &MemoryBudget) -> Result<(), String> {
    let need = estimate.total();
    if need <= budget.bytes {
        return Ok(());
    }
    let big: Vec<String> =
        estimate.largest(3).iter().map(|i| format!("{} {}", i.name, format_bytes(i.bytes))).collect();
    Err(format!(
        "the scene needs about {} of GPU memory, more than the device's {} ({}); largest: {}; lower map_resolution, shadow_map_size or the output size",
        format_bytes(need),
        format_bytes(budget.bytes),
        budget.source,
        big.join(", ")
    ))
}

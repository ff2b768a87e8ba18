//! Pure planning of the optimised texture-space diffusion (no Vulkan), so its rules have unit
//! tests: the atlas's texel sizes, the map resolution from screen coverage, which Gaussians are
//! blurred at which resolution, the variance each resampling adds, and the culling margins.
//!
//! - **Size classes.** An object's maps exist at its `map_resolution` R and, with an adaptive
//!   resolution, at R/2 and R/4 (all allocated at creation: switching never allocates). Each
//!   frame takes the smallest class whose texels are no larger than a pixel at the object.
//! - **Narrow and wide levels.** Gaussians whose variance is below [`NARROW_MAX_TEXEL_VAR`]
//!   texels² (even where the atlas is densest) are sums of 3x3 texel kernels of exact variance,
//!   evaluated in the final texture-space pass from the irradiance map. The others form the
//!   separable chain: the first wide level blurs the irradiance map by its whole variance, each
//!   next one the previous level by the difference, and each level is stored at the coarsest
//!   resolution (1/2^shift) at which its width still spans [`DECIMATE_SIGMAS`] texels. A pass
//!   that halves the resolution along its axis blurs before it decimates, so the Gaussian is the
//!   anti-aliasing filter.
//! - **Exact variance.** Sampling a level of texel H at the full-resolution texel centres and
//!   then bilinearly at the pixel adds [`upsampling_variance`] to the second moment of the
//!   profile compared with a full-resolution level; the blurs subtract it, per axis and texel.
//! - **Culling margins.** A texel is lit when it lies within a margin of a texel the camera sees
//!   (or that the translucency term reads): each wide level must be valid within 3 sigma of the
//!   rest of the chain's variance (plus its taps' reach), the irradiance map within that of the
//!   first wide level.

use glam::{Mat4, Vec3};

/// Texels per side of a culling cell at the object's largest resolution (the visibility grid).
pub const CELL_TEXELS: u32 = 8;
/// Tile edge of the tiled passes (their workgroup size), texels of the pass's output.
pub const TILE: u32 = 8;
/// Largest variance (texels², per axis, at the densest texels) a narrow level may have: its 3x3
/// kernel [a, 1 - 2a, a] has a = var / 2, and the centre keeps at least 0.2.
pub const NARROW_MAX_TEXEL_VAR: f32 = 0.8;
/// A blurred level is stored at 1/2^s resolution when sigma >= this many of those texels: the
/// Gaussian then leaves 29 % of the amplitude at the coarse grid's Nyquist frequency, in a level
/// that carries a fraction of the profile's weight.
pub const DECIMATE_SIGMAS: f32 = 0.5;
/// Coarsest level resolution: 1/8 of the class, and never below 16 texels.
pub const MAX_SHIFT: u32 = 3;
pub const MIN_LEVEL_RES: u32 = 16;
/// Culling margin, in standard deviations of the rest of the chain.
pub const MARGIN_SIGMAS: f32 = 3.0;
/// Size classes of an adaptive resolution: R, R/2, R/4 (not below 64 texels).
pub const ADAPTIVE_CLASSES: u32 = 3;
pub const MIN_CLASS_RES: u32 = 64;
/// A size class is taken when its typical texel is at most this fraction of a pixel at the
/// object: the surface pass samples the exitance at one point per pixel, so texel detail between
/// a pixel and half a pixel still changes the image (about 3 % relative RMSE on the skin and
/// marble scenes for one class less); from two texels per pixel on, the smaller map is used.
pub const TEXELS_PER_PIXEL: f32 = 0.5;
/// Cells beyond which the distance to the nearest seen cell is not tracked.
pub const MAX_MARGIN_CELLS: u32 = 48;

/// Texel sizes of an object's UV atlas, in mm per unit of UV (divide by the map resolution for
/// mm per texel), from the triangles' world and UV areas (area-weighted percentiles).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtlasStats {
    /// Median: the typical texel, for choosing resolutions.
    pub median: f32,
    /// 5th percentile (dense texels): margins and narrow-level limits hold there too.
    pub dense: f32,
    /// Median of the texel's longer axis (the UV-to-world map's larger singular value): where
    /// the atlas stretches, a level is decimated only as far as its coarser axis allows (the
    /// upsampling variance along that axis must stay below the level's).
    pub coarse: f32,
}

impl AtlasStats {
    pub fn of_mesh(positions: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[u32], m: Mat4) -> AtlasStats {
        let mut tris: Vec<(f32, f32)> = Vec::new();
        let mut axes: Vec<(f32, f32)> = Vec::new();
        for t in indices.chunks_exact(3) {
            let p = |i: u32| m.transform_point3(Vec3::from(positions[i as usize]));
            let (a, b, c) = (p(t[0]), p(t[1]), p(t[2]));
            let area = 0.5 * (b - a).cross(c - a).length();
            let [u0, u1, u2] = [uvs[t[0] as usize], uvs[t[1] as usize], uvs[t[2] as usize]];
            let uv_area = 0.5 * ((u1[0] - u0[0]) * (u2[1] - u0[1]) - (u1[1] - u0[1]) * (u2[0] - u0[0])).abs();
            if area > 0.0 && uv_area > 1e-14 && area.is_finite() {
                tris.push(((area / uv_area).sqrt(), area));
                axes.push((
                    longer_axis(b - a, c - a, [u1[0] - u0[0], u1[1] - u0[1]], [u2[0] - u0[0], u2[1] - u0[1]]),
                    area,
                ));
            }
        }
        if tris.is_empty() {
            return AtlasStats { median: 1.0, dense: 1.0, coarse: 1.0 };
        }
        let pct = |tris: &mut Vec<(f32, f32)>, q: f32| {
            tris.sort_by(|a, b| a.0.total_cmp(&b.0));
            let total: f32 = tris.iter().map(|t| t.1).sum();
            let mut acc = 0.0;
            for t in tris.iter() {
                acc += t.1;
                if acc >= q * total {
                    return t.0;
                }
            }
            tris.last().unwrap().0
        };
        let (median, dense) = (pct(&mut tris, 0.5), pct(&mut tris, 0.05));
        AtlasStats { median, dense, coarse: pct(&mut axes, 0.5).max(median) }
    }
}

/// The larger singular value of the map from UV to world (mm per unit of UV along the texel's
/// longer axis) of a triangle with world edges `e1`, `e2` and UV edges `d1`, `d2`.
fn longer_axis(e1: Vec3, e2: Vec3, d1: [f32; 2], d2: [f32; 2]) -> f32 {
    let det = d1[0] * d2[1] - d1[1] * d2[0];
    // J = [e1 e2] inv([d1 d2]): its columns are the world tangents along u and v.
    let ju = (e1 * d2[1] - e2 * d1[1]) / det;
    let jv = (e2 * d1[0] - e1 * d2[0]) / det;
    let (a, b, c) = (ju.dot(ju), ju.dot(jv), jv.dot(jv));
    let l = 0.5 * (a + c) + (0.25 * (a - c) * (a - c) + b * b).sqrt();
    l.max(0.0).sqrt()
}

/// How one Gaussian of the set is blurred at a size class.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LevelKind {
    /// A 3x3 kernel of the irradiance map in the final texture-space pass.
    Narrow,
    /// The irradiance map blurred by the whole variance at the class's resolution, only where
    /// the final pass reads it (no other level starts from it).
    Full,
    /// A level of the coarse chain, at 1/2^shift (shift >= 1) of the class resolution: the
    /// first blurs the irradiance map by its whole variance, the next ones the previous level by
    /// the difference.
    Coarse { shift: u32 },
}

/// The blur plan of one size class.
#[derive(Clone, Debug, PartialEq)]
pub struct ClassPlan {
    /// Edge of the class's maps (texels).
    pub res: u32,
    pub levels: Vec<LevelKind>,
    /// Culling margins (mm): where each blurred level's V pass (`level_margin`) and U pass
    /// (`temp_margin`) compute; the irradiance map's dilation; the irradiance pass itself.
    pub level_margin: Vec<f32>,
    pub temp_margin: Vec<f32>,
    pub dilate_margin: f32,
    pub irradiance_margin: f32,
}

impl ClassPlan {
    /// `variances` in mm² (increasing), `res` the class's map size; `stats` give the texel
    /// sizes (mm per UV unit).
    pub fn new(variances: &[f32], res: u32, stats: &AtlasStats) -> ClassPlan {
        let h = stats.coarse / res as f32;
        let h_dense = stats.dense / res as f32;
        let mut levels = Vec::with_capacity(variances.len());
        let mut narrow = true;
        let mut shift = 0u32;
        for &v in variances {
            if narrow && v / (h_dense * h_dense) <= NARROW_MAX_TEXEL_VAR {
                levels.push(LevelKind::Narrow);
                continue;
            }
            narrow = false;
            let sigma = v.max(0.0).sqrt();
            while shift < MAX_SHIFT
                && res >> (shift + 1) >= MIN_LEVEL_RES
                && sigma >= DECIMATE_SIGMAS * h * (1u32 << (shift + 1)) as f32
            {
                shift += 1;
            }
            levels.push(if shift == 0 { LevelKind::Full } else { LevelKind::Coarse { shift } });
        }
        // Margins. The final pass reads each level within a tile of a seen texel (bilinear). A
        // coarse level k is computed within 3 sigma of the rest of the chain's variance
        // (v_last - v_k) of a seen texel, the irradiance map within 3 sigma of the widest
        // Gaussian: beyond, a blur reads zeros, and what those would have added reaches a seen
        // texel only through the tail of the remaining Gaussian beyond 3 sigma (< 0.2 %). A
        // full level (sigma < a texel: its taps reach less than the tile) is computed where the
        // final pass reads it.
        let tile = TILE as f32 * h_dense;
        let n = variances.len();
        let v_last = variances.last().copied().unwrap_or(0.0);
        let mut level_margin = vec![0.0; n];
        let mut dilate_margin = tile + h_dense;
        for k in 0..n {
            let own_texel = h_dense * (1u32 << shift_of(levels[k])) as f32;
            match levels[k] {
                LevelKind::Narrow => {}
                LevelKind::Full => {
                    level_margin[k] = tile + own_texel;
                    dilate_margin = dilate_margin.max(tile + h_dense + 3.0 * variances[k].max(0.0).sqrt());
                }
                LevelKind::Coarse { .. } => {
                    level_margin[k] = tile + own_texel + MARGIN_SIGMAS * (v_last - variances[k]).max(0.0).sqrt();
                    dilate_margin = dilate_margin.max(tile + h_dense + MARGIN_SIGMAS * v_last.max(0.0).sqrt());
                }
            }
        }
        // The irradiance map must also hold every texel a U pass reads at the edge of its own
        // margin: a coarse level's texel can exceed what 3 sigma of the rest of the chain adds.
        for k in 0..n {
            if levels[k] != LevelKind::Narrow {
                dilate_margin = dilate_margin.max(level_margin[k] + h_dense);
            }
        }
        let temp_margin = level_margin.clone();
        // Gutter texels copy the nearest chart texel, which must be lit: a cell more.
        let irradiance_margin = dilate_margin + CELL_TEXELS as f32 * h_dense;
        ClassPlan { res, levels, level_margin, temp_margin, dilate_margin, irradiance_margin }
    }

    /// What the final pass is specialised for: the Gaussian count and the narrow levels' mask
    /// (bit k: level k is narrow).
    pub fn final_shape(&self) -> (u32, u32) {
        let narrow = (0..self.levels.len()).filter(|&k| self.levels[k] == LevelKind::Narrow);
        (self.levels.len() as u32, narrow.fold(0u32, |m, k| m | (1 << k)))
    }

    /// The blurred (full and coarse) levels' indices.
    pub fn wide(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.levels.len()).filter(|&k| self.levels[k] != LevelKind::Narrow)
    }

    pub fn shift(&self, k: usize) -> u32 {
        shift_of(self.levels[k])
    }

    /// The resolution shift of blurred level k's input: 0 when it blurs the irradiance map,
    /// else the previous coarse level's.
    pub fn input_shift(&self, k: usize) -> u32 {
        if self.from_irradiance(k) {
            0
        } else {
            self.shift(k - 1)
        }
    }

    /// Whether blurred level k starts from the irradiance map (full levels and the first coarse
    /// one) rather than from the previous level.
    pub fn from_irradiance(&self, k: usize) -> bool {
        from_irradiance(&self.levels, k)
    }
}

fn shift_of(l: LevelKind) -> u32 {
    match l {
        LevelKind::Coarse { shift } => shift,
        _ => 0,
    }
}

fn from_irradiance(levels: &[LevelKind], k: usize) -> bool {
    match levels[k] {
        LevelKind::Narrow => false,
        LevelKind::Full => true,
        LevelKind::Coarse { .. } => k == 0 || !matches!(levels[k - 1], LevelKind::Coarse { .. }),
    }
}

/// The second moment a level of texel `coarse` adds, compared with one at the class texel
/// `fine`, when it is sampled at the fine texel centres (the final texture-space pass) and then
/// bilinearly at the pixel: (H² - h²) / 6 + h² / 4 for H >= 2h (the fine centres lie a quarter,
/// three quarters... between coarse centres), 0 at the class's own resolution.
pub fn upsampling_variance(coarse: f32, fine: f32) -> f32 {
    if coarse <= fine * 1.01 {
        0.0
    } else {
        (coarse * coarse - fine * fine) / 6.0 + fine * fine / 4.0
    }
}

/// The size class (0: the largest) for an object whose typical texel at the largest resolution
/// is `texel_mm`, seen with pixels of `pixel_mm` at the object: the smallest resolution whose
/// texels are no larger than a pixel.
pub fn choose_class(texel_mm: f32, pixel_mm: f32, classes: usize) -> usize {
    let mut c = 0;
    while c + 1 < classes && texel_mm * (1u32 << (c + 1)) as f32 <= pixel_mm {
        c += 1;
    }
    c
}

/// The size classes of an object: its resolution alone (`fixed`), or R, R/2, R/4 down to 64.
pub fn class_resolutions(max_res: u32, fixed: bool) -> Vec<u32> {
    if fixed {
        return vec![max_res];
    }
    (0..ADAPTIVE_CLASSES).map(|c| max_res >> c).filter(|r| *r >= MIN_CLASS_RES.min(max_res)).collect()
}

/// A margin in mm as culling cells of the visibility grid (whose cells are CELL_TEXELS texels
/// of the largest resolution, dense-texel sized), capped.
pub fn margin_cells(margin_mm: f32, stats: &AtlasStats, max_res: u32) -> u32 {
    let cell = CELL_TEXELS as f32 * stats.dense / max_res as f32;
    ((margin_mm / cell.max(1e-6)).ceil() as u32).min(MAX_MARGIN_CELLS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn skin() -> Vec<f32> {
        vec![0.0064, 0.0484, 0.187, 0.567, 1.99, 7.41]
    }

    #[test]
    fn atlas_stats_of_a_plane() {
        // A 100 x 50 mm quad on the whole UV square: 100 mm per unit along u, 50 along v; the
        // isotropic size is sqrt(100 * 50).
        let pos = [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [100.0, 0.0, 50.0], [0.0, 0.0, 50.0]];
        let uv = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let s = AtlasStats::of_mesh(&pos, &uv, &[0, 1, 2, 0, 2, 3], Mat4::IDENTITY);
        assert!((s.median - 5000f32.sqrt()).abs() < 1e-2, "{s:?}");
        assert_eq!(s.median, s.dense);
        assert!((s.coarse - 100.0).abs() < 1e-2, "the longer axis: 100 mm per unit along u: {s:?}");
        let s2 = AtlasStats::of_mesh(&pos, &uv, &[0, 1, 2, 0, 2, 3], Mat4::from_scale(Vec3::splat(2.0)));
        assert!((s2.median / s.median - 2.0).abs() < 1e-4);
    }

    #[test]
    fn narrow_levels_are_a_prefix_and_wide_levels_coarsen() {
        // The skin set on a head atlas at 1024: 0.7 mm typical, 0.37 mm dense texels.
        let stats = AtlasStats { median: 0.7 * 1024.0, dense: 0.37 * 1024.0, coarse: 0.7 * 1024.0 };
        let p = ClassPlan::new(&skin(), 1024, &stats);
        assert_eq!(&p.levels[..2], &[LevelKind::Narrow, LevelKind::Narrow], "{p:?}");
        assert_eq!(p.levels[2], LevelKind::Full, "0.43 mm on 0.7 mm texels stays at full resolution");
        assert_eq!(p.final_shape(), (6, 0b11), "the final pass is specialised for 6 levels, 0 and 1 narrow");
        assert!(p.from_irradiance(2) && p.from_irradiance(3) && !p.from_irradiance(4), "{p:?}");
        let shifts: Vec<u32> = p.wide().map(|k| p.shift(k)).collect();
        assert!(shifts.windows(2).all(|w| w[0] <= w[1]), "{shifts:?}");
        assert!(*shifts.last().unwrap() >= 1, "the widest Gaussian (2.7 mm) spans several 0.7 mm texels: {p:?}");
        for k in p.wide() {
            let sigma = skin()[k].sqrt();
            let texel = 0.7 * (1 << p.shift(k)) as f32;
            assert!(p.shift(k) == 0 || sigma >= DECIMATE_SIGMAS * texel, "level {k}: sigma {sigma} texel {texel}");
        }
        // At a quarter of the resolution every texel is 4x wider: more narrow levels, no
        // coarser wide ones than the resolution allows.
        let q = ClassPlan::new(&skin(), 256, &stats);
        assert!(q.levels.iter().filter(|l| **l == LevelKind::Narrow).count() >= 3, "{q:?}");
        // Margins shrink along the coarse chain (a full level is only read where it is seen),
        // the U pass's exceed its level's, and the irradiance map's exceed them all.
        let wide: Vec<usize> = p.wide().collect();
        let coarse: Vec<usize> = wide.iter().copied().filter(|&k| p.shift(k) > 0).collect();
        for w in coarse.windows(2) {
            assert!(p.level_margin[w[0]] > p.level_margin[w[1]]);
        }
        assert!(p.level_margin[2] < p.level_margin[coarse[0]]);
        for &k in &wide {
            assert!(p.temp_margin[k] >= p.level_margin[k]);
            assert!(p.dilate_margin > p.temp_margin[k]);
        }
        assert!(p.irradiance_margin > p.dilate_margin);
        // About 3 sigma of the widest Gaussian.
        assert!(p.dilate_margin > 3.0 * 7.41f32.sqrt() && p.dilate_margin < 15.0, "{}", p.dilate_margin);
    }

    #[test]
    fn a_level_wider_than_every_texel_is_never_narrow() {
        // The TSD test slab: 80 mm at 512 (0.156 mm texels), variances 0.25, 1, 4.
        let stats = AtlasStats { median: 80.0, dense: 80.0, coarse: 80.0 };
        let p = ClassPlan::new(&[0.25, 1.0, 4.0], 512, &stats);
        assert_eq!(
            p.levels,
            vec![LevelKind::Coarse { shift: 2 }, LevelKind::Coarse { shift: 3 }, LevelKind::Coarse { shift: 3 }]
        );
        assert_eq!(p.input_shift(0), 0);
        assert_eq!(p.input_shift(2), 3);
        assert!(p.from_irradiance(0) && !p.from_irradiance(1));
    }

    #[test]
    fn upsampling_adds_the_interpolants_second_moment() {
        assert_eq!(upsampling_variance(1.0, 1.0), 0.0);
        // Two fine centres per coarse texel, at a quarter of H from the coarse centres: the
        // coarse tent weights them 3/4 and 1/4, giving 3/16 H², then the fine bilinear adds
        // h²/6, which a full-resolution level has too.
        assert!((upsampling_variance(2.0, 1.0) - 0.75).abs() < 1e-6);
        assert!((upsampling_variance(4.0, 1.0) - 2.75).abs() < 1e-6);
    }

    #[test]
    fn class_follows_the_pixel_size() {
        assert_eq!(choose_class(0.6, 0.4, 3), 0, "texels larger than pixels: full resolution");
        assert_eq!(choose_class(0.6, 1.2, 3), 1);
        assert_eq!(choose_class(0.6, 2.5, 3), 2);
        assert_eq!(choose_class(0.6, 100.0, 3), 2, "never below the smallest class");
        assert_eq!(choose_class(0.6, 100.0, 1), 0, "a fixed resolution has one class");
        assert_eq!(class_resolutions(1024, false), vec![1024, 512, 256]);
        assert_eq!(class_resolutions(128, false), vec![128, 64]);
        assert_eq!(class_resolutions(64, false), vec![64]);
        assert_eq!(class_resolutions(1024, true), vec![1024]);
    }

    #[test]
    fn margins_in_cells_round_up() {
        let stats = AtlasStats { median: 1024.0, dense: 512.0, coarse: 1024.0 };
        // Cells: 8 texels of 0.5 mm = 4 mm.
        assert_eq!(margin_cells(4.0, &stats, 1024), 1);
        assert_eq!(margin_cells(4.1, &stats, 1024), 2);
        assert_eq!(margin_cells(1e9, &stats, 1024), MAX_MARGIN_CELLS);
    }
}

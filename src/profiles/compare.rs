//! Scoring a profile against the Monte Carlo reference (used by tests and the error table).

use glam::Vec3;

use super::mc::McResult;
use super::models::Profile;

/// How far a profile is from a Monte Carlo run, per channel.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Model R_d (from [`Profile`] integration is not used: pass the model's own total).
    pub model_total: Vec3,
    /// Monte Carlo multiple-scattering R_d (all radii).
    pub mc_total: Vec3,
    /// `model_total / mc_total - 1`.
    pub total_rel_error: Vec3,
    /// Relative L2 error of `r R(r)` over the rings between the 5 % and 95 % quantiles of the
    /// Monte Carlo multiple-scattering energy, i.e. the range carrying 90 % of it:
    /// `sqrt(sum (rR_model - rR_mc)^2 / sum (rR_mc)^2)`.
    pub shape_error: Vec3,
    /// The radial range (mm) of `shape_error`, per channel.
    pub range_lo: Vec3,
    pub range_hi: Vec3,
}

/// Compares `model` (whose total diffuse reflectance is `model_total`) with `mc`.
pub fn compare(model: &dyn Profile, model_total: Vec3, mc: &McResult) -> Comparison {
    let dr = mc.r_max / mc.bins as f32;
    let mut shape = Vec3::ZERO;
    let mut lo = Vec3::ZERO;
    let mut hi = Vec3::ZERO;
    for c in 0..3 {
        let energy: Vec<f64> = (0..mc.bins)
            .map(|i| {
                let (a, b) = (i as f64 * dr as f64, (i + 1) as f64 * dr as f64);
                mc.multiple[i][c] as f64 * std::f64::consts::PI * (b * b - a * a)
            })
            .collect();
        let total: f64 = energy.iter().sum();
        let mut acc = 0.0;
        let (mut i_lo, mut i_hi) = (0, mc.bins - 1);
        let mut found_lo = false;
        for (i, e) in energy.iter().enumerate() {
            acc += e;
            if !found_lo && acc >= 0.05 * total {
                i_lo = i;
                found_lo = true;
            }
            if acc >= 0.95 * total {
                i_hi = i;
                break;
            }
        }
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for i in i_lo..=i_hi {
            let (a, b) = (i as f32 * dr, (i + 1) as f32 * dr);
            let rc = 0.5 * (a + b);
            let m = ring_average(model, a, b)[c] as f64 * rc as f64;
            let t = mc.multiple[i][c] as f64 * rc as f64;
            num += (m - t) * (m - t);
            den += t * t;
        }
        shape[c] = if den > 0.0 { (num / den).sqrt() as f32 } else { 0.0 };
        lo[c] = i_lo as f32 * dr;
        hi[c] = (i_hi + 1) as f32 * dr;
    }
    Comparison {
        model_total,
        mc_total: mc.total_multiple,
        total_rel_error: model_total / mc.total_multiple - Vec3::ONE,
        shape_error: shape,
        range_lo: lo,
        range_hi: hi,
    }
}

/// Area average of R over the ring `a <= r < b` (8-point midpoint rule in r^2).
pub fn ring_average(p: &dyn Profile, a: f32, b: f32) -> Vec3 {
    let n = 8;
    let (a2, b2) = (a * a, b * b);
    let mut s = Vec3::ZERO;
    for j in 0..n {
        let u = a2 + (b2 - a2) * (j as f32 + 0.5) / n as f32;
        s += p.eval(u.sqrt());
    }
    s / n as f32
}

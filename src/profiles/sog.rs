//! Sum-of-Gaussians fitting, fit files and the scene-facing resolver.
//!
//! **Fit.** `fit(target, k)` finds `k` (1..=8) variances shared by the three channels and
//! non-negative weights per channel minimising, for each channel c,
//! `E_c = integral_0^rmax (r R_c(r) - r S_c(r))^2 dr / integral_0^rmax (r R_c(r))^2 dr`
//! where `S = sum_i w_i G(v_i, r)`; the objective is `E_r + E_g + E_b` (each channel counts
//! equally whatever its brightness). Method: variable projection — for fixed variances the
//! weights are an exact non-negative least-squares solve (Lawson–Hanson active set) per
//! channel, and the log-variances are optimised by restarted Nelder–Mead from a few geometric
//! (x2, x4, x8) starting ladders. Where the target knows its total reflectance exactly
//! ([`Profile::total`]: a model's closed form, a Monte Carlo's tally), each channel's weights
//! are then scaled to sum to it, and the error is that of the scaled set: the Gaussians carry
//! the material's energy, not what the L2 fit of `r R(r)` happens to sum to. (Scaling inside
//! the objective, so that the variances are chosen for the scaled weights, left Nelder–Mead in
//! a degenerate set for marble's Monte Carlo table: two equal variances, 5.7 % RMS.)
//! Everything is deterministic. The reported error is the
//! relative RMS `sqrt(E_c)` per channel, and `rms_error = sqrt((E_r + E_g + E_b) / 3)`.
//!
//! **Fit file** (TOML, read and written here; scene files accept the same tables):
//! ```toml
//! [[gaussian]]
//! variance = 0.0484        # mm^2
//! weight = [0.1, 0.33, 0.34]
//! ```
//! Optional top-level keys `model`, `material`, `rms_error` document provenance.
//!
//! **Scene specs** ([`GaussianSpec`]): a preset name (`"skin-deon-2007"`), a path to a fit
//! file, or `{ fit = "<model>", count = K }` (fit at load time, cached on disk). The cache
//! directory is `$LUCENT_CACHE_DIR` if set, else `target/lucent-cache` under the current
//! directory; the key hashes the material's exact f32 bits, the model, K and the fitter version.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::material::Material;
use super::mc::{self, McConfig};
use super::models::{gaussian, AnalyticProfile, Model, Profile};
use super::presets::{self, Gaussian};

/// Largest supported number of Gaussians.
pub const MAX_GAUSSIANS: usize = 8;
/// Bumped whenever the fitter's results change, to invalidate caches.
pub const FITTER_VERSION: u32 = 2;

/// Fitting options.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// Range of the fit, mm; `None` = the target's `extent()`.
    pub r_max: Option<f32>,
    /// Number of radial samples (the grid is denser near the origin: `r = r_max t^2`).
    pub samples: usize,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions { r_max: None, samples: 400 }
    }
}

/// The result of a fit.
#[derive(Clone, Debug)]
pub struct Fit {
    /// Sorted by increasing variance.
    pub gaussians: Vec<Gaussian>,
    /// `sqrt(mean over channels of E_c)`, see the module docs.
    pub rms_error: f32,
    /// `sqrt(E_c)` per channel.
    pub channel_error: Vec3,
    /// Range the fit covered, mm.
    pub r_max: f32,
    /// Objective evaluations spent.
    pub evaluations: usize,
}

/// Fits `k` Gaussians to `target` with default options.
pub fn fit(target: &dyn Profile, k: usize) -> Result<Fit> {
    fit_with(target, k, &FitOptions::default())
}

/// Fits `k` Gaussians to `target`.
pub fn fit_with(target: &dyn Profile, k: usize, opts: &FitOptions) -> Result<Fit> {
    if !(1..=MAX_GAUSSIANS).contains(&k) {
        bail!("the number of Gaussians must be between 1 and {MAX_GAUSSIANS}, got {k}");
    }
    let total_target = target.total();
    if let Some(t) = total_target {
        if !t.is_finite() || t.min_element() < 0.0 {
            bail!("the target's total reflectance must be finite and non-negative, got {t}");
        }
    }
    let r_max = opts.r_max.unwrap_or_else(|| target.extent());
    if !(r_max.is_finite() && r_max > 0.0) {
        bail!("fit range must be positive, got {r_max} mm");
    }
    let n = opts.samples.max(4 * k + 8);
    let problem = Problem::new(target, r_max as f64, n)?;

    // Starting ladders: the widest variance at (r_max / 3)^2 / 2 ... spaced x2, x4, x8.
    let v_top = (r_max as f64 / 3.0).powi(2) / 2.0;
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut evals = 0;
    for ratio in [4.0f64, 2.0, 8.0] {
        for top_scale in [1.0, 0.1] {
            let x0: Vec<f64> = (0..k).map(|i| (v_top * top_scale / ratio.powi((k - 1 - i) as i32)).ln()).collect();
            let (x, f, e) = nelder_mead(|x| problem.objective(x).0, &x0, 0.7, 3000 * k);
            evals += e;
            if best.as_ref().is_none_or(|(bf, _)| f < *bf) {
                best = Some((f, x));
            }
        }
    }
    let (mut fbest, mut x) = best.unwrap();
    // Polish: restart from the best point with shrinking steps until it stops improving.
    for step in [0.3, 0.1, 0.03, 0.01] {
        let (x2, f2, e) = nelder_mead(|x| problem.objective(x).0, &x, step, 3000 * k);
        evals += e;
        if f2 <= fbest {
            fbest = f2;
            x = x2;
        }
    }
    let (f, weights, per) = problem.objective(&x);
    let mut gaussians: Vec<Gaussian> = (0..k)
        .map(|i| Gaussian {
            variance: clamp_lnv(x[i]).exp() as f32,
            weight: Vec3::new(weights[0][i] as f32, weights[1][i] as f32, weights[2][i] as f32),
        })
        .collect();
    gaussians.sort_by(|a, b| a.variance.total_cmp(&b.variance));
    let mut channel_error = Vec3::new(per[0].sqrt() as f32, per[1].sqrt() as f32, per[2].sqrt() as f32);
    let mut rms_error = (f / 3.0).sqrt() as f32;
    if let Some(t) = total_target {
        let sum = total(&gaussians);
        let scale = Vec3::select(sum.cmpgt(Vec3::ZERO), t / sum, Vec3::ONE);
        gaussians.iter_mut().for_each(|g| g.weight *= scale);
        channel_error = error_of(&gaussians, target, r_max);
        rms_error = (channel_error.length_squared() / 3.0).sqrt();
    }
    Ok(Fit { gaussians, rms_error, channel_error, r_max, evaluations: evals })
}

/// Relative RMS error of `r S(r)` against `r R(r)` per channel over `[0, r_max]`, using the
/// fitter's metric (so a preset can be scored against a model).
pub fn error_of(gaussians: &[Gaussian], target: &dyn Profile, r_max: f32) -> Vec3 {
    let s = super::models::SogProfile(gaussians.to_vec());
    let n = 2000;
    let (mut num, mut den) = ([0.0f64; 3], [0.0f64; 3]);
    for j in 0..n {
        let t = (j as f64 + 0.5) / n as f64;
        let r = r_max as f64 * t * t;
        let w = 2.0 * t * r * r; // dr * r^2 up to a constant
        let a = target.eval(r as f32).as_dvec3();
        let b = s.eval(r as f32).as_dvec3();
        for c in 0..3 {
            num[c] += w * (a[c] - b[c]).powi(2);
            den[c] += w * a[c] * a[c];
        }
    }
    let e = |c: usize| if den[c] > 0.0 { (num[c] / den[c]).sqrt() as f32 } else { 0.0 };
    Vec3::new(e(0), e(1), e(2))
}

const LNV_MIN: f64 = -16.0; // ~1e-7 mm^2
const LNV_MAX: f64 = 12.0; // ~1.6e5 mm^2

fn clamp_lnv(x: f64) -> f64 {
    x.clamp(LNV_MIN, LNV_MAX)
}

struct Problem {
    r: Vec<f64>,
    /// sqrt of the quadrature weight times r (so residuals are of r R(r)).
    sw: Vec<f64>,
    /// Target r R(r) sqrt(w) / norm_c, per channel.
    y: [Vec<f64>; 3],
    norm: [f64; 3],
}

impl Problem {
    fn new(target: &dyn Profile, r_max: f64, n: usize) -> Result<Self> {
        let mut r = Vec::with_capacity(n);
        let mut sw = Vec::with_capacity(n);
        let mut y: [Vec<f64>; 3] = Default::default();
        for j in 0..n {
            let t = (j as f64 + 0.5) / n as f64;
            let rj = r_max * t * t;
            let wj = 2.0 * r_max * t / n as f64; // dr
            let v = target.eval(rj as f32).as_dvec3();
            if !v.is_finite() {
                bail!("target profile is not finite at r = {rj} mm");
            }
            r.push(rj);
            sw.push(wj.sqrt() * rj);
            for c in 0..3 {
                y[c].push(wj.sqrt() * rj * v[c]);
            }
        }
        let mut norms = [0.0; 3];
        for (yc, nc) in y.iter_mut().zip(norms.iter_mut()) {
            let norm = yc.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm > 0.0 {
                yc.iter_mut().for_each(|v| *v /= norm);
            }
            *nc = norm;
        }
        if y.iter().all(|yc| yc.iter().all(|v| *v == 0.0)) {
            bail!("target profile is zero over [0, {r_max}] mm");
        }
        Ok(Problem { r, sw, y, norm: norms })
    }

    /// (objective, weights per channel, E_c per channel) for log-variances `x`. The weights
    /// are returned in the target's units (mm^-2 profile weights).
    fn objective(&self, x: &[f64]) -> (f64, [Vec<f64>; 3], [f64; 3]) {
        let k = x.len();
        let n = self.r.len();
        let vs: Vec<f64> = x.iter().map(|&xi| clamp_lnv(xi).exp()).collect();
        // Basis columns b_i(r_j) = sqrt(w_j) r_j G(v_i, r_j).
        let mut b = vec![0.0; k * n];
        for i in 0..k {
            for j in 0..n {
                b[i * n + j] = self.sw[j] * gaussian(vs[i], self.r[j]);
            }
        }
        // Normal equations H = B^T B, f_c = B^T y_c.
        let mut h = vec![0.0; k * k];
        for i in 0..k {
            for l in i..k {
                let s: f64 = (0..n).map(|j| b[i * n + j] * b[l * n + j]).sum();
                h[i * k + l] = s;
                h[l * k + i] = s;
            }
        }
        let mut total = 0.0;
        let mut weights: [Vec<f64>; 3] = Default::default();
        let mut per = [0.0; 3];
        for c in 0..3 {
            let y = &self.y[c];
            let yy: f64 = y.iter().map(|v| v * v).sum();
            if yy == 0.0 {
                weights[c] = vec![0.0; k];
                continue;
            }
            let f: Vec<f64> = (0..k).map(|i| (0..n).map(|j| b[i * n + j] * y[j]).sum()).collect();
            let w = nnls_normal(&h, &f, k);
            // ||Bw - y||^2 = w^T H w - 2 w^T f + y^T y
            let mut e = yy;
            for i in 0..k {
                e -= 2.0 * w[i] * f[i];
                for l in 0..k {
                    e += w[i] * h[i * k + l] * w[l];
                }
            }
            let e = e.max(0.0) / yy;
            per[c] = e;
            total += e;
            weights[c] = w.iter().map(|wi| wi * self.norm[c]).collect();
        }
        (total, weights, per)
    }
}

/// Non-negative least squares in normal-equation form: minimise `w^T H w / 2 - f^T w`,
/// `w >= 0` (Lawson–Hanson active set; k <= 8 so dense solves are fine).
pub(crate) fn nnls_normal(h: &[f64], f: &[f64], k: usize) -> Vec<f64> {
    let mut w = vec![0.0; k];
    let mut passive = vec![false; k];
    for _outer in 0..(3 * k + 10) {
        // Gradient of the negative objective: f - H w.
        let grad: Vec<f64> = (0..k).map(|i| f[i] - (0..k).map(|l| h[i * k + l] * w[l]).sum::<f64>()).collect();
        let cand = (0..k).filter(|&i| !passive[i]).max_by(|&a, &b| grad[a].total_cmp(&grad[b]));
        let Some(j) = cand else { break };
        let scale = f.iter().map(|v| v.abs()).fold(0.0, f64::max).max(1e-300);
        if grad[j] <= 1e-13 * scale {
            break;
        }
        passive[j] = true;
        for _inner in 0..(3 * k + 10) {
            let z = solve_passive(h, f, k, &passive);
            if (0..k).all(|i| !passive[i] || z[i] > 0.0) {
                w = z;
                break;
            }
            // Step towards z until a passive weight hits zero.
            let mut alpha = f64::INFINITY;
            for i in 0..k {
                if passive[i] && z[i] <= 0.0 {
                    let a = w[i] / (w[i] - z[i]);
                    alpha = alpha.min(a);
                }
            }
            for i in 0..k {
                w[i] += alpha * (z[i] - w[i]);
                if passive[i] && w[i] <= 1e-300 {
                    passive[i] = false;
                    w[i] = 0.0;
                }
            }
        }
    }
    w
}

/// Solves `H_PP z_P = f_P` (z = 0 outside P) by Gaussian elimination with partial pivoting and a
/// tiny ridge for the nearly-collinear columns that close variances produce.
fn solve_passive(h: &[f64], f: &[f64], k: usize, passive: &[bool]) -> Vec<f64> {
    let idx: Vec<usize> = (0..k).filter(|&i| passive[i]).collect();
    let m = idx.len();
    let mut a = vec![0.0; m * (m + 1)];
    for (p, &i) in idx.iter().enumerate() {
        for (q, &l) in idx.iter().enumerate() {
            a[p * (m + 1) + q] = h[i * k + l];
        }
        a[p * (m + 1) + p] *= 1.0 + 1e-12;
        a[p * (m + 1) + m] = f[i];
    }
    for col in 0..m {
        let piv = (col..m).max_by(|&x, &y| a[x * (m + 1) + col].abs().total_cmp(&a[y * (m + 1) + col].abs())).unwrap();
        if piv != col {
            for c in 0..=m {
                a.swap(col * (m + 1) + c, piv * (m + 1) + c);
            }
        }
        let d = a[col * (m + 1) + col];
        if d.abs() < 1e-300 {
            continue;
        }
        for row in (col + 1)..m {
            let factor = a[row * (m + 1) + col] / d;
            for c in col..=m {
                a[row * (m + 1) + c] -= factor * a[col * (m + 1) + c];
            }
        }
    }
    let mut zp = vec![0.0; m];
    for row in (0..m).rev() {
        let mut s = a[row * (m + 1) + m];
        for c in (row + 1)..m {
            s -= a[row * (m + 1) + c] * zp[c];
        }
        let d = a[row * (m + 1) + row];
        zp[row] = if d.abs() < 1e-300 { 0.0 } else { s / d };
    }
    let mut z = vec![0.0; k];
    for (p, &i) in idx.iter().enumerate() {
        z[i] = zp[p];
    }
    z
}

/// Nelder–Mead simplex minimisation. Returns (x, f(x), evaluations).
fn nelder_mead(f: impl Fn(&[f64]) -> f64, x0: &[f64], step: f64, max_evals: usize) -> (Vec<f64>, f64, usize) {
    let n = x0.len();
    let mut simplex: Vec<Vec<f64>> = vec![x0.to_vec()];
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        simplex.push(x);
    }
    let mut vals: Vec<f64> = simplex.iter().map(|x| f(x)).collect();
    let mut evals = n + 1;
    while evals < max_evals {
        let mut order: Vec<usize> = (0..=n).collect();
        order.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        simplex = order.iter().map(|&i| simplex[i].clone()).collect();
        vals = order.iter().map(|&i| vals[i]).collect();
        let (fbest, fworst) = (vals[0], vals[n]);
        let spread =
            simplex.iter().flat_map(|x| x.iter().zip(&simplex[0]).map(|(a, b)| (a - b).abs())).fold(0.0, f64::max);
        if (fworst - fbest).abs() <= 1e-15 * (fbest.abs() + 1e-300) || spread < 1e-10 {
            break;
        }
        let centroid: Vec<f64> = (0..n).map(|d| simplex[..n].iter().map(|x| x[d]).sum::<f64>() / n as f64).collect();
        let point = |t: f64| -> Vec<f64> { (0..n).map(|d| centroid[d] + t * (simplex[n][d] - centroid[d])).collect() };
        let xr = point(-1.0);
        let fr = f(&xr);
        evals += 1;
        if fr < vals[0] {
            let xe = point(-2.0);
            let fe = f(&xe);
            evals += 1;
            if fe < fr {
                simplex[n] = xe;
                vals[n] = fe;
            } else {
                simplex[n] = xr;
                vals[n] = fr;
            }
        } else if fr < vals[n - 1] {
            simplex[n] = xr;
            vals[n] = fr;
        } else {
            let (xc, fc) = if fr < vals[n] {
                let x = point(-0.5);
                let v = f(&x);
                (x, v)
            } else {
                let x = point(0.5);
                let v = f(&x);
                (x, v)
            };
            evals += 1;
            if fc < vals[n].min(fr) {
                simplex[n] = xc;
                vals[n] = fc;
            } else {
                let best = simplex[0].clone();
                for i in 1..=n {
                    for (x, b) in simplex[i].iter_mut().zip(&best) {
                        *x = b + 0.5 * (*x - b);
                    }
                    vals[i] = f(&simplex[i]);
                }
                evals += n;
            }
        }
    }
    let i = (0..=n).min_by(|&a, &b| vals[a].total_cmp(&vals[b])).unwrap();
    (simplex[i].clone(), vals[i], evals)
}

// ---------------------------------------------------------------- fit files

/// One `[[gaussian]]` table.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GaussianEntry {
    /// mm^2
    pub variance: f64,
    /// RGB
    pub weight: [f64; 3],
}

/// A fit file: `[[gaussian]]` tables plus optional provenance.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Default)]
pub struct FitFile {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub material: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rms_error: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cache_key: Option<String>,
    pub gaussian: Vec<GaussianEntry>,
}

impl FitFile {
    pub fn from_gaussians(g: &[Gaussian]) -> Self {
        FitFile {
            gaussian: g
                .iter()
                .map(|g| GaussianEntry { variance: short(g.variance), weight: g.weight.to_array().map(short) })
                .collect(),
            ..Default::default()
        }
    }

    /// Validated Gaussians (positive finite variances, finite non-negative weights, 1..=8 of them).
    pub fn gaussians(&self) -> Result<Vec<Gaussian>> {
        if self.gaussian.is_empty() || self.gaussian.len() > MAX_GAUSSIANS {
            bail!("a Gaussian set needs 1 to {MAX_GAUSSIANS} [[gaussian]] tables, got {}", self.gaussian.len());
        }
        self.gaussian
            .iter()
            .map(|e| {
                if !(e.variance.is_finite() && e.variance > 0.0) {
                    bail!("Gaussian variance must be positive, got {} mm^2", e.variance);
                }
                if e.weight.iter().any(|w| !w.is_finite() || *w < 0.0) {
                    bail!("Gaussian weights must be finite and non-negative, got {:?}", e.weight);
                }
                Ok(Gaussian { variance: e.variance as f32, weight: Vec3::from(e.weight.map(|w| w as f32)) })
            })
            .collect()
    }

    pub fn to_toml(&self) -> Result<String> {
        Ok(toml::to_string(self)?)
    }

    pub fn parse(text: &str) -> Result<Self> {
        Ok(toml::from_str(text)?)
    }

    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read fit file {}", path.display()))?;
        Self::parse(&text).with_context(|| format!("invalid fit file {}", path.display()))
    }

    pub fn save(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        std::fs::write(path, self.to_toml()?).with_context(|| format!("cannot write {}", path.display()))
    }
}

/// The f64 whose shortest decimal form is the f32's (so files show `0.0064`, not
/// `0.006399999838322401`, and read back to the same f32).
fn short(v: f32) -> f64 {
    format!("{v}").parse().unwrap_or(v as f64)
}

// ---------------------------------------------------------------- scene specs

/// How a scene material names its Gaussians.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(untagged)]
pub enum GaussianSpec {
    /// A preset name (see [`preset`]) or a path to a fit file.
    Named(String),
    /// Fit at load time: `{ fit = "better-dipole", count = 6 }`; `fit` is a model name
    /// (`dipole`, `better-dipole`, `burley`) or `mc`.
    Fit { fit: String, count: usize },
}

/// Names accepted by [`preset`].
pub const PRESETS: &[&str] = &["skin-deon-2007"];

/// A published Gaussian set by name.
pub fn preset(name: &str) -> Option<Vec<Gaussian>> {
    match name {
        "skin-deon-2007" => Some(presets::skin_deon_2007()),
        _ => None,
    }
}

/// Where load-time fits are cached: `$LUCENT_CACHE_DIR`, else `target/lucent-cache`.
pub fn cache_dir() -> PathBuf {
    std::env::var_os("LUCENT_CACHE_DIR")
        .filter(|v| !v.is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target").join("lucent-cache"))
}

/// Resolves a spec for `material`; relative paths are relative to the current directory and
/// the cache is [`cache_dir`].
pub fn resolve(spec: &GaussianSpec, material: &Material) -> Result<Vec<Gaussian>> {
    resolve_in(spec, material, Path::new("."), &cache_dir())
}

/// Resolves a spec with explicit base directory (for relative fit-file paths, e.g. the scene
/// file's folder) and cache directory.
pub fn resolve_in(spec: &GaussianSpec, material: &Material, base: &Path, cache: &Path) -> Result<Vec<Gaussian>> {
    match spec {
        GaussianSpec::Named(name) => {
            if let Some(g) = preset(name) {
                return Ok(g);
            }
            let path = base.join(name);
            if !path.exists() {
                bail!("{name:?} is neither a Gaussian preset ({}) nor an existing fit file", PRESETS.join(", "));
            }
            FitFile::load(&path)?.gaussians()
        }
        GaussianSpec::Fit { fit, count } => fit_cached(fit, *count, material, cache),
    }
}

/// Which profile a load-time fit targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FitTarget {
    Analytic(Model),
    /// The Monte Carlo reference, multiple scattering (`mc`).
    MonteCarlo,
    /// The Monte Carlo reference, single plus multiple scattering (`mc-total`).
    MonteCarloTotal,
}

impl std::str::FromStr for FitTarget {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.eq_ignore_ascii_case("mc") {
            Ok(FitTarget::MonteCarlo)
        } else if s.eq_ignore_ascii_case("mc-total") {
            Ok(FitTarget::MonteCarloTotal)
        } else {
            s.parse::<Model>().map(FitTarget::Analytic).map_err(|e| format!("{e}, mc or mc-total"))
        }
    }
}

/// Photons per channel for a load-time Monte Carlo fit target.
pub const LOAD_TIME_MC_PHOTONS: u64 = 200_000;

/// Builds the fitting target for a model name and material.
pub fn target_for(target: FitTarget, material: &Material, progress: bool) -> Result<Box<dyn Profile>> {
    material.validate()?;
    Ok(match target {
        FitTarget::Analytic(m) => Box::new(AnalyticProfile::new(m, *material)),
        FitTarget::MonteCarlo | FitTarget::MonteCarloTotal => {
            let r_max = super::models::default_extent(material);
            let cfg =
                McConfig { photons: LOAD_TIME_MC_PHOTONS, r_max, bins: 200, seed: 1, progress, ..Default::default() };
            let result = mc::simulate(material, &cfg)?;
            Box::new(if target == FitTarget::MonteCarlo { result.multiple_table() } else { result.total_table() })
        }
    })
}

/// The cache key for a load-time fit.
pub fn cache_key(model: &str, count: usize, m: &Material) -> String {
    let bits = |v: Vec3| format!("{:08x}{:08x}{:08x}", v.x.to_bits(), v.y.to_bits(), v.z.to_bits());
    format!(
        "v{FITTER_VERSION}-{}-k{count}-a{}-s{}-e{:08x}",
        model.to_ascii_lowercase(),
        bits(m.sigma_a),
        bits(m.sigma_s_prime),
        m.eta.to_bits()
    )
}

fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

/// Fits `count` Gaussians to `model` for `m`, reading and writing the on-disk cache.
pub fn fit_cached(model: &str, count: usize, m: &Material, cache: &Path) -> Result<Vec<Gaussian>> {
    let target: FitTarget = model.parse().map_err(anyhow::Error::msg)?;
    if !(1..=MAX_GAUSSIANS).contains(&count) {
        bail!("count must be between 1 and {MAX_GAUSSIANS}, got {count}");
    }
    m.validate()?;
    let key = cache_key(model, count, m);
    let path = cache.join(format!("sog-{:016x}.toml", fnv1a(&key)));
    if let Ok(file) = FitFile::load(&path) {
        if file.cache_key.as_deref() == Some(key.as_str()) {
            if let Ok(g) = file.gaussians() {
                return Ok(g);
            }
        }
    }
    let t = target_for(target, m, false)?;
    let f = fit(t.as_ref(), count)?;
    let mut file = FitFile::from_gaussians(&f.gaussians);
    file.model = Some(model.to_string());
    file.rms_error = Some(short(f.rms_error));
    file.cache_key = Some(key);
    // A cache that cannot be written is not an error: the fit is still returned.
    if let Err(e) = file.save(&path) {
        log::warn!("could not cache Gaussian fit: {e:#}");
    }
    Ok(f.gaussians)
}

/// R_d of a Gaussian set per channel (= sum of weights).
pub fn total(g: &[Gaussian]) -> Vec3 {
    g.iter().map(|g| g.weight).sum()
}

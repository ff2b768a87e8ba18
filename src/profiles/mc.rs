//! Monte Carlo searchlight reference: a seeded, multi-threaded random walk in a half-space (or
//! a slab) with an exact Fresnel boundary, lit by a beam at the origin (normal incidence unless
//! [`McConfig::incidence_cos`] says otherwise).
//!
//! * The beam's specular reflection `F(0)` is not simulated: tallies are per unit power that
//!   entered the medium, like the analytic profiles ([`McResult::specular`] reports `F(0)`).
//! * Free paths use `sigma_t = sigma_a + sigma_s`, `sigma_s = sigma_s' / (1 - g)`; with the
//!   default `g = 0` (isotropic phase) that is the reduced medium. `g != 0` uses Henyey–Greenstein.
//! * At every boundary hit the exact unpolarised Fresnel reflectance at the incident angle
//!   decides between internal reflection and exit.
//! * Absorption is handled by weights (`w *= sigma_s / sigma_t` at every scattering) with
//!   Russian roulette below `w = 1e-3`, which is unbiased.
//! * Exitance is tallied by radius in `bins` rings over `[0, r_max]`; photons that scattered
//!   exactly once go to the single-scattering tally, the rest to the multiple-scattering one.
//!   Totals count every exit, inside `r_max` or not.
//! * Determinism: photons are processed in fixed chunks, each with its own generator seeded
//!   from (seed, channel, chunk), and chunk tallies are summed in chunk order, so results do
//!   not depend on the number of threads.

use std::f64::consts::PI;

use glam::{DVec3, Vec3};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use super::fresnel;
use super::material::{Material, MaterialError};
use super::models::TableProfile;

/// Photons per chunk (the unit of parallel work and of seeding).
const CHUNK: u64 = 1 << 13;
/// A photon that scatters this often without leaving is dropped (only reachable with
/// sigma_a = 0, where the walk's length is heavy-tailed).
const MAX_SCATTER: u32 = 2_000_000;

/// Monte Carlo settings.
#[derive(Clone, Debug)]
pub struct McConfig {
    /// Photons per colour channel.
    pub photons: u64,
    /// Outer radius of the radial tally, mm.
    pub r_max: f32,
    /// Number of rings in the radial tally.
    pub bins: usize,
    pub seed: u64,
    /// Henyey–Greenstein anisotropy; 0 = isotropic (then sigma_s = sigma_s').
    pub g: f32,
    /// `Some(d)`: a slab of thickness d mm (with the same boundary at the back face);
    /// `None`: a half-space.
    pub slab_thickness: Option<f32>,
    /// Show an indicatif progress bar on stderr (hidden anyway when it is not a terminal).
    pub progress: bool,
    /// Cosine of the beam's incidence angle outside the medium (1: normal incidence). The beam
    /// refracts by Snell's law; tallies stay per unit power that entered.
    pub incidence_cos: f32,
}

impl Default for McConfig {
    fn default() -> Self {
        McConfig {
            photons: 100_000,
            r_max: 10.0,
            bins: 100,
            seed: 1,
            g: 0.0,
            slab_thickness: None,
            progress: false,
            incidence_cos: 1.0,
        }
    }
}

/// Radially binned exitance, mm^-2 per unit power entering, at ring centres.
#[derive(Clone, Debug)]
pub struct McResult {
    pub r_max: f32,
    pub bins: usize,
    pub photons: u64,
    /// Reflected, two or more scattering events.
    pub multiple: Vec<Vec3>,
    /// Reflected, exactly one scattering event.
    pub single: Vec<Vec3>,
    /// Transmitted through the back face of a slab, two or more events (zero for a half-space).
    pub transmitted_multiple: Vec<Vec3>,
    /// Transmitted, exactly one event.
    pub transmitted_single: Vec<Vec3>,
    /// Totals over all radii: reflected multiple, reflected single.
    pub total_multiple: Vec3,
    pub total_single: Vec3,
    pub total_transmitted_multiple: Vec3,
    pub total_transmitted_single: Vec3,
    /// Transmitted without scattering.
    pub ballistic: Vec3,
    /// Standard errors of `total_multiple`, `total_single` and `total_transmitted_multiple`.
    pub stderr_multiple: Vec3,
    pub stderr_single: Vec3,
    pub stderr_transmitted_multiple: Vec3,
    /// Specular reflection of the incident beam, `F(0)`; not part of any tally.
    pub specular: f32,
    /// Angular distribution of the light that leaves through the lit face, per channel: the
    /// radiance outside in `EXIT_BINS` equal bins of cos^2(theta_o), relative to a Lambertian
    /// exit of the same exitance (1 everywhere for a Lambertian one). Single and multiple
    /// scattering together.
    pub exit_distribution: [Vec<f32>; 3],
}

/// Bins of cos^2 of the exit angle in `McResult::exit_distribution`.
pub const EXIT_BINS: usize = 8;

impl McResult {
    /// Ring centres, mm.
    pub fn r_centres(&self) -> Vec<f32> {
        let dr = self.r_max / self.bins as f32;
        (0..self.bins).map(|i| (i as f32 + 0.5) * dr).collect()
    }

    /// The multiple-scattering reflectance as a profile (e.g. a fitting target).
    pub fn multiple_table(&self) -> TableProfile {
        TableProfile {
            r_mm: self.r_centres(),
            values: self.multiple.clone(),
            label: format!("Monte Carlo ({} photons)", self.photons),
            total: Some(self.total_multiple),
        }
    }

    /// Single plus multiple scattering as a table profile: everything that exits after entering
    /// (the total a path tracer sees), for fits that must carry the material's whole reflectance.
    pub fn total_table(&self) -> TableProfile {
        TableProfile {
            r_mm: self.r_centres(),
            values: self.multiple.iter().zip(&self.single).map(|(m, s)| *m + *s).collect(),
            label: format!("Monte Carlo, single + multiple ({} photons)", self.photons),
            total: Some(self.total_multiple + self.total_single),
        }
    }

    /// Multiple-scattering reflectance integrated over `[0, r_max]` from the rings.
    pub fn binned_total_multiple(&self) -> Vec3 {
        let dr = self.r_max / self.bins as f32;
        self.multiple
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let (a, b) = (i as f32 * dr, (i + 1) as f32 * dr);
                *v * (std::f32::consts::PI * (b * b - a * a))
            })
            .sum()
    }
}

/// Runs the reference for all three channels of `m`.
pub fn simulate(m: &Material, cfg: &McConfig) -> Result<McResult, MaterialError> {
    m.validate()?;
    let bins = cfg.bins.max(1);
    let chunks = cfg.photons.div_ceil(CHUNK);
    let bar = if cfg.progress {
        let b = ProgressBar::new(3 * cfg.photons);
        if let Ok(style) = ProgressStyle::with_template("Monte Carlo {bar:40} {pos}/{len} photons ({eta} left)") {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };

    let mut per_channel = Vec::with_capacity(3);
    for c in 0..3 {
        let walk = Walk::new(m, c, cfg);
        let tallies: Vec<Tally> = (0..chunks)
            .into_par_iter()
            .map(|k| {
                let n = CHUNK.min(cfg.photons - k * CHUNK);
                let mut rng = Rng::new(mix(cfg.seed, c as u64, k));
                let mut t = Tally::new(bins);
                for _ in 0..n {
                    walk.photon(&mut rng, &mut t);
                }
                bar.inc(n);
                t
            })
            .collect();
        let mut sum = Tally::new(bins);
        for t in &tallies {
            sum.add(t);
        }
        per_channel.push(sum);
    }
    bar.finish_and_clear();

    let n = cfg.photons.max(1) as f64;
    let dr = cfg.r_max as f64 / bins as f64;
    let ring = |i: usize| PI * dr * dr * ((i + 1) as f64 * (i + 1) as f64 - i as f64 * i as f64);
    let radial = |f: fn(&Tally) -> &Vec<f64>| -> Vec<Vec3> {
        (0..bins)
            .map(|i| {
                let v = |c: usize| (f(&per_channel[c])[i] / (n * ring(i))) as f32;
                Vec3::new(v(0), v(1), v(2))
            })
            .collect()
    };
    let total = |j: usize| {
        Vec3::new(
            (per_channel[0].tot[j] / n) as f32,
            (per_channel[1].tot[j] / n) as f32,
            (per_channel[2].tot[j] / n) as f32,
        )
    };
    let stderr = |j: usize| {
        let s = |c: usize| {
            let t = &per_channel[c];
            let mean = t.tot[j] / n;
            ((t.sq[j] / n - mean * mean).max(0.0) / n).sqrt() as f32
        };
        Vec3::new(s(0), s(1), s(2))
    };
    Ok(McResult {
        r_max: cfg.r_max,
        bins,
        photons: cfg.photons,
        multiple: radial(|t| &t.refl_m),
        single: radial(|t| &t.refl_s),
        transmitted_multiple: radial(|t| &t.tr_m),
        transmitted_single: radial(|t| &t.tr_s),
        total_multiple: total(0),
        total_single: total(1),
        total_transmitted_multiple: total(2),
        total_transmitted_single: total(3),
        ballistic: total(4),
        stderr_multiple: stderr(0),
        stderr_single: stderr(1),
        stderr_transmitted_multiple: stderr(2),
        specular: fresnel::f0(m.eta as f64) as f32,
        exit_distribution: [0, 1, 2].map(|c| {
            let t = &per_channel[c];
            let total: f64 = t.exit.iter().sum::<f64>().max(1e-30);
            // Counts uniform in cos^2 are a Lambertian radiance (d(cos^2) = 2 cos d(cos)).
            t.exit.iter().map(|x| (x / total * EXIT_BINS as f64) as f32).collect()
        }),
    })
}

struct Tally {
    refl_m: Vec<f64>,
    refl_s: Vec<f64>,
    tr_m: Vec<f64>,
    tr_s: Vec<f64>,
    /// reflected multiple, reflected single, transmitted multiple, transmitted single, ballistic
    tot: [f64; 5],
    sq: [f64; 5],
    /// Front-face exits by cos^2 of the outside direction.
    exit: [f64; EXIT_BINS],
}

impl Tally {
    fn new(bins: usize) -> Self {
        Tally {
            refl_m: vec![0.0; bins],
            refl_s: vec![0.0; bins],
            tr_m: vec![0.0; bins],
            tr_s: vec![0.0; bins],
            tot: [0.0; 5],
            sq: [0.0; 5],
            exit: [0.0; EXIT_BINS],
        }
    }
    fn add(&mut self, o: &Tally) {
        for (a, b) in [
            (&mut self.refl_m, &o.refl_m),
            (&mut self.refl_s, &o.refl_s),
            (&mut self.tr_m, &o.tr_m),
            (&mut self.tr_s, &o.tr_s),
        ] {
            a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
        }
        for j in 0..5 {
            self.tot[j] += o.tot[j];
            self.sq[j] += o.sq[j];
        }
        for j in 0..EXIT_BINS {
            self.exit[j] += o.exit[j];
        }
    }
}

struct Walk {
    sigma_t: f64,
    albedo: f64,
    g: f64,
    eta: f64,
    depth: f64,
    r_max: f64,
    inv_dr: f64,
    bins: usize,
    /// Direction of the refracted beam, +z into the medium.
    start: DVec3,
}

impl Walk {
    fn new(m: &Material, c: usize, cfg: &McConfig) -> Self {
        let ch = m.channel(c);
        let g = (cfg.g as f64).clamp(-0.999, 0.999);
        let sigma_s = ch.sigma_s_prime / (1.0 - g);
        let sigma_t = ch.sigma_a + sigma_s;
        Walk {
            sigma_t,
            albedo: sigma_s / sigma_t,
            g,
            eta: ch.eta,
            depth: cfg.slab_thickness.map(|d| d as f64).unwrap_or(f64::INFINITY),
            r_max: cfg.r_max as f64,
            inv_dr: cfg.bins.max(1) as f64 / cfg.r_max as f64,
            bins: cfg.bins.max(1),
            start: {
                let ci = (cfg.incidence_cos as f64).clamp(0.0, 1.0);
                let st = (1.0 - ci * ci).sqrt() / ch.eta;
                DVec3::new(st, 0.0, (1.0 - st * st).sqrt())
            },
        }
    }

    fn photon(&self, rng: &mut Rng, t: &mut Tally) {
        let mut p = DVec3::ZERO;
        let mut d = self.start; // +z points into the medium
        let mut w = 1.0;
        let mut n: u32 = 0;
        loop {
            let s = -(1.0 - rng.uniform()).ln() / self.sigma_t;
            let z = p.z + s * d.z;
            let face = if z < 0.0 {
                Some(false)
            } else if z > self.depth {
                Some(true)
            } else {
                None
            };
            if let Some(back) = face {
                let plane = if back { self.depth } else { 0.0 };
                p += d * ((plane - p.z) / d.z);
                p.z = plane;
                if rng.uniform() < fresnel::internal(d.z.abs(), self.eta) {
                    d.z = -d.z;
                    continue;
                }
                if !back && n > 0 {
                    // Refracted out: cos^2 outside = 1 - eta^2 sin^2 inside.
                    let c2 = (1.0 - self.eta * self.eta * (1.0 - d.z * d.z)).clamp(0.0, 1.0);
                    t.exit[((c2 * EXIT_BINS as f64) as usize).min(EXIT_BINS - 1)] += w;
                }
                self.exit(t, back, p, w, n);
                return;
            }
            p += d * s;
            n += 1;
            w *= self.albedo;
            if n > MAX_SCATTER {
                return;
            }
            if w < 1e-3 {
                if rng.uniform() < 0.1 {
                    w *= 10.0;
                } else {
                    return;
                }
            }
            d = self.scatter(d, rng);
        }
    }

    fn exit(&self, t: &mut Tally, back: bool, p: DVec3, w: f64, n: u32) {
        let j = match (back, n) {
            (_, 0) => 4,
            (false, 1) => 1,
            (false, _) => 0,
            (true, 1) => 3,
            (true, _) => 2,
        };
        t.tot[j] += w;
        t.sq[j] += w * w;
        let r = (p.x * p.x + p.y * p.y).sqrt();
        if j < 4 && r < self.r_max {
            let i = ((r * self.inv_dr) as usize).min(self.bins - 1);
            let v = match j {
                0 => &mut t.refl_m,
                1 => &mut t.refl_s,
                2 => &mut t.tr_m,
                _ => &mut t.tr_s,
            };
            v[i] += w;
        }
    }

    fn scatter(&self, d: DVec3, rng: &mut Rng) -> DVec3 {
        let u1 = rng.uniform();
        let phi = 2.0 * PI * rng.uniform();
        let cos_t = if self.g.abs() < 1e-4 {
            1.0 - 2.0 * u1
        } else {
            let g = self.g;
            let q = (1.0 - g * g) / (1.0 - g + 2.0 * g * u1);
            ((1.0 + g * g - q * q) / (2.0 * g)).clamp(-1.0, 1.0)
        };
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let (sp, cp) = phi.sin_cos();
        if self.g.abs() < 1e-4 {
            // Isotropic: independent of the incoming direction.
            return DVec3::new(sin_t * cp, sin_t * sp, cos_t);
        }
        let (a, b) = d.any_orthonormal_pair();
        (a * (sin_t * cp) + b * (sin_t * sp) + d * cos_t).normalize()
    }
}

fn splitmix(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn mix(seed: u64, channel: u64, chunk: u64) -> u64 {
    let mut s = seed;
    let a = splitmix(&mut s);
    let mut s = a ^ channel.wrapping_mul(0xD1B5_4A32_D192_ED03);
    let b = splitmix(&mut s);
    let mut s = b ^ chunk.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7);
    splitmix(&mut s)
}

/// xoshiro256++ (Blackman & Vigna), seeded through SplitMix64. Kept in-crate so that the
/// reference's numbers never change with a dependency's version.
pub struct Rng([u64; 4]);

impl Rng {
    pub fn new(seed: u64) -> Self {
        let mut s = seed;
        Rng([splitmix(&mut s), splitmix(&mut s), splitmix(&mut s), splitmix(&mut s)])
    }

    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.0;
        let result = (s[0].wrapping_add(s[3])).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

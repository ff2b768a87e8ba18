//! Analytic diffusion profiles R(r) (mm^-2, multiple scattering only, per unit power entering
//! the medium, for a beam at normal incidence) and their total diffuse reflectance R_d.

use std::f64::consts::PI;
use std::fmt;
use std::str::FromStr;

use glam::Vec3;

use super::fresnel;
use super::material::{Channel, Material};
use super::presets::Gaussian;

/// The analytic models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Model {
    /// Classical dipole, Jensen, Marschner, Levoy and Hanrahan 2001.
    Dipole,
    /// The better dipole, d'Eon 2012 (Grosjean diffusion coefficient, Fresnel-moment boundary,
    /// fluence + flux exitance).
    BetterDipole,
    /// Christensen–Burley normalized diffusion 2015 (searchlight scaling).
    Burley,
}

impl Model {
    pub const ALL: [Model; 3] = [Model::Dipole, Model::BetterDipole, Model::Burley];

    pub fn name(self) -> &'static str {
        match self {
            Model::Dipole => "dipole",
            Model::BetterDipole => "better-dipole",
            Model::Burley => "burley",
        }
    }

    /// R(r) per channel, mm^-2.
    pub fn profile(self, m: &Material, r_mm: f32) -> Vec3 {
        per_channel(|c| self.profile_channel(&m.channel(c), r_mm as f64))
    }

    /// Total diffuse reflectance R_d = integral of 2 pi r R(r) dr, per channel.
    pub fn total(self, m: &Material) -> Vec3 {
        per_channel(|c| self.total_channel(&m.channel(c)))
    }

    pub fn profile_channel(self, ch: &Channel, r: f64) -> f64 {
        match self {
            Model::Dipole => dipole_channel(ch, r),
            Model::BetterDipole => better_dipole_channel(ch, r),
            Model::Burley => burley_channel(ch, r),
        }
    }

    pub fn total_channel(self, ch: &Channel) -> f64 {
        match self {
            Model::Dipole => dipole_total_channel(ch),
            Model::BetterDipole => better_dipole_total_channel(ch),
            // Normalised: integrates to its albedo A.
            Model::Burley => burley_params(ch).0,
        }
    }
}

impl fmt::Display for Model {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Model {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "dipole" => Ok(Model::Dipole),
            "better-dipole" | "better_dipole" | "betterdipole" => Ok(Model::BetterDipole),
            "burley" => Ok(Model::Burley),
            _ => Err(format!("unknown model {s:?} (expected dipole, better-dipole or burley)")),
        }
    }
}

pub(crate) fn per_channel(f: impl Fn(usize) -> f64) -> Vec3 {
    Vec3::new(f(0) as f32, f(1) as f32, f(2) as f32)
}

// ---------------------------------------------------------------- classical dipole

/// Classical dipole R(r), Jensen et al. 2001, with the Egan-Hilgeman fit of F_dr.
pub fn dipole(m: &Material, r_mm: f32) -> Vec3 {
    Model::Dipole.profile(m, r_mm)
}

/// Classical dipole total diffuse reflectance.
pub fn dipole_total(m: &Material) -> Vec3 {
    Model::Dipole.total(m)
}

struct DipoleParams {
    alpha: f64,
    sigma_tr: f64,
    z_r: f64,
    z_v: f64,
}

fn dipole_params(ch: &Channel) -> DipoleParams {
    let st = ch.sigma_t_prime();
    let f_dr = fresnel::f_dr(ch.eta);
    let a = (1.0 + f_dr) / (1.0 - f_dr);
    let z_r = 1.0 / st;
    DipoleParams {
        alpha: ch.albedo_prime(),
        sigma_tr: (3.0 * ch.sigma_a * st).sqrt(),
        z_r,
        z_v: z_r * (1.0 + 4.0 * a / 3.0),
    }
}

/// `z (1 + s d) e^(-s d) / d^3` with `d = sqrt(r^2 + z^2)`: the flux of a point source at
/// height `z` through the plane, times 4 pi.
fn flux_term(z: f64, s: f64, r: f64) -> f64 {
    let d = (r * r + z * z).sqrt();
    z * (1.0 + s * d) * (-s * d).exp() / (d * d * d)
}

/// Integral over the plane of `flux_term / (4 pi)`: `sign(z) e^(-s |z|) / 2`.
fn flux_term_total(z: f64, s: f64) -> f64 {
    0.5 * z.signum() * (-s * z.abs()).exp()
}

pub fn dipole_channel(ch: &Channel, r: f64) -> f64 {
    let p = dipole_params(ch);
    p.alpha / (4.0 * PI) * (flux_term(p.z_r, p.sigma_tr, r) + flux_term(p.z_v, p.sigma_tr, r))
}

pub fn dipole_total_channel(ch: &Channel) -> f64 {
    let p = dipole_params(ch);
    p.alpha * (flux_term_total(p.z_r, p.sigma_tr) + flux_term_total(p.z_v, p.sigma_tr))
}

// ---------------------------------------------------------------- better dipole

/// Better dipole R(r), d'Eon 2012.
pub fn better_dipole(m: &Material, r_mm: f32) -> Vec3 {
    Model::BetterDipole.profile(m, r_mm)
}

/// Better dipole total diffuse reflectance.
pub fn better_dipole_total(m: &Material) -> Vec3 {
    Model::BetterDipole.total(m)
}

struct BetterParams {
    alpha: f64,
    d: f64,
    sigma_tr: f64,
    z_r: f64,
    /// Virtual source height (negative: above the surface), `-z_r - 2 z_b`.
    z_v: f64,
    c_phi: f64,
    c_e: f64,
}

fn better_params(ch: &Channel) -> BetterParams {
    let st = ch.sigma_t_prime();
    let d = (2.0 * ch.sigma_a + ch.sigma_s_prime) / (3.0 * st * st);
    let c1 = fresnel::moment1(ch.eta);
    let c2 = fresnel::moment2(ch.eta);
    let a = (1.0 + 3.0 * c2) / (1.0 - 2.0 * c1);
    let z_b = 2.0 * a * d;
    let z_r = 1.0 / st;
    BetterParams {
        alpha: ch.albedo_prime(),
        d,
        sigma_tr: (ch.sigma_a / d).sqrt(),
        z_r,
        z_v: -z_r - 2.0 * z_b,
        c_phi: 0.25 * (1.0 - 2.0 * c1),
        c_e: 0.5 * (1.0 - 3.0 * c2),
    }
}

pub fn better_dipole_channel(ch: &Channel, r: f64) -> f64 {
    let p = better_params(ch);
    let s = p.sigma_tr;
    let dr = (r * r + p.z_r * p.z_r).sqrt();
    let dv = (r * r + p.z_v * p.z_v).sqrt();
    // Fluence at the surface (times 4 pi D) and flux through it (times 4 pi).
    let phi = (-s * dr).exp() / dr - (-s * dv).exp() / dv;
    let flux = flux_term(p.z_r, s, r) - flux_term(p.z_v, s, r);
    p.alpha / (4.0 * PI) * (p.c_phi / p.d * phi + p.c_e * flux)
}

pub fn better_dipole_total_channel(ch: &Channel) -> f64 {
    let p = better_params(ch);
    let s = p.sigma_tr;
    // integral of 2 pi r e^(-s d)/d / (4 pi) dr = e^(-s z) / (2 s)
    let phi = ((-s * p.z_r).exp() - (-s * p.z_v.abs()).exp()) / (2.0 * s);
    let flux = flux_term_total(p.z_r, s) - flux_term_total(p.z_v, s);
    p.alpha * (p.c_phi / p.d * phi + p.c_e * flux)
}

// ---------------------------------------------------------------- Christensen–Burley

/// Christensen–Burley normalized diffusion R(r).
///
/// Scaling from albedo: the surface albedo `A` is taken as the better dipole's total diffuse
/// reflectance of the material (so Burley reproduces that energy and differs only in shape),
/// the length is the mean free path `l = 1 / sigma_t'`, and the searchlight fit
/// `s = 1.85 - A + 7 |A - 0.8|^3` gives `d = l / s`.
///
/// Known limitation (see `docs/physics/model-vs-mc.md`): at high albedo this `d` is far
/// narrower than the diffusion tail `e^(-sigma_tr r)` (relative L2 error of r R(r) against
/// Monte Carlo 55-80 % for the Jensen materials, against 16-25 % for the better dipole).
pub fn burley(m: &Material, r_mm: f32) -> Vec3 {
    Model::Burley.profile(m, r_mm)
}

/// `(A, d)` for one channel, see [`burley`].
pub fn burley_params(ch: &Channel) -> (f64, f64) {
    let a = better_dipole_total_channel(ch);
    let s = burley_scale_searchlight(a);
    (a, 1.0 / ch.sigma_t_prime() / s)
}

/// Searchlight scaling factor `s(A) = 1.85 - A + 7 |A - 0.8|^3` (for the mean free path).
pub fn burley_scale_searchlight(a: f64) -> f64 {
    1.85 - a + 7.0 * (a - 0.8).abs().powi(3)
}

/// Diffuse-surface-transmission scaling factor `s(A) = 1.9 - A + 3.5 (A - 0.8)^2`.
pub fn burley_scale_diffuse(a: f64) -> f64 {
    1.9 - a + 3.5 * (a - 0.8) * (a - 0.8)
}

/// Normalized diffusion with explicit albedo `a` and shape length `d` (mm).
pub fn burley_raw(a: f64, d: f64, r: f64) -> f64 {
    let r = r.max(1e-6 * d);
    a * ((-r / d).exp() + (-r / (3.0 * d)).exp()) / (8.0 * PI * d * r)
}

/// Normalized diffusion CDF `P(r) = 1 - e^(-r/d)/4 - 3 e^(-r/(3d))/4` (fraction of A within r).
pub fn burley_cdf(d: f64, r: f64) -> f64 {
    1.0 - 0.25 * (-r / d).exp() - 0.75 * (-r / (3.0 * d)).exp()
}

pub fn burley_channel(ch: &Channel, r: f64) -> f64 {
    let (a, d) = burley_params(ch);
    burley_raw(a, d, r)
}

// ---------------------------------------------------------------- generic profiles

/// Anything that gives R(r) per channel in mm^-2: an analytic model of a material, a sum of
/// Gaussians or a tabulated (e.g. Monte Carlo) profile. Fitting targets are `Profile`s.
pub trait Profile: Sync {
    /// R(r) per channel, mm^-2.
    fn eval(&self, r_mm: f32) -> Vec3;
    /// A radius (mm) beyond which the profile carries a negligible share of its energy in every
    /// channel; the fitter uses it as its default range.
    fn extent(&self) -> f32;
    /// Human-readable description.
    fn describe(&self) -> String;
    /// The total reflectance `integral 2 pi r R(r) dr` over all radii per channel, where it is
    /// known exactly (a model's closed form, a Monte Carlo's tally); the fitter's Gaussians then
    /// sum to it.
    fn total(&self) -> Option<Vec3> {
        None
    }
}

/// An analytic model evaluated for one material.
#[derive(Clone, Copy, Debug)]
pub struct AnalyticProfile {
    pub model: Model,
    pub material: Material,
}

impl AnalyticProfile {
    pub fn new(model: Model, material: Material) -> Self {
        AnalyticProfile { model, material }
    }
}

impl Profile for AnalyticProfile {
    fn eval(&self, r_mm: f32) -> Vec3 {
        self.model.profile(&self.material, r_mm)
    }
    fn extent(&self) -> f32 {
        default_extent(&self.material)
    }
    fn describe(&self) -> String {
        format!("{} profile", self.model)
    }
    fn total(&self) -> Option<Vec3> {
        Some(self.model.total(&self.material))
    }
}

/// Default range for a material's profiles: far enough that the slowest-decaying channel's
/// `r R(r)` (~ e^(-sigma_tr r)) has fallen by e^-10, and at least 20 mean free paths.
pub fn default_extent(m: &Material) -> f32 {
    let mut ext: f32 = 0.0;
    for c in 0..3 {
        let ch = m.channel(c);
        let st = ch.sigma_t_prime();
        let d = (2.0 * ch.sigma_a + ch.sigma_s_prime) / (3.0 * st * st);
        let s_tr = (ch.sigma_a / d).sqrt();
        let e = (10.0 / s_tr).min(2000.0 / st).max(20.0 / st);
        ext = ext.max(e as f32);
    }
    ext
}

/// A sum of Gaussians as a profile, `R(r) = sum_i w_i G(v_i, r)`.
#[derive(Clone, Debug)]
pub struct SogProfile(pub Vec<Gaussian>);

/// `G(v, r) = exp(-r^2 / (2 v)) / (2 pi v)` (project convention).
pub fn gaussian(v: f64, r: f64) -> f64 {
    (-r * r / (2.0 * v)).exp() / (2.0 * PI * v)
}

impl Profile for SogProfile {
    fn eval(&self, r_mm: f32) -> Vec3 {
        let r = r_mm as f64;
        let mut out = Vec3::ZERO;
        for g in &self.0 {
            out += g.weight * gaussian(g.variance as f64, r) as f32;
        }
        out
    }
    fn extent(&self) -> f32 {
        self.0.iter().map(|g| 5.0 * g.variance.sqrt()).fold(0.0, f32::max)
    }
    fn describe(&self) -> String {
        format!("sum of {} Gaussians", self.0.len())
    }
}

/// A tabulated profile, linearly interpolated between samples and zero past the last one.
/// Radii must be increasing.
#[derive(Clone, Debug)]
pub struct TableProfile {
    pub r_mm: Vec<f32>,
    pub values: Vec<Vec3>,
    pub label: String,
    /// The exact total reflectance, where the table comes with one (a Monte Carlo's tally of
    /// every exit). Interpolated between ring centres, a table of ring means does not integrate
    /// to it: near the origin, where the profile is steep, the chords lie above it (Lucent's
    /// skin1 table of 200 rings over 37.5 mm integrates to 0.7 / 1.7 / 3.1 % more than its
    /// tally).
    pub total: Option<Vec3>,
}

impl Profile for TableProfile {
    fn eval(&self, r: f32) -> Vec3 {
        let rs = &self.r_mm;
        if rs.is_empty() || r > *rs.last().unwrap() {
            return Vec3::ZERO;
        }
        if r <= rs[0] {
            return self.values[0];
        }
        let j = rs.partition_point(|&x| x <= r).min(rs.len() - 1);
        let (r0, r1) = (rs[j - 1], rs[j]);
        let t = if r1 > r0 { (r - r0) / (r1 - r0) } else { 0.0 };
        self.values[j - 1].lerp(self.values[j], t)
    }
    fn extent(&self) -> f32 {
        self.r_mm.last().copied().unwrap_or(0.0)
    }
    fn describe(&self) -> String {
        self.label.clone()
    }
    fn total(&self) -> Option<Vec3> {
        self.total
    }
}

/// Numerically integrates `2 pi r R(r)` over `[0, r_max]` (per channel), on a grid that is
/// dense near the origin.
pub fn integrate(p: &dyn Profile, r_max: f32, n: usize) -> Vec3 {
    let mut sum = glam::DVec3::ZERO;
    // r = r_max t^2: dr = 2 r_max t dt, midpoint rule in t.
    for j in 0..n {
        let t = (j as f64 + 0.5) / n as f64;
        let r = r_max as f64 * t * t;
        let w = 2.0 * PI * r * 2.0 * r_max as f64 * t / n as f64;
        sum += p.eval(r as f32).as_dvec3() * w;
    }
    sum.as_vec3()
}

//! Thin-slab transport: the multipole of Donner & Jensen 2005 for a slab of thickness `d` mm
//! with the same index-matched-or-not boundary (`eta`) on both faces, lit by a beam at normal
//! incidence on the front face.
//!
//! This is the physical target of the translucency passes: [`transmittance`] is the fraction
//! of the power that entered the front face that leaves through the back face (diffuse part;
//! per unit power entering, exit Fresnel included), and [`transmittance_profile`] its radial
//! distribution on the back face in mm^-2. Like the dipole it is multiple scattering only:
//! the unscattered (ballistic) beam `e^(-sigma_t d)` and single scattering are not in it.
//!
//! Sources (classical diffusion, `D = 1/(3 sigma_t')`, `z_b = 2 A D`, `A` from `F_dr`):
//! `z_r,i = 2 i (d + 2 z_b) + z_r`, `z_v,i = 2 i (d + 2 z_b) - z_r - 2 z_b`, `i = -n..n`.

use std::f64::consts::PI;

use glam::Vec3;

use super::fresnel;
use super::material::{Channel, Material};
use super::models::per_channel;

/// Number of dipole pairs on each side of the central one. The sum converges exponentially
/// (each pair is `2 (d + 2 z_b)` further away); 40 is ample for any d >= 0.
pub const POLES: i32 = 40;

struct Multipole {
    alpha: f64,
    sigma_tr: f64,
    z_r: f64,
    z_b: f64,
    d: f64,
}

fn params(ch: &Channel, d: f64) -> Multipole {
    let st = ch.sigma_t_prime();
    let f_dr = fresnel::f_dr(ch.eta);
    let a = (1.0 + f_dr) / (1.0 - f_dr);
    let diff = 1.0 / (3.0 * st);
    Multipole {
        alpha: ch.albedo_prime(),
        sigma_tr: (3.0 * ch.sigma_a * st).sqrt(),
        z_r: 1.0 / st,
        z_b: 2.0 * a * diff,
        d,
    }
}

impl Multipole {
    fn sources(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        (-POLES..=POLES).map(move |i| {
            let shift = 2.0 * i as f64 * (self.d + 2.0 * self.z_b);
            (shift + self.z_r, shift - self.z_r - 2.0 * self.z_b)
        })
    }
}

fn flux(z: f64, s: f64, r: f64) -> f64 {
    let dist = (r * r + z * z).sqrt();
    if dist == 0.0 {
        return 0.0;
    }
    z * (1.0 + s * dist) * (-s * dist).exp() / (dist * dist * dist)
}

fn flux_total(z: f64, s: f64) -> f64 {
    0.5 * z.signum() * (-s * z.abs()).exp()
}

fn t_channel(ch: &Channel, d: f64, r: Option<f64>) -> f64 {
    let p = params(ch, d);
    let s = p.sigma_tr;
    let mut sum = 0.0;
    for (zr, zv) in p.sources() {
        sum += match r {
            Some(r) => flux(d - zr, s, r) - flux(d - zv, s, r),
            None => flux_total(d - zr, s) - flux_total(d - zv, s),
        };
    }
    let scale = if r.is_some() { p.alpha / (4.0 * PI) } else { p.alpha };
    (scale * sum).max(0.0)
}

fn r_channel(ch: &Channel, d: f64, r: Option<f64>) -> f64 {
    let p = params(ch, d);
    let s = p.sigma_tr;
    let mut sum = 0.0;
    for (zr, zv) in p.sources() {
        sum += match r {
            Some(r) => flux(zr, s, r) - flux(zv, s, r),
            None => flux_total(zr, s) - flux_total(zv, s),
        };
    }
    let scale = if r.is_some() { p.alpha / (4.0 * PI) } else { p.alpha };
    (scale * sum).max(0.0)
}

/// Total diffuse transmittance T(d) through a slab of thickness `d_mm`, per channel.
pub fn transmittance(m: &Material, d_mm: f32) -> Vec3 {
    per_channel(|c| t_channel(&m.channel(c), d_mm as f64, None))
}

/// Radial transmitted exitance on the back face, mm^-2, at distance `r_mm` from the beam axis.
pub fn transmittance_profile(m: &Material, d_mm: f32, r_mm: f32) -> Vec3 {
    per_channel(|c| t_channel(&m.channel(c), d_mm as f64, Some(r_mm as f64)))
}

/// Total diffuse reflectance of the slab (front face), per channel.
pub fn reflectance(m: &Material, d_mm: f32) -> Vec3 {
    per_channel(|c| r_channel(&m.channel(c), d_mm as f64, None))
}

/// Radial reflected exitance on the front face, mm^-2.
pub fn reflectance_profile(m: &Material, d_mm: f32, r_mm: f32) -> Vec3 {
    per_channel(|c| r_channel(&m.channel(c), d_mm as f64, Some(r_mm as f64)))
}

/// Unscattered (ballistic) transmission `e^(-sigma_t' d)` times the exit Fresnel transmission
/// at normal incidence, per unit power entering (reduced coefficients, isotropic phase).
pub fn ballistic(m: &Material, d_mm: f32) -> Vec3 {
    per_channel(|c| {
        let ch = m.channel(c);
        (-ch.sigma_t_prime() * d_mm as f64).exp() * (1.0 - fresnel::f0(ch.eta))
    })
}

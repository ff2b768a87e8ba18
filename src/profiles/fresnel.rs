//! Fresnel helpers for a smooth dielectric boundary.
//!
//! `eta` is always the index of the medium relative to the outside. "Internal" quantities are
//! for light inside the medium travelling out (index `eta` to index 1).

/// Unpolarised Fresnel reflectance for light arriving at cosine `cos_i` (> 0) in a medium of
/// index `n_i`, towards a medium of index `n_t`. Returns 1 for total internal reflection.
pub fn dielectric(cos_i: f64, n_i: f64, n_t: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin_t = n_i / n_t * (1.0 - cos_i * cos_i).max(0.0).sqrt();
    if sin_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin_t * sin_t).sqrt();
    let rs = (n_i * cos_i - n_t * cos_t) / (n_i * cos_i + n_t * cos_t);
    let rp = (n_t * cos_i - n_i * cos_t) / (n_t * cos_i + n_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The spread that `rough_entry_cosine` adds to a beam's cosine, in units of GGX alpha.
pub const ROUGH_ENTRY_SPREAD: f64 = 1.4;

/// The roughness above which `rough_entry_cosine` takes this one's: its fit overshoots beyond.
pub const ROUGH_ENTRY_MAX_ALPHA: f64 = 0.2;

/// The cosine at which a smooth boundary lets in what a rough one (GGX, `alpha`) lets in of a
/// beam arriving at cosine `cos_i`: sqrt(cos_i^2 + (1.4 min(alpha, 0.2))^2). A grazing beam sees
/// the microfacets that face it, so more of it enters than the smooth Fresnel says: for alpha
/// 0.05 and eta 1.4, 1 - F averaged over the visible normals is 1.19x the smooth value at cos
/// 0.1 and 1.03x at 0.2. For cos >= 0.1 this fit of that average is within 4 % for alpha <= 0.1,
/// 7 % at 0.2 and 10 % at 0.5 (tests below), where the smooth value is 16 % low at alpha 0.05 and
/// cos 0.1, 18 % at alpha 0.2 and cos 0.2, and 50 % at alpha 0.5 and cos 0.1. Shared with
/// `glsl/common/sss.glsl` (`sss_entry`).
pub fn rough_entry_cosine(cos_i: f64, alpha: f64) -> f64 {
    (cos_i * cos_i + (ROUGH_ENTRY_SPREAD * alpha.min(ROUGH_ENTRY_MAX_ALPHA)).powi(2)).sqrt().min(1.0)
}

/// Internal reflectance: light inside the medium (index `eta`) hitting the surface at `cos_i`.
pub fn internal(cos_i: f64, eta: f64) -> f64 {
    dielectric(cos_i, eta, 1.0)
}

/// Normal-incidence reflectance `((eta - 1) / (eta + 1))^2` (the same from either side).
pub fn f0(eta: f64) -> f64 {
    let r = (eta - 1.0) / (eta + 1.0);
    r * r
}

/// Egan & Hilgeman's fit of the diffuse (hemispherical, cosine-weighted) internal Fresnel
/// reflectance, as used by Jensen et al. 2001.
pub fn f_dr(eta: f64) -> f64 {
    if eta >= 1.0 {
        -1.4399 / (eta * eta) + 0.7099 / eta + 0.6681 + 0.0636 * eta
    } else {
        -0.4399 + 0.7099 / eta - 0.3319 / (eta * eta) + 0.0636 / (eta * eta * eta)
    }
}

/// Fresnel moment `C_i(eta) = integral_0^1 F_internal(mu, eta) mu^i dmu`, integrated
/// numerically from the exact Fresnel equations (composite Simpson, split at the critical
/// angle where the integrand has a kink; accurate to ~1e-9). `2 C_1` is the diffuse internal
/// reflectance that `f_dr` approximates.
pub fn moment(i: i32, eta: f64) -> f64 {
    // Profiles evaluate this for every radius: remember the last few (i, eta) per thread.
    thread_local! {
        static CACHE: std::cell::RefCell<Vec<(i32, u64, f64)>> = const { std::cell::RefCell::new(Vec::new()) };
    }
    let key = eta.to_bits();
    if let Some(v) = CACHE.with(|c| c.borrow().iter().find(|e| e.0 == i && e.1 == key).map(|e| e.2)) {
        return v;
    }
    let v = moment_uncached(i, eta);
    CACHE.with(|c| {
        let mut c = c.borrow_mut();
        if c.len() >= 16 {
            c.remove(0);
        }
        c.push((i, key, v));
    });
    v
}

fn moment_uncached(i: i32, eta: f64) -> f64 {
    let f = |mu: f64| internal(mu, eta) * mu.powi(i);
    let mu_c = if eta > 1.0 { (1.0 - 1.0 / (eta * eta)).sqrt() } else { 0.0 };
    // Below mu_c the reflectance is exactly 1.
    let below = if i == -1 { f64::INFINITY } else { mu_c.powi(i + 1) / (i + 1) as f64 };
    below + simpson(f, mu_c, 1.0, 4096)
}

/// Diffuse (cosine-weighted hemispherical) reflectance of the boundary for light from outside:
/// `2 int_0^1 F_external(mu, eta) mu dmu`, numerically from the exact Fresnel equations. The
/// shaders normalise the Fresnel-shaped exit distribution with it (glsl/common/sss.glsl).
pub fn external_diffuse(eta: f64) -> f64 {
    2.0 * simpson(|mu| dielectric(mu, 1.0, eta) * mu, 0.0, 1.0, 4096)
}

/// First Fresnel moment `C_1`.
pub fn moment1(eta: f64) -> f64 {
    moment(1, eta)
}

/// Second Fresnel moment `C_2`.
pub fn moment2(eta: f64) -> f64 {
    moment(2, eta)
}

pub fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for j in 1..n {
        let w = if j % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(a + j as f64 * h);
    }
    s * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// 1 - F(i.m) averaged over GGX's visible normals for a beam at cosine `mu` (Heitz 2018's
    /// sampling of the visible normals maps the unit square onto them, so a midpoint grid over
    /// the square integrates the average deterministically).
    fn rough_transmission(mu: f64, alpha: f64, eta: f64) -> f64 {
        let wi = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
        let vh = DVec3::new(alpha * wi.x, alpha * wi.y, wi.z).normalize();
        let t1 = DVec3::Y; // perpendicular to vh, which lies in the x-z plane
        let t2 = vh.cross(t1);
        let n = 400;
        let mut sum = 0.0;
        for a in 0..n {
            for b in 0..n {
                let (u1, u2) = ((a as f64 + 0.5) / n as f64, (b as f64 + 0.5) / n as f64);
                let (r, phi) = (u1.sqrt(), 2.0 * std::f64::consts::PI * u2);
                let p1 = r * phi.cos();
                let s = 0.5 * (1.0 + vh.z);
                let p2 = (1.0 - s) * (1.0 - p1 * p1).sqrt() + s * r * phi.sin();
                let p3 = (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt();
                let h = p1 * t1 + p2 * t2 + p3 * vh;
                let m = DVec3::new(alpha * h.x, alpha * h.y, h.z.max(1e-9)).normalize();
                sum += 1.0 - dielectric(wi.dot(m), 1.0, eta);
            }
        }
        sum / (n * n) as f64
    }

    /// The fit of `rough_entry_cosine` against the visible-normal average, with the bounds its
    /// doc states; and the smooth Fresnel, which it replaces, is far off at grazing incidence.
    #[test]
    fn rough_entry_follows_the_visible_normals() {
        let eta = 1.4;
        for (alpha, bound) in [(0.01, 0.04), (0.05, 0.04), (0.1, 0.04), (0.2, 0.07), (0.5, 0.1)] {
            for mu in [0.1, 0.15, 0.2, 0.3, 0.5, 0.8, 1.0] {
                let truth = rough_transmission(mu, alpha, eta);
                let fit = 1.0 - dielectric(rough_entry_cosine(mu, alpha), 1.0, eta);
                assert!(
                    (fit / truth - 1.0).abs() < bound,
                    "alpha {alpha}, cos {mu}: fit {fit:.4}, visible normals {truth:.4}"
                );
            }
        }
        let smooth = 1.0 - dielectric(0.1, 1.0, eta);
        let truth = rough_transmission(0.1, 0.05, eta);
        assert!(smooth / truth < 0.86, "alpha 0.05, cos 0.1: smooth {smooth:.4}, visible normals {truth:.4}");
    }

    /// `sss_entry` in the shaders takes the same constants.
    #[test]
    fn the_shaders_rough_entry_has_these_constants() {
        let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl/common/sss.glsl")).unwrap();
        let constant = |name: &str| -> f64 {
            let line = src.lines().find(|l| l.starts_with(&format!("const float {name} ="))).expect(name);
            line.split('=').nth(1).unwrap().trim().trim_end_matches(';').parse().unwrap()
        };
        assert_eq!(constant("ROUGH_ENTRY_SPREAD"), ROUGH_ENTRY_SPREAD);
        assert_eq!(constant("ROUGH_ENTRY_MAX_ALPHA"), ROUGH_ENTRY_MAX_ALPHA);
    }
}

//! Total diffuse reflectance of a semi-infinite slab in the classical dipole model
//! (Jensen et al. 2001), see shared/design/ALGORITHMS.md section 1.

/// Diffuse Fresnel reflectance `F_dr(eta)` (Jensen 2001's polynomial fit), with `eta` the relative
/// index of refraction (inside / outside).
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    if eta >= 1.0 {
        -1.4399 / (eta * eta) + 0.7099 / eta + 0.6681 + 0.0636 * eta
    } else {
        -0.4399 + 0.7099 / eta - 0.3319 / (eta * eta) + 0.0636 / (eta * eta * eta)
    }
}

/// Total diffuse reflectance `R_d` of the classical dipole (Jensen 2001, eq. 16 integrated):
/// `R_d = (alpha'/2) (1 + exp(-(4/3) A sqrt(3 (1 - alpha')))) exp(-sqrt(3 (1 - alpha')))`,
/// `A = (1 + F_dr) / (1 - F_dr)`. `alpha_prime = sigma_s' / (sigma_s' + sigma_a)` in [0, 1].
pub fn total_diffuse_reflectance_jensen(alpha_prime: f32, eta: f32) -> f32 {
    let alpha_prime = alpha_prime.clamp(0.0, 1.0);
    let f_dr = fresnel_diffuse_reflectance(eta);
    let a = (1.0 + f_dr) / (1.0 - f_dr);
    let s = (3.0 * (1.0 - alpha_prime)).sqrt();
    0.5 * alpha_prime * (1.0 + (-(4.0 / 3.0) * a * s).exp()) * (-s).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fdr_at_1_3() {
        // -1.4399/1.69 + 0.7099/1.3 + 0.6681 + 0.0636*1.3 = 0.444845
        assert!((fresnel_diffuse_reflectance(1.3) - 0.444845).abs() < 1e-5);
    }

    #[test]
    fn rd_hand_checked() {
        // alpha' = 0.5, eta = 1.3: A = 2.602598, s = sqrt(1.5) = 1.224745,
        // R_d = 0.25 * (1 + e^(-4.250033)) * e^(-1.224745) = 0.0745060 (checked by hand / Python).
        let rd = total_diffuse_reflectance_jensen(0.5, 1.3);
        assert!((rd - 0.074506).abs() < 1e-5, "{rd}");
        // No absorption: everything comes back.
        assert!((total_diffuse_reflectance_jensen(1.0, 1.4) - 1.0).abs() < 1e-6);
        // Monotone in alpha'.
        assert!(total_diffuse_reflectance_jensen(0.9, 1.4) > total_diffuse_reflectance_jensen(0.8, 1.4));
    }
}

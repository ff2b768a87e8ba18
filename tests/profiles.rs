//! Physics tests: analytic models against the Monte Carlo reference, the reference against
//! closed-form results, and the sum-of-Gaussians fitter. Every tolerance is justified where
//! it is stated. Photon counts are modest so the suite stays fast in debug builds.

use glam::Vec3;
use lucent::profiles::compare::compare;
use lucent::profiles::mc::{simulate, McConfig, McResult};
use lucent::profiles::models::{integrate, AnalyticProfile, Model, Profile, SogProfile};
use lucent::profiles::presets::{self, Gaussian};
use lucent::profiles::sog::{self, FitFile, GaussianSpec};
use lucent::profiles::{fresnel, slab, Material, MaterialError};

fn mat(name: &str) -> Material {
    Material::jensen(name, 1.3).unwrap()
}

// ------------------------------------------------------------------ Fresnel and materials

#[test]
fn fresnel_helpers() {
    // F(0) closed form, and the exact Fresnel equations agree with it at normal incidence.
    assert!((fresnel::f0(1.5) - 0.04).abs() < 1e-12);
    assert!((fresnel::dielectric(1.0, 1.0, 1.5) - 0.04).abs() < 1e-12);
    // Total internal reflection beyond the critical angle (eta 1.3: mu_c = 0.6390).
    assert_eq!(fresnel::internal(0.6, 1.3), 1.0);
    assert!(fresnel::internal(0.7, 1.3) < 1.0);
    // 2 C1 is the diffuse internal reflectance that Egan & Hilgeman's F_dr fit approximates;
    // the fit is quoted to about 1 % so allow 0.01 absolute.
    for eta in [1.2, 1.3, 1.4, 1.5] {
        let exact = 2.0 * fresnel::moment1(eta);
        assert!((exact - fresnel::f_dr(eta)).abs() < 0.01, "eta {eta}: 2C1 {exact} vs F_dr {}", fresnel::f_dr(eta));
    }
    // Matched boundary: no reflection at all.
    assert!(fresnel::moment1(1.0).abs() < 1e-12 && fresnel::moment2(1.0).abs() < 1e-12);
}

#[test]
fn material_validation() {
    let ok = Material::new(Vec3::splat(0.1), Vec3::ONE, 1.3);
    assert!(ok.is_ok());
    assert!(matches!(
        Material::new(Vec3::new(-0.1, 0.1, 0.1), Vec3::ONE, 1.3),
        Err(MaterialError::NegativeCoefficient { .. })
    ));
    assert!(matches!(Material::new(Vec3::splat(0.1), Vec3::ONE, 0.0), Err(MaterialError::InvalidEta(_))));
    assert!(matches!(Material::new(Vec3::ZERO, Vec3::ZERO, 1.3), Err(MaterialError::ZeroExtinction)));
    assert!(matches!(Material::jensen("jelly", 1.3), Err(MaterialError::UnknownMaterial { .. })));
}

#[test]
fn closed_form_totals_match_integrated_profiles() {
    // The closed-form R_d of each model must equal the numerical integral of its R(r): this
    // pins prefactors (4 pi, the albedo, C_phi / D) independently of Monte Carlo noise. The
    // quadrature (20000 points, r = r_max t^2) is accurate to ~1e-4; allow 0.5 %.
    for name in ["marble", "skin1", "ketchup"] {
        let m = mat(name);
        for model in Model::ALL {
            let p = AnalyticProfile::new(model, m);
            let num = integrate(&p, 400.0, 20000);
            let closed = model.total(&m);
            let rel = (num / closed - Vec3::ONE).abs().max_element();
            assert!(rel < 5e-3, "{name} {model}: integral {num} vs closed form {closed}");
        }
        // Slab reflectance tends to the dipole's for a thick slab (< 0.1 % difference by 1 m).
        let thick = slab::reflectance(&m, 1000.0);
        assert!((thick / Model::Dipole.total(&m) - Vec3::ONE).abs().max_element() < 1e-3);
    }
}

// ------------------------------------------------------------------ Monte Carlo vs exact

/// Chandrasekhar's H-function for isotropic scattering with albedo `w`, from the integral
/// equation `1/H(mu) = sqrt(1 - w) + (w/2) int_0^1 mu' H(mu') / (mu + mu') dmu'`, solved by
/// fixed-point iteration on a 400-point midpoint grid (the integrand is smooth).
fn h_function(w: f64, mu: f64) -> f64 {
    let n = 400;
    let nodes: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) / n as f64).collect();
    let mut h = vec![1.0; n];
    let eval = |h: &[f64], m: f64| {
        let s: f64 = nodes.iter().zip(h).map(|(x, hx)| x * hx / (m + x)).sum::<f64>() / n as f64;
        1.0 / ((1.0 - w).sqrt() + 0.5 * w * s)
    };
    for _ in 0..5000 {
        // Damped (averaged) update: the plain iteration oscillates in scale when w = 1.
        let next: Vec<f64> = nodes.iter().zip(&h).map(|(&m, &old)| 0.5 * (old + eval(&h, m))).collect();
        let delta = next.iter().zip(&h).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        h = next;
        if delta < 1e-12 {
            break;
        }
    }
    eval(&h, mu)
}

#[test]
fn h_function_matches_chandrasekhar_table() {
    // Chandrasekhar (Radiative Transfer, 1950): conservative isotropic scattering,
    // H(1) = 2.9078. The midpoint grid is good to ~1e-3 here.
    assert!((h_function(1.0, 1.0) - 2.9078).abs() < 3e-3, "H(1) = {}", h_function(1.0, 1.0));
}

#[test]
fn monte_carlo_matches_exact_half_space_albedo() {
    // Matched boundary (eta = 1), isotropic scattering, normal incidence: the exact total
    // reflectance of a semi-infinite medium is A(1) = 1 - H(1) sqrt(1 - w) (Chandrasekhar),
    // and its single-scattering part is (w/2)(1 - ln 2). Three albedos at once, one per channel.
    let w = [0.99f64, 0.8, 0.3];
    let m = Material::new(Vec3::new(0.01, 0.2, 0.7), Vec3::new(0.99, 0.8, 0.3), 1.0).unwrap();
    let mc = simulate(&m, &McConfig { photons: 60_000, r_max: 10.0, bins: 10, seed: 7, ..Default::default() }).unwrap();
    #[allow(clippy::needless_range_loop)]
    for c in 0..3 {
        let exact = 1.0 - h_function(w[c], 1.0) * (1.0 - w[c]).sqrt();
        let total = (mc.total_multiple[c] + mc.total_single[c]) as f64;
        // 60k photons: the standard error of a reflectance ~0.8 is ~0.0017; allow ~3.5 sigma
        // plus 1e-3 for the H-function quadrature.
        assert!((total - exact).abs() < 0.007, "w {}: MC {total} vs exact {exact}", w[c]);
        let single = 0.5 * w[c] * (1.0 - std::f64::consts::LN_2);
        // Single scattering is a ~0.15 fraction with ~0.0015 standard error.
        assert!(
            (mc.total_single[c] as f64 - single).abs() < 0.005,
            "w {}: single {} vs {single}",
            w[c],
            mc.total_single[c]
        );
    }
    // For reference, w = 0.99 gives A(1) = 0.7527 (not the 0.78 sometimes quoted from memory).
    let a099 = 1.0 - h_function(0.99, 1.0) * 0.1;
    assert!((a099 - 0.7527).abs() < 2e-3, "{a099}");
}

#[test]
fn monte_carlo_single_scattering_with_fresnel_boundary() {
    // With a Fresnel boundary a once-scattered photon leaves only if it is transmitted on its
    // first hit (a reflected one heads down and must scatter again), so exactly
    // single = (w/2) int_0^1 mu / (1 + mu) (1 - F_internal(mu)) dmu.
    let m = mat("marble");
    let mc = simulate(&m, &McConfig { photons: 40_000, r_max: 10.0, bins: 10, seed: 3, ..Default::default() }).unwrap();
    for c in 0..3 {
        let w = m.albedo_prime()[c] as f64;
        let n = 20000;
        let integral: f64 = (0..n)
            .map(|j| {
                let mu = (j as f64 + 0.5) / n as f64;
                mu / (1.0 + mu) * (1.0 - fresnel::internal(mu, 1.3))
            })
            .sum::<f64>()
            / n as f64;
        let exact = 0.5 * w * integral;
        // ~0.076 with a standard error of ~0.0013 at 40k photons: allow 4 sigma.
        assert!((mc.total_single[c] as f64 - exact).abs() < 0.005, "single {} vs {exact}", mc.total_single[c]);
    }
}

#[test]
fn monte_carlo_is_deterministic_across_thread_counts() {
    let m = mat("skin1");
    let cfg = McConfig { photons: 20_000, r_max: 5.0, bins: 20, seed: 42, ..Default::default() };
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| simulate(&m, &cfg).unwrap());
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| simulate(&m, &cfg).unwrap());
    assert_eq!(one.multiple, two.multiple);
    assert_eq!(one.total_single, two.total_single);
    let other = simulate(&m, &McConfig { seed: 43, ..cfg }).unwrap();
    assert_ne!(one.multiple, other.multiple);
}

// ------------------------------------------------------------------ models vs Monte Carlo

/// Materials where diffusion theory applies; their channels with alpha' >= 0.8 are tested.
/// Lower albedos (skin1 B, ketchup, chicken1 G/B) are far outside diffusion's range (errors of
/// 60 % to 7000 %) and are only reported in the error table.
const DIFFUSIVE: &[&str] = &["marble", "skin1", "skin2", "apple"];

fn reference(m: &Material) -> McResult {
    // 40k photons per channel, 0.1 mm rings to 25 mm: R_d standard error ~0.002 (< 0.5 %),
    // and ring noise adds a few % to the shape error below.
    simulate(m, &McConfig { photons: 40_000, r_max: 25.0, bins: 250, seed: 11, ..Default::default() }).unwrap()
}

/// Tolerances per model and albedo band: (R_d relative error interval, r R(r) shape bound).
///
/// Against the multiple-scattering tally every diffusion model overestimates R_d: the
/// dipole's source at one mean free path carries the energy of the first scattering too, so
/// for alpha' -> 1 the models sit ~8-10 % above MC multiple scattering (and within ~1-3 % of
/// MC multiple + single); the excess grows as the albedo drops. Burley takes the better
/// dipole's R_d as its albedo, so its R_d error is the better dipole's.
///
/// Observed (40k photons here; 100k in the error table agree to < 1 %):
/// * alpha' >= 0.95 (marble, skin1 R, skin2 R/G, apple): R_d dipole +8..+19 %, better
///   +9..+15 %; shape dipole 23-40 %, better 16-25 %, Burley 54-79 % (the searchlight fit with
///   l = 1/sigma_t' is much narrower than the diffusion tail at high albedo).
/// * 0.8 <= alpha' < 0.95 (skin1 G 0.84, skin2 B 0.93): R_d dipole +27..+51 %, better
///   +18..+29 %; shape dipole 48-74 %, better 30-40 %, Burley 98-99 %. The better dipole's
///   Grosjean diffusion coefficient is what keeps it closer here.
///
/// The bounds add ~5 % margin (more where MC noise is larger). A dropped factor of 2 in a
/// prefactor moves R_d by -50 % or +100 % and fails; see also the mutation notes in the report.
fn tolerances(model: Model, albedo: f32) -> ((f32, f32), f32) {
    let high = albedo >= 0.95;
    match (model, high) {
        (Model::Dipole, true) => ((0.0, 0.25), 0.45),
        (Model::BetterDipole, true) => ((0.03, 0.20), 0.30),
        (Model::Burley, true) => ((0.03, 0.20), 0.90),
        (Model::Dipole, false) => ((0.20, 0.58), 0.80),
        (Model::BetterDipole, false) => ((0.12, 0.34), 0.45),
        (Model::Burley, false) => ((0.12, 0.34), 1.05),
    }
}

#[test]
fn analytic_models_match_monte_carlo_on_jensen_materials() {
    let mut failures = Vec::new();
    for name in DIFFUSIVE {
        let m = mat(name);
        let mc = reference(&m);
        for model in Model::ALL {
            let cmp = compare(&AnalyticProfile::new(model, m), model.total(&m), &mc);
            for c in 0..3 {
                let albedo = m.albedo_prime()[c];
                if albedo < 0.8 {
                    continue;
                }
                let ((lo, hi), shape_tol) = tolerances(model, albedo);
                let e = cmp.total_rel_error[c];
                let s = cmp.shape_error[c];
                if !(lo..=hi).contains(&e) || s > shape_tol {
                    failures.push(format!(
                        "{name} {model} ch{c}: R_d err {e:+.3} (allowed {lo}..{hi}), shape {s:.3} (allowed {shape_tol})"
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn multipole_slab_transmittance_matches_monte_carlo() {
    // Diffuse transmittance through slabs a few mean free paths thick or more, where diffusion
    // holds (thinner slabs are dominated by ballistic and single-scattered light). Observed:
    // multipole / MC multiple-scattering transmittance - 1 = +4..+5 % (marble 2 and 10 mm),
    // -2..+12 % (skin2 3 mm, R and G). Allow 20 %: a factor of 2 anywhere fails.
    for (name, d, channels) in [("marble", 2.0f32, 3), ("marble", 10.0, 3), ("skin2", 3.0, 2)] {
        let m = mat(name);
        let cfg =
            McConfig { photons: 30_000, r_max: 20.0, bins: 20, seed: 5, slab_thickness: Some(d), ..Default::default() };
        let mc = simulate(&m, &cfg).unwrap();
        let t = slab::transmittance(&m, d);
        for c in 0..channels {
            let rel = t[c] / mc.total_transmitted_multiple[c] - 1.0;
            assert!(
                rel.abs() < 0.20,
                "{name} d={d} ch{c}: multipole {} vs MC {}",
                t[c],
                mc.total_transmitted_multiple[c]
            );
        }
        // The radial transmitted profile integrates to the total (quadrature good to ~1e-4).
        let total = integrate(&SlabT(m, d), 200.0, 20000);
        assert!((total / t - Vec3::ONE).abs().max_element() < 5e-3, "{total} vs {t}");
    }
}

struct SlabT(Material, f32);
impl Profile for SlabT {
    fn eval(&self, r: f32) -> Vec3 {
        slab::transmittance_profile(&self.0, self.1, r)
    }
    fn extent(&self) -> f32 {
        200.0
    }
    fn describe(&self) -> String {
        "slab T".into()
    }
}

// ------------------------------------------------------------------ fitter

#[test]
fn fitter_reproduces_a_synthetic_sum_of_gaussians() {
    let truth = vec![
        Gaussian { variance: 0.05, weight: Vec3::new(0.10, 0.30, 0.50) },
        Gaussian { variance: 0.40, weight: Vec3::new(0.20, 0.25, 0.10) },
        Gaussian { variance: 3.00, weight: Vec3::new(0.40, 0.05, 0.00) },
    ];
    let fit = sog::fit(&SogProfile(truth.clone()), 3).unwrap();
    // Exact recovery up to the optimiser's convergence: variances and weights to 1e-3
    // relative / absolute and an error that is numerically zero (< 1e-4).
    assert!(fit.rms_error < 1e-4, "rms {}", fit.rms_error);
    for (a, b) in fit.gaussians.iter().zip(&truth) {
        assert!((a.variance / b.variance - 1.0).abs() < 1e-3, "{a:?} vs {b:?}");
        assert!((a.weight - b.weight).abs().max_element() < 1e-3, "{a:?} vs {b:?}");
    }
}

#[test]
fn fitter_fits_better_dipole_of_marble_and_skin1() {
    for name in ["marble", "skin1"] {
        let m = mat(name);
        let target = AnalyticProfile::new(Model::BetterDipole, m);
        let fit = sog::fit(&target, 6).unwrap();
        // Six Gaussians fit these profiles to ~0.3-0.6 % relative RMS of r R(r) (observed
        // 0.0031 skin1, 0.0058 marble); require 1.5 %.
        assert!(fit.rms_error < 0.015, "{name}: rms {}", fit.rms_error);
        // And R_d is the model's (the weights are scaled to its closed form: f32 sums, 1e-4).
        let rd = sog::total(&fit.gaussians) / Model::BetterDipole.total(&m);
        assert!((rd - Vec3::ONE).abs().max_element() < 1e-4, "{name}: R_d ratio {rd}");
        // Character of the published skin set (d'Eon et al. 2007): variances spread over
        // decades, neighbours roughly x4 apart (observed x3..x5.2; allowed 2..8), the red
        // channel reaching the widest Gaussian and blue living in the narrow ones.
        let v: Vec<f32> = fit.gaussians.iter().map(|g| g.variance).collect();
        for w in v.windows(2) {
            let ratio = w[1] / w[0];
            assert!((2.0..8.0).contains(&ratio), "{name}: variances {v:?}");
        }
        if name == "skin1" {
            let last = fit.gaussians.last().unwrap().weight;
            assert!(last.x > 0.0 && last.x > 5.0 * last.z, "{name}: widest {last:?}");
            let first = fit.gaussians[0].weight;
            assert!(first.z > first.x, "{name}: narrowest {first:?}");
        }
        // Fewer Gaussians never fit better.
        let fit3 = sog::fit(&target, 3).unwrap();
        assert!(fit3.rms_error >= fit.rms_error);
    }
}

#[test]
fn fitter_accepts_a_monte_carlo_table_and_rejects_bad_k() {
    let m = mat("skin2");
    let mc = simulate(&m, &McConfig { photons: 20_000, r_max: 15.0, bins: 60, seed: 2, ..Default::default() }).unwrap();
    let fit = sog::fit(&mc.multiple_table(), 4).unwrap();
    // MC noise (a few % per ring at this count) bounds how well anything can fit; 10 % is ample.
    assert!(fit.rms_error < 0.10, "rms {}", fit.rms_error);
    assert!(sog::fit(&mc.multiple_table(), 0).is_err());
    assert!(sog::fit(&mc.multiple_table(), 9).is_err());
}

#[test]
fn monte_carlo_fits_carry_the_tallied_reflectance() {
    // The Gaussians' weights sum to the diffuse reflectance every technique gives the material,
    // so a fit must carry the Monte Carlo's tally of the light that leaves, single scattering
    // included (`mc-total`, the comparison scenes' fit). Its table of ring means, interpolated
    // between the ring centres, integrates to more than that tally (the chords lie above the
    // steep profile near the origin): without the energy constraint the fit followed the table
    // and gave skin1 (eta 1.4) 0.5 / 2.1 / 3.8 % and marble (eta 1.5) 1.5 / 2.1 / 2.4 % too
    // much light, as the techniques showed against the path tracer (marble front-lit 4-6 % too
    // bright). The constraint is exact up to f32 sums of six weights (1e-6 relative): 1e-4.
    for (name, eta) in [("skin1", 1.4), ("marble", 1.5)] {
        let m = Material::jensen(name, eta).unwrap();
        let r_max = lucent::profiles::models::default_extent(&m);
        let mc = simulate(&m, &McConfig { photons: 20_000, r_max, bins: 200, seed: 3, ..Default::default() }).unwrap();
        let table = mc.total_table();
        let fit = sog::fit(&table, 6).unwrap();
        let tally = mc.total_multiple + mc.total_single;
        let ratio = sog::total(&fit.gaussians) / tally;
        assert!((ratio - Vec3::ONE).abs().max_element() < 1e-4, "{name}: fit / tally {ratio}");
        // The interpolated table does hold more than the tally (what the constraint corrects):
        // at least 0.5 % in every channel here.
        let table_total = integrate(&table, r_max, 20_000) / tally;
        assert!(table_total.min_element() > 1.005, "{name}: table / tally {table_total}");
        // And the shape still fits: MC noise at this count bounds it (a few % per ring); 10 %.
        assert!(fit.rms_error < 0.10, "{name}: rms {}", fit.rms_error);
    }
}

#[test]
fn fit_files_presets_and_load_time_cache() {
    // Preset.
    let skin = sog::resolve(&GaussianSpec::Named("skin-deon-2007".into()), &mat("skin1")).unwrap();
    assert_eq!(skin, presets::skin_deon_2007());
    // Each column of the published set sums to ~1 (colour comes from the albedo texture).
    assert!((sog::total(&skin) - Vec3::ONE).abs().max_element() < 0.01);

    // Round trip through the file format that scene files accept.
    let dir = std::env::temp_dir().join(format!("lucent-test-{}", std::process::id()));
    let path = dir.join("fit.toml");
    FitFile::from_gaussians(&skin).save(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("[[gaussian]]") && text.contains("variance = 0.0064"), "{text}");
    let back = sog::resolve_in(&GaussianSpec::Named("fit.toml".into()), &mat("skin1"), &dir, &dir).unwrap();
    assert_eq!(back, skin);

    // Scene-file syntax for the spec forms.
    #[derive(serde::Deserialize)]
    struct S {
        a: GaussianSpec,
        b: GaussianSpec,
    }
    let s: S = toml::from_str("a = \"skin-deon-2007\"\nb = { fit = \"better-dipole\", count = 3 }").unwrap();
    assert_eq!(s.a, GaussianSpec::Named("skin-deon-2007".into()));
    assert_eq!(s.b, GaussianSpec::Fit { fit: "better-dipole".into(), count: 3 });

    // Load-time fit, cached: the second call reads the file the first wrote.
    let cache = dir.join("cache");
    let m = mat("marble");
    let first = sog::resolve_in(&s.b, &m, &dir, &cache).unwrap();
    assert_eq!(std::fs::read_dir(&cache).unwrap().count(), 1);
    let second = sog::resolve_in(&s.b, &m, &dir, &cache).unwrap();
    assert_eq!(first, second);
    // Errors are clear, not panics.
    assert!(sog::resolve_in(&GaussianSpec::Named("nope".into()), &m, &dir, &cache).is_err());
    assert!(sog::resolve_in(&GaussianSpec::Fit { fit: "magic".into(), count: 3 }, &m, &dir, &cache).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn henyey_greenstein_walk_obeys_the_similarity_relation() {
    // With sigma_s = sigma_s' / (1 - g), a forward-scattering medium has nearly the same total
    // R_d as the isotropic reduced medium once light is diffuse (the similarity relation
    // behind reduced coefficients). Skin2 red (alpha' 0.988), g = 0.8. Single scattering is
    // not similar (forward scattering rarely turns back in one event; that energy comes out
    // after more events instead), so compare single + multiple. MC noise at 20k photons is
    // ~0.3 %; the residual similarity error is a few %; allow 5 %.
    let m = mat("skin2");
    let base = McConfig { photons: 20_000, r_max: 10.0, bins: 10, seed: 9, ..Default::default() };
    let iso = simulate(&m, &base).unwrap();
    let hg = simulate(&m, &McConfig { g: 0.8, ..base.clone() }).unwrap();
    let back = simulate(&m, &McConfig { g: -0.8, ..base }).unwrap();
    let total = |r: &McResult| r.total_multiple.x + r.total_single.x;
    let rel = total(&hg) / total(&iso) - 1.0;
    assert!(rel.abs() < 0.05, "HG g=0.8 total {} vs isotropic {}", total(&hg), total(&iso));
    // Backward scattering sends more light straight back: clearly more single scattering.
    assert!(back.total_single.x > 1.3 * hg.total_single.x);
}

// ------------------------------------------------------------------ oblique incidence

/// The entry gain at oblique incidence (`profiles::oblique`, used by every technique's entry
/// term) against a fresh Monte Carlo at 75 degrees, on skin1 (its channels fall between the
/// table's albedo columns) and marble (eta 1.5, albedo near 1). Tolerance: three standard
/// errors of the two simulated totals' ratio (from the walk's own error estimates, ~1 % for
/// skin's blue at 100 000 photons) plus 1 % for the linear model and the table's interpolation
/// (0.6 % worst over 0-85 degrees against the tabulating runs). Without the gain (k = 0) skin
/// misses by 7-13 %.
#[test]
fn oblique_incidence_gain_matches_monte_carlo() {
    use lucent::profiles::oblique;
    for name in ["skin1", "marble"] {
        let m = mat(name);
        let cfg = McConfig { photons: 100_000, r_max: 1.0, bins: 1, seed: 5, ..Default::default() };
        let cos_i = 75f32.to_radians().cos();
        let normal = simulate(&m, &cfg).unwrap();
        let oblique_run = simulate(&m, &McConfig { incidence_cos: cos_i, seed: 6, ..cfg }).unwrap();
        let total = |r: &McResult| r.total_multiple + r.total_single;
        let err = |r: &McResult| {
            let s = r.stderr_multiple + r.stderr_single;
            s / total(r)
        };
        let got = total(&oblique_run) / total(&normal);
        let want = oblique::factor(oblique::slopes(&m), m.eta, cos_i);
        let rel = (err(&normal) * err(&normal) + err(&oblique_run) * err(&oblique_run)).powf(0.5);
        for c in 0..3 {
            let tol = 3.0 * rel[c] + 0.01;
            assert!(
                (got[c] / want[c] - 1.0).abs() < tol,
                "{name} channel {c}: Monte Carlo gain {:.4}, model {:.4} (tolerance {tol:.4})",
                got[c],
                want[c]
            );
        }
    }
}

//! The boundary terms every technique uses, against Lucent's Monte Carlo at oblique incidence:
//! the total reflectance's growth `1 + k (1 - cos_t)` (`profiles::oblique::factor`) and the
//! separable exit factor (`profiles::oblique::exit_factor`, the shaders' `sss_exit`), for skin1
//! (eta 1.4, smooth boundary) at 0, 60, 75 and 85 degrees of incidence. The exit is compared as
//! the radiance relative to a Lambertian exit of the same exitance, averaged over each of the
//! Monte Carlo's bins of cos^2 of the exit angle. `cargo run --release --example exit_check`;
//! the README's path-tracer section quotes it.
use glam::Vec3;
use lucent::profiles::mc::{simulate, McConfig, EXIT_BINS};
use lucent::profiles::{oblique, Material};

fn main() -> anyhow::Result<()> {
    let eta = 1.4;
    let m = Material::jensen("skin1", eta)?;
    let k = oblique::slopes(&m);
    let run = |cos_i: f32, seed: u64| {
        let cfg = McConfig { photons: 400_000, r_max: 1.0, bins: 1, seed, incidence_cos: cos_i, ..Default::default() };
        simulate(&m, &cfg)
    };
    let r0 = {
        let r = run(1.0, 3)?;
        r.total_multiple + r.total_single
    };
    println!("skin1, eta {eta}, 400000 photons per channel; k = {k:.3?}");
    for deg in [0.0f32, 60.0, 75.0, 85.0] {
        let cos_i = deg.to_radians().cos();
        let r = run(cos_i, 5)?;
        let total = r.total_multiple + r.total_single;
        let model = r0 * oblique::factor(k, eta, cos_i);
        println!("incidence {deg:>2} deg: total reflectance, Monte Carlo / model {:.3?}", total / model);
        for j in 0..EXIT_BINS {
            // The model's mean over the bin (uniform in cos^2, as a Lambertian exit's flux is).
            let n = 64;
            let mean: Vec3 = (0..n)
                .map(|q| {
                    let c2 = (j as f32 + (q as f32 + 0.5) / n as f32) / EXIT_BINS as f32;
                    oblique::exit_factor(k, eta, 1.0, c2.sqrt())
                })
                .sum::<Vec3>()
                / n as f32;
            let mc = Vec3::new(r.exit_distribution[0][j], r.exit_distribution[1][j], r.exit_distribution[2][j]);
            let (lo, hi) = ((j as f32 / EXIT_BINS as f32).sqrt(), ((j + 1) as f32 / EXIT_BINS as f32).sqrt());
            println!("  exit cosine {lo:.2}-{hi:.2}: Monte Carlo / model {:.3?}", mc / mean);
        }
    }
    Ok(())
}

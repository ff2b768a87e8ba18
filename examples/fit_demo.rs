use lucent::profiles::models::{AnalyticProfile, Model};
use lucent::profiles::{sog, Material};
fn main() -> anyhow::Result<()> {
    for name in ["skin1", "marble"] {
        let m = Material::jensen(name, 1.3)?;
        for k in [1, 2, 3, 4, 6, 8] {
            let t = std::time::Instant::now();
            let f = sog::fit(&AnalyticProfile::new(Model::BetterDipole, m), k)?;
            println!("{name} k={k} rms={:.4} ch={:?} evals={} r_max={} {:?}", f.rms_error, f.channel_error, f.evaluations, f.r_max, t.elapsed());
            if k >= 6 { for g in &f.gaussians { println!("   v={:.4} w={:?}", g.variance, g.weight); } }
        }
    }
    Ok(())
}

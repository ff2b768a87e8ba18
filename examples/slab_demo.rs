use lucent::profiles::mc::{simulate, McConfig};
use lucent::profiles::{slab, Material, Model};
fn main() -> anyhow::Result<()> {
    for (name, d) in [("skin2", 1.0f32), ("skin2", 3.0), ("marble", 2.0), ("marble", 10.0), ("skin1", 2.0)] {
        let m = Material::jensen(name, 1.3)?;
        let mc = simulate(&m, &McConfig { photons: 50_000, r_max: 20.0, bins: 100, slab_thickness: Some(d), ..Default::default() })?;
        println!("{name} d={d}: T multipole {:?}  MC Tm {:?} Ts {:?} ball {:?} | R multipole {:?} MC Rm {:?} | dipole {:?}",
            slab::transmittance(&m, d), mc.total_transmitted_multiple, mc.total_transmitted_single, mc.ballistic,
            slab::reflectance(&m, d), mc.total_multiple, Model::Dipole.total(&m));
    }
    Ok(())
}

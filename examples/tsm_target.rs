use lucent::profiles::{translucency, Material};
fn main() {
    let m = Material::jensen("marble", 1.5).unwrap();
    let v = [0.034, 0.127, 0.475, 1.72, 6.9, 35.9];
    let t = translucency::fit_weights(&m, &v, glam::Vec3::ONE);
    println!("{t:?}");
    for i in 0..20 {
        let d = 0.57 + i as f32 * 0.5;
        let g = translucency::evaluate(&t, &v, d);
        let w = translucency::target(&m, d);
        println!("{d:5.2} {:?} {:?} {:.3}", g, w, ((g - w) / w).abs().max_element());
    }
}

fn main() {
    let m = bodyfit::model::read_model(std::path::Path::new("fixtures/models/broad.npz")).unwrap();
    let p = m.posed(&[], &m.zero_pose());
    let v: f64 = m.faces.iter().map(|f| p[f[0] as usize].dot(&p[f[1] as usize].cross(&p[f[2] as usize])) / 6.0).sum();
    println!("signed volume {:.0} mm^3 ({:.1} litres)", v, v / 1e6);
}

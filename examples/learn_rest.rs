use bodyfit::population::dataset::Generator;
use bodyfit::population::sampler::{sample, Population};
fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let out = std::env::args().nth(2).unwrap_or("/tmp/rest.npz".into());
    let g = Generator::load(&bodyfit::makehuman::wheel::default_wheel_path()).unwrap();
    let s = sample(Population::Broad, n, 1, &g.assets, &g.rig).unwrap();
    let data = g.template_bodies(&s, false).unwrap();
    let m = bodyfit::learn::learn(&data, &g.template_rig(), 50, Default::default()).unwrap();
    bodyfit::model::write_model(std::path::Path::new(&out), &m).unwrap();
}

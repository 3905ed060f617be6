fn main() {
    let m = bodyfit::model::read_model(std::path::Path::new(&std::env::args().nth(1).unwrap())).unwrap();
    let mut c = std::collections::BTreeMap::new();
    for r in &m.regions { *c.entry(r.name()).or_insert(0) += 1; }
    println!("{c:?}");
}

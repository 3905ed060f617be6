use bodyfit::fit::evaluate::{error_stats, errors_after_alignment, fit_scan};
use bodyfit::fit::reconstruct::standard_posture;
use std::path::Path;
fn main() {
    let id = std::env::args().nth(1).unwrap_or("F1".into());
    let dir = Path::new("fixtures/kinect").join(&id);
    let model = bodyfit::model::read_model(Path::new(&std::env::var("MODEL").unwrap_or("fixtures/models/broad.npz".into()))).unwrap();
    let scan = bodyfit::io::read_mesh(&dir.join("laser/scan.ply")).unwrap();
    let lms = bodyfit::sensor::lnd::read_landmarks(&dir.join("laser/scan.lnd")).unwrap();
    let truth_rest = bodyfit::io::read_mesh(&dir.join("truth_rest.ply")).unwrap();
    let truth_laser = bodyfit::io::read_mesh(&dir.join("laser/truth.ply")).unwrap();
    let (st, reps) = fit_scan(&model, &scan, &lms, 20).unwrap();
    let posed = bodyfit::fit::reconstruct::posed_frame(&model, &st, 0);
    let e_posed: f64 = posed.iter().zip(&truth_laser.positions).map(|(a, b)| (a - b).norm()).sum::<f64>() / posed.len() as f64;
    let std = standard_posture(&model, &st);
    for (j, a) in st.poses[0].angles.iter().enumerate() {
        if a.abs() > 0.15 { println!("  angle {} {:.2}", model.skeleton.joints[j + 1].name, a); }
    }
    println!("  rot {:?}", st.poses[0].rotation);
    println!("  shape sd {:?}", st.shape.iter().zip(&model.eigenvalues).map(|(s, l)| (s / l.sqrt() * 10.0).round() / 10.0).collect::<Vec<_>>());
    let errs = errors_after_alignment(&std, &truth_rest.positions).unwrap();
    let e = error_stats(&errs);
    let mut by: std::collections::BTreeMap<String, (f64, usize)> = Default::default();
    for (i, x) in errs.iter().enumerate() {
        let j = model.weights.dominant(i);
        let en = by.entry(model.skeleton.joints[j].name.clone()).or_default();
        en.0 += x; en.1 += 1;
    }
    for (n, (s, c)) in &by { println!("  {n:<18} {:6.1} mm ({c})", s / *c as f64); }
    println!("GT fit: posed vs laser truth {e_posed:.1} mm; std vs truth_rest mean {:.1} mm; scale {:.3}; mean pair {:?}", e.mean_mm, st.scale, reps.iter().map(|r| r.mean_pair_mm.clone()).collect::<Vec<_>>());
    // The best the model can do: project the true rest body onto the space.
    let curve = bodyfit::learn::evaluate::reconstruction_curve(&model, &[truth_rest.positions.clone()], 20).unwrap();
    println!("projection of truth_rest onto 20 components: {:.1} mm (0 comps: {:.1})", curve[20], curve[0]);
}

use bodyfit::fit::engine::{fit, FitOptions, FitState, Free, FrameTarget};
use bodyfit::geometry::Vec3;
use std::path::Path;

fn main() {
    let model = bodyfit::model::read_model(Path::new("fixtures/models/broad.npz")).unwrap();
    // Truth: shape 1 sd on the first components, a pose in camera coordinates.
    let mut truth = FitState { shape: (0..20).map(|q| 0.8 * model.eigenvalues[q].sqrt() * if q % 2 == 0 { 1.0 } else { -1.0 }).collect(), scale: 1.0, poses: vec![model.zero_pose()] };
    truth.poses[0].rotation = Vec3::new(1.69, 0.0, 0.0);
    truth.poses[0].translation = Vec3::new(0.0, -100.0, 1600.0);
    let pos = bodyfit::fit::reconstruct::posed_frame(&model, &truth, 0);
    let mut mesh = model.mesh_from(&pos);
    mesh.compute_normals();
    // Data: vertices facing the camera (origin).
    let n = mesh.normals.clone().unwrap();
    let (mut pts, mut nrm) = (Vec::new(), Vec::new());
    for (p, q) in pos.iter().zip(&n) {
        if q.dot(p) < 0.0 {
            pts.push(*p);
            nrm.push(*q);
        }
    }
    println!("{} data points, root at {:?}", pts.len(), model.joints(&truth.shape)[0]);
    let t = FrameTarget::new(pts, nrm, true).unwrap();
    let mut st = FitState { shape: vec![0.0; 20], scale: 1.0, poses: vec![truth.poses[0].clone()] };
    st.poses[0].rotation += Vec3::new(0.1, 0.05, -0.05);
    st.poses[0].translation += Vec3::new(30.0, -40.0, 60.0);
    let err = |s: &FitState| {
        let p = bodyfit::fit::reconstruct::posed_frame(&model, s, 0);
        p.iter().zip(&pos).map(|(a, b)| (a - b).norm()).sum::<f64>() / p.len() as f64
    };
    println!("init {:.2} mm", err(&st));
    let mut s2 = FitState { shape: vec![0.0; 20], scale: 1.0, poses: vec![truth.poses[0].clone()] };
    s2.shape = truth.shape.clone();
    s2.poses[0].translation += Vec3::new(30.0, -40.0, 60.0);
    for it in 0..8 {
        let r = fit(&model, std::slice::from_ref(&t), &mut s2, &FitOptions { iterations: 1, gate_start_mm: 200.0, gate_end_mm: 200.0, ..Default::default() }, Free::Pose).unwrap();
        println!("  it {it}: err {:.2} mm, E {:?}, pairs {:?}, mean {:?}, t {:?}", err(&s2), r.energy, r.pairs, r.mean_pair_mm, s2.poses[0].translation);
    }
    let r = fit(&model, std::slice::from_ref(&t), &mut st, &FitOptions { iterations: 8, gate_start_mm: 300.0, gate_end_mm: 150.0, ..Default::default() }, Free::Rigid).unwrap();
    println!("rigid {:.2} mm rot {:?} pairs {:?} mean {:?}", err(&st), st.poses[0].rotation, r.pairs, r.mean_pair_mm);
    let r = fit(&model, std::slice::from_ref(&t), &mut st, &FitOptions { iterations: 12, gate_start_mm: 150.0, gate_end_mm: 60.0, ..Default::default() }, Free::Pose).unwrap();
    println!("pose {:.2} mm rot {:?} pairs {:?} mean {:?}", err(&st), st.poses[0].rotation, r.pairs, r.mean_pair_mm);
    let r = fit(&model, std::slice::from_ref(&t), &mut st, &FitOptions { iterations: 20, gate_start_mm: 100.0, ..Default::default() }, Free::All).unwrap();
    println!("all {:.2} mm scale {:.3} pairs {:?} mean {:?}", err(&st), st.scale, r.pairs, r.mean_pair_mm);
    println!("shape sd: {:?}", st.shape.iter().zip(&model.eigenvalues).map(|(s, l)| (s / l.sqrt() * 10.0).round() / 10.0).collect::<Vec<_>>());
}

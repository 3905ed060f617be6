use bodyfit::fit::engine::{fit, FitOptions, FitState, Free};
use bodyfit::fit::reconstruct::{initial_pose, posed_frame, target, Side};
use bodyfit::fit::segment::segment_frame;
use bodyfit::sensor::camera::Intrinsics;
use bodyfit::sensor::depth::DepthFrame;
use std::path::Path;

fn main() {
    let id = std::env::args().nth(1).unwrap_or("F1".into());
    let dir = Path::new("fixtures/kinect").join(&id);
    let model = bodyfit::model::read_model(Path::new(&std::env::var("MODEL").unwrap_or("fixtures/models/broad.npz".into()))).unwrap();
    println!("sqrt eig: {:?}", model.eigenvalues.iter().take(6).map(|l| l.sqrt().round()).collect::<Vec<_>>());
    let k = Intrinsics::read(&dir.join("intrinsics.json")).unwrap();
    let f = DepthFrame::read_png(&dir.join("front.png"), 1000.0).unwrap();
    let seg = segment_frame(&dir.join("front.png"), &f, &k).unwrap();
    let truth = bodyfit::io::read_mesh(&dir.join("truth_front.ply")).unwrap();
    println!("kept {} up {:?} floor {:?}", seg.kept, seg.up, seg.floor);
    let t = target(&seg, true).unwrap();
    let init = initial_pose(&model, &seg, Side::Front);
    let err = |st: &FitState| {
        let p = posed_frame(&model, st, 0);
        p.iter().zip(&truth.positions).map(|(a, b)| (a - b).norm()).sum::<f64>() / p.len() as f64
    };
    let mut st = FitState { shape: vec![0.0; 20], scale: 1.0, poses: vec![init] };
    println!("init error vs truth: {:.1} mm", err(&st));
    overlay(&f, &k, &[(&truth.positions, [0, 255, 0]), (&posed_frame(&model, &st, 0), [255, 0, 0])], Path::new("/tmp/ov_init.png"));
    fit(&model, std::slice::from_ref(&t), &mut st, &FitOptions { iterations: 8, gate_start_mm: 300.0, gate_end_mm: 150.0, ..FitOptions::default() }, Free::Rigid).unwrap();
    println!("after rigid: {:.1} mm rot {:?}", err(&st), st.poses[0].rotation);
    let po = FitOptions { iterations: 12, gate_start_mm: 150.0, gate_end_mm: 60.0, ..FitOptions::default() };
    let r = fit(&model, std::slice::from_ref(&t), &mut st, &po, Free::Pose).unwrap();
    println!("after pose: {:.1} mm (pairs {:?}, mean {:?}) rot {:?}", err(&st), r.pairs, r.mean_pair_mm, st.poses[0].rotation);
    let so = FitOptions { iterations: 20, gate_start_mm: 60.0, ..FitOptions::default() };
    let r = fit(&model, std::slice::from_ref(&t), &mut st, &so, Free::All).unwrap();
    overlay(&f, &k, &[(&truth.positions, [0, 255, 0]), (&posed_frame(&model, &st, 0), [255, 0, 0])], Path::new("/tmp/ov_fit.png"));
    println!("after shape: {:.1} mm scale {:.3} (pairs {:?}, mean {:?})", err(&st), st.scale, r.pairs, r.mean_pair_mm);
}

#[allow(dead_code)]
pub fn overlay(f: &DepthFrame, k: &Intrinsics, sets: &[(&[bodyfit::geometry::Vec3], [u8; 3])], out: &Path) {
    let mut rgb = bodyfit::sensor::preview::depth_rgb(f, None, None);
    for (pts, c) in sets {
        for p in pts.iter() {
            if let Some((u, v)) = k.project(p) {
                let (u, v) = (u.round() as i64, v.round() as i64);
                if u >= 0 && v >= 0 && (u as usize) < k.width && (v as usize) < k.height {
                    let i = (v as usize * k.width + u as usize) * 3;
                    rgb[i..i + 3].copy_from_slice(c);
                }
            }
        }
    }
    bodyfit::sensor::preview::write_rgb_png(out, k.width, k.height, rgb).unwrap();
}

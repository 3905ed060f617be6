//! The viewer driven headless by egui_kittest: open a fixture result, toggle a layer, move a
//! model slider (the stature changes as the model predicts), review decisions written to
//! review.json and resumed; the 3D view and the evaluate heat maps render the same pixels.
#![cfg(feature = "viewer")]

use bodyfit::model::SScape;
use bodyfit::render::scene::{OrbitCamera, View};
use bodyfit::view::app::{explorer_body, Tab, Viewer};
use bodyfit::view::content::{self, LayerKind};
use eframe::egui;
use egui::accesskit::{Role, Toggled};
use egui_kittest::kittest::{NodeT, Queryable};
use egui_kittest::Harness;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn bodyfit(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "bodyfit {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn harness(v: Viewer) -> Harness<'static, Viewer> {
    Harness::builder()
        .with_size(egui::vec2(1100.0, 760.0))
        .build_ui_state(|ui, v: &mut Viewer| v.ui(ui), v)
}

/// Reconstruct and evaluate fixture subject F1 into `dir` (fit/, eval/ like `demo`).
fn f1_result(dir: &Path) {
    let fit = dir.join("fit");
    let eval = dir.join("eval");
    let (fit_s, eval_s) = (fit.to_str().unwrap(), eval.to_str().unwrap());
    bodyfit(&[
        "reconstruct",
        "--front",
        "fixtures/kinect/F1/front.png",
        "--back",
        "fixtures/kinect/F1/back.png",
        "--out",
        fit_s,
    ]);
    bodyfit(&[
        "evaluate",
        "--fit",
        fit_s,
        "--scan",
        "fixtures/kinect/F1/laser/scan.ply",
        "--scan-landmarks",
        "fixtures/kinect/F1/laser/scan.lnd",
        "--out",
        eval_s,
    ]);
}

#[test]
fn opens_a_fixture_result_and_toggles_a_layer() {
    let tmp = tempfile::tempdir().unwrap();
    f1_result(tmp.path());
    let c = content::open(tmp.path()).unwrap();
    let names: Vec<&str> = c.layers.iter().map(|l| l.name.as_str()).collect();
    for want in [
        "front points",
        "fit front",
        "back points",
        "fit back",
        "fit errors",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    // The errors layer holds errors.csv, one value per vertex of errors.ply.
    let e = c.layers.iter().find(|l| l.name == "fit errors").unwrap();
    let errs = e.errors.as_ref().unwrap();
    assert_eq!(errs.len(), e.positions.len());
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("eval/report.json")).unwrap())
            .unwrap();
    let mean = errs.iter().flatten().sum::<f64>() / errs.len() as f64;
    assert!((mean - report["mean_mm"].as_f64().unwrap()).abs() < 1e-3);
    // Both depth frames with their segmentation, as reconstruct reported it.
    let fr: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("fit/report.json")).unwrap())
            .unwrap();
    assert_eq!(c.depth.len(), 2);
    assert_eq!(
        c.depth[0].kept as u64,
        fr["points"]["front"]["kept"].as_u64().unwrap()
    );
    // The front points overlay the front fit (same camera frame, within a few cm).
    let pts = &c
        .layers
        .iter()
        .find(|l| l.name == "front points")
        .unwrap()
        .positions;
    let fit = &c
        .layers
        .iter()
        .find(|l| l.name == "fit front")
        .unwrap()
        .positions;
    let centre =
        |p: &[bodyfit::geometry::Vec3]| p.iter().sum::<bodyfit::geometry::Vec3>() / p.len() as f64;
    // (Measured 84 mm: the points are the surface the camera saw, the fit's vertices the
    // whole body, 58 mm deeper and 61 mm apart in height; a frame mix-up is metres.)
    let d = centre(pts) - centre(fit);
    assert!(d.norm() < 120.0, "{d:?}");
    // The measurements panel holds the result's measurements.json, and the measured lines
    // lie on the standard-posture body (each point of a hull touches or spans the section).
    let mj: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("fit/measurements.json")).unwrap())
            .unwrap();
    let want = mj["measurements"].as_object().unwrap();
    assert_eq!(c.measurements.len(), want.len());
    for (name, v) in &c.measurements {
        // shape.ply holds float32 coordinates: agreement to a fraction of a millimetre.
        let d = (v - want[name].as_f64().unwrap()).abs();
        assert!(d < 0.05, "{name}: {d} mm");
    }
    let shape = &c
        .layers
        .iter()
        .find(|l| l.name == "shape")
        .unwrap()
        .positions;
    let lines = &c
        .layers
        .iter()
        .find(|l| l.name == "measured lines")
        .unwrap()
        .positions;
    assert!(lines.len() > 500, "{} line points", lines.len());
    let index = bodyfit::geometry::nearest::PointIndex::new(shape).unwrap();
    let far = lines.iter().filter(|p| index.nearest(p).1 > 40.0).count();
    assert!(
        far * 20 < lines.len(),
        "{far} of {} line points off the body",
        lines.len()
    );

    let mut h = harness(Viewer::new(c, false).unwrap());
    h.run();
    h.get_by_label("Measurements (mm)");
    h.get_by_label("waist girth");
    h.get_by_role_and_label(Role::CheckBox, "measured lines");
    let renders = h.state().stats.renders;
    assert!(renders >= 1, "the 3D view rendered");
    let before = h.state().view_size();
    assert!(before.0 > 100 && before.1 > 100);
    let back = h.get_by_role_and_label(Role::CheckBox, "back points");
    assert_eq!(back.accesskit_node().toggled(), Some(Toggled::False));
    back.click();
    h.run();
    let l = h
        .state()
        .content
        .layers
        .iter()
        .find(|l| l.name == "back points")
        .unwrap();
    assert!(l.visible, "clicking the checkbox shows the layer");
    assert!(h.state().stats.renders > renders, "and re-renders the view");
    assert_eq!(
        h.get_by_role_and_label(Role::CheckBox, "back points")
            .accesskit_node()
            .toggled(),
        Some(Toggled::True)
    );
    // The other tabs.
    h.get_by_label("Depth frames").click();
    h.run();
    assert_eq!(h.state().tab, Tab::Depth);
    h.get_by_label("Error curve").click();
    h.run();
    assert_eq!(h.state().tab, Tab::Curve);
}

#[test]
fn model_slider_changes_the_stature_as_the_model_predicts() {
    let path = root().join("fixtures/models/broad.npz");
    let model = bodyfit::model::file::read_model(&path).unwrap();
    let c = content::open(&path).unwrap();
    let mut h = harness(Viewer::new(c, false).unwrap());
    h.run();
    let mean_stature = h.state().stature_mm().unwrap();
    let (mean_body, s0) = explorer_body(&model, &[0.0], &[]);
    assert!((mean_stature - s0).abs() < 1e-9);
    assert!((SScape::stature(&mean_body) - s0).abs() < 1e-9);

    let slider = h.get_by_role_and_label(Role::Slider, "PC 1");
    slider.set_value_accesskit(2.0);
    h.run();
    let v = h.state();
    assert!((v.explorer.as_ref().unwrap().shape_sd[0] - 2.0).abs() < 1e-9);
    // What the model predicts for +2 standard deviations of the first component.
    let shape = [2.0 * model.eigenvalues[0].sqrt()];
    let predicted = SScape::stature(&model.posed(&shape, &model.zero_pose()));
    let shown = v.stature_mm().unwrap();
    assert!((shown - predicted).abs() < 1e-6, "{shown} vs {predicted}");
    assert!(
        (shown - mean_stature).abs() > 5.0,
        "PC 1 moves the stature: {mean_stature} -> {shown}"
    );
    // The rendered model layer is that body, and the label says so.
    let layer = v.content.layers.iter().find(|l| l.name == "model").unwrap();
    assert!((SScape::stature(&layer.positions) - predicted).abs() < 1e-6);
    h.get_by_label(&format!("stature {predicted:.1} mm"));
}

/// A bootstrap directory with three registrations of fixture scans (the truth meshes stand in
/// for registrations) with different automatic scores.
fn bootstrap_dir(dir: &Path) {
    let pass = dir.join("pass-1");
    let mut items = Vec::new();
    for (name, score) in [("S01", 0.91), ("S02", 0.62), ("S03", 0.85)] {
        let d = pass.join(name);
        std::fs::create_dir_all(&d).unwrap();
        let scans = root().join("fixtures/scans").join(name);
        std::fs::copy(scans.join("truth.ply"), d.join("registered.ply")).unwrap();
        let rep = serde_json::json!({"scan": scans.join("scan.ply")});
        std::fs::write(d.join("report.json"), rep.to_string()).unwrap();
        items.push(
            serde_json::json!({"scan": name, "below_10mm": score, "status": "registered",
            "decision": "accept", "why": "automatic"}),
        );
    }
    let pj = serde_json::json!({"items": items});
    std::fs::write(pass.join("pass.json"), pj.to_string()).unwrap();
}

#[test]
fn review_mode_writes_decisions_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    bootstrap_dir(tmp.path());
    let c = content::open(tmp.path()).unwrap();
    // The scan's points and quality colours are shown with the registration.
    assert!(c.layers.iter().any(|l| l.name == "scan points"));
    let reg = c.layers.iter().find(|l| l.name == "registered").unwrap();
    let q = reg.errors.as_ref().unwrap();
    assert!(q.iter().filter(|e| e.is_some()).count() > q.len() / 2);
    let mut h = harness(Viewer::new(c, true).unwrap());
    h.run();
    // Worst first.
    let order: Vec<String> = h
        .state()
        .review
        .as_ref()
        .unwrap()
        .items
        .iter()
        .map(|i| i.name.clone())
        .collect();
    assert_eq!(order, ["S02", "S03", "S01"]);
    assert_eq!(h.state().review.as_ref().unwrap().item().name, "S02");
    h.key_press(egui::Key::A);
    h.run();
    h.key_press(egui::Key::R);
    h.run();
    let read = || -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(tmp.path().join("review.json")).unwrap()).unwrap()
    };
    let v = read();
    assert_eq!(v["decisions"]["S02"], "accept");
    assert_eq!(v["decisions"]["S03"], "reject");
    assert!(v["decisions"].get("S01").is_none());
    assert_eq!(h.state().review.as_ref().unwrap().item().name, "S01");
    // The view follows the review: the layers are S01's now.
    drop(h);

    // Reopening resumes at the first scan without a decision.
    let v2 = Viewer::new(content::open(tmp.path()).unwrap(), true).unwrap();
    assert_eq!(v2.review.as_ref().unwrap().item().name, "S01");
    assert_eq!(v2.review.as_ref().unwrap().decided(), 2);
    let mut h = harness(v2);
    h.run();
    h.key_press(egui::Key::S);
    h.run();
    assert_eq!(read()["decisions"]["S01"], "skip");
    // Without --review the keys record nothing.
    let mut h = harness(Viewer::new(content::open(tmp.path()).unwrap(), false).unwrap());
    h.run();
    h.key_press(egui::Key::R);
    h.run();
    assert_eq!(read()["decisions"]["S01"], "skip");
}

#[test]
fn the_3d_view_renders_the_heat_map_pixels() {
    // One renderer: the viewer's 3D view from the front preset equals evaluate's heat map.
    let path = root().join("fixtures/models/broad.npz");
    let model = bodyfit::model::file::read_model(&path).unwrap();
    let pos = model.posed(&[], &model.zero_pose());
    let errors: Vec<f64> = pos.iter().map(|p| (p.z / 40.0) % 50.0).collect();
    let heat = bodyfit::render::pictures::heat_map(&model, &pos, &errors, View::Front, "front");
    let mut c = content::open(&path).unwrap();
    c.layers[0].errors = Some(errors.iter().map(|&e| Some(e)).collect());
    let mut v = Viewer::new(c, false).unwrap();
    v.camera = OrbitCamera::fit(View::Front, &pos, 300, 590);
    let t = v.render(300, 590);
    let (mut compared, mut differ) = (0, Vec::new());
    for y in 0..590 {
        for x in 0..300 {
            let i = y * 300 + x;
            if t.depth[i].is_finite() {
                let o = ((y + 40) * heat.width + x + 10) * 3;
                if t.canvas.rgb[i * 3..i * 3 + 3] != heat.rgb[o..o + 3] {
                    differ.push((x, y));
                }
                compared += 1;
            }
        }
    }
    assert!(compared > 20_000, "{compared} body pixels");
    // Where two surfaces touch a pixel's two triangles lie at one depth and either may win:
    // on the ANSUR space's mean, whose ankles touch, 84 of 40,313 pixels (0.2%), all in two
    // rows at the ankles.
    assert!(
        differ.len() * 200 < compared,
        "{} of {compared} pixels differ, e.g. {:?}",
        differ.len(),
        &differ[..differ.len().min(5)]
    );
}

#[test]
fn bad_paths_and_no_display_are_clear_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let e = content::open(&tmp.path().join("nope"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("nope") && e.contains("no such file"), "{e}");
    let e = content::open(tmp.path()).err().unwrap().to_string();
    assert!(e.contains("not a result directory"), "{e}");
    let txt = tmp.path().join("a.txt");
    std::fs::write(&txt, "x").unwrap();
    let e = content::open(&txt).err().unwrap().to_string();
    assert!(e.contains("a.txt") && e.contains("cannot view"), "{e}");
    // A malformed review.json is an error naming it, and is left as it was.
    bootstrap_dir(tmp.path());
    std::fs::write(
        tmp.path().join("review.json"),
        "{\"decisions\": {\"S01\": \"maybe\"}}",
    )
    .unwrap();
    let e = Viewer::new(content::open(tmp.path()).unwrap(), true)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("review.json") && e.contains("maybe"), "{e}");
    // --review on something that is not a bootstrap directory.
    let m = content::open(&root().join("fixtures/models/narrow.npz")).unwrap();
    assert!(matches!(m.layers[0].kind, LayerKind::Mesh(_)));
    assert!(Viewer::new(m, true).is_err());
    // No display: a message that says how to run under Xvfb.
    let out = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .args(["view", "fixtures/models/narrow.npz"])
        .current_dir(root())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no display") && err.contains("xvfb-run"),
        "{err}"
    );
}

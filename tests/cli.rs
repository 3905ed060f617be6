//! The `bodyfit` command line, end to end, as a user runs it.

use std::path::Path;
use std::process::{Command, Output};

fn bodyfit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .args(args)
        .output()
        .expect("run bodyfit")
}

fn ok(args: &[&str]) -> String {
    let o = bodyfit(args);
    assert!(
        o.status.success(),
        "bodyfit {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn fails(args: &[&str]) -> String {
    let o = bodyfit(args);
    assert!(!o.status.success(), "bodyfit {args:?} should fail");
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(
        e.starts_with("bodyfit: error:") || e.contains("error:"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn synth_info_pose_import_export() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("synth.npz");
    ok(&["model", "synth", "--components", "30", "-o", s(&model)]);
    let info = ok(&["model", "info", s(&model)]);
    assert!(info.contains("vertices            6582"), "{info}");
    assert!(info.contains("shape components    30"), "{info}");
    assert!(
        info.contains("bones (skinned)     15") && info.contains("joints              25"),
        "{info}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&ok(&["model", "info", "--json", s(&model)])).unwrap();
    assert_eq!(json["pose_dof"], 30);
    let stature = json["stature_mm"].as_f64().unwrap();
    assert!((1700.0..1850.0).contains(&stature), "{stature}");

    // Posing: raising the arms sideways changes the mesh; a larger scale makes it taller.
    let posed = dir.path().join("posed.ply");
    ok(&[
        "model",
        "pose",
        s(&model),
        "--angle",
        "left_elbow=60",
        "--scale",
        "1.1",
        "-o",
        s(&posed),
    ]);
    let mesh = bodyfit::io::read_mesh(&posed).unwrap();
    assert_eq!(mesh.len(), 6582);
    let h = bodyfit::model::SScape::stature(&mesh.positions);
    assert!((h / stature - 1.1).abs() < 0.02, "{h} vs {stature}");
    let e = fails(&[
        "model",
        "pose",
        s(&model),
        "--angle",
        "left_elbo=60",
        "-o",
        s(&posed),
    ]);
    assert!(
        e.contains("unknown joint \"left_elbo\"") && e.contains("left_elbow"),
        "{e}"
    );
    // Scales and shapes no body has are refused, not written as infinities.
    for (flag, v, says) in [
        ("--scale", "0", "--scale 0"),
        ("--scale", "-1", "--scale -1"),
        ("--shape-sd", "1e300", "--shape-sd 1e300"),
    ] {
        let e = fails(&["model", "pose", s(&model), flag, v, "-o", s(&posed)]);
        assert!(e.contains(says), "{e}");
    }

    // The release layout and back.
    let rel = dir.path().join("release");
    ok(&["export-humanshape", s(&model), "-o", s(&rel)]);
    assert!(rel.join("model.dat").exists() && rel.join("evectors.mat").exists());
    let back = dir.path().join("back.npz");
    let out = ok(&["import-humanshape", s(&rel), "-o", s(&back)]);
    assert!(out.contains("30 components, 25 joints"), "{out}");

    // Meshes convert between formats.
    let obj = dir.path().join("posed.obj");
    ok(&["mesh", "convert", s(&posed), s(&obj)]);
    let info = ok(&["mesh", "info", s(&obj)]);
    assert!(
        info.contains("vertices   6582") && info.contains("faces      13104"),
        "{info}"
    );
}

#[test]
fn bad_input_is_a_clear_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.npz");
    std::fs::write(&junk, b"not a zip").unwrap();
    let e = fails(&["model", "info", s(&junk)]);
    assert!(e.contains("junk.npz"), "{e}");
    let e = fails(&[
        "import-humanshape",
        s(dir.path()),
        "-o",
        s(&dir.path().join("x.npz")),
    ]);
    assert!(e.contains("model.dat"), "{e}");
    let bad = dir.path().join("bad.ply");
    std::fs::write(&bad, b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n").unwrap();
    let e = fails(&["mesh", "info", s(&bad)]);
    assert!(e.contains("bad.ply, line 9"), "{e}");
    assert!(!dir.path().join("x.npz").exists());
}

#[test]
fn population_meshes_learn_into_the_same_space() {
    let dir = tempfile::tempdir().unwrap();
    let template = dir.path().join("template.npz");
    let out = ok(&["template", "-o", s(&template)]);
    assert!(
        out.contains("6500 vertices") && out.contains("closed, manifold"),
        "{out}"
    );
    let pop = dir.path().join("pop");
    let out = ok(&[
        "population",
        "--kind",
        "narrow",
        "--n",
        "12",
        "--seed",
        "4",
        "--out",
        s(&pop),
    ]);
    assert!(out.contains("stature"), "{out}");
    let subjects: serde_json::Value =
        serde_json::from_slice(&std::fs::read(pop.join("subjects.json")).unwrap()).unwrap();
    assert_eq!(subjects.as_array().unwrap().len(), 12);
    let meshes: Vec<String> = (0..12)
        .map(|k| s(&pop.join("meshes").join(format!("n{k:04}.ply"))).to_string())
        .collect();
    let from_files = dir.path().join("files.npz");
    let mut args = vec![
        "learn",
        "--template-model",
        s(&template),
        "--components",
        "8",
        "-o",
        s(&from_files),
    ];
    args.extend(meshes.iter().map(|m| m.as_str()));
    ok(&args);
    let direct = dir.path().join("direct.npz");
    ok(&[
        "learn",
        "--population",
        "narrow",
        "--n",
        "12",
        "--seed",
        "4",
        "--components",
        "8",
        "--posed",
        "-o",
        s(&direct),
    ]);
    let a = bodyfit::model::read_model(&from_files).unwrap();
    let b = bodyfit::model::read_model(&direct).unwrap();
    assert_eq!(a.n_components(), 8);
    for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues) {
        assert!((x - y).abs() <= 1e-3 * y, "{x} vs {y} (PLY stores f32)");
    }
    let e = fails(&[
        "learn",
        "--components",
        "8",
        "-o",
        s(&from_files),
        &meshes[0],
        &meshes[1],
    ]);
    assert!(e.contains("--template-model"), "{e}");
}

#[test]
fn demo_reconstructs_and_evaluates_every_recorded_subject() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = dir.path().join("demo");
    let text = ok(&[
        "demo",
        "--fixtures",
        s(&root.join("fixtures")),
        "--out",
        s(&out),
    ]);
    assert!(text.contains("summary"), "{text}");
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let subjects = report["subjects"].as_array().unwrap();
    assert_eq!(subjects.len(), 6);
    // The measurements' table: the waist's mean absolute error over the six subjects, as
    // report.json's signed errors give it (demo 2026-12-21: 5.9 mm, the baseline 40.9).
    let waist: Vec<f64> = subjects
        .iter()
        .map(|s| {
            s["truth_metrics"]["fit"]["measurements"]["waist_girth_mm"]
                .as_f64()
                .unwrap()
        })
        .collect();
    let mean_abs = waist.iter().map(|x| x.abs()).sum::<f64>() / 6.0;
    let row = text
        .lines()
        .find(|l| l.split_whitespace().next() == Some("waist_girth_mm"))
        .unwrap_or_else(|| panic!("no waist row in\n{text}"));
    let printed: f64 = row.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!(
        (printed - mean_abs).abs() < 0.051,
        "{printed} vs {mean_abs}"
    );
    assert!(mean_abs < 15.0, "waist girth {mean_abs} mm off on average");
    for s in subjects {
        for key in [
            "id",
            "model",
            "components",
            "mean_mm",
            "fraction_below_mm",
            "truth_mean_mm",
            "seconds",
        ] {
            assert!(!s[key].is_null(), "{key} missing in {s}");
        }
        assert!(s["mean_mm"].as_f64().unwrap() < 25.0, "{s}");
        assert!(s["seconds"].as_f64().unwrap() < 10.0);
    }
    // Every output of reconstruct and evaluate is there.
    let one = out.join("broad-20/F1");
    for f in [
        "fit/fit_front.ply",
        "fit/fit_back.ply",
        "fit/shape.ply",
        "fit/params.json",
        "fit/report.json",
    ] {
        assert!(one.join(f).exists(), "{f}");
    }
    for f in [
        "eval/errors.ply",
        "eval/errors.csv",
        "eval/curve.png",
        "eval/heat_front.png",
        "eval/heat_back.png",
        "eval/report.json",
    ] {
        assert!(one.join(f).exists(), "{f}");
    }
    let ev: serde_json::Value =
        serde_json::from_slice(&std::fs::read(one.join("eval/report.json")).unwrap()).unwrap();
    for t in ["5", "10", "15", "20", "30", "50"] {
        let f = ev["fraction_below_mm"][t].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&f));
    }
    assert!(ev["median_mm"].as_f64().unwrap() <= ev["p90_mm"].as_f64().unwrap());
    let rep: serde_json::Value =
        serde_json::from_slice(&std::fs::read(one.join("fit/report.json")).unwrap()).unwrap();
    assert!(rep["points"]["front"]["kept"].as_u64().unwrap() > 5000);
    assert!(rep["timings_s"]["fits"]["joint"].as_f64().unwrap() > 0.0);
    // The frame's measured noise (Kinect v1 at 2.5 m: about 5 mm) and the data σ the fits
    // ran with (the default 10 mm; raised for noisier frames only with a noise reference).
    let noise = rep["surface_noise_mm"]["front"].as_f64().unwrap();
    assert!((3.0..8.0).contains(&noise), "{noise}");
    for f in ["front", "back", "joint"] {
        assert!(rep["data_sigma_mm"][f].as_f64().unwrap() >= 10.0, "{rep}");
    }
    // The fitted mesh overlays its frame: in the camera frame, about 2.5 m away.
    let fit = bodyfit::io::read_mesh(&one.join("fit/fit_front.ply")).unwrap();
    let z = fit.positions.iter().map(|p| p.z).sum::<f64>() / fit.len() as f64;
    assert!((2300.0..2900.0).contains(&z), "{z}");
}

#[test]
fn reconstruct_rejects_mismatched_frames() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    // A Kinect v2-sized frame beside a v1 frame.
    let small = dir.path().join("small.png");
    let mut f = bodyfit::sensor::depth::DepthFrame::new(512, 424);
    f.depth.iter_mut().for_each(|d| *d = 2.5);
    f.write_png(&small, 1000.0).unwrap();
    let e = fails(&[
        "reconstruct",
        "--front",
        s(&root.join("front.png")),
        "--back",
        s(&small),
        "--out",
        s(&dir.path().join("o")),
    ]);
    assert!(e.contains("small.png") || e.contains("512x424"), "{e}");
    let e = fails(&[
        "reconstruct",
        "--front",
        s(&root.join("front.png")),
        "--back",
        s(&root.join("intrinsics.json")),
        "--out",
        s(&dir.path().join("o")),
    ]);
    assert!(e.contains("intrinsics.json"), "{e}");
}

#[test]
fn reconstruct_uses_frame_landmarks_and_rejects_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F2");
    let base = |lf: &Path, lb: &Path, out: &Path| -> Vec<String> {
        [
            "reconstruct",
            "--front",
            s(&root.join("front.png")),
            "--back",
            s(&root.join("back.png")),
            "--landmarks-front",
            s(lf),
            "--landmarks-back",
            s(lb),
            "--out",
            s(out),
        ]
        .iter()
        .map(|x| x.to_string())
        .collect()
    };
    fn args(v: &[String]) -> Vec<&str> {
        v.iter().map(|x| x.as_str()).collect()
    }
    // The recorded landmarks are used, 14 per frame.
    let out = dir.path().join("ok");
    let v = base(
        &root.join("front_landmarks.json"),
        &root.join("back_landmarks.json"),
        &out,
    );
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .args(args(&v))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rep: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(rep["landmarks_used"]["front"], 14);
    assert_eq!(rep["landmarks_used"]["back"], 14);
    // The laser scan's landmarks are in another frame: refused, the file named.
    let laser = root.join("laser/landmarks.json");
    let e = fails(&args(&base(
        &laser,
        &root.join("back_landmarks.json"),
        &dir.path().join("o1"),
    )));
    assert!(
        e.contains("laser/landmarks.json") && e.contains("do not lie on"),
        "{e}"
    );
    // Fewer than 4 known names.
    let few = dir.path().join("few.json");
    std::fs::write(
        &few,
        r#"{"units": "mm", "landmarks": {"Lt. Acromion": [0, 0, 2500], "Nonsense": [1, 2, 3]}}"#,
    )
    .unwrap();
    let e = fails(&args(&base(
        &few,
        &root.join("back_landmarks.json"),
        &dir.path().join("o2"),
    )));
    assert!(e.contains("few.json") && e.contains("at least 4"), "{e}");
    assert!(!dir.path().join("o1").exists() && !dir.path().join("o2").exists());
}

#[test]
fn evaluate_fits_the_laser_scan_with_the_reconstructions_components() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/M1");
    let json = |p: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    let mut means = Vec::new();
    for (fc, want) in [("0", 20), ("50", 50)] {
        let fit = dir.path().join(format!("fit{fc}"));
        let ev = dir.path().join(format!("eval{fc}"));
        ok(&[
            "reconstruct",
            "--front",
            s(&root.join("front.png")),
            "--back",
            s(&root.join("back.png")),
            "--intrinsics",
            s(&root.join("intrinsics.json")),
            "--fit-components",
            fc,
            "--components",
            "20",
            "--out",
            s(&fit),
        ]);
        // --fit-components 0 means: fit with the result's own 20.
        assert_eq!(json(&fit.join("params.json"))["fit_components"], want);
        assert_eq!(
            json(&fit.join("params.json"))["shape"]
                .as_array()
                .unwrap()
                .len(),
            20
        );
        ok(&[
            "evaluate",
            "--fit",
            s(&fit),
            "--scan",
            s(&root.join("laser/scan.ply")),
            "--scan-landmarks",
            s(&root.join("laser/scan.lnd")),
            "--out",
            s(&ev),
        ]);
        let r = json(&ev.join("report.json"));
        assert_eq!(r["ground_truth_fit"]["fit_components"], want, "{r}");
        means.push(r["mean_mm"].as_f64().unwrap());
    }
    // Two different fits, not the same one labelled twice.
    assert!((means[0] - means[1]).abs() > 0.1, "{means:?}");
    // Judged with another model than the fit's (narrow for a broad fit): refused.
    let narrow = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/narrow.npz");
    let e = fails(&[
        "evaluate",
        "--fit",
        s(&dir.path().join("fit0")),
        "--model",
        s(&narrow),
        "--scan",
        s(&root.join("laser/scan.ply")),
        "--out",
        s(&dir.path().join("eval_narrow")),
    ]);
    assert!(
        e.contains("narrow.npz") && e.contains("not the model the fit was made with"),
        "{e}"
    );
}

#[test]
#[cfg(unix)]
fn output_into_a_closed_pipe_ends_quietly() {
    // `bodyfit quality ... | head -1`: the reader is gone before bodyfit writes; it must end
    // like a Unix tool (killed by SIGPIPE), not panic with a backtrace.
    use std::os::unix::process::ExitStatusExt;
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    let scan = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans/S01");
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .args(["quality", "--registered"])
        .arg(scan.join("truth.ply"))
        .arg("--scan")
        .arg(scan.join("scan.ply"))
        .arg("--out")
        .arg(out.path())
        .stdout(writer)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        o.status.signal(),
        Some(libc::SIGPIPE),
        "{:?} {err}",
        o.status
    );
}

#[test]
fn validate_judges_unseen_subjects_against_their_true_bodies() {
    // The first three validation subjects (the same as in the full 30-subject run): an
    // A-pose at 3.13 m, arms down at 2.56 m, hands on hips at 3.02 m, Kinect v1. Measured
    // (2026-12-21, fits in the broad space's 100 components): fit->truth 3.63 / 2.93 / 5.02
    // mm, truth->fit 3.52 / 2.97 / 4.33 mm, p90 at most 11.1 mm, volume -4.1 / +2.2 / +1.2%,
    // the baseline 34.9 / 16.0 / 18.0 mm fit->truth; the floor 0.73-0.78 mm both ways, the
    // posed floor 0.70-0.73 mm, volume +0.12 to +0.25%.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("val");
    let text = ok(&["validate", "--n", "3", "--out", s(&out)]);
    assert!(text.contains("group all (3 subjects"), "{text}");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("validation.json")).unwrap()).unwrap();
    let subjects = r["subjects"].as_array().unwrap();
    assert_eq!(subjects.len(), 3);
    // The measurements' table: each row the overall mean absolute error, mean signed error
    // and the baseline's mean absolute error of validation.json, to the printed 0.1 mm.
    for key in [
        "stature_mm",
        "waist_girth_mm",
        "neck_girth_mm",
        "arm_length_left_mm",
    ] {
        let line = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(key))
            .unwrap_or_else(|| panic!("no {key} row in\n{text}"));
        let cols: Vec<f64> = line
            .split_whitespace()
            .skip(1)
            .take(3)
            .map(|x| x.parse().unwrap())
            .collect();
        let o = &r["overall"];
        for (c, part) in cols.iter().zip(["fit_abs", "fit_mean", "baseline_abs"]) {
            let v = o[part]["measurements"][key].as_f64().unwrap();
            assert!((c - v).abs() < 0.051, "{key} {part}: printed {c}, json {v}");
        }
    }
    for (s, posture) in subjects
        .iter()
        .zip(["a-pose", "arms-down", "hands-on-hips"])
    {
        assert_eq!(s["recording"]["posture"], posture);
        let t = &s["result"]["truth_metrics"];
        let f = |k: &str, w: &str| t["fit"][k][w].as_f64().unwrap();
        let b = |k: &str, w: &str| t["baseline"][k][w].as_f64().unwrap();
        for k in ["fit_to_truth", "truth_to_fit"] {
            assert!(f(k, "mean_mm") < 6.5, "{posture}: {k} {}", f(k, "mean_mm"));
            assert!(
                f(k, "p90_mm") < 14.0,
                "{posture}: {k} p90 {}",
                f(k, "p90_mm")
            );
        }
        // At least twice as close to the true surface as the mean body at the true stature.
        assert!(2.0 * f("fit_to_truth", "mean_mm") < b("fit_to_truth", "mean_mm"));
        let vol = t["fit"]["volume_error_percent"].as_f64().unwrap();
        assert!(vol.abs() < 7.0, "{posture}: volume {vol}%");
        // The floor: the truth projected onto the model is within 0.5% in volume and under
        // a millimetre from the true surface both ways (0.8 mm on the 30 validation subjects).
        assert!(s["oracle"]["volume_error_percent"].as_f64().unwrap().abs() < 0.5);
        for k in ["fit_to_truth", "truth_to_fit"] {
            let d = s["oracle"][k]["mean_mm"].as_f64().unwrap();
            assert!(d > 0.3 && d < 1.5, "{posture}: floor {k} {d} mm");
            // The posed floor: pose and shape fitted to the posed truth (0.7-0.8 mm).
            let p = s["posed_oracle"][k]["mean_mm"].as_f64().unwrap();
            assert!(p > 0.3 && p < 1.5, "{posture}: posed floor {k} {p} mm");
        }
        let pv = s["posed_oracle"]["volume_error_percent"].as_f64().unwrap();
        assert!(pv.abs() < 1.0, "{posture}: posed floor volume {pv}%");
        // reconstruct's measurements.json beside the fit has exactly the documented keys.
        let id = s["recording"]["id"].as_str().unwrap();
        let m: serde_json::Value = serde_json::from_slice(
            &std::fs::read(out.join(id).join("fit/measurements.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(m["units"], "mm");
        let keys: Vec<&String> = m["measurements"].as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 13, "{keys:?}");
        for k in [
            "stature_mm",
            "chest_girth_mm",
            "waist_girth_mm",
            "hip_girth_mm",
            "shoulder_breadth_mm",
        ] {
            assert!(m["measurements"][k].as_f64().unwrap() > 0.0, "{k}");
        }
    }
}

#[test]
fn validate_puts_every_subject_in_one_posture_and_refuses_an_unknown_one() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("val");
    let err = fails(&["validate", "--posture", "t-pose", "--out", s(&out)]);
    assert!(
        err.contains("unknown posture") && err.contains("hands-on-hips"),
        "{err}"
    );
    // The first subject of the default mix (the A-pose at 3.13 m, Kinect v1), with its
    // hands on its hips instead: 6.23 / 6.64 mm against its true body (2026-12-20).
    ok(&[
        "validate",
        "--n",
        "1",
        "--posture",
        "hands-on-hips",
        "--out",
        s(&out),
    ]);
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("validation.json")).unwrap()).unwrap();
    assert_eq!(r["options"]["posture"], "hands-on-hips");
    let rec = &r["subjects"][0]["recording"];
    assert_eq!(rec["posture"], "hands-on-hips");
    assert_eq!(rec["kinect"], "v1");
    assert!(
        (rec["distance_mm"].as_f64().unwrap() - 3130.0).abs() < 1.0,
        "{rec}"
    );
    let f = &r["subjects"][0]["result"]["truth_metrics"]["fit"];
    for k in ["fit_to_truth", "truth_to_fit"] {
        let d = f[k]["mean_mm"].as_f64().unwrap();
        assert!(d < 8.0, "{k} {d} mm");
    }
}

#[test]
fn measure_reads_a_reconstruction_a_mesh_and_a_model() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let json = dir.path().join("m.json");
    let png = dir.path().join("m.png");
    let text = ok(&[
        "measure",
        s(&root.join("kinect/F1/truth_rest.ply")),
        "--json",
        s(&json),
        "--picture",
        s(&png),
    ]);
    assert!(text.contains("waist_girth"), "{text}");
    assert!(png.exists());
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let stature = m["measurements"]["stature_mm"].as_f64().unwrap();
    // 1563.2 mm on template v2 (the crown's vertex; 1564.3 on v1's denser head).
    assert!(
        (stature - 1563.2).abs() < 0.5,
        "F1's true stature {stature}"
    );
    ok(&["measure", s(&root.join("models/broad.npz"))]);
    let err = fails(&["measure", s(&root.join("scans/S01/scan.ply"))]);
    assert!(err.contains("template topology"), "{err}");
}

/// `mesh convert --units m` converts the coordinates (issue 25 item 4), and reading the
/// result back honours its `comment units: m`: `mesh convert` back to mm restores them.
#[test]
fn mesh_convert_converts_units() {
    let tmp = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans/S01/truth.ply");
    let m = tmp.path().join("m.ply");
    let back = tmp.path().join("mm.obj");
    ok(&["mesh", "convert", s(&src), s(&m), "--units", "m"]);
    ok(&["mesh", "convert", s(&m), s(&back)]);
    let a = bodyfit::io::read_mesh(&src).unwrap();
    let b = bodyfit::io::read_mesh(&m).unwrap();
    let c = bodyfit::io::read_mesh(&back).unwrap();
    assert_eq!(bodyfit::io::stated_units(&m).as_deref(), Some("m"));
    assert!((b.positions[10] * 1000.0 - a.positions[10]).norm() < 1e-3);
    assert!((c.positions[10] - a.positions[10]).norm() < 1e-3);
    let e = fails(&["mesh", "convert", s(&src), s(&m), "--units", "inch"]);
    assert!(e.contains("m.ply") && e.contains("inch"), "{e}");
}

/// A segmented point cloud as scanners write it (issue 22): 1% NaN normals and 1% NaN
/// points are repaired, named in report.json's `warnings` and on stderr, and the body comes
/// out as from the clean cloud.
#[test]
fn reconstruct_repairs_messy_point_clouds() {
    use bodyfit::geometry::Vec3;
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let cloud = |name: &str, messy: bool| {
        let mut m = bodyfit::io::read_mesh(&f1.join(format!("truth_{name}.ply"))).unwrap();
        m.compute_normals();
        let normals = m.normals.clone().unwrap();
        let mut t = format!(
            "ply\nformat ascii 1.0\ncomment units: mm\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\nend_header\n",
            m.len()
        );
        for (i, (p, n)) in m.positions.iter().zip(&normals).enumerate() {
            let (p, n) = match (messy, i % 100) {
                (true, 3) => (*p, Vec3::new(f64::NAN, f64::NAN, f64::NAN)),
                (true, 7) => (Vec3::new(f64::NAN, p.y, p.z), *n),
                _ => (*p, *n),
            };
            t += &format!("{} {} {} {} {} {}\n", p.x, p.y, p.z, n.x, n.y, n.z);
        }
        let path = tmp.path().join(format!("{name}_{messy}.ply"));
        std::fs::write(&path, t).unwrap();
        path
    };
    let run = |messy: bool| {
        let out = tmp.path().join(format!("out_{messy}"));
        let o = bodyfit(&[
            "reconstruct",
            "--front",
            s(&cloud("front", messy)),
            "--back",
            s(&cloud("back", messy)),
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let w: Vec<String> = r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect();
        (
            bodyfit::io::read_mesh(&out.join("shape.ply")).unwrap(),
            w,
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (clean, w0, _) = run(false);
    let (messy, w1, err) = run(true);
    assert!(w0.is_empty(), "{w0:?}");
    let n = clean.len();
    assert!(
        w1.iter()
            .any(|w| w.contains("front_true.ply: dropped 65 of 6500 points"))
            && w1
                .iter()
                .any(|w| w.contains("front_true.ply: 65 of 6435 normals")),
        "{w1:?}"
    );
    assert!(
        err.contains("warning: ") && err.contains("back_true.ply"),
        "{err}"
    );
    let d = clean
        .positions
        .iter()
        .zip(&messy.positions)
        .map(|(a, b)| (a - b).norm())
        .sum::<f64>()
        / n as f64;
    assert!(
        d < 2.0,
        "messy clouds moved the body by {d:.2} mm on average"
    );
}

#[test]
fn open3d_recordings_and_frames_without_intrinsics_reconstruct() {
    use bodyfit::sensor::depth::DepthFrame;
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let run = |dir: &Path, name: &str| {
        let out = tmp.path().join(name);
        ok(&[
            "reconstruct",
            "--front",
            s(&dir.join("front.png")),
            "--back",
            s(&dir.join("back.png")),
            "--out",
            s(&out),
        ]);
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        let shape = bodyfit::io::read_mesh(&out.join("shape.ply")).unwrap();
        (shape, r["warnings"].clone())
    };
    let (reference, w) = run(&f1, "reference");
    assert_eq!(w, serde_json::json!([]));
    // An Open3D recorder's layout: `intrinsic.json` with the depth scale of a RealSense
    // L515 (4000 units per metre) beside frames written at that scale.
    let o3d = tmp.path().join("o3d");
    let bare = tmp
        .path()
        .join(<std::ffi::OsStr as std::os::unix::ffi::OsStrExt>::from_bytes(b"bare\xff"));
    for d in [&o3d, &bare] {
        std::fs::create_dir(d).unwrap();
    }
    for side in ["front", "back"] {
        let f = DepthFrame::read(&f1.join(format!("{side}.png")), 1000.0).unwrap();
        f.write_png(&o3d.join(format!("{side}.png")), 4000.0)
            .unwrap();
        std::fs::copy(
            f1.join(format!("{side}.png")),
            bare.join(format!("{side}.png")),
        )
        .unwrap();
    }
    let mut k: serde_json::Value =
        serde_json::from_slice(&std::fs::read(f1.join("intrinsics.json")).unwrap()).unwrap();
    k["depth_scale"] = 4000.0.into();
    std::fs::write(o3d.join("intrinsic.json"), k.to_string()).unwrap();
    let same = |m: &bodyfit::geometry::Mesh| {
        m.positions
            .iter()
            .zip(&reference.positions)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max)
    };
    let (shape, w) = run(&o3d, "o3d");
    assert_eq!(w, serde_json::json!([]));
    assert!(
        same(&shape) < 1e-3,
        "{} mm from the reference",
        same(&shape)
    );
    // No intrinsics file: Kinect v1 by the frame's size (F1's own calibration), said so;
    // in a folder whose name is not UTF-8, which report.json holds in a lossy form.
    let out = tmp.path().join("bare_out");
    let o = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .arg("reconstruct")
        .arg("--front")
        .arg(bare.join("front.png"))
        .arg("--back")
        .arg(bare.join("back.png"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("assumed the Kinect v1"), "{err}");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let w = r["warnings"].to_string();
    assert!(
        w.contains("assumed the Kinect v1") && w.contains("front.png"),
        "{w}"
    );
    assert!(
        r["front"].as_str().unwrap().contains("bare\u{fffd}"),
        "{}",
        r["front"]
    );
    let shape = bodyfit::io::read_mesh(&out.join("shape.ply")).unwrap();
    assert!(
        same(&shape) < 1e-3,
        "{} mm from the reference",
        same(&shape)
    );
}

#[test]
fn normalize_keeps_inputs_of_the_same_name_apart() {
    let tmp = tempfile::tempdir().unwrap();
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/broad.npz");
    let m = bodyfit::model::read_model(&model).unwrap();
    let mut inputs = Vec::new();
    for (d, shape) in [("a", 0.0), ("b", 1.0)] {
        std::fs::create_dir(tmp.path().join(d)).unwrap();
        let p = tmp.path().join(d).join("scan.ply");
        let pos = m.posed(&[shape * m.eigenvalues[0].sqrt()], &m.zero_pose());
        bodyfit::io::write_mesh(&p, &m.mesh_from(&pos), "mm").unwrap();
        inputs.push(p);
    }
    let out = tmp.path().join("out");
    ok(&[
        "normalize",
        s(&inputs[0]),
        s(&inputs[1]),
        "--model",
        s(&model),
        "--out",
        s(&out),
    ]);
    let a = bodyfit::io::read_mesh(&out.join("a_scan.ply")).unwrap();
    let b = bodyfit::io::read_mesh(&out.join("b_scan.ply")).unwrap();
    assert_ne!(a.positions, b.positions);
    // The same file twice cannot be told apart: refused before any work.
    let e = fails(&[
        "normalize",
        s(&inputs[0]),
        s(&inputs[0]),
        "--model",
        s(&model),
        "--out",
        s(&out),
    ]);
    assert!(e.contains("would both be written as a_scan.ply"), "{e}");
}

/// Kill (SIGKILL) runs of one command at several points, each over the result of an
/// earlier run made with other arguments: the output directory must hold one run's complete
/// set every time, and a complete run afterwards leaves nothing of the killed ones behind.
/// `args(out, variant)` builds the command line; `files` are compared byte for byte.
fn killed_runs_leave_one_complete_set(
    args: &dyn Fn(&Path, &str) -> Vec<String>,
    variants: [&str; 2],
    files: &[&str],
) {
    use std::time::{Duration, Instant};
    let tmp = tempfile::tempdir().unwrap();
    let run =
        |out: &Path, v: &str| ok(&args(out, v).iter().map(|x| x.as_str()).collect::<Vec<_>>());
    let read = |d: &Path| -> Vec<Vec<u8>> {
        files
            .iter()
            .map(|n| std::fs::read(d.join(n)).unwrap_or_default())
            .collect()
    };
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let t0 = Instant::now();
    run(&a, variants[0]);
    let took = t0.elapsed();
    run(&b, variants[1]);
    let (fa, fb) = (read(&a), read(&b));
    assert_ne!(fa, fb);
    let res = tmp.path().join("res");
    run(&res, variants[0]);
    // Kills spread over the run and crowded where it writes (its last tenth of a second).
    let ms = took.as_millis() as u64;
    for at in [
        ms * 9 / 10,
        ms.saturating_sub(120),
        ms.saturating_sub(60),
        ms.saturating_sub(30),
        ms.saturating_sub(10),
        ms + 20,
    ] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
            .args(args(&res, variants[1]))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(at));
        let _ = child.kill();
        let _ = child.wait();
        let now = read(&res);
        assert!(
            now == fa || now == fb,
            "killed at {at} ms: a mix of two runs"
        );
    }
    // The next complete run leaves nothing of the killed ones behind (nor of a run that
    // died long ago: a process id no process has).
    std::fs::create_dir(tmp.path().join(".res.staging-4194999")).unwrap();
    run(&res, variants[1]);
    assert_eq!(read(&res), fb);
    let leftovers: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .chain(std::fs::read_dir(&res).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    // An output that is a file is refused before any work.
    let file = tmp.path().join("file");
    std::fs::write(&file, b"x").unwrap();
    let t0 = Instant::now();
    let e = fails(
        &args(&file, variants[0])
            .iter()
            .map(|x| x.as_str())
            .collect::<Vec<_>>(),
    );
    assert!(
        e.contains("not a directory") && t0.elapsed() < took / 2,
        "{e}"
    );
}

#[test]
fn an_interrupted_reconstruct_leaves_no_staging_directory() {
    use std::time::{Duration, Instant};
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let tmp = tempfile::tempdir().unwrap();
    let res = tmp.path().join("res");
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
            .arg("reconstruct")
            .arg("--front")
            .arg(f1.join("front.png"))
            .arg("--back")
            .arg(f1.join("back.png"))
            .arg("--out")
            .arg(&res)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // The staging directory appears before the work (about 1.6 s of it) begins.
        let stage = tmp.path().join(format!(".res.staging-{}", child.id()));
        let t0 = Instant::now();
        while !stage.exists() && t0.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(
            stage.exists(),
            "no staging directory at {}",
            stage.display()
        );
        std::thread::sleep(Duration::from_millis(100));
        // SAFETY: a signal sent to the child this test started and has not yet waited for.
        assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "signal {signal}: {status:?}");
        let left: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(left.is_empty(), "signal {signal} left {left:?}");
    }
}

#[test]
fn a_killed_reconstruct_leaves_the_earlier_result_or_the_new_one() {
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let args = |out: &Path, k: &str| -> Vec<String> {
        let (front, back) = (f1.join("front.png"), f1.join("back.png"));
        [
            "reconstruct",
            "--front",
            s(&front),
            "--back",
            s(&back),
            "--components",
            k,
            "--out",
            s(out),
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    // report.json carries timings, so it is not among the files compared byte for byte.
    let files = [
        "params.json",
        "shape.ply",
        "fit_front.ply",
        "measurements.json",
    ];
    killed_runs_leave_one_complete_set(&args, ["20", "30"], &files);
}

#[test]
fn a_killed_register_leaves_the_earlier_result_or_the_new_one() {
    let scan = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans/S01");
    let args = |out: &Path, k: &str| -> Vec<String> {
        let (ply, lnd) = (scan.join("scan.ply"), scan.join("scan.lnd"));
        [
            "register",
            "--scan",
            s(&ply),
            "--scan-landmarks",
            s(&lnd),
            "--components",
            k,
            "--out",
            s(out),
        ]
        .iter()
        .map(|a| a.to_string())
        .collect()
    };
    killed_runs_leave_one_complete_set(
        &args,
        ["10", "20"],
        &["registered.ply", "initial.ply", "affines.npy"],
    );
}

#[test]
fn a_scan_in_centimetres_is_read_as_one() {
    // A scan written in cm without a units comment (150-200 units tall): read as cm, with
    // a note; the quality against its registration equals the mm scan's.
    let tmp = tempfile::tempdir().unwrap();
    let scan = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans/S01");
    let mut m = bodyfit::io::read_mesh(&scan.join("scan.ply")).unwrap();
    m.positions.iter_mut().for_each(|p| *p /= 10.0);
    let cm = tmp.path().join("scan_cm.ply");
    let normals = m.normals.clone().unwrap();
    let mut text = format!(
        "ply\nformat ascii 1.0\nelement vertex {}\nproperty float x\nproperty float y\n\
         property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n",
        m.len()
    );
    for (p, n) in m.positions.iter().zip(&normals) {
        text += &format!("{} {} {} {} {} {}\n", p.x, p.y, p.z, n.x, n.y, n.z);
    }
    std::fs::write(&cm, text).unwrap();
    let quality = |s: &Path| {
        let o = bodyfit(&[
            "quality",
            "--registered",
            self::s(&scan.join("truth.ply")),
            "--scan",
            self::s(s),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (mm, _) = quality(&scan.join("scan.ply"));
    let (c, note) = quality(&cm);
    assert!(note.contains("looks like centimetres"), "{note}");
    let mean = |t: &str| {
        t.split("mean ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .to_string()
    };
    assert_eq!(mean(&mm), mean(&c), "{mm} vs {c}");
}

#[test]
fn an_installed_binary_reconstructs_from_any_directory() {
    // The binary copied out of the repository and run in an empty directory holding only
    // the frames: the default model is built in (`builtin:broad`), the same bytes as the
    // committed fixture file, so the body is the one `--model fixtures/models/broad.npz` gives.
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let bin = tmp.path().join("bin/bodyfit");
    std::fs::create_dir_all(bin.parent().unwrap()).unwrap();
    std::fs::copy(env!("CARGO_BIN_EXE_bodyfit"), &bin).unwrap();
    let work = tmp.path().join("work");
    std::fs::create_dir_all(work.join("frames")).unwrap();
    for f in ["front.png", "back.png", "intrinsics.json"] {
        std::fs::copy(
            root.join("fixtures/kinect/F1").join(f),
            work.join("frames").join(f),
        )
        .unwrap();
    }
    let o = Command::new(&bin)
        .current_dir(&work)
        .args([
            "reconstruct",
            "--front",
            "frames/front.png",
            "--back",
            "frames/back.png",
        ])
        .args(["--out", "out"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let params: serde_json::Value =
        serde_json::from_slice(&std::fs::read(work.join("out/params.json")).unwrap()).unwrap();
    assert_eq!(params["model"], "builtin:broad");
    // The result directory measures and evaluates there too (the model named in params.json).
    let o = Command::new(&bin)
        .current_dir(&work)
        .args(["measure", "out"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("waist"));
    let reference = tmp.path().join("reference");
    ok(&[
        "reconstruct",
        "--front",
        s(&work.join("frames/front.png")),
        "--back",
        s(&work.join("frames/back.png")),
        "--model",
        s(&root.join("fixtures/models/broad.npz")),
        "--out",
        s(&reference),
    ]);
    let a = bodyfit::io::read_mesh(&work.join("out/shape.ply")).unwrap();
    let b = bodyfit::io::read_mesh(&reference.join("shape.ply")).unwrap();
    assert_eq!(a.positions, b.positions);
    // An unknown built-in name is refused with the names there are.
    let e = fails(&["model", "info", "builtin:tall"]);
    assert!(
        e.contains("builtin:tall") && e.contains("builtin:broad"),
        "{e}"
    );
}

#[test]
fn person_masks_replace_the_person_search() {
    use bodyfit::sensor::depth::{DepthFrame, Mask};
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let shape = |out: &Path| bodyfit::io::read_mesh(&out.join("shape.ply")).unwrap();
    let mean_gap = |a: &bodyfit::geometry::Mesh, b: &bodyfit::geometry::Mesh| {
        a.positions
            .iter()
            .zip(&b.positions)
            .map(|(p, q)| (p - q).norm())
            .sum::<f64>()
            / a.positions.len() as f64
    };
    let run = |front: &Path, back: &Path, masks: Option<[&Path; 2]>, out: &Path| {
        let mut a = vec![
            "reconstruct".to_string(),
            "--front".into(),
            s(front).into(),
            "--back".into(),
            s(back).into(),
            "--intrinsics".into(),
            s(&f1.join("intrinsics.json")).into(),
            "--out".into(),
            s(out).into(),
        ];
        if let Some([mf, mb]) = masks {
            a.extend(["--mask-front".into(), s(mf).into()]);
            a.extend(["--mask-back".into(), s(mb).into()]);
        }
        bodyfit(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let plain = tmp.path().join("plain");
    assert!(
        run(&f1.join("front.png"), &f1.join("back.png"), None, &plain)
            .status
            .success()
    );
    // The renderer's masks (the pixels that saw the person) give nearly the same body.
    let masked = tmp.path().join("masked");
    let (mf, mb) = (f1.join("front_mask.png"), f1.join("back_mask.png"));
    let o = run(
        &f1.join("front.png"),
        &f1.join("back.png"),
        Some([&mf, &mb]),
        &masked,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Measured: 2.1 mm mean per vertex (the mask also holds the silhouette's mixed pixels).
    let gap = mean_gap(&shape(&plain), &shape(&masked));
    assert!(gap < 4.0, "masked body {gap:.2} mm from the searched one");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(masked.join("report.json")).unwrap()).unwrap();
    assert!(r["masks"]["front"]
        .as_str()
        .unwrap()
        .ends_with("front_mask.png"));
    assert_eq!(r["points"]["front"]["floor_found"], true);
    // A second person beside the first (the front frame's person copied 200 pixels to the
    // right, in front of the wall, touching it or not): the search finds no one person (one
    // region too wide, or two person-sized ones), the mask picks the person.
    let f = DepthFrame::read_png(&f1.join("front.png"), 1000.0).unwrap();
    let m = Mask::read_png(&mf).unwrap();
    let mut two = f.clone();
    for v in 0..f.height {
        for u in 0..f.width - 200 {
            if m.person[v * f.width + u] {
                two.depth[v * f.width + u + 200] = f.depth[v * f.width + u];
            }
        }
    }
    let two_path = tmp.path().join("two.png");
    two.write_png(&two_path, 1000.0).unwrap();
    let o = run(&two_path, &f1.join("back.png"), None, &tmp.path().join("x"));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success()
            && (e.contains("no person found") || e.contains("found 2 person-sized regions")),
        "{e}"
    );
    let picked = tmp.path().join("picked");
    let o = run(&two_path, &f1.join("back.png"), Some([&mf, &mb]), &picked);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let gap = mean_gap(&shape(&masked), &shape(&picked));
    assert!(gap < 1.0, "the copy moved the masked body by {gap:.2} mm");
    // Refused, naming the mask: another size, an empty mask, a mask beside a point cloud.
    let small = tmp.path().join("small_mask.png");
    Mask {
        width: 320,
        height: 240,
        person: vec![true; 320 * 240],
    }
    .write_png(&small)
    .unwrap();
    let o = run(
        &f1.join("front.png"),
        &f1.join("back.png"),
        Some([&small, &mb]),
        &tmp.path().join("y"),
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("small_mask.png") && e.contains("320x240"),
        "{e}"
    );
    let empty = tmp.path().join("empty_mask.png");
    Mask {
        width: f.width,
        height: f.height,
        person: vec![false; f.width * f.height],
    }
    .write_png(&empty)
    .unwrap();
    let o = run(
        &f1.join("front.png"),
        &f1.join("back.png"),
        Some([&mf, &empty]),
        &tmp.path().join("z"),
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("empty_mask.png") && e.contains("marks 0 pixels"),
        "{e}"
    );
    let cloud = tmp.path().join("cloud.ply");
    bodyfit::io::write_mesh(&cloud, &shape(&plain), "mm").unwrap();
    let o = run(
        &cloud,
        &f1.join("back.png"),
        Some([&mf, &mb]),
        &tmp.path().join("w"),
    );
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("point cloud"), "{e}");
    assert!(!tmp.path().join("y").exists() && !tmp.path().join("z").exists());
}

#[test]
fn long_commands_report_progress_on_stderr() {
    // Not a terminal here: one line per item up to 40 items, a line per 5% beyond.
    let dir = tempfile::tempdir().unwrap();
    let run = |n: &str| {
        let o = bodyfit(&[
            "learn",
            "--population",
            "narrow",
            "--n",
            n,
            "--seed",
            "4",
            "--components",
            "4",
            "-o",
            s(&dir.path().join(format!("m{n}.npz"))),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let e = String::from_utf8(o.stderr).unwrap();
        e.lines()
            .filter(|l| l.contains("generate bodies:"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let few = run("12");
    assert_eq!(few.len(), 12, "{few:?}");
    assert!(
        few[0].starts_with("[1/12] generate bodies: n0") && few[0].contains("ETA"),
        "{few:?}"
    );
    assert!(few[11].starts_with("[12/12]"), "{few:?}");
    let many = run("60");
    // Every third item (60 / 20), the last among them.
    assert_eq!(many.len(), 20, "{many:?}");
    assert!(many[19].starts_with("[60/60]"), "{many:?}");
}

/// `measure` checks what it measures (issue 47 item 6): a mesh in metres with or without a
/// units line, in centimetres, stored y up, or reconstruct's own posed camera-frame fit
/// measures as the body does (with a warning where it was converted); a shuffled vertex
/// order and NaN vertices are refused naming the cause. `normalize` refuses the shuffled
/// mesh too.
#[test]
fn measure_checks_units_frame_and_vertex_order() {
    use bodyfit::geometry::{Mesh, Vec3};
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let truth = root.join("kinect/F1/truth_rest.ply");
    let m = bodyfit::io::read_mesh(&truth).unwrap();
    let stature = |out: &str| -> f64 {
        let line = out.lines().find(|l| l.starts_with("stature")).unwrap();
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    let want = stature(&ok(&["measure", s(&truth)]));
    let write = |name: &str, f: &dyn Fn(Vec3) -> Vec3, units: &str| {
        let p = tmp.path().join(name);
        let mesh = Mesh::new(m.positions.iter().map(|&v| f(v)).collect(), m.faces.clone());
        bodyfit::io::write_mesh(&p, &mesh, units).unwrap();
        p
    };
    let cases = [
        write("stated_m.ply", &|v| v / 1000.0, "m"),
        write("unstated_m.obj", &|v| v / 1000.0, ""),
        write("cm.obj", &|v| v / 10.0, ""),
        write("yup.ply", &|v| Vec3::new(v.x, v.z, -v.y), "mm"),
    ];
    for (k, p) in cases.iter().enumerate() {
        let o = bodyfit(&["measure", s(p)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        let got = stature(&out);
        // Turned back into the model's frame, the y-up body stands as the mean does (the
        // truth leans by under a degree): within 5 mm.
        assert!((got - want).abs() < 5.0, "{}: {got} vs {want}", p.display());
        assert_eq!(k > 0, err.contains("warning:"), "{}: {err}", p.display());
    }
    let fit = tmp.path().join("fit");
    let f1 = root.join("kinect/F1");
    ok(&[
        "reconstruct",
        "--front",
        s(&f1.join("front.png")),
        "--back",
        s(&f1.join("back.png")),
        "--out",
        s(&fit),
    ]);
    let of_fit = stature(&ok(&["measure", s(&fit)]));
    let posed = bodyfit(&["measure", s(&fit.join("fit_front.ply"))]);
    let err = String::from_utf8_lossy(&posed.stderr);
    assert!(err.contains("turned") && err.contains("camera"), "{err}");
    let got = stature(&String::from_utf8_lossy(&posed.stdout));
    assert!((got - of_fit).abs() < 15.0, "posed fit {got} vs {of_fit}");
    // The fit's own model is the only one its coefficients mean a body in.
    let e = fails(&["measure", s(&fit), "--model", "builtin:narrow"]);
    assert!(e.contains("another model"), "{e}");
    ok(&["measure", s(&fit), "--model", "builtin:broad"]);
    let e = fails(&[
        "evaluate",
        "--fit",
        s(&fit),
        "--scan",
        s(&f1.join("laser/scan.ply")),
        "--components",
        "500",
        "--out",
        s(&tmp.path().join("ev")),
    ]);
    assert!(
        e.contains("--components 500") && e.contains("at most"),
        "{e}"
    );
    // Shuffled and NaN.
    let mut shuffled = m.positions.clone();
    let mut rng = bodyfit::rng::Rng::new(3);
    for i in (1..shuffled.len()).rev() {
        shuffled.swap(i, rng.below(i + 1));
    }
    let p = tmp.path().join("shuffled.ply");
    bodyfit::io::write_mesh(&p, &Mesh::new(shuffled, m.faces.clone()), "mm").unwrap();
    let e = fails(&["measure", s(&p)]);
    assert!(e.contains("vertex order"), "{e}");
    let e = fails(&["normalize", s(&p), "--out", s(&tmp.path().join("norm"))]);
    assert!(e.contains("vertex order"), "{e}");
    let mut nan = m.positions.clone();
    nan[3] = Vec3::new(f64::NAN, 0.0, 0.0);
    let text: String = nan
        .iter()
        .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
        .chain(
            m.faces
                .iter()
                .map(|f| format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1)),
        )
        .collect();
    let p = tmp.path().join("nan.obj");
    std::fs::write(&p, text).unwrap();
    let e = fails(&["measure", s(&p)]);
    assert!(e.contains("nan.obj") && e.contains("finite"), "{e}");
}

/// The lesser cases of issue 47 item 11: each a clear error (or a warning) naming the
/// argument, never a silent clamp or an empty success.
#[test]
fn out_of_range_arguments_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let e = fails(&["bench", "--only", "nothing"]);
    assert!(e.contains("nothing") && e.contains("protocol"), "{e}");
    let out = tmp.path().join("p.ply");
    let e = fails(&[
        "model",
        "pose",
        "builtin:broad",
        "--angle",
        "left_elbow=10000",
        "-o",
        s(&out),
    ]);
    assert!(e.contains("left_elbow=10000") && e.contains("-180"), "{e}");
    let o = bodyfit(&[
        "model",
        "pose",
        "builtin:broad",
        "--angle",
        "left_knee=-170",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("range of motion"));
    let e = fails(&["population", "--n", "0"]);
    assert!(e.contains("--n 0"), "{e}");
    let e = fails(&["body", "--age-years=-5", "-o", s(&out)]);
    assert!(e.contains("--age-years -5"), "{e}");
    let e = fails(&["body", "--stature-mm", "5000", "-o", s(&out)]);
    assert!(e.contains("stature 5000 mm is out of reach"), "{e}");
    // A sensor so far that the person is beyond its range: refused before any frame.
    let e = fails(&[
        "record",
        "--distance-mm",
        "5000",
        "--out",
        s(&tmp.path().join("rec")),
    ]);
    assert!(
        e.contains("range") && e.contains("--distance-mm 5000"),
        "{e}"
    );
    let e = fails(&[
        "record",
        "--distance-mm",
        "1000",
        "--out",
        s(&tmp.path().join("rec")),
    ]);
    assert!(e.contains("outside the frame") && e.contains("head"), "{e}");
}

/// `register` checks its inputs (issue 47 item 8): no landmarks is said as such; another
/// scan's landmarks get a warning; a `.lnd`'s `UNITS` line is honoured beside a scan in
/// metres; inward normals are turned and missing ones oriented out of the body.
#[test]
fn register_checks_landmarks_units_and_normals() {
    let tmp = tempfile::tempdir().unwrap();
    let scans = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans");
    let (scan, lnd) = (scans.join("S01/scan.ply"), scans.join("S01/scan.lnd"));
    let run = |scan: &Path, lnd: Option<&Path>, out: &str| {
        let mut args = vec!["register", "--scan", s(scan)];
        if let Some(l) = lnd {
            args.extend(["--scan-landmarks", s(l)]);
        }
        let out = tmp.path().join(out);
        args.extend(["--out", s(&out)]);
        bodyfit(&args)
    };
    let quality = |o: &std::process::Output| -> f64 {
        let out = String::from_utf8_lossy(&o.stdout);
        let line = out.lines().find(|l| l.starts_with("quality:")).unwrap();
        line.split_whitespace()
            .nth(1)
            .unwrap()
            .trim_end_matches('%')
            .parse()
            .unwrap()
    };
    let o = run(&scan, None, "none");
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("no landmarks") && e.contains("--scan-landmarks"),
        "{e}"
    );
    let o = run(&scan, Some(&scans.join("S05/scan.lnd")), "other");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("landmarks lie") && e.contains("this scan's"),
        "{e}"
    );
    let own = run(&scan, Some(&lnd), "own");
    assert!(own.status.success());
    assert!(!String::from_utf8_lossy(&own.stderr).contains("landmarks lie"));
    let q = quality(&own);
    // A scan in metres (its `comment units: m`) with the `.lnd` that says `UNITS = mm`.
    let m = tmp.path().join("scan_m.ply");
    ok(&["mesh", "convert", s(&scan), s(&m), "--units", "m"]);
    let o = run(&m, Some(&lnd), "metres");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!((quality(&o) - q).abs() < 1.0, "{} vs {q}", quality(&o));
    // Normals turned inwards, and none at all.
    let mesh = bodyfit::io::read_mesh(&scan).unwrap();
    let write = |name: &str, normals: Option<Vec<bodyfit::geometry::Vec3>>| {
        let p = tmp.path().join(name);
        let mut m = mesh.clone();
        m.normals = normals;
        bodyfit::io::write_mesh(&p, &m, "mm").unwrap();
        p
    };
    let inward = write(
        "inward.ply",
        Some(mesh.normals.clone().unwrap().iter().map(|n| -n).collect()),
    );
    let o = run(&inward, Some(&lnd), "inward");
    assert!(String::from_utf8_lossy(&o.stderr).contains("point into the body"));
    assert!((quality(&o) - q).abs() < 1.0, "{} vs {q}", quality(&o));
    // Measured: 79.9% < 10 mm without normals (35.9% when they faced the origin), 90.5%
    // with the scanner's.
    let o = run(&write("bare.ply", None), Some(&lnd), "bare");
    assert!(quality(&o) > 75.0, "{}", quality(&o));
}

/// A person cut by the frame's edge is said so (issue 47 item 2): F1's frames cropped below
/// the knees give a warning naming the bottom edge and the feet, in report.json and on
/// stderr; the whole frames give none. Cropped at mid-thigh (no floor in view either), the
/// start is placed from the head down, and the body stays F1's. Measured: knees, stature
/// 1,592 mm, hip girth 836; mid-thigh, 1,525 and 837 (true 1,565 and 831; the soles put on
/// the lowest points before gave a hip girth of 1,278).
#[test]
fn a_person_cut_by_the_frame_s_edge_is_reported() {
    use bodyfit::sensor::depth::DepthFrame;
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    for (rows, hip_mm) in [(400, 836.0), (340, 837.0)] {
        let mut k = bodyfit::sensor::camera::Intrinsics::read(&f1.join("intrinsics.json")).unwrap();
        let dir = tmp.path().join(rows.to_string());
        std::fs::create_dir_all(&dir).unwrap();
        for side in ["front", "back"] {
            let f = DepthFrame::read_png(&f1.join(format!("{side}.png")), 1000.0).unwrap();
            let mut c = DepthFrame::new(f.width, rows);
            c.depth.copy_from_slice(&f.depth[..f.width * rows]);
            c.write_png(&dir.join(format!("{side}.png")), 1000.0)
                .unwrap();
        }
        k.height = rows;
        k.write(&dir.join("intrinsics.json")).unwrap();
        let out = dir.join("out");
        let o = bodyfit(&[
            "reconstruct",
            "--front",
            s(&dir.join("front.png")),
            "--back",
            s(&dir.join("back.png")),
            "--out",
            s(&out),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(
            err.contains("cut by the bottom edge") && err.contains("the feet"),
            "{err}"
        );
        let r: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
        assert!(r["warnings"].to_string().contains("cut by the bottom edge"));
        let m: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("measurements.json")).unwrap()).unwrap();
        let hip = m["measurements"]["hip_girth_mm"].as_f64().unwrap();
        assert!((hip - hip_mm).abs() < 15.0, "{rows} rows: hip {hip}");
        let stature = m["measurements"]["stature_mm"].as_f64().unwrap();
        assert!((stature - 1564.5).abs() < 80.0, "{rows} rows: {stature}");
    }
}

/// "no person found" names what was seen (issue 47 item 3): a frame upside down (the floor
/// plane above everything), a camera rolled 90 degrees (no floor; one region too tall and
/// wide), an EXR written in millimetres (readings thousands of metres away).
#[test]
fn no_person_found_says_what_the_frame_shows() {
    use bodyfit::sensor::depth::DepthFrame;
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let k = bodyfit::sensor::camera::Intrinsics::read(&f1.join("intrinsics.json")).unwrap();
    let f = DepthFrame::read_png(&f1.join("front.png"), 1000.0).unwrap();
    let (w, h) = (f.width, f.height);
    let mut upside = f.clone();
    for v in 0..h {
        for u in 0..w {
            upside.depth[v * w + u] = f.depth[(h - 1 - v) * w + u];
        }
    }
    let mut rolled = DepthFrame::new(h, w);
    for v in 0..h {
        for u in 0..w {
            rolled.depth[u * h + (h - 1 - v)] = f.depth[v * w + u];
        }
    }
    let mut kr = k;
    (kr.width, kr.height, kr.fx, kr.fy) = (k.height, k.width, k.fy, k.fx);
    (kr.cx, kr.cy) = (k.height as f64 - k.cy, k.cx);
    let mut mm = f.clone();
    mm.depth.iter_mut().for_each(|d| *d *= 1000.0);
    let p = |n: &str| tmp.path().join(n);
    upside.write_png(&p("upside.png"), 1000.0).unwrap();
    rolled.write_png(&p("rolled.png"), 1000.0).unwrap();
    kr.write(&p("rolled.json")).unwrap();
    mm.write_exr(&p("mm.exr")).unwrap();
    let k1 = f1.join("intrinsics.json");
    for (front, k, says) in [
        (p("upside.png"), k1.clone(), "upside down"),
        (p("rolled.png"), p("rolled.json"), "rolled"),
        (p("mm.exr"), k1.clone(), "millimetres"),
    ] {
        let e = fails(&[
            "reconstruct",
            "--front",
            s(&front),
            "--back",
            s(&front),
            "--intrinsics",
            s(&k),
            "--out",
            s(&p("o")),
        ]);
        assert!(
            e.contains("no person found") && e.contains(says),
            "{says}: {e}"
        );
    }
}

/// `bodyfit reconstruct --front F --back B --out OUT EXTRA...`, asserted to succeed: the
/// standard-posture body (`shape.ply`), measurements.json's `measurements` and stderr.
fn reconstruct_ok(
    front: &Path,
    back: &Path,
    out: &Path,
    extra: &[&str],
) -> (bodyfit::geometry::Mesh, serde_json::Value, String) {
    let mut args = vec![
        "reconstruct",
        "--front",
        s(front),
        "--back",
        s(back),
        "--out",
        s(out),
    ];
    args.extend_from_slice(extra);
    let o = bodyfit(&args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    let m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("measurements.json")).unwrap()).unwrap();
    let shape = bodyfit::io::read_mesh(&out.join("shape.ply")).unwrap();
    (shape, m["measurements"].clone(), err)
}

/// Mean distance between two meshes' corresponding vertices (mm).
fn mean_vertex_distance(a: &bodyfit::geometry::Mesh, b: &bodyfit::geometry::Mesh) -> f64 {
    a.positions
        .iter()
        .zip(&b.positions)
        .map(|(x, y)| (x - y).norm())
        .sum::<f64>()
        / a.len().max(1) as f64
}

/// A frame with its background removed (issue 47 item 1): F1's frames zeroed outside their
/// person masks find no floor in the person (the plane with the legs below it is refused),
/// are said to have no background, and give the raw frames' body without masks and with
/// them, the floor assumed at the lowest person points. Measured: 1.12 / 1.51 mm per vertex
/// from the raw frames' body (standard posture), stature 1,574 / 1,573 mm (raw 1,575), hip
/// girth 835 / 839 (raw 833).
#[test]
fn a_frame_with_its_background_removed_gives_the_raw_frames_body() {
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let p = |n: &str| tmp.path().join(n);
    for name in [
        "intrinsics.json",
        "front.png",
        "back.png",
        "front_mask.png",
        "back_mask.png",
    ] {
        std::fs::copy(f1.join(name), p(name)).unwrap();
    }
    // As `validate --background-removed` does: zero outside the person masks.
    bodyfit::ops::validate::remove_background(tmp.path()).unwrap();
    let (raw_shape, raw, raw_err) =
        reconstruct_ok(&f1.join("front.png"), &f1.join("back.png"), &p("raw"), &[]);
    assert!(!raw_err.contains("no floor"), "{raw_err}");
    let (mf, mb) = (f1.join("front_mask.png"), f1.join("back_mask.png"));
    let masks = ["--mask-front", s(&mf), "--mask-back", s(&mb)];
    // `--up` the floor's normal in F1's cameras (0.0002, -0.993, -0.117 from the raw frames):
    // stature 1,572.1 mm with it, as the raw frames' 1,572.1; 1,570.0 along the person's
    // long axis (measured).
    let up = ["--up", "0,-0.993,-0.118"];
    for (name, extra) in [("plain", &[][..]), ("masked", &masks[..]), ("up", &up[..])] {
        let (shape, m, err) = reconstruct_ok(&p("front.png"), &p("back.png"), &p(name), extra);
        assert!(err.contains("its background removed"), "{name}: {err}");
        assert_eq!(
            err.contains("up as given (--up)"),
            name == "up",
            "{name}: {err}"
        );
        if name == "up" {
            let (a, b) = (
                m["stature_mm"].as_f64().unwrap(),
                raw["stature_mm"].as_f64().unwrap(),
            );
            assert!((a - b).abs() < 1.0, "--up: stature {a} against {b}");
        }
        let d = mean_vertex_distance(&shape, &raw_shape);
        assert!(
            d < 2.5,
            "{name}: {d:.2} mm per vertex from the raw frames' body"
        );
        for key in ["stature_mm", "hip_girth_mm"] {
            let (a, b) = (m[key].as_f64().unwrap(), raw[key].as_f64().unwrap());
            assert!((a - b).abs() < 12.0, "{name}: {key} {a} against {b}");
        }
    }
}

/// `--up` is three numbers, not all zero; a frame whose floor is in view keeps the floor's
/// up and says so when the given one is far from it.
#[test]
fn up_is_checked_and_a_floor_in_view_wins() {
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let (front, back) = (f1.join("front.png"), f1.join("back.png"));
    for bad in ["0,0,0", "0,-1", "0,nan,1", "up"] {
        let e = fails(&[
            "reconstruct",
            "--front",
            s(&front),
            "--back",
            s(&back),
            "--up",
            bad,
            "--out",
            s(&tmp.path().join("o")),
        ]);
        assert!(e.contains("--up"), "{bad}: {e}");
    }
    let (_, m, err) = reconstruct_ok(&front, &back, &tmp.path().join("side"), &["--up", "1,0,0"]);
    assert!(
        err.contains("the floor in view stands 90 degrees from the up given (--up)"),
        "{err}"
    );
    let stature = m["stature_mm"].as_f64().unwrap();
    assert!((stature - 1572.1).abs() < 1.0, "stature {stature}");
}

/// One reading given as both views (issue 47 item 5) is refused, naming the cause: a depth
/// frame twice and a point cloud twice. The fixtures' own pairs share 0-10% of their
/// readings (measured), far from the 90% that refuses.
#[test]
fn one_frame_given_as_front_and_back_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    for name in ["front.png", "truth_front.ply"] {
        let e = fails(&[
            "reconstruct",
            "--front",
            s(&f1.join(name)),
            "--back",
            s(&f1.join(name)),
            "--out",
            s(&tmp.path().join("o")),
        ]);
        assert!(
            e.contains("the front and back views are the same reading: 100%"),
            "{name}: {e}"
        );
    }
}

/// A depth camera's segmented cloud (issue 47 item 4: Helten et al.'s format) is put back
/// on its pixel grid and fitted as a frame: F1's person points written as PLY clouds give
/// fx and fy back from the points alone, and the frames' body. Measured: 1.61 mm per vertex
/// from the frames' body (4.21 as a bare cloud, before); fit->truth 3.96 / 3.18 mm against
/// the frames' 3.55 / 2.96 (4.76 / 4.05 before). With `--intrinsics` the given grid is used;
/// points off it are fitted as a cloud, said so.
#[test]
fn a_depth_camera_s_cloud_is_fitted_on_its_pixel_grid() {
    let tmp = tempfile::tempdir().unwrap();
    let f1 = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let p = |n: &str| tmp.path().join(n);
    for name in ["intrinsics.json", "front.png", "back.png"] {
        std::fs::copy(f1.join(name), p(name)).unwrap();
    }
    // As `validate --clouds` does: the segmented person points as PLY clouds.
    bodyfit::ops::validate::write_person_clouds(tmp.path()).unwrap();
    for side in ["front", "back"] {
        let cloud = bodyfit::io::read_mesh(&p(&format!("{side}_cloud.ply"))).unwrap();
        // Off the grid: a third of a pixel sideways at 2.5 m.
        let shifted: Vec<_> = cloud
            .positions
            .iter()
            .enumerate()
            .map(|(i, q)| {
                q + bodyfit::geometry::Vec3::new(if i % 2 == 0 { 1.4 } else { 0.0 }, 0.0, 0.0)
            })
            .collect();
        let off = bodyfit::geometry::Mesh::new(shifted, vec![]);
        bodyfit::io::write_mesh(&p(&format!("{side}_off.ply")), &off, "mm").unwrap();
    }
    let run = |front: &Path, back: &Path, out: &Path, extra: &[&str]| {
        let (shape, _, err) = reconstruct_ok(front, back, out, extra);
        (shape, err)
    };
    let (frames, _) = run(
        &f1.join("front.png"),
        &f1.join("back.png"),
        &p("frames"),
        &[],
    );
    let (clouds, err) = run(
        &p("front_cloud.ply"),
        &p("back_cloud.ply"),
        &p("clouds"),
        &[],
    );
    assert!(
        err.contains("pixel grid (fx 594.2, fy 591.0 px, recovered from its points)"),
        "{err}"
    );
    let d = mean_vertex_distance(&clouds, &frames);
    assert!(d < 2.5, "{d:.2} mm per vertex from the frames' body");
    let k1 = f1.join("intrinsics.json");
    let given = ["--intrinsics", s(&k1)];
    let (_, err) = run(
        &p("front_cloud.ply"),
        &p("back_cloud.ply"),
        &p("given"),
        &given,
    );
    assert!(err.contains("the given intrinsics"), "{err}");
    let (_, err) = run(&p("front_off.ply"), &p("back_off.ply"), &p("off"), &given);
    assert!(
        err.contains("lie on the given intrinsics' pixel grid (90% needed)"),
        "{err}"
    );
    let (_, err) = run(&p("front_off.ply"), &p("back_off.ply"), &p("bare"), &[]);
    assert!(!err.contains("pixel grid"), "{err}");
}

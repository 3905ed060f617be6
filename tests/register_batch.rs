//! `register`, `quality` and `register-batch` end to end: a plain-mesh template, a batch
//! with corrupt and missing scans, and a batch killed mid-way and resumed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bodyfit"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run bodyfit")
}

fn scans() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/scans")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn report(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap()
}

#[test]
fn plain_mesh_template_and_quality_of_any_registration() {
    let tmp = tempfile::tempdir().unwrap();
    // A plain PLY template with a landmark table: the narrow model's mean.
    let model = bodyfit::model::read_model(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/narrow.npz"),
    )
    .unwrap();
    let t = bodyfit::register::Template::from_model(&model);
    let tpl = tmp.path().join("template.ply");
    bodyfit::io::write_mesh(&tpl, &t.mesh, "mm").unwrap();
    let lm: serde_json::Map<String, serde_json::Value> = t
        .landmarks
        .iter()
        .map(|(n, i)| (n.clone(), (*i).into()))
        .collect();
    let lmp = tmp.path().join("template_landmarks.json");
    std::fs::write(&lmp, serde_json::to_vec(&lm).unwrap()).unwrap();
    let d = scans().join("S01");
    let out = tmp.path().join("reg");
    let o = run(&[
        "register",
        "--scan",
        s(&d.join("scan.ply")),
        "--scan-landmarks",
        s(&d.join("scan.lnd")),
        "--template",
        s(&tpl),
        "--template-landmarks",
        s(&lmp),
        "--init",
        "static",
        "--truth",
        s(&d.join("truth.ply")),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = report(&out);
    assert!(r["quality"]["fraction_below_mm"]["10"].as_f64().unwrap() > 0.8);
    // Plain NRD from the rest-posture template (see docs/registration.md: S-SCAPE
    // initialisation does far better).
    assert!(r["truth_error"]["mean_mm"].as_f64().unwrap() < 30.0);
    for f in ["registered.ply", "initial.ply", "affines.npy"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // affines.npy: N x 3 x 4 float64.
    let a = std::fs::read(out.join("affines.npy")).unwrap();
    let head = String::from_utf8_lossy(&a[..128]);
    assert!(
        head.contains("<f8") && head.contains(&format!("({}, 3, 4)", t.mesh.len())),
        "{head}"
    );
    // quality of the written registration, as another tool's would be measured, agrees.
    let qd = tmp.path().join("q");
    let o = run(&[
        "quality",
        "--registered",
        s(&out.join("registered.ply")),
        "--scan",
        s(&d.join("scan.ply")),
        "--out",
        s(&qd),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let q: serde_json::Value =
        serde_json::from_slice(&std::fs::read(qd.join("quality.json")).unwrap()).unwrap();
    let a = q["fraction_below_mm"]["10"].as_f64().unwrap();
    let b = r["quality"]["fraction_below_mm"]["10"].as_f64().unwrap();
    assert!((a - b).abs() < 0.01, "{a} vs {b}");
    let csv = std::fs::read_to_string(qd.join("quality.csv")).unwrap();
    assert_eq!(csv.lines().count(), t.mesh.len() + 1);
    // Without the landmark table: a clear error.
    let o = run(&[
        "register",
        "--scan",
        s(&d.join("scan.ply")),
        "--scan-landmarks",
        s(&d.join("scan.lnd")),
        "--template",
        s(&tpl),
        "--out",
        s(&out),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("--template-landmarks") && !e.contains("panicked"),
        "{e}"
    );
}

#[test]
fn batch_with_corrupt_and_missing_scans_registers_every_valid_one() {
    let tmp = tempfile::tempdir().unwrap();
    let corrupt = tmp.path().join("corrupt.ply");
    std::fs::write(
        &corrupt,
        b"ply\nformat ascii 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n",
    )
    .unwrap();
    let truncated = tmp.path().join("truncated.ply");
    let good = std::fs::read(scans().join("S05/scan.ply")).unwrap();
    std::fs::write(&truncated, &good[..good.len() / 2]).unwrap();
    let manifest = tmp.path().join("manifest.txt");
    let sc = |n: &str, f: &str| s(&scans().join(n).join(f)).to_string();
    std::fs::write(
        &manifest,
        format!(
            "# two good, three bad\n{} {} {}\n{} {}\n{} {}\nmissing.ply {}\n{} {}\n",
            sc("S05", "scan.ply"),
            sc("S05", "scan.lnd"),
            sc("S05", "truth.ply"),
            s(&corrupt),
            sc("S05", "scan.lnd"),
            sc("S06", "scan.ply"),
            sc("S06", "scan.lnd"),
            sc("S06", "scan.lnd"),
            s(&truncated),
            sc("S05", "scan.lnd"),
        ),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = run(&[
        "register-batch",
        s(&manifest),
        "--jobs",
        "2",
        "--out",
        s(&out),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "failures must show in the exit status");
    assert!(!err.contains("panicked"), "{err}");
    for good in ["S05", "S06"] {
        let r = report(&out.join(good));
        assert!(
            r["quality"]["fraction_below_mm"]["10"].as_f64().unwrap() > 0.85,
            "{good}"
        );
    }
    for (bad, why) in [
        ("corrupt", "1000000000000"),
        ("missing", "missing.ply"),
        ("truncated", "truncated"),
    ] {
        let e = std::fs::read_to_string(out.join(bad).join("error.txt")).unwrap();
        assert!(e.contains(why), "{bad}: {e}");
        assert!(!out.join(bad).join("report.json").exists());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let items = summary["items"].as_array().unwrap();
    assert_eq!(items.len(), 5);
    assert_eq!(
        items
            .iter()
            .filter(|i| i["outcome"]["status"] == "failed")
            .count(),
        3
    );
    // A re-run skips the finished scans and retries only the failed ones.
    let t0 = Instant::now();
    let o = run(&["register-batch", s(&manifest), "--out", s(&out)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("2 of 5 items already finished"));
    assert!(t0.elapsed() < Duration::from_secs(20));
}

#[test]
fn killed_batch_resumes_and_leaves_nothing_corrupt() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("manifest.txt");
    let lines: String = ["S07", "S08", "S09"]
        .iter()
        .map(|n| {
            let d = scans().join(n);
            format!("{} {}\n", s(&d.join("scan.ply")), s(&d.join("scan.lnd")))
        })
        .collect();
    std::fs::write(&manifest, lines).unwrap();
    let out = tmp.path().join("out");
    let mut child = bin()
        .args([
            "register-batch",
            s(&manifest),
            "--jobs",
            "1",
            "--out",
            s(&out),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it (SIGKILL) once the first item is done and the second is under way.
    let t0 = Instant::now();
    while !out.join("S07/report.json").exists() {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "first item never finished"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        !out.join("S09/report.json").exists(),
        "the batch finished before the kill"
    );
    // No half-written file under its final name: every file present parses.
    let o = run(&[
        "register-batch",
        s(&manifest),
        "--jobs",
        "1",
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("resuming: 1 of 3"));
    for n in ["S07", "S08", "S09"] {
        let d = out.join(n);
        let r = report(&d);
        assert!(r["quality"]["mean_mm"].as_f64().unwrap() < 5.0);
        let m = bodyfit::io::read_mesh(&d.join("registered.ply")).unwrap();
        assert_eq!(m.len(), 6500);
        let leftovers: Vec<_> = std::fs::read_dir(&d)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
            .collect();
        assert!(leftovers.is_empty(), "{n}: temp files {leftovers:?}");
    }
    // What the killed run was staging is gone too.
    let staged: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(staged.is_empty(), "{staged:?}");
    // Other options: the earlier results are not taken for these; every item is redone,
    // and then resumed under the new options.
    let again = |units: &str| {
        let o = run(&[
            "register-batch",
            s(&manifest),
            "--jobs",
            "1",
            "--units",
            units,
            "--out",
            s(&out),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let e = again("mm");
    assert!(
        e.contains("3 items were registered with other options"),
        "{e}"
    );
    assert_eq!(report(&out.join("S08"))["options"]["units"], "Mm");
    let e = again("mm");
    assert!(
        e.contains("resuming: 3 of 3") && !e.contains("other options"),
        "{e}"
    );
}

#[test]
fn bootstrap_passes_apply_review_decisions_and_learn_new_spaces() {
    let tmp = tempfile::tempdir().unwrap();
    let manifest = tmp.path().join("manifest.txt");
    let lines: String = ["S10", "S11", "S12", "S13"]
        .iter()
        .map(|n| {
            let d = scans().join(n);
            format!(
                "{} {} {}\n",
                s(&d.join("scan.ply")),
                s(&d.join("scan.lnd")),
                s(&d.join("truth.ply"))
            )
        })
        .collect();
    std::fs::write(&manifest, lines).unwrap();
    let review = tmp.path().join("review.json");
    std::fs::write(
        &review,
        r#"{"decisions": {"S11": "reject", "S12": "skip"}}"#,
    )
    .unwrap();
    let out = tmp.path().join("boot");
    let o = run(&[
        "bootstrap",
        s(&manifest),
        "--passes",
        "2",
        "--review",
        s(&review),
        "--out",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    let passes = r["passes"].as_array().unwrap();
    assert_eq!(passes.len(), 2);
    for p in passes {
        assert_eq!(p["scans"], 4);
        assert_eq!(
            p["accepted"], 3,
            "S11 rejected by review, the others pass the thresholds"
        );
        let s11 = p["items"]
            .as_array()
            .unwrap()
            .iter()
            .find(|i| i["scan"] == "S11")
            .unwrap();
        assert_eq!(s11["decision"], "reject");
        assert_eq!(s11["why"], "review");
        assert!(p["truth_mean_mm"].as_f64().unwrap() < 20.0);
        // The pass's mean quality curve (0..50 mm, rising) and its 10-30 mm band.
        let c: Vec<f64> = p["curve_mean"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(c.len(), 51);
        assert!(c.windows(2).all(|w| w[1] >= w[0] - 1e-12) && c[50] <= 1.0);
        let band = p["band_10_30_mean"].as_f64().unwrap();
        assert!((band - c[10..=30].iter().sum::<f64>() / 21.0).abs() < 1e-9);
        assert!(band > 0.8, "{band}");
    }
    // Pass 1 learned a space from the 3 accepted registrations and pass 2 used it.
    let m = bodyfit::model::read_model(&out.join("pass-1/model.npz")).unwrap();
    assert_eq!(m.n_components(), 2);
    assert!(passes[1]["model_used"]
        .as_str()
        .unwrap()
        .ends_with("pass-1/model.npz"));
    // A pass where no scan registers (here: none exists) is an error, not a report of NaNs.
    let missing = tmp.path().join("missing.txt");
    std::fs::write(&missing, "nowhere/A.ply\nnowhere/B.ply\n").unwrap();
    let o = run(&[
        "bootstrap",
        s(&missing),
        "--passes",
        "1",
        "--out",
        s(&tmp.path().join("none")),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("none of the 2 scans") && e.contains("A.ply"),
        "{e}"
    );
    // A malformed review file is a clear error.
    std::fs::write(&review, r#"{"decisions": {"S11": "maybe"}}"#).unwrap();
    let o = run(&[
        "bootstrap",
        s(&manifest),
        "--passes",
        "1",
        "--review",
        s(&review),
        "--out",
        s(&out),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("review.json") && e.contains("S11"),
        "{e}"
    );
}

/// Real scanner output (issue 22): a scan with 1% NaN normals, one with 2% non-finite
/// points, one with extra holes, and a metres copy (PLY `comment units: m`, landmark JSON
/// `"units": "m"`) register as the clean one does (quality within 1 percentage point; the
/// metres copy the same result), with the repairs named in the report's warnings.
#[test]
fn messy_scans_register_like_the_clean_one() {
    use bodyfit::geometry::{Mesh, Vec3};
    use bodyfit::io::ply::{write_ply, PlyWriteOptions};
    let tmp = tempfile::tempdir().unwrap();
    let d = scans().join("S02");
    let clean = bodyfit::io::read_mesh(&d.join("scan.ply")).unwrap();
    let lm = bodyfit::sensor::lnd::read_landmarks(&d.join("landmarks.json")).unwrap();
    let n = clean.len();
    let normals = clean
        .normals
        .clone()
        .unwrap_or_else(|| bodyfit::fit::segment::estimate_normals(&clean.positions).unwrap());
    let write = |name: &str, m: &Mesh, units: &str| {
        let p = tmp.path().join(name);
        if m.positions.iter().all(|q| q.iter().all(|x| x.is_finite())) {
            let o = PlyWriteOptions {
                units: units.into(),
                ..Default::default()
            };
            write_ply(&p, m, &o).unwrap();
        } else {
            // As a scanner writes it (bodyfit's writer refuses non-finite points).
            let mut t = format!(
                "ply\nformat ascii 1.0\ncomment units: {units}\nelement vertex {}\n\
                 property float x\nproperty float y\nproperty float z\n\
                 property float nx\nproperty float ny\nproperty float nz\nend_header\n",
                m.len()
            );
            for (q, v) in m.positions.iter().zip(m.normals.as_ref().unwrap()) {
                t += &format!("{} {} {} {} {} {}\n", q.x, q.y, q.z, v.x, v.y, v.z);
            }
            std::fs::write(&p, t).unwrap();
        }
        p
    };
    let base = Mesh {
        normals: Some(normals.clone()),
        faces: vec![],
        ..clean.clone()
    };
    let mut nan_normals = base.clone();
    for k in (0..n).step_by(100) {
        nan_normals.normals.as_mut().unwrap()[k] = Vec3::new(f64::NAN, f64::NAN, f64::NAN);
    }
    let mut bad_points = base.clone();
    for k in (0..n).step_by(50) {
        bad_points.positions[k] = Vec3::new(f64::NAN, 0.0, f64::INFINITY);
    }
    // Holes: every point within 60 mm of eight scan points taken along the cloud.
    let centres: Vec<Vec3> = (0..8).map(|k| base.positions[k * n / 8 + n / 16]).collect();
    let keep: Vec<usize> = (0..n)
        .filter(|&i| {
            centres
                .iter()
                .all(|c| (base.positions[i] - c).norm() > 60.0)
        })
        .collect();
    let holes = Mesh {
        positions: keep.iter().map(|&i| base.positions[i]).collect(),
        normals: Some(keep.iter().map(|&i| normals[i]).collect()),
        faces: vec![],
        colors: None,
    };
    let metres = Mesh {
        positions: base.positions.iter().map(|p| p / 1000.0).collect(),
        ..base.clone()
    };
    let lm_m = tmp.path().join("landmarks_m.json");
    let obj: serde_json::Map<String, serde_json::Value> = lm
        .iter()
        .filter_map(|(k, p)| {
            p.map(|p| {
                (
                    k.clone(),
                    serde_json::json!([p.x / 1e3, p.y / 1e3, p.z / 1e3]),
                )
            })
        })
        .collect();
    std::fs::write(
        &lm_m,
        serde_json::json!({"units": "m", "landmarks": obj}).to_string(),
    )
    .unwrap();
    let lm_mm = d.join("landmarks.json");
    let cases = [
        ("clean", write("clean.ply", &base, "mm"), lm_mm.clone()),
        (
            "nan-normals",
            write("nan_normals.ply", &nan_normals, "mm"),
            lm_mm.clone(),
        ),
        (
            "bad-points",
            write("bad_points.ply", &bad_points, "mm"),
            lm_mm.clone(),
        ),
        ("holes", write("holes.ply", &holes, "mm"), lm_mm.clone()),
        ("metres", write("metres.ply", &metres, "m"), lm_m),
    ];
    let mut got = Vec::new();
    for (name, scan, lmk) in &cases {
        let out = tmp.path().join(name);
        let o = run(&[
            "register",
            "--scan",
            s(scan),
            "--scan-landmarks",
            s(lmk),
            "--template",
            s(&Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/narrow.npz")),
            "--truth",
            s(&d.join("truth.ply")),
            "--out",
            s(&out),
        ]);
        assert!(
            o.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let r = report(&out);
        let q = r["quality"]["fraction_below_mm"]["10"].as_f64().unwrap();
        let warnings: Vec<String> = r["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|w| w.as_str().unwrap().to_string())
            .collect();
        let te = r["truth_error"]["mean_mm"].as_f64().unwrap();
        println!(
            "{name}: {:.2}% < 10 mm, true correspondence {te:.3} mm; warnings {warnings:?}",
            100.0 * q
        );
        got.push((q, r["truth_error"]["mean_mm"].as_f64().unwrap(), warnings));
    }
    // Measured (S02): clean 92.00% / 4.18 mm, NaN normals 91.98%, bad points 91.91%,
    // metres 92.02%. The holed scan's quality is scored against the holed scan (vertices
    // over a hole find no scan point: 88.9%), so it is held to the true correspondence error.
    let clean_q = got[0].0;
    for k in [1, 2, 4] {
        assert!(
            (got[k].0 - clean_q).abs() <= 0.01,
            "{}: {:.4} vs clean {clean_q:.4}",
            cases[k].0,
            got[k].0
        );
    }
    assert!(
        got[3].1 < 1.1 * got[0].1 + 0.2,
        "holes {} vs clean {}",
        got[3].1,
        got[0].1
    );
    assert!(
        got[1]
            .2
            .iter()
            .any(|w| w.contains(&format!("{} of", n.div_ceil(100))) && w.contains("normals")),
        "{:?}",
        got[1].2
    );
    assert!(
        got[2]
            .2
            .iter()
            .any(|w| w.contains(&format!("dropped {}", n.div_ceil(50)))),
        "{:?}",
        got[2].2
    );
    // The metres copy: the same registration (to the rounding of f32 metre coordinates,
    // which the iterations carry a little further).
    assert!(
        (got[4].1 - got[0].1).abs() < 0.05,
        "metres {} vs mm {}",
        got[4].1,
        got[0].1
    );
}

/// `--template-landmarks` with a model template adds to its table (issue 22): a landmark the
/// model lacks, placed on the scan too, is used; `model info` names the model's landmarks.
#[test]
fn template_landmarks_extend_a_model_template() {
    let tmp = tempfile::tempdir().unwrap();
    let d = scans().join("S03");
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/narrow.npz");
    let info = run(&["model", "info", s(&model)]);
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains("landmarks           65: Sellion,") && text.contains("Lt. Digit II"),
        "{text}"
    );
    // The scan's landmarks plus one at the true position of template vertex 3000.
    let truth = bodyfit::io::read_mesh(&d.join("truth.ply")).unwrap();
    let mut lm: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("landmarks.json")).unwrap()).unwrap();
    let p = truth.positions[3000];
    lm["landmarks"]["Extra Point"] = serde_json::json!([p.x, p.y, p.z]);
    let scan_lm = tmp.path().join("scan_landmarks.json");
    std::fs::write(&scan_lm, lm.to_string()).unwrap();
    let tpl_lm = tmp.path().join("template_landmarks.json");
    std::fs::write(&tpl_lm, r#"{"Extra Point": 3000}"#).unwrap();
    let scan = d.join("scan.ply");
    let used = |extra: bool| {
        let out = tmp.path().join(format!("reg-{extra}"));
        let mut args = vec![
            "register",
            "--scan",
            s(&scan),
            "--scan-landmarks",
            s(&scan_lm),
            "--template",
            s(&model),
            "--out",
            s(&out),
        ];
        if extra {
            args.extend(["--template-landmarks", s(&tpl_lm)]);
        }
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        report(&out)["landmarks_used"].as_u64().unwrap()
    };
    let (without, with) = (used(false), used(true));
    assert_eq!(
        with,
        without + 1,
        "landmarks used: {without} without, {with} with"
    );
    // A vertex the model does not have is a clear error naming the file.
    std::fs::write(&tpl_lm, r#"{"Extra Point": 99999}"#).unwrap();
    let o = run(&[
        "register",
        "--scan",
        s(&d.join("scan.ply")),
        "--template",
        s(&model),
        "--template-landmarks",
        s(&tpl_lm),
        "--out",
        s(&tmp.path().join("bad")),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("template_landmarks.json"),
        "{e}"
    );
}

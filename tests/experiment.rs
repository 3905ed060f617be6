//! `bodyfit experiment paper --scale small` end to end (about a minute on 2 cores; needs the
//! anny wheel, which `scripts/test.sh` fetches).

use std::process::Command;

#[test]
fn small_paper_experiment_writes_a_report_with_the_five_findings() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("exp");
    let o = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "experiment",
            "paper",
            "--scale",
            "small",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for h in [
        "## Registration",
        "## Bootstrapping",
        "## Posture normalization",
        "## Training-set size",
        "## Depth reconstruction",
        "| broad-50 | 50 |",
        "| broad-100 | 100 |",
        "## The paper's findings",
    ] {
        assert!(md.contains(h), "REPORT.md lacks {h}");
    }
    let f: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("findings.json")).unwrap()).unwrap();
    let list = f["findings"].as_array().unwrap();
    assert_eq!(list.len(), 5);
    for x in list {
        assert!(x["reproduced"].is_boolean() && !x["numbers"].as_str().unwrap().is_empty());
    }
    // The robust ones on this data: S-SCAPE initialisation, posture normalization.
    assert_eq!(list[0]["reproduced"], true, "{}", list[0]["numbers"]);
    assert_eq!(list[3]["reproduced"], true, "{}", list[3]["numbers"]);
    // The posture section's whole curves, as data and as plots linked from the report.
    let curves: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("posture_curves.json")).unwrap()).unwrap();
    let spaces = curves["spaces"].as_array().unwrap();
    assert_eq!(spaces.len(), 3);
    let gen = |i: usize, k: usize| spaces[i]["generalization_mm"][k].as_f64().unwrap();
    assert!(
        gen(1, 10) < gen(0, 10),
        "NH vs unnormalized at 10: {curves}"
    );
    for png in ["posture_generalization.png", "posture_specificity.png"] {
        assert!(
            md.contains(&format!("({png})")),
            "REPORT.md does not link {png}"
        );
        let img = image::open(out.join(png)).unwrap();
        assert!(img.width() > 100 && img.height() > 100);
    }
    // The run time is a reported figure (about 60 s alone on 2 cores), not a timed assertion:
    // under a loaded machine it varies several-fold.
    assert!(f["seconds"].as_f64().unwrap() > 0.0);
}

#[test]
fn an_unknown_section_is_a_clear_error() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_bodyfit"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "experiment",
            "paper",
            "--sections",
            "posture,nonsense",
            "--out",
            tmp.path().join("x").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("nonsense") && e.contains("registration, bootstrap, posture, depth"),
        "{e}"
    );
}

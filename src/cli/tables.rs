//! Tables printed by several commands: the truth metrics (evaluate, demo, validate).

use bodyfit::fit::truth::{mean_abs_errors, mean_errors, SurfaceStats, TruthErrors};
use bodyfit::ops::demo::DemoRow;
use bodyfit::ops::validate::ValidationReport;

pub fn print_demo_summary(rows: &[DemoRow]) {
    let mut groups: Vec<(String, usize)> = rows
        .iter()
        .map(|r| (r.model.clone(), r.components))
        .collect();
    groups.dedup();
    println!("summary (mean over subjects):");
    let w = groups.iter().map(|g| g.0.len()).max().unwrap_or(5).max(5);
    println!(
        "{:<w$}  comps  joint mm  front mm  back mm  <15mm   truth mm  seconds",
        "model"
    );
    for (m, k) in groups {
        let g: Vec<&DemoRow> = rows
            .iter()
            .filter(|r| r.model == m && r.components == k)
            .collect();
        let n = g.len().max(1) as f64;
        let avg = |f: &dyn Fn(&DemoRow) -> f64| g.iter().map(|r| f(r)).sum::<f64>() / n;
        println!(
            "{:<w$}  {:>5}  {:>8.2}  {:>8.2}  {:>7.2}  {:>5.1}%  {:>8.2}  {:>7.2}",
            m,
            k,
            avg(&|r| r.mean_mm),
            avg(&|r| r.independent_front_mean_mm),
            avg(&|r| r.independent_back_mean_mm),
            100.0 * avg(&|r| r.fraction_below_mm.get("15").copied().unwrap_or(0.0)),
            avg(&|r| r.truth_mean_mm.unwrap_or(f64::NAN)),
            avg(&|r| r.seconds)
        );
    }
}

pub fn print_truth_header() {
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "against",
        "fit->tru",
        "tru->fit",
        "p90",
        "p90'",
        "volume",
        "stature",
        "chest",
        "waist",
        "hip",
        "waist w",
        "waist d"
    );
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "truth", "mm", "mm", "mm", "mm", "%", "mm", "girth mm", "girth mm", "girth mm", "mm", "mm"
    );
}

pub fn print_truth_row(name: &str, e: &TruthErrors) {
    let s = |x: Option<SurfaceStats>| x.map_or((f64::NAN, f64::NAN), |s| (s.mean_mm, s.p90_mm));
    let (a, ap) = s(e.fit_to_truth);
    let (b, bp) = s(e.truth_to_fit);
    // A candidate without posed surfaces (none given): "-" rather than NaN.
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.2}")
        } else {
            "-".into()
        }
    };
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>+8.2} {:>+9.1} {:>+8.1} {:>+8.1} {:>+8.1} {:>+8.1} {:>+8.1}",
        name,
        f(a),
        f(b),
        f(ap),
        f(bp),
        e.volume_error_percent,
        e.stature_error_mm,
        e.chest.girth_mm,
        e.waist.girth_mm,
        e.hip.girth_mm,
        e.waist.width_mm,
        e.waist.depth_mm
    );
}

/// The demo's truth table: each subject's reconstructed body (first model and component
/// count) and the trivial baseline against the true body.
pub fn print_demo_truth(rows: &[DemoRow]) {
    let Some(first) = rows.first() else {
        return;
    };
    println!(
        "against the true body ({}, the body as reconstructed; baseline: the mean body at the true stature):",
        first.model
    );
    print_truth_header();
    let mine: Vec<&DemoRow> = rows
        .iter()
        .filter(|r| r.model == first.model && r.components == first.components)
        .collect();
    for r in &mine {
        if let Some(t) = &r.truth_metrics {
            print_truth_row(&r.id, &t.fit);
        }
    }
    let fits: Vec<&TruthErrors> = mine
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.fit))
        .collect();
    let bases: Vec<&TruthErrors> = mine
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.baseline))
        .collect();
    let (fit_mean, fit_abs) = (mean_errors(&fits), mean_abs_errors(&fits));
    let base_abs = mean_abs_errors(&bases);
    print_truth_row("mean", &fit_mean);
    print_truth_row("|mean|", &fit_abs);
    print_truth_row("baseline", &mean_errors(&bases));
    print_truth_row("|baseline|", &base_abs);
    print_measurement_errors(&fit_mean, &fit_abs, &base_abs, None);
}

/// The 13 measurements' errors against the true body (ISO 7250-1, docs/measurements.md):
/// the fit's mean absolute and mean signed error beside the trivial baseline's and,
/// where given, the floor's mean absolute error (mm).
pub fn print_measurement_errors(
    bias: &TruthErrors,
    abs: &TruthErrors,
    baseline_abs: &TruthErrors,
    floor_abs: Option<&TruthErrors>,
) {
    println!(
        "measurements against the true body (mm; signed: candidate - truth; baseline: the mean body at the true stature):"
    );
    println!(
        "{:<26} {:>9} {:>9} {:>10} {:>8}",
        "measurement", "|error|", "bias", "|baseline|", "|floor|"
    );
    let floor = floor_abs.map(|f| f.measurements.entries());
    let (e, b, base) = (
        abs.measurements.entries(),
        bias.measurements.entries(),
        baseline_abs.measurements.entries(),
    );
    for k in 0..e.len() {
        let fl = floor.map_or("-".to_string(), |f| format!("{:.1}", f[k].1));
        println!(
            "{:<26} {:>9.1} {:>+9.1} {:>10.1} {:>8}",
            e[k].0, e[k].1, b[k].1, base[k].1, fl
        );
    }
    let mean = |m: &[(&str, f64)]| m.iter().map(|x| x.1).sum::<f64>() / m.len() as f64;
    let fl = floor.map_or("-".to_string(), |f| format!("{:.1}", mean(&f)));
    println!(
        "{:<26} {:>9.1} {:>9} {:>10.1} {:>8}",
        "mean of the 13",
        mean(&e),
        "",
        mean(&base),
        fl
    );
}

pub fn print_validation(rep: &ValidationReport) {
    println!("per subject (fit against the true body):");
    println!(
        "{:<4} {:<14} {:<3} {:>6} {:>5}",
        "id", "posture", "kin", "dist m", "turn"
    );
    print_truth_header();
    for s in &rep.subjects {
        let r = &s.recording;
        let head = format!(
            "{} {} {:?} {:.2} m {:.0} deg",
            r.id,
            r.posture.name(),
            r.kinect,
            r.distance_mm / 1000.0,
            r.back_turn_deg
        );
        match (&s.result, &s.error) {
            (Some(d), _) => {
                if let Some(t) = &d.truth_metrics {
                    print_truth_row(&r.id, &t.fit);
                    println!("           {head}; paper's measure {:.2} mm", d.mean_mm);
                }
            }
            (None, e) => println!("{head}: failed: {}", e.as_deref().unwrap_or("?")),
        }
    }
    for g in rep.groups.iter().chain(rep.overall.iter()) {
        println!(
            "group {} ({} subjects; paper's measure {:.2} mm): mean signed, mean absolute, baseline absolute",
            g.group, g.subjects, g.paper_mean_mm
        );
        print_truth_row("bias", &g.fit_mean);
        print_truth_row("|error|", &g.fit_abs);
        print_truth_row("|baseline|", &g.baseline_abs);
        if let Some(o) = &g.oracle_abs {
            print_truth_row("|floor|", o);
        }
        if let Some(o) = &g.posed_oracle_abs {
            print_truth_row("|posed fl|", o);
        }
    }
    if let Some(all) = &rep.overall {
        print_measurement_errors(
            &all.fit_mean,
            &all.fit_abs,
            &all.baseline_abs,
            all.oracle_abs.as_ref(),
        );
        print_offsets(&all.fit_mean.offsets);
    }
    for g in &rep.groups {
        let trunk: Vec<String> = g
            .fit_mean
            .offsets
            .iter()
            .filter(|o| o.region == "trunk")
            .map(|o| format!("{:+.1}", o.signed_mm))
            .collect();
        if !trunk.is_empty() {
            println!("trunk, {}: {}", g.group, trunk.join(" / "));
        }
    }
}

/// The mean signed offsets of the fit from the true surface by region (rows) and view
/// (columns), mm.
fn print_offsets(offsets: &[bodyfit::fit::truth::RegionOffset]) {
    use bodyfit::fit::truth::{OFFSET_REGIONS, OFFSET_VIEWS};
    if offsets.len() != OFFSET_REGIONS.len() * OFFSET_VIEWS.len() {
        return;
    }
    println!(
        "signed offset of the fit from the true surface (mm, + outside; mean over subjects), by how the surface faces each frame's camera (facing: within 60 degrees; side: 60-90; away: beyond 90); the trunk's by posture group below:"
    );
    println!(
        "{:<8} {:>9} {:>9} {:>9}",
        "region", "facing", "side", "away"
    );
    for (r, row) in OFFSET_REGIONS
        .iter()
        .zip(offsets.chunks(OFFSET_VIEWS.len()))
    {
        let cell: Vec<String> = row
            .iter()
            .map(|o| format!("{:>+9.1}", o.signed_mm))
            .collect();
        println!("{r:<8} {}", cell.join(" "));
    }
}

//! `bodyfit evaluate`: the paper's measure against the laser-scan fit, and the truth metrics.

use super::tables::{print_truth_header, print_truth_row};
use bodyfit::ops::evaluate::{evaluate, EvalInputs};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A directory written by `reconstruct`.
    #[arg(long)]
    pub fit: PathBuf,
    /// The laser scan (PLY/OBJ points with normals, mm).
    #[arg(long)]
    pub scan: PathBuf,
    /// Its landmarks (CAESAR .lnd or JSON).
    #[arg(long)]
    pub scan_landmarks: Option<PathBuf>,
    /// The true body in the model's topology in its standard posture (e.g. a fixture's
    /// truth_rest.ply): also report the errors against it (per vertex; surface distance
    /// both ways against truth_front.ply and truth_back.ply when they lie beside it,
    /// volume, stature, torso sections, measurements, each beside the trivial baseline).
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// Model (default: the one named in the fit's params.json).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Components of the paper's per-vertex comparison with the laser-scan fit (the first
    /// K of the fit; default: as reconstructed). The truth metrics are of the body as
    /// reconstructed.
    #[arg(long)]
    pub components: Option<usize>,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let r = evaluate(&EvalInputs {
        fit: a.fit,
        scan: a.scan,
        scan_landmarks: a.scan_landmarks,
        truth: a.truth,
        model: a.model,
        components: a.components,
        out: a.out.clone(),
    })?;
    println!(
        "mean {:.2} mm, median {:.2} mm, p90 {:.2} mm against the laser-scan fit",
        r.stats.mean_mm, r.stats.median_mm, r.stats.p90_mm
    );
    println!(
        "fraction below (mm): {}",
        serde_json::to_string(&r.stats.fraction_below_mm).unwrap_or_default()
    );
    if let Some(t) = &r.truth {
        println!(
            "against the true body: mean {:.2} mm per vertex (standard posture)",
            t.mean_mm
        );
    }
    if let Some(t) = &r.truth_metrics {
        print_truth_header();
        print_truth_row("fit", &t.fit);
        print_truth_row("baseline", &t.baseline);
    }
    println!("wrote {}", a.out.display());
    Ok(())
}

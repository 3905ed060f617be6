//! `bodyfit bootstrap`: passes of registration, review and learning a new space.

use bodyfit::ops::bootstrap::{bootstrap, BootstrapInputs};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Manifest of the scans (SCAN [LANDMARKS] [TRUTH] per line).
    pub manifest: PathBuf,
    /// The model initialising the first pass.
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
    pub init_model: PathBuf,
    #[arg(long, default_value_t = 5)]
    pub passes: usize,
    /// Review decisions ({"decisions": {"S01": "accept"|"reject"|"skip"}}); scans without
    /// one are decided by the thresholds.
    #[arg(long)]
    pub review: Option<PathBuf>,
    /// Automatic acceptance: fraction of vertices below 10 mm at least this.
    #[arg(long, default_value_t = 0.85)]
    pub min_quality: f64,
    /// Automatic acceptance: mean landmark residual at most this (mm).
    #[arg(long, default_value_t = 30.0)]
    pub max_landmark_mm: f64,
    #[command(flatten)]
    pub opts: super::common::RegisterArgs,
    #[arg(long)]
    pub jobs: Option<usize>,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    println!(
        "{:>4} {:>9} {:>9} {:>9} {:>11} {:>11} {:>14}",
        "pass", "scans", "accepted", "<10mm %", "quality mm", "truth mm", "model comps"
    );
    let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
    bootstrap(
        &BootstrapInputs {
            manifest: a.manifest,
            init_model: a.init_model,
            passes: a.passes,
            review: a.review,
            min_quality: a.min_quality,
            max_landmark_mm: a.max_landmark_mm,
            options: a.opts.options(),
            units: a.opts.units,
            jobs: a.jobs,
            out: a.out.clone(),
        },
        &super::progress::CliProgress::new(),
        &|p| {
            println!(
                "{:>4} {:>9} {:>9} {:>9.1} {:>11.2} {:>11.2} {:>14}",
                p.pass,
                p.scans,
                p.accepted,
                100.0 * nan(p.below_10mm_mean),
                nan(p.quality_mean_mm),
                nan(p.truth_mean_mm),
                p.components_learned
            )
        },
    )?;
    println!("wrote {}", a.out.display());
    Ok(())
}

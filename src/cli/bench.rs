//! `bodyfit bench`: release-mode benchmarks of the hot paths.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Fewer repetitions.
    #[arg(long)]
    pub quick: bool,
    /// Only the groups whose name contains this: model, solvers, sensors, registration,
    /// protocol, viewer.
    #[arg(long)]
    pub only: Option<String>,
    /// Also write the results as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    bodyfit::bench::check_only(a.only.as_deref())?;
    let r = bodyfit::bench::run(a.quick, a.only.as_deref());
    for s in &r.skipped {
        eprintln!("bench: {s}");
    }
    println!(
        "bodyfit bench: {} profile, {} cores on the machine, {} thread used",
        r.profile, r.cores, r.threads_used
    );
    println!(
        "{:<70} {:>6} {:>10} {:>10} {:>10}",
        "case", "reps", "median ms", "min ms", "max ms"
    );
    for b in &r.results {
        println!(
            "{:<70} {:>6} {:>10.3} {:>10.3} {:>10.3}",
            b.name, b.reps, b.median_ms, b.min_ms, b.max_ms
        );
    }
    if let Some(p) = &a.json {
        bodyfit::io::atomic::write_json_atomic(p, &r)?;
    }
    Ok(())
}

//! `bodyfit register-batch`: every scan of a manifest, parallel and resumable.

use bodyfit::ops::register::{register_batch, BatchInputs};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    pub manifest: PathBuf,
    #[command(flatten)]
    pub template: super::common::TemplateArgs,
    #[command(flatten)]
    pub opts: super::common::RegisterArgs,
    /// Parallel registrations (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Only items with index % N == K (0-based), for scheduler array jobs.
    #[arg(long)]
    pub shard: Option<bodyfit::register::batch::Shard>,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let r = register_batch(
        &BatchInputs {
            manifest: a.manifest,
            template: a.template.template,
            template_landmarks: a.template.template_landmarks,
            options: a.opts.options(),
            units: a.opts.units,
            jobs: a.jobs,
            shard: a.shard,
            out: a.out,
        },
        &super::progress::CliProgress::new(),
    )?;
    print!("{}", r.table);
    if r.failed > 0 {
        eprintln!(
            "{} of {} item(s) failed (see their error.txt); a re-run retries them",
            r.failed,
            r.outcomes.len()
        );
        return Err(bodyfit::Error::Invalid(format!(
            "{} item(s) failed",
            r.failed
        )));
    }
    Ok(())
}

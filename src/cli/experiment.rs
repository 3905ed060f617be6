//! `bodyfit experiment paper`: the paper's experiments, with REPORT.md.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Which experiment set: paper.
    #[arg(value_parser = ["paper"])]
    pub which: String,
    /// small (a few minutes on 2 cores) or full.
    #[arg(long, default_value = "small")]
    pub scale: String,
    /// Sections to run: all, or a comma-separated subset of registration, bootstrap,
    /// posture, depth (depth includes the training-set size study).
    #[arg(long, default_value = "all")]
    pub sections: String,
    #[arg(long, default_value = "fixtures")]
    pub fixtures: PathBuf,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let r = bodyfit::ops::experiment::run(
        &a.scale,
        &a.sections,
        &a.fixtures,
        &a.wheel.path(),
        &a.out,
        &super::progress::CliProgress::new(),
    )?;
    print!("{}", r.markdown);
    Ok(())
}

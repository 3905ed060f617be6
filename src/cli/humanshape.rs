//! `bodyfit import-humanshape` and `export-humanshape`: the authors' release layout.

use bodyfit::model::{self, humanshape};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct ImportArgs {
    /// The release's model directory.
    dir: PathBuf,
    /// Output model file (.npz).
    #[arg(short, long)]
    out: PathBuf,
}

#[derive(clap::Args)]
pub struct ExportArgs {
    /// Model file (.npz).
    model: PathBuf,
    /// Output directory.
    #[arg(short, long)]
    out: PathBuf,
}

pub fn run_import(a: ImportArgs) -> bodyfit::Result<()> {
    let m = humanshape::import_humanshape(&a.dir)?;
    model::write_model(&a.out, &m)?;
    println!(
        "imported {} -> {} ({} vertices, {} components, {} joints)",
        a.dir.display(),
        a.out.display(),
        m.n_vertices(),
        m.n_components(),
        m.n_joints()
    );
    Ok(())
}

pub fn run_export(a: ExportArgs) -> bodyfit::Result<()> {
    let m = model::read_model(&a.model)?;
    humanshape::export_humanshape(&m, &a.out)?;
    println!("wrote {}", a.out.display());
    Ok(())
}

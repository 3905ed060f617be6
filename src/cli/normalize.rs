//! `bodyfit normalize`: posture normalization (NH, WSX) of registered meshes.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Registered meshes in the model's topology (PLY/OBJ, mm).
    pub meshes: Vec<PathBuf>,
    /// nh (skeleton fit, inverse skinning, Laplacian repair of the joint regions); wsx (the
    /// model's mean takes each mesh's per-triangle stretches, i.e. its shape in the mean's
    /// posture); wsx-laplacian (the same with localized Laplacian coordinates).
    #[arg(long, value_enum, default_value = "nh")]
    pub method: bodyfit::ops::population::NormalizeMethod,
    /// The model: its skeleton, weights, joint regressor and shape space.
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
    pub model: PathBuf,
    /// Output directory: one normalized mesh per input, same file name.
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let notes = bodyfit::ops::population::normalize(&a.meshes, a.method, &a.model, &a.out, &|n| {
        println!(
            "{} -> {} ({})",
            n.input.display(),
            n.output.display(),
            n.what
        )
    })?;
    for n in notes {
        eprintln!("note: {n}");
    }
    Ok(())
}

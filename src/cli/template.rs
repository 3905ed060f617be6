//! `bodyfit template`: the registration template as a pose-only model.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Output model file (.npz).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Also write the report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Vertex count (default 6,500: the project's template; others for scaling studies).
    #[arg(long)]
    pub vertices: Option<usize>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let mut g = a.wheel.generator()?;
    let r = bodyfit::ops::population::template(&mut g, &a.out, a.report.as_deref(), a.vertices)?;
    println!(
        "template: {} vertices, {} triangles (closed, manifold), {} landmarks",
        r.vertices,
        r.triangles,
        r.landmarks.len()
    );
    println!(
        "template vertices to the full body: max {:.4} mm",
        r.template_to_body_max_mm
    );
    println!(
        "full body to the template surface: mean {:.3} mm, max (Hausdorff) {:.3} mm",
        r.body_to_template_mean_mm, r.hausdorff_mm
    );
    println!("wrote {}", a.out.display());
    Ok(())
}

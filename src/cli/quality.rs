//! `bodyfit quality`: the paper's quality measure of any registration against its scan.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The registered mesh (any topology, triangles needed for normals), mm.
    #[arg(long)]
    pub registered: PathBuf,
    /// The scan (points with normals), see --units.
    #[arg(long)]
    pub scan: PathBuf,
    #[arg(long, value_enum, default_value = "auto")]
    pub units: bodyfit::io::units::Units,
    /// Write quality.json and quality.csv (per-vertex distances) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let (q, notes) =
        bodyfit::ops::register::quality_of(&a.registered, &a.scan, a.units, a.out.as_deref())?;
    for n in &notes {
        eprintln!("note: {n}");
    }
    println!(
        "{}: {} vertices, {:.1}% counted; below 5/10/15/20/30/50 mm: {}; mean {:.2} mm",
        a.registered.display(),
        q.vertices,
        100.0 * q.counted_fraction,
        ["5", "10", "15", "20", "30", "50"]
            .iter()
            .map(|k| format!("{:.1}%", 100.0 * q.fraction_below_mm[*k]))
            .collect::<Vec<_>>()
            .join(" / "),
        q.mean_mm
    );
    if let Some(dir) = &a.out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}

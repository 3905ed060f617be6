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
    /// The template whose regions (body, head, hands, feet) label the registered vertices,
    /// for the per-region figures; used when the registration has its topology.
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
    pub template: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let (q, notes) = bodyfit::ops::register::quality_of(
        &a.registered,
        &a.scan,
        a.units,
        Some(&a.template),
        a.out.as_deref(),
    )?;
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
    super::common::print_regions(&q);
    if let Some(dir) = &a.out {
        println!("wrote {}", dir.display());
    }
    Ok(())
}

//! `bodyfit measure`: ISO 7250-1 measurements of a body in the template topology.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// A reconstruct or register result directory, a mesh in the template topology, or a
    /// model .npz (its mean).
    pub path: PathBuf,
    /// Model (default: the one a reconstruct result names, else the broad fixture model).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Write measurements.json here too.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a picture of the body with the measured curves (PNG).
    #[arg(long)]
    pub picture: Option<PathBuf>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let input = bodyfit::ops::measure::body_at(
        &a.path,
        a.model.as_deref(),
        std::path::Path::new(bodyfit::model::file::DEFAULT_MODEL),
    )?;
    for n in &input.notes {
        eprintln!("warning: {n}");
    }
    let (body_model, body) = (input.model, input.positions);
    let top = bodyfit::measure::Topology::of(&body_model);
    let m = bodyfit::measure::measure(&top, &body)?;
    let ansur = bodyfit::measure::measure_ansur(&top, &body, &m)?;
    if let Some(p) = &a.picture {
        bodyfit::render::pictures::measurement_picture(
            &body_model,
            &body,
            &m.lines,
            "measurements, iso 7250-1 (mm)",
        )
        .write_png(p)?;
        println!("wrote {}", p.display());
    }
    for (name, v) in m.measurements.entries() {
        println!("{:<26} {:>8.1} mm", name.trim_end_matches("_mm"), v);
    }
    for (name, s) in [
        ("chest", &m.sections.chest),
        ("waist", &m.sections.waist),
        ("hip", &m.sections.hip),
    ] {
        println!(
            "{name:<5} section at {:>6.1} mm: width {:>6.1} mm, depth {:>6.1} mm",
            s.height_mm, s.width_mm, s.depth_mm
        );
    }
    println!(
        "ansur ({}):",
        if top.omphalion.is_some() {
            "waist at the navel"
        } else {
            "no navel found: waist at the iliac crest"
        }
    );
    for (name, v) in ansur.entries() {
        println!("  {name:<24} {v:>8.1} mm");
    }
    println!(
        "  {:<24} {:>8.1} L\n  {:<24} {:>8.1} kg ({} kg/L)\n  {:<24} {:>8.1} kg/m2",
        "volume",
        ansur.volume_l,
        "mass",
        ansur.mass_kg,
        bodyfit::measure::BODY_DENSITY_KG_PER_L,
        "bmi",
        ansur.bmi
    );
    if let Some(j) = &a.json {
        bodyfit::ops::measure::write_measurements(j, &m, &ansur)?;
        println!("wrote {}", j.display());
    }
    Ok(())
}

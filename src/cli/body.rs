//! `bodyfit body`: one MakeHuman body from phenotype parameters.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// 0 male .. 1 female.
    #[arg(long, default_value_t = 0.0)]
    pub gender: f64,
    /// Age in years (mapped with MakeHuman's nominal anchors).
    #[arg(long, default_value_t = 30.0)]
    pub age_years: f64,
    /// Muscle, 0 min .. 0.5 average .. 1 max.
    #[arg(long, default_value_t = 0.5)]
    pub muscle: f64,
    /// Weight, 0 min .. 0.5 average .. 1 max.
    #[arg(long, default_value_t = 0.5)]
    pub weight: f64,
    /// Proportions, 0 ideal .. 1 uncommon.
    #[arg(long, default_value_t = 0.5)]
    pub proportions: f64,
    /// Target stature in mm (the height parameter is solved for it).
    #[arg(long, default_value_t = 1756.0)]
    pub stature_mm: f64,
    /// Write the template-topology version (about 6,500 vertices) instead of the full body.
    #[arg(long)]
    pub template: bool,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Output mesh (.ply or .obj, mm, z up).
    #[arg(short, long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    // MakeHuman's age anchors run from 1 (baby) to 90 years; age_parameter would clamp.
    if !(1.0..=90.0).contains(&a.age_years) {
        return Err(bodyfit::Error::invalid(format!(
            "--age-years {}: MakeHuman's bodies are 1 to 90 years old",
            a.age_years
        )));
    }
    let ph = bodyfit::makehuman::body::Phenotype {
        gender: a.gender,
        age: bodyfit::makehuman::body::age_parameter(a.age_years),
        muscle: a.muscle,
        weight: a.weight,
        height: 0.5,
        proportions: a.proportions,
        race: [1.0 / 3.0; 3],
    };
    let g = a.wheel.generator()?;
    let b = bodyfit::ops::population::body(&g, ph, a.stature_mm, a.template, &a.out)?;
    println!(
        "wrote {} ({} vertices, stature {:.1} mm, height parameter {:.3})",
        a.out.display(),
        b.vertices,
        b.stature_mm,
        b.height_parameter
    );
    Ok(())
}

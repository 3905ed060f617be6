//! `bodyfit validate`: the main job on generated subjects nothing was tuned on.

use super::tables::print_validation;
use bodyfit::ops::validate::{run_validate, ValidateOptions};
use bodyfit::population::posture::Posture;
use std::path::PathBuf;

fn parse_posture(name: &str) -> Result<Posture, String> {
    Posture::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = Posture::ALL.iter().map(|p| p.name()).collect();
        format!("unknown posture {name:?}; one of {}", names.join(", "))
    })
}

#[derive(clap::Args)]
pub struct Args {
    /// Number of subjects (postures in turn: a-pose, arms-down, hands-on-hips,
    /// arms-forward, feet-apart).
    #[arg(long, default_value_t = 30)]
    pub n: usize,
    /// Population seed.
    #[arg(long, default_value_t = bodyfit::ops::validate::VALIDATION_SEED)]
    pub seed: u64,
    /// Model: a .npz file, or builtin:broad / builtin:narrow (compiled in).
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
    pub model: PathBuf,
    /// Use the 14 landmarks recorded on each frame.
    #[arg(long)]
    pub landmarks: bool,
    /// Shape components the fits run with (at most the model's; the result keeps them all),
    /// as `reconstruct --fit-components`.
    #[arg(long, default_value_t = bodyfit::fit::reconstruct::FIT_COMPONENTS)]
    pub fit_components: usize,
    /// Every subject in this posture (a-pose, arms-down, hands-on-hips, arms-forward,
    /// feet-apart) instead of the five in turn: the same people, sensors and distances.
    #[arg(long, value_parser = parse_posture)]
    pub posture: Option<Posture>,
    /// Record with the sensor made exact: true depths, no lateral noise, no flying pixels
    /// or dropouts, its range, grazing limit and shadows kept (what the sensor's noise
    /// costs: the same subjects otherwise).
    #[arg(long)]
    pub exact_sensor: bool,
    /// Where the subjects come from: ansur-heldout (real adults of ANSUR II that no space
    /// was learned from; the default since builtin:broad is learned from the other ANSUR
    /// people) or broad (the generated population); ansur and ansur-narrow also work.
    #[arg(long, default_value = "ansur-heldout")]
    pub population: bodyfit::population::sampler::Population,
    /// Displace each true body along its normals by a smooth random field of this scale
    /// (mm): bodies no MakeHuman space spans (10: a few mm to a few cm).
    #[arg(long, default_value_t = 0.0)]
    pub displace_mm: f64,
    /// Fit each subject's person points as segmented point clouds (PLY, camera frame, mm,
    /// their pixel grid recovered from the points) instead of its depth frames: the same
    /// people and recordings.
    #[arg(long)]
    pub clouds: bool,
    /// Zero each frame outside its person mask before the fit: frames with their
    /// background removed (no floor in view), the same people and recordings.
    #[arg(long)]
    pub background_removed: bool,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    #[arg(long, default_value = "target/validate")]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let g = a.wheel.generator()?;
    let t0 = std::time::Instant::now();
    let rep = run_validate(
        &g,
        &ValidateOptions {
            n: a.n,
            seed: a.seed,
            model: a.model,
            landmarks: a.landmarks,
            fit_components: a.fit_components,
            posture: a.posture,
            exact_sensor: a.exact_sensor,
            population: a.population,
            displacement_mm: a.displace_mm,
            clouds: a.clouds,
            background_removed: a.background_removed,
            out: a.out.clone(),
        },
        &super::progress::CliProgress::new(),
    )?;
    print_validation(&rep);
    println!(
        "{} subjects in {:.1} s; wrote {}",
        rep.subjects.len(),
        t0.elapsed().as_secs_f64(),
        a.out.join("validation.json").display()
    );
    Ok(())
}

//! `bodyfit learn`: a space from a generated population or registered meshes.

use bodyfit::ops::population::{learn, LearnFrom};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Registered meshes (all in the template's topology).
    pub meshes: Vec<PathBuf>,
    /// A model whose topology, rig, landmarks and regions the meshes share.
    #[arg(long)]
    pub template_model: Option<PathBuf>,
    /// Learn from a generated population instead: broad or narrow.
    #[arg(long)]
    pub population: Option<bodyfit::population::sampler::Population>,
    /// Number of bodies sampled.
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    /// Seed of the population.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Shape components kept.
    #[arg(long, default_value_t = 50)]
    pub components: usize,
    /// Learn from the bodies in their sampled postures instead of the common rest
    /// posture (an unnormalized space: posture variation leaks into the shape space).
    #[arg(long)]
    pub posed: bool,
    /// With --population (rest posture): learn a joint regressor from the rig's joint
    /// centres instead of the min-weight rule (joint error 31 -> 2-4 mm; stored in the
    /// model file).
    #[arg(long)]
    pub learn_joints: bool,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Output model file (.npz).
    #[arg(short, long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let progress = super::progress::CliProgress::new();
    let g;
    let from = match (a.population, a.meshes.is_empty(), &a.template_model) {
        (Some(kind), true, _) => {
            g = a.wheel.generator()?;
            LearnFrom::Population {
                g: &g,
                kind,
                n: a.n,
                seed: a.seed,
                posed: a.posed,
                learn_joints: a.learn_joints,
            }
        }
        (None, false, Some(tm)) => LearnFrom::Meshes {
            meshes: &a.meshes,
            template_model: tm,
        },
        (None, false, None) => {
            return Err(bodyfit::Error::invalid(
                "learning from meshes needs --template-model (topology, rig, landmarks)",
            ))
        }
        (Some(_), false, _) => {
            return Err(bodyfit::Error::invalid(
                "give either meshes or --population, not both",
            ))
        }
        (None, true, _) => {
            return Err(bodyfit::Error::invalid(
                "nothing to learn from: give meshes (with --template-model) or --population",
            ))
        }
    };
    let r = learn(from, a.components, &a.out, &progress)?;
    if let (Some(after), Some(before)) = (r.joint_error_mm, r.joint_error_min_weight_mm) {
        println!(
            "joint regressor learned from the rig joints: mean joint error {after:.2} mm (min-weight rule {before:.2} mm)"
        );
    }
    println!(
        "learned {} from {} meshes: {} components, {:.1}% of the variance in 10, {:.1} s",
        a.out.display(),
        r.meshes,
        r.components,
        100.0 * r.explained_10,
        r.seconds
    );
    Ok(())
}

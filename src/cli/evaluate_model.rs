//! `bodyfit evaluate-model`: compactness, leave-one-out generalization, specificity.

use bodyfit::ops::population::{evaluate_model, StatsData};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    pub model: PathBuf,
    /// Meshes in the model's topology (PLY/OBJ files in this directory), mm.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Or a generated population (rest posture): broad or narrow.
    #[arg(long)]
    pub population: Option<bodyfit::population::sampler::Population>,
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest number of components in the curves.
    #[arg(long, default_value_t = 50)]
    pub max_k: usize,
    /// Random shapes for specificity.
    #[arg(long, default_value_t = 10000)]
    pub samples: usize,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let g;
    let data = match (&a.data, a.population) {
        (Some(dir), None) => StatsData::Dir(dir),
        (None, Some(kind)) => {
            g = a.wheel.generator()?;
            StatsData::Population {
                g: &g,
                kind,
                n: a.n,
            }
        }
        _ => {
            return Err(bodyfit::Error::invalid(
                "give exactly one of --data DIR or --population",
            ))
        }
    };
    let progress = super::progress::CliProgress::new();
    let s = evaluate_model(
        &a.model, data, a.seed, a.max_k, a.samples, &a.out, &progress,
    )?;
    println!(
        "{} meshes, model {} ({} components)",
        s.meshes,
        a.model.display(),
        s.compactness.len()
    );
    println!(
        "{:>4} {:>14} {:>18} {:>16}",
        "k", "compactness %", "generalization mm", "specificity mm"
    );
    let (comp, gen, spec) = (&s.compactness, &s.generalization_mm, &s.specificity_mm);
    for k in [1usize, 2, 3, 5, 10, 15, 20, 30, 40, 50] {
        if k <= gen.len().saturating_sub(1) || k <= spec.len() {
            println!(
                "{k:>4} {:>14} {:>18} {:>16}",
                comp.get(k - 1)
                    .map(|c| format!("{:.1}", 100.0 * c))
                    .unwrap_or("-".into()),
                gen.get(k).map(|g| format!("{g:.3}")).unwrap_or("-".into()),
                spec.get(k - 1)
                    .map(|s| format!("{s:.3}"))
                    .unwrap_or("-".into()),
            );
        }
    }
    println!(
        "leave-one-out over {} meshes: {:.1} s; specificity, {} samples: {:.1} s",
        s.meshes, s.seconds.generalization, a.samples, s.seconds.specificity
    );
    println!("wrote {}", a.out.display());
    Ok(())
}

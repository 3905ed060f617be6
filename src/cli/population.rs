//! `bodyfit population`: sample a population; statures by sex and a histogram.

use bodyfit::population::sampler::stature_stats;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// broad, narrow (generated), ansur (the solved ANSUR II people, the default space's
    /// population), ansur-narrow (its 20-30-year-olds of middle build) or ansur-heldout
    /// (every fifth solved person, in no space's training).
    #[arg(long, default_value = "broad")]
    pub kind: bodyfit::population::sampler::Population,
    #[arg(long, default_value_t = 1000)]
    pub n: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Write subjects.json and meshes/ID.ply (template topology, posed, mm) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let (kind, n, seed) = (a.kind, a.n, a.seed);
    let g = a.wheel.generator()?;
    let p = bodyfit::ops::population::population(&g, kind, n, seed, a.out.as_deref())?;
    let (subjects, statures) = (&p.subjects, &p.statures_mm);
    println!("{kind:?} population, n = {n}, seed {seed}; target stature: men 1756 ± 69 mm, women 1628 ± 64 mm (ANSUR II)");
    for (sex, count, mean, sd) in stature_stats(subjects, statures) {
        println!("{sex:<7} n = {count:<5} stature {mean:.0} ± {sd:.0} mm");
    }
    let step = (n / 200).max(1);
    println!("stature histogram (mm): men 'M', women 'F', one mark per {step} subjects");
    for lo in (1400..2100).step_by(25) {
        let count = |sex: &str| {
            subjects
                .iter()
                .zip(statures)
                .filter(|(s, &h)| s.sex == sex && h >= lo as f64 && h < lo as f64 + 25.0)
                .count()
        };
        let (m, f) = (count("male"), count("female"));
        if m + f > 0 {
            println!(
                "{lo}-{} {:>4} {:>4} {}{}",
                lo + 25,
                m,
                f,
                "M".repeat(m.div_ceil(step)),
                "F".repeat(f.div_ceil(step))
            );
        }
    }
    if let Some(dir) = &a.out {
        println!("wrote {} subjects to {}", subjects.len(), dir.display());
    }
    Ok(())
}

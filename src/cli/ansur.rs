//! `bodyfit ansur`: bodies (a generated population, or a shape space's random draws)
//! measured by ANSUR II's definitions against the survey's real adults (`compare`), and
//! MakeHuman parameters solved for each surveyed person (`solve`).

use bodyfit::ops::ansur::{compare, AnsurComparison, Bodies};
use bodyfit::population::ansur::AnsurTable;
use std::path::{Path, PathBuf};

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub cmd: Cmd,
}

#[derive(clap::Subcommand)]
pub enum Cmd {
    /// Measure bodies by ANSUR's definitions and compare them with the survey, per sex and
    /// with the sexes weighted equally.
    Compare(CompareArgs),
    /// Solve the MakeHuman parameters of surveyed people so that their bodies measure as
    /// they did (parallel, resumable, shardable).
    Solve(SolveArgs),
}

#[derive(clap::Args)]
pub struct CompareArgs {
    /// Compare a generated population (broad or narrow; needs the anny wheel).
    #[arg(long, conflicts_with = "space")]
    pub population: Option<bodyfit::population::sampler::Population>,
    /// Compare bodies drawn from this shape space (every coefficient N(0, 1) s.d.): a
    /// model .npz or builtin:broad / builtin:narrow.
    #[arg(long)]
    pub space: Option<PathBuf>,
    /// How many bodies.
    #[arg(long, default_value_t = 300)]
    pub n: usize,
    #[arg(long, default_value_t = 99)]
    pub seed: u64,
    /// The ANSUR table: builtin:ansur2 (the committed columns) or the survey's own CSV
    /// files, one per sex.
    #[arg(long, default_value = bodyfit::population::ansur::BUILTIN_NAME)]
    pub table: Vec<PathBuf>,
    /// Model whose topology measures a population (default builtin:broad).
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
    pub model: PathBuf,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Write the comparison and every body's measurements here (JSON).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    match a.cmd {
        Cmd::Compare(c) => run_compare(c),
        Cmd::Solve(s) => run_solve(s),
    }
}

/// The ANSUR tables named, as one (the survey's files come one per sex).
fn read_tables(paths: &[PathBuf]) -> bodyfit::Result<AnsurTable> {
    let mut table = AnsurTable::read(&paths[0])?;
    for t in &paths[1..] {
        let more = AnsurTable::read(t)?;
        if more.columns != table.columns {
            return Err(bodyfit::Error::invalid(format!(
                "{}: other columns than {}",
                t.display(),
                paths[0].display()
            )));
        }
        table.people.extend(more.people);
    }
    Ok(table)
}

fn run_compare(a: CompareArgs) -> bodyfit::Result<()> {
    if a.n < 2 {
        return Err(bodyfit::Error::invalid(format!(
            "--n {}: a comparison of means and spreads needs at least 2 bodies",
            a.n
        )));
    }
    let table = read_tables(&a.table)?;
    let progress = super::progress::CliProgress::new();
    let report = match (&a.population, &a.space) {
        (Some(kind), _) => {
            let g = a.wheel.generator()?;
            let model = bodyfit::model::read_model(&a.model)?;
            let source = format!("population {kind:?}, n {}, seed {}", a.n, a.seed);
            let bodies = Bodies::Population {
                g: &g,
                kind: *kind,
                n: a.n,
                seed: a.seed,
            };
            compare(&model, &bodies, &source, &table, &progress)?
        }
        (None, Some(space)) => {
            let model = bodyfit::model::read_model(space)?;
            let source = format!("space {}, n {}, seed {}", space.display(), a.n, a.seed);
            let bodies = Bodies::Space {
                n: a.n,
                seed: a.seed,
            };
            compare(&model, &bodies, &source, &table, &progress)?
        }
        (None, None) => {
            return Err(bodyfit::Error::invalid(
                "say what to compare: --population broad|narrow or --space MODEL",
            ))
        }
    };
    print_report(&report);
    if let Some(j) = &a.json {
        bodyfit::io::atomic::write_json_atomic(j, &report)?;
        println!("wrote {}", j.display());
    }
    Ok(())
}

fn print_report(r: &AnsurComparison) {
    println!(
        "{} against ANSUR II (mass = volume x {} kg/L)",
        r.source, r.density_kg_per_l
    );
    for g in &r.groups {
        println!(
            "\n{} (n {}; ANSUR n {})\n{:<24} {:>9} {:>8} {:>9} {:>8} {:>8} {:>6}",
            g.group, g.n, g.ansur_n, "measurement", "mean", "sd", "ANSUR", "sd", "diff %", "sd x"
        );
        for c in &g.columns {
            println!(
                "{:<24} {:>9.1} {:>8.1} {:>9.1} {:>8.1} {:>+8.1} {:>6.2}  {}",
                c.column,
                c.mean,
                c.sd,
                c.ansur_mean,
                c.ansur_sd,
                c.mean_diff_pct,
                c.sd_ratio,
                c.unit
            );
        }
        for c in &g.correlations {
            println!("r({}, {}) {:.2} (ANSUR {:.2})", c.a, c.b, c.r, c.ansur_r);
        }
    }
}

#[derive(clap::Args)]
pub struct SolveArgs {
    /// The ANSUR table (see `compare`).
    #[arg(long, default_value = bodyfit::population::ansur::BUILTIN_NAME)]
    pub table: Vec<PathBuf>,
    /// Solve every K-th person of the table (table order: men, then women).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// At most N people (after --every); 0: all.
    #[arg(long, default_value_t = 0)]
    pub limit: usize,
    /// Only people with index % N == K among those chosen (0-based), for array jobs.
    #[arg(long)]
    pub shard: Option<bodyfit::register::batch::Shard>,
    /// Levenberg-Marquardt iterations at most.
    #[arg(long, default_value_t = 12)]
    pub iterations: usize,
    /// Threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Model whose topology measures (default builtin:broad: the template's).
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
    pub model: PathBuf,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Output directory: people/ID.json per person, solved.json, summary.json.
    #[arg(long)]
    pub out: PathBuf,
}

fn run_solve(a: SolveArgs) -> bodyfit::Result<()> {
    let table = read_tables(&a.table)?;
    let g = a.wheel.generator()?;
    let model = bodyfit::model::read_model(&a.model)?;
    let top = bodyfit::measure::Topology::of(&model);
    let solver = bodyfit::population::calibrate::Solver::new(&g.assets, &g.template, top)?;
    let opts = bodyfit::ops::ansur::SolveBatchOptions {
        every: a.every,
        limit: a.limit,
        shard: a.shard,
        solve: bodyfit::population::calibrate::SolveOptions {
            iterations: a.iterations,
        },
    };
    let progress = super::progress::CliProgress::new();
    let run = || bodyfit::ops::ansur::solve_batch(&solver, &table, &opts, &a.out, &progress);
    let s = match a.jobs {
        Some(j) => rayon::ThreadPoolBuilder::new()
            .num_threads(j.max(1))
            .build()
            .map_err(|e| bodyfit::Error::invalid(format!("--jobs {j}: {e}")))?
            .install(run)?,
        None => run()?,
    };
    print_residuals(&s, &a.out);
    Ok(())
}

fn print_residuals(s: &bodyfit::ops::ansur::SolveSummary, out: &Path) {
    println!(
        "{} people solved ({} failed in this run, {:.0} s); residual = solved body - ANSUR",
        s.solved,
        s.failed.len(),
        s.seconds
    );
    println!(
        "{:<24} {:>12} {:>12} {:>8} {:>8}",
        "column", "median men", "median women", "p90", "bias"
    );
    for r in &s.residuals {
        println!(
            "{:<24} {:>12.1} {:>12.1} {:>8.1} {:>+8.1}  {}",
            r.column, r.median_abs_male, r.median_abs_female, r.p90_abs, r.bias, r.unit
        );
    }
    println!(
        "mass: median |residual| {:.2}% (men), {:.2}% (women)",
        s.mass_pct_median_abs_male, s.mass_pct_median_abs_female
    );
    for (id, e) in &s.failed {
        println!("FAILED {id}: {e}");
    }
    println!("wrote {}", out.display());
}

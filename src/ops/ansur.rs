//! `ansur`: bodies measured by ANSUR II's definitions against the survey's real adults, per
//! sex and with the sexes weighted equally: each measurement's mean and s.d., mass, BMI and
//! the correlations that make a body population look like people (chest with waist, waist
//! with hips, stature with mass).

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::measure::{measure, measure_ansur, AnsurMeasurements, Topology};
use crate::model::SScape;
use crate::population::ansur::{AnsurTable, Sex};
use crate::population::dataset::Generator;
use crate::population::sampler::{sample, Population};
use crate::progress::Progress;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// The bodies to compare.
pub enum Bodies<'a> {
    /// A generated population (template topology, rest posture), measured with `model`'s
    /// topology (landmarks, parts).
    Population {
        g: &'a Generator,
        kind: Population,
        n: usize,
        seed: u64,
    },
    /// Bodies drawn from a shape space: every coefficient N(0, 1) s.d., standard posture.
    Space { n: usize, seed: u64 },
}

/// One measured body.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MeasuredBody {
    pub id: String,
    /// "male" or "female"; None for a body drawn from a space.
    pub sex: Option<Sex>,
    pub ansur: AnsurMeasurements,
}

/// One measurement of one group against ANSUR.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ComparedColumn {
    /// The ANSUR column (also `mass_kg`, `bmi`).
    pub column: String,
    /// "mm", "kg" or "kg/m2".
    pub unit: String,
    pub mean: f64,
    pub sd: f64,
    pub ansur_mean: f64,
    pub ansur_sd: f64,
    /// `100 (mean - ansur_mean) / ansur_mean`.
    pub mean_diff_pct: f64,
    /// `sd / ansur_sd`.
    pub sd_ratio: f64,
}

/// A correlation of two measurements, ours beside ANSUR's.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ComparedCorrelation {
    pub a: String,
    pub b: String,
    pub r: f64,
    pub ansur_r: f64,
}

/// One group (a sex, or both weighted equally).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ComparedGroup {
    /// "male", "female" or "both (sexes weighted equally)".
    pub group: String,
    pub n: usize,
    pub ansur_n: usize,
    pub columns: Vec<ComparedColumn>,
    pub correlations: Vec<ComparedCorrelation>,
}

/// The report of [`compare`] (`ansur.json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct AnsurComparison {
    /// What was measured ("population broad, n 300, seed 99", "space builtin:broad, ...").
    pub source: String,
    pub density_kg_per_l: f64,
    pub groups: Vec<ComparedGroup>,
    pub bodies: Vec<MeasuredBody>,
}

/// The pairs whose correlation is reported.
pub const CORRELATIONS: [(&str, &str); 4] = [
    ("chestcircumference", "waistcircumference"),
    ("waistcircumference", "buttockcircumference"),
    ("chestcircumference", "buttockcircumference"),
    ("stature", "mass_kg"),
];

/// Measure `bodies` (standard posture, `model`'s topology) by ANSUR's definitions and
/// compare them with `table`.
pub fn compare(
    model: &SScape,
    bodies: &Bodies,
    source: &str,
    table: &AnsurTable,
    progress: &dyn Progress,
) -> Result<AnsurComparison> {
    let top = Topology::of(model);
    let measured = match bodies {
        Bodies::Population { g, kind, n, seed } => {
            if g.template.len() != model.n_vertices() {
                return Err(Error::invalid(format!(
                    "the population's template has {} vertices, the model {}: measure with a \
                     model of the template's topology",
                    g.template.len(),
                    model.n_vertices()
                )));
            }
            let subjects = sample(*kind, *n, *seed, &g.assets, &g.rig)?;
            let meshes = g.template_bodies_reporting(&subjects, false, progress)?;
            let sexes: Vec<Sex> = subjects
                .iter()
                .map(|s| {
                    if s.sex == "male" {
                        Sex::Male
                    } else {
                        Sex::Female
                    }
                })
                .collect();
            measure_all(&top, subjects.iter().map(|s| s.id.clone()), &meshes, sexes)?
        }
        Bodies::Space { n, seed } => {
            let mut rng = Rng::new(*seed);
            let meshes: Vec<Vec<Vec3>> = (0..*n)
                .map(|_| {
                    let shape: Vec<f64> = model
                        .eigenvalues
                        .iter()
                        .map(|l| l.sqrt() * rng.normal())
                        .collect();
                    model
                        .shaped(&shape)
                        .chunks_exact(3)
                        .map(|c| Vec3::new(c[0], c[1], c[2]))
                        .collect()
                })
                .collect();
            let ids = (0..*n).map(|k| format!("s{k:04}"));
            measure_all(&top, ids, &meshes, Vec::new())?
        }
    };
    let mut groups = Vec::new();
    if measured.iter().all(|b| b.sex.is_some()) {
        for sex in [Sex::Male, Sex::Female] {
            groups.push(group(&measured, table, Some(sex)));
        }
    }
    groups.push(group(&measured, table, None));
    Ok(AnsurComparison {
        source: source.to_string(),
        density_kg_per_l: crate::measure::BODY_DENSITY_KG_PER_L,
        groups,
        bodies: measured,
    })
}

/// Every body measured (in parallel), in order.
fn measure_all(
    top: &Topology,
    ids: impl Iterator<Item = String>,
    meshes: &[Vec<Vec3>],
    sexes: Vec<Sex>,
) -> Result<Vec<MeasuredBody>> {
    use rayon::prelude::*;
    let m: Vec<AnsurMeasurements> = meshes
        .par_iter()
        .map(|p| measure_ansur(top, p, &measure(top, p)?))
        .collect::<Result<_>>()?;
    Ok(ids
        .zip(m)
        .enumerate()
        .map(|(k, (id, ansur))| MeasuredBody {
            id,
            sex: sexes.get(k).copied(),
            ansur,
        })
        .collect())
}

/// The value of `column` for an ANSUR person (BMI from the measured mass and stature).
fn person_value(t: &AnsurTable, p: &crate::population::ansur::AnsurPerson, c: &str) -> f64 {
    match c {
        "mass_kg" => p.mass_kg,
        // A table without statures has no BMI (not the first column's).
        "bmi" => t
            .column("stature")
            .map_or(f64::NAN, |k| p.mass_kg / (p.values[k] / 1000.0).powi(2)),
        _ => t.column(c).map_or(f64::NAN, |k| p.values[k]),
    }
}

/// Weighted mean and s.d. of `x` (weights `w`).
fn wstats(x: &[f64], w: &[f64]) -> (f64, f64) {
    let sw: f64 = w.iter().sum();
    let mean = x.iter().zip(w).map(|(a, b)| a * b).sum::<f64>() / sw;
    let var = x
        .iter()
        .zip(w)
        .map(|(a, b)| b * (a - mean).powi(2))
        .sum::<f64>()
        / sw;
    (mean, var.sqrt())
}

/// Weighted correlation of `x` and `y`.
fn wcorr(x: &[f64], y: &[f64], w: &[f64]) -> f64 {
    let (mx, sx) = wstats(x, w);
    let (my, sy) = wstats(y, w);
    let sw: f64 = w.iter().sum();
    let cov = (0..x.len())
        .map(|i| w[i] * (x[i] - mx) * (y[i] - my))
        .sum::<f64>()
        / sw;
    cov / (sx * sy)
}

/// Weights that count the sexes equally (1 each for bodies of no sex).
fn sex_weights(sexes: &[Option<Sex>]) -> Vec<f64> {
    let count = |s: Sex| sexes.iter().filter(|x| **x == Some(s)).count().max(1) as f64;
    let (m, f) = (count(Sex::Male), count(Sex::Female));
    sexes
        .iter()
        .map(|s| match s {
            Some(Sex::Male) => 0.5 / m,
            Some(Sex::Female) => 0.5 / f,
            None => 1.0,
        })
        .collect()
}

fn group(bodies: &[MeasuredBody], table: &AnsurTable, sex: Option<Sex>) -> ComparedGroup {
    let ours: Vec<&MeasuredBody> = bodies
        .iter()
        .filter(|b| sex.is_none() || b.sex == sex)
        .collect();
    let people: Vec<&crate::population::ansur::AnsurPerson> = table
        .people
        .iter()
        .filter(|p| sex.is_none_or(|s| p.sex == s))
        .collect();
    let ours_w = sex_weights(&ours.iter().map(|b| b.sex).collect::<Vec<_>>());
    let ansur_w = sex_weights(&people.iter().map(|p| Some(p.sex)).collect::<Vec<_>>());
    let ours_get = |c: &str| -> Vec<f64> {
        ours.iter()
            .map(|b| b.ansur.get(c).unwrap_or(f64::NAN))
            .collect()
    };
    let ansur_get =
        |c: &str| -> Vec<f64> { people.iter().map(|p| person_value(table, p, c)).collect() };
    let mut names: Vec<(&str, &str)> = AnsurMeasurements::default()
        .entries()
        .into_iter()
        .filter(|(c, _)| table.column(c).is_ok())
        .map(|(c, _)| (c, "mm"))
        .collect();
    names.push(("mass_kg", "kg"));
    names.push(("bmi", "kg/m2"));
    let columns = names
        .iter()
        .map(|&(c, unit)| {
            let (mean, sd) = wstats(&ours_get(c), &ours_w);
            let (am, asd) = wstats(&ansur_get(c), &ansur_w);
            ComparedColumn {
                column: c.to_string(),
                unit: unit.to_string(),
                mean,
                sd,
                ansur_mean: am,
                ansur_sd: asd,
                mean_diff_pct: 100.0 * (mean - am) / am,
                sd_ratio: sd / asd,
            }
        })
        .collect();
    let correlations = CORRELATIONS
        .iter()
        .map(|&(a, b)| ComparedCorrelation {
            a: a.to_string(),
            b: b.to_string(),
            r: wcorr(&ours_get(a), &ours_get(b), &ours_w),
            ansur_r: wcorr(&ansur_get(a), &ansur_get(b), &ansur_w),
        })
        .collect();
    ComparedGroup {
        group: sex.map_or("both (sexes weighted equally)".to_string(), |s| {
            s.name().to_string()
        }),
        n: ours.len(),
        ansur_n: people.len(),
        columns,
        correlations,
    }
}

/// Options of [`solve_batch`].
#[derive(Clone, Debug)]
pub struct SolveBatchOptions {
    /// Solve only every `every`-th person of the table (1: all), in table order.
    pub every: usize,
    /// At most this many people (after `every`); 0: no limit.
    pub limit: usize,
    pub shard: Option<crate::register::batch::Shard>,
    pub solve: crate::population::calibrate::SolveOptions,
}

/// Per column, the solved people's median absolute residual (column's unit) by sex.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ResidualRow {
    pub column: String,
    pub unit: String,
    pub median_abs_male: f64,
    pub median_abs_female: f64,
    /// The 90th percentile over both sexes.
    pub p90_abs: f64,
    /// Mean signed residual over both sexes (solved - ANSUR).
    pub bias: f64,
}

/// The report of [`solve_batch`] (`summary.json`).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SolveSummary {
    /// People solved in all (this run and earlier ones), failed in this run.
    pub solved: usize,
    pub failed: Vec<(String, String)>,
    pub residuals: Vec<ResidualRow>,
    /// Mass residual as a percentage of the person's mass: median absolute, by sex.
    pub mass_pct_median_abs_male: f64,
    pub mass_pct_median_abs_female: f64,
    pub seconds: f64,
}

/// The files of a `ansur solve` directory.
pub mod files {
    /// One JSON file per solved person ([`crate::population::calibrate::SolvedPerson`]),
    /// written when the person is done: a re-run skips them.
    pub const PEOPLE: &str = "people";
    /// Every solved person, in table order (JSON array).
    pub const SOLVED: &str = "solved.json";
    /// The same as the compact table the population is made from (the committed
    /// `fixtures/ansur/solved.csv.gz` is this file of `ansur solve --every 3`).
    pub const SOLVED_CSV: &str = "solved.csv.gz";
    pub const SUMMARY: &str = "summary.json";
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Solve every selected person of `table` (parallel; resumable: a person whose file exists
/// is done) into `out`, then write `solved.json` and `summary.json` over everyone solved so
/// far.
pub fn solve_batch(
    solver: &crate::population::calibrate::Solver,
    table: &AnsurTable,
    opts: &SolveBatchOptions,
    out: &std::path::Path,
    progress: &dyn Progress,
) -> Result<SolveSummary> {
    use crate::population::calibrate::SolvedPerson;
    use rayon::prelude::*;
    let t0 = std::time::Instant::now();
    let dir = out.join(files::PEOPLE);
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut chosen: Vec<&crate::population::ansur::AnsurPerson> =
        table.people.iter().step_by(opts.every.max(1)).collect();
    if opts.limit > 0 {
        chosen.truncate(opts.limit);
    }
    let file_of = |id: &str| dir.join(format!("{id}.json"));
    let todo: Vec<&crate::population::ansur::AnsurPerson> = chosen
        .iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.is_none_or(|s| k % s.n == s.k))
        .map(|(_, p)| *p)
        .filter(|p| !file_of(&p.id).exists())
        .collect();
    if todo.len() < chosen.len() {
        progress.note(&format!(
            "{} of {} people already solved or in another shard",
            chosen.len() - todo.len(),
            chosen.len()
        ));
    }
    progress.begin("solve", todo.len());
    let failed: Vec<(String, String)> = todo
        .par_iter()
        .filter_map(|p| {
            let r = solver
                .solve(table, p, &opts.solve)
                .and_then(|s| crate::io::atomic::write_json_atomic(&file_of(&p.id), &s));
            match r {
                Ok(()) => {
                    progress.item(&p.id, "ok");
                    None
                }
                Err(e) => {
                    progress.item(&p.id, &format!("FAILED: {e}"));
                    Some((p.id.clone(), e.to_string()))
                }
            }
        })
        .collect();
    progress.end();
    let solved: Vec<SolvedPerson> = chosen
        .iter()
        .filter_map(|p| {
            let f = file_of(&p.id);
            let text = std::fs::read_to_string(&f).ok()?;
            serde_json::from_str(&text).ok()
        })
        .collect();
    crate::io::atomic::write_json_atomic(&out.join(files::SOLVED), &solved)?;
    let stature = table.column("stature")?;
    let by_id: std::collections::HashMap<&str, &crate::population::ansur::AnsurPerson> =
        chosen.iter().map(|p| (p.id.as_str(), *p)).collect();
    let rows: Vec<crate::population::calibrate::SolvedRow> = solved
        .iter()
        .map(|s| {
            let p = by_id[s.id.as_str()];
            crate::population::calibrate::SolvedRow::of(s, p.values[stature], p.mass_kg)
        })
        .collect();
    crate::io::atomic::write_bytes_atomic(
        &out.join(files::SOLVED_CSV),
        &crate::population::calibrate::gzip_deterministic(
            &crate::population::calibrate::solved_csv(&rows),
        ),
    )?;
    let summary = summarize(&solved, failed, t0.elapsed().as_secs_f64());
    crate::io::atomic::write_json_atomic(&out.join(files::SUMMARY), &summary)?;
    Ok(summary)
}

/// The residual table of solved people.
pub fn summarize(
    solved: &[crate::population::calibrate::SolvedPerson],
    failed: Vec<(String, String)>,
    seconds: f64,
) -> SolveSummary {
    let columns: Vec<String> = solved
        .first()
        .map(|s| s.columns.iter().map(|c| c.0.clone()).collect())
        .unwrap_or_default();
    let res = |k: usize, sex: Option<Sex>, pct: bool| -> Vec<f64> {
        solved
            .iter()
            .filter(|s| sex.is_none_or(|x| s.sex == x))
            .map(|s| {
                let (_, t, v) = &s.columns[k];
                if pct {
                    100.0 * (v - t) / t
                } else {
                    v - t
                }
            })
            .collect()
    };
    let abs = |v: Vec<f64>| v.into_iter().map(f64::abs).collect::<Vec<_>>();
    let residuals = columns
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let all = res(k, None, false);
            let mut a = abs(all.clone());
            a.retain(|x| x.is_finite());
            a.sort_by(f64::total_cmp);
            ResidualRow {
                column: c.clone(),
                unit: if c == "mass_kg" { "kg" } else { "mm" }.to_string(),
                median_abs_male: median(abs(res(k, Some(Sex::Male), false))),
                median_abs_female: median(abs(res(k, Some(Sex::Female), false))),
                p90_abs: a.get((a.len() * 9) / 10).copied().unwrap_or(f64::NAN),
                bias: all.iter().sum::<f64>() / all.len().max(1) as f64,
            }
        })
        .collect();
    let mass = columns.iter().position(|c| c == "mass_kg");
    let mass_pct = |sex| mass.map_or(f64::NAN, |k| median(abs(res(k, Some(sex), true))));
    SolveSummary {
        solved: solved.len(),
        failed,
        residuals,
        mass_pct_median_abs_male: mass_pct(Sex::Male),
        mass_pct_median_abs_female: mass_pct(Sex::Female),
        seconds,
    }
}

//! Many registrations from a manifest: parallel (rayon), one failure recorded and skipped,
//! resumable (an item whose `report.json` exists is done; that file is written last and
//! atomically), and shardable for scheduler array jobs (`--shard K/N`: items with
//! `index % N == K`, 0-based).
//!
//! Manifest: one item per line, `SCAN [LANDMARKS] [TRUTH]`, whitespace-separated paths
//! relative to the manifest's directory; `#` starts a comment. The item's name is the scan's
//! file stem, or its directory's name when the stem is `scan`.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// One item of a batch.
#[derive(Clone, Debug)]
pub struct Job {
    pub index: usize,
    pub name: String,
    pub scan: PathBuf,
    pub landmarks: Option<PathBuf>,
    pub truth: Option<PathBuf>,
    /// The item's output directory.
    pub out: PathBuf,
}

/// The figures of one finished item, for the summary.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ItemResult {
    /// Quality: fraction of vertices below 10 and 20 mm, mean (mm).
    pub below_10mm: f64,
    pub below_20mm: f64,
    pub quality_mean_mm: f64,
    /// Mean true correspondence error (mm), when a truth was given.
    pub truth_mean_mm: Option<f64>,
    pub seconds: f64,
}

/// As much of an item's `report.json` as resuming reads: the options it was made with
/// and the figures of the summary.
#[derive(serde::Deserialize)]
struct EarlierReport<O> {
    options: Option<O>,
    quality: Option<EarlierQuality>,
    truth_error: Option<EarlierMean>,
    seconds_total: Option<f64>,
}

#[derive(serde::Deserialize)]
struct EarlierQuality {
    fraction_below_mm: std::collections::BTreeMap<String, f64>,
    mean_mm: Option<f64>,
}

#[derive(serde::Deserialize)]
struct EarlierMean {
    mean_mm: Option<f64>,
}

impl<O> EarlierReport<O> {
    fn item_result(&self) -> ItemResult {
        let q = self.quality.as_ref();
        let below = |k: &str| {
            q.and_then(|q| q.fraction_below_mm.get(k).copied())
                .unwrap_or(f64::NAN)
        };
        ItemResult {
            below_10mm: below("10"),
            below_20mm: below("20"),
            quality_mean_mm: q.and_then(|q| q.mean_mm).unwrap_or(f64::NAN),
            truth_mean_mm: self.truth_error.as_ref().and_then(|e| e.mean_mm),
            seconds: self.seconds_total.unwrap_or(f64::NAN),
        }
    }
}

/// What happened to an item in this run.
#[derive(Clone, Debug, serde::Serialize)]
#[serde(rename_all = "lowercase", tag = "status")]
pub enum Outcome {
    /// Registered now.
    Done(ItemResult),
    /// Found finished from an earlier run.
    Skipped(ItemResult),
    Failed {
        error: String,
    },
}

/// A shard `K/N` (0-based K).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Shard, String> {
        let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 0/4")?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("bad shard index {k:?}"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("bad shard count {n:?}"))?;
        if n == 0 || k >= n {
            return Err(format!("shard {k}/{n}: need 0 <= K < N"));
        }
        Ok(Shard { k, n })
    }
}

/// Parse a manifest into jobs writing under `out`.
pub fn read_manifest(path: &Path, out: &Path) -> Result<Vec<Job>> {
    let bytes = crate::io::atomic::read_limited(path, 64 << 20)?;
    let text = String::from_utf8(bytes).map_err(|_| Error::parse(path, 0, "not UTF-8 text"))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let resolve = |p: &str| {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            base.join(p)
        }
    };
    let mut jobs: Vec<Job> = Vec::new();
    let mut names = std::collections::HashSet::new();
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() > 3 {
            return Err(Error::parse(
                path,
                ln + 1,
                format!("expected SCAN [LANDMARKS] [TRUTH], got {} fields", f.len()),
            ));
        }
        let scan = resolve(f[0]);
        let stem = scan
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let mut name = if stem == "scan" {
            scan.parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().to_string())
                .unwrap_or(stem)
        } else {
            stem
        };
        name = name.replace(
            |c: char| !(c.is_ascii_alphanumeric() || "-_.".contains(c)),
            "_",
        );
        if !names.insert(name.clone()) {
            name = format!("{name}_{}", ln + 1);
            names.insert(name.clone());
        }
        jobs.push(Job {
            index: jobs.len(),
            out: out.join(&name),
            name,
            scan,
            landmarks: f.get(1).map(|p| resolve(p)),
            truth: f.get(2).map(|p| resolve(p)),
        });
    }
    if jobs.is_empty() {
        return Err(Error::parse(path, 0, "the manifest lists no scans"));
    }
    Ok(jobs)
}

/// What an earlier run left for a job: nothing, a result made with other options, or the
/// result of a run made with `options` (its report's `options`).
pub enum Earlier {
    None,
    OtherOptions,
    Finished(ItemResult),
}

/// The earlier result of a job (its `report.json`, read once): finished when it records
/// `options`. A report that does not parse (another version's) counts as other options.
pub fn earlier<O: serde::de::DeserializeOwned + PartialEq>(job: &Job, options: &O) -> Earlier {
    let Ok(bytes) = std::fs::read(job.out.join("report.json")) else {
        return Earlier::None;
    };
    match serde_json::from_slice::<EarlierReport<O>>(&bytes) {
        Ok(r) if r.options.as_ref() == Some(options) => Earlier::Finished(r.item_result()),
        _ => Earlier::OtherOptions,
    }
}

/// Run `work` on every job of the shard with `threads` workers. Items already finished with
/// these `options` (what each result depends on besides its scan, recorded in its report
/// by `work`) are skipped, items finished with other options redone; a failure (error or panic) is recorded in the item's `error.txt` and the batch
/// goes on. Each finished item and what was resumed or redone go to `progress`. Returns the
/// outcome of every job of the shard, in manifest order.
pub fn run<O, F>(
    jobs: &[Job],
    shard: Option<Shard>,
    threads: usize,
    options: &O,
    progress: &dyn crate::progress::Progress,
    work: F,
) -> Result<Vec<(Job, Outcome)>>
where
    O: serde::de::DeserializeOwned + PartialEq + Sync,
    F: Fn(&Job) -> Result<ItemResult> + Sync,
{
    let mine: Vec<&Job> = jobs
        .iter()
        .filter(|j| shard.is_none_or(|s| j.index % s.n == s.k))
        .collect();
    let earlier: Vec<Earlier> = mine.iter().map(|j| earlier(j, options)).collect();
    let todo = earlier
        .iter()
        .filter(|e| !matches!(e, Earlier::Finished(_)))
        .count();
    let stale = earlier
        .iter()
        .filter(|e| matches!(e, Earlier::OtherOptions))
        .count();
    if stale > 0 {
        progress.note(&format!(
            "{stale} items were registered with other options or another template: redone"
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| Error::Invalid(format!("thread pool: {e}")))?;
    if todo < mine.len() {
        progress.note(&format!(
            "resuming: {} of {} items already finished",
            mine.len() - todo,
            mine.len()
        ));
    }
    progress.begin("register", todo);
    use rayon::prelude::*;
    let outcomes: Vec<(Job, Outcome)> = pool.install(|| {
        mine.par_iter()
            .zip(earlier.par_iter())
            .map(|(job, before)| {
                if let Earlier::Finished(r) = before {
                    return ((*job).clone(), Outcome::Skipped(r.clone()));
                }
                let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(job)))
                    .unwrap_or_else(|p| {
                        let msg = p
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_else(|| "unknown panic".into());
                        Err(Error::Invalid(format!("internal error (panic): {msg}")))
                    });
                let outcome = match res {
                    Ok(r) => {
                        let _ = std::fs::remove_file(job.out.join("error.txt"));
                        Outcome::Done(r)
                    }
                    Err(e) => {
                        let msg = e.to_string();
                        let _ = std::fs::create_dir_all(&job.out);
                        let _ = crate::io::atomic::write_bytes_atomic(
                            &job.out.join("error.txt"),
                            format!("{msg}\n").as_bytes(),
                        );
                        Outcome::Failed { error: msg }
                    }
                };
                let status = match &outcome {
                    Outcome::Done(r) => format!("ok, {:.1}% < 10 mm", 100.0 * r.below_10mm),
                    Outcome::Failed { error } => format!("FAILED: {error}"),
                    Outcome::Skipped(_) => String::new(),
                };
                progress.item(&job.name, &status);
                ((*job).clone(), outcome)
            })
            .collect()
    });
    progress.end();
    Ok(outcomes)
}

/// A plain-text summary table of outcomes, one row per item, and a mean row.
pub fn summary_table(outcomes: &[(Job, Outcome)]) -> String {
    let mut s = format!(
        "{:<16} {:>8} {:>10} {:>10} {:>12} {:>12} {:>8}\n",
        "scan", "status", "<10mm %", "<20mm %", "quality mm", "truth mm", "time s"
    );
    let mut ok = Vec::new();
    for (j, o) in outcomes {
        match o {
            Outcome::Done(r) | Outcome::Skipped(r) => {
                ok.push(r.clone());
                s.push_str(&format!(
                    "{:<16} {:>8} {:>10.1} {:>10.1} {:>12.2} {:>12} {:>8.2}\n",
                    j.name,
                    if matches!(o, Outcome::Done(_)) {
                        "done"
                    } else {
                        "earlier"
                    },
                    100.0 * r.below_10mm,
                    100.0 * r.below_20mm,
                    r.quality_mean_mm,
                    r.truth_mean_mm
                        .map(|t| format!("{t:.2}"))
                        .unwrap_or("-".into()),
                    r.seconds
                ));
            }
            Outcome::Failed { error } => {
                s.push_str(&format!("{:<16} {:>8} {error}\n", j.name, "FAILED"));
            }
        }
    }
    if !ok.is_empty() {
        let m = |f: &dyn Fn(&ItemResult) -> f64| ok.iter().map(f).sum::<f64>() / ok.len() as f64;
        let truths: Vec<f64> = ok.iter().filter_map(|r| r.truth_mean_mm).collect();
        s.push_str(&format!(
            "{:<16} {:>8} {:>10.1} {:>10.1} {:>12.2} {:>12} {:>8.2}\n",
            "mean",
            format!("{}/{}", ok.len(), outcomes.len()),
            100.0 * m(&|r| r.below_10mm),
            100.0 * m(&|r| r.below_20mm),
            m(&|r| r.quality_mean_mm),
            if truths.is_empty() {
                "-".into()
            } else {
                format!("{:.2}", truths.iter().sum::<f64>() / truths.len() as f64)
            },
            m(&|r| r.seconds)
        ));
    }
    s
}

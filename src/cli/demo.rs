//! `bodyfit demo`: reconstruct + evaluate every recorded subject and print the tables.

use super::tables::{print_demo_summary, print_demo_truth};
use bodyfit::ops::demo::{row_line, run_demo, DemoReport};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[arg(long, default_value = "target/demo")]
    pub out: PathBuf,
    /// The fixtures directory.
    #[arg(long, default_value = "fixtures")]
    pub fixtures: PathBuf,
    /// Also the paper's grid: broad and narrow models, 20/30/40/50 components, and broad
    /// spaces learned from 50, 100 and all (2,000) bodies beside the 1,000-body fixture
    /// space (learned into OUT/spaces/, about a minute; needs the anny wheel, else they
    /// are skipped with a note).
    #[arg(long)]
    pub sweep: bool,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
    /// Use the 14 landmarks placed on each depth frame (front_landmarks.json,
    /// back_landmarks.json: the paper's protocol) instead of the automatic start.
    #[arg(long)]
    pub landmarks: bool,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let (out, fixtures) = (&a.out, &a.fixtures);
    let mut models = vec![("broad".to_string(), fixtures.join("models/broad.npz"))];
    let comps = if a.sweep {
        models.push(("narrow".to_string(), fixtures.join("models/narrow.npz")));
        // The paper's training-set sizes: broad spaces from 50, 100 and all bodies
        // ("broad" above is the 1,000-body one).
        match bodyfit::population::dataset::Generator::load(&a.wheel.path()) {
            Ok(g) => {
                eprintln!("learning broad spaces from 50, 100 and 2000 bodies");
                models.extend(bodyfit::ops::experiment::training_size_models(
                    &g,
                    &out.join("spaces"),
                    &[50, 100, 2000],
                )?);
            }
            Err(e) => eprintln!(
                "note: training-set sizes skipped ({e}); `bash scripts/fetch_anny.sh` fetches the wheel"
            ),
        }
        vec![20, 30, 40, 50]
    } else {
        vec![20]
    };
    let progress = super::progress::CliProgress::new();
    let rows = run_demo(
        fixtures,
        &models,
        &comps,
        a.landmarks,
        out,
        &progress,
        &|r, secs| println!("{}", row_line(r, secs)),
    )?;
    print_demo_summary(&rows);
    print_demo_truth(&rows);
    let path = out.join(bodyfit::ops::demo::files::REPORT);
    bodyfit::io::atomic::write_json_atomic(&path, &DemoReport::new(rows))?;
    println!("wrote {}", path.display());
    Ok(())
}

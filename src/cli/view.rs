//! `bodyfit view`: the viewer (egui) on a result directory, a model, a mesh or a depth frame.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    pub path: PathBuf,
    /// Review a bootstrap directory's last pass: A accept, R reject, S skip (saved to
    /// DIR/review.json after every key; reopening resumes).
    #[arg(long)]
    pub review: bool,
    /// Start on this tab.
    #[arg(long, value_enum)]
    pub tab: Option<ViewTab>,
    /// Window size in points, WxH.
    #[arg(long, default_value = "1280x800")]
    pub size: String,
    /// Save a PNG screenshot of the window after the first frames, then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Orbit the camera for this many seconds and print the frame rate, then exit.
    #[arg(long)]
    pub orbit_seconds: Option<f64>,
    /// Keep full resolution while the camera moves (default: half resolution until it
    /// stops).
    #[arg(long)]
    pub full_resolution: bool,
    /// Instead of PATH's content, the benchmark scene: the model PATH's mean mesh plus
    /// this many points sampled on it.
    #[arg(long)]
    pub bench_points: Option<usize>,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    run_view(
        &a.path,
        a.review,
        a.tab,
        &a.size,
        a.screenshot,
        (a.orbit_seconds, a.full_resolution),
        a.bench_points,
    )
}

/// A tab of `bodyfit view`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum ViewTab {
    #[value(name = "3d")]
    View3d,
    Depth,
    Curve,
}

#[cfg(feature = "viewer")]
fn run_view(
    path: &std::path::Path,
    review: bool,
    tab: Option<ViewTab>,
    size: &str,
    screenshot: Option<PathBuf>,
    (orbit_seconds, full_resolution): (Option<f64>, bool),
    bench_points: Option<usize>,
) -> bodyfit::Result<()> {
    use bodyfit::view::app::{Tab, Viewer};
    let parse_size = || -> Option<[f32; 2]> {
        let (w, h) = size.split_once('x')?;
        let (w, h) = (w.parse().ok()?, h.parse().ok()?);
        (w >= 100.0 && h >= 100.0 && w <= 10000.0 && h <= 10000.0).then_some([w, h])
    };
    let size = parse_size().ok_or_else(|| {
        bodyfit::Error::invalid(format!("--size {size:?}: expected WxH, e.g. 1280x800"))
    })?;
    let content = match bench_points {
        Some(n) => {
            let m = bodyfit::model::file::read_model(path)?;
            bodyfit::view::content::benchmark_scene(&m, n, 1)
        }
        None => bodyfit::view::content::open(path)?,
    };
    let viewer = Viewer::new(content, review)?;
    let opts = bodyfit::view::RunOptions {
        size: Some(size),
        tab: tab.map(|t| match t {
            ViewTab::View3d => Tab::View3d,
            ViewTab::Depth => Tab::Depth,
            ViewTab::Curve => Tab::Curve,
        }),
        screenshot,
        orbit_seconds,
        full_resolution,
    };
    if let Some(msg) = bodyfit::view::run(viewer, opts)? {
        println!("{msg}");
    }
    Ok(())
}

#[cfg(not(feature = "viewer"))]
fn run_view(
    _path: &std::path::Path,
    _review: bool,
    _tab: Option<ViewTab>,
    _size: &str,
    _screenshot: Option<PathBuf>,
    _orbit: (Option<f64>, bool),
    _bench_points: Option<usize>,
) -> bodyfit::Result<()> {
    Err(bodyfit::Error::invalid(
        "this bodyfit was built without the viewer (cargo build --features viewer)",
    ))
}

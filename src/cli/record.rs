//! `bodyfit record`: regenerate the recorded fixtures, byte for byte.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Output directory (the committed set lives in fixtures/).
    #[arg(long, default_value = "fixtures")]
    pub out: PathBuf,
    /// Seed of the subjects and of every sensor.
    #[arg(long, default_value_t = 4242)]
    pub seed: u64,
    /// Kinect generation: v1 or v2.
    #[arg(long, default_value = "v1")]
    pub kinect: bodyfit::sensor::kinect::KinectVersion,
    /// Sensor distance (mm).
    #[arg(long, default_value_t = 2500.0)]
    pub distance_mm: f64,
    /// Number of raw scans under scans/.
    #[arg(long, default_value_t = 16)]
    pub scans: usize,
    /// Points of each raw scan under scans/ (0: 12 times the template's vertex count).
    #[arg(long, default_value_t = 0)]
    pub scan_points: usize,
    #[command(flatten)]
    pub wheel: super::common::WheelArg,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let g = a.wheel.generator()?;
    let set = bodyfit::population::capture::CaptureSettings {
        kinect: a.kinect,
        distance_mm: a.distance_mm,
        require_in_view: true,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let notes =
        bodyfit::population::capture::record_all(&g, &a.out, &set, a.seed, a.scans, a.scan_points)?;
    for n in notes {
        eprintln!("warning: {n}");
    }
    println!(
        "recorded kinect/ (6 subjects) and scans/ ({}) under {} in {:.1} s",
        a.scans,
        a.out.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

//! `bodyfit register`: register a template to a scan.

use super::common::{print_regions, print_warnings};
use bodyfit::ops::register::{register_scan, RegisterInputs, RegistrationSummary};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// The scan: PLY/OBJ points (with normals, else estimated), see --units.
    #[arg(long)]
    pub scan: PathBuf,
    /// Scan landmarks: CAESAR .lnd or JSON ({"landmarks": {"Sellion": [x, y, z]}}).
    #[arg(long)]
    pub scan_landmarks: Option<PathBuf>,
    #[command(flatten)]
    pub template: super::common::TemplateArgs,
    #[command(flatten)]
    pub opts: super::common::RegisterArgs,
    /// The true surface in template topology (generated scans): report the true
    /// correspondence error.
    #[arg(long)]
    pub truth: Option<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let r = register_scan(&RegisterInputs {
        scan: a.scan,
        scan_landmarks: a.scan_landmarks,
        template: a.template.template,
        template_landmarks: a.template.template_landmarks,
        units: a.opts.units,
        truth: a.truth,
        options: a.opts.options(),
        out: a.out.clone(),
    })?;
    print_warnings(&r.warnings);
    print_summary(&r);
    println!("wrote {}", a.out.display());
    Ok(())
}

fn print_summary(r: &RegistrationSummary) {
    let below = |q: &bodyfit::register::Quality, k: &str| {
        100.0 * q.fraction_below_mm.get(k).copied().unwrap_or(0.0)
    };
    println!(
        "quality: {:.1}% of vertices < 10 mm, {:.1}% < 20 mm, mean {:.2} mm (initialisation: {:.1}% / {:.2} mm)",
        below(&r.quality, "10"),
        below(&r.quality, "20"),
        r.quality.mean_mm,
        below(&r.quality_init, "10"),
        r.quality_init.mean_mm,
    );
    print_regions(&r.quality);
    if let Some(t) = &r.truth_error {
        println!(
            "true correspondence error: mean {:.2} mm over the vertices, {:.2} mm over the surface (initialisation {:.2} mm)",
            t.mean_mm,
            r.truth_error_surface_mm.unwrap_or(f64::NAN),
            r.truth_error_init.as_ref().map_or(0.0, |e| e.mean_mm)
        );
    }
    let s = |x: Option<f64>| x.unwrap_or(0.0);
    println!(
        "time: {:.2} s (align {:.3}, init {:.2}, setup {:.2}, NRD {:.2})",
        s(r.seconds_total),
        s(r.seconds_align),
        s(r.seconds_init),
        s(r.seconds_setup),
        s(r.seconds_nrd),
    );
}

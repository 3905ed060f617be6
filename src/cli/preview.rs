//! `bodyfit preview`: a colour preview PNG of a depth frame.

use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    pub frame: PathBuf,
    /// Depth scale of a PNG frame (units per metre).
    #[arg(long, default_value_t = 1000.0)]
    pub depth_scale: f64,
    #[arg(short, long)]
    pub out: PathBuf,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let f = bodyfit::sensor::depth::DepthFrame::read(&a.frame, a.depth_scale)?;
    let rgb = bodyfit::sensor::preview::depth_rgb(&f, None, None);
    bodyfit::sensor::preview::write_rgb_png(&a.out, f.width, f.height, rgb)?;
    println!(
        "wrote {} ({}x{}, {} valid pixels)",
        a.out.display(),
        f.width,
        f.height,
        f.valid_count()
    );
    Ok(())
}

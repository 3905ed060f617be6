//! `bodyfit reconstruct`: the main job, a body from a front and a back depth frame.

use super::common::print_warnings;
use bodyfit::ops::reconstruct::{reconstruct, Inputs};
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Front frame: 16-bit PNG (depth scale units per metre), float EXR (m), or a
    /// segmented point cloud (PLY/OBJ, see --units).
    #[arg(long)]
    pub front: PathBuf,
    /// Back frame (as --front).
    #[arg(long)]
    pub back: PathBuf,
    /// Open3D intrinsics JSON (default: intrinsics.json or Open3D's intrinsic.json beside
    /// the frame, else Kinect v1/v2 by frame size, with a warning).
    #[arg(long)]
    pub intrinsics: Option<PathBuf>,
    /// Units per metre of PNG depth [default: the intrinsics file's depth_scale, else 1000].
    #[arg(long)]
    pub depth_scale: Option<f64>,
    /// Units of point-cloud inputs.
    #[arg(long, value_enum, default_value = "auto")]
    pub units: bodyfit::io::units::Units,
    /// Model: a .npz file, or builtin:broad / builtin:narrow (compiled in).
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
    pub model: PathBuf,
    /// Shape components of the result (0: every component the fit runs with, the most
    /// accurate body, or 20 with --fit-components 0; the paper's protocol reports 20,
    /// 30, 40, 50).
    #[arg(long, default_value_t = 0)]
    pub components: usize,
    /// Shape components the fits run with (at least --components, at most the model's);
    /// the result keeps the first --components: pose is estimated against the richer
    /// space, so shape detail beyond --components is not taken up by the joint angles.
    /// `evaluate` fits the laser scan the same way. --fit-components 0: no richer space.
    #[arg(long, default_value_t = bodyfit::fit::reconstruct::FIT_COMPONENTS)]
    pub fit_components: usize,
    /// Landmarks placed on the front frame (CAESAR .lnd or JSON `{"landmarks": {name:
    /// [x, y, z]}}`, mm unless `"units": "m"`; the frame's camera coordinates; e.g. the
    /// 14 of a fixture's front_landmarks.json): the starting pose and a landmark term.
    #[arg(long)]
    pub landmarks_front: Option<PathBuf>,
    /// Landmarks placed on the back frame (as --landmarks-front).
    #[arg(long)]
    pub landmarks_back: Option<PathBuf>,
    /// Person mask of the front frame (PNG of the frame's size, non-zero = person; e.g.
    /// a body-index or segmentation mask): skips the person search, keeps the floor.
    #[arg(long)]
    pub mask_front: Option<PathBuf>,
    /// Person mask of the back frame (as --mask-front).
    #[arg(long)]
    pub mask_back: Option<PathBuf>,
    /// The person's up in the cameras' frame, X,Y,Z (x right, y down, z forward, any
    /// length; e.g. 0,-1,0 for a level camera): a frame without a floor in view (its
    /// background removed, the floor out of view) stands the person along it instead of
    /// along the person's long axis; a floor seen in the frame is used instead, with a
    /// warning when the two differ by more than 20 degrees.
    #[arg(long, value_parser = parse_up)]
    pub up: Option<bodyfit::geometry::Vec3>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
}

/// `X,Y,Z`: three finite numbers, not all zero.
fn parse_up(s: &str) -> Result<bodyfit::geometry::Vec3, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("--up {s:?}: {e} (expected X,Y,Z, e.g. 0,-1,0)"))?;
    match v[..] {
        [x, y, z] if [x, y, z].iter().all(|c| c.is_finite()) && (x, y, z) != (0.0, 0.0, 0.0) => {
            Ok(bodyfit::geometry::Vec3::new(x, y, z))
        }
        _ => Err(format!(
            "--up {s:?}: three finite numbers, not all zero, are needed (X,Y,Z in the cameras' frame, e.g. 0,-1,0)"
        )),
    }
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    let r = reconstruct(&Inputs {
        front: a.front,
        back: a.back,
        intrinsics: a.intrinsics,
        depth_scale: a.depth_scale,
        units: a.units,
        model: a.model,
        components: a.components,
        fit_components: a.fit_components,
        landmarks: [a.landmarks_front, a.landmarks_back],
        masks: [a.mask_front, a.mask_back],
        up: a.up,
        out: a.out.clone(),
    })?;
    print_warnings(&r.body.warnings);
    println!(
        "reconstructed: front {} points, back {} points kept; {:.2} s; wrote {}",
        r.body.points.front.kept,
        r.body.points.back.kept,
        r.timings_s.protocol_total,
        a.out.display()
    );
    Ok(())
}

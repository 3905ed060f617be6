//! `bodyfit model`: inspect, pose or generate S-SCAPE model files; held-out error.

use bodyfit::io::write_mesh;
use bodyfit::model::{self, Pose, SScape};
use clap::Subcommand;
use serde::Serialize;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    cmd: ModelCmd,
}

#[derive(Subcommand)]
enum ModelCmd {
    /// Print a model's sizes, explained variance and the stature of its mean.
    Info {
        /// Model file (.npz).
        model: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Write a posed, shaped body of a model as a mesh (PLY or OBJ, mm).
    Pose {
        /// Model file (.npz).
        model: PathBuf,
        /// Shape coefficients in standard deviations, comma separated (first components).
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        shape_sd: Vec<f64>,
        /// A joint angle in degrees, as NAME=DEG (repeatable), e.g. left_elbow=45.
        #[arg(long = "angle")]
        angles: Vec<String>,
        /// Global scale.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        scale: f64,
        /// Output mesh (.ply or .obj).
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Reconstruction error of held-out generated bodies, by number of components.
    Holdout {
        /// Model file (.npz) in the MakeHuman template topology.
        model: PathBuf,
        /// Population the held-out bodies come from.
        #[arg(long, default_value = "broad")]
        population: bodyfit::population::sampler::Population,
        /// Number of held-out bodies.
        #[arg(long, default_value_t = 100)]
        n: usize,
        /// Their seed (use one the model was not learned from).
        #[arg(long, default_value_t = 777)]
        seed: u64,
        #[command(flatten)]
        wheel: super::common::WheelArg,
        /// Held-out bodies in their sampled postures (default: the rest posture).
        #[arg(long)]
        posed: bool,
        /// Also write the curve as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// Write the procedural test model (tubes on the release's skeleton; not a body).
    Synth {
        /// Number of shape components (at most 90).
        #[arg(long, default_value_t = 50)]
        components: usize,
        /// Random seed of the shape basis.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output model file (.npz).
        #[arg(short, long)]
        out: PathBuf,
    },
}

/// `model info --json`.
#[derive(Serialize)]
struct ModelInfoJson<'a> {
    vertices: usize,
    faces: usize,
    components: usize,
    bones: usize,
    joints: usize,
    pose_dof: usize,
    landmarks: usize,
    landmark_names: Vec<&'a str>,
    /// Fraction of the stored variance at 10, 20 and 50 components.
    explained_variance: std::collections::BTreeMap<&'static str, f64>,
    stature_mm: f64,
    source: &'a str,
    licence: &'a str,
}

pub fn run(a: Args) -> bodyfit::Result<()> {
    match a.cmd {
        ModelCmd::Info { model, json } => model_info(&model::read_model(&model)?, json),
        ModelCmd::Pose {
            model,
            shape_sd,
            angles,
            scale,
            out,
        } => {
            let m = model::read_model(&model)?;
            model_pose(&m, &shape_sd, &angles, scale, &out)
        }
        ModelCmd::Holdout {
            model,
            population,
            n,
            seed,
            posed,
            wheel,
            json,
        } => {
            let m = model::read_model(&model)?;
            let g = wheel.generator()?;
            let r = bodyfit::ops::population::holdout(
                &m,
                &g,
                population,
                n,
                seed,
                posed,
                json.as_deref(),
            )?;
            println!(
                "held-out {population:?} bodies: n = {n}, seed {seed}, {} posture",
                if posed { "sampled" } else { "rest" }
            );
            println!("components  mean vertex error (mm)");
            let curve = &r.mean_vertex_error_mm_by_components;
            for (k, e) in curve.iter().enumerate() {
                if k <= 10 || k % 5 == 0 || k + 1 == curve.len() {
                    println!("{k:>10}  {e:.3}");
                }
            }
            Ok(())
        }
        ModelCmd::Synth {
            components,
            seed,
            out,
        } => {
            let m = model::synthetic::synthetic_model(components, seed);
            model::write_model(&out, &m)?;
            println!(
                "wrote {} ({} vertices, {} components)",
                out.display(),
                m.n_vertices(),
                m.n_components()
            );
            Ok(())
        }
    }
}

fn model_info(m: &SScape, json: bool) -> bodyfit::Result<()> {
    let mean = m.posed(&[], &m.zero_pose());
    let stature = SScape::stature(&mean);
    let ev = |k: usize| m.explained_variance(k);
    if json {
        let v = ModelInfoJson {
            vertices: m.n_vertices(),
            faces: m.faces.len(),
            components: m.n_components(),
            bones: m.n_bones(),
            joints: m.n_joints(),
            pose_dof: m.n_pose(),
            landmarks: m.landmarks.len(),
            landmark_names: m.landmarks.iter().map(|l| l.0.as_str()).collect(),
            explained_variance: [("10", ev(10)), ("20", ev(20)), ("50", ev(50))]
                .into_iter()
                .collect(),
            stature_mm: stature,
            source: &m.info.source,
            licence: &m.info.licence,
        };
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(());
    }
    println!("vertices            {}", m.n_vertices());
    println!("faces               {}", m.faces.len());
    println!("shape components    {}", m.n_components());
    println!("bones (skinned)     {}", m.n_bones());
    println!("joints              {}", m.n_joints());
    println!("pose DOF            {} (+ scale)", m.n_pose());
    let names: Vec<&str> = m.landmarks.iter().map(|l| l.0.as_str()).collect();
    println!("landmarks           {}: {}", names.len(), names.join(", "));
    println!(
        "explained variance  {:.1}% at 10, {:.1}% at 20, {:.1}% at 50 components (of the stored variance)",
        100.0 * ev(10),
        100.0 * ev(20),
        100.0 * ev(50)
    );
    println!("stature of the mean {:.1} mm", stature);
    println!("source              {}", m.info.source);
    println!("licence             {}", m.info.licence);
    Ok(())
}

fn model_pose(
    m: &SScape,
    shape_sd: &[f64],
    angles: &[String],
    scale: f64,
    out: &std::path::Path,
) -> bodyfit::Result<()> {
    if shape_sd.len() > m.n_components() {
        return Err(bodyfit::Error::invalid(format!(
            "--shape-sd has {} values, the model has {} components",
            shape_sd.len(),
            m.n_components()
        )));
    }
    // A body 10 s.d. out is already no person; beyond that the mesh overflows.
    if let Some(s) = shape_sd
        .iter()
        .find(|s| !(s.is_finite() && s.abs() <= 10.0))
    {
        let s = if s.abs() >= 1e6 {
            format!("{s:e}")
        } else {
            s.to_string()
        };
        return Err(bodyfit::Error::invalid(format!(
            "--shape-sd {s}: shape coefficients are s.d. units, at most 10 in size"
        )));
    }
    if !(scale.is_finite() && (0.1..=10.0).contains(&scale)) {
        return Err(bodyfit::Error::invalid(format!(
            "--scale {scale}: the global scale must lie in 0.1..=10 (1: the model's size)"
        )));
    }
    let shape: Vec<f64> = shape_sd
        .iter()
        .zip(&m.eigenvalues)
        .map(|(s, l)| s * l.sqrt())
        .collect();
    let mut pose = Pose::zero(m.n_joints());
    pose.scale = scale;
    for a in angles {
        let (name, deg) = a.split_once('=').ok_or_else(|| {
            bodyfit::Error::invalid(format!("--angle {a:?}: expected NAME=DEGREES"))
        })?;
        let j = m.skeleton.find(name).ok_or_else(|| {
            let names: Vec<&str> = m.skeleton.joints.iter().map(|j| j.name.as_str()).collect();
            bodyfit::Error::invalid(format!(
                "--angle: unknown joint {name:?}; joints: {}",
                names.join(", ")
            ))
        })?;
        if j == m.skeleton.root {
            return Err(bodyfit::Error::invalid(
                "--angle: the root has no angle (it carries the global rotation)",
            ));
        }
        let deg: f64 = deg.parse().map_err(|_| {
            bodyfit::Error::invalid(format!("--angle {a:?}: {deg:?} is not a number"))
        })?;
        if !deg.is_finite() || deg.abs() > 180.0 {
            return Err(bodyfit::Error::invalid(format!(
                "--angle {a:?}: a joint angle lies within -180..=180 degrees"
            )));
        }
        // No joint of a person bends further than about 150 degrees (the knee and the
        // elbow); the skinned mesh folds through itself well before.
        if deg.abs() > 150.0 {
            eprintln!(
                "warning: --angle {a}: beyond any joint's range of motion (at most about 150 degrees); the mesh folds through itself"
            );
        }
        pose.angles[Pose::angle_index(m.skeleton.root, j)] = deg.to_radians();
    }
    let mesh = m.mesh_from(&m.posed(&shape, &pose));
    write_mesh(out, &mesh, "mm")?;
    println!(
        "wrote {} ({} vertices, stature {:.1} mm)",
        out.display(),
        mesh.len(),
        SScape::stature(&mesh.positions)
    );
    Ok(())
}

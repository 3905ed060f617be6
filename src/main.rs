//! The `bodyfit` command line: a thin layer over the library.

use bodyfit::io::{read_mesh, write_mesh};
use bodyfit::model::{self, humanshape, Pose, SScape};
use clap::{Parser, Subcommand};

mod cmd_experiment;
mod cmd_measure;
mod cmd_population;
mod cmd_reconstruct;
mod cmd_register;
mod cmd_validate;
mod progress_cli;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "bodyfit",
    version,
    about = "Statistical 3D human body shape spaces (S-SCAPE) and body reconstruction from depth sensors"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Inspect, pose or generate S-SCAPE model files (.npz).
    Model {
        #[command(subcommand)]
        cmd: ModelCmd,
    },
    /// Import a model directory of the authors' release (model.dat, meanShape.mat,
    /// evectors.mat, evalues.mat) as a bodyfit model file.
    ImportHumanshape {
        /// The release's model directory.
        dir: PathBuf,
        /// Output model file (.npz).
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Write a model in the release's directory layout (model.dat and .mat files).
    ExportHumanshape {
        /// Model file (.npz).
        model: PathBuf,
        /// Output directory.
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Mesh and point-cloud files (PLY, OBJ).
    Mesh {
        #[command(subcommand)]
        cmd: MeshCmd,
    },
    /// Generate one MakeHuman body from phenotype parameters (needs the anny wheel).
    Body {
        /// 0 male .. 1 female.
        #[arg(long, default_value_t = 0.0)]
        gender: f64,
        /// Age in years (mapped with MakeHuman's nominal anchors).
        #[arg(long, default_value_t = 30.0)]
        age_years: f64,
        /// Muscle, 0 min .. 0.5 average .. 1 max.
        #[arg(long, default_value_t = 0.5)]
        muscle: f64,
        /// Weight, 0 min .. 0.5 average .. 1 max.
        #[arg(long, default_value_t = 0.5)]
        weight: f64,
        /// Proportions, 0 ideal .. 1 uncommon.
        #[arg(long, default_value_t = 0.5)]
        proportions: f64,
        /// Target stature in mm (the height parameter is solved for it).
        #[arg(long, default_value_t = 1756.0)]
        stature_mm: f64,
        /// Write the template-topology version (about 6,500 vertices) instead of the full body.
        #[arg(long)]
        template: bool,
        /// The anny 0.6.2 wheel (default: $BODYFIT_ANNY_WHEEL or target/anny/).
        #[arg(long)]
        wheel: Option<PathBuf>,
        /// Output mesh (.ply or .obj, mm, z up).
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Build the registration template from the MakeHuman body and write it as a pose-only
    /// model (0 components), with a report of how well it covers the full body.
    Template {
        #[arg(long)]
        wheel: Option<PathBuf>,
        /// Output model file (.npz).
        #[arg(short, long)]
        out: PathBuf,
        /// Also write the report (JSON) here.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Vertex count (default 6,500: the project's template; others for scaling studies).
        #[arg(long)]
        vertices: Option<usize>,
    },
    /// Sample a population and report its statures (histogram by sex); optionally write the
    /// subjects (phenotypes, modifiers, postures) and their template-topology meshes.
    Population {
        /// broad or narrow.
        #[arg(long, default_value = "broad")]
        kind: bodyfit::population::sampler::Population,
        #[arg(long, default_value_t = 1000)]
        n: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        wheel: Option<PathBuf>,
        /// Write subjects.json and meshes/ID.ply (template topology, posed, mm) here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Learn an S-SCAPE model: from a generated population, or from registered meshes in
    /// one template topology (PLY/OBJ, mm, standard posture) with `--template-model`.
    Learn {
        /// Registered meshes (all in the template's topology).
        meshes: Vec<PathBuf>,
        /// A model whose topology, rig, landmarks and regions the meshes share.
        #[arg(long)]
        template_model: Option<PathBuf>,
        /// Learn from a generated population instead: broad or narrow.
        #[arg(long)]
        population: Option<bodyfit::population::sampler::Population>,
        /// Number of bodies sampled.
        #[arg(long, default_value_t = 1000)]
        n: usize,
        /// Seed of the population.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Shape components kept.
        #[arg(long, default_value_t = 50)]
        components: usize,
        /// Learn from the bodies in their sampled postures instead of the common rest
        /// posture (an unnormalized space: posture variation leaks into the shape space).
        #[arg(long)]
        posed: bool,
        /// With --population (rest posture): learn a joint regressor from the rig's joint
        /// centres instead of the min-weight rule (joint error 31 -> 2-4 mm; stored in the
        /// model file).
        #[arg(long)]
        learn_joints: bool,
        #[arg(long)]
        wheel: Option<PathBuf>,
        /// Output model file (.npz).
        #[arg(short, long)]
        out: PathBuf,
    },
    /// The main job: a body from a front and a back depth frame (Helten et al. protocol).
    Reconstruct {
        /// Front frame: 16-bit PNG (depth scale units per metre), float EXR (m), or a
        /// segmented point cloud (PLY/OBJ, see --units).
        #[arg(long)]
        front: PathBuf,
        /// Back frame (as --front).
        #[arg(long)]
        back: PathBuf,
        /// Open3D intrinsics JSON (default: intrinsics.json or Open3D's intrinsic.json beside
        /// the frame, else Kinect v1/v2 by frame size, with a warning).
        #[arg(long)]
        intrinsics: Option<PathBuf>,
        /// Units per metre of PNG depth [default: the intrinsics file's depth_scale, else 1000].
        #[arg(long)]
        depth_scale: Option<f64>,
        /// Units of point-cloud inputs.
        #[arg(long, value_enum, default_value = "auto")]
        units: cmd_reconstruct::Units,
        /// Model: a .npz file, or builtin:broad / builtin:narrow (compiled in).
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
        model: PathBuf,
        /// Shape components of the result (0: every component the fit runs with, the most
        /// accurate body, or 20 with --fit-components 0; the paper's protocol reports 20,
        /// 30, 40, 50).
        #[arg(long, default_value_t = 0)]
        components: usize,
        /// Shape components the fits run with (at least --components, at most the model's);
        /// the result keeps the first --components: pose is estimated against the richer
        /// space, so shape detail beyond --components is not taken up by the joint angles.
        /// `evaluate` fits the laser scan the same way. --fit-components 0: no richer space.
        #[arg(long, default_value_t = 50)]
        fit_components: usize,
        /// Landmarks placed on the front frame (CAESAR .lnd or JSON `{"landmarks": {name:
        /// [x, y, z]}}`, mm unless `"units": "m"`; the frame's camera coordinates; e.g. the
        /// 14 of a fixture's front_landmarks.json): the starting pose and a landmark term.
        #[arg(long)]
        landmarks_front: Option<PathBuf>,
        /// Landmarks placed on the back frame (as --landmarks-front).
        #[arg(long)]
        landmarks_back: Option<PathBuf>,
        /// Person mask of the front frame (PNG of the frame's size, non-zero = person; e.g.
        /// a body-index or segmentation mask): skips the person search, keeps the floor.
        #[arg(long)]
        mask_front: Option<PathBuf>,
        /// Person mask of the back frame (as --mask-front).
        #[arg(long)]
        mask_back: Option<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Compare a reconstruction with the same model fitted to a laser scan of the person.
    Evaluate {
        /// A directory written by `reconstruct`.
        #[arg(long)]
        fit: PathBuf,
        /// The laser scan (PLY/OBJ points with normals, mm).
        #[arg(long)]
        scan: PathBuf,
        /// Its landmarks (CAESAR .lnd or JSON).
        #[arg(long)]
        scan_landmarks: Option<PathBuf>,
        /// The true body in the model's topology in its standard posture (e.g. a fixture's
        /// truth_rest.ply): also report the errors against it (per vertex; surface distance
        /// both ways against truth_front.ply and truth_back.ply when they lie beside it,
        /// volume, stature, torso sections, measurements, each beside the trivial baseline).
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Model (default: the one named in the fit's params.json).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Components of the paper's per-vertex comparison with the laser-scan fit (the first
        /// K of the fit; default: as reconstructed). The truth metrics are of the body as
        /// reconstructed.
        #[arg(long)]
        components: Option<usize>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Run reconstruct + evaluate on every subject of fixtures/kinect and print a table.
    Demo {
        #[arg(long, default_value = "target/demo")]
        out: PathBuf,
        /// The fixtures directory.
        #[arg(long, default_value = "fixtures")]
        fixtures: PathBuf,
        /// Also the paper's grid: broad and narrow models, 20/30/40/50 components, and broad
        /// spaces learned from 50, 100 and all (2,000) bodies beside the 1,000-body fixture
        /// space (learned into OUT/spaces/, about a minute; needs the anny wheel, else they
        /// are skipped with a note).
        #[arg(long)]
        sweep: bool,
        /// The anny 0.6.2 wheel for --sweep's training-set sizes (default:
        /// $BODYFIT_ANNY_WHEEL or target/anny/).
        #[arg(long)]
        wheel: Option<PathBuf>,
        /// Use the 14 landmarks placed on each depth frame (front_landmarks.json,
        /// back_landmarks.json: the paper's protocol) instead of the automatic start.
        #[arg(long)]
        landmarks: bool,
    },
    /// Body measurements after ISO 7250-1 (stature, girths, lengths; docs/measurements.md)
    /// of a body in the template topology in its standard posture.
    Measure {
        /// A reconstruct or register result directory, a mesh in the template topology, or a
        /// model .npz (its mean).
        path: PathBuf,
        /// Model (default: the one a reconstruct result names, else the broad fixture model).
        #[arg(long)]
        model: Option<PathBuf>,
        /// Write measurements.json here too.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Write a picture of the body with the measured curves (PNG).
        #[arg(long)]
        picture: Option<PathBuf>,
    },
    /// The main job on generated subjects nothing was tuned on (seed used nowhere else),
    /// in five postures, at 2.0-3.5 m, Kinect v1 and v2, some turning 150-210 degrees:
    /// each against its true body beside the trivial baseline (needs the anny wheel).
    Validate {
        /// Number of subjects (postures in turn: a-pose, arms-down, hands-on-hips,
        /// arms-forward, feet-apart).
        #[arg(long, default_value_t = 30)]
        n: usize,
        /// Population seed.
        #[arg(long, default_value_t = cmd_validate::VALIDATION_SEED)]
        seed: u64,
        /// Model: a .npz file, or builtin:broad / builtin:narrow (compiled in).
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
        model: PathBuf,
        /// Use the 14 landmarks recorded on each frame.
        #[arg(long)]
        landmarks: bool,
        /// The anny 0.6.2 wheel (default: $BODYFIT_ANNY_WHEEL or target/anny/).
        #[arg(long)]
        wheel: Option<PathBuf>,
        #[arg(long, default_value = "target/validate")]
        out: PathBuf,
    },
    /// Regenerate the recorded fixtures: Kinect front/back frames and laser scans of
    /// kinect/{F1,F2,F3,M1,M2,M3}, and the raw scans of scans/ (needs the anny wheel).
    Record {
        /// Output directory (the committed set lives in fixtures/).
        #[arg(long, default_value = "fixtures")]
        out: PathBuf,
        /// Seed of the subjects and of every sensor.
        #[arg(long, default_value_t = 4242)]
        seed: u64,
        /// Kinect generation: v1 or v2.
        #[arg(long, default_value = "v1")]
        kinect: bodyfit::sensor::kinect::KinectVersion,
        /// Sensor distance (mm).
        #[arg(long, default_value_t = 2500.0)]
        distance_mm: f64,
        /// Number of raw scans under scans/.
        #[arg(long, default_value_t = 16)]
        scans: usize,
        /// Points of each raw scan under scans/ (0: 12 times the template's vertex count).
        #[arg(long, default_value_t = 0)]
        scan_points: usize,
        #[arg(long)]
        wheel: Option<PathBuf>,
    },
    /// Open the viewer on a result directory (reconstruct, evaluate, demo subject, register,
    /// bootstrap), a model .npz, a PLY/OBJ mesh or point cloud, or a PNG/EXR depth frame.
    View {
        path: PathBuf,
        /// Review a bootstrap directory's last pass: A accept, R reject, S skip (saved to
        /// DIR/review.json after every key; reopening resumes).
        #[arg(long)]
        review: bool,
        /// Start on this tab.
        #[arg(long, value_enum)]
        tab: Option<ViewTab>,
        /// Window size in points, WxH.
        #[arg(long, default_value = "1280x800")]
        size: String,
        /// Save a PNG screenshot of the window after the first frames, then exit.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Orbit the camera for this many seconds and print the frame rate, then exit.
        #[arg(long)]
        orbit_seconds: Option<f64>,
        /// Keep full resolution while the camera moves (default: half resolution until it
        /// stops).
        #[arg(long)]
        full_resolution: bool,
        /// Instead of PATH's content, the benchmark scene: the model PATH's mean mesh plus
        /// this many points sampled on it.
        #[arg(long)]
        bench_points: Option<usize>,
    },
    /// Write a colour preview PNG of a depth frame (16-bit PNG or EXR).
    Preview {
        frame: PathBuf,
        /// Depth scale of a PNG frame (units per metre).
        #[arg(long, default_value_t = 1000.0)]
        depth_scale: f64,
        #[arg(short, long)]
        out: PathBuf,
    },
    /// Register a template to a scan: landmark alignment, S-SCAPE initialisation, NRD.
    Register {
        /// The scan: PLY/OBJ points (with normals, else estimated), see --units.
        #[arg(long)]
        scan: PathBuf,
        /// Scan landmarks: CAESAR .lnd or JSON ({"landmarks": {"Sellion": [x, y, z]}}).
        #[arg(long)]
        scan_landmarks: Option<PathBuf>,
        /// Template: a model (.npz or builtin:narrow) (its mean; landmarks and regions built in) or a PLY/OBJ
        /// mesh in mm with --template-landmarks.
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
        template: PathBuf,
        /// Template landmarks: JSON {"Sellion": 4121, ...} (0-based vertices); needed by a
        /// plain mesh template, and with a model they add to (or replace, by name) its own.
        #[arg(long)]
        template_landmarks: Option<PathBuf>,
        #[command(flatten)]
        opts: RegisterArgs,
        /// The true surface in template topology (generated scans): report the true
        /// correspondence error.
        #[arg(long)]
        truth: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// The paper's quality measure of any registration against its scan.
    Quality {
        /// The registered mesh (any topology, triangles needed for normals), mm.
        #[arg(long)]
        registered: PathBuf,
        /// The scan (points with normals), see --units.
        #[arg(long)]
        scan: PathBuf,
        #[arg(long, value_enum, default_value = "auto")]
        units: cmd_reconstruct::Units,
        /// Write quality.json and quality.csv (per-vertex distances) here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Register every scan of a manifest (SCAN [LANDMARKS] [TRUTH] per line): parallel,
    /// resumable, failures recorded and skipped.
    RegisterBatch {
        manifest: PathBuf,
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
        template: PathBuf,
        #[arg(long)]
        template_landmarks: Option<PathBuf>,
        #[command(flatten)]
        opts: RegisterArgs,
        /// Parallel registrations (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Only items with index % N == K (0-based), for scheduler array jobs.
        #[arg(long)]
        shard: Option<bodyfit::register::batch::Shard>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Shape-space statistics: compactness, leave-one-out generalization, specificity.
    EvaluateModel {
        model: PathBuf,
        /// Meshes in the model's topology (PLY/OBJ files in this directory), mm.
        #[arg(long)]
        data: Option<PathBuf>,
        /// Or a generated population (rest posture): broad or narrow.
        #[arg(long)]
        population: Option<bodyfit::population::sampler::Population>,
        #[arg(long, default_value_t = 1000)]
        n: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Largest number of components in the curves.
        #[arg(long, default_value_t = 50)]
        max_k: usize,
        /// Random shapes for specificity.
        #[arg(long, default_value_t = 10000)]
        samples: usize,
        #[arg(long)]
        wheel: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Posture normalization of registered meshes to the model's rest posture (NH).
    Normalize {
        /// Registered meshes in the model's topology (PLY/OBJ, mm).
        meshes: Vec<PathBuf>,
        /// nh (skeleton fit, inverse skinning, Laplacian repair of the joint regions); wsx (the
        /// model's mean takes each mesh's per-triangle stretches, i.e. its shape in the mean's
        /// posture); wsx-laplacian (the same with localized Laplacian coordinates).
        #[arg(long, default_value = "nh")]
        method: String,
        /// The model: its skeleton, weights, joint regressor and shape space.
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_MODEL)]
        model: PathBuf,
        /// Output directory: one normalized mesh per input, same file name.
        #[arg(long)]
        out: PathBuf,
    },
    /// Bootstrapping: passes of registration, review and learning a new space.
    Bootstrap {
        /// Manifest of the scans (SCAN [LANDMARKS] [TRUTH] per line).
        manifest: PathBuf,
        /// The model initialising the first pass.
        #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
        init_model: PathBuf,
        #[arg(long, default_value_t = 5)]
        passes: usize,
        /// Review decisions ({"decisions": {"S01": "accept"|"reject"|"skip"}}); scans without
        /// one are decided by the thresholds.
        #[arg(long)]
        review: Option<PathBuf>,
        /// Automatic acceptance: fraction of vertices below 10 mm at least this.
        #[arg(long, default_value_t = 0.85)]
        min_quality: f64,
        /// Automatic acceptance: mean landmark residual at most this (mm).
        #[arg(long, default_value_t = 30.0)]
        max_landmark_mm: f64,
        #[command(flatten)]
        opts: RegisterArgs,
        #[arg(long)]
        jobs: Option<usize>,
        #[arg(long)]
        out: PathBuf,
    },
    /// The paper's experiments on the open population, with REPORT.md (findings 1-5).
    Experiment {
        /// Which experiment set: paper.
        #[arg(value_parser = ["paper"])]
        which: String,
        /// small (a few minutes on 2 cores) or full.
        #[arg(long, default_value = "small")]
        scale: String,
        /// Sections to run: all, or a comma-separated subset of registration, bootstrap,
        /// posture, depth (depth includes the training-set size study).
        #[arg(long, default_value = "all")]
        sections: String,
        #[arg(long, default_value = "fixtures")]
        fixtures: PathBuf,
        #[arg(long)]
        wheel: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Release-mode benchmarks of the hot paths (median, min, max over repetitions).
    Bench {
        /// Fewer repetitions.
        #[arg(long)]
        quick: bool,
        /// Only the groups whose name contains this: model, solvers, sensors, registration,
        /// protocol, viewer.
        #[arg(long)]
        only: Option<String>,
        /// Also write the results as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
    },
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
        #[arg(long)]
        wheel: Option<PathBuf>,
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

#[derive(Subcommand)]
enum MeshCmd {
    /// Print vertex, face and normal counts, bounds and area of a mesh file.
    Info { file: PathBuf },
    /// Convert between PLY (binary or ASCII) and OBJ.
    Convert {
        input: PathBuf,
        output: PathBuf,
        /// Write ASCII PLY.
        #[arg(long)]
        ascii: bool,
        /// Unit of the output (mm or m): the positions are converted from the input's unit
        /// (its `comment units`/`# units` line, else mm, or --from-units) and the unit is
        /// written into the file.
        #[arg(long, default_value = "mm")]
        units: String,
        /// Unit of the input when the file does not state one (mm or m).
        #[arg(long)]
        from_units: Option<String>,
    },
}

/// Registration options shared by `register` and `register-batch`.
#[derive(clap::Args, Debug, Clone)]
struct RegisterArgs {
    /// Initialisation: the static template aligned by landmarks, or the S-SCAPE fit.
    #[arg(long, value_enum, default_value = "sscape")]
    init: InitArg,
    /// NRD weights: relaxed (b, g *= 0.25 per pass) or constant (the paper's CW).
    #[arg(long, value_enum, default_value = "relax")]
    schedule: ScheduleArg,
    /// Linear solver: exact sparse Cholesky, or the paper's L-BFGS-B (slow).
    #[arg(long, value_enum, default_value = "cholesky")]
    solver: SolverArg,
    /// NRD data term: the nearest scan point's tangent plane (no sliding onto the scan's
    /// samples), or the nearest scan point itself (the paper's release).
    #[arg(long, value_enum, default_value = "plane")]
    data_term: DataTermArg,
    /// Shape components of the S-SCAPE initialisation (at most the model's).
    #[arg(long, default_value_t = 50)]
    components: usize,
    /// Correspondence updates per NRD weight setting (3: +0.2 points of quality, +40% time).
    #[arg(long, default_value_t = 2)]
    inner: usize,
    /// Units of the scan (and its landmarks).
    #[arg(long, value_enum, default_value = "auto")]
    units: cmd_reconstruct::Units,
    /// Seed of the scan subsample (3x the template's vertex count).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Scan points used: at most this multiple of the template's vertex count.
    #[arg(long, default_value_t = 3)]
    subsample_factor: usize,
    /// Give the hands no data or landmark term (the paper's setting, for scans with poor
    /// hands); by default hands are fitted.
    #[arg(long)]
    exclude_hands: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum InitArg {
    Static,
    Sscape,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum ScheduleArg {
    Relax,
    Constant,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum DataTermArg {
    Plane,
    Point,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum SolverArg {
    Cholesky,
    Lbfgsb,
}

impl RegisterArgs {
    fn options(&self) -> bodyfit::register::RegisterOptions {
        use bodyfit::register::{DataTerm, Init, Schedule, Solver};
        bodyfit::register::RegisterOptions {
            init: match self.init {
                InitArg::Static => Init::Static,
                InitArg::Sscape => Init::Sscape,
            },
            schedule: match self.schedule {
                ScheduleArg::Relax => Schedule::Relax,
                ScheduleArg::Constant => Schedule::Constant,
            },
            solver: match self.solver {
                SolverArg::Cholesky => Solver::Cholesky,
                SolverArg::Lbfgsb => Solver::Lbfgsb,
            },
            data_term: match self.data_term {
                DataTermArg::Plane => DataTerm::Plane,
                DataTermArg::Point => DataTerm::Point,
            },
            components: self.components,
            inner_iterations: self.inner,
            seed: self.seed,
            hands: !self.exclude_hands,
            subsample_factor: self.subsample_factor,
            ..Default::default()
        }
    }
}

fn main() -> ExitCode {
    // Output piped into `head` and the like: end quietly when the reader goes away, as Unix
    // tools do, instead of panicking on the first failed print.
    #[cfg(unix)]
    // SAFETY: resetting a signal's disposition to the default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bodyfit: error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> bodyfit::Result<()> {
    match cli.cmd {
        Cmd::Model { cmd } => match cmd {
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
                cmd_population::holdout(
                    &m,
                    population,
                    n,
                    seed,
                    posed,
                    &wheel_path(wheel),
                    json.as_deref(),
                )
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
        },
        Cmd::ImportHumanshape { dir, out } => {
            let m = humanshape::import_humanshape(&dir)?;
            model::write_model(&out, &m)?;
            println!(
                "imported {} -> {} ({} vertices, {} components, {} joints)",
                dir.display(),
                out.display(),
                m.n_vertices(),
                m.n_components(),
                m.n_joints()
            );
            Ok(())
        }
        Cmd::ExportHumanshape { model, out } => {
            let m = model::read_model(&model)?;
            humanshape::export_humanshape(&m, &out)?;
            println!("wrote {}", out.display());
            Ok(())
        }
        Cmd::Mesh { cmd } => match cmd {
            MeshCmd::Info { file } => {
                let m = read_mesh(&file)?;
                let (lo, hi) = m.bounds().unwrap_or_default();
                println!("file       {}", file.display());
                println!("vertices   {}", m.len());
                println!("faces      {}", m.faces.len());
                println!(
                    "normals    {}",
                    if m.normals.is_some() { "yes" } else { "no" }
                );
                println!(
                    "colours    {}",
                    if m.colors.is_some() { "yes" } else { "no" }
                );
                println!(
                    "bounds     [{:.2}, {:.2}, {:.2}] .. [{:.2}, {:.2}, {:.2}] (file units)",
                    lo.x, lo.y, lo.z, hi.x, hi.y, hi.z
                );
                println!("area       {:.2} (file units squared)", m.area());
                Ok(())
            }
            MeshCmd::Convert {
                input,
                output,
                ascii,
                units,
                from_units,
            } => {
                let mut m = read_mesh(&input)?;
                let per_mm = |u: &str, what: &std::path::Path| match u {
                    "mm" => Ok(1.0),
                    "m" => Ok(1000.0),
                    _ => Err(bodyfit::Error::Invalid(format!(
                        "{}: units {u:?}: expected mm or m",
                        what.display()
                    ))),
                };
                let from = bodyfit::io::stated_units(&input)
                    .or(from_units)
                    .unwrap_or_else(|| "mm".into());
                let f = per_mm(&from, &input)? / per_mm(&units, &output)?;
                if f != 1.0 {
                    m.positions.iter_mut().for_each(|p| *p *= f);
                }
                if ascii && output.extension().is_some_and(|e| e == "ply") {
                    bodyfit::io::ply::write_ply(
                        &output,
                        &m,
                        &bodyfit::io::ply::PlyWriteOptions {
                            ascii: true,
                            units,
                            ..Default::default()
                        },
                    )?;
                } else {
                    write_mesh(&output, &m, &units)?;
                }
                println!(
                    "wrote {} ({} vertices, {} faces)",
                    output.display(),
                    m.len(),
                    m.faces.len()
                );
                Ok(())
            }
        },
        Cmd::Body {
            gender,
            age_years,
            muscle,
            weight,
            proportions,
            stature_mm,
            template,
            wheel,
            out,
        } => {
            let ph = bodyfit::makehuman::body::Phenotype {
                gender,
                age: bodyfit::makehuman::body::age_parameter(age_years),
                muscle,
                weight,
                height: 0.5,
                proportions,
                race: [1.0 / 3.0; 3],
            };
            cmd_population::body(ph, stature_mm, template, &wheel_path(wheel), &out)
        }
        Cmd::Population {
            kind,
            n,
            seed,
            wheel,
            out,
        } => cmd_population::population(kind, n, seed, &wheel_path(wheel), out.as_deref()),
        Cmd::Template {
            wheel,
            out,
            report,
            vertices,
        } => cmd_population::template(&wheel_path(wheel), &out, report.as_deref(), vertices),
        Cmd::Learn {
            meshes,
            template_model,
            population,
            n,
            seed,
            components,
            posed,
            learn_joints,
            wheel,
            out,
        } => cmd_population::learn(
            &meshes,
            template_model.as_deref(),
            population,
            n,
            seed,
            components,
            posed,
            learn_joints,
            &wheel_path(wheel),
            &out,
        ),
        Cmd::Reconstruct {
            front,
            back,
            intrinsics,
            depth_scale,
            units,
            model,
            components,
            fit_components,
            landmarks_front,
            landmarks_back,
            mask_front,
            mask_back,
            out,
        } => {
            let r = cmd_reconstruct::run_reconstruct(&cmd_reconstruct::Inputs {
                front,
                back,
                intrinsics,
                depth_scale,
                units,
                model,
                components,
                fit_components,
                landmarks: [landmarks_front, landmarks_back],
                masks: [mask_front, mask_back],
                out: out.clone(),
            })?;
            println!(
                "reconstructed: front {} points, back {} points kept; {:.2} s; wrote {}",
                r["points"]["front"]["kept"],
                r["points"]["back"]["kept"],
                r["timings_s"]["protocol_total"].as_f64().unwrap_or(0.0),
                out.display()
            );
            Ok(())
        }
        Cmd::Evaluate {
            fit,
            scan,
            scan_landmarks,
            truth,
            model,
            components,
            out,
        } => {
            let r = cmd_reconstruct::run_evaluate(&cmd_reconstruct::EvalInputs {
                fit,
                scan,
                scan_landmarks,
                truth,
                model,
                components,
                out: out.clone(),
            })?;
            println!(
                "mean {:.2} mm, median {:.2} mm, p90 {:.2} mm against the laser-scan fit",
                r["mean_mm"].as_f64().unwrap_or(0.0),
                r["median_mm"].as_f64().unwrap_or(0.0),
                r["p90_mm"].as_f64().unwrap_or(0.0)
            );
            println!("fraction below (mm): {}", r["fraction_below_mm"]);
            if let Some(t) = r["truth"]["mean_mm"].as_f64() {
                println!("against the true body: mean {t:.2} mm per vertex (standard posture)");
            }
            if let Ok(t) = serde_json::from_value::<bodyfit::fit::truth::TruthReport>(
                r["truth_metrics"].clone(),
            ) {
                print_truth_header();
                print_truth_row("fit", &t.fit);
                print_truth_row("baseline", &t.baseline);
            }
            println!("wrote {}", out.display());
            Ok(())
        }
        Cmd::Demo {
            out,
            fixtures,
            sweep,
            landmarks,
            wheel,
        } => {
            let mut models = vec![("broad".to_string(), fixtures.join("models/broad.npz"))];
            let comps = if sweep {
                models.push(("narrow".to_string(), fixtures.join("models/narrow.npz")));
                // The paper's training-set sizes: broad spaces from 50, 100 and all bodies
                // ("broad" above is the 1,000-body one).
                let path = wheel_path(wheel);
                match bodyfit::population::dataset::Generator::load(&path) {
                    Ok(g) => {
                        eprintln!("learning broad spaces from 50, 100 and 2000 bodies");
                        models.extend(cmd_experiment::training_size_models(
                            &g,
                            &fixtures,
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
            let rows = cmd_reconstruct::run_demo(&fixtures, &models, &comps, landmarks, &out)?;
            print_demo_summary(&rows);
            print_demo_truth(&rows);
            let json = serde_json::json!({"subjects": rows, "units": "mm; fraction_below_mm: fraction of vertices below each threshold; seconds: whole protocol per subject"});
            bodyfit::io::atomic::write_json_atomic(&out.join("report.json"), &json)?;
            println!("wrote {}", out.join("report.json").display());
            Ok(())
        }
        Cmd::Measure {
            path,
            model,
            json,
            picture,
        } => {
            let (body_model, body) = cmd_measure::body_at(
                &path,
                model.as_deref(),
                std::path::Path::new(bodyfit::model::file::DEFAULT_MODEL),
            )?;
            let m = bodyfit::measure::measure(&bodyfit::measure::Topology::of(&body_model), &body)?;
            if let Some(p) = &picture {
                bodyfit::render::pictures::measurement_picture(
                    &body_model,
                    &body,
                    &m.lines,
                    "measurements, iso 7250-1 (mm)",
                )
                .write_png(p)?;
                println!("wrote {}", p.display());
            }
            for (name, v) in m.measurements.entries() {
                println!("{:<26} {:>8.1} mm", name.trim_end_matches("_mm"), v);
            }
            for (name, s) in [
                ("chest", &m.sections.chest),
                ("waist", &m.sections.waist),
                ("hip", &m.sections.hip),
            ] {
                println!(
                    "{name:<5} section at {:>6.1} mm: width {:>6.1} mm, depth {:>6.1} mm",
                    s.height_mm, s.width_mm, s.depth_mm
                );
            }
            if let Some(j) = json {
                cmd_reconstruct::write_measurements(&j, &m)?;
                println!("wrote {}", j.display());
            }
            Ok(())
        }
        Cmd::Validate {
            n,
            seed,
            model,
            landmarks,
            wheel,
            out,
        } => {
            let g = bodyfit::population::dataset::Generator::load(&wheel_path(wheel))?;
            let t0 = std::time::Instant::now();
            let rep = cmd_validate::run_validate(
                &g,
                &cmd_validate::ValidateOptions {
                    n,
                    seed,
                    model,
                    landmarks,
                    out: out.clone(),
                },
                &progress_cli::CliProgress::new(),
            )?;
            print_validation(&rep);
            println!(
                "{} subjects in {:.1} s; wrote {}",
                rep.subjects.len(),
                t0.elapsed().as_secs_f64(),
                out.join("validation.json").display()
            );
            Ok(())
        }
        Cmd::Record {
            out,
            seed,
            kinect,
            distance_mm,
            scans,
            scan_points,
            wheel,
        } => {
            let g = bodyfit::population::dataset::Generator::load(&wheel_path(wheel))?;
            let set = bodyfit::population::capture::CaptureSettings {
                kinect,
                distance_mm,
                ..Default::default()
            };
            let t0 = std::time::Instant::now();
            bodyfit::population::capture::record_all(&g, &out, &set, seed, scans, scan_points)?;
            println!(
                "recorded kinect/ (6 subjects) and scans/ ({scans}) under {} in {:.1} s",
                out.display(),
                t0.elapsed().as_secs_f64()
            );
            Ok(())
        }
        Cmd::View {
            path,
            review,
            tab,
            size,
            screenshot,
            orbit_seconds,
            full_resolution,
            bench_points,
        } => run_view(
            &path,
            review,
            tab,
            &size,
            screenshot,
            (orbit_seconds, full_resolution),
            bench_points,
        ),
        Cmd::Preview {
            frame,
            depth_scale,
            out,
        } => {
            let f = bodyfit::sensor::depth::DepthFrame::read(&frame, depth_scale)?;
            let rgb = bodyfit::sensor::preview::depth_rgb(&f, None, None);
            bodyfit::sensor::preview::write_rgb_png(&out, f.width, f.height, rgb)?;
            println!(
                "wrote {} ({}x{}, {} valid pixels)",
                out.display(),
                f.width,
                f.height,
                f.valid_count()
            );
            Ok(())
        }
        Cmd::Register {
            scan,
            scan_landmarks,
            template,
            template_landmarks,
            opts,
            truth,
            out,
        } => cmd_register::run_register(
            &scan,
            scan_landmarks.as_deref(),
            &template,
            template_landmarks.as_deref(),
            opts.units,
            truth.as_deref(),
            &opts.options(),
            &out,
        ),
        Cmd::Quality {
            registered,
            scan,
            units,
            out,
        } => cmd_register::run_quality(&registered, &scan, units, out.as_deref()),
        Cmd::RegisterBatch {
            manifest,
            template,
            template_landmarks,
            opts,
            jobs,
            shard,
            out,
        } => cmd_register::run_batch(
            &manifest,
            &template,
            template_landmarks.as_deref(),
            &opts.options(),
            opts.units,
            jobs,
            shard,
            &out,
        ),
        Cmd::EvaluateModel {
            model,
            data,
            population,
            n,
            seed,
            max_k,
            samples,
            wheel,
            out,
        } => cmd_population::evaluate_model(
            &model,
            data.as_deref(),
            population,
            n,
            seed,
            max_k,
            samples,
            &wheel_path(wheel),
            &out,
        ),
        Cmd::Normalize {
            meshes,
            method,
            model,
            out,
        } => cmd_population::normalize(&meshes, &method, &model, &out),
        Cmd::Bootstrap {
            manifest,
            init_model,
            passes,
            review,
            min_quality,
            max_landmark_mm,
            opts,
            jobs,
            out,
        } => cmd_register::run_bootstrap(
            &manifest,
            &init_model,
            passes,
            review.as_deref(),
            min_quality,
            max_landmark_mm,
            &opts.options(),
            opts.units,
            jobs,
            &out,
        ),
        Cmd::Experiment {
            which: _,
            scale,
            sections,
            fixtures,
            wheel,
            out,
        } => cmd_experiment::run(&scale, &sections, &fixtures, &wheel_path(wheel), &out),
        Cmd::Bench { quick, only, json } => {
            let r = bodyfit::bench::run(quick, only.as_deref());
            for s in &r.skipped {
                eprintln!("bench: {s}");
            }
            println!(
                "bodyfit bench: {} profile, {} cores on the machine, {} thread used",
                r.profile, r.cores, r.threads_used
            );
            println!(
                "{:<70} {:>6} {:>10} {:>10} {:>10}",
                "case", "reps", "median ms", "min ms", "max ms"
            );
            for b in &r.results {
                println!(
                    "{:<70} {:>6} {:>10.3} {:>10.3} {:>10.3}",
                    b.name, b.reps, b.median_ms, b.min_ms, b.max_ms
                );
            }
            if let Some(p) = json {
                let s = serde_json::to_vec_pretty(&r)
                    .map_err(|e| bodyfit::Error::invalid(e.to_string()))?;
                bodyfit::io::atomic::write_bytes_atomic(&p, &s)?;
            }
            Ok(())
        }
    }
}

fn print_demo_summary(rows: &[cmd_reconstruct::DemoRow]) {
    let mut groups: Vec<(String, usize)> = rows
        .iter()
        .map(|r| (r.model.clone(), r.components))
        .collect();
    groups.dedup();
    println!("summary (mean over subjects):");
    let w = groups.iter().map(|g| g.0.len()).max().unwrap_or(5).max(5);
    println!(
        "{:<w$}  comps  joint mm  front mm  back mm  <15mm   truth mm  seconds",
        "model"
    );
    for (m, k) in groups {
        let g: Vec<&cmd_reconstruct::DemoRow> = rows
            .iter()
            .filter(|r| r.model == m && r.components == k)
            .collect();
        let n = g.len().max(1) as f64;
        let avg =
            |f: &dyn Fn(&cmd_reconstruct::DemoRow) -> f64| g.iter().map(|r| f(r)).sum::<f64>() / n;
        println!(
            "{:<w$}  {:>5}  {:>8.2}  {:>8.2}  {:>7.2}  {:>5.1}%  {:>8.2}  {:>7.2}",
            m,
            k,
            avg(&|r| r.mean_mm),
            avg(&|r| r.independent_front_mean_mm),
            avg(&|r| r.independent_back_mean_mm),
            100.0 * avg(&|r| r.fraction_below_mm.get("15").copied().unwrap_or(0.0)),
            avg(&|r| r.truth_mean_mm.unwrap_or(f64::NAN)),
            avg(&|r| r.seconds)
        );
    }
}

fn print_truth_header() {
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "against",
        "fit->tru",
        "tru->fit",
        "p90",
        "p90'",
        "volume",
        "stature",
        "chest",
        "waist",
        "hip",
        "waist w",
        "waist d"
    );
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>8} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8}",
        "truth", "mm", "mm", "mm", "mm", "%", "mm", "girth mm", "girth mm", "girth mm", "mm", "mm"
    );
}

fn print_truth_row(name: &str, e: &bodyfit::fit::truth::TruthErrors) {
    let s = |x: Option<bodyfit::fit::truth::SurfaceStats>| {
        x.map_or((f64::NAN, f64::NAN), |s| (s.mean_mm, s.p90_mm))
    };
    let (a, ap) = s(e.fit_to_truth);
    let (b, bp) = s(e.truth_to_fit);
    // The floor has no posed surfaces: "-" rather than NaN.
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.2}")
        } else {
            "-".into()
        }
    };
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>7} {:>+8.2} {:>+9.1} {:>+8.1} {:>+8.1} {:>+8.1} {:>+8.1} {:>+8.1}",
        name,
        f(a),
        f(b),
        f(ap),
        f(bp),
        e.volume_error_percent,
        e.stature_error_mm,
        e.chest.girth_mm,
        e.waist.girth_mm,
        e.hip.girth_mm,
        e.waist.width_mm,
        e.waist.depth_mm
    );
}

/// The demo's truth table: each subject's reconstructed body (first model and component
/// count) and the trivial baseline against the true body.
fn print_demo_truth(rows: &[cmd_reconstruct::DemoRow]) {
    let Some(first) = rows.first() else {
        return;
    };
    println!(
        "against the true body ({}, the body as reconstructed; baseline: the mean body at the true stature):",
        first.model
    );
    print_truth_header();
    let mine: Vec<&cmd_reconstruct::DemoRow> = rows
        .iter()
        .filter(|r| r.model == first.model && r.components == first.components)
        .collect();
    for r in &mine {
        if let Some(t) = &r.truth_metrics {
            print_truth_row(&r.id, &t.fit);
        }
    }
    let fits: Vec<&bodyfit::fit::truth::TruthErrors> = mine
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.fit))
        .collect();
    let bases: Vec<&bodyfit::fit::truth::TruthErrors> = mine
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.baseline))
        .collect();
    print_truth_row("mean", &bodyfit::fit::truth::mean_errors(&fits));
    print_truth_row("|mean|", &bodyfit::fit::truth::mean_abs_errors(&fits));
    print_truth_row("baseline", &bodyfit::fit::truth::mean_errors(&bases));
    print_truth_row("|baseline|", &bodyfit::fit::truth::mean_abs_errors(&bases));
}

fn print_validation(rep: &cmd_validate::ValidationReport) {
    println!("per subject (fit against the true body):");
    println!(
        "{:<4} {:<14} {:<3} {:>6} {:>5}",
        "id", "posture", "kin", "dist m", "turn"
    );
    print_truth_header();
    for s in &rep.subjects {
        let r = &s.recording;
        let head = format!(
            "{} {} {:?} {:.2} m {:.0} deg",
            r.id,
            r.posture.name(),
            r.kinect,
            r.distance_mm / 1000.0,
            r.back_turn_deg
        );
        match (&s.result, &s.error) {
            (Some(d), _) => {
                if let Some(t) = &d.truth_metrics {
                    print_truth_row(&r.id, &t.fit);
                    println!("           {head}; paper's measure {:.2} mm", d.mean_mm);
                }
            }
            (None, e) => println!("{head}: failed: {}", e.as_deref().unwrap_or("?")),
        }
    }
    for g in rep.groups.iter().chain(rep.overall.iter()) {
        println!(
            "group {} ({} subjects; paper's measure {:.2} mm): mean signed, mean absolute, baseline absolute",
            g.group, g.subjects, g.paper_mean_mm
        );
        print_truth_row("bias", &g.fit_mean);
        print_truth_row("|error|", &g.fit_abs);
        print_truth_row("|baseline|", &g.baseline_abs);
        if let Some(o) = &g.oracle_abs {
            print_truth_row("|floor|", o);
        }
    }
}

fn wheel_path(w: Option<PathBuf>) -> PathBuf {
    w.unwrap_or_else(bodyfit::makehuman::wheel::default_wheel_path)
}

fn model_info(m: &SScape, json: bool) -> bodyfit::Result<()> {
    let mean = m.posed(&[], &m.zero_pose());
    let stature = SScape::stature(&mean);
    let ev = |k: usize| m.explained_variance(k);
    if json {
        let v = serde_json::json!({
            "vertices": m.n_vertices(),
            "faces": m.faces.len(),
            "components": m.n_components(),
            "bones": m.n_bones(),
            "joints": m.n_joints(),
            "pose_dof": m.n_pose(),
            "landmarks": m.landmarks.len(),
            "landmark_names": m.landmarks.iter().map(|l| l.0.clone()).collect::<Vec<_>>(),
            "explained_variance": {"10": ev(10), "20": ev(20), "50": ev(50)},
            "stature_mm": stature,
            "source": m.info.source,
            "licence": m.info.licence,
        });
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

/// A tab of `bodyfit view`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum ViewTab {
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

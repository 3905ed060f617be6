//! The `bodyfit` command line: one file per command, each its clap `Args` and a `run` that
//! maps the arguments to a library operation's options, calls it and prints the result.

pub mod ansur;
pub mod bench;
pub mod body;
pub mod bootstrap;
pub mod common;
pub mod demo;
pub mod evaluate;
pub mod evaluate_model;
pub mod experiment;
pub mod humanshape;
pub mod learn;
pub mod measure;
pub mod mesh;
pub mod model;
pub mod normalize;
pub mod population;
pub mod preview;
pub mod progress;
pub mod quality;
pub mod reconstruct;
pub mod record;
pub mod register;
pub mod register_batch;
pub mod tables;
pub mod template;
pub mod validate;
pub mod view;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "bodyfit",
    version,
    about = "Statistical 3D human body shape spaces (S-SCAPE) and body reconstruction from depth sensors"
)]
pub struct Cli {
    #[command(subcommand)]
    pub cmd: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Inspect, pose or generate S-SCAPE model files (.npz).
    Model(model::Args),
    /// Import a model directory of the authors' release (model.dat, meanShape.mat,
    /// evectors.mat, evalues.mat) as a bodyfit model file.
    ImportHumanshape(humanshape::ImportArgs),
    /// Write a model in the release's directory layout (model.dat and .mat files).
    ExportHumanshape(humanshape::ExportArgs),
    /// Mesh and point-cloud files (PLY, OBJ).
    Mesh(mesh::Args),
    /// Generate one MakeHuman body from phenotype parameters (needs the anny wheel).
    Body(body::Args),
    /// Build the registration template from the MakeHuman body and write it as a pose-only
    /// model (0 components), with a report of how well it covers the full body.
    Template(template::Args),
    /// Sample a population and report its statures (histogram by sex); optionally write the
    /// subjects (phenotypes, modifiers, postures) and their template-topology meshes.
    Population(population::Args),
    /// Learn an S-SCAPE model: from a generated population, or from registered meshes in
    /// one template topology (PLY/OBJ, mm, standard posture) with `--template-model`.
    Learn(learn::Args),
    /// The main job: a body from a front and a back depth frame (Helten et al. protocol).
    Reconstruct(reconstruct::Args),
    /// Compare a reconstruction with the same model fitted to a laser scan of the person.
    Evaluate(evaluate::Args),
    /// Run reconstruct + evaluate on every subject of fixtures/kinect and print a table.
    Demo(demo::Args),
    /// Body measurements after ISO 7250-1 (stature, girths, lengths; docs/measurements.md)
    /// of a body in the template topology in its standard posture.
    Measure(measure::Args),
    /// The main job on generated subjects nothing was tuned on (seed used nowhere else),
    /// in five postures, at 2.0-3.5 m, Kinect v1 and v2, some turning 150-210 degrees:
    /// each against its true body beside the trivial baseline (needs the anny wheel).
    Validate(validate::Args),
    /// Regenerate the recorded fixtures: Kinect front/back frames and laser scans of
    /// kinect/{F1,F2,F3,M1,M2,M3}, and the raw scans of scans/ (needs the anny wheel).
    Record(record::Args),
    /// Open the viewer on a result directory (reconstruct, evaluate, demo subject, register,
    /// bootstrap), a model .npz, a PLY/OBJ mesh or point cloud, or a PNG/EXR depth frame.
    View(view::Args),
    /// Write a colour preview PNG of a depth frame (16-bit PNG or EXR).
    Preview(preview::Args),
    /// Register a template to a scan: landmark alignment, S-SCAPE initialisation, NRD.
    Register(register::Args),
    /// The paper's quality measure of any registration against its scan.
    Quality(quality::Args),
    /// Register every scan of a manifest (SCAN [LANDMARKS] [TRUTH] per line): parallel,
    /// resumable, failures recorded and skipped.
    RegisterBatch(register_batch::Args),
    /// Shape-space statistics: compactness, leave-one-out generalization, specificity.
    EvaluateModel(evaluate_model::Args),
    /// Posture normalization of registered meshes to the model's rest posture (NH).
    Normalize(normalize::Args),
    /// Bootstrapping: passes of registration, review and learning a new space.
    Bootstrap(bootstrap::Args),
    /// The paper's experiments on the open population, with REPORT.md (findings 1-5).
    Experiment(experiment::Args),
    /// Bodies (a generated population or a shape space's draws) measured by ANSUR II's
    /// definitions against the survey's 6,068 real adults: means, spreads, mass, BMI and
    /// correlations, per sex.
    Ansur(ansur::Args),
    /// Release-mode benchmarks of the hot paths (median, min, max over repetitions).
    Bench(bench::Args),
}

/// Run one command.
pub fn run(cli: Cli) -> bodyfit::Result<()> {
    match cli.cmd {
        Command::Model(a) => model::run(a),
        Command::ImportHumanshape(a) => humanshape::run_import(a),
        Command::ExportHumanshape(a) => humanshape::run_export(a),
        Command::Mesh(a) => mesh::run(a),
        Command::Body(a) => body::run(a),
        Command::Template(a) => template::run(a),
        Command::Population(a) => population::run(a),
        Command::Learn(a) => learn::run(a),
        Command::Reconstruct(a) => reconstruct::run(a),
        Command::Evaluate(a) => evaluate::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Measure(a) => measure::run(a),
        Command::Ansur(a) => ansur::run(a),
        Command::Validate(a) => validate::run(a),
        Command::Record(a) => record::run(a),
        Command::View(a) => view::run(a),
        Command::Preview(a) => preview::run(a),
        Command::Register(a) => register::run(a),
        Command::Quality(a) => quality::run(a),
        Command::RegisterBatch(a) => register_batch::run(a),
        Command::EvaluateModel(a) => evaluate_model::run(a),
        Command::Normalize(a) => normalize::run(a),
        Command::Bootstrap(a) => bootstrap::run(a),
        Command::Experiment(a) => experiment::run(a),
        Command::Bench(a) => bench::run(a),
    }
}

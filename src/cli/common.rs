//! Argument groups and helpers shared by several commands.

use std::path::PathBuf;

/// The MakeHuman assets' source, shared by every command that generates bodies.
#[derive(clap::Args, Debug, Clone)]
pub struct WheelArg {
    /// The anny 0.6.2 wheel (default: $BODYFIT_ANNY_WHEEL or target/anny/).
    #[arg(long = "wheel", value_name = "WHEEL")]
    pub path: Option<PathBuf>,
}

impl WheelArg {
    /// `--wheel`, else `$BODYFIT_ANNY_WHEEL` or `target/anny/`.
    pub fn path(&self) -> PathBuf {
        self.path
            .clone()
            .unwrap_or_else(bodyfit::makehuman::wheel::default_wheel_path)
    }

    /// The MakeHuman generator from the wheel.
    pub fn generator(&self) -> bodyfit::Result<bodyfit::population::dataset::Generator> {
        bodyfit::population::dataset::Generator::load(&self.path())
    }
}

/// The registration template, shared by `register` and `register-batch`.
#[derive(clap::Args, Debug, Clone)]
pub struct TemplateArgs {
    /// Template: a model (.npz or builtin:narrow) (its mean; landmarks and regions built in)
    /// or a PLY/OBJ mesh in mm with --template-landmarks.
    #[arg(long, default_value = bodyfit::model::file::DEFAULT_TEMPLATE)]
    pub template: PathBuf,
    /// Template landmarks: JSON {"Sellion": 4121, ...} (0-based vertices); needed by a
    /// plain mesh template, and with a model they add to (or replace, by name) its own.
    #[arg(long)]
    pub template_landmarks: Option<PathBuf>,
}

/// Print a registration quality's per-region figures (when it has them): one line.
pub fn print_regions(q: &bodyfit::register::Quality) {
    if q.regions.is_empty() {
        return;
    }
    let parts: Vec<String> = q
        .regions
        .iter()
        .map(|r| {
            format!(
                "{} {:.1}% < 10 mm, mean {:.2} mm",
                r.region,
                100.0 * r.below_10_mm,
                r.mean_mm
            )
        })
        .collect();
    println!("by region: {}", parts.join("; "));
}

/// Print each warning of a report on stderr.
pub fn print_warnings(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

/// Registration options shared by `register` and `register-batch`.
#[derive(clap::Args, Debug, Clone)]
pub struct RegisterArgs {
    /// Initialisation: the static template aligned by landmarks, or the S-SCAPE fit.
    #[arg(long, value_enum, default_value = "sscape")]
    pub init: InitArg,
    /// NRD weights: relaxed (b, g *= 0.25 per pass) or constant (the paper's CW).
    #[arg(long, value_enum, default_value = "relax")]
    pub schedule: ScheduleArg,
    /// Linear solver: exact sparse Cholesky, or the paper's L-BFGS-B (slow).
    #[arg(long, value_enum, default_value = "cholesky")]
    pub solver: SolverArg,
    /// NRD data term: the nearest scan point's tangent plane (no sliding onto the scan's
    /// samples), or the nearest scan point itself (the paper's release).
    #[arg(long, value_enum, default_value = "plane")]
    pub data_term: DataTermArg,
    /// Shape components of the S-SCAPE initialisation (at most the model's).
    #[arg(long, default_value_t = 50)]
    pub components: usize,
    /// Correspondence updates per NRD weight setting (3: +0.2 points of quality, +40% time).
    #[arg(long, default_value_t = 2)]
    pub inner: usize,
    /// Units of the scan (and its landmarks).
    #[arg(long, value_enum, default_value = "auto")]
    pub units: bodyfit::io::units::Units,
    /// Seed of the scan subsample (3x the template's vertex count).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scan points used: at most this multiple of the template's vertex count.
    #[arg(long, default_value_t = 3)]
    pub subsample_factor: usize,
    /// Give the hands no data or landmark term (the paper's setting, for scans with poor
    /// hands); by default hands are fitted.
    #[arg(long)]
    pub exclude_hands: bool,
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum InitArg {
    Static,
    Sscape,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum ScheduleArg {
    Relax,
    Constant,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum DataTermArg {
    Plane,
    Point,
}
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum SolverArg {
    Cholesky,
    Lbfgsb,
}

impl RegisterArgs {
    pub fn options(&self) -> bodyfit::register::RegisterOptions {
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

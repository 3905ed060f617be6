//! `measure` as a library operation: the body measurements (ISO 7250-1,
//! `docs/measurements.md`) of a body in the template topology, and `measurements.json`.

use crate::error::{Error, Result};
use crate::fit::engine::FitState;
use crate::fit::reconstruct::standard_posture;
use crate::geometry::Vec3;
use crate::model::SScape;
use std::path::{Path, PathBuf};

pub use crate::measure::file::{write_measurements, MeasurementsFile};

/// A body to measure: the model whose topology it has, its vertices in the standard posture
/// (model frame, mm) and what was converted or doubted on the way (one sentence each).
pub struct BodyInput {
    pub model: SScape,
    pub positions: Vec<Vec3>,
    pub notes: Vec<String>,
}

/// The body at `path` in its standard posture and the model whose topology it has: a
/// `reconstruct` result directory (its params.json: the fitted shape and scale), a
/// `register` result directory (registered.ply), a mesh in the template topology, or a model
/// `.npz` (its mean). `model` overrides the model (default: the one params.json names, else
/// `default_model`); for a reconstruct result it must be the model the fit was made with.
/// Meshes are checked ([`crate::measure::check::check_body`]): their stated units honoured,
/// metres and centimetres, a turned frame converted with a note, a shuffled vertex order or
/// NaN refused.
pub fn body_at(path: &Path, model: Option<&Path>, default_model: &Path) -> Result<BodyInput> {
    let pick = |named: Option<PathBuf>| -> PathBuf {
        model
            .map(Path::to_path_buf)
            .or(named)
            .unwrap_or_else(|| default_model.to_path_buf())
    };
    if path.is_dir() {
        let params = path.join(crate::ops::reconstruct::files::PARAMS);
        if params.exists() {
            let v = crate::ops::reconstruct::Params::read(&params)?;
            let named = v.model.as_ref().map(PathBuf::from);
            let m = crate::model::read_model(&pick(named.clone()))?;
            let mut notes = Vec::new();
            if let (Some(given), Some(named)) = (model, &named) {
                same_model(&params, &m, given, named, &mut notes)?;
            }
            let st = FitState {
                shape: v.shape,
                scale: v.scale,
                poses: Vec::new(),
            };
            if st.shape.len() > m.n_components() {
                return Err(Error::parse(&params, 0, format!("{} shape coefficients, the model has {} components: pass the fit's --model", st.shape.len(), m.n_components())));
            }
            let positions = standard_posture(&m, &st);
            return Ok(BodyInput {
                model: m,
                positions,
                notes,
            });
        }
        let reg = path.join(crate::ops::register::files::REGISTERED);
        if reg.exists() {
            return mesh_body(&reg, &pick(None));
        }
        return Err(Error::invalid(format!(
            "{}: neither a reconstruct result (params.json) nor a register result (registered.ply)",
            path.display()
        )));
    }
    if crate::model::file::is_model_path(path) {
        let m = crate::model::read_model(path)?;
        let positions = m.posed(&[], &m.zero_pose());
        return Ok(BodyInput {
            model: m,
            positions,
            notes: Vec::new(),
        });
    }
    mesh_body(path, &pick(None))
}

/// A reconstruct result's shape coefficients mean a body only in the model they were fitted
/// in: `--model` `given` must be that model (`named` by params.json), else the coefficients
/// would be read in another space (a fit made with broad measured 92 mm short in narrow).
fn same_model(
    params: &Path,
    given_model: &SScape,
    given: &Path,
    named: &Path,
    notes: &mut Vec<String>,
) -> Result<()> {
    let Ok(fitted) = crate::model::read_model(named) else {
        notes.push(format!(
            "{}: the fit's model {} cannot be read; measured with --model {} (the fit must have been made with it)",
            params.display(),
            named.display(),
            given.display()
        ));
        return Ok(());
    };
    let n = fitted
        .basis
        .len()
        .min(given_model.basis.len())
        .min(3 * 1024);
    let same = fitted.mean == given_model.mean && fitted.basis[..n] == given_model.basis[..n];
    if !same {
        return Err(Error::parse(
            params,
            0,
            format!(
                "the fit was made with {}, and --model {} is another model (the shape coefficients would mean another body): leave out --model, or pass the fit's",
                named.display(),
                given.display()
            ),
        ));
    }
    Ok(())
}

fn mesh_body(mesh: &Path, model: &Path) -> Result<BodyInput> {
    let m = crate::model::read_model(model)?;
    let mut b = crate::io::read_mesh(mesh)?;
    let mut notes = Vec::new();
    let stated = crate::io::stated_units(mesh).is_some();
    if stated && !b.positions.is_empty() {
        crate::io::units::scale_to_mm(mesh, &mut b, crate::io::units::Units::Auto, &mut notes)?;
    }
    let c =
        crate::measure::check::check_body(&m, b.positions, stated, &mesh.display().to_string())?;
    notes.extend(c.notes);
    Ok(BodyInput {
        model: m,
        positions: c.positions,
        notes,
    })
}

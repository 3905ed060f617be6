//! Units of mesh and point-cloud inputs: what a file states or its extent suggests, and the
//! conversion to millimetres (the unit everything inside bodyfit works in).

use crate::error::{Error, Result};
use crate::geometry::Mesh;
use std::path::Path;

/// Units of a point-cloud or mesh input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Units {
    /// The unit the file states (PLY `comment units: m`), else a guess from the extent
    /// (under 10 units: metres; 80-300: centimetres; else millimetres).
    Auto,
    M,
    Cm,
    Mm,
}

/// Scale a mesh or point cloud read from `path` to millimetres: `units`, else the unit the
/// file states (PLY `comment units: m`, OBJ `# units: m`), else a guess from its extent
/// (under 10 units: metres; 80-300: centimetres). What was guessed, and an extent that is
/// not a person's, go into `notes`. Returns the factor applied (1000, 10 or 1).
pub fn scale_to_mm(
    path: &Path,
    m: &mut Mesh,
    units: Units,
    notes: &mut Vec<String>,
) -> Result<f64> {
    let (lo, hi) = m
        .bounds()
        .ok_or_else(|| Error::parse(path, 0, "empty point cloud"))?;
    let extent = (hi - lo).max();
    let factor = match units {
        Units::M => 1000.0,
        Units::Cm => 10.0,
        Units::Mm => 1.0,
        Units::Auto => match crate::io::stated_units(path).as_deref() {
            Some("mm" | "millimetre" | "millimeter" | "millimetres" | "millimeters") => 1.0,
            Some("cm" | "centimetre" | "centimeter" | "centimetres" | "centimeters") => 10.0,
            Some("m" | "metre" | "meter" | "metres" | "meters") => 1000.0,
            Some(u) => {
                return Err(Error::parse(
                    path,
                    0,
                    format!(
                        "the file states units {u:?}: bodyfit reads mm, cm or m (pass --units to override)"
                    ),
                ))
            }
            None => {
                let (f, name) = if extent < 10.0 {
                    (1000.0, "metres")
                } else if (80.0..300.0).contains(&extent) {
                    (10.0, "centimetres")
                } else {
                    (1.0, "")
                };
                if f != 1.0 {
                    notes.push(format!(
                        "{} looks like {name} (extent {extent:.3}); pass --units to override",
                        path.display()
                    ));
                }
                f
            }
        },
    };
    if factor != 1.0 {
        m.positions.iter_mut().for_each(|p| *p *= factor);
    }
    let extent_mm = extent * factor;
    if !(300.0..4000.0).contains(&extent_mm) {
        notes.push(format!(
            "{} spans {extent_mm:.0} mm: is --units right?",
            path.display()
        ));
    }
    Ok(factor)
}

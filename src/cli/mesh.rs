//! `bodyfit mesh`: inspect or convert PLY/OBJ meshes and point clouds.

use bodyfit::io::{read_mesh, write_mesh};
use clap::Subcommand;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    cmd: MeshCmd,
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

pub fn run(a: Args) -> bodyfit::Result<()> {
    match a.cmd {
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
    }
}

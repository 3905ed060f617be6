//! What a body handed to `measure` (or `normalize`) must be, checked against the model whose
//! topology it claims: finite vertices, the template's vertex order, millimetres, the model's
//! frame (z up) and its standard posture. A mesh that can be brought there (metres or
//! centimetres, stored y up or in a camera's frame) is, with a note; one that cannot (a
//! shuffled vertex order, NaN) is refused with the cause. Without these checks a metres mesh
//! read stature 1.6 and a y-up one a 3,663 mm waist, with exit 0.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::SScape;

/// Edges whose length is within this factor of the template's (after the overall scale)
/// count as agreeing; real bodies stretch their edges by well under 2x (the heaviest belly
/// about 1.7x).
const EDGE_FACTOR: f64 = 2.0;
/// The fraction of agreeing edges a body in the template's vertex order reaches at least
/// (generated, posed and fitted bodies: over 99%; a shuffled order: under 60%).
const MIN_AGREEING_EDGES: f64 = 0.9;
/// A rotation from the model's frame beyond which the body is turned into it (degrees);
/// below, a leaning body is measured as it stands.
const TURN_DEG: f64 = 10.0;
/// The 95th percentile of the vertices' distance from the shape space (mm) beyond which
/// the body is said not to be in the standard posture or not a body the space describes.
/// Measured: MakeHuman bodies in the rest posture 3-4 mm (a body of the space 0), bodies in
/// the populations' sampled standing postures 10-28, an elbow bent 30 degrees 41, the arms
/// raised 30 degrees 55.
pub const POSTURE_P95_MM: f64 = 30.0;

/// A body brought into the model's frame, in mm, with what was done to it.
#[derive(Clone, Debug)]
pub struct CheckedBody {
    pub positions: Vec<Vec3>,
    /// What was converted or doubted, one sentence each (for stderr and reports).
    pub notes: Vec<String>,
    /// The 95th percentile of the vertices' distance (mm) from the model's shape space after
    /// a rigid alignment: large for another posture, or a body the space cannot describe.
    pub off_space_p95_mm: f64,
}

/// The body's unique template edges `(a, b)`, `a < b`.
fn edges(faces: &[[u32; 3]]) -> Vec<(usize, usize)> {
    let mut e: Vec<(usize, usize)> = faces
        .iter()
        .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
        .map(|(a, b)| (a.min(b) as usize, a.max(b) as usize))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

fn median(v: Vec<f64>) -> f64 {
    crate::stats::upper_median(v).unwrap_or(f64::NAN)
}

/// The body's overall size against the template's mean (the median ratio of edge lengths)
/// and the fraction of edges within [`EDGE_FACTOR`] of that ratio.
pub fn edge_agreement(model: &SScape, p: &[Vec3]) -> (f64, f64) {
    let mean = |i: usize| {
        Vec3::new(
            model.mean[3 * i],
            model.mean[3 * i + 1],
            model.mean[3 * i + 2],
        )
    };
    let ratios: Vec<f64> = edges(&model.faces)
        .into_iter()
        .filter_map(|(a, b)| {
            let t = (mean(a) - mean(b)).norm();
            (t > 1e-9).then(|| (p[a] - p[b]).norm() / t)
        })
        .collect();
    let s = median(ratios.clone());
    let agree = ratios
        .iter()
        .filter(|&&r| r >= s / EDGE_FACTOR && r <= s * EDGE_FACTOR)
        .count() as f64
        / ratios.len().max(1) as f64;
    (s, agree)
}

/// Check that `p` is a body in `model`'s topology (vertex count, finite, the template's
/// vertex order by its edge lengths) and bring it to mm: `stated_units`: the body's unit was
/// stated by its file (already converted), so a size far from a person's is an error, not a
/// guess. Returns the body in mm and the conversions made (one sentence each). `what` names
/// the input in messages.
pub fn check_order_and_units(
    model: &SScape,
    mut p: Vec<Vec3>,
    stated_units: bool,
    what: &str,
) -> Result<(Vec<Vec3>, Vec<String>)> {
    let mut notes = Vec::new();
    if p.len() != model.n_vertices() {
        return Err(Error::invalid(format!(
            "{what}: {} vertices, the model's template has {}: a body in the template topology is needed (reconstruct, register or model pose output)",
            p.len(),
            model.n_vertices()
        )));
    }
    let bad = p
        .iter()
        .filter(|q| !(q.x.is_finite() && q.y.is_finite() && q.z.is_finite()))
        .count();
    if bad > 0 {
        return Err(Error::invalid(format!(
            "{what}: {bad} of {} vertices are not finite (NaN or infinite)",
            p.len()
        )));
    }
    let (size, agree) = edge_agreement(model, &p);
    if agree.is_nan() || agree < MIN_AGREEING_EDGES {
        return Err(Error::invalid(format!(
            "{what}: not in the template's vertex order: only {:.0}% of its edges are within {EDGE_FACTOR}x of the template's lengths (a body in the template's order: over 99%); was the mesh re-ordered or re-meshed by another tool?",
            100.0 * agree
        )));
    }
    let factor = if stated_units || (0.4..2.5).contains(&size) {
        1.0
    } else if (0.0004..0.0025).contains(&size) {
        1000.0
    } else if (0.04..0.25).contains(&size) {
        10.0
    } else {
        0.0
    };
    if factor == 0.0 || !(0.4..2.5).contains(&(size * factor)) {
        return Err(Error::invalid(format!(
            "{what}: {size:.3}x the size of the model's mean body{}: not a body in mm, cm or m",
            if stated_units {
                " in its stated units"
            } else {
                ""
            }
        )));
    }
    if factor != 1.0 {
        p.iter_mut().for_each(|q| *q *= factor);
        notes.push(format!(
            "{what} looks like {} ({size:.4}x the model's size; no units stated): scaled by {factor} to mm",
            if factor == 1000.0 { "metres" } else { "centimetres" }
        ));
    }
    Ok((p, notes))
}

/// [`check_order_and_units`], then the frame and the posture `measure` needs: a body turned
/// more than [`TURN_DEG`] from the model's frame is turned into it (rigid alignment to the
/// model's mean), and one far from the shape space after that alignment (another posture,
/// or a shape the space cannot describe) gets a note.
pub fn check_body(
    model: &SScape,
    p: Vec<Vec3>,
    stated_units: bool,
    what: &str,
) -> Result<CheckedBody> {
    let (mut p, mut notes) = check_order_and_units(model, p, stated_units, what)?;
    let mean = model.mean_positions();
    let rigid = crate::geometry::align::absolute_orientation(&p, &mean, None, false)?;
    let angle = ((rigid.rotation.trace() - 1.0) / 2.0)
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    let aligned: Vec<Vec3> = p.iter().map(|q| rigid.apply(q)).collect();
    if angle > TURN_DEG {
        notes.push(format!(
            "{what} is turned {angle:.0} degrees from the model's frame (z up, facing -y; e.g. stored y up, or a camera's frame): turned into it before measuring"
        ));
        p = aligned.clone();
    }
    let off_space_p95_mm = off_space_p95(model, &aligned);
    if off_space_p95_mm > POSTURE_P95_MM {
        notes.push(format!(
            "{what}: 5% of its vertices lie more than {off_space_p95_mm:.0} mm from the model's shape space (a body in the standard posture: under 5 mm): not in the standard posture, or a shape the space does not describe; girths and lengths of the limbs may be off"
        ));
    }
    Ok(CheckedBody {
        positions: p,
        notes,
        off_space_p95_mm,
    })
}

/// The 95th percentile of the distance from each vertex of `p` (in the model's frame) to
/// its projection on the shape space (the basis is orthonormal: PCA directions).
fn off_space_p95(model: &SScape, p: &[Vec3]) -> f64 {
    let n3 = model.mean.len();
    let d: Vec<f64> = (0..n3).map(|k| p[k / 3][k % 3] - model.mean[k]).collect();
    let mut r = d.clone();
    for q in 0..model.n_components() {
        let b = &model.basis[q * n3..(q + 1) * n3];
        let (dot, nn) = b.iter().zip(&d).fold((0.0, 0.0), |(s, n), (&b, &x)| {
            (s + f64::from(b) * x, n + f64::from(b) * f64::from(b))
        });
        if nn > 0.0 {
            let c = dot / nn;
            r.iter_mut()
                .zip(b)
                .for_each(|(x, &b)| *x -= c * f64::from(b));
        }
    }
    let mut dist: Vec<f64> = r
        .chunks(3)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
        .collect();
    let k = (0.95 * (dist.len() - 1) as f64) as usize;
    *dist.select_nth_unstable_by(k, f64::total_cmp).1
}

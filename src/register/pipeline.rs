//! One scan registration, start to end (paper §3): landmark alignment, optional S-SCAPE
//! initialisation, then NRD passes under the weight schedule.

use super::nrd::{apply, Affine, AffineSystem, NrdTerms, NrdWeights, IDENTITY};
use super::quality::{quality, Quality};
use crate::error::{Error, Result};
use crate::fit::evaluate::{fit_scan, ScanFitOptions};
use crate::fit::reconstruct::posed_frame;
use crate::geometry::align::absolute_orientation;
use crate::geometry::mesh::{check_edge_manifold, edges, vertex_normals, Mesh, Vec3};
use crate::geometry::nearest::PointIndex;
use crate::model::{Region, SScape};
use crate::rng::Rng;
use crate::sensor::lnd::Landmarks;
use std::time::Instant;

/// How the template is placed before NRD.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Init {
    /// The template as it is, aligned by a landmark similarity ("plain NRD").
    Static,
    /// The S-SCAPE model fitted to the scan: landmark pose, then pose and shape ("S-SCAPE + NRD").
    Sscape,
}

/// The NRD weight schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Schedule {
    /// The paper's: `b, g *= 0.25` after each pass while `b > 1e3`.
    Relax,
    /// "CW": the same number of passes with the weights held at the relaxed schedule's last
    /// values (the paper's constant-weight variant).
    Constant,
}

/// The linear solver of each NRD step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Solver {
    /// Exact: sparse Cholesky, symbolic factorisation reused.
    Cholesky,
    /// The paper's L-BFGS-B (slow; for comparison).
    Lbfgsb,
}

/// What the NRD data term pulls a matched template vertex to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DataTerm {
    /// The nearest scan point's tangent plane: the vertex's projection onto the plane through
    /// the point with the point's normal (point-to-plane, linearised at the current vertex).
    /// Corrects the distance to the surface and leaves the vertex where it is along it, so
    /// the registration is not pulled onto the scan's sampling pattern.
    Plane,
    /// The nearest scan point itself (the paper's release). Every vertex snaps onto a sample:
    /// on a scan sampled every ~10 mm that slides vertices by a few mm along the surface.
    Point,
}

/// Options of [`register`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegisterOptions {
    pub init: Init,
    pub schedule: Schedule,
    pub solver: Solver,
    /// Targets of the NRD data term.
    pub data_term: DataTerm,
    /// Shape components of the S-SCAPE initialisation (at most the model's).
    pub components: usize,
    /// Correspondence updates per weight setting (stops earlier when the mean distance
    /// changes by less than 1e-3 relative).
    pub inner_iterations: usize,
    /// Data-term gates: distance (mm) and normal angle (degrees); head vertices use their own.
    pub gate_mm: f64,
    pub gate_deg: f64,
    pub head_gate_mm: f64,
    pub head_gate_deg: f64,
    /// Scan points kept: at most this multiple of the template's vertex count (seeded subsample).
    pub subsample_factor: usize,
    pub seed: u64,
    /// L-BFGS-B iterations per step (`Solver::Lbfgsb`).
    pub lbfgsb_iterations: u64,
    /// Use the template's hands in the initialisation and the data term, with the
    /// clean-scan settings of [`ScanFitOptions::clean_scan`]. Off: the paper's setting
    /// (hands data and landmark weights 0; CAESAR hands are poorly scanned). Our synthetic
    /// scans have clean hands, and using them is measurably better (docs/registration.md).
    pub hands: bool,
}

impl Default for RegisterOptions {
    fn default() -> Self {
        RegisterOptions {
            init: Init::Sscape,
            schedule: Schedule::Relax,
            solver: Solver::Cholesky,
            data_term: DataTerm::Plane,
            components: 50,
            inner_iterations: 2,
            gate_mm: 20.0,
            gate_deg: 60.0,
            head_gate_mm: 50.0,
            head_gate_deg: 30.0,
            subsample_factor: 3,
            seed: 1,
            lbfgsb_iterations: 500,
            hands: true,
        }
    }
}

/// A template: a mesh (mm), its landmark table and vertex regions (hands get no data or
/// landmark term; head vertices their own gate), and the model when it is one.
pub struct Template<'a> {
    pub mesh: Mesh,
    pub landmarks: Vec<(String, u32)>,
    pub regions: Vec<Region>,
    pub model: Option<&'a SScape>,
}

impl<'a> Template<'a> {
    /// The model's mean in its rest posture, with the model's landmarks and regions.
    pub fn from_model(model: &'a SScape) -> Template<'a> {
        let pos = model.posed(&[], &model.zero_pose());
        Template {
            mesh: model.mesh_from(&pos),
            landmarks: model.landmarks.clone(),
            regions: model.regions.clone(),
            model: Some(model),
        }
    }

    /// A plain mesh with a landmark table (vertex indices); every vertex in the body region.
    pub fn from_mesh(mesh: Mesh, landmarks: Vec<(String, u32)>) -> Template<'static> {
        let regions = vec![Region::Body; mesh.len()];
        Template {
            mesh,
            landmarks,
            regions,
            model: None,
        }
    }

    /// Check what registration needs: finite vertices, triangles, an edge-manifold surface,
    /// landmark indices in range.
    pub fn validate(&self, what: &str) -> Result<()> {
        self.mesh.validate(what)?;
        if self.mesh.faces.is_empty() {
            return Err(Error::Invalid(format!(
                "{what}: the template has no triangles"
            )));
        }
        check_edge_manifold(&self.mesh.faces)
            .map_err(|e| Error::Invalid(format!("{what}: the template is not a manifold: {e}")))?;
        if let Some((n, i)) = self
            .landmarks
            .iter()
            .find(|(_, i)| *i as usize >= self.mesh.len())
        {
            return Err(Error::Invalid(format!(
                "{what}: landmark {n:?} names vertex {i}, but the template has {} vertices",
                self.mesh.len()
            )));
        }
        Ok(())
    }
}

/// A scan: points and normals (mm), and its landmarks by name.
pub struct Scan {
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub landmarks: Landmarks,
    /// What reading repaired: points dropped for non-finite coordinates, normals estimated
    /// for non-finite or zero-length ones (carried into the report's warnings).
    pub warnings: Vec<String>,
}

/// Largest share of a scan's points that may be unusable (non-finite) before the scan is
/// refused rather than repaired.
pub const MAX_BAD_SHARE: f64 = 0.05;

impl Scan {
    /// From a read mesh or point cloud (mm): normals from the file, else estimated. Points
    /// with non-finite coordinates are dropped and invalid normals estimated from their
    /// neighbours (both reported in `warnings`); more than [`MAX_BAD_SHARE`] of either is
    /// an error.
    pub fn new(what: &str, mesh: &Mesh, landmarks: Landmarks) -> Result<Scan> {
        if mesh.is_empty() {
            return Err(Error::Invalid(format!("{what}: the scan has no points")));
        }
        let cloud =
            crate::geometry::normals::finite_cloud(&mesh.positions, mesh.normals.as_deref());
        let dropped = cloud.dropped;
        let share = |k: usize| k as f64 / mesh.len() as f64;
        if share(dropped) > MAX_BAD_SHARE {
            return Err(Error::Invalid(format!(
                "{what}: {dropped} of {} scan points ({:.1}%) have non-finite coordinates; at most {:.0}% can be dropped",
                mesh.len(),
                100.0 * share(dropped),
                100.0 * MAX_BAD_SHARE
            )));
        }
        let mut warnings: Vec<String> = cloud.dropped_warning(what).into_iter().collect();
        let bad = cloud.invalid_normals;
        let points = cloud.points;
        let normals = match cloud.normals {
            Some(mut n) => {
                if share(bad) > MAX_BAD_SHARE {
                    return Err(Error::Invalid(format!(
                        "{what}: {bad} of {} normals ({:.1}%) are non-finite or zero; at most {:.0}% are estimated (remove the normals to estimate them all)",
                        points.len(),
                        100.0 * share(bad),
                        100.0 * MAX_BAD_SHARE
                    )));
                }
                if crate::geometry::normals::repair_normals(&points, &mut n)? > 0 {
                    warnings.push(format!(
                        "{what}: {bad} of {} normals were non-finite or zero; estimated from their neighbours",
                        points.len()
                    ));
                }
                n
            }
            None => {
                let mut n = crate::fit::segment::estimate_normals(&points)?;
                orient_estimated(&points, &mut n)?;
                warnings.push(format!(
                    "{what}: no normals; estimated from each point's 16 neighbours, each turned away from its neighbourhood's centre (the surface bulges out)"
                ));
                n
            }
        };
        let normals = outward(what, &points, normals, &mut warnings);
        for (n, p) in &landmarks {
            if let Some(p) = p {
                if !crate::geometry::mesh::all_finite(p) {
                    return Err(Error::Invalid(format!(
                        "{what}: landmark {n:?} is not finite"
                    )));
                }
            }
        }
        if let Some(w) = landmarks_off_scan(what, &points, &landmarks)? {
            warnings.push(w);
        }
        Ok(Scan {
            points,
            normals,
            landmarks,
            warnings,
        })
    }
}

/// Landmarks an anthropometrist placed lie on the skin the scanner saw: the median distance
/// from a scan's landmarks to its nearest points beyond which they are said not to be this
/// scan's (another scan's, other units, another frame). Measured on the fixtures' scans:
/// their own landmarks 3.3 mm; another subject's, in the same frame, 17-96 mm.
pub const LANDMARKS_OFF_SCAN_MM: f64 = 10.0;

/// A warning when the landmarks lie off the scan (median distance to the nearest scan point
/// over [`LANDMARKS_OFF_SCAN_MM`]), naming the worst.
fn landmarks_off_scan(
    what: &str,
    points: &[Vec3],
    landmarks: &Landmarks,
) -> Result<Option<String>> {
    let present: Vec<(&String, Vec3)> = landmarks
        .iter()
        .filter_map(|(n, p)| p.map(|p| (n, p)))
        .collect();
    if present.is_empty() {
        return Ok(None);
    }
    let index = PointIndex::new(points)?;
    let mut d: Vec<(f64, &String)> = present
        .iter()
        .map(|(n, p)| (index.nearest(p).1, *n))
        .collect();
    d.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = d[d.len() / 2].0;
    if median <= LANDMARKS_OFF_SCAN_MM {
        return Ok(None);
    }
    let worst = d.last().expect("non-empty");
    Ok(Some(format!(
        "{what}: its landmarks lie {median:.0} mm from the scan's surface (median of {}; the farthest, {}, {:.0} mm; landmarks placed on this scan: under {LANDMARKS_OFF_SCAN_MM:.0} mm): are they this scan's, in its units and frame? The registration starts from them",
        d.len(),
        worst.1,
        worst.0
    )))
}

/// The centroid of `points` and their principal direction (unit): a standing body's long
/// axis, whatever the scan's frame.
fn long_axis(points: &[Vec3]) -> (Vec3, Vec3) {
    let n = points.len().max(1) as f64;
    let c = points.iter().fold(Vec3::zeros(), |a, p| a + p) / n;
    let cov = points.iter().fold(nalgebra::Matrix3::zeros(), |a, p| {
        let d = p - c;
        a + d * d.transpose()
    }) / n;
    let e = nalgebra::SymmetricEigen::new(cov);
    let k = e.eigenvalues.imax();
    (c, e.eigenvectors.column(k).into_owned())
}

/// Neighbours whose centre an estimated normal is turned away from: a patch of about 25 mm
/// on a laser scan's 3 mm grid, over which a body's surface is convex nearly everywhere.
const ORIENT_NEIGHBOURS: usize = 64;

/// Turn estimated normals (which face the origin, a depth sensor's) out of the body: each
/// away from the centre of its [`ORIENT_NEIGHBOURS`] nearest points, which lies inside a
/// convex surface; where that centre lies within 0.5 mm of the tangent plane (a flat or
/// saddle patch), away from the body's long axis.
fn orient_estimated(points: &[Vec3], normals: &mut [Vec3]) -> Result<()> {
    let index = PointIndex::new(points)?;
    let (c, axis) = long_axis(points);
    for (p, n) in points.iter().zip(normals.iter_mut()) {
        let near = index.nearest_n(p, ORIENT_NEIGHBOURS);
        let centre =
            near.iter().fold(Vec3::zeros(), |a, &(i, _)| a + points[i]) / near.len().max(1) as f64;
        let bulge = n.dot(&(p - centre));
        let s = if bulge.abs() > 0.5 {
            bulge
        } else {
            n.dot(&radial(p, &c, &axis))
        };
        if s < 0.0 {
            *n = -*n;
        }
    }
    Ok(())
}

/// The direction from the long axis (through `c` along `axis`) out to `p`.
fn radial(p: &Vec3, c: &Vec3, axis: &Vec3) -> Vec3 {
    let d = p - c;
    d - axis * axis.dot(&d)
}

/// A body's normals point out of it: where fewer than [`MIN_OUTWARD_SHARE`] of them point
/// away from its long axis (a mesh written with the other winding, normals flipped by a
/// tool) they are all turned, with a warning.
fn outward(
    what: &str,
    points: &[Vec3],
    mut normals: Vec<Vec3>,
    warnings: &mut Vec<String>,
) -> Vec<Vec3> {
    let (c, axis) = long_axis(points);
    let out = points
        .iter()
        .zip(&normals)
        .filter(|(p, n)| n.dot(&radial(p, &c, &axis)) > 0.0)
        .count() as f64
        / points.len().max(1) as f64;
    if out < MIN_OUTWARD_SHARE {
        normals.iter_mut().for_each(|n| *n = -*n);
        warnings.push(format!(
            "{what}: the normals point into the body ({:.0}% point away from its long axis; a body's: about 80%): turned",
            100.0 * out
        ));
    }
    normals
}

/// The share of a body's normals pointing away from its long axis below which they are
/// taken to point inwards (a laser scan's: 75-85%, its normals turned: 15-25%).
const MIN_OUTWARD_SHARE: f64 = 0.4;

/// One NRD pass in the report.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PassReport {
    pub weights: NrdWeights,
    /// Correspondence updates done.
    pub iterations: usize,
    /// Energy at the pass's solution for its last correspondences (mm^2).
    pub energy: f64,
    /// Mean distance of the matched vertices to their scan points (mm).
    pub mean_matched_mm: f64,
    /// Fraction of template vertices matched (passing the gates).
    pub matched_fraction: f64,
    pub seconds: f64,
}

/// What [`register`] reports.
#[derive(Clone, Debug, serde::Serialize)]
pub struct RegisterReport {
    pub options: RegisterOptions,
    pub landmarks_used: usize,
    /// Mean landmark distance after the alignment (mm).
    pub landmark_error_aligned_mm: f64,
    /// Mean landmark distance after the initialisation (mm).
    pub landmark_error_init_mm: f64,
    /// Mean landmark distance after NRD (mm).
    pub landmark_error_final_mm: f64,
    pub scan_points: usize,
    pub scan_points_used: usize,
    /// Quality of the initial (pre-NRD) mesh and of the result.
    pub quality_init: Quality,
    pub quality: Quality,
    pub passes: Vec<PassReport>,
    /// Stage wall times (s).
    pub seconds_align: f64,
    pub seconds_init: f64,
    pub seconds_setup: f64,
    pub seconds_nrd: f64,
    pub seconds_total: f64,
    /// S-SCAPE shape coefficients and scale of the initialisation, when used.
    pub init_shape: Option<Vec<f64>>,
    pub init_scale: Option<f64>,
    /// Diagnoses of a doubtful result (empty when all is well).
    pub warnings: Vec<String>,
}

/// A registration: the deformed template (template topology, scan frame, mm), the per-vertex
/// affines relative to the initialised template, and the report.
pub struct Registration {
    pub positions: Vec<Vec3>,
    pub initial: Vec<Vec3>,
    pub affines: Vec<Affine>,
    pub report: RegisterReport,
}

/// Landmarks present on both sides, matched by name: `(name, template vertex, scan point)`,
/// in name order, so that a registration does not depend on the order its landmarks come
/// in (a CAESAR `.lnd` file lists them by number, a JSON object by name, a Python dict as
/// it was built: the sums over them round differently).
pub fn match_landmarks(template: &Template, scan: &Scan) -> Result<Vec<(String, u32, Vec3)>> {
    let mut pairs: Vec<(String, u32, Vec3)> = scan
        .landmarks
        .iter()
        .filter_map(|(n, p)| {
            let p = (*p)?;
            let v = template.landmarks.iter().find(|(m, _)| m == n)?.1;
            Some((n.clone(), v, p))
        })
        .collect();
    pairs.sort_by(|a, b| a.0.cmp(&b.0));
    if scan.landmarks.iter().all(|l| l.1.is_none()) {
        return Err(Error::Invalid(
            "the scan has no landmarks: registration starts from them (pass --scan-landmarks: a CAESAR .lnd or landmark JSON, at least 3 the template knows)"
                .into(),
        ));
    }
    if pairs.is_empty() {
        return Err(Error::Invalid(format!(
            "no landmark names in common between the scan ({} landmarks) and the template ({}); \
             names are matched exactly (CAESAR names, e.g. \"Sellion\")",
            scan.landmarks.len(),
            template.landmarks.len()
        )));
    }
    if pairs.len() < 4 {
        return Err(Error::Invalid(format!(
            "only {} landmark(s) in common between scan and template ({}); at least 4 are needed",
            pairs.len(),
            pairs
                .iter()
                .map(|p| p.0.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(pairs)
}

fn mean_landmark_error(pos: &[Vec3], pairs: &[(String, u32, Vec3)]) -> f64 {
    pairs
        .iter()
        .map(|(_, v, p)| (pos[*v as usize] - p).norm())
        .sum::<f64>()
        / pairs.len() as f64
}

/// Keep at most `max` points, a seeded uniform subset in the original order.
pub fn subsample(
    points: &[Vec3],
    normals: &[Vec3],
    max: usize,
    seed: u64,
) -> (Vec<Vec3>, Vec<Vec3>) {
    if points.len() <= max {
        return (points.to_vec(), normals.to_vec());
    }
    let mut idx: Vec<usize> = (0..points.len()).collect();
    let mut rng = Rng::new(seed);
    for i in 0..max {
        let j = i + rng.below(idx.len() - i);
        idx.swap(i, j);
    }
    let mut keep = idx[..max].to_vec();
    keep.sort_unstable();
    (
        keep.iter().map(|&i| points[i]).collect(),
        keep.iter().map(|&i| normals[i]).collect(),
    )
}

/// The weight settings of a schedule: one landmark-only pass, then data passes.
pub fn schedule_weights(s: Schedule) -> Vec<NrdWeights> {
    let mut out = vec![NrdWeights {
        data: 0.0,
        smooth: 1e6,
        landmark: 1e-3,
    }];
    let (mut b, mut g) = (1e6, 1e-3);
    let mut relaxed = Vec::new();
    while b > 1e3 {
        relaxed.push(NrdWeights {
            data: 1.0,
            smooth: b,
            landmark: g,
        });
        b *= 0.25;
        g *= 0.25;
    }
    match s {
        Schedule::Relax => out.extend(relaxed),
        Schedule::Constant => {
            let last = *relaxed.last().expect("at least one pass");
            out.extend(std::iter::repeat_n(last, relaxed.len()));
        }
    }
    out
}

/// Data terms for the current deformed vertices: the nearest scan point of each, kept when it
/// passes the distance and normal gates (head vertices: their own gates; hands only when
/// `o.hands`); the target is that point or the vertex's projection onto its tangent plane
/// (`o.data_term`).
/// Returns the terms, the matched count and the mean matched distance (mm).
fn correspondences(
    template: &Template,
    pos: &[Vec3],
    index: &PointIndex,
    scan_pts: &[Vec3],
    scan_nrm: &[Vec3],
    o: &RegisterOptions,
) -> (Vec<(f64, Vec3)>, usize, f64) {
    use rayon::prelude::*;
    let normals = vertex_normals(pos, &template.mesh.faces);
    let cos_body = o.gate_deg.to_radians().cos();
    let cos_head = o.head_gate_deg.to_radians().cos();
    let data: Vec<(f64, Vec3, f64)> = pos
        .par_iter()
        .enumerate()
        .map(|(i, v)| {
            let region = template.regions[i];
            if region == Region::Hands && !o.hands {
                return (0.0, *v, 0.0);
            }
            let (j, d) = index.nearest(v);
            let (gate, cos) = if region == Region::Head {
                (o.head_gate_mm, cos_head)
            } else {
                (o.gate_mm, cos_body)
            };
            if d < gate && normals[i].dot(&scan_nrm[j]) > cos {
                let target = match o.data_term {
                    DataTerm::Point => scan_pts[j],
                    DataTerm::Plane => {
                        let n = scan_nrm[j];
                        let nn = n.norm_squared();
                        if nn > 0.0 {
                            v + n * (n.dot(&(scan_pts[j] - v)) / nn)
                        } else {
                            scan_pts[j]
                        }
                    }
                };
                (1.0, target, d)
            } else {
                (0.0, *v, 0.0)
            }
        })
        .collect();
    let matched = data.iter().filter(|d| d.0 > 0.0).count();
    let mean = data.iter().map(|d| d.2).sum::<f64>() / matched.max(1) as f64;
    (
        data.into_iter().map(|(w, c, _)| (w, c)).collect(),
        matched,
        mean,
    )
}

/// Register a template to a scan. The result is in the scan's frame (mm): 1. a similarity
/// from the matched landmarks, 2. the initialisation (the S-SCAPE fit, or the aligned
/// template), 3. NRD over the weight schedule; then the report and its diagnoses.
pub fn register(template: &Template, scan: &Scan, o: &RegisterOptions) -> Result<Registration> {
    let t_all = Instant::now();
    template.validate("template")?;
    if o.init == Init::Sscape && template.model.is_none() {
        return Err(Error::Invalid(
            "--init sscape needs a model template (.npz); this template is a plain mesh".into(),
        ));
    }
    let pairs = match_landmarks(template, scan)?;
    let (scan_pts, scan_nrm) = subsample(
        &scan.points,
        &scan.normals,
        o.subsample_factor.max(1) * template.mesh.len(),
        o.seed,
    );
    // 1. Similarity from the matched landmarks (Horn, with scale).
    let t0 = Instant::now();
    let src: Vec<Vec3> = pairs
        .iter()
        .map(|(_, v, _)| template.mesh.positions[*v as usize])
        .collect();
    let dst: Vec<Vec3> = pairs.iter().map(|(_, _, p)| *p).collect();
    let sim = absolute_orientation(&src, &dst, None, true)?;
    let aligned: Vec<Vec3> = template
        .mesh
        .positions
        .iter()
        .map(|p| sim.apply(p))
        .collect();
    let seconds_align = t0.elapsed().as_secs_f64();
    let landmark_error_aligned_mm = mean_landmark_error(&aligned, &pairs);
    // 2. Initialisation.
    let t1 = Instant::now();
    let (initial, init_shape, init_scale) =
        initialise(template, scan, &scan_pts, &scan_nrm, aligned, o)?;
    let seconds_init = t1.elapsed().as_secs_f64();
    let landmark_error_init_mm = mean_landmark_error(&initial, &pairs);
    // 3. NRD.
    let t2 = Instant::now();
    let sys = AffineSystem::new(&initial, &edges(&template.mesh.faces))?;
    let index = PointIndex::new(&scan_pts)?;
    let landmarks: Vec<(u32, Vec3)> = pairs
        .iter()
        .filter(|(_, v, _)| o.hands || template.regions[*v as usize] != Region::Hands)
        .map(|(_, v, p)| (*v, *p))
        .collect();
    let seconds_setup = t2.elapsed().as_secs_f64();
    let t3 = Instant::now();
    let data = NrdData {
        sys: &sys,
        index: &index,
        points: &scan_pts,
        normals: &scan_nrm,
        landmarks: &landmarks,
    };
    let (affines, pos, passes) = nrd(template, &initial, &data, o)?;
    let seconds_nrd = t3.elapsed().as_secs_f64();
    let registered = Mesh::new(pos.clone(), template.mesh.faces.clone());
    let init_mesh = Mesh::new(initial.clone(), template.mesh.faces.clone());
    let full_scan = Mesh {
        positions: scan.points.clone(),
        normals: Some(scan.normals.clone()),
        faces: vec![],
        colors: None,
    };
    let mut report = RegisterReport {
        options: o.clone(),
        landmarks_used: pairs.len(),
        landmark_error_aligned_mm,
        landmark_error_init_mm,
        landmark_error_final_mm: mean_landmark_error(&pos, &pairs),
        scan_points: scan.points.len(),
        scan_points_used: scan_pts.len(),
        quality_init: quality(&init_mesh, &full_scan)?.with_regions(&template.regions),
        quality: quality(&registered, &full_scan)?.with_regions(&template.regions),
        passes,
        seconds_align,
        seconds_init,
        seconds_setup,
        seconds_nrd,
        seconds_total: t_all.elapsed().as_secs_f64(),
        init_shape,
        init_scale,
        warnings: scan.warnings.clone(),
    };
    diagnose(&mut report)?;
    Ok(Registration {
        positions: pos,
        initial,
        affines,
        report,
    })
}

/// The initialised template: the S-SCAPE fit to the (subsampled) scan posed in its frame,
/// with its shape and scale, or the landmark-aligned template itself.
#[allow(clippy::type_complexity)]
fn initialise(
    template: &Template,
    scan: &Scan,
    scan_pts: &[Vec3],
    scan_nrm: &[Vec3],
    aligned: Vec<Vec3>,
    o: &RegisterOptions,
) -> Result<(Vec<Vec3>, Option<Vec<f64>>, Option<f64>)> {
    match (o.init, template.model) {
        (Init::Sscape, Some(model)) => {
            let mesh = Mesh {
                positions: scan_pts.to_vec(),
                normals: Some(scan_nrm.to_vec()),
                faces: Vec::new(),
                colors: None,
            };
            let (st, _) = fit_scan(
                model,
                &mesh,
                &scan.landmarks,
                o.components,
                &if o.hands {
                    ScanFitOptions::clean_scan()
                } else {
                    ScanFitOptions::default()
                },
            )?;
            Ok((
                posed_frame(model, &st, 0),
                Some(st.shape.clone()),
                Some(st.scale),
            ))
        }
        _ => Ok((aligned, None, None)),
    }
}

/// What NRD fits to: the affine system over the template, the scan's points (with their
/// index and normals) and the landmark pairs (template vertex, scan point).
struct NrdData<'a> {
    sys: &'a AffineSystem,
    index: &'a PointIndex,
    points: &'a [Vec3],
    normals: &'a [Vec3],
    landmarks: &'a [(u32, Vec3)],
}

/// NRD from `initial` over the weight schedule: at each weight setting, up to
/// `inner_iterations` correspondence updates and solves. Returns the affines, the deformed
/// vertices and a report per pass.
fn nrd(
    template: &Template,
    initial: &[Vec3],
    d: &NrdData,
    o: &RegisterOptions,
) -> Result<(Vec<Affine>, Vec<Vec3>, Vec<PassReport>)> {
    let mut affines = vec![IDENTITY; initial.len()];
    let mut pos = initial.to_vec();
    let mut passes = Vec::new();
    for w in schedule_weights(o.schedule) {
        let tp = Instant::now();
        let mut rep = PassReport {
            weights: w,
            iterations: 0,
            energy: 0.0,
            mean_matched_mm: 0.0,
            matched_fraction: 0.0,
            seconds: 0.0,
        };
        let inner = if w.data == 0.0 {
            1
        } else {
            o.inner_iterations.max(1)
        };
        let mut last_mean = f64::INFINITY;
        for _ in 0..inner {
            let (data, matched, mean) = if w.data > 0.0 {
                correspondences(template, &pos, d.index, d.points, d.normals, o)
            } else {
                (vec![(0.0, Vec3::zeros()); pos.len()], 0, 0.0)
            };
            let terms = NrdTerms {
                data,
                landmarks: d.landmarks.to_vec(),
            };
            affines = match o.solver {
                Solver::Cholesky => d.sys.solve(&w, &terms)?,
                Solver::Lbfgsb => d
                    .sys
                    .solve_lbfgsb(&w, &terms, &affines, o.lbfgsb_iterations)?,
            };
            pos = initial
                .iter()
                .zip(&affines)
                .map(|(p, a)| apply(a, p))
                .collect();
            rep.iterations += 1;
            rep.energy = d.sys.energy(&w, &terms, &affines);
            rep.mean_matched_mm = mean;
            rep.matched_fraction = matched as f64 / pos.len() as f64;
            if (last_mean - mean).abs() < 1e-3 * mean.max(1e-9) {
                break;
            }
            last_mean = mean;
        }
        rep.seconds = tp.elapsed().as_secs_f64();
        passes.push(rep);
    }
    Ok((affines, pos, passes))
}

/// Diagnoses of a registration: one that matched little of the template is not a result
/// (an error); a partial match, far landmarks or few counted vertices are warnings.
fn diagnose(report: &mut RegisterReport) -> Result<()> {
    let matched = report.passes.last().map_or(0.0, |p| p.matched_fraction);
    if matched < 0.2 {
        return Err(Error::Invalid(format!(
            "registration failed: only {:.0}% of the template found scan points within the gates in the last pass (landmark residual {:.0} mm after the initialisation); check that scan and landmarks are in the same frame and units",
            100.0 * matched,
            report.landmark_error_init_mm
        )));
    }
    if matched < 0.6 {
        report.warnings.push(format!(
            "only {:.0}% of the template matched the scan in the last pass: a partial scan, or a poor initialisation",
            100.0 * matched
        ));
    }
    if report.landmark_error_final_mm > 50.0 {
        report.warnings.push(format!(
            "landmarks end {:.0} mm from their scan positions on average: wrong names or units?",
            report.landmark_error_final_mm
        ));
    }
    if report.quality.counted_fraction < 0.5 {
        report.warnings.push(format!(
            "only {:.0}% of the registered vertices have a compatible scan point within 50 mm",
            100.0 * report.quality.counted_fraction
        ));
    }
    Ok(())
}

/// Parse a template landmark table held in memory: JSON object of name -> 0-based vertex
/// index below `n_vertices` (`path` names the input in errors).
pub fn parse_template_landmarks(
    path: &std::path::Path,
    bytes: &[u8],
    n_vertices: usize,
) -> Result<Vec<(String, u32)>> {
    let v: serde_json::Value = serde_json::from_slice(bytes)
        .map_err(|e| Error::parse(path, e.line(), format!("not JSON: {e}")))?;
    let obj = v
        .as_object()
        .ok_or_else(|| Error::parse(path, 0, "expected an object {\"name\": vertex index}"))?;
    let mut out = Vec::new();
    for (n, i) in obj {
        let i = i
            .as_u64()
            .filter(|&i| (i as usize) < n_vertices)
            .ok_or_else(|| {
                Error::parse(
                    path,
                    0,
                    format!("landmark {n:?}: expected a vertex index below {n_vertices}, got {i}"),
                )
            })?;
        out.push((n.clone(), i as u32));
    }
    Ok(out)
}

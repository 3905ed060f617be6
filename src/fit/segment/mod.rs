//! Person segmentation of raw depth frames: find the floor (RANSAC over upward-facing
//! planes), drop it, split the rest into connected regions on the pixel grid, and keep the
//! one region of human size in front of the sensor.

use crate::error::{Error, Result};
pub use crate::geometry::pca::principal_axes;
use crate::geometry::pca::principal_axis;
use crate::geometry::{Mesh, Vec3};
use crate::rng::Rng;
use crate::sensor::camera::Intrinsics;
use crate::sensor::depth::DepthFrame;
use std::path::Path;

mod cloud;
mod planes;
mod smooth;
mod wall;
mod warnings;

pub use cloud::{from_cloud, ISOLATED_MM, ISOLATED_NEIGHBOURS};
use cloud::{not_isolated, retain};
use planes::{best_plane, plane_inliers_axes, plane_sample};
pub use planes::{find_floor, FLOOR_BELOW_MM, FLOOR_CUT_MM, FLOOR_MAX_BELOW, FLOOR_MIN_SPREAD_MM};
pub use smooth::{estimate_normals, smooth_points, smooth_points_along_rays, RAY_SMOOTH_MAX_MM};
use wall::person_apart_from_wall;
pub use wall::{find_wall, WALL_CUT_MM, WALL_MIN_SHARE, WALL_MIN_SPREAD_MM};
pub use warnings::{
    cut_edges, edge_warning, far_warning, no_floor_warning, same_view, shared_readings, BodyPart,
    CutEdge, EDGE_CUT_PIXELS, FAR_MM, FEW_POINTS, SAME_VIEW_MM, SAME_VIEW_SHARE,
};

/// A segmented person, camera frame (mm).
#[derive(Clone, Debug)]
pub struct Segmented {
    pub points: Vec<Vec3>,
    /// Normals the input supplied (a point-cloud file's), one per point; None for depth
    /// frames, whose normals are estimated where they are needed (`reconstruct::target`).
    pub normals: Option<Vec<Vec3>>,
    /// Pixel index of each point.
    pub pixels: Vec<usize>,
    /// The depth camera's intrinsics, for a person segmented from a depth frame (the pixels
    /// index its grid); None for a point cloud.
    pub intrinsics: Option<Intrinsics>,
    /// The frame's depth per pixel (mm, 0 without a reading), beside `intrinsics`: what the
    /// sensor saw around the person (free space); empty for a point cloud.
    pub depth_mm: Vec<f32>,
    /// The floor plane `up · p = offset` (up unit, pointing away from the floor), if found
    /// or assumed.
    pub floor: Option<(Vec3, f64)>,
    /// Whether `floor` is assumed, not seen: a frame without a floor in view, its soles
    /// taken at the lowest person points along the person's long axis.
    pub floor_assumed: bool,
    /// Up direction in the camera frame (the floor normal, else the person's long axis).
    pub up: Vec3,
    /// Pixels with a reading, and pixels kept for the person.
    pub valid_pixels: usize,
    pub kept: usize,
    /// Whether the frame's edge cuts off the lowest (the feet: `.0`) or the highest (the head:
    /// `.1`) part of the person ([`cut_edges`]); false for a point cloud.
    pub unseen: (bool, bool),
    /// What reading the input repaired (a point cloud's non-finite points dropped, invalid
    /// normals estimated), for the report.
    pub warnings: Vec<String>,
}

/// The long axis of a point set, oriented towards image-up.
pub fn long_axis(points: &[Vec3]) -> Vec3 {
    let v = principal_axis(&principal_axes(points, 1).1, false);
    if v.y > 0.0 {
        -v
    } else {
        v
    }
}

/// Segment the person of a raw frame (`path` names it in errors): remove the floor, split
/// the rest into connected regions, find the one person-sized region (with the fragments
/// of the same person beside it), and keep all of it.
pub fn segment_frame(path: &Path, f: &DepthFrame, k: &Intrinsics) -> Result<Segmented> {
    f.check(path, k)?;
    let (cloud, pix) = f.to_points(k, None);
    let valid = cloud.len();
    let floor = find_floor(&cloud.positions, 17);
    let (w, h) = (f.width, f.height);
    // Pixel -> its point when it is above the floor (candidates), else usize::MAX.
    let mut point_of = vec![usize::MAX; w * h];
    for (e, &p) in pix.iter().enumerate() {
        let above = floor
            .map(|(n, d)| n.dot(&cloud.positions[e]) - d)
            .unwrap_or(f64::INFINITY);
        if above > FLOOR_CUT_MM {
            point_of[p] = e;
        }
    }
    let up_guess = floor.map(|f| f.0).unwrap_or(Vec3::new(0.0, -1.0, 0.0));
    let first = person_candidates(&Grid::new(w, h, &point_of, &cloud.positions), up_guess);
    let mut warnings = Vec::new();
    // No person: perhaps a wall close behind, joined to the person by flying pixels.
    let apart = if first.2.is_empty() {
        person_apart_from_wall(
            path,
            &Grid::new(w, h, &point_of, &cloud.positions),
            up_guess,
        )
    } else {
        None
    };
    let (point_of, (comp, regions, human)) = match apart {
        Some((alone, found, said)) => {
            warnings.push(said);
            (alone, found)
        }
        None => (point_of, first),
    };
    let g = Grid::new(w, h, &point_of, &cloud.positions);
    if human.is_empty() {
        return Err(Error::parse(
            path,
            0,
            format!(
                "no person found: none of the {} regions left after removing the floor is human-sized (0.8-2.5 m tall, under 1.6 m wide, 1000+ pixels, not flat); {}",
                regions.len(),
                why_no_person(&g, &regions, up_guess, floor.is_some())
            ),
        ));
    }
    let members = person_regions(path, &g, &regions, &human, up_guess)?;
    let (points, pixels) = keep_regions(path, &g, &comp, &regions, &members)?;
    Ok(Segmented::of_frame(
        path,
        points,
        pixels,
        (*k, f),
        floor,
        valid,
        warnings,
        true,
    ))
}

/// Each pixel's region (`u32::MAX`: none), each region's pixels, and the person-sized
/// regions among them ([`person_candidates`]).
type Candidates = (Vec<u32>, Vec<Vec<usize>>, Vec<usize>);

/// The connected regions of `g` (each pixel's region, each region's pixels) and the
/// person-sized ones among them; a person broken into fragments (dropouts across a limb or
/// the body) is joined first when no region is person-sized.
fn person_candidates(g: &Grid, up: Vec3) -> Candidates {
    let (mut comp, mut regions) = connected_regions(g);
    let humans = |regions: &[Vec<usize>]| -> Vec<usize> {
        (0..regions.len())
            .filter(|&r| is_human(g, &regions[r], up))
            .collect()
    };
    let mut human = humans(&regions);
    if human.is_empty() {
        // Regions that come within a few pixels and 60 mm of each other, joined.
        regions = join_fragments(&regions, &mut comp, g.point_of, g.positions, g.w, g.h);
        human = humans(&regions);
    }
    (comp, regions, human)
}

/// A frame's pixel grid: its size, each pixel's point (usize::MAX: none) and the points.
struct Grid<'a> {
    w: usize,
    h: usize,
    point_of: &'a [usize],
    positions: &'a [Vec3],
}

impl<'a> Grid<'a> {
    fn new(w: usize, h: usize, point_of: &'a [usize], positions: &'a [Vec3]) -> Grid<'a> {
        Grid {
            w,
            h,
            point_of,
            positions,
        }
    }

    fn point(&self, pixel: usize) -> Vec3 {
        self.positions[self.point_of[pixel]]
    }
}

/// Connected regions of the grid's points: 4-neighbours closer than 40 mm in 3D. Returns
/// each pixel's region (u32::MAX: none) and each region's pixels.
fn connected_regions(g: &Grid) -> (Vec<u32>, Vec<Vec<usize>>) {
    let (w, h, point_of) = (g.w, g.h, g.point_of);
    let mut comp = vec![u32::MAX; w * h];
    let mut regions: Vec<Vec<usize>> = Vec::new();
    for start in 0..w * h {
        if point_of[start] == usize::MAX || comp[start] != u32::MAX {
            continue;
        }
        let id = regions.len() as u32;
        let mut stack = vec![start];
        comp[start] = id;
        let mut members = Vec::new();
        while let Some(p) = stack.pop() {
            members.push(p);
            let (u, v) = (p % w, p / w);
            let here = g.point(p);
            let mut visit = |q: usize| {
                if point_of[q] != usize::MAX
                    && comp[q] == u32::MAX
                    && (g.point(q) - here).norm() < 40.0
                {
                    comp[q] = id;
                    stack.push(q);
                }
            };
            if u > 0 {
                visit(p - 1);
            }
            if u + 1 < w {
                visit(p + 1);
            }
            if v > 0 {
                visit(p - w);
            }
            if v + 1 < h {
                visit(p + w);
            }
        }
        regions.push(members);
    }
    (comp, regions)
}

/// A region's size and shape as the person search judges it (mm).
#[derive(Clone, Copy, Debug)]
struct RegionShape {
    pixels: usize,
    /// Extent along up, and across (the camera's x made level).
    tall: f64,
    wide: f64,
    /// RMS distance from its best plane over 8 x 8 pixel blocks (see [`is_human`]).
    relief: f64,
    /// Median distance from the camera.
    distance: f64,
}

fn region_shape(g: &Grid, m: &[usize], up: Vec3) -> RegionShape {
    let w = g.w;
    let pts: Vec<Vec3> = m.iter().map(|&p| g.point(p)).collect();
    let hs: Vec<f64> = pts.iter().map(|p| p.dot(&up)).collect();
    let extent = hs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - hs.iter().cloned().fold(f64::INFINITY, f64::min);
    let side = Vec3::new(1.0, 0.0, 0.0) - up * up.x;
    let xs: Vec<f64> = pts.iter().map(|p| p.dot(&side.normalize())).collect();
    let width = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - xs.iter().cloned().fold(f64::INFINITY, f64::min);
    // Not a plane: walls and doors split by the person are flat. The region's distances
    // from its best plane, averaged over 8 x 8 pixel blocks: sensor noise averages out
    // (a Kinect v1's lattice noise is 20-25 mm at 3.5-4 m, as much as a slim person's
    // back view spreads about its plane), a body's relief does not.
    let (c, ax) = principal_axes(&pts, 4);
    let n = principal_axis(&ax, true);
    let mut blocks: std::collections::HashMap<(usize, usize), (f64, usize)> =
        std::collections::HashMap::new();
    for (&pix, q) in m.iter().zip(&pts) {
        let e = blocks
            .entry(((pix % w) / 8, (pix / w) / 8))
            .or_insert((0.0, 0));
        e.0 += n.dot(&(q - c));
        e.1 += 1;
    }
    let relief = (blocks
        .values()
        .map(|&(sum, k)| sum * sum / k as f64)
        .sum::<f64>()
        / m.len().max(1) as f64)
        .sqrt();
    let distance = median_distance(&pts).unwrap_or(0.0);
    RegionShape {
        pixels: m.len(),
        tall: extent,
        wide: width,
        relief,
        distance,
    }
}

/// The (upper) median distance of `points` from the sensor at the origin (mm); None for
/// none.
fn median_distance(points: &[Vec3]) -> Option<f64> {
    crate::stats::upper_median(points.iter().map(|p| p.norm()).collect())
}

/// Whether region `m` (pixels) is person-sized: 1000+ pixels, 0.8-2.5 m along `up`, under
/// 1.6 m wide, and not a plane.
fn is_human(g: &Grid, m: &[usize], up: Vec3) -> bool {
    if m.len() < 1000 {
        return false;
    }
    let r = region_shape(g, m, up);
    (800.0..2500.0).contains(&r.tall) && r.wide < 1600.0 && r.relief > 12.0
}

/// Why no region of a frame is a person, in words: the frame's readings (none, all beyond
/// a person's range: another depth scale or unit), the floor (not found: a camera rolled
/// or upside down, a frame with its background removed), and the largest regions with
/// what each lacks (too few pixels, too short, too tall: merged with the floor or a wall,
/// too wide: touching a wall or holding an object, flat: a wall).
fn why_no_person(g: &Grid, regions: &[Vec<usize>], up: Vec3, floor_found: bool) -> String {
    let mut said = Vec::new();
    let Some(median) = median_distance(g.positions) else {
        return "the frame has no readings at all (every pixel 0 or NaN: a depth_trunc or a mask that removes everything?)".into();
    };
    if median > 12_000.0 {
        said.push(format!(
            "the frame's median reading is {:.0} m, beyond any depth sensor's range: the depth scale or unit is wrong (an EXR or a float array holds metres; this one may hold millimetres)",
            median / 1000.0
        ));
    } else if median < 300.0 {
        said.push(format!(
            "the frame's median reading is {median:.0} mm: nearer than any depth sensor reads; the depth scale is wrong (--depth-scale: units per metre)"
        ));
    }
    if floor_found && regions.is_empty() {
        said.push(format!(
            "every one of the {} readings lies below or within {FLOOR_CUT_MM:.0} mm of the plane taken for the floor: is the frame upside down (the floor at the image's top), or does it show the floor alone?",
            g.positions.len()
        ));
    }
    if !floor_found {
        said.push("no floor was found (no large plane within 40 degrees of the image's up): the camera may be rolled or the frame upside down, or its background removed; the person is then looked for with the image's up as up".into());
    }
    let mut order: Vec<usize> = (0..regions.len()).collect();
    order.sort_by_key(|&r| std::cmp::Reverse(regions[r].len()));
    let described: Vec<String> = order
        .iter()
        .take(3)
        .map(|&r| {
            let s = region_shape(g, &regions[r], up);
            let mut why = Vec::new();
            if s.pixels < 1000 {
                why.push(format!("only {} pixels", s.pixels));
            }
            if s.tall < 800.0 {
                why.push(format!("{:.2} m tall", s.tall / 1000.0));
            } else if s.tall >= 2500.0 {
                why.push(format!(
                    "{:.1} m tall (more than a person: joined to the floor, a wall or another object?)",
                    s.tall / 1000.0
                ));
            }
            if s.wide >= 1600.0 {
                why.push(format!(
                    "{:.1} m wide (a person touching a wall, or an object held against the body?)",
                    s.wide / 1000.0
                ));
            }
            if s.relief <= 12.0 && s.pixels >= 1000 {
                why.push(format!("flat ({:.0} mm of relief: a wall or a door)", s.relief));
            }
            if why.is_empty() {
                why.push("person-sized".into());
            }
            format!(
                "{} pixels at {:.1} m: {}",
                s.pixels,
                s.distance / 1000.0,
                why.join(", ")
            )
        })
        .collect();
    if !described.is_empty() {
        said.push(format!("the largest regions: {}", described.join("; ")));
    }
    said.join("; ")
}

/// The regions of the one person among the person-sized regions `human`: the largest, and
/// other regions (200+ pixels) whose centre lies within 0.4 m of it (sideways and in
/// depth), parts of the same person (a limb cut off by a shadow band). A second
/// person-sized region elsewhere is a second person: an error.
fn person_regions(
    path: &Path,
    g: &Grid,
    regions: &[Vec<usize>],
    human: &[usize],
    up: Vec3,
) -> Result<Vec<usize>> {
    let centre = |r: usize| {
        regions[r]
            .iter()
            .fold(Vec3::zeros(), |a, &p| a + g.point(p))
            / regions[r].len() as f64
    };
    let main = *human
        .iter()
        .max_by_key(|&&r| regions[r].len())
        .expect("non-empty");
    let c0 = centre(main);
    let flat = |v: Vec3| v - up * up.dot(&v);
    let near = |r: usize| flat(centre(r) - c0).norm() < 400.0;
    let others: Vec<usize> = human
        .iter()
        .copied()
        .filter(|&r| r != main && !near(r))
        .collect();
    if !others.is_empty() {
        let describe = |r: usize| {
            let c = centre(r);
            format!(
                "{} pixels at ({:.0}, {:.0}, {:.0}) mm",
                regions[r].len(),
                c.x,
                c.y,
                c.z
            )
        };
        let list: Vec<String> = std::iter::once(main)
            .chain(others.iter().copied())
            .map(describe)
            .collect();
        return Err(Error::parse(
            path,
            0,
            format!(
                "found {} person-sized regions ({}); a frame must show exactly one person",
                others.len() + 1,
                list.join("; ")
            ),
        ));
    }
    // A fragment of the person is smaller than the person and not part of a wall: a wall
    // a few hundred mm behind the person has its centre there too (a region larger than
    // the person, wider than a person, or a flat piece of 1000+ pixels is left out).
    let fragment = |r: usize| {
        let m = &regions[r];
        if m.len() < 200 || m.len() >= regions[main].len() || !near(r) {
            return false;
        }
        let s = region_shape(g, m, up);
        s.wide < 1600.0 && (m.len() < 1000 || s.relief > 12.0)
    };
    Ok((0..regions.len())
        .filter(|&r| r == main || fragment(r))
        .collect())
}

/// The points and pixels of the person's regions `members`, the boundary pixels too:
/// dropping them (against mixed and flying pixels) thinned every fit, as the outermost ring
/// of a silhouette fixes the body's width and depth (one pixel is 6 mm at 3.2 m). Flying
/// pixels further than the link distance behind the body are not in the region anyway, and
/// the fit's robust loss takes the nearer ones. Under 1000 pixels off the regions' edges is
/// an error: fragments or an outline, not a body.
fn keep_regions(
    path: &Path,
    g: &Grid,
    comp: &[u32],
    regions: &[Vec<usize>],
    members: &[usize],
) -> Result<(Vec<Vec3>, Vec<usize>)> {
    let (w, h) = (g.w, g.h);
    let mut keep = vec![false; regions.len()];
    for &r in members {
        keep[r] = true;
    }
    let mut points = Vec::new();
    let mut pixels = Vec::new();
    let mut interior = 0usize;
    let same = |q: usize| comp[q] != u32::MAX && keep[comp[q] as usize];
    for &p in members.iter().flat_map(|&r| regions[r].iter()) {
        let (u, v) = (p % w, p / w);
        let inside = u > 0
            && v > 0
            && u + 1 < w
            && v + 1 < h
            && [p - 1, p + 1, p - w, p + w].iter().all(|&q| same(q));
        interior += inside as usize;
        points.push(g.point(p));
        pixels.push(p);
    }
    if interior < 1000 {
        return Err(Error::parse(
            path,
            0,
            format!(
                "no person found: the person-sized region has only {interior} pixels off its edges (1000+ needed): fragments or an outline, not a body"
            ),
        ));
    }
    Ok((points, pixels))
}

/// Fewest person pixels (with a reading) a mask must mark.
pub const MASK_MIN_POINTS: usize = 1000;

/// Segment a frame by a person mask (`mask_path` names it in errors): the person search
/// is skipped, the person is the masked pixels with a reading. The floor is still estimated
/// from the whole frame (it gives the up direction and the start pose's floor), and masked
/// pixels within [`FLOOR_CUT_MM`] of it are dropped (the soles, as the person search drops
/// them), as are isolated points ([`ISOLATED_MM`], counted in the warnings).
pub fn segment_masked(
    path: &Path,
    f: &DepthFrame,
    k: &Intrinsics,
    mask: &crate::sensor::depth::Mask,
    mask_path: &Path,
) -> Result<Segmented> {
    f.check(path, k)?;
    if (mask.width, mask.height) != (f.width, f.height) {
        return Err(Error::parse(
            mask_path,
            0,
            format!(
                "the mask is {}x{}, its frame {} is {}x{}",
                mask.width,
                mask.height,
                path.display(),
                f.width,
                f.height
            ),
        ));
    }
    let (cloud, pix) = f.to_points(k, None);
    let valid = cloud.len();
    let floor = find_floor(&cloud.positions, 17);
    let mut points = Vec::new();
    let mut pixels = Vec::new();
    for (p, &px) in cloud.positions.iter().zip(&pix) {
        if !mask.person[px] {
            continue;
        }
        if floor.is_some_and(|(n, d)| n.dot(p) - d <= FLOOR_CUT_MM) {
            continue;
        }
        points.push(*p);
        pixels.push(px);
    }
    let mut warnings = Vec::new();
    if points.len() < MASK_MIN_POINTS {
        return Err(Error::parse(
            mask_path,
            0,
            format!(
                "the mask marks {} pixels, {} of them with a depth reading above the floor in {} ({MASK_MIN_POINTS}+ needed): not this frame's person mask?",
                mask.count(),
                points.len(),
                path.display()
            ),
        ));
    }
    let what = mask_path.display().to_string();
    if let Some(keep) = not_isolated(&points, &what, "masked points", &mut warnings)? {
        points = retain(points, &keep);
        pixels = retain(pixels, &keep);
    }
    Ok(Segmented::of_frame(
        path,
        points,
        pixels,
        (*k, f),
        floor,
        valid,
        warnings,
        true,
    ))
}

impl Segmented {
    /// Take `up` (the camera's frame, any length) as the person's up where the frame shows
    /// no floor: the frame's up, the floor assumed at the lowest person points along it, and
    /// the no-floor warning said again. A frame with a floor in view keeps the floor's up,
    /// with a warning when `up` differs from it by more than 20 degrees. `path` names the
    /// frame in the warnings.
    pub fn assume_up(&mut self, path: &Path, up: Vec3) -> Result<()> {
        let norm = up.norm();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(Error::invalid(format!(
                "up ({}, {}, {}) is not a direction",
                up.x, up.y, up.z
            )));
        }
        let up = up / norm;
        if let (Some((seen, _)), false) = (self.floor, self.floor_assumed) {
            let deg = seen.dot(&up).clamp(-1.0, 1.0).acos().to_degrees();
            if deg > 20.0 {
                self.warnings.push(format!(
                    "{}: the floor in view stands {deg:.0} degrees from the up given (--up); the floor's up is used",
                    path.display()
                ));
            }
            return Ok(());
        }
        self.up = up;
        let said = format!("{}: no floor in view", path.display());
        if let Some(w) = self.warnings.iter_mut().find(|w| w.starts_with(&said)) {
            let by_head = self.unseen == (true, false);
            *w = no_floor_warning(path, (self.kept, self.valid_pixels), &up, by_head, true);
        }
        if self.floor_assumed {
            let heights: Vec<f64> = self.points.iter().map(|p| up.dot(p)).collect();
            self.floor = Some((up, lowest_cluster(&heights, 20, 30.0)));
        }
        Ok(())
    }

    /// A person segmented from a depth frame (points and their pixels): up is the floor's
    /// normal, else the person's long axis. A person cut by the frame's edge is said in the
    /// warnings ([`edge_warning`]).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn of_frame(
        path: &Path,
        points: Vec<Vec3>,
        pixels: Vec<usize>,
        (k, f): (Intrinsics, &DepthFrame),
        floor: Option<(Vec3, f64)>,
        valid_pixels: usize,
        mut warnings: Vec<String>,
        soles_seen: bool,
    ) -> Segmented {
        let up = floor.map(|f| f.0).unwrap_or_else(|| long_axis(&points));
        let cut = cut_edges(&pixels, f.width, f.height, &points, &up);
        let unseen = (
            cut.iter().any(|c| c.parts.contains(&BodyPart::Feet)),
            cut.iter().any(|c| c.parts.contains(&BodyPart::Head)),
        );
        let assume = floor.is_none() && soles_seen && !unseen.0;
        if floor.is_none() && soles_seen {
            let n = (points.len(), valid_pixels);
            warnings.push(no_floor_warning(
                path,
                n,
                &up,
                unseen == (true, false),
                false,
            ));
        }
        warnings.extend(edge_warning(path, &cut));
        warnings.extend(far_warning(path, &points));
        // Without a floor in view the soles stand at the lowest person points (unless the
        // frame's edge cuts the feet off, or the points are a segmented cloud's, whose
        // floor band may be cut: `soles_seen` false), and the floor term holds them there.
        let assumed = assume.then(|| {
            let heights: Vec<f64> = points.iter().map(|p| up.dot(p)).collect();
            (up, lowest_cluster(&heights, 20, 30.0))
        });
        Segmented {
            kept: points.len(),
            points,
            normals: None,
            pixels,
            intrinsics: Some(k),
            depth_mm: f.depth.iter().map(|d| d * 1000.0).collect(),
            floor: floor.or(assumed),
            floor_assumed: assumed.is_some(),
            up,
            valid_pixels,
            unseen,
            warnings,
        }
    }
}

/// Join pixel regions across gaps: two regions are one when a boundary pixel of one has a
/// pixel of the other within 8 pixels on the grid and 60 mm in 3D. `comp` (pixel -> region)
/// is relabelled to the joined regions, which are returned.
fn join_fragments(
    regions: &[Vec<usize>],
    comp: &mut [u32],
    point_of: &[usize],
    positions: &[Vec3],
    w: usize,
    h: usize,
) -> Vec<Vec<usize>> {
    const REACH: i64 = 8;
    let mut parent: Vec<usize> = (0..regions.len()).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for (r, members) in regions.iter().enumerate() {
        for &p in members {
            let (u, v) = ((p % w) as i64, (p / w) as i64);
            let boundary = [(-1, 0), (1, 0), (0, -1), (0, 1)].iter().any(|(du, dv)| {
                let (x, y) = (u + du, v + dv);
                x < 0 || y < 0 || x >= w as i64 || y >= h as i64 || {
                    let q = y as usize * w + x as usize;
                    comp[q] as usize != r
                }
            });
            if !boundary {
                continue;
            }
            let here = positions[point_of[p]];
            for y in (v - REACH).max(0)..(v + REACH + 1).min(h as i64) {
                for x in (u - REACH).max(0)..(u + REACH + 1).min(w as i64) {
                    let q = y as usize * w + x as usize;
                    let c = comp[q];
                    if c == u32::MAX || c as usize == r {
                        continue;
                    }
                    let (a, b) = (root(&mut parent, r), root(&mut parent, c as usize));
                    if a != b && (positions[point_of[q]] - here).norm() < 60.0 {
                        parent[a] = b;
                    }
                }
            }
        }
    }
    let mut index = vec![usize::MAX; regions.len()];
    let mut joined: Vec<Vec<usize>> = Vec::new();
    for (r, members) in regions.iter().enumerate() {
        let a = root(&mut parent, r);
        if index[a] == usize::MAX {
            index[a] = joined.len();
            joined.push(Vec::new());
        }
        let id = index[a];
        for &p in members {
            comp[p] = id as u32;
        }
        joined[id].extend_from_slice(members);
    }
    joined
}

/// The lowest of `values` that has at least `count` values within `span` above it (the
/// soles' height, not a stray point's far below them); the minimum when no value has.
pub fn lowest_cluster(values: &[f64], count: usize, span: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_unstable_by(f64::total_cmp);
    let k = count.max(1) - 1;
    (0..v.len().saturating_sub(k))
        .find(|&i| v[i + k] - v[i] <= span)
        .map(|i| v[i])
        .or_else(|| v.first().copied())
        .unwrap_or(0.0)
}

//! What a segmented frame does not show, said as warnings: no floor, a far person with few
//! points, the person cut by the image's edge; and two frames that are one view.

use super::*;

/// What a frame without a floor leaves the fit to assume: a frame whose readings are nearly
/// all the person's (over 90% of them kept) had its background removed; either way the floor
/// is assumed at the lowest person points (`by_head`: the feet beyond the frame's edge, no
/// floor and the start placed from the head), and up along `up` (camera frame): the
/// person's long axis, or the up given (`given`: `--up`); the person is assumed to stand
/// upright.
pub fn no_floor_warning(
    path: &Path,
    (kept, valid): (usize, usize),
    up: &Vec3,
    by_head: bool,
    given: bool,
) -> String {
    let what = if kept as f64 >= 0.9 * valid as f64 {
        format!("its background removed ({kept} of its {valid} readings are the person's)")
    } else {
        "the floor out of view or too little of it".to_string()
    };
    let tilt = up
        .dot(&Vec3::new(0.0, -1.0, 0.0))
        .clamp(-1.0, 1.0)
        .acos()
        .to_degrees();
    let soles = if by_head {
        "fitted without a floor, the feet out of view, the body started from the head down (the shape space's mean stature)"
    } else {
        "the floor assumed at the lowest person points (the soles)"
    };
    let along = if given {
        "up as given (--up)"
    } else {
        "up along the person's long axis"
    };
    format!(
        "{}: no floor in view ({what}): {soles}, {along} ({tilt:.0} degrees from the image's up), assuming the person stands upright",
        path.display()
    )
}

/// A person farther than this (median of the person's points from the sensor, mm) is said
/// to be far ([`far_warning`]).
pub const FAR_MM: f64 = 3200.0;
/// A person with fewer points than this is said to be seen by few ([`far_warning`]).
pub const FEW_POINTS: usize = 5000;

/// A warning for a person far from the sensor or seen by few points (camera frame, mm),
/// with the accuracy measured at such distances: the fit still runs, but the frame's noise
/// grows with the distance and fewer points hold the shape.
pub fn far_warning(path: &Path, points: &[Vec3]) -> Option<String> {
    let median = median_distance(points)?;
    if median <= FAR_MM && points.len() >= FEW_POINTS {
        return None;
    }
    Some(format!(
        "{}: the person is {:.1} m away, seen by {} points: expect a less accurate body (surface error, fit to truth, on the six fixture people: Kinect v1 at 2.5 m, 18,500-28,000 points, 2.8-3.6 mm; at 3.5 m, 9,400-14,200 points, 3.2-5.5 mm; v2 at 2.5 m, 6,900-10,900 points, 2.2-4.3 mm; at 4 m, 2,700-4,100 points, 3.0-8.4 mm); step nearer where the whole person stays in view",
        path.display(),
        median / 1000.0,
        points.len()
    ))
}

/// Person pixels on an image edge beyond which the person is said to be cut by it.
pub const EDGE_CUT_PIXELS: usize = 5;

/// The part of the body an edge's pixels show, by their height among the person's points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum BodyPart {
    /// Between the top and the bottom fifth.
    ArmOrTrunk,
    /// The bottom fifth.
    Feet,
    /// The top fifth.
    Head,
}

impl BodyPart {
    pub(super) fn name(self) -> &'static str {
        match self {
            BodyPart::Head => "the head",
            BodyPart::Feet => "the feet",
            BodyPart::ArmOrTrunk => "an arm or the trunk",
        }
    }
}

/// An image edge the person touches: which, how many of the person's pixels lie on it,
/// and what part of the body they are.
#[derive(Clone, Debug)]
pub struct CutEdge {
    pub edge: &'static str,
    pub pixels: usize,
    pub parts: Vec<BodyPart>,
}

/// The image edges (top, bottom, left, right of a `w` x `h` grid) with at least
/// [`EDGE_CUT_PIXELS`] of the person's `pixels` on them, each pixel's body part by its
/// point's height along `up` among `points` (top fifth: the head; bottom fifth: the feet).
pub fn cut_edges(pixels: &[usize], w: usize, h: usize, points: &[Vec3], up: &Vec3) -> Vec<CutEdge> {
    if points.is_empty() || w < 3 || h < 3 {
        return Vec::new();
    }
    let heights: Vec<f64> = points.iter().map(|p| up.dot(p)).collect();
    let (lo, hi) = heights
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let part = |i: usize| {
        let t = (heights[i] - lo) / (hi - lo).max(1.0);
        if t > 0.8 {
            BodyPart::Head
        } else if t < 0.2 {
            BodyPart::Feet
        } else {
            BodyPart::ArmOrTrunk
        }
    };
    let on_edge: [(&'static str, &dyn Fn(usize) -> bool); 4] = [
        ("top", &|p| p / w == 0),
        ("bottom", &|p| p / w == h - 1),
        ("left", &|p| p.is_multiple_of(w)),
        ("right", &|p| p % w == w - 1),
    ];
    on_edge
        .iter()
        .filter_map(|(edge, on)| {
            let at: Vec<usize> = (0..pixels.len()).filter(|&i| on(pixels[i])).collect();
            (at.len() >= EDGE_CUT_PIXELS).then(|| {
                let mut parts: Vec<BodyPart> = at.iter().map(|&i| part(i)).collect();
                parts.sort_unstable();
                parts.dedup();
                CutEdge {
                    edge,
                    pixels: at.len(),
                    parts,
                }
            })
        })
        .collect()
}

/// A warning when the person's pixels touch the image's edges ([`cut_edges`]): which edge,
/// and which part of the body lies there. The fit keeps what the frame does not show to
/// the shape space's prior; measurements of the parts cut off are guesses.
pub fn edge_warning(path: &Path, cut: &[CutEdge]) -> Option<String> {
    let said: Vec<String> = cut
        .iter()
        .map(|c| {
            let parts: Vec<&str> = c.parts.iter().map(|p| p.name()).collect();
            format!(
                "the {} edge ({} pixels: {})",
                c.edge,
                c.pixels,
                parts.join(", ")
            )
        })
        .collect();
    (!said.is_empty()).then(|| {
        format!(
            "{}: the person is cut by {}: what lies beyond is not seen, and the body there comes from the shape space alone (its measurements are guesses); step back or aim the sensor so the whole person is in view",
            path.display(),
            said.join(" and ")
        )
    })
}

/// Points of two views closer than this (mm) are the same reading (see [`same_view`]).
pub const SAME_VIEW_MM: f64 = 5.0;
/// The share of the smaller view's points that lie on the other's beyond which two views
/// are one (see [`same_view`]).
pub const SAME_VIEW_SHARE: f64 = 0.9;

/// The share of `b`'s points that repeat one of `a`'s within [`SAME_VIEW_MM`]: by pixel
/// (the same pixel, depths this close) for two frames of one grid, else by the nearest
/// point. A person's front and back frames share few (the surfaces differ); one frame given
/// twice shares all.
pub fn shared_readings(a: &Segmented, b: &Segmented) -> Result<f64> {
    if b.points.is_empty() {
        return Ok(0.0);
    }
    let grid = match (&a.intrinsics, &b.intrinsics) {
        (Some(ka), Some(kb)) if (ka.width, ka.height) == (kb.width, kb.height) => {
            Some(ka.width * ka.height)
        }
        _ => None,
    };
    let same = if let Some(n) = grid {
        let mut z = vec![f64::NAN; n];
        for (p, &px) in a.points.iter().zip(&a.pixels) {
            if px < n {
                z[px] = p.z;
            }
        }
        b.points
            .iter()
            .zip(&b.pixels)
            .filter(|(p, &px)| px < n && (z[px] - p.z).abs() < SAME_VIEW_MM)
            .count()
    } else {
        if a.points.is_empty() {
            return Ok(0.0);
        }
        let index = crate::geometry::nearest::PointIndex::new(&a.points)?;
        b.points
            .iter()
            .filter(|p| index.nearest(p).1 < SAME_VIEW_MM)
            .count()
    };
    Ok(same as f64 / b.points.len() as f64)
}

/// An error when the front and back views are one (see [`shared_readings`]): the same
/// frame or cloud given twice, which the two-view fit would take for a person seen from
/// one side twice and fill the unseen side from the prior (a five-person frame's one
/// person given as both: hips 1,598 mm).
pub fn same_view(front: &Segmented, back: &Segmented) -> Result<()> {
    let (ab, ba) = (shared_readings(front, back)?, shared_readings(back, front)?);
    let share = ab.max(ba);
    if share >= SAME_VIEW_SHARE {
        return Err(Error::invalid(format!(
            "the front and back views are the same reading: {:.0}% of one view's person points repeat the other's (within {SAME_VIEW_MM:.0} mm; the fixtures' front and back frames share 0-10%): give the person's front and back, recorded after a half turn",
            share * 100.0
        )));
    }
    Ok(())
}

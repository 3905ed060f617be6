//! A depth camera's point cloud back on its pixel grid. A cloud made from a depth frame
//! (Helten et al.'s segmented clouds: each frame's person points, camera coordinates) has
//! one point on each pixel's ray, `x / z = (u - cx) / fx` for a whole `u`; its silhouette is
//! lost in the file but not in the geometry. Recovering the grid (or taking it from given
//! intrinsics) lets the fit use the same silhouette terms and smoothing as for a frame.

use super::segment::Segmented;
use crate::error::Result;
use crate::geometry::Vec3;
use crate::sensor::camera::Intrinsics;
use crate::sensor::depth::DepthFrame;
use std::path::Path;

/// A point lies on a grid when its projection is this close (pixels) to a pixel's centre.
pub const ON_GRID_PX: f64 = 0.1;
/// The share of a cloud's points that must lie on the grid.
pub const ON_GRID_SHARE: f64 = 0.9;
/// Pixels left around a recovered grid's person (its image's edges are not the camera's).
const MARGIN_PX: f64 = 20.0;

/// The lattice `values` lie on, `v = (n + phase) * step` for whole `n` (`phase` in
/// [0, 1)), when at least [`ON_GRID_SHARE`] of them lie within [`ON_GRID_PX`] of it and
/// there are 50 distinct values or more; None otherwise (a mesh's vertices, a laser scan,
/// a cloud smoothed or written with too few digits).
pub fn lattice(values: &[f64]) -> Option<(f64, f64)> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_unstable_by(f64::total_cmp);
    let span = v.last()? - v.first()?;
    if span <= 0.0 {
        return None;
    }
    v.dedup_by(|a, b| (*a - *b).abs() < span * 1e-6);
    if v.len() < 50 {
        return None;
    }
    let mut gaps: Vec<f64> = v.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.sort_unstable_by(f64::total_cmp);
    // Most neighbouring values are one step apart (the person covers most of its columns).
    let low = gaps[gaps.len() / 10];
    let near: Vec<f64> = gaps
        .iter()
        .copied()
        .filter(|g| (0.5 * low..1.5 * low).contains(g))
        .collect();
    let step = near[near.len() / 2];
    // The phase: the circular mean of the values' fractions of a step.
    let (s, c) = v.iter().fold((0.0, 0.0), |(s, c), x| {
        let a = std::f64::consts::TAU * (x / step);
        (s + a.sin(), c + a.cos())
    });
    let phase = (s.atan2(c) / std::f64::consts::TAU).rem_euclid(1.0);
    let on = values
        .iter()
        .filter(|x| {
            let r = *x / step - phase;
            (r - r.round()).abs() < ON_GRID_PX
        })
        .count();
    (on as f64 >= ON_GRID_SHARE * values.len() as f64).then_some((step, phase))
}

/// The intrinsics of the grid a cloud's points (camera frame, mm) lie on, if they lie on
/// one ([`lattice`] of `x / z` and of `y / z`), with the person [`MARGIN_PX`] from the
/// image's edges (the principal point is known up to whole pixels only).
pub fn grid_of_cloud(points: &[Vec3]) -> Option<Intrinsics> {
    if points.iter().any(|p| p.z <= 0.0) {
        return None;
    }
    let a: Vec<f64> = points.iter().map(|p| p.x / p.z).collect();
    let b: Vec<f64> = points.iter().map(|p| p.y / p.z).collect();
    let (sa, pa) = lattice(&a)?;
    let (sb, pb) = lattice(&b)?;
    let (fx, fy) = (1.0 / sa, 1.0 / sb);
    if !(50.0..20000.0).contains(&fx) || !(50.0..20000.0).contains(&fy) {
        return None;
    }
    let range = |v: &[f64]| {
        v.iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            })
    };
    let ((a0, a1), (b0, b1)) = (range(&a), range(&b));
    // cx so that u = fx a + cx is whole on the lattice (a = (n + phase) / fx) and the
    // lowest column is MARGIN_PX; cy the same.
    let cx = MARGIN_PX - (a0 * fx - pa).round() - pa;
    let cy = MARGIN_PX - (b0 * fy - pb).round() - pb;
    let width = ((a1 - a0) * fx + 2.0 * MARGIN_PX).ceil() as usize + 1;
    let height = ((b1 - b0) * fy + 2.0 * MARGIN_PX).ceil() as usize + 1;
    (width <= 16384 && height <= 16384).then_some(Intrinsics {
        width,
        height,
        fx,
        fy,
        cx,
        cy,
    })
}

/// The cloud `seg` (a point cloud's segmentation, `path` names it) on the pixel grid of
/// `k`: each point's pixel, the depth image they make (no reading elsewhere: the
/// background is unknown), and the frame's checks (the edges, the floor, the distance).
/// `stated` says `k` was given, not recovered. A cloud that does not lie on the grid (under
/// [`ON_GRID_SHARE`] of its points within [`ON_GRID_PX`] of a pixel's centre) is returned
/// as it was, with a warning when `k` was given.
pub fn cloud_on_grid(
    path: &Path,
    mut seg: Segmented,
    k: Intrinsics,
    stated: bool,
) -> Result<Segmented> {
    let (w, h) = (k.width, k.height);
    let mut nearest: Vec<Option<usize>> = vec![None; w * h];
    let mut on = 0usize;
    for (i, p) in seg.points.iter().enumerate() {
        let Some((u, v)) = k.project(p) else {
            continue;
        };
        let (ur, vr) = (u.round(), v.round());
        if (u - ur).abs() >= ON_GRID_PX || (v - vr).abs() >= ON_GRID_PX {
            continue;
        }
        if ur < 0.0 || vr < 0.0 || ur >= w as f64 || vr >= h as f64 {
            continue;
        }
        on += 1;
        let px = vr as usize * w + ur as usize;
        if nearest[px].is_none_or(|j| seg.points[j].z > p.z) {
            nearest[px] = Some(i);
        }
    }
    if (on as f64) < ON_GRID_SHARE * seg.points.len() as f64 {
        if stated {
            seg.warnings.push(format!(
                "{}: {} of its {} points lie on the given intrinsics' pixel grid ({:.0}% needed): fitted as a point cloud, without the frame's silhouette",
                path.display(),
                on,
                seg.points.len(),
                ON_GRID_SHARE * 100.0
            ));
        }
        return Ok(seg);
    }
    let mut frame = DepthFrame::new(w, h);
    let (mut points, mut pixels) = (Vec::new(), Vec::new());
    for (px, i) in nearest.iter().enumerate() {
        if let Some(i) = *i {
            let p = seg.points[i];
            frame.depth[px] = (p.z / 1000.0) as f32;
            points.push(p);
            pixels.push(px);
        }
    }
    let mut warnings = std::mem::take(&mut seg.warnings);
    warnings.push(format!(
        "{}: the cloud lies on a depth camera's pixel grid (fx {:.1}, fy {:.1} px, {}): fitted as a depth frame, with its silhouette, without a floor term (a segmented cloud's lowest points need not be its soles)",
        path.display(),
        k.fx,
        k.fy,
        if stated {
            "the given intrinsics"
        } else {
            "recovered from its points"
        }
    ));
    let valid = points.len();
    // A segmented cloud's lowest points need not be its soles (the floor band is cut by
    // the segmentation that made it): no floor is assumed.
    Ok(Segmented::of_frame(
        path,
        points,
        pixels,
        (k, &frame),
        None,
        valid,
        warnings,
        false,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lattice_is_found_and_scattered_values_are_not() {
        let step = 1.0 / 594.21;
        let on: Vec<f64> = (0..3000)
            .map(|i| ((i * 7 % 211) as f64 - 100.0 + 0.31) * step)
            .collect();
        let (s, phase) = lattice(&on).unwrap();
        assert!((s / step - 1.0).abs() < 1e-9, "{s}");
        assert!((phase - 0.31).abs() < 1e-6, "{phase}");
        let mut rng = crate::rng::Rng::new(3);
        let off: Vec<f64> = (0..3000).map(|_| rng.uniform() * 0.4 - 0.2).collect();
        assert!(lattice(&off).is_none());
    }

    #[test]
    fn a_cloud_s_intrinsics_come_back_up_to_whole_pixels() {
        let k = Intrinsics::kinect_v1();
        let pts: Vec<Vec3> = (0..4000)
            .map(|i| {
                let (u, v) = ((200 + i % 80) as f64, (100 + i / 80) as f64);
                k.ray(u, v) * (2500.0 + (i % 13) as f64)
            })
            .collect();
        let g = grid_of_cloud(&pts).unwrap();
        assert!(
            (g.fx - k.fx).abs() < 1e-6 && (g.fy - k.fy).abs() < 1e-6,
            "{g:?}"
        );
        let du = (g.cx - k.cx) - (g.cx - k.cx).round();
        let dv = (g.cy - k.cy) - (g.cy - k.cy).round();
        assert!(du.abs() < 1e-6 && dv.abs() < 1e-6, "{g:?}");
    }
}

//! The pictures of an evaluation: the cumulative error curve and heat maps of the per-vertex
//! error on the body, seen from the front and from the back, with a colour bar.

use super::font::Canvas;
use super::plot::{plot_curves, Series};
use super::raster::{draw_mesh, View};
use crate::error::Result;
use crate::geometry::Vec3;
use crate::model::SScape;
use crate::sensor::preview::colormap;
use std::path::Path;

/// Errors at or above this are drawn in the top colour (mm).
pub const HEAT_MAX_MM: f64 = 50.0;

/// A heat map of `errors` (mm) on `positions` seen from `view`, with a colour bar.
pub fn heat_map(
    model: &SScape,
    positions: &[Vec3],
    errors: &[f64],
    view: View,
    title: &str,
) -> Canvas {
    let (w, h) = (420usize, 640usize);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let colors: Vec<[u8; 3]> = errors.iter().map(|&e| colormap(e / HEAT_MAX_MM)).collect();
    draw_mesh(
        &mut c,
        positions,
        &model.faces,
        &colors,
        view,
        (10, 40, 300, 590),
    );
    c.text(10, 10, title, 2, [40, 40, 40]);
    // Colour bar.
    let (bx, by, bh) = (340i64, 60i64, 520i64);
    for y in 0..bh {
        let col = colormap(1.0 - y as f64 / bh as f64);
        for x in 0..24 {
            c.put(bx + x, by + y, col);
        }
    }
    for k in 0..=5 {
        let mm = HEAT_MAX_MM * k as f64 / 5.0;
        let y = by + bh - (bh as f64 * k as f64 / 5.0) as i64;
        c.text(bx + 30, y - 7, &format!("{}", mm.round()), 2, [40, 40, 40]);
    }
    c.text(bx - 4, by - 30, "mm", 2, [40, 40, 40]);
    c
}

/// Write `curve.png` (fraction of vertices below 0..50 mm), `heat_front.png` and
/// `heat_back.png` into `dir`.
pub fn error_pictures(
    model: &SScape,
    positions: &[Vec3],
    errors: &[f64],
    dir: &Path,
) -> Result<()> {
    let curve = crate::stats::cumulative_curve(errors, 50);
    let plot = plot_curves(
        &[Series {
            label: "depth fit".into(),
            color: [200, 40, 40],
            points: curve,
        }],
        "Per-vertex error against the laser-scan fit",
        50.0,
        "error (mm)",
        "vertices below the error (%)",
        720,
        440,
    )?;
    plot.write_png(&dir.join("curve.png"))?;
    heat_map(model, positions, errors, View::Front, "front")
        .write_png(&dir.join("heat_front.png"))?;
    heat_map(model, positions, errors, View::Back, "back").write_png(&dir.join("heat_back.png"))
}

/// A picture of a body (`positions`, model frame) seen from the front with the measured
/// curves drawn on it (`lines`: name and 3D polyline, closed when it has more than two
/// points), each labelled at its right end.
pub fn measurement_picture(
    model: &SScape,
    positions: &[Vec3],
    lines: &[(String, Vec<Vec3>)],
    title: &str,
) -> Canvas {
    use super::scene::{OrbitCamera, RenderTarget};
    let (w, h) = (560usize, 720usize);
    let (bx, by, bw, bh) = (10usize, 40usize, 360usize, 670usize);
    let mut c = Canvas::new(w, h, [255, 255, 255]);
    let camera = OrbitCamera::fit(View::Front, positions, bw, bh);
    let mut target = RenderTarget::new(bw, bh, [0, 0, 0]);
    target.draw_mesh(
        &camera,
        positions,
        &model.faces,
        &vec![[200, 200, 205]; positions.len()],
    );
    target.blit_drawn(&mut c, bx as i64, by as i64);
    c.text(10, 10, title, 2, [40, 40, 40]);
    let palette = [
        [200, 40, 40],
        [40, 120, 200],
        [40, 160, 60],
        [200, 120, 20],
        [140, 60, 180],
        [20, 150, 150],
    ];
    let mut label_rows: Vec<i64> = Vec::new();
    for (k, (name, pts)) in lines.iter().enumerate() {
        if pts.len() < 2 {
            continue;
        }
        let col = palette[k % palette.len()];
        let q = camera.project(pts, bw, bh);
        let n = q.len();
        let segs = if n > 2 { n } else { n - 1 };
        for i in 0..segs {
            let (a, b) = (q[i], q[(i + 1) % n]);
            c.line(
                a[0] as f64 + bx as f64,
                a[1] as f64 + by as f64,
                b[0] as f64 + bx as f64,
                b[1] as f64 + by as f64,
                col,
                2,
            );
        }
        let right = q.iter().fold([f32::NEG_INFINITY, 0.0, 0.0], |m, p| {
            if p[0] > m[0] {
                *p
            } else {
                m
            }
        });
        let label = name.trim_end_matches("_mm").replace('_', " ");
        let mut y = right[1] as i64 + by as i64 - 7;
        // Labels one under another where their curves lie at one height.
        while label_rows.iter().any(|&r| (r - y).abs() < 12) {
            y += 12;
        }
        label_rows.push(y);
        c.line(
            right[0] as f64 + bx as f64,
            right[1] as f64 + by as f64,
            (bx + bw) as f64 + 4.0,
            y as f64 + 7.0,
            col,
            1,
        );
        c.text((bx + bw) as i64 + 8, y, &label, 1, col);
    }
    c
}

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
    let curve = crate::fit::evaluate::cumulative_curve(errors, 50);
    let plot = plot_curves(
        &[Series {
            label: "depth fit".into(),
            color: [200, 40, 40],
            points: curve,
        }],
        50.0,
        "error (mm)",
        "fraction of vertices below",
        640,
        440,
    );
    plot.write_png(&dir.join("curve.png"))?;
    heat_map(model, positions, errors, View::Front, "front")
        .write_png(&dir.join("heat_front.png"))?;
    heat_map(model, positions, errors, View::Back, "back").write_png(&dir.join("heat_back.png"))
}

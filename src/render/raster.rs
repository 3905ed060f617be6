//! Body pictures from the preset views: a mesh fitted into a box of a canvas.

use super::font::Canvas;
use super::scene::{OrbitCamera, RenderTarget};
use crate::geometry::Vec3;

pub use super::scene::View;

/// Render `positions` (model frame: z up, facing -y) with `colors` into `canvas`, inside the
/// box (x0, y0, w, h) in pixels, seen from `view` and zoomed to fill the box, with flat
/// Lambert shading (the renderer of [`super::scene`]).
pub fn draw_mesh(
    canvas: &mut Canvas,
    positions: &[Vec3],
    faces: &[[u32; 3]],
    colors: &[[u8; 3]],
    view: View,
    rect: (usize, usize, usize, usize),
) {
    let (x0, y0, w, h) = rect;
    let camera = OrbitCamera::fit(view, positions, w, h);
    let mut target = RenderTarget::new(w, h, [0, 0, 0]);
    target.draw_mesh(&camera, positions, faces, colors);
    target.blit_drawn(canvas, x0 as i64, y0 as i64);
}

//! Line plots of curves (cumulative error curves), with axes, grid and labels.

use super::font::Canvas;

/// One curve: label, colour, points (x, y) with y in [0, 1].
pub struct Series {
    pub label: String,
    pub color: [u8; 3],
    pub points: Vec<(f64, f64)>,
}

/// Plot `series` over x in [0, x_max] and y in [0, 1] (shown as percent).
pub fn plot_curves(
    series: &[Series],
    x_max: f64,
    x_label: &str,
    y_label: &str,
    width: usize,
    height: usize,
) -> Canvas {
    let mut c = Canvas::new(width, height, [255, 255, 255]);
    let (l, r, t, b) = (70.0, 20.0, 34.0, 60.0);
    let (pw, ph) = (width as f64 - l - r, height as f64 - t - b);
    let px = |x: f64| l + x / x_max * pw;
    let py = |y: f64| t + (1.0 - y) * ph;
    let grid = [225, 225, 225];
    let ink = [40, 40, 40];
    for k in 0..=5 {
        let x = x_max * k as f64 / 5.0;
        c.line(px(x), py(0.0), px(x), py(1.0), grid, 1);
        let s = format!("{}", x.round());
        c.text(
            px(x) as i64 - Canvas::text_width(&s, 2) / 2,
            py(0.0) as i64 + 8,
            &s,
            2,
            ink,
        );
    }
    for k in 0..=5 {
        let y = k as f64 / 5.0;
        c.line(px(0.0), py(y), px(x_max), py(y), grid, 1);
        let s = format!("{}%", (y * 100.0).round());
        c.text(
            l as i64 - 8 - Canvas::text_width(&s, 2),
            py(y) as i64 - 7,
            &s,
            2,
            ink,
        );
    }
    c.line(px(0.0), py(0.0), px(x_max), py(0.0), ink, 2);
    c.line(px(0.0), py(0.0), px(0.0), py(1.0), ink, 2);
    c.text(
        (l + pw / 2.0) as i64 - Canvas::text_width(x_label, 2) / 2,
        height as i64 - 28,
        x_label,
        2,
        ink,
    );
    c.text(8, 4, y_label, 2, ink);
    for (k, s) in series.iter().enumerate() {
        for w in s.points.windows(2) {
            c.line(px(w[0].0), py(w[0].1), px(w[1].0), py(w[1].1), s.color, 3);
        }
        let (lx, ly) = (
            l as i64 + pw as i64 - 230,
            t as i64 + ph as i64 - 30 - 22 * k as i64,
        );
        c.line(
            lx as f64,
            ly as f64 + 7.0,
            lx as f64 + 30.0,
            ly as f64 + 7.0,
            s.color,
            3,
        );
        c.text(lx + 38, ly, &s.label, 2, ink);
    }
    c
}

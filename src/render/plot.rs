//! Line plots (cumulative error curves, shape-space curves) drawn with plotters: axes with
//! titles and units, a grid, the legend beside the data (never over a curve), text in a
//! real font (Hack, the monospace font egui bundles, registered once, so no system font is
//! needed; the proportional Ubuntu Light rendered with uneven letter spacing here).

use super::font::Canvas;
use crate::error::{Error, Result};
use plotters::prelude::*;

/// One curve: label, colour, points (x, y) in the axes' units.
pub struct Series {
    pub label: String,
    pub color: [u8; 3],
    pub points: Vec<(f64, f64)>,
}

/// How y tick labels read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum YFormat {
    /// y is a fraction, labelled as a percentage (0.25 -> "25%").
    Percent,
    /// y is a number with this many decimals.
    Number(usize),
}

/// What the plot shows: title, axis titles (with their units), ranges, y labels.
pub struct Axes<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    pub y_format: YFormat,
}

/// The font family every plot uses.
const FAMILY: &str = "sans-serif";

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font (a build-time constant of epaint_default_fonts).
        let _ = plotters::style::register_font(
            FAMILY,
            FontStyle::Normal,
            epaint_default_fonts::HACK_REGULAR,
        );
    });
}

/// Width of the legend column right of the data (px), sized to the longest label.
fn legend_width(series: &[Series]) -> u32 {
    let longest = series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    (60 + 9 * longest as u32).clamp(120, 320)
}

/// Draw `series` on `axes` into a `width` x `height` picture.
pub fn plot(series: &[Series], axes: &Axes, width: usize, height: usize) -> Result<Canvas> {
    register_font();
    let fail = |e: String| Error::invalid(format!("plot {:?}: {e}", axes.title));
    let (w, h) = (width as u32, height as u32);
    let mut rgb = vec![255u8; width * height * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let lw = if series.is_empty() {
            0
        } else {
            legend_width(series).min(w / 3)
        };
        let (data, legend) = root.split_horizontally(w - lw);
        let mut chart = ChartBuilder::on(&data)
            .caption(axes.title, (FAMILY, 20))
            .margin(12)
            .x_label_area_size(46)
            .y_label_area_size(64)
            .build_cartesian_2d(
                axes.x_range.0..axes.x_range.1,
                axes.y_range.0..axes.y_range.1,
            )
            .map_err(|e| fail(e.to_string()))?;
        let y_format = axes.y_format;
        let fmt_y = move |v: &f64| match y_format {
            YFormat::Percent => format!("{:.0}%", v * 100.0),
            YFormat::Number(d) => format!("{v:.d$}"),
        };
        let fmt_x = |v: &f64| {
            if v.fract().abs() < 1e-9 {
                format!("{v:.0}")
            } else {
                format!("{v:.1}")
            }
        };
        chart
            .configure_mesh()
            .x_desc(axes.x_label)
            .y_desc(axes.y_label)
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&fmt_y)
            .label_style((FAMILY, 15))
            .axis_desc_style((FAMILY, 17))
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(240, 240, 240))
            .max_light_lines(1)
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        for s in series {
            let c = RGBColor(s.color[0], s.color[1], s.color[2]);
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(3)))
                .map_err(|e| fail(e.to_string()))?;
        }
        // The legend: one line and label per curve, top-aligned with the data area.
        for (k, s) in series.iter().enumerate() {
            let c = RGBColor(s.color[0], s.color[1], s.color[2]);
            let y = 48 + 26 * k as i32;
            legend
                .draw(&PathElement::new(vec![(6, y), (36, y)], c.stroke_width(3)))
                .map_err(|e| fail(e.to_string()))?;
            legend
                .draw(&Text::new(
                    s.label.clone(),
                    (44, y - 9),
                    (FAMILY, 16).into_font().color(&BLACK),
                ))
                .map_err(|e| fail(e.to_string()))?;
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    Ok(Canvas { width, height, rgb })
}

/// Cumulative curves: y a fraction in [0, 1] (shown as percent) over x in [0, x_max].
pub fn plot_curves(
    series: &[Series],
    title: &str,
    x_max: f64,
    x_label: &str,
    y_label: &str,
    width: usize,
    height: usize,
) -> Result<Canvas> {
    plot(
        series,
        &Axes {
            title,
            x_label,
            y_label,
            x_range: (0.0, x_max),
            // Headroom above 100%, so a curve along the top is not clipped by the frame.
            y_range: (0.0, 1.03),
            y_format: YFormat::Percent,
        },
        width,
        height,
    )
}

/// The y range `(0, top)` that holds every point of `series` with a little headroom.
pub fn y_range_from_zero(series: &[Series]) -> (f64, f64) {
    let top = series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|y| y.is_finite())
        .fold(0.0, f64::max);
    (0.0, if top > 0.0 { top * 1.08 } else { 1.0 })
}

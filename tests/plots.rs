//! Plots: curves where their values say, the legend beside the data (not over it), axis
//! titles and labels drawn in a font with capital letters.

use bodyfit::render::plot::{plot, plot_curves, Axes, Series, YFormat};

const RED: [u8; 3] = [200, 40, 40];
const BLUE: [u8; 3] = [40, 90, 200];

fn px(c: &bodyfit::render::font::Canvas, x: usize, y: usize) -> [u8; 3] {
    let i = 3 * (y * c.width + x);
    [c.rgb[i], c.rgb[i + 1], c.rgb[i + 2]]
}

/// The extent `(x0, x1, y0, y1)` of the first run of columns (from the left) where `color`
/// appears: a curve in the data area, not its legend sample further right.
fn extent(
    c: &bodyfit::render::font::Canvas,
    color: [u8; 3],
) -> Option<(usize, usize, usize, usize)> {
    let has = |x: usize| (0..c.height).any(|y| px(c, x, y) == color);
    let x0 = (0..c.width).find(|&x| has(x))?;
    let x1 = (x0..c.width).take_while(|&x| has(x)).last()?;
    let rows: Vec<usize> = (0..c.height)
        .filter(|&y| (x0..=x1).any(|x| px(c, x, y) == color))
        .collect();
    Some((x0, x1, *rows.first()?, *rows.last()?))
}

#[test]
fn curves_sit_at_their_values_and_the_legend_beside_them() {
    // A horizontal line at 40 mm over x 0..10 and a rising one; y axis 0..50 mm.
    let series = [
        Series {
            label: "Flat at 40 mm".into(),
            color: RED,
            points: vec![(0.0, 40.0), (10.0, 40.0)],
        },
        Series {
            label: "Rising".into(),
            color: BLUE,
            points: vec![(0.0, 0.0), (10.0, 50.0)],
        },
    ];
    let c = plot(
        &series,
        &Axes {
            title: "Test Plot",
            x_label: "Components",
            y_label: "Error (mm)",
            x_range: (0.0, 10.0),
            y_range: (0.0, 50.0),
            y_format: YFormat::Number(0),
        },
        720,
        440,
    )
    .unwrap();
    assert_eq!((c.width, c.height, c.rgb.len()), (720, 440, 720 * 440 * 3));
    // The blue line spans the data area: its bottom-left is y = 0, its top-right y = 50.
    let (bx0, bx1, by0, by1) = extent(&c, BLUE).unwrap();
    // The red line: at 4/5 of the blue one's height span (plus its legend sample).
    let red_rows: Vec<usize> = (0..c.height)
        .filter(|&y| (bx0..bx1).any(|x| px(&c, x, y) == RED))
        .collect();
    let red_mid = red_rows.iter().sum::<usize>() as f64 / red_rows.len() as f64;
    let want = by1 as f64 - 0.8 * (by1 - by0) as f64;
    assert!(
        (red_mid - want).abs() < 4.0,
        "red at row {red_mid}, want {want}"
    );
    // The legend lies right of the data area: each colour's legend sample (a short line)
    // is the only place it appears beyond the blue line's right end.
    for color in [RED, BLUE] {
        let beyond = (0..c.height)
            .flat_map(|y| (bx1 + 10..c.width).map(move |x| (x, y)))
            .filter(|&(x, y)| px(&c, x, y) == color)
            .count();
        assert!(beyond > 20, "no legend sample of {color:?} beside the data");
    }
    // Text: dark pixels in the title band above the data and left of the y axis.
    let dark = |x0: usize, x1: usize, y0: usize, y1: usize| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| px(&c, x, y).iter().all(|&v| v < 100))
            .count()
    };
    assert!(dark(bx0, bx1, 0, by0.saturating_sub(4)) > 100, "no title");
    assert!(
        dark(0, bx0.saturating_sub(40), by0, by1) > 100,
        "no y-axis title"
    );
}

#[test]
fn a_capital_letter_is_not_its_lower_case() {
    // The old bitmap font drew lower case only: "NH" and "nh" looked the same.
    let draw = |label: &str| {
        plot_curves(
            &[Series {
                label: label.into(),
                color: RED,
                points: vec![(0.0, 0.0), (1.0, 1.0)],
            }],
            "",
            1.0,
            "x",
            "y",
            400,
            300,
        )
        .unwrap()
        .rgb
    };
    assert_ne!(draw("NH"), draw("nh"));
    assert_ne!(draw("WSX"), draw("wsx"));
}

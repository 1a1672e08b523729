//! Reward curves as SVG pictures (plotters' SVG backend: no system libraries, no fonts to install).

use std::path::Path;

use std::ops::Range;

use anyhow::{Result, anyhow};
use plotters::coord::ranged1d::{BoldPoints, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::report::write_atomic;

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// `(x, y)` points in x order.
    pub points: Vec<(f64, f64)>,
    /// Index into the palette; series sharing an index share a colour.
    pub colour: usize,
    /// Drawn thin and faint (raw data under a smoothed line).
    pub faint: bool,
    /// An optional shaded band `(x, low, high)` around the line (spread across seeds).
    pub band: Vec<(f64, f64, f64)>,
}

impl Series {
    /// A solid line.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, colour: usize) -> Self {
        Series {
            name: name.into(),
            points,
            colour,
            faint: false,
            band: Vec::new(),
        }
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Draws `series` into an SVG file at `path`.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<()> {
    let all = series.iter().flat_map(|s| {
        s.points
            .iter()
            .copied()
            .chain(s.band.iter().flat_map(|&(x, lo, hi)| [(x, lo), (x, hi)]))
    });
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in all.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.05).max(1e-6);
    let (y0, y1) = (y0 - pad, y1 + pad);

    let (x_whole, y_whole) = (whole_ticks(x0..x1), whole_ticks(y0..y1));
    let x_tick = |x: &f64| tick_label(*x, x_whole);
    let y_tick = |y: &f64| tick_label(*y, y_whole);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 540)).into_drawing_area();
        let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_labels(AXIS_LABELS)
            .y_labels(AXIS_LABELS)
            .x_label_formatter(&x_tick)
            .y_label_formatter(&y_tick)
            .x_desc(x_label)
            .y_desc(y_label)
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        for s in series {
            let colour = PALETTE[s.colour % PALETTE.len()];
            if !s.band.is_empty() {
                let mut polygon: Vec<(f64, f64)> =
                    s.band.iter().map(|&(x, lo, _)| (x, lo)).collect();
                polygon.extend(s.band.iter().rev().map(|&(x, _, hi)| (x, hi)));
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        polygon,
                        colour.mix(0.2).filled(),
                    )))
                    .map_err(|e| err(&e))?;
            }
            let style = if s.faint {
                colour.mix(0.25).stroke_width(1)
            } else {
                colour.stroke_width(2)
            };
            let drawn = chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(|e| err(&e))?;
            if !s.faint {
                drawn.label(s.name.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            }
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::LowerRight)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    write_atomic(path, svg.as_bytes())
}

/// Labelled ticks per axis (plotters' default, named here because [`whole_ticks`] must
/// ask for the ticks the mesh draws).
const AXIS_LABELS: usize = 11;

/// Whether every labelled tick of an axis over `range` is a whole number (steps, episodes).
fn whole_ticks(range: Range<f64>) -> bool {
    RangedCoordf64::from(range)
        .key_points(BoldPoints(AXIS_LABELS))
        .iter()
        .all(|t| t.fract() == 0.0 && t.abs() < 1e15)
}

/// The label of the tick at `value`: on an axis of whole ticks the integer with thousands
/// separators (`5,000`, not plotters' `5000.0`); otherwise plotters' own decimals.
fn tick_label(value: f64, whole: bool) -> String {
    if !whole {
        return RangedCoordf64::format(&value);
    }
    let digits = (value.abs() as u64).to_string();
    let mut grouped = String::with_capacity(digits.len() + digits.len() / 3 + 1);
    if value < 0.0 {
        grouped.push('-');
    }
    for (i, digit) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            grouped.push(',');
        }
        grouped.push(digit);
    }
    grouped
}

/// The mean of each trailing window of `window` values (shorter at the start).
pub fn moving_average(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    let mut out = Vec::with_capacity(values.len());
    let mut sum = 0.0;
    for (i, &v) in values.iter().enumerate() {
        sum += v;
        if i >= window {
            sum -= values[i - window];
        }
        out.push(sum / (i + 1).min(window) as f64);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_uses_the_trailing_window() {
        assert_eq!(
            moving_average(&[1.0, 3.0, 5.0, 7.0], 2),
            vec![1.0, 2.0, 4.0, 6.0]
        );
    }

    #[test]
    fn whole_ticks_print_as_integers_with_thousands_separators_and_others_as_decimals() {
        assert_eq!(tick_label(5000.0, true), "5,000");
        assert_eq!(tick_label(0.0, true), "0");
        assert_eq!(tick_label(-0.0, true), "0");
        assert_eq!(tick_label(999.0, true), "999");
        assert_eq!(tick_label(-1_234_567.0, true), "-1,234,567");
        assert_eq!(tick_label(0.5, false), "0.5");
        assert_eq!(tick_label(1.0, false), "1.0");
        assert!(whole_ticks(0.0..50_000.0));
        assert!(whole_ticks(-3.0..40.0));
        assert!(!whole_ticks(0.0..1.0));
    }

    #[test]
    fn a_chart_of_steps_labels_them_as_integers() {
        let dir = std::env::temp_dir().join(format!("experiments-ticks-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("steps.svg");
        let s = Series::line("mean", vec![(0.0, 0.1), (20_000.0, 0.9)], 0);
        line_chart(&path, "Reward curve", "step", "return", &[s]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let labels: Vec<&str> = text
            .split("<text")
            .skip(1)
            .filter_map(|t| t.split_once('>'))
            .filter_map(|(_, rest)| rest.split("</text>").next())
            .map(str::trim)
            .collect();
        for tick in ["0", "2,000", "10,000", "20,000"] {
            assert!(labels.contains(&tick), "{tick} in {labels:?}");
        }
        assert!(!labels.iter().any(|l| l.ends_with("000.0")), "{labels:?}");
        // The return axis, from about 0.06 to 0.94, keeps its decimals.
        assert!(labels.contains(&"0.5"), "{labels:?}");
    }

    #[test]
    fn chart_is_an_svg_with_its_title() {
        let dir = std::env::temp_dir().join(format!("experiments-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.svg");
        let mut s = Series::line("mean", vec![(0.0, 1.0), (1.0, 2.0), (2.0, 1.5)], 0);
        s.band = vec![(0.0, 0.5, 1.5), (2.0, 1.0, 2.0)];
        line_chart(&path, "Reward curve", "episode", "return", &[s]).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("Reward curve") && text.contains("<polyline")
        );
    }
}

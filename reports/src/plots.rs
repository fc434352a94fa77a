//! SVG plots (plotters' SVG backend): line plots with error bars and categorical or numeric x
//! axes, and box-and-points distributions. Every plot has a title, labelled axes with units
//! and a legend when it has more than one series.

use crate::error::ReportError;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Series colours (Okabe–Ito, distinguishable with common colour blindness).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];
/// Marker of a point flagged as a regression.
const FLAG: RGBColor = RGBColor(200, 0, 0);
const FONT: &str = "sans-serif";

/// One point: x, y and the half width of its error bar (0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub x: f64,
    pub y: f64,
    pub err: f64,
    /// Drawn with a red ring (a flagged regression).
    pub flagged: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<Point>,
}

/// The x axis of a line plot: numeric, or categories at x = 0, 1, 2, ... with these labels.
#[derive(Debug, Clone, PartialEq)]
pub enum XAxis {
    Numeric,
    Categories(Vec<String>),
}

/// What a line plot shows.
pub struct LinePlot<'a> {
    pub title: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub x_axis: XAxis,
    /// Fixed y range (for metrics in [0, 1]); `None` fits the data from 0.
    pub y_range: Option<(f64, f64)>,
    pub series: &'a [Series],
}

fn perr(name: &str, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        name: name.to_string(),
        message: e.to_string(),
    }
}

/// Refuses an axis whose ends are not finite numbers with lo < hi: plotters' key-point
/// search never ends on one (issue 16: `time_s = 1e308` hung `mia report`). Records are
/// range-checked when read (`metrics::validity`), so this is the last line of defence.
fn check_axes(name: &str, axes: &[(f64, f64)]) -> Result<(), ReportError> {
    match axes
        .iter()
        .find(|(lo, hi)| !(lo.is_finite() && hi.is_finite() && lo < hi))
    {
        Some((lo, hi)) => Err(perr(
            name,
            format!("axis range {lo:e}..{hi:e} is not a finite, non-empty range"),
        )),
        None => Ok(()),
    }
}

/// A range that contains `lo..hi` with a margin, never empty.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let d = if lo.abs() > 1e-9 { lo.abs() * 0.1 } else { 0.5 };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * frac;
    (lo - d, hi + d)
}

/// Renders a line plot to an SVG string.
pub fn line_plot(name: &str, plot: &LinePlot, size: (u32, u32)) -> Result<String, ReportError> {
    let pts = || plot.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = match &plot.x_axis {
        XAxis::Categories(c) => (-0.5, c.len().max(1) as f64 - 0.5),
        XAxis::Numeric => {
            let lo = pts().map(|p| p.x).fold(f64::INFINITY, f64::min);
            let hi = pts().map(|p| p.x).fold(f64::NEG_INFINITY, f64::max);
            padded(lo, hi, 0.05)
        }
    };
    let (y0, y1) = plot.y_range.unwrap_or_else(|| {
        let hi = pts().map(|p| p.y + p.err).fold(0.0, f64::max);
        (0.0, if hi > 0.0 { hi * 1.15 } else { 1.0 })
    });
    check_axes(name, &[(x0, x1), (y0, y1)])?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(name, e))?;
        let categorical = matches!(plot.x_axis, XAxis::Categories(_));
        let mut chart = ChartBuilder::on(&root)
            .caption(plot.title, (FONT, 21))
            .margin(14)
            .x_label_area_size(if categorical { 52 } else { 40 })
            .y_label_area_size(58)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| perr(name, e))?;
        let mut mesh = chart.configure_mesh();
        mesh.x_desc(plot.x_label)
            .y_desc(plot.y_label)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(238, 238, 238));
        if categorical {
            mesh.x_labels(0).disable_x_mesh();
        }
        mesh.draw().map_err(|e| perr(name, e))?;
        for (k, s) in plot.series.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let line: Vec<(f64, f64)> = s.points.iter().map(|p| (p.x, p.y)).collect();
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(|e| perr(name, e))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            let bars =
                s.points.iter().filter(|p| p.err > 0.0).map(|p| {
                    PathElement::new(vec![(p.x, p.y - p.err), (p.x, p.y + p.err)], colour)
                });
            chart.draw_series(bars).map_err(|e| perr(name, e))?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .map(|p| Circle::new((p.x, p.y), 3, colour.filled())),
                )
                .map_err(|e| perr(name, e))?;
            chart
                .draw_series(
                    s.points
                        .iter()
                        .filter(|p| p.flagged)
                        .map(|p| Circle::new((p.x, p.y), 7, FLAG.stroke_width(2))),
                )
                .map_err(|e| perr(name, e))?;
        }
        if plot.series.len() > 1 {
            chart
                .configure_series_labels()
                .label_font((FONT, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(|e| perr(name, e))?;
        }
        if let XAxis::Categories(labels) = &plot.x_axis {
            let style =
                TextStyle::from((FONT, 15).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
            for (i, label) in labels.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64, y0));
                root.draw(&Text::new(label.clone(), (px, py + 6), style.clone()))
                    .map_err(|e| perr(name, e))?;
            }
        }
        root.present().map_err(|e| perr(name, e))?;
    }
    Ok(svg)
}

/// Quartiles by linear interpolation between order statistics (type 7, as R and NumPy).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + (sorted[j] - sorted[i]) * (pos - i as f64)
}

/// Box (quartiles and median) and every value as a point, one group per x category.
/// Points are spread evenly across the box width in their input order (no random jitter, so
/// the plot is reproducible).
pub fn distribution_plot(
    name: &str,
    title: &str,
    y_label: &str,
    y_range: (f64, f64),
    groups: &[(String, Vec<f64>)],
    size: (u32, u32),
) -> Result<String, ReportError> {
    const HALF_BOX: f64 = 0.28;
    check_axes(name, &[y_range])?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| perr(name, e))?;
        let n = groups.len().max(1) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 21))
            .margin(14)
            .x_label_area_size(52)
            .y_label_area_size(58)
            .build_cartesian_2d(-0.5..n - 0.5, y_range.0..y_range.1)
            .map_err(|e| perr(name, e))?;
        chart
            .configure_mesh()
            .x_desc("config")
            .y_desc(y_label)
            .x_labels(0)
            .disable_x_mesh()
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 16))
            .light_line_style(RGBColor(238, 238, 238))
            .draw()
            .map_err(|e| perr(name, e))?;
        let style = TextStyle::from((FONT, 15).into_font()).pos(Pos::new(HPos::Center, VPos::Top));
        for (k, (label, values)) in groups.iter().enumerate() {
            let colour = PALETTE[k % PALETTE.len()];
            let x = k as f64;
            let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
            sorted.sort_by(f64::total_cmp);
            if !sorted.is_empty() {
                let (q1, med, q3) = (
                    quantile(&sorted, 0.25),
                    quantile(&sorted, 0.5),
                    quantile(&sorted, 0.75),
                );
                let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
                chart
                    .draw_series([
                        Rectangle::new(
                            [(x - HALF_BOX, q1), (x + HALF_BOX, q3)],
                            colour.mix(0.18).filled(),
                        ),
                        Rectangle::new(
                            [(x - HALF_BOX, q1), (x + HALF_BOX, q3)],
                            colour.stroke_width(1),
                        ),
                    ])
                    .map_err(|e| perr(name, e))?;
                chart
                    .draw_series([
                        PathElement::new(
                            vec![(x - HALF_BOX, med), (x + HALF_BOX, med)],
                            colour.stroke_width(3),
                        ),
                        PathElement::new(vec![(x, q3), (x, hi)], colour.stroke_width(1)),
                        PathElement::new(vec![(x, q1), (x, lo)], colour.stroke_width(1)),
                    ])
                    .map_err(|e| perr(name, e))?;
                let count = values.len();
                let points = values
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(i, &v)| {
                        let spread = if count > 1 {
                            -HALF_BOX * 0.8 + 1.6 * HALF_BOX * i as f64 / (count - 1) as f64
                        } else {
                            0.0
                        };
                        Circle::new((x + spread, v), 3, colour.mix(0.8).filled())
                    });
                chart.draw_series(points).map_err(|e| perr(name, e))?;
            }
            let (px, py) = chart.backend_coord(&(x, y_range.0));
            root.draw(&Text::new(
                format!("{label} (n={})", values.len()),
                (px, py + 6),
                style.clone(),
            ))
            .map_err(|e| perr(name, e))?;
        }
        root.present().map_err(|e| perr(name, e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::xml::check_well_formed;

    fn pt(x: f64, y: f64) -> Point {
        Point {
            x,
            y,
            err: 0.05,
            flagged: false,
        }
    }

    #[test]
    fn line_plot_is_well_formed_svg_with_axes_legend_and_escaped_labels() {
        let series = vec![
            Series {
                label: "Full <A&B>".into(),
                points: vec![pt(35.0, 0.9), pt(42.0, 0.8), pt(50.0, 0.7)],
            },
            Series {
                label: "-PAC".into(),
                points: vec![pt(35.0, 0.5), pt(50.0, 0.4)],
            },
        ];
        let plot = LinePlot {
            title: "SS over elevation",
            x_label: "viewer elevation (°)",
            y_label: "SS (IoU)",
            x_axis: XAxis::Numeric,
            y_range: Some((0.0, 1.0)),
            series: &series,
        };
        let svg = line_plot("t", &plot, (640, 400)).unwrap();
        let els = check_well_formed(&svg).unwrap_or_else(|e| panic!("{e}\n{svg}"));
        assert_eq!(els[0].name, "svg");
        assert!(svg.contains("Full &lt;A&amp;B&gt;"), "legend label escaped");
        assert!(svg.contains("viewer elevation (°)"));
        assert!(svg.contains("SS (IoU)"));
        assert!(els.iter().filter(|e| e.name == "circle").count() >= 5);
    }

    #[test]
    fn categorical_axis_labels_and_flags_are_drawn() {
        let series = vec![Series {
            label: "Full".into(),
            points: vec![
                pt(0.0, 0.9),
                Point {
                    flagged: true,
                    ..pt(1.0, 0.6)
                },
            ],
        }];
        let plot = LinePlot {
            title: "history",
            x_label: "night",
            y_label: "SS",
            x_axis: XAxis::Categories(vec!["12-12".into(), "12-13".into()]),
            y_range: None,
            series: &series,
        };
        let svg = line_plot("h", &plot, (640, 400)).unwrap();
        check_well_formed(&svg).unwrap();
        assert!(svg.contains("\n12-12\n") && svg.contains("\n12-13\n"));
        assert!(svg.contains("#C80000"), "flag ring drawn");
    }

    #[test]
    fn distribution_plot_lists_groups_with_counts() {
        let groups = vec![
            ("Full".to_string(), vec![0.9, 0.8, 0.95, 0.85]),
            ("SA".to_string(), vec![0.5]),
            ("empty".to_string(), vec![]),
        ];
        let svg =
            distribution_plot("d", "SS per config", "SS", (0.0, 1.0), &groups, (640, 400)).unwrap();
        check_well_formed(&svg).unwrap();
        assert!(
            svg.contains("Full (n=4)") && svg.contains("SA (n=1)") && svg.contains("empty (n=0)")
        );
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!((quantile(&v, 0.25) - 1.75).abs() < 1e-12);
    }
}

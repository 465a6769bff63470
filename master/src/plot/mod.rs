//! Figures of the reports, drawn with `plotters` into SVG: line and scatter charts with a
//! linear or logarithmic frequency axis ([`LineChart`]), drawings to scale of sections and
//! planforms ([`drawing`]) and filled contour maps of response surfaces with contour lines
//! and a colour bar ([`contour`]).
//!
//! SVG only: the viewer lays out the text, so no font file is read or shipped (plotters'
//! bitmap backend would need one to draw text). Every figure has real axes with ticks
//! chosen here (1-2-5 steps; decades with 2 and 5 on a log axis, light lines at the other
//! integers), and its legend in a panel beside the plot, so it never covers data.

pub mod contour;
pub mod drawing;

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::error::Error;
use std::ops::Range;

/// Series colours (the common ten-colour cycle, its grey and olive last).
pub(crate) const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
];

/// Font sizes of titles, axis descriptions and tick labels (plotters draws text at
/// 1/1.24 of these: 17, 14 and 12 px).
pub(crate) const TITLE_SIZE: u32 = 21;
pub(crate) const DESC_SIZE: u32 = 17;
pub(crate) const LABEL_SIZE: u32 = 15;

pub(crate) type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// A linear coordinate with the ticks chosen here: labelled (bold grid lines) and light.
pub(crate) struct Axis {
    inner: RangedCoordf64,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl Ranged for Axis {
    type ValueType = f64;
    type FormatOption = DefaultFormatting;

    fn range(&self) -> Range<f64> {
        self.inner.range()
    }

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }
}

pub(crate) type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Axis, Axis>>;
pub(crate) type DrawResult = Result<(), Box<dyn Error>>;

/// Draws a figure of `size` pixels into an SVG document. A drawing error (none is
/// expected with the SVG backend) gives a figure that says so, and a warning.
pub(crate) fn render(size: (u32, u32), draw: impl FnOnce(&Area) -> DrawResult) -> String {
    let mut svg = String::new();
    let outcome = {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)
            .map_err(Box::<dyn Error>::from)
            .and_then(|()| draw(&root))
            .and_then(|()| root.present().map_err(Box::<dyn Error>::from))
    };
    match outcome {
        Ok(()) => svg,
        Err(e) => {
            tracing::warn!("a figure could not be drawn: {e}");
            format!(
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"400\" height=\"40\"><text x=\"10\" y=\"25\">figure not drawn: {}</text></svg>\n",
                escape(&e.to_string())
            )
        }
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// "Nice" tick positions (steps of 1, 2 or 5 times a power of ten) covering [lo, hi],
/// about `target` intervals.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    let step = nice_step(span / target.max(1) as f64);
    let mut ticks = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi + 1e-9 * step {
        let t = k * step;
        ticks.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        k += 1.0;
    }
    ticks
}

/// The smallest step of 1, 2 or 5 times a power of ten not below `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * magnitude)
}

/// Ticks of a log axis: 1, 2 and 5 of each decade in [lo, hi] (labelled) and the other
/// integers of each decade (light grid lines).
fn log_ticks(lo: f64, hi: f64) -> (Vec<f64>, Vec<f64>) {
    let (mut bold, mut light) = (Vec::new(), Vec::new());
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in 1..10 {
            let t = f64::from(m) * decade;
            if t >= lo * (1.0 - 1e-9) && t <= hi * (1.0 + 1e-9) {
                if matches!(m, 1 | 2 | 5) {
                    bold.push(t);
                } else {
                    light.push(t);
                }
            }
        }
        decade *= 10.0;
    }
    (bold, light)
}

/// A tick label: at most four significant digits, exponent form for very large or small
/// values, no trailing zeros.
pub(crate) fn tick_label(value: f64) -> String {
    if value == 0.0 {
        "0".into()
    } else if value.abs() >= 1e5 || value.abs() < 1e-3 {
        format!("{value:.1e}")
    } else {
        let decimals = (3 - value.abs().log10().floor() as i32).clamp(0, 6) as usize;
        let text = format!("{value:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    }
}

/// One axis of a chart: the drawn range and ticks in plot coordinates (log10 of the value
/// on a log axis).
pub(crate) struct AxisSpec {
    pub range: Range<f64>,
    pub log: bool,
    bold: Vec<f64>,
    light: Vec<f64>,
}

impl AxisSpec {
    /// A linear axis over [lo, hi] with about `target` tick intervals.
    pub fn linear(lo: f64, hi: f64, target: usize) -> Self {
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        Self {
            range: lo..hi,
            log: false,
            bold: nice_ticks(lo, hi, target),
            light: Vec::new(),
        }
    }

    /// A logarithmic axis over [lo, hi] (both > 0).
    pub fn logarithmic(lo: f64, hi: f64) -> Self {
        let hi = if hi > lo { hi } else { lo * 10.0 };
        let (bold, light) = log_ticks(lo, hi);
        Self {
            range: lo.log10()..hi.log10(),
            log: true,
            bold: bold.into_iter().map(f64::log10).collect(),
            light: light.into_iter().map(f64::log10).collect(),
        }
    }

    /// A value in plot coordinates.
    pub fn to_plot(&self, value: f64) -> f64 {
        if self.log { value.log10() } else { value }
    }

    fn coordinate(&self) -> Axis {
        Axis {
            inner: (self.range.start..self.range.end).into(),
            bold: self.bold.clone(),
            light: self.light.clone(),
        }
    }

    fn label(&self, plot_value: f64) -> String {
        tick_label(if self.log {
            10f64.powf(plot_value)
        } else {
            plot_value
        })
    }
}

/// Builds a chart with axes, grid lines, tick labels and axis descriptions in `area`.
pub(crate) fn axes<'a, 'b>(
    area: &'a Area<'b>,
    x: &AxisSpec,
    y: &AxisSpec,
    x_desc: &str,
    y_desc: &str,
) -> Result<Chart<'a, 'b>, Box<dyn Error>> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(72)
        .build_cartesian_2d(x.coordinate(), y.coordinate())?;
    let x_label = |v: &f64| x.label(*v);
    let y_label = |v: &f64| y.label(*v);
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .x_label_formatter(&x_label)
        .y_label_formatter(&y_label)
        .axis_desc_style(("sans-serif", DESC_SIZE))
        .label_style(("sans-serif", LABEL_SIZE))
        .bold_line_style(RGBColor(205, 205, 205))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()?;
    Ok(chart)
}

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
pub enum Swatch {
    Line(RGBColor),
    Dot(RGBColor),
    Patch(RGBColor),
}

/// The width [px] of a legend panel for these entries.
pub(crate) fn legend_width(names: &[String]) -> u32 {
    let longest = names.iter().map(|n| n.chars().count()).max().unwrap_or(0);
    (48 + 7 * longest as u32).clamp(120, 440)
}

/// Draws a legend (swatch and name per entry) from the top of `area`, below `top` px.
pub(crate) fn legend(area: &Area, entries: &[(String, Swatch)], top: i32) -> DrawResult {
    let font = ("sans-serif", LABEL_SIZE).into_font();
    for (k, (name, swatch)) in entries.iter().enumerate() {
        let y = top + 20 * k as i32;
        match *swatch {
            Swatch::Line(c) => {
                area.draw(&PathElement::new(vec![(6, y), (30, y)], c.stroke_width(2)))?
            }
            Swatch::Dot(c) => area.draw(&Circle::new((18, y), 4, c.filled()))?,
            Swatch::Patch(c) => {
                area.draw(&Rectangle::new([(8, y - 6), (28, y + 6)], c.filled()))?;
            }
        }
        area.draw(&Text::new(
            name.clone(),
            (36, y - 6),
            font.clone().color(&BLACK),
        ))?;
    }
    Ok(())
}

/// Splits `root` into a title strip and the rest.
pub(crate) fn titled<'b>(root: &Area<'b>, title: &str) -> Result<Area<'b>, Box<dyn Error>> {
    Ok(root.titled(title, ("sans-serif", TITLE_SIZE))?)
}

/// One curve.
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// A chart description.
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub log_x: bool,
    /// Draw each point as a dot instead of joining them (a scatter plot); a series of one
    /// to three points is drawn as large markers (single designs).
    pub scatter: bool,
    pub series: Vec<Series>,
}

const CHART_SIZE: (u32, u32) = (760, 460);

impl LineChart {
    /// The chart as an SVG document. Non-finite points (and x <= 0 on a log axis) are
    /// left out.
    pub fn to_svg(&self) -> String {
        let names: Vec<String> = self.series.iter().map(|s| s.name.clone()).collect();
        let legend_w = legend_width(&names);
        render((CHART_SIZE.0 + legend_w, CHART_SIZE.1), |root| {
            let body = titled(root, &self.title)?;
            let (plot, side) = body.split_horizontally(CHART_SIZE.0);
            self.draw(&plot)?;
            let entries: Vec<(String, Swatch)> = self
                .series
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let colour = COLOURS[k % COLOURS.len()];
                    let swatch = if self.scatter {
                        Swatch::Dot(colour)
                    } else {
                        Swatch::Line(colour)
                    };
                    (s.name.clone(), swatch)
                })
                .collect();
            legend(&side, &entries, 24)
        })
    }

    fn usable(&self, &(x, y): &(f64, f64)) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0)
    }

    fn draw(&self, area: &Area) -> DrawResult {
        let all: Vec<(f64, f64)> = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied().filter(|p| self.usable(p)))
            .collect();
        let bounds = all.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
        );
        let (x0, x1, y0, y1) = if all.is_empty() {
            (1.0, 10.0, 0.0, 1.0)
        } else {
            bounds
        };
        let pad = 0.05 * (y1 - y0).max(1e-9 * y1.abs().max(1.0));
        let x_axis = if self.log_x {
            AxisSpec::logarithmic(x0, x1)
        } else {
            AxisSpec::linear(x0, x1, 8)
        };
        let y_axis = AxisSpec::linear(y0 - pad, y1 + pad, 7);
        let mut chart = axes(area, &x_axis, &y_axis, &self.x_label, &self.y_label)?;
        for (k, series) in self.series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let points: Vec<(f64, f64)> = series
                .points
                .iter()
                .filter(|p| self.usable(p))
                .map(|&(x, y)| (x_axis.to_plot(x), y))
                .collect();
            if self.scatter {
                let (radius, style) = if series.points.len() <= 3 {
                    (6, colour.filled())
                } else {
                    (2, colour.mix(0.55).filled())
                };
                // Dots on the same pixel are drawn once (the SVG stays small).
                let mut seen = std::collections::HashSet::new();
                let distinct: Vec<(f64, f64)> = points
                    .into_iter()
                    .filter(|p| seen.insert(chart.backend_coord(p)))
                    .collect();
                chart.draw_series(distinct.iter().map(|&p| Circle::new(p, radius, style)))?;
            } else {
                chart.draw_series(LineSeries::new(points, colour.stroke_width(2)))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_cover_the_range() {
        assert_eq!(
            nice_ticks(0.0, 10.0, 5),
            vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]
        );
        assert_eq!(
            nice_ticks(0.02, 0.045, 5),
            vec![0.02, 0.025, 0.03, 0.035, 0.04, 0.045]
        );
        let (bold, light) = log_ticks(50.0, 5000.0);
        assert_eq!(
            bold,
            vec![50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0]
        );
        assert_eq!(light.len(), 4 + 6 + 2);
        assert_eq!(tick_label(0.0339), "0.0339");
        assert_eq!(tick_label(1000.0), "1000");
        assert_eq!(tick_label(2.5e-4), "2.5e-4");
    }

    #[test]
    fn svg_has_one_path_per_series_and_skips_bad_points() {
        let chart = LineChart {
            title: "a < b".into(),
            x_label: "f [Hz]".into(),
            y_label: "dB".into(),
            log_x: true,
            scatter: false,
            series: vec![
                Series {
                    name: "one".into(),
                    points: vec![(10.0, 1.0), (100.0, 2.0), (0.0, 3.0), (1000.0, f64::NAN)],
                },
                Series {
                    name: "two".into(),
                    points: vec![(10.0, 0.0), (1000.0, 4.0)],
                },
            ],
        };
        let svg = chart.to_svg();
        assert!(svg.contains("a &lt; b"), "{svg}");
        assert!(!svg.contains("NaN"));
        // In the plot (left of the legend panel): one polyline of two points per series,
        // in the series' colours.
        let in_plot: Vec<Vec<(f64, f64)>> = svg
            .split("<polyline")
            .skip(1)
            .filter(|p| p.contains("#1F77B4") || p.contains("#D62728"))
            .map(|p| {
                let points = p
                    .split("points=\"")
                    .nth(1)
                    .unwrap()
                    .split('"')
                    .next()
                    .unwrap();
                points
                    .split_whitespace()
                    .map(|xy| {
                        let (x, y) = xy.split_once(',').unwrap();
                        (x.parse().unwrap(), y.parse().unwrap())
                    })
                    .collect()
            })
            .filter(|points: &Vec<(f64, f64)>| points[0].0 < f64::from(CHART_SIZE.0))
            .collect();
        assert_eq!(in_plot.len(), 2, "{in_plot:?}");
        assert!(in_plot.iter().all(|p| p.len() == 2), "{in_plot:?}");
        // Labelled decades on the log axis, the legend's names.
        for label in ["100", "1000", "one", "two"] {
            assert!(
                svg.contains(&format!("\n{label}\n</text>")),
                "{label}: {svg}"
            );
        }
    }
}

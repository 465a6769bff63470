//! Drawings to scale (equal axes, metres): wheel and rail cross-sections, a section's
//! elements coloured by a field with a colour bar, the planform of a perforated wheel.

use super::contour::{ColourBar, draw_colour_bar};
use super::{
    Area, AxisSpec, DrawResult, LABEL_SIZE, Swatch, axes, legend, legend_width, render, titled,
};
use plotters::prelude::*;

/// One element of a drawing, in data coordinates [m].
pub enum Shape {
    /// A closed polygon, filled (colour, opacity) and/or outlined (colour, width px).
    Polygon {
        points: Vec<(f64, f64)>,
        fill: Option<(RGBColor, f64)>,
        outline: Option<(RGBColor, u32)>,
    },
    /// An open polyline; dashed when `dashed`.
    Line {
        points: Vec<(f64, f64)>,
        colour: RGBColor,
        width: u32,
        dashed: bool,
    },
    /// A circle of radius `radius` [m] (drawn as a 72-sided polygon).
    Circle {
        centre: (f64, f64),
        radius: f64,
        fill: Option<(RGBColor, f64)>,
        outline: Option<(RGBColor, u32)>,
    },
    /// A ring marker of `size` px around a point.
    Marker {
        at: (f64, f64),
        colour: RGBColor,
        size: u32,
    },
    /// A text whose top-left corner is at `at`.
    Text {
        at: (f64, f64),
        text: String,
        colour: RGBColor,
    },
}

impl Shape {
    fn points(&self) -> Vec<(f64, f64)> {
        match self {
            Shape::Polygon { points, .. } | Shape::Line { points, .. } => points.clone(),
            Shape::Circle { centre, radius, .. } => circle_points(*centre, *radius),
            Shape::Marker { at, .. } | Shape::Text { at, .. } => vec![*at],
        }
    }
}

fn circle_points((x, y): (f64, f64), radius: f64) -> Vec<(f64, f64)> {
    (0..72)
        .map(|k| {
            let a = std::f64::consts::TAU * f64::from(k) / 72.0;
            (x + radius * a.cos(), y + radius * a.sin())
        })
        .collect()
}

/// A drawing to scale with a legend and, optionally, a colour bar.
pub struct Drawing {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub shapes: Vec<Shape>,
    pub legend: Vec<(String, Swatch)>,
    pub colour_bar: Option<ColourBar>,
    /// Size [px] of the plot area's longer side.
    pub plot_size: u32,
}

/// Pixels of a chart outside its plot area (margins and label areas, see `axes`).
const FRAME_X: u32 = 2 * 12 + 72;
const FRAME_Y: u32 = 2 * 12 + 48;
const TITLE_STRIP: u32 = 30;
const BAR_WIDTH: u32 = 120;

impl Drawing {
    /// The drawing as an SVG document: both axes at the same scale, 4 % margin around the
    /// shapes.
    pub fn to_svg(&self) -> String {
        let all: Vec<(f64, f64)> = self
            .shapes
            .iter()
            .flat_map(Shape::points)
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let (mut x0, mut x1, mut y0, mut y1) = all.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
        );
        if all.is_empty() {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        let span = (x1 - x0).max(y1 - y0).max(1e-9);
        let pad = 0.04 * span;
        let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
        let scale = f64::from(self.plot_size) / (x1 - x0).max(y1 - y0);
        let plot_w = ((x1 - x0) * scale).round().max(120.0) as u32;
        let plot_h = ((y1 - y0) * scale).round().max(120.0) as u32;
        // The plot area may be wider or taller than the shapes: widen the ranges to keep
        // the scale equal on both axes.
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
        let (hw, hh) = (
            0.5 * f64::from(plot_w) / scale,
            0.5 * f64::from(plot_h) / scale,
        );
        let x_axis = AxisSpec::linear(cx - hw, cx + hw, (plot_w / 50).max(4) as usize);
        let y_axis = AxisSpec::linear(cy - hh, cy + hh, (plot_h / 50).max(4) as usize);
        let names: Vec<String> = self.legend.iter().map(|(n, _)| n.clone()).collect();
        let side = if self.legend.is_empty() {
            0
        } else {
            legend_width(&names)
        };
        let bar = if self.colour_bar.is_some() {
            BAR_WIDTH
        } else {
            0
        };
        let chart_w = plot_w + FRAME_X;
        let height = (plot_h + FRAME_Y + TITLE_STRIP).max(300);
        render((chart_w + bar + side, height), |root| {
            let body = titled(root, &self.title)?;
            let (plot, rest) = body.split_horizontally(chart_w);
            let (bar_area, legend_area) = rest.split_horizontally(bar);
            self.draw(&plot, &x_axis, &y_axis)?;
            if let Some(colour_bar) = &self.colour_bar {
                draw_colour_bar(&bar_area, colour_bar, plot_h)?;
            }
            legend(&legend_area, &self.legend, 24)
        })
    }

    fn draw(&self, area: &Area, x_axis: &AxisSpec, y_axis: &AxisSpec) -> DrawResult {
        let mut chart = axes(area, x_axis, y_axis, &self.x_label, &self.y_label)?;
        for shape in &self.shapes {
            match shape {
                Shape::Polygon {
                    points,
                    fill,
                    outline,
                } => polygon(&mut chart, points, *fill, *outline)?,
                Shape::Circle {
                    centre,
                    radius,
                    fill,
                    outline,
                } => polygon(
                    &mut chart,
                    &circle_points(*centre, *radius),
                    *fill,
                    *outline,
                )?,
                Shape::Line {
                    points,
                    colour,
                    width,
                    dashed,
                } => {
                    if *dashed {
                        chart.draw_series(std::iter::once(
                            plotters::element::DashedPathElement::new(
                                points.clone(),
                                6,
                                4,
                                colour.stroke_width(*width),
                            ),
                        ))?;
                    } else {
                        chart.draw_series(std::iter::once(PathElement::new(
                            points.clone(),
                            colour.stroke_width(*width),
                        )))?;
                    }
                }
                Shape::Marker { at, colour, size } => {
                    chart.draw_series(std::iter::once(Circle::new(
                        *at,
                        *size,
                        colour.stroke_width(2),
                    )))?;
                }
                Shape::Text { at, text, colour } => {
                    chart.draw_series(std::iter::once(Text::new(
                        text.clone(),
                        *at,
                        ("sans-serif", LABEL_SIZE).into_font().color(colour),
                    )))?;
                }
            }
        }
        Ok(())
    }
}

fn polygon(
    chart: &mut super::Chart,
    points: &[(f64, f64)],
    fill: Option<(RGBColor, f64)>,
    outline: Option<(RGBColor, u32)>,
) -> DrawResult {
    if let Some((colour, opacity)) = fill {
        chart.draw_series(std::iter::once(Polygon::new(
            points.to_vec(),
            colour.mix(opacity).filled(),
        )))?;
    }
    if let Some((colour, width)) = outline {
        let mut closed = points.to_vec();
        closed.extend(points.first().copied());
        chart.draw_series(std::iter::once(PathElement::new(
            closed,
            colour.stroke_width(width),
        )))?;
    }
    Ok(())
}

/// Cross-sections drawn to scale, filled with transparent colours, one legend entry each.
/// Coordinates in metres.
pub fn sections_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    sections: &[(&str, Vec<(f64, f64)>)],
) -> String {
    let mut drawing = Drawing {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        shapes: Vec::new(),
        legend: Vec::new(),
        colour_bar: None,
        plot_size: 520,
    };
    for (k, (name, polygon)) in sections.iter().enumerate() {
        let colour = super::COLOURS[k % super::COLOURS.len()];
        drawing.shapes.push(Shape::Polygon {
            points: polygon.clone(),
            fill: Some((colour, 0.25)),
            outline: Some((colour, 1)),
        });
        drawing
            .legend
            .push(((*name).to_string(), Swatch::Patch(colour)));
    }
    drawing.to_svg()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sections_are_drawn_to_scale() {
        // A 0.1 x 0.4 m rectangle: the plot is four times taller than wide.
        let svg = sections_svg(
            "a section",
            "z [m]",
            "r [m]",
            &[("box", vec![(0.0, 0.0), (0.1, 0.0), (0.1, 0.4), (0.0, 0.4)])],
        );
        assert!(
            svg.contains("a section") && svg.contains("\nbox\n</text>"),
            "{svg}"
        );
        let polygon = svg.split("<polygon").nth(1).expect("a filled polygon");
        let points: Vec<(f64, f64)> = polygon
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        let width = points.iter().map(|p| p.0).fold(f64::MIN, f64::max)
            - points.iter().map(|p| p.0).fold(f64::MAX, f64::min);
        let height = points.iter().map(|p| p.1).fold(f64::MIN, f64::max)
            - points.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!((height / width - 4.0).abs() < 0.1, "{width} x {height}");
    }
}

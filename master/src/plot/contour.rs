//! Filled contour maps of a function sampled on a grid (response surfaces, thesis Figs.
//! 4.12, 4.14, 4.24-4.25): each grid cell is split into two triangles on which the value
//! is linear, the bands between contour levels are the exact polygons where the
//! interpolant lies between two levels, and the contour lines are its level segments.
//! Points without a value (infeasible designs) leave their triangles grey and hatched.
//! A colour bar gives the levels; marks show the grid minimum and other designs.

use super::{
    Area, AxisSpec, DrawResult, LABEL_SIZE, Swatch, axes, legend, legend_width, nice_step, render,
    tick_label, titled,
};
use plotters::prelude::*;

/// Anchors of the perceptually uniform "viridis" colour map (dark blue for low values,
/// yellow for high), interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1] (clamped) on the colour map.
pub fn colour_map(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let k = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + f * (f64::from(q) - f64::from(p))).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A colour bar: the band edges (levels) between `lo` and `hi`, labelled.
pub struct ColourBar {
    pub label: String,
    pub lo: f64,
    pub hi: f64,
    /// Band edges, increasing, from `lo` to `hi`.
    pub edges: Vec<f64>,
}

impl ColourBar {
    /// Bands of a "nice" step, about `bands` of them, covering [lo, hi].
    pub fn nice(label: &str, lo: f64, hi: f64, bands: usize) -> Self {
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (lo - 0.5, hi + 0.5)
        };
        let step = nice_step((hi - lo) / bands.max(1) as f64);
        let first = (lo / step).floor() * step;
        let mut edges = vec![first];
        while *edges.last().unwrap_or(&hi) < hi - 1e-9 * step {
            edges.push(first + edges.len() as f64 * step);
        }
        Self {
            label: label.into(),
            lo: first,
            hi: *edges.last().unwrap_or(&hi),
            edges,
        }
    }

    /// The fill colour of the band holding `value`.
    pub fn colour(&self, value: f64) -> RGBColor {
        let band = self
            .edges
            .windows(2)
            .position(|w| value < w[1])
            .unwrap_or(self.edges.len().saturating_sub(2));
        let bands = self.edges.len().saturating_sub(1).max(1);
        colour_map((band as f64 + 0.5) / bands as f64)
    }
}

/// Draws `bar` in `area`: the bands as a column of `height` px from the plot's top, the
/// edge values beside it and the label above.
pub(crate) fn draw_colour_bar(area: &Area, bar: &ColourBar, height: u32) -> DrawResult {
    let (top, left, width) = (12 + 8, 10, 22);
    let span = (bar.hi - bar.lo).max(f64::MIN_POSITIVE);
    let y = |v: f64| top + ((1.0 - (v - bar.lo) / span) * f64::from(height)).round() as i32;
    let font = ("sans-serif", LABEL_SIZE).into_font();
    for w in bar.edges.windows(2) {
        area.draw(&Rectangle::new(
            [(left, y(w[1])), (left + width, y(w[0]))],
            bar.colour(0.5 * (w[0] + w[1])).filled(),
        ))?;
    }
    // Label at most about 12 edges.
    let every = bar.edges.len().div_ceil(12).max(1);
    for (k, &edge) in bar.edges.iter().enumerate() {
        area.draw(&PathElement::new(
            vec![(left + width, y(edge)), (left + width + 4, y(edge))],
            BLACK,
        ))?;
        if k % every == 0 || k + 1 == bar.edges.len() {
            area.draw(&Text::new(
                tick_label(edge),
                (left + width + 7, y(edge) - 6),
                font.clone().color(&BLACK),
            ))?;
        }
    }
    area.draw(&Rectangle::new(
        [(left, y(bar.hi)), (left + width, y(bar.lo))],
        BLACK.stroke_width(1),
    ))?;
    area.draw(&Text::new(
        bar.label.clone(),
        (left - 6, top - 16),
        font.color(&BLACK),
    ))?;
    Ok(())
}

/// A marked design on a map.
pub struct Mark {
    pub label: String,
    pub at: (f64, f64),
    pub colour: RGBColor,
}

/// A function of two variables on a grid: `values[i][j]` at (`xs[i]`, `ys[j]`), `None`
/// where there is no value (an infeasible design).
pub struct ContourMap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub value_label: String,
    pub xs: Vec<f64>,
    pub ys: Vec<f64>,
    pub values: Vec<Vec<Option<f64>>>,
    pub marks: Vec<Mark>,
}

/// The polygon of a triangle (vertices with values) where the value is at least `level`
/// (`above`) or at most `level` (Sutherland-Hodgman clipping against the linear field).
fn clip(polygon: &[(f64, f64, f64)], level: f64, above: bool) -> Vec<(f64, f64, f64)> {
    let inside = |p: &(f64, f64, f64)| if above { p.2 >= level } else { p.2 <= level };
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for (k, p) in polygon.iter().enumerate() {
        let q = &polygon[(k + 1) % polygon.len()];
        if inside(p) {
            out.push(*p);
        }
        if inside(p) != inside(q) {
            let t = (level - p.2) / (q.2 - p.2);
            out.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1), level));
        }
    }
    out
}

/// The segment of a triangle where the linear field equals `level`, if it crosses it.
fn level_segment(tri: &[(f64, f64, f64); 3], level: f64) -> Option<((f64, f64), (f64, f64))> {
    let mut ends = Vec::with_capacity(2);
    for k in 0..3 {
        let (p, q) = (tri[k], tri[(k + 1) % 3]);
        if (p.2 < level) != (q.2 < level) {
            let t = (level - p.2) / (q.2 - p.2);
            ends.push((p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1)));
        }
    }
    (ends.len() == 2).then(|| (ends[0], ends[1]))
}

type Segment = ((f64, f64), (f64, f64));

/// Joins level segments that share end points into polylines (each level is one path per
/// connected piece instead of one per triangle). End points meet where two triangles
/// interpolate the same edge, equal to rounding: they are matched on a grid of 1e-9 of
/// the plot's spans `dx`, `dy`.
fn chain(segments: &[Segment], dx: f64, dy: f64) -> Vec<Vec<(f64, f64)>> {
    use std::collections::HashMap;
    let key = |p: (f64, f64)| {
        (
            (p.0 / (dx.abs().max(f64::MIN_POSITIVE) * 1e-9)).round() as i64,
            (p.1 / (dy.abs().max(f64::MIN_POSITIVE) * 1e-9)).round() as i64,
        )
    };
    // Segments at each end point.
    let mut at: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (k, &(a, b)) in segments.iter().enumerate() {
        at.entry(key(a)).or_default().push(k);
        at.entry(key(b)).or_default().push(k);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    // Extends `line` from its last point through unused segments.
    let extend = |line: &mut Vec<(f64, f64)>, used: &mut Vec<bool>| {
        while let Some(&end) = line.last() {
            let next = at
                .get(&key(end))
                .and_then(|list| list.iter().copied().find(|&k| !used[k]));
            let Some(k) = next else { break };
            used[k] = true;
            let (a, b) = segments[k];
            line.push(if key(a) == key(end) { b } else { a });
        }
    };
    for k in 0..segments.len() {
        if used[k] {
            continue;
        }
        used[k] = true;
        let mut forward = vec![segments[k].0, segments[k].1];
        extend(&mut forward, &mut used);
        let mut backward = vec![segments[k].0];
        extend(&mut backward, &mut used);
        backward.reverse();
        backward.pop();
        backward.extend(forward);
        lines.push(backward);
    }
    lines
}

impl ContourMap {
    /// The triangles of the grid whose three corners have values.
    fn triangles(&self) -> Vec<[(f64, f64, f64); 3]> {
        let mut triangles = Vec::new();
        for i in 0..self.xs.len().saturating_sub(1) {
            for j in 0..self.ys.len().saturating_sub(1) {
                let corner = |a: usize, b: usize| {
                    self.values
                        .get(a)
                        .and_then(|row| row.get(b))
                        .copied()
                        .flatten()
                        .map(|v| (self.xs[a], self.ys[b], v))
                };
                let (p00, p10, p11, p01) = (
                    corner(i, j),
                    corner(i + 1, j),
                    corner(i + 1, j + 1),
                    corner(i, j + 1),
                );
                if let (Some(a), Some(b), Some(c)) = (p00, p10, p11) {
                    triangles.push([a, b, c]);
                }
                if let (Some(a), Some(c), Some(d)) = (p00, p11, p01) {
                    triangles.push([a, c, d]);
                }
            }
        }
        triangles
    }

    /// The finite values' range.
    fn range(&self) -> Option<(f64, f64)> {
        let values: Vec<f64> = self
            .values
            .iter()
            .flatten()
            .flatten()
            .copied()
            .filter(|v| v.is_finite())
            .collect();
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (!values.is_empty()).then_some((lo, hi))
    }

    /// The colour bar of the map: about 16 bands over the values.
    pub fn colour_bar(&self) -> ColourBar {
        let (lo, hi) = self.range().unwrap_or((0.0, 1.0));
        ColourBar::nice(&self.value_label, lo, hi, 16)
    }

    /// The map as an SVG document.
    pub fn to_svg(&self) -> String {
        let bar = self.colour_bar();
        let mut entries: Vec<(String, Swatch)> = self
            .marks
            .iter()
            .map(|m| (m.label.clone(), Swatch::Dot(m.colour)))
            .collect();
        entries.push((
            "grey, hatched: infeasible".into(),
            Swatch::Patch(RGBColor(190, 190, 190)),
        ));
        entries.push(("black lines: contours".into(), Swatch::Line(BLACK)));
        let names: Vec<String> = entries.iter().map(|(n, _)| n.clone()).collect();
        let (plot, chart_w, chart_h) = (520, 520 + 96, 520 + 72);
        let side = legend_width(&names);
        let svg = render((chart_w + 130 + side, chart_h + 30), |root| {
            let body = titled(root, &self.title)?;
            let (chart_area, rest) = body.split_horizontally(chart_w);
            let (bar_area, legend_area) = rest.split_horizontally(130);
            self.draw(&chart_area, &bar)?;
            draw_colour_bar(&bar_area, &bar, plot)?;
            legend(&legend_area, &entries, 24)
        });
        // The band pieces share their edges exactly: drawn without anti-aliasing (the only
        // polygons of the map), no hairline seams show between them.
        svg.replace("<polygon ", "<polygon shape-rendering=\"crispEdges\" ")
    }

    fn draw(&self, area: &Area, bar: &ColourBar) -> DrawResult {
        let bounds = |v: &[f64]| {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
        };
        let (x0, x1) = bounds(&self.xs);
        let (y0, y1) = bounds(&self.ys);
        let x_axis = AxisSpec::linear(x0, x1, 8);
        let y_axis = AxisSpec::linear(y0, y1, 8);
        let mut chart = axes(area, &x_axis, &y_axis, &self.x_label, &self.y_label)?;
        // Background: infeasible (what no feasible triangle covers), grey and hatched.
        let grey = RGBColor(200, 200, 200);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            grey.filled(),
        )))?;
        let (dx, dy) = (x1 - x0, y1 - y0);
        let hatch = RGBColor(150, 150, 150);
        for k in 0..=40 {
            let t = f64::from(k) / 20.0 - 1.0;
            // Lines x/dx - y/dy = t, clipped to the box.
            let mut ends = Vec::new();
            for s in [0.0, 1.0] {
                let u = t + s;
                if (0.0..=1.0).contains(&u) {
                    ends.push((x0 + u * dx, y0 + s * dy));
                }
                let v = s - t;
                if (0.0..=1.0).contains(&v) {
                    ends.push((x0 + s * dx, y0 + v * dy));
                }
            }
            ends.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 * dx && (a.1 - b.1).abs() < 1e-12 * dy);
            if ends.len() >= 2 {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![ends[0], ends[1]],
                    hatch.stroke_width(1),
                )))?;
            }
        }
        // Filled bands: a triangle wholly inside one band is one piece (with the other
        // half of its cell when that is too: one quadrilateral), any other is clipped to
        // each band it crosses.
        let triangles = self.triangles();
        let bands = bar.edges.len().saturating_sub(1);
        let band_of = |v: f64| {
            bar.edges[1..]
                .iter()
                .position(|&upper| v < upper)
                .unwrap_or(bands.saturating_sub(1))
        };
        let whole = |t: &[(f64, f64, f64); 3]| {
            let b = band_of(t[0].2);
            (band_of(t[1].2) == b && band_of(t[2].2) == b).then_some(b)
        };
        let xy = |p: &(f64, f64, f64)| (p.0, p.1);
        let mut pieces: Vec<(usize, Vec<(f64, f64)>)> = Vec::new();
        let mut k = 0;
        while k < triangles.len() {
            let t = &triangles[k];
            if let Some(b) = whole(t) {
                // [a, b, c] then [a, c, d] of the same cell.
                if let Some(u) = triangles.get(k + 1)
                    && xy(&u[0]) == xy(&t[0])
                    && xy(&u[1]) == xy(&t[2])
                    && whole(u) == Some(b)
                {
                    pieces.push((b, vec![xy(&t[0]), xy(&t[1]), xy(&t[2]), xy(&u[2])]));
                    k += 2;
                    continue;
                }
                pieces.push((b, t.iter().map(xy).collect()));
            } else {
                for (b, w) in bar.edges.windows(2).enumerate() {
                    let mut polygon = clip(t, w[0], true);
                    if b + 1 < bands {
                        polygon = clip(&polygon, w[1], false);
                    }
                    if polygon.len() >= 3 {
                        pieces.push((b, polygon.iter().map(xy).collect()));
                    }
                }
            }
            k += 1;
        }
        chart.draw_series(pieces.into_iter().map(|(b, points)| {
            let colour = bar.colour(0.5 * (bar.edges[b] + bar.edges[b + 1]));
            Polygon::new(points, colour.filled())
        }))?;
        // Contour lines at the inner band edges, each labelled once: where it runs farthest
        // from the plot's border and from the labels placed before it.
        let font = ("sans-serif", LABEL_SIZE - 1).into_font();
        let mut placed: Vec<(f64, f64)> = Vec::new();
        for &level in &bar.edges[1..bar.edges.len().saturating_sub(1)] {
            let segments: Vec<_> = triangles
                .iter()
                .filter_map(|t| level_segment(t, level))
                .collect();
            chart.draw_series(
                chain(&segments, dx, dy)
                    .into_iter()
                    .map(|line| PathElement::new(line, BLACK.stroke_width(1))),
            )?;
            // Position in the unit square of the plot.
            let unit = |&(a, b): &((f64, f64), (f64, f64))| {
                ((0.5 * (a.0 + b.0) - x0) / dx, (0.5 * (a.1 + b.1) - y0) / dy)
            };
            let room = |segment: &((f64, f64), (f64, f64))| {
                let (u, v) = unit(segment);
                let border = u.min(1.0 - u).min(v).min(1.0 - v);
                placed
                    .iter()
                    .map(|&(p, q)| ((u - p).powi(2) + (v - q).powi(2)).sqrt())
                    .fold(border, f64::min)
            };
            if let Some(best) = segments
                .iter()
                .max_by(|p, q| room(p).total_cmp(&room(q)))
                .filter(|s| room(s) > 0.04)
            {
                placed.push(unit(best));
                let at = (0.5 * (best.0.0 + best.1.0), 0.5 * (best.0.1 + best.1.1));
                // Dark text on the light end of the colour map, white on the dark end.
                let light = (level - bar.lo) / (bar.hi - bar.lo).max(f64::MIN_POSITIVE) > 0.6;
                let colour = if light { BLACK } else { WHITE };
                chart.draw_series(std::iter::once(Text::new(
                    tick_label(level),
                    at,
                    font.clone().color(&colour),
                )))?;
            }
        }
        // Marks.
        for mark in &self.marks {
            chart.draw_series(std::iter::once(Circle::new(
                mark.at,
                7,
                WHITE.stroke_width(4),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                mark.at,
                7,
                mark.colour.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(Circle::new(
                mark.at,
                2,
                mark.colour.filled(),
            )))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bands_of_a_linear_triangle_tile_it() {
        // v = x + y on the unit right triangle: the band 0.5 <= v <= 1 has area
        // 0.5 - 0.5 * 0.5^2 = 0.375.
        let tri = [(0.0, 0.0, 0.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0)];
        let band = clip(&clip(&tri, 0.5, true), 1.0, false);
        let area = 0.5
            * band
                .iter()
                .zip(band.iter().cycle().skip(1))
                .map(|(p, q)| p.0 * q.1 - q.0 * p.1)
                .sum::<f64>()
                .abs();
        assert!((area - 0.375).abs() < 1e-12, "{area}");
        let (a, b) = level_segment(&tri, 0.5).expect("the level crosses");
        assert!((a.0 + a.1 - 0.5).abs() < 1e-12 && (b.0 + b.1 - 0.5).abs() < 1e-12);
        assert!(level_segment(&tri, 2.0).is_none());
    }

    #[test]
    fn level_segments_join_into_lines() {
        // Three segments of one line given out of order and flipped, and a separate one.
        let segments = [
            ((1.0, 0.0), (2.0, 0.0)),
            ((3.0, 0.0), (2.0, 0.0 + 1e-13)),
            ((0.0, 0.0), (1.0, 0.0)),
            ((5.0, 5.0), (6.0, 5.0)),
        ];
        let mut lines = chain(&segments, 10.0, 10.0);
        lines.sort_by_key(|l| l.len());
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[0].len(), 2);
        let xs: Vec<f64> = lines[1].iter().map(|p| p.0).collect();
        assert!(
            xs == [0.0, 1.0, 2.0, 3.0] || xs == [3.0, 2.0, 1.0, 0.0],
            "{xs:?}"
        );
    }

    #[test]
    fn colour_bar_covers_the_values_in_nice_steps() {
        let bar = ColourBar::nice("L [dB(A)]", 112.3, 117.9, 12);
        assert!(bar.lo <= 112.3 && bar.hi >= 117.9);
        assert_eq!(bar.edges.first().copied(), Some(112.0));
        let steps: Vec<f64> = bar.edges.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(steps.iter().all(|s| (s - 0.5).abs() < 1e-9), "{steps:?}");
        assert_ne!(bar.colour(112.1), bar.colour(117.8));
    }

    #[test]
    fn infeasible_points_leave_their_triangles_out() {
        let map = ContourMap {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            xs: vec![0.0, 1.0, 2.0],
            ys: vec![0.0, 1.0],
            values: vec![
                vec![Some(0.0), Some(1.0)],
                vec![Some(1.0), Some(2.0)],
                vec![None, Some(3.0)],
            ],
            marks: vec![Mark {
                label: "minimum".into(),
                at: (0.0, 0.0),
                colour: RED,
            }],
        };
        // Cell (0, 0) gives two triangles, cell (1, 0) only the one without (2, 0).
        assert_eq!(map.triangles().len(), 3);
        let svg = map.to_svg();
        assert!(
            svg.contains("\nminimum\n</text>") && svg.contains("infeasible"),
            "{svg}"
        );
    }
}

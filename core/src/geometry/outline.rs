//! Closed outlines of straight segments and circular arcs, read from a documented text
//! format, turned into polygons, and integrated for area, centroid and second moments
//! (Green's theorem on the polygon; arcs are divided finely enough that the properties
//! converge, see the tests).
//!
//! # Outline file format (version 1)
//!
//! Plain text, one vertex per line, coordinates in metres:
//!
//! ```text
//! # comment lines start with '#'; blank lines are ignored
//! x y            # a vertex; the edge to the next vertex is straight
//! x y r          # the edge to the next vertex is a circular arc of radius |r|
//! ```
//!
//! The last vertex connects back to the first. For an arc, `r > 0` means the arc runs
//! counter-clockwise about its centre and `r < 0` clockwise: listed counter-clockwise, an
//! outline bulges outwards (convex, an outer rounded corner) where `r > 0` and inwards (a
//! notch, an inner fillet) where `r < 0`. The shorter arc is taken, so `|r|` must be at
//! least half the edge's length. For a rail profile x is lateral and y
//! vertical; for a wheel section x is the axial and y the radial coordinate. Vertices may
//! be listed in either direction; the outline is stored counter-clockwise.

use std::fmt;

/// The circle an arc of an outline lies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Circle {
    pub centre: (f64, f64),
    pub radius: f64,
}

impl Circle {
    /// The point of the circle nearest to `p` (radial projection).
    pub fn project(&self, p: (f64, f64)) -> (f64, f64) {
        let (dx, dy) = (p.0 - self.centre.0, p.1 - self.centre.1);
        let d = dx.hypot(dy);
        if d == 0.0 {
            return p;
        }
        (
            self.centre.0 + dx * self.radius / d,
            self.centre.1 + dy * self.radius / d,
        )
    }
}

/// A vertex and the shape of the edge leaving it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vertex {
    pub x: f64,
    pub y: f64,
    /// Radius of the arc to the next vertex, positive counter-clockwise about its centre;
    /// 0 for a straight edge.
    pub arc_radius: f64,
}

impl Vertex {
    pub fn line(x: f64, y: f64) -> Self {
        Self {
            x,
            y,
            arc_radius: 0.0,
        }
    }

    pub fn arc(x: f64, y: f64, radius: f64) -> Self {
        Self {
            x,
            y,
            arc_radius: radius,
        }
    }
}

/// Why an outline is not acceptable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OutlineError {
    #[error("line {line}: {message}")]
    Syntax { line: usize, message: String },
    #[error("an outline needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    #[error("vertex {0} repeats the previous one")]
    RepeatedVertex(usize),
    #[error(
        "edge from vertex {index}: arc radius {radius} is smaller than half the edge length {half_chord}"
    )]
    ArcTooSmall {
        index: usize,
        radius: f64,
        half_chord: f64,
    },
    #[error("edges {0} and {1} cross: the outline must not intersect itself")]
    SelfIntersection(usize, usize),
    #[error("the outline encloses no area")]
    ZeroArea,
}

/// Area, centroid and second moments of area about the centroid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionProperties {
    pub area: f64,
    pub centroid_x: f64,
    pub centroid_y: f64,
    /// Integral of (y - yc)^2 dA: bending about the horizontal axis.
    pub second_moment_x: f64,
    /// Integral of (x - xc)^2 dA: bending about the vertical axis.
    pub second_moment_y: f64,
}

/// A closed, simple, counter-clockwise outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    vertices: Vec<Vertex>,
}

impl Outline {
    /// Checks and stores the outline (reversing it if it runs clockwise).
    pub fn new(vertices: Vec<Vertex>) -> Result<Self, OutlineError> {
        if vertices.len() < 3 {
            return Err(OutlineError::TooFewVertices(vertices.len()));
        }
        let n = vertices.len();
        for i in 0..n {
            let (a, b) = (vertices[i], vertices[(i + 1) % n]);
            if !(a.x.is_finite() && a.y.is_finite() && a.arc_radius.is_finite()) {
                return Err(OutlineError::Syntax {
                    line: i + 1,
                    message: "coordinates and radius must be finite numbers".into(),
                });
            }
            let chord = (b.x - a.x).hypot(b.y - a.y);
            if chord == 0.0 {
                return Err(OutlineError::RepeatedVertex((i + 1) % n));
            }
            if a.arc_radius != 0.0 && a.arc_radius.abs() < 0.5 * chord * (1.0 - 1e-12) {
                return Err(OutlineError::ArcTooSmall {
                    index: i,
                    radius: a.arc_radius,
                    half_chord: 0.5 * chord,
                });
            }
        }
        let mut outline = Self { vertices };
        let polygon = outline.polygon(0.25e-3);
        let signed = signed_area(&polygon);
        if signed.abs() < 1e-14 {
            return Err(OutlineError::ZeroArea);
        }
        if signed < 0.0 {
            outline = outline.reversed();
        }
        outline.check_simple()?;
        Ok(outline)
    }

    /// An outline from polygon corners, each rounded by a tangent fillet of the given
    /// radius (0 for a sharp corner). Fails when neighbouring fillets do not fit on their
    /// common edge.
    pub fn from_corners(corners: &[(f64, f64, f64)]) -> Result<Self, OutlineError> {
        let n = corners.len();
        if n < 3 {
            return Err(OutlineError::TooFewVertices(n));
        }
        let mut tangent = vec![0.0; n];
        let mut turn = vec![0.0; n];
        for i in 0..n {
            let (p, c, q) = (corners[(i + n - 1) % n], corners[i], corners[(i + 1) % n]);
            let (ux, uy) = (c.0 - p.0, c.1 - p.1);
            let (vx, vy) = (q.0 - c.0, q.1 - c.1);
            let (lu, lv) = (ux.hypot(uy), vx.hypot(vy));
            if lu == 0.0 || lv == 0.0 {
                return Err(OutlineError::RepeatedVertex(i));
            }
            let angle = (ux * vy - uy * vx).atan2(ux * vx + uy * vy);
            turn[i] = angle;
            if c.2 < 0.0 || !c.2.is_finite() {
                return Err(OutlineError::Syntax {
                    line: i + 1,
                    message: format!("fillet radius must be a finite number >= 0, got {}", c.2),
                });
            }
            tangent[i] = c.2 * (0.5 * angle.abs()).tan();
        }
        let mut vertices = Vec::new();
        for i in 0..n {
            let (p, c, q) = (corners[(i + n - 1) % n], corners[i], corners[(i + 1) % n]);
            let next_edge = (q.0 - c.0).hypot(q.1 - c.1);
            if tangent[i] + tangent[(i + 1) % n] > next_edge * (1.0 + 1e-12) {
                return Err(OutlineError::ArcTooSmall {
                    index: i,
                    radius: c.2,
                    half_chord: 0.5 * next_edge,
                });
            }
            if tangent[i] == 0.0 {
                vertices.push(Vertex::line(c.0, c.1));
                continue;
            }
            let lu = (c.0 - p.0).hypot(c.1 - p.1);
            let (ux, uy) = ((c.0 - p.0) / lu, (c.1 - p.1) / lu);
            let (vx, vy) = ((q.0 - c.0) / next_edge, (q.1 - c.1) / next_edge);
            let t = tangent[i];
            // The arc turns the way the corner does: counter-clockwise for a left turn.
            let radius = if turn[i] > 0.0 { c.2 } else { -c.2 };
            vertices.push(Vertex::arc(c.0 - ux * t, c.1 - uy * t, radius));
            vertices.push(Vertex::line(c.0 + vx * t, c.1 + vy * t));
        }
        Self::new(vertices)
    }

    /// Parses the text format described in the module documentation.
    pub fn parse(text: &str) -> Result<Self, OutlineError> {
        let mut vertices = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let fields: Vec<&str> = line
                .split(|c: char| c.is_whitespace() || c == ',')
                .filter(|f| !f.is_empty())
                .collect();
            if !(2..=3).contains(&fields.len()) {
                return Err(OutlineError::Syntax {
                    line: k + 1,
                    message: format!("expected `x y` or `x y r`, got {line:?}"),
                });
            }
            let mut values = [0.0f64; 3];
            for (v, f) in values.iter_mut().zip(&fields) {
                *v = f.parse().map_err(|_| OutlineError::Syntax {
                    line: k + 1,
                    message: format!("{f:?} is not a number"),
                })?;
                if !v.is_finite() {
                    return Err(OutlineError::Syntax {
                        line: k + 1,
                        message: format!("{f:?} is not a finite number"),
                    });
                }
            }
            vertices.push(Vertex::arc(values[0], values[1], values[2]));
        }
        Self::new(vertices)
    }

    /// The outline in the text format.
    pub fn to_text(&self) -> String {
        let mut text =
            String::from("# quietwheel outline v1: x y [arc radius to next vertex], metres\n");
        for v in &self.vertices {
            if v.arc_radius == 0.0 {
                text += &format!("{} {}\n", v.x, v.y);
            } else {
                text += &format!("{} {} {}\n", v.x, v.y, v.arc_radius);
            }
        }
        text
    }

    fn reversed(&self) -> Self {
        let n = self.vertices.len();
        // Reversing the direction moves each arc to the edge's other end and flips its turn.
        let vertices = (0..n)
            .map(|k| {
                let i = (n - k) % n;
                let previous = self.vertices[(i + n - 1) % n];
                Vertex::arc(self.vertices[i].x, self.vertices[i].y, -previous.arc_radius)
            })
            .collect();
        Self { vertices }
    }

    /// The outline as a polygon (counter-clockwise, not closed), arcs divided into pieces
    /// no longer than `max_segment` and subtending at most 5 degrees.
    pub fn polygon(&self, max_segment: f64) -> Vec<(f64, f64)> {
        self.discretise(max_segment, 5f64.to_radians(), false).0
    }

    /// The outline as points: arcs divided into pieces no longer than `max_segment` and
    /// subtending at most `max_angle` radians, straight edges divided into pieces no longer
    /// than `max_segment` when `split_lines`; with, for each piece (from point i to point
    /// i + 1), the circle it approximates if it lies on an arc.
    pub fn discretise(
        &self,
        max_segment: f64,
        max_angle: f64,
        split_lines: bool,
    ) -> (Vec<(f64, f64)>, Vec<Option<Circle>>) {
        let n = self.vertices.len();
        let mut points = Vec::new();
        let mut circles = Vec::new();
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            points.push((a.x, a.y));
            if a.arc_radius == 0.0 {
                let pieces = if split_lines {
                    (((b.x - a.x).hypot(b.y - a.y) / max_segment).ceil() as usize).max(1)
                } else {
                    1
                };
                for k in 1..pieces {
                    let t = k as f64 / pieces as f64;
                    points.push((a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)));
                }
                circles.extend(std::iter::repeat_n(None, pieces));
                continue;
            }
            let (cx, cy, start, sweep) = arc_geometry(a, b);
            let radius = a.arc_radius.abs();
            let pieces = ((radius * sweep.abs() / max_segment).ceil() as usize)
                .max((sweep.abs() / max_angle).ceil() as usize)
                .max(1);
            for k in 1..pieces {
                let t = start + sweep * k as f64 / pieces as f64;
                points.push((cx + radius * t.cos(), cy + radius * t.sin()));
            }
            circles.extend(std::iter::repeat_n(
                Some(Circle {
                    centre: (cx, cy),
                    radius,
                }),
                pieces,
            ));
        }
        (points, circles)
    }

    /// As [`Outline::discretise`] with straight edges split, but with the division points
    /// of every edge and arc taken where possible at the feet of the perpendiculars from
    /// the `attractors` within `reach` of it (kept at least half a `max_segment` apart and
    /// from the edge's ends), the gaps between them divided evenly within the limits: a
    /// lattice of interior points then meets the boundary square on.
    pub fn discretise_towards(
        &self,
        max_segment: f64,
        max_angle: f64,
        attractors: &[(f64, f64)],
        reach: f64,
    ) -> (Vec<(f64, f64)>, Vec<Option<Circle>>) {
        let n = self.vertices.len();
        let mut points = Vec::new();
        let mut circles = Vec::new();
        for i in 0..n {
            let a = self.vertices[i];
            let b = self.vertices[(i + 1) % n];
            // The edge as a map from t in [0, 1] to points, its length, the foot parameter
            // of a point with its distance, and the largest t-step for the angle limit.
            let (circle, arc) = if a.arc_radius == 0.0 {
                (None, None)
            } else {
                let (cx, cy, start, sweep) = arc_geometry(a, b);
                let radius = a.arc_radius.abs();
                (
                    Some(Circle {
                        centre: (cx, cy),
                        radius,
                    }),
                    Some((cx, cy, start, sweep, radius)),
                )
            };
            let at = |t: f64| match arc {
                None => (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)),
                Some((cx, cy, start, sweep, radius)) => {
                    let angle = start + sweep * t;
                    (cx + radius * angle.cos(), cy + radius * angle.sin())
                }
            };
            let length = match arc {
                None => (b.x - a.x).hypot(b.y - a.y),
                Some((.., sweep, radius)) => radius * sweep.abs(),
            };
            let foot = |p: (f64, f64)| -> Option<(f64, f64)> {
                match arc {
                    None => {
                        let (dx, dy) = (b.x - a.x, b.y - a.y);
                        let t = ((p.0 - a.x) * dx + (p.1 - a.y) * dy) / (dx * dx + dy * dy);
                        let q = at(t);
                        (0.0..=1.0)
                            .contains(&t)
                            .then(|| (t, (p.0 - q.0).hypot(p.1 - q.1)))
                    }
                    Some((cx, cy, start, sweep, radius)) => {
                        let angle = (p.1 - cy).atan2(p.0 - cx);
                        let mut turned = (angle - start) / sweep;
                        // The angle modulo a full turn, as a fraction of the sweep.
                        let turn = std::f64::consts::TAU / sweep.abs();
                        turned = turned.rem_euclid(turn);
                        let distance = ((p.0 - cx).hypot(p.1 - cy) - radius).abs();
                        (turned <= 1.0).then_some((turned, distance))
                    }
                }
            };
            let max_step = match arc {
                None => 1.0,
                Some((.., sweep, _)) => max_angle / sweep.abs(),
            };
            let min_gap = 0.5 * max_segment / length;
            let mut feet: Vec<f64> = attractors
                .iter()
                .filter_map(|&p| foot(p))
                .filter(|&(t, distance)| distance <= reach && t >= min_gap && t <= 1.0 - min_gap)
                .map(|(t, _)| t)
                .collect();
            feet.sort_by(f64::total_cmp);
            let mut stops = vec![0.0];
            for t in feet {
                if t - stops[stops.len() - 1] >= min_gap {
                    stops.push(t);
                }
            }
            if 1.0 - stops[stops.len() - 1] < min_gap && stops.len() > 1 {
                stops.pop();
            }
            stops.push(1.0);
            for pair in stops.windows(2) {
                let (t0, t1) = (pair[0], pair[1]);
                let pieces = (((t1 - t0) * length / max_segment).ceil() as usize)
                    .max(((t1 - t0) / max_step).ceil() as usize)
                    .max(1);
                for k in 0..pieces {
                    // The edge's first point is the vertex itself, exactly.
                    points.push(if t0 == 0.0 && k == 0 {
                        (a.x, a.y)
                    } else {
                        at(t0 + (t1 - t0) * k as f64 / pieces as f64)
                    });
                }
                circles.extend(std::iter::repeat_n(circle, pieces));
            }
        }
        (points, circles)
    }

    /// Section properties of the enclosed area.
    pub fn properties(&self) -> SectionProperties {
        let polygon = self.polygon(0.05e-3);
        polygon_properties(&polygon)
    }

    fn check_simple(&self) -> Result<(), OutlineError> {
        let polygon = self.polygon(1e-3);
        let n = polygon.len();
        let edge = |i: usize| (polygon[i], polygon[(i + 1) % n]);
        for i in 0..n {
            for j in (i + 2)..n {
                if i == 0 && j == n - 1 {
                    continue;
                }
                let (p, q) = edge(i);
                let (r, s) = edge(j);
                if segments_cross(p, q, r, s) {
                    return Err(OutlineError::SelfIntersection(i, j));
                }
            }
        }
        Ok(())
    }
}

impl fmt::Display for Outline {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_text())
    }
}

/// Centre, start angle and signed sweep of the arc from `a` to `b` with `a.arc_radius`.
fn arc_geometry(a: Vertex, b: Vertex) -> (f64, f64, f64, f64) {
    let r = a.arc_radius.abs();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let chord = dx.hypot(dy);
    let half = (0.5 * chord).min(r);
    let offset = (r * r - half * half).max(0.0).sqrt();
    // Unit normal to the left of the chord.
    let (nx, ny) = (-dy / chord, dx / chord);
    let side = a.arc_radius.signum();
    let (mx, my) = (0.5 * (a.x + b.x), 0.5 * (a.y + b.y));
    let (cx, cy) = (mx + side * offset * nx, my + side * offset * ny);
    let start = (a.y - cy).atan2(a.x - cx);
    let end = (b.y - cy).atan2(b.x - cx);
    let mut sweep = end - start;
    // Left turn: counter-clockwise sweep in (0, pi]; right turn: clockwise.
    if side > 0.0 {
        while sweep <= 0.0 {
            sweep += std::f64::consts::TAU;
        }
    } else {
        while sweep >= 0.0 {
            sweep -= std::f64::consts::TAU;
        }
    }
    (cx, cy, start, sweep)
}

fn signed_area(polygon: &[(f64, f64)]) -> f64 {
    let n = polygon.len();
    0.5 * (0..n)
        .map(|i| {
            let (x0, y0) = polygon[i];
            let (x1, y1) = polygon[(i + 1) % n];
            x0 * y1 - x1 * y0
        })
        .sum::<f64>()
}

/// Area, centroid and centroidal second moments of a simple polygon (Green's theorem).
pub fn polygon_properties(polygon: &[(f64, f64)]) -> SectionProperties {
    let n = polygon.len();
    let (mut a, mut sx, mut sy, mut ixx, mut iyy) = (0.0, 0.0, 0.0, 0.0, 0.0);
    // Shift to the first vertex for accuracy.
    let (ox, oy) = polygon[0];
    for i in 0..n {
        let (x0, y0) = (polygon[i].0 - ox, polygon[i].1 - oy);
        let (x1, y1) = (polygon[(i + 1) % n].0 - ox, polygon[(i + 1) % n].1 - oy);
        let cross = x0 * y1 - x1 * y0;
        a += cross;
        sx += (x0 + x1) * cross;
        sy += (y0 + y1) * cross;
        ixx += (y0 * y0 + y0 * y1 + y1 * y1) * cross;
        iyy += (x0 * x0 + x0 * x1 + x1 * x1) * cross;
    }
    let area = a / 2.0;
    let cx = sx / (6.0 * area);
    let cy = sy / (6.0 * area);
    SectionProperties {
        area,
        centroid_x: cx + ox,
        centroid_y: cy + oy,
        second_moment_x: ixx / 12.0 - area * cy * cy,
        second_moment_y: iyy / 12.0 - area * cx * cx,
    }
}

fn orientation(p: (f64, f64), q: (f64, f64), r: (f64, f64)) -> f64 {
    (q.0 - p.0) * (r.1 - p.1) - (q.1 - p.1) * (r.0 - p.0)
}

/// Whether `p` lies on the segment r-s.
fn on_segment(p: (f64, f64), r: (f64, f64), s: (f64, f64)) -> bool {
    orientation(r, s, p) == 0.0
        && p.0 >= r.0.min(s.0)
        && p.0 <= r.0.max(s.0)
        && p.1 >= r.1.min(s.1)
        && p.1 <= r.1.max(s.1)
}

/// Whether two segments that share no end point cross or touch.
fn segments_cross(p: (f64, f64), q: (f64, f64), r: (f64, f64), s: (f64, f64)) -> bool {
    let d1 = orientation(r, s, p);
    let d2 = orientation(r, s, q);
    let d3 = orientation(p, q, r);
    let d4 = orientation(p, q, s);
    let proper = d1 * d2 < 0.0 && d3 * d4 < 0.0;
    proper
        || on_segment(p, r, s)
        || on_segment(q, r, s)
        || on_segment(r, p, q)
        || on_segment(s, p, q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The division towards attractors: every vertex kept, every piece within the length
    /// and angle limits, every point on the outline (arcs on their circles), and a point at
    /// the foot of each attractor near an edge, unless another division point is close.
    #[test]
    fn division_points_come_to_the_feet_of_nearby_attractors() {
        // A 100 x 40 rectangle with a 10 mm rounded corner at (100, 40).
        let o = Outline::from_corners(&[
            (0.0, 0.0, 0.0),
            (0.1, 0.0, 0.0),
            (0.1, 0.04, 0.01),
            (0.0, 0.04, 0.0),
        ])
        .unwrap();
        let h = 0.007;
        let attractors: Vec<(f64, f64)> = (1..14)
            .map(|k| (0.0071 * f64::from(k), 0.003))
            .chain([(0.097, 0.037), (0.05, 0.02)])
            .collect();
        let (points, circles) = o.discretise_towards(h, 30f64.to_radians(), &attractors, 1.2 * h);
        assert_eq!(points.len(), circles.len());
        for vertex in &o.vertices {
            assert!(points.contains(&(vertex.x, vertex.y)), "{vertex:?}");
        }
        let n = points.len();
        for i in 0..n {
            let (a, b) = (points[i], points[(i + 1) % n]);
            assert!((b.0 - a.0).hypot(b.1 - a.1) <= h * (1.0 + 1e-12));
            if let Some(c) = circles[i] {
                for p in [a, b] {
                    let r = (p.0 - c.centre.0).hypot(p.1 - c.centre.1);
                    assert!((r - c.radius).abs() < 1e-12);
                }
                let turn = ((a.1 - c.centre.1).atan2(a.0 - c.centre.0)
                    - (b.1 - c.centre.1).atan2(b.0 - c.centre.0))
                .abs();
                assert!(turn <= 30f64.to_radians() + 1e-12);
            } else {
                // Straight pieces start on the rectangle's sides.
                let on_side = |v: f64, side: f64| (v - side).abs() < 1e-15;
                assert!(
                    on_side(a.0, 0.0)
                        || on_side(a.1, 0.0)
                        || on_side(a.0, 0.1)
                        || on_side(a.1, 0.04),
                    "{a:?}"
                );
            }
        }
        // Feet on the bottom edge (y = 0): x = 7.1 k mm, those at least 3.5 mm from the
        // corners; the point at (50, 20) mm is out of reach of every edge.
        for k in 1..14 {
            let x = 0.0071 * f64::from(k);
            if x >= 0.5 * h && x <= 0.1 - 0.5 * h {
                assert!(
                    points.iter().any(|p| p.1 == 0.0 && (p.0 - x).abs() < 1e-15),
                    "{x}"
                );
            }
        }
        assert!(
            !points
                .iter()
                .any(|p| (p.0 - 0.05).abs() < 1e-12 && p.1 > 0.0 && p.1 < 0.04)
        );
        // The radial foot on the rounded corner (centre (90, 30) mm, radius 10 mm).
        let angle = (0.037f64 - 0.03).atan2(0.097 - 0.09);
        let foot = (0.09 + 0.01 * angle.cos(), 0.03 + 0.01 * angle.sin());
        assert!(
            points
                .iter()
                .any(|p| (p.0 - foot.0).hypot(p.1 - foot.1) < 1e-12)
        );
    }

    #[test]
    fn rectangle_properties_are_exact() {
        let o = Outline::parse("0 0\n0.2 0\n0.2 0.1\n0 0.1\n").unwrap();
        let p = o.properties();
        assert!((p.area - 0.02).abs() < 1e-15);
        assert!((p.centroid_x - 0.1).abs() < 1e-15 && (p.centroid_y - 0.05).abs() < 1e-15);
        assert!((p.second_moment_x - 0.2 * 0.1f64.powi(3) / 12.0).abs() < 1e-17);
        assert!((p.second_moment_y - 0.1 * 0.2f64.powi(3) / 12.0).abs() < 1e-17);
    }

    #[test]
    fn a_disc_from_two_arcs_converges_to_pi_r_squared() {
        let r = 0.05;
        let o = Outline::new(vec![Vertex::arc(r, 0.0, r), Vertex::arc(-r, 0.0, r)]);
        assert!(matches!(o, Err(OutlineError::TooFewVertices(2))));
        let o = Outline::new(vec![
            Vertex::arc(r, 0.0, r),
            Vertex::arc(0.0, r, r),
            Vertex::arc(-r, 0.0, r),
            Vertex::arc(0.0, -r, r),
        ])
        .unwrap();
        let p = o.properties();
        assert!((p.area / (PI * r * r) - 1.0).abs() < 1e-6, "{}", p.area);
        assert!((p.second_moment_x / (PI * r.powi(4) / 4.0) - 1.0).abs() < 1e-6);
        assert!(p.centroid_x.abs() < 1e-12 && p.centroid_y.abs() < 1e-12);
    }

    #[test]
    fn a_right_turning_arc_makes_a_notch() {
        // Square 0.1 with a semicircular notch of radius 0.02 cut into its top edge.
        let o = Outline::parse(
            "0 0\n0.1 0\n0.1 0.1\n0.07 0.1 -0.02  # clockwise arc: a notch\n0.03 0.1\n0 0.1\n",
        )
        .unwrap();
        let notch = PI * 0.02 * 0.02 / 2.0;
        assert!((o.properties().area - (0.01 - notch)).abs() < 1e-9);
        let bump = Outline::parse("0 0\n0.1 0\n0.1 0.1\n0.07 0.1 0.02\n0.03 0.1\n0 0.1\n").unwrap();
        assert!((bump.properties().area - (0.01 + notch)).abs() < 1e-9);
    }

    #[test]
    fn clockwise_input_is_reversed_without_changing_the_shape() {
        let ccw = Outline::parse("0 0\n0.1 0\n0.1 0.1\n0.07 0.1 -0.02\n0.03 0.1\n0 0.1\n").unwrap();
        let cw = Outline::parse("0 0.1\n0.03 0.1 0.02\n0.07 0.1\n0.1 0.1\n0.1 0\n0 0\n").unwrap();
        let (a, b) = (ccw.properties(), cw.properties());
        assert!((a.area - b.area).abs() < 1e-12);
        assert!((a.second_moment_x - b.second_moment_x).abs() < 1e-14);
    }

    #[test]
    fn bad_outlines_are_reported() {
        assert!(matches!(
            Outline::parse("0 0\n1 0\n0 1 2 3\n"),
            Err(OutlineError::Syntax { line: 3, .. })
        ));
        assert!(matches!(
            Outline::parse("0 0\n1 x\n0 1\n"),
            Err(OutlineError::Syntax { line: 2, .. })
        ));
        assert!(matches!(
            Outline::parse("0 0\n2 1\n2 0\n0 1.5\n"),
            Err(OutlineError::SelfIntersection(..))
        ));
        assert!(matches!(
            Outline::parse("0 0\n1 0\n1 1\n0 1\n1 0.5\n"),
            Err(OutlineError::SelfIntersection(..))
        ));
        assert!(matches!(
            Outline::parse("0 0\n1 0 0.2\n1 1\n"),
            Err(OutlineError::ArcTooSmall { .. })
        ));
        assert!(matches!(
            Outline::parse("0 0\n1 0\n2 0\n"),
            Err(OutlineError::ZeroArea)
        ));
        assert!(matches!(
            Outline::parse("0 0\n0 0\n1 1\n"),
            Err(OutlineError::RepeatedVertex(1))
        ));
    }

    #[test]
    fn filleted_square_has_the_closed_form_area_and_moment() {
        // Square of side a with all corners rounded by r: area a^2 - (4 - pi) r^2.
        let (a, r) = (0.1, 0.02);
        let o =
            Outline::from_corners(&[(0.0, 0.0, r), (a, 0.0, r), (a, a, r), (0.0, a, r)]).unwrap();
        let p = o.properties();
        let exact = a * a - (4.0 - PI) * r * r;
        assert!((p.area / exact - 1.0).abs() < 1e-6, "{} vs {exact}", p.area);
        // The same corners listed clockwise give the same shape.
        let cw =
            Outline::from_corners(&[(0.0, a, r), (a, a, r), (a, 0.0, r), (0.0, 0.0, r)]).unwrap();
        assert!((cw.properties().area - p.area).abs() < 1e-12);
        // An inner (concave) corner of an L shape gets a concave fillet: area grows by
        // (1 - pi/4) r^2.
        let l = |f: f64| {
            Outline::from_corners(&[
                (0.0, 0.0, 0.0),
                (0.1, 0.0, 0.0),
                (0.1, 0.03, 0.0),
                (0.03, 0.03, f),
                (0.03, 0.1, 0.0),
                (0.0, 0.1, 0.0),
            ])
            .unwrap()
            .properties()
            .area
        };
        assert!((l(0.01) - l(0.0) - (1.0 - PI / 4.0) * 1e-4).abs() < 1e-8);
        assert!(
            Outline::from_corners(&[(0.0, 0.0, 0.06), (a, 0.0, 0.06), (a, a, 0.0), (0.0, a, 0.0)])
                .is_err()
        );
    }

    #[test]
    fn text_round_trip() {
        let o = Outline::parse("0 0\n0.1 0\n0.1 0.1\n0.07 0.1 0.02\n0.03 0.1\n0 0.1\n").unwrap();
        assert_eq!(Outline::parse(&o.to_text()).unwrap(), o);
    }
}

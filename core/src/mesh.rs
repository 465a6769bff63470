//! Quadratic triangle meshes of cross-sections (thesis 3.5.2.2: quadratic elements, maximum
//! size h = 7 mm by default). A constrained Delaunay triangulation of the outline is refined
//! (Ruppert/Chew refinement of the `spade` crate) until no triangle is larger than an
//! equilateral one of side h and no angle is below the limit; collapses of interior edges,
//! flips and smoothing (`improve`) then remove small triangles the refinement leaves near
//! the boundary, within the same limits and with the boundary untouched (the reference
//! wheel at 7 mm: 1641 elements instead of 1831). Mid-side nodes are added and those on
//! curved boundaries, like every boundary vertex of an arc, are moved onto the arc, so the
//! 6-node elements follow the true boundary.
//!
//! Node order of an element: corners 0, 1, 2 counter-clockwise, then the mid-side nodes of
//! edges 0-1, 1-2 and 2-0.

use crate::geometry::{Circle, Outline};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::HashMap;

mod improve;

/// How to mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshOptions {
    /// Largest element edge [m] (thesis: 0.007).
    pub max_element_size: f64,
    /// Smallest angle the refinement aims for [degrees]; at most 30.
    pub min_angle_deg: f64,
    /// Remove small triangles the refinement leaves near the boundary (`improve`). The
    /// pass does not keep the mirror symmetry a symmetric outline's mesh nearly has.
    pub improve: bool,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            max_element_size: 0.007,
            min_angle_deg: 25.0,
            improve: true,
        }
    }
}

/// Why a mesh could not be made or is unfit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("mesh option {field} = {value}: {message}")]
    Option {
        field: &'static str,
        value: f64,
        message: &'static str,
    },
    #[error("the triangulation failed: {0}")]
    Triangulation(String),
    #[error("the refinement did not finish within {0} added vertices; increase the element size")]
    Incomplete(usize),
    #[error("element {element} is inverted or degenerate (Jacobian ratio {ratio:.3})")]
    BadElement { element: usize, ratio: f64 },
}

/// A mesh of 6-node triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub nodes: Vec<[f64; 2]>,
    pub elements: Vec<[usize; 6]>,
}

/// Quality figures of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    pub elements: usize,
    pub nodes: usize,
    /// Smallest corner angle of the straight-sided triangles [degrees].
    pub min_angle_deg: f64,
    /// Longest corner-to-corner edge [m].
    pub max_edge: f64,
    /// Smallest ratio of the Jacobian determinant (at corners and Gauss points) to that of
    /// the straight-sided triangle: 1 for straight elements, > 0 for valid curved ones.
    pub min_jacobian_ratio: f64,
}

/// Shape functions of the 6-node triangle at (xi, eta) and their derivatives.
pub fn shape_functions(xi: f64, eta: f64) -> ([f64; 6], [[f64; 6]; 2]) {
    let zeta = 1.0 - xi - eta;
    let n = [
        zeta * (2.0 * zeta - 1.0),
        xi * (2.0 * xi - 1.0),
        eta * (2.0 * eta - 1.0),
        4.0 * zeta * xi,
        4.0 * xi * eta,
        4.0 * eta * zeta,
    ];
    let d_xi = [
        1.0 - 4.0 * zeta,
        4.0 * xi - 1.0,
        0.0,
        4.0 * (zeta - xi),
        4.0 * eta,
        -4.0 * eta,
    ];
    let d_eta = [
        1.0 - 4.0 * zeta,
        0.0,
        4.0 * eta - 1.0,
        -4.0 * xi,
        4.0 * xi,
        4.0 * (zeta - eta),
    ];
    (n, [d_xi, d_eta])
}

/// Six-point Gauss rule on the reference triangle (degree 4; Dunavant 1985):
/// (xi, eta, weight), weights summing to 1/2.
pub const TRIANGLE_GAUSS_6: [(f64, f64, f64); 6] = [
    (
        0.445_948_490_915_965,
        0.445_948_490_915_965,
        0.111_690_794_839_005,
    ),
    (
        0.108_103_018_168_070,
        0.445_948_490_915_965,
        0.111_690_794_839_005,
    ),
    (
        0.445_948_490_915_965,
        0.108_103_018_168_070,
        0.111_690_794_839_005,
    ),
    (
        0.091_576_213_509_771,
        0.091_576_213_509_771,
        0.054_975_871_827_661,
    ),
    (
        0.816_847_572_980_459,
        0.091_576_213_509_771,
        0.054_975_871_827_661,
    ),
    (
        0.091_576_213_509_771,
        0.816_847_572_980_459,
        0.054_975_871_827_661,
    ),
];

/// The isoparametric map of one element at one reference point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MappedPoint {
    /// Shape function values.
    pub shape: [f64; 6],
    /// Shape function derivatives with respect to the first and second node coordinate.
    pub d_first: [f64; 6],
    pub d_second: [f64; 6],
    /// The mapped point (node coordinates interpolated).
    pub point: [f64; 2],
    /// Jacobian determinant of the map.
    pub jacobian: f64,
}

impl Mesh {
    /// The global dofs of element `e` with `components` dofs per node (dof
    /// `components * node + d`), node after node.
    pub fn element_dofs(&self, e: usize, components: usize) -> Vec<usize> {
        self.elements[e]
            .iter()
            .flat_map(|&node| (0..components).map(move |d| components * node + d))
            .collect()
    }

    /// The isoparametric map of element `e` at (xi, eta).
    pub fn map_point(&self, e: usize, xi: f64, eta: f64) -> MappedPoint {
        let (shape, d) = shape_functions(xi, eta);
        let el = &self.elements[e];
        let (mut x_xi, mut y_xi, mut x_eta, mut y_eta) = (0.0, 0.0, 0.0, 0.0);
        let mut point = [0.0; 2];
        for k in 0..6 {
            let [x, y] = self.nodes[el[k]];
            x_xi += d[0][k] * x;
            y_xi += d[0][k] * y;
            x_eta += d[1][k] * x;
            y_eta += d[1][k] * y;
            point[0] += shape[k] * x;
            point[1] += shape[k] * y;
        }
        let jacobian = x_xi * y_eta - y_xi * x_eta;
        let mut d_first = [0.0; 6];
        let mut d_second = [0.0; 6];
        for k in 0..6 {
            d_first[k] = (y_eta * d[0][k] - y_xi * d[1][k]) / jacobian;
            d_second[k] = (-x_eta * d[0][k] + x_xi * d[1][k]) / jacobian;
        }
        MappedPoint {
            shape,
            d_first,
            d_second,
            point,
            jacobian,
        }
    }

    /// Jacobian determinant of element `e` at (xi, eta).
    pub fn jacobian(&self, e: usize, xi: f64, eta: f64) -> f64 {
        self.map_point(e, xi, eta).jacobian
    }

    /// Area of the meshed region (isoparametric integration).
    pub fn area(&self) -> f64 {
        (0..self.elements.len())
            .map(|e| {
                TRIANGLE_GAUSS_6
                    .iter()
                    .map(|&(xi, eta, w)| w * self.jacobian(e, xi, eta))
                    .sum::<f64>()
            })
            .sum()
    }

    pub fn quality(&self) -> MeshQuality {
        let mut min_angle = f64::INFINITY;
        let mut max_edge: f64 = 0.0;
        let mut min_ratio = f64::INFINITY;
        for (e, el) in self.elements.iter().enumerate() {
            let p: Vec<[f64; 2]> = (0..3).map(|k| self.nodes[el[k]]).collect();
            for k in 0..3 {
                let (a, b, c) = (p[k], p[(k + 1) % 3], p[(k + 2) % 3]);
                let (u, v) = ([b[0] - a[0], b[1] - a[1]], [c[0] - a[0], c[1] - a[1]]);
                let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
                min_angle = min_angle.min(cos.clamp(-1.0, 1.0).acos().to_degrees());
                max_edge = max_edge.max(u[0].hypot(u[1]));
            }
            min_ratio = min_ratio.min(self.jacobian_ratio(e));
        }
        MeshQuality {
            elements: self.elements.len(),
            nodes: self.nodes.len(),
            min_angle_deg: min_angle,
            max_edge,
            min_jacobian_ratio: min_ratio,
        }
    }

    /// Smallest ratio, at the corners and Gauss points of element `e`, of the Jacobian
    /// determinant to that of the straight-sided triangle (NaN or negative when inverted).
    pub fn jacobian_ratio(&self, e: usize) -> f64 {
        let el = &self.elements[e];
        let [a, b, c] = [el[0], el[1], el[2]].map(|i| self.nodes[i]);
        let straight = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
        if straight <= 0.0 {
            return f64::NAN;
        }
        [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]
            .into_iter()
            .chain(TRIANGLE_GAUSS_6.iter().map(|&(x, y, _)| (x, y)))
            .map(|(xi, eta)| self.jacobian(e, xi, eta) / straight)
            .fold(f64::INFINITY, f64::min)
    }

    /// The quadratic boundary edges `[corner, mid-side, corner]`, each once, oriented as in
    /// their element (counter-clockwise around the region).
    pub fn boundary_edges(&self) -> Vec<[usize; 3]> {
        let mut count: std::collections::HashMap<(usize, usize), usize> =
            std::collections::HashMap::new();
        let edges = |el: &[usize; 6]| {
            [
                [el[0], el[3], el[1]],
                [el[1], el[4], el[2]],
                [el[2], el[5], el[0]],
            ]
        };
        for el in &self.elements {
            for [a, _, b] in edges(el) {
                *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let mut boundary = Vec::new();
        for el in &self.elements {
            for edge in edges(el) {
                let [a, _, b] = edge;
                if count[&(a.min(b), a.max(b))] == 1 {
                    boundary.push(edge);
                }
            }
        }
        boundary
    }

    /// Fails on the first element whose Jacobian ratio is below `min_ratio`.
    pub fn check(&self, min_ratio: f64) -> Result<(), MeshError> {
        for e in 0..self.elements.len() {
            let ratio = self.jacobian_ratio(e);
            if ratio.is_nan() || ratio < min_ratio {
                return Err(MeshError::BadElement { element: e, ratio });
            }
        }
        Ok(())
    }
}

/// The offset from the point of piece `i` (from `points[i]` to the next point) nearest
/// to `p`, to `p`.
fn offset_from_piece(p: (f64, f64), points: &[(f64, f64)], i: usize) -> (f64, f64) {
    let (a, b) = (points[i], points[(i + 1) % points.len()]);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let t = (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
    (p.0 - a.0 - t * dx, p.1 - a.1 - t * dy)
}

/// The nearest boundary piece to `p`: its index and distance.
fn nearest_piece(p: (f64, f64), points: &[(f64, f64)]) -> (usize, f64) {
    let mut best = (0, f64::INFINITY);
    // Pieces clearly farther than the best so far (squared length above its square by far
    // more than rounding) are passed over without the (slow) exact hypot.
    let mut clearly_farther = f64::INFINITY;
    for i in 0..points.len() {
        let (x, y) = offset_from_piece(p, points, i);
        if x * x + y * y > clearly_farther {
            continue;
        }
        let d = x.hypot(y);
        if d < best.1 {
            best = (i, d);
            clearly_farther = (d * (1.0 + 1e-9)).powi(2);
        }
    }
    best
}

/// Whether `p` lies at least `distance` from every boundary piece (squared lengths, no
/// square roots: the lattice seeds ask this for every lattice point).
fn clear_of_boundary(p: (f64, f64), points: &[(f64, f64)], distance: f64) -> bool {
    let limit = distance * distance;
    (0..points.len()).all(|i| {
        let (x, y) = offset_from_piece(p, points, i);
        x * x + y * y >= limit
    })
}

/// Meshes the region inside `outline`.
pub fn mesh_outline(outline: &Outline, options: &MeshOptions) -> Result<Mesh, MeshError> {
    let h = options.max_element_size;
    if !(h.is_finite() && h > 0.0) {
        return Err(MeshError::Option {
            field: "max_element_size",
            value: h,
            message: "must be a finite length > 0",
        });
    }
    if !(options.min_angle_deg.is_finite() && (0.0..=30.0).contains(&options.min_angle_deg)) {
        return Err(MeshError::Option {
            field: "min_angle_deg",
            value: options.min_angle_deg,
            message: "must lie between 0 and 30 degrees",
        });
    }
    // Quadratic elements with mid-side nodes on the arc follow a 30-degree piece of arc
    // closely (geometric error below 1e-4 of the radius); finer pieces would only force
    // tiny elements into small fillets.
    let (points, circles) = outline.discretise(h, 30f64.to_radians(), true);
    let props = outline.properties();
    let budget =
        ((props.area / (0.25 * 3f64.sqrt() * h * h)) * 8.0) as usize + 10 * points.len() + 1000;
    if budget > 5_000_000 {
        return Err(MeshError::Option {
            field: "max_element_size",
            value: h,
            message: "gives more than a few million elements for this outline",
        });
    }
    // Interior seeds on an equilateral lattice of spacing 0.99 h, kept half a spacing away
    // from the boundary: the interior becomes near-equilateral elements of about the
    // requested size, and the refinement only works near the boundary.
    let seeds = lattice_seeds(&points, 0.99 * h);
    let area_limit = 0.25 * 3f64.sqrt() * h * h;
    let triangles = triangulate(
        &points,
        &seeds,
        area_limit,
        h,
        options.min_angle_deg,
        budget,
    )?;
    let triangles = if options.improve {
        improve::improve(
            &triangles,
            improve::Limits {
                max_edge: 1.0001 * h,
                max_area: 1.0001 * area_limit,
                min_angle_deg: options.min_angle_deg,
            },
        )
    } else {
        triangles
    };
    Ok(build(&triangles, &points, &circles, h))
}

/// Points of an equilateral lattice of spacing `spacing` inside the polygon `points`, at
/// least half a spacing from its edges.
fn lattice_seeds(points: &[(f64, f64)], spacing: f64) -> Vec<(f64, f64)> {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let row = 0.5 * 3f64.sqrt() * spacing;
    let rows = ((y1 - y0) / row).ceil() as usize + 1;
    let columns = ((x1 - x0) / spacing).ceil() as usize + 2;
    let mut seeds = Vec::new();
    for k in 0..rows {
        let y = y0 + row * k as f64;
        let offset = if k % 2 == 1 { 0.5 * spacing } else { 0.0 };
        for j in 0..columns {
            let x = x0 + offset + spacing * j as f64;
            if inside_polygon((x, y), points) && clear_of_boundary((x, y), points, 0.5 * spacing) {
                seeds.push((x, y));
            }
        }
    }
    seeds
}

/// Even-odd point-in-polygon test.
fn inside_polygon(p: (f64, f64), points: &[(f64, f64)]) -> bool {
    let n = points.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (points[i], points[(i + 1) % n]);
        if (a.1 > p.1) != (b.1 > p.1) {
            let x = a.0 + (p.1 - a.1) * (b.0 - a.0) / (b.1 - a.1);
            if x > p.0 {
                inside = !inside;
            }
        }
    }
    inside
}

/// Constrained Delaunay triangulation of the polygon with the seeds, refined for the
/// angle and area limits; interior edges longer than `max_edge` get their midpoints
/// inserted until none is left.
fn triangulate(
    points: &[(f64, f64)],
    seeds: &[(f64, f64)],
    area_limit: f64,
    max_edge: f64,
    min_angle_deg: f64,
    budget: usize,
) -> Result<Vec<[[f64; 2]; 3]>, MeshError> {
    let outcome = std::panic::catch_unwind(|| {
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        cdt.add_constraint_edges(points.iter().map(|&(x, y)| Point2::new(x, y)), true)
            .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
        for &(x, y) in seeds {
            cdt.insert(Point2::new(x, y))
                .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
        }
        for _round in 0..64 {
            let result = cdt.refine(
                RefinementParameters::<f64>::new()
                    .with_max_allowed_area(area_limit)
                    .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
                    .exclude_outer_faces(true)
                    .with_max_additional_vertices(budget),
            );
            if !result.refinement_complete {
                return Err(MeshError::Incomplete(budget));
            }
            let excluded: std::collections::HashSet<_> =
                result.excluded_faces.into_iter().collect();
            let triangles: Vec<[[f64; 2]; 3]> = cdt
                .inner_faces()
                .filter(|f| !excluded.contains(&f.fix()))
                .map(|f| {
                    f.vertices().map(|v| {
                        let p = v.position();
                        [p.x, p.y]
                    })
                })
                .collect();
            let mut midpoints: Vec<(u64, u64)> = triangles
                .iter()
                .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
                .filter(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) > 1.0001 * max_edge)
                .map(|(a, b)| {
                    (
                        (0.5 * (a[0] + b[0])).to_bits(),
                        (0.5 * (a[1] + b[1])).to_bits(),
                    )
                })
                .collect();
            if midpoints.is_empty() {
                return Ok(triangles);
            }
            midpoints.sort_unstable();
            midpoints.dedup();
            for (x, y) in midpoints {
                cdt.insert(Point2::new(f64::from_bits(x), f64::from_bits(y)))
                    .map_err(|e| MeshError::Triangulation(format!("{e:?}")))?;
            }
        }
        Err(MeshError::Triangulation(format!(
            "could not bring every edge below {max_edge} m"
        )))
    });
    outcome.unwrap_or_else(|_| {
        Err(MeshError::Triangulation(
            "the triangulation library failed on this outline (nearly touching edges?)".into(),
        ))
    })
}

/// The distinct corners of a triangle soup, numbered in order of appearance.
struct CornerNumbering {
    points: Vec<[f64; 2]>,
    /// Each triangle's corners, counter-clockwise.
    triangles: Vec<[usize; 3]>,
    /// Triangles sharing each edge `(low, high)`: 1 on the boundary, 2 inside.
    edge_count: HashMap<(usize, usize), usize>,
}

impl CornerNumbering {
    fn key(p: [f64; 2]) -> (u64, u64) {
        (p[0].to_bits(), p[1].to_bits())
    }

    fn of(soup: &[[[f64; 2]; 3]]) -> Self {
        let mut index: HashMap<(u64, u64), usize> = HashMap::new();
        let mut points: Vec<[f64; 2]> = Vec::new();
        let mut triangles = Vec::with_capacity(soup.len());
        let mut edge_count: HashMap<(usize, usize), usize> = HashMap::new();
        for t in soup {
            let mut ids = [0usize; 3];
            for k in 0..3 {
                ids[k] = *index.entry(Self::key(t[k])).or_insert_with(|| {
                    points.push(t[k]);
                    points.len() - 1
                });
            }
            let [a, b, c] = ids.map(|i| points[i]);
            if (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) < 0.0 {
                ids.swap(1, 2);
            }
            for k in 0..3 {
                let (a, b) = (ids[k], ids[(k + 1) % 3]);
                *edge_count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
            triangles.push(ids);
        }
        Self {
            points,
            triangles,
            edge_count,
        }
    }
}

/// Numbers the nodes, orients the elements, adds mid-side nodes and moves boundary nodes
/// of arcs onto their circles.
fn build(
    triangles: &[[[f64; 2]; 3]],
    points: &[(f64, f64)],
    circles: &[Option<Circle>],
    h: f64,
) -> Mesh {
    let corners = CornerNumbering::of(triangles);
    let mut nodes = corners.points;
    let corner_elements = corners.triangles;
    let edge_count = corners.edge_count;
    let tolerance = 1e-6 * h;
    let circle_at = |p: [f64; 2]| {
        let (piece, distance) = nearest_piece((p[0], p[1]), points);
        if distance <= tolerance.max(0.05 * h) {
            circles[piece]
        } else {
            None
        }
    };
    // Corner nodes on arcs (input points and refinement points on split chords).
    let mut on_boundary = vec![false; nodes.len()];
    for (&(a, b), &count) in &edge_count {
        if count == 1 {
            on_boundary[a] = true;
            on_boundary[b] = true;
        }
    }
    for (i, node) in nodes.iter_mut().enumerate() {
        if on_boundary[i]
            && let Some(circle) = circle_at(*node)
        {
            let p = circle.project((node[0], node[1]));
            *node = [p.0, p.1];
        }
    }
    let mut midside: HashMap<(usize, usize), usize> = HashMap::new();
    let mut elements = Vec::with_capacity(corner_elements.len());
    for ids in corner_elements {
        let mut element = [ids[0], ids[1], ids[2], 0, 0, 0];
        for k in 0..3 {
            let (a, b) = (ids[k], ids[(k + 1) % 3]);
            let edge = (a.min(b), a.max(b));
            let id = *midside.entry(edge).or_insert_with(|| {
                let (pa, pb) = (nodes[a], nodes[b]);
                let mut m = [0.5 * (pa[0] + pb[0]), 0.5 * (pa[1] + pb[1])];
                if edge_count[&edge] == 1
                    && let Some(circle) = circle_at(m)
                {
                    let p = circle.project((m[0], m[1]));
                    m = [p.0, p.1];
                }
                nodes.push(m);
                nodes.len() - 1
            });
            element[3 + k] = id;
        }
        elements.push(element);
    }
    Mesh { nodes, elements }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vertex;
    use std::collections::HashSet;
    use std::f64::consts::PI;

    fn disc(r: f64) -> Outline {
        Outline::new(vec![
            Vertex::arc(r, 0.0, r),
            Vertex::arc(0.0, r, r),
            Vertex::arc(-r, 0.0, r),
            Vertex::arc(0.0, -r, r),
        ])
        .unwrap()
    }

    #[test]
    fn rectangle_area_is_exact_and_quality_holds() {
        let o = Outline::parse("0 0\n0.1 0\n0.1 0.04\n0 0.04\n").unwrap();
        let mesh = mesh_outline(&o, &MeshOptions::default()).unwrap();
        assert!((mesh.area() - 0.004).abs() < 1e-15);
        let q = mesh.quality();
        assert!(q.min_angle_deg >= 24.9, "{q:?}");
        assert!(q.max_edge <= 0.007 * 1.0001, "{q:?}");
        assert!((q.min_jacobian_ratio - 1.0).abs() < 1e-9);
        mesh.check(0.5).unwrap();
    }

    #[test]
    fn curved_boundaries_are_followed_by_the_quadratic_elements() {
        // With nodes on the circle, straight-sided triangles err by O(h^2) in area,
        // quadratic ones (mid-side nodes on the circle) by O(h^4).
        let r = 0.05;
        let exact = PI * r * r;
        let mut errors = Vec::new();
        for h in [0.02, 0.01, 0.005] {
            let mesh = mesh_outline(
                &disc(r),
                &MeshOptions {
                    max_element_size: h,
                    min_angle_deg: 25.0,
                    ..MeshOptions::default()
                },
            )
            .unwrap();
            mesh.check(0.5).unwrap();
            let straight: f64 = mesh
                .elements
                .iter()
                .map(|el| {
                    let [a, b, c] = [el[0], el[1], el[2]].map(|i| mesh.nodes[i]);
                    0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
                })
                .sum();
            let quadratic = (mesh.area() / exact - 1.0).abs();
            let q = mesh.quality();
            eprintln!(
                "| {} | {} | {:.1e} | {:.1e} | {:.1} | {:.3} |",
                h * 1e3,
                q.elements,
                (straight / exact - 1.0).abs(),
                quadratic,
                q.min_angle_deg,
                q.min_jacobian_ratio
            );
            assert!(quadratic < 1e-2 * (straight / exact - 1.0).abs(), "h {h}");
            errors.push(quadratic);
        }
        // Fourth order: halving h divides the error by about 16.
        assert!(
            errors[0] / errors[1] > 10.0 && errors[1] / errors[2] > 10.0,
            "{errors:?}"
        );
        assert!(errors[2] < 2e-7, "{errors:?}");
    }

    #[test]
    fn rail_profile_meshes_at_10_mm() {
        let outline = crate::track::rail_profile::RailProfile::uic54()
            .outline()
            .unwrap();
        let mesh = mesh_outline(
            &outline,
            &MeshOptions {
                max_element_size: 0.01,
                min_angle_deg: 25.0,
                // As the track model meshes it.
                improve: false,
            },
        )
        .unwrap();
        mesh.check(0.5).unwrap();
        let area = outline.properties().area;
        assert!(
            (mesh.area() / area - 1.0).abs() < 1e-5,
            "{} vs {area}",
            mesh.area()
        );
        let q = mesh.quality();
        eprintln!("UIC54 at 10 mm: {q:?}");
        assert!(q.max_edge <= 0.01 * 1.0001);
    }

    /// The improvement pass on the refined triangulations of the reference wheel (thin web,
    /// small and large arcs) and of the UIC54 rail: markedly fewer triangles over the same
    /// region (every edge shared by one or two triangles, the boundary edges exactly the
    /// refined ones, the area unchanged) within every limit.
    #[test]
    fn the_improvement_removes_triangles_within_the_limits() {
        let wheel = crate::wheel::WheelTemplate::default()
            .build(&crate::wheel::WheelGenes::REFERENCE)
            .unwrap()
            .outline;
        let rail = crate::track::rail_profile::RailProfile::uic54()
            .outline()
            .unwrap();
        for (name, outline, h) in [("wheel", &wheel, 0.007), ("rail", &rail, 0.01)] {
            let (points, circles) = outline.discretise(h, 30f64.to_radians(), true);
            let area_limit = 0.25 * 3f64.sqrt() * h * h;
            let seeds = lattice_seeds(&points, 0.99 * h);
            let refined = triangulate(&points, &seeds, area_limit, h, 25.0, 1_000_000).unwrap();
            let limits = improve::Limits {
                max_edge: 1.0001 * h,
                max_area: 1.0001 * area_limit,
                min_angle_deg: 25.0,
            };
            let improved = improve::improve(&refined, limits);
            let (before, after) = (
                build(&refined, &points, &circles, h),
                build(&improved, &points, &circles, h),
            );
            let (q_before, q_after) = (before.quality(), after.quality());
            eprintln!("{name}: {q_before:?} -> {q_after:?}");
            assert!(
                q_after.elements as f64 <= 0.93 * q_before.elements as f64,
                "{name}"
            );
            assert!(q_after.max_edge <= limits.max_edge, "{name}");
            assert!(
                q_after.min_angle_deg >= q_before.min_angle_deg.min(25.0) - 1e-9,
                "{name}"
            );
            after.check(0.5).unwrap();
            let straight_area = |triangles: &[[[f64; 2]; 3]]| -> f64 {
                triangles
                    .iter()
                    .map(|t| {
                        let twice = (t[1][0] - t[0][0]) * (t[2][1] - t[0][1])
                            - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]);
                        assert!(0.5 * twice.abs() <= limits.max_area, "{name}");
                        0.5 * twice.abs()
                    })
                    .sum()
            };
            let polygon = straight_area(&refined);
            assert!(
                (straight_area(&improved) / polygon - 1.0).abs() < 1e-12,
                "{name}"
            );
            let exact = outline.properties().area;
            assert!((after.area() / exact - 1.0).abs() < 1e-5, "{name}");
            let boundary_edges = |soup: &[[[f64; 2]; 3]]| -> HashSet<[(u64, u64); 2]> {
                let corners = CornerNumbering::of(soup);
                assert!(
                    corners.edge_count.values().all(|&c| c == 1 || c == 2),
                    "{name}"
                );
                corners
                    .edge_count
                    .iter()
                    .filter(|(_, count)| **count == 1)
                    .map(|(&(a, b), _)| {
                        let (ka, kb) = (
                            CornerNumbering::key(corners.points[a]),
                            CornerNumbering::key(corners.points[b]),
                        );
                        [ka.min(kb), ka.max(kb)]
                    })
                    .collect()
            };
            assert_eq!(
                boundary_edges(&improved),
                boundary_edges(&refined),
                "{name}"
            );
        }
    }

    #[test]
    fn gauss_rule_integrates_degree_4_exactly() {
        // int over the reference triangle of xi^a eta^b = a! b! / (a + b + 2)!.
        let factorial = |n: u32| (1..=n).product::<u32>() as f64;
        for (a, b) in [(0, 0), (1, 0), (2, 1), (4, 0), (2, 2), (0, 3)] {
            let rule: f64 = TRIANGLE_GAUSS_6
                .iter()
                .map(|&(x, y, w)| w * x.powi(a) * y.powi(b))
                .sum();
            let exact = factorial(a as u32) * factorial(b as u32) / factorial((a + b + 2) as u32);
            assert!((rule - exact).abs() < 1e-12, "{a} {b}: {rule} vs {exact}");
        }
    }

    #[test]
    fn bad_options_are_errors() {
        let o = Outline::parse("0 0\n1 0\n1 1\n").unwrap();
        for (h, angle) in [(0.0, 20.0), (f64::NAN, 20.0), (0.1, 40.0), (1e-6, 20.0)] {
            assert!(
                mesh_outline(
                    &o,
                    &MeshOptions {
                        max_element_size: h,
                        min_angle_deg: angle,
                        ..MeshOptions::default()
                    }
                )
                .is_err()
            );
        }
    }

    #[test]
    fn boundary_distances_match_the_plain_search_over_every_piece() {
        // The reference wheel's outline as the mesher sees it (pieces of at most 7 mm).
        let section = crate::wheel::WheelTemplate::default()
            .build(&crate::wheel::WheelGenes::REFERENCE)
            .unwrap();
        let (points, _) = section.outline.discretise(0.007, 30f64.to_radians(), true);
        let plain = |p: (f64, f64)| {
            (0..points.len())
                .map(|i| {
                    let (x, y) = offset_from_piece(p, &points, i);
                    (i, x.hypot(y))
                })
                .fold(
                    (0, f64::INFINITY),
                    |best, d| if d.1 < best.1 { d } else { best },
                )
        };
        let mut near = 0;
        for i in 0..120 {
            for j in 0..120 {
                // A grid over the section's bounding box, off the lattice of the seeds.
                let p = (
                    -0.01 + 0.155 * f64::from(i) / 119.0,
                    0.055 + 0.44 * f64::from(j) / 119.0,
                );
                let (piece, distance) = nearest_piece(p, &points);
                assert_eq!((piece, distance), plain(p), "at {p:?}");
                for gap in [0.002, 0.0035, 0.007] {
                    assert_eq!(
                        clear_of_boundary(p, &points, gap),
                        distance >= gap,
                        "at {p:?}"
                    );
                    near += usize::from(distance < gap);
                }
            }
        }
        assert!(
            near > 500,
            "the grid should come close to the boundary ({near})"
        );
    }
}

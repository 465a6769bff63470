//! Quadratic meshes of cross-sections (thesis 3.5.2.2: quadratic elements, maximum size
//! h = 7 mm by default), of one of two kinds:
//!
//! * 6-node triangles: a constrained Delaunay triangulation of the outline is refined
//!   (Ruppert/Chew refinement of the `spade` crate) until no triangle is larger than an
//!   equilateral one of side h and no angle is below the limit; collapses of interior
//!   edges, flips and smoothing (`improve`) then remove small triangles the refinement
//!   leaves near the boundary, within the same limits and with the boundary untouched (the
//!   reference wheel at 7 mm: 1641 elements instead of 1831).
//! * 8-node quadrilaterals with 6-node triangles where the region is irregular, as the
//!   thesis's SOLID273 elements (`quad`): a square lattice of spacing h meets a boundary
//!   divided at the feet of the lattice's outer points, the Delaunay triangles are merged
//!   in pairs, the left-over ones improved and merged again. The reference wheel at 7 mm:
//!   about 2300 nodes against 3600 of the triangle mesh.
//!
//! Mid-side nodes are added and those on curved boundaries, like every boundary vertex of
//! an arc, are moved onto the arc, so the elements follow the true boundary. The elements
//! themselves (node order, shape functions, Gauss rules, isoparametric map) are those of
//! [`crate::fe::element`]; the [`Mesh`] they make is that of [`crate::fe::mesh`].

use crate::fe::element::Element;
use crate::fe::mesh::polygon_area;
pub use crate::fe::mesh::{Mesh, MeshQuality};
use crate::field::FieldError;
use crate::geometry::{Circle, Outline};
use serde::{Deserialize, Serialize};
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation,
};
use std::collections::HashMap;

mod improve;
mod quad;
pub mod region;

/// Which elements a mesh is made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementShape {
    /// 6-node triangles only.
    #[default]
    Triangle,
    /// 8-node quadrilaterals, with 6-node triangles where no quadrilateral fits.
    Quadrilateral,
}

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
    /// Triangles, or quadrilaterals where they fit.
    pub shape: ElementShape,
}

impl Default for MeshOptions {
    fn default() -> Self {
        Self {
            max_element_size: 0.007,
            min_angle_deg: 25.0,
            improve: true,
            shape: ElementShape::Triangle,
        }
    }
}

/// Elements a mesh of a section of `area` [m^2] and `perimeter` [m] in elements of at most
/// `h` [m] is expected to have, a slight overestimate (by 2-20 %): an interior term and a
/// boundary layer, `A / (c h^2) + k P / h`, fitted to the reference wheel's meshes at
/// h = 3-20 mm (quadrilaterals: c = 1.05, k = 1.64; triangles: c = 0.38, k = 1.90) and
/// rounded up.
pub fn estimated_elements(area: f64, perimeter: f64, h: f64, shape: ElementShape) -> usize {
    let (interior, boundary) = match shape {
        ElementShape::Quadrilateral => (0.95, 2.2),
        ElementShape::Triangle => (0.35, 2.5),
    };
    (area / (interior * h * h) + boundary * perimeter / h)
        .ceil()
        .min(1e15) as usize
}

/// Why a mesh could not be made or is unfit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("mesh option {0}")]
    Option(FieldError),
    #[error("the triangulation failed: {0}")]
    Triangulation(String),
    #[error("the refinement did not finish within {0} added vertices; increase the element size")]
    Incomplete(usize),
    #[error("element {element} is inverted or degenerate (Jacobian ratio {ratio:.3})")]
    BadElement { element: usize, ratio: f64 },
}

impl Mesh {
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
        return Err(MeshError::Option(FieldError::new(
            "max_element_size",
            format!("must be a finite length > 0, got {h}"),
        )));
    }
    if !(options.min_angle_deg.is_finite() && (0.0..=30.0).contains(&options.min_angle_deg)) {
        return Err(MeshError::Option(FieldError::new(
            "min_angle_deg",
            format!(
                "must lie between 0 and 30 degrees, got {}",
                options.min_angle_deg
            ),
        )));
    }
    let (points, circles) = outline.discretise(h, ARC_PIECE_ANGLE_DEG.to_radians(), true);
    let props = outline.properties();
    let budget =
        ((props.area / (0.25 * 3f64.sqrt() * h * h)) * 8.0) as usize + 10 * points.len() + 1000;
    if budget > 5_000_000 {
        return Err(MeshError::Option(FieldError::new(
            "max_element_size",
            format!("{h} gives more than a few million elements for this outline"),
        )));
    }
    if options.shape == ElementShape::Quadrilateral {
        return mesh_quadrilaterals(outline, options, &points, budget);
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

/// Largest angle of a boundary piece on an arc [degrees]: quadratic elements with mid-side
/// nodes on the arc follow a 30-degree piece closely (geometric error below 1e-4 of the
/// radius); finer pieces would only force tiny elements into small fillets.
const ARC_PIECE_ANGLE_DEG: f64 = 30.0;

/// Spacing of the square lattice of the quadrilateral mesher, as a fraction of h (below 1
/// so that the lattice's squares pass the edge limit after rounding).
const SQUARE_SPACING: f64 = 0.99;
/// Lattice points are kept this far (in h) from the boundary.
const SQUARE_CLEARANCE: f64 = 0.4;
/// The boundary is divided at the feet of lattice points this close to it (in h).
const SQUARE_REACH: f64 = 1.2;

/// The quadrilateral-dominant mesh (`quad`): `uniform` is the boundary divided evenly.
fn mesh_quadrilaterals(
    outline: &Outline,
    options: &MeshOptions,
    uniform: &[(f64, f64)],
    budget: usize,
) -> Result<Mesh, MeshError> {
    let h = options.max_element_size;
    let seeds = square_lattice_seeds(uniform, SQUARE_SPACING * h, SQUARE_CLEARANCE * h);
    let (points, circles) = outline.discretise_towards(
        h,
        ARC_PIECE_ANGLE_DEG.to_radians(),
        &seeds,
        SQUARE_REACH * h,
    );
    // The lattice's squares are two right triangles each, with a diagonal of sqrt(2) h.
    let triangles = triangulate(
        &points,
        &seeds,
        0.5 * h * h,
        2f64.sqrt() * h,
        options.min_angle_deg,
        budget,
    )?;
    let max_edge = 1.0001 * h;
    let mut soup = quad::merge_into_quadrilaterals(&triangles, max_edge);
    if options.improve {
        let improved = improve::improve(
            &soup.triangles,
            improve::Limits {
                max_edge,
                max_area: 1.0001 * 0.25 * 3f64.sqrt() * h * h,
                min_angle_deg: options.min_angle_deg,
            },
        );
        let second = quad::merge_into_quadrilaterals(&improved, max_edge);
        soup.quadrilaterals.extend(second.quadrilaterals);
        soup.triangles = second.triangles;
    }
    Ok(build_numbered(
        CornerNumbering::of_mixed(&soup.quadrilaterals, &soup.triangles),
        &points,
        &circles,
        h,
    ))
}

/// The smallest and largest coordinates of the points: (x0, x1, y0, y1).
fn bounding_box(points: &[(f64, f64)]) -> (f64, f64, f64, f64) {
    points.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(x0, x1, y0, y1), &(x, y)| (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
    )
}

/// Points of an equilateral lattice of spacing `spacing` inside the polygon `points`, at
/// least half a spacing from its edges.
fn lattice_seeds(points: &[(f64, f64)], spacing: f64) -> Vec<(f64, f64)> {
    let (x0, x1, y0, y1) = bounding_box(points);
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

/// Points of a square lattice of spacing `spacing` inside the polygon `points`, at least
/// `clearance` from its edges.
fn square_lattice_seeds(points: &[(f64, f64)], spacing: f64, clearance: f64) -> Vec<(f64, f64)> {
    let (x0, x1, y0, y1) = bounding_box(points);
    let rows = ((y1 - y0) / spacing).ceil() as usize + 1;
    let columns = ((x1 - x0) / spacing).ceil() as usize + 1;
    let mut seeds = Vec::new();
    for k in 0..rows {
        let y = y0 + spacing * k as f64;
        for j in 0..columns {
            let x = x0 + spacing * j as f64;
            if inside_polygon((x, y), points) && clear_of_boundary((x, y), points, clearance) {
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
    triangulate_loops(
        &[points],
        seeds,
        None,
        area_limit,
        max_edge,
        min_angle_deg,
        budget,
    )
}

/// A boundary division to keep: which point pairs are its pieces, and the longest piece at
/// a point (0 off the boundary).
struct KeptBoundary<'a> {
    is_piece: &'a dyn Fn([f64; 2], [f64; 2]) -> bool,
    longest_piece_at: &'a dyn Fn([f64; 2]) -> f64,
}

/// As [`triangulate`] for a region bounded by several loops (even-odd: holes excluded).
/// With `kept`, the boundary's pieces are kept whole: the refinement splits none of them,
/// no midpoint is put on one, and an edge from a boundary point may be as long as the
/// longest piece there (the mesh grades from a coarser division to `max_edge` inside).
fn triangulate_loops(
    loops: &[&[(f64, f64)]],
    seeds: &[(f64, f64)],
    kept: Option<&KeptBoundary>,
    area_limit: f64,
    max_edge: f64,
    min_angle_deg: f64,
    budget: usize,
) -> Result<Vec<[[f64; 2]; 3]>, MeshError> {
    let failed = |e: spade::InsertionError| MeshError::Triangulation(format!("{e:?}"));
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
        for points in loops {
            cdt.add_constraint_edges(points.iter().map(|&(x, y)| Point2::new(x, y)), true)
                .map_err(failed)?;
        }
        for &(x, y) in seeds {
            cdt.insert(Point2::new(x, y)).map_err(failed)?;
        }
        for _round in 0..64 {
            let mut parameters = RefinementParameters::<f64>::new()
                .with_max_allowed_area(area_limit)
                .with_angle_limit(AngleLimit::from_deg(min_angle_deg))
                .exclude_outer_faces(true)
                .with_max_additional_vertices(budget);
            if kept.is_some() {
                parameters = parameters.keep_constraint_edges();
            }
            let result = cdt.refine(parameters);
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
                .filter(|(a, b)| {
                    let limit = kept.map_or(max_edge, |k| {
                        max_edge
                            .max((k.longest_piece_at)(*a))
                            .max((k.longest_piece_at)(*b))
                    });
                    (a[0] - b[0]).hypot(a[1] - b[1]) > 1.0001 * limit
                        && !kept.is_some_and(|k| (k.is_piece)(*a, *b))
                })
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
                    .map_err(failed)?;
            }
        }
        Err(MeshError::Triangulation(format!(
            "could not bring every edge below {max_edge} m"
        )))
    }));
    outcome.unwrap_or_else(|_| {
        Err(MeshError::Triangulation(
            "the triangulation library failed on this outline (nearly touching edges?)".into(),
        ))
    })
}

/// The distinct corners of a soup of quadrilaterals and triangles, numbered in order of
/// appearance (quadrilaterals first).
struct CornerNumbering {
    points: Vec<[f64; 2]>,
    /// Each quadrilateral's corners, counter-clockwise.
    quadrilaterals: Vec<[usize; 4]>,
    /// Each triangle's corners, counter-clockwise.
    triangles: Vec<[usize; 3]>,
    /// Elements sharing each edge `(low, high)`: 1 on the boundary, 2 inside.
    edge_count: HashMap<(usize, usize), usize>,
}

impl CornerNumbering {
    fn key(p: [f64; 2]) -> (u64, u64) {
        (p[0].to_bits(), p[1].to_bits())
    }

    fn of(soup: &[[[f64; 2]; 3]]) -> Self {
        Self::of_mixed(&[], soup)
    }

    fn of_mixed(quadrilaterals: &[[[f64; 2]; 4]], triangles: &[[[f64; 2]; 3]]) -> Self {
        let mut index: HashMap<(u64, u64), usize> = HashMap::new();
        let mut points: Vec<[f64; 2]> = Vec::new();
        let mut edge_count: HashMap<(usize, usize), usize> = HashMap::new();
        let mut number = |polygon: &[[f64; 2]], ids: &mut [usize]| {
            for (id, &p) in ids.iter_mut().zip(polygon) {
                *id = *index.entry(Self::key(p)).or_insert_with(|| {
                    points.push(p);
                    points.len() - 1
                });
            }
        };
        let mut numbered_quadrilaterals = Vec::with_capacity(quadrilaterals.len());
        for q in quadrilaterals {
            let mut ids = [0usize; 4];
            number(q, &mut ids);
            if polygon_area(q) < 0.0 {
                ids.swap(1, 3);
            }
            numbered_quadrilaterals.push(ids);
        }
        let mut numbered_triangles = Vec::with_capacity(triangles.len());
        for t in triangles {
            let mut ids = [0usize; 3];
            number(t, &mut ids);
            let [a, b, c] = *t;
            if (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) < 0.0 {
                ids.swap(1, 2);
            }
            numbered_triangles.push(ids);
        }
        let polygons = numbered_quadrilaterals
            .iter()
            .map(|q| &q[..])
            .chain(numbered_triangles.iter().map(|t| &t[..]));
        for ids in polygons {
            let c = ids.len();
            for k in 0..c {
                let (a, b) = (ids[k], ids[(k + 1) % c]);
                *edge_count.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        Self {
            points,
            quadrilaterals: numbered_quadrilaterals,
            triangles: numbered_triangles,
            edge_count,
        }
    }
}

/// Numbers the nodes of a triangle soup, orients the elements, adds mid-side nodes and
/// moves boundary nodes of arcs onto their circles.
fn build(
    triangles: &[[[f64; 2]; 3]],
    points: &[(f64, f64)],
    circles: &[Option<Circle>],
    h: f64,
) -> Mesh {
    build_numbered(CornerNumbering::of(triangles), points, circles, h)
}

/// As [`build`] for numbered corners of quadrilaterals and triangles.
fn build_numbered(
    corners: CornerNumbering,
    points: &[(f64, f64)],
    circles: &[Option<Circle>],
    h: f64,
) -> Mesh {
    let mut nodes = corners.points;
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
    let mut midside_node = |a: usize, b: usize, nodes: &mut Vec<[f64; 2]>| {
        let edge = (a.min(b), a.max(b));
        *midside.entry(edge).or_insert_with(|| {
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
        })
    };
    let mut elements = Vec::with_capacity(corners.quadrilaterals.len() + corners.triangles.len());
    for ids in corners.quadrilaterals {
        let mut element = [ids[0], ids[1], ids[2], ids[3], 0, 0, 0, 0];
        for k in 0..4 {
            element[4 + k] = midside_node(ids[k], ids[(k + 1) % 4], &mut nodes);
        }
        elements.push(Element::quadrilateral(element));
    }
    for ids in corners.triangles {
        let mut element = [ids[0], ids[1], ids[2], 0, 0, 0];
        for k in 0..3 {
            element[3 + k] = midside_node(ids[k], ids[(k + 1) % 3], &mut nodes);
        }
        elements.push(Element::triangle(element));
    }
    Mesh { nodes, elements }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::element::{ElementKind, QUADRILATERAL_GAUSS_9};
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
                shape: ElementShape::Triangle,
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

    fn quadrilaterals(h: f64) -> MeshOptions {
        MeshOptions {
            max_element_size: h,
            shape: ElementShape::Quadrilateral,
            ..MeshOptions::default()
        }
    }

    /// The quadrilateral mesher on a rectangle (the lattice fills it with squares), a
    /// disc, the reference wheel and the UIC54 rail: every element valid, every edge at
    /// most h, corner angles of the quadrilaterals within 45 degrees of 90, triangles
    /// within the angle limit, the area exact to the outline's, most of the area in
    /// quadrilaterals, and fewer nodes than the triangle mesh.
    #[test]
    fn quadrilateral_meshes_hold_the_limits() {
        let rectangle = Outline::parse("0 0\n0.1 0\n0.1 0.04\n0 0.04\n").unwrap();
        let wheel = crate::wheel::WheelTemplate::default()
            .build(&crate::wheel::WheelGenes::REFERENCE)
            .unwrap()
            .outline;
        let rail = crate::track::rail_profile::RailProfile::uic54()
            .outline()
            .unwrap();
        let cases = [
            ("rectangle", &rectangle, 0.007, 0.95, 0.65),
            ("disc", &disc(0.05), 0.01, 0.5, 0.75),
            ("wheel", &wheel, 0.014, 0.5, 0.8),
            ("wheel", &wheel, 0.01, 0.5, 0.7),
            ("wheel", &wheel, 0.007, 0.6, 0.7),
            ("wheel", &wheel, 0.005, 0.6, 0.7),
            ("rail", &rail, 0.01, 0.4, 0.85),
        ];
        for (name, outline, h, min_quadrilateral_area, max_node_ratio) in cases {
            let mesh = mesh_outline(outline, &quadrilaterals(h)).unwrap();
            let triangles = mesh_outline(
                outline,
                &MeshOptions {
                    max_element_size: h,
                    ..MeshOptions::default()
                },
            )
            .unwrap();
            mesh.check(0.5).unwrap();
            let q = mesh.quality();
            let exact = outline.properties().area;
            let quadrilateral_area: f64 = (0..mesh.elements.len())
                .filter(|&e| mesh.elements[e].kind() == ElementKind::Quadrilateral8)
                .map(|e| {
                    QUADRILATERAL_GAUSS_9
                        .iter()
                        .map(|&(xi, eta, w)| w * mesh.jacobian(e, xi, eta))
                        .sum::<f64>()
                })
                .sum();
            let node_ratio = q.nodes as f64 / triangles.nodes.len() as f64;
            eprintln!(
                "| {name} | {} | {} | {} | {} | {:.0} % | {:.1} | {:.1} | {:.2} | {:.3} | {:.2} |",
                h * 1e3,
                q.elements,
                q.quadrilaterals,
                q.nodes,
                100.0 * quadrilateral_area / exact,
                q.min_angle_deg,
                q.max_angle_deg,
                q.min_jacobian_ratio,
                q.max_edge * 1e3,
                node_ratio
            );
            assert!(q.max_edge <= 1.0001 * h, "{name} {h}");
            assert!(
                q.min_angle_deg >= 24.9 && q.max_angle_deg <= 135.0 + 1e-9,
                "{name} {h}"
            );
            assert!((mesh.area() / exact - 1.0).abs() < 1e-5, "{name} {h}");
            assert!(
                quadrilateral_area >= min_quadrilateral_area * exact,
                "{name} {h}: {quadrilateral_area} of {exact}"
            );
            assert!(node_ratio <= max_node_ratio, "{name} {h}: {node_ratio}");
        }
    }

    #[test]
    fn curved_boundaries_are_followed_by_the_quadrilaterals() {
        // As for the triangles: the area error of the quadratic elements falls at fourth
        // order in h.
        let r = 0.05;
        let exact = PI * r * r;
        let errors: Vec<f64> = [0.02, 0.01, 0.005]
            .iter()
            .map(|&h| {
                let mesh = mesh_outline(&disc(r), &quadrilaterals(h)).unwrap();
                mesh.check(0.5).unwrap();
                (mesh.area() / exact - 1.0).abs()
            })
            .collect();
        assert!(
            errors[0] / errors[1] > 10.0 && errors[1] / errors[2] > 10.0,
            "{errors:?}"
        );
        assert!(errors[2] < 2e-7, "{errors:?}");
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

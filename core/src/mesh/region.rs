//! Quadratic triangle meshes of a plane region bounded by several closed loops (an outer
//! boundary and holes) whose division into pieces is given and kept: no point is added on
//! a boundary, so two regions meshed with the same division of a shared edge, or a region
//! and its rotated copy, meet node to node. The three-dimensional wheel model
//! (`crate::perforated`) meshes the web's planform with its holes and the hub and rim
//! sections this way, so that the parts join conformingly.
//!
//! Interior seeds on an equilateral lattice, a constrained Delaunay triangulation
//! refined for the angle and area limits with the constraint edges kept (the `spade`
//! crate), then mid-side nodes, those of pieces on a circle moved onto it.

use super::{KeptBoundary, MeshError, inside_polygon, offset_from_piece, triangulate_loops};
use crate::fe::element::Element;
use crate::fe::mesh::Mesh;
use crate::geometry::Circle;
use std::collections::HashMap;

/// One closed boundary loop: piece `i` runs from `points[i]` to `points[i + 1]` (the last
/// to the first) and lies on `circles[i]` if that is given.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundaryLoop {
    pub points: Vec<[f64; 2]>,
    pub circles: Vec<Option<Circle>>,
}

impl BoundaryLoop {
    /// The loop of `pieces` equal pieces of a whole circle, counter-clockwise from angle
    /// `phase` (reverse it for a hole, which is then clockwise: either orientation is
    /// accepted).
    pub fn circle(circle: Circle, pieces: usize, phase: f64) -> Self {
        let points = (0..pieces)
            .map(|k| {
                let t = phase + std::f64::consts::TAU * k as f64 / pieces as f64;
                [
                    circle.centre.0 + circle.radius * t.cos(),
                    circle.centre.1 + circle.radius * t.sin(),
                ]
            })
            .collect();
        Self {
            points,
            circles: vec![Some(circle); pieces],
        }
    }
}

fn key(p: [f64; 2]) -> (u64, u64) {
    (p[0].to_bits(), p[1].to_bits())
}

fn edge_key(a: [f64; 2], b: [f64; 2]) -> ((u64, u64), (u64, u64)) {
    let (ka, kb) = (key(a), key(b));
    if ka < kb { (ka, kb) } else { (kb, ka) }
}

/// Whether `p` lies inside the region (even-odd over all loops).
fn inside_region(p: (f64, f64), loops: &[Vec<(f64, f64)>]) -> bool {
    loops.iter().filter(|l| inside_polygon(p, l)).count() % 2 == 1
}

/// Meshes the region bounded by `loops` in 6-node triangles no larger than an
/// equilateral one of side `h` and with angles of at least `min_angle_deg` where the
/// boundary's division allows; next to boundary pieces longer than `h` the triangles grade
/// from the piece's length to `h`.
pub fn mesh_region(loops: &[BoundaryLoop], h: f64, min_angle_deg: f64) -> Result<Mesh, MeshError> {
    let polygons: Vec<Vec<(f64, f64)>> = loops
        .iter()
        .map(|l| l.points.iter().map(|p| (p[0], p[1])).collect())
        .collect();
    let mut pieces: PieceMap = HashMap::new();
    for l in loops {
        let n = l.points.len();
        for i in 0..n {
            pieces.insert(edge_key(l.points[i], l.points[(i + 1) % n]), l.circles[i]);
        }
    }
    let seeds = region_seeds(&polygons, 0.99 * h);
    let area_limit = 0.25 * 3f64.sqrt() * h * h;
    let boundary_points: usize = polygons.iter().map(Vec::len).sum();
    let budget = 8 * seeds.len() + 10 * boundary_points + 1000;
    let outlines: Vec<&[(f64, f64)]> = polygons.iter().map(Vec::as_slice).collect();
    let mut longest: HashMap<(u64, u64), f64> = HashMap::new();
    for l in loops {
        let n = l.points.len();
        for i in 0..n {
            let (a, b) = (l.points[i], l.points[(i + 1) % n]);
            let length = (a[0] - b[0]).hypot(a[1] - b[1]);
            for p in [a, b] {
                let entry = longest.entry(key(p)).or_insert(0.0);
                *entry = entry.max(length);
            }
        }
    }
    let is_piece = |a: [f64; 2], b: [f64; 2]| pieces.contains_key(&edge_key(a, b));
    let longest_piece_at = |p: [f64; 2]| longest.get(&key(p)).copied().unwrap_or(0.0);
    let triangles = triangulate_loops(
        &outlines,
        &seeds,
        Some(&KeptBoundary {
            is_piece: &is_piece,
            longest_piece_at: &longest_piece_at,
        }),
        area_limit,
        h,
        min_angle_deg,
        budget,
    )?;
    Ok(quadratic_mesh(&triangles, &pieces))
}

/// Lattice points inside the region at least half a spacing from every loop.
fn region_seeds(loops: &[Vec<(f64, f64)>], spacing: f64) -> Vec<(f64, f64)> {
    let all: Vec<(f64, f64)> = loops.iter().flatten().copied().collect();
    let (x0, x1, y0, y1) = super::bounding_box(&all);
    let row = 0.5 * 3f64.sqrt() * spacing;
    let rows = ((y1 - y0) / row).ceil() as usize + 1;
    let columns = ((x1 - x0) / spacing).ceil() as usize + 2;
    let limit = 0.25 * spacing * spacing;
    let mut seeds = Vec::new();
    for k in 0..rows {
        let y = y0 + row * k as f64;
        let offset = if k % 2 == 1 { 0.5 * spacing } else { 0.0 };
        for j in 0..columns {
            let p = (x0 + offset + spacing * j as f64, y);
            let clear = loops.iter().all(|l| {
                (0..l.len()).all(|i| {
                    let (dx, dy) = offset_from_piece(p, l, i);
                    dx * dx + dy * dy >= limit
                })
            });
            if clear && inside_region(p, loops) {
                seeds.push(p);
            }
        }
    }
    seeds
}

type PieceMap = HashMap<((u64, u64), (u64, u64)), Option<Circle>>;

/// Numbers the corners, orients the triangles counter-clockwise and adds the mid-side
/// nodes (on the circle of a boundary piece that has one).
fn quadratic_mesh(triangles: &[[[f64; 2]; 3]], pieces: &PieceMap) -> Mesh {
    let mut index: HashMap<(u64, u64), usize> = HashMap::new();
    let mut nodes: Vec<[f64; 2]> = Vec::new();
    let mut corner = |p: [f64; 2], nodes: &mut Vec<[f64; 2]>| {
        *index.entry(key(p)).or_insert_with(|| {
            nodes.push(p);
            nodes.len() - 1
        })
    };
    let mut midside: HashMap<(usize, usize), usize> = HashMap::new();
    let mut elements = Vec::with_capacity(triangles.len());
    for t in triangles {
        let [a, b, c] = *t;
        let ccw = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]) > 0.0;
        let ordered = if ccw { [a, b, c] } else { [a, c, b] };
        let ids = ordered.map(|p| corner(p, &mut nodes));
        let mut element = [ids[0], ids[1], ids[2], 0, 0, 0];
        for k in 0..3 {
            let (i, j) = (ids[k], ids[(k + 1) % 3]);
            let (pi, pj) = (ordered[k], ordered[(k + 1) % 3]);
            element[3 + k] = *midside.entry((i.min(j), i.max(j))).or_insert_with(|| {
                let mut m = [0.5 * (pi[0] + pj[0]), 0.5 * (pi[1] + pj[1])];
                if let Some(Some(circle)) = pieces.get(&edge_key(pi, pj)) {
                    let p = circle.project((m[0], m[1]));
                    m = [p.0, p.1];
                }
                nodes.push(m);
                nodes.len() - 1
            });
        }
        elements.push(Element::triangle(element));
    }
    Mesh { nodes, elements }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    /// A square of side 1 divided into 10 pieces a side, with a hole of radius 0.2.
    fn square_with_hole() -> Vec<BoundaryLoop> {
        let mut points = Vec::new();
        let corners = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            for j in 0..10 {
                let t = j as f64 / 10.0;
                points.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        let outer = BoundaryLoop {
            circles: vec![None; points.len()],
            points,
        };
        let hole = BoundaryLoop::circle(
            Circle {
                centre: (0.5, 0.5),
                radius: 0.2,
            },
            16,
            0.0,
        );
        vec![outer, hole]
    }

    #[test]
    fn the_region_keeps_its_boundary_division_and_excludes_the_hole() {
        let loops = square_with_hole();
        let mesh = mesh_region(&loops, 0.1, 25.0).unwrap();
        // Every boundary point is a node, and no other node lies on the square's sides.
        let on_side = |p: [f64; 2]| {
            p[0].abs() < 1e-12
                || p[1].abs() < 1e-12
                || (p[0] - 1.0).abs() < 1e-12
                || (p[1] - 1.0).abs() < 1e-12
        };
        let corner_nodes: HashSet<usize> = mesh
            .elements
            .iter()
            .flat_map(|e| e.corners().to_vec())
            .collect();
        let side_corners = corner_nodes
            .iter()
            .filter(|&&n| on_side(mesh.nodes[n]))
            .count();
        assert_eq!(side_corners, 40);
        // Area of the square minus the hole: the mid-side nodes on the hole follow it.
        let exact = 1.0 - std::f64::consts::PI * 0.04;
        assert!((mesh.area() - exact).abs() < 1e-5, "{}", mesh.area());
        let quality = mesh.quality();
        assert!(quality.min_jacobian_ratio > 0.5);
        assert!(quality.max_edge <= 0.1 * 1.0001 + 1e-12);
    }

    #[test]
    fn a_rotated_copy_meets_the_original_node_to_node() {
        // Two squares side by side, meshed separately with the same division of the
        // shared side: the shared side's nodes are the same points.
        let loops = square_with_hole();
        let left = mesh_region(&loops, 0.1, 25.0).unwrap();
        let shifted: Vec<BoundaryLoop> = loops
            .iter()
            .map(|l| BoundaryLoop {
                points: l.points.iter().map(|p| [p[0] + 1.0, p[1]]).collect(),
                circles: l
                    .circles
                    .iter()
                    .map(|c| {
                        c.map(|c| Circle {
                            centre: (c.centre.0 + 1.0, c.centre.1),
                            radius: c.radius,
                        })
                    })
                    .collect(),
            })
            .collect();
        let right = mesh_region(&shifted, 0.1, 25.0).unwrap();
        let shared = |mesh: &Mesh| {
            let mut ys: Vec<u64> = mesh
                .nodes
                .iter()
                .filter(|p| (p[0] - 1.0).abs() < 1e-12)
                .map(|p| (p[1] * 1e9).round() as u64)
                .collect();
            ys.sort_unstable();
            ys
        };
        assert_eq!(shared(&left), shared(&right));
        assert_eq!(shared(&left).len(), 21);
    }
}

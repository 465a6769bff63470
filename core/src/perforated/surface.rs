//! The radiating surface of a perforated wheel's sector mesh and its contact point (thesis
//! 2.6.1.2, Fig. 2.21; 2.3.4).
//!
//! The surface is every element face that belongs to one element only, less the faces in
//! the sector's cut planes (inside the wheel). The thesis's linear tetrahedra give
//! triangles directly; a quadratic face is split at its mid-edge nodes into flat triangles
//! whose vertices are mesh nodes (a 6-node triangle into 4, an 8-node quadrilateral into
//! 6), so that Eq. 2.105's vertex average uses every surface node. The bore is included:
//! it is clamped and radiates nothing.
//!
//! The contact point is on the tread at the sector's first side (angle `start_angle`),
//! read on the quadratic section edge of the tread that holds it, with the edge's shape
//! functions.

use super::base::BaseWheel;
use super::mesh::SectorMesh;
use std::collections::HashMap;
use std::f64::consts::TAU;

/// A flat surface triangle of mesh nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceTriangle {
    pub nodes: [usize; 3],
    /// Area [m^2].
    pub area: f64,
    /// Unit normal (its sign is not used: only the square of the normal velocity is).
    pub normal: [f64; 3],
}

/// The contact point: nodes and weights of the quadratic tread edge that holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactProbe {
    pub nodes: [usize; 3],
    pub weights: [f64; 3],
    /// Unit radial direction at the contact (the direction of the contact force).
    pub radial: [f64; 3],
    /// Distance of the interpolated point from the nominal contact point [m].
    pub miss: f64,
}

/// Faces of the 15-node wedge: corner nodes in cyclic order, then the mid-edge node of each
/// side (from corner k to corner k + 1).
const TRIANGLE_FACES: [([usize; 3], [usize; 3]); 2] =
    [([0, 1, 2], [6, 7, 8]), ([3, 4, 5], [9, 10, 11])];
const QUADRILATERAL_FACES: [([usize; 4], [usize; 4]); 3] = [
    ([0, 1, 4, 3], [6, 13, 9, 12]),
    ([1, 2, 5, 4], [7, 14, 10, 13]),
    ([2, 0, 3, 5], [8, 12, 11, 14]),
];

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// Whether point `p` lies in the half-plane at `angle` through the axis.
fn in_half_plane(p: [f64; 3], angle: f64) -> bool {
    let (s, c) = angle.sin_cos();
    (p[1] * c - p[0] * s).abs() < 1e-9 && p[0] * c + p[1] * s > 0.0
}

/// A face of one element: its corners (sorted, the key) and all its nodes in order.
struct Face {
    corners: Vec<usize>,
    mids: Vec<usize>,
}

fn boundary_faces(sector: &SectorMesh) -> Vec<Face> {
    let mut count: HashMap<Vec<usize>, (usize, Face)> = HashMap::new();
    for element in &sector.mesh.elements {
        let faces = TRIANGLE_FACES
            .iter()
            .map(|(c, m)| (c.to_vec(), m.to_vec()))
            .chain(
                QUADRILATERAL_FACES
                    .iter()
                    .map(|(c, m)| (c.to_vec(), m.to_vec())),
            );
        for (corners, mids) in faces {
            let corners: Vec<usize> = corners.iter().map(|&k| element[k]).collect();
            let mids: Vec<usize> = mids.iter().map(|&k| element[k]).collect();
            let mut key = corners.clone();
            key.sort_unstable();
            count
                .entry(key)
                .and_modify(|(n, _)| *n += 1)
                .or_insert((1, Face { corners, mids }));
        }
    }
    let sides: Vec<f64> = if sector.sectors > 1 {
        let alpha = TAU / f64::from(sector.sectors);
        vec![sector.start_angle, sector.start_angle + alpha]
    } else {
        Vec::new()
    };
    let nodes = &sector.mesh.nodes;
    let mut faces: Vec<Face> = count
        .into_values()
        .filter(|(n, _)| *n == 1)
        .map(|(_, face)| face)
        .filter(|face| {
            !sides
                .iter()
                .any(|&angle| face.corners.iter().all(|&n| in_half_plane(nodes[n], angle)))
        })
        .collect();
    faces.sort_by(|a, b| a.corners.cmp(&b.corners));
    faces
}

/// The surface triangles of a sector.
pub fn sector_surface(sector: &SectorMesh) -> Vec<SurfaceTriangle> {
    let nodes = &sector.mesh.nodes;
    let mut triangles = Vec::new();
    let mut push = |t: [usize; 3]| {
        let [a, b, c] = t.map(|n| nodes[n]);
        let n = cross(sub(b, a), sub(c, a));
        let length = norm(n);
        if length > 0.0 {
            triangles.push(SurfaceTriangle {
                nodes: t,
                area: 0.5 * length,
                normal: n.map(|x| x / length),
            });
        }
    };
    for face in boundary_faces(sector) {
        let (c, m) = (&face.corners, &face.mids);
        if c.len() == 3 {
            push([c[0], m[0], m[2]]);
            push([m[0], c[1], m[1]]);
            push([m[2], m[1], c[2]]);
            push([m[0], m[1], m[2]]);
        } else {
            push([c[0], m[0], m[3]]);
            push([c[1], m[1], m[0]]);
            push([c[2], m[2], m[1]]);
            push([c[3], m[3], m[2]]);
            push([m[0], m[1], m[2]]);
            push([m[0], m[2], m[3]]);
        }
    }
    triangles
}

/// The quadratic edges (end, middle, end nodes) of the surface that lie in the half-plane
/// through the axis at `angle`: the outline of the wheel's section there, where the mesh
/// has nodes in that plane.
pub fn section_edges(sector: &SectorMesh, angle: f64) -> Vec<[usize; 3]> {
    let nodes = &sector.mesh.nodes;
    let mut edges = Vec::new();
    for face in boundary_faces(sector) {
        let k = face.corners.len();
        for side in 0..k {
            let edge = [
                face.corners[side],
                face.mids[side],
                face.corners[(side + 1) % k],
            ];
            if edge.iter().all(|&n| in_half_plane(nodes[n], angle)) {
                edges.push(edge);
            }
        }
    }
    edges
}

/// The contact point of `base` on the sector's first side, or `None` when no surface edge
/// there passes within 1 mm of it.
pub fn contact_probe(sector: &SectorMesh, base: &BaseWheel) -> Option<ContactProbe> {
    let (zc, rc) = base.section.contact_point;
    let angle = sector.start_angle;
    let nodes = &sector.mesh.nodes;
    let section_point = |n: usize| (nodes[n][2], nodes[n][0].hypot(nodes[n][1]));
    let mut best: Option<ContactProbe> = None;
    for edge in section_edges(sector, angle) {
        let points = edge.map(section_point);
        // The nearest point of the quadratic edge, sampled then refined by bisection
        // of the sampling interval.
        let at = |s: f64| -> ([f64; 3], f64) {
            let w = [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)];
            let z: f64 = (0..3).map(|i| w[i] * points[i].0).sum();
            let r: f64 = (0..3).map(|i| w[i] * points[i].1).sum();
            (w, (z - zc).hypot(r - rc))
        };
        let (mut lo, mut hi) = (-1.0, 1.0);
        for _ in 0..6 {
            let samples = 20;
            let width = (hi - lo) / f64::from(samples);
            let nearest = (0..=samples)
                .map(|i| lo + width * f64::from(i))
                .min_by(|&a, &b| at(a).1.total_cmp(&at(b).1))
                .expect("samples");
            lo = (nearest - width).max(-1.0);
            hi = (nearest + width).min(1.0);
        }
        let s = 0.5 * (lo + hi);
        let (weights, miss) = at(s);
        if best.is_none_or(|b| miss < b.miss) {
            let (sin, cos) = angle.sin_cos();
            best = Some(ContactProbe {
                nodes: edge,
                weights,
                radial: [cos, sin, 0.0],
                miss,
            });
        }
    }
    best.filter(|b| b.miss < 1e-3)
}

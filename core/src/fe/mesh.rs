//! A mesh of a two-dimensional section in quadratic elements, as the finite elements see it
//! (the mesher that makes one is `crate::mesh`): node coordinates, elements, the
//! isoparametric map of an element, the area, the element dofs of a field with several
//! components per node, the boundary edges and the quality figures (corner angles, edge
//! lengths, Jacobian ratios of curved elements).

use crate::fe::element::{
    Element, ElementKind, MappedPoint, QUADRILATERAL_GAUSS_9, QUADRILATERAL_NODES, TRIANGLE_GAUSS_6,
};
use std::collections::HashMap;

/// A mesh of quadratic elements.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    pub nodes: Vec<[f64; 2]>,
    pub elements: Vec<Element>,
}

/// Quality figures of a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshQuality {
    pub elements: usize,
    /// How many of the elements are quadrilaterals.
    pub quadrilaterals: usize,
    pub nodes: usize,
    /// Smallest corner angle of the straight-sided elements [degrees].
    pub min_angle_deg: f64,
    /// Largest corner angle of the straight-sided elements [degrees].
    pub max_angle_deg: f64,
    /// Longest corner-to-corner edge [m].
    pub max_edge: f64,
    /// Smallest ratio of the Jacobian determinant (at corners and Gauss points) to that of
    /// the straight-sided element: 1 for straight elements, > 0 for valid curved ones.
    pub min_jacobian_ratio: f64,
}

/// Signed area of a polygon.
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    0.5 * (0..n)
        .map(|k| {
            let (a, b) = (p[k], p[(k + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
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
        self.elements[e].map_point(&self.nodes, xi, eta)
    }

    /// Jacobian determinant of element `e` at (xi, eta).
    pub fn jacobian(&self, e: usize, xi: f64, eta: f64) -> f64 {
        self.map_point(e, xi, eta).jacobian
    }

    /// Area of the meshed region (isoparametric integration).
    pub fn area(&self) -> f64 {
        (0..self.elements.len())
            .map(|e| {
                self.elements[e]
                    .kind()
                    .gauss_rule()
                    .iter()
                    .map(|&(xi, eta, w)| w * self.jacobian(e, xi, eta))
                    .sum::<f64>()
            })
            .sum()
    }

    pub fn quality(&self) -> MeshQuality {
        let mut min_angle = f64::INFINITY;
        let mut max_angle: f64 = 0.0;
        let mut max_edge: f64 = 0.0;
        let mut min_ratio = f64::INFINITY;
        for (e, el) in self.elements.iter().enumerate() {
            let p: Vec<[f64; 2]> = el.corners().iter().map(|&i| self.nodes[i]).collect();
            let c = p.len();
            for k in 0..c {
                let (a, b, prev) = (p[k], p[(k + 1) % c], p[(k + c - 1) % c]);
                let (u, v) = ([b[0] - a[0], b[1] - a[1]], [prev[0] - a[0], prev[1] - a[1]]);
                let cos = (u[0] * v[0] + u[1] * v[1]) / (u[0].hypot(u[1]) * v[0].hypot(v[1]));
                let angle = cos.clamp(-1.0, 1.0).acos().to_degrees();
                min_angle = min_angle.min(angle);
                max_angle = max_angle.max(angle);
                max_edge = max_edge.max(u[0].hypot(u[1]));
            }
            min_ratio = min_ratio.min(self.jacobian_ratio(e));
        }
        MeshQuality {
            elements: self.elements.len(),
            quadrilaterals: self
                .elements
                .iter()
                .filter(|el| el.kind() == ElementKind::Quadrilateral8)
                .count(),
            nodes: self.nodes.len(),
            min_angle_deg: min_angle,
            max_angle_deg: max_angle,
            max_edge,
            min_jacobian_ratio: min_ratio,
        }
    }

    /// Smallest ratio, at the corners and Gauss points of element `e`, of the Jacobian
    /// determinant to that of the straight-sided element (NaN or negative when inverted;
    /// NaN for a quadrilateral that is not convex).
    pub fn jacobian_ratio(&self, e: usize) -> f64 {
        let el = &self.elements[e];
        let corners: Vec<[f64; 2]> = el.corners().iter().map(|&i| self.nodes[i]).collect();
        match el.kind() {
            ElementKind::Triangle6 => {
                let [a, b, c] = [corners[0], corners[1], corners[2]];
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
            ElementKind::Quadrilateral8 => {
                // The bilinear map of the corners: its Jacobian is positive everywhere
                // exactly when it is at the four corners (the quadrilateral is convex).
                let bilinear = |xi: f64, eta: f64| {
                    let (mut x_xi, mut y_xi, mut x_eta, mut y_eta) = (0.0, 0.0, 0.0, 0.0);
                    for (k, &(xk, ek)) in QUADRILATERAL_NODES[..4].iter().enumerate() {
                        let [x, y] = corners[k];
                        x_xi += 0.25 * xk * (1.0 + eta * ek) * x;
                        y_xi += 0.25 * xk * (1.0 + eta * ek) * y;
                        x_eta += 0.25 * ek * (1.0 + xi * xk) * x;
                        y_eta += 0.25 * ek * (1.0 + xi * xk) * y;
                    }
                    x_xi * y_eta - y_xi * x_eta
                };
                if QUADRILATERAL_NODES[..4]
                    .iter()
                    .any(|&(xi, eta)| bilinear(xi, eta) <= 0.0)
                {
                    return f64::NAN;
                }
                QUADRILATERAL_NODES[..4]
                    .iter()
                    .copied()
                    .chain(QUADRILATERAL_GAUSS_9.iter().map(|&(x, y, _)| (x, y)))
                    .map(|(xi, eta)| self.jacobian(e, xi, eta) / bilinear(xi, eta))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// The quadratic boundary edges `[corner, mid-side, corner]`, each once, oriented as in
    /// their element (counter-clockwise around the region).
    pub fn boundary_edges(&self) -> Vec<[usize; 3]> {
        let mut count: HashMap<(usize, usize), usize> = HashMap::new();
        for el in &self.elements {
            for [a, _, b] in el.edges() {
                *count.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        let mut boundary = Vec::new();
        for el in &self.elements {
            for edge in el.edges() {
                let [a, _, b] = edge;
                if count[&(a.min(b), a.max(b))] == 1 {
                    boundary.push(edge);
                }
            }
        }
        boundary
    }
}

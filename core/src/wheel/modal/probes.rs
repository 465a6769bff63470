//! Points on a wheel section's boundary (thesis 3.6.1-3.6.3): the inner-face points of
//! the rings, the contact point and the face samples for nodal circles, each as the
//! quadratic edge it lies on with its shape-function values, so a mode's amplitude and
//! its derivative there are read from the nodal shape.

use crate::mesh::Mesh;

/// A point on the section boundary: the quadratic edge it lies on and its shape
/// function values and derivatives with respect to z along the edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundaryProbe {
    pub nodes: [usize; 3],
    pub weights: [f64; 3],
    pub d_dz: [f64; 3],
    pub point: (f64, f64),
}

impl BoundaryProbe {
    /// Value of a nodal field at the probe.
    pub fn value(&self, field: impl Fn(usize) -> f64) -> f64 {
        (0..3).map(|k| self.weights[k] * field(self.nodes[k])).sum()
    }

    /// Axial derivative of a nodal field along the edge.
    pub fn derivative(&self, field: impl Fn(usize) -> f64) -> f64 {
        (0..3).map(|k| self.d_dz[k] * field(self.nodes[k])).sum()
    }
}

fn edge_shape(s: f64) -> ([f64; 3], [f64; 3]) {
    (
        [0.5 * s * (s - 1.0), 1.0 - s * s, 0.5 * s * (s + 1.0)],
        [s - 0.5, -2.0 * s, s + 0.5],
    )
}

fn probe_on_edge(mesh: &Mesh, edge: [usize; 3], s: f64) -> BoundaryProbe {
    let (n, dn) = edge_shape(s);
    let (mut z, mut r, mut dz_ds) = (0.0, 0.0, 0.0);
    for k in 0..3 {
        let [zk, rk] = mesh.nodes[edge[k]];
        z += n[k] * zk;
        r += n[k] * rk;
        dz_ds += dn[k] * zk;
    }
    let d_dz = if dz_ds.abs() > 1e-12 {
        dn.map(|d| d / dz_ds)
    } else {
        [0.0; 3]
    };
    BoundaryProbe {
        nodes: edge,
        weights: n,
        d_dz,
        point: (z, r),
    }
}

/// Every point of the boundary where coordinate `axis` (0: z, 1: r) equals `value`.
pub fn boundary_crossings(
    mesh: &Mesh,
    edges: &[[usize; 3]],
    axis: usize,
    value: f64,
) -> Vec<BoundaryProbe> {
    let mut found = Vec::new();
    for &edge in edges {
        let coordinates = edge.map(|i| mesh.nodes[i][axis]);
        for s in quadratic_edge_crossings(coordinates, value) {
            found.push(probe_on_edge(mesh, edge, s));
        }
    }
    found
}

/// The parameters s in [-1, 1] where a quadratic edge whose end, middle and end nodes
/// have the coordinate values `[ca, cm, cb]` takes `value` (both ends when the edge lies
/// on it).
pub fn quadratic_edge_crossings([ca, cm, cb]: [f64; 3], value: f64) -> Vec<f64> {
    // x(s) = cm + s (cb - ca) / 2 + s^2 (ca + cb - 2 cm) / 2 = value.
    let (a, b, c) = (0.5 * (ca + cb - 2.0 * cm), 0.5 * (cb - ca), cm - value);
    let mut roots = Vec::with_capacity(2);
    // Linear (or constant) along the edge: the scale includes the middle node, so an
    // edge lying on the line `coordinate = 0` is not taken for a crossing of every value.
    let scale = ca.abs().max(cm.abs()).max(cb.abs()).max(value.abs());
    if a.abs() <= 1e-14 * scale {
        if b != 0.0 {
            roots.push(-c / b);
        } else if c == 0.0 {
            roots.extend([-1.0, 1.0]);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let q = -0.5 * (b + b.signum() * disc.sqrt());
            if q != 0.0 {
                roots.push(q / a);
                roots.push(c / q);
            } else {
                roots.push(0.0);
            }
        }
    }
    roots
        .into_iter()
        .filter(|s| (-1.0 - 1e-9..=1.0 + 1e-9).contains(s))
        .map(|s| s.clamp(-1.0, 1.0))
        .collect()
}

/// The point of the inner (smallest z) face at radius `radius`.
pub(super) fn inner_face_probe(
    mesh: &Mesh,
    edges: &[[usize; 3]],
    radius: f64,
) -> Option<BoundaryProbe> {
    boundary_crossings(mesh, edges, 1, radius)
        .into_iter()
        .min_by(|a, b| a.point.0.total_cmp(&b.point.0))
}

/// The boundary point nearest to `target`.
pub(super) fn nearest_boundary_probe(
    mesh: &Mesh,
    edges: &[[usize; 3]],
    target: (f64, f64),
) -> BoundaryProbe {
    let mut best = (f64::INFINITY, edges[0], 0.0);
    for &edge in edges {
        for k in 0..=40 {
            let s = -1.0 + f64::from(k) / 20.0;
            let p = probe_on_edge(mesh, edge, s).point;
            let d = (p.0 - target.0).hypot(p.1 - target.1);
            if d < best.0 {
                best = (d, edge, s);
            }
        }
    }
    // Refine by golden-section search on the best edge around the best sample.
    let (_, edge, s0) = best;
    let distance = |s: f64| {
        let p = probe_on_edge(mesh, edge, s).point;
        (p.0 - target.0).hypot(p.1 - target.1)
    };
    let (mut lo, mut hi) = ((s0 - 0.05).max(-1.0), (s0 + 0.05).min(1.0));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..60 {
        let (a, b) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if distance(a) < distance(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    probe_on_edge(mesh, edge, 0.5 * (lo + hi))
}

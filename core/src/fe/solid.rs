//! The quadratic solid element of the three-dimensional wheel model (thesis 3.5.1, where
//! ANSYS SOLID45 linear tetrahedra are used; here quadratic elements, as the axisymmetric
//! model's): the 15-node wedge (triangular prism), its shape functions, Gauss rule,
//! isoparametric map, and the stiffness and consistent mass of an isotropic linear-elastic
//! body in Cartesian displacements.
//!
//! Reference coordinates: (xi, eta) on the triangle xi, eta >= 0, xi + eta <= 1 and zeta
//! in [-1, 1]. Node order: the corners of the face zeta = -1 (0, 1, 2, counter-clockwise
//! seen from zeta = +1), the corners of the face zeta = +1 above them (3, 4, 5), the
//! mid-edge nodes of the bottom face (6: 0-1, 7: 1-2, 8: 2-0), of the top face (9: 3-4,
//! 10: 4-5, 11: 5-3) and of the three vertical edges (12: 0-3, 13: 1-4, 14: 2-5). The
//! shape functions are the serendipity ones (complete quadratic in each triangle layer and
//! along zeta; Zienkiewicz & Taylor, The Finite Element Method, vol. 1, 6th ed., 8.8).
//!
//! The stiffness uses the isotropic form `K_(ia)(jb) = int lambda N_i,a N_j,b +
//! mu (delta_ab grad N_i . grad N_j + N_i,b N_j,a) dV` (no 6 x 6 elasticity product); the
//! mass is stored as the scalar node matrix `rho int N_i N_j dV`, the same for the three
//! components.

use crate::fe::element::TRIANGLE_GAUSS_6;
use crate::fe::material::Material;

/// Nodes of the 15-node wedge.
pub const WEDGE_NODES: usize = 15;
/// Displacement dofs of one wedge (three per node).
pub const WEDGE_DOFS: usize = 3 * WEDGE_NODES;

/// Corner pairs of the mid-edge nodes 6..14, in node order.
pub const WEDGE_EDGES: [[usize; 2]; 9] = [
    [0, 1],
    [1, 2],
    [2, 0],
    [3, 4],
    [4, 5],
    [5, 3],
    [0, 3],
    [1, 4],
    [2, 5],
];

/// Reference coordinates (xi, eta, zeta) of the 15 nodes.
pub fn wedge_node_coordinates() -> [[f64; 3]; WEDGE_NODES] {
    let corners = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let mut nodes = [[0.0; 3]; WEDGE_NODES];
    for (k, c) in corners.iter().enumerate() {
        nodes[k] = [c[0], c[1], -1.0];
        nodes[k + 3] = [c[0], c[1], 1.0];
    }
    for (m, [a, b]) in WEDGE_EDGES.iter().enumerate() {
        nodes[6 + m] = [0, 1, 2].map(|d| 0.5 * (nodes[*a][d] + nodes[*b][d]));
    }
    nodes
}

/// Shape functions and their derivatives with respect to (xi, eta, zeta).
pub fn wedge_shape_functions(
    xi: f64,
    eta: f64,
    zeta: f64,
) -> ([f64; WEDGE_NODES], [[f64; WEDGE_NODES]; 3]) {
    // Area coordinates of the triangle and their derivatives in (xi, eta).
    let l = [1.0 - xi - eta, xi, eta];
    let dl = [[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]];
    let mut n = [0.0; WEDGE_NODES];
    let mut dn = [[0.0; WEDGE_NODES]; 3];
    let bubble = 1.0 - zeta * zeta;
    for k in 0..3 {
        for (face, sign) in [(0usize, -1.0), (1usize, 1.0)] {
            // Corner: l (2 l - 1) (1 + s zeta) / 2 - l (1 - zeta^2) / 2.
            let i = k + 3 * face;
            let linear = 0.5 * (1.0 + sign * zeta);
            let quad = l[k] * (2.0 * l[k] - 1.0);
            n[i] = quad * linear - 0.5 * l[k] * bubble;
            let dquad = 4.0 * l[k] - 1.0;
            for d in 0..2 {
                dn[d][i] = dl[k][d] * (dquad * linear - 0.5 * bubble);
            }
            dn[2][i] = quad * 0.5 * sign + l[k] * zeta;
        }
        // Vertical mid-edge node: l (1 - zeta^2).
        let i = 12 + k;
        n[i] = l[k] * bubble;
        for d in 0..2 {
            dn[d][i] = dl[k][d] * bubble;
        }
        dn[2][i] = -2.0 * l[k] * zeta;
    }
    for (m, [a, b]) in WEDGE_EDGES[..6].iter().enumerate() {
        let (a, b) = (a % 3, b % 3);
        let sign = if m < 3 { -1.0 } else { 1.0 };
        let i = 6 + m;
        let product = 4.0 * l[a] * l[b];
        let linear = 0.5 * (1.0 + sign * zeta);
        n[i] = product * linear;
        for d in 0..2 {
            dn[d][i] = 4.0 * (dl[a][d] * l[b] + l[a] * dl[b][d]) * linear;
        }
        dn[2][i] = product * 0.5 * sign;
    }
    (n, dn)
}

/// Gauss rule on the reference wedge: the 6-point triangle rule (degree 4) times the
/// 3-point Gauss-Legendre rule (degree 5): (xi, eta, zeta, weight), weights summing to 1.
pub fn wedge_gauss_rule() -> [(f64, f64, f64, f64); 18] {
    const A: f64 = 0.774_596_669_241_483_4; // sqrt(3/5)
    let line = [(-A, 5.0 / 9.0), (0.0, 8.0 / 9.0), (A, 5.0 / 9.0)];
    let mut rule = [(0.0, 0.0, 0.0, 0.0); 18];
    for (j, &(zeta, wz)) in line.iter().enumerate() {
        for (i, &(xi, eta, w)) in TRIANGLE_GAUSS_6.iter().enumerate() {
            rule[6 * j + i] = (xi, eta, zeta, w * wz);
        }
    }
    rule
}

/// The isoparametric map of a wedge at a reference point: the shape functions, the
/// Cartesian gradient of each and the Jacobian determinant; `None` where the Jacobian is
/// not positive (an inverted or degenerate element).
pub struct SolidPoint {
    pub shape: [f64; WEDGE_NODES],
    pub gradient: [[f64; 3]; WEDGE_NODES],
    pub jacobian: f64,
}

/// Maps the reference point (xi, eta, zeta) of the wedge with node coordinates `x`.
pub fn wedge_point(x: &[[f64; 3]; WEDGE_NODES], xi: f64, eta: f64, zeta: f64) -> SolidPoint {
    let (shape, dn) = wedge_shape_functions(xi, eta, zeta);
    // J[a][d] = d x_d / d xi_a.
    let mut j = [[0.0; 3]; 3];
    for (a, row) in j.iter_mut().enumerate() {
        for (node, coordinates) in x.iter().enumerate() {
            for d in 0..3 {
                row[d] += dn[a][node] * coordinates[d];
            }
        }
    }
    let det = j[0][0] * (j[1][1] * j[2][2] - j[1][2] * j[2][1])
        - j[0][1] * (j[1][0] * j[2][2] - j[1][2] * j[2][0])
        + j[0][2] * (j[1][0] * j[2][1] - j[1][1] * j[2][0]);
    let mut inverse = [[0.0; 3]; 3];
    if det != 0.0 {
        let c = |r: usize, s: usize| j[r % 3][s % 3];
        for (r, row) in inverse.iter_mut().enumerate() {
            for (s, value) in row.iter_mut().enumerate() {
                // inverse[r][s] = cofactor(s, r) / det.
                *value =
                    (c(s + 1, r + 1) * c(s + 2, r + 2) - c(s + 1, r + 2) * c(s + 2, r + 1)) / det;
            }
        }
    }
    let mut gradient = [[0.0; 3]; WEDGE_NODES];
    for (node, g) in gradient.iter_mut().enumerate() {
        // dN/dx_r = sum_a (J^-1)[r][a] dN/dxi_a.
        for (r, value) in g.iter_mut().enumerate() {
            *value = (0..3).map(|a| inverse[r][a] * dn[a][node]).sum();
        }
    }
    SolidPoint {
        shape,
        gradient,
        jacobian: det,
    }
}

/// Stiffness (row-major, dof `3 * node + component`) and scalar consistent mass
/// (row-major over nodes) of one wedge, and its volume.
pub struct WedgeMatrices {
    pub stiffness: Vec<f64>,
    pub nodal_mass: Vec<f64>,
    pub volume: f64,
}

/// The matrices of the wedge with node coordinates `x` [m].
pub fn wedge_matrices(x: &[[f64; 3]; WEDGE_NODES], material: &Material) -> WedgeMatrices {
    let (lambda, mu) = material.lame();
    let mut stiffness = vec![0.0; WEDGE_DOFS * WEDGE_DOFS];
    let mut nodal_mass = vec![0.0; WEDGE_NODES * WEDGE_NODES];
    let mut volume = 0.0;
    for (xi, eta, zeta, weight) in wedge_gauss_rule() {
        let p = wedge_point(x, xi, eta, zeta);
        let dv = weight * p.jacobian;
        volume += dv;
        for i in 0..WEDGE_NODES {
            let gi = p.gradient[i];
            for j in i..WEDGE_NODES {
                let gj = p.gradient[j];
                let m = material.density * p.shape[i] * p.shape[j] * dv;
                nodal_mass[i * WEDGE_NODES + j] += m;
                let dot = gi[0] * gj[0] + gi[1] * gj[1] + gi[2] * gj[2];
                for a in 0..3 {
                    for b in 0..3 {
                        let mut k = lambda * gi[a] * gj[b] + mu * gi[b] * gj[a];
                        if a == b {
                            k += mu * dot;
                        }
                        stiffness[(3 * i + a) * WEDGE_DOFS + 3 * j + b] += k * dv;
                    }
                }
            }
        }
    }
    // The lower triangles by symmetry.
    for i in 0..WEDGE_NODES {
        for j in 0..i {
            nodal_mass[i * WEDGE_NODES + j] = nodal_mass[j * WEDGE_NODES + i];
        }
    }
    for r in 0..WEDGE_DOFS {
        for c in 0..r {
            if r / 3 != c / 3 {
                stiffness[r * WEDGE_DOFS + c] = stiffness[c * WEDGE_DOFS + r];
            }
        }
    }
    WedgeMatrices {
        stiffness,
        nodal_mass,
        volume,
    }
}

/// The volume of the wedge with node coordinates `x` [m^3] (exact for straight edges).
pub fn wedge_volume(x: &[[f64; 3]; WEDGE_NODES]) -> f64 {
    wedge_gauss_rule()
        .iter()
        .map(|&(xi, eta, zeta, w)| w * wedge_point(x, xi, eta, zeta).jacobian)
        .sum()
}

/// The smallest ratio, over the corners and Gauss points, of the wedge's Jacobian
/// determinant to its mean (volume / reference volume): 1 for an undistorted prism, near
/// 0 for a nearly degenerate element, negative for an inverted one.
pub fn wedge_jacobian_ratio(x: &[[f64; 3]; WEDGE_NODES]) -> f64 {
    // The reference wedge's volume is 1 (half a unit triangle times a length of 2).
    let mean = wedge_volume(x);
    let corners = wedge_node_coordinates();
    wedge_gauss_rule()
        .iter()
        .map(|&(xi, eta, zeta, _)| (xi, eta, zeta))
        .chain(corners[..6].iter().map(|c| (c[0], c[1], c[2])))
        .map(|(xi, eta, zeta)| wedge_point(x, xi, eta, zeta).jacobian / mean)
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, SymmetricEigen};

    /// A distorted wedge with curved edges (mid-edge nodes off the chords).
    fn distorted_wedge() -> [[f64; 3]; WEDGE_NODES] {
        let corners = [
            [0.0, 0.0, 0.0],
            [1.1, 0.1, 0.05],
            [0.2, 0.9, -0.1],
            [0.05, -0.05, 0.8],
            [1.0, 0.15, 0.95],
            [0.1, 1.0, 0.7],
        ];
        let mut x = [[0.0; 3]; WEDGE_NODES];
        x[..6].copy_from_slice(&corners);
        for (m, [a, b]) in WEDGE_EDGES.iter().enumerate() {
            x[6 + m] = [0, 1, 2]
                .map(|d| 0.5 * (x[*a][d] + x[*b][d]) + 0.03 * ((m + d) as f64 - 4.0) / 4.0);
        }
        x
    }

    #[test]
    fn shape_functions_interpolate_the_nodes_and_sum_to_one() {
        let nodes = wedge_node_coordinates();
        for (i, p) in nodes.iter().enumerate() {
            let (n, _) = wedge_shape_functions(p[0], p[1], p[2]);
            for (j, value) in n.iter().enumerate() {
                let expected = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (value - expected).abs() < 1e-14,
                    "N_{j} at node {i}: {value}"
                );
            }
        }
        let (n, dn) = wedge_shape_functions(0.21, 0.33, -0.4);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        for row in dn {
            assert!(row.iter().sum::<f64>().abs() < 1e-13);
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let (xi, eta, zeta) = (0.17, 0.29, 0.31);
        let (_, dn) = wedge_shape_functions(xi, eta, zeta);
        let h = 1e-6;
        let shifts = [[h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, h]];
        for (a, s) in shifts.iter().enumerate() {
            let (plus, _) = wedge_shape_functions(xi + s[0], eta + s[1], zeta + s[2]);
            let (minus, _) = wedge_shape_functions(xi - s[0], eta - s[1], zeta - s[2]);
            for i in 0..WEDGE_NODES {
                let fd = (plus[i] - minus[i]) / (2.0 * h);
                assert!(
                    (fd - dn[a][i]).abs() < 1e-8,
                    "dN_{i}/d{a}: {fd} vs {}",
                    dn[a][i]
                );
            }
        }
    }

    #[test]
    fn volume_and_mass_of_a_straight_prism_are_exact() {
        // Right prism over the triangle (0,0), (0.3,0), (0,0.2), height 0.5: V = 0.015.
        let base = [[0.0, 0.0], [0.3, 0.0], [0.0, 0.2]];
        let mut x = [[0.0; 3]; WEDGE_NODES];
        for k in 0..3 {
            x[k] = [base[k][0], base[k][1], 0.0];
            x[k + 3] = [base[k][0], base[k][1], 0.5];
        }
        for (m, [a, b]) in WEDGE_EDGES.iter().enumerate() {
            x[6 + m] = [0, 1, 2].map(|d| 0.5 * (x[*a][d] + x[*b][d]));
        }
        let material = Material::steel();
        let m = wedge_matrices(&x, &material);
        assert!((m.volume - 0.015).abs() < 1e-15);
        assert!((wedge_volume(&x) - 0.015).abs() < 1e-15);
        let total: f64 = m.nodal_mass.iter().sum();
        assert!((total - material.density * 0.015).abs() < 1e-10 * total);
        assert!((wedge_jacobian_ratio(&x) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_unconstrained_wedge_has_exactly_six_rigid_body_modes() {
        let x = distorted_wedge();
        let m = wedge_matrices(&x, &Material::steel());
        let k = DMatrix::from_row_slice(WEDGE_DOFS, WEDGE_DOFS, &m.stiffness);
        assert!((&k - k.transpose()).amax() < 1e-6 * k.amax());
        let values = SymmetricEigen::new(k.clone()).eigenvalues;
        let mut sorted: Vec<f64> = values.iter().copied().collect();
        sorted.sort_by(f64::total_cmp);
        let scale = sorted[WEDGE_DOFS - 1];
        for (i, v) in sorted.iter().enumerate() {
            if i < 6 {
                assert!(v.abs() < 1e-10 * scale, "eigenvalue {i}: {v:e}");
            } else {
                assert!(*v > 1e-6 * scale, "spurious zero-energy mode {i}: {v:e}");
            }
        }
    }

    #[test]
    fn a_linear_displacement_gives_the_exact_constant_strain_forces() {
        // K u for u linear in x equals the boundary tractions of the constant stress: the
        // internal forces of every node sum to zero and the energy is V sigma : eps / 2.
        let x = distorted_wedge();
        let material = Material::steel();
        let m = wedge_matrices(&x, &material);
        let grad = [
            [1e-3, 2e-4, -3e-4],
            [5e-4, -2e-3, 1e-4],
            [0.0, 7e-4, 1.5e-3],
        ];
        let u: Vec<f64> = (0..WEDGE_DOFS)
            .map(|dof| {
                let (node, a) = (dof / 3, dof % 3);
                (0..3).map(|b| grad[a][b] * x[node][b]).sum()
            })
            .collect();
        let energy: f64 = (0..WEDGE_DOFS)
            .map(|r| {
                (0..WEDGE_DOFS)
                    .map(|c| u[r] * m.stiffness[r * WEDGE_DOFS + c] * u[c])
                    .sum::<f64>()
            })
            .sum::<f64>()
            * 0.5;
        let (lambda, mu) = material.lame();
        let eps = |a: usize, b: usize| 0.5 * (grad[a][b] + grad[b][a]);
        let trace = eps(0, 0) + eps(1, 1) + eps(2, 2);
        let density: f64 = 0.5 * lambda * trace * trace
            + mu * (0..3)
                .flat_map(|a| (0..3).map(move |b| (a, b)))
                .map(|(a, b)| eps(a, b) * eps(a, b))
                .sum::<f64>();
        assert!((energy - density * m.volume).abs() < 1e-10 * energy);
    }
}

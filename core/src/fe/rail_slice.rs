//! The rail slice element (thesis 2.4.3, Eq. 2.38-2.40): a 6-node triangle of the rail
//! cross-section extruded over a slice of length L with linear interpolation along the
//! rail, three displacements per node (lateral u_x, vertical u_y, longitudinal u_z). The
//! strain is eps = B0 u + B1 du/dz (B0 from the in-plane derivatives, B1 the coefficient of
//! the z-derivative); this module integrates the element's cross-section matrices
//!
//! ```text
//! K0 = int B0^T C B0 dA,   K1 = int B0^T C B1 dA,   K2 = int B1^T C B1 dA,   M0 = int rho N^T N dA
//! ```
//!
//! and the consistent integrals of a quadratic boundary edge (the pad layer). The slice
//! model that assembles them, with the pad and the contact, is `crate::track::slice`.

use crate::fe::element::{ElementKind, TRIANGLE_GAUSS_6};
use crate::fe::material::Material;
use crate::fe::mesh::Mesh;

/// Dofs per node: lateral, vertical, longitudinal.
pub const NODE_DOFS: usize = 3;
/// Local dofs of an element (6-node triangle).
pub const ELEMENT_DOFS: usize = NODE_DOFS * ElementKind::Triangle6.nodes();

/// The cross-section integrals of one element, row-major 18 x 18.
pub struct ElementParts {
    pub k0: [f64; ELEMENT_DOFS * ELEMENT_DOFS],
    pub k1: [f64; ELEMENT_DOFS * ELEMENT_DOFS],
    pub k2: [f64; ELEMENT_DOFS * ELEMENT_DOFS],
    pub m0: [f64; ELEMENT_DOFS * ELEMENT_DOFS],
}

/// The cross-section integrals K0, K1, K2, M0 of element `e` (a 6-node triangle; six-point
/// Gauss rule).
pub fn element_parts(mesh: &Mesh, e: usize, material: &Material) -> ElementParts {
    let c = material.elasticity();
    let mut parts = ElementParts {
        k0: [0.0; ELEMENT_DOFS * ELEMENT_DOFS],
        k1: [0.0; ELEMENT_DOFS * ELEMENT_DOFS],
        k2: [0.0; ELEMENT_DOFS * ELEMENT_DOFS],
        m0: [0.0; ELEMENT_DOFS * ELEMENT_DOFS],
    };
    for &(xi, eta, weight) in &TRIANGLE_GAUSS_6 {
        let p = mesh.map_point(e, xi, eta);
        let w = weight * p.jacobian;
        // B0: in-plane derivatives; B1: coefficient of d/dz.
        let mut b0 = [[0.0; ELEMENT_DOFS]; 6];
        let mut b1 = [[0.0; ELEMENT_DOFS]; 6];
        for k in 0..6 {
            let (n, dx, dy) = (p.shape[k], p.d_first[k], p.d_second[k]);
            let (ux, uy, uz) = (3 * k, 3 * k + 1, 3 * k + 2);
            b0[0][ux] = dx;
            b0[1][uy] = dy;
            b0[3][ux] = dy;
            b0[3][uy] = dx;
            b0[4][uz] = dy;
            b0[5][uz] = dx;
            b1[2][uz] = n;
            b1[4][uy] = n;
            b1[5][ux] = n;
        }
        let cb0 = multiply(&c, &b0);
        let cb1 = multiply(&c, &b1);
        for i in 0..ELEMENT_DOFS {
            for j in 0..ELEMENT_DOFS {
                let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
                for r in 0..6 {
                    s0 += b0[r][i] * cb0[r][j];
                    s1 += b0[r][i] * cb1[r][j];
                    s2 += b1[r][i] * cb1[r][j];
                }
                parts.k0[i * ELEMENT_DOFS + j] += w * s0;
                parts.k1[i * ELEMENT_DOFS + j] += w * s1;
                parts.k2[i * ELEMENT_DOFS + j] += w * s2;
            }
        }
        for a in 0..6 {
            for b in 0..6 {
                let m = w * material.density * p.shape[a] * p.shape[b];
                for d in 0..NODE_DOFS {
                    parts.m0[(3 * a + d) * ELEMENT_DOFS + 3 * b + d] += m;
                }
            }
        }
    }
    parts
}

fn multiply(c: &[[f64; 6]; 6], b: &[[f64; ELEMENT_DOFS]; 6]) -> [[f64; ELEMENT_DOFS]; 6] {
    let mut out = [[0.0; ELEMENT_DOFS]; 6];
    for r in 0..6 {
        for k in 0..6 {
            if c[r][k] != 0.0 {
                for j in 0..ELEMENT_DOFS {
                    out[r][j] += c[r][k] * b[k][j];
                }
            }
        }
    }
    out
}

/// Consistent mass-type integrals of a straight 3-node edge of length `length`:
/// int N_i N_j ds and int N_i ds, node order (corner, corner, mid).
pub fn edge_integrals(length: f64) -> ([[f64; 3]; 3], [f64; 3]) {
    let s = length / 30.0;
    (
        [
            [4.0 * s, -s, 2.0 * s],
            [-s, 4.0 * s, 2.0 * s],
            [2.0 * s, 2.0 * s, 16.0 * s],
        ],
        [length / 6.0, length / 6.0, 4.0 * length / 6.0],
    )
}

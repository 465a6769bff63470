//! Axisymmetric solid elements with a circumferential Fourier harmonic (thesis 3.5.2.2,
//! Eq. 3.4-3.9: the SOLID273-type "general axisymmetric" element): 8-node quadrilaterals
//! and 6-node triangles in the (axial, radial) section plane, three displacements per
//! node.
//!
//! For harmonic n the displacement field is
//! u_r = U_r(r, z) cos(n theta), u_theta = U_theta(r, z) sin(n theta),
//! u_z = U_z(r, z) cos(n theta), and the strains (engineering shear)
//!
//! ```text
//! e_r  = U_r,r                 e_z  = U_z,z                 e_t = (U_r + n U_t) / r
//! g_rz = U_r,z + U_z,r         g_rt = U_t,r - (U_t + n U_r) / r
//! g_zt = U_t,z - n U_z / r
//! ```
//!
//! times cos or sin. Integrating over theta gives a factor 2 pi for n = 0 and pi for
//! n >= 1 (then each mode exists twice, with cos and sin exchanged). The n = 0 matrices
//! contain both the axisymmetric (U_r, U_z) and the torsional (U_theta) motions, which
//! decouple. Node coordinates follow the outline convention: `[axial z, radial r]`.
//! Degrees of freedom are numbered `3 node + {0: U_r, 1: U_theta, 2: U_z}`.

use crate::fe::element::MAX_NODES;
use crate::fe::material::Material;
use crate::fe::mesh::Mesh;
use std::f64::consts::PI;

/// Circumferential integral of cos^2 (or sin^2) for harmonic n.
pub fn circumferential_factor(harmonic: u32) -> f64 {
    if harmonic == 0 { 2.0 * PI } else { PI }
}

/// Displacement components per node: U_r, U_theta, U_z.
pub const NODE_DOFS: usize = 3;

/// Largest number of element dofs (the largest element, three components per node).
pub const MAX_ELEMENT_DOFS: usize = NODE_DOFS * MAX_NODES;

/// A square element matrix of `dofs` rows, row-major in the first `dofs * dofs` entries.
pub type ElementMatrix = [f64; MAX_ELEMENT_DOFS * MAX_ELEMENT_DOFS];

/// The harmonic-independent parts of an element's matrices. The strain-displacement
/// matrix is linear in the harmonic, B = B0 + n B1, so for harmonic n
/// `K_n = c_n (K0 + n K1 + n^2 K2)` and `M_n = c_n M` with `c_n` the circumferential
/// factor: the parts are integrated once per mesh and serve every harmonic.
#[derive(Clone, Debug)]
pub struct ElementParts {
    /// Element dofs: 18 for a 6-node triangle, 24 for an 8-node quadrilateral.
    pub dofs: usize,
    /// B0^T D B0, (B0^T D B1 + B1^T D B0), B1^T D B1 and the mass, without `c_n`
    /// (`dofs x dofs`, row-major).
    pub k0: ElementMatrix,
    pub k1: ElementMatrix,
    pub k2: ElementMatrix,
    pub m: ElementMatrix,
}

impl ElementParts {
    /// Zero matrices of `dofs` rows.
    pub fn zeros(dofs: usize) -> Self {
        let zero = [0.0; MAX_ELEMENT_DOFS * MAX_ELEMENT_DOFS];
        Self {
            dofs,
            k0: zero,
            k1: zero,
            k2: zero,
            m: zero,
        }
    }

    /// Stiffness and mass of harmonic `harmonic` (`dofs x dofs`, row-major).
    pub fn matrices(&self, harmonic: u32) -> (Vec<f64>, Vec<f64>) {
        let n = f64::from(harmonic);
        let c = circumferential_factor(harmonic);
        let size = self.dofs * self.dofs;
        let k = (0..size)
            .map(|i| c * (self.k0[i] + n * self.k1[i] + n * n * self.k2[i]))
            .collect();
        let m = (0..size).map(|i| c * self.m[i]).collect();
        (k, m)
    }
}

/// The harmonic-independent matrices of element `e` (the element kind's Gauss rule: six
/// points on a triangle, 3 x 3 on a quadrilateral).
///
/// With the strains written out (module documentation), every entry of a 3 x 3 node
/// block (a, c) of K0, K1, K2 is a combination of seven integrals over the element of
/// products of nodal functions, r dA included: dr_a dr_c, dz_a dz_c, n_a n_c (n = N / r),
/// dr_a dz_c, dr_a n_c, dz_a n_c and N_a N_c (the mass). These are summed over the Gauss
/// points first, node pair by node pair, and combined with the Lame constants after. For
/// U = (U_r, U_theta, U_z) with A = int dr dr, Z = int dz dz, R = int n n, X_ac = int
/// dr_a dz_c, P_ac = int dr_a n_c, Q_ac = int dz_a n_c, L = lambda + 2 mu:
///
/// ```text
/// K0_ac(r, r) = L A + lambda (P_ac + P_ca) + L R + mu Z
/// K0_ac(r, z) = lambda (X_ac + Q_ca) + mu X_ca
/// K0_ac(t, t) = mu (A - P_ac - P_ca + R + Z)
/// K0_ac(z, r) = lambda (X_ca + Q_ac) + mu X_ac
/// K0_ac(z, z) = L Z + mu A
/// K1_ac(r, t) = lambda P_ac - mu P_ca + (L + mu) R
/// K1_ac(t, r) = lambda P_ca - mu P_ac + (L + mu) R
/// K1_ac(t, z) = lambda Q_ca - mu Q_ac
/// K1_ac(z, t) = lambda Q_ac - mu Q_ca
/// K2_ac       = diag(mu R, L R, mu R)
/// ```
///
/// (r, t, z: the U_r, U_theta, U_z dofs of nodes a and c; all other entries zero; the
/// tests check this against the products of the strain-displacement matrices).
pub fn element_parts(mesh: &Mesh, e: usize, material: &Material) -> ElementParts {
    let kind = mesh.elements[e].kind();
    let nodes = kind.nodes();
    let dofs = 3 * nodes;
    // Integrals of products, [a * nodes + c].
    const PAIRS: usize = MAX_NODES * MAX_NODES;
    let mut dr_dr = [0.0; PAIRS];
    let mut dz_dz = [0.0; PAIRS];
    let mut n_n = [0.0; PAIRS];
    let mut dr_dz = [0.0; PAIRS];
    let mut dr_n = [0.0; PAIRS];
    let mut dz_n = [0.0; PAIRS];
    let mut shape_shape = [0.0; PAIRS];
    for &(xi, eta, weight) in kind.gauss_rule() {
        // Node coordinates are [z, r]: the first derivative is d/dz, the second d/dr.
        let mapped = mesh.map_point(e, xi, eta);
        let (shape, dz, dr) = (mapped.shape, mapped.d_first, mapped.d_second);
        let r = mapped.point[1];
        let w = weight * mapped.jacobian.abs() * r;
        let over_r: [f64; MAX_NODES] = std::array::from_fn(|a| shape[a] / r);
        for a in 0..nodes {
            let (wdr, wdz, wn, wshape) = (w * dr[a], w * dz[a], w * over_r[a], w * shape[a]);
            for c in 0..nodes {
                let k = a * nodes + c;
                dr_dr[k] += wdr * dr[c];
                dz_dz[k] += wdz * dz[c];
                n_n[k] += wn * over_r[c];
                dr_dz[k] += wdr * dz[c];
                dr_n[k] += wdr * over_r[c];
                dz_n[k] += wdz * over_r[c];
                shape_shape[k] += wshape * shape[c];
            }
        }
    }
    let (lambda, mu) = material.lame();
    let l = lambda + 2.0 * mu;
    let mut parts = ElementParts::zeros(dofs);
    for a in 0..nodes {
        for c in 0..nodes {
            let (ac, ca) = (a * nodes + c, c * nodes + a);
            let (big_a, z, rr) = (dr_dr[ac], dz_dz[ac], n_n[ac]);
            let (x_ac, x_ca) = (dr_dz[ac], dr_dz[ca]);
            let (p_ac, p_ca) = (dr_n[ac], dr_n[ca]);
            let (q_ac, q_ca) = (dz_n[ac], dz_n[ca]);
            // Entry (local dof i of node a, local dof j of node c).
            let at = |i: usize, j: usize| (3 * a + i) * dofs + 3 * c + j;
            parts.k0[at(0, 0)] = l * big_a + lambda * (p_ac + p_ca) + l * rr + mu * z;
            parts.k0[at(0, 2)] = lambda * (x_ac + q_ca) + mu * x_ca;
            parts.k0[at(1, 1)] = mu * (big_a - p_ac - p_ca + rr + z);
            parts.k0[at(2, 0)] = lambda * (x_ca + q_ac) + mu * x_ac;
            parts.k0[at(2, 2)] = l * z + mu * big_a;
            parts.k1[at(0, 1)] = lambda * p_ac - mu * p_ca + (l + mu) * rr;
            parts.k1[at(1, 0)] = lambda * p_ca - mu * p_ac + (l + mu) * rr;
            parts.k1[at(1, 2)] = lambda * q_ca - mu * q_ac;
            parts.k1[at(2, 1)] = lambda * q_ac - mu * q_ca;
            parts.k2[at(0, 0)] = mu * rr;
            parts.k2[at(1, 1)] = l * rr;
            parts.k2[at(2, 2)] = mu * rr;
            let mass = material.density * shape_shape[ac];
            for i in 0..3 {
                parts.m[at(i, i)] = mass;
            }
        }
    }
    parts
}

/// Stiffness and consistent mass (`dofs x dofs`, row-major) of element `e` for harmonic
/// `n`.
pub fn element_matrices(
    mesh: &Mesh,
    e: usize,
    material: &Material,
    harmonic: u32,
) -> (Vec<f64>, Vec<f64>) {
    element_parts(mesh, e, material).matrices(harmonic)
}

/// Sparse matrix entries (row, column, value); duplicates are to be summed.
pub type Triplets = Vec<(usize, usize, f64)>;

/// Global stiffness and mass as triplets.
pub fn assemble_triplets(mesh: &Mesh, material: &Material, harmonic: u32) -> (Triplets, Triplets) {
    let mut k_triplets = Vec::with_capacity(mesh.elements.len() * 324);
    let mut m_triplets = Vec::with_capacity(mesh.elements.len() * 324);
    for e in 0..mesh.elements.len() {
        let (k, m) = element_matrices(mesh, e, material, harmonic);
        let dofs = mesh.element_dofs(e, 3);
        let size = dofs.len();
        for i in 0..size {
            for j in 0..size {
                let (kij, mij) = (k[i * size + j], m[i * size + j]);
                if kij != 0.0 {
                    k_triplets.push((dofs[i], dofs[j], kij));
                }
                if mij != 0.0 {
                    m_triplets.push((dofs[i], dofs[j], mij));
                }
            }
        }
    }
    (k_triplets, m_triplets)
}

/// Natural frequencies [Hz] of harmonic `harmonic` with the given degrees of freedom held,
/// by a dense generalized eigen-solution (Cholesky of M, symmetric eigenvalues): the
/// reference solver for small meshes and tests, ascending.
pub fn dense_frequencies(
    mesh: &Mesh,
    material: &Material,
    harmonic: u32,
    fixed: &[bool],
) -> Vec<f64> {
    use nalgebra::DMatrix;
    let total = 3 * mesh.nodes.len();
    let free: Vec<usize> = (0..total).filter(|&d| !fixed[d]).collect();
    let mut position = vec![usize::MAX; total];
    for (i, &d) in free.iter().enumerate() {
        position[d] = i;
    }
    let (kt, mt) = assemble_triplets(mesh, material, harmonic);
    let size = free.len();
    let mut k = DMatrix::<f64>::zeros(size, size);
    let mut m = DMatrix::<f64>::zeros(size, size);
    for (triplets, target) in [(&kt, &mut k), (&mt, &mut m)] {
        for &(i, j, v) in triplets {
            let (pi, pj) = (position[i], position[j]);
            if pi != usize::MAX && pj != usize::MAX {
                target[(pi, pj)] += v;
            }
        }
    }
    // Harmonic n >= 1 at r > 0 leaves no zero-mass dof; M is positive definite.
    let l = m
        .cholesky()
        .expect("the consistent mass matrix is positive definite")
        .l();
    let l_inv = l.clone().try_inverse().expect("invertible Cholesky factor");
    let c = &l_inv * k * l_inv.transpose();
    let c = 0.5 * (&c + c.transpose());
    let mut eigen: Vec<f64> = c.symmetric_eigenvalues().iter().copied().collect();
    eigen.sort_by(f64::total_cmp);
    eigen
        .into_iter()
        .map(|lambda| lambda.max(0.0).sqrt() / (2.0 * PI))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::element::MappedPoint;
    use crate::geometry::Outline;
    use crate::mesh::{ElementShape, MeshOptions, mesh_outline};

    /// Strain-displacement matrices at a mapped point of an element with `nodes` nodes:
    /// B = B0 + n B1 gives the strains (e_r, e_z, e_t, g_rz, g_rt, g_zt) of harmonic n from
    /// the element's `3 nodes` dofs (columns beyond are zero).
    fn strain_matrices(
        mapped: &MappedPoint,
        nodes: usize,
    ) -> ([[f64; MAX_ELEMENT_DOFS]; 6], [[f64; MAX_ELEMENT_DOFS]; 6]) {
        let (shape, dz, dr) = (mapped.shape, mapped.d_first, mapped.d_second);
        let r = mapped.point[1];
        let mut b0 = [[0.0; MAX_ELEMENT_DOFS]; 6];
        let mut b1 = [[0.0; MAX_ELEMENT_DOFS]; 6];
        for a in 0..nodes {
            let (ur, ut, uz) = (3 * a, 3 * a + 1, 3 * a + 2);
            let nr = shape[a] / r;
            b0[0][ur] = dr[a];
            b0[1][uz] = dz[a];
            b0[2][ur] = nr;
            b1[2][ut] = nr;
            b0[3][ur] = dz[a];
            b0[3][uz] = dr[a];
            b0[4][ut] = dr[a] - nr;
            b1[4][ur] = -nr;
            b0[5][ut] = dz[a];
            b1[5][uz] = -nr;
        }
        (b0, b1)
    }

    /// The harmonic-independent matrices of element `e` (the element kind's Gauss rule: six
    /// points on a triangle, 3 x 3 on a quadrilateral).
    fn element_parts_by_strain_matrices(
        mesh: &Mesh,
        e: usize,
        material: &Material,
    ) -> ElementParts {
        let d = material.elasticity();
        let kind = mesh.elements[e].kind();
        let nodes = kind.nodes();
        let dofs = 3 * nodes;
        let mut parts = ElementParts::zeros(dofs);
        for &(xi, eta, weight) in kind.gauss_rule() {
            // Node coordinates are [z, r]: the first derivative is d/dz, the second d/dr.
            let mapped = mesh.map_point(e, xi, eta);
            let (shape, r, det) = (mapped.shape, mapped.point[1], mapped.jacobian);
            let w = weight * det.abs() * r;
            let (b0, b1) = strain_matrices(&mapped, nodes);
            // D B, column by column over the (at most three) nonzero strain rows of each
            // column of B; the terms are summed in the same order as over all six rows.
            let product = |b: &[[f64; MAX_ELEMENT_DOFS]; 6]| {
                let mut db = [[0.0; MAX_ELEMENT_DOFS]; 6];
                for j in 0..dofs {
                    for q in 0..6 {
                        let bqj = b[q][j];
                        if bqj != 0.0 {
                            for (row, d_row) in db.iter_mut().zip(&d) {
                                row[j] += d_row[q] * bqj;
                            }
                        }
                    }
                }
                db
            };
            let (db0, db1) = (product(&b0), product(&b1));
            // Each column of B0 has at most three nonzero rows and each of B1 one: the sums
            // over strain components run over those only, and over the upper triangle (the
            // three parts are symmetric; the lower one is mirrored below).
            for i in 0..dofs {
                let mut column0 = [(0, 0.0); 6];
                let mut count0 = 0;
                let mut column1 = [(0, 0.0); 6];
                let mut count1 = 0;
                for q in 0..6 {
                    if b0[q][i] != 0.0 {
                        column0[count0] = (q, b0[q][i]);
                        count0 += 1;
                    }
                    if b1[q][i] != 0.0 {
                        column1[count1] = (q, b1[q][i]);
                        count1 += 1;
                    }
                }
                for j in i..dofs {
                    let mut s00 = 0.0;
                    let mut s01 = 0.0;
                    let mut s10 = 0.0;
                    let mut s11 = 0.0;
                    for &(q, b) in &column0[..count0] {
                        s00 += b * db0[q][j];
                        s01 += b * db1[q][j];
                    }
                    for &(q, b) in &column1[..count1] {
                        s10 += b * db0[q][j];
                        s11 += b * db1[q][j];
                    }
                    parts.k0[i * dofs + j] += w * s00;
                    parts.k1[i * dofs + j] += w * (s01 + s10);
                    parts.k2[i * dofs + j] += w * s11;
                }
            }
            for a in 0..nodes {
                for c in 0..nodes {
                    let mass = w * material.density * shape[a] * shape[c];
                    for dof in 0..3 {
                        parts.m[(3 * a + dof) * dofs + 3 * c + dof] += mass;
                    }
                }
            }
        }
        for part in [&mut parts.k0, &mut parts.k1, &mut parts.k2] {
            mirror_upper_triangle(part, dofs);
        }
        parts
    }

    /// Copies the upper triangle of a square `size x size` row-major matrix into its lower one.
    fn mirror_upper_triangle(matrix: &mut [f64], size: usize) {
        for i in 1..size {
            for j in 0..i {
                matrix[i * size + j] = matrix[j * size + i];
            }
        }
    }

    /// The element matrices from the seven product integrals equal the Gauss sums of
    /// B^T D B and N^T N over the strain-displacement matrices, entry by entry, on curved
    /// triangles and quadrilaterals of a wheel mesh.
    #[test]
    fn product_integrals_equal_the_strain_matrix_products() {
        let section = crate::wheel::WheelTemplate::default()
            .build(&crate::wheel::WheelGenes::REFERENCE)
            .unwrap();
        let mesh = mesh_outline(
            &section.outline,
            &MeshOptions {
                max_element_size: 0.014,
                shape: ElementShape::Quadrilateral,
                ..MeshOptions::default()
            },
        )
        .unwrap();
        let material = Material::steel();
        let kinds: std::collections::HashSet<usize> =
            mesh.elements.iter().map(|el| el.len()).collect();
        assert_eq!(kinds.len(), 2, "both kinds of element are checked");
        for e in 0..mesh.elements.len() {
            let (ours, oracle) = (
                element_parts(&mesh, e, &material),
                element_parts_by_strain_matrices(&mesh, e, &material),
            );
            assert_eq!(ours.dofs, oracle.dofs);
            let size = ours.dofs * ours.dofs;
            for (name, a, b) in [
                ("K0", &ours.k0, &oracle.k0),
                ("K1", &ours.k1, &oracle.k1),
                ("K2", &ours.k2, &oracle.k2),
                ("M", &ours.m, &oracle.m),
            ] {
                let scale = b[..size].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for k in 0..size {
                    assert!(
                        (a[k] - b[k]).abs() <= 1e-12 * scale,
                        "element {e} {name}[{k}]: {} vs {}",
                        a[k],
                        b[k]
                    );
                }
            }
        }
    }

    fn rectangle_mesh(z0: f64, z1: f64, r0: f64, r1: f64, h: f64, shape: ElementShape) -> Mesh {
        let outline =
            Outline::parse(&format!("{z0} {r0}\n{z1} {r0}\n{z1} {r1}\n{z0} {r1}\n")).unwrap();
        mesh_outline(
            &outline,
            &MeshOptions {
                max_element_size: h,
                shape,
                ..MeshOptions::default()
            },
        )
        .unwrap()
    }

    const SHAPES: [ElementShape; 2] = [ElementShape::Triangle, ElementShape::Quadrilateral];

    #[test]
    fn mass_and_volume_are_exact() {
        // Hollow cylinder: volume pi (r1^2 - r0^2) L, for n = 0 the mass matrix sums to
        // 3 rho V (one rigid translation per direction).
        let (r0, r1, len) = (0.1, 0.3, 0.05);
        for shape in SHAPES {
            let mesh = rectangle_mesh(0.0, len, r0, r1, 0.02, shape);
            let material = Material::steel();
            let (_, mt) = assemble_triplets(&mesh, &material, 0);
            let total: f64 = mt.iter().map(|t| t.2).sum();
            let volume = PI * (r1 * r1 - r0 * r0) * len;
            assert!(
                (total / (3.0 * material.density * volume) - 1.0).abs() < 1e-12,
                "{shape:?}"
            );
        }
    }

    #[test]
    fn free_ring_has_rigid_body_modes_at_zero_frequency() {
        for shape in SHAPES {
            let mesh = rectangle_mesh(0.0, 0.04, 0.2, 0.23, 0.01, shape);
            let free = vec![false; 3 * mesh.nodes.len()];
            let material = Material::steel();
            // n = 0: axial translation and rotation about the axis; n = 1: lateral
            // translation and rotation about a diameter. Flexible modes are above 100 Hz.
            for n in [0, 1] {
                let f = dense_frequencies(&mesh, &material, n, &free);
                assert!(
                    f[0] < 1e-3 * f[2] && f[1] < 1e-3 * f[2],
                    "{shape:?}, n = {n}: {:?}",
                    &f[..3]
                );
                assert!(f[2] > 100.0, "{shape:?}, n = {n}: {:?}", &f[..3]);
            }
            let f = dense_frequencies(&mesh, &material, 2, &free);
            assert!(
                f[0] > 10.0,
                "{shape:?}: no rigid mode for n = 2: {:?}",
                &f[..2]
            );
        }
    }

    #[test]
    fn thin_ring_in_plane_flexure_matches_the_closed_form() {
        // Ring of mean radius R, radial thickness t, axial width 4 t (so out-of-plane modes
        // lie higher): omega_n = sqrt(E I / (rho A R^4)) n (n^2 - 1) / sqrt(n^2 + 1),
        // I = w t^3 / 12 (Blevins, ring in-plane flexure).
        let (radius, t, w) = (0.5, 0.01, 0.04);
        for shape in SHAPES {
            let mesh = rectangle_mesh(0.0, w, radius - t / 2.0, radius + t / 2.0, 0.005, shape);
            let material = Material::steel();
            let free = vec![false; 3 * mesh.nodes.len()];
            let i = w * t.powi(3) / 12.0;
            let area = w * t;
            for n in [2u32, 3, 4] {
                let nf = f64::from(n);
                let exact = (material.youngs_modulus * i
                    / (material.density * area * radius.powi(4)))
                .sqrt()
                    * nf
                    * (nf * nf - 1.0)
                    / (nf * nf + 1.0).sqrt()
                    / (2.0 * PI);
                let f = dense_frequencies(&mesh, &material, n, &free);
                let error = f[0] / exact - 1.0;
                eprintln!(
                    "| {shape:?} | {n} | {:.4} | {exact:.4} | {:+.3} % | {} dof |",
                    f[0],
                    100.0 * error,
                    3 * mesh.nodes.len()
                );
                assert!(
                    error.abs() < 0.01,
                    "{shape:?}, n = {n}: {} Hz vs {exact} Hz",
                    f[0]
                );
            }
        }
    }
}

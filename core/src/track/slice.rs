//! The rail slice model (thesis 2.4.3, Eq. 2.38-2.40): the rail cross-section meshed with
//! 6-node triangles, each extruded over a slice of length L with linear interpolation along
//! the rail, u(x, y, z) = sum_i N_i(x, y) (l_L(z) u_iL + l_R(z) u_iR), l_L = 1 - z / L,
//! l_R = z / L (the element of `crate::fe::rail_slice`). Three displacements per node:
//! lateral u_x, vertical u_y, longitudinal u_z; the outline convention is x lateral, y
//! vertical with the foot at y = 0.
//!
//! The assembled cross-section integrals K0, K1, K2 and M0 of the elements
//! give the slice's left/right blocks exactly (the z-integrals of l_a l_b, l_a l_b', l_a' l_b'):
//!
//! ```text
//! D_LL = L/3 K0 - (K1 + K1^T)/2 + K2/L - w^2 L/3 M0       D_RR = same with +(K1 + K1^T)/2
//! D_LR = L/6 K0 + (K1 - K1^T)/2 - K2/L - w^2 L/6 M0       D_RL = D_LR^T
//! ```
//!
//! K1 couples only in-plane ("symmetric", S: u_x, u_y) with longitudinal ("antisymmetric",
//! A: u_z) dofs, which is what makes Eq. 2.46-2.47 hold. The pad is a continuous layer under
//! the foot (y = 0): per unit length of rail a spring of stiffness k'_p spread uniformly over
//! the foot width, connecting the foot's bottom surface to the sleeper (consistent edge
//! integrals of the quadratic boundary edges).

use crate::fe::material::Material;
use crate::fe::rail_slice::{ELEMENT_DOFS, edge_integrals, element_parts};
use crate::geometry::{Outline, SurfacePoint};
use crate::mesh::{Mesh, MeshError, MeshOptions, mesh_outline};
use crate::numerics::sparse::{SparseError, SymmetricPattern};

pub use crate::fe::rail_slice::NODE_DOFS;

/// Foot-bottom tolerance relative to the rail height.
const FOOT_TOLERANCE: f64 = 1e-6;
/// Mass coefficient [1/s^2] that removes the rigid motions from a static in-plane solve.
const REGULARISATION: f64 = 400.0;

/// Direction of a foundation layer or a force: vertical (u_y) or lateral (u_x).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Vertical,
    Lateral,
}

impl Direction {
    pub const BOTH: [Direction; 2] = [Direction::Vertical, Direction::Lateral];

    /// The dof index within a node.
    pub fn node_dof(self) -> usize {
        match self {
            Direction::Vertical => 1,
            Direction::Lateral => 0,
        }
    }
}

/// Why a rail slice could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SliceError {
    #[error("rail mesh: {0}")]
    Mesh(#[from] MeshError),
    #[error("rail matrices: {0}")]
    Sparse(#[from] SparseError),
    #[error("the rail outline has no flat foot at y = 0 for the pad (found {0} foot edges)")]
    NoFoot(usize),
    #[error("no boundary point of the rail at x = {x} to apply the wheel contact")]
    NoContact { x: f64 },
}

/// Cross-section matrices of the rail on one sparse pattern (all 3 dofs of every node).
pub struct RailSlice {
    pub mesh: Mesh,
    pub pattern: SymmetricPattern,
    /// K0, K2, M0 and the symmetric part K1 + K1^T (S-A blocks only).
    pub k0: Vec<f64>,
    pub k2: Vec<f64>,
    pub m0: Vec<f64>,
    pub k1_sym: Vec<f64>,
    /// The skew part K1 - K1^T stored symmetrically: its S-A block as is and the A-S block
    /// as the transpose of the S-A block (the true A-S block is minus that).
    pub k1_skew: Vec<f64>,
    /// Pad coupling per unit pad stiffness (k'_p = 1 N/m^2) and unit length, for the vertical
    /// and the lateral pad: foot-foot matrix (1/w) int N N^T ds on the pattern, and the
    /// distribution (1/w) int N ds (sums to 1) as a vector over all dofs.
    pub pad_matrix: [Vec<f64>; 2],
    pub pad_distribution: [Vec<f64>; 2],
    /// Foot width w [m] under the pad.
    pub foot_width: f64,
    /// Nodal weights (global node, shape-function value) of the contact point.
    pub contact: Vec<(usize, f64)>,
    /// Boundary edges `[corner, mid-side, corner]`, counter-clockwise around the section.
    pub boundary: Vec<[usize; 3]>,
}

impl RailSlice {
    /// Meshes `outline` with elements of at most `max_element_size` and integrates the
    /// cross-section matrices; the contact is the topmost boundary point at `contact_x`.
    pub fn new(
        outline: &Outline,
        max_element_size: f64,
        material: &Material,
        contact_x: f64,
    ) -> Result<Self, SliceError> {
        let mesh = mesh_outline(
            outline,
            &MeshOptions {
                max_element_size,
                // A symmetric rail's mesh stays nearly mirror-symmetric (cross receptance
                // 60 dB below the direct ones); the improvement pass would not keep that.
                improve: false,
                ..MeshOptions::default()
            },
        )?;
        mesh.check(0.2)?;
        let nodes = mesh.nodes.len();
        let free: Vec<Option<usize>> = (0..nodes * NODE_DOFS).map(Some).collect();
        let pattern = SymmetricPattern::new(
            mesh.elements.len(),
            |e| mesh.element_dofs(e, NODE_DOFS),
            &free,
        )?;
        let mut k0 = pattern.zeros();
        let mut k2 = pattern.zeros();
        let mut m0 = pattern.zeros();
        let mut k1_sym = pattern.zeros();
        let mut k1_skew = pattern.zeros();
        for e in 0..mesh.elements.len() {
            let parts = element_parts(&mesh, e, material);
            pattern.add_element(
                [&mut k0, &mut k2, &mut m0],
                e,
                [&parts.k0, &parts.k2, &parts.m0],
            );
            let mut sym = [0.0; ELEMENT_DOFS * ELEMENT_DOFS];
            let mut skew = [0.0; ELEMENT_DOFS * ELEMENT_DOFS];
            for i in 0..ELEMENT_DOFS {
                for j in 0..ELEMENT_DOFS {
                    let (a, b) = (
                        parts.k1[i * ELEMENT_DOFS + j],
                        parts.k1[j * ELEMENT_DOFS + i],
                    );
                    sym[i * ELEMENT_DOFS + j] = a + b;
                    // S-A entry (i in-plane, j longitudinal): a - b; mirrored for A-S.
                    skew[i * ELEMENT_DOFS + j] = match (is_longitudinal(i), is_longitudinal(j)) {
                        (false, true) => a - b,
                        (true, false) => b - a,
                        _ => 0.0,
                    };
                }
            }
            pattern.add_element([&mut k1_sym, &mut k1_skew], e, [&sym, &skew]);
        }
        let boundary = mesh.boundary_edges();
        let (pad_matrix, pad_distribution, foot_width) = pad_layer(&mesh, &pattern, &boundary)?;
        let contact = contact_weights(&mesh, &boundary, contact_x)?;
        Ok(Self {
            mesh,
            pattern,
            k0,
            k2,
            m0,
            k1_sym,
            k1_skew,
            pad_matrix,
            pad_distribution,
            foot_width,
            contact,
            boundary,
        })
    }

    /// Number of dofs of one face of the slice.
    pub fn face_dofs(&self) -> usize {
        self.mesh.nodes.len() * NODE_DOFS
    }

    /// The load vector of a unit force in `direction` spread over the section in
    /// proportion to its mass (the consistent load of a uniform acceleration): its
    /// resultant acts at the centroid, and its product with a displacement is the
    /// mass-weighted mean displacement in `direction`.
    pub fn section_load(&self, direction: Direction) -> Vec<f64> {
        let n = self.face_dofs();
        let mut uniform = vec![0.0; n];
        for node in 0..self.mesh.nodes.len() {
            uniform[NODE_DOFS * node + direction.node_dof()] = 1.0;
        }
        let mut load = vec![0.0; n];
        self.pattern.multiply(&self.m0, &uniform, &mut load);
        let total: f64 = load.iter().sum();
        load.iter().map(|f| f / total).collect()
    }

    /// The load vector of a unit torque about the centroid spread over the section in
    /// proportion to its mass and its distance from the centroid (the consistent load of a
    /// uniform angular acceleration). Its product with a displacement is the rotation of
    /// the rigid in-plane motion nearest to it in the mass-weighted least-squares sense
    /// (translations are orthogonal to it), counter-clockwise positive.
    pub fn twist_load(&self) -> Vec<f64> {
        let centroid = self.centroid();
        let mut rotation = vec![0.0; self.face_dofs()];
        for (node, p) in self.mesh.nodes.iter().enumerate() {
            rotation[NODE_DOFS * node + Direction::Lateral.node_dof()] = -(p[1] - centroid[1]);
            rotation[NODE_DOFS * node + Direction::Vertical.node_dof()] = p[0] - centroid[0];
        }
        let mut load = vec![0.0; rotation.len()];
        self.pattern.multiply(&self.m0, &rotation, &mut load);
        let inertia: f64 = load.iter().zip(&rotation).map(|(f, r)| f * r).sum();
        load.iter().map(|f| f / inertia).collect()
    }

    /// The vertical pad's twist restraint per unit pad stiffness, (1 / w) int (x - x_f)^2 ds
    /// over the foot (x_f its centre) [m^2]: k'_p times this resists a rigid rotation of the
    /// foot; w^2 / 12 for one flat foot.
    pub fn pad_twist_lever(&self) -> f64 {
        let across = self.across_foot();
        let mut pressed = vec![0.0; self.face_dofs()];
        self.pattern
            .multiply(&self.pad_matrix[0], &across, &mut pressed);
        pressed.iter().zip(&across).map(|(p, x)| p * x).sum()
    }

    /// The in-plane flexibility of the section between the pad and the rest of the rail
    /// in twist [rad per N m/m], the part of the twist restraint a rigid-section beam
    /// leaves out: a couple per unit length applied by the vertical pad (pressure linear
    /// across the foot) and balanced by a mass-proportional torque (a uniform angular
    /// acceleration) rotates the foot's bottom by this much per unit couple relative to
    /// the section's least-squares rotation. Static plane strain (the slice at zero
    /// wavenumber); zero for a rigid section. In series with k'_p times
    /// [`Self::pad_twist_lever`] it gives the twist restraint of a rigid-section beam.
    pub fn foot_twist_flexibility(&self) -> Result<f64, SliceError> {
        // The pressure of a unit couple, (x - x_f) / (w lever), as a load: the pad matrix
        // times (x - x_f) / lever. The same vector reads the foot's rotation from a
        // displacement, as the twist load reads the section's.
        let lever = self.pad_twist_lever();
        let across = self.across_foot();
        let mut foot = vec![0.0; self.face_dofs()];
        self.pattern
            .multiply(&self.pad_matrix[0], &across, &mut foot);
        // The self-equilibrated load; its product with the displacement is the relative
        // rotation. A mass term far below the section's first in-plane resonance removes
        // the rigid motions.
        let load: Vec<f64> = foot
            .iter()
            .zip(self.twist_load())
            .map(|(f, t)| f / lever - t)
            .collect();
        let regularised: Vec<f64> = self
            .k0
            .iter()
            .zip(&self.m0)
            .map(|(k, m)| k + REGULARISATION * m)
            .collect();
        let cholesky = self
            .pattern
            .factorize(&self.pattern.analyse()?, &regularised)?;
        let mut displacement = load.clone();
        cholesky.solve_in_place(&mut displacement);
        Ok(load.iter().zip(&displacement).map(|(f, u)| f * u).sum())
    }

    /// The vertical displacement field x - x_f (a unit rigid rotation about the foot's
    /// centre, vertical dofs only).
    fn across_foot(&self) -> Vec<f64> {
        let vertical = Direction::Vertical.node_dof();
        let centre: f64 = self
            .mesh
            .nodes
            .iter()
            .enumerate()
            .map(|(node, p)| self.pad_distribution[0][NODE_DOFS * node + vertical] * p[0])
            .sum();
        let mut across = vec![0.0; self.face_dofs()];
        for (node, p) in self.mesh.nodes.iter().enumerate() {
            across[NODE_DOFS * node + vertical] = p[0] - centre;
        }
        across
    }

    /// The centroid (x, y) of the section's mass [m].
    pub fn centroid(&self) -> [f64; 2] {
        [Direction::Lateral, Direction::Vertical].map(|direction| {
            let weights = self.section_load(direction);
            let along = direction.node_dof();
            (0..self.mesh.nodes.len())
                .map(|node| weights[NODE_DOFS * node + along] * self.mesh.nodes[node][along])
                .sum()
        })
    }

    /// Height of the contact point [m].
    pub fn contact_height(&self) -> f64 {
        self.contact
            .iter()
            .map(|&(node, weight)| weight * self.mesh.nodes[node][1])
            .sum()
    }

    /// The contact-point load vector for a unit force in `direction`.
    pub fn contact_load(&self, direction: Direction) -> Vec<f64> {
        let mut f = vec![0.0; self.face_dofs()];
        for &(node, weight) in &self.contact {
            f[NODE_DOFS * node + direction.node_dof()] += weight;
        }
        f
    }
}

/// Two-point Gauss rule on [-1, 1].
const EDGE_GAUSS: [f64; 2] = [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8];

impl RailSlice {
    /// Quadrature points of the section's surface, counter-clockwise and about `spacing`
    /// apart (two-point Gauss on equal parts of every quadratic boundary edge), and for
    /// each the nodes and shape-function values that interpolate the displacement.
    pub fn surface(&self, spacing: f64) -> (Vec<SurfacePoint>, Vec<[(usize, f64); 3]>) {
        let mut points = Vec::new();
        let mut weights = Vec::new();
        for &[a, m, b] in &self.ordered_boundary() {
            let chord = {
                let (p, q) = (self.mesh.nodes[a], self.mesh.nodes[b]);
                (p[0] - q[0]).hypot(p[1] - q[1])
            };
            let pieces = ((chord / (2.0 * spacing)).ceil() as usize).max(1);
            let half_width = 1.0 / pieces as f64;
            for (piece, gauss) in (0..pieces).flat_map(|p| EDGE_GAUSS.map(|g| (p, g))) {
                let xi = -1.0 + half_width * (2.0 * piece as f64 + 1.0 + gauss);
                let shape = [0.5 * xi * (xi - 1.0), 1.0 - xi * xi, 0.5 * xi * (xi + 1.0)];
                let slope = [xi - 0.5, -2.0 * xi, xi + 0.5];
                let (mut position, mut tangent) = ([0.0; 2], [0.0; 2]);
                for (k, node) in [a, m, b].into_iter().enumerate() {
                    for d in 0..2 {
                        position[d] += shape[k] * self.mesh.nodes[node][d];
                        tangent[d] += slope[k] * self.mesh.nodes[node][d];
                    }
                }
                let length = tangent[0].hypot(tangent[1]);
                // Counter-clockwise boundary: the outward normal is the tangent turned right.
                points.push(SurfacePoint {
                    position,
                    normal: [tangent[1] / length, -tangent[0] / length],
                    weight: length * half_width,
                });
                weights.push([(a, shape[0]), (m, shape[1]), (b, shape[2])]);
            }
        }
        (points, weights)
    }

    /// The boundary edges in order around the section, starting anywhere.
    fn ordered_boundary(&self) -> Vec<[usize; 3]> {
        let mut next: std::collections::HashMap<usize, [usize; 3]> =
            self.boundary.iter().map(|e| (e[0], *e)).collect();
        let mut ordered = Vec::with_capacity(self.boundary.len());
        let Some(&first) = self.boundary.first() else {
            return ordered;
        };
        let mut edge = first;
        while let Some(e) = next.remove(&edge[0]) {
            ordered.push(e);
            match next.get(&e[2]) {
                Some(&n) => edge = n,
                None => break,
            }
        }
        // Any edge not on the first loop (there is one loop for a simply connected section).
        ordered.extend(next.into_values());
        ordered
    }
}

/// Whether local or global dof `d` is a longitudinal (antisymmetric) one.
pub fn is_longitudinal(d: usize) -> bool {
    d % NODE_DOFS == 2
}

type PadLayer = ([Vec<f64>; 2], [Vec<f64>; 2], f64);

/// Pad matrices on the foot's bottom edges (both corners at y = 0).
fn pad_layer(
    mesh: &Mesh,
    pattern: &SymmetricPattern,
    boundary: &[[usize; 3]],
) -> Result<PadLayer, SliceError> {
    let height = mesh.nodes.iter().map(|n| n[1]).fold(0.0, f64::max);
    let on_foot = |n: usize| mesh.nodes[n][1].abs() <= FOOT_TOLERANCE * height;
    let foot: Vec<&[usize; 3]> = boundary
        .iter()
        .filter(|edge| on_foot(edge[0]) && on_foot(edge[2]))
        .collect();
    let foot_width: f64 = foot
        .iter()
        .map(|edge| (mesh.nodes[edge[0]][0] - mesh.nodes[edge[2]][0]).abs())
        .sum();
    if foot.is_empty() || foot_width <= 0.0 {
        return Err(SliceError::NoFoot(foot.len()));
    }
    let dofs = mesh.nodes.len() * NODE_DOFS;
    let mut matrices = [pattern.zeros(), pattern.zeros()];
    let mut distributions = [vec![0.0; dofs], vec![0.0; dofs]];
    for &&[a, m, b] in &foot {
        let edge = [a, b, m];
        let length = (mesh.nodes[a][0] - mesh.nodes[b][0]).abs();
        let (nn, n) = edge_integrals(length);
        // The edge's nodes belong to one element: find it to scatter through the pattern.
        let element = mesh
            .elements
            .iter()
            .position(|el| edge.iter().all(|v| el.contains(v)))
            .expect("a boundary edge belongs to an element");
        let local: Vec<usize> = edge
            .iter()
            .map(|v| mesh.elements[element].iter().position(|n| n == v).unwrap())
            .collect();
        for (slot, direction) in Direction::BOTH.iter().enumerate() {
            let d = direction.node_dof();
            let mut block = [0.0; ELEMENT_DOFS * ELEMENT_DOFS];
            for a in 0..3 {
                for b in 0..3 {
                    block[(3 * local[a] + d) * ELEMENT_DOFS + 3 * local[b] + d] =
                        nn[a][b] / foot_width;
                }
                distributions[slot][NODE_DOFS * edge[a] + d] += n[a] / foot_width;
            }
            pattern.add_element([&mut matrices[slot]], element, [&block]);
        }
    }
    Ok((matrices, distributions, foot_width))
}

/// Shape-function weights of the topmost boundary point at lateral position `x`.
fn contact_weights(
    mesh: &Mesh,
    boundary: &[[usize; 3]],
    x: f64,
) -> Result<Vec<(usize, f64)>, SliceError> {
    let mut best: Option<(f64, Vec<(usize, f64)>)> = None;
    for &[first, mid, last] in boundary {
        let edge = [first, last, mid];
        let (a, b) = (mesh.nodes[first], mesh.nodes[last]);
        let (lo, hi) = (a[0].min(b[0]), a[0].max(b[0]));
        if x < lo || x > hi || hi - lo <= 0.0 {
            continue;
        }
        // Parameter along the edge from corner a (-1) to corner b (+1).
        let xi = 2.0 * (x - a[0]) / (b[0] - a[0]) - 1.0;
        let weights = [0.5 * xi * (xi - 1.0), 0.5 * xi * (xi + 1.0), 1.0 - xi * xi];
        let y: f64 = (0..3).map(|i| weights[i] * mesh.nodes[edge[i]][1]).sum();
        if best.as_ref().is_none_or(|(top, _)| y > *top) {
            best = Some((
                y,
                (0..3)
                    .map(|i| (edge[i], weights[i]))
                    .filter(|&(_, w)| w != 0.0)
                    .collect(),
            ));
        }
    }
    best.map(|(_, w)| w).ok_or(SliceError::NoContact { x })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::rail_profile::RailProfile;

    fn steel() -> Material {
        Material {
            youngs_modulus: 2.1e11,
            poisson_ratio: 0.3,
            density: 7850.0,
        }
    }

    fn slice() -> RailSlice {
        RailSlice::new(
            &RailProfile::uic54().outline().unwrap(),
            0.01,
            &steel(),
            0.0,
        )
        .unwrap()
    }

    fn quadratic_form(pattern: &SymmetricPattern, values: &[f64], x: &[f64]) -> f64 {
        let mut y = vec![0.0; x.len()];
        pattern.multiply(values, x, &mut y);
        x.iter().zip(&y).map(|(a, b)| a * b).sum()
    }

    #[test]
    fn mass_is_the_section_mass_in_every_direction() {
        let s = slice();
        let area = RailProfile::uic54().outline().unwrap().properties().area;
        for d in 0..3 {
            let unit: Vec<f64> = (0..s.face_dofs())
                .map(|i| if i % 3 == d { 1.0 } else { 0.0 })
                .collect();
            let m = quadratic_form(&s.pattern, &s.m0, &unit);
            assert!((m / (7850.0 * area) - 1.0).abs() < 1e-4, "{d}: {m}");
        }
    }

    #[test]
    fn cross_section_stiffness_matches_beam_theory() {
        // u_z = y - y_c (a uniform curvature with the cross-section held in its plane):
        // K2 gives (lambda + 2 mu) I_x, i.e. E I_x (1 - nu) / ((1 + nu) (1 - 2 nu)).
        let s = slice();
        let constrained = 0.7 / (1.3 * 0.4);
        let props = RailProfile::uic54().outline().unwrap().properties();
        let unit: Vec<f64> = (0..s.face_dofs())
            .map(|i| {
                if i % 3 == 2 {
                    s.mesh.nodes[i / 3][1] - props.centroid_y
                } else {
                    0.0
                }
            })
            .collect();
        let ei = quadratic_form(&s.pattern, &s.k2, &unit);
        assert!(
            (ei / (constrained * 2.1e11 * props.second_moment_x) - 1.0).abs() < 1e-3,
            "{ei}"
        );
        // Rigid in-plane translations and the longitudinal translation store no energy in K0.
        for d in 0..3 {
            let unit: Vec<f64> = (0..s.face_dofs())
                .map(|i| if i % 3 == d { 1.0 } else { 0.0 })
                .collect();
            assert!(quadratic_form(&s.pattern, &s.k0, &unit).abs() < 1e-9 * 2.1e11);
        }
    }

    #[test]
    fn pad_and_contact_weights_sum_to_one() {
        let s = slice();
        assert!((s.foot_width - 0.136).abs() < 2e-3, "{}", s.foot_width);
        for d in 0..2 {
            let total: f64 = s.pad_distribution[d].iter().sum();
            assert!((total - 1.0).abs() < 1e-12);
        }
        let total: f64 = s.contact.iter().map(|c| c.1).sum();
        assert!((total - 1.0).abs() < 1e-12);
        // One flat foot centred on x = 0: (1 / w) int x^2 ds = w^2 / 12.
        let lever = s.foot_width * s.foot_width / 12.0;
        assert!((s.pad_twist_lever() / lever - 1.0).abs() < 1e-12);
        let top = s.mesh.nodes[s.contact[0].0][1];
        assert!((top - 0.159).abs() < 1e-9);
    }

    #[test]
    fn foot_twist_flexibility_converges_with_the_mesh() {
        // 10 mm (the deformable model's default) against 5 and 3.5 mm.
        let outline = RailProfile::uic54().outline().unwrap();
        let at = |h: f64| {
            RailSlice::new(&outline, h, &steel(), 0.0)
                .unwrap()
                .foot_twist_flexibility()
                .unwrap()
        };
        let (coarse, fine, finest) = (at(0.01), at(0.005), at(0.0035));
        assert!(coarse > 0.0);
        assert!((coarse / finest - 1.0).abs() < 0.005 && (fine / finest - 1.0).abs() < 0.001);
    }
}

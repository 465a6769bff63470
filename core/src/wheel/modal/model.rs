//! The wheel model of the modal analysis (thesis 3.5.2.2): the mesh of the section, its
//! constraints (bore clamped), the harmonic-independent global matrices K0, K1, K2 and M
//! (Eq. 3.4-3.9, assembled once for every harmonic) with their sparsity pattern and
//! symbolic Cholesky factorization, the identification probes, and static solves of load
//! cases per harmonic on the factorizations of the modal analysis.

use super::probes::{BoundaryProbe, inner_face_probe, nearest_boundary_probe};
use super::sweep::Factorizations;
use super::{ModalError, ModalOptions, StageTimings};
use crate::fe::axisymmetric::element_parts;
use crate::fe::material::Material;
use crate::mesh::{Mesh, MeshOptions, mesh_outline};
use crate::numerics::sparse::{
    Cholesky, CholeskyAnalysis, NodalMatrix, SparseError, SymmetricPattern, order_free_dofs,
    recycle_storage, recycled_storage,
};
use crate::wheel::section::WheelSection;
use std::f64::consts::PI;
use std::time::Instant;

/// The inner face is read at `FACE_SAMPLES - 1` radii evenly between the bore and the
/// inner tyre radius (nodal circles, 3.6.3).
pub(crate) const FACE_SAMPLES: u32 = 96;

/// Everything about a section that does not depend on the harmonic: mesh, constraints,
/// sparsity pattern and symbolic factorization, harmonic-independent global matrices,
/// probe points.
pub struct WheelModel {
    pub(super) section: WheelSection,
    pub(super) material: Material,
    pub(super) options: ModalOptions,
    pub(super) mesh: Mesh,
    /// Free index of each global dof (`None`: clamped).
    pub(super) free: Vec<Option<usize>>,
    pub(super) pattern: SymmetricPattern,
    pub(super) analysis: CholeskyAnalysis,
    /// Global K0, K1, K2 and M without the circumferential factor.
    pub(super) k_parts: [Vec<f64>; 3],
    pub(super) mass: Vec<f64>,
    /// The same mass as the scalar node matrix (one copy per displacement component), for
    /// the products of the eigen-solver.
    pub(super) nodal_mass: NodalMatrix,
    pub(super) ring_probes: [BoundaryProbe; 6],
    pub(super) contact_probe: BoundaryProbe,
    /// Inner-face probes from the bore to the inner tyre radius, for nodal circles.
    pub(super) face_probes: Vec<BoundaryProbe>,
    /// Nodes of the tyre (r >= inner tyre radius), for the mode class.
    pub(super) tyre_nodes: Vec<usize>,
    pub(super) timings: StageTimings,
    /// Spectral shift of the factorizations (0 with a clamped bore).
    pub(super) shift: f64,
}

/// Shift [rad^2/s^2] of a model that may have rigid-body modes (unclamped, or other
/// supports): below every eigenvalue, so K - shift M is positive definite; the lowest wheel
/// modes stay well separated. A clamped bore makes K itself positive definite: shift 0, and
/// the factorization of K then serves the static load cases directly.
const UNSUPPORTED_SHIFT: f64 = -(2.0 * PI * 10.0) * (2.0 * PI * 10.0);

impl WheelModel {
    /// Meshes the section and assembles the harmonic-independent matrices; the bore is
    /// clamped when the options say so.
    pub fn new(
        section: &WheelSection,
        material: &Material,
        options: &ModalOptions,
    ) -> Result<Self, ModalError> {
        let bore = section.bore_radius + 1e-9 * section.wheel_radius.max(1.0);
        let clamp = options.clamp_bore;
        let mut model =
            Self::with_constraints(section, material, options, |[_, r]| [clamp && r <= bore; 3])?;
        if clamp {
            model.shift = 0.0;
        }
        Ok(model)
    }

    /// As [`Self::new`] with other supports: `fixed([z, r])` says which of the node's
    /// (U_r, U_theta, U_z) are held (validation cases such as a symmetry plane).
    pub fn with_constraints(
        section: &WheelSection,
        material: &Material,
        options: &ModalOptions,
        fixed: impl Fn([f64; 2]) -> [bool; 3],
    ) -> Result<Self, ModalError> {
        options
            .validate()
            .map_err(|e| ModalError::Options(e.within("modal")))?;
        section
            .validate()
            .map_err(|e| ModalError::Section(e.to_string()))?;
        let mut timings = StageTimings::default();
        let start = Instant::now();
        let mesh = mesh_outline(
            &section.outline,
            &MeshOptions {
                max_element_size: options.max_element_size,
                min_angle_deg: options.min_angle_deg,
                improve: true,
                shape: options.element_shape,
            },
        )?;
        timings.mesh = start.elapsed();
        let start = Instant::now();
        let tolerance = 1e-9 * section.wheel_radius.max(1.0);
        let mut free = Vec::with_capacity(3 * mesh.nodes.len());
        let mut next = 0;
        for node in &mesh.nodes {
            for held in fixed(*node) {
                if held {
                    free.push(None);
                } else {
                    free.push(Some(next));
                    next += 1;
                }
            }
        }
        // Free dofs numbered in a fill-reducing order, so the factorizations and solves
        // of every harmonic work on the matrices as assembled.
        order_free_dofs(mesh.nodes.len(), 3, &mesh.elements, &mut free)?;
        let pattern =
            SymmetricPattern::new(mesh.elements.len(), |e| mesh.element_dofs(e, 3), &free)?;
        let mut k_parts = [pattern.zeros(), pattern.zeros(), pattern.zeros()];
        let mut mass = pattern.zeros();
        let mut scalar_masses = Vec::with_capacity(mesh.elements.len());
        for e in 0..mesh.elements.len() {
            let parts = element_parts(&mesh, e, material);
            let [k0, k1, k2] = &mut k_parts;
            let size = parts.dofs * parts.dofs;
            pattern.add_element(
                [k0, k1, k2, &mut mass],
                e,
                [
                    &parts.k0[..size],
                    &parts.k1[..size],
                    &parts.k2[..size],
                    &parts.m[..size],
                ],
            );
            // The radial component's block: the same for the other two.
            let nodes = parts.dofs / 3;
            scalar_masses.push(
                (0..nodes * nodes)
                    .map(|k| parts.m[3 * (k / nodes) * parts.dofs + 3 * (k % nodes)])
                    .collect::<Vec<f64>>(),
            );
        }
        let nodal_mass = NodalMatrix::new(
            mesh.nodes.len(),
            3,
            mesh.elements.len(),
            |e| mesh.elements[e].to_vec(),
            |e| scalar_masses[e].clone(),
            &free,
        );
        timings.assembly = start.elapsed();
        let start = Instant::now();
        let analysis = pattern.analyse_in_given_order()?;
        timings.factorization = start.elapsed();
        let start = Instant::now();
        let edges = mesh.boundary_edges();
        let mut ring_probes = Vec::with_capacity(6);
        for (j, &radius) in section.ring_radii[..6].iter().enumerate() {
            let probe = inner_face_probe(&mesh, &edges, radius).ok_or_else(|| {
                ModalError::Section(format!(
                    "ring radius r{} = {radius} m does not cross the section's boundary",
                    j + 1
                ))
            })?;
            ring_probes.push(probe);
        }
        let ring_probes: [BoundaryProbe; 6] = ring_probes.try_into().expect("six rings");
        let contact_probe = nearest_boundary_probe(&mesh, &edges, section.contact_point);
        let (r0, r1) = (section.bore_radius, section.inner_tyre_radius);
        let face_probes = (1..FACE_SAMPLES)
            .filter_map(|k| {
                let radius = r0 + (r1 - r0) * f64::from(k) / f64::from(FACE_SAMPLES);
                inner_face_probe(&mesh, &edges, radius)
            })
            .collect();
        let tyre_nodes = (0..mesh.nodes.len())
            .filter(|&i| mesh.nodes[i][1] >= section.inner_tyre_radius - tolerance)
            .collect();
        timings.identification = start.elapsed();
        Ok(Self {
            section: section.clone(),
            material: *material,
            options: options.clone(),
            mesh,
            free,
            pattern,
            analysis,
            k_parts,
            mass,
            nodal_mass,
            ring_probes,
            contact_probe,
            face_probes,
            tyre_nodes,
            timings,
            shift: UNSUPPORTED_SHIFT,
        })
    }

    /// The section the model was built from.
    pub fn section(&self) -> &WheelSection {
        &self.section
    }

    /// The material of the elements.
    pub fn material(&self) -> &Material {
        &self.material
    }

    /// The options the model was built with.
    pub fn options(&self) -> &ModalOptions {
        &self.options
    }

    /// The mesh of the section.
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Whether global dof `dof` (`3 node + {U_r, U_theta, U_z}`) is held by a support.
    pub fn is_held(&self, dof: usize) -> bool {
        self.free[dof].is_none()
    }

    /// Times of the model's stages (mesh, assembly, symbolic factorization, probes).
    pub fn timings(&self) -> StageTimings {
        self.timings
    }

    /// Number of free degrees of freedom.
    pub fn dofs(&self) -> usize {
        self.pattern.dim()
    }

    /// Stored entries of the Cholesky factor of the shifted stiffness.
    pub fn factor_nonzeros(&self) -> usize {
        self.analysis.factor_nonzeros()
    }

    /// Stored entries of the lower triangle of K (and of M).
    pub fn nonzeros(&self) -> usize {
        self.pattern.nnz()
    }

    /// The entries of `c_n (K_n - shift M)` on the pattern (the circumferential factor c_n
    /// scales both matrices, see `HarmonicPencil`).
    pub(super) fn shifted_stiffness(&self, harmonic: u32, shift: f64) -> Vec<f64> {
        let n = f64::from(harmonic);
        self.combination(harmonic, n, n * n, shift)
    }

    /// The entries of `c_n (K0 + a K1 + b K2 - shift M)` on the pattern, in recycled
    /// storage (to be recycled again once factorized).
    pub(super) fn combination(&self, harmonic: u32, a: f64, b: f64, shift: f64) -> Vec<f64> {
        let c = crate::fe::axisymmetric::circumferential_factor(harmonic);
        let mut values = recycled_storage(self.mass.len());
        for (p, value) in values.iter_mut().enumerate() {
            *value = c
                * (self.k_parts[0][p] + a * self.k_parts[1][p] + b * self.k_parts[2][p]
                    - shift * self.mass[p]);
        }
        values
    }

    /// Factorizes matrix values on the pattern, then recycles their storage.
    pub(super) fn factorize(&self, values: Vec<f64>) -> Result<Cholesky, SparseError> {
        let factor = self.pattern.factorize(&self.analysis, &values);
        recycle_storage(values);
        factor
    }

    /// Static displacements of harmonic `harmonic` for the load columns `loads` (full
    /// dof vectors, column after column; the generalised forces of the cos family, see
    /// `crate::wheel::fatigue`), returned as full dof vectors (clamped dofs zero). Uses
    /// the factorization of the modal analysis, of K itself for a clamped bore; for other
    /// supports it is `A = K - sigma M` with sigma < 0 and the iteration
    /// `u <- A^-1 (f - sigma M u)` converges by the factor |sigma| / (lambda_1 - sigma)
    /// per step.
    pub fn static_displacements(
        &self,
        factors: &mut Factorizations,
        harmonic: u32,
        loads: &[Vec<f64>],
    ) -> Result<Vec<Vec<f64>>, ModalError> {
        let index = harmonic as usize;
        if factors.solvers.len() <= index {
            factors.solvers.resize_with(index + 1, || None);
        }
        if factors.solvers[index].is_none() {
            factors.solvers[index] = Some(self.harmonic_solver(harmonic)?.0);
        }
        let solver = factors.solvers[index].as_ref().expect("factorized above");
        let dim = self.dofs();
        let columns = loads.len();
        // All load columns together: the triangular solves handle several at once.
        let mut f = vec![0.0; dim * columns];
        for (c, load) in loads.iter().enumerate() {
            for (d, slot) in self.free.iter().enumerate() {
                if let Some(i) = slot {
                    f[c * dim + i] = load[d];
                }
            }
        }
        let mut u = f.clone();
        solver.factor.solve_in_place(&mut u);
        let mut mu = vec![0.0; dim];
        let iterations = if self.shift == 0.0 { 0 } else { 60 };
        for _ in 0..iterations {
            let mut next = f.clone();
            for c in 0..columns {
                self.nodal_mass
                    .multiply(solver.mass_scale, &u[c * dim..(c + 1) * dim], &mut mu);
                for (x, m) in next[c * dim..(c + 1) * dim].iter_mut().zip(&mu) {
                    *x -= self.shift * m;
                }
            }
            solver.factor.solve_in_place(&mut next);
            let change = next
                .iter()
                .zip(&u)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let size = next.iter().map(|a| a * a).sum::<f64>().sqrt();
            u = next;
            if change <= 1e-11 * size {
                break;
            }
        }
        let results = (0..columns)
            .map(|c| {
                let mut full = vec![0.0; self.free.len()];
                for (d, slot) in self.free.iter().enumerate() {
                    if let Some(i) = slot {
                        full[d] = u[c * dim + i];
                    }
                }
                full
            })
            .collect();
        Ok(results)
    }

    /// The full (unconstrained) stiffness of harmonic `harmonic` times `u`, for reactions:
    /// `K u - f` at the clamped dofs. Only entries between free dofs are stored, so this
    /// assembles the element contributions directly.
    pub fn full_stiffness_product(&self, harmonic: u32, u: &[f64]) -> Vec<f64> {
        let mut y = vec![0.0; u.len()];
        for e in 0..self.mesh.elements.len() {
            let (k, _) = crate::fe::axisymmetric::element_parts(&self.mesh, e, &self.material)
                .matrices(harmonic);
            let dofs = self.mesh.element_dofs(e, 3);
            let size = dofs.len();
            for i in 0..size {
                let mut sum = 0.0;
                for j in 0..size {
                    sum += k[i * size + j] * u[dofs[j]];
                }
                y[dofs[i]] += sum;
            }
        }
        y
    }
}

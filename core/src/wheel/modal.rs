//! Modal analysis of an axisymmetric wheel section (thesis 3.5.2.2) and the modal
//! identification of 3.6: mesh, harmonic-independent assembly, per harmonic n = 0..N one
//! sparse Cholesky factorization of the shifted stiffness and a shift-invert Lanczos
//! solve, then for each mode the number of nodal diameters n (the harmonic itself), of
//! nodal circles m (sign changes of the axial amplitude along the inner web face, 3.6.3),
//! the class (axial, radial or circumferential from the tyre's motion), the damping of
//! Eq. 3.19 and the mass-normalised amplitudes at the ring radii (3.6.1) and at the
//! contact point, with the rotation of Eq. 3.18 (3.6.2).
//!
//! Amplitudes are those of the section at the angle where the mode's cos(n theta)
//! distribution peaks: for n >= 1 each mode exists twice (cos and sin, the same
//! frequency) and the pair is counted twice in mode numbers, as a 3D analysis does.
//! Modes are normalised to unit modal mass over the full 3D wheel.

use crate::axisymmetric::{Material, element_parts};
use crate::mesh::{ElementShape, Mesh, MeshError, MeshOptions, mesh_outline};
use crate::numerics::lanczos::{
    Lanczos, LanczosError, LanczosOptions, RitzEstimates, ShiftedPencil,
};
use crate::numerics::sparse::{
    Cholesky, CholeskyAnalysis, NodalMatrix, SparseError, SymmetricPattern, order_free_dofs,
    recycle_storage, recycled_storage,
};
use crate::wheel::section::WheelSection;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::time::{Duration, Instant};
use thiserror::Error;

/// Which modes to extract.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ModeSelection {
    /// The lowest `count` modes, each n >= 1 mode counted twice (N_m, 4.4: 48); a pair
    /// that straddles the count is kept whole.
    Lowest { count: usize },
    /// Every mode below a frequency [Hz].
    Below { frequency_hz: f64 },
}

/// Modal damping ratios of Eq. 3.19 by number of nodal diameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModalDamping {
    /// n = 0 (thesis: 1e-3).
    pub zero_diameters: f64,
    /// n = 1 (thesis: 1e-2).
    pub one_diameter: f64,
    /// n >= 2 (thesis: 1e-4).
    pub more_diameters: f64,
}

impl Default for ModalDamping {
    fn default() -> Self {
        Self {
            zero_diameters: 1e-3,
            one_diameter: 1e-2,
            more_diameters: 1e-4,
        }
    }
}

impl ModalDamping {
    pub fn ratio(&self, harmonic: u32) -> f64 {
        match harmonic {
            0 => self.zero_diameters,
            1 => self.one_diameter,
            _ => self.more_diameters,
        }
    }
}

/// Options of the modal analysis; defaults are the thesis's (3.3.2, 4.4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModalOptions {
    /// Largest element size h [m] (7 mm).
    pub max_element_size: f64,
    /// Smallest triangle angle the mesher aims for [degrees].
    pub min_angle_deg: f64,
    /// The elements: "quadrilateral" (8-node quadrilaterals as the thesis's SOLID273,
    /// 6-node triangles where none fits; the default) or "triangle" (6-node triangles).
    pub element_shape: ElementShape,
    /// Harmonics 0..=max_harmonic are analysed (n_f = 12).
    pub max_harmonic: u32,
    pub modes: ModeSelection,
    pub damping: ModalDamping,
    /// Axial amplitudes below this fraction of the face's largest motion are zero when
    /// nodal circles are counted (tol_err of 3.6.3).
    pub nodal_tolerance: f64,
    /// Clamp the bore (3.5.2.2); unclamped only for checks.
    pub clamp_bore: bool,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            max_element_size: 0.007,
            min_angle_deg: 25.0,
            element_shape: ElementShape::Quadrilateral,
            max_harmonic: 12,
            modes: ModeSelection::Lowest { count: 48 },
            damping: ModalDamping::default(),
            nodal_tolerance: 0.05,
            clamp_bore: true,
        }
    }
}

impl ModalOptions {
    /// Checks ranges; errors name the field.
    pub fn validate(&self) -> Result<(), String> {
        let h = self.max_element_size;
        if !(h.is_finite() && (1e-4..=0.1).contains(&h)) {
            return Err(format!(
                "modal.max_element_size = {h}: must be a length in [0.0001, 0.1] m"
            ));
        }
        if !(self.min_angle_deg.is_finite() && (0.0..=30.0).contains(&self.min_angle_deg)) {
            return Err(format!(
                "modal.min_angle_deg = {}: must be in [0, 30] degrees",
                self.min_angle_deg
            ));
        }
        if self.max_harmonic > 64 {
            return Err(format!(
                "modal.max_harmonic = {}: must be in [0, 64]",
                self.max_harmonic
            ));
        }
        match self.modes {
            ModeSelection::Lowest { count } if !(1..=1000).contains(&count) => {
                return Err(format!(
                    "modal.modes.lowest.count = {count}: must be in [1, 1000]"
                ));
            }
            ModeSelection::Below { frequency_hz }
                if !(frequency_hz.is_finite() && frequency_hz > 0.0 && frequency_hz <= 1e5) =>
            {
                return Err(format!(
                    "modal.modes.below.frequency_hz = {frequency_hz}: must be in (0, 100000] Hz"
                ));
            }
            _ => {}
        }
        for (field, value) in [
            ("zero_diameters", self.damping.zero_diameters),
            ("one_diameter", self.damping.one_diameter),
            ("more_diameters", self.damping.more_diameters),
        ] {
            if !(value.is_finite() && (0.0..1.0).contains(&value)) {
                return Err(format!(
                    "modal.damping.{field} = {value}: must be a damping ratio in [0, 1)"
                ));
            }
        }
        if !(self.nodal_tolerance.is_finite() && (0.0..1.0).contains(&self.nodal_tolerance)) {
            return Err(format!(
                "modal.nodal_tolerance = {}: must be in [0, 1)",
                self.nodal_tolerance
            ));
        }
        Ok(())
    }
}

/// Dominant motion of the tyre in a mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModeClass {
    Axial,
    Radial,
    Circumferential,
}

impl ModeClass {
    pub fn name(self) -> &'static str {
        match self {
            Self::Axial => "axial",
            Self::Radial => "radial",
            Self::Circumferential => "circumferential",
        }
    }
}

/// Mass-normalised amplitudes at the contact point [m/sqrt(kg)] and the rotation about
/// the circumferential axis [rad/sqrt(kg)] (Eq. 3.18: d u_radial / d z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactAmplitudes {
    pub radial: f64,
    pub axial: f64,
    pub circumferential: f64,
    pub rotation: f64,
}

/// One identified mode (for n >= 1, one of a pair).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mode {
    /// 1-based mode number counting n >= 1 modes twice (of the first of the pair).
    pub number: usize,
    /// Nodal diameters n (the harmonic).
    pub nodal_diameters: u32,
    /// Nodal circles m.
    pub nodal_circles: usize,
    pub class: ModeClass,
    pub frequency_hz: f64,
    pub damping_ratio: f64,
    /// 2 for n >= 1 (cos and sin twins), 1 for n = 0.
    pub multiplicity: usize,
    pub contact: ContactAmplitudes,
    /// Axial amplitudes on the inner face at the ring radii r1..r6 [m/sqrt(kg)].
    pub rings: [f64; 6],
}

/// Time spent per stage.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StageTimings {
    pub mesh: Duration,
    pub assembly: Duration,
    pub factorization: Duration,
    pub eigensolve: Duration,
    pub identification: Duration,
}

impl StageTimings {
    pub fn total(&self) -> Duration {
        self.mesh + self.assembly + self.factorization + self.eigensolve + self.identification
    }
}

/// Why a modal analysis failed.
#[derive(Debug, Error)]
pub enum ModalError {
    #[error("{0}")]
    Options(String),
    #[error("meshing the section failed: {0}")]
    Mesh(#[from] MeshError),
    #[error("sparse solver: {0}")]
    Sparse(#[from] SparseError),
    #[error("eigen-solver, harmonic {harmonic}: {source}")]
    Eigen { harmonic: u32, source: LanczosError },
    #[error("{0}")]
    Section(String),
}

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
        let [ca, cm, cb] = edge.map(|i| mesh.nodes[i][axis]);
        // x(s) = cm + s (cb - ca) / 2 + s^2 (ca + cb - 2 cm) / 2 = value.
        let (a, b, c) = (0.5 * (ca + cb - 2.0 * cm), 0.5 * (cb - ca), cm - value);
        let mut roots = Vec::with_capacity(2);
        if a.abs() < 1e-14 * (ca.abs() + cb.abs()) {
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
        for s in roots {
            if (-1.0 - 1e-9..=1.0 + 1e-9).contains(&s) {
                found.push(probe_on_edge(mesh, edge, s.clamp(-1.0, 1.0)));
            }
        }
    }
    found
}

/// The point of the inner (smallest z) face at radius `radius`.
fn inner_face_probe(mesh: &Mesh, edges: &[[usize; 3]], radius: f64) -> Option<BoundaryProbe> {
    boundary_crossings(mesh, edges, 1, radius)
        .into_iter()
        .min_by(|a, b| a.point.0.total_cmp(&b.point.0))
}

/// The boundary point nearest to `target`.
fn nearest_boundary_probe(mesh: &Mesh, edges: &[[usize; 3]], target: (f64, f64)) -> BoundaryProbe {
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

/// Everything about a section that does not depend on the harmonic: mesh, constraints,
/// sparsity pattern and symbolic factorization, harmonic-independent global matrices,
/// probe points.
pub struct WheelModel {
    pub section: WheelSection,
    pub material: Material,
    pub options: ModalOptions,
    pub mesh: Mesh,
    /// Free index of each global dof (`None`: clamped).
    pub free: Vec<Option<usize>>,
    pattern: SymmetricPattern,
    analysis: CholeskyAnalysis,
    /// Global K0, K1, K2 and M without the circumferential factor.
    k_parts: [Vec<f64>; 3],
    mass: Vec<f64>,
    /// The same mass as the scalar node matrix (one copy per displacement component), for
    /// the products of the eigen-solver.
    nodal_mass: NodalMatrix,
    pub ring_probes: [BoundaryProbe; 6],
    pub contact_probe: BoundaryProbe,
    /// Inner-face probes from the bore to the inner tyre radius, for nodal circles.
    pub face_probes: Vec<BoundaryProbe>,
    /// Nodes of the tyre (r >= inner tyre radius), for the mode class.
    pub tyre_nodes: Vec<usize>,
    pub timings: StageTimings,
    /// Spectral shift of the factorizations (0 with a clamped bore).
    shift: f64,
}

/// The modes of one harmonic.
#[derive(Clone, Debug)]
pub struct HarmonicModes {
    pub harmonic: u32,
    /// Eigenvalues omega^2 [rad^2/s^2], ascending.
    pub eigenvalues: Vec<f64>,
    /// Mass-normalised section amplitudes, `3 * node + {U_r, U_theta, U_z}` over all nodes
    /// (clamped dofs zero).
    pub shapes: Vec<Vec<f64>>,
}

/// Result of a modal analysis.
#[derive(Clone, Debug)]
pub struct ModalSolution {
    /// Identified modes, ascending in frequency.
    pub modes: Vec<Mode>,
    /// Section shape of each entry of `modes` (same order).
    pub shapes: Vec<Vec<f64>>,
    pub timings: StageTimings,
    /// Lanczos steps (shifted solves) in all.
    pub solves: usize,
    /// Numeric factorizations: one per harmonic with modes, plus the definiteness tests.
    pub factorizations: usize,
    /// Harmonics shown to have no mode below the cut without an eigen-solve: their
    /// `K_n - cut M` is positive definite (tested one by one, or several at once through
    /// the tangent bound of `definite_through`).
    pub harmonics_without_modes: Vec<u32>,
}

/// Factorized harmonics of a wheel model, kept after the modal analysis so static load
/// cases (the fatigue check) reuse them.
pub struct Factorizations {
    solvers: Vec<Option<HarmonicSolver>>,
}

/// Relative Ritz residual of the estimates that decide which modes lie below the cut.
const ESTIMATE_TOLERANCE: f64 = 1e-3;

/// A factorized harmonic and its resumable Lanczos run.
struct HarmonicSolver {
    harmonic: u32,
    factor: Cholesky,
    /// The circumferential factor c_n of the harmonic's mass.
    mass_scale: f64,
    lanczos: Lanczos,
}

impl HarmonicSolver {
    /// The pencil and the Lanczos run, borrowed together.
    fn parts<'a>(&'a mut self, mass: &'a NodalMatrix) -> (HarmonicPencil<'a>, &'a mut Lanczos) {
        (
            HarmonicPencil {
                factor: &self.factor,
                mass,
                mass_scale: self.mass_scale,
            },
            &mut self.lanczos,
        )
    }
}

/// The shifted pencil of one harmonic: solves with its factorization, products with the
/// nodal mass.
struct HarmonicPencil<'a> {
    factor: &'a Cholesky,
    mass: &'a NodalMatrix,
    mass_scale: f64,
}

impl ShiftedPencil for HarmonicPencil<'_> {
    fn dim(&self) -> usize {
        self.factor.dim()
    }
    fn solve(&self, x: &mut [f64]) {
        self.factor.solve_in_place(x);
    }
    fn mass(&self, x: &[f64], y: &mut [f64]) {
        self.mass.multiply(self.mass_scale, x, y);
    }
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
        options.validate().map_err(ModalError::Options)?;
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
        let samples = 96;
        let face_probes = (1..samples)
            .filter_map(|k| {
                let radius = r0 + (r1 - r0) * f64::from(k) / f64::from(samples);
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
    fn shifted_stiffness(&self, harmonic: u32, shift: f64) -> Vec<f64> {
        let n = f64::from(harmonic);
        self.combination(harmonic, n, n * n, shift)
    }

    /// The entries of `c_n (K0 + a K1 + b K2 - shift M)` on the pattern, in recycled
    /// storage (to be recycled again once factorized).
    fn combination(&self, harmonic: u32, a: f64, b: f64, shift: f64) -> Vec<f64> {
        let c = crate::axisymmetric::circumferential_factor(harmonic);
        let mut values = recycled_storage(self.mass.len());
        for (p, value) in values.iter_mut().enumerate() {
            *value = c
                * (self.k_parts[0][p] + a * self.k_parts[1][p] + b * self.k_parts[2][p]
                    - shift * self.mass[p]);
        }
        values
    }

    /// Factorizes matrix values on the pattern, then recycles their storage.
    fn factorize(&self, values: Vec<f64>) -> Result<Cholesky, SparseError> {
        let factor = self.pattern.factorize(&self.analysis, &values);
        recycle_storage(values);
        factor
    }

    /// Factorizes the shifted stiffness of one harmonic; returns the solver and the time.
    fn harmonic_solver(&self, harmonic: u32) -> Result<(HarmonicSolver, Duration), ModalError> {
        self.harmonic_solver_from(harmonic, None)
    }

    /// As [`Self::harmonic_solver`], the Lanczos run leaning towards a start direction.
    fn harmonic_solver_from(
        &self,
        harmonic: u32,
        start_vector: Option<Vec<f64>>,
    ) -> Result<(HarmonicSolver, Duration), ModalError> {
        let start = Instant::now();
        let factor = self.factorize(self.shifted_stiffness(harmonic, self.shift))?;
        let lanczos = Lanczos::new(self.shift, LanczosOptions::default());
        Ok((
            HarmonicSolver {
                harmonic,
                factor,
                mass_scale: crate::axisymmetric::circumferential_factor(harmonic),
                lanczos: match start_vector {
                    Some(v) => lanczos.with_start(v),
                    None => lanczos,
                },
            },
            start.elapsed(),
        ))
    }

    /// Whether `K_n - shift M` is positive definite for harmonic `harmonic` (then no
    /// eigenvalue lies below `shift`: Sylvester's law of inertia), with the time taken.
    fn definite_above(&self, harmonic: u32, shift: f64) -> Result<(bool, Duration), ModalError> {
        let start = Instant::now();
        match self.factorize(self.shifted_stiffness(harmonic, shift)) {
            Ok(_) => Ok((true, start.elapsed())),
            Err(SparseError::NotPositiveDefinite) => Ok((false, start.elapsed())),
            Err(other) => Err(other.into()),
        }
    }

    /// Given that `K_n - shift M` is positive definite (`n = first`), whether every harmonic
    /// up to `last` has no eigenvalue below `shift` either, shown with one factorization
    /// instead of one per harmonic. For any x, x^T (K_t - shift M) x = x^T (K0 + t K1 +
    /// t^2 K2 - shift M) x is convex in t (K2 = int B1^T D B1 is positive semidefinite), so
    /// it lies above its tangent at t = n, which is linear in t: positive at t = n by the
    /// premise, and positive at t = last where the tangent is
    /// `K0 + last K1 + (2 n last - n^2) K2 - shift M = K_last - (last - n)^2 K2 - shift M`.
    /// If that matrix is positive definite, the tangent is positive on [n, last] and so is
    /// every K_t - shift M in between (Sylvester's law of inertia then rules out modes
    /// below `shift`). The bound is weaker than `K_last - shift M` itself, so a `false` only
    /// means the harmonics have to be tested one by one. Returns the time taken as well.
    fn definite_through(
        &self,
        first: u32,
        last: u32,
        shift: f64,
    ) -> Result<(bool, Duration), ModalError> {
        debug_assert!(last > first);
        let start = Instant::now();
        let (n, m) = (f64::from(first), f64::from(last));
        match self.factorize(self.combination(last, m, 2.0 * n * m - n * n, shift)) {
            Ok(_) => Ok((true, start.elapsed())),
            Err(SparseError::NotPositiveDefinite) => Ok((false, start.elapsed())),
            Err(other) => Err(other.into()),
        }
    }

    /// Runs `work` on a factorized harmonic's pencil and Lanczos run; returns its result
    /// with the time taken and the Lanczos steps it added.
    fn continue_run<T>(
        &self,
        solver: &mut HarmonicSolver,
        work: impl FnOnce(&HarmonicPencil<'_>, &mut Lanczos) -> Result<T, LanczosError>,
    ) -> Result<(T, Duration, usize), ModalError> {
        let start = Instant::now();
        let harmonic = solver.harmonic;
        let (pencil, lanczos) = solver.parts(&self.nodal_mass);
        let before = lanczos.steps();
        let result =
            work(&pencil, lanczos).map_err(|source| ModalError::Eigen { harmonic, source })?;
        Ok((result, start.elapsed(), lanczos.steps() - before))
    }

    /// The lowest `count` modes of a factorized harmonic (fewer if the problem is
    /// smaller), continuing its Lanczos run; with the time and the steps added.
    fn extract(
        &self,
        solver: &mut HarmonicSolver,
        count: usize,
    ) -> Result<(HarmonicModes, Duration, usize), ModalError> {
        let count = count.min(self.dofs());
        let (pairs, time, steps) =
            self.continue_run(solver, |pencil, lanczos| lanczos.smallest(pencil, count))?;
        let total = self.free.len();
        let shapes = pairs
            .vectors
            .iter()
            .map(|x| {
                let mut full = vec![0.0; total];
                for (d, slot) in self.free.iter().enumerate() {
                    if let Some(i) = slot {
                        full[d] = x[*i];
                    }
                }
                full
            })
            .collect();
        let modes = HarmonicModes {
            harmonic: solver.harmonic,
            eigenvalues: pairs.values,
            shapes,
        };
        Ok((modes, time, steps))
    }

    /// Loose estimates of the lowest `count` eigenvalues of a factorized harmonic (fewer
    /// if the problem is smaller), continuing its Lanczos run; with the time and steps.
    fn estimate(
        &self,
        solver: &mut HarmonicSolver,
        count: usize,
    ) -> Result<(RitzEstimates, Duration, usize), ModalError> {
        let count = count.min(self.dofs());
        self.continue_run(solver, |pencil, lanczos| {
            lanczos.estimates(pencil, count, ESTIMATE_TOLERANCE)
        })
    }

    /// Whether the next harmonic's lowest eigenvalue may lie above `cut`: the last one had
    /// no mode below it, or the lowest estimates of the last two, extrapolated linearly
    /// (an underestimate for the rising, convex lowest-mode families), reach it.
    fn lowest_may_exceed(
        solvers: &[Option<HarmonicSolver>],
        estimates: &[RitzEstimates],
        cut: f64,
    ) -> bool {
        let n = estimates.len();
        if n >= 1 && solvers[n - 1].is_none() {
            return true;
        }
        if n < 2 {
            return false;
        }
        match (
            estimates[n - 1].upper.first(),
            estimates[n - 2].upper.first(),
        ) {
            (Some(&last), Some(&before)) => 2.0 * last - before >= cut,
            _ => false,
        }
    }

    /// One sweep over the factorized harmonics: one more loose estimate for each whose
    /// highest may lie below `limit` (its lower bound does). Returns whether any was
    /// added, with the time and the Lanczos steps.
    fn widen_below(
        &self,
        solvers: &mut [Option<HarmonicSolver>],
        estimates: &mut [RitzEstimates],
        limit: f64,
    ) -> Result<(bool, Duration, usize), ModalError> {
        let (mut widened, mut time, mut solves) = (false, Duration::ZERO, 0);
        for (solver, estimate) in solvers.iter_mut().zip(estimates.iter_mut()) {
            let Some(solver) = solver else { continue };
            let known = estimate.upper.len();
            if known < self.dofs() && estimate.lower.last().is_none_or(|&l| l <= limit) {
                let (wider, e, steps) = self.estimate(solver, known + 1)?;
                time += e;
                solves += steps;
                *estimate = wider;
                widened = true;
            }
        }
        Ok((widened, time, solves))
    }

    /// The lowest `count` modes of one harmonic, with the time spent factorizing and in
    /// the eigen-solver and the Lanczos steps taken.
    pub fn harmonic_modes(
        &self,
        harmonic: u32,
        count: usize,
    ) -> Result<(HarmonicModes, Duration, Duration, usize), ModalError> {
        let (mut solver, factor_time) = self.harmonic_solver(harmonic)?;
        let (modes, eigen_time, steps) = self.extract(&mut solver, count)?;
        Ok((modes, factor_time, eigen_time, steps))
    }

    /// Solves every harmonic and identifies the selected modes.
    pub fn solve(&self) -> Result<ModalSolution, ModalError> {
        Ok(self.solve_keeping_factors()?.0)
    }

    /// As [`Self::solve`], also returning the factorized harmonics for static solves.
    ///
    /// Which modes are wanted depends on all harmonics together (the lowest N_m of the
    /// wheel), so the work goes in three passes over the factorized harmonics, each
    /// continuing the same Lanczos runs: loose estimates (Ritz residual 1e-3) of the two
    /// lowest eigenvalues of every harmonic; more loose estimates wherever the highest
    /// one may still lie below the cut they imply (the N_m-th estimate, never below the
    /// true cut since Ritz values bound their eigenvalues from above); then the modes
    /// that may lie below the cut, converged to the full tolerance. Once the harmonics
    /// so far imply a cut, a harmonic whose `K_n - cut M` has a Cholesky factor is left
    /// out without any eigen-solve (by Sylvester's law of inertia none of its eigenvalues
    /// lies below the cut), and one more factorization, of the tangent bound of
    /// [`Self::definite_through`], usually settles all the harmonics above it; on the
    /// reference wheel these are n = 8..12 (two factorizations for the five).
    pub fn solve_keeping_factors(&self) -> Result<(ModalSolution, Factorizations), ModalError> {
        let mut timings = self.timings;
        let mut solves = 0;
        let mut factorizations = 0;
        let harmonics = self.options.max_harmonic + 1;
        let weight = |n: u32| if n == 0 { 1 } else { 2 };
        let estimated_cut = |estimates: &[RitzEstimates]| {
            let upper: Vec<(u32, Vec<f64>)> = (0..estimates.len())
                .map(|n| (n as u32, estimates[n].upper.clone()))
                .collect();
            self.cut_of(&upper, &weight)
        };
        // Five per harmonic: two would already give 2 + 4 N estimates (counting pairs
        // twice), enough for a first estimate of the cut, but each later return to a
        // harmonic reads its factor from memory again (the factors of all the harmonics do
        // not stay in cache); with five the sweeps return less often (the reference wheel
        // at 7 mm in quadrilaterals, before the start directions below: 148-154 ms against
        // 158-161 ms, the same 106 steps).
        let initial = 5;
        // `None`: a harmonic shown to have no eigenvalue below the cut.
        let mut solvers: Vec<Option<HarmonicSolver>> = Vec::with_capacity(harmonics as usize);
        let mut estimates: Vec<RitzEstimates> = Vec::with_capacity(harmonics as usize);
        let no_estimates = || RitzEstimates {
            upper: Vec::new(),
            lower: Vec::new(),
        };
        // The tangent bound over the remaining harmonics is tried once (a failed try costs
        // one factorization, then the harmonics are tested one by one).
        let mut range_tried = false;
        for n in 0..harmonics {
            // The cut implied by the harmonics so far only falls as more are added, so a
            // harmonic with K - cut M positive definite has nothing below the final cut.
            // The test costs a factorization, so it is made only where the harmonic's
            // lowest eigenvalue may lie above the cut: after a harmonic without modes, or
            // where the two before it extrapolate above the cut.
            let cut = estimated_cut(&estimates);
            if cut.is_finite() && Self::lowest_may_exceed(&solvers, &estimates, cut) {
                let (definite, f) = self.definite_above(n, cut)?;
                timings.factorization += f;
                factorizations += 1;
                if definite {
                    solvers.push(None);
                    estimates.push(no_estimates());
                    // At least two harmonics left: one factorization may settle them all.
                    if !range_tried && n + 2 < harmonics {
                        range_tried = true;
                        let (all, f) = self.definite_through(n, harmonics - 1, cut)?;
                        timings.factorization += f;
                        factorizations += 1;
                        if all {
                            for _ in n + 1..harmonics {
                                solvers.push(None);
                                estimates.push(no_estimates());
                            }
                            break;
                        }
                    }
                    continue;
                }
            }
            // The lowest modes of neighbouring harmonics have similar section shapes: the
            // last harmonic's Ritz vectors (on the same free dofs) start this one's run
            // (the reference wheel at 7 mm: 93 Lanczos steps instead of 106).
            let previous = solvers
                .last()
                .and_then(Option::as_ref)
                .and_then(|s| s.lanczos.ritz_vector_sum(initial));
            let (mut solver, f) = self.harmonic_solver_from(n, previous)?;
            let (estimate, e, steps) = self.estimate(&mut solver, initial)?;
            timings.factorization += f;
            factorizations += 1;
            timings.eigensolve += e;
            solves += steps;
            let newest_lowest = estimate.upper.first().copied().unwrap_or(f64::INFINITY);
            estimates.push(estimate);
            solvers.push(Some(solver));
            // While the harmonics so far do not yet hold N_m estimates, widen those whose
            // highest may lie below the newest harmonic's lowest: the lowest modes of the
            // harmonics rise with n, so these are wanted and bring the cut into being
            // before the harmonics that have nothing below it.
            while !estimated_cut(&estimates).is_finite() {
                let (widened, e, steps) =
                    self.widen_below(&mut solvers, &mut estimates, newest_lowest)?;
                timings.eigensolve += e;
                solves += steps;
                if !widened {
                    break;
                }
            }
        }
        // Sweeps over the harmonics: one more estimate wherever the highest may still lie
        // below the cut (which only falls as estimates are added), until a sweep adds none.
        loop {
            let cut = estimated_cut(&estimates);
            let (widened, e, steps) = self.widen_below(&mut solvers, &mut estimates, cut)?;
            timings.eigensolve += e;
            solves += steps;
            if !widened {
                break;
            }
        }
        let cut = estimated_cut(&estimates);
        let mut found: Vec<HarmonicModes> = Vec::with_capacity(harmonics as usize);
        for (n, (solver, estimate)) in solvers.iter_mut().zip(&estimates).enumerate() {
            let Some(solver) = solver else {
                found.push(HarmonicModes {
                    harmonic: n as u32,
                    eigenvalues: Vec::new(),
                    shapes: Vec::new(),
                });
                continue;
            };
            let wanted = estimate.lower.iter().filter(|&&l| l <= cut).count();
            let (modes, e, steps) = self.extract(solver, wanted)?;
            timings.eigensolve += e;
            solves += steps;
            found.push(modes);
        }
        let start = Instant::now();
        let cut = self.cut_eigenvalue(&found, &weight);
        let mut selected: Vec<(f64, u32, usize)> = found
            .iter()
            .flat_map(|h| {
                h.eigenvalues
                    .iter()
                    .enumerate()
                    .filter(|(_, l)| **l <= cut)
                    .map(move |(i, &l)| (l, h.harmonic, i))
            })
            .collect();
        selected.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        if let ModeSelection::Lowest { count } = self.options.modes {
            // Keep whole pairs until the count is reached.
            let mut total = 0;
            selected.retain(|&(_, n, _)| {
                let keep = total < count;
                if keep {
                    total += weight(n);
                }
                keep
            });
        }
        let mut modes = Vec::with_capacity(selected.len());
        let mut shapes = Vec::with_capacity(selected.len());
        let mut number = 1;
        for &(lambda, n, i) in &selected {
            let shape = &found[n as usize].shapes[i];
            modes.push(self.identify(n, lambda, shape, number));
            shapes.push(shape.clone());
            number += weight(n);
        }
        timings.identification += start.elapsed();
        Ok((
            ModalSolution {
                modes,
                shapes,
                timings,
                solves,
                factorizations,
                harmonics_without_modes: (0..harmonics)
                    .filter(|&n| solvers[n as usize].is_none())
                    .collect(),
            },
            Factorizations { solvers },
        ))
    }

    /// No factorized harmonic yet (for static solves without a modal analysis).
    pub fn no_factorizations(&self) -> Factorizations {
        Factorizations {
            solvers: Vec::new(),
        }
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
            let (k, _) = crate::axisymmetric::element_parts(&self.mesh, e, &self.material)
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

    /// The eigenvalue up to which modes are wanted, from what has been found so far.
    fn cut_eigenvalue(&self, found: &[HarmonicModes], weight: &impl Fn(u32) -> usize) -> f64 {
        let values: Vec<(u32, Vec<f64>)> = found
            .iter()
            .map(|h| (h.harmonic, h.eigenvalues.clone()))
            .collect();
        self.cut_of(&values, weight)
    }

    /// The cut implied by eigenvalues (or estimates) per harmonic: the frequency limit, or
    /// the value at which the weighted count reaches N_m (infinite if it does not).
    fn cut_of(&self, values: &[(u32, Vec<f64>)], weight: &impl Fn(u32) -> usize) -> f64 {
        match self.options.modes {
            ModeSelection::Below { frequency_hz } => (2.0 * PI * frequency_hz).powi(2),
            ModeSelection::Lowest { count } => {
                let mut all: Vec<(f64, usize)> = values
                    .iter()
                    .flat_map(|(n, v)| v.iter().map(move |&l| (l, weight(*n))))
                    .collect();
                all.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut total = 0;
                for (l, w) in all {
                    total += w;
                    if total >= count {
                        return l;
                    }
                }
                f64::INFINITY
            }
        }
    }

    /// Modal identification of one mode (3.6).
    fn identify(&self, harmonic: u32, eigenvalue: f64, shape: &[f64], number: usize) -> Mode {
        let u = |d: usize| move |node: usize| shape[3 * node + d];
        let (radial, circumferential, axial) = (u(0), u(1), u(2));
        let contact = ContactAmplitudes {
            radial: self.contact_probe.value(radial),
            axial: self.contact_probe.value(axial),
            circumferential: self.contact_probe.value(circumferential),
            rotation: self.contact_probe.derivative(radial),
        };
        let rings = self.ring_probes.map(|p| p.value(axial));
        // Nodal circles: sign changes of the axial amplitude up the inner face.
        // The tolerance is relative to the largest motion of the face in any direction,
        // so the numerical noise of an axial amplitude that is zero throughout (torsion,
        // in-plane modes) counts no circles.
        let face: Vec<f64> = self.face_probes.iter().map(|p| p.value(axial)).collect();
        let largest = self.face_probes.iter().fold(0.0f64, |m, p| {
            let motion = (p.value(radial).powi(2)
                + p.value(circumferential).powi(2)
                + p.value(axial).powi(2))
            .sqrt();
            m.max(motion)
        });
        let threshold = self.options.nodal_tolerance * largest;
        let mut nodal_circles = 0;
        let mut last_sign = 0.0;
        for &v in &face {
            if v.abs() <= threshold {
                continue;
            }
            let sign = v.signum();
            if last_sign != 0.0 && sign != last_sign {
                nodal_circles += 1;
            }
            last_sign = sign;
        }
        // Class from the tyre's motion.
        let mut energy = [0.0; 3];
        for &node in &self.tyre_nodes {
            for (d, e) in energy.iter_mut().enumerate() {
                *e += shape[3 * node + d].powi(2);
            }
        }
        let class = if energy[1] >= energy[0] && energy[1] >= energy[2] {
            ModeClass::Circumferential
        } else if energy[2] >= energy[0] {
            ModeClass::Axial
        } else {
            ModeClass::Radial
        };
        Mode {
            number,
            nodal_diameters: harmonic,
            nodal_circles,
            class,
            frequency_hz: eigenvalue.max(0.0).sqrt() / (2.0 * PI),
            damping_ratio: self.options.damping.ratio(harmonic),
            multiplicity: if harmonic == 0 { 1 } else { 2 },
            contact,
            rings,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::axisymmetric::dense_frequencies;
    use crate::wheel::receptance::wheel_receptance;
    use crate::wheel::section::{WheelGenes, WheelTemplate};

    fn reference_section() -> WheelSection {
        WheelTemplate::default()
            .build(&WheelGenes::REFERENCE)
            .unwrap()
    }

    /// A small annular disc with rounded outer corners (curved quadratic edges), a few
    /// hundred dofs: dense references stay cheap.
    fn small_disc() -> WheelSection {
        let outline = crate::geometry::Outline::from_corners(&[
            (0.0, 0.1, 0.0),
            (0.06, 0.1, 0.0),
            (0.06, 0.3, 0.01),
            (0.0, 0.3, 0.01),
        ])
        .unwrap();
        WheelSection {
            outline,
            bore_radius: 0.1,
            hub_radius: 0.12,
            wheel_radius: 0.3,
            inner_tyre_radius: 0.27,
            tyre_width: 0.06,
            web_width: 0.06,
            ring_radii: [0.12, 0.15, 0.18, 0.21, 0.24, 0.27, 0.29],
            contact_point: (0.035, 0.3),
        }
    }

    fn coarse(h: f64, max_harmonic: u32, modes: ModeSelection) -> ModalOptions {
        ModalOptions {
            max_element_size: h,
            max_harmonic,
            modes,
            ..ModalOptions::default()
        }
    }

    #[test]
    fn sparse_lanczos_matches_the_dense_eigen_solution() {
        let options = coarse(0.03, 12, ModeSelection::Lowest { count: 30 });
        let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
        assert!(model.dofs() < 800, "{}", model.dofs());
        let fixed: Vec<bool> = model.free.iter().map(Option::is_none).collect();
        for n in [0, 1, 2, 7] {
            let dense = dense_frequencies(&model.mesh, &model.material, n, &fixed);
            let (modes, ..) = model.harmonic_modes(n, 6).unwrap();
            for (i, lambda) in modes.eigenvalues.iter().enumerate() {
                let f = lambda.sqrt() / (2.0 * PI);
                assert!(
                    (f / dense[i] - 1.0).abs() < 1e-9,
                    "n = {n}, mode {i}: {f} vs dense {}",
                    dense[i]
                );
            }
        }
    }

    /// All harmonics' dense spectra of the small disc (h = 30 mm, n = 0..12), ascending,
    /// with their harmonic.
    fn small_disc_dense_spectrum() -> Vec<(f64, u32)> {
        let options = coarse(0.03, 12, ModeSelection::Lowest { count: 1 });
        let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
        let fixed: Vec<bool> = model.free.iter().map(Option::is_none).collect();
        let mut all: Vec<(f64, u32)> = (0..=12)
            .flat_map(|n| {
                dense_frequencies(&model.mesh, &model.material, n, &fixed)
                    .into_iter()
                    .map(move |f| (f, n))
            })
            .collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        all
    }

    #[test]
    fn the_tangent_bound_never_clears_a_harmonic_with_a_mode_below_the_shift() {
        // `definite_through(n, last, shift)` may only say yes when no harmonic in
        // (n, last] has an eigenvalue below the shift (dense spectra, every harmonic of
        // the small disc); it must also say yes somewhere, or it would save nothing.
        let options = coarse(0.03, 12, ModeSelection::Lowest { count: 1 });
        let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
        let spectrum = small_disc_dense_spectrum();
        let lowest: Vec<f64> = (0..=12u32)
            .map(|n| {
                let f = spectrum
                    .iter()
                    .filter(|&&(_, m)| m == n)
                    .map(|&(f, _)| f)
                    .fold(f64::INFINITY, f64::min);
                (2.0 * PI * f).powi(2)
            })
            .collect();
        let (mut cleared, mut refused) = (0, 0);
        for first in 0..=10u32 {
            for last in first + 2..=12u32 {
                let floor = lowest[first as usize..=last as usize]
                    .iter()
                    .fold(f64::INFINITY, |a, &b| a.min(b));
                // Below every lowest eigenvalue of the range, and just above the lowest.
                for shift in [0.5 * floor, 0.9 * floor, 1.001 * floor] {
                    let (premise, _) = model.definite_above(first, shift).unwrap();
                    if !premise {
                        continue;
                    }
                    let (all, _) = model.definite_through(first, last, shift).unwrap();
                    let truly = floor > shift;
                    assert!(!all || truly, "n = {first}..{last}, shift {shift:e}");
                    if all {
                        cleared += 1;
                    } else if !truly {
                        refused += 1;
                    }
                }
            }
        }
        // 51 and 11 when written; the refusals come from n = 0, whose lowest mode lies above
        // harmonic 1's.
        assert!(cleared >= 40, "the bound cleared only {cleared} ranges");
        assert!(
            refused >= 5,
            "only {refused} ranges with a mode below the shift were tested"
        );
    }

    /// Solves the small disc with `modes` and checks the result against `expected` (dense
    /// frequency and harmonic, ascending), each to the full tolerance; the highest
    /// harmonic must be settled by the definiteness test alone, and no harmonic with a
    /// frequency in `expected` may be.
    fn assert_selection_is(modes: ModeSelection, expected: &[(f64, u32)]) {
        let options = coarse(0.03, 12, modes);
        let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
        let solution = model.solve().unwrap();
        let skipped = &solution.harmonics_without_modes;
        assert!(skipped.contains(&12), "{skipped:?}");
        assert!(
            expected.iter().all(|(_, n)| !skipped.contains(n)),
            "{skipped:?}"
        );
        assert_eq!(solution.modes.len(), expected.len());
        for (mode, (f, n)) in solution.modes.iter().zip(expected) {
            assert_eq!(
                mode.nodal_diameters, *n,
                "{} Hz vs dense {f} Hz",
                mode.frequency_hz
            );
            assert!(
                (mode.frequency_hz / f - 1.0).abs() < 1e-9,
                "n = {n}: {} vs dense {f}",
                mode.frequency_hz
            );
        }
    }

    #[test]
    fn the_selected_modes_are_the_lowest_of_the_whole_dense_spectrum() {
        // The estimate-and-widen passes must find exactly the lowest 30 (pairs counted
        // twice) of all harmonics' dense spectra.
        let mut expected = Vec::new();
        let mut counted = 0;
        for (f, n) in small_disc_dense_spectrum() {
            if counted >= 30 {
                break;
            }
            counted += if n == 0 { 1 } else { 2 };
            expected.push((f, n));
        }
        assert_selection_is(ModeSelection::Lowest { count: 30 }, &expected);
    }

    #[test]
    fn the_modes_below_a_limit_are_all_those_of_the_dense_spectrum() {
        // With a frequency limit the cut is known from the start: every harmonic may be
        // settled by the definiteness test, none that has a mode below the limit may be.
        let all = small_disc_dense_spectrum();
        let limit = 0.5 * (all[24].0 + all[25].0);
        let expected: Vec<(f64, u32)> = all.into_iter().filter(|(f, _)| *f < limit).collect();
        assert_selection_is(
            ModeSelection::Below {
                frequency_hz: limit,
            },
            &expected,
        );
    }

    /// Eq. 2.6 with every mode of harmonics 0..=3 equals the direct solution of
    /// (K_n - omega^2 M_n) U = F summed over the harmonics (undamped, below the first
    /// resonance), for the three contact directions and the ring responses.
    #[test]
    // The loops index several parallel arrays (direction, ring) at once.
    #[allow(clippy::needless_range_loop)]
    fn modal_receptance_equals_the_direct_harmonic_solution() {
        let mut options = coarse(0.03, 3, ModeSelection::Lowest { count: 1 });
        options.damping = ModalDamping {
            zero_diameters: 0.0,
            one_diameter: 0.0,
            more_diameters: 0.0,
        };
        // A small annular disc keeps the full eigen-decomposition cheap.
        let model = WheelModel::new(&small_disc(), &Material::steel(), &options).unwrap();
        assert!(model.dofs() < 600, "{}", model.dofs());
        // Every mode of each harmonic.
        let mut modes = Vec::new();
        for n in 0..=3 {
            let (harmonic, ..) = model.harmonic_modes(n, model.dofs()).unwrap();
            for (lambda, shape) in harmonic.eigenvalues.iter().zip(&harmonic.shapes) {
                modes.push(model.identify(n, *lambda, shape, 0));
            }
        }
        let frequency = 40.0;
        let modal = wheel_receptance(&modes, &[frequency]);
        let omega2 = (2.0 * PI * frequency).powi(2);
        let mut direct = [[0.0; 3]; 3];
        let mut rings = [[0.0; 3]; 6];
        // Section dof of each thesis direction: radial U_r, axial U_z, circumferential U_theta.
        let dof = [0, 2, 1];
        for n in 0..=3u32 {
            let c = crate::axisymmetric::circumferential_factor(n);
            let nf = f64::from(n);
            let values: Vec<f64> = (0..model.mass.len())
                .map(|p| {
                    c * (model.k_parts[0][p]
                        + nf * model.k_parts[1][p]
                        + nf * nf * model.k_parts[2][p])
                        - omega2 * c * model.mass[p]
                })
                .collect();
            let factor = model.pattern.factorize(&model.analysis, &values).unwrap();
            for k in 0..3 {
                let mut rhs = vec![0.0; model.dofs()];
                let probe = model.contact_probe;
                for (w, node) in probe.weights.iter().zip(probe.nodes) {
                    if let Some(i) = model.free[3 * node + dof[k]] {
                        rhs[i] += w;
                    }
                }
                factor.solve_in_place(&mut rhs);
                let at = |node: usize, d: usize| model.free[3 * node + d].map_or(0.0, |i| rhs[i]);
                for j in 0..3 {
                    // For n >= 1 a circumferential force drives the sin family only.
                    let coupled = n == 0 || (j == 2) == (k == 2);
                    if coupled {
                        direct[j][k] += probe.value(|node| at(node, dof[j]));
                    }
                }
                if n == 0 || k != 2 {
                    for (r, ring) in model.ring_probes.iter().enumerate() {
                        rings[r][k] += ring.value(|node| at(node, 2));
                    }
                }
            }
        }
        let scale = direct[0][0].abs().max(direct[1][1].abs());
        for j in 0..3 {
            for k in 0..3 {
                let ours = modal.point[0][j][k];
                assert!(ours.im.abs() < 1e-12 * scale);
                assert!(
                    (ours.re - direct[j][k]).abs() < 1e-6 * scale,
                    "H[{j}][{k}]: modal {} vs direct {}",
                    ours.re,
                    direct[j][k]
                );
            }
        }
        for r in 0..6 {
            for k in 0..3 {
                let ours = modal.rings[0][r][k].re;
                assert!(
                    (ours - rings[r][k]).abs() < 1e-6 * scale,
                    "ring {r}, force {k}: modal {ours} vs direct {}",
                    rings[r][k]
                );
            }
        }
    }

    #[test]
    fn an_unclamped_wheel_has_six_rigid_body_modes() {
        let mut options = coarse(0.02, 3, ModeSelection::Lowest { count: 10 });
        options.clamp_bore = false;
        let model = WheelModel::new(&reference_section(), &Material::steel(), &options).unwrap();
        let solution = model.solve().unwrap();
        // n = 0: axial translation and spin; n = 1: lateral translation and rocking, twice.
        let rigid: Vec<&Mode> = solution
            .modes
            .iter()
            .filter(|m| m.frequency_hz < 1.0)
            .collect();
        let count: usize = rigid.iter().map(|m| m.multiplicity).sum();
        assert_eq!(
            count,
            6,
            "{:?}",
            solution
                .modes
                .iter()
                .map(|m| m.frequency_hz)
                .collect::<Vec<_>>()
        );
        for m in &rigid {
            assert!(m.frequency_hz < 1e-2, "{} Hz", m.frequency_hz);
        }
        let first_elastic = solution
            .modes
            .iter()
            .find(|m| m.frequency_hz >= 1.0)
            .unwrap();
        assert!(first_elastic.frequency_hz > 50.0);
    }

    #[test]
    fn mesh_area_and_mass_match_the_section() {
        let section = reference_section();
        let options = ModalOptions {
            clamp_bore: false,
            ..ModalOptions::default()
        };
        let model = WheelModel::new(&section, &Material::steel(), &options).unwrap();
        let area = section.outline.properties().area;
        assert!((model.mesh.area() / area - 1.0).abs() < 1e-5);
        // Mass: u^T M u for a unit axial translation (n = 0 has the factor 2 pi).
        let mut u = vec![0.0; model.dofs()];
        for node in 0..model.mesh.nodes.len() {
            u[model.free[3 * node + 2].unwrap()] = 1.0;
        }
        let mut mu = vec![0.0; u.len()];
        model.pattern.multiply(&model.mass, &u, &mut mu);
        let mass = 2.0 * PI * u.iter().zip(&mu).map(|(a, b)| a * b).sum::<f64>();
        let pappus = section.volume() * 7850.0;
        assert!((mass / pappus - 1.0).abs() < 1e-5, "{mass} vs {pappus}");
    }

    #[test]
    fn reference_wheel_modes_are_identified() {
        let model = WheelModel::new(
            &reference_section(),
            &Material::steel(),
            &ModalOptions::default(),
        )
        .unwrap();
        let solution = model.solve().unwrap();
        // 48 modes, or 49 when the 48th is the first of a pair (pairs are kept whole).
        let count: usize = solution.modes.iter().map(|m| m.multiplicity).sum();
        assert!(count == 48 || count == 49, "{count}");
        // Harmonics 8..12 have nothing below the cut: one definiteness test for n = 8 and
        // one tangent bound for 9..12, besides the eight harmonics with modes.
        assert_eq!(solution.harmonics_without_modes, vec![8, 9, 10, 11, 12]);
        assert_eq!(solution.factorizations, 10);
        assert!(
            solution
                .modes
                .windows(2)
                .all(|w| w[0].frequency_hz <= w[1].frequency_hz)
        );
        // The (n, 0) axial family, the modes that dominate rolling noise (2.3.1), for
        // n = 2..6, each with zero nodal circles, mostly axial tyre motion.
        for n in 2..=6 {
            let family: Vec<&Mode> = solution
                .modes
                .iter()
                .filter(|m| m.nodal_diameters == n && m.class == ModeClass::Axial)
                .collect();
            assert!(!family.is_empty(), "no axial mode with n = {n}");
            assert_eq!(family[0].nodal_circles, 0, "n = {n}");
        }
        // Frequencies of the (n, 0) axial family grow with n.
        let lowest = |n: u32| {
            solution
                .modes
                .iter()
                .find(|m| m.nodal_diameters == n && m.class == ModeClass::Axial)
                .unwrap()
                .frequency_hz
        };
        assert!((2..6).all(|n| lowest(n) < lowest(n + 1)));
        // Damping by Eq. 3.19.
        for m in &solution.modes {
            let expected = match m.nodal_diameters {
                0 => 1e-3,
                1 => 1e-2,
                _ => 1e-4,
            };
            assert_eq!(m.damping_ratio, expected);
        }
    }

    /// Item 6a: the first 20 modes (pairs counted twice) converge with the element size;
    /// the table is printed for `docs/validation.md` (run with `--nocapture`).
    #[test]
    fn first_twenty_frequencies_converge_with_element_size() {
        let section = reference_section();
        let sizes = [0.014, 0.010, 0.007, 0.005, 0.0035];
        let mut table: Vec<Vec<(u32, f64)>> = Vec::new();
        for &h in &sizes {
            let options = coarse(h, 12, ModeSelection::Lowest { count: 20 });
            let model = WheelModel::new(&section, &Material::steel(), &options).unwrap();
            let solution = model.solve().unwrap();
            eprintln!(
                "h = {h}: {} elements, {} dofs",
                model.mesh.elements.len(),
                model.dofs()
            );
            table.push(
                solution
                    .modes
                    .iter()
                    .map(|m| (m.nodal_diameters, m.frequency_hz))
                    .collect(),
            );
        }
        let finest = table.last().unwrap().clone();
        eprintln!("| mode | n | h = 14 mm | 10 mm | 7 mm | 5 mm | 3.5 mm | 7 mm vs 3.5 mm |");
        for (i, &(n, f_fine)) in finest.iter().enumerate() {
            let row: Vec<String> = table.iter().map(|t| format!("{:.2}", t[i].1)).collect();
            eprintln!(
                "| {} | {n} | {} | {:+.3} % |",
                i + 1,
                row.join(" | "),
                100.0 * (table[2][i].1 / f_fine - 1.0)
            );
            for (k, t) in table.iter().enumerate() {
                assert_eq!(t[i].0, n, "mode order differs at h = {}", sizes[k]);
            }
            // Conforming elements converge from above; the 7 mm default is within 0.05 %
            // and 5 mm within 0.02 % of the 3.5 mm result (measured: 0.006 % and 0.002 %).
            assert!(table[2][i].1 >= f_fine * (1.0 - 1e-7));
            assert!(table[2][i].1 / f_fine - 1.0 < 5e-4, "mode {}", i + 1);
            assert!(table[3][i].1 / f_fine - 1.0 < 2e-4, "mode {}", i + 1);
        }
    }

    /// Item 6b through the whole pipeline (mesh, sparse solver, identification): a thin
    /// annular plate, b/a = 0.5, clamped inside and free outside, against Blevins's
    /// frequency parameters (reference CSV in `core/data`), within 1 %; each lowest mode
    /// of n = 0..3 is found with zero nodal circles and axial motion.
    #[test]
    fn clamped_free_annular_plate_matches_blevins() {
        let (a, b, thickness) = (0.5, 0.25, 0.01);
        let outline = crate::geometry::Outline::from_corners(&[
            (0.0, b, 0.0),
            (thickness, b, 0.0),
            (thickness, a, 0.0),
            (0.0, a, 0.0),
        ])
        .unwrap();
        let plate = WheelSection {
            outline,
            bore_radius: b,
            hub_radius: 0.26,
            wheel_radius: a,
            inner_tyre_radius: 0.45,
            tyre_width: thickness,
            web_width: thickness,
            ring_radii: [0.26, 0.3, 0.34, 0.38, 0.42, 0.45, 0.5],
            contact_point: (0.5 * thickness, a),
        };
        let options = coarse(
            thickness,
            3,
            ModeSelection::Below {
                frequency_hz: 250.0,
            },
        );
        let material = Material::steel();
        let model = WheelModel::new(&plate, &material, &options).unwrap();
        let solution = model.solve().unwrap();
        let d = material.youngs_modulus * thickness.powi(3)
            / (12.0 * (1.0 - material.poisson_ratio.powi(2)));
        let to_hz = |lambda2: f64| {
            lambda2 / (a * a) * (d / (material.density * thickness)).sqrt() / (2.0 * PI)
        };
        let table = include_str!("../../data/annular_plate_clamped_free.csv");
        let mut checked = 0;
        for line in table
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("b_over_a"))
        {
            let fields: Vec<&str> = line.split(',').collect();
            let (ratio, n, circles, lambda2): (f64, u32, usize, f64) = (
                fields[0].parse().unwrap(),
                fields[1].parse().unwrap(),
                fields[2].parse().unwrap(),
                fields[3].parse().unwrap(),
            );
            if (ratio - 0.5).abs() > 1e-9 || circles != 0 || n > 3 {
                continue;
            }
            let exact = to_hz(lambda2);
            let mode = solution
                .modes
                .iter()
                .find(|m| m.nodal_diameters == n)
                .unwrap();
            let error = mode.frequency_hz / exact - 1.0;
            eprintln!(
                "| {n} | {lambda2} | {exact:.3} | {:.3} | {:+.3} % |",
                mode.frequency_hz,
                100.0 * error
            );
            assert!(
                error.abs() < 0.01,
                "n = {n}: {} vs {exact}",
                mode.frequency_hz
            );
            assert_eq!(mode.nodal_circles, 0, "n = {n}");
            assert_eq!(mode.class, ModeClass::Axial, "n = {n}");
            checked += 1;
        }
        assert_eq!(checked, 4);
    }
}

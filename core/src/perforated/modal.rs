//! Modal analysis of a perforated wheel's 3D model (thesis 3.3.1 and 3.5.1: bore clamped,
//! every mode below N_m's limit of 6 kHz), by cyclic symmetry.
//!
//! A wheel of g identical sectors has modes that repeat from sector to sector up to a
//! phase: `u(theta + 2 pi / g) = e^(i k 2 pi / g) R u(theta)` with R the rotation by the
//! sector angle and the sector harmonic k = 0 .. g / 2. Each k is one eigenproblem on one
//! sector whose second side's dofs are the first side's turned and phased. For k = 0 and
//! k = g / 2 the phase is +-1 and the problem is real. For the others the sector's
//! displacement is complex, `a + i b`, and the matrices Hermitian: they are factorized in
//! complex arithmetic (`L L^H`), and the Lanczos run works on the real form `(a, b)`,
//! whose eigenvalues come in equal pairs `(a, b)`, `(-b, a)`: it keeps its basis
//! orthogonal to the partners (a complex run in real arithmetic), so each pair is found
//! once, and it stands for two modes of the wheel (a degenerate pair). A scheme without
//! common factor (g = 1) is the whole wheel, k = 0.
//!
//! Per harmonic: one sparse Cholesky factorization of `K - sigma M` and a block
//! shift-invert Lanczos run (`crate::numerics`), continued until every mode below the
//! limit is converged and one is known to lie above it. The element matrices are computed
//! once and shared by every k, and so are the sparsity pattern and its symbolic analysis
//! (every harmonic has the same unknowns).
//!
//! Static loads (the fatigue check's, `super::fatigue`) are solved on the same factors. A
//! load that is not sector-periodic (a force on one sector copy) is the sum of its sector
//! harmonics: a force `f` on copy m contributes `e^(-i k m alpha) f` to harmonic k, whose
//! displacement solves `K_k u_k = f_k`, and copy s moves by
//! `(1 / g) sum_k e^(i k s alpha) u_k` (harmonics g - k the conjugates of k). The factor is
//! of `A = K - sigma M` (sigma < 0), and `K^-1 = A^-1 + sum_i z_i z_i^H (-sigma) /
//! (lambda_i (lambda_i - sigma))` over the mass-normalised modes: one solve with `A` and
//! that sum over the modes found is exact for them, and leaves a relative error of at
//! most `-sigma / (lambda - sigma)` (3e-6 at 6 kHz) in the content of the modes above.

use super::mesh::SectorMesh;
use crate::fe::material::Material;
use crate::fe::solid::{WEDGE_DOFS, WEDGE_NODES, WedgeMatrices, wedge_matrices};
use crate::numerics::block_lanczos::BlockLanczos;
use crate::numerics::lanczos::{
    Eigenpairs, LanczosError, LanczosOptions, ShiftedPencil, SparsePencil,
};
use crate::numerics::sparse::{CholeskyAnalysis, HermitianCholesky, SparseError, SymmetricPattern};
use faer::c64;
use std::f64::consts::{PI, TAU};
use std::time::{Duration, Instant};

/// Modes of one sector harmonic.
#[derive(Clone, Debug)]
pub struct HarmonicSolution {
    /// Sector harmonic k.
    pub harmonic: u32,
    /// Whether the problem was complex (each eigenvalue a degenerate pair of the wheel).
    pub complex: bool,
    /// Eigenvalues omega^2 [rad^2/s^2], ascending.
    pub eigenvalues: Vec<f64>,
    /// Solves with the factor the Lanczos run took (its basis vectors).
    pub solves: usize,
    /// Mass-normalised sector shapes: node `n`, component `d` (x, y, z) at
    /// `3 n + d`, real parts, then (complex harmonics) imaginary parts at
    /// `3 nodes + 3 n + d`. Clamped nodes zero; second-side nodes filled in.
    pub shapes: Vec<Vec<f64>>,
}

/// A point force on one copy of the sector (the sector turned by `copy` sector angles),
/// at its node `node`, in that copy's own axes [N].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodalForce {
    pub copy: u32,
    pub node: usize,
    pub force: [f64; 3],
}

/// The static displacements of one sector harmonic, one field per load in the layout of
/// [`HarmonicSolution::shapes`] (real parts, then imaginary parts for a complex harmonic).
#[derive(Clone, Debug)]
pub struct HarmonicStatics {
    pub harmonic: u32,
    pub complex: bool,
    pub displacements: Vec<Vec<f64>>,
}

/// The modal analysis of a sector mesh.
#[derive(Clone, Debug)]
pub struct CyclicSolution {
    pub harmonics: Vec<HarmonicSolution>,
    /// Real unknowns of the largest harmonic problem (a complex unknown counts twice).
    pub largest_problem: usize,
    pub timings: CyclicTimings,
}

/// Where the time went [wall clock].
#[derive(Clone, Copy, Debug, Default)]
pub struct CyclicTimings {
    pub element_matrices: Duration,
    pub assembly: Duration,
    pub factorization: Duration,
    pub lanczos: Duration,
    /// The static loads' solves and modal corrections (none without loads).
    pub statics: Duration,
}

/// Why a modal analysis failed.
#[derive(Debug, thiserror::Error)]
pub enum CyclicError {
    #[error("sparse algebra: {0}")]
    Sparse(SparseError),
    #[error("eigen-solver: {0}")]
    Lanczos(LanczosError),
}

// By hand, not `#[from]`: the messages carry the cause, and a source besides would print
// it twice in an error chain.
impl From<SparseError> for CyclicError {
    fn from(error: SparseError) -> Self {
        Self::Sparse(error)
    }
}

impl From<LanczosError> for CyclicError {
    fn from(error: LanczosError) -> Self {
        Self::Lanczos(error)
    }
}

/// Where each local dof of an element goes in a harmonic's unknowns: pairs (unknown,
/// complex coefficient).
type DofMap = Vec<Vec<(usize, c64)>>;

/// The unknowns of one harmonic.
struct Reduction {
    /// Free index of each node's first dof (`usize::MAX`: not an unknown of its own).
    first_dof: Vec<usize>,
    /// The first-side node of each second-side node.
    partner: Vec<Option<usize>>,
    free_dofs: usize,
    complex: bool,
    /// The side phase e^(i k alpha) and the sector angle.
    phase: (f64, f64),
    alpha: f64,
}

impl Reduction {
    fn new(sector: &SectorMesh, harmonic: u32) -> Self {
        let nodes = sector.mesh.nodes.len();
        let mut partner = vec![None; nodes];
        for &(second, first) in &sector.side_pairs {
            partner[second] = Some(first);
        }
        let mut clamped = vec![false; nodes];
        for &n in &sector.clamped {
            clamped[n] = true;
        }
        let mut first_dof = vec![usize::MAX; nodes];
        let mut next = 0;
        for n in 0..nodes {
            if !clamped[n] && partner[n].is_none() {
                first_dof[n] = next;
                next += 3;
            }
        }
        let alpha = TAU / sector.sectors as f64;
        let angle = alpha * harmonic as f64;
        let complex = sector.sectors > 1 && !(2 * harmonic).is_multiple_of(sector.sectors);
        Self {
            first_dof,
            partner,
            free_dofs: next,
            complex,
            phase: (angle.cos(), angle.sin()),
            alpha,
        }
    }

    /// Real unknowns of the harmonic (a complex one counts twice).
    fn unknowns(&self) -> usize {
        if self.complex {
            2 * self.free_dofs
        } else {
            self.free_dofs
        }
    }

    /// The map of an element's 45 local dofs: the (complex) displacement at each local
    /// dof as a combination of the unknowns, `u_second = e^(i k alpha) R u_first` on the
    /// second side.
    fn local_map(&self, element: &[usize; WEDGE_NODES]) -> DofMap {
        let mut map = Vec::with_capacity(WEDGE_DOFS);
        for &node in element {
            map.extend(self.node_map(node));
        }
        map
    }

    /// The map of one node's three dofs (see [`Self::local_map`]).
    fn node_map(&self, node: usize) -> [Vec<(usize, c64)>; 3] {
        let phase = c64::new(self.phase.0, self.phase.1);
        let (c, s) = (self.alpha.cos(), self.alpha.sin());
        let rotation = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        std::array::from_fn(|a| {
            let mut entries = Vec::new();
            if self.first_dof[node] != usize::MAX {
                entries.push((self.first_dof[node] + a, c64::new(1.0, 0.0)));
            } else if let Some(first) = self.partner[node]
                && self.first_dof[first] != usize::MAX
            {
                // Every entry the rotation can have (not only the non-zero ones): the
                // pattern is then the same for every harmonic.
                for (b, &rab) in rotation[a].iter().enumerate() {
                    if (a == 2) != (b == 2) {
                        continue;
                    }
                    entries.push((self.first_dof[first] + b, phase * rab));
                }
            }
            entries
        })
    }

    /// The harmonic's right-hand sides (column-major, `free_dofs` rows) of `loads`:
    /// `G^H f_k`, with `f_k` each force phased by its copy.
    fn load_vectors(&self, harmonic: u32, sectors: u32, loads: &[Vec<NodalForce>]) -> Vec<c64> {
        let n = self.free_dofs;
        let mut rhs = vec![c64::new(0.0, 0.0); n * loads.len()];
        for (column, forces) in rhs.chunks_exact_mut(n.max(1)).zip(loads) {
            for force in forces {
                let turns = u64::from(harmonic) * u64::from(force.copy) % u64::from(sectors);
                let angle = -TAU * turns as f64 / f64::from(sectors);
                let phase = c64::new(angle.cos(), angle.sin());
                for (a, entries) in self.node_map(force.node).iter().enumerate() {
                    for &(p, coefficient) in entries {
                        column[p] += coefficient.conj() * phase * force.force[a];
                    }
                }
            }
        }
        rhs
    }
}

/// A harmonic's element: the matrices on its unknowns (`map_dofs` order, row-major).
struct ReducedElement {
    stiffness: Vec<c64>,
    mass: Vec<c64>,
}

/// The unknowns an element's local map reaches, ascending.
fn map_dofs(map: &DofMap) -> Vec<usize> {
    let mut dofs: Vec<usize> = map.iter().flatten().map(|&(d, _)| d).collect();
    dofs.sort_unstable();
    dofs.dedup();
    dofs
}

/// `G^H A G` for the element's local map G.
fn reduce(map: &DofMap, stiffness: &[f64], nodal_mass: &[f64]) -> ReducedElement {
    let dofs = map_dofs(map);
    let n = dofs.len();
    let position = |d: usize| dofs.binary_search(&d).expect("a dof of the element");
    let local: Vec<Vec<(usize, c64)>> = map
        .iter()
        .map(|entries| entries.iter().map(|&(d, c)| (position(d), c)).collect())
        .collect();
    let zero = c64::new(0.0, 0.0);
    let mut k = vec![zero; n * n];
    let mut m = vec![zero; n * n];
    for i in 0..WEDGE_DOFS {
        for j in 0..WEDGE_DOFS {
            let kij = stiffness[i * WEDGE_DOFS + j];
            let mij = if i % 3 == j % 3 {
                nodal_mass[(i / 3) * WEDGE_NODES + j / 3]
            } else {
                0.0
            };
            for &(p, cp) in &local[i] {
                for &(q, cq) in &local[j] {
                    let weight = cp.conj() * cq;
                    k[p * n + q] += weight * kij;
                    m[p * n + q] += weight * mij;
                }
            }
        }
    }
    ReducedElement {
        stiffness: k,
        mass: m,
    }
}

/// Vectors per Lanczos block: a solve with 8 right-hand sides costs about twice one with a
/// single one at these sizes (the factor is read once).
const LANCZOS_BLOCK: usize = 8;

/// Relative Ritz residual of the modes kept: their eigenvalues are then exact to about its
/// square (1e-12), the shapes to about it.
const RESIDUAL_TOLERANCE: f64 = 1e-6;

/// Relative Ritz residual of the estimates that decide which modes lie below the limit.
const ESTIMATE_TOLERANCE: f64 = 1e-3;

/// The modes below `max_frequency` [Hz] of every sector harmonic of `sector`.
pub fn cyclic_modes(
    sector: &SectorMesh,
    material: &Material,
    max_frequency: f64,
) -> Result<CyclicSolution, CyclicError> {
    cyclic_modes_and_statics(sector, material, max_frequency, &[]).map(|(modes, _)| modes)
}

/// [`cyclic_modes`], and the static displacements of every harmonic under `loads` (each a
/// set of point forces on the wheel, see the module documentation) on the same factors.
pub fn cyclic_modes_and_statics(
    sector: &SectorMesh,
    material: &Material,
    max_frequency: f64,
    loads: &[Vec<NodalForce>],
) -> Result<(CyclicSolution, Vec<HarmonicStatics>), CyclicError> {
    let started = Instant::now();
    let elements: Vec<_> = (0..sector.mesh.elements.len())
        .map(|e| wedge_matrices(&sector.mesh.element_coordinates(e), material))
        .collect();
    let mut timings = CyclicTimings {
        element_matrices: started.elapsed(),
        ..CyclicTimings::default()
    };
    let limit = (TAU * max_frequency).powi(2);
    let mut harmonics = Vec::new();
    let mut statics = Vec::new();
    let mut largest_problem = 0;
    // One pattern and symbolic analysis for every harmonic (the same unknowns).
    let mut pattern: Option<(SymmetricPattern, CholeskyAnalysis)> = None;
    // A shift below the spectrum: the bore is clamped, K is positive definite.
    let shift = -(TAU * 10.0).powi(2);
    for k in 0..=sector.sectors / 2 {
        let assembly = Instant::now();
        let reduction = Reduction::new(sector, k);
        let unknowns = reduction.unknowns();
        largest_problem = largest_problem.max(unknowns);
        let mesh_elements = &sector.mesh.elements;
        if pattern.is_none() {
            let identity: Vec<Option<usize>> = (0..reduction.free_dofs).map(Some).collect();
            let built = SymmetricPattern::new(
                mesh_elements.len(),
                |e| map_dofs(&reduction.local_map(&mesh_elements[e])),
                &identity,
            )?;
            let analysis = built.analyse()?;
            pattern = Some((built, analysis));
        }
        let (pattern, analysis) = pattern.as_ref().expect("the pattern was just made");
        let mut lanczos = BlockLanczos::new(
            shift,
            LANCZOS_BLOCK,
            LanczosOptions {
                tolerance: RESIDUAL_TOLERANCE,
                ..LanczosOptions::default()
            },
        );
        // Every mode up to the limit, and one known to lie above it.
        let (pairs, solved) = if reduction.complex {
            // Hermitian: factorized in complex arithmetic; the Lanczos run works on the
            // real form (a, b) of a + i b and finds each degenerate pair once.
            let (shifted, mass) = assemble(pattern, sector, &elements, &reduction, shift, |v| v);
            timings.assembly += assembly.elapsed();
            let factorization = Instant::now();
            let factor = pattern.factorize_hermitian(analysis, &shifted)?;
            timings.factorization += factorization.elapsed();
            let solve = Instant::now();
            let pencil = HermitianPencil {
                factor: &factor,
                pattern,
                mass: &mass,
            };
            lanczos = lanczos.for_real_form(reduction.free_dofs);
            let pairs = lanczos.up_to(&pencil, limit, ESTIMATE_TOLERANCE, LANCZOS_BLOCK)?;
            timings.lanczos += solve.elapsed();
            let solved = (!loads.is_empty()).then(|| {
                let started = Instant::now();
                let f = reduction.load_vectors(k, sector.sectors, loads);
                let mut x = f.clone();
                factor.solve_in_place(&mut x);
                timings.statics += started.elapsed();
                (f, x)
            });
            (pairs, solved)
        } else {
            // Real: the phases are +-1, the imaginary parts zero.
            let (shifted, mass) = assemble(pattern, sector, &elements, &reduction, shift, |v| v.re);
            timings.assembly += assembly.elapsed();
            let factorization = Instant::now();
            let factor = pattern.factorize(analysis, &shifted)?;
            timings.factorization += factorization.elapsed();
            let solve = Instant::now();
            let pencil = SparsePencil {
                factor: &factor,
                pattern,
                mass: &mass,
            };
            let pairs = lanczos.up_to(&pencil, limit, ESTIMATE_TOLERANCE, LANCZOS_BLOCK)?;
            timings.lanczos += solve.elapsed();
            let solved = (!loads.is_empty()).then(|| {
                let started = Instant::now();
                // The phases are +-1 here: the loads are real.
                let f: Vec<c64> = reduction
                    .load_vectors(k, sector.sectors, loads)
                    .iter()
                    .map(|v| c64::new(v.re, 0.0))
                    .collect();
                let mut x: Vec<f64> = f.iter().map(|v| v.re).collect();
                factor.solve_in_place(&mut x);
                timings.statics += started.elapsed();
                (f, x.into_iter().map(|v| c64::new(v, 0.0)).collect())
            });
            (pairs, solved)
        };
        if let Some((f, x)) = solved {
            let started = Instant::now();
            statics.push(HarmonicStatics {
                harmonic: k,
                complex: reduction.complex,
                displacements: corrected_statics(sector, &reduction, &pairs, shift, &f, x),
            });
            timings.statics += started.elapsed();
        }
        let (eigenvalues, kept, solves) = (pairs.values, &pairs.vectors, pairs.steps);
        let shapes = kept.iter().map(|v| expand(sector, &reduction, v)).collect();
        harmonics.push(HarmonicSolution {
            harmonic: k,
            complex: reduction.complex,
            eigenvalues,
            solves,
            shapes,
        });
    }
    Ok((
        CyclicSolution {
            harmonics,
            largest_problem,
            timings,
        },
        statics,
    ))
}

/// The static fields from `x = A^-1 f` (load columns of the harmonic's unknowns,
/// `A = K - shift M`): corrected to `K^-1 f` over the modes found (module documentation)
/// and expanded to the sector's nodes.
fn corrected_statics(
    sector: &SectorMesh,
    reduction: &Reduction,
    pairs: &Eigenpairs,
    shift: f64,
    f: &[c64],
    mut x: Vec<c64>,
) -> Vec<Vec<f64>> {
    let n = reduction.free_dofs;
    // A mode as a complex vector: (a, b) stands for a + i b in a complex harmonic.
    let mode = |z: &[f64], i: usize| c64::new(z[i], if reduction.complex { z[n + i] } else { 0.0 });
    for (z, &lambda) in pairs.vectors.iter().zip(&pairs.values) {
        let scale = -shift / (lambda * (lambda - shift));
        for (u, f) in x.chunks_exact_mut(n).zip(f.chunks_exact(n)) {
            let dot = (0..n).fold(c64::new(0.0, 0.0), |sum, i| sum + mode(z, i).conj() * f[i]);
            let c = dot * scale;
            for (i, u) in u.iter_mut().enumerate() {
                *u += mode(z, i) * c;
            }
        }
    }
    x.chunks_exact(n)
        .map(|u| {
            let mut real_form: Vec<f64> = u.iter().map(|v| v.re).collect();
            if reduction.complex {
                real_form.extend(u.iter().map(|v| v.im));
            }
            expand(sector, reduction, &real_form)
        })
        .collect()
}

/// The shifted stiffness `K - shift M` and the mass of one harmonic on `pattern`, each
/// element reduced and added in turn (the reduced matrices are not kept), the entries
/// taken as `scalar` gives them (the real part for a real harmonic).
fn assemble<T>(
    pattern: &SymmetricPattern,
    sector: &SectorMesh,
    elements: &[WedgeMatrices],
    reduction: &Reduction,
    shift: f64,
    scalar: impl Fn(c64) -> T,
) -> (Vec<T>, Vec<T>)
where
    T: Copy
        + Default
        + std::ops::AddAssign
        + std::ops::Sub<Output = T>
        + std::ops::Mul<f64, Output = T>,
{
    let mut stiffness = vec![T::default(); pattern.nnz()];
    let mut mass = stiffness.clone();
    for (e, (element, matrices)) in sector.mesh.elements.iter().zip(elements).enumerate() {
        let reduced = reduce(
            &reduction.local_map(element),
            &matrices.stiffness,
            &matrices.nodal_mass,
        );
        let k: Vec<T> = reduced.stiffness.iter().map(|&v| scalar(v)).collect();
        let m: Vec<T> = reduced.mass.iter().map(|&v| scalar(v)).collect();
        pattern.add_element([&mut stiffness, &mut mass], e, [&k, &m]);
    }
    for (k, &m) in stiffness.iter_mut().zip(&mass) {
        *k = *k - m * shift;
    }
    (stiffness, mass)
}

/// A Hermitian pencil seen in its real form: vectors `(a, b)` of twice the unknowns stand
/// for `a + i b`; solves and products run in complex arithmetic.
struct HermitianPencil<'a> {
    factor: &'a HermitianCholesky,
    pattern: &'a SymmetricPattern,
    mass: &'a [c64],
}

impl HermitianPencil<'_> {
    fn complex(x: &[f64], n: usize) -> Vec<c64> {
        x.chunks_exact(2 * n)
            .flat_map(|v| (0..n).map(move |i| c64::new(v[i], v[n + i])))
            .collect()
    }

    fn real_form(z: &[c64], n: usize, x: &mut [f64]) {
        for (v, w) in x.chunks_exact_mut(2 * n).zip(z.chunks_exact(n)) {
            for i in 0..n {
                v[i] = w[i].re;
                v[n + i] = w[i].im;
            }
        }
    }
}

impl ShiftedPencil for HermitianPencil<'_> {
    fn dim(&self) -> usize {
        2 * self.pattern.dim()
    }
    fn solve(&self, x: &mut [f64]) {
        let n = self.pattern.dim();
        let mut z = Self::complex(x, n);
        self.factor.solve_in_place(&mut z);
        Self::real_form(&z, n, x);
    }
    fn mass(&self, x: &[f64], y: &mut [f64]) {
        let n = self.pattern.dim();
        let z = Self::complex(x, n);
        let mut mz = vec![c64::new(0.0, 0.0); n];
        self.pattern.multiply_hermitian(self.mass, &z, &mut mz);
        Self::real_form(&mz, n, y);
    }
}

/// The sector shape of every node from a harmonic's unknowns (see
/// [`HarmonicSolution::shapes`]).
fn expand(sector: &SectorMesh, reduction: &Reduction, x: &[f64]) -> Vec<f64> {
    let nodes = sector.mesh.nodes.len();
    let parts = if reduction.complex { 2 } else { 1 };
    let mut shape = vec![0.0; parts * 3 * nodes];
    let (cr, ci) = reduction.phase;
    let (c, s) = (reduction.alpha.cos(), reduction.alpha.sin());
    let rotate = |u: [f64; 3]| [c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]];
    let get = |node: usize, part: usize| -> [f64; 3] {
        let first = reduction.first_dof[node];
        let offset = part * reduction.free_dofs;
        [
            x[offset + first],
            x[offset + first + 1],
            x[offset + first + 2],
        ]
    };
    for n in 0..nodes {
        let (re, im) = if reduction.first_dof[n] != usize::MAX {
            (get(n, 0), if parts == 2 { get(n, 1) } else { [0.0; 3] })
        } else if let Some(first) = reduction.partner[n]
            && reduction.first_dof[first] != usize::MAX
        {
            let a = rotate(get(first, 0));
            let b = if parts == 2 {
                rotate(get(first, 1))
            } else {
                [0.0; 3]
            };
            (
                [0, 1, 2].map(|d| cr * a[d] - ci * b[d]),
                [0, 1, 2].map(|d| ci * a[d] + cr * b[d]),
            )
        } else {
            ([0.0; 3], [0.0; 3])
        };
        shape[3 * n..3 * n + 3].copy_from_slice(&re);
        if parts == 2 {
            shape[3 * nodes + 3 * n..3 * nodes + 3 * n + 3].copy_from_slice(&im);
        }
    }
    shape
}

impl CyclicSolution {
    /// Every natural frequency of the wheel below the limit [Hz], ascending, each complex
    /// harmonic's eigenvalue counted twice (its degenerate pair).
    pub fn wheel_frequencies(&self) -> Vec<f64> {
        let mut f: Vec<f64> = self
            .harmonics
            .iter()
            .flat_map(|h| {
                let copies = if h.complex { 2 } else { 1 };
                h.eigenvalues
                    .iter()
                    .flat_map(move |&l| std::iter::repeat_n(l.max(0.0).sqrt() / (2.0 * PI), copies))
            })
            .collect();
        f.sort_by(f64::total_cmp);
        f
    }
}

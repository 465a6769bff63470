//! Modal analysis of a perforated wheel's 3D model (thesis 3.3.1 and 3.5.1: bore clamped,
//! every mode below N_m's limit of 6 kHz), by cyclic symmetry.
//!
//! A wheel of g identical sectors has modes that repeat from sector to sector up to a
//! phase: `u(theta + 2 pi / g) = e^(i k 2 pi / g) R u(theta)` with R the rotation by the
//! sector angle and the sector harmonic k = 0 .. g / 2. Each k is one eigenproblem on one
//! sector whose second side's dofs are the first side's turned and phased. For k = 0 and
//! k = g / 2 the phase is +-1 and the problem is real. For the others the sector's
//! displacement is complex, `a + i b`; the problem is solved in the real form of twice
//! the size (the sector's real and imaginary parts as two copies of the sector coupled
//! only through the side constraint), whose eigenvalues come in equal pairs `(a, b)`,
//! `(-b, a)`: the Lanczos run keeps its basis orthogonal to the partners (a complex run in
//! real arithmetic), so each pair is found once, and it stands for two modes of the wheel
//! (a degenerate pair). A scheme without common factor (g = 1) is the whole wheel, k = 0.
//!
//! Per harmonic: one sparse Cholesky factorization of `K - sigma M` and a shift-invert
//! Lanczos run (`crate::numerics`), continued until the next eigenvalue estimate lies
//! above the limit. The element matrices are computed once and shared by every k, and so
//! are the sparsity pattern and its symbolic analysis (one for the real harmonics, one for
//! the complex ones).

use super::mesh::SectorMesh;
use crate::fe::material::Material;
use crate::fe::solid::{WEDGE_DOFS, WEDGE_NODES, wedge_matrices};
use crate::numerics::block_lanczos::BlockLanczos;
use crate::numerics::lanczos::{LanczosError, LanczosOptions, SparsePencil};
use crate::numerics::sparse::{CholeskyAnalysis, SparseError, SymmetricPattern};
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

/// The modal analysis of a sector mesh.
#[derive(Clone, Debug)]
pub struct CyclicSolution {
    pub harmonics: Vec<HarmonicSolution>,
    /// Unknowns of the largest harmonic problem.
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
/// coefficient), for the real copy and (complex harmonics) the imaginary copy.
type DofMap = Vec<Vec<(usize, f64)>>;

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

    fn unknowns(&self) -> usize {
        if self.complex {
            2 * self.free_dofs
        } else {
            self.free_dofs
        }
    }

    /// Maps of an element's 45 local dofs for the real copy (`copy` 0) or the imaginary
    /// one (1): the displacement of the copy at each local dof as a combination of the
    /// unknowns.
    fn local_map(&self, element: &[usize; WEDGE_NODES], copy: usize) -> DofMap {
        let offset = if copy == 1 { self.free_dofs } else { 0 };
        let (cr, ci) = self.phase;
        let (c, s) = (self.alpha.cos(), self.alpha.sin());
        let rotation = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let mut map = Vec::with_capacity(WEDGE_DOFS);
        for &node in element {
            for (a, rotation_row) in rotation.iter().enumerate() {
                let mut entries = Vec::new();
                if self.first_dof[node] != usize::MAX {
                    entries.push((offset + self.first_dof[node] + a, 1.0));
                } else if let Some(first) = self.partner[node]
                    && self.first_dof[first] != usize::MAX
                {
                    // u_second = e^(i k alpha) R u_first: real copy cr R a - ci R b,
                    // imaginary copy ci R a + cr R b.
                    let (on_real, on_imaginary) = if copy == 0 { (cr, -ci) } else { (ci, cr) };
                    // Every entry the rotation can have (not only the non-zero ones): the
                    // pattern then depends only on whether the harmonic is complex.
                    for (b, &rab) in rotation_row.iter().enumerate() {
                        if (a == 2) != (b == 2) {
                            continue;
                        }
                        let dof = self.first_dof[first] + b;
                        entries.push((dof, on_real * rab));
                        if self.complex {
                            entries.push((self.free_dofs + dof, on_imaginary * rab));
                        }
                    }
                }
                map.push(entries);
            }
        }
        map
    }
}

/// A harmonic's element: its unknowns and the matrices on them (row-major).
struct ReducedElement {
    dofs: Vec<usize>,
    stiffness: Vec<f64>,
    mass: Vec<f64>,
}

/// `sum_copies G^T A G` for the copies' local maps.
fn reduce(maps: &[DofMap], stiffness: &[f64], nodal_mass: &[f64]) -> ReducedElement {
    let mut dofs: Vec<usize> = maps
        .iter()
        .flat_map(|m| m.iter().flatten().map(|&(d, _)| d))
        .collect();
    dofs.sort_unstable();
    dofs.dedup();
    let n = dofs.len();
    let position = |d: usize| dofs.binary_search(&d).expect("a dof of the element");
    let mut k = vec![0.0; n * n];
    let mut m = vec![0.0; n * n];
    for map in maps {
        let local: Vec<Vec<(usize, f64)>> = map
            .iter()
            .map(|entries| entries.iter().map(|&(d, c)| (position(d), c)).collect())
            .collect();
        for i in 0..WEDGE_DOFS {
            if local[i].is_empty() {
                continue;
            }
            for j in 0..WEDGE_DOFS {
                if local[j].is_empty() {
                    continue;
                }
                let kij = stiffness[i * WEDGE_DOFS + j];
                let mij = if i % 3 == j % 3 {
                    nodal_mass[(i / 3) * WEDGE_NODES + j / 3]
                } else {
                    0.0
                };
                for &(p, cp) in &local[i] {
                    for &(q, cq) in &local[j] {
                        k[p * n + q] += cp * cq * kij;
                        m[p * n + q] += cp * cq * mij;
                    }
                }
            }
        }
    }
    ReducedElement {
        dofs,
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
    let mut largest_problem = 0;
    let mut patterns: [Option<(SymmetricPattern, CholeskyAnalysis)>; 2] = [None, None];
    for k in 0..=sector.sectors / 2 {
        let assembly = Instant::now();
        let reduction = Reduction::new(sector, k);
        let copies = if reduction.complex { 2 } else { 1 };
        let mut reduced = Vec::with_capacity(copies * elements.len());
        for (e, element) in sector.mesh.elements.iter().enumerate() {
            let on_side = element.iter().any(|&n| reduction.partner[n].is_some());
            let matrices = &elements[e];
            if on_side {
                let maps: Vec<DofMap> = (0..copies)
                    .map(|c| reduction.local_map(element, c))
                    .collect();
                reduced.push(reduce(&maps, &matrices.stiffness, &matrices.nodal_mass));
            } else {
                for c in 0..copies {
                    let map = reduction.local_map(element, c);
                    reduced.push(reduce(&[map], &matrices.stiffness, &matrices.nodal_mass));
                }
            }
        }
        let unknowns = reduction.unknowns();
        largest_problem = largest_problem.max(unknowns);
        // One pattern and symbolic analysis for the real harmonics, one for the complex.
        let slot = &mut patterns[usize::from(reduction.complex)];
        if slot.is_none() {
            let identity: Vec<Option<usize>> = (0..unknowns).map(Some).collect();
            let pattern =
                SymmetricPattern::new(reduced.len(), |v| reduced[v].dofs.clone(), &identity)?;
            let analysis = pattern.analyse()?;
            *slot = Some((pattern, analysis));
        }
        let (pattern, analysis) = slot.as_ref().expect("the pattern was just made");
        let mut stiffness = pattern.zeros();
        let mut mass = pattern.zeros();
        for (v, element) in reduced.iter().enumerate() {
            pattern.add_element(
                [&mut stiffness, &mut mass],
                v,
                [&element.stiffness, &element.mass],
            );
        }
        drop(reduced);
        // A shift below the spectrum: the bore is clamped, K is positive definite.
        let shift = -(TAU * 10.0).powi(2);
        let shifted: Vec<f64> = stiffness
            .iter()
            .zip(&mass)
            .map(|(k, m)| k - shift * m)
            .collect();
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
        let mut lanczos = BlockLanczos::new(
            shift,
            LANCZOS_BLOCK,
            LanczosOptions {
                tolerance: RESIDUAL_TOLERANCE,
                ..LanczosOptions::default()
            },
        );
        if reduction.complex {
            // One member of each degenerate pair (a, b), (-b, a): the complex run.
            lanczos = lanczos.for_real_form(reduction.free_dofs);
        }
        // Every mode up to the limit, and one known to lie above it.
        let pairs = lanczos.up_to(&pencil, limit, ESTIMATE_TOLERANCE, LANCZOS_BLOCK)?;
        let (eigenvalues, kept, solves) = (pairs.values, &pairs.vectors, pairs.steps);
        timings.lanczos += solve.elapsed();
        let shapes = kept.iter().map(|v| expand(sector, &reduction, v)).collect();
        harmonics.push(HarmonicSolution {
            harmonic: k,
            complex: reduction.complex,
            eigenvalues,
            solves,
            shapes,
        });
    }
    Ok(CyclicSolution {
        harmonics,
        largest_problem,
        timings,
    })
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

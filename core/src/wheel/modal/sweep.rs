//! The multi-harmonic eigen-solve of a wheel model (thesis 3.5.2.2; N_m modes, 3.3.2): per
//! harmonic one numeric Cholesky factorization of the shifted stiffness and a shift-invert
//! Lanczos run, with the modes wanted decided over all harmonics together (the lowest N_m
//! of the wheel, or all below a frequency) and harmonics without modes below the cut
//! cleared by a factorization instead of an eigen-solve (Sylvester's law of inertia).

use super::model::WheelModel;
use super::{ModalError, Mode, ModeSelection, StageTimings};
use crate::numerics::lanczos::{
    Lanczos, LanczosError, LanczosOptions, RitzEstimates, ShiftedPencil,
};
use crate::numerics::sparse::{Cholesky, NodalMatrix, SparseError};
use std::f64::consts::PI;
use std::time::{Duration, Instant};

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
    pub(super) solvers: Vec<Option<HarmonicSolver>>,
}

/// Relative Ritz residual of the estimates that decide which modes lie below the cut.
const ESTIMATE_TOLERANCE: f64 = 1e-3;

/// A factorized harmonic and its resumable Lanczos run.
pub(super) struct HarmonicSolver {
    pub(super) harmonic: u32,
    pub(super) factor: Cholesky,
    /// The circumferential factor c_n of the harmonic's mass.
    pub(super) mass_scale: f64,
    pub(super) lanczos: Lanczos,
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
pub(super) struct HarmonicPencil<'a> {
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

impl WheelModel {
    /// Factorizes the shifted stiffness of one harmonic; returns the solver and the time.
    pub(super) fn harmonic_solver(
        &self,
        harmonic: u32,
    ) -> Result<(HarmonicSolver, Duration), ModalError> {
        self.harmonic_solver_from(harmonic, None)
    }

    /// As [`Self::harmonic_solver`], the Lanczos run leaning towards a start direction.
    pub(super) fn harmonic_solver_from(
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
                mass_scale: crate::fe::axisymmetric::circumferential_factor(harmonic),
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
    pub(super) fn definite_above(
        &self,
        harmonic: u32,
        shift: f64,
    ) -> Result<(bool, Duration), ModalError> {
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
    pub(super) fn definite_through(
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
    pub(super) fn continue_run<T>(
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
    pub(super) fn extract(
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
    pub(super) fn estimate(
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
    pub(super) fn lowest_may_exceed(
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
    pub(super) fn widen_below(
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

    /// The eigenvalue up to which modes are wanted, from what has been found so far.
    pub(super) fn cut_eigenvalue(
        &self,
        found: &[HarmonicModes],
        weight: &impl Fn(u32) -> usize,
    ) -> f64 {
        let values: Vec<(u32, Vec<f64>)> = found
            .iter()
            .map(|h| (h.harmonic, h.eigenvalues.clone()))
            .collect();
        self.cut_of(&values, weight)
    }

    /// The cut implied by eigenvalues (or estimates) per harmonic: the frequency limit, or
    /// the value at which the weighted count reaches N_m (infinite if it does not).
    pub(super) fn cut_of(&self, values: &[(u32, Vec<f64>)], weight: &impl Fn(u32) -> usize) -> f64 {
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
}

//! Shift-invert Lanczos for the smallest eigenpairs of the symmetric generalized problem
//! `K x = lambda M x` (K symmetric, M symmetric positive definite), the eigen-solver of the
//! wheel's modal analysis (thesis 3.5.2.2; the role of the Block Lanczos extraction of
//! ANSYS there).
//!
//! With a shift `sigma` below the spectrum, `K - sigma M` is positive definite and is
//! factorized once (sparse Cholesky); the operator `(K - sigma M)^-1 M` is symmetric in
//! the M inner product with eigenvalues `theta = 1 / (lambda - sigma)`, largest for the
//! wanted `lambda`. The Lanczos basis is kept M-orthonormal by full
//! re-orthogonalisation (classical Gram-Schmidt, twice), so no spurious copies appear;
//! the Ritz pairs of the tridiagonal matrix converge when the residual estimate
//! `|beta_j s_j|` falls below `tolerance * theta`.

use super::sparse::{Cholesky, SymmetricPattern};
use super::{axpy, dot};
use nalgebra::{DMatrix, SymmetricEigen};
use std::cell::RefCell;
use thiserror::Error;

/// The shifted pencil: solves with `K - sigma M` and products with `M`.
pub trait ShiftedPencil {
    /// Number of unknowns.
    fn dim(&self) -> usize;
    /// `x <- (K - sigma M)^-1 x`.
    fn solve(&self, x: &mut [f64]);
    /// `y = M x`.
    fn mass(&self, x: &[f64], y: &mut [f64]);
}

/// The pencil of two sparse matrices on one pattern, with `K - sigma M` factorized.
pub struct SparsePencil<'a> {
    pub factor: &'a Cholesky,
    pub pattern: &'a SymmetricPattern,
    pub mass: &'a [f64],
}

impl ShiftedPencil for SparsePencil<'_> {
    fn dim(&self) -> usize {
        self.pattern.dim()
    }
    fn solve(&self, x: &mut [f64]) {
        self.factor.solve_in_place(x);
    }
    fn mass(&self, x: &[f64], y: &mut [f64]) {
        self.pattern.multiply(self.mass, x, y);
    }
}

/// Options of the iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LanczosOptions {
    /// Relative residual at which a Ritz pair counts as converged.
    pub tolerance: f64,
    /// Seed of the (deterministic) start vector.
    pub seed: u64,
}

impl Default for LanczosOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-8,
            seed: 0x5eed,
        }
    }
}

/// Eigenvalues (ascending) and M-orthonormal eigenvectors.
#[derive(Clone, Debug)]
pub struct Eigenpairs {
    pub values: Vec<f64>,
    pub vectors: Vec<Vec<f64>>,
    /// Lanczos steps taken (= solves with the shifted matrix).
    pub steps: usize,
}

#[derive(Debug, Error, PartialEq)]
pub enum LanczosError {
    #[error("asked for {wanted} eigenpairs of a problem with {dim} unknowns")]
    TooMany { wanted: usize, dim: usize },
    #[error("Lanczos did not converge in {steps} steps ({converged} of {wanted} pairs)")]
    NotConverged {
        steps: usize,
        converged: usize,
        wanted: usize,
    },
    #[error("the mass matrix is not positive definite on the Krylov space")]
    IndefiniteMass,
}

/// The `count` smallest eigenpairs of `K x = lambda M x`, given the pencil shifted by
/// `shift` (which must lie below the smallest eigenvalue).
pub fn smallest_eigenpairs(
    pencil: &impl ShiftedPencil,
    shift: f64,
    count: usize,
    options: &LanczosOptions,
) -> Result<Eigenpairs, LanczosError> {
    Lanczos::new(shift, *options).smallest(pencil, count)
}

/// Estimates of the lowest eigenvalues from a partly converged Lanczos run, ascending.
/// `upper[i]` is the i-th Ritz value, an upper bound of the i-th eigenvalue (interlacing);
/// `lower[i]` bounds from below the eigenvalue the i-th Ritz pair approximates (from its
/// residual), the i-th eigenvalue itself as long as no lower one has been missed, which
/// a random start vector makes improbable.
#[derive(Clone, Debug, PartialEq)]
pub struct RitzEstimates {
    pub upper: Vec<f64>,
    pub lower: Vec<f64>,
}

/// A Lanczos iteration that can be resumed: asking for more eigenpairs later extends the
/// same Krylov basis instead of starting again.
pub struct Lanczos {
    shift: f64,
    options: LanczosOptions,
    rng: SplitMix64,
    basis: Vec<Vec<f64>>,
    mass_basis: Vec<Vec<f64>>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    /// The next basis vector and its mass product (after the first step).
    next: Option<(Vec<f64>, Vec<f64>)>,
    /// The norm of the last residual (0 on an invariant subspace).
    last_beta: f64,
    /// A direction the first basis vector leans towards.
    start: Option<Vec<f64>>,
}

/// The Ritz pairs of the current tridiagonal matrix T: theta descending, the
/// eigenvectors of T (columns in the same order) and the residual norm of each pair.
struct RitzPairs {
    theta: Vec<f64>,
    vectors: DMatrix<f64>,
    residual: Vec<f64>,
}

impl Lanczos {
    pub fn new(shift: f64, options: LanczosOptions) -> Self {
        Self {
            shift,
            options,
            rng: SplitMix64(options.seed),
            basis: Vec::new(),
            mass_basis: Vec::new(),
            alpha: Vec::new(),
            beta: Vec::new(),
            next: None,
            last_beta: 0.0,
            start: None,
        }
    }

    /// Leans the first basis vector towards `start` (a guess of the wanted eigenvectors'
    /// span; a random part is added).
    pub fn with_start(mut self, start: Vec<f64>) -> Self {
        self.start = Some(start);
        self
    }

    /// The sum of the current Ritz vectors of the `count` largest Ritz values (the lowest
    /// eigenvalues), a start for a neighbouring problem.
    pub fn ritz_vector_sum(&self, count: usize) -> Option<Vec<f64>> {
        if self.steps() == 0 {
            return None;
        }
        let pairs = self.ritz_pairs();
        let n = self.basis[0].len();
        let mut sum = vec![0.0; n];
        for i in 0..count.min(pairs.theta.len()) {
            for (j, v) in self.basis.iter().enumerate() {
                axpy(pairs.vectors[(j, i)], v, &mut sum);
            }
        }
        Some(sum)
    }

    /// Steps taken so far (= solves with the shifted matrix).
    pub fn steps(&self) -> usize {
        self.alpha.len()
    }

    /// Removes from `z` its components along the basis in the M inner product (classical
    /// Gram-Schmidt, twice: full re-orthogonalisation). Each pass forms all coefficients
    /// first and then subtracts them block by block, so `z` stays in cache.
    fn orthogonalise(&self, z: &mut [f64]) {
        let k = self.basis.len();
        if k == 0 {
            return;
        }
        let mut coefficients = vec![0.0; k];
        for _ in 0..2 {
            for (c, mv) in coefficients.iter_mut().zip(&self.mass_basis) {
                *c = dot(z, mv);
            }
            for (start, block) in (0..z.len()).step_by(BLOCK).zip(z.chunks_mut(BLOCK)) {
                let end = start + block.len();
                for (c, v) in coefficients.iter().zip(&self.basis) {
                    axpy(-c, &v[start..end], block);
                }
            }
        }
    }

    /// A new direction M-orthogonal to the basis, M-normalised.
    fn fresh_direction(
        &mut self,
        pencil: &impl ShiftedPencil,
    ) -> Result<(Vec<f64>, Vec<f64>), LanczosError> {
        let n = pencil.dim();
        let mut z = random_vector(&mut self.rng, n);
        if self.basis.is_empty()
            && let Some(start) = self.start.take()
        {
            // The given direction, with a random part of a third of its length: every
            // eigenvector keeps a component in the start, so none is missed.
            let (random, given) = (dot(&z, &z).sqrt(), dot(&start, &start).sqrt());
            if given > 0.0 && start.len() == n {
                let factor = START_OVER_RANDOM * random / given;
                for (zi, si) in z.iter_mut().zip(&start) {
                    *zi += factor * si;
                }
            }
        }
        self.orthogonalise(&mut z);
        let mut mz = vec![0.0; n];
        pencil.mass(&z, &mut mz);
        let norm = dot(&z, &mz);
        if norm <= 0.0 {
            return Err(LanczosError::IndefiniteMass);
        }
        let norm = norm.sqrt();
        scale(&mut z, 1.0 / norm);
        scale(&mut mz, 1.0 / norm);
        Ok((z, mz))
    }

    /// One Lanczos step; returns whether it ended on an invariant subspace.
    fn step(&mut self, pencil: &impl ShiftedPencil) -> Result<bool, LanczosError> {
        let (q, mq) = match self.next.take() {
            Some(pair) => pair,
            None if self.basis.is_empty() => self.fresh_direction(pencil)?,
            None => {
                // The last step ended on an invariant subspace.
                self.beta.push(0.0);
                self.fresh_direction(pencil)?
            }
        };
        // z = Op q = (K - sigma M)^-1 M q.
        let mut z = spare_vector(mq.len());
        z.copy_from_slice(&mq);
        pencil.solve(&mut z);
        let a = dot(&z, &mq);
        self.alpha.push(a);
        self.basis.push(q);
        self.mass_basis.push(mq);
        self.orthogonalise(&mut z);
        let mut mz = spare_vector(z.len());
        pencil.mass(&z, &mut mz);
        let b2 = dot(&z, &mz);
        let invariant = b2 <= (1e-14 * a.abs()).powi(2);
        if invariant {
            self.last_beta = 0.0;
        } else {
            let b = b2.max(0.0).sqrt();
            scale(&mut z, 1.0 / b);
            scale(&mut mz, 1.0 / b);
            self.beta.push(b);
            self.last_beta = b;
            self.next = Some((z, mz));
        }
        Ok(invariant)
    }

    /// Ritz pairs of the basis so far.
    fn ritz_pairs(&self) -> RitzPairs {
        let steps = self.steps();
        let (theta, vectors) = tridiagonal_eigen(&self.alpha, &self.beta[..steps - 1]);
        let residual = (0..theta.len())
            .map(|i| (self.last_beta * vectors[(steps - 1, i)]).abs())
            .collect();
        RitzPairs {
            theta,
            vectors,
            residual,
        }
    }

    /// Steps until the `count` largest Ritz values of the operator have residuals below
    /// `tolerance * theta` (or the basis spans the whole space).
    fn advance(
        &mut self,
        pencil: &impl ShiftedPencil,
        count: usize,
        tolerance: f64,
    ) -> Result<RitzPairs, LanczosError> {
        let n = pencil.dim();
        if count > n {
            return Err(LanczosError::TooMany {
                wanted: count,
                dim: n,
            });
        }
        let max_steps = n.min(20 * count + 200);
        let converged = |pairs: &RitzPairs| {
            pairs.theta.len() >= count
                && (0..count).all(|i| {
                    pairs.theta[i] > 0.0 && pairs.residual[i] <= tolerance * pairs.theta[i]
                })
        };
        if self.steps() >= count {
            let pairs = self.ritz_pairs();
            if converged(&pairs) {
                return Ok(pairs);
            }
        }
        loop {
            let invariant = self.step(pencil)?;
            let steps = self.steps();
            // The Ritz values are cheap to form for these short runs: checked every step.
            if steps >= count || invariant || steps == max_steps {
                let pairs = self.ritz_pairs();
                if converged(&pairs) {
                    return Ok(pairs);
                }
                if steps >= max_steps {
                    let done = (0..count.min(pairs.theta.len()))
                        .take_while(|&i| pairs.residual[i] <= tolerance * pairs.theta[i].abs())
                        .count();
                    return Err(LanczosError::NotConverged {
                        steps,
                        converged: done,
                        wanted: count,
                    });
                }
            }
        }
    }

    /// The `count` smallest eigenpairs, converged to the options' tolerance, continuing
    /// the iteration as far as needed.
    pub fn smallest(
        &mut self,
        pencil: &impl ShiftedPencil,
        count: usize,
    ) -> Result<Eigenpairs, LanczosError> {
        if count == 0 {
            return Ok(Eigenpairs {
                values: Vec::new(),
                vectors: Vec::new(),
                steps: self.steps(),
            });
        }
        let pairs = self.advance(pencil, count, self.options.tolerance)?;
        let n = pencil.dim();
        let mut values = Vec::with_capacity(count);
        let mut vectors = Vec::with_capacity(count);
        for i in 0..count {
            values.push(self.shift + 1.0 / pairs.theta[i]);
            let mut x = vec![0.0; n];
            for (k, v) in self.basis.iter().enumerate() {
                axpy(pairs.vectors[(k, i)], v, &mut x);
            }
            vectors.push(x);
        }
        Ok(Eigenpairs {
            values,
            vectors,
            steps: self.steps(),
        })
    }

    /// Estimates of the `count` smallest eigenvalues, each Ritz pair converged to the
    /// relative residual `tolerance` (looser than the options' one: enough to decide
    /// which eigenvalues lie below a limit), continuing the iteration as far as needed.
    pub fn estimates(
        &mut self,
        pencil: &impl ShiftedPencil,
        count: usize,
        tolerance: f64,
    ) -> Result<RitzEstimates, LanczosError> {
        if count == 0 {
            return Ok(RitzEstimates {
                upper: Vec::new(),
                lower: Vec::new(),
            });
        }
        let pairs = self.advance(pencil, count, tolerance)?;
        let upper = (0..count)
            .map(|i| self.shift + 1.0 / pairs.theta[i])
            .collect();
        let lower = (0..count)
            .map(|i| self.shift + 1.0 / (pairs.theta[i] + pairs.residual[i]))
            .collect();
        Ok(RitzEstimates { upper, lower })
    }
}

/// Total length of the vectors kept for reuse on a thread [f64 entries]: 64 MiB.
const SPARE_VECTOR_ENTRIES: usize = 8 << 20;

thread_local! {
    /// Basis vectors of the Lanczos runs dropped on this thread. A run adds two vectors
    /// per step and keeps them to its end; memory fresh from the system costs a page fault
    /// per 4 KiB on first touch (about 27 per step at 6852 unknowns, a few milliseconds
    /// per wheel analysis), so later runs take these instead.
    static SPARE_VECTORS: RefCell<Vec<Vec<f64>>> = const { RefCell::new(Vec::new()) };
}

/// A vector of `len` entries (contents unspecified) from the spare ones if one fits.
fn spare_vector(len: usize) -> Vec<f64> {
    let spare = SPARE_VECTORS.with_borrow_mut(|spare| {
        while let Some(v) = spare.pop() {
            if v.capacity() >= len {
                return Some(v);
            }
        }
        None
    });
    match spare {
        Some(mut v) => {
            v.resize(len, 0.0);
            v
        }
        None => vec![0.0; len],
    }
}

impl Drop for Lanczos {
    fn drop(&mut self) {
        let vectors = self
            .basis
            .drain(..)
            .chain(self.mass_basis.drain(..))
            .chain(self.next.take().into_iter().flat_map(|(q, mq)| [q, mq]));
        SPARE_VECTORS.with_borrow_mut(|spare| {
            let mut total: usize = spare.iter().map(Vec::capacity).sum();
            for v in vectors {
                total += v.capacity();
                if total > SPARE_VECTOR_ENTRIES {
                    break;
                }
                spare.push(v);
            }
        });
    }
}

/// Length of a given start direction relative to the random part added to it.
const START_OVER_RANDOM: f64 = 3.0;

/// Length of the blocks in which the orthogonalisation subtracts the basis vectors.
const BLOCK: usize = 1024;

/// Ritz values (descending theta) and vectors of the tridiagonal matrix.
fn tridiagonal_eigen(alpha: &[f64], beta: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let m = alpha.len();
    let mut t = DMatrix::<f64>::zeros(m, m);
    for i in 0..m {
        t[(i, i)] = alpha[i];
        if i + 1 < m {
            t[(i, i + 1)] = beta[i];
            t[(i + 1, i)] = beta[i];
        }
    }
    let eigen = SymmetricEigen::new(t);
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
    let values = order.iter().map(|&i| eigen.eigenvalues[i]).collect();
    let vectors = DMatrix::from_fn(m, m, |r, c| eigen.eigenvectors[(r, order[c])]);
    (values, vectors)
}

fn scale(x: &mut [f64], a: f64) {
    for xi in x {
        *xi *= a;
    }
}

/// A small deterministic generator for start vectors (SplitMix64).
pub(crate) struct SplitMix64(pub(crate) u64);

impl SplitMix64 {
    pub(crate) fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

fn random_vector(rng: &mut SplitMix64, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.next_unit()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense test pencil: K tridiagonal spring chain, M diagonal masses.
    struct Chain {
        k: DMatrix<f64>,
        shifted_inverse: DMatrix<f64>,
        m: Vec<f64>,
    }

    impl Chain {
        fn new(n: usize, shift: f64, free_end: bool) -> Self {
            let mut k = DMatrix::<f64>::zeros(n, n);
            for i in 0..n {
                k[(i, i)] = if free_end && i + 1 == n { 1.0 } else { 2.0 };
                if i + 1 < n {
                    k[(i, i + 1)] = -1.0;
                    k[(i + 1, i)] = -1.0;
                }
            }
            let m: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * (i % 3) as f64).collect();
            let mut shifted = k.clone();
            for i in 0..n {
                shifted[(i, i)] -= shift * m[i];
            }
            let shifted_inverse = shifted.try_inverse().unwrap();
            Self {
                k,
                shifted_inverse,
                m,
            }
        }
    }

    impl ShiftedPencil for Chain {
        fn dim(&self) -> usize {
            self.m.len()
        }
        fn solve(&self, x: &mut [f64]) {
            let v = nalgebra::DVector::from_column_slice(x);
            x.copy_from_slice((&self.shifted_inverse * v).as_slice());
        }
        fn mass(&self, x: &[f64], y: &mut [f64]) {
            for i in 0..x.len() {
                y[i] = self.m[i] * x[i];
            }
        }
    }

    fn reference(chain: &Chain) -> Vec<f64> {
        // M^-1/2 K M^-1/2, dense.
        let n = chain.m.len();
        let c = DMatrix::from_fn(n, n, |i, j| {
            chain.k[(i, j)] / (chain.m[i] * chain.m[j]).sqrt()
        });
        let mut values: Vec<f64> = SymmetricEigen::new(c).eigenvalues.iter().copied().collect();
        values.sort_by(f64::total_cmp);
        values
    }

    #[test]
    fn matches_dense_eigenvalues_and_vectors_are_m_orthonormal() {
        let shift = -0.01;
        let chain = Chain::new(300, shift, true);
        let exact = reference(&chain);
        let pairs = smallest_eigenpairs(&chain, shift, 12, &LanczosOptions::default()).unwrap();
        for (i, (&ours, &theirs)) in pairs.values.iter().zip(&exact).enumerate() {
            assert!(
                (ours - theirs).abs() <= 1e-8 * theirs.abs(),
                "{i}: {ours} vs {theirs}"
            );
        }
        let n = chain.m.len();
        for (a, x) in pairs.vectors.iter().enumerate() {
            // Residual K x - lambda M x.
            let kx = &chain.k * nalgebra::DVector::from_column_slice(x);
            let residual: f64 = (0..n)
                .map(|i| (kx[i] - pairs.values[a] * chain.m[i] * x[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(residual < 1e-7, "mode {a}: residual {residual}");
            for (b, y) in pairs.vectors.iter().enumerate() {
                let product: f64 = (0..n).map(|i| x[i] * chain.m[i] * y[i]).sum();
                let expected = if a == b { 1.0 } else { 0.0 };
                assert!((product - expected).abs() < 1e-9, "({a}, {b}): {product}");
            }
        }
    }

    #[test]
    fn a_singular_stiffness_gives_the_zero_eigenvalue() {
        // Free-free chain: K has the rigid-body null vector; a negative shift makes the
        // pencil definite and the zero eigenvalue is found.
        let n = 40;
        let shift = -0.5;
        let mut chain = Chain::new(n, shift, true);
        chain.k[(0, 0)] = 1.0;
        let mut shifted = chain.k.clone();
        for i in 0..n {
            shifted[(i, i)] -= shift * chain.m[i];
        }
        chain.shifted_inverse = shifted.try_inverse().unwrap();
        let pairs = smallest_eigenpairs(&chain, shift, 3, &LanczosOptions::default()).unwrap();
        assert!(pairs.values[0].abs() < 1e-10, "{}", pairs.values[0]);
        let exact = reference(&chain);
        assert!((pairs.values[2] - exact[2]).abs() < 1e-9 * exact[2]);
    }

    #[test]
    fn loose_estimates_bracket_the_eigenvalues_and_resume_to_full_accuracy() {
        // Shift 0 (the chain is held at one end), as for a clamped wheel: the relative
        // residual then bounds the relative error of the eigenvalue.
        let shift = 0.0;
        let chain = Chain::new(300, shift, true);
        let exact = reference(&chain);
        let mut lanczos = Lanczos::new(shift, LanczosOptions::default());
        let estimates = lanczos.estimates(&chain, 4, 1e-3).unwrap();
        let loose_steps = lanczos.steps();
        for (i, exact) in exact.iter().take(4).enumerate() {
            let (lower, upper) = (estimates.lower[i], estimates.upper[i]);
            // Ritz values bound from above; the residual interval contains the eigenvalue
            // (to the rounding of the dense reference, about 1e-15 of the largest one).
            let rounding = 1e-9 * exact;
            assert!(upper >= exact - rounding, "{i}: {upper} < {exact}");
            assert!(lower <= exact + rounding, "{i}: {lower} > {exact}");
            assert!(upper - lower < 0.01 * upper, "{i}: [{lower}, {upper}]");
        }
        // The same run continues to the full tolerance: more steps, the same values.
        let pairs = lanczos.smallest(&chain, 4).unwrap();
        assert!(
            pairs.steps > loose_steps,
            "{} vs {loose_steps}",
            pairs.steps
        );
        for (ours, theirs) in pairs.values.iter().zip(&exact) {
            assert!((ours - theirs).abs() <= 1e-8 * theirs, "{ours} vs {theirs}");
        }
    }

    /// A start leaning towards the wanted eigenvectors (here the Ritz vectors of a loose run
    /// on a stiffer chain, as the wheel uses the last harmonic's) takes fewer steps to the
    /// same eigenpairs; a start along one eigenvector alone still finds the others (the
    /// random part), in order.
    #[test]
    fn a_start_direction_saves_steps_and_misses_no_eigenvalue() {
        let chain = Chain::new(300, 0.0, true);
        let exact = reference(&chain);
        let plain = Lanczos::new(0.0, LanczosOptions::default())
            .smallest(&chain, 6)
            .unwrap();
        // A neighbouring problem: the chain with 10 % stiffer springs.
        let mut stiffer = Chain::new(300, 0.0, true);
        stiffer.k *= 1.1;
        stiffer.shifted_inverse /= 1.1;
        let mut neighbour = Lanczos::new(0.0, LanczosOptions::default());
        neighbour.estimates(&stiffer, 6, 1e-3).unwrap();
        let start = neighbour.ritz_vector_sum(6).unwrap();
        let led = Lanczos::new(0.0, LanczosOptions::default())
            .with_start(start)
            .smallest(&chain, 6)
            .unwrap();
        assert!(led.steps < plain.steps, "{} vs {}", led.steps, plain.steps);
        // Along the fourth eigenvector alone: the three below are found as well.
        let single = Lanczos::new(0.0, LanczosOptions::default())
            .smallest(&chain, 4)
            .unwrap()
            .vectors[3]
            .clone();
        let along_one = Lanczos::new(0.0, LanczosOptions::default())
            .with_start(single)
            .smallest(&chain, 6)
            .unwrap();
        for pairs in [&plain, &led, &along_one] {
            for (ours, theirs) in pairs.values.iter().zip(&exact) {
                assert!((ours - theirs).abs() <= 1e-8 * theirs, "{ours} vs {theirs}");
            }
        }
    }

    #[test]
    fn small_problems_and_bad_requests() {
        let chain = Chain::new(5, -0.01, false);
        let exact = reference(&chain);
        let pairs = smallest_eigenpairs(&chain, -0.01, 5, &LanczosOptions::default()).unwrap();
        for (ours, theirs) in pairs.values.iter().zip(&exact) {
            assert!((ours - theirs).abs() < 1e-10);
        }
        assert!(matches!(
            smallest_eigenpairs(&chain, -0.01, 6, &LanczosOptions::default()),
            Err(LanczosError::TooMany { .. })
        ));
    }
}

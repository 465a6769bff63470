//! Block shift-invert Lanczos for the smallest eigenpairs of `K x = lambda M x`, the
//! eigen-solver of the perforated wheel's 3D modal analysis (thesis 3.3.1: every mode
//! below 6 kHz; the Block Lanczos extraction of ANSYS that the thesis used).
//!
//! The operator `(K - sigma M)^-1 M` is applied to a block of vectors at a time: a solve
//! with a 3D factor is bound by reading the factor from memory, and several right-hand
//! sides share one pass over it (`super::sparse`'s block substitution, about 4 times
//! less per vector at 8 vectors than one at a time). The basis is kept M-orthonormal by
//! full re-orthogonalisation (classical Gram-Schmidt twice, as matrix products), the
//! projected matrix `Q^T M Op Q` is formed from the same coefficients, and a Ritz pair
//! `(theta, Q s)` has the residual `|B s_last|` with B the coupling to the next block.
//!
//! For the real form of a Hermitian problem ([`BlockLanczos::for_real_form`]) the
//! vectors `(a, b)` stand for `a + i b` and `J (a, b) = (-b, a)` for `i (a + i b)`: the
//! coefficients are complex (`<q, w> = q^T M w + i (J q)^T M w`), the projected matrix
//! Hermitian, and each degenerate pair `(x, J x)` of the real form is one eigenpair.

use super::lanczos::{Eigenpairs, LanczosError, LanczosOptions, ShiftedPencil, SplitMix64};
use faer::linalg::matmul::matmul;
use faer::reborrow::ReborrowMut;
use faer::{Accum, MatMut, MatRef, Par};
use nalgebra::{Complex, DMatrix, SymmetricEigen};

type C64 = Complex<f64>;

/// A block of M-orthonormal vectors (column-major), their mass products and the coupling
/// B of the block they came from (`W = X B`).
type Block = (Vec<f64>, Vec<f64>, DMatrix<C64>);

/// A resumable block Lanczos run.
pub struct BlockLanczos {
    shift: f64,
    options: LanczosOptions,
    block: usize,
    real_form_half: Option<usize>,
    rng: SplitMix64,
    /// Basis vectors, column-major (`dim` rows, `columns` columns), and their mass
    /// products.
    basis: Vec<f64>,
    mass_basis: Vec<f64>,
    columns: usize,
    /// `<q_i, Op q_j>` for the basis so far (Hermitian up to rounding).
    projected: DMatrix<C64>,
    /// The next block, its mass products and its coupling B (`W = X_next B`).
    next: Option<Block>,
}

/// Ritz pairs of the current basis: theta descending, the vectors of the projected matrix
/// (columns in the same order) and the residual norms.
struct RitzPairs {
    theta: Vec<f64>,
    vectors: DMatrix<C64>,
    residual: Vec<f64>,
}

impl BlockLanczos {
    /// A run with blocks of `block` vectors.
    pub fn new(shift: f64, block: usize, options: LanczosOptions) -> Self {
        Self {
            shift,
            options,
            block: block.max(1),
            real_form_half: None,
            rng: SplitMix64(options.seed),
            basis: Vec::new(),
            mass_basis: Vec::new(),
            columns: 0,
            projected: DMatrix::zeros(0, 0),
            next: None,
        }
    }

    /// A run on the real form of a Hermitian pencil whose first `half` unknowns are the
    /// real parts and the next `half` the imaginary parts (K and M commute with J).
    pub fn for_real_form(mut self, half: usize) -> Self {
        self.real_form_half = Some(half);
        self
    }

    /// The dimension of the space the run works in (half the real form's).
    fn space(&self, dim: usize) -> usize {
        self.real_form_half.map_or(dim, |_| dim / 2)
    }

    /// Complex M-inner products of the basis with the `m` columns of `w` (`n` rows): the
    /// real parts `(M Q)^T W`, the imaginary parts `(J M Q)^T W`.
    fn coefficients(&self, w: &[f64], n: usize, m: usize) -> DMatrix<C64> {
        let k = self.columns;
        let mut out = DMatrix::<C64>::zeros(k, m);
        if k == 0 {
            return out;
        }
        let mq = MatRef::from_column_major_slice(&self.mass_basis[..n * k], n, k);
        let w = MatRef::from_column_major_slice(w, n, m);
        let mut real = faer::Mat::<f64>::zeros(k, m);
        matmul(
            real.rb_mut(),
            Accum::Replace,
            mq.transpose(),
            w,
            1.0,
            Par::Seq,
        );
        let mut imaginary = faer::Mat::<f64>::zeros(k, m);
        if let Some(h) = self.real_form_half {
            // (J M q)^T w = (M q)_a^T w_b - (M q)_b^T w_a.
            let (mqa, mqb) = (mq.subrows(0, h), mq.subrows(h, h));
            let (wa, wb) = (w.subrows(0, h), w.subrows(h, h));
            matmul(
                imaginary.rb_mut(),
                Accum::Replace,
                mqa.transpose(),
                wb,
                1.0,
                Par::Seq,
            );
            matmul(
                imaginary.rb_mut(),
                Accum::Add,
                mqb.transpose(),
                wa,
                -1.0,
                Par::Seq,
            );
        }
        for i in 0..k {
            for j in 0..m {
                out[(i, j)] = C64::new(real[(i, j)], imaginary[(i, j)]);
            }
        }
        out
    }

    /// `W -= Q C` for complex coefficients C (`q c = Re c q + Im c J q`).
    fn subtract(&self, w: &mut [f64], n: usize, m: usize, c: &DMatrix<C64>) {
        let k = self.columns;
        if k == 0 {
            return;
        }
        let q = MatRef::from_column_major_slice(&self.basis[..n * k], n, k);
        let real = faer::Mat::<f64>::from_fn(k, m, |i, j| c[(i, j)].re);
        let mut w = MatMut::from_column_major_slice_mut(w, n, m);
        matmul(w.rb_mut(), Accum::Add, q, real.as_ref(), -1.0, Par::Seq);
        if let Some(h) = self.real_form_half {
            // J q = (-q_b, q_a): w_a += q_b Im c, w_b -= q_a Im c.
            let imaginary = faer::Mat::<f64>::from_fn(k, m, |i, j| c[(i, j)].im);
            let (qa, qb) = (q.subrows(0, h), q.subrows(h, h));
            let (mut wa, mut wb) = w.split_at_row_mut(h);
            matmul(
                wa.rb_mut(),
                Accum::Add,
                qb,
                imaginary.as_ref(),
                1.0,
                Par::Seq,
            );
            matmul(
                wb.rb_mut(),
                Accum::Add,
                qa,
                imaginary.as_ref(),
                -1.0,
                Par::Seq,
            );
        }
    }

    /// Removes the basis from the columns of `w` (twice); returns the coefficients.
    fn orthogonalise(&self, w: &mut [f64], n: usize, m: usize) -> DMatrix<C64> {
        let mut total = self.coefficients(w, n, m);
        self.subtract(w, n, m, &total);
        let again = self.coefficients(w, n, m);
        self.subtract(w, n, m, &again);
        total += again;
        total
    }

    /// `<x, y>` complex M-inner product of two vectors given `M y`.
    fn inner(&self, x: &[f64], my: &[f64]) -> C64 {
        let re = super::dot(x, my);
        let im = match self.real_form_half {
            // (J x)^T M y = -x_b^T (M y)_a + x_a^T (M y)_b.
            Some(h) => super::dot(&x[..h], &my[h..]) - super::dot(&x[h..], &my[..h]),
            None => 0.0,
        };
        C64::new(re, im)
    }

    /// `y -= x c` (complex scalar: `Re c x + Im c J x`).
    fn subtract_vector(&self, y: &mut [f64], x: &[f64], c: C64) {
        super::axpy(-c.re, x, y);
        if let Some(h) = self.real_form_half {
            // J x = (-x_b, x_a).
            let (ya, yb) = y.split_at_mut(h);
            super::axpy(c.im, &x[h..], ya);
            super::axpy(-c.im, &x[..h], yb);
        }
    }

    /// M-orthonormalises the first `keep` of the `m` columns of `w` among themselves
    /// (modified Gram-Schmidt, twice, complex coefficients) and projects the others on
    /// them (at the end of the space, where they have nothing else left); returns the
    /// `keep` columns, their mass products and B (`keep` x `m`) with `W = X B`. A kept
    /// column that vanishes (an invariant subspace) is replaced by a fresh random direction
    /// orthogonal to everything, with a zero row in B.
    fn orthonormalise_block(
        &mut self,
        pencil: &impl ShiftedPencil,
        mut w: Vec<f64>,
        m: usize,
        keep: usize,
    ) -> Result<Block, LanczosError> {
        let n = pencil.dim();
        let mut mw = vec![0.0; n * m];
        for j in 0..m {
            pencil.mass(&w[j * n..(j + 1) * n], &mut mw[j * n..(j + 1) * n]);
        }
        let mut coupling = DMatrix::<C64>::zeros(keep, m);
        for j in 0..m {
            let size_before = super::dot(&w[j * n..(j + 1) * n], &mw[j * n..(j + 1) * n]);
            for _ in 0..2 {
                for l in 0..j.min(keep) {
                    let c = self.inner(&w[l * n..(l + 1) * n], &mw[j * n..(j + 1) * n]);
                    let (done, rest) = w.split_at_mut(j * n);
                    self.subtract_vector(&mut rest[..n], &done[l * n..(l + 1) * n], c);
                    let (done, rest) = mw.split_at_mut(j * n);
                    self.subtract_vector(&mut rest[..n], &done[l * n..(l + 1) * n], c);
                    coupling[(l, j)] += c;
                }
            }
            if j >= keep {
                continue;
            }
            let size = super::dot(&w[j * n..(j + 1) * n], &mw[j * n..(j + 1) * n]);
            if size < 0.0 && size.abs() > 1e-12 * size_before.abs() {
                return Err(LanczosError::IndefiniteMass);
            }
            if size <= 1e-24 * size_before.abs() || size <= 0.0 {
                // Deflation: a fresh direction orthogonal to the basis and the block so far.
                let mut fresh: Vec<f64> = (0..n).map(|_| self.rng.next_unit()).collect();
                self.orthogonalise(&mut fresh, n, 1);
                let mut mf = vec![0.0; n];
                pencil.mass(&fresh, &mut mf);
                for _ in 0..2 {
                    for l in 0..j {
                        let c = self.inner(&w[l * n..(l + 1) * n], &mf);
                        self.subtract_vector(&mut fresh, &w[l * n..(l + 1) * n], c);
                        self.subtract_vector(&mut mf, &mw[l * n..(l + 1) * n], c);
                    }
                }
                let norm = super::dot(&fresh, &mf).sqrt();
                w[j * n..(j + 1) * n].copy_from_slice(&fresh);
                mw[j * n..(j + 1) * n].copy_from_slice(&mf);
                scale(&mut w[j * n..(j + 1) * n], 1.0 / norm);
                scale(&mut mw[j * n..(j + 1) * n], 1.0 / norm);
                continue;
            }
            let norm = size.sqrt();
            coupling[(j, j)] = C64::new(norm, 0.0);
            scale(&mut w[j * n..(j + 1) * n], 1.0 / norm);
            scale(&mut mw[j * n..(j + 1) * n], 1.0 / norm);
        }
        w.truncate(n * keep);
        mw.truncate(n * keep);
        Ok((w, mw, coupling))
    }

    /// One block step.
    fn step(&mut self, pencil: &impl ShiftedPencil) -> Result<(), LanczosError> {
        let n = pencil.dim();
        let b = self.block.min(self.space(n) - self.columns);
        let (x, mx, coupling) = match self.next.take() {
            Some(next) => next,
            None => {
                let mut start: Vec<f64> = (0..n * b).map(|_| self.rng.next_unit()).collect();
                self.orthogonalise(&mut start, n, b);
                let (x, mx, _) = self.orthonormalise_block(pencil, start, b, b)?;
                (x, mx, DMatrix::zeros(b, 0))
            }
        };
        let b = x.len() / n;
        // W = Op X = (K - sigma M)^-1 M X.
        let mut w = mx.clone();
        pencil.solve(&mut w);
        let previous = self.columns;
        self.basis.extend_from_slice(&x);
        self.mass_basis.extend_from_slice(&mx);
        self.columns += b;
        let k = self.columns;
        let mut projected = DMatrix::<C64>::zeros(k, k);
        projected
            .view_mut((0, 0), (previous, previous))
            .copy_from(&self.projected);
        // The coupling of this block to the last one: T[new, last] = B.
        if coupling.ncols() > 0 {
            let last = coupling.ncols();
            projected
                .view_mut((previous, previous - last), (b, last))
                .copy_from(&coupling);
        }
        let h = self.orthogonalise(&mut w, n, b);
        projected.view_mut((0, previous), (k, b)).copy_from(&h);
        self.projected = projected;
        if self.columns < self.space(n) {
            let m = self.block.min(self.space(n) - self.columns).min(b);
            // Near the end of the space only m new directions are left.
            let (x, mx, coupling) = self.orthonormalise_block(pencil, w, b, m)?;
            self.next = Some((x, mx, coupling));
        }
        Ok(())
    }

    /// Ritz pairs of the basis so far.
    fn ritz_pairs(&self) -> RitzPairs {
        let k = self.columns;
        let t = (&self.projected + self.projected.adjoint()) * C64::new(0.5, 0.0);
        let eigen = SymmetricEigen::new(t);
        let mut order: Vec<usize> = (0..k).collect();
        order.sort_by(|&i, &j| eigen.eigenvalues[j].total_cmp(&eigen.eigenvalues[i]));
        let theta: Vec<f64> = order.iter().map(|&i| eigen.eigenvalues[i]).collect();
        let vectors = DMatrix::from_fn(k, k, |r, c| eigen.eigenvectors[(r, order[c])]);
        let residual = match &self.next {
            Some((_, _, coupling)) => {
                let last = coupling.ncols();
                (0..k)
                    .map(|i| {
                        let s = vectors.view((k - last, i), (last, 1));
                        (coupling * s).norm()
                    })
                    .collect()
            }
            None => vec![0.0; k],
        };
        RitzPairs {
            theta,
            vectors,
            residual,
        }
    }

    /// Steps until `done` holds for the Ritz pairs (checked once the basis has `count`
    /// vectors) or the basis spans the whole space; `converged` counts the pairs that are
    /// converged, for the error of a run that reached its step limit.
    fn advance(
        &mut self,
        pencil: &impl ShiftedPencil,
        count: usize,
        done: impl Fn(&RitzPairs) -> bool,
        converged: impl Fn(&RitzPairs) -> usize,
    ) -> Result<RitzPairs, LanczosError> {
        let space = self.space(pencil.dim());
        if count > space {
            return Err(LanczosError::TooMany {
                wanted: count,
                dim: space,
            });
        }
        let max_columns = space.min(20 * count + 200 + self.block);
        loop {
            if self.columns >= count {
                let pairs = self.ritz_pairs();
                if done(&pairs) || self.columns == space {
                    return Ok(pairs);
                }
                if self.columns >= max_columns {
                    return Err(LanczosError::NotConverged {
                        steps: self.columns,
                        converged: converged(&pairs),
                        wanted: count,
                    });
                }
            }
            self.step(pencil)?;
        }
    }

    /// The Ritz vectors of the first `count` pairs.
    fn ritz_vectors(&self, pairs: &RitzPairs, count: usize, n: usize) -> Vec<Vec<f64>> {
        let k = self.columns;
        let q = MatRef::from_column_major_slice(&self.basis[..n * k], n, k);
        let real = faer::Mat::<f64>::from_fn(k, count, |i, j| pairs.vectors[(i, j)].re);
        let mut x = faer::Mat::<f64>::zeros(n, count);
        matmul(x.rb_mut(), Accum::Replace, q, real.as_ref(), 1.0, Par::Seq);
        if let Some(h) = self.real_form_half {
            let imaginary = faer::Mat::<f64>::from_fn(k, count, |i, j| pairs.vectors[(i, j)].im);
            let (qa, qb) = (q.subrows(0, h), q.subrows(h, h));
            let (mut xa, mut xb) = x.as_mut().split_at_row_mut(h);
            matmul(
                xa.rb_mut(),
                Accum::Add,
                qb,
                imaginary.as_ref(),
                -1.0,
                Par::Seq,
            );
            matmul(
                xb.rb_mut(),
                Accum::Add,
                qa,
                imaginary.as_ref(),
                1.0,
                Par::Seq,
            );
        }
        (0..count)
            .map(|j| (0..n).map(|i| x[(i, j)]).collect())
            .collect()
    }

    /// Every eigenpair with an eigenvalue up to `limit`, converged to the options'
    /// tolerance: the run stops when the pairs below one whose lower bound (from a
    /// residual within `tolerance_above` of it) exceeds the limit are all converged.
    /// Starts checking at `count` vectors (a guess of how many there are).
    pub fn up_to(
        &mut self,
        pencil: &impl ShiftedPencil,
        limit: f64,
        tolerance_above: f64,
        count: usize,
    ) -> Result<Eigenpairs, LanczosError> {
        let (shift, tolerance) = (self.shift, self.options.tolerance);
        // The number of pairs below the first one known to lie above the limit, if every
        // one of them is converged.
        let below = move |pairs: &RitzPairs| -> Option<usize> {
            for i in 0..pairs.theta.len() {
                let (theta, residual) = (pairs.theta[i], pairs.residual[i]);
                if theta <= 0.0 {
                    return None;
                }
                if residual <= tolerance_above * theta && shift + 1.0 / (theta + residual) > limit {
                    return Some(i);
                }
                if residual > tolerance * theta {
                    return None;
                }
            }
            None
        };
        let leading = |pairs: &RitzPairs| {
            (0..pairs.theta.len())
                .take_while(|&i| pairs.residual[i] <= tolerance * pairs.theta[i].abs())
                .count()
        };
        let space = self.space(pencil.dim());
        let pairs = self.advance(
            pencil,
            count.clamp(1, space),
            |p| below(p).is_some(),
            leading,
        )?;
        let found = below(&pairs).unwrap_or(pairs.theta.len());
        let values: Vec<f64> = (0..found).map(|i| shift + 1.0 / pairs.theta[i]).collect();
        let kept = values.iter().take_while(|&&l| l <= limit).count();
        Ok(Eigenpairs {
            values: values[..kept].to_vec(),
            vectors: self.ritz_vectors(&pairs, kept, pencil.dim()),
            steps: self.columns,
        })
    }
}

fn scale(x: &mut [f64], a: f64) {
    for xi in x {
        *xi *= a;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::TAU;

    /// Dense test pencil: K, the inverse of K - sigma M, and a diagonal M.
    struct Dense {
        k: DMatrix<f64>,
        shifted_inverse: DMatrix<f64>,
        m: Vec<f64>,
    }

    impl Dense {
        fn new(k: DMatrix<f64>, m: Vec<f64>, shift: f64) -> Self {
            let mut shifted = k.clone();
            for i in 0..m.len() {
                shifted[(i, i)] -= shift * m[i];
            }
            Self {
                shifted_inverse: shifted.try_inverse().unwrap(),
                k,
                m,
            }
        }

        /// A spring chain held at one end with masses 1, 1.5, 2, 1, ...
        fn chain(n: usize, shift: f64) -> Self {
            let k = DMatrix::from_fn(n, n, |i, j| match (i as isize - j as isize).abs() {
                0 if i + 1 == n => 1.0,
                0 => 2.0,
                1 => -1.0,
                _ => 0.0,
            });
            Self::new(
                k,
                (0..n).map(|i| 1.0 + 0.5 * (i % 3) as f64).collect(),
                shift,
            )
        }

        /// Dense generalized eigenvalues, ascending.
        fn exact(&self) -> Vec<f64> {
            let n = self.m.len();
            let c = DMatrix::from_fn(n, n, |i, j| self.k[(i, j)] / (self.m[i] * self.m[j]).sqrt());
            let mut values: Vec<f64> = SymmetricEigen::new(c).eigenvalues.iter().copied().collect();
            values.sort_by(f64::total_cmp);
            values
        }
    }

    impl ShiftedPencil for Dense {
        fn dim(&self) -> usize {
            self.m.len()
        }
        fn solve(&self, x: &mut [f64]) {
            let n = self.m.len();
            for column in x.chunks_exact_mut(n) {
                let v = nalgebra::DVector::from_column_slice(column);
                column.copy_from_slice((&self.shifted_inverse * v).as_slice());
            }
        }
        fn mass(&self, x: &[f64], y: &mut [f64]) {
            for i in 0..x.len() {
                y[i] = self.m[i] * x[i];
            }
        }
    }

    #[test]
    fn matches_dense_eigenpairs_with_m_orthonormal_vectors() {
        let shift = -0.01;
        let chain = Dense::chain(300, shift);
        let exact = chain.exact();
        // Every eigenvalue up to halfway between the 12th and the 13th.
        let limit = 0.5 * (exact[11] + exact[12]);
        for block in [1, 3, 8] {
            let pairs = BlockLanczos::new(shift, block, LanczosOptions::default())
                .up_to(&chain, limit, 1e-3, 4)
                .unwrap();
            assert_eq!(pairs.values.len(), 12, "block {block}");
            let n = chain.m.len();
            for (a, x) in pairs.vectors.iter().enumerate() {
                let value = pairs.values[a];
                assert!(
                    (value - exact[a]).abs() <= 1e-8 * exact[a],
                    "block {block}, {a}"
                );
                let kx = &chain.k * nalgebra::DVector::from_column_slice(x);
                let residual: f64 = (0..n)
                    .map(|i| (kx[i] - value * chain.m[i] * x[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    residual < 1e-7,
                    "block {block}, mode {a}: residual {residual}"
                );
                for (b, y) in pairs.vectors.iter().enumerate() {
                    let product: f64 = (0..n).map(|i| x[i] * chain.m[i] * y[i]).sum();
                    let expected = if a == b { 1.0 } else { 0.0 };
                    assert!((product - expected).abs() < 1e-9, "({a}, {b}): {product}");
                }
            }
        }
    }

    #[test]
    fn a_real_form_run_finds_each_hermitian_eigenvalue_once() {
        // The ring of unit masses with the phase e^(i phi) on its closing spring (see the
        // single-vector test): eigenvalues 2 - 2 cos((phi + 2 pi j) / n).
        let (n, phi, shift) = (60, 0.7_f64, -0.01);
        let mut k = DMatrix::<f64>::zeros(2 * n, 2 * n);
        let mut add = |i: usize, j: usize, re: f64, im: f64| {
            k[(i, j)] += re;
            k[(n + i, n + j)] += re;
            k[(i, n + j)] -= im;
            k[(n + i, j)] += im;
        };
        for i in 0..n {
            add(i, i, 2.0, 0.0);
            if i + 1 < n {
                add(i, i + 1, -1.0, 0.0);
                add(i + 1, i, -1.0, 0.0);
            }
        }
        add(n - 1, 0, -phi.cos(), -phi.sin());
        add(0, n - 1, -phi.cos(), phi.sin());
        let ring = Dense::new(k, vec![1.0; 2 * n], shift);
        let mut exact: Vec<f64> = (0..n)
            .map(|j| 2.0 - 2.0 * ((phi + TAU * j as f64) / n as f64).cos())
            .collect();
        exact.sort_by(f64::total_cmp);
        let pairs = BlockLanczos::new(shift, 4, LanczosOptions::default())
            .for_real_form(n)
            .up_to(&ring, 0.5 * (exact[9] + exact[10]), 1e-3, 4)
            .unwrap();
        assert_eq!(pairs.values.len(), 10);
        for (ours, theirs) in pairs.values.iter().zip(&exact) {
            assert!((ours - theirs).abs() <= 1e-8 * theirs, "{ours} vs {theirs}");
        }
        let turn = |x: &[f64]| -> Vec<f64> {
            let mut t: Vec<f64> = x[n..].iter().map(|v| -v).collect();
            t.extend_from_slice(&x[..n]);
            t
        };
        for (a, x) in pairs.vectors.iter().enumerate() {
            let kx = &ring.k * nalgebra::DVector::from_column_slice(x);
            let residual: f64 = (0..2 * n)
                .map(|i| (kx[i] - pairs.values[a] * x[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(residual < 1e-7, "mode {a}: residual {residual}");
            for (b, y) in pairs.vectors.iter().enumerate() {
                let expected = if a == b { 1.0 } else { 0.0 };
                assert!(
                    (super::super::dot(x, y) - expected).abs() < 1e-9,
                    "({a}, {b})"
                );
                assert!(super::super::dot(&turn(x), y).abs() < 1e-9, "J ({a}, {b})");
            }
        }
    }

    #[test]
    fn a_limit_past_the_spectrum_gives_the_whole_space() {
        // Seven unknowns in blocks of four: the last block is cut to the space, and every
        // eigenpair comes back.
        let small = Dense::chain(7, -0.01);
        let exact = small.exact();
        let all = BlockLanczos::new(-0.01, 4, LanczosOptions::default())
            .up_to(&small, 1e3, 1e-3, 100)
            .unwrap();
        assert_eq!(all.values.len(), 7);
        for (ours, theirs) in all.values.iter().zip(&exact) {
            assert!((ours - theirs).abs() < 1e-10, "{ours} vs {theirs}");
        }
        // A limit below the spectrum: nothing.
        let none = BlockLanczos::new(-0.01, 4, LanczosOptions::default())
            .up_to(&small, 0.5 * exact[0], 1e-3, 4)
            .unwrap();
        assert!(none.values.is_empty());
    }
}

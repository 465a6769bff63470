//! Sparse symmetric matrices assembled from finite elements: the pattern (lower triangle,
//! compressed columns) and the element-to-storage scatter map are built once per mesh and
//! reused for every harmonic, shift and load case; values are refilled in place. The
//! Cholesky factorization is faer's supernodal one, with its symbolic analysis (ordering,
//! elimination tree) also done once per pattern.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut, Par, Side};
use std::cell::RefCell;
use std::sync::Arc;
use thiserror::Error;

/// A symmetric sparsity pattern over the free degrees of freedom of a mesh, with the map
/// from each element's local (row, column) pairs to storage positions.
#[derive(Clone, Debug)]
pub struct SymmetricPattern {
    dim: usize,
    symbolic: SymbolicSparseColMat<usize>,
    /// For element e, entry `e * local * local + i * local + j`: storage position of
    /// local pair (i, j) when it maps to the lower triangle of free dofs, else `NONE`.
    scatter: Vec<u32>,
    local: usize,
    /// Position of the diagonal entry of each column.
    diagonal: Vec<usize>,
}

const NONE: u32 = u32::MAX;

/// Why a sparse operation failed.
#[derive(Debug, Error, PartialEq)]
pub enum SparseError {
    #[error(
        "the matrix is not positive definite (the shifted stiffness has a zero or negative pivot)"
    )]
    NotPositiveDefinite,
    #[error("sparse factorization failed: {0}")]
    Factorization(String),
    #[error("the problem has {0} entries, more than this solver's 32-bit scatter map holds")]
    TooLarge(usize),
}

impl SymmetricPattern {
    /// Pattern of element matrices with `local` dofs each: `element_dofs(e)` gives the
    /// global dof of every local dof, and `free[d]` the free index of global dof `d`
    /// (`None` for a constrained dof).
    pub fn new(
        elements: usize,
        local: usize,
        element_dofs: impl Fn(usize) -> Vec<usize>,
        free: &[Option<usize>],
    ) -> Result<Self, SparseError> {
        let dim = free.iter().flatten().count();
        // Column lists of row indices (lower triangle: row >= column).
        let mut columns: Vec<Vec<usize>> = vec![Vec::new(); dim];
        let mut element_free = Vec::with_capacity(elements);
        for e in 0..elements {
            let dofs: Vec<Option<usize>> = element_dofs(e).into_iter().map(|d| free[d]).collect();
            for &a in dofs.iter().flatten() {
                for &b in dofs.iter().flatten() {
                    if a >= b {
                        columns[b].push(a);
                    }
                }
            }
            element_free.push(dofs);
        }
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for column in &mut columns {
            column.sort_unstable();
            column.dedup();
            row_idx.extend_from_slice(column);
            col_ptr.push(row_idx.len());
        }
        if row_idx.len() >= NONE as usize {
            return Err(SparseError::TooLarge(row_idx.len()));
        }
        let position = |row: usize, col: usize| -> usize {
            let start = col_ptr[col];
            let slice = &row_idx[start..col_ptr[col + 1]];
            start + slice.binary_search(&row).expect("entry is in the pattern")
        };
        let mut scatter = vec![NONE; elements * local * local];
        for (e, dofs) in element_free.iter().enumerate() {
            for (i, a) in dofs.iter().enumerate() {
                for (j, b) in dofs.iter().enumerate() {
                    if let (Some(a), Some(b)) = (*a, *b)
                        && a >= b
                    {
                        scatter[e * local * local + i * local + j] = position(a, b) as u32;
                    }
                }
            }
        }
        let diagonal = (0..dim).map(|c| position(c, c)).collect();
        let symbolic = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, row_idx);
        Ok(Self {
            dim,
            symbolic,
            scatter,
            local,
            diagonal,
        })
    }

    /// Number of free dofs.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of stored (lower-triangle) entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// A zero matrix with this pattern.
    pub fn zeros(&self) -> Vec<f64> {
        vec![0.0; self.nnz()]
    }

    /// Adds element `e`'s matrix (row-major, `local x local`) into `values`.
    pub fn add_element(&self, values: &mut [f64], e: usize, matrix: &[f64]) {
        let n = self.local;
        let map = &self.scatter[e * n * n..(e + 1) * n * n];
        for (k, &position) in map.iter().enumerate() {
            if position != NONE {
                values[position as usize] += matrix[k];
            }
        }
    }

    /// Diagonal entries of a matrix with this pattern.
    pub fn diagonal(&self, values: &[f64]) -> Vec<f64> {
        self.diagonal.iter().map(|&p| values[p]).collect()
    }

    /// `y = A x` for the symmetric matrix whose lower triangle is `values`.
    pub fn multiply(&self, values: &[f64], x: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        let col_ptr = self.symbolic.col_ptr();
        let row_idx = self.symbolic.row_idx();
        for col in 0..self.dim {
            let xc = x[col];
            let mut sum = 0.0;
            for p in col_ptr[col]..col_ptr[col + 1] {
                let (row, v) = (row_idx[p], values[p]);
                y[row] += v * xc;
                if row != col {
                    sum += v * x[row];
                }
            }
            y[col] += sum;
        }
    }

    /// Symbolic Cholesky analysis (fill-reducing ordering and elimination tree).
    pub fn analyse(&self) -> Result<CholeskyAnalysis, SparseError> {
        let symbolic = factorize_symbolic_cholesky(
            self.symbolic.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold:
                    faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| SparseError::Factorization(format!("{e:?}")))?;
        Ok(CholeskyAnalysis {
            symbolic: Arc::new(symbolic),
        })
    }

    /// Numeric Cholesky factorization of the matrix `values` with a prior analysis.
    pub fn factorize(
        &self,
        analysis: &CholeskyAnalysis,
        values: &[f64],
    ) -> Result<Cholesky, SparseError> {
        let symbolic = &analysis.symbolic;
        let matrix = SparseColMatRef::new(self.symbolic.as_ref(), values);
        let mut factor = vec![0.0; symbolic.len_val()];
        let mut scratch = MemBuffer::try_new(
            symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
                .or(symbolic.solve_in_place_scratch::<f64>(SOLVE_COLUMNS, Par::Seq)),
        )
        .map_err(|_| SparseError::Factorization("out of memory".into()))?;
        match symbolic.factorize_numeric_llt::<f64>(
            &mut factor,
            matrix,
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut scratch),
            Default::default(),
        ) {
            Ok(_) => Ok(Cholesky {
                symbolic: Arc::clone(symbolic),
                factor,
                scratch: RefCell::new(scratch),
                dim: self.dim,
            }),
            // The only failure of a numeric Cholesky: a pivot that is not positive.
            Err(_) => Err(SparseError::NotPositiveDefinite),
        }
    }
}

/// Right-hand sides solved together at most (the scratch space is sized for them).
const SOLVE_COLUMNS: usize = 8;

/// The symbolic part of a sparse Cholesky factorization, shared by every matrix with the
/// same pattern.
#[derive(Clone, Debug)]
pub struct CholeskyAnalysis {
    symbolic: Arc<SymbolicCholesky<usize>>,
}

impl CholeskyAnalysis {
    /// Stored entries of the factor L.
    pub fn factor_nonzeros(&self) -> usize {
        self.symbolic.len_val()
    }
}

/// A sparse Cholesky factorization `A = L L^T`.
pub struct Cholesky {
    symbolic: Arc<SymbolicCholesky<usize>>,
    factor: Vec<f64>,
    scratch: RefCell<MemBuffer>,
    dim: usize,
}

impl Cholesky {
    /// Solves `A X = B` in place for the columns of `rhs` (column-major, `dim` rows).
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        let columns = rhs.len() / self.dim;
        let llt = LltRef::new(&self.symbolic, &self.factor);
        let mut scratch = self.scratch.borrow_mut();
        for chunk in rhs.chunks_mut(SOLVE_COLUMNS * self.dim) {
            let width = chunk.len() / self.dim;
            let view = MatMut::from_column_major_slice_mut(chunk, self.dim, width);
            llt.solve_in_place_with_conj(Conj::No, view, Par::Seq, MemStack::new(&mut scratch));
        }
        debug_assert_eq!(columns * self.dim, rhs.len());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D chain of 2-node "elements" with one constrained end: the matrix is the
    /// tridiagonal [-1 2 -1] (with a 1 at the free end).
    fn chain(n: usize) -> (SymmetricPattern, Vec<f64>) {
        let free: Vec<Option<usize>> = (0..=n).map(|d| d.checked_sub(1)).collect();
        let pattern = SymmetricPattern::new(n, 2, |e| vec![e, e + 1], &free).unwrap();
        let mut values = pattern.zeros();
        for e in 0..n {
            pattern.add_element(&mut values, e, &[1.0, -1.0, -1.0, 1.0]);
        }
        (pattern, values)
    }

    #[test]
    fn assembly_multiply_and_solve_agree() {
        let n = 50;
        let (pattern, values) = chain(n);
        assert_eq!(pattern.dim(), n);
        assert_eq!(pattern.nnz(), 2 * n - 1);
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; n];
        pattern.multiply(&values, &x, &mut b);
        // Row i of the chain: 2 x_i - x_{i-1} - x_{i+1}, last row x_n - x_{n-1}.
        for i in 0..n {
            let left = if i > 0 { x[i - 1] } else { 0.0 };
            let expected = if i + 1 < n {
                2.0 * x[i] - left - x[i + 1]
            } else {
                x[i] - left
            };
            assert!((b[i] - expected).abs() < 1e-12);
        }
        let analysis = pattern.analyse().unwrap();
        let factor = pattern.factorize(&analysis, &values).unwrap();
        factor.solve_in_place(&mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-9, "{i}: {} vs {}", b[i], x[i]);
        }
    }

    #[test]
    fn an_indefinite_matrix_is_reported() {
        let (pattern, mut values) = chain(10);
        for value in &mut values {
            *value = -*value;
        }
        let analysis = pattern.analyse().unwrap();
        assert!(matches!(
            pattern.factorize(&analysis, &values),
            Err(SparseError::NotPositiveDefinite)
        ));
    }
}

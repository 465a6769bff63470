//! Sparse symmetric matrices assembled from finite elements: the pattern (lower triangle,
//! compressed columns) and the element-to-storage scatter map are built once per mesh and
//! reused for every harmonic, shift and load case; values are refilled in place. The
//! Cholesky factorization is faer's supernodal one, with its symbolic analysis (ordering,
//! elimination tree) also done once per pattern. A single right-hand side is solved by a
//! streaming pass over the supernodes of the factor (the eigen-solver's case: memory
//! bound, with small supernodes), several at once by faer's blocked solve.

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::sparse::linalg::amd;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Par, Side, c64};
use std::cell::RefCell;
use std::sync::Arc;
use thiserror::Error;

/// A symmetric sparsity pattern over the free degrees of freedom of a mesh, with the map
/// from each element's local (row, column) pairs to storage positions.
#[derive(Clone, Debug)]
pub struct SymmetricPattern {
    dim: usize,
    symbolic: SymbolicSparseColMat<usize>,
    /// For element e with `n` local dofs, entry `scatter_start[e] + i * n + j`: storage
    /// position of local pair (i, j) when it maps to the lower triangle of free dofs, else
    /// `NONE`.
    scatter: Vec<u32>,
    /// Where each element's block of the scatter map starts (`elements + 1` entries).
    scatter_start: Vec<usize>,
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

/// Renumbers the free dofs in a fill-reducing order: approximate minimum degree on the
/// graph of nodes that share an element (a third of the size of the dof graph for three
/// components), each node's free dofs kept together. Dof `components * node + d` is
/// free index `free[..]`; the free indices are permuted in place.
pub fn order_free_dofs<E: AsRef<[usize]>>(
    nodes: usize,
    components: usize,
    elements: &[E],
    free: &mut [Option<usize>],
) -> Result<(), SparseError> {
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    for element in elements {
        let element = element.as_ref();
        for &a in element {
            for &b in element {
                if a != b {
                    neighbours[a].push(b);
                }
            }
        }
    }
    let mut col_ptr = Vec::with_capacity(nodes + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for list in &mut neighbours {
        list.sort_unstable();
        list.dedup();
        row_idx.extend_from_slice(list);
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    let graph = SymbolicSparseColMat::new_checked(nodes, nodes, col_ptr, None, row_idx);
    let mut order = vec![0usize; nodes];
    let mut position = vec![0usize; nodes];
    let mut scratch = MemBuffer::try_new(amd::order_scratch::<usize>(nodes, nnz))
        .map_err(|_| SparseError::Factorization("out of memory".into()))?;
    amd::order(
        &mut order,
        &mut position,
        graph.as_ref(),
        amd::Control::default(),
        MemStack::new(&mut scratch),
    )
    .map_err(|e| SparseError::Factorization(format!("{e:?}")))?;
    let mut next = 0;
    for &node in &order {
        for slot in &mut free[components * node..components * (node + 1)] {
            if slot.is_some() {
                *slot = Some(next);
                next += 1;
            }
        }
    }
    Ok(())
}

impl SymmetricPattern {
    /// Pattern of element matrices: `element_dofs(e)` gives the global dof of every local
    /// dof of element `e` (elements may differ in size), and `free[d]` the free index of
    /// global dof `d` (`None` for a constrained dof).
    pub fn new(
        elements: usize,
        element_dofs: impl Fn(usize) -> Vec<usize>,
        free: &[Option<usize>],
    ) -> Result<Self, SparseError> {
        let dim = free.iter().flatten().count();
        // Free index of each element's local dofs, element after element.
        let mut element_free: Vec<Option<usize>> = Vec::new();
        let mut local_start = Vec::with_capacity(elements + 1);
        let mut scatter_start = Vec::with_capacity(elements + 1);
        local_start.push(0);
        scatter_start.push(0);
        for e in 0..elements {
            let dofs = element_dofs(e);
            scatter_start.push(scatter_start[e] + dofs.len() * dofs.len());
            element_free.extend(dofs.into_iter().map(|d| free[d]));
            local_start.push(element_free.len());
        }
        let element_free = |e: usize| &element_free[local_start[e]..local_start[e + 1]];
        // The elements of every free dof (compressed), then each column's rows (the free
        // dofs at or below it in those elements), gathered in one reused buffer.
        let mut start = vec![0usize; dim + 1];
        for e in 0..elements {
            for &a in element_free(e).iter().flatten() {
                start[a + 1] += 1;
            }
        }
        for a in 0..dim {
            start[a + 1] += start[a];
        }
        let mut filled = start.clone();
        let mut incident = vec![0usize; start[dim]];
        for e in 0..elements {
            for &a in element_free(e).iter().flatten() {
                incident[filled[a]] = e;
                filled[a] += 1;
            }
        }
        let mut col_ptr = Vec::with_capacity(dim + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        let mut rows = Vec::new();
        let mut scatter = vec![NONE; scatter_start[elements]];
        // Storage position of each row in the current column (valid for its rows only),
        // and the last column that listed each row (duplicates skipped before the sort).
        let mut position_in_column = vec![0u32; dim];
        let mut listed_in = vec![usize::MAX; dim];
        for column in 0..dim {
            let elements_here = &incident[start[column]..start[column + 1]];
            // The next dof of the same node lies in the same elements: its rows are the
            // previous column's without that column itself.
            let same_elements = column > 0
                && rows.first() == Some(&(column - 1))
                && incident[start[column - 1]..start[column]] == *elements_here;
            if same_elements {
                rows.remove(0);
            } else {
                rows.clear();
                for &e in elements_here {
                    for &a in element_free(e).iter().flatten() {
                        if a >= column && listed_in[a] != column {
                            listed_in[a] = column;
                            rows.push(a);
                        }
                    }
                }
                rows.sort_unstable();
            }
            let first = row_idx.len();
            if first + rows.len() >= NONE as usize {
                return Err(SparseError::TooLarge(first + rows.len()));
            }
            for (k, &row) in rows.iter().enumerate() {
                position_in_column[row] = (first + k) as u32;
            }
            row_idx.extend_from_slice(&rows);
            col_ptr.push(row_idx.len());
            // Every local pair (i, j) of these elements whose column dof j is this column
            // and whose row dof i lies at or below it.
            for &e in elements_here {
                let dofs = element_free(e);
                let local = dofs.len();
                for (j, b) in dofs.iter().enumerate() {
                    if *b != Some(column) {
                        continue;
                    }
                    for (i, a) in dofs.iter().enumerate() {
                        if let Some(a) = *a
                            && a >= column
                        {
                            scatter[scatter_start[e] + i * local + j] = position_in_column[a];
                        }
                    }
                }
            }
        }
        let position = |row: usize, col: usize| -> usize {
            let start = col_ptr[col];
            let slice = &row_idx[start..col_ptr[col + 1]];
            start + slice.binary_search(&row).expect("entry is in the pattern")
        };
        let diagonal = (0..dim).map(|c| position(c, c)).collect();
        let symbolic = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, row_idx);
        Ok(Self {
            dim,
            symbolic,
            scatter,
            scatter_start,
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

    /// Adds element `e`'s matrices (row-major, square in its local dofs) into matrices with
    /// this pattern, `matrices[k]` into `values[k]`, in one pass over its scatter map.
    pub fn add_element<T: Copy + std::ops::AddAssign, const K: usize>(
        &self,
        mut values: [&mut [T]; K],
        e: usize,
        matrices: [&[T]; K],
    ) {
        let map = &self.scatter[self.scatter_start[e]..self.scatter_start[e + 1]];
        for (k, &position) in map.iter().enumerate() {
            if position != NONE {
                for (target, matrix) in values.iter_mut().zip(&matrices) {
                    target[position as usize] += matrix[k];
                }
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

    /// `y = A x` for the Hermitian matrix whose lower triangle is `values`.
    pub fn multiply_hermitian(&self, values: &[c64], x: &[c64], y: &mut [c64]) {
        y.fill(c64::new(0.0, 0.0));
        let col_ptr = self.symbolic.col_ptr();
        let row_idx = self.symbolic.row_idx();
        for col in 0..self.dim {
            let xc = x[col];
            let mut sum = c64::new(0.0, 0.0);
            for p in col_ptr[col]..col_ptr[col + 1] {
                let (row, v) = (row_idx[p], values[p]);
                y[row] += v * xc;
                if row != col {
                    sum += v.conj() * x[row];
                }
            }
            y[col] += sum;
        }
    }

    /// Numeric Cholesky factorization `A = L L^H` of the Hermitian matrix whose lower
    /// triangle is `values`, with a prior analysis of this pattern.
    pub fn factorize_hermitian(
        &self,
        analysis: &CholeskyAnalysis,
        values: &[c64],
    ) -> Result<HermitianCholesky, SparseError> {
        let symbolic = &analysis.symbolic;
        let matrix = SparseColMatRef::new(self.symbolic.as_ref(), values);
        let mut factor = vec![c64::new(0.0, 0.0); symbolic.len_val()];
        let scratch = symbolic.factorize_numeric_llt_scratch::<c64>(Par::Seq, Default::default());
        let mut buffer = MemBuffer::try_new(scratch)
            .map_err(|_| SparseError::Factorization("out of memory".into()))?;
        symbolic
            .factorize_numeric_llt::<c64>(
                &mut factor,
                matrix,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut buffer),
                Default::default(),
            )
            .map_err(|_| SparseError::NotPositiveDefinite)?;
        Ok(HermitianCholesky {
            layout: Arc::clone(&analysis.layout),
            work: RefCell::new(Vec::new()),
            factor,
            dim: self.dim,
        })
    }

    /// Symbolic Cholesky analysis (fill-reducing ordering and elimination tree).
    pub fn analyse(&self) -> Result<CholeskyAnalysis, SparseError> {
        self.analyse_with(SymmetricOrdering::Amd)
    }

    /// Symbolic Cholesky analysis keeping the numbering of the unknowns, for a pattern
    /// built on dofs already in a fill-reducing order ([`order_free_dofs`]): the numeric
    /// factorizations then need no permuted copy of the matrix, nor the solves of the
    /// vectors.
    pub fn analyse_in_given_order(&self) -> Result<CholeskyAnalysis, SparseError> {
        self.analyse_with(SymmetricOrdering::Identity)
    }

    fn analyse_with(
        &self,
        ordering: SymmetricOrdering<'_, usize>,
    ) -> Result<CholeskyAnalysis, SparseError> {
        // Without a reordering, faer's symbolic analysis reads the pattern as the upper
        // triangle whatever side is named: it is given the transpose of ours (the
        // numeric factorizations then take the lower triangle as it is).
        let upper;
        let (pattern, side) = match ordering {
            SymmetricOrdering::Identity => {
                upper = self.transposed();
                (upper.as_ref(), Side::Upper)
            }
            _ => (self.symbolic.as_ref(), Side::Lower),
        };
        let symbolic = factorize_symbolic_cholesky(
            pattern,
            side,
            ordering,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold:
                    faer::sparse::linalg::SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            },
        )
        .map_err(|e| SparseError::Factorization(format!("{e:?}")))?;
        let layout = Arc::new(SupernodalLayout::of(&symbolic)?);
        let scratch = symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default());
        Ok(CholeskyAnalysis {
            symbolic: Arc::new(symbolic),
            layout,
            scratch,
        })
    }

    /// The pattern of the upper triangle (the transpose of the stored lower one).
    fn transposed(&self) -> SymbolicSparseColMat<usize> {
        let col_ptr = self.symbolic.col_ptr();
        let row_idx = self.symbolic.row_idx();
        let mut upper_ptr = vec![0usize; self.dim + 1];
        for &row in row_idx {
            upper_ptr[row + 1] += 1;
        }
        for row in 0..self.dim {
            upper_ptr[row + 1] += upper_ptr[row];
        }
        let mut filled = upper_ptr.clone();
        let mut upper_idx = vec![0usize; row_idx.len()];
        // Columns in ascending order: each row's list comes out sorted.
        for col in 0..self.dim {
            for &row in &row_idx[col_ptr[col]..col_ptr[col + 1]] {
                upper_idx[filled[row]] = col;
                filled[row] += 1;
            }
        }
        SymbolicSparseColMat::new_checked(self.dim, self.dim, upper_ptr, None, upper_idx)
    }

    /// Numeric Cholesky factorization of the matrix `values` with a prior analysis.
    pub fn factorize(
        &self,
        analysis: &CholeskyAnalysis,
        values: &[f64],
    ) -> Result<Cholesky, SparseError> {
        let symbolic = &analysis.symbolic;
        let matrix = SparseColMatRef::new(self.symbolic.as_ref(), values);
        let mut factor = recycled_storage(symbolic.len_val());
        let outcome = FACTORIZATION_SCRATCH.with_borrow_mut(|kept| {
            let fits = kept
                .as_ref()
                .is_some_and(|(req, _)| req.or(analysis.scratch) == *req);
            if !fits {
                let req = kept
                    .as_ref()
                    .map_or(analysis.scratch, |(req, _)| req.or(analysis.scratch));
                let buffer = MemBuffer::try_new(req)
                    .map_err(|_| SparseError::Factorization("out of memory".into()))?;
                *kept = Some((req, buffer));
            }
            let (_, buffer) = kept.as_mut().expect("a workspace was made");
            Ok(symbolic.factorize_numeric_llt::<f64>(
                &mut factor,
                matrix,
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(buffer),
                Default::default(),
            ))
        })?;
        match outcome {
            Ok(_) => Ok(Cholesky {
                inverse_diagonal: analysis.layout.inverse_diagonal(&factor),
                layout: Arc::clone(&analysis.layout),
                work: RefCell::new(Vec::new()),
                factor,
                dim: self.dim,
            }),
            // The only failure of a numeric Cholesky: a pivot that is not positive.
            Err(_) => Err(SparseError::NotPositiveDefinite),
        }
    }
}

/// A symmetric matrix `S (x) I_c` on node-ordered dofs (`c` components per node, dof
/// `c * node + d`) restricted to the free dofs: the consistent mass of elements that
/// interpolate every displacement component with the same shape functions. Only the
/// scalar node matrix `S` is stored (full rows), so a product reads a ninth of what the
/// dof-level matrix would (for three components) and needs no scattered writes.
#[derive(Clone, Debug)]
pub struct NodalMatrix {
    components: usize,
    row_ptr: Vec<usize>,
    columns: Vec<u32>,
    values: Vec<f64>,
    /// Free index of every dof (`NONE` for a constrained one).
    free: Vec<u32>,
    /// Dof-level copy of the vector being multiplied (constrained dofs zero).
    expanded: RefCell<Vec<f64>>,
}

impl NodalMatrix {
    /// Assembles `S` from the scalar element matrices: element `e` has the nodes
    /// `element_nodes(e)` and the row-major matrix `element_matrix(e)`.
    pub fn new(
        nodes: usize,
        components: usize,
        elements: usize,
        element_nodes: impl Fn(usize) -> Vec<usize>,
        element_matrix: impl Fn(usize) -> Vec<f64>,
        free: &[Option<usize>],
    ) -> Self {
        assert!(
            (1..=3).contains(&components),
            "a node carries 1 to 3 components"
        );
        // The entries bucketed by row (in element order), then each row sorted by column
        // and its duplicates summed.
        let element_lists: Vec<(Vec<usize>, Vec<f64>)> = (0..elements)
            .map(|e| (element_nodes(e), element_matrix(e)))
            .collect();
        let mut start = vec![0usize; nodes + 1];
        for (element, _) in &element_lists {
            for &a in element {
                start[a + 1] += element.len();
            }
        }
        for a in 0..nodes {
            start[a + 1] += start[a];
        }
        let mut filled = start.clone();
        let mut entries = vec![(0u32, 0.0); start[nodes]];
        for (element, matrix) in &element_lists {
            let local = element.len();
            for (i, &a) in element.iter().enumerate() {
                for (j, &b) in element.iter().enumerate() {
                    entries[filled[a]] = (b as u32, matrix[i * local + j]);
                    filled[a] += 1;
                }
            }
        }
        let mut row_ptr = vec![0; nodes + 1];
        let mut columns = Vec::with_capacity(entries.len());
        let mut values: Vec<f64> = Vec::with_capacity(entries.len());
        for a in 0..nodes {
            let row = &mut entries[start[a]..start[a + 1]];
            row.sort_by_key(|&(b, _)| b);
            let mut last = None;
            for &(b, v) in row.iter() {
                if last == Some(b) {
                    *values.last_mut().expect("an entry was pushed") += v;
                } else {
                    columns.push(b);
                    values.push(v);
                    last = Some(b);
                }
            }
            row_ptr[a + 1] = columns.len();
        }
        Self {
            components,
            row_ptr,
            columns,
            values,
            free: free.iter().map(|f| f.map_or(NONE, |i| i as u32)).collect(),
            expanded: RefCell::new(vec![0.0; free.len()]),
        }
    }

    /// `y = scale * A x` over the free dofs.
    pub fn multiply(&self, scale: f64, x: &[f64], y: &mut [f64]) {
        match self.components {
            1 => self.multiply_with::<1>(scale, x, y),
            2 => self.multiply_with::<2>(scale, x, y),
            _ => self.multiply_with::<3>(scale, x, y),
        }
    }

    /// The product for `C` (= `components`) components per node.
    fn multiply_with<const C: usize>(&self, scale: f64, x: &[f64], y: &mut [f64]) {
        let mut expanded = self.expanded.borrow_mut();
        for (slot, &free) in expanded.iter_mut().zip(&self.free) {
            *slot = if free == NONE { 0.0 } else { x[free as usize] };
        }
        for node in 0..self.row_ptr.len() - 1 {
            let mut sums = [0.0; C];
            let range = self.row_ptr[node]..self.row_ptr[node + 1];
            for (&v, &column) in self.values[range.clone()].iter().zip(&self.columns[range]) {
                let start = C * column as usize;
                for (sum, x) in sums.iter_mut().zip(&expanded[start..start + C]) {
                    *sum += v * x;
                }
            }
            for (sum, &free) in sums.iter().zip(&self.free[C * node..C * node + C]) {
                if free != NONE {
                    y[free as usize] = scale * sum;
                }
            }
        }
    }
}

/// The block substitution of a supernodal factor for a real (`L L^T`) or a complex
/// (`L L^H`) scalar type: one body, two types.
macro_rules! block_substitution {
    ($(#[$doc:meta])* $name:ident, $t:ty, $one:expr, $minus_one:expr) => {
            $(#[$doc])*
            fn $name(&self, factor: &[$t], y: &mut [$t], n: usize, below: &mut [$t]) {
            use faer::linalg::matmul::matmul;
            use faer::linalg::triangular_solve::{
                solve_lower_triangular_in_place, solve_upper_triangular_in_place,
            };
            use faer::reborrow::{Reborrow, ReborrowMut};
            use faer::{Accum, MatMut, MatRef};
            let m = y.len() / n;
            // Forward: L Z = Y.
            for node in &self.supernodes {
                let (rows, height, block) = self.block(node, factor);
                let c = node.columns;
                let diagonal = MatRef::from_column_major_slice_with_stride(block, c, c, height);
                let under =
                    MatRef::from_column_major_slice_with_stride(&block[c..], rows.len(), c, height);
                let mut top =
                    MatMut::from_column_major_slice_with_stride_mut(&mut y[node.start..], c, m, n);
                solve_lower_triangular_in_place(diagonal, top.rb_mut(), Par::Seq);
                let mut sums =
                    MatMut::from_column_major_slice_mut(&mut below[..rows.len() * m], rows.len(), m);
                matmul(
                    sums.rb_mut(),
                    Accum::Replace,
                    under,
                    top.rb(),
                    $one,
                    Par::Seq,
                );
                for j in 0..m {
                    let column = &mut y[j * n..(j + 1) * n];
                    for (i, &row) in rows.iter().enumerate() {
                        column[row] -= sums[(i, j)];
                    }
                }
            }
            // Backward: L^H X = Z (L^T for a real factor).
            for node in self.supernodes.iter().rev() {
                let (rows, height, block) = self.block(node, factor);
                let c = node.columns;
                let diagonal = MatRef::from_column_major_slice_with_stride(block, c, c, height);
                let under =
                    MatRef::from_column_major_slice_with_stride(&block[c..], rows.len(), c, height);
                let gathered = &mut below[..rows.len() * m];
                for j in 0..m {
                    let column = &y[j * n..(j + 1) * n];
                    for (i, &row) in rows.iter().enumerate() {
                        gathered[j * rows.len() + i] = column[row];
                    }
                }
                let gathered = MatRef::from_column_major_slice(gathered, rows.len(), m);
                let mut top =
                    MatMut::from_column_major_slice_with_stride_mut(&mut y[node.start..], c, m, n);
                matmul(
                    top.rb_mut(),
                    Accum::Add,
                    under.adjoint(),
                    gathered,
                    $minus_one,
                    Par::Seq,
                );
                solve_upper_triangular_in_place(diagonal.adjoint(), top, Par::Seq);
            }
        }
    };
}

/// Right-hand sides solved together at most (the workspace grows with them).
const SOLVE_COLUMNS: usize = 8;
/// A solve of at least this many columns with a factor of at least `BLOCK_SOLVE_ENTRIES`
/// uses the dense block kernels: such a factor streams from memory (32 MiB and more, past
/// the caches), and the kernels read it once for all columns (8 columns of the perforated
/// wheel's 13-41 M-entry factors: 4.3 times less per column than one at a time). The
/// smaller factors of the cross-section models stay cache-resident, where the
/// column-by-column substitution is as fast.
const BLOCK_SOLVE_COLUMNS: usize = 2;
const BLOCK_SOLVE_ENTRIES: usize = 4 << 20;

/// The symbolic part of a sparse Cholesky factorization, shared by every matrix with the
/// same pattern.
#[derive(Clone, Debug)]
pub struct CholeskyAnalysis {
    symbolic: Arc<SymbolicCholesky<usize>>,
    layout: Arc<SupernodalLayout>,
    /// Workspace of a numeric factorization (found by a pass over the supernodes).
    scratch: StackReq,
}

/// Where each supernode of a supernodal factor keeps its columns and rows: supernode s
/// owns the columns `start..start + columns` and stores a dense column-major block of
/// `columns + rows.len()` rows (its diagonal block, then the rows `rows` below it).
#[derive(Debug)]
struct SupernodalLayout {
    supernodes: Vec<Supernode>,
    /// Row indices below the diagonal blocks, supernode after supernode.
    rows: Vec<usize>,
    /// The fill-reducing permutation, if the analysis made one: position i of the
    /// permuted system holds unknown `forward[i]`, and unknown j sits at `inverse[j]`.
    permutation: Option<(Vec<usize>, Vec<usize>)>,
    /// The largest number of rows below a diagonal block.
    widest: usize,
}

#[derive(Debug)]
struct Supernode {
    start: usize,
    columns: usize,
    rows: std::ops::Range<usize>,
    values: usize,
}

impl SupernodalLayout {
    fn of(symbolic: &SymbolicCholesky<usize>) -> Result<Self, SparseError> {
        let supernodal = match symbolic.raw() {
            SymbolicCholeskyRaw::Supernodal(supernodal) => supernodal,
            // Only an empty matrix has no supernodes.
            SymbolicCholeskyRaw::Simplicial(_) if symbolic.nrows() == 0 => {
                return Ok(Self {
                    supernodes: Vec::new(),
                    rows: Vec::new(),
                    permutation: None,
                    widest: 0,
                });
            }
            SymbolicCholeskyRaw::Simplicial(_) => {
                return Err(SparseError::Factorization(
                    "the symbolic analysis did not give a supernodal structure".into(),
                ));
            }
        };
        let mut supernodes = Vec::with_capacity(supernodal.n_supernodes());
        let mut rows = Vec::new();
        let mut widest = 0;
        for s in 0..supernodal.n_supernodes() {
            let node = supernodal.supernode(s);
            let pattern = node.pattern();
            let first = rows.len();
            rows.extend_from_slice(pattern);
            widest = widest.max(pattern.len());
            supernodes.push(Supernode {
                start: node.start(),
                columns: supernodal.supernode_end()[s] - supernodal.supernode_begin()[s],
                rows: first..rows.len(),
                values: supernodal.col_ptr_for_val()[s],
            });
        }
        let permutation = symbolic.perm().map(|perm| {
            let (forward, inverse) = perm.arrays();
            (forward.to_vec(), inverse.to_vec())
        });
        Ok(Self {
            supernodes,
            rows,
            permutation,
            widest,
        })
    }

    /// A supernode's rows below its diagonal block, the height of its dense block and
    /// the block itself (column-major, `height` x `columns`).
    fn block<'a, T>(&'a self, node: &Supernode, factor: &'a [T]) -> (&'a [usize], usize, &'a [T]) {
        let rows = &self.rows[node.rows.clone()];
        let height = node.columns + rows.len();
        (
            rows,
            height,
            &factor[node.values..node.values + height * node.columns],
        )
    }

    /// The reciprocals of the factor's diagonal, in the permuted numbering.
    fn inverse_diagonal(&self, factor: &[f64]) -> Vec<f64> {
        let mut inverse = vec![0.0; self.dim()];
        for node in &self.supernodes {
            let (_, height, block) = self.block(node, factor);
            for j in 0..node.columns {
                inverse[node.start + j] = 1.0 / block[j * height + j];
            }
        }
        inverse
    }

    /// Solves `L L^T X = B` in place for the columns of `x` (column-major, `n` rows each);
    /// `work` holds at least `n` values per column plus `widest`.
    fn solve(
        &self,
        factor: &[f64],
        inverse_diagonal: &[f64],
        x: &mut [f64],
        work: &mut [f64],
        blocked: bool,
    ) {
        let n = self.dim();
        let columns = x.len() / n;
        let (permuted, below) = work.split_at_mut(n * columns);
        match &self.permutation {
            Some((forward, inverse)) => {
                for (y, b) in permuted.chunks_exact_mut(n).zip(x.chunks_exact(n)) {
                    for (yi, &from) in y.iter_mut().zip(forward) {
                        *yi = b[from];
                    }
                }
                if blocked {
                    self.substitute_block(factor, permuted, n, below);
                } else {
                    self.substitute(factor, inverse_diagonal, permuted, n, below);
                }
                for (b, y) in x.chunks_exact_mut(n).zip(permuted.chunks_exact(n)) {
                    for (bi, &at) in b.iter_mut().zip(inverse) {
                        *bi = y[at];
                    }
                }
            }
            None if blocked => self.substitute_block(factor, x, n, below),
            None => self.substitute(factor, inverse_diagonal, x, n, below),
        }
    }

    block_substitution!(
        /// As [`Self::substitute`] for several columns at once with dense block kernels: per
        /// supernode one triangular solve with its diagonal block and one matrix product with
        /// the block below it, so the factor is read once and the work runs at matrix-product
        /// speed; `below` is workspace of at least `widest` values per column.
        substitute_block,
        f64,
        1.0,
        -1.0
    );
    block_substitution!(
        /// [`Self::substitute_block`] for a complex factor of `A = L L^H`.
        substitute_block_hermitian,
        c64,
        c64::new(1.0, 0.0),
        c64::new(-1.0, 0.0)
    );

    /// `Y <- (L L^H)^-1 Y` in place for a complex factor (columns of `n` rows), the
    /// permutation applied around it; `work` holds `n` values per column plus `widest`
    /// per column.
    fn solve_hermitian(&self, factor: &[c64], x: &mut [c64], work: &mut [c64]) {
        let n = self.dim();
        let columns = x.len() / n;
        let (permuted, below) = work.split_at_mut(n * columns);
        match &self.permutation {
            Some((forward, inverse)) => {
                for (y, b) in permuted.chunks_exact_mut(n).zip(x.chunks_exact(n)) {
                    for (yi, &from) in y.iter_mut().zip(forward) {
                        *yi = b[from];
                    }
                }
                self.substitute_block_hermitian(factor, permuted, n, below);
                for (b, y) in x.chunks_exact_mut(n).zip(permuted.chunks_exact(n)) {
                    for (bi, &at) in b.iter_mut().zip(inverse) {
                        *bi = y[at];
                    }
                }
            }
            None => self.substitute_block_hermitian(factor, x, n, below),
        }
    }

    /// Number of unknowns.
    fn dim(&self) -> usize {
        self.supernodes
            .last()
            .map_or(0, |node| node.start + node.columns)
    }

    /// Forward and back substitution with the factor in the permuted numbering, in place,
    /// for every column of `y` (`n` rows each) supernode by supernode, so each block of
    /// the factor is read from memory once for all columns; `below` is workspace of at
    /// least `widest` values.
    fn substitute(
        &self,
        factor: &[f64],
        inverse_diagonal: &[f64],
        y: &mut [f64],
        n: usize,
        below: &mut [f64],
    ) {
        // Forward: L Z = Y.
        for node in &self.supernodes {
            let (rows, height, block) = self.block(node, factor);
            let (c, offset) = (node.columns, node.start + node.columns);
            let sums = &mut below[..rows.len()];
            for column in y.chunks_exact_mut(n) {
                let (head, tail) = column.split_at_mut(offset);
                let top = &mut head[node.start..];
                let inverse = &inverse_diagonal[node.start..offset];
                for j in 0..c {
                    let diagonal_block = &block[j * height..j * height + c];
                    top[j] *= inverse[j];
                    super::axpy(-top[j], &diagonal_block[j + 1..], &mut top[j + 1..]);
                }
                sums.fill(0.0);
                for (j, value) in top.iter().enumerate() {
                    super::axpy(*value, &block[j * height + c..(j + 1) * height], sums);
                }
                for (&row, sum) in rows.iter().zip(sums.iter()) {
                    tail[row - offset] -= sum;
                }
            }
        }
        // Backward: L^T X = Z.
        for node in self.supernodes.iter().rev() {
            let (rows, height, block) = self.block(node, factor);
            let (c, offset) = (node.columns, node.start + node.columns);
            let gathered = &mut below[..rows.len()];
            for column in y.chunks_exact_mut(n) {
                let (head, tail) = column.split_at_mut(offset);
                let top = &mut head[node.start..];
                for (g, &row) in gathered.iter_mut().zip(rows) {
                    *g = tail[row - offset];
                }
                for (j, value) in top.iter_mut().enumerate() {
                    *value -= super::dot(&block[j * height + c..(j + 1) * height], gathered);
                }
                for j in (0..c).rev() {
                    let diagonal_block = &block[j * height..j * height + c];
                    // Short (fewer than c terms): a plain sum.
                    let above: f64 = diagonal_block[j + 1..]
                        .iter()
                        .zip(&top[j + 1..])
                        .map(|(l, t)| l * t)
                        .sum();
                    top[j] = (top[j] - above) * inverse_diagonal[node.start + j];
                }
            }
        }
    }
}

impl CholeskyAnalysis {
    /// Stored entries of the factor L.
    pub fn factor_nonzeros(&self) -> usize {
        self.symbolic.len_val()
    }
}

/// Storage of large buffers (factors, the matrices being factorized) dropped on this
/// thread, for the next ones: a factor is megabytes, and memory fresh from the system
/// costs a page fault per 4 KiB page on first touch (the reference wheel at 7 mm in 8-node
/// quadrilaterals: a factorization takes 3.3-3.6 ms in reused storage and 5.5-7.3 ms in
/// fresh storage, where the analysis keeps several harmonics' factors at once and the
/// allocator returns them to the system between analyses).
const RECYCLED_BUFFERS: usize = 16;
/// Total size of the kept storage [f64 entries]: 64 MiB.
const RECYCLED_ENTRIES: usize = 8 << 20;

thread_local! {
    static RECYCLED: RefCell<Vec<Vec<f64>>> = const { RefCell::new(Vec::new()) };
    /// The numeric factorizations' workspace on this thread, with what it was sized for.
    static FACTORIZATION_SCRATCH: RefCell<Option<(StackReq, MemBuffer)>> =
        const { RefCell::new(None) };
}

/// A buffer of `len` entries (contents unspecified), from the smallest recycled buffer
/// that holds it if any.
pub(crate) fn recycled_storage(len: usize) -> Vec<f64> {
    let reused = RECYCLED.with_borrow_mut(|kept| {
        let best = (0..kept.len())
            .filter(|&k| kept[k].capacity() >= len)
            .min_by_key(|&k| kept[k].capacity())?;
        Some(kept.swap_remove(best))
    });
    match reused {
        Some(mut storage) => {
            storage.resize(len, 0.0);
            storage
        }
        None => vec![0.0; len],
    }
}

/// Keeps a buffer for reuse, within the limits (the smallest buffers make way for larger
/// ones).
pub(crate) fn recycle_storage(storage: Vec<f64>) {
    if storage.capacity() > RECYCLED_ENTRIES {
        return;
    }
    RECYCLED.with_borrow_mut(|kept| {
        kept.push(storage);
        kept.sort_by_key(|v| std::cmp::Reverse(v.capacity()));
        let mut total = 0;
        let within = kept
            .iter()
            .take_while(|v| {
                total += v.capacity();
                total <= RECYCLED_ENTRIES
            })
            .count();
        kept.truncate(within.min(RECYCLED_BUFFERS));
    });
}

/// A sparse Cholesky factorization `A = L L^T`.
pub struct Cholesky {
    layout: Arc<SupernodalLayout>,
    /// 1 / L_jj (multiplications instead of divisions in the substitutions).
    inverse_diagonal: Vec<f64>,
    /// Workspace of the solves (grown to the widest call).
    work: RefCell<Vec<f64>>,
    factor: Vec<f64>,
    dim: usize,
}

impl Drop for Cholesky {
    fn drop(&mut self) {
        recycle_storage(std::mem::take(&mut self.factor));
    }
}

impl Cholesky {
    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Solves `A X = B` in place for the columns of `rhs` (column-major, `dim` rows).
    pub fn solve_in_place(&self, rhs: &mut [f64]) {
        let columns = rhs.len() / self.dim.max(1);
        let blocked = columns >= BLOCK_SOLVE_COLUMNS && self.factor.len() >= BLOCK_SOLVE_ENTRIES;
        self.solve_columns(rhs, blocked);
    }

    /// [`Self::solve_in_place`] with the substitution chosen: the dense block kernels or
    /// column by column.
    fn solve_columns(&self, rhs: &mut [f64], blocked: bool) {
        if self.dim == 0 {
            return;
        }
        debug_assert_eq!(rhs.len() % self.dim, 0);
        let mut work = self.work.borrow_mut();
        for chunk in rhs.chunks_mut(SOLVE_COLUMNS * self.dim) {
            let needed = chunk.len() + self.layout.widest * (chunk.len() / self.dim);
            if work.len() < needed {
                work.resize(needed, 0.0);
            }
            self.layout.solve(
                &self.factor,
                &self.inverse_diagonal,
                chunk,
                &mut work,
                blocked,
            );
        }
    }
}

/// A sparse Cholesky factorization `A = L L^H` of a Hermitian matrix (the complex sector
/// harmonics of a cyclic structure).
pub struct HermitianCholesky {
    layout: Arc<SupernodalLayout>,
    /// Workspace of the solves (grown to the widest call).
    work: RefCell<Vec<c64>>,
    factor: Vec<c64>,
    dim: usize,
}

impl HermitianCholesky {
    /// Number of unknowns.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Solves `A X = B` in place for the columns of `rhs` (`dim` rows each), with the
    /// dense block kernels.
    pub fn solve_in_place(&self, rhs: &mut [c64]) {
        if self.dim == 0 {
            return;
        }
        let mut work = self.work.borrow_mut();
        for chunk in rhs.chunks_mut(SOLVE_COLUMNS * self.dim) {
            let columns = chunk.len() / self.dim;
            let needed = chunk.len() + self.layout.widest * columns;
            if work.len() < needed {
                work.resize(needed, c64::new(0.0, 0.0));
            }
            self.layout.solve_hermitian(&self.factor, chunk, &mut work);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D chain of 2-node "elements" with one constrained end: the matrix is the
    /// tridiagonal [-1 2 -1] (with a 1 at the free end).
    fn chain(n: usize) -> (SymmetricPattern, Vec<f64>) {
        let free: Vec<Option<usize>> = (0..=n).map(|d| d.checked_sub(1)).collect();
        let pattern = SymmetricPattern::new(n, |e| vec![e, e + 1], &free).unwrap();
        let mut values = pattern.zeros();
        for e in 0..n {
            pattern.add_element([&mut values], e, [&[1.0, -1.0, -1.0, 1.0]]);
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

    /// A rectangle meshed with 6-node triangles, with `components` dofs per node, the
    /// nodes on its left edge held (every component) and one more dof held.
    fn plate(components: usize) -> (crate::mesh::Mesh, Vec<Option<usize>>) {
        let outline = crate::geometry::Outline::parse("0 0\n0.1 0\n0.1 0.04\n0 0.04\n").unwrap();
        let mesh = crate::mesh::mesh_outline(
            &outline,
            &crate::mesh::MeshOptions {
                max_element_size: 0.01,
                ..crate::mesh::MeshOptions::default()
            },
        )
        .unwrap();
        let mut free = Vec::new();
        let mut next = 0;
        for (i, node) in mesh.nodes.iter().enumerate() {
            for d in 0..components {
                if node[0] < 1e-9 || (i == 7 && d == 0) {
                    free.push(None);
                } else {
                    free.push(Some(next));
                    next += 1;
                }
            }
        }
        (mesh, free)
    }

    /// Symmetric positive definite scalar element matrices: a graph Laplacian of the
    /// element's nodes weighted by position, plus a positive diagonal.
    fn scalar_element(mesh: &crate::mesh::Mesh, e: usize) -> Vec<f64> {
        let nodes = &mesh.elements[e];
        let mut m = vec![0.0; 36];
        for i in 0..6 {
            for j in 0..6 {
                let w = 1.0 + mesh.nodes[nodes[i]][0] + 2.0 * mesh.nodes[nodes[j]][1];
                let coupling = if i == j { 0.0 } else { -0.1 * w.min(1.1) };
                m[i * 6 + j] += coupling;
                m[i * 6 + i] -= coupling;
            }
            m[i * 6 + i] += 0.5 + 0.1 * i as f64;
        }
        // Symmetrise (the weights above are not).
        for i in 0..6 {
            for j in 0..i {
                let mean = 0.5 * (m[i * 6 + j] + m[j * 6 + i]);
                m[i * 6 + j] = mean;
                m[j * 6 + i] = mean;
            }
        }
        m
    }

    /// The dof-level element matrix `S_e (x) I_c`.
    fn expanded_element(scalar: &[f64], components: usize) -> Vec<f64> {
        let local = 6 * components;
        let mut m = vec![0.0; local * local];
        for a in 0..6 {
            for b in 0..6 {
                for d in 0..components {
                    m[(components * a + d) * local + components * b + d] = scalar[a * 6 + b];
                }
            }
        }
        m
    }

    fn assembled(
        mesh: &crate::mesh::Mesh,
        components: usize,
        free: &[Option<usize>],
    ) -> (SymmetricPattern, Vec<f64>) {
        let pattern = SymmetricPattern::new(
            mesh.elements.len(),
            |e| mesh.element_dofs(e, components),
            free,
        )
        .unwrap();
        let mut values = pattern.zeros();
        for e in 0..mesh.elements.len() {
            let matrix = expanded_element(&scalar_element(mesh, e), components);
            pattern.add_element([&mut values], e, [&matrix]);
        }
        (pattern, values)
    }

    /// A Hermitian positive definite matrix on the plate's pattern (the SPD Laplacian plus
    /// small imaginary parts off the diagonal, conjugate above it): its complex
    /// factorization solves what its product gives, one column and three at once.
    #[test]
    fn a_hermitian_matrix_is_factorized_and_solved_in_complex_arithmetic() {
        let (mesh, free) = plate(3);
        let (pattern, real) = assembled(&mesh, 3, &free);
        let col_ptr = pattern.symbolic.col_ptr();
        let row_idx = pattern.symbolic.row_idx();
        let mut values: Vec<c64> = real.iter().map(|&v| c64::new(v, 0.0)).collect();
        for col in 0..pattern.dim() {
            for p in col_ptr[col]..col_ptr[col + 1] {
                if row_idx[p] != col {
                    let sign = if (row_idx[p] + col) % 2 == 0 {
                        1.0
                    } else {
                        -1.0
                    };
                    values[p].im = 0.05 * sign * real[p].abs();
                }
            }
        }
        let factor = pattern
            .factorize_hermitian(&pattern.analyse().unwrap(), &values)
            .unwrap();
        let n = pattern.dim();
        for columns in [1, 3] {
            let x: Vec<c64> = (0..n * columns)
                .map(|i| c64::new((0.31 * i as f64).sin(), (0.17 * i as f64).cos()))
                .collect();
            let mut b = vec![c64::new(0.0, 0.0); n * columns];
            for c in 0..columns {
                pattern.multiply_hermitian(
                    &values,
                    &x[c * n..(c + 1) * n],
                    &mut b[c * n..(c + 1) * n],
                );
            }
            factor.solve_in_place(&mut b);
            for (ours, exact) in b.iter().zip(&x) {
                assert!((ours - exact).norm() < 1e-9, "{ours} vs {exact}");
            }
        }
        // Not Hermitian positive definite: refused.
        let mut negative = values.clone();
        for d in 0..n {
            let p = pattern.diagonal[d];
            negative[p] = -negative[p];
        }
        assert!(matches!(
            pattern.factorize_hermitian(&pattern.analyse().unwrap(), &negative),
            Err(SparseError::NotPositiveDefinite)
        ));
    }

    #[test]
    fn the_nodal_matrix_equals_the_dof_level_one() {
        for components in [1, 2, 3] {
            let (mesh, free) = plate(components);
            let (pattern, values) = assembled(&mesh, components, &free);
            let nodal = NodalMatrix::new(
                mesh.nodes.len(),
                components,
                mesh.elements.len(),
                |e| mesh.elements[e].to_vec(),
                |e| scalar_element(&mesh, e),
                &free,
            );
            let n = pattern.dim();
            let x: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
            let mut expected = vec![0.0; n];
            pattern.multiply(&values, &x, &mut expected);
            let mut ours = vec![0.0; n];
            nodal.multiply(2.5, &x, &mut ours);
            for (a, b) in ours.iter().zip(&expected) {
                assert!(
                    (a - 2.5 * b).abs() < 1e-12 * (1.0 + b.abs()),
                    "{a} vs {}",
                    2.5 * b
                );
            }
        }
    }

    #[test]
    fn solves_in_a_given_fill_reducing_order_match_the_amd_ones() {
        let components = 3;
        let (mesh, free) = plate(components);
        let (pattern, values) = assembled(&mesh, components, &free);
        let mut ordered_free = free.clone();
        order_free_dofs(
            mesh.nodes.len(),
            components,
            &mesh.elements,
            &mut ordered_free,
        )
        .unwrap();
        let (ordered, ordered_values) = assembled(&mesh, components, &ordered_free);
        let amd = pattern
            .factorize(&pattern.analyse().unwrap(), &values)
            .unwrap();
        let analysis = ordered.analyse_in_given_order().unwrap();
        let given = ordered.factorize(&analysis, &ordered_values).unwrap();
        // The given order fills no more than AMD on the dof graph, within a margin.
        let amd_fill = pattern.analyse().unwrap().factor_nonzeros();
        assert!(
            analysis.factor_nonzeros() as f64 <= 1.2 * amd_fill as f64,
            "{} vs {amd_fill}",
            analysis.factor_nonzeros()
        );
        // Three right-hand sides at once, in both numberings, against the products.
        let n = pattern.dim();
        let columns = 3;
        let rhs: Vec<f64> = (0..n * columns).map(|i| (0.17 * i as f64).sin()).collect();
        let mut x = rhs.clone();
        amd.solve_in_place(&mut x);
        let mut ordered_rhs = vec![0.0; n * columns];
        for (old, new) in free.iter().zip(&ordered_free) {
            if let (Some(old), Some(new)) = (old, new) {
                for c in 0..columns {
                    ordered_rhs[c * n + new] = rhs[c * n + old];
                }
            }
        }
        let mut y = ordered_rhs.clone();
        given.solve_in_place(&mut y);
        for c in 0..columns {
            let mut product = vec![0.0; n];
            pattern.multiply(&values, &x[c * n..(c + 1) * n], &mut product);
            for (p, b) in product.iter().zip(&rhs[c * n..(c + 1) * n]) {
                assert!((p - b).abs() < 1e-10, "column {c}: {p} vs {b}");
            }
            for (old, new) in free.iter().zip(&ordered_free) {
                if let (Some(old), Some(new)) = (old, new) {
                    let (a, b) = (x[c * n + old], y[c * n + new]);
                    assert!((a - b).abs() < 1e-10 * (1.0 + a.abs()), "{a} vs {b}");
                }
            }
        }
        // One column alone gives the same as the first of three.
        let mut single = ordered_rhs[..n].to_vec();
        given.solve_in_place(&mut single);
        for (a, b) in single.iter().zip(&y[..n]) {
            assert!((a - b).abs() < 1e-12 * (1.0 + a.abs()));
        }
        // The dense block kernels (used for large factors) give the same as the
        // column-by-column substitution, in both numberings.
        for (factor, rhs) in [(&amd, &rhs), (&given, &ordered_rhs)] {
            let (mut blocked, mut plain) = (rhs.clone(), rhs.clone());
            factor.solve_columns(&mut blocked, true);
            factor.solve_columns(&mut plain, false);
            for (a, b) in blocked.iter().zip(&plain) {
                assert!((a - b).abs() < 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
            }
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

//! An iterative diagonal block ([`BlockMatrix`]: A and its ILU factors) behind the
//! [`BlockSolver`] seam, with its chain of methods: BiCGSTAB (nonnegative weights) or
//! GMRES first, then GMRES, then faer's sparse LU of the block (up to
//! [`crate::SolverOptions::lu_fallback_max`] states) or Jacobi.

use super::Passes;
use super::block::{BlockContext, BlockJob, BlockSolver, block_entries};
use super::solve::{Counts, Scratch};
use crate::linalg::block_matrix::{self, BlockMatrix, Values};
use crate::linalg::kernels::{Goal, IterStats, Stop, pow2_near};
use crate::linalg::sparse_lu::{ColumnPattern, solve_columns};
use crate::linalg::{jacobi::jacobi, krylov};
use crate::{IluOrder, LU_FALLBACK_KRYLOV_ITERS, SolverError};
use faer::sparse::linalg::solvers::SymbolicLu;
use std::ops::Range;
use std::sync::OnceLock;

/// An iterative block and the sparse LU it falls back to.
pub(crate) struct IterativeBlock {
    m: BlockMatrix,
    /// Made on the first failure of the Krylov methods and kept ([`Fallback`]).
    lu_fallback: OnceLock<Box<Fallback>>,
}

/// The sparse LU an iterative block falls back to where its Krylov solves fail: the
/// block's pattern by columns, its symbolic analysis, and where the block's entries of
/// I − αP_x come from; made on the first failure and kept (behind a `OnceLock`, so that a
/// solve by shared reference can make it), the numeric factors made per solve and
/// dropped (the next fallback has other values, and they are the bulk of the memory).
struct Fallback {
    columns: ColumnPattern,
    symbolic: SymbolicLu<usize>,
    /// The CSR slots of the block's own pattern in row order, and which are diagonal.
    entries: Vec<u32>,
    diag_at: Vec<u32>,
}

/// The methods an iterative block tries in turn, and the iteration limit of each.
struct Chain {
    methods: &'static [krylov::Solver],
    max_iters: usize,
    /// A lower limit for the first method, whose iterate the next one starts from where
    /// its residual is the smaller (`SolverOptions::adjoint_bicgstab_iters`).
    first_iters: Option<usize>,
    /// Whether the sparse LU follows where they all fail.
    lu_fallback: bool,
    /// Whether a failed solve leaves its last iterate in the column (an inexact Newton
    /// step's, which the caller may still try) instead of the right-hand side.
    keep_iterate: bool,
}

impl IterativeBlock {
    /// The block `range` of the compressed rows `row_ptr`/`col`, with the fill of ILU(`fill`)
    /// made in `order`.
    pub(crate) fn new(
        range: Range<usize>,
        row_ptr: &[usize],
        col: &[u32],
        (fill, order): (usize, IluOrder),
    ) -> Self {
        let m = BlockMatrix::new(range, row_ptr, col, fill, order);
        Self { m, lu_fallback: OnceLock::new() }
    }

    /// GMRES first for signed weights, where BiCGSTAB was seen to diverge, and for the
    /// transposed ȳ blocks (α = 1), where it converges in fewer iterations, up to
    /// [`crate::SolverOptions::adjoint_bicgstab_min`] states: from there, where solves may
    /// fall back, BiCGSTAB for at most `adjoint_bicgstab_iters` iterations, then GMRES
    /// from its iterate where that has the smaller residual. Where the
    /// first method fails (BiCGSTAB may break down for good), GMRES, which does not, then
    /// Jacobi, which converges wherever the softmax fixed point is stable; each from the
    /// right-hand side. Inside an inexact Newton step (stop rule [`Stop::Rhs`]) the first
    /// method alone: the caller has other steps to take and a slow fallback would not
    /// pay. Where the block may fall back to an LU, that replaces Jacobi, and the Krylov
    /// attempts stop at [`LU_FALLBACK_KRYLOV_ITERS`], about the LU's cost.
    fn chain(ctx: &BlockContext, transpose: bool) -> Chain {
        // Testing the iteration limit instead of the stop rule would take a user's
        // max_iters equal to the Newton steps' own limit for a Newton step.
        let fallbacks = ctx.stop == Stop::Backward;
        let psi = transpose && ctx.alpha == 1.0;
        let large_psi =
            psi && fallbacks && ctx.nonneg && ctx.range.len() >= ctx.adjoint_bicgstab_min;
        let gmres_first = !ctx.nonneg || (psi && !large_psi);
        let methods: &'static [krylov::Solver] = if gmres_first {
            &[krylov::gmres, jacobi]
        } else {
            &[krylov::bicgstab, krylov::gmres, jacobi]
        };
        let first_iters = large_psi.then_some(ctx.adjoint_bicgstab_iters);
        let lu_fallback = fallbacks && ctx.range.len() <= ctx.lu_fallback_max;
        let (methods, max_iters) = match (fallbacks, lu_fallback) {
            (false, _) => (&methods[..1], ctx.max_iters),
            (true, true) => {
                (&methods[..methods.len() - 1], ctx.max_iters.min(LU_FALLBACK_KRYLOV_ITERS))
            }
            (true, false) => (methods, ctx.max_iters),
        };
        Chain { methods, max_iters, first_iters, lu_fallback, keep_iterate: !fallbacks }
    }

    /// One column `zc` (block order) in place: the methods of `chain` in turn, in the
    /// block matrix's level order, from the right-hand side or from `guess` where that
    /// leaves the smaller residual. `Ok(None)` where every method failed and the LU is to
    /// take over (`zc` is then still the right-hand side); where every method failed and
    /// `chain.keep_iterate`, the error with the last iterate in `zc`.
    #[allow(clippy::too_many_arguments)]
    fn solve_column(
        &self,
        ctx: &BlockContext,
        chain: &Chain,
        zc: &mut [f64],
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<Option<IterStats>, SolverError> {
        let (m, nb) = (&self.m, zc.len());
        // As made ready by `ready`: the backward error for the adjoint solves only.
        let stop = if transpose { ctx.stop } else { Stop::Rhs };
        // Vectors kept between solves (allocated per solve, glibc returned and re-faulted
        // their pages).
        let (rhs, rest) = sc.vecs.get(4 * nb).split_at_mut(nb);
        let (scaled, rest) = rest.split_at_mut(nb);
        let (start, rest) = rest.split_at_mut(nb);
        let x = &mut rest[..nb];
        m.to_level_order(zc, rhs);
        // The right-hand side is a fair start (A = I − αP is near I); the caller's guess
        // where it is better.
        start.copy_from_slice(rhs);
        if let Some(g) = guess {
            m.to_level_order(g, x);
            if m.residual_inf(rhs, x, transpose, scaled)
                < m.residual_inf(rhs, rhs, transpose, scaled)
            {
                start.copy_from_slice(x);
            }
        }
        // Solve for b/s and x/s, s a power of two near ‖b‖∞: exact, and the Krylov inner
        // products stay representable (a dQ/dθ column can have ‖b‖∞ near 1e-187 on a
        // block, where ‖b‖₂² underflows). The stop rules are relative, so unchanged by s.
        let s = pow2_near(rhs.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
        scaled.iter_mut().zip(rhs.iter()).for_each(|(v, b)| *v = b / s);
        start.iter_mut().for_each(|v| *v /= s);
        // The iterate x/s back into the column, unscaled, in block order.
        let write_back = |x: &mut [f64], zc: &mut [f64]| {
            x.iter_mut().for_each(|v| *v *= s);
            m.to_block_order(x, zc);
        };
        let mut last_error = None;
        for (attempt, method) in chain.methods.iter().enumerate() {
            if attempt == 1 {
                counts.fallbacks += 1;
            }
            // From the start, or where a first method with a limit of its own stopped
            // if its residual is the smaller (`rhs` is free for the products).
            let go_on = attempt == 1
                && chain.first_iters.is_some()
                && m.residual_inf(scaled, x, transpose, rhs)
                    < m.residual_inf(scaled, start, transpose, rhs);
            if !go_on {
                x.copy_from_slice(start);
            }
            let max_iters = match chain.first_iters {
                Some(first) if attempt == 0 => first.min(chain.max_iters),
                _ => chain.max_iters,
            };
            let goal = Goal { transpose, tol: ctx.tol, max_iters, stop, deadline: ctx.deadline };
            match method(m, scaled, x, goal, &mut sc.work) {
                Ok(st) => {
                    write_back(x, zc);
                    return Ok(Some(st));
                }
                Err(e @ SolverError::NotConverged { iterations, .. }) => {
                    counts.iterations += iterations;
                    last_error = Some(e);
                }
                Err(e) => return Err(e),
            }
        }
        if chain.keep_iterate && last_error.is_some() {
            write_back(x, zc);
        }
        match last_error {
            Some(_) if chain.lu_fallback => Ok(None),
            Some(e) => Err(e),
            None => Err(SolverError::Internal("no iterative method to try".into())),
        }
    }

    /// Columns `c0..k` of the block solved by faer's sparse LU of its current values: the
    /// fallback where the Krylov methods failed. The right-hand sides are in `zb`
    /// (block-local, column-major).
    fn solve_by_lu(
        &self,
        ctx: &BlockContext,
        zb: &mut [f64],
        (c0, k): (usize, usize),
        transpose: bool,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let range = &ctx.range;
        let fb = match self.lu_fallback.get() {
            Some(fb) => fb,
            None => {
                let columns = ColumnPattern::of_block(ctx.row_ptr, ctx.col, range);
                let symbolic = columns.symbolic()?;
                let (entries, diag_at) = block_entries(ctx.row_ptr, ctx.col, range);
                let fb = Fallback { columns, symbolic, entries, diag_at };
                // Another thread may have made it meanwhile: the same, either is kept.
                let _ = self.lu_fallback.set(Box::new(fb));
                self.lu_fallback.get().expect("the fallback LU structure was just set")
            }
        };
        let mut vals = vec![0.0; fb.columns.csc_slot.len()];
        let values = ctx.values(&fb.entries, &fb.diag_at);
        let lu = fb.columns.numeric(&fb.symbolic, &mut vals, values).map_err(|e| match e {
            SolverError::Singular { what } => {
                SolverError::Singular { what: format!("{what}, after the Krylov methods failed") }
            }
            e => e,
        })?;
        counts.factorizations += 1;
        solve_columns(&lu, zb, range.len(), c0..k, transpose)
    }
}

impl BlockSolver for IterativeBlock {
    fn is_exact(&self) -> bool {
        false
    }

    fn factor(&mut self, _: &BlockContext, keep_preconditioner: bool) -> Result<bool, SolverError> {
        // Refreshed (with its preconditioner, unless kept) on the next solve, in storage
        // made now.
        self.m.mark_stale(keep_preconditioner);
        self.m.make_storage();
        Ok(false)
    }

    fn release_values(&mut self) {
        self.m.release_values();
    }

    #[cfg(test)]
    fn values_held(&self) -> usize {
        self.m.values_held()
    }

    fn ready(&mut self, ctx: &BlockContext, transpose: bool) -> bool {
        // The backward error for the adjoint solves only: forward solutions (ȳ, dQ/dθ,
        // dȳ/dθ) stay accurate relative to their right-hand side.
        let stop = if transpose { ctx.stop } else { Stop::Rhs };
        let values = Values { p: ctx.p, a_diag: ctx.a_diag };
        let refactored = self.m.update(values, ctx.p_prec, ctx.alpha);
        self.m.prepare(transpose, stop);
        refactored
    }

    fn solve(&self, ctx: &BlockContext, job: BlockJob) -> Result<(), SolverError> {
        let BlockJob { zb, k, transpose, guess, scratch, counts } = job;
        let chain = Self::chain(ctx, transpose);
        let nb = ctx.range.len();
        for c in 0..k {
            let zc = &mut zb[c * nb..(c + 1) * nb];
            let guess = guess.filter(|_| c == 0);
            // This thread's products and applications around the column's solve: its own.
            let before = block_matrix::calls();
            let solved = self.solve_column(ctx, &chain, zc, transpose, guess, scratch, counts);
            let after = block_matrix::calls();
            counts.passes += Passes {
                product_rows: (after.products - before.products) * nb as u64,
                precondition_rows: (after.preconditions - before.preconditions) * nb as u64,
            };
            match solved? {
                Some(st) => {
                    counts.iterations += st.iterations;
                    counts.max_residual = counts.max_residual.max(st.residual);
                }
                None => {
                    // This column and the ones after it, by a sparse LU.
                    counts.fallbacks += 1;
                    return self.solve_by_lu(ctx, zb, (c, k), transpose, counts);
                }
            }
        }
        Ok(())
    }
}

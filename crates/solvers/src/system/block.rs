//! The seam between a system and the linear algebra: [`BlockSolver`], what solves one
//! diagonal block (I − αP_x)_bb z_b = b_b, and its exact implementations (a scalar
//! division, a band LU, faer's sparse LU); the iterative one is in
//! [`super::iterative_block`]. [`StateSystem::make_block`] chooses among them by
//! [`LinearMethod`].

use super::StateSystem;
use super::iterative_block::IterativeBlock;
use super::solve::{Counts, Scratch};
use crate::budget::Deadline;
use crate::linalg::band::{BandLu, rcm_order};
use crate::linalg::kernels::Stop;
use crate::linalg::sparse_lu::SparseLu;
use crate::{LinearMethod, SolverError};
use std::ops::Range;

/// What a block solver reads of its system: the block's place, the current values of P_x
/// (over the whole system's compressed rows) and the settings of the solves.
pub(crate) struct BlockContext<'s> {
    /// The block's active indices.
    pub range: Range<usize>,
    /// α of I − αP_x.
    pub alpha: f64,
    /// Values of P_x, and those of P_x' for the preconditioners where set apart.
    pub p: &'s [f64],
    pub p_prec: Option<&'s [f64]>,
    /// The diagonal of I − αP_x per active index (see [`StateSystem::load_diagonal`]).
    pub a_diag: &'s [f64],
    /// Where the weights are a policy (α = 1), the probability of leaving the block per
    /// active index; NaN elsewhere; empty in a discounted system.
    pub a_out: &'s [f64],
    /// The system's compressed rows (columns sorted, diagonal explicit).
    pub row_ptr: &'s [usize],
    pub col: &'s [u32],
    /// MDP state of each active index (for messages).
    pub state_of: &'s [u32],
    /// Whether the current weights are all nonnegative.
    pub nonneg: bool,
    /// Tolerance, iteration limit and stop rule of the iterative solves.
    pub tol: f64,
    pub max_iters: usize,
    pub stop: Stop,
    /// When the solve must stop.
    pub deadline: Deadline,
    /// Largest iterative block that falls back to a sparse LU.
    pub lu_fallback_max: usize,
    /// [`crate::SolverOptions::adjoint_bicgstab_min`] and `adjoint_bicgstab_iters`.
    pub adjoint_bicgstab_min: usize,
    pub adjoint_bicgstab_iters: usize,
}

impl BlockContext<'_> {
    /// The entries of (I − αP_x)_bb at the CSR slots `entries` (the block's own pattern
    /// in row order, one diagonal entry a row), the diagonal ones, at the positions
    /// `diag_at` among them, from [`BlockContext::a_diag`].
    pub(crate) fn values<'a>(
        &'a self,
        entries: &'a [u32],
        diag_at: &'a [u32],
    ) -> impl Iterator<Item = f64> + 'a {
        let mut next_diag = diag_at.iter().peekable();
        let mut row = self.range.start;
        entries.iter().enumerate().map(move |(k, &e)| {
            if next_diag.next_if(|&&d| d as usize == k).is_some() {
                row += 1;
                self.a_diag[row - 1]
            } else {
                -self.alpha * self.p[e as usize]
            }
        })
    }
}

/// How one diagonal block is solved: factorised (or refreshed) from the current P_x, then
/// asked for solves with the block or its transpose, by shared reference (so that solves
/// can run side by side on two threads).
pub(crate) trait BlockSolver: Send + Sync {
    /// Whether the block is solved exactly (by a division or a factorisation).
    fn is_exact(&self) -> bool;

    /// Whether the last factorisation kept the precision of a policy's exits (a division
    /// by the exits, or the elimination of Grassmann, Taksar and Heyman), so that its
    /// solutions are accurate however close to closed the chain is; a Krylov solve or a
    /// pivoting LU subtracts, and only bounds its error through the residual.
    fn keeps_exits(&self) -> bool {
        false
    }

    /// The block's P_x has changed: factorise it now (exact blocks), or mark it for a
    /// refresh before the next solve (iterative ones: with `keep_preconditioner`, A is
    /// refreshed and the last ILU factors kept). Returns whether a numeric factorisation
    /// was made.
    fn factor(
        &mut self,
        ctx: &BlockContext,
        keep_preconditioner: bool,
    ) -> Result<bool, SolverError>;

    /// Brings the block up to date for solves with A (or Aᵀ) before a sweep; returns
    /// whether that refactorised. Exact blocks are always ready.
    fn ready(&mut self, _ctx: &BlockContext, _transpose: bool) -> bool {
        false
    }

    /// Gives back the memory of the block's values, which the next
    /// [`BlockSolver::factor`] allocates and [`BlockSolver::ready`] computes again from
    /// P_x (iterative blocks; exact blocks keep their factors).
    fn release_values(&mut self) {}

    /// Values the block holds (A and its factors), for the tests of
    /// [`BlockSolver::release_values`].
    #[cfg(test)]
    fn values_held(&self) -> usize {
        0
    }

    /// Solves `job` ([`BlockJob`]).
    fn solve(&self, ctx: &BlockContext, job: BlockJob) -> Result<(), SolverError>;
}

/// One solve asked of a block: its `k` columns in place in `zb` (block-local,
/// column-major), with A or Aᵀ; `guess` a start for the first column (block-local), which
/// iterative blocks take where it leaves the smaller residual; `scratch` the vectors to
/// work in and `counts` where the work is counted.
pub(crate) struct BlockJob<'j> {
    pub zb: &'j mut [f64],
    pub k: usize,
    pub transpose: bool,
    pub guess: Option<&'j [f64]>,
    pub scratch: &'j mut Scratch,
    pub counts: &'j mut Counts,
}

/// A block of one state: a division by 1 − αP_x(s, s).
pub(crate) struct ScalarBlock;

impl BlockSolver for ScalarBlock {
    fn is_exact(&self) -> bool {
        true
    }

    fn keeps_exits(&self) -> bool {
        true
    }

    fn factor(&mut self, _: &BlockContext, _: bool) -> Result<bool, SolverError> {
        Ok(false)
    }

    fn solve(&self, ctx: &BlockContext, job: BlockJob) -> Result<(), SolverError> {
        let i = ctx.range.start;
        let a = ctx.a_diag[i];
        if a.abs() < 1e-300 || !a.is_finite() {
            return Err(SolverError::Singular {
                what: format!("state {} (a closed class of one state)", ctx.state_of[i]),
            });
        }
        job.zb.iter_mut().for_each(|v| *v /= a);
        Ok(())
    }
}

/// A block factorised as a band with partial pivoting ([`BandLu`]).
pub(crate) struct BandBlock {
    lu: BandLu,
    /// The CSR slots of the block's own pattern in row order, and which are diagonal.
    entries: Vec<u32>,
    diag_at: Vec<u32>,
    /// Whether the last factorisation was that of Grassmann, Taksar and Heyman.
    gth: bool,
}

impl BlockSolver for BandBlock {
    fn is_exact(&self) -> bool {
        true
    }

    fn keeps_exits(&self) -> bool {
        self.gth
    }

    fn factor(&mut self, ctx: &BlockContext, _: bool) -> Result<bool, SolverError> {
        self.lu.clear();
        for (k, a) in ctx.values(&self.entries, &self.diag_at).enumerate() {
            self.lu.add(k, a);
        }
        let nb = ctx.range.len();
        // No exits held (a discounted system): the plain elimination.
        let out = ctx.a_out.get(ctx.range.clone()).unwrap_or(&[]);
        self.gth = out.len() == nb && out.iter().all(|o| o.is_finite());
        let factored = if self.gth {
            // A policy's chain: the elimination of Grassmann, Taksar and Heyman.
            let mut by_pos = vec![0.0; nb];
            for (local, &pos) in self.lu.pos.iter().enumerate() {
                by_pos[pos as usize] = out[local];
            }
            self.lu.factorize_gth(&mut by_pos)
        } else {
            self.lu.factorize()
        };
        factored.map_err(|at| SolverError::Singular {
            what: format!("block of {nb} states (band LU: zero pivot at {at} of {nb})"),
        })?;
        Ok(true)
    }

    fn solve(&self, ctx: &BlockContext, job: BlockJob) -> Result<(), SolverError> {
        let BlockJob { zb, k, transpose, .. } = job;
        let nb = ctx.range.len();
        let mut buf = vec![0.0; nb];
        for c in 0..k {
            let zc = &mut zb[c * nb..(c + 1) * nb];
            for (local, &pos) in self.lu.pos.iter().enumerate() {
                buf[pos as usize] = zc[local];
            }
            self.lu.solve(&mut buf, transpose);
            if buf.iter().any(|v| !v.is_finite()) {
                return Err(SolverError::Singular {
                    what: format!("block of {nb} states (the band LU gave non-finite values)"),
                });
            }
            for (local, &pos) in self.lu.pos.iter().enumerate() {
                zc[local] = buf[pos as usize];
            }
        }
        Ok(())
    }
}

/// A block factorised by faer's sparse LU, symbolic analysis reused ([`SparseLu`]).
pub(crate) struct SparseLuBlock {
    lu: SparseLu,
    entries: Vec<u32>,
    diag_at: Vec<u32>,
}

impl BlockSolver for SparseLuBlock {
    fn is_exact(&self) -> bool {
        true
    }

    fn factor(&mut self, ctx: &BlockContext, _: bool) -> Result<bool, SolverError> {
        self.lu.factor(ctx.values(&self.entries, &self.diag_at))?;
        Ok(true)
    }

    fn solve(&self, _ctx: &BlockContext, job: BlockJob) -> Result<(), SolverError> {
        self.lu.solve(job.zb, 0..job.k, job.transpose)
    }
}

/// A diagonal block of a system: its active indices and its solver.
pub(crate) struct Block {
    pub range: Range<usize>,
    pub solver: Box<dyn BlockSolver>,
}

impl Block {
    /// A stand-in for a block moved out by [`StateSystem::detach`]: its range and
    /// nothing to solve with.
    pub(crate) fn placeholder(&self) -> Block {
        Block { range: self.range.clone(), solver: Box::new(ScalarBlock) }
    }
}

/// The CSR slots of the block `range`'s own pattern (columns in the block) in row order,
/// and the positions among them of the diagonal entries.
pub(crate) fn block_entries(
    row_ptr: &[usize],
    col: &[u32],
    range: &Range<usize>,
) -> (Vec<u32>, Vec<u32>) {
    let (mut entries, mut diag_at) = (Vec::new(), Vec::new());
    for i in range.clone() {
        for e in row_ptr[i]..row_ptr[i + 1] {
            let j = col[e] as usize;
            if j >= range.start {
                if j == i {
                    diag_at.push(entries.len() as u32);
                }
                entries.push(e as u32);
            }
        }
    }
    (entries, diag_at)
}

impl StateSystem {
    /// The solver of the block `range` by `opts.method`: a block of one state is a
    /// division; with [`LinearMethod::Auto`], a block whose band LU costs at most
    /// [`SolverOptions::band_max`] flops is a band, otherwise one of at most
    /// [`SolverOptions::direct_max`] states (discounted systems) or
    /// [`SolverOptions::direct_max_undiscounted`] (α = 1) gets a sparse LU, and a larger
    /// one is iterative. Counts the kinds in the statistics.
    ///
    /// [`SolverOptions::band_max`]: crate::SolverOptions::band_max
    /// [`SolverOptions::direct_max`]: crate::SolverOptions::direct_max
    /// [`SolverOptions::direct_max_undiscounted`]: crate::SolverOptions::direct_max_undiscounted
    pub(super) fn make_block(&mut self, range: Range<usize>) -> Block {
        let opts = &self.opts;
        let size = range.len();
        self.stats.largest_block = self.stats.largest_block.max(size);
        let direct = match opts.method {
            LinearMethod::Direct => true,
            LinearMethod::Iterative => false,
            LinearMethod::Auto if self.alpha < 1.0 => size <= opts.direct_max,
            LinearMethod::Auto => size <= opts.direct_max_undiscounted,
        };
        // A band for `Direct` too in the ȳ systems, where it carries the elimination of
        // Grassmann, Taksar and Heyman.
        let band_allowed = opts.method == LinearMethod::Auto
            || (opts.method == LinearMethod::Direct && self.alpha == 1.0);
        let band = (band_allowed && size > 1).then(|| self.band_lu(&range)).flatten();
        let solver: Box<dyn BlockSolver> = if size == 1 {
            Box::new(ScalarBlock)
        } else if let Some(lu) = band {
            self.stats.n_band += 1;
            let (entries, diag_at) = block_entries(&self.row_ptr, &self.col, &range);
            Box::new(BandBlock { lu, entries, diag_at, gth: false })
        } else if direct {
            self.stats.n_direct += 1;
            let (entries, diag_at) = block_entries(&self.row_ptr, &self.col, &range);
            let lu = SparseLu::new(&self.row_ptr, &self.col, &range);
            Box::new(SparseLuBlock { lu, entries, diag_at })
        } else {
            self.stats.n_iterative += 1;
            let (fill, order) = if self.alpha == 1.0 {
                (opts.ilu_fill_undiscounted, opts.ilu_order_undiscounted)
            } else {
                (opts.ilu_fill, opts.ilu_order)
            };
            Box::new(IterativeBlock::new(range.clone(), &self.row_ptr, &self.col, (fill, order)))
        };
        Block { range, solver }
    }

    /// The band LU of a block when it costs at most `opts.band_max`: after a reverse
    /// Cuthill–McKee ordering, or in the block's own order where that is narrower.
    fn band_lu(&self, range: &Range<usize>) -> Option<BandLu> {
        let b0 = range.start;
        let nb = range.len();
        // The cost is at least n.
        if nb > self.opts.band_max {
            return None;
        }
        let mut row_ptr = Vec::with_capacity(nb + 1);
        row_ptr.push(0);
        let mut col = Vec::new();
        for i in range.clone() {
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[e] as usize;
                if j >= b0 {
                    col.push((j - b0) as u32);
                }
            }
            row_ptr.push(col.len());
        }
        // Any ordering's bandwidth is at least (n − 1) / diam: states at distance d are at
        // most d·bandwidth apart. Where state 0 reaches every state (in a strongly connected
        // block it does), the undirected diameter is at most twice its eccentricity along
        // the transitions (one search), and
        // the cost n·kl·(kl + ku) at least n times the bandwidth: a bound that rules out the
        // large blocks (the generated grids' 80 000 states) before their ordering is made.
        if let Some(ecc) = eccentricity(nb, &row_ptr, &col) {
            let bandwidth = (nb - 1).div_ceil(2 * ecc.max(1));
            if nb.saturating_mul(bandwidth) > self.opts.band_max {
                return None;
            }
        }
        let rcm = rcm_order(nb, &row_ptr, &col);
        let natural: Vec<usize> = (0..nb).collect();
        let (cost, order) = [rcm, natural]
            .into_iter()
            .map(|o| (BandLu::cost(nb, &row_ptr, &col, &o), o))
            .min_by_key(|(c, _)| *c)?;
        (cost <= self.opts.band_max).then(|| BandLu::new(nb, &row_ptr, &col, &order))
    }

    /// What the solver of the block `range` reads of this system.
    pub(super) fn context(&self, range: Range<usize>) -> BlockContext<'_> {
        BlockContext {
            range,
            alpha: self.alpha,
            p: &self.p,
            p_prec: self.prec_set.then_some(&self.p_prec[..]),
            a_diag: &self.a_diag,
            a_out: &self.a_out,
            row_ptr: &self.row_ptr,
            col: &self.col,
            state_of: &self.state_of,
            nonneg: self.nonneg,
            tol: self.tol,
            max_iters: self.max_iters,
            stop: self.stop,
            deadline: self.deadline,
            lu_fallback_max: self.opts.lu_fallback_max,
            adjoint_bicgstab_min: self.opts.adjoint_bicgstab_min,
            adjoint_bicgstab_iters: self.opts.adjoint_bicgstab_iters,
        }
    }
}

/// The largest number of transitions from state 0 to another state of the block
/// (`row_ptr`, `col`: block-local compressed rows), by breadth-first search; `None` where
/// some state cannot be reached from state 0 (every state can in a strongly connected
/// block; where all can, the undirected diameter is at most twice this).
fn eccentricity(n: usize, row_ptr: &[usize], col: &[u32]) -> Option<usize> {
    let mut dist = vec![u32::MAX; n];
    let mut queue = Vec::with_capacity(n);
    dist[0] = 0;
    queue.push(0u32);
    let mut head = 0;
    while head < queue.len() {
        let i = queue[head] as usize;
        head += 1;
        for &j in &col[row_ptr[i]..row_ptr[i + 1]] {
            if dist[j as usize] == u32::MAX {
                dist[j as usize] = dist[i] + 1;
                queue.push(j);
            }
        }
    }
    (queue.len() == n).then(|| dist.iter().map(|&d| d as usize).max().unwrap_or(0))
}

#[cfg(test)]
mod tests {
    use super::eccentricity;
    use crate::linalg::band::{BandLu, rcm_order};

    /// The bound `band_lu` skips a block by, n·⌈(n − 1)/(2·ecc)⌉, is below the band cost of
    /// every ordering it could have chosen (reverse Cuthill–McKee and the block's own), on
    /// strongly connected blocks: a cycle with random chords, and grids.
    #[test]
    fn the_bandwidth_bound_is_below_the_cost_of_the_orderings() {
        let mut rnd = crate::test_grid::uniform(3);
        let mut cases: Vec<Vec<Vec<u32>>> = Vec::new();
        for trial in 0..40 {
            let n = 2 + trial * 7;
            let mut adj: Vec<Vec<u32>> = (0..n).map(|i| vec![((i + 1) % n) as u32]).collect();
            for _ in 0..(n as f64 * rnd()) as usize {
                let (i, j) = ((rnd() * n as f64) as usize, (rnd() * n as f64) as usize);
                adj[i].push(j as u32);
            }
            cases.push(adj);
        }
        for side in [2, 5, 17, 40] {
            let n = side * side;
            cases.push(
                (0..n)
                    .map(|g| {
                        crate::test_grid::neighbours(side, g).iter().map(|&h| h as u32).collect()
                    })
                    .collect(),
            );
        }
        for adj in cases {
            let n = adj.len();
            let (mut row_ptr, mut col) = (vec![0usize], Vec::new());
            for mut a in adj {
                a.sort_unstable();
                a.dedup();
                col.extend(a);
                row_ptr.push(col.len());
            }
            let ecc = eccentricity(n, &row_ptr, &col).expect("strongly connected");
            let bound = n * (n - 1).div_ceil(2 * ecc.max(1));
            let natural: Vec<usize> = (0..n).collect();
            for order in [rcm_order(n, &row_ptr, &col), natural] {
                let cost = BandLu::cost(n, &row_ptr, &col, &order);
                assert!(bound <= cost, "n = {n}: bound {bound} above the cost {cost}");
            }
        }
        // A state that state 0 does not reach: no bound.
        assert_eq!(eccentricity(2, &[0, 0, 1], &[0]), None);
        assert_eq!(eccentricity(3, &[0, 1, 2, 2], &[1, 2]), Some(2));
    }
}

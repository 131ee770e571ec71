//! The sparse state-to-state systems of the method, (I − α P_x) z = b on a set of active
//! states, where P_x(s, s') = Σ_a x(s, a) T(s, a, s') for per-row weights x:
//!
//! * α = γ, x = π on the non-terminal states: the V-form of Eq. (3) and the paper's
//!   derivative, Eq. (7) (paper notes, "Solve in V-form");
//! * α = γ, x = w = π(1 + Q − V): Newton's Jacobian and the exact derivative (paper notes,
//!   "Eq. (7) is an approximation");
//! * α = 1, x = π on the transient states Reach(S̄_F) ∖ S̄_F: ȳ (Eq. 5) and dȳ/dθ (Eq. 9).
//!
//! The pattern of P_x does not depend on x (explicit zeros are kept, including an action
//! probability that underflows to 0 at extreme θ), so everything structural is computed once per
//! task: the compressed rows over the active states, the map from each MDP transition to
//! its slot, and the decomposition into strongly connected components. Active states are
//! renumbered block by block in reverse topological order, so the matrix is block lower
//! triangular and a solve is a forward sweep over the blocks (a transposed solve is a
//! backward sweep):
//!
//! ```text
//!   [ A₀₀            ] [z₀]   [b₀]     blocks in solve order (sinks of the
//!   [ A₁₀ A₁₁        ] [z₁] = [b₁]     condensation first); each diagonal block is
//!   [ A₂₀ A₂₁ A₂₂    ] [z₂]   [b₂]     scalar, a band LU (small blocks), faer's sparse
//!                                      LU (symbolic analysis reused), or iterative
//! ```
//!
//! | file | what |
//! |---|---|
//! | `pattern.rs` | the compressed rows over the active states, the strongly connected blocks in solve order |
//! | `block.rs` | the [`block::BlockSolver`] seam, the exact blocks, and the choice of a block's kind |
//! | `iterative_block.rs` | the iterative blocks and their fallback chain |
//! | `weights.rs` | P_x from per-row weights, factorisation, the Gauss–Seidel sweeps of a block |
//! | `levels.rs` | the levels of the condensation, and sharing a level between two threads |
//! | `solve.rs` | the block sweeps: forward, transposed, both side by side, with level hooks |

mod block;
mod iterative_block;
mod levels;
mod pattern;
mod solve;
#[cfg(test)]
mod tests;
mod weights;

pub(crate) use solve::{LevelHooks, NoHooks, Solve};
pub(crate) use weights::RowIndex;

use crate::SolverOptions;
use crate::budget::Deadline;
use crate::linalg::kernels::Stop;
use crate::linalg::kernels::nan_max;
use block::Block;
use serde::{Deserialize, Serialize};
use solve::Scratch;
use std::ops::Range;
use std::sync::Arc;

/// An unused slot or index.
const NONE: u32 = u32::MAX;

/// Values of scratch vectors a system keeps between the solves of the Q system and of
/// the ȳ system ([`StateSystem::trim_scratch`]): 1 Mi values, 8 MiB, so that small
/// systems (the paper's task) keep all of theirs.
const KEEP_SCRATCH: usize = 1 << 20;

/// Where each MDP transition goes in the values of P_x: its slot, none where its source
/// or its target is inactive. Stored as the offset into its source's row, one byte a
/// transition, where every row has fewer than 255 columns (a grid's have at most 9),
/// and as the slot itself otherwise: at four bytes a transition, the slots of the two
/// systems had been a large part of their structure.
pub(crate) enum TransSlots {
    /// Offsets into the source's row; [`TransSlots::NO_OFFSET`] for none.
    Offset(Vec<u8>),
    /// Slots; [`NONE`] for none.
    Slot(Vec<u32>),
}

impl TransSlots {
    /// The offset of a transition that has no slot.
    pub(crate) const NO_OFFSET: u8 = u8::MAX;

    /// The slot of transition `t` whose source's row starts at slot `row`.
    #[inline]
    pub(crate) fn slot(&self, row: usize, t: usize) -> Option<usize> {
        match self {
            TransSlots::Offset(off) => Self::by_offset(off, row, t),
            TransSlots::Slot(slot) => Self::by_slot(slot, t),
        }
    }

    /// [`TransSlots::slot`] of [`TransSlots::Offset`].
    #[inline(always)]
    pub(crate) fn by_offset(off: &[u8], row: usize, t: usize) -> Option<usize> {
        (off[t] != Self::NO_OFFSET).then(|| row + off[t] as usize)
    }

    /// [`TransSlots::slot`] of [`TransSlots::Slot`].
    #[inline(always)]
    pub(crate) fn by_slot(slot: &[u32], t: usize) -> Option<usize> {
        (slot[t] != NONE).then_some(slot[t] as usize)
    }
}

/// What the solves of one system did, accumulated since it was built.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SystemStats {
    /// Unknowns of the system.
    pub n: usize,
    /// Nonzeros of P over the active states.
    pub nnz: usize,
    /// Number of diagonal blocks (strongly connected components).
    pub n_blocks: usize,
    /// Size of the largest block.
    pub largest_block: usize,
    /// Blocks factorised directly.
    pub n_direct: usize,
    /// Blocks solved iteratively.
    pub n_iterative: usize,
    /// Blocks factorised as bands (a subset of neither of the two above).
    #[serde(default)]
    pub n_band: usize,
    /// Numeric factorisations made.
    pub n_factorizations: usize,
    /// Iterations of the iterative block solves, summed.
    pub iterations: usize,
    /// Largest relative residual of an iterative block solve.
    pub max_residual: f64,
    /// Iterative block solves where the first Krylov method failed and a fallback
    /// (GMRES, then Jacobi) took over.
    pub n_fallbacks: usize,
    /// Rows of the products with an iterative block's A or Aᵀ made by its solves (the
    /// Krylov methods' and the residual checks'), summed: a product reads each row of the
    /// block once, so this over the rows of the whole system counts the products in
    /// whole-system products, the same on every run and machine. Direct and band blocks,
    /// and the Q solve's Bellman map, are not counted.
    #[serde(default)]
    pub product_rows: u64,
    /// Rows of the iterative blocks' preconditioner applications (one pair of triangular
    /// sweeps with the ILU factors, or their transposes, each), summed like
    /// [`SystemStats::product_rows`].
    #[serde(default)]
    pub precondition_rows: u64,
}

/// Krylov passes: rows of the iterative blocks' products and of their ILU applications,
/// counted as [`SystemStats::product_rows`] and [`SystemStats::precondition_rows`] are
/// (over the rows of a whole-system product, they count whole-system passes).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Passes {
    /// Rows of the products with an iterative block's A or Aᵀ.
    pub product_rows: u64,
    /// Rows of the ILU applications (a pair of triangular sweeps each).
    pub precondition_rows: u64,
}

impl Passes {
    /// The passes a system's solves have made since it was built.
    pub fn of(stats: &SystemStats) -> Self {
        Passes { product_rows: stats.product_rows, precondition_rows: stats.precondition_rows }
    }

    /// Products and applications together.
    pub fn rows(self) -> u64 {
        self.product_rows + self.precondition_rows
    }
}

impl std::ops::Sub for Passes {
    type Output = Passes;
    fn sub(self, before: Passes) -> Passes {
        Passes {
            product_rows: self.product_rows - before.product_rows,
            precondition_rows: self.precondition_rows - before.precondition_rows,
        }
    }
}

impl std::ops::AddAssign for Passes {
    fn add_assign(&mut self, other: Passes) {
        self.product_rows += other.product_rows;
        self.precondition_rows += other.precondition_rows;
    }
}

/// A block-triangular sparse system (I − α P_x) over the active states of an MDP.
pub(crate) struct StateSystem {
    alpha: f64,
    opts: SolverOptions,
    /// MDP state of each active index. This and the rest of the pattern (`row_ptr`,
    /// `col`, `diag`, `trans_slot`, `by_level`) never change after [`StateSystem::new`], and
    /// are shared with the copies of [`StateSystem::detach`].
    state_of: Arc<Vec<u32>>,
    row_ptr: Arc<Vec<usize>>,
    col: Arc<Vec<u32>>,
    /// Values of P_x (not of I − αP_x).
    p: Vec<f64>,
    /// The diagonal of I − αP_x per active index ([`StateSystem::load_diagonal`]): what
    /// every solve reads as A_ii, never 1 − αP_x(i, i) recomputed from `p`.
    a_diag: Vec<f64>,
    /// Where the weights are a policy and α = 1, the probability of leaving each active
    /// index's block; NaN elsewhere ([`StateSystem::load_diagonal`]); empty where α ≠ 1
    /// (at N = 1000 the Q system's had been 37 MB of NaN).
    a_out: Vec<f64>,
    /// Values of P_x' for the ILU(0) preconditioner of the iterative blocks, when set
    /// apart from P_x by [`StateSystem::set_weights_preconditioned`] (`prec_set`); the
    /// vector is kept when they are not (a Newton step sets them and a quasi-Newton step
    /// does not: made and freed step by step, it had fragmented the heap).
    p_prec: Vec<f64>,
    prec_set: bool,
    diag: Arc<Vec<usize>>,
    /// Slot in `p` of each MDP transition, none when its source or target is inactive.
    trans_slot: Arc<TransSlots>,
    blocks: Vec<Block>,
    /// The blocks level by level of the condensation, each level's in solve order: a
    /// block's level is 0 when it has no entries outside itself, otherwise one more than
    /// the highest level among the blocks its rows reach ([`StateSystem::levels`]).
    /// Blocks of one level are independent of each other.
    by_level: Arc<Vec<Vec<usize>>>,
    /// Whether every block is solved exactly (no iterative block).
    exact: bool,
    /// Whether the current weights are all nonnegative (BiCGSTAB then, GMRES otherwise).
    nonneg: bool,
    /// Relative tolerance of the iterative block solves, when not `opts.tol`.
    tol: f64,
    /// Iteration limit of the iterative block solves, when not `opts.max_iters`.
    max_iters: usize,
    /// What the tolerance is relative to: the backward error, or the right-hand side
    /// inside inexact Newton steps.
    stop: Stop,
    /// When the current solve must stop ([`SolverOptions::time_limit`]), set as each
    /// solve starts.
    deadline: Deadline,
    stats: SystemStats,
    /// Scratch vectors of the iterative solves, kept between them; a second set for the
    /// transposed solve of [`StateSystem::solve_both_then`], which runs beside a forward one.
    scratch: Scratch,
    scratch_t: Scratch,
    /// Scratch sets for the second thread of a split level ([`StateSystem::sweep`]).
    spare: std::sync::Mutex<Vec<Scratch>>,
}

impl StateSystem {
    /// Number of unknowns.
    pub(crate) fn n(&self) -> usize {
        self.state_of.len()
    }

    /// MDP state at active index `p`.
    pub(crate) fn state(&self, p: usize) -> usize {
        self.state_of[p] as usize
    }

    /// Sets the tolerance, relative to the right-hand side, and the iteration limit of the
    /// iterative block solves, for inexact Newton steps (`None`: the options' own, on the
    /// backward error).
    pub(crate) fn set_tolerance(&mut self, tol_and_limit: Option<(f64, usize)>) {
        self.stop = match tol_and_limit {
            Some(_) => Stop::Rhs,
            None => Stop::Backward,
        };
        let (tol, limit) = tol_and_limit.unwrap_or((self.opts.tol, self.opts.max_iters));
        self.tol = tol;
        self.max_iters = limit;
    }

    /// `k` columns over the active states (column-major, `n·k`) spread to `n_states`
    /// entries each, 0 at the inactive states.
    pub(crate) fn scatter(&self, z: &[f64], k: usize, n_states: usize) -> Vec<f64> {
        let n = self.n();
        let mut out = vec![0.0; n_states * k];
        for j in 0..k {
            for p in 0..n {
                out[j * n_states + self.state(p)] = z[j * n + p];
            }
        }
        out
    }

    /// Whether every block is solved exactly (scalar, band or sparse LU).
    pub(crate) fn all_exact(&self) -> bool {
        self.exact
    }

    /// The diagonal of I − αP_x per active index as the solves read it: for a policy's
    /// chain (α = 1, x = π ≥ 0), the probability of leaving each state
    /// ([`StateSystem::load_diagonal`]).
    pub(crate) fn diagonal(&self) -> &[f64] {
        &self.a_diag
    }

    /// Whether every block's last factorisation kept the precision of a policy's exits
    /// ([`block::BlockSolver::keeps_exits`]).
    pub(crate) fn keeps_exits(&self) -> bool {
        self.blocks.iter().all(|b| b.solver.keeps_exits())
    }

    /// Gives back the large scratch vectors of the iterative solves (more than
    /// [`KEEP_SCRATCH`] values a set), for another system's solves to use the memory;
    /// the next solve makes them again (a GMRES basis on an 80 000-state block is 22 MB,
    /// and faulting it in again costs about a hundredth of that block's solve).
    pub(crate) fn trim_scratch(&mut self) {
        self.scratch.trim(KEEP_SCRATCH);
        self.scratch_t.trim(KEEP_SCRATCH);
        if let Ok(mut spare) = self.spare.lock() {
            spare.iter_mut().for_each(|sc| sc.trim(KEEP_SCRATCH));
        }
    }

    /// Gives back the scratch vectors `sc` of this system's solves when the system has at
    /// least [`KEEP_SCRATCH`] entries and they hold more than that.
    pub(crate) fn trim_if_large(&self, sc: &mut Scratch) {
        if self.is_large() {
            sc.trim(KEEP_SCRATCH);
        }
    }

    /// Gives back the values of the iterative blocks (A and its ILU factors, about 30
    /// bytes per entry), which their next solve makes again from P_x, and P_x itself
    /// where the system has iterative blocks, when the system has at least
    /// [`KEEP_SCRATCH`] entries: for a system idle while the other's solves run, whose
    /// next solve refactorises anyway (the ȳ system during the Q solve, since a new θ
    /// gives a new π). The caller then sets the weights of every row before the next
    /// solve, as the ȳ system's factorisation does. Small systems keep theirs.
    pub(crate) fn release_values(&mut self) {
        self.release_values_over(KEEP_SCRATCH);
    }

    /// [`StateSystem::release_values`] where the system has at least `min_entries`
    /// entries.
    pub(crate) fn release_values_over(&mut self, min_entries: usize) {
        if self.col.len() >= min_entries {
            self.blocks.iter_mut().for_each(|b| b.solver.release_values());
            if !self.exact {
                // P_x too, made again by the next setting of every row's weights
                // (`load_p` checks that in debug builds); the exact blocks keep their
                // factors, which that setting remakes.
                self.p = Vec::new();
                self.p_prec = Vec::new();
                self.prec_set = false;
            }
        }
    }

    /// Gives back P_x' (the preconditioners' values set apart from P_x), when the system
    /// has at least [`KEEP_SCRATCH`] entries: at the end of a Q solve, whose Newton steps
    /// set them. Every later setting of the weights sets P_x' again or reads none (the
    /// derivative systems of Eq. 7 have π, an M-matrix already), so nothing reads the
    /// values given back; at N = 1000 they were 184 MB of the gradient's peak. Between
    /// the steps of one solve the vector stays (made and freed step by step, it had
    /// fragmented the heap).
    pub(crate) fn release_preconditioner_values(&mut self) {
        if self.is_large() {
            self.p_prec = Vec::new();
            self.prec_set = false;
        }
    }

    /// Whether the system has at least [`KEEP_SCRATCH`] entries: one whose values and
    /// scratch are given back between uses ([`StateSystem::release_values`]).
    pub(crate) fn is_large(&self) -> bool {
        self.col.len() >= KEEP_SCRATCH
    }

    /// Statistics so far.
    pub(crate) fn stats(&self) -> &SystemStats {
        &self.stats
    }

    /// Whether block `bi` is solved exactly (by a factorisation), not iteratively.
    pub(crate) fn block_is_exact(&self, bi: usize) -> bool {
        self.blocks[bi].solver.is_exact()
    }

    /// Active indices of block `bi`.
    pub(crate) fn block_range(&self, bi: usize) -> Range<usize> {
        self.blocks[bi].range.clone()
    }

    /// The columns (active indices) of row `p` of P.
    pub(crate) fn row_cols(&self, p: usize) -> &[u32] {
        &self.col[self.row_ptr[p]..self.row_ptr[p + 1]]
    }

    /// The active index of the target of MDP transition `t` (an index into
    /// [`Mdp::probs`]) from the state at active index `p`, where the target is active.
    ///
    /// [`Mdp::probs`]: mdp::Mdp::probs
    pub(crate) fn transition_target(&self, p: usize, t: usize) -> Option<usize> {
        self.trans_slot.slot(self.row_ptr[p], t).map(|e| self.col[e] as usize)
    }

    /// The number of diagonal blocks.
    pub(crate) fn n_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// ‖B − (I − αP_x)Z‖∞ / max(‖B‖∞, 1e-300) for one column: the residual of a solve.
    pub(crate) fn residual(&self, z: &[f64], b: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 1e-300;
        for i in 0..self.n() {
            let mut az = self.a_diag[i] * z[i];
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                if e != self.diag[i] {
                    az -= self.alpha * self.p[e] * z[self.col[e] as usize];
                }
            }
            worst = nan_max(worst, (b[i] - az).abs());
            scale = nan_max(scale, b[i].abs());
        }
        worst / scale
    }
}

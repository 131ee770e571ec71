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

use crate::SolverError;
use crate::iterative;
use faer::linalg::solvers::SolveCore;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, MatMut};
use mdp::Mdp;
use petgraph::graph::{DiGraph, NodeIndex};
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::sync::Arc;

const NONE: u32 = u32::MAX;

/// How diagonal blocks of a system are solved.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LinearMethod {
    /// Per block, by cost and size: a block of one state is a division; a block whose
    /// band LU (after a reverse Cuthill–McKee ordering, or in its own order where that is
    /// narrower) costs at most [`SolverOptions::band_max`] flops is factorised as a band
    /// with partial pivoting (the paper's blocks of about 100 states: ȳ alone went from
    /// 186 µs to 83 µs and the full evaluation from 2.04 ms to 1.69 ms against the rules
    /// below); otherwise a block of at most
    /// [`SolverOptions::direct_max`] states (discounted systems, α = γ) or
    /// [`SolverOptions::direct_max_undiscounted`] states (ȳ systems, α = 1) gets faer's
    /// sparse LU (symbolic analysis once per task, one numeric factorisation per θ, shared
    /// by all right-hand sides); a larger one is iterative, as in
    /// [`LinearMethod::Iterative`].
    ///
    /// The defaults (0 and 2 000) come from `cargo xtask bench-solvers`
    /// (docs/results/bench-solvers.md). ȳ blocks are M-matrices on which ILU(0)-BiCGSTAB
    /// converges in tens of iterations, several times faster than an LU from 2 000
    /// states up (9 000-state grid blocks: 0.23 s direct, 0.04 s iterative, uniform
    /// policy; ȳ alone at N = 100 went from 0.18 s to 0.07 s when the limit went from
    /// 20 000 to 2 000), and LU fill grows much faster than the block (10 GB at 540 000
    /// states). The price: dȳ/dθ's k forward columns share one LU but need k Krylov
    /// solves, so ȳ with dȳ/dθ got slower (0.20 s to 0.43 s at N = 100); the adjoint
    /// gradient needs one transposed solve whatever k is, and is the path to prefer.
    /// Discounted blocks are iterative at every size: the Q solve factorises once per
    /// (quasi-)Newton step, and with an LU per step the full evaluation took 3.8 ms on the
    /// paper's task and 3.1 s at N = 100, against 2.0 ms and 0.66 s with Krylov solves
    /// (GMRES preconditioned by the ILU(0) of a nearby M-matrix for the signed systems).
    #[default]
    Auto,
    /// faer sparse LU for every block.
    Direct,
    /// Iterative for every block: ILU(0)-preconditioned BiCGSTAB for nonnegative weights
    /// (discounted or ȳ blocks, forward or transposed: on the generated grids it beat
    /// Gauss–Seidel sweeps, Q with dQ/dθ 0.51 s against 0.78 s at N = 100 and 7.2 s
    /// against 9.1 s at N = 300);
    /// ILU(0)-preconditioned GMRES for signed weights (Newton, exact derivative), with the
    /// ILU(0) of a nearby M-matrix where the caller gives one. Where BiCGSTAB fails,
    /// GMRES; where GMRES fails, Jacobi (it converges wherever the softmax fixed point is
    /// stable, see `iterative::jacobi`).
    Iterative,
}

/// Settings of the linear solves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// How to solve the diagonal blocks.
    pub method: LinearMethod,
    /// Largest block of a discounted system (Q, dQ/dθ: α = γ < 1) solved directly by
    /// [`LinearMethod::Auto`].
    pub direct_max: usize,
    /// Largest block of an undiscounted system (ȳ, dȳ/dθ: α = 1) solved directly by
    /// [`LinearMethod::Auto`].
    pub direct_max_undiscounted: usize,
    /// Largest cost n·kl·(kl + ku) (flops, after a reverse Cuthill–McKee ordering) of a
    /// block that [`LinearMethod::Auto`] factorises as a band, before any other rule.
    #[serde(default = "default_band_max")]
    pub band_max: usize,
    /// Relative residual tolerance of the iterative solves: ‖b − Az‖∞ ≤ tol·‖b‖∞ for the
    /// forward solves (ȳ, dQ/dθ, dȳ/dθ); on the normwise backward error,
    /// ‖b − Aᵀz‖∞ ≤ tol·(‖b‖∞ + ‖Aᵀ‖∞‖z‖∞), for the transposed (adjoint) ones, whose
    /// solutions (expected numbers of visits for ȳ) can be far larger than their
    /// right-hand side. Inexact Newton steps use their own tolerance on ‖b‖∞.
    pub tol: f64,
    /// Iteration limit of one iterative block solve.
    pub max_iters: usize,
    /// Largest iterative block that is factorised by faer's sparse LU when its Krylov
    /// solves fail (outside inexact Newton steps); larger ones go on to Jacobi. An LU is
    /// exact whatever the conditioning: at N = 300 with θ = (3, 0.5, 0.2, 2, 1) the
    /// adjoint of ȳ, whose chain lingers for very long, defeated GMRES(30) and Jacobi
    /// (20 000 iterations each, then an error). While this fallback is available the
    /// Krylov attempts stop at [`LU_FALLBACK_KRYLOV_ITERS`] iterations, about the cost of
    /// the LU.
    #[serde(default = "default_lu_fallback_max")]
    pub lu_fallback_max: usize,
    /// Size from which work is shared out between two threads (rayon's pool, where it has
    /// two or more): the solves of ȳ and of its adjoint side by side
    /// (`Evaluator::y_bar_and_adjoint`) in a system of at least this many states, and
    /// the independent blocks of a level of the Q system (the DFA's branches: at N = 300
    /// two 81 000-state blocks) where at least two have this many. The results do not
    /// depend on it, bit for bit; `usize::MAX` keeps everything on one thread.
    #[serde(default = "default_parallel_min_states")]
    pub parallel_min_states: usize,
    /// Level of fill k of the ILU(k) preconditioner of the iterative blocks of a
    /// discounted system (Q, dQ/dθ, φ). 0: ILU(0), the pattern of the block; ILU(1) made
    /// no difference to the Q solve at N = 300 (1.65–1.80 s either way, 95 against 98
    /// steps) and costs memory.
    #[serde(default)]
    pub ilu_fill: usize,
    /// The same for an undiscounted system (ȳ, dȳ/dθ, ψ): 1. Their blocks' chains escape
    /// slowly, and the Krylov solves of ψ were the longest of a full evaluation. At
    /// N = 300, alternating with ILU(0) in one build (`cargo xtask bench-solvers --one 300`
    /// and `--no-ilu-fill`, two runs each): the cold full evaluation 2.46 and 2.28 s
    /// against 3.04 and 2.92 s, the warm one 2.00 and 1.73 s against 2.38 and 2.12 s, ȳ
    /// alone 0.25 s against 0.32–0.37 s, ȳ with dȳ/dθ 1.43 s against 1.89–2.47 s; the
    /// peak 1287 MB against 1205–1218 MB.
    #[serde(default = "default_ilu_fill_undiscounted")]
    pub ilu_fill_undiscounted: usize,
}

fn default_ilu_fill_undiscounted() -> usize {
    1
}

/// 20 000 states: handing work to a pool thread was seen to take 1–4 ms on this
/// project's 2-core virtual machine (the idle core has to be woken), against about
/// 100 µs for ȳ and its adjoint on the paper's task and 0.1–0.9 s for an 81 000-state
/// block at N = 300.
fn default_parallel_min_states() -> usize {
    20_000
}

/// Iteration limit of a Krylov attempt on a block that has the LU fallback: on an
/// 81 000-state block at N = 300, 500 GMRES(30) iterations take about 2 s and the LU
/// about 1.5 s (the transposed ȳ blocks of the benchmark's θ take up to 269).
pub const LU_FALLBACK_KRYLOV_ITERS: usize = 500;

/// 150 000 states: faer's LU of an 81 000-state grid block takes about 1.5 s and well
/// under 2 GB here; fill grows faster than the block.
fn default_lu_fallback_max() -> usize {
    150_000
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: LinearMethod::Auto,
            direct_max: 0,
            direct_max_undiscounted: 2_000,
            band_max: default_band_max(),
            tol: 1e-10,
            max_iters: 20_000,
            lu_fallback_max: default_lu_fallback_max(),
            parallel_min_states: default_parallel_min_states(),
            ilu_fill: 0,
            ilu_fill_undiscounted: default_ilu_fill_undiscounted(),
        }
    }
}

/// 10⁶ flops: a band LU of about a third of a millisecond here. The paper's blocks (about
/// 100 states, band about 10) cost about 2·10⁴; a 2 000-state block of the N = 50 grid
/// about 10⁷, where the Krylov solves are cheaper.
fn default_band_max() -> usize {
    1_000_000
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
}

enum Kind {
    Scalar,
    Band(Box<crate::band::BandLu>),
    Direct(Box<Direct>),
    Iterative(Box<iterative::BlockMatrix>),
}

struct Direct {
    pattern: SymbolicSparseColMat<usize>,
    /// For each CSR entry of the block's rows whose column is in the block: its CSC slot.
    csc_slot: Vec<usize>,
    vals: Vec<f64>,
    symbolic: Option<SymbolicLu<usize>>,
    lu: Option<Lu<usize, f64>>,
}

impl Direct {
    /// The numeric LU of (I − αP_x)_bb, whose entries −αp come in the order of the block's
    /// pattern (`values`) with 1 added at the positions `diag_at`; the symbolic analysis
    /// is made on the first call and reused.
    fn factor(
        &mut self,
        values: impl Iterator<Item = f64>,
        diag_at: &[u32],
        nb: usize,
    ) -> Result<(), SolverError> {
        if self.symbolic.is_none() {
            self.symbolic = Some(symbolic_lu(&self.pattern)?);
        }
        let symbolic = self.symbolic.as_ref().expect("symbolic analysis was just made");
        let lu = numeric_lu(
            &self.pattern,
            &self.csc_slot,
            symbolic,
            &mut self.vals,
            values,
            diag_at,
            nb,
        )?;
        self.lu = Some(lu);
        Ok(())
    }
}

fn symbolic_lu(pattern: &SymbolicSparseColMat<usize>) -> Result<SymbolicLu<usize>, SolverError> {
    SymbolicLu::try_new(pattern.as_ref())
        .map_err(|e| SolverError::Internal(format!("symbolic LU failed: {e:?}")))
}

/// The numeric LU of (I − αP_x)_bb, whose entries −αp come in the order of the block's
/// pattern (`values`, put in `vals` at `csc_slot`) with 1 added at the positions
/// `diag_at`.
fn numeric_lu(
    pattern: &SymbolicSparseColMat<usize>,
    csc_slot: &[usize],
    symbolic: &SymbolicLu<usize>,
    vals: &mut [f64],
    values: impl Iterator<Item = f64>,
    diag_at: &[u32],
    nb: usize,
) -> Result<Lu<usize, f64>, SolverError> {
    for (k, a) in values.enumerate() {
        vals[csc_slot[k]] = a;
    }
    for &k in diag_at {
        vals[csc_slot[k as usize]] += 1.0;
    }
    let mat = SparseColMatRef::new(pattern.as_ref(), vals);
    Lu::try_new_with_symbolic(symbolic.clone(), mat)
        .map_err(|e| SolverError::Singular { what: format!("block of {nb} states (LU: {e:?})") })
}

struct Block {
    range: Range<usize>,
    kind: Kind,
    /// For the factorised kinds (band, sparse LU): the CSR entries of the block's own
    /// pattern in row order, and which of them are diagonal, so that a factorisation
    /// reads I − αP_x without searching the rows.
    entries: Vec<u32>,
    diag_at: Vec<u32>,
    /// The sparse LU an iterative block falls back to (see [`Fallback`]).
    lu_fallback: std::sync::OnceLock<Box<Fallback>>,
}

impl Block {
    /// A stand-in for a block moved out by [`StateSystem::detach`]: its range and nothing
    /// to solve with.
    fn placeholder(&self) -> Block {
        Block {
            range: self.range.clone(),
            kind: Kind::Scalar,
            entries: Vec::new(),
            diag_at: Vec::new(),
            lu_fallback: Default::default(),
        }
    }
}

/// The power of two nearest to `x` > 0 (1 for 0 or a non-finite `x`), within the normal
/// range: dividing by it is exact.
fn pow2_near(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        2f64.powi((x.log2().round() as i32).clamp(-1000, 1000))
    } else {
        1.0
    }
}

/// Columns `cols` of `zb` (a block's `nb` unknowns per column, column-major) solved in
/// place with the LU factors `lu`.
fn lu_solve_columns(
    lu: &Lu<usize, f64>,
    zb: &mut [f64],
    nb: usize,
    cols: Range<usize>,
    transpose: bool,
) -> Result<(), SolverError> {
    let rhs = &mut zb[cols.start * nb..cols.end * nb];
    let k = cols.len();
    let mat = MatMut::from_column_major_slice_mut(rhs, nb, k);
    if transpose {
        lu.solve_transpose_in_place_with_conj(Conj::No, mat);
    } else {
        lu.solve_in_place_with_conj(Conj::No, mat);
    }
    if rhs.iter().any(|v| !v.is_finite()) {
        return Err(SolverError::Singular {
            what: format!("block of {nb} states (the LU solve gave non-finite values)"),
        });
    }
    Ok(())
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
    /// Values of P_x' for the ILU(0) preconditioner of the iterative blocks, when set
    /// apart from P_x by [`StateSystem::set_weights_preconditioned`].
    p_prec: Option<Vec<f64>>,
    diag: Arc<Vec<usize>>,
    /// Slot in `p` of each MDP transition, `NONE` when its source or target is inactive.
    trans_slot: Arc<Vec<u32>>,
    blocks: Vec<Block>,
    /// The blocks level by level of the condensation, each level's in solve order: a
    /// block's level is 0 when it has no entries outside itself, otherwise one more than
    /// the highest level among the blocks its rows reach ([`StateSystem::block_levels`]).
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
    stop: iterative::Stop,
    stats: SystemStats,
    /// Scratch vectors of the iterative solves, kept between them; a second set for the
    /// transposed solve of [`StateSystem::solve_both`], which runs beside a forward one.
    scratch: Scratch,
    scratch_t: Scratch,
    /// Scratch sets for the second thread of a split level ([`StateSystem::sweep`]).
    spare: std::sync::Mutex<Vec<Scratch>>,
}

/// The vectors one iterative solve works in, kept from one solve to the next: the Krylov
/// solvers' own, and the block solve's right-hand side, scaled copy, start and iterate.
#[derive(Default)]
struct Scratch {
    work: iterative::Workspace,
    vecs: iterative::Workspace,
}

/// Calls a block sweep makes around each level of the condensation
/// ([`StateSystem::solve_transpose_staged`], [`StateSystem::solve_both_then`]); `level`
/// lists the level's blocks, `z` is the sweep's vector (one column).
pub(crate) trait LevelHooks {
    /// Before the level's blocks are solved: may add to their right-hand sides.
    fn before(
        &mut self,
        _sys: &StateSystem,
        _level: &[usize],
        _z: &mut [f64],
    ) -> Result<(), SolverError> {
        Ok(())
    }

    /// After the level is solved (and, transposed, pushed into the lower blocks): its
    /// entries of `z` are final.
    fn after(&mut self, _sys: &StateSystem, _level: &[usize], _z: &[f64]) {}
}

struct NoHooks;

impl LevelHooks for NoHooks {}

/// A closure as the `after` hook.
struct Reporting<F>(F);

impl<F: FnMut(&StateSystem, &[usize], &[f64])> LevelHooks for Reporting<F> {
    fn after(&mut self, sys: &StateSystem, level: &[usize], z: &[f64]) {
        (self.0)(sys, level, z)
    }
}

/// What a solve adds to [`SystemStats`], counted apart where solves run side by side.
#[derive(Default)]
struct Counts {
    iterations: usize,
    max_residual: f64,
    fallbacks: usize,
    factorizations: usize,
}

impl Counts {
    fn merge(&mut self, c: Counts) {
        self.iterations += c.iterations;
        self.max_residual = self.max_residual.max(c.max_residual);
        self.fallbacks += c.fallbacks;
        self.factorizations += c.factorizations;
    }
}

/// The sparse LU an iterative block falls back to where its Krylov solves fail: the
/// block's pattern as a column matrix, its symbolic analysis, and where the block's
/// entries of I − αP_x come from; made on the first failure and kept (behind a
/// `OnceLock`, so that a solve by shared reference can make it), the numeric factors made
/// per solve and dropped.
struct Fallback {
    pattern: SymbolicSparseColMat<usize>,
    csc_slot: Vec<usize>,
    symbolic: SymbolicLu<usize>,
    /// The CSR entries of the block's own pattern in row order, and which are diagonal.
    entries: Vec<u32>,
    diag_at: Vec<u32>,
}

impl StateSystem {
    /// Builds the structure for the states where `active` holds.
    pub(crate) fn new(
        mdp: &Mdp,
        active: &[bool],
        alpha: f64,
        opts: &SolverOptions,
    ) -> Result<Self, SolverError> {
        let n_states = mdp.n_states();
        let active_states: Vec<usize> = (0..n_states).filter(|&s| active[s]).collect();
        let n = active_states.len();
        let mut tmp_pos = vec![NONE; n_states];
        for (i, &s) in active_states.iter().enumerate() {
            tmp_pos[s] = i as u32;
        }
        // The active subgraph, for the strongly connected components.
        let mut g: DiGraph<(), (), u32> = DiGraph::with_capacity(n, mdp.n_transitions());
        for _ in 0..n {
            g.add_node(());
        }
        let mut mark = vec![NONE; n];
        for (i, &s) in active_states.iter().enumerate() {
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    let j = tmp_pos[t as usize];
                    if j != NONE && j as usize != i && mark[j as usize] != i as u32 {
                        mark[j as usize] = i as u32;
                        g.add_edge(NodeIndex::new(i), NodeIndex::new(j as usize), ());
                    }
                }
            }
        }
        let mut sccs = petgraph::algo::kosaraju_scc(&g);
        drop(g);
        // Renumber block by block; blocks must come sinks first. Check, and reverse if the
        // components came the other way round.
        let mut order = Self::block_order(&sccs, n);
        if !Self::is_lower(mdp, &active_states, &tmp_pos, &order) {
            sccs.reverse();
            order = Self::block_order(&sccs, n);
            if !Self::is_lower(mdp, &active_states, &tmp_pos, &order) {
                return Err(SolverError::Internal(
                    "strongly connected components are not in topological order".into(),
                ));
            }
        }
        let (block_of, ranges) = order;
        let mut state_of = vec![0u32; n];
        let mut pos_of = vec![NONE; n_states];
        let mut next: Vec<usize> = ranges.iter().map(|r| r.start).collect();
        // Within a block, keep the MDP's own order (good locality on grids).
        for (i, &s) in active_states.iter().enumerate() {
            let b = block_of[i];
            let p = next[b];
            next[b] += 1;
            state_of[p] = s as u32;
            pos_of[s] = p as u32;
        }
        // Compressed rows of P over active indices, columns sorted, diagonal explicit.
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0);
        let mut col: Vec<u32> = Vec::new();
        let mut diag = Vec::with_capacity(n);
        let mut trans_slot = vec![NONE; mdp.n_transitions()];
        let mut slot_of = vec![NONE; n];
        for p in 0..n {
            let s = state_of[p] as usize;
            let start = col.len();
            let mut cols_here: Vec<u32> = vec![p as u32];
            for r in mdp.rows(s) {
                for &t in mdp.transitions(r).0 {
                    let j = pos_of[t as usize];
                    if j != NONE && j as usize != p {
                        cols_here.push(j);
                    }
                }
            }
            cols_here.sort_unstable();
            cols_here.dedup();
            for (k, &j) in cols_here.iter().enumerate() {
                slot_of[j as usize] = (start + k) as u32;
            }
            diag.push(
                start
                    + cols_here.binary_search(&(p as u32)).map_err(|_| {
                        SolverError::Internal("diagonal entry missing from the pattern".into())
                    })?,
            );
            col.extend_from_slice(&cols_here);
            let row_ptr_mdp = mdp.row_ptr();
            for r in mdp.rows(s) {
                for t in row_ptr_mdp[r]..row_ptr_mdp[r + 1] {
                    let j = pos_of[mdp.cols()[t] as usize];
                    if j != NONE {
                        trans_slot[t] = slot_of[j as usize];
                    }
                }
            }
            row_ptr.push(col.len());
        }
        let nnz = col.len();
        let mut sys = Self {
            alpha,
            opts: opts.clone(),
            state_of: Arc::new(state_of),
            row_ptr: Arc::new(row_ptr),
            col: Arc::new(col),
            p: vec![0.0; nnz],
            p_prec: None,
            diag: Arc::new(diag),
            trans_slot: Arc::new(trans_slot),
            blocks: Vec::new(),
            by_level: Default::default(),
            exact: false,
            nonneg: true,
            tol: opts.tol,
            max_iters: opts.max_iters,
            stop: iterative::Stop::Backward,
            stats: SystemStats { n, nnz, n_blocks: ranges.len(), ..Default::default() },
            scratch: Default::default(),
            scratch_t: Default::default(),
            spare: Default::default(),
        };
        for range in ranges {
            let size = range.len();
            sys.stats.largest_block = sys.stats.largest_block.max(size);
            let direct = match opts.method {
                LinearMethod::Direct => true,
                LinearMethod::Iterative => false,
                LinearMethod::Auto if alpha < 1.0 => size <= opts.direct_max,
                LinearMethod::Auto => size <= opts.direct_max_undiscounted,
            };
            let band = (opts.method == LinearMethod::Auto && size > 1)
                .then(|| sys.band_pattern(&range))
                .flatten();
            let kind = if size == 1 {
                Kind::Scalar
            } else if let Some(b) = band {
                sys.stats.n_band += 1;
                Kind::Band(Box::new(b))
            } else if direct {
                sys.stats.n_direct += 1;
                Kind::Direct(Box::new(sys.direct_pattern(&range)?))
            } else {
                sys.stats.n_iterative += 1;
                let fill = if alpha == 1.0 { opts.ilu_fill_undiscounted } else { opts.ilu_fill };
                Kind::Iterative(Box::new(iterative::BlockMatrix::new(
                    range.clone(),
                    &sys.row_ptr,
                    &sys.col,
                    fill,
                )))
            };
            let (entries, diag_at) = if matches!(kind, Kind::Band(_) | Kind::Direct(_)) {
                sys.block_entries(&range)
            } else {
                Default::default()
            };
            sys.blocks.push(Block {
                range,
                kind,
                entries,
                diag_at,
                lu_fallback: Default::default(),
            });
        }
        sys.exact = !sys.blocks.iter().any(|b| matches!(b.kind, Kind::Iterative(_)));
        let level = sys.block_levels();
        let n_levels = level.iter().max().map_or(0, |&l| l as usize + 1);
        let mut by_level = vec![Vec::new(); n_levels];
        for (b, &l) in level.iter().enumerate() {
            by_level[l as usize].push(b);
        }
        sys.by_level = Arc::new(by_level);
        Ok(sys)
    }

    /// The level of each block (see `by_level`): the blocks come in solve order, so
    /// the blocks a row reaches outside its own are earlier ones, their levels known.
    fn block_levels(&self) -> Vec<u32> {
        let mut block_of = vec![0u32; self.n()];
        for (b, block) in self.blocks.iter().enumerate() {
            block_of[block.range.clone()].iter_mut().for_each(|x| *x = b as u32);
        }
        let mut level = vec![0u32; self.blocks.len()];
        for (b, block) in self.blocks.iter().enumerate() {
            let entries = self.row_ptr[block.range.start]..self.row_ptr[block.range.end];
            level[b] = entries
                .map(|e| block_of[self.col[e] as usize] as usize)
                .filter(|&b2| b2 != b)
                .map(|b2| level[b2] + 1)
                .max()
                .unwrap_or(0);
        }
        level
    }

    /// The blocks level by level (each level's in solve order): a solve may take the
    /// blocks of one level in any order, or at once.
    pub(crate) fn levels(&self) -> Arc<Vec<Vec<usize>>> {
        Arc::clone(&self.by_level)
    }

    /// The blocks of `level` (from [`StateSystem::levels`]) to solve on a second thread
    /// while this one solves the rest: none unless rayon has two threads and the level
    /// has at least two blocks of [`SolverOptions::parallel_min_states`] states; then the
    /// large blocks,
    /// largest first, each to the thread with less work so far (the small ones stay
    /// here), and the second thread's share.
    pub(crate) fn split_level(&self, level: &[usize]) -> Vec<usize> {
        let size = |b: usize| self.blocks[b].range.len();
        let min = self.opts.parallel_min_states;
        let mut large: Vec<usize> = level.iter().copied().filter(|&b| size(b) >= min).collect();
        if large.len() < 2 || rayon::current_num_threads() < 2 {
            return Vec::new();
        }
        large.sort_by_key(|&b| (std::cmp::Reverse(size(b)), b));
        let mut here: usize = level.iter().filter(|&&b| size(b) < min).map(|&b| size(b)).sum();
        let (mut there, mut there_load) = (Vec::new(), 0);
        for b in large {
            if there_load < here {
                there.push(b);
                there_load += size(b);
            } else {
                here += size(b);
            }
        }
        there.sort_unstable();
        there
    }

    /// A copy of the system for solving the diagonal blocks `blocks` (of one level) on
    /// another thread while this one solves others: the pattern is shared, the values of
    /// P_x and P_x' copied, the blocks' factors moved into the copy (this system keeps
    /// placeholders for them until [`StateSystem::attach`]), the statistics zero, and the
    /// copy works in the scratch vectors kept for it.
    pub(crate) fn detach(&mut self, blocks: &[usize]) -> StateSystem {
        let mut moved: Vec<Block> = self.blocks.iter().map(Block::placeholder).collect();
        for &b in blocks {
            std::mem::swap(&mut moved[b], &mut self.blocks[b]);
        }
        StateSystem {
            alpha: self.alpha,
            opts: self.opts.clone(),
            state_of: Arc::clone(&self.state_of),
            row_ptr: Arc::clone(&self.row_ptr),
            col: Arc::clone(&self.col),
            p: self.p.clone(),
            p_prec: self.p_prec.clone(),
            diag: Arc::clone(&self.diag),
            trans_slot: Arc::clone(&self.trans_slot),
            blocks: moved,
            by_level: Arc::clone(&self.by_level),
            exact: self.exact,
            nonneg: self.nonneg,
            tol: self.tol,
            max_iters: self.max_iters,
            stop: self.stop,
            stats: SystemStats::default(),
            scratch: std::mem::take(&mut self.scratch_t),
            scratch_t: Default::default(),
            spare: Default::default(),
        }
    }

    /// Takes back from a copy made by [`StateSystem::detach`] the blocks `blocks`: their
    /// factors, the values of P_x and P_x' on their rows, and the statistics of their
    /// solves.
    pub(crate) fn attach(&mut self, mut copy: StateSystem, blocks: &[usize]) {
        for &b in blocks {
            std::mem::swap(&mut self.blocks[b], &mut copy.blocks[b]);
            let range = self.blocks[b].range.clone();
            let slots = self.row_ptr[range.start]..self.row_ptr[range.end];
            self.p[slots.clone()].copy_from_slice(&copy.p[slots.clone()]);
            if let (Some(mine), Some(theirs)) = (self.p_prec.as_mut(), copy.p_prec.as_ref()) {
                mine[slots.clone()].copy_from_slice(&theirs[slots]);
            }
        }
        let c = copy.stats;
        self.add(Counts {
            iterations: c.iterations,
            max_residual: c.max_residual,
            fallbacks: c.n_fallbacks,
            factorizations: c.n_factorizations,
        });
        self.scratch_t = copy.scratch;
    }

    fn block_order(sccs: &[Vec<NodeIndex<u32>>], n: usize) -> (Vec<usize>, Vec<Range<usize>>) {
        let mut block_of = vec![0usize; n];
        let mut ranges = Vec::with_capacity(sccs.len());
        let mut start = 0;
        for (b, c) in sccs.iter().enumerate() {
            for v in c {
                block_of[v.index()] = b;
            }
            ranges.push(start..start + c.len());
            start += c.len();
        }
        (block_of, ranges)
    }

    fn is_lower(
        mdp: &Mdp,
        active_states: &[usize],
        tmp_pos: &[u32],
        (block_of, _): &(Vec<usize>, Vec<Range<usize>>),
    ) -> bool {
        active_states.iter().enumerate().all(|(i, &s)| {
            mdp.rows(s).all(|r| {
                mdp.transitions(r).0.iter().all(|&t| {
                    let j = tmp_pos[t as usize];
                    j == NONE || block_of[j as usize] <= block_of[i]
                })
            })
        })
    }

    /// The CSR entries of the block `range`'s own pattern (columns in the block), in row
    /// order, and the positions among them of the diagonal entries.
    fn block_entries(&self, range: &Range<usize>) -> (Vec<u32>, Vec<u32>) {
        let (mut entries, mut diag_at) = (Vec::new(), Vec::new());
        for i in range.clone() {
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[e] as usize;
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

    /// The band structure of a block when its band LU costs at most `opts.band_max`.
    fn band_pattern(&self, range: &Range<usize>) -> Option<crate::band::BandLu> {
        let b0 = range.start;
        let nb = range.len();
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
        // The cost is at least n.
        if nb > self.opts.band_max {
            return None;
        }
        // Reverse Cuthill–McKee, or the block's own order where that is narrower (on the
        // paper's task it is for three of the five blocks).
        let rcm = crate::band::rcm_order(nb, &row_ptr, &col);
        let natural: Vec<usize> = (0..nb).collect();
        let (cost, order) = [rcm, natural]
            .into_iter()
            .map(|o| (crate::band::BandLu::cost(nb, &row_ptr, &col, &o), o))
            .min_by_key(|(c, _)| *c)?;
        (cost <= self.opts.band_max).then(|| crate::band::BandLu::new(nb, &row_ptr, &col, &order))
    }

    fn direct_pattern(&self, range: &Range<usize>) -> Result<Direct, SolverError> {
        let b0 = range.start;
        let nb = range.len();
        let mut count = vec![0usize; nb + 1];
        for i in range.clone() {
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[e] as usize;
                if j >= b0 {
                    count[j - b0 + 1] += 1;
                }
            }
        }
        for c in 0..nb {
            count[c + 1] += count[c];
        }
        let col_ptr = count.clone();
        let mut fill = count;
        let total = col_ptr[nb];
        let mut row_idx = vec![0usize; total];
        let mut csc_slot = Vec::with_capacity(total);
        for i in range.clone() {
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                let j = self.col[e] as usize;
                if j >= b0 {
                    let c = j - b0;
                    row_idx[fill[c]] = i - b0;
                    csc_slot.push(fill[c]);
                    fill[c] += 1;
                }
            }
        }
        // Rows are visited in increasing order, so every column's row indices are sorted.
        let pattern = SymbolicSparseColMat::new_checked(nb, nb, col_ptr, None, row_idx);
        Ok(Direct { pattern, csc_slot, vals: vec![0.0; total], symbolic: None, lu: None })
    }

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
            Some(_) => iterative::Stop::Rhs,
            None => iterative::Stop::Backward,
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

    /// Statistics so far.
    pub(crate) fn stats(&self) -> &SystemStats {
        &self.stats
    }

    /// P_x for per-row weights `x` into `out` (same pattern as `self.p`) on the rows of
    /// the active indices `range`; whether x ≥ 0 there.
    fn assemble(&self, mdp: &Mdp, x: &[f64], out: &mut [f64], range: Range<usize>) -> bool {
        out[self.row_ptr[range.start]..self.row_ptr[range.end]].iter_mut().for_each(|v| *v = 0.0);
        let mut nonneg = true;
        let row_ptr = mdp.row_ptr();
        let probs = mdp.probs();
        for &s in &self.state_of[range] {
            for r in mdp.rows(s as usize) {
                let xr = x[r];
                if xr < 0.0 {
                    nonneg = false;
                }
                for t in row_ptr[r]..row_ptr[r + 1] {
                    let slot = self.trans_slot[t];
                    if slot != NONE {
                        out[slot as usize] += xr * probs[t];
                    }
                }
            }
        }
        nonneg
    }

    /// Sets P_x from per-row weights `x` and factorises the direct blocks.
    pub(crate) fn set_weights(&mut self, mdp: &Mdp, x: &[f64]) -> Result<(), SolverError> {
        self.set_weights_preconditioned(mdp, x, None)
    }

    /// As [`StateSystem::set_weights`], with the ILU(0) preconditioners of the iterative
    /// blocks made from other weights `x_prec` when given: for a signed x (Newton's
    /// Jacobian, the exact derivative) a nonnegative x_prec close to it makes I − αP_x'
    /// an M-matrix, whose ILU(0) is stable and makes a good preconditioner for GMRES on
    /// I − αP_x (the ILU(0) of the signed matrix itself was seen to be useless on the
    /// generated grids from N = 100). Direct blocks are factorised exactly from x.
    pub(crate) fn set_weights_preconditioned(
        &mut self,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        let prec_wanted = !self.all_exact();
        self.load_weights(mdp, x, x_prec.filter(|_| prec_wanted), 0..self.n());
        for bi in 0..self.blocks.len() {
            self.factor_block(bi, false)?;
        }
        Ok(())
    }

    /// Whether block `bi` is solved exactly (by a factorisation), not iteratively.
    pub(crate) fn block_is_exact(&self, bi: usize) -> bool {
        !matches!(self.blocks[bi].kind, Kind::Iterative(_))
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
    /// [`Mdp::probs`]), where its source and target are both active.
    pub(crate) fn transition_target(&self, t: usize) -> Option<usize> {
        let slot = self.trans_slot[t];
        (slot != NONE).then(|| self.col[slot as usize] as usize)
    }

    /// As [`StateSystem::set_weights_preconditioned`] for the rows of block `bi` only, which
    /// is factorised; for a nonlinear solve block by block (Q, where the blocks below are
    /// already final). The other blocks keep their values, so a whole-system solve needs
    /// [`StateSystem::set_weights`] again.
    pub(crate) fn set_block_weights(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        let iterative = matches!(self.blocks[bi].kind, Kind::Iterative(_));
        self.load_weights(mdp, x, x_prec.filter(|_| iterative), self.blocks[bi].range.clone());
        self.factor_block(bi, false)
    }

    /// As [`StateSystem::set_block_weights`], but an iterative block keeps the ILU(0)
    /// factors of its last refresh as its preconditioner (a direct block is factorised as
    /// usual): for a Newton step after an undamped one, where the iterate, and with it
    /// the M-matrix the factors come from, moved little. The ILU(0), the preconditioner's
    /// weights and their copy take about 5 ms a step on an 81 000-state block; the Q
    /// solve at N = 300 was 4–7% faster warm, at two θ, and no slower cold.
    pub(crate) fn set_block_weights_keeping_preconditioner(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
    ) -> Result<(), SolverError> {
        self.load_p(mdp, x, self.blocks[bi].range.clone());
        self.factor_block(bi, true)
    }

    /// P_x (and P_x' for the preconditioners, when `x_prec` is given) on the rows of the
    /// active indices `range`; records whether x ≥ 0 there.
    fn load_weights(&mut self, mdp: &Mdp, x: &[f64], x_prec: Option<&[f64]>, range: Range<usize>) {
        self.load_p(mdp, x, range.clone());
        self.p_prec = x_prec.map(|xp| {
            let mut pp = self.p_prec.take().unwrap_or_else(|| vec![0.0; self.p.len()]);
            self.assemble(mdp, xp, &mut pp, range);
            pp
        });
    }

    /// P_x on the rows of the active indices `range` (P_x' left as it is); records whether
    /// x ≥ 0 there.
    fn load_p(&mut self, mdp: &Mdp, x: &[f64], range: Range<usize>) {
        let mut p = std::mem::take(&mut self.p);
        self.nonneg = self.assemble(mdp, x, &mut p, range);
        self.p = p;
    }

    /// Sets P_x on the rows of block `bi` from the weights `x` (no factorisation) and
    /// approximates the solution of the diagonal block alone, (I − αP_x)_bb z_b = b_b, by
    /// Gauss–Seidel sweeps in the block's order, in place on the block's entries of `z`,
    /// from z_b = b_b; stops once a sweep changes no entry by more than `tol`·‖z_b‖∞.
    /// Returns whether that happened within `max_sweeps` sweeps; where not, `z` holds
    /// the right-hand side again. The block's factors (if any) are left as they were,
    /// and no longer match P_x.
    pub(crate) fn sweep_diagonal_block(
        &mut self,
        bi: usize,
        mdp: &Mdp,
        x: &[f64],
        z: &mut [f64],
        tol: f64,
        max_sweeps: usize,
    ) -> bool {
        let range = self.blocks[bi].range.clone();
        self.load_p(mdp, x, range.clone());
        let b0 = range.start;
        let alpha = self.alpha;
        let (row_ptr, col, p) = (&self.row_ptr, &self.col, &self.p);
        let b = z[range.clone()].to_vec();
        let inv_diag: Vec<f64> =
            range.clone().map(|i| 1.0 / (1.0 - alpha * p[self.diag[i]])).collect();
        let zb = &mut z[range.clone()];
        for _ in 0..max_sweeps {
            let (mut change, mut size): (f64, f64) = (0.0, 0.0);
            for i in range.clone() {
                let mut acc = b[i - b0];
                for e in row_ptr[i]..row_ptr[i + 1] {
                    let j = col[e] as usize;
                    if j >= b0 && j != i {
                        acc += alpha * p[e] * zb[j - b0];
                    }
                }
                let new = acc * inv_diag[i - b0];
                change = change.max((new - zb[i - b0]).abs());
                size = size.max(new.abs());
                zb[i - b0] = new;
            }
            if !(change.is_finite() && size.is_finite()) {
                break;
            }
            if change <= tol * size {
                return true;
            }
        }
        zb.copy_from_slice(&b);
        false
    }

    /// Solves the diagonal block `bi` alone, (I − αP_x)_bb z_b = b_b, in place on the
    /// block's entries of `z` (length n).
    pub(crate) fn solve_diagonal_block(
        &mut self,
        bi: usize,
        z: &mut [f64],
    ) -> Result<(), SolverError> {
        self.solve_block(bi, z, 1, false, None)
    }

    /// Refreshes or factorises block `bi` from the current values.
    /// `keep`: an iterative block keeps its ILU(0) factors.
    fn factor_block(&mut self, bi: usize, keep: bool) -> Result<(), SolverError> {
        let block = &mut self.blocks[bi];
        let range = block.range.clone();
        let (p, alpha) = (&self.p, self.alpha);
        // The entries of (I − αP_x)_bb in the order of the block's own pattern.
        let values = block.entries.iter().map(|&e| -alpha * p[e as usize]);
        match &mut block.kind {
            Kind::Scalar => {}
            // Refreshed (with its preconditioner, unless `keep`) on the next solve.
            Kind::Iterative(m) => m.mark_stale(keep),
            Kind::Band(lu) => {
                lu.clear();
                for (k, a) in values.enumerate() {
                    lu.add(k, a);
                }
                for &k in &block.diag_at {
                    lu.add(k as usize, 1.0);
                }
                lu.factorize().map_err(|at| SolverError::Singular {
                    what: format!(
                        "block of {} states (band LU: zero pivot at {at} of {})",
                        range.len(),
                        range.len()
                    ),
                })?;
                self.stats.n_factorizations += 1;
            }
            Kind::Direct(d) => {
                d.factor(values, &block.diag_at, range.len())?;
                self.stats.n_factorizations += 1;
            }
        }
        Ok(())
    }

    /// Solves (I − αP_x) Z = B in place for `k` columns stored column-major in `z`
    /// (`z.len() == n·k`).
    pub(crate) fn solve(&mut self, z: &mut [f64], k: usize) -> Result<(), SolverError> {
        self.solve_from(z, k, None)
    }

    /// [`StateSystem::solve`] where the iterative blocks of the first column may start
    /// from `guess` (`n` values, the solution of a nearby system: the last θ's), block by
    /// block where it leaves a smaller residual than the right-hand side does.
    pub(crate) fn solve_from(
        &mut self,
        z: &mut [f64],
        k: usize,
        guess: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        self.ready(false);
        self.sweep_counted(z, k, false, guess, &mut NoHooks)
    }

    /// Solves (I − αP_x)ᵀ Z = B in place (the adjoint system).
    pub(crate) fn solve_transpose(&mut self, z: &mut [f64], k: usize) -> Result<(), SolverError> {
        self.solve_transpose_from(z, k, None)
    }

    /// [`StateSystem::solve_transpose`] with a starting guess, as in
    /// [`StateSystem::solve_from`].
    pub(crate) fn solve_transpose_from(
        &mut self,
        z: &mut [f64],
        k: usize,
        guess: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        self.ready(true);
        self.sweep_counted(z, k, true, guess, &mut NoHooks)
    }

    /// [`StateSystem::sweep`] in the system's own scratch vectors, its counts added to
    /// the statistics.
    fn sweep_counted(
        &mut self,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        let mut sc = std::mem::take(&mut self.scratch);
        let mut counts = Counts::default();
        let out = self.sweep(z, k, transpose, guess, &mut sc, &mut counts, hooks);
        self.scratch = sc;
        self.add(counts);
        out
    }

    /// One forward solve (`z`, from `guess`) and one transposed solve (`zt`, from
    /// `guess_t`) of the current system, one column each, side by side on two threads
    /// (rayon's pool) when the system has at least
    /// [`SolverOptions::parallel_min_states`] states: the factors are shared, and each
    /// solve has its own scratch vectors. The results are those of
    /// [`StateSystem::solve_from`] and [`StateSystem::solve_transpose_from`], bit for bit,
    /// and so are the statistics. Where both fail, the forward solve's error is returned.
    pub(crate) fn solve_both(
        &mut self,
        z: &mut [f64],
        guess: Option<&[f64]>,
        zt: &mut [f64],
        guess_t: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        if self.n() < self.opts.parallel_min_states || rayon::current_num_threads() < 2 {
            let fwd = self.solve_from(z, 1, guess);
            let tr = self.solve_transpose_from(zt, 1, guess_t);
            return fwd.and(tr);
        }
        let (fwd, tr) = self.two_sweeps(|this, sc, sc_t, counts, counts_t| {
            rayon::join(
                || this.sweep(z, 1, false, guess, sc, counts, &mut NoHooks),
                || this.sweep(zt, 1, true, guess_t, sc_t, counts_t, &mut NoHooks),
            )
        });
        fwd.and(tr)
    }

    /// Runs `f` on the ready system (both ways) with the forward and the transposed
    /// scratch sets and counts of their own, then puts the scratch back and adds the
    /// counts.
    fn two_sweeps<R>(
        &mut self,
        f: impl FnOnce(&Self, &mut Scratch, &mut Scratch, &mut Counts, &mut Counts) -> R,
    ) -> R {
        self.ready(false);
        self.ready(true);
        let (mut sc, mut sc_t) =
            (std::mem::take(&mut self.scratch), std::mem::take(&mut self.scratch_t));
        let (mut counts, mut counts_t) = (Counts::default(), Counts::default());
        let out = f(self, &mut sc, &mut sc_t, &mut counts, &mut counts_t);
        (self.scratch, self.scratch_t) = (sc, sc_t);
        self.add(counts);
        self.add(counts_t);
        out
    }

    /// [`StateSystem::solve_both`], one column each, where the transposed solve reports
    /// each level as it is done (`after_t`, on its thread: the level's entries of `zt`
    /// are then final) and the forward solve's thread goes on with `then(self, z)` once
    /// `z` is solved; `after_t` is dropped as soon as the transposed solve ends, whether
    /// or not it succeeded, so a `then` that waits on what it sends is not left waiting.
    /// On two threads where [`StateSystem::solve_both`] would use them (the forward
    /// solve and `then` on a second, scoped, thread outside rayon's pool, so that `then`
    /// may block); otherwise the transposed solve first, then the forward one and `then`.
    /// The results are those of [`StateSystem::solve_both`], bit for bit, and so are the
    /// statistics; `then` runs only where the forward solve succeeded.
    pub(crate) fn solve_both_then<T: Send>(
        &mut self,
        (z, guess): (&mut [f64], Option<&[f64]>),
        (zt, guess_t): (&mut [f64], Option<&[f64]>),
        after_t: impl FnMut(&StateSystem, &[usize], &[f64]) + Send,
        then: impl FnOnce(&StateSystem, &[f64]) -> T + Send,
    ) -> (Result<(), SolverError>, Result<(), SolverError>, Option<T>) {
        let parallel =
            self.n() >= self.opts.parallel_min_states && rayon::current_num_threads() >= 2;
        let (tr, (fwd, next)) = self.two_sweeps(|this, sc, sc_t, counts, counts_t| {
            let mut reporting = Reporting(after_t);
            let transposed = move || {
                let out = this.sweep(zt, 1, true, guess_t, sc_t, counts_t, &mut reporting);
                drop(reporting);
                out
            };
            let forward = move || {
                let out = this.sweep(z, 1, false, guess, sc, counts, &mut NoHooks);
                let next = out.is_ok().then(|| then(this, z));
                (out, next)
            };
            if parallel {
                std::thread::scope(|scope| {
                    let other = scope.spawn(forward);
                    let tr = transposed();
                    (tr, other.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                })
            } else {
                let tr = transposed();
                (tr, forward())
            }
        });
        (fwd, tr, next)
    }

    /// Solves (I − αP_x)ᵀ z = b in place, one column, where `hooks` may add to the
    /// right-hand side of each level's blocks just before they are solved (the
    /// contributions of the levels above are in `z` by then) and see each level's
    /// solution as it is done.
    pub(crate) fn solve_transpose_staged(
        &mut self,
        z: &mut [f64],
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        self.ready(true);
        self.sweep_counted(z, 1, true, None, hooks)
    }

    /// The number of diagonal blocks.
    pub(crate) fn n_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// Brings every iterative block up to date for solves with A (or Aᵀ): the refresh
    /// its weights are due for, and the views of [`iterative::BlockMatrix::prepare`].
    fn ready(&mut self, transpose: bool) {
        for bi in 0..self.blocks.len() {
            self.ready_block(bi, transpose);
        }
    }

    /// [`StateSystem::ready`] for block `bi` alone.
    fn ready_block(&mut self, bi: usize, transpose: bool) {
        // The backward error for the adjoint solves only: forward solutions (ȳ, dQ/dθ,
        // dȳ/dθ) stay accurate relative to their right-hand side.
        let stop = if transpose { self.stop } else { iterative::Stop::Rhs };
        if let Kind::Iterative(m) = &mut self.blocks[bi].kind {
            if m.update(&self.p, self.p_prec.as_deref(), self.alpha) {
                self.stats.n_factorizations += 1;
            }
            m.prepare(transpose, stop);
        }
    }

    fn add(&mut self, c: Counts) {
        self.stats.iterations += c.iterations;
        self.stats.max_residual = self.stats.max_residual.max(c.max_residual);
        self.stats.n_fallbacks += c.fallbacks;
        self.stats.n_factorizations += c.factorizations;
    }

    /// The block sweep of a ready system, level by level of the condensation: upwards
    /// for a forward solve (each block's right-hand side first takes the solved lower
    /// blocks), downwards for a transposed one (each level's solutions then pushed into
    /// the lower blocks' right-hand sides, in a fixed order). The blocks of a level are
    /// independent; where [`StateSystem::split_level`] shares them out, two threads
    /// solve them (the second in a scratch set from `spare`). Whatever the threads, the
    /// same arithmetic; where blocks fail, the error of the first in solve order.
    /// `hooks` are called around each level ([`LevelHooks`]; [`NoHooks`] for none).
    #[allow(clippy::too_many_arguments)]
    fn sweep(
        &self,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
        hooks: &mut impl LevelHooks,
    ) -> Result<(), SolverError> {
        let n_levels = self.by_level.len();
        for step in 0..n_levels {
            let level = &self.by_level[if transpose { n_levels - 1 - step } else { step }];
            hooks.before(self, level, z)?;
            if !transpose {
                for &bi in level {
                    self.pull_lower(bi, z, k);
                }
            }
            let there = self.split_level(level);
            if there.is_empty() {
                for idx in 0..level.len() {
                    let bi = level[if transpose { level.len() - 1 - idx } else { idx }];
                    self.solve_block_at(bi, z, k, transpose, guess, sc, counts)?;
                }
            } else {
                self.solve_split(level, &there, z, k, transpose, guess, sc, counts)?;
            }
            if transpose {
                for &bi in level.iter().rev() {
                    self.push_lower(bi, z, k);
                }
            }
            hooks.after(self, level, z);
        }
        Ok(())
    }

    /// Block `bi` of a ready system in place in the `k` columns of `z` (its own entries
    /// of a single column are contiguous; several are gathered and put back).
    #[allow(clippy::too_many_arguments)]
    fn solve_block_at(
        &self,
        bi: usize,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let range = self.blocks[bi].range.clone();
        if k == 1 {
            return self.solve_block_in(bi, &mut z[range], 1, transpose, guess, sc, counts);
        }
        let mut zb = self.gather(&range, z, k);
        self.solve_block_in(bi, &mut zb, k, transpose, guess, sc, counts)?;
        self.scatter_block(&range, &zb, z, k);
        Ok(())
    }

    /// The blocks of `level` on two threads: those in `there` on the second, the others
    /// here, each thread's in solve order, on copies of their entries of `z`.
    #[allow(clippy::too_many_arguments)]
    fn solve_split(
        &self,
        level: &[usize],
        there: &[usize],
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let mut order: Vec<usize> = level.to_vec();
        if transpose {
            order.reverse();
        }
        let copies = |mine: bool| -> Vec<(usize, Vec<f64>)> {
            let z = &*z;
            order
                .iter()
                .filter(|b| there.contains(b) != mine)
                .map(|&bi| (bi, self.gather(&self.blocks[bi].range, z, k)))
                .collect()
        };
        let (mut here_z, mut there_z) = (copies(true), copies(false));
        let mut sc_b = self.spare.lock().map(|mut v| v.pop()).ok().flatten().unwrap_or_default();
        let mut counts_b = Counts::default();
        let run = |blocks: &mut [(usize, Vec<f64>)], sc: &mut Scratch, counts: &mut Counts| {
            for (bi, zb) in blocks.iter_mut() {
                self.solve_block_in(*bi, zb, k, transpose, guess, sc, counts)
                    .map_err(|e| (*bi, e))?;
            }
            Ok::<(), (usize, SolverError)>(())
        };
        let (a, b) = rayon::join(
            || run(&mut here_z, sc, counts),
            || run(&mut there_z, &mut sc_b, &mut counts_b),
        );
        if let Ok(mut spare) = self.spare.lock() {
            spare.push(sc_b);
        }
        counts.merge(counts_b);
        // The first failure in solve order, as one thread would have met it.
        let pos = |bi: usize| order.iter().position(|&b| b == bi).unwrap_or(usize::MAX);
        match (a, b) {
            (Err((x, e)), Err((y, _))) if pos(x) < pos(y) => return Err(e),
            (_, Err((_, e))) | (Err((_, e)), Ok(())) => return Err(e),
            (Ok(()), Ok(())) => {}
        }
        for (bi, zb) in here_z.iter().chain(&there_z) {
            self.scatter_block(&self.blocks[*bi].range, zb, z, k);
        }
        Ok(())
    }

    /// The `k` columns of `z` on the active indices `range`, block-local and
    /// column-major.
    fn gather(&self, range: &Range<usize>, z: &[f64], k: usize) -> Vec<f64> {
        let n = self.n();
        (0..k).flat_map(|c| z[c * n + range.start..c * n + range.end].iter().copied()).collect()
    }

    /// Puts back what [`StateSystem::gather`] took.
    fn scatter_block(&self, range: &Range<usize>, zb: &[f64], z: &mut [f64], k: usize) {
        let (n, nb) = (self.n(), range.len());
        for c in 0..k {
            z[c * n + range.start..c * n + range.end].copy_from_slice(&zb[c * nb..(c + 1) * nb]);
        }
    }

    /// Forward solve: moves the already solved lower blocks to block `bi`'s right-hand
    /// side.
    fn pull_lower(&self, bi: usize, z: &mut [f64], k: usize) {
        let n = self.n();
        let range = self.blocks[bi].range.clone();
        let b0 = range.start;
        for c in 0..k {
            let zc = &mut z[c * n..(c + 1) * n];
            for i in range.clone() {
                let mut acc = 0.0;
                for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col[e] as usize;
                    if j < b0 {
                        acc += self.p[e] * zc[j];
                    }
                }
                zc[i] += self.alpha * acc;
            }
        }
    }

    /// Transposed solve: pushes block `bi`'s solution into the right-hand sides of the
    /// lower blocks.
    fn push_lower(&self, bi: usize, z: &mut [f64], k: usize) {
        let n = self.n();
        let range = self.blocks[bi].range.clone();
        let b0 = range.start;
        for c in 0..k {
            let zc = &mut z[c * n..(c + 1) * n];
            for i in range.clone() {
                let zi = self.alpha * zc[i];
                for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                    let j = self.col[e] as usize;
                    if j < b0 {
                        zc[j] += self.p[e] * zi;
                    }
                }
            }
        }
    }

    /// One diagonal block in place (`z` of length n·k), made ready first.
    fn solve_block(
        &mut self,
        bi: usize,
        z: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        self.ready_block(bi, transpose);
        let mut sc = std::mem::take(&mut self.scratch);
        let mut counts = Counts::default();
        let out = self.solve_block_at(bi, z, k, transpose, guess, &mut sc, &mut counts);
        self.scratch = sc;
        self.add(counts);
        out
    }

    /// One diagonal block of a ready system in place in `zb`, its `k` columns
    /// (block-local, column-major), by shared reference (so that solves can run side by
    /// side), in `sc`, counting in `counts`.
    #[allow(clippy::too_many_arguments)]
    fn solve_block_in(
        &self,
        bi: usize,
        zb: &mut [f64],
        k: usize,
        transpose: bool,
        guess: Option<&[f64]>,
        sc: &mut Scratch,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let n = self.n();
        let range = self.blocks[bi].range.clone();
        let nb = range.len();
        match &self.blocks[bi].kind {
            Kind::Scalar => {
                let i = range.start;
                let a = 1.0 - self.alpha * self.p[self.diag[i]];
                if a.abs() < 1e-300 || !a.is_finite() {
                    return Err(SolverError::Singular {
                        what: format!("state {} (a closed class of one state)", self.state(i)),
                    });
                }
                zb.iter_mut().for_each(|v| *v /= a);
            }
            Kind::Band(lu) => {
                let mut buf = vec![0.0; nb];
                for c in 0..k {
                    let zc = &mut zb[c * nb..(c + 1) * nb];
                    for (local, &pos) in lu.pos.iter().enumerate() {
                        buf[pos as usize] = zc[local];
                    }
                    lu.solve(&mut buf, transpose);
                    if buf.iter().any(|v| !v.is_finite()) {
                        return Err(SolverError::Singular {
                            what: format!(
                                "block of {nb} states (the band LU gave non-finite values)"
                            ),
                        });
                    }
                    for (local, &pos) in lu.pos.iter().enumerate() {
                        zc[local] = buf[pos as usize];
                    }
                }
            }
            Kind::Direct(d) => {
                let lu = d.lu.as_ref().ok_or_else(|| {
                    SolverError::Internal("solve before the weights were set".into())
                })?;
                lu_solve_columns(lu, zb, nb, 0..k, transpose)?;
            }
            Kind::Iterative(m) => {
                let (tol, max_iters) = (self.tol, self.max_iters);
                // GMRES first for signed weights, where BiCGSTAB was seen to diverge, and
                // for the transposed ȳ blocks (α = 1), where BiCGSTAB took up to 867
                // iterations to GMRES's 186 at N = 300. Where the first method fails
                // (BiCGSTAB may break down for good), GMRES, which does not, then Jacobi,
                // which converges wherever the softmax fixed point is stable; each from the
                // right-hand side. Not inside an inexact Newton step (its own iteration
                // limit): there the caller has other steps to take and a slow fallback
                // would not pay.
                // Where the block may fall back to an LU, that replaces Jacobi, and the
                // Krylov attempts stop at about the LU's cost.
                let gmres_first = !self.nonneg || (transpose && self.alpha == 1.0);
                let chain: &[iterative::Solver] = if gmres_first {
                    &[iterative::gmres, iterative::jacobi]
                } else {
                    &[iterative::bicgstab, iterative::gmres, iterative::jacobi]
                };
                // Inside an inexact Newton step the stop rule is `Rhs` (set_tolerance(Some));
                // testing the iteration limit instead would take a user's max_iters equal
                // to the Newton steps' own limit for a Newton step.
                let fallbacks = self.stop == iterative::Stop::Backward;
                let lu_fallback = fallbacks && nb <= self.opts.lu_fallback_max;
                let (chain, max_iters) = match (fallbacks, lu_fallback) {
                    (false, _) => (&chain[..1], max_iters),
                    (true, true) => {
                        (&chain[..chain.len() - 1], max_iters.min(LU_FALLBACK_KRYLOV_ITERS))
                    }
                    (true, false) => (chain, max_iters),
                };
                // As prepared by `ready_block`.
                let stop = if transpose { self.stop } else { iterative::Stop::Rhs };
                // Vectors in the block matrix's level order (see `BlockMatrix`), kept
                // between solves like the solvers' own (allocated per solve, glibc
                // returned and re-faulted their pages: 2–3% of the N = 300 profile).
                let (rhs, rest) = sc.vecs.get(4 * nb).split_at_mut(nb);
                let (scaled, rest) = rest.split_at_mut(nb);
                let (start, rest) = rest.split_at_mut(nb);
                let x = &mut rest[..nb];
                for c in 0..k {
                    let zc = &mut zb[c * nb..(c + 1) * nb];
                    m.to_level_order(zc, rhs);
                    // The right-hand side is a fair start (A = I − αP is near I); the
                    // caller's guess where it is better.
                    start.copy_from_slice(rhs);
                    if let Some(g) = guess.filter(|g| c == 0 && g.len() == n) {
                        m.to_level_order(&g[range.clone()], x);
                        if m.residual_inf(rhs, x, transpose, scaled)
                            < m.residual_inf(rhs, rhs, transpose, scaled)
                        {
                            start.copy_from_slice(x);
                        }
                    }
                    // Solve for b/s and x/s, s a power of two near ‖b‖∞: exact, and the
                    // Krylov inner products stay representable. At N = 300 a dQ/dθ column
                    // had ‖b‖∞ = 1e-187 on a block, ‖b‖₂² underflowed to 0, and BiCGSTAB
                    // and GMRES failed (NaN) where the problem was easy. The stop rules
                    // are relative, so unchanged by s.
                    let s = pow2_near(rhs.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
                    scaled.iter_mut().zip(rhs.iter()).for_each(|(v, b)| *v = b / s);
                    start.iter_mut().for_each(|v| *v /= s);
                    let mut outcome = None;
                    for (attempt, solver) in chain.iter().enumerate() {
                        if attempt == 1 {
                            counts.fallbacks += 1;
                        }
                        x.copy_from_slice(start);
                        match solver(m, scaled, x, transpose, tol, max_iters, stop, &mut sc.work) {
                            Ok(st) => {
                                outcome = Some(Ok(st));
                                break;
                            }
                            Err(e @ SolverError::NotConverged { iterations, .. }) => {
                                counts.iterations += iterations;
                                outcome = Some(Err(e));
                            }
                            Err(e) => return Err(e),
                        }
                    }
                    let st = match outcome {
                        Some(Ok(st)) => st,
                        // This column (still the right-hand side in `zb`) and the ones
                        // after it, by a sparse LU.
                        Some(Err(_)) if lu_fallback => {
                            counts.fallbacks += 1;
                            return self.solve_block_by_lu(bi, zb, c, k, transpose, counts);
                        }
                        Some(Err(e)) => return Err(e),
                        None => {
                            return Err(SolverError::Internal("no iterative method to try".into()));
                        }
                    };
                    x.iter_mut().for_each(|v| *v *= s);
                    m.to_block_order(x, zc);
                    counts.iterations += st.iterations;
                    counts.max_residual = counts.max_residual.max(st.residual);
                }
            }
        }
        Ok(())
    }

    /// Columns `c0..k` of block `bi` (an iterative one) solved by faer's sparse LU of the
    /// block's current values: the fallback where Krylov methods failed. The pattern, the
    /// entry list and the symbolic analysis ([`Fallback`]) are made on the first failure
    /// and kept, the numeric factors dropped after the solve (the next fallback has other
    /// values, and they are the bulk of the memory). The right-hand sides are in `zb`
    /// (block-local, column-major).
    fn solve_block_by_lu(
        &self,
        bi: usize,
        zb: &mut [f64],
        c0: usize,
        k: usize,
        transpose: bool,
        counts: &mut Counts,
    ) -> Result<(), SolverError> {
        let block = &self.blocks[bi];
        let range = block.range.clone();
        let nb = range.len();
        let fb = match block.lu_fallback.get() {
            Some(fb) => fb,
            None => {
                let d = self.direct_pattern(&range)?;
                let symbolic = symbolic_lu(&d.pattern)?;
                let (entries, diag_at) = self.block_entries(&range);
                let fb = Fallback {
                    pattern: d.pattern,
                    csc_slot: d.csc_slot,
                    symbolic,
                    entries,
                    diag_at,
                };
                // Another thread may have made it meanwhile: the same, either is kept.
                let _ = block.lu_fallback.set(Box::new(fb));
                block.lu_fallback.get().expect("the fallback LU structure was just set")
            }
        };
        let (p, alpha) = (&self.p, self.alpha);
        let values = fb.entries.iter().map(|&e| -alpha * p[e as usize]);
        let mut vals = vec![0.0; fb.csc_slot.len()];
        let lu =
            numeric_lu(&fb.pattern, &fb.csc_slot, &fb.symbolic, &mut vals, values, &fb.diag_at, nb)
                .map_err(|e| match e {
                    SolverError::Singular { what } => SolverError::Singular {
                        what: format!("{what}, after the Krylov methods failed"),
                    },
                    e => e,
                })?;
        counts.factorizations += 1;
        lu_solve_columns(&lu, zb, nb, c0..k, transpose)
    }

    /// ‖B − (I − αP_x)Z‖∞ / max(‖B‖∞, 1e-300) for one column: the residual of a solve.
    pub(crate) fn residual(&self, z: &[f64], b: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 1e-300;
        for i in 0..self.n() {
            let mut az = z[i];
            for e in self.row_ptr[i]..self.row_ptr[i + 1] {
                az -= self.alpha * self.p[e] * z[self.col[e] as usize];
            }
            worst = worst.max((b[i] - az).abs());
            scale = scale.max(b[i].abs());
        }
        worst / scale
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mdp::{ActionId, MdpBuilder, StateId};

    /// A chain 0 → 1 → 2 → 0 (one block) plus 3 → 0 (a block of its own) and a terminal 4.
    fn small() -> Mdp {
        let mut b = MdpBuilder::new(vec!["a".into(), "b".into()]);
        for i in 0..5 {
            b.add_state(&format!("s{i}"), &[]);
        }
        let s = |i: u32| StateId(i);
        b.add_row(s(0), ActionId(0), &[(s(1), 0.5), (s(4), 0.5)]);
        b.add_row(s(0), ActionId(1), &[(s(0), 1.0)]);
        b.add_row(s(1), ActionId(0), &[(s(2), 1.0)]);
        b.add_row(s(2), ActionId(0), &[(s(0), 0.3), (s(2), 0.7)]);
        b.add_row(s(3), ActionId(0), &[(s(0), 0.2), (s(3), 0.8)]);
        b.set_terminal(s(4));
        b.set_initial(s(3));
        b.build().unwrap()
    }

    /// Which states of `mdp` are not terminal: the active set of the grid tests.
    fn non_terminal(mdp: &Mdp) -> Vec<bool> {
        (0..mdp.n_states()).map(|s| !mdp.is_terminal(s)).collect()
    }

    /// Policy-like weights on `mdp`'s rows (0.4, 0.3, 0.2, 0.1 in a scrambled order;
    /// on the grids the rows of a state sum to 1).
    fn policy_like(mdp: &Mdp) -> Vec<f64> {
        (0..mdp.n_rows()).map(|r| [0.4, 0.3, 0.2, 0.1][(r * 7 + r / 4) % 4]).collect()
    }

    #[test]
    fn block_solves_have_small_residuals_for_signed_weights() {
        let mdp = small();
        let active = vec![true, true, true, true, false];
        let x = vec![1.7, -0.7, 1.0, 1.0, 1.0];
        for method in [LinearMethod::Direct, LinearMethod::Iterative] {
            let opts = SolverOptions { method, ..Default::default() };
            let mut sys = StateSystem::new(&mdp, &active, 0.9, &opts).unwrap();
            assert_eq!(sys.stats().n_blocks, 2);
            sys.set_weights(&mdp, &x).unwrap();
            let b = vec![1.0, -2.0, 0.5, 3.0];
            let mut z = b.clone();
            sys.solve(&mut z, 1).unwrap();
            assert!(sys.residual(&z, &b) < 1e-12, "{method:?}: {}", sys.residual(&z, &b));
            // Transposed: check bᵀ z_forward = z_tᵀ b' identities via explicit Aᵀ.
            let mut zt = b.clone();
            sys.solve_transpose(&mut zt, 1).unwrap();
            let n = sys.n();
            let mut atz = zt.clone();
            for i in 0..n {
                for e in sys.row_ptr[i]..sys.row_ptr[i + 1] {
                    atz[sys.col[e] as usize] -= 0.9 * sys.p[e] * zt[i];
                }
            }
            for i in 0..n {
                assert!((atz[i] - b[i]).abs() < 1e-12, "{method:?} transposed row {i}");
            }
        }
    }

    /// An m×m grid, four deterministic moves (off the grid stays put), the last cell
    /// terminal: one strongly connected block of m² − 1 states.
    fn grid(m: usize) -> Mdp {
        let mut b = MdpBuilder::new(vec!["u".into(), "r".into(), "d".into(), "l".into()]);
        for i in 0..m * m {
            b.add_state(&format!("s{i}"), &[]);
        }
        for i in 0..m * m - 1 {
            let (r, c) = (i / m, i % m);
            let moves = [
                if r > 0 { i - m } else { i },
                if c + 1 < m { i + 1 } else { i },
                if r + 1 < m { i + m } else { i },
                if c > 0 { i - 1 } else { i },
            ];
            for (a, &t) in moves.iter().enumerate() {
                b.add_row(StateId(i as u32), ActionId(a as u32), &[(StateId(t as u32), 1.0)]);
            }
        }
        b.set_terminal(StateId((m * m - 1) as u32));
        b.set_initial(StateId(0));
        b.build().unwrap()
    }

    /// m×m grid layers: in the first, each of four moves reaches its neighbour (off the
    /// grid: stays) with 0.85 and the same cell of each of `lower` other layers with
    /// 0.15/`lower`; in those, the moves reach the neighbour with 0.95 and a terminal
    /// state with 0.05. Strongly connected blocks of m² states: the `lower` layers
    /// (independent, one level of the condensation) and the first above them.
    fn layers(m: usize, lower: usize) -> Mdp {
        let mut b = MdpBuilder::new(vec!["u".into(), "r".into(), "d".into(), "l".into()]);
        let cells = m * m;
        let stop = (1 + lower) * cells;
        for i in 0..=stop {
            b.add_state(&format!("s{i}"), &[]);
        }
        let moves = |i: usize| {
            let (r, c) = (i / m, i % m);
            [
                if r > 0 { i - m } else { i },
                if c + 1 < m { i + 1 } else { i },
                if r + 1 < m { i + m } else { i },
                if c > 0 { i - 1 } else { i },
            ]
        };
        let st = |i: usize| StateId(i as u32);
        for i in 0..cells {
            for (a, &t) in moves(i).iter().enumerate() {
                let mut row = vec![(st(t), 0.85)];
                row.extend((1..=lower).map(|l| (st(l * cells + i), 0.15 / lower as f64)));
                b.add_row(st(i), ActionId(a as u32), &row);
            }
        }
        for l in 1..=lower {
            for i in 0..cells {
                for (a, &t) in moves(i).iter().enumerate() {
                    let row = [(st(l * cells + t), 0.95), (st(stop), 0.05)];
                    b.add_row(st(l * cells + i), ActionId(a as u32), &row);
                }
            }
        }
        b.set_terminal(st(stop));
        b.set_initial(st(0));
        b.build().unwrap()
    }

    /// Shared out between two threads (`parallel_min_states` 1, a two-thread pool), the
    /// solves give the results and statistics of one thread, bit for bit: `solve_both`
    /// against a forward and a transposed solve one after the other, and sweeps whose
    /// level of two independent blocks is split, with one and three columns; undiscounted
    /// and discounted, from the right-hand side and from guesses, and where every
    /// iterative block falls back to its LU (an iteration limit of 1). The residuals of
    /// both directions are checked too.
    #[test]
    fn two_threads_solve_as_one() {
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        two.install(|| {
            for lower in [1, 2] {
                two_threads_case(lower);
            }
        });
    }

    fn two_threads_case(lower: usize) {
        let m = 40;
        let mdp = layers(m, lower);
        let active = non_terminal(&mdp);
        let mut u = crate::test_grid::uniform(7);
        let pi: Vec<f64> = (0..mdp.n_rows() / 4)
            .flat_map(|_| {
                let w: Vec<f64> = (0..4).map(|_| 0.05 + u()).collect();
                let z: f64 = w.iter().sum();
                w.into_iter().map(move |x| x / z)
            })
            .collect();
        let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        let seq = SolverOptions {
            method: LinearMethod::Iterative,
            parallel_min_states: usize::MAX,
            ..Default::default()
        };
        let starved = SolverOptions { max_iters: 1, ..seq.clone() };
        for (alpha, opts) in [(1.0, seq.clone()), (0.9, seq), (1.0, starved)] {
            let make = |opts: &SolverOptions| {
                let mut sys = StateSystem::new(&mdp, &active, alpha, opts).unwrap();
                sys.set_weights(&mdp, &pi).unwrap();
                sys
            };
            let mut one = make(&opts);
            let mut both = make(&SolverOptions { parallel_min_states: 1, ..opts.clone() });
            let n = one.n();
            assert_eq!(one.stats().n_iterative, 1 + lower, "{:?}", one.stats());
            let what = format!("{lower} lower layers, α = {alpha}, max_iters {}", opts.max_iters);
            let b: Vec<f64> = (0..3 * n).map(|_| u()).collect();
            let bt: Vec<f64> = (0..n).map(|_| u() - 0.5).collect();
            let guess: Vec<f64> = b[..n].iter().map(|x| 3.0 * x).collect();
            for g in [None, Some(guess.as_slice())] {
                let (mut z1, mut zt1) = (b[..n].to_vec(), bt.clone());
                one.solve_from(&mut z1, 1, g).unwrap();
                one.solve_transpose_from(&mut zt1, 1, g).unwrap();
                let (mut z2, mut zt2) = (b[..n].to_vec(), bt.clone());
                both.solve_both(&mut z2, g, &mut zt2, g).unwrap();
                assert!(same(&z1, &z2), "{what}, guess {}: forward", g.is_some());
                assert!(same(&zt1, &zt2), "{what}, guess {}: transposed", g.is_some());
                assert_eq!(one.stats(), both.stats(), "{what}");
                // And right: ‖b − Az‖∞ and ‖bᵗ − Aᵀzᵗ‖∞ relative to the right-hand side.
                assert!(one.residual(&z1, &b[..n]) < 1e-8, "{what}");
                let mut atz = zt2.clone();
                for i in 0..n {
                    for e in both.row_ptr[i]..both.row_ptr[i + 1] {
                        atz[both.col[e] as usize] -= alpha * both.p[e] * zt2[i];
                    }
                }
                let worst = atz.iter().zip(&bt).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(worst < 1e-8, "{what}, guess {}: transposed residual {worst}", g.is_some());
            }
            // Three columns each way.
            let (mut fwd, mut z2) = (b.clone(), b.clone());
            one.solve(&mut fwd, 3).unwrap();
            both.solve(&mut z2, 3).unwrap();
            assert!(same(&fwd, &z2), "{what}: three columns");
            let (mut z1, mut z2) = (b.clone(), b.clone());
            one.solve_transpose(&mut z1, 3).unwrap();
            both.solve_transpose(&mut z2, 3).unwrap();
            assert!(same(&z1, &z2), "{what}: three columns transposed");
            assert_eq!(one.stats(), both.stats(), "{what}");
            // A column of a three-column solve (gathered per block) is that column solved
            // alone (in place), where no LU solves several at once.
            for c in 0..3 {
                let mut zc = b[c * n..(c + 1) * n].to_vec();
                one.solve(&mut zc, 1).unwrap();
                assert!(same(&zc, &fwd[c * n..(c + 1) * n]) || opts.max_iters == 1, "{what}");
            }
            if opts.max_iters == 1 {
                assert!(both.stats().n_fallbacks >= 2 * (1 + lower), "{:?}", both.stats());
            }
        }
    }

    #[test]
    fn iterative_solves_are_invariant_to_the_scale_of_the_right_hand_side() {
        // ‖b‖₂² of the smallest right-hand side underflows; the solves must neither fail
        // nor fall back, forward or transposed, discounted or not.
        let m = 15;
        let mdp = grid(m);
        let active = non_terminal(&mdp);
        let pi = policy_like(&mdp);
        for alpha in [0.9, 1.0] {
            for transpose in [false, true] {
                let solve = |scale: f64| {
                    let opts =
                        SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
                    let mut sys = StateSystem::new(&mdp, &active, alpha, &opts).unwrap();
                    sys.set_weights(&mdp, &pi).unwrap();
                    let mut z: Vec<f64> =
                        (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1 * scale).collect();
                    if transpose {
                        sys.solve_transpose(&mut z, 1).unwrap();
                    } else {
                        sys.solve(&mut z, 1).unwrap();
                    }
                    assert_eq!(sys.stats().n_fallbacks, 0, "α {alpha} T {transpose} ×{scale}");
                    z
                };
                let unit = solve(1.0);
                for scale in [1e-170, 1e150] {
                    for (a, b) in unit.iter().zip(solve(scale)) {
                        assert!(
                            (a * scale - b).abs() <= 1e-12 * (a * scale).abs().max(1e-300),
                            "α {alpha} T {transpose} ×{scale}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_start_guess_changes_nothing_but_the_path() {
        // The iterative solves from the solution of a nearby system, and from garbage
        // (which the residual test rejects), agree with the LU, with ILU(0) and ILU(1).
        // With ILU(0) the nearby start saves iterations; ILU(1) solves this small grid so
        // quickly (forward: 13 iterations with the start and without, when this case was
        // added) that it need not, and must only not cost more.
        for fill in [0, 1] {
            start_guess_case(fill);
        }
    }

    fn start_guess_case(fill: usize) {
        let m = 15;
        let mdp = grid(m);
        let active = non_terminal(&mdp);
        let pi = policy_like(&mdp);
        let nearby: Vec<f64> =
            pi.iter().enumerate().map(|(r, p)| p + [1e-4, -1e-4, 0.0, 0.0][r % 4]).collect();
        for transpose in [false, true] {
            let solve = |method: LinearMethod, x: &[f64], guess: Option<&[f64]>| {
                let opts =
                    SolverOptions { method, ilu_fill_undiscounted: fill, ..Default::default() };
                let mut sys = StateSystem::new(&mdp, &active, 1.0, &opts).unwrap();
                sys.set_weights(&mdp, x).unwrap();
                let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
                if transpose {
                    sys.solve_transpose_from(&mut z, 1, guess).unwrap();
                } else {
                    sys.solve_from(&mut z, 1, guess).unwrap();
                }
                (z, sys.stats().iterations)
            };
            let (exact, _) = solve(LinearMethod::Direct, &pi, None);
            let (near, _) = solve(LinearMethod::Direct, &nearby, None);
            let (_, its_cold) = solve(LinearMethod::Iterative, &pi, None);
            let garbage: Vec<f64> = (0..exact.len()).map(|i| 1e6 * (i as f64).cos()).collect();
            for (guess, name) in [(&near, "nearby"), (&garbage, "garbage")] {
                let (z, its) = solve(LinearMethod::Iterative, &pi, Some(guess));
                // The solves stop at a residual (forward) or backward error (transposed)
                // of 1e-10; ‖(I − P)⁻¹‖ here is a few hundred, hence 1e-7 on the values.
                for (a, b) in exact.iter().zip(&z) {
                    assert!(
                        (a - b).abs() < 1e-7 * (1.0 + a.abs()),
                        "ILU({fill}) T {transpose} {name}: {a} vs {b}"
                    );
                }
                if name == "nearby" {
                    let fewer = if fill == 0 { its < its_cold } else { its <= its_cold };
                    assert!(fewer, "ILU({fill}) T {transpose}: {its} iterations, {its_cold} cold");
                }
            }
        }
    }

    #[test]
    fn ilu_krylov_and_band_blocks_agree_with_lu_forward_and_transposed_on_a_grid() {
        let m = 15;
        let mdp = grid(m);
        let active = non_terminal(&mdp);
        // Policy-like weights (rows of a state sum to 1), and signed w-like ones.
        let pi = policy_like(&mdp);
        let w: Vec<f64> =
            pi.iter().enumerate().map(|(r, p)| p * (1.0 + [0.6, -0.2, 0.1, -1.0][r % 4])).collect();
        for (alpha, x) in [(1.0, &pi), (0.9, &pi), (0.9, &w)] {
            let solve = |method: LinearMethod, transpose: bool| {
                let opts = SolverOptions { method, ..Default::default() };
                let mut sys = StateSystem::new(&mdp, &active, alpha, &opts).unwrap();
                assert_eq!(sys.stats().largest_block, m * m - 1);
                sys.set_weights(&mdp, x).unwrap();
                let mut z: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1).collect();
                if transpose {
                    sys.solve_transpose(&mut z, 1).unwrap();
                } else {
                    sys.solve(&mut z, 1).unwrap();
                }
                let st = sys.stats();
                (z, (st.n_direct, st.n_iterative, st.n_band))
            };
            for transpose in [false, true] {
                let (direct, kinds_direct) = solve(LinearMethod::Direct, transpose);
                let (iter, kinds_iter) = solve(LinearMethod::Iterative, transpose);
                // Auto makes the 224-state grid block a band LU (with pivoting for w).
                let (band, kinds_band) = solve(LinearMethod::Auto, transpose);
                assert_eq!(
                    (kinds_direct, kinds_iter, kinds_band),
                    ((1, 0, 0), (0, 1, 0), (0, 0, 1))
                );
                for (other, name) in [(&iter, "iterative"), (&band, "band")] {
                    for (a, b) in direct.iter().zip(other) {
                        assert!(
                            (a - b).abs() < 1e-9 * (1.0 + a.abs()),
                            "α {alpha} T {transpose} {name}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    /// The Gauss–Seidel sweeps of the quasi-Newton steps on a band block: with a tight
    /// tolerance they reach the band LU's solution; with too few sweeps they report it
    /// and leave the right-hand side in place; a divergent system (γ·P_x with row sums
    /// 1.8) is not reported as settled.
    #[test]
    fn block_sweeps_reach_the_lu_solution_or_say_they_did_not() {
        let m = 12;
        let mdp = grid(m);
        let active = non_terminal(&mdp);
        let pi = policy_like(&mdp);
        let mut sys = StateSystem::new(&mdp, &active, 0.9, &SolverOptions::default()).unwrap();
        let bi = (0..sys.blocks.len()).max_by_key(|&b| sys.blocks[b].range.len()).unwrap();
        assert!(sys.block_is_exact(bi), "a band block");
        let range = sys.block_range(bi);
        let b: Vec<f64> = (0..sys.n()).map(|i| ((i * 31) % 7) as f64 * 0.1 - 0.2).collect();
        let mut exact = b.clone();
        sys.set_block_weights(bi, &mdp, &pi, None).unwrap();
        sys.solve_diagonal_block(bi, &mut exact).unwrap();
        let mut z = b.clone();
        assert!(sys.sweep_diagonal_block(bi, &mdp, &pi, &mut z, 1e-13, 2000));
        for i in range.clone() {
            assert!((z[i] - exact[i]).abs() < 1e-10, "entry {i}: {} vs {}", z[i], exact[i]);
        }
        let mut z = b.clone();
        assert!(!sys.sweep_diagonal_block(bi, &mdp, &pi, &mut z, 1e-13, 3));
        assert_eq!(z, b, "the right-hand side is left in place");
        let doubled: Vec<f64> = pi.iter().map(|p| 2.0 * p).collect();
        let mut z = b.clone();
        assert!(!sys.sweep_diagonal_block(bi, &mdp, &doubled, &mut z, 0.03, 30));
        assert_eq!(z, b);
    }

    #[test]
    fn auto_rule_picks_band_direct_or_iterative_by_cost_size_and_discount() {
        let mdp = grid(10);
        let active = non_terminal(&mdp);
        let opts = SolverOptions {
            direct_max: 100,
            direct_max_undiscounted: 50,
            band_max: 0,
            ..Default::default()
        };
        let kinds = |alpha: f64, opts: &SolverOptions| {
            let st = StateSystem::new(&mdp, &active, alpha, opts).unwrap().stats().clone();
            (st.largest_block, st.n_direct, st.n_iterative, st.n_band)
        };
        // One block of 99 states: direct under the discounted limit, iterative over the
        // undiscounted one.
        assert_eq!(kinds(0.9, &opts), (99, 1, 0, 0));
        assert_eq!(kinds(1.0, &opts), (99, 0, 1, 0));
        let opts = SolverOptions { direct_max: 98, direct_max_undiscounted: 99, ..opts };
        assert_eq!(kinds(0.9, &opts), (99, 0, 1, 0));
        assert_eq!(kinds(1.0, &opts), (99, 1, 0, 0));
        // With the default band limit the grid block (band about 10) is a band LU first;
        // a limit under its cost (at least its 99 states) turns that off.
        let banded = SolverOptions { band_max: SolverOptions::default().band_max, ..opts.clone() };
        assert_eq!(kinds(0.9, &banded), (99, 0, 0, 1));
        assert_eq!(kinds(1.0, &banded), (99, 0, 0, 1));
        let narrow = SolverOptions { band_max: 98, ..opts };
        assert_eq!(kinds(1.0, &narrow), (99, 1, 0, 0));
    }
}

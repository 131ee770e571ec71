//! What a user of the solvers can set: how the linear systems are solved
//! ([`SolverOptions`], [`LinearMethod`]), how the fixed point of Eq. (3) is found
//! ([`EvalOptions`], [`QMethod`]) and which derivative of Q is taken ([`GradientMode`]).
//! The defaults come from `cargo xtask bench-solvers`; the measurements behind them are in
//! docs/results/solver-notes.md, "Measurements behind the defaults and constants".

use serde::{Deserialize, Serialize};

/// How diagonal blocks of a system are solved.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum LinearMethod {
    /// Per block, by cost and size: a block of one state is a division; a block whose
    /// band LU (after a reverse Cuthill–McKee ordering, or in its own order where that is
    /// narrower) costs at most [`SolverOptions::band_max`] flops is factorised as a band
    /// with partial pivoting (the paper's blocks of about 100 states, on which the band is
    /// cheaper than the rules below and exact), or, for a policy's chain (α = 1, weights
    /// π ≥ 0), by the elimination of Grassmann, Taksar and Heyman, which never subtracts
    /// (`BandLu::factorize_gth`); otherwise a block of at most
    /// [`SolverOptions::direct_max`] states (discounted systems, α = γ) or
    /// [`SolverOptions::direct_max_undiscounted`] states (ȳ systems, α = 1) gets faer's
    /// sparse LU (symbolic analysis once per task, one numeric factorisation per θ, shared
    /// by all right-hand sides); a larger one is iterative, as in
    /// [`LinearMethod::Iterative`].
    ///
    /// The defaults (0 and 2 000) come from `cargo xtask bench-solvers` (measurements:
    /// docs/results/solver-notes.md). ȳ blocks are M-matrices on which ILU(0)-BiCGSTAB
    /// converges in tens of iterations, several times faster than an LU on the generated
    /// grids' blocks of thousands of states, and LU fill grows much faster than the block.
    /// The price: dȳ/dθ's k forward columns share one LU but need k Krylov solves, so ȳ
    /// with dȳ/dθ is slower than with LUs; the adjoint gradient needs one transposed solve
    /// whatever k is, and is the path to prefer. Discounted blocks are iterative at every
    /// size: the Q solve factorises once per (quasi-)Newton step, and an LU per step made
    /// the full evaluation slower than Krylov solves (GMRES preconditioned by the ILU(0)
    /// of a nearby M-matrix for the signed systems), on the paper's task and more so on
    /// the generated grids.
    #[default]
    Auto,
    /// A factorisation for every block: faer's sparse LU, except a block of a ȳ system
    /// (α = 1) whose band LU costs at most [`SolverOptions::band_max`] flops, which is
    /// factorised as a band as in [`LinearMethod::Auto`], so that a policy's chain gets
    /// the elimination of Grassmann, Taksar and Heyman (accurate however close to closed
    /// the chain is; faer's LU subtracts, and loses exits below 10⁻¹⁶).
    Direct,
    /// Iterative for every block: ILU(0)-preconditioned BiCGSTAB for nonnegative weights
    /// (discounted or ȳ blocks, forward or transposed: on the generated grids it was
    /// faster than Gauss–Seidel sweeps for Q with dQ/dθ);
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
    /// Iteration limit of one iterative block solve (`--linear-max-iters`).
    pub max_iters: usize,
    /// Time limit of one solve, in seconds (`--solve-time-limit`; `f64::INFINITY` for
    /// none): each linear solve and each Q fixed-point solve stops with
    /// [`crate::SolverError::OverTime`] once it has run this long. Default
    /// [`crate::DEFAULT_TIME_LIMIT`].
    #[serde(default = "default_time_limit")]
    pub time_limit: f64,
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
    /// no difference to the Q solve on the generated grids (time or steps) and costs
    /// memory.
    #[serde(default)]
    pub ilu_fill: usize,
    /// The same for an undiscounted system (ȳ, dȳ/dθ, ψ): 1. Their blocks' chains escape
    /// slowly, and the Krylov solves of ψ were the longest of a full evaluation; the fill
    /// of level one needs fewer Krylov iterations there, which made the full evaluation,
    /// ȳ alone and ȳ with dȳ/dθ faster on the generated grids for a few per cent more
    /// memory at the peak (`cargo xtask bench-solvers --one 300` against the same with
    /// `--no-ilu-fill`; measurements: docs/results/solver-notes.md).
    #[serde(default = "default_ilu_fill_undiscounted")]
    pub ilu_fill_undiscounted: usize,
    /// The order of the ILU of the iterative blocks of a discounted system (Q, dQ/dθ, φ):
    /// reverse Cuthill–McKee. At N = 300 the product's numbering had scattered the Q
    /// system's first large block (89 999 states: 17 levels in its own order, against
    /// 345–598 for the other large blocks); in RCM order its Krylov iterations in the Q
    /// solve went from 90 to 64 and its solve from about 0.45 to 0.24 s (measurements:
    /// docs/results/solver-notes.md).
    #[serde(default)]
    pub ilu_order: IluOrder,
    /// The same for an undiscounted system (ȳ, dȳ/dθ, ψ): the block's own order. RCM took
    /// ȳ's forward iterations at N = 300 from 81 to 87 and the one-off ȳ query's set-up
    /// from about 0.8 to about 1.0 times its solve (ILU(1)'s fill is found in the order),
    /// for fewer GMRES iterations of ψ (243 → 217).
    #[serde(default = "default_ilu_order_undiscounted")]
    pub ilu_order_undiscounted: IluOrder,
    /// Size from which a transposed block of an undiscounted system (the adjoint ψ of ȳ)
    /// tries BiCGSTAB before GMRES, for at most `adjoint_bicgstab_iters` iterations,
    /// GMRES going on from its iterate where it stops short: 2¹⁹ states. Below it GMRES
    /// first, which converged in fewer iterations on the N = 300 grid's 81 000-state
    /// blocks; above it GMRES(30)'s 34 vectors of the block (245 MB on the 0.9 M-state
    /// blocks of N = 1000, on each of two threads at the gradient's peak) and its
    /// orthogonalisation (up to 30 passes over the basis per iteration) cost more than
    /// BiCGSTAB's extra products (measurements: docs/results/solver-notes.md).
    #[serde(default = "default_adjoint_bicgstab_min")]
    pub adjoint_bicgstab_min: usize,
    /// The iterations BiCGSTAB has there: 200, about twice what the slowest of the
    /// N = 1000 grid's blocks took (98–100), so that a block where it stalls costs at most
    /// that much more than GMRES alone.
    #[serde(default = "default_adjoint_bicgstab_iters")]
    pub adjoint_bicgstab_iters: usize,
}

fn default_time_limit() -> f64 {
    crate::DEFAULT_TIME_LIMIT
}

fn default_ilu_fill_undiscounted() -> usize {
    1
}

fn default_ilu_order_undiscounted() -> IluOrder {
    IluOrder::Own
}

fn default_adjoint_bicgstab_min() -> usize {
    1 << 19
}

fn default_adjoint_bicgstab_iters() -> usize {
    200
}

/// 20 000 states: handing work to a pool thread is slow on a 2-core virtual machine (the
/// idle core has to be woken), far slower than solving ȳ and its adjoint on the paper's
/// task and small beside a solve of one of the generated grids' large blocks (81 000
/// states at N = 300).
fn default_parallel_min_states() -> usize {
    20_000
}

/// Iteration limit of a Krylov attempt on a block that has the LU fallback: about as many
/// GMRES(30) iterations as cost the LU itself on an 81 000-state block at N = 300, and
/// above what a solve that converges needs (the transposed ȳ blocks of the benchmark's θ
/// take up to 269).
pub const LU_FALLBACK_KRYLOV_ITERS: usize = 500;

/// 2¹⁸ = 262 144 states: faer's LU of the generated grids' 81 000-state blocks (N = 300)
/// and 225 000-state blocks (N = 500) is affordable in time and memory, and at N = 500
/// with θ = (3, 0.5, 0.2, 2, 1) it solves a block where the Krylov methods and Jacobi
/// fail (with 150 000 that evaluation ended in Jacobi's error); fill grows faster than
/// the block, so much larger blocks (N = 1000's 0.9 M) go to Jacobi.
fn default_lu_fallback_max() -> usize {
    1 << 18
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
            time_limit: default_time_limit(),
            lu_fallback_max: default_lu_fallback_max(),
            parallel_min_states: default_parallel_min_states(),
            ilu_fill: 0,
            ilu_fill_undiscounted: default_ilu_fill_undiscounted(),
            ilu_order: IluOrder::default(),
            ilu_order_undiscounted: default_ilu_order_undiscounted(),
            adjoint_bicgstab_min: default_adjoint_bicgstab_min(),
            adjoint_bicgstab_iters: default_adjoint_bicgstab_iters(),
        }
    }
}

/// 10⁶ flops: well above the paper's blocks (about 100 states, band about 10), which cost
/// about 2·10⁴, and below a 2 000-state block of the N = 50 grid, about 10⁷, where the
/// Krylov solves are cheaper.
fn default_band_max() -> usize {
    1_000_000
}

/// The order an iterative block's ILU factors are made in (the sweeps then run in the
/// level order of that order, which gives the same factors).
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum IluOrder {
    /// The block's own order: the order of the model's states.
    Own,
    /// Reverse Cuthill–McKee on the block's symmetrised pattern: whatever the model's
    /// numbering, neighbours end up near each other, so the factors and their sweeps
    /// do not depend on how the model was numbered (a scrambled numbering had weakened
    /// the preconditioner and the locality of its sweeps and products).
    #[default]
    ReverseCuthillMckee,
}

/// Which derivative of Q to use.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GradientMode {
    /// Paper Eq. (7): π held fixed, so dV solves (I − γP_π) dV = Σ_a π F.
    Paper,
    /// The true derivative of the fixed point (3): weights w = π(1 + Q − V) in place of π
    /// (paper notes, "Eq. (7) is an approximation").
    #[default]
    Exact,
}

/// How the fixed point of Eq. (3) is found.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QMethod {
    /// Quasi-Newton steps with nonnegative weights, then Newton on the V-form with
    /// backtracking (see [`Evaluator::solve_q`]).
    ///
    /// [`Evaluator::solve_q`]: crate::Evaluator::solve_q
    #[default]
    Newton,
    /// Plain Boltzmann fixed-point iteration V ← Σ_a π_Q Q (may oscillate for large θ:
    /// paper notes, "Eq. (3) may have no unique solution").
    FixedPoint,
    /// Gauss–Seidel warm-up, then Anderson-accelerated sweeps, no linear solves: what
    /// Newton falls back to when its systems cannot be solved iteratively.
    Anderson,
}

/// Settings of an [`Evaluator`](crate::Evaluator).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalOptions {
    /// Linear solves.
    pub linear: SolverOptions,
    /// Fixed-point method for Q.
    pub q_method: QMethod,
    /// Stop when ‖Φ(V) − V‖∞ ≤ q_tol · max(1, ‖V‖∞).
    pub q_tol: f64,
    /// Largest number of Gauss–Seidel sweeps before the first (quasi-)Newton step (the
    /// warm-up stops early once max |ΔV| ≤ 10⁻³·max(1, ‖V‖∞)).
    pub warmup_sweeps: usize,
    /// Start each Q solve from the V of the last converged one where that is closer to a
    /// fixed point than V = 0 (not for [`QMethod::FixedPoint`]). In an optimiser θ moves a
    /// little between evaluations, and the quasi-Newton phase is then mostly skipped. The
    /// result is a fixed point to `q_tol` either way; where Eq. (3) has several (large θ,
    /// paper notes), a warm start follows the one of the previous θ. Likewise the
    /// iterative solves of ȳ, of its adjoint ψ and of the Q system's adjoint φ start,
    /// block by block, from the last solution where its residual is smaller than that of
    /// the default start; they still stop at their tolerance.
    #[serde(default = "yes")]
    pub warm_start: bool,
    /// Iteration limit of the quasi-Newton and Newton steps together (of the fixed-point
    /// iteration and of the accelerated sweeps: 100 times this; `--newton-max-iters`).
    pub max_iters: usize,
    /// Where a full Newton step on a block of the Q system is rejected, solve first for
    /// the few states that step moves most, with the rest of the block held (nonlinear
    /// elimination; see [`Evaluator::solve_q`]). Off, the step is damped as before.
    ///
    /// [`Evaluator::solve_q`]: crate::Evaluator::solve_q
    #[serde(default = "yes")]
    pub eliminate: bool,
    /// Where the Krylov solve of a Newton step on an iterative block of the Q system does
    /// not reach a loose forcing term (η ≥ 10⁻², the first steps after the switch) in
    /// one GMRES(30) cycle, take that cycle's iterate as the step (the line search, and
    /// where it rejects the step the nonlinear elimination, start from it) instead of
    /// more cycles: the Jacobian is near-singular there. Off, the solve goes on to its
    /// forcing term.
    #[serde(default = "yes")]
    pub newton_one_cycle: bool,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            linear: SolverOptions::default(),
            q_method: QMethod::Newton,
            q_tol: 1e-12,
            warmup_sweeps: 0,
            warm_start: true,
            max_iters: 100,
            eliminate: true,
            newton_one_cycle: true,
        }
    }
}

fn yes() -> bool {
    true
}

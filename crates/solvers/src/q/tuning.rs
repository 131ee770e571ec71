//! The tuning constants of the Q solve (the measurements behind them are in
//! docs/results/solver-notes.md, "Measurements behind the defaults and constants"), and
//! the small rules built on them.

/// Relative residual ‖Φ(V) − V‖∞ / max(1, ‖V‖∞) below which [`Evaluator::solve_q`]
/// tries Newton steps (from the quasi-Newton steps before). On the generated grids Newton
/// converged from 10⁻³ in 3–4 steps and cycled or stalled from 10⁻²; a quasi-Newton step
/// costs a few mat-vecs and a Newton step tens. With the forcing terms of
/// [`NEWTON_ETA_FACTOR`], switching at 10⁻³ made the Q solve faster than at 3·10⁻⁴ at each
/// of three θ, cold and warm, and 2·10⁻³ and 4·10⁻³ were no better (with the tighter
/// η = min(rel, 10⁻³), 3·10⁻⁴ had been the faster).
///
/// [`Evaluator::solve_q`]: crate::Evaluator::solve_q
pub(crate) const NEWTON_SWITCH: f64 = 1e-3;

/// Forcing terms of the Newton steps' linear solves: η = min(K·rel, η_max) at the relative
/// residual rel, which keeps the convergence quadratic (η = O(‖G‖), Dembo, Eisenstat and
/// Steihaug 1982) without solving the first steps, where the quadratic term dominates,
/// more tightly than they can use. On the generated grids the first Newton step from
/// 2·10⁻⁴ took 28 GMRES iterations at η = rel and reached only 1.6·10⁻⁴; with K = 100
/// the Q solve at N = 300 was faster at each of three θ than with K = 1 (Newton from
/// 3·10⁻⁴ then). A fixed η = 10⁻² from 2·10⁻³ was seen to cycle, hence η ∝ rel and the
/// cap.
pub(crate) const NEWTON_ETA_FACTOR: f64 = 100.0;
pub(crate) const NEWTON_ETA_MAX: f64 = 0.1;

/// The relative tolerance of a Newton step's linear solve at relative residual `rel` =
/// `res / scale`, for the target ‖G‖∞ ≤ `tol`·`scale`: [`NEWTON_ETA_FACTOR`]·rel up to
/// [`NEWTON_ETA_MAX`], but never tighter than the step needs to reach the target (after a
/// step ‖G‖ ≤ η‖G‖ + O(‖G‖²), and the linear residual may take half of the target: the
/// quadratic term of the last step was near 10⁻¹⁵ where the target was 5·10⁻¹³; a tenth
/// instead of a half made the Q solve at N = 300 slower), and not below `lin_tol`.
pub(crate) fn newton_eta(rel: f64, res: f64, tol: f64, scale: f64, lin_tol: f64) -> f64 {
    let enough = (0.5 * tol * scale / res).min(NEWTON_ETA_MAX);
    (NEWTON_ETA_FACTOR * rel).min(NEWTON_ETA_MAX).max(enough).max(lin_tol)
}

/// [`NEWTON_SWITCH`] where every block of the Q system is solved exactly (band or sparse
/// LU): exact Newton steps from 3·10⁻² converged on the paper's task, and made its full
/// evaluation faster than switching later.
pub(crate) const NEWTON_SWITCH_EXACT: f64 = 3e-2;

/// Smallest backtracking factor of a Newton step after which a block solve goes on with
/// Newton steps (below it, or when the step is rejected, quasi-Newton steps again).
pub(crate) const DAMPED_OK: f64 = 0.25;

/// A block solved exactly finishes by a chord step (the last factors, no new ones) where
/// the last Newton step's contraction times the residual is below this fraction of the
/// tolerance; where the chord step does not reach the tolerance, a Newton step follows.
pub(crate) const CHORD_MARGIN: f64 = 0.1;

/// Largest strongly connected block of the Q system on which a stalled Newton solve is
/// finished by the homotopy of [`crate::q::continuation`], and largest set of a nonlinear
/// elimination whose stalled local Newton steps it replaces: a dense LU of n + 1 unknowns per
/// corrector iteration, about 1.2·10⁶ flops at 120. The curves seen took 26–80 steps of
/// a few iterations each; the step limit bounds the worst case near 10¹⁰ flops.
pub(crate) const HOMOTOPY_MAX_STATES: usize = 120;

/// Relative tolerance of the quasi-Newton steps' linear solves.
pub(crate) const QUASI_TOL: f64 = 0.3;

/// On a block solved exactly (band or sparse LU), a quasi-Newton step's system
/// (I − γP_x)δ = Φ(V) − V with x the quasi-Newton weights is solved approximately by
/// Gauss–Seidel sweeps ([`StateSystem::sweep_diagonal_block`]) until a sweep changes
/// no entry by more than this fraction of ‖δ‖∞, at most [`QUASI_MAX_SWEEPS`] sweeps, and
/// by the LU where they do not settle by then. A quasi-Newton step needs a direction,
/// not an exact solve (the iterative blocks stop at [`QUASI_TOL`]). On the paper's task
/// the sweeps took 4–11, each far cheaper than assembling, factorising and solving the
/// band, the cold Q solve kept its 41 steps, and the full evaluation got faster
/// (`cargo xtask bench-solvers`, `paper` row); 0.1 gave the same steps and 0.01 no
/// fewer, both slower, and 0.3 took 48 steps.
///
/// [`StateSystem::sweep_diagonal_block`]: crate::system::StateSystem::sweep_diagonal_block
pub(crate) const QUASI_SWEEP_TOL: f64 = 0.03;
pub(crate) const QUASI_MAX_SWEEPS: usize = 30;

/// Quasi-Newton steps without a new best residual after which the solve continues by
/// accelerated sweeps.
pub(crate) const MAX_QUASI_STALL: usize = 30;

/// A block's Newton step whose forcing term η is at least this has its Krylov solve
/// stopped after [`NEWTON_ONE_CYCLE_ITERS`] iterations, one GMRES(30) cycle
/// ([`crate::linalg::krylov::GMRES_RESTART`]), and the iterate is taken as the step (the
/// line search and, where it is rejected, the nonlinear elimination from it), instead
/// of more cycles. Such a loose η (the first
/// Newton steps after the switch, η = 100·rel ≥ 10⁻²) takes 6–25 iterations where the
/// Jacobian is well conditioned; at N = 1000 one took 60 for η = 8.3·10⁻² (the first
/// cycle ended at 0.19), at a ghost whose step was then rejected.
pub(crate) const NEWTON_ONE_CYCLE_ETA: f64 = 1e-2;
pub(crate) const NEWTON_ONE_CYCLE_ITERS: usize = crate::linalg::krylov::GMRES_RESTART;

/// Iteration limit of one iterative block solve inside a (quasi-)Newton step: a system
/// that the Krylov method cannot solve quickly is abandoned for other steps.
pub(crate) const NEWTON_MAX_ITERS: usize = 300;

/// Damped or rejected Newton steps after which a solve continues by accelerated sweeps.
pub(crate) const MAX_BAD_NEWTON_STEPS: usize = 5;

/// Book-keeping after a Newton step that went wrong (rejected, strongly damped, or its
/// system not solved) at the relative residual `rel`: quasi-Newton steps until the
/// residual is 10× below it and the last switch. Returns whether
/// [`MAX_BAD_NEWTON_STEPS`] have now gone wrong.
pub(crate) fn newton_went_wrong(bad_newton: &mut usize, switch: &mut f64, rel: f64) -> bool {
    *bad_newton += 1;
    *switch = 0.1 * rel.min(*switch);
    *bad_newton >= MAX_BAD_NEWTON_STEPS
}

/// Whether quasi-Newton steps that have stalled (no new best in [`MAX_QUASI_STALL`]) at
/// the relative residual `rel`, their best `best`, go on with a Newton step: where a
/// Newton step gone wrong ([`newton_went_wrong`]) had tightened the `switch` below the
/// best they reach, and fewer than [`MAX_BAD_NEWTON_STEPS`] have gone wrong; the switch
/// then becomes `rel`. Without this, a block whose quasi-Newton steps contract no
/// further just above the tightened switch gave up, and so did the whole system after it,
/// leaving the Q solve to Anderson's sweeps: at N = 300 no block does, at N = 500 with
/// the bench's θ the last block did (best 2.2·10⁻⁵ against a switch of 1.1·10⁻⁵), and
/// 1,315 sweeps of the whole system took 108 s of a 132 s Q solve, where the whole
/// system's Newton steps then finished it (39 s in all). That block's stall was a ghost on
/// fifteen states, which the homotopy of a stalled elimination now passes
/// ([`super::newton::Newton::eliminate`]; docs/results/solver-notes.md).
pub(crate) fn newton_after_stall(bad_newton: usize, switch: &mut f64, best: f64, rel: f64) -> bool {
    let go = bad_newton > 0 && bad_newton < MAX_BAD_NEWTON_STEPS && best > *switch;
    if go {
        *switch = rel;
    }
    go
}

/// Nonlinear elimination ([`Newton::eliminate`]): the states of a rejected Newton
/// step whose |δ| exceeds this fraction of its largest entry, and their neighbours, are
/// solved for locally.
///
/// [`Newton::eliminate`]: crate::q::newton::Newton::eliminate
pub(crate) const ELIM_FRACTION: f64 = 0.1;

/// The eliminated set is at most this many states and a quarter of the block (a rejected
/// step spread over the block is not local, and quasi-Newton steps deal with it).
pub(crate) const ELIM_MAX_STATES: usize = 4000;

/// Local Newton steps of one elimination, and the flops allowed for its band
/// factorisation (a few milliseconds).
pub(crate) const ELIM_MAX_ITERS: usize = 20;
pub(crate) const ELIM_MAX_FLOPS: usize = 20_000_000;

/// The local solve stops at this fraction of the block's residual before the rejected
/// step (or at the block's tolerance).
pub(crate) const ELIM_TARGET: f64 = 1e-3;

/// A local solve counts (and its result is kept) where it ends below its target or below
/// this fraction of its starting residual.
pub(crate) const ELIM_ACCEPT: f64 = 1e-2;

/// Eliminations per block solve.
pub(crate) const MAX_ELIMINATIONS: usize = 3;

/// Gauss–Seidel sweeps before the accelerated sweeps of [`QMethod::Anderson`] at least.
///
/// [`QMethod::Anderson`]: crate::QMethod::Anderson
pub(crate) const ANDERSON_WARMUP: usize = 50;

/// History length of the Anderson acceleration of the sweeps.
pub(crate) const ANDERSON_DEPTH: usize = 6;

#[cfg(test)]
mod tests {
    use super::*;

    /// After a stall: a Newton step where one went wrong and tightened the switch below
    /// the best reached, not where none went wrong, where too many did, or where the
    /// best is already below the switch.
    #[test]
    fn a_stall_above_a_tightened_switch_goes_on_with_newton() {
        // (bad Newton steps, switch, best, rel) → (goes on, switch after)
        let cases = [
            ((1, 1.1e-5, 2.2e-5, 3.6e-5), (true, 3.6e-5)),
            ((4, 1e-6, 2e-5, 4e-5), (true, 4e-5)),
            ((0, 1e-3, 2e-5, 4e-5), (false, 1e-3)),
            ((MAX_BAD_NEWTON_STEPS, 1e-6, 2e-5, 4e-5), (false, 1e-6)),
            ((1, 3e-5, 2e-5, 4e-5), (false, 3e-5)),
        ];
        for ((bad, switch, best, rel), (go, after)) in cases {
            let mut s = switch;
            assert_eq!(newton_after_stall(bad, &mut s, best, rel), go, "{bad} {switch} {best}");
            assert_eq!(s, after, "{bad} {switch} {best}");
        }
    }
}

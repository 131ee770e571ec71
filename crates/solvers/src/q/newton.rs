//! The Newton stepper of the Q solve (paper Eq. 3 in V-form, G(V) = V − Φ(V) = 0), used
//! for one diagonal block of the Q system and for the whole system alike: quasi-Newton
//! steps with nonnegative weights far from the solution, Newton steps with backtracking
//! near it, a chord step to finish, and nonlinear elimination after a rejected Newton
//! step ([`super::eliminate`]).
//!
//! The linearised step solves (I − γP_x) δ = Φ(V) − V, with x = w = π(1 + Q − V)
//! (Newton) or the clipped x = π·max(0, 1 + λ(Q − V)) (quasi-Newton, an M-matrix).
//!
//! Q, π and the weights are held for the rows of the scope's states alone, in the
//! scope's order ([`RowIndex::Range`]), not over all rows: a block's solve, on either
//! thread of a shared level, then needs memory for its own rows only (the second
//! thread's copies of vectors over all rows had been a seventh of a full evaluation's
//! peak at N = 300). Q and π over all states are recomputed from V after the solves.

use super::eliminate::LocalSolve;
use super::line_search::{halvings, sufficient_decrease};
use super::tuning::*;
use crate::bellman::Bellman;
use crate::budget::Deadline;
use crate::linalg::kernels::nan_max;
use crate::system::{Passes, RowIndex, Solve, StateSystem};
use crate::{EvalOptions, SolverError};
use mdp::Mdp;
use std::ops::Range;

/// The part of the Q system a Newton solve works on.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Scope {
    /// Diagonal block `bi`, with V on the blocks below it final.
    Block(usize),
    /// Every block at once: what is left where block solves stalled.
    Whole,
}

impl Scope {
    /// The scope's active indices.
    fn range(self, sys: &StateSystem) -> Range<usize> {
        match self {
            Scope::Block(bi) => sys.block_range(bi),
            Scope::Whole => 0..sys.n(),
        }
    }

    /// Whether the scope is solved exactly (band or sparse LU).
    fn is_exact(self, sys: &StateSystem) -> bool {
        match self {
            Scope::Block(bi) => sys.block_is_exact(bi),
            Scope::Whole => sys.all_exact(),
        }
    }

    /// P_x on the scope's rows (weights of those rows alone, [`RowIndex::Range`]),
    /// factorised (iterative blocks preconditioned from `x_prec`).
    fn set_weights(
        self,
        sys: &mut StateSystem,
        mdp: &Mdp,
        x: &[f64],
        x_prec: Option<&[f64]>,
    ) -> Result<(), SolverError> {
        match self {
            Scope::Block(bi) => sys.set_block_weights(bi, mdp, x, x_prec),
            Scope::Whole => sys.set_weights_indexed(mdp, x, x_prec, RowIndex::Range),
        }
    }

    /// As [`Scope::set_weights`], an iterative block keeping its last preconditioner
    /// (the whole system makes new ones from `x_prec`).
    fn set_weights_keeping_preconditioner(
        self,
        sys: &mut StateSystem,
        mdp: &Mdp,
        x: &[f64],
        x_prec: &[f64],
    ) -> Result<(), SolverError> {
        match self {
            Scope::Block(bi) => sys.set_block_weights_keeping_preconditioner(bi, mdp, x),
            Scope::Whole => sys.set_weights_indexed(mdp, x, Some(x_prec), RowIndex::Range),
        }
    }

    /// Solves the scope's system in place on its entries of `z`.
    fn solve(self, sys: &mut StateSystem, z: &mut [f64]) -> Result<(), SolverError> {
        match self {
            Scope::Block(bi) => sys.solve_diagonal_block(bi, z),
            Scope::Whole => sys.solve(z, Solve::ONE),
        }
    }

    /// A quasi-Newton step's system solved approximately by Gauss–Seidel sweeps, for a
    /// block (see [`QUASI_SWEEP_TOL`]); whether they settled (the whole system: never
    /// tried).
    fn sweep(self, sys: &mut StateSystem, mdp: &Mdp, x: &[f64], z: &mut [f64]) -> bool {
        match self {
            Scope::Block(bi) => {
                sys.sweep_diagonal_block(bi, mdp, x, z, QUASI_SWEEP_TOL, QUASI_MAX_SWEEPS)
            }
            Scope::Whole => false,
        }
    }
}

/// The (quasi-)Newton steps of the Q solve: the Bellman map, the options, and the system
/// (the evaluator's own, or a copy from [`StateSystem::detach`] on another thread).
pub(crate) struct Newton<'e, 'a> {
    pub bell: Bellman<'a>,
    pub opts: &'e EvalOptions,
    pub sys: &'e mut StateSystem,
    /// What the steps did, summed over the scopes solved.
    pub tally: StepTally,
    /// When the Q solve must stop.
    pub deadline: Deadline,
}

/// The buffers of the Newton steps: δ over the system's active indices; over the
/// scope's states their MDP states, Φ(V) and V before the step, and the start of each
/// one's rows; over the rows of the scope's states in order ([`RowIndex::Range`]) Q, π,
/// Newton's weights w and the quasi-Newton ones. All but δ grow to the largest scope
/// solved and are kept from scope to scope; [`Buffers::reserve`] grows them before a
/// level is shared between two threads, so that the threads allocate nothing (what a
/// thread frees stays with its own arena of the allocator, which the others do not
/// reuse).
pub(crate) struct Buffers {
    pub delta: Vec<f64>,
    states: Vec<usize>,
    phi: Vec<f64>,
    v_old: Vec<f64>,
    row_off: Vec<usize>,
    q: Vec<f64>,
    pi: Vec<f64>,
    w: Vec<f64>,
    xq: Vec<f64>,
}

impl Buffers {
    /// Buffers for a system of `n` active indices.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            delta: vec![0.0; n],
            states: Vec::new(),
            phi: Vec::new(),
            v_old: Vec::new(),
            row_off: Vec::new(),
            q: Vec::new(),
            pi: Vec::new(),
            w: Vec::new(),
            xq: Vec::new(),
        }
    }

    /// Room for the solves of `blocks` of `sys` without growing.
    pub(crate) fn reserve(&mut self, sys: &StateSystem, mdp: &Mdp, blocks: &[usize]) {
        let (mut states, mut rows) = (0, 0);
        for &bi in blocks {
            let range = sys.block_range(bi);
            states = states.max(range.len());
            rows = rows.max(range.map(|p| mdp.rows(sys.state(p)).len()).sum());
        }
        room(&mut self.states, states);
        room(&mut self.row_off, states + 1);
        for b in [&mut self.phi, &mut self.v_old] {
            room(b, states);
        }
        for b in [&mut self.q, &mut self.pi, &mut self.w, &mut self.xq] {
            room(b, rows);
        }
    }

    /// The scope's states and rows: its MDP states, the start of each one's rows, and
    /// the state and row buffers at their lengths.
    fn frame(&mut self, sys: &StateSystem, mdp: &Mdp, range: Range<usize>) {
        self.states.clear();
        self.states.extend(range.map(|p| sys.state(p)));
        row_offsets(mdp, &self.states, &mut self.row_off);
        let (n, at) = (self.states.len(), self.row_off[self.states.len()]);
        for b in [&mut self.phi, &mut self.v_old] {
            room(b, n);
            b.resize(n, 0.0);
        }
        for b in [&mut self.q, &mut self.pi, &mut self.w, &mut self.xq] {
            room(b, at);
            b.resize(at, 0.0);
        }
    }
}

/// `row_off` = where the rows of each of `states` start when the rows of the states are
/// laid end to end ([`RowIndex::Range`]), and the end: the i-th state's rows are
/// `row_off[i]..row_off[i + 1]`.
pub(super) fn row_offsets(mdp: &Mdp, states: &[usize], row_off: &mut Vec<usize>) {
    row_off.clear();
    row_off.push(0);
    let mut at = 0;
    for &s in states {
        at += mdp.rows(s).len();
        row_off.push(at);
    }
}

/// Room in `b` for `len` values, grown exactly where it has less (a doubling would keep
/// up to twice the largest block's rows).
fn room<T>(b: &mut Vec<T>, len: usize) {
    b.reserve_exact(len.saturating_sub(b.len()));
}

impl Newton<'_, '_> {
    /// [`Newton::solve`] on block `bi`, then [`Newton::homotopy`] where a block of
    /// at most [`HOMOTOPY_MAX_STATES`] states did not converge; (steps, the scale of the
    /// block's tolerance).
    pub(crate) fn run_block(
        &mut self,
        bi: usize,
        r: &[f64],
        floor: f64,
        v: &mut [f64],
        bufs: &mut Buffers,
    ) -> (usize, f64) {
        let (mut steps, converged, scale) = self.solve(Scope::Block(bi), r, floor, v, bufs);
        if !converged
            && !self.deadline.passed()
            && self.sys.block_range(bi).len() <= HOMOTOPY_MAX_STATES
        {
            let tol_abs = 0.5 * self.opts.q_tol * scale;
            steps += self.homotopy(bi, r, tol_abs, v);
        }
        (steps, scale)
    }

    /// The (quasi-)Newton steps of the Q solve on `scope`: one diagonal block of the Q
    /// system alone, with V on the blocks below final (the system is block lower
    /// triangular, so Φ on the block depends only on them and on the block itself), or
    /// the whole system. Stops at ‖Φ(V) − V‖∞ ≤ q_tol/2 · max(`floor`, |V| on the scope),
    /// `floor` being max(1, |V|) over the blocks of the lower levels; returns the steps
    /// made, whether it converged, and that max. `v` is the iterate (only the scope's
    /// own entries are written), `bufs` the step buffers ([`Buffers`]; δ only on the
    /// scope's entries).
    ///
    /// Each step is a quasi-Newton step while the relative residual is above the switch
    /// ([`NEWTON_SWITCH`]), a Newton step below it, and a chord step to finish where the
    /// last Newton step contracted enough; a Newton step that goes wrong (rejected,
    /// strongly damped, its system not solved) tightens the switch, and the solve stops
    /// where quasi-Newton steps stall or [`MAX_BAD_NEWTON_STEPS`] went wrong.
    pub(crate) fn solve(
        &mut self,
        scope: Scope,
        r: &[f64],
        floor: f64,
        v: &mut [f64],
        bufs: &mut Buffers,
    ) -> (usize, bool, f64) {
        let range = scope.range(self.sys);
        bufs.frame(self.sys, self.bell.mdp, range.clone());
        let Buffers { delta, states, phi, v_old, row_off, q, pi, w, xq } = bufs;
        let (z, q, pi, w, xq) = (&mut delta[..], &mut q[..], &mut pi[..], &mut w[..], &mut xq[..]);
        let (phi, v_old) = (&mut phi[..], &mut v_old[..]);
        let frame = Frame {
            scope,
            r,
            tol: 0.5 * self.opts.q_tol,
            exact: scope.is_exact(self.sys),
            range,
            states,
            row_off,
        };
        let (res, sc) = self.eval(&frame, v, q, pi, phi);
        let scale = floor.max(sc);
        let switch = if self.sys.all_exact() { NEWTON_SWITCH_EXACT } else { NEWTON_SWITCH };
        let mut p = Progress {
            res,
            scale,
            best: res / scale,
            since_best: 0,
            bad_newton: 0,
            steps: 0,
            switch,
            undamped: None,
            tally: StepTally::default(),
        };
        let mut converged = false;
        loop {
            if !p.res.is_finite() {
                break;
            }
            if p.res <= frame.tol * p.scale {
                converged = true;
                break;
            }
            if p.steps >= self.opts.max_iters || self.deadline.passed() {
                break;
            }
            p.steps += 1;
            let rel = p.res / p.scale;
            let newton = rel <= p.switch;
            self.load_step(&frame, (v, q, pi), phi, (z, w, xq));
            let chord = newton
                && frame.exact
                && p.undamped
                    .is_some_and(|ratio| p.res * ratio <= CHORD_MARGIN * frame.tol * p.scale);
            if chord && frame.scope.solve(self.sys, z).is_ok() {
                self.chord_step(&frame, &mut p, (v, q, pi), phi, v_old, z);
                continue;
            }
            let before = Passes::of(self.sys.stats());
            let step = self.linear_step(&frame, &p, newton, rel, (z, w, xq));
            let passes = Passes::of(self.sys.stats()) - before;
            *(if newton { &mut p.tally.newton } else { &mut p.tally.quasi_newton }) += passes;
            p.tally.one_cycle += usize::from(step == LinearStep::Partial);
            let solved = step != LinearStep::Failed;
            if !solved && newton {
                // Newton's system could not be solved here: quasi-Newton steps first.
                p.undamped = None;
                if newton_went_wrong(&mut p.bad_newton, &mut p.switch, rel) {
                    break;
                }
                continue;
            }
            if !solved {
                break;
            }
            for (i, &s) in frame.states.iter().enumerate() {
                v_old[i] = v[s];
            }
            let delta = &z[frame.range.clone()];
            let go_on = if newton {
                self.newton_update(&frame, &mut p, (v, q, pi), phi, v_old, delta)
            } else {
                self.quasi_newton_update(&frame, &mut p, (v, q, pi), phi, delta)
            };
            if !go_on {
                break;
            }
        }
        // Leave V = Φ(V) on the scope, consistent with q and π.
        for (i, &s) in frame.states.iter().enumerate() {
            v[s] = phi[i];
        }
        self.tally.add(p.tally);
        (p.steps, converged, p.scale)
    }

    /// Φ on the scope at the current v (Q and π of its rows updated); the residual
    /// max |Φ(V) − V| and max(1, |Φ(V)|) there.
    fn eval(
        &self,
        f: &Frame,
        v: &[f64],
        q: &mut [f64],
        pi: &mut [f64],
        phi: &mut [f64],
    ) -> (f64, f64) {
        let (mut res, mut sc): (f64, f64) = (0.0, 1.0);
        for (i, &s) in f.states.iter().enumerate() {
            let rows = f.row_off[i]..f.row_off[i + 1];
            phi[i] = self.bell.state_update_rows(f.r, v, s, &mut q[rows.clone()], &mut pi[rows]);
            res = nan_max(res, (phi[i] - v[s]).abs());
            sc = nan_max(sc, phi[i].abs());
        }
        (res, sc)
    }

    /// A step's weights on the scope's rows, the model's Newton weights w (π(1 + Q − Φ)
    /// for Eq. 3) and its nonnegative quasi-Newton ones, and its right-hand side
    /// Φ(V) − V.
    fn load_step(
        &self,
        f: &Frame,
        (v, q, pi): (&[f64], &[f64], &[f64]),
        phi: &[f64],
        (z, w, xq): (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        for (i, &s) in f.states.iter().enumerate() {
            for row in f.row_off[i]..f.row_off[i + 1] {
                (w[row], xq[row]) = self.bell.model.step_weights(pi[row], q[row] - phi[i]);
            }
            z[f.range.start + i] = phi[i] - v[s];
        }
    }

    /// A chord step to finish, δ solved with the factors of the last Newton step's
    /// Jacobian (in `z`: a solve and no factorisation). After an undamped Newton step the
    /// Jacobian moved by O(‖δ‖), and the step contracts by about C‖δ‖, which is about the
    /// contraction ρ of that Newton step; taken where ρ times the residual is well below
    /// the tolerance. Where it does not reach the tolerance, V goes back and a Newton
    /// step follows.
    fn chord_step(
        &self,
        f: &Frame,
        p: &mut Progress,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
        phi: &mut [f64],
        v_old: &mut [f64],
        z: &[f64],
    ) {
        for (i, &s) in f.states.iter().enumerate() {
            v_old[i] = v[s];
            v[s] += z[f.range.start + i];
        }
        let (res2, sc2) = self.eval(f, v, q, pi, phi);
        if res2.is_finite() && res2 <= f.tol * p.scale.max(sc2) {
            (p.res, p.scale) = (res2, p.scale.max(sc2));
            p.best = p.best.min(p.res / p.scale);
            return;
        }
        for (i, &s) in f.states.iter().enumerate() {
            v[s] = v_old[i];
        }
        (p.res, _) = self.eval(f, v, q, pi, phi);
        p.undamped = None;
    }

    /// The step's linear system (I − γP_x) δ = Φ(V) − V solved in place in `z`: for a
    /// Newton step with x = w to the forcing term of [`newton_eta`] (keeping the last
    /// preconditioner after an undamped step), for a quasi-Newton step with the clipped
    /// weights to a relative [`QUASI_TOL`], by Gauss–Seidel sweeps first on an exact
    /// block. How it ended: solved, or (a block's loose Newton step cut at one GMRES
    /// cycle, [`NEWTON_ONE_CYCLE_ETA`]) its iterate in `z`, or not solved.
    fn linear_step(
        &mut self,
        f: &Frame,
        p: &Progress,
        newton: bool,
        rel: f64,
        (z, w, xq): (&mut [f64], &[f64], &[f64]),
    ) -> LinearStep {
        let (mdp, scope) = (self.bell.mdp, f.scope);
        let lin_tol = self.opts.linear.tol;
        let mut one_cycle = false;
        let out = if newton {
            let eta = newton_eta(rel, p.res, f.tol, p.scale, lin_tol);
            // A block's Newton system that the Krylov method does not solve to a loose
            // forcing term in one GMRES cycle is near-singular there: its iterate is
            // tried as the step instead of more cycles ([`NEWTON_ONE_CYCLE_ETA`]).
            one_cycle = self.opts.newton_one_cycle
                && eta >= NEWTON_ONE_CYCLE_ETA
                && !f.exact
                && matches!(scope, Scope::Block(_));
            let limit = if one_cycle { NEWTON_ONE_CYCLE_ITERS } else { NEWTON_MAX_ITERS };
            self.sys.set_tolerance(Some((eta, limit)));
            if p.undamped.is_some() {
                // The iterate moved little: the last preconditioner serves again.
                scope.set_weights_keeping_preconditioner(self.sys, mdp, w, xq)
            } else {
                scope.set_weights(self.sys, mdp, w, Some(xq))
            }
            .and_then(|()| scope.solve(self.sys, z))
        } else if f.exact && scope.sweep(self.sys, mdp, xq, z) {
            // A quasi-Newton step on a block solved exactly: Gauss–Seidel sweeps
            // instead of a factorisation where they settle quickly.
            Ok(())
        } else {
            self.sys.set_tolerance(Some((QUASI_TOL.max(lin_tol), NEWTON_MAX_ITERS)));
            scope.set_weights(self.sys, mdp, xq, None).and_then(|()| scope.solve(self.sys, z))
        };
        self.sys.set_tolerance(None);
        match out {
            Ok(()) => LinearStep::Solved,
            // The block solve leaves the Krylov iterate in `z` where it stops at its limit.
            Err(SolverError::NotConverged { residual, .. }) if one_cycle && residual < 1.0 => {
                LinearStep::Partial
            }
            Err(_) => LinearStep::Failed,
        }
    }

    /// A quasi-Newton step, taken in full; false where the steps have stalled (no new
    /// best residual in [`MAX_QUASI_STALL`] of them).
    fn quasi_newton_update(
        &self,
        f: &Frame,
        p: &mut Progress,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
        phi: &mut [f64],
        delta: &[f64],
    ) -> bool {
        p.undamped = None;
        for (i, &s) in f.states.iter().enumerate() {
            v[s] += delta[i];
        }
        let (res2, sc2) = self.eval(f, v, q, pi, phi);
        (p.res, p.scale) = (res2, p.scale.max(sc2));
        if p.res / p.scale < p.best {
            (p.best, p.since_best) = (p.res / p.scale, 0);
        } else {
            p.since_best += 1;
            if p.since_best >= MAX_QUASI_STALL {
                if newton_after_stall(p.bad_newton, &mut p.switch, p.best, p.res / p.scale) {
                    p.since_best = 0;
                    return true;
                }
                return false;
            }
        }
        true
    }

    /// A Newton step δ from `v_old`, by backtracking on the residual; where the full step
    /// is rejected on a block, nonlinear elimination first ([`Newton::eliminate`]). A
    /// step that is rejected or strongly damped goes wrong ([`newton_went_wrong`]); false
    /// where too many have.
    fn newton_update(
        &self,
        f: &Frame,
        p: &mut Progress,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
        phi: &mut [f64],
        v_old: &[f64],
        delta: &[f64],
    ) -> bool {
        let mut t = 1.0;
        let mut accepted = false;
        let res_before = p.res;
        for (attempt, step) in halvings().enumerate() {
            t = step;
            for (i, &s) in f.states.iter().enumerate() {
                v[s] = v_old[i] + t * delta[i];
            }
            let (res2, sc2) = self.eval(f, v, q, pi, phi);
            if sufficient_decrease(p.res, res2, t) {
                (p.res, p.scale) = (res2, p.scale.max(sc2));
                accepted = true;
                break;
            }
            let Scope::Block(bi) = f.scope else { continue };
            if attempt == 0 && self.opts.eliminate && p.tally.made < MAX_ELIMINATIONS {
                // The full step failed: solve for the states it moves most first.
                for (i, &s) in f.states.iter().enumerate() {
                    v[s] = v_old[i];
                }
                let target = (ELIM_TARGET * p.res).max(f.tol * p.scale);
                let rows = (f.row_off, &mut *q, &mut *pi);
                if let Some(how) = self.eliminate(bi, f.r, delta, target, &mut *v, rows) {
                    p.tally.made += 1;
                    p.tally.by_homotopy += usize::from(how == LocalSolve::Homotopy);
                    let (res3, sc3) = self.eval(f, v, q, pi, phi);
                    if res3.is_finite() {
                        // Accepted even where the block's residual rose (it does, on the
                        // neighbours of the eliminated states): the next steps start
                        // from there.
                        (p.res, p.scale) = (res3, p.scale.max(sc3));
                        p.undamped = None;
                        p.best = p.best.min(p.res / p.scale);
                        return true;
                    }
                }
            }
        }
        p.undamped = (accepted && t == 1.0).then(|| p.res / res_before);
        if !accepted {
            for (i, &s) in f.states.iter().enumerate() {
                v[s] = v_old[i];
            }
            (p.res, _) = self.eval(f, v, q, pi, phi);
        }
        p.best = p.best.min(p.res / p.scale);
        !((!accepted || t < DAMPED_OK)
            && newton_went_wrong(&mut p.bad_newton, &mut p.switch, p.res / p.scale))
    }
}

/// How a step's linear system ended ([`Newton::linear_step`]).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum LinearStep {
    /// Solved to its tolerance.
    Solved,
    /// A block's Newton system stopped at [`NEWTON_ONE_CYCLE_ITERS`] short of its forcing
    /// term, its iterate (a smaller residual than δ = 0) in `z`.
    Partial,
    /// Not solved.
    Failed,
}

/// What one [`Newton::solve`] works on: the scope, its active indices and MDP states,
/// the rewards, the tolerance (relative to the scale) and whether it is solved exactly.
struct Frame<'f> {
    scope: Scope,
    r: &'f [f64],
    tol: f64,
    exact: bool,
    range: Range<usize>,
    states: &'f [usize],
    /// The rows of the i-th state in the row buffers: `row_off[i]..row_off[i + 1]`.
    row_off: &'f [usize],
}

/// Where one [`Newton::solve`] stands between steps.
struct Progress {
    /// ‖Φ(V) − V‖∞ on the scope, and the scale of the tolerance.
    res: f64,
    scale: f64,
    /// The best relative residual so far, and the quasi-Newton steps since.
    best: f64,
    since_best: usize,
    /// Newton steps that went wrong, and steps made.
    bad_newton: usize,
    steps: usize,
    /// The relative residual below which steps are Newton steps.
    switch: f64,
    /// After an undamped Newton step, its contraction ‖G‖ after / before (for a chord
    /// step to finish, and to keep the preconditioner); `None` after any other step.
    undamped: Option<f64>,
    tally: StepTally,
}

/// What the Newton steps of a scope did beside their number: the nonlinear eliminations
/// made ([`Newton::eliminate`]) and how many of them solved their set by the homotopy, the
/// Newton steps cut at one GMRES cycle, and the Krylov passes of each kind of step's
/// linear systems.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub(crate) struct StepTally {
    pub made: usize,
    pub by_homotopy: usize,
    /// The Newton steps whose Krylov solve was cut at one cycle
    /// ([`NEWTON_ONE_CYCLE_ETA`]).
    pub one_cycle: usize,
    /// The iterative blocks' products and ILU applications of the quasi-Newton steps'
    /// systems ([`crate::QSolution::quasi_newton_passes`]).
    pub quasi_newton: Passes,
    /// The same of the Newton steps' systems ([`crate::QSolution::newton_passes`]).
    pub newton: Passes,
}

impl StepTally {
    pub(crate) fn add(&mut self, other: StepTally) {
        self.made += other.made;
        self.by_homotopy += other.by_homotopy;
        self.one_cycle += other.one_cycle;
        self.quasi_newton += other.quasi_newton;
        self.newton += other.newton;
    }
}

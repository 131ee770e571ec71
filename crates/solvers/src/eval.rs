//! [`Evaluator`]: Q, π, ȳ and their derivatives for one MDP at any θ.
//!
//! Notation (paper Secs. 3–4, paper notes "Solve in V-form"): rows are the enabled
//! state–action pairs, r = Fθ, Q over rows, V(s) = Σ_a π(s,a) Q(s,a) over states (0 at
//! terminal states), P_x(s,s') = Σ_a x(s,a) T(s,a,s').

use crate::system::{LevelHooks, SolverOptions, StateSystem, SystemStats};
use crate::{Features, SolverError};
use crate::{band, continuation};
use mdp::Mdp;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::sync::Arc;

/// Relative residual ‖Φ(V) − V‖∞ / max(1, ‖V‖∞) below which [`Evaluator::solve_q`]
/// tries Newton steps (from the quasi-Newton steps before). On the generated grids Newton
/// converged from 10⁻³ in 3–4 steps and cycled or stalled from 10⁻²; a quasi-Newton step
/// costs a few mat-vecs and a Newton step tens. With η = min(rel, 10⁻³) the Q solve at
/// N = 300 took 4.1 s from 3·10⁻⁴ against 4.35 s from 10⁻³; with the looser forcing terms
/// of [`NEWTON_ETA_FACTOR`], 10⁻³ was faster than 3·10⁻⁴ at each of three θ, cold and warm
/// (bench θ: 3.26 s against 3.50 s cold, 1.86 s against 2.03 s warm), and 2·10⁻³ and
/// 4·10⁻³ were no better.
const NEWTON_SWITCH: f64 = 1e-3;

/// Forcing terms of the Newton steps' linear solves: η = min(K·rel, η_max) at the relative
/// residual rel, which keeps the convergence quadratic (η = O(‖G‖), Dembo, Eisenstat and
/// Steihaug 1982) without solving the first steps, where the quadratic term dominates,
/// more tightly than they can use. On the generated grids the first Newton step from
/// 2·10⁻⁴ took 28 GMRES iterations at η = rel and reached only 1.6·10⁻⁴; with K = 100
/// the Q solve at N = 300 took 7–18% less time over three θ than with K = 1 (Newton from
/// 3·10⁻⁴ then). A fixed η = 10⁻² from 2·10⁻³ was seen to cycle, hence η ∝ rel and the
/// cap.
const NEWTON_ETA_FACTOR: f64 = 100.0;
const NEWTON_ETA_MAX: f64 = 0.1;

/// The relative tolerance of a Newton step's linear solve at relative residual `rel` =
/// `res / scale`, for the target ‖G‖∞ ≤ `tol`·`scale`: [`NEWTON_ETA_FACTOR`]·rel up to
/// [`NEWTON_ETA_MAX`], but never tighter than the step needs to reach the target (after a
/// step ‖G‖ ≤ η‖G‖ + O(‖G‖²), and the linear residual may take half of the target: the
/// quadratic term of the last step was near 10⁻¹⁵ where the target was 5·10⁻¹³; a tenth
/// instead of a half cost the Q solve at N = 300 2–6% more), and not below `lin_tol`.
fn newton_eta(rel: f64, res: f64, tol: f64, scale: f64, lin_tol: f64) -> f64 {
    let enough = (0.5 * tol * scale / res).min(NEWTON_ETA_MAX);
    (NEWTON_ETA_FACTOR * rel).min(NEWTON_ETA_MAX).max(enough).max(lin_tol)
}

/// [`NEWTON_SWITCH`] where every block of the Q system is solved exactly (band or sparse
/// LU): exact Newton steps from 3·10⁻² converged on the paper's task, and the full
/// evaluation went from 1.69 ms to 1.41 ms.
const NEWTON_SWITCH_EXACT: f64 = 3e-2;

/// Smallest backtracking factor of a Newton step after which a block solve goes on with
/// Newton steps (below it, or when the step is rejected, quasi-Newton steps again).
const DAMPED_OK: f64 = 0.25;

/// A block solved exactly finishes by a chord step (the last factors, no new ones) where
/// the last Newton step's contraction times the residual is below this fraction of the
/// tolerance; where the chord step does not reach the tolerance, a Newton step follows.
const CHORD_MARGIN: f64 = 0.1;

/// λ of the quasi-Newton weights π·max(0, 1 + λ(Q − V)).
const QUASI_LAMBDA: f64 = 0.5;

/// The quasi-Newton weight π·max(0, 1 + λ(Q − V)) of a row with policy `pi` and
/// advantage `c` = Q − V (its Newton weight is π(1 + c)).
fn quasi_weight(pi: f64, c: f64) -> f64 {
    pi * (1.0 + QUASI_LAMBDA * c).max(0.0)
}

/// Largest strongly connected block of the Q system on which a stalled Newton solve is
/// finished by the homotopy of [`crate::continuation`]: a dense LU of n + 1 unknowns per
/// corrector iteration, about 1.2·10⁶ flops at 120. The curves seen took 26–80 steps of
/// a few iterations each; the step limit bounds the worst case near 10¹⁰ flops.
const HOMOTOPY_MAX_STATES: usize = 120;

/// Relative tolerance of the quasi-Newton steps' linear solves.
const QUASI_TOL: f64 = 0.3;

/// On a block solved exactly (band or sparse LU), a quasi-Newton step's system
/// (I − γP_x)δ = Φ(V) − V with x the quasi-Newton weights is solved approximately by
/// Gauss–Seidel sweeps ([`StateSystem::sweep_diagonal_block`]) until a sweep changes
/// no entry by more than this fraction of ‖δ‖∞, at most [`QUASI_MAX_SWEEPS`] sweeps, and
/// by the LU where they do not settle by then. A quasi-Newton step needs a direction,
/// not an exact solve (the iterative blocks stop at [`QUASI_TOL`]). On the paper's task
/// the sweeps took 4–11 (a sweep about 0.6 µs against about 10 µs for assembling,
/// factorising and solving the band), the cold Q solve kept its 41 steps, and the full
/// evaluation went from 888 to 725 µs (`cargo xtask bench-solvers`, `paper` row; 0.1
/// gave the same steps and 0.01 no fewer, both slower; 0.3 took 48 steps).
const QUASI_SWEEP_TOL: f64 = 0.03;
const QUASI_MAX_SWEEPS: usize = 30;

/// Quasi-Newton steps without a new best residual after which the solve continues by
/// accelerated sweeps.
const MAX_QUASI_STALL: usize = 30;

/// Iteration limit of one iterative block solve inside a (quasi-)Newton step: a system
/// that the Krylov method cannot solve quickly is abandoned for other steps.
const NEWTON_MAX_ITERS: usize = 300;

/// Damped or rejected Newton steps after which a solve continues by accelerated sweeps.
const MAX_BAD_NEWTON_STEPS: usize = 5;

/// Book-keeping after a Newton step that went wrong (rejected, strongly damped, or its
/// system not solved) at the relative residual `rel`: quasi-Newton steps until the
/// residual is 10× below it and the last switch. Returns whether
/// [`MAX_BAD_NEWTON_STEPS`] have now gone wrong.
fn newton_went_wrong(bad_newton: &mut usize, switch: &mut f64, rel: f64) -> bool {
    *bad_newton += 1;
    *switch = 0.1 * rel.min(*switch);
    *bad_newton >= MAX_BAD_NEWTON_STEPS
}

/// Nonlinear elimination ([`BlockSteps::eliminate`]): the states of a rejected Newton
/// step whose |δ| exceeds this fraction of its largest entry, and their neighbours, are
/// solved for locally.
const ELIM_FRACTION: f64 = 0.1;

/// The eliminated set is at most this many states and a quarter of the block (a rejected
/// step spread over the block is not local, and quasi-Newton steps deal with it).
const ELIM_MAX_STATES: usize = 4000;

/// Local Newton steps of one elimination, and the flops allowed for its band
/// factorisation (a few milliseconds).
const ELIM_MAX_ITERS: usize = 20;
const ELIM_MAX_FLOPS: usize = 20_000_000;

/// The local solve stops at this fraction of the block's residual before the rejected
/// step (or at the block's tolerance).
const ELIM_TARGET: f64 = 1e-3;

/// A local solve counts (and its result is kept) where it ends below its target or below
/// this fraction of its starting residual.
const ELIM_ACCEPT: f64 = 1e-2;

/// Eliminations per block solve.
const MAX_ELIMINATIONS: usize = 3;

/// Gauss–Seidel sweeps before the accelerated sweeps of [`QMethod::Anderson`] at least.
const ANDERSON_WARMUP: usize = 50;

/// History length of the Anderson acceleration of the sweeps.
const ANDERSON_DEPTH: usize = 6;

/// Anderson acceleration (type II) of the fixed-point map V ↦ Φ(V): from the last m
/// differences of residuals f = Φ(V) − V and of images Φ(V), the next iterate is
/// Φ(V) − ΔG γ with γ = argmin ‖f − ΔF γ‖₂ (a small regularised least-squares problem).
/// Used where Newton's linear systems cannot be solved (the sweeps alone converge at the
/// rate ρ(γP_w), which can be close to 1).
///
/// ## Reference
/// H. F. Walker and P. Ni, "Anderson acceleration for fixed-point iterations", SIAM J.
/// Numer. Anal. 49(4), 2011.
struct Anderson {
    depth: usize,
    df: std::collections::VecDeque<Vec<f64>>,
    dg: std::collections::VecDeque<Vec<f64>>,
    last: Option<(Vec<f64>, Vec<f64>)>,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Self { depth, df: Default::default(), dg: Default::default(), last: None }
    }

    fn clear(&mut self) {
        self.df.clear();
        self.dg.clear();
        self.last = None;
    }

    /// The accelerated successor of `x` whose image is `g = Φ(x)`.
    fn step(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let f: Vec<f64> = g.iter().zip(x).map(|(a, b)| a - b).collect();
        if let Some((f_prev, g_prev)) = self.last.take() {
            self.df.push_back(f.iter().zip(&f_prev).map(|(a, b)| a - b).collect());
            self.dg.push_back(g.iter().zip(&g_prev).map(|(a, b)| a - b).collect());
            if self.df.len() > self.depth {
                self.df.pop_front();
                self.dg.pop_front();
            }
        }
        let m = self.df.len();
        let mut out = g.to_vec();
        if m > 0 {
            // Normal equations (ΔFᵀΔF + εI) γ = ΔFᵀ f, solved by Gaussian elimination.
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let mut a = vec![vec![0.0; m + 1]; m];
            for i in 0..m {
                for j in 0..m {
                    a[i][j] = dot(&self.df[i], &self.df[j]);
                }
                a[i][m] = dot(&self.df[i], &f);
            }
            let trace: f64 = (0..m).map(|i| a[i][i]).sum::<f64>().max(1e-300);
            for (i, row) in a.iter_mut().enumerate() {
                row[i] += 1e-10 * trace;
            }
            for c in 0..m {
                let p =
                    (c..m).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap_or(c);
                a.swap(c, p);
                if a[c][c].abs() < 1e-300 {
                    self.clear();
                    self.last = Some((f, g.to_vec()));
                    return out;
                }
                for i in c + 1..m {
                    let factor = a[i][c] / a[c][c];
                    for j in c..=m {
                        a[i][j] -= factor * a[c][j];
                    }
                }
            }
            let mut gamma = vec![0.0; m];
            for i in (0..m).rev() {
                let s: f64 = (i + 1..m).map(|j| a[i][j] * gamma[j]).sum();
                gamma[i] = (a[i][m] - s) / a[i][i];
            }
            for (gj, dgj) in gamma.iter().zip(&self.dg) {
                for (o, d) in out.iter_mut().zip(dgj) {
                    *o -= gj * d;
                }
            }
        }
        self.last = Some((f, g.to_vec()));
        out
    }
}

/// The (quasi-)Newton steps of [`Evaluator::solve_q`] on one diagonal block of a Q
/// system: the Bellman map, the options, and the system (the evaluator's own, or a copy
/// from [`StateSystem::detach`] on another thread).
struct BlockSteps<'e, 'a> {
    bell: Bellman<'a>,
    opts: &'e EvalOptions,
    sys: &'e mut StateSystem,
    /// Nonlinear eliminations made, summed over the blocks solved.
    eliminations: usize,
}

impl BlockSteps<'_, '_> {
    /// [`BlockSteps::solve`] on block `bi`, then [`BlockSteps::homotopy`] where a block of
    /// at most [`HOMOTOPY_MAX_STATES`] states did not converge; (steps, the scale of the
    /// block's tolerance).
    fn run(
        &mut self,
        bi: usize,
        r: &[f64],
        floor: f64,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
        bufs: (&mut [f64], &mut [f64], &mut [f64]),
    ) -> (usize, f64) {
        let (mut steps, converged, scale) = self.solve(bi, r, floor, (v, q, pi), bufs);
        if !converged && self.sys.block_range(bi).len() <= HOMOTOPY_MAX_STATES {
            let tol_abs = 0.5 * self.opts.q_tol * scale;
            steps += self.homotopy(bi, r, tol_abs, v, q, pi);
        }
        (steps, scale)
    }

    /// The (quasi-)Newton steps of [`Evaluator::solve_q`] on diagonal block `bi` of the Q
    /// system alone, with V on the blocks below final (the system is block lower
    /// triangular, so Φ on the block depends only on them and on the block itself). Stops
    /// at ‖Φ(V) − V‖∞ ≤ q_tol/2 · max(`floor`, |V| on the block), `floor` being max(1, |V|)
    /// over the blocks of the lower levels; returns the steps made, whether it converged,
    /// and that max. A block that stalls is left to the whole-system steps, which check
    /// every block afterwards. `(v, q, pi)` are the iterate, `(z, w, xq)` the step buffers
    /// of [`Evaluator::solve_q`]; only the block's own entries of them are written.
    fn solve(
        &mut self,
        bi: usize,
        r: &[f64],
        floor: f64,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
        (z, w, xq): (&mut [f64], &mut [f64], &mut [f64]),
    ) -> (usize, bool, f64) {
        let mdp = self.bell.mdp;
        let range = self.sys.block_range(bi);
        let states: Vec<usize> = range.clone().map(|p| self.sys.state(p)).collect();
        let nb = states.len();
        let tol = 0.5 * self.opts.q_tol;
        let mut phi = vec![0.0; nb];
        // Φ on the block at the current v; (residual, scale).
        let eval = |ev: &Self, v: &[f64], q: &mut [f64], pi: &mut [f64], phi: &mut [f64]| {
            let (mut res, mut sc): (f64, f64) = (0.0, 1.0);
            for (i, &s) in states.iter().enumerate() {
                phi[i] = ev.bell.state_update(r, v, s, q, pi);
                res = res.max((phi[i] - v[s]).abs());
                sc = sc.max(phi[i].abs());
            }
            (res, sc)
        };
        let (mut res, sc) = eval(self, v, q, pi, &mut phi);
        let mut scale = floor.max(sc);
        let mut v_old = vec![0.0; nb];
        // After an undamped Newton step, its contraction ‖G‖ after / before (for a chord
        // step to finish, and to keep the preconditioner); None after any other step.
        let mut undamped: Option<f64> = None;
        let exact = self.sys.block_is_exact(bi);
        let mut switch = if self.sys.all_exact() { NEWTON_SWITCH_EXACT } else { NEWTON_SWITCH };
        let (mut best, mut since_best, mut bad_newton, mut steps) = (res / scale, 0, 0, 0);
        let lin_tol = self.opts.linear.tol;
        let mut converged = false;
        let mut eliminations = 0;
        loop {
            if !res.is_finite() {
                break;
            }
            if res <= tol * scale {
                converged = true;
                break;
            }
            if steps >= self.opts.max_iters {
                break;
            }
            steps += 1;
            let rel = res / scale;
            let newton = rel <= switch;
            for (i, &s) in states.iter().enumerate() {
                for row in mdp.rows(s) {
                    let c = q[row] - phi[i];
                    w[row] = pi[row] * (1.0 + c);
                    xq[row] = quasi_weight(pi[row], c);
                }
                z[range.start + i] = phi[i] - v[s];
            }
            let chord = newton
                && exact
                && undamped.is_some_and(|ratio| res * ratio <= CHORD_MARGIN * tol * scale);
            if chord && self.sys.solve_diagonal_block(bi, z).is_ok() {
                // A chord step to finish: the factors of the last Newton step's Jacobian,
                // a solve and no factorisation. After an undamped Newton step the
                // Jacobian moved by O(‖δ‖), and the step contracts by about C‖δ‖, which
                // is about the contraction ρ of that Newton step; taken where ρ times the
                // residual is well below the tolerance (on the paper's task the last
                // Newton steps went from 5·10⁻⁶ to 10⁻¹⁰, ρ = 2·10⁻⁵, and the chord
                // step then ends near 10⁻¹⁵).
                for (i, &s) in states.iter().enumerate() {
                    v_old[i] = v[s];
                    v[s] += z[range.start + i];
                }
                let (res2, sc2) = eval(self, v, q, pi, &mut phi);
                if res2.is_finite() && res2 <= tol * scale.max(sc2) {
                    (res, scale) = (res2, scale.max(sc2));
                    best = best.min(res / scale);
                    continue;
                }
                // Not enough: back, and a Newton step.
                for (i, &s) in states.iter().enumerate() {
                    v[s] = v_old[i];
                }
                (res, _) = eval(self, v, q, pi, &mut phi);
                undamped = None;
                continue;
            }
            let solved = if newton {
                let eta = newton_eta(rel, res, tol, scale, lin_tol);
                self.sys.set_tolerance(Some((eta, NEWTON_MAX_ITERS)));
                if undamped.is_some() {
                    // The iterate moved little: the last preconditioner serves again.
                    self.sys.set_block_weights_keeping_preconditioner(bi, mdp, w)
                } else {
                    self.sys.set_block_weights(bi, mdp, w, Some(xq))
                }
                .and_then(|()| self.sys.solve_diagonal_block(bi, z))
            } else if exact
                && self.sys.sweep_diagonal_block(bi, mdp, xq, z, QUASI_SWEEP_TOL, QUASI_MAX_SWEEPS)
            {
                // A quasi-Newton step on a block solved exactly: Gauss–Seidel sweeps
                // instead of a factorisation where they settle quickly.
                Ok(())
            } else {
                self.sys.set_tolerance(Some((QUASI_TOL.max(lin_tol), NEWTON_MAX_ITERS)));
                self.sys
                    .set_block_weights(bi, mdp, xq, None)
                    .and_then(|()| self.sys.solve_diagonal_block(bi, z))
            }
            .is_ok();
            self.sys.set_tolerance(None);
            if !solved && newton {
                // Newton's system could not be solved here: quasi-Newton steps first.
                undamped = None;
                if newton_went_wrong(&mut bad_newton, &mut switch, rel) {
                    break;
                }
                continue;
            }
            if !solved {
                break;
            }
            for (i, &s) in states.iter().enumerate() {
                v_old[i] = v[s];
            }
            let delta = &z[range.clone()];
            if !newton {
                undamped = None;
                for (i, &s) in states.iter().enumerate() {
                    v[s] += delta[i];
                }
                let (res2, sc2) = eval(self, v, q, pi, &mut phi);
                (res, scale) = (res2, scale.max(sc2));
                if res / scale < best {
                    (best, since_best) = (res / scale, 0);
                } else {
                    since_best += 1;
                    if since_best >= MAX_QUASI_STALL {
                        break;
                    }
                }
                continue;
            }
            let mut t = 1.0;
            let mut accepted = false;
            let mut eliminated = false;
            let res_before = res;
            for attempt in 0..20 {
                for (i, &s) in states.iter().enumerate() {
                    v[s] = v_old[i] + t * delta[i];
                }
                let (res2, sc2) = eval(self, v, q, pi, &mut phi);
                if res2.is_finite() && res2 < res * (1.0 - 1e-4 * t) {
                    (res, scale) = (res2, scale.max(sc2));
                    accepted = true;
                    break;
                }
                if attempt == 0 && self.opts.eliminate && eliminations < MAX_ELIMINATIONS {
                    // The full step failed: solve for the states it moves most first.
                    for (i, &s) in states.iter().enumerate() {
                        v[s] = v_old[i];
                    }
                    let target = (ELIM_TARGET * res).max(tol * scale);
                    if self.eliminate(bi, r, delta, target, (&mut *v, &mut *q, &mut *pi)) {
                        eliminations += 1;
                        let (res3, sc3) = eval(self, v, q, pi, &mut phi);
                        if res3.is_finite() {
                            (res, scale) = (res3, scale.max(sc3));
                            eliminated = true;
                            break;
                        }
                    }
                }
                t *= 0.5;
            }
            if eliminated {
                // Accepted even where the block's residual rose (it does, on the
                // neighbours of the eliminated states): the next steps start from there.
                undamped = None;
                best = best.min(res / scale);
                continue;
            }
            undamped = (accepted && t == 1.0).then(|| res / res_before);
            if !accepted {
                for (i, &s) in states.iter().enumerate() {
                    v[s] = v_old[i];
                }
                (res, _) = eval(self, v, q, pi, &mut phi);
            }
            best = best.min(res / scale);
            if (!accepted || t < DAMPED_OK)
                && newton_went_wrong(&mut bad_newton, &mut switch, res / scale)
            {
                break;
            }
        }
        // Leave V = Φ(V) on the block, consistent with q and π.
        for (i, &s) in states.iter().enumerate() {
            v[s] = phi[i];
        }
        self.eliminations += eliminations;
        (steps, converged, scale)
    }

    /// Nonlinear elimination (Lanzkron, Rose and Wilkes 1996; Cai and Keyes 2002) after a
    /// rejected full Newton step δ (block-local) on block `bi`: the set B of the block's
    /// states where |δ| > [`ELIM_FRACTION`]·‖δ‖∞, with one ring of neighbours (the
    /// states of the block that B's rows reach, and those whose rows reach B), is solved
    /// for alone, G_B(V_B; V elsewhere held) = 0, by Newton steps with the exact Jacobian
    /// (I − γP_w) restricted to B (a band LU after reverse Cuthill–McKee) and
    /// backtracking on max_B |G|, until max_B |G| ≤ `target`. V, Q and π change on B
    /// only. Returns whether B was solved: to `target`, or to [`ELIM_ACCEPT`] times its
    /// starting residual.
    ///
    /// Why: on the generated grids a rejected Newton step is local. At N = 300 the step
    /// that failed at ‖G‖∞ ≈ 6.7·10⁻⁴·‖V‖∞ moved about a hundred neighbouring states by
    /// up to 0.65 against a mean of 5·10⁻⁴: a near-singular mode of the Jacobian, where
    /// a small residual hides a large error. Quasi-Newton steps then contract at only
    /// about 0.85 per step (15 to 25 of them a block). Solved for alone, B moves to about
    /// where Newton pointed; the block's residual rises on B's neighbours, and a quasi-
    /// Newton step or two and undamped Newton steps finish it (30 → 15 steps on the
    /// first such block). The ring matters: without it the local solves of two of the
    /// three blocks stalled.
    fn eliminate(
        &self,
        bi: usize,
        r: &[f64],
        delta: &[f64],
        target: f64,
        (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
    ) -> bool {
        const OUT: u32 = u32::MAX;
        let (mdp, sys) = (self.bell.mdp, &*self.sys);
        let range = sys.block_range(bi);
        let (start, n_block) = (range.start, range.len());
        let dmax = delta.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        if !dmax.is_finite() || dmax == 0.0 {
            return false;
        }
        // 1 for the core of B, 2 for its ring, 0 elsewhere (block-local).
        let mut mark = vec![0u8; n_block];
        for (m, d) in mark.iter_mut().zip(delta) {
            if d.abs() > ELIM_FRACTION * dmax {
                *m = 1;
            }
        }
        let in_block = |c: usize| c.checked_sub(start).filter(|&i| i < n_block);
        for i in 0..n_block {
            if mark[i] == 0
                && sys
                    .row_cols(start + i)
                    .iter()
                    .any(|&c| in_block(c as usize).is_some_and(|j| mark[j] == 1))
            {
                mark[i] = 2;
            }
        }
        for i in 0..n_block {
            if mark[i] == 1 {
                for &c in sys.row_cols(start + i) {
                    if let Some(j) = in_block(c as usize).filter(|&j| mark[j] == 0) {
                        mark[j] = 2;
                    }
                }
            }
        }
        let members: Vec<usize> = (0..n_block).filter(|&i| mark[i] != 0).collect();
        let nb = members.len();
        if nb > ELIM_MAX_STATES || 4 * nb > n_block {
            return false;
        }
        let mut local = vec![OUT; n_block];
        for (k, &i) in members.iter().enumerate() {
            local[i] = k as u32;
        }
        let trans_ptr = mdp.row_ptr();
        let probs = mdp.probs();
        // The local index of the target of MDP transition t, where it is in B.
        let target_in_b = |t: usize| {
            sys.transition_target(t).and_then(in_block).map(|j| local[j]).filter(|&l| l != OUT)
        };
        // The pattern of (I − γP)_BB, each row sorted, with its diagonal.
        let (mut row_ptr, mut col, mut cols) = (vec![0usize], Vec::<u32>::new(), Vec::new());
        for (k, &i) in members.iter().enumerate() {
            cols.clear();
            cols.push(k as u32);
            for row in mdp.rows(sys.state(start + i)) {
                cols.extend((trans_ptr[row]..trans_ptr[row + 1]).filter_map(target_in_b));
            }
            cols.sort_unstable();
            cols.dedup();
            col.extend_from_slice(&cols);
            row_ptr.push(col.len());
        }
        let order = band::rcm_order(nb, &row_ptr, &col);
        if band::BandLu::cost(nb, &row_ptr, &col, &order) > ELIM_MAX_FLOPS {
            return false;
        }
        let mut lu = band::BandLu::new(nb, &row_ptr, &col, &order);
        let gamma = self.bell.gamma;
        // G = Φ − V on B at the current V (Q and π of B's rows updated); max |G|.
        let local_residual = |v: &[f64], q: &mut [f64], pi: &mut [f64], g: &mut [f64]| {
            let mut m: f64 = 0.0;
            for (k, &i) in members.iter().enumerate() {
                let s = sys.state(start + i);
                g[k] = self.bell.state_update(r, v, s, q, pi) - v[s];
                m = m.max(g[k].abs());
            }
            m
        };
        let mut g = vec![0.0; nb];
        let first = local_residual(v, q, pi, &mut g);
        let mut res = first;
        let (mut x, mut vb, mut vals) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; col.len()]);
        for _ in 0..ELIM_MAX_ITERS {
            if res <= target || !res.is_finite() {
                break;
            }
            // (I − γP_w)_BB with w = π(1 + Q − Φ), Φ = G + V.
            vals.iter_mut().for_each(|e| *e = 0.0);
            for (k, &i) in members.iter().enumerate() {
                let s = sys.state(start + i);
                let cols = &col[row_ptr[k]..row_ptr[k + 1]];
                let at = |l: u32| row_ptr[k] + cols.binary_search(&l).unwrap_or(0);
                vals[at(k as u32)] += 1.0;
                let phi = g[k] + v[s];
                for row in mdp.rows(s) {
                    let wr = pi[row] * (1.0 + q[row] - phi);
                    for t in trans_ptr[row]..trans_ptr[row + 1] {
                        if let Some(l) = target_in_b(t) {
                            vals[at(l)] -= gamma * wr * probs[t];
                        }
                    }
                }
            }
            lu.clear();
            for (e, &a) in vals.iter().enumerate() {
                lu.add(e, a);
            }
            if lu.factorize().is_err() {
                break;
            }
            for (k, &gk) in g.iter().enumerate() {
                x[lu.pos[k] as usize] = gk;
            }
            lu.solve(&mut x, false);
            for (k, &i) in members.iter().enumerate() {
                vb[k] = v[sys.state(start + i)];
            }
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..20 {
                for (k, &i) in members.iter().enumerate() {
                    v[sys.state(start + i)] = vb[k] + t * x[lu.pos[k] as usize];
                }
                let res2 = local_residual(v, q, pi, &mut g);
                if res2.is_finite() && res2 < res * (1.0 - 1e-4 * t) {
                    res = res2;
                    moved = true;
                    break;
                }
                t *= 0.5;
            }
            if !moved {
                for (k, &i) in members.iter().enumerate() {
                    v[sys.state(start + i)] = vb[k];
                }
                local_residual(v, q, pi, &mut g);
                break;
            }
        }
        // Only a solved B helps: a local solve that stalled leaves B's neighbours with
        // the residual and nothing gained (seen at larger θ, where it made things worse).
        res <= target.max(ELIM_ACCEPT * first)
    }

    /// The fallback of [`Evaluator::solve_q`] for diagonal block `bi` when its
    /// (quasi-)Newton steps stalled: the probability-one homotopy of
    /// [`crate::continuation`] on G(x) = x − Φ(x) over the block (V below it final),
    /// started at V = 0 and, failing that, at the block's current V, with the dense
    /// Jacobian I − γP_w of the block. On success the block's V is the zero found, to
    /// ‖G‖∞ ≤ `tol_abs`; otherwise V is left as it was. Returns the steps made.
    fn homotopy(
        &self,
        bi: usize,
        r: &[f64],
        tol_abs: f64,
        v: &mut [f64],
        q: &mut [f64],
        pi: &mut [f64],
    ) -> usize {
        let mdp = self.bell.mdp;
        let states: Vec<usize> = self.sys.block_range(bi).map(|p| self.sys.state(p)).collect();
        let nb = states.len();
        let mut local = vec![u32::MAX; mdp.n_states()];
        for (i, &s) in states.iter().enumerate() {
            local[s] = i as u32;
        }
        let stuck: Vec<f64> = states.iter().map(|&s| v[s]).collect();
        let mut vw = v.to_vec();
        let mut steps = 0;
        // From V = 0 first: the stalled iterate itself tends to sit next to the ghost that
        // stalled it, where the curve makes hairpin turns.
        for a in [vec![0.0; nb], stuck] {
            let out = continuation::track(&a, tol_abs, |x, gx, jac| {
                for (i, &s) in states.iter().enumerate() {
                    vw[s] = x[i];
                }
                jac.iter_mut().for_each(|e| *e = 0.0);
                for (i, &s) in states.iter().enumerate() {
                    let phi = self.bell.state_update(r, &vw, s, q, pi);
                    gx[i] = x[i] - phi;
                    jac[i * nb + i] = 1.0;
                    for row in mdp.rows(s) {
                        let wr = pi[row] * (1.0 + q[row] - phi);
                        let (t, p) = mdp.transitions(row);
                        for (&s2, &pr) in t.iter().zip(p) {
                            let j = local[s2 as usize];
                            if j != u32::MAX {
                                jac[i * nb + j as usize] -= self.bell.gamma * wr * pr;
                            }
                        }
                    }
                }
            });
            steps += out.steps;
            if out.converged {
                for (i, &s) in states.iter().enumerate() {
                    v[s] = out.x[i];
                }
                break;
            }
        }
        steps
    }
}

/// The softmax Bellman map of Eq. (3) on one MDP.
#[derive(Copy, Clone)]
struct Bellman<'a> {
    mdp: &'a Mdp,
    gamma: f64,
}

impl Bellman<'_> {
    /// Q(s,·), π(s,·) from V, and returns Σ_a π(s,a) Q(s,a) (0 at a terminal state).
    #[inline]
    fn state_update(&self, r: &[f64], v: &[f64], s: usize, q: &mut [f64], pi: &mut [f64]) -> f64 {
        let mdp = self.mdp;
        let rows = mdp.rows(s);
        if rows.is_empty() {
            return 0.0;
        }
        let mut m = f64::NEG_INFINITY;
        for row in rows.clone() {
            let (t, p) = mdp.transitions(row);
            let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * v[s2 as usize]).sum();
            let qr = r[row] + self.gamma * ev;
            q[row] = qr;
            m = m.max(qr);
        }
        let mut z = 0.0;
        for row in rows.clone() {
            // exp(0) = 1 exactly: no call for the largest Q (a quarter of the calls on
            // the grids, where exp was a fifth of the Q solve).
            let d = q[row] - m;
            let e = if d == 0.0 { 1.0 } else { d.exp() };
            pi[row] = e;
            z += e;
        }
        let mut acc = 0.0;
        for row in rows {
            pi[row] /= z;
            acc += pi[row] * q[row];
        }
        acc
    }
}

/// ∂J/∂Q has one finite entry per row.
fn check_dj_dq(dj_dq: &[f64], nr: usize) -> Result<(), SolverError> {
    if dj_dq.len() != nr {
        return Err(SolverError::Dimension(format!(
            "∂J/∂Q has {} entries for {nr} rows",
            dj_dq.len()
        )));
    }
    check_finite(dj_dq, "∂J/∂Q", "row")
}

/// Every entry of `x` (`what`, indexed by `unit`) is finite; the error names the first
/// that is not.
fn check_finite(x: &[f64], what: &str, unit: &str) -> Result<(), SolverError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(SolverError::NonFinite(format!("{what} is {} at {unit} {i}", x[i]))),
    }
}

/// ȳ per MDP state from its values `z` on the transient states of `y_sys`: 1 on the
/// accepting states, 0 on those that cannot reach them.
fn y_on_states(accepting: &[bool], y_sys: &StateSystem, z: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = accepting.iter().map(|&a| if a { 1.0 } else { 0.0 }).collect();
    for (p, zp) in z.iter().enumerate() {
        out[y_sys.state(p)] = *zp;
    }
    out
}

/// β += γ Tᵀα over the rows `rows`: the right-hand side of φ's system
/// (I − γP_x)ᵀ φ = γTᵀα, per state.
fn add_gamma_t_alpha(mdp: &Mdp, gamma: f64, rows: Range<usize>, alpha: &[f64], beta: &mut [f64]) {
    for r in rows {
        let a = alpha[r];
        let (t, pr) = mdp.transitions(r);
        for (&s2, &p) in t.iter().zip(pr) {
            beta[s2 as usize] += gamma * a * p;
        }
    }
}

/// The adjoint gradient dJ/dθ = Fᵀ(α + x ⊙ φ(s)) from α, the weights x and φ on the
/// active indices of `q_sys`.
fn adjoint_total(
    mdp: &Mdp,
    q_sys: &StateSystem,
    features: &Features,
    alpha: &[f64],
    x: &[f64],
    phi: &[f64],
) -> Vec<f64> {
    let phi_state = q_sys.scatter(phi, 1, mdp.n_states());
    let total: Vec<f64> =
        (0..mdp.n_rows()).map(|r| alpha[r] + x[r] * phi_state[mdp.row_state(r)]).collect();
    features.transpose_times(&total)
}

/// c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s) for every row, from ȳ per state.
fn contrast(mdp: &Mdp, y: &[f64]) -> Vec<f64> {
    (0..mdp.n_rows())
        .map(|r| {
            let (t, pr) = mdp.transitions(r);
            let ty: f64 = t.iter().zip(pr).map(|(&s2, &p)| p * y[s2 as usize]).sum();
            ty - y[mdp.row_state(r)]
        })
        .collect()
}

/// When φ's blocks may be solved while ψ is being solved
/// ([`Evaluator::y_bar_adjoint_and_gradient`]), made once per task: the rows of a state
/// feed φ's right-hand side β = γTᵀα once α is known on them, which for a transient
/// state is once ψ's level holding it is solved.
struct TrailPlan {
    /// Per MDP state: 0 where α does not involve ψ (no transient state), otherwise one
    /// more than the step of ψ's transposed sweep that solves it.
    group: Vec<u32>,
    /// Per block of the Q system: the number of ψ's levels that must be solved before
    /// its β is complete (the largest group among the states whose rows reach it).
    need: Vec<u32>,
}

impl TrailPlan {
    fn new(mdp: &Mdp, q_sys: &StateSystem, y_sys: &StateSystem) -> Self {
        let ns = mdp.n_states();
        let mut group = vec![0u32; ns];
        let levels = y_sys.levels();
        for (step, level) in levels.iter().rev().enumerate() {
            for &bi in level {
                for p in y_sys.block_range(bi) {
                    group[y_sys.state(p)] = step as u32 + 1;
                }
            }
        }
        const NO_BLOCK: u32 = u32::MAX;
        let mut block_of = vec![NO_BLOCK; ns];
        for bi in 0..q_sys.n_blocks() {
            for p in q_sys.block_range(bi) {
                block_of[q_sys.state(p)] = bi as u32;
            }
        }
        let mut need = vec![0u32; q_sys.n_blocks()];
        for r in 0..mdp.n_rows() {
            let g = group[mdp.row_state(r)];
            for &s2 in mdp.transitions(r).0 {
                let b = block_of[s2 as usize];
                if b != NO_BLOCK {
                    need[b as usize] = need[b as usize].max(g);
                }
            }
        }
        Self { group, need }
    }
}

/// The hooks of φ's transposed sweep in [`Evaluator::y_bar_adjoint_and_gradient`]:
/// before each level of the Q system, the ψ levels it needs (received from ψ's thread)
/// are taken into α, and α's rows into β, group by group in a fixed order; then β is
/// added to the level's right-hand sides.
struct PhiAfterPsi<'e> {
    mdp: &'e Mdp,
    gamma: f64,
    pi: &'e [f64],
    c: &'e [f64],
    plan: &'e TrailPlan,
    y_sys: &'e StateSystem,
    psi_levels: Arc<Vec<Vec<usize>>>,
    rx: std::sync::mpsc::Receiver<Vec<f64>>,
    /// ψ levels taken in so far.
    done: u32,
    alpha: Vec<f64>,
    beta: Vec<f64>,
}

impl PhiAfterPsi<'_> {
    /// β += γ Tᵀα over the rows of state `s`.
    fn feed(&mut self, s: usize) {
        add_gamma_t_alpha(self.mdp, self.gamma, self.mdp.rows(s), &self.alpha, &mut self.beta);
    }
}

impl LevelHooks for PhiAfterPsi<'_> {
    fn before(
        &mut self,
        sys: &StateSystem,
        level: &[usize],
        z: &mut [f64],
    ) -> Result<(), SolverError> {
        let required = level.iter().map(|&bi| self.plan.need[bi]).max().unwrap_or(0);
        while self.done < required {
            let vals = self.rx.recv().map_err(|_| {
                SolverError::Internal("the adjoint ψ ended before φ had what it needs".into())
            })?;
            let levels = Arc::clone(&self.psi_levels);
            let level_psi = &levels[levels.len() - 1 - self.done as usize];
            let mut at = 0;
            for &bi in level_psi {
                for p in self.y_sys.block_range(bi) {
                    let (s, ps) = (self.y_sys.state(p), vals[at]);
                    at += 1;
                    for r in self.mdp.rows(s) {
                        self.alpha[r] += ps * self.pi[r] * self.c[r];
                    }
                    self.feed(s);
                }
            }
            self.done += 1;
        }
        for &bi in level {
            for p in sys.block_range(bi) {
                z[p] += self.beta[sys.state(p)];
            }
        }
        Ok(())
    }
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
    #[default]
    Newton,
    /// Plain Boltzmann fixed-point iteration V ← Σ_a π_Q Q (may oscillate for large θ:
    /// paper notes, "Eq. (3) may have no unique solution").
    FixedPoint,
    /// Gauss–Seidel warm-up, then Anderson-accelerated sweeps, no linear solves: what
    /// Newton falls back to when its systems cannot be solved iteratively.
    Anderson,
}

/// Settings of an [`Evaluator`].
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
    /// iterative solves of ȳ and of its adjoint start, block by block, from the
    /// last solution where its residual is smaller than that of the default start; they
    /// still stop at their tolerance.
    #[serde(default = "yes")]
    pub warm_start: bool,
    /// Iteration limit of the quasi-Newton and Newton steps together (of the fixed-point
    /// iteration and of the accelerated sweeps: 100 times this).
    pub max_iters: usize,
    /// Where a full Newton step on a block of the Q system is rejected, solve first for
    /// the few states that step moves most, with the rest of the block held (nonlinear
    /// elimination; see [`Evaluator::solve_q`]). Off, the step is damped as before.
    #[serde(default = "yes")]
    pub eliminate: bool,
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
        }
    }
}

fn yes() -> bool {
    true
}

/// Keeps a copy of `v` in `slot` for the next solve's start, in the slot's own buffer
/// once it has one (a fresh vector per call, of megabytes at N = 300, costs page faults).
fn remember(slot: &mut Option<Vec<f64>>, v: &[f64]) {
    match slot {
        Some(last) if last.len() == v.len() => last.copy_from_slice(v),
        _ => *slot = Some(v.to_vec()),
    }
}

/// The solution of Eq. (3) at one θ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QSolution {
    /// Q over rows.
    pub q: Vec<f64>,
    /// V over states (0 at terminal states).
    pub v: Vec<f64>,
    /// π_Q over rows (Eq. 2).
    pub pi: Vec<f64>,
    /// Fixed-point sweeps plus Newton steps made.
    pub iterations: usize,
    /// Final ‖Φ(V) − V‖∞ (the Bellman residual of Q is at most γ times this).
    pub residual: f64,
    /// Nonlinear eliminations made after rejected Newton steps (see
    /// [`EvalOptions::eliminate`]).
    #[serde(default)]
    pub eliminations: usize,
}

/// dQ/dθ and dV/dθ, column-major with one column per feature.
#[derive(Clone, Debug, PartialEq)]
pub struct DQ {
    /// Number of features k.
    pub k: usize,
    /// dQ/dθ: `dq[j * n_rows + row]`.
    pub dq: Vec<f64>,
    /// dV/dθ: `dv[j * n_states + s]`.
    pub dv: Vec<f64>,
}

impl DQ {
    /// Column j of dQ/dθ.
    pub fn dq_col(&self, j: usize) -> &[f64] {
        let n = self.dq.len() / self.k.max(1);
        &self.dq[j * n..(j + 1) * n]
    }
}

/// ȳ of Eq. (5) for one policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct YBar {
    /// Probability of reaching S̄_F, per state.
    pub y: Vec<f64>,
    /// Relative residual of the transient system.
    pub residual: f64,
}

/// The adjoint of ȳ for one π and one ∂J/∂ȳ: ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ on the transient
/// states, from [`Evaluator::y_bar_and_adjoint`], for [`Evaluator::adjoint_gradient_with`].
#[derive(Clone, Debug, PartialEq)]
pub struct YAdjoint {
    /// ψ over the transient states, in the ȳ system's order.
    psi: Vec<f64>,
}

/// Q, π, ȳ and derivatives for one MDP, with every θ-independent structure made once.
pub struct Evaluator<'a> {
    mdp: &'a Mdp,
    gamma: f64,
    opts: EvalOptions,
    q_sys: StateSystem,
    y: Option<YPart>,
    /// V of the last converged Q solve, the start of the next one
    /// ([`EvalOptions::warm_start`]).
    last_v: Option<Vec<f64>>,
    /// Made on the first [`Evaluator::y_bar_adjoint_and_gradient`].
    trail_plan: Option<Arc<TrailPlan>>,
}

struct YPart {
    accepting: Vec<bool>,
    sys: StateSystem,
    /// The π of the current factorisation.
    pi: Vec<f64>,
    /// The last ȳ and adjoint ψ over the transient states, starts for the next
    /// ([`EvalOptions::warm_start`]).
    last_y: Option<Vec<f64>>,
    last_psi: Option<Vec<f64>>,
}

impl YPart {
    /// ȳ over all states from its solution `z` on the transient states (right-hand side
    /// `b`), remembered for the next start when `warm`.
    fn finish_y(&mut self, z: Vec<f64>, b: &[f64], warm: bool) -> YBar {
        let residual = self.sys.residual(&z, b);
        if warm {
            remember(&mut self.last_y, &z);
        }
        YBar { y: y_on_states(&self.accepting, &self.sys, &z), residual }
    }
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `mdp` with discount `gamma` ∈ (0, 1). `accepting` and `reach`
    /// (S̄_F and Reach(S̄_F), per state) enable ȳ; pass `None` for a plain MDP.
    pub fn new(
        mdp: &'a Mdp,
        gamma: f64,
        target: Option<(&[bool], &[bool])>,
        opts: EvalOptions,
    ) -> Result<Self, SolverError> {
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(SolverError::Dimension(format!("γ = {gamma} must lie in (0, 1)")));
        }
        let n = mdp.n_states();
        let non_terminal: Vec<bool> = (0..n).map(|s| !mdp.is_terminal(s)).collect();
        let q_sys = StateSystem::new(mdp, &non_terminal, gamma, &opts.linear)?;
        let y = match target {
            None => None,
            Some((accepting, reach)) => {
                if accepting.len() != n || reach.len() != n {
                    return Err(SolverError::Dimension(format!(
                        "accepting/reach have {}/{} entries for {n} states",
                        accepting.len(),
                        reach.len()
                    )));
                }
                let transient: Vec<bool> =
                    (0..n).map(|s| reach[s] && !accepting[s] && !mdp.is_terminal(s)).collect();
                let sys = StateSystem::new(mdp, &transient, 1.0, &opts.linear)?;
                Some(YPart {
                    accepting: accepting.to_vec(),
                    sys,
                    pi: Vec::new(),
                    last_y: None,
                    last_psi: None,
                })
            }
        };
        Ok(Self { mdp, gamma, opts, q_sys, y, last_v: None, trail_plan: None })
    }

    /// The MDP.
    pub fn mdp(&self) -> &'a Mdp {
        self.mdp
    }

    /// Statistics of the Q system and of the ȳ system.
    pub fn stats(&self) -> (SystemStats, Option<SystemStats>) {
        (self.q_sys.stats().clone(), self.y.as_ref().map(|y| y.sys.stats().clone()))
    }

    /// Q = r + γ T V, π = softmax(Q) and Φ(V) = Σ_a π Q, into the given buffers.
    fn bellman_into(&self, r: &[f64], v: &[f64], q: &mut [f64], pi: &mut [f64], phi: &mut [f64]) {
        let mdp = self.mdp;
        for (s, phi_s) in phi.iter_mut().enumerate() {
            *phi_s = self.state_update(r, v, s, q, pi);
        }
        debug_assert_eq!(phi.len(), mdp.n_states());
    }

    /// Q(s,·), π(s,·) from V, and returns Σ_a π(s,a) Q(s,a) (0 at a terminal state).
    #[inline]
    fn state_update(&self, r: &[f64], v: &[f64], s: usize, q: &mut [f64], pi: &mut [f64]) -> f64 {
        self.bellman().state_update(r, v, s, q, pi)
    }

    /// The Bellman map of this evaluator's MDP and discount.
    fn bellman(&self) -> Bellman<'a> {
        Bellman { mdp: self.mdp, gamma: self.gamma }
    }

    /// One nonlinear Gauss–Seidel sweep V(s) ← Σ_a π Q(s,a) in the solve order of the
    /// Q system (sinks of the condensation first); returns max |ΔV| and max |V|.
    fn gauss_seidel_sweep(
        &self,
        r: &[f64],
        v: &mut [f64],
        q: &mut [f64],
        pi: &mut [f64],
    ) -> (f64, f64) {
        let mut change: f64 = 0.0;
        let mut scale: f64 = 1.0;
        for p in 0..self.q_sys.n() {
            let s = self.q_sys.state(p);
            let new = self.state_update(r, v, s, q, pi);
            change = change.max((new - v[s]).abs());
            scale = scale.max(new.abs());
            v[s] = new;
        }
        (change, scale)
    }

    fn gap(v: &[f64], phi: &[f64]) -> (f64, f64) {
        let res = v.iter().zip(phi).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let scale = v.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        (res, scale)
    }

    /// The fixed point of paper Eq. (3) for rewards `r` (one per row), solved in V-form.
    ///
    /// [`QMethod::Newton`] solves G(V) = V − Φ(V) = 0 by linearised steps
    /// (I − γP_x) δ = Φ(V) − V with two choices of per-row weights x:
    ///
    /// * far from the solution (‖G‖∞ > 10⁻³·max(1, ‖V‖∞), or 3·10⁻² when every block
    ///   is solved exactly), quasi-Newton steps with
    ///   x = π·max(0, 1 + λ(Q − V)), λ = 1/2, taken in full. λ = 0 is soft policy
    ///   iteration, λ = 1 is Newton; the clipped weights are nonnegative, so I − γP_x is
    ///   an M-matrix that ILU(0) and LU handle without trouble, and the
    ///   systems are solved only to a relative 0.3. On the generated grids λ = 1/2
    ///   converged at 0.5–0.7 per step where λ ≥ 3/4 diverged;
    /// * near it, Newton steps with x = w = π(1 + Q − V) (paper notes, "Eq. (3) may have
    ///   no unique solution"), globalised by backtracking on ‖G‖∞, the systems solved to
    ///   η = min(100·relative residual, 0.1) (`newton_eta`; a fixed η = 10⁻² was seen
    ///   to cycle: ‖(I − γP_w)⁻¹‖ can be in the tens) by GMRES preconditioned with the
    ///   ILU(0) of the quasi-Newton M-matrix.
    ///
    /// The steps are taken block by block over the strongly connected components of the
    /// Q system, sinks first (V below a block is final when the block is solved, so each
    /// block takes only the steps it needs: 4.6 s against 5.4 s for the whole-system steps
    /// at N = 300), then checked, and finished if need be, on the whole system. With
    /// [`EvalOptions::warm_start`] the solve starts from the last solution.
    ///
    /// Full Newton from farther away stalls on these problems (I − γP_w is nearly
    /// singular between the start and the solution); the quasi-Newton steps are what gets
    /// it into its region. Where a full Newton step on a block is rejected, the states it
    /// moves most (and their neighbours) are first solved for alone, the rest of the block
    /// held ([`EvalOptions::eliminate`], nonlinear elimination): a rejected step on the
    /// generated grids is a local near-singular mode, and solving it out lets the next
    /// Newton steps through (at N = 300, 121 → 98 steps and a cold Q solve about 0.8×:
    /// `cargo xtask bench-solvers --sizes 300`, with and without `--no-eliminate`).
    /// Otherwise, or where that local solve does not converge, a damped or rejected
    /// Newton step, or one whose linear system could not be solved, sends the block back
    /// to quasi-Newton steps with a 10× tighter switch; a solve that stops improving (no
    /// new best ‖G‖∞ in 30 quasi-Newton steps), or where 5 Newton steps went wrong,
    /// continues by Anderson-accelerated sweeps. [`EvalOptions::warmup_sweeps`]
    /// Gauss–Seidel sweeps come first.
    pub fn solve_q(&mut self, r: &[f64]) -> Result<QSolution, SolverError> {
        let mdp = self.mdp;
        if r.len() != mdp.n_rows() {
            return Err(SolverError::Dimension(format!(
                "{} rewards for {} rows",
                r.len(),
                mdp.n_rows()
            )));
        }
        check_finite(r, "the reward r = Fθ", "row")?;
        let tol = self.opts.q_tol;
        let mut v = vec![0.0; mdp.n_states()];
        let mut q = vec![0.0; mdp.n_rows()];
        let mut pi = vec![0.0; mdp.n_rows()];
        let mut phi = vec![0.0; mdp.n_states()];
        if self.opts.warm_start && self.opts.q_method != QMethod::FixedPoint {
            if let Some(last) = &self.last_v {
                // Start from the last solution where it is closer than V = 0.
                self.bellman_into(r, last, &mut q, &mut pi, &mut phi);
                let warm = Self::gap(last, &phi).0;
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                let cold = Self::gap(&v, &phi).0;
                if warm < cold {
                    v.copy_from_slice(last);
                }
            }
        }
        let mut it = 0;
        let mut eliminations = 0;
        let fp_budget = self.opts.max_iters * 100;
        let mut fp_sweeps = 0;
        let (mut res, mut scale);
        // A plain sweep V ← Φ(V).
        macro_rules! sweep {
            () => {{
                std::mem::swap(&mut v, &mut phi);
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                it += 1;
                fp_sweeps += 1;
            }};
        }
        match self.opts.q_method {
            QMethod::FixedPoint => {
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                while res > tol * scale && res.is_finite() && fp_sweeps < fp_budget {
                    sweep!();
                }
            }
            QMethod::Newton | QMethod::Anderson => {
                let warm = if self.opts.q_method == QMethod::Anderson {
                    self.opts.warmup_sweeps.max(ANDERSON_WARMUP)
                } else {
                    self.opts.warmup_sweeps
                };
                for _ in 0..warm {
                    let (change, sc) = self.gauss_seidel_sweep(r, &mut v, &mut q, &mut pi);
                    it += 1;
                    if change.is_nan() || change <= 1e-3 * sc {
                        break;
                    }
                }
                // Step buffers: δ over the active states, w and the quasi-Newton weights
                // over rows.
                let mut delta = vec![0.0; self.q_sys.n()];
                let mut w = vec![0.0; mdp.n_rows()];
                let mut xq = vec![0.0; mdp.n_rows()];
                if self.opts.q_method == QMethod::Newton {
                    // Block by block first, level by level of the condensation (the blocks
                    // of a level are independent: the large ones are shared out between
                    // two threads); whatever is left (a block that stalled) is finished by
                    // the whole-system steps below. Each block's tolerance is relative to
                    // max(1, |V|) over the lower levels and itself, whichever thread
                    // solves it, so the result does not depend on the threads.
                    let bell = self.bellman();
                    let mut floor: f64 = 1.0;
                    let levels = self.q_sys.levels();
                    for level in levels.iter() {
                        let there = self.q_sys.split_level(level);
                        let opts = &self.opts;
                        // `blocks` of the level on `sys`, in the iterate `vqp` with the
                        // step buffers `bufs`; (steps, max of the blocks' scales,
                        // eliminations).
                        let run_all = |blocks: &[usize],
                                       sys: &mut StateSystem,
                                       (v, q, pi): (&mut [f64], &mut [f64], &mut [f64]),
                                       (d, w, xq): (&mut [f64], &mut [f64], &mut [f64])| {
                            let mut steps = BlockSteps { bell, opts, sys, eliminations: 0 };
                            let (mut total, mut scale) = (0, floor);
                            for &bi in blocks {
                                let (st, sc) = steps.run(
                                    bi,
                                    r,
                                    floor,
                                    (&mut *v, &mut *q, &mut *pi),
                                    (&mut *d, &mut *w, &mut *xq),
                                );
                                total += st;
                                scale = scale.max(sc);
                            }
                            (total, scale, steps.eliminations)
                        };
                        let (level_steps, level_scale, level_elims) = if there.is_empty() {
                            run_all(
                                level,
                                &mut self.q_sys,
                                (&mut v, &mut q, &mut pi),
                                (&mut delta, &mut w, &mut xq),
                            )
                        } else {
                            // The other thread works on copies of the iterate and on a copy
                            // of the system holding its blocks, merged back after.
                            let here: Vec<usize> =
                                level.iter().copied().filter(|b| !there.contains(b)).collect();
                            let mut copy = self.q_sys.detach(&there);
                            let (mut v2, mut q2, mut pi2) = (v.clone(), q.clone(), pi.clone());
                            let mut d2 = vec![0.0; delta.len()];
                            let (mut w2, mut xq2) = (vec![0.0; w.len()], vec![0.0; xq.len()]);
                            let sys = &mut self.q_sys;
                            let ((st_a, sc_a, el_a), (st_b, sc_b, el_b)) = rayon::join(
                                || {
                                    run_all(
                                        &here,
                                        sys,
                                        (&mut v, &mut q, &mut pi),
                                        (&mut delta, &mut w, &mut xq),
                                    )
                                },
                                || {
                                    run_all(
                                        &there,
                                        &mut copy,
                                        (&mut v2, &mut q2, &mut pi2),
                                        (&mut d2, &mut w2, &mut xq2),
                                    )
                                },
                            );
                            // V of the other thread's blocks (Q and π on every state are
                            // recomputed from V after the last level).
                            for &bi in &there {
                                for p in copy.block_range(bi) {
                                    let s = copy.state(p);
                                    v[s] = v2[s];
                                }
                            }
                            self.q_sys.attach(copy, &there);
                            (st_a + st_b, sc_a.max(sc_b), el_a + el_b)
                        };
                        it += level_steps;
                        eliminations += level_elims;
                        floor = level_scale;
                    }
                }
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                let mut v_new = vec![0.0; mdp.n_states()];
                let mut q2 = vec![0.0; mdp.n_rows()];
                let mut pi2 = vec![0.0; mdp.n_rows()];
                let mut phi2 = vec![0.0; mdp.n_states()];
                let mut anderson = Anderson::new(ANDERSON_DEPTH);
                let mut steps = 0;
                let mut bad_newton = 0;
                let mut switch =
                    if self.q_sys.all_exact() { NEWTON_SWITCH_EXACT } else { NEWTON_SWITCH };
                let (mut best, mut since_best) = (res / scale, 0);
                let mut sweeps_only = self.opts.q_method == QMethod::Anderson;
                while res > tol * scale && res.is_finite() {
                    if steps >= self.opts.max_iters || fp_sweeps >= fp_budget {
                        break;
                    }
                    if sweeps_only {
                        // Anderson-accelerated sweeps; a step that does not lower the
                        // residual is replaced by a plain one and the history restarts.
                        let candidate = anderson.step(&v, &phi);
                        self.bellman_into(r, &candidate, &mut q2, &mut pi2, &mut phi2);
                        let (res2, scale2) = Self::gap(&candidate, &phi2);
                        it += 1;
                        fp_sweeps += 1;
                        if res2.is_finite() && res2 < res {
                            v.copy_from_slice(&candidate);
                            std::mem::swap(&mut q, &mut q2);
                            std::mem::swap(&mut pi, &mut pi2);
                            std::mem::swap(&mut phi, &mut phi2);
                            (res, scale) = (res2, scale2);
                        } else {
                            anderson.clear();
                            sweep!();
                        }
                        continue;
                    }
                    steps += 1;
                    it += 1;
                    let rel = res / scale;
                    let newton = rel <= switch;
                    for (row, (wr, xr)) in w.iter_mut().zip(xq.iter_mut()).enumerate() {
                        let c = q[row] - phi[mdp.row_state(row)];
                        *wr = pi[row] * (1.0 + c);
                        *xr = quasi_weight(pi[row], c);
                    }
                    for (p, d) in delta.iter_mut().enumerate() {
                        let s = self.q_sys.state(p);
                        *d = phi[s] - v[s];
                    }
                    let lin_tol = self.opts.linear.tol;
                    let solved = if newton {
                        // Not tighter than needed to finish in this step.
                        let eta = newton_eta(rel, res, tol, scale, lin_tol);
                        self.q_sys.set_tolerance(Some((eta, NEWTON_MAX_ITERS)));
                        self.q_sys.set_weights_preconditioned(mdp, &w, Some(&xq))
                    } else {
                        self.q_sys.set_tolerance(Some((QUASI_TOL.max(lin_tol), NEWTON_MAX_ITERS)));
                        self.q_sys.set_weights(mdp, &xq)
                    }
                    .and_then(|()| self.q_sys.solve(&mut delta, 1))
                    .is_ok();
                    self.q_sys.set_tolerance(None);
                    if !newton {
                        // A full quasi-Newton step.
                        if solved {
                            v_new.copy_from_slice(&v);
                            for (p, d) in delta.iter().enumerate() {
                                v_new[self.q_sys.state(p)] += d;
                            }
                            self.bellman_into(r, &v_new, &mut q2, &mut pi2, &mut phi2);
                            let (res2, scale2) = Self::gap(&v_new, &phi2);
                            if res2.is_finite() {
                                std::mem::swap(&mut v, &mut v_new);
                                std::mem::swap(&mut q, &mut q2);
                                std::mem::swap(&mut pi, &mut pi2);
                                std::mem::swap(&mut phi, &mut phi2);
                                (res, scale) = (res2, scale2);
                            }
                            if res / scale < best {
                                (best, since_best) = (res / scale, 0);
                            } else {
                                since_best += 1;
                            }
                        }
                        if !solved || since_best >= MAX_QUASI_STALL {
                            sweeps_only = true;
                        }
                        continue;
                    }
                    let mut accepted = false;
                    let mut t = 1.0;
                    if solved {
                        for _ in 0..20 {
                            v_new.copy_from_slice(&v);
                            for (p, d) in delta.iter().enumerate() {
                                v_new[self.q_sys.state(p)] += t * d;
                            }
                            self.bellman_into(r, &v_new, &mut q2, &mut pi2, &mut phi2);
                            let (res2, scale2) = Self::gap(&v_new, &phi2);
                            if res2.is_finite() && res2 < res * (1.0 - 1e-4 * t) {
                                std::mem::swap(&mut v, &mut v_new);
                                std::mem::swap(&mut q, &mut q2);
                                std::mem::swap(&mut pi, &mut pi2);
                                std::mem::swap(&mut phi, &mut phi2);
                                (res, scale) = (res2, scale2);
                                accepted = true;
                                break;
                            }
                            t *= 0.5;
                        }
                    }
                    best = best.min(res / scale);
                    if !accepted || t < 1.0 {
                        // Not in Newton's region yet: more quasi-Newton steps first.
                        if newton_went_wrong(&mut bad_newton, &mut switch, res / scale) {
                            sweeps_only = true;
                        }
                        if !accepted && res <= 1e3 * tol * scale && !solved {
                            // Newton's system cannot be solved this close: finish by sweeps.
                            sweeps_only = true;
                        }
                    }
                }
            }
        }
        if res.is_nan() || res > tol * scale || !scale.is_finite() {
            return Err(SolverError::NotConverged {
                what: format!("the softmax fixed point of Eq. (3) ({:?})", self.opts.q_method),
                iterations: it,
                residual: res,
            });
        }
        // Report the consistent triple: V = Σ π Q at the returned Q.
        if self.opts.warm_start {
            remember(&mut self.last_v, &phi);
        }
        Ok(QSolution { q, v: phi, pi, iterations: it, residual: res, eliminations })
    }

    /// w(s, a) = π(s,a)·(1 + Q(s,a) − V(s)): the weights of the exact derivative.
    fn exact_weights(mdp: &Mdp, q: &[f64], pi: &[f64], v: &[f64]) -> Vec<f64> {
        (0..mdp.n_rows()).map(|r| pi[r] * (1.0 + q[r] - v[mdp.row_state(r)])).collect()
    }

    /// The preconditioner weights for a derivative system in `mode`: `None` for π (an
    /// M-matrix already), the clipped π·max(0, 1 + λ(Q − V)) of the quasi-Newton steps
    /// for the signed w.
    fn preconditioner_weights(&self, sol: &QSolution, mode: GradientMode) -> Option<Vec<f64>> {
        let mdp = self.mdp;
        match mode {
            GradientMode::Paper => None,
            GradientMode::Exact => Some(
                (0..mdp.n_rows())
                    .map(|r| {
                        let c = sol.q[r] - sol.v[mdp.row_state(r)];
                        quasi_weight(sol.pi[r], c)
                    })
                    .collect(),
            ),
        }
    }

    /// The per-row weights x of the derivative system in `mode`: π or w.
    pub fn weights(&self, sol: &QSolution, mode: GradientMode) -> Vec<f64> {
        match mode {
            GradientMode::Paper => sol.pi.clone(),
            GradientMode::Exact => Self::exact_weights(self.mdp, &sol.q, &sol.pi, &sol.v),
        }
    }

    /// dQ/dθ for all k features from one factorisation of I − γP_x (x = π for the paper's
    /// Eq. (7), x = w for the exact derivative):
    /// (I − γP_x) dV = Σ_a x(s,a) F(s,a), then dQ = F + γ T dV.
    pub fn dq_dtheta(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
    ) -> Result<DQ, SolverError> {
        let mdp = self.mdp;
        let k = features.n_features();
        let x = self.weights(sol, mode);
        let prec = self.preconditioner_weights(sol, mode);
        self.q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
        let n = self.q_sys.n();
        let mut z = vec![0.0; n * k];
        for p in 0..n {
            for r in mdp.rows(self.q_sys.state(p)) {
                let (f, val) = features.row(r);
                for (&j, &fv) in f.iter().zip(val) {
                    z[j as usize * n + p] += x[r] * fv;
                }
            }
        }
        self.q_sys.solve(&mut z, k)?;
        let ns = mdp.n_states();
        let dv = self.q_sys.scatter(&z, k, ns);
        let nr = mdp.n_rows();
        let mut dq = vec![0.0; nr * k];
        for row in 0..nr {
            let (t, pr) = mdp.transitions(row);
            let (f, val) = features.row(row);
            for (&jf, &fv) in f.iter().zip(val) {
                dq[jf as usize * nr + row] += fv;
            }
            for j in 0..k {
                let ev: f64 = t.iter().zip(pr).map(|(&s2, &p)| p * dv[j * ns + s2 as usize]).sum();
                dq[j * nr + row] += self.gamma * ev;
            }
        }
        Ok(DQ { k, dq, dv })
    }

    /// dπ/dθ of paper Eq. (8): π(s,a)(dQ(s,a) − Σ_ã π(s,ã) dQ(s,ã)), column-major.
    pub fn dpi_dtheta(&self, sol: &QSolution, dq: &DQ) -> Vec<f64> {
        let mdp = self.mdp;
        let nr = mdp.n_rows();
        let mut out = vec![0.0; nr * dq.k];
        for j in 0..dq.k {
            let d = dq.dq_col(j);
            for s in 0..mdp.n_states() {
                let mean: f64 = mdp.rows(s).map(|r| sol.pi[r] * d[r]).sum();
                for r in mdp.rows(s) {
                    out[j * nr + r] = sol.pi[r] * (d[r] - mean);
                }
            }
        }
        out
    }

    fn y_part(&mut self) -> Result<&mut YPart, SolverError> {
        self.y.as_mut().ok_or_else(|| {
            SolverError::Dimension(
                "ȳ needs the accepting states: build the evaluator with them".into(),
            )
        })
    }

    fn factor_y(&mut self, pi: &[f64]) -> Result<(), SolverError> {
        let mdp = self.mdp;
        let y = self.y_part()?;
        if y.pi.as_slice() != pi {
            y.sys.set_weights(mdp, pi).map_err(|e| match e {
                // The softmax gives an exact 0 only when Q values of one state are more
                // than about 745 apart (e^−745 underflows); then whole regions of the
                // chain can become closed, and the singular system is the symptom.
                SolverError::Singular { what } if pi.contains(&0.0) => {
                    let zeros = pi.iter().filter(|&&p| p == 0.0).count();
                    SolverError::Singular {
                        what: format!(
                            "{what}; the policy gives {zeros} actions a probability of \
                             exactly 0 (their Q values are more than about 745 below the \
                             best action's, so e^(Q − max Q) underflows): lower |θ| or \
                             rescale the features"
                        ),
                    }
                }
                e => e,
            })?;
            y.pi = pi.to_vec();
        }
        Ok(())
    }

    /// ȳ of paper Eq. (5) under policy π: 1 on S̄_F, 0 off Reach(S̄_F), and on the
    /// transient states the solution of (I − P_π) ȳ = b, b(s) = Σ_a π Σ_{s'∈S̄_F} T(s,a,s'),
    /// solved block by block over the strongly connected components.
    pub fn y_bar(&mut self, pi: &[f64]) -> Result<YBar, SolverError> {
        let warm = self.opts.warm_start;
        self.factor_y(pi)?;
        let b = self.y_rhs(pi)?;
        let y = self.y_part()?;
        let mut z = b.clone();
        y.sys.solve_from(&mut z, 1, y.last_y.as_deref())?;
        Ok(y.finish_y(z, &b, warm))
    }

    /// [`Evaluator::y_bar`] and the adjoint ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ of an objective whose
    /// ∂J/∂ȳ (`dj_dy`, per state) does not depend on ȳ, as for J_side with a sum or mean
    /// of ȳ over the initial states: both solves share the factorisation and run side by
    /// side on two threads where the system is large (at N = 300 the adjoint takes about
    /// 1.4 s and ȳ 0.5 s, which it then hides); the results are those of
    /// [`Evaluator::y_bar`] and of the adjoint inside [`Evaluator::adjoint_gradient`],
    /// bit for bit.
    pub fn y_bar_and_adjoint(
        &mut self,
        pi: &[f64],
        dj_dy: &[f64],
    ) -> Result<(YBar, YAdjoint), SolverError> {
        let warm = self.opts.warm_start;
        self.factor_y(pi)?;
        let b = self.y_rhs(pi)?;
        let mut psi = self.psi_rhs(dj_dy)?;
        let y = self.y_part()?;
        let mut z = b.clone();
        y.sys.solve_both(&mut z, y.last_y.as_deref(), &mut psi, y.last_psi.as_deref())?;
        if warm {
            remember(&mut y.last_psi, &psi);
        }
        Ok((y.finish_y(z, &b, warm), YAdjoint { psi }))
    }

    /// b(s) = Σ_a π(s,a) Σ_{s'∈S̄_F} T(s,a,s') over the transient states: the right-hand
    /// side of Eq. (5).
    fn y_rhs(&mut self, pi: &[f64]) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        let y = self.y_part()?;
        let mut b = vec![0.0; y.sys.n()];
        for (p, bp) in b.iter_mut().enumerate() {
            for r in mdp.rows(y.sys.state(p)) {
                let (t, pr) = mdp.transitions(r);
                let hit: f64 = t
                    .iter()
                    .zip(pr)
                    .filter(|(s2, _)| y.accepting[**s2 as usize])
                    .map(|(_, p)| p)
                    .sum();
                *bp += pi[r] * hit;
            }
        }
        Ok(b)
    }

    /// ∂J/∂ȳ (per state) on the transient states: the right-hand side of ψ.
    fn psi_rhs(&mut self, dj_dy: &[f64]) -> Result<Vec<f64>, SolverError> {
        let ns = self.mdp.n_states();
        if dj_dy.len() != ns {
            return Err(SolverError::Dimension(format!(
                "∂J/∂ȳ has {} entries for {ns} states",
                dj_dy.len()
            )));
        }
        check_finite(dj_dy, "∂J/∂ȳ", "state")?;
        let y = self.y_part()?;
        Ok((0..y.sys.n()).map(|p| dj_dy[y.sys.state(p)]).collect())
    }

    /// c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s): the factor that multiplies dQ in Eq. (9).
    fn y_contrast(&self, y: &YBar) -> Vec<f64> {
        contrast(self.mdp, &y.y)
    }

    /// dȳ/dθ of paper Eq. (9) with the π weight the printed equation drops (paper notes,
    /// "Eq. (9) drops π"):
    /// (I − P_π) dȳ = Σ_a π(s,a) (dQ(s,a) − Σ_ã π(s,ã) dQ(s,ã)) Σ_{s'} T(s,a,s') ȳ(s')
    /// on the transient states, 0 elsewhere; it shares the factorisation of ȳ.
    /// Returns `n_states × k`, column-major.
    pub fn dy_dtheta(&mut self, pi: &[f64], y: &YBar, dq: &DQ) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        let c = self.y_contrast(y);
        self.factor_y(pi)?;
        let k = dq.k;
        let yp = self.y_part()?;
        let n = yp.sys.n();
        let mut z = vec![0.0; n * k];
        for j in 0..k {
            let d = dq.dq_col(j);
            for p in 0..n {
                let rows = mdp.rows(yp.sys.state(p));
                // Σ_a π c dQ − (Σ_a π c)(Σ_ã π dQ), and Σ_a π c = 0 on transient states
                // by Eq. (5), so the first term is the whole right-hand side.
                z[j * n + p] = rows.map(|r| pi[r] * c[r] * d[r]).sum();
            }
        }
        yp.sys.solve(&mut z, k)?;
        Ok(yp.sys.scatter(&z, k, mdp.n_states()))
    }

    /// dJ/dθ of a scalar objective J(Q, ȳ) by the adjoint method: given the explicit
    /// partial derivatives ∂J/∂Q (per row) and ∂J/∂ȳ (per state, or `None`), two
    /// transposed solves replace the k forward columns:
    ///
    /// ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ on the transient states, α = ∂J/∂Q + ψ(s) π c,
    /// φ = (I − γP_x)⁻ᵀ γ Tᵀα, and dJ/dθ = Fᵀ(α + x φ(s)).
    pub fn adjoint_gradient(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
        dj_dq: &[f64],
        dj_dy: Option<(&YBar, &[f64])>,
    ) -> Result<Vec<f64>, SolverError> {
        let side = match dj_dy {
            Some((y, lambda)) => Some((y, self.y_adjoint(&sol.pi, lambda)?)),
            None => None,
        };
        self.adjoint_gradient_with(sol, features, mode, dj_dq, side.as_ref().map(|(y, a)| (*y, a)))
    }

    /// The adjoint of ȳ alone, ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ (`dj_dy` per state), for
    /// [`Evaluator::adjoint_gradient_with`]; [`Evaluator::y_bar_and_adjoint`] solves it
    /// beside ȳ where ∂J/∂ȳ is known before ȳ.
    pub fn y_adjoint(&mut self, pi: &[f64], dj_dy: &[f64]) -> Result<YAdjoint, SolverError> {
        let warm = self.opts.warm_start;
        self.factor_y(pi)?;
        let mut psi = self.psi_rhs(dj_dy)?;
        let yp = self.y_part()?;
        yp.sys.solve_transpose_from(&mut psi, 1, yp.last_psi.as_deref())?;
        if warm {
            remember(&mut yp.last_psi, &psi);
        }
        Ok(YAdjoint { psi })
    }

    /// [`Evaluator::adjoint_gradient`] with ψ already solved (by
    /// [`Evaluator::y_bar_and_adjoint`], for the same π as `sol`'s).
    pub fn adjoint_gradient_with(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
        dj_dq: &[f64],
        y_side: Option<(&YBar, &YAdjoint)>,
    ) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        let nr = mdp.n_rows();
        check_dj_dq(dj_dq, nr)?;
        let mut alpha = dj_dq.to_vec();
        if let Some((y, adj)) = y_side {
            let c = self.y_contrast(y);
            let yp = self.y_part()?;
            if adj.psi.len() != yp.sys.n() {
                return Err(SolverError::Dimension(format!(
                    "ψ has {} entries for {} transient states",
                    adj.psi.len(),
                    yp.sys.n()
                )));
            }
            for (p, &ps) in adj.psi.iter().enumerate() {
                for r in mdp.rows(yp.sys.state(p)) {
                    alpha[r] += ps * sol.pi[r] * c[r];
                }
            }
        }
        let x = self.weights(sol, mode);
        let prec = self.preconditioner_weights(sol, mode);
        self.q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
        let n = self.q_sys.n();
        let mut beta = vec![0.0; mdp.n_states()];
        add_gamma_t_alpha(mdp, self.gamma, 0..nr, &alpha, &mut beta);
        let mut phi: Vec<f64> = (0..n).map(|p| beta[self.q_sys.state(p)]).collect();
        self.q_sys.solve_transpose(&mut phi, 1)?;
        Ok(adjoint_total(mdp, &self.q_sys, features, &alpha, &x, &phi))
    }
}

impl Evaluator<'_> {
    /// [`Evaluator::y_bar_and_adjoint`] followed by [`Evaluator::adjoint_gradient_with`]
    /// for an objective whose ∂J/∂ȳ (`dj_dy`) does not depend on ȳ, with φ's transposed
    /// solve trailing ψ's: on two threads, ψ on this one, and on the other ȳ, then φ's
    /// set-up, then φ level by level of the Q system as soon as ψ is solved on the states
    /// whose rows reach the level (the top level of both is the initial DFA state's
    /// layer, solved first). At N = 300 ψ takes about 1.5 s and φ 0.3 s after it; φ's
    /// upper levels then hide inside ψ's lower ones.
    ///
    /// The results are ȳ and ψ of [`Evaluator::y_bar_and_adjoint`] bit for bit, and
    /// its gradient to rounding: β = γTᵀα is summed group by group of ψ's levels rather
    /// than in row order, and added to the pushes of the levels above rather than taking
    /// them. One thread or two, the same arithmetic.
    pub fn y_bar_adjoint_and_gradient(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
        dj_dq: &[f64],
        dj_dy: &[f64],
    ) -> Result<(YBar, YAdjoint, Vec<f64>), SolverError> {
        let mdp = self.mdp;
        let nr = mdp.n_rows();
        check_dj_dq(dj_dq, nr)?;
        let warm = self.opts.warm_start;
        self.factor_y(&sol.pi)?;
        let b = self.y_rhs(&sol.pi)?;
        let mut psi = self.psi_rhs(dj_dy)?;
        let x = self.weights(sol, mode);
        let prec = self.preconditioner_weights(sol, mode);
        let gamma = self.gamma;
        let Some(yp) = self.y.as_mut() else {
            return Err(SolverError::Dimension(
                "ȳ needs the accepting states: build the evaluator with them".into(),
            ));
        };
        let plan = match &self.trail_plan {
            Some(plan) => Arc::clone(plan),
            None => {
                let plan = Arc::new(TrailPlan::new(mdp, &self.q_sys, &yp.sys));
                self.trail_plan = Some(Arc::clone(&plan));
                plan
            }
        };
        let q_sys = &mut self.q_sys;
        let YPart { accepting, sys: y_sys, last_y, last_psi, .. } = yp;
        let accepting: &[bool] = accepting;
        let (tx, rx) = std::sync::mpsc::channel::<Vec<f64>>();
        // ψ's thread: each level's values as it is done.
        let report = move |sys: &StateSystem, level: &[usize], zt: &[f64]| {
            let vals: Vec<f64> =
                level.iter().flat_map(|&bi| zt[sys.block_range(bi)].iter().copied()).collect();
            // A φ that has stopped (on an error) no longer listens.
            let _ = tx.send(vals);
        };
        // ȳ's thread, once ȳ is solved: φ after ψ, and the gradient.
        let phi_and_gradient = |ys: &StateSystem, z: &[f64]| -> Result<Vec<f64>, SolverError> {
            let c = contrast(mdp, &y_on_states(accepting, ys, z));
            q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
            let mut hooks = PhiAfterPsi {
                mdp,
                gamma,
                pi: &sol.pi,
                c: &c,
                plan: &plan,
                y_sys: ys,
                psi_levels: ys.levels(),
                rx,
                done: 0,
                alpha: dj_dq.to_vec(),
                beta: vec![0.0; mdp.n_states()],
            };
            // The rows whose α does not involve ψ first.
            for s in 0..mdp.n_states() {
                if plan.group[s] == 0 {
                    hooks.feed(s);
                }
            }
            let mut phi = vec![0.0; q_sys.n()];
            q_sys.solve_transpose_staged(&mut phi, &mut hooks)?;
            Ok(adjoint_total(mdp, q_sys, features, &hooks.alpha, &x, &phi))
        };
        let mut z = b.clone();
        let (fwd, tr, grad) = y_sys.solve_both_then(
            (&mut z, last_y.as_deref()),
            (&mut psi, last_psi.as_deref()),
            report,
            phi_and_gradient,
        );
        fwd?;
        tr?;
        let grad =
            grad.ok_or_else(|| SolverError::Internal("φ was not solved after ȳ".into()))??;
        if warm {
            remember(last_psi, &psi);
        }
        let y = yp.finish_y(z, &b, warm);
        Ok((y, YAdjoint { psi }, grad))
    }
}

#[cfg(test)]
mod tests {
    use super::Anderson;

    /// On a linear contraction x ↦ Mx + b with spectral radius 0.99, Anderson reaches
    /// 1e-12 in a small fraction of the plain iteration's ~2700 steps.
    #[test]
    fn anderson_accelerates_a_slow_linear_contraction() {
        let n = 50;
        let map = |x: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let left = if i > 0 { x[i - 1] } else { 0.0 };
                    let right = if i + 1 < n { x[i + 1] } else { 0.0 };
                    0.99 * (0.5 * x[i] + 0.25 * (left + right)) + (i as f64).sin()
                })
                .collect()
        };
        let mut aa = Anderson::new(6);
        let mut x = vec![0.0; n];
        let mut steps = 0;
        loop {
            let g = map(&x);
            let res = g.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            if res < 1e-12 {
                break;
            }
            x = aa.step(&x, &g);
            steps += 1;
            assert!(steps < 300, "no convergence in 300 accelerated steps (residual {res})");
        }
    }
}

//! The fixed point of paper Eq. (3), the softmax Bellman equation, solved in V-form.
//!
//! | file | what |
//! |---|---|
//! | `mod.rs` | the driver [`crate::Evaluator::solve_q`]: warm start, block phase, whole system, Anderson |
//! | `newton.rs` | the one Newton stepper, for a block or the whole system |
//! | `eliminate.rs` | nonlinear elimination after a rejected Newton step |
//! | `line_search.rs` | backtracking on the residual |
//! | `homotopy.rs`, `continuation.rs` | the probability-one homotopy for small stalled blocks and stalled eliminations |
//! | `anderson.rs` | Anderson-accelerated sweeps |
//! | `tuning.rs` | the constants of all of the above |

mod anderson;
pub(crate) mod continuation;
mod eliminate;
mod homotopy;
mod line_search;
pub(crate) mod newton;
pub(crate) mod tuning;

use crate::bellman::gap;
use crate::budget::{Deadline, Q_ADVICE};
use crate::evaluator::{check_finite, remember};
use crate::linalg::kernels::nan_max;
use crate::system::{Passes, StateSystem};
use crate::{Evaluator, QMethod, SolverError};
use anderson::Anderson;
use newton::{Buffers, Newton, Scope, StepTally};
use serde::{Deserialize, Serialize};
use tuning::{ANDERSON_DEPTH, ANDERSON_WARMUP};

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
    ///
    /// [`EvalOptions::eliminate`]: crate::EvalOptions::eliminate
    #[serde(default)]
    pub eliminations: usize,
    /// Of those, the eliminations whose set was solved by the probability-one homotopy,
    /// where its local Newton steps stalled at a ghost of a fixed point.
    #[serde(default)]
    pub homotopy_eliminations: usize,
    /// Newton steps on a block whose Krylov solve stopped at one GMRES cycle short of a
    /// loose forcing term, their iterate taken as the step (see
    /// [`EvalOptions::newton_one_cycle`]).
    ///
    /// [`EvalOptions::newton_one_cycle`]: crate::EvalOptions::newton_one_cycle
    #[serde(default)]
    pub one_cycle_steps: usize,
    /// The Krylov passes of the quasi-Newton steps' linear systems: the iterative blocks'
    /// products and ILU applications, counted as [`crate::SystemStats::product_rows`] and
    /// [`crate::SystemStats::precondition_rows`] are.
    #[serde(default)]
    pub quasi_newton_passes: Passes,
    /// The same for the Newton steps' systems (the block steps' and the whole system's).
    #[serde(default)]
    pub newton_passes: Passes,
}

/// The iterate of a Q solve: V over states, Q and π over rows, Φ(V) over states.
struct Iterate {
    v: Vec<f64>,
    q: Vec<f64>,
    pi: Vec<f64>,
    phi: Vec<f64>,
}

/// What a Q solve has done so far: iterations (sweeps plus steps), plain or accelerated
/// sweeps, what the Newton steps did; and when it must stop
/// ([`crate::SolverOptions::time_limit`]).
#[derive(Default)]
struct Work {
    iterations: usize,
    sweeps: usize,
    tally: StepTally,
    deadline: Deadline,
}

impl Evaluator<'_> {
    /// The fixed point of the evaluator's policy model for rewards `r` (one per row),
    /// solved in V-form: paper Eq. (3) by default, or the maximum-entropy model
    /// ([`crate::PolicyModel::MaxEnt`]), whose weights are π in both phases below, so
    /// that every step is a Newton step, soft policy iteration: it converges from any
    /// start to the model's unique fixed point (see `model/max_ent.rs`).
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
    /// block takes only the steps it needs, faster than whole-system steps on the
    /// generated grids), then checked, and finished if need be, on the whole system. With
    /// [`EvalOptions::warm_start`] the solve starts from the last solution.
    ///
    /// Full Newton from farther away stalls on these problems (I − γP_w is nearly
    /// singular between the start and the solution); the quasi-Newton steps are what gets
    /// it into its region. Where a full Newton step on a block is rejected, the states it
    /// moves most (and their neighbours) are first solved for alone, the rest of the block
    /// held ([`EvalOptions::eliminate`], nonlinear elimination): a rejected step on the
    /// generated grids is a local near-singular mode, and solving it out lets the next
    /// Newton steps through (fewer steps and a faster cold Q solve at N = 300:
    /// `cargo xtask bench-solvers --sizes 300`, with and without `--no-eliminate`).
    /// Otherwise, or where that local solve does not converge, a damped or rejected
    /// Newton step, or one whose linear system could not be solved, sends the block back
    /// to quasi-Newton steps with a 10× tighter switch; a solve that stops improving (no
    /// new best ‖G‖∞ in 30 quasi-Newton steps; where that happens above a switch so
    /// tightened, Newton steps are tried again first), or where 5 Newton steps went
    /// wrong, continues by Anderson-accelerated sweeps. [`EvalOptions::warmup_sweeps`]
    /// Gauss–Seidel sweeps come first.
    ///
    /// [`EvalOptions::eliminate`]: crate::EvalOptions::eliminate
    /// [`EvalOptions::warm_start`]: crate::EvalOptions::warm_start
    /// [`EvalOptions::warmup_sweeps`]: crate::EvalOptions::warmup_sweeps
    pub fn solve_q(&mut self, r: &[f64]) -> Result<QSolution, SolverError> {
        let mdp = self.mdp;
        if r.len() != mdp.n_rows() {
            return Err(SolverError::Dimension(format!(
                "{} rewards for {} rows",
                r.len(),
                mdp.n_rows()
            )));
        }
        check_finite(
            r,
            "the reward r = Fθ",
            "row",
            "θ or the features are not finite, or too large for double precision; lower |θ| or \
             rescale the features",
        )?;
        // The ȳ system's large scratch vectors and the values of its factors are made
        // again by its next solve, which refactorises for the new π
        // ([`Evaluator::factor_y`] gives back the Q system's scratch).
        if let Some(y) = self.y.as_mut() {
            y.release_values();
        }
        let tol = self.opts.q_tol;
        let mut it = self.start(r);
        let mut work =
            Work { deadline: Deadline::after(self.opts.linear.time_limit), ..Default::default() };
        let sweep_budget = self.opts.max_iters * 100;
        if self.opts.q_method == QMethod::FixedPoint {
            self.bellman().apply(r, &it.v, &mut it.q, &mut it.pi, &mut it.phi);
        } else {
            self.warm_up(r, &mut it, &mut work);
            if self.opts.q_method == QMethod::Newton {
                let mut bufs = Buffers::new(self.q_sys.n());
                self.newton_by_blocks(r, &mut it, &mut bufs, &mut work);
                self.bellman().apply(r, &it.v, &mut it.q, &mut it.pi, &mut it.phi);
                let (res, scale) = gap(&it.v, &it.phi);
                if res > tol * scale && res.is_finite() {
                    // What the block solves left: the same steps on the whole system.
                    self.newton_whole(r, &mut it, &mut bufs, &mut work);
                    self.bellman().apply(r, &it.v, &mut it.q, &mut it.pi, &mut it.phi);
                }
            }
        }
        let (mut res, mut scale) = gap(&it.v, &it.phi);
        if self.opts.q_method == QMethod::FixedPoint {
            while res > tol * scale
                && res.is_finite()
                && work.sweeps < sweep_budget
                && !work.deadline.passed()
            {
                (res, scale) = self.plain_sweep(r, &mut it, &mut work);
            }
        } else if res > tol * scale && res.is_finite() {
            (res, scale) = self.accelerated_sweeps(r, &mut it, &mut work, sweep_budget);
        }
        // A reward within double precision can still give values beyond it (V up to
        // max |r| / (1 − γ)): an overflow is its own error, not a residual of NaN.
        if let Some(e) = overflow(r, &it) {
            return Err(e);
        }
        if res.is_nan() || res > tol * scale || !scale.is_finite() {
            let what = format!("the softmax fixed point of Eq. (3) ({:?})", self.opts.q_method);
            if work.deadline.passed() {
                return Err(work.deadline.error(what, work.iterations, res));
            }
            return Err(SolverError::NotConverged {
                what,
                iterations: work.iterations,
                residual: res,
                advice: Q_ADVICE,
            });
        }
        // The Newton steps' preconditioner values are not read again before the next
        // solve sets them (the derivative systems set their own weights).
        self.q_sys.release_preconditioner_values();
        // Report the consistent triple: V = Σ π Q at the returned Q.
        if self.opts.warm_start {
            remember(&mut self.last_v, &it.phi);
        }
        let Iterate { q, phi, pi, .. } = it;
        Ok(QSolution {
            q,
            v: phi,
            pi,
            iterations: work.iterations,
            residual: res,
            eliminations: work.tally.made,
            homotopy_eliminations: work.tally.by_homotopy,
            one_cycle_steps: work.tally.one_cycle,
            quasi_newton_passes: work.tally.quasi_newton,
            newton_passes: work.tally.newton,
        })
    }

    /// The starting iterate: V = 0, or with [`crate::EvalOptions::warm_start`] the last
    /// solution where that is closer to a fixed point (not for [`QMethod::FixedPoint`]).
    fn start(&self, r: &[f64]) -> Iterate {
        let mdp = self.mdp;
        let mut it = Iterate {
            v: vec![0.0; mdp.n_states()],
            q: vec![0.0; mdp.n_rows()],
            pi: vec![0.0; mdp.n_rows()],
            phi: vec![0.0; mdp.n_states()],
        };
        if self.opts.warm_start && self.opts.q_method != QMethod::FixedPoint {
            if let Some(last) = &self.last_v {
                let bell = self.bellman();
                bell.apply(r, last, &mut it.q, &mut it.pi, &mut it.phi);
                let warm = gap(last, &it.phi).0;
                bell.apply(r, &it.v, &mut it.q, &mut it.pi, &mut it.phi);
                let cold = gap(&it.v, &it.phi).0;
                if warm < cold {
                    it.v.copy_from_slice(last);
                }
            }
        }
        it
    }

    /// The Gauss–Seidel warm-up sweeps ([`crate::EvalOptions::warmup_sweeps`], at least
    /// [`ANDERSON_WARMUP`] for [`QMethod::Anderson`]), stopped early once max |ΔV| ≤
    /// 10⁻³·max(1, ‖V‖∞).
    fn warm_up(&self, r: &[f64], it: &mut Iterate, work: &mut Work) {
        let sweeps = if self.opts.q_method == QMethod::Anderson {
            self.opts.warmup_sweeps.max(ANDERSON_WARMUP)
        } else {
            self.opts.warmup_sweeps
        };
        for _ in 0..sweeps {
            if work.deadline.passed() {
                break;
            }
            let (change, sc) = self.gauss_seidel_sweep(r, &mut it.v, &mut it.q, &mut it.pi);
            work.iterations += 1;
            if change.is_nan() || change <= 1e-3 * sc {
                break;
            }
        }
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
        let bell = self.bellman();
        let mut change: f64 = 0.0;
        let mut scale: f64 = 1.0;
        for p in 0..self.q_sys.n() {
            let s = self.q_sys.state(p);
            let new = bell.state_update(r, v, s, q, pi);
            change = nan_max(change, (new - v[s]).abs());
            scale = nan_max(scale, new.abs());
            v[s] = new;
        }
        (change, scale)
    }

    /// The Newton steps block by block, level by level of the condensation (the blocks of
    /// a level are independent: the large ones are shared out between two threads).
    /// Each block's tolerance is relative to max(1, |V|) over the lower levels and
    /// itself, whichever thread solves it, so the result does not depend on the threads.
    fn newton_by_blocks(
        &mut self,
        r: &[f64],
        it: &mut Iterate,
        bufs: &mut Buffers,
        work: &mut Work,
    ) {
        let bell = self.bellman();
        let mut floor: f64 = 1.0;
        let levels = self.q_sys.levels();
        for level in levels.iter() {
            let there = self.q_sys.split_level(level);
            let opts = &self.opts;
            let deadline = work.deadline;
            // `blocks` of the level on `sys`, in the iterate `it` with the buffers `bufs`;
            // (steps, max of the blocks' scales, what the steps did).
            let run_all =
                |blocks: &[usize], sys: &mut StateSystem, it: &mut Iterate, b: &mut Buffers| {
                    let tally = StepTally::default();
                    let mut newton = Newton { bell, opts, sys, tally, deadline };
                    let (mut total, mut scale) = (0, floor);
                    for &bi in blocks {
                        let (st, sc) = newton.run_block(bi, r, floor, &mut it.v, b);
                        total += st;
                        scale = scale.max(sc);
                    }
                    (total, scale, newton.tally)
                };
            let (steps, scale, tally) = if there.is_empty() {
                run_all(level, &mut self.q_sys, it, bufs)
            } else {
                // The other thread works on a copy of V (its blocks' Q and π are in its
                // own buffers) and on a copy of the system holding its blocks, merged
                // back after.
                let here: Vec<usize> =
                    level.iter().copied().filter(|b| !there.contains(b)).collect();
                let mut copy = self.q_sys.detach(&there);
                let mut it2 =
                    Iterate { v: it.v.clone(), q: Vec::new(), pi: Vec::new(), phi: Vec::new() };
                let mut bufs2 = Buffers::new(bufs.delta.len());
                // Each thread's buffers grown here, not on the thread.
                bufs.reserve(&self.q_sys, self.mdp, &here);
                bufs2.reserve(&copy, self.mdp, &there);
                let sys = &mut self.q_sys;
                let ((st_a, sc_a, mut tally_a), (st_b, sc_b, tally_b)) = rayon::join(
                    || run_all(&here, sys, it, bufs),
                    || run_all(&there, &mut copy, &mut it2, &mut bufs2),
                );
                // V of the other thread's blocks (Q and π on every state are recomputed
                // from V after the last level).
                for &bi in &there {
                    for p in copy.block_range(bi) {
                        let s = copy.state(p);
                        it.v[s] = it2.v[s];
                    }
                }
                self.q_sys.attach(copy, &there);
                tally_a.add(tally_b);
                (st_a + st_b, sc_a.max(sc_b), tally_a)
            };
            work.iterations += steps;
            work.tally.add(tally);
            floor = scale;
        }
    }

    /// The Newton steps on the whole system at once, from where the block solves left
    /// the iterate.
    fn newton_whole(&mut self, r: &[f64], it: &mut Iterate, bufs: &mut Buffers, work: &mut Work) {
        let bell = self.bellman();
        let mut newton = Newton {
            bell,
            opts: &self.opts,
            sys: &mut self.q_sys,
            tally: StepTally::default(),
            deadline: work.deadline,
        };
        let (steps, _, _) = newton.solve(Scope::Whole, r, 1.0, &mut it.v, bufs);
        work.iterations += steps;
        work.tally.add(newton.tally);
    }

    /// A plain sweep V ← Φ(V); the new residual and scale.
    fn plain_sweep(&self, r: &[f64], it: &mut Iterate, work: &mut Work) -> (f64, f64) {
        std::mem::swap(&mut it.v, &mut it.phi);
        self.bellman().apply(r, &it.v, &mut it.q, &mut it.pi, &mut it.phi);
        work.iterations += 1;
        work.sweeps += 1;
        gap(&it.v, &it.phi)
    }

    /// Anderson-accelerated sweeps until ‖Φ(V) − V‖∞ ≤ q_tol·max(1, ‖V‖∞) or `budget`
    /// sweeps in all; a step that does not lower the residual is replaced by a plain one
    /// and the history restarts. Returns the residual and scale reached.
    fn accelerated_sweeps(
        &self,
        r: &[f64],
        it: &mut Iterate,
        work: &mut Work,
        budget: usize,
    ) -> (f64, f64) {
        let tol = self.opts.q_tol;
        let (mut res, mut scale) = gap(&it.v, &it.phi);
        let mut anderson = Anderson::new(ANDERSON_DEPTH);
        let mut next = Iterate {
            v: Vec::new(),
            q: vec![0.0; it.q.len()],
            pi: vec![0.0; it.pi.len()],
            phi: vec![0.0; it.phi.len()],
        };
        while res > tol * scale
            && res.is_finite()
            && work.sweeps < budget
            && !work.deadline.passed()
        {
            next.v = anderson.step(&it.v, &it.phi);
            self.bellman().apply(r, &next.v, &mut next.q, &mut next.pi, &mut next.phi);
            let (res2, scale2) = gap(&next.v, &next.phi);
            work.iterations += 1;
            work.sweeps += 1;
            if res2.is_finite() && res2 < res {
                std::mem::swap(it, &mut next);
                (res, scale) = (res2, scale2);
            } else {
                anderson.clear();
                (res, scale) = self.plain_sweep(r, it, work);
            }
        }
        (res, scale)
    }
}

/// The error where the Q solve's iterate is not finite (V, Q or π: an overflow of the
/// values, or of the softmax, at a reward too large for double precision), naming the
/// first such entry, the largest |r| and what to change; `None` where all are finite.
fn overflow(r: &[f64], it: &Iterate) -> Option<SolverError> {
    let r_max = crate::linalg::kernels::norm_inf(r);
    [(&it.phi, "V", "state"), (&it.q, "Q", "row"), (&it.pi, "π", "row")].into_iter().find_map(
        |(x, what, unit)| {
            let i = x.iter().position(|v| !v.is_finite())?;
            Some(SolverError::NonFinite(format!(
                "{what} of the softmax fixed point (Eq. 3) is {} at {unit} {i}, with max |r| = \
                 {} (values reach max |r| / (1 − γ)): the reward r = Fθ is too large for \
                 double precision; lower |θ| or rescale the features",
                x[i],
                mdp::Short(r_max)
            )))
        },
    )
}

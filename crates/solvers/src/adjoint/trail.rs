//! The adjoint pipeline where ∂J/∂ȳ is known before ȳ: ȳ and ψ side by side, and φ's
//! transposed solve trailing ψ's level by level (on two threads where the system is
//! large), [`Evaluator::y_bar_adjoint_and_gradient`].

use super::{YAdjoint, add_gamma_t_alpha, adjoint_total, check_dj_dq};
use crate::derivative::contrast_row;
use crate::evaluator::remember;
use crate::system::{LevelHooks, Solve, StateSystem};
use crate::y_bar::{YBar, YPart, y_on_states};
use crate::{Evaluator, Features, GradientMode, QSolution, SolverError};
use mdp::Mdp;
use std::sync::Arc;

/// When φ's blocks may be solved while ψ is being solved
/// ([`Evaluator::y_bar_adjoint_and_gradient`]), made once per task: the rows of a state
/// feed φ's right-hand side β = γTᵀα once α is known on them, which for a transient
/// state is once ψ's level holding it is solved.
pub(crate) struct TrailPlan {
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
/// are taken in, and the rows of their states' α into β, group by group in a fixed
/// order; then β is added to the level's right-hand sides.
///
/// α = ∂J/∂Q + ψ π c is not held over rows, nor c: each row's is made from ψ and ȳ on
/// states when it is read ([`PhiAfterPsi::alpha`]), the same arithmetic. Two vectors over
/// rows were 294 MB of the gradient's peak at N = 1000 (18.4 M rows), the two over
/// states that replace them 41 MB.
struct PhiAfterPsi<'e> {
    mdp: &'e Mdp,
    gamma: f64,
    pi: &'e [f64],
    /// ȳ over states, whose contrast c(s, a) = Σ T ȳ − ȳ(s) enters α.
    y: &'e [f64],
    dj_dq: &'e [f64],
    plan: &'e TrailPlan,
    y_sys: &'e StateSystem,
    psi_levels: Arc<Vec<Vec<usize>>>,
    rx: std::sync::mpsc::Receiver<Vec<f64>>,
    /// ψ levels taken in so far.
    done: u32,
    /// ψ over states, where `has_psi` (elsewhere α = ∂J/∂Q).
    psi: Vec<f64>,
    has_psi: Vec<bool>,
    beta: Vec<f64>,
}

impl PhiAfterPsi<'_> {
    /// α(r) = ∂J/∂Q(r) + ψ(s) π(r) c(r) for row r of state s, with the ψ taken in so far.
    fn alpha(&self, r: usize) -> f64 {
        let s = self.mdp.row_state(r);
        if self.has_psi[s] {
            self.dj_dq[r] + self.psi[s] * self.pi[r] * contrast_row(self.mdp, self.y, r)
        } else {
            self.dj_dq[r]
        }
    }

    /// β += γ Tᵀα over the rows of state `s`.
    fn feed(&mut self, s: usize) {
        let mut beta = std::mem::take(&mut self.beta);
        add_gamma_t_alpha(self.mdp, self.gamma, self.mdp.rows(s), |r| self.alpha(r), &mut beta);
        self.beta = beta;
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
                    let s = self.y_sys.state(p);
                    (self.psi[s], self.has_psi[s]) = (vals[at], true);
                    at += 1;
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

impl Evaluator<'_> {
    /// [`Evaluator::y_bar_and_adjoint`] followed by [`Evaluator::adjoint_gradient_with`]
    /// for an objective whose ∂J/∂ȳ (`dj_dy`) does not depend on ȳ, with φ's transposed
    /// solve trailing ψ's: on two threads, ψ on this one, and on the other ȳ, then φ's
    /// set-up, then φ level by level of the Q system as soon as ψ is solved on the states
    /// whose rows reach the level (the top level of both is the initial DFA state's
    /// layer, solved first). ψ is much the longer solve, and φ's upper levels then hide
    /// inside ψ's lower ones.
    ///
    /// The results are ȳ and ψ of [`Evaluator::y_bar_and_adjoint`] bit for bit, and
    /// its gradient to rounding: β = γTᵀα is summed group by group of ψ's levels rather
    /// than in row order, and added to the pushes of the levels above rather than taking
    /// them. One thread or two, the same arithmetic.
    pub(crate) fn y_bar_adjoint_and_gradient(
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
        let x = self.weights_of(sol, mode);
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
        let (q_sys, last_phi) = (&mut self.q_sys, &mut self.last_phi);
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
            let y = y_on_states(accepting, ys, z);
            q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
            let mut hooks = PhiAfterPsi {
                mdp,
                gamma,
                pi: &sol.pi,
                y: &y,
                dj_dq,
                plan: &plan,
                y_sys: ys,
                psi_levels: ys.levels(),
                rx,
                done: 0,
                psi: vec![0.0; mdp.n_states()],
                has_psi: vec![false; mdp.n_states()],
                beta: vec![0.0; mdp.n_states()],
            };
            // The rows whose α does not involve ψ first.
            for s in 0..mdp.n_states() {
                if plan.group[s] == 0 {
                    hooks.feed(s);
                }
            }
            let mut phi = vec![0.0; q_sys.n()];
            q_sys.solve_transpose(&mut phi, Solve::from(last_phi.as_deref()), &mut hooks)?;
            if warm {
                remember(last_phi, &phi);
            }
            Ok(adjoint_total(mdp, q_sys, features, |r| hooks.alpha(r), &x, &phi))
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
        let y = yp.finish_y(z, &b, warm)?;
        Ok((y, YAdjoint { psi }, grad))
    }
}

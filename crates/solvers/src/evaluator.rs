//! [`Evaluator`]: Q, π, ȳ and their derivatives for one MDP at any θ, with every
//! θ-independent structure made once. Its methods live beside the equations they
//! compute: [`crate::q`] (Eq. 3), [`crate::y_bar`] (Eq. 5), [`crate::derivative`]
//! (Eqs. 7–9) and [`crate::adjoint`] (gradients).
//!
//! Notation (paper Secs. 3–4, paper notes "Solve in V-form"): rows are the enabled
//! state–action pairs, r = Fθ, Q over rows, V(s) = Σ_a π(s,a) Q(s,a) over states (0 at
//! terminal states), P_x(s,s') = Σ_a x(s,a) T(s,a,s').

use crate::adjoint::TrailPlan;
use crate::bellman::Bellman;
use crate::system::{StateSystem, SystemStats};
use crate::y_bar::{Target, YPart};
use crate::{EvalOptions, GradientMode, PolicyModel, QSolution, SolverError};
use mdp::Mdp;
use std::sync::Arc;

/// Q, π, ȳ and derivatives for one MDP, with every θ-independent structure made once.
pub struct Evaluator<'a> {
    pub(crate) mdp: &'a Mdp,
    pub(crate) gamma: f64,
    /// How V and π follow from Q ([`PolicyModel::Boltzmann`], paper Eq. 3, unless
    /// [`Evaluator::with_policy_model`] says otherwise).
    pub(crate) model: PolicyModel,
    pub(crate) opts: EvalOptions,
    pub(crate) q_sys: StateSystem,
    pub(crate) y: Option<YPart>,
    /// V of the last converged Q solve, the start of the next one
    /// ([`EvalOptions::warm_start`]).
    pub(crate) last_v: Option<Vec<f64>>,
    /// φ of the last adjoint gradient, the start of the next one's (per block, where its
    /// residual is the smaller; [`EvalOptions::warm_start`]).
    pub(crate) last_phi: Option<Vec<f64>>,
    /// Made on the first [`Evaluator::y_bar_adjoint_and_gradient`].
    pub(crate) trail_plan: Option<Arc<TrailPlan>>,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `mdp` with discount `gamma` ∈ (0, 1). A `target` (S̄_F and
    /// Reach(S̄_F), per state) enables ȳ; pass `None` for a plain MDP.
    pub fn new(
        mdp: &'a Mdp,
        gamma: f64,
        target: Option<Target>,
        opts: EvalOptions,
    ) -> Result<Self, SolverError> {
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(SolverError::Dimension(format!(
                "γ = {} must lie in (0, 1)",
                mdp::Short(gamma)
            )));
        }
        let n = mdp.n_states();
        let non_terminal: Vec<bool> = (0..n).map(|s| !mdp.is_terminal(s)).collect();
        let q_sys = StateSystem::new(mdp, &non_terminal, gamma, &opts.linear)?;
        let y = target.map(|t| YPart::new(mdp, t, &opts.linear)).transpose()?;
        Ok(Self {
            mdp,
            gamma,
            model: PolicyModel::default(),
            opts,
            q_sys,
            y,
            last_v: None,
            last_phi: None,
            trail_plan: None,
        })
    }

    /// This evaluator under policy model `model` (every later solve; the structures made
    /// by [`Evaluator::new`] do not depend on it).
    pub fn with_policy_model(mut self, model: PolicyModel) -> Self {
        self.set_policy_model(model);
        self
    }

    /// Every later solve under policy model `model` (the last solution, of another
    /// model's fixed point, is then no start).
    pub fn set_policy_model(&mut self, model: PolicyModel) {
        if model != self.model {
            self.last_v = None;
        }
        self.model = model;
    }

    /// The policy model.
    pub fn policy_model(&self) -> PolicyModel {
        self.model
    }

    /// The MDP.
    pub fn mdp(&self) -> &'a Mdp {
        self.mdp
    }

    /// Statistics of the Q system and of the ȳ system.
    pub fn stats(&self) -> (SystemStats, Option<SystemStats>) {
        (self.q_sys.stats().clone(), self.y.as_ref().map(|y| y.sys.stats().clone()))
    }

    /// The Bellman map of this evaluator's MDP and discount.
    pub(crate) fn bellman(&self) -> Bellman<'a> {
        Bellman { mdp: self.mdp, gamma: self.gamma, model: self.model }
    }

    /// The preconditioner weights for a derivative system in `mode`: `None` for π or a
    /// model whose Newton weights are nonnegative (an M-matrix already), the model's
    /// quasi-Newton weights for signed ones.
    pub(crate) fn preconditioner_weights(
        &self,
        sol: &QSolution,
        mode: GradientMode,
    ) -> Option<Vec<f64>> {
        let mdp = self.mdp;
        match mode {
            GradientMode::Exact if self.model.signed_weights() => Some(
                (0..mdp.n_rows())
                    .map(|r| {
                        let c = sol.q[r] - sol.v[mdp.row_state(r)];
                        self.model.quasi_weight(sol.pi[r], c)
                    })
                    .collect(),
            ),
            _ => None,
        }
    }

    /// The per-row weights x of the derivative system in `mode`: π (Eq. 7, borrowed) or
    /// the model's Newton weights w (the exact derivative).
    pub(crate) fn weights_of<'s>(
        &self,
        sol: &'s QSolution,
        mode: GradientMode,
    ) -> std::borrow::Cow<'s, [f64]> {
        match mode {
            GradientMode::Paper => std::borrow::Cow::Borrowed(&sol.pi),
            GradientMode::Exact => (0..self.mdp.n_rows())
                .map(|r| {
                    self.model.newton_weight(sol.pi[r], sol.q[r], sol.v[self.mdp.row_state(r)])
                })
                .collect(),
        }
    }
}

/// Every entry of `x` (`what`, indexed by `unit`) is finite; the error names the first
/// that is not, and what to change (`advice`).
pub(crate) fn check_finite(
    x: &[f64],
    what: &str,
    unit: &str,
    advice: &str,
) -> Result<(), SolverError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            Err(SolverError::NonFinite(format!("{what} is {} at {unit} {i}: {advice}", x[i])))
        }
    }
}

/// Keeps a copy of `v` in `slot` for the next solve's start, in the slot's own buffer
/// once it has one (a fresh vector per call, of megabytes at N = 300, costs page faults).
pub(crate) fn remember(slot: &mut Option<Vec<f64>>, v: &[f64]) {
    match slot {
        Some(last) if last.len() == v.len() => last.copy_from_slice(v),
        _ => *slot = Some(v.to_vec()),
    }
}

//! The J of phases (c) and (d) and its gradient by the adjoint method.

use super::setup::demonstrated_rows;
use super::*;
use solvers::{Assembly, DjDy, Evaluator, Features, GradientRequest, Passes, QSolution, YBar};

/// One evaluation's J and ∇J, and its Q solve's Krylov passes.
pub(super) type Evaluation = (f64, Vec<f64>, QPasses);

/// The Krylov passes of a Q solve's quasi-Newton steps and of its Newton steps
/// (`QSolution::quasi_newton_passes`, `newton_passes`).
#[derive(Copy, Clone, Debug, Default)]
pub(super) struct QPasses {
    pub quasi_newton: Passes,
    pub newton: Passes,
}

/// The J of phases (c) and (d), −Σ_{(s̄,a)∈D} log π(s̄,a) − μ Σ_{s̄∈S̄_I} ȳ(s̄), and its
/// gradient.
pub(super) struct BenchObjective<'a> {
    features: &'a Features,
    mode: GradientMode,
    variant: Variant,
    /// The pairs of D.
    demo_rows: Vec<usize>,
    /// S̄_I.
    initial: Vec<usize>,
    /// ∂J/∂ȳ = −μ on S̄_I, whatever ȳ is (g = sum).
    dj_dy: Vec<f64>,
}

impl<'a> BenchObjective<'a> {
    pub(super) fn new(
        pm: &mdp::Mdp,
        features: &'a Features,
        mode: GradientMode,
        variant: Variant,
    ) -> Self {
        let initial: Vec<usize> = pm.initial().collect();
        let mut dj_dy = vec![0.0; pm.n_states()];
        for &s in &initial {
            dj_dy[s] = -MU;
        }
        Self { features, mode, variant, demo_rows: demonstrated_rows(pm), initial, dj_dy }
    }

    /// The features J is differentiated along.
    pub(super) fn features(&self) -> &'a Features {
        self.features
    }

    /// One J and ∇J at θ: Q, then ȳ beside its adjoint ψ, and the adjoint φ of Q trailing
    /// ψ (as `irl` evaluates J_mle + μ·sum ȳ); beside them, the Q solve's Krylov passes.
    pub(super) fn full(&self, ev: &mut Evaluator<'_>, theta: &[f64]) -> anyhow::Result<Evaluation> {
        let pm = ev.mdp();
        let sol = ev.solve_q(&self.features.reward(theta))?;
        let mut dj_dq = vec![0.0; pm.n_rows()];
        let mut j = 0.0;
        for &row in &self.demo_rows {
            j -= sol.pi[row].ln();
            dj_dq[row] -= 1.0;
            for a in pm.rows(pm.row_state(row)) {
                dj_dq[a] += sol.pi[a];
            }
        }
        let (y, grad) = self.y_bar_and_gradient(ev, &sol, &dj_dq)?;
        for &s in &self.initial {
            j -= MU * y.y[s];
        }
        Ok((j, grad, QPasses { quasi_newton: sol.quasi_newton_passes, newton: sol.newton_passes }))
    }

    /// ȳ and ∇J from Q's solution and ∂J/∂Q: ȳ beside its adjoint ψ with the adjoint φ of
    /// Q trailing ψ (`Assembly::Adjoint`), or (`--no-trail`) φ after both
    /// (`Assembly::AdjointSideBySide`), through `Evaluator::gradient`.
    fn y_bar_and_gradient(
        &self,
        ev: &mut Evaluator<'_>,
        sol: &QSolution,
        dj_dq: &[f64],
    ) -> anyhow::Result<(YBar, Vec<f64>)> {
        let assembly =
            if self.variant.trail { Assembly::Adjoint } else { Assembly::AdjointSideBySide };
        let request = GradientRequest {
            features: self.features,
            mode: self.mode,
            dj_dq,
            dj_dy: DjDy::Constant(&self.dj_dy),
            assembly,
        };
        let (y, grad) = ev.gradient(sol, &request)?;
        let y = y.ok_or_else(|| anyhow::anyhow!("the gradient of J_side came without ȳ"))?;
        Ok((y, grad))
    }
}

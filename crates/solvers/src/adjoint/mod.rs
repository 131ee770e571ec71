//! Gradients of a scalar objective J(Q, ȳ) with respect to θ.
//!
//! [`Evaluator::gradient`] is the one entry point: it takes ∂J/∂Q and ∂J/∂ȳ and
//! chooses the assembly itself, forward (k solves per system: [`crate::derivative`]) or
//! adjoint (one transposed solve per system, whatever k), and for the adjoint the
//! pipeline: ψ beside ȳ and φ trailing ψ ([`trail`]) where ∂J/∂ȳ is known before ȳ.
//! The adjoint equations:
//!
//! ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ on the transient states, α = ∂J/∂Q + ψ(s) π c with
//! c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s), φ = (I − γP_x)⁻ᵀ γ Tᵀα, and
//! dJ/dθ = Fᵀ(α + x φ(s)), x = π (Eq. 7) or w (the exact derivative).
//!
//! The pipelines are chosen by [`Assembly`], so that tests and benches can compare them
//! through the one entry point; the pieces are private to the crate.

mod trail;

pub(crate) use trail::TrailPlan;

use crate::evaluator::{check_finite, remember};
use crate::system::{NoHooks, Solve, StateSystem};
use crate::y_bar::YBar;
use crate::{Evaluator, Features, GradientMode, QSolution, SolverError};
use mdp::Mdp;
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// The adjoint of ȳ for one π and one ∂J/∂ȳ: ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ on the transient
/// states, from [`Evaluator::y_bar_and_adjoint`], for [`Evaluator::adjoint_gradient_with`].
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct YAdjoint {
    /// ψ over the transient states, in the ȳ system's order.
    pub(crate) psi: Vec<f64>,
}

/// How an objective depends on ȳ.
#[derive(Clone, Copy)]
pub enum DjDy<'d> {
    /// Not at all (J_mle alone, or μ = 0).
    None,
    /// ∂J/∂ȳ per state, known before ȳ (it does not depend on ȳ: J_side with a sum or
    /// mean of ȳ over the initial states).
    Constant(&'d [f64]),
    /// ∂J/∂ȳ per state as a function of ȳ (J_side with a soft minimum).
    OfY(&'d dyn Fn(&YBar) -> Vec<f64>),
}

/// How a gradient is assembled. Every choice gives the same gradient up to rounding;
/// they differ in speed, and the adjoint pipelines are there to be compared (tests,
/// `cargo xtask bench-solvers`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Assembly {
    /// Adjoint from two features up, forward for one.
    #[default]
    Auto,
    /// dQ/dθ and dȳ/dθ column by column, then the chain rule.
    Forward,
    /// The adjoint method: where ∂J/∂ȳ is known before ȳ ([`DjDy::Constant`]), ȳ and ψ
    /// side by side with φ trailing ψ level by level (on two threads where the system is
    /// large); otherwise as [`Assembly::AdjointSequential`].
    Adjoint,
    /// The adjoint method, one solve after the other: ȳ, then ψ, then φ.
    AdjointSequential,
    /// The adjoint method with ȳ and ψ side by side (for [`DjDy::Constant`]), then φ:
    /// ȳ and the gradient of [`Assembly::AdjointSequential`], bit for bit.
    AdjointSideBySide,
}

/// What [`Evaluator::gradient`] is asked for: the features F (r = Fθ), which derivative of
/// Q, the explicit partial derivatives of J, and the assembly.
#[derive(Clone, Copy)]
pub struct GradientRequest<'r> {
    /// The features.
    pub features: &'r Features,
    /// Which derivative of Q (paper notes, "Eq. (7) is an approximation").
    pub mode: GradientMode,
    /// ∂J/∂Q per row.
    pub dj_dq: &'r [f64],
    /// ∂J/∂ȳ.
    pub dj_dy: DjDy<'r>,
    /// Forward or adjoint.
    pub assembly: Assembly,
}

/// What to change where ∂J/∂Q or ∂J/∂ȳ is not finite: the caller's derivative, or, from
/// an objective of θ (the command line's), the θ, μ or λ it came from.
const DJ_ADVICE: &str = "give a finite derivative of J (from an objective of θ: lower |θ|, μ or λ)";

/// ∂J/∂Q has one finite entry per row.
pub(crate) fn check_dj_dq(dj_dq: &[f64], nr: usize) -> Result<(), SolverError> {
    if dj_dq.len() != nr {
        return Err(SolverError::Dimension(format!(
            "∂J/∂Q has {} entries for {nr} rows",
            dj_dq.len()
        )));
    }
    check_finite(dj_dq, "∂J/∂Q", "row", DJ_ADVICE)
}

/// ∂J/∂ȳ has one finite entry per state.
fn check_dj_dy(dj_dy: &[f64], ns: usize) -> Result<(), SolverError> {
    if dj_dy.len() != ns {
        return Err(SolverError::Dimension(format!(
            "∂J/∂ȳ has {} entries for {ns} states",
            dj_dy.len()
        )));
    }
    check_finite(dj_dy, "∂J/∂ȳ", "state", DJ_ADVICE)
}

/// β += γ Tᵀα over the rows `rows`: the right-hand side of φ's system
/// (I − γP_x)ᵀ φ = γTᵀα, per state.
pub(crate) fn add_gamma_t_alpha(
    mdp: &Mdp,
    gamma: f64,
    rows: Range<usize>,
    alpha: impl Fn(usize) -> f64,
    beta: &mut [f64],
) {
    for r in rows {
        let a = alpha(r);
        let (t, pr) = mdp.transitions(r);
        for (&s2, &p) in t.iter().zip(pr) {
            beta[s2 as usize] += gamma * a * p;
        }
    }
}

/// The adjoint gradient dJ/dθ = Fᵀ(α + x ⊙ φ(s)) from α, the weights x and φ on the
/// active indices of `q_sys`.
pub(crate) fn adjoint_total(
    mdp: &Mdp,
    q_sys: &StateSystem,
    features: &Features,
    alpha: impl Fn(usize) -> f64,
    x: &[f64],
    phi: &[f64],
) -> Vec<f64> {
    let phi_state = q_sys.scatter(phi, 1, mdp.n_states());
    features.transpose_times_by(|r| alpha(r) + x[r] * phi_state[mdp.row_state(r)])
}

impl Evaluator<'_> {
    /// dJ/dθ of a scalar objective J(Q, ȳ) at the Q solution `sol`, and ȳ where J depends
    /// on it (computed on the way). The one way to ask for a gradient: forward or
    /// adjoint by `request.assembly`, and for the adjoint with ∂J/∂ȳ known before ȳ, ȳ
    /// and ψ side by side with φ trailing ψ (on two threads where the system is large).
    pub fn gradient(
        &mut self,
        sol: &QSolution,
        request: &GradientRequest,
    ) -> Result<(Option<YBar>, Vec<f64>), SolverError> {
        let GradientRequest { features, mode, dj_dq, dj_dy, assembly } = *request;
        let adjoint = match assembly {
            Assembly::Forward => false,
            Assembly::Auto => features.n_features() >= 2,
            Assembly::Adjoint | Assembly::AdjointSequential | Assembly::AdjointSideBySide => true,
        };
        if let (true, DjDy::Constant(dj_dy)) = (adjoint, dj_dy) {
            match assembly {
                Assembly::AdjointSequential => {}
                Assembly::AdjointSideBySide => {
                    let (y, psi) = self.y_bar_and_adjoint(&sol.pi, dj_dy)?;
                    let grad =
                        self.adjoint_gradient_with(sol, features, mode, dj_dq, Some((&y, &psi)))?;
                    return Ok((Some(y), grad));
                }
                _ => {
                    let (y, _, grad) =
                        self.y_bar_adjoint_and_gradient(sol, features, mode, dj_dq, dj_dy)?;
                    return Ok((Some(y), grad));
                }
            }
        }
        let y = match dj_dy {
            DjDy::None => None,
            _ => Some(self.y_bar(&sol.pi)?),
        };
        let of_y = |y: &YBar| match dj_dy {
            DjDy::None => None,
            DjDy::Constant(d) => Some(d.to_vec()),
            DjDy::OfY(f) => Some(f(y)),
        };
        let side = y.as_ref().and_then(|y| of_y(y).map(|d| (y, d)));
        let grad = if adjoint {
            let psi = match &side {
                Some((y, d)) => Some((*y, self.y_adjoint(&sol.pi, d)?)),
                None => None,
            };
            self.adjoint_gradient_with(
                sol,
                features,
                mode,
                dj_dq,
                psi.as_ref().map(|(y, p)| (*y, p)),
            )?
        } else {
            self.forward_gradient(
                sol,
                features,
                mode,
                dj_dq,
                side.as_ref().map(|(y, d)| (*y, d.as_slice())),
            )?
        };
        Ok((y, grad))
    }

    /// dJ/dθ = dQ/dθᵀ ∂J/∂Q + dȳ/dθᵀ ∂J/∂ȳ, column by column.
    fn forward_gradient(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
        dj_dq: &[f64],
        side: Option<(&YBar, &[f64])>,
    ) -> Result<Vec<f64>, SolverError> {
        check_dj_dq(dj_dq, self.mdp.n_rows())?;
        let k = features.n_features();
        let dq = self.dq_dtheta(sol, features, mode)?;
        let nr = dj_dq.len();
        let mut grad: Vec<f64> = (0..k)
            .map(|j| dq.dq[j * nr..(j + 1) * nr].iter().zip(dj_dq).map(|(a, b)| a * b).sum())
            .collect();
        if let Some((y, dj_dy)) = side {
            check_dj_dy(dj_dy, self.mdp.n_states())?;
            let dy = self.dy_dtheta(&sol.pi, y, &dq)?;
            let ns = dj_dy.len();
            for (j, gj) in grad.iter_mut().enumerate() {
                *gj += dy[j * ns..(j + 1) * ns].iter().zip(dj_dy).map(|(a, b)| a * b).sum::<f64>();
            }
        }
        Ok(grad)
    }

    /// ∂J/∂ȳ (per state) on the transient states: the right-hand side of ψ.
    pub(crate) fn psi_rhs(&mut self, dj_dy: &[f64]) -> Result<Vec<f64>, SolverError> {
        check_dj_dy(dj_dy, self.mdp.n_states())?;
        let y = self.y_part()?;
        Ok((0..y.sys.n()).map(|p| dj_dy[y.sys.state(p)]).collect())
    }

    /// [`Evaluator::y_bar`] and the adjoint ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ of an objective whose
    /// ∂J/∂ȳ (`dj_dy`, per state) does not depend on ȳ, as for J_side with a sum or mean
    /// of ȳ over the initial states: both solves share the factorisation and run side by
    /// side on two threads where the system is large; the results are those of
    /// [`Evaluator::y_bar`] and of [`Evaluator::y_adjoint`], bit for bit.
    pub(crate) fn y_bar_and_adjoint(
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
        let (fwd, tr, _) = y.sys.solve_both_then(
            (&mut z, y.last_y.as_deref()),
            (&mut psi, y.last_psi.as_deref()),
            |_: &StateSystem, _: &[usize], _: &[f64]| {},
            |_: &StateSystem, _: &[f64]| {},
        );
        fwd?;
        tr?;
        if warm {
            remember(&mut y.last_psi, &psi);
        }
        Ok((y.finish_y(z, &b, warm)?, YAdjoint { psi }))
    }

    /// The adjoint of ȳ alone, ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ (`dj_dy` per state), for
    /// [`Evaluator::adjoint_gradient_with`]; [`Evaluator::y_bar_and_adjoint`] solves it
    /// beside ȳ where ∂J/∂ȳ is known before ȳ.
    pub(crate) fn y_adjoint(&mut self, pi: &[f64], dj_dy: &[f64]) -> Result<YAdjoint, SolverError> {
        let warm = self.opts.warm_start;
        self.factor_y(pi)?;
        let mut psi = self.psi_rhs(dj_dy)?;
        let yp = self.y_part()?;
        yp.sys.solve_transpose(&mut psi, Solve::from(yp.last_psi.as_deref()), &mut NoHooks)?;
        if warm {
            remember(&mut yp.last_psi, &psi);
        }
        Ok(YAdjoint { psi })
    }

    /// dJ/dθ of a scalar objective J(Q, ȳ) by the adjoint method, with ψ already solved
    /// (by [`Evaluator::y_adjoint`] or [`Evaluator::y_bar_and_adjoint`], for the same π
    /// as `sol`'s; `None` where J does not depend on ȳ): given ∂J/∂Q (per row),
    /// α = ∂J/∂Q + ψ(s) π c, φ = (I − γP_x)⁻ᵀ γ Tᵀα, and dJ/dθ = Fᵀ(α + x φ(s)).
    pub(crate) fn adjoint_gradient_with(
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
        let x = self.weights_of(sol, mode);
        let prec = self.preconditioner_weights(sol, mode);
        self.q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
        let n = self.q_sys.n();
        let mut beta = vec![0.0; mdp.n_states()];
        add_gamma_t_alpha(mdp, self.gamma, 0..nr, |r| alpha[r], &mut beta);
        let mut phi: Vec<f64> = (0..n).map(|p| beta[self.q_sys.state(p)]).collect();
        self.q_sys.solve_transpose(
            &mut phi,
            Solve::from(self.last_phi.as_deref()),
            &mut NoHooks,
        )?;
        if self.opts.warm_start {
            remember(&mut self.last_phi, &phi);
        }
        Ok(adjoint_total(mdp, &self.q_sys, features, |r| alpha[r], &x, &phi))
    }
}

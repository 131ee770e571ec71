//! The probability of satisfying the specification, paper Eq. (5): ȳ = 1 on S̄_F, 0 off
//! Reach(S̄_F), and (I − P_π) ȳ = b on the transient states, solved block by block.

use crate::evaluator::remember;
use crate::system::{Solve, StateSystem};
use crate::{EvalOptions, Evaluator, SolverError, SolverOptions, SystemStats};
use mdp::Mdp;
use serde::{Deserialize, Serialize};

/// ȳ of Eq. (5) for one policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct YBar {
    /// Probability of reaching S̄_F, per state.
    pub y: Vec<f64>,
    /// Relative residual of the transient system.
    pub residual: f64,
}

/// The largest forward error bound of an answer [`YBarSolver::y_bar_checked`] lets through.
pub const FORWARD_TOL: f64 = 1e-6;

/// What to change when ȳ comes out of range.
const Y_BAR_ADVICE: &str = "lower |θ| (or rescale the features) so that the policy keeps \
     every action's probability above about 1e-16, or try the other `--method` (direct or \
     iterative)";

pub(crate) struct YPart {
    pub(crate) accepting: Vec<bool>,
    pub(crate) sys: StateSystem,
    /// The π of the current factorisation, kept by a small system only (a large one,
    /// [`StateSystem::is_large`], refactorises on every call).
    pub(crate) pi: Vec<f64>,
    /// The last ȳ and adjoint ψ over the transient states, starts for the next
    /// ([`EvalOptions::warm_start`]).
    pub(crate) last_y: Option<Vec<f64>>,
    pub(crate) last_psi: Option<Vec<f64>>,
}

/// What ȳ is the probability of reaching (Eq. 5): the accepting states S̄_F and
/// Reach(S̄_F), the states that can reach them, per state.
#[derive(Clone, Copy, Debug)]
pub struct Target<'t> {
    /// S̄_F.
    pub accepting: &'t [bool],
    /// Reach(S̄_F).
    pub reach: &'t [bool],
}

impl<'t> Target<'t> {
    /// The target S̄_F = `accepting`, with Reach(S̄_F) = `reach`.
    pub fn new(accepting: &'t [bool], reach: &'t [bool]) -> Self {
        Self { accepting, reach }
    }
}

impl YPart {
    /// The ȳ part of an evaluator for `mdp`: S̄_F per state and the system over the
    /// transient states Reach(S̄_F) ∖ S̄_F (non-terminal), not yet factorised.
    pub(crate) fn new(
        mdp: &Mdp,
        target: Target,
        opts: &SolverOptions,
    ) -> Result<Self, SolverError> {
        let n = mdp.n_states();
        let Target { accepting, reach } = target;
        if accepting.len() != n || reach.len() != n {
            return Err(SolverError::Dimension(format!(
                "accepting/reach have {}/{} entries for {n} states",
                accepting.len(),
                reach.len()
            )));
        }
        let transient: Vec<bool> =
            (0..n).map(|s| reach[s] && !accepting[s] && !mdp.is_terminal(s)).collect();
        let sys = StateSystem::new(mdp, &transient, 1.0, opts)?;
        Ok(Self {
            accepting: accepting.to_vec(),
            sys,
            pi: Vec::new(),
            last_y: None,
            last_psi: None,
        })
    }

    /// Gives back, while the Q system's solves run, the large scratch vectors of the ȳ
    /// system's solves ([`StateSystem::trim_scratch`]: its adjoint's GMRES bases) and the
    /// values of its factorisation ([`StateSystem::release_values`]); its next solve
    /// makes them again, and [`YPart::factor`] refactorises whatever its π.
    pub(crate) fn release_values(&mut self) {
        self.sys.trim_scratch();
        self.sys.release_values();
        self.pi = Vec::new();
    }

    /// Factorises I − P_π for `pi`, unless it is that of the current factorisation.
    pub(crate) fn factor(&mut self, mdp: &Mdp, pi: &[f64]) -> Result<(), SolverError> {
        if self.pi.as_slice() != pi {
            self.sys.set_weights(mdp, pi).map_err(|e| match e {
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
            self.pi.clear();
            if self.sys.is_large() {
                // A copy over rows to recognise the same π next time would be 147 MB at
                // N = 1000, as large as P_x itself; a large system refactorises instead
                // (one θ, one π: the optimisers ask once).
                self.pi = Vec::new();
            } else {
                self.pi.extend_from_slice(pi);
            }
        }
        Ok(())
    }

    /// b(s) = Σ_a π(s,a) Σ_{s'∈S̄_F} T(s,a,s') over the transient states: the right-hand
    /// side of Eq. (5).
    pub(crate) fn rhs(&self, mdp: &Mdp, pi: &[f64]) -> Vec<f64> {
        let mut b = vec![0.0; self.sys.n()];
        for (p, bp) in b.iter_mut().enumerate() {
            for r in mdp.rows(self.sys.state(p)) {
                let (t, pr) = mdp.transitions(r);
                let hit: f64 = t
                    .iter()
                    .zip(pr)
                    .filter(|(s2, _)| self.accepting[**s2 as usize])
                    .map(|(_, p)| p)
                    .sum();
                *bp += pi[r] * hit;
            }
        }
        b
    }

    /// ȳ of Eq. (5) under `pi` (see [`Evaluator::y_bar`]), the last solution the start of
    /// this one and, when `warm`, remembered for the next.
    pub(crate) fn y_bar(&mut self, mdp: &Mdp, pi: &[f64], warm: bool) -> Result<YBar, SolverError> {
        let (z, b) = self.solve_y(mdp, pi)?;
        self.finish_y(z, &b, warm)
    }

    /// The solution z of (I − P_π) z = b on the transient states, and b (Eq. 5), from
    /// the last solution.
    fn solve_y(&mut self, mdp: &Mdp, pi: &[f64]) -> Result<(Vec<f64>, Vec<f64>), SolverError> {
        self.factor(mdp, pi)?;
        let b = self.rhs(mdp, pi);
        let mut z = b.clone();
        self.sys.solve(&mut z, Solve::from(self.last_y.as_deref()))?;
        Ok((z, b))
    }

    /// [`YPart::y_bar`] for an answer to print: where a block was solved by a Krylov
    /// method or a pivoting LU (whose precision the residual alone bounds), the forward
    /// error is bounded too. A = I − P_π is an M-matrix, A⁻¹ ≥ 0, so
    ///
    /// ```text
    ///   ‖z − z*‖∞ ≤ ‖A⁻¹‖∞ ‖b − A z‖∞ = τ ‖r‖∞,   τ = ‖A⁻¹ 1‖∞,
    /// ```
    ///
    /// τ the longest expected stay in the transient states, solved with the same system
    /// (t = A⁻¹1 up to its own residual r_t: τ ≤ ‖t‖∞ / (1 − ‖r_t‖∞)); an answer whose
    /// bound exceeds [`FORWARD_TOL`] is [`SolverError::Inaccurate`], where a policy close
    /// to deterministic on a cycle makes τ huge and a small residual meaningless.
    pub(crate) fn y_bar_checked(
        &mut self,
        mdp: &Mdp,
        pi: &[f64],
        warm: bool,
    ) -> Result<YBar, SolverError> {
        let (z, b) = self.solve_y(mdp, pi)?;
        if self.sys.n() > 0 && !self.sys.keeps_exits() {
            let size = crate::linalg::kernels::norm_inf;
            let r = self.sys.residual(&z, &b) * size(&b).max(1e-300);
            let ones = vec![1.0; self.sys.n()];
            let mut t = ones.clone();
            self.sys.solve(&mut t, Solve::ONE)?;
            let r_t = self.sys.residual(&t, &ones);
            let tau = if r_t < 1.0 { size(&t) / (1.0 - r_t) } else { f64::INFINITY };
            let bound = tau * r;
            if bound.is_nan() || bound > FORWARD_TOL {
                return Err(SolverError::Inaccurate { what: "ȳ", bound, tau, residual: r });
            }
        }
        self.finish_y(z, &b, warm)
    }

    /// ȳ over all states from its solution `z` on the transient states (right-hand side
    /// `b`), remembered for the next start when `warm`. Checked a posteriori: every value
    /// a probability up to round-off, which is clamped ([`crate::check_probabilities`]);
    /// beyond it, [`SolverError::NotAProbability`].
    pub(crate) fn finish_y(
        &mut self,
        mut z: Vec<f64>,
        b: &[f64],
        warm: bool,
    ) -> Result<YBar, SolverError> {
        let residual = self.sys.residual(&z, b);
        crate::check_probabilities(&mut z, ("ȳ", Y_BAR_ADVICE), residual, |p| self.sys.state(p))?;
        if warm {
            remember(&mut self.last_y, &z);
        }
        Ok(YBar { y: y_on_states(&self.accepting, &self.sys, &z), residual })
    }
}

/// ȳ per MDP state from its values `z` on the transient states of `y_sys`: 1 on the
/// accepting states, 0 on those that cannot reach them.
pub(crate) fn y_on_states(accepting: &[bool], y_sys: &StateSystem, z: &[f64]) -> Vec<f64> {
    let mut out: Vec<f64> = accepting.iter().map(|&a| if a { 1.0 } else { 0.0 }).collect();
    for (p, zp) in z.iter().enumerate() {
        out[y_sys.state(p)] = *zp;
    }
    out
}

impl Evaluator<'_> {
    pub(crate) fn y_part(&mut self) -> Result<&mut YPart, SolverError> {
        self.y.as_mut().ok_or_else(|| {
            SolverError::Dimension(
                "ȳ needs the accepting states: build the evaluator with them".into(),
            )
        })
    }

    pub(crate) fn factor_y(&mut self, pi: &[f64]) -> Result<(), SolverError> {
        let mdp = self.mdp;
        // Every ȳ solve starts here: the Q system's large scratch vectors (its Newton
        // steps' GMRES bases) are not needed until the next Q solve, which gives back the
        // ȳ system's in turn; the two sets are then never held at once.
        self.q_sys.trim_scratch();
        self.y_part()?.factor(mdp, pi)
    }

    /// ȳ of paper Eq. (5) under policy π: 1 on S̄_F, 0 off Reach(S̄_F), and on the
    /// transient states the solution of (I − P_π) ȳ = b, b(s) = Σ_a π Σ_{s'∈S̄_F} T(s,a,s'),
    /// solved block by block over the strongly connected components.
    pub fn y_bar(&mut self, pi: &[f64]) -> Result<YBar, SolverError> {
        let (mdp, warm) = (self.mdp, self.opts.warm_start);
        self.y_part()?.y_bar(mdp, pi, warm)
    }

    /// The right-hand side of Eq. (5) ([`YPart::rhs`]).
    pub(crate) fn y_rhs(&mut self, pi: &[f64]) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        Ok(self.y_part()?.rhs(mdp, pi))
    }
}

/// ȳ of paper Eq. (5) alone, for one-off queries such as `ltl-irl evaluate --policy`:
/// only the system over the transient states is built (an [`Evaluator`] also builds the
/// Q system, of about as many unknowns, which ȳ under a given π does not need).
pub struct YBarSolver<'a> {
    mdp: &'a Mdp,
    warm_start: bool,
    part: YPart,
}

impl<'a> YBarSolver<'a> {
    /// The ȳ system of `mdp` for `target` (S̄_F and Reach(S̄_F)); `opts.warm_start`
    /// starts each solve from the last solution.
    pub fn new(mdp: &'a Mdp, target: Target, opts: &EvalOptions) -> Result<Self, SolverError> {
        Ok(Self { mdp, warm_start: opts.warm_start, part: YPart::new(mdp, target, &opts.linear)? })
    }

    /// ȳ under policy π (one probability per row of the MDP), as [`Evaluator::y_bar`]
    /// computes it, bit for bit.
    pub fn y_bar(&mut self, pi: &[f64]) -> Result<YBar, SolverError> {
        self.check_len(pi)?;
        self.part.y_bar(self.mdp, pi, self.warm_start)
    }

    /// [`YBarSolver::y_bar`] with its forward error bounded where the residual alone
    /// does not bound it (a Krylov or pivoting LU solve; [`FORWARD_TOL`]): for an answer
    /// to print. The same ȳ, or [`SolverError::Inaccurate`].
    pub fn y_bar_checked(&mut self, pi: &[f64]) -> Result<YBar, SolverError> {
        self.check_len(pi)?;
        self.part.y_bar_checked(self.mdp, pi, self.warm_start)
    }

    /// The expected number of moves (steps to another state; a self-loop is no move) the
    /// chain of π makes from the states marked `counted` while in the transient states,
    /// from every state (0 off them): the solution of (I − P_π) m = e, e(s) = 1 − P_π(s, s)
    /// the probability of moving where `counted[s]` (0 elsewhere), with the factorisation
    /// of π. Its maximum is how much the chain with its self-loops eliminated amplifies an
    /// error made at each move from those states.
    pub fn expected_moves(
        &mut self,
        pi: &[f64],
        counted: &[bool],
    ) -> Result<Vec<f64>, SolverError> {
        self.check_len(pi)?;
        self.part.factor(self.mdp, pi)?;
        let sys = &mut self.part.sys;
        // The probability of moving is the diagonal of I − P_π, which the factorisation
        // summed from the exits.
        let mut m: Vec<f64> = (0..sys.n())
            .map(|p| if counted[sys.state(p)] { sys.diagonal()[p] } else { 0.0 })
            .collect();
        sys.solve(&mut m, Solve::ONE)?;
        Ok(sys.scatter(&m, 1, self.mdp.n_states()))
    }

    fn check_len(&self, pi: &[f64]) -> Result<(), SolverError> {
        if pi.len() != self.mdp.n_rows() {
            return Err(SolverError::Dimension(format!(
                "π has {} entries for {} rows",
                pi.len(),
                self.mdp.n_rows()
            )));
        }
        Ok(())
    }

    /// What the solves of the ȳ system did so far.
    pub fn stats(&self) -> &SystemStats {
        self.part.sys.stats()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LinearMethod;

    /// ȳ after the ȳ system gave back its values (as it does while a Q solve runs on a
    /// large system) is the same bit for bit: the next factorisation remakes them, even
    /// for the π of the factorisation before.
    #[test]
    fn y_bar_after_the_values_are_given_back_is_the_same() {
        let mdp = crate::test_grid::grid_mdp(12, 0.2);
        let n = mdp.n_states();
        let accepting: Vec<bool> = (0..n).map(|s| s == n - 1).collect();
        let reach = vec![true; n];
        let opts = SolverOptions { method: LinearMethod::Iterative, ..Default::default() };
        let mut part = YPart::new(&mdp, Target::new(&accepting, &reach), &opts).unwrap();
        let pi: Vec<f64> = (0..mdp.n_rows()).map(|r| [0.4, 0.3, 0.2, 0.1][r % 4]).collect();
        let first = part.y_bar(&mdp, &pi, false).unwrap();
        part.sys.release_values_over(0);
        part.pi = Vec::new();
        let again = part.y_bar(&mdp, &pi, false).unwrap();
        assert_eq!(again.y, first.y);
        assert_eq!(again.residual, first.residual);
        // The system's own release keeps the values of a system this small.
        part.release_values();
        assert!(part.pi.is_empty(), "the cached π is always given back");
        assert_eq!(part.y_bar(&mdp, &pi, false).unwrap().y, first.y);
    }
}

//! A stochastic expert for the robustness study (`cargo xtask robustness`): the softmax
//! (Boltzmann) policy of a reward on the DFA's transitions, sampled into demonstrations.
//!
//! The reward of a product transition (s, q) → (s', q') depends on the DFA states only:
//!
//! ```text
//!   R(q → q') = +r_progress   q' ≠ q and q' is accepting or closer to acceptance
//!                             (Dfa::distance_to_accepting decreases)
//!             = −r_trap       q' is the trap and q is not
//!             = 0             otherwise
//! ```
//!
//! with r_progress = r_trap = 8 and γ = 0.9, as in the first author's public follow-up
//! experiment code. The maximum causal entropy model (`solvers::PolicyModel::MaxEnt`,
//! the learner's second model) on the product,
//!
//! ```text
//!   Q(s̄, a) = Σ_{s̄'} T̄(s̄, a, s̄') (R(q → q') + γ V(s̄')),   V(s̄) = log Σ_a exp Q(s̄, a),
//! ```
//!
//! where an accepting, trap or terminal product state (where a demonstration ends) counts
//! as absorbing with its |A| actions as self-loops of reward 0, V = log|A| / (1 − γ):
//! with V = 0 there instead, ending an episode would forfeit the entropy term log Σ exp of
//! every later step, and the expert would avoid acceptance (it then satisfied φ in none
//! of 1000 draws on the paper's task). Its fixed point (unique: a γ-contraction in the max
//! norm) is solved by the learner's own solver, on the product with every final state's
//! rows replaced by |A| self-loops of reward 0 (whose value is then log|A| / (1 − γ)); the
//! expert's policy is π(s̄, a) = exp(Q(s̄, a) − V(s̄)). A demonstration starts in a cell
//! drawn uniformly from S_I, takes at most [`Boltzmann::max_steps`] actions drawn from π
//! (and next cells from T), and is kept when it ends in an accepting product state (it
//! satisfies φ); the others are drawn again from the same start cell, so that the kept
//! starts stay uniform over S_I ([`crate::draws`]; [`Boltzmann::draws`] counts the draws).
//!
//! One implementation of the soft Bellman equation in the codebase: the expert's Q is the
//! learner's MaxEnt Q on that absorbing product.

use crate::IrlError;
use crate::draws::{Draws, Limits, draw_conditioned, is_final};
use mdp::{ActionId, LoadedTask, MdpBuilder, Product, StateId, Trajectory};
use std::rc::Rc;

/// The Boltzmann expert's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct Boltzmann {
    /// Reward for entering an accepting or progress DFA state.
    pub r_progress: f64,
    /// Penalty (subtracted) for entering the trap.
    pub r_trap: f64,
    /// Discount γ of the soft value iteration.
    pub gamma: f64,
    /// Longest demonstration, in actions.
    pub max_steps: usize,
    /// Draws allowed per demonstration kept before giving up.
    pub max_draws: usize,
}

impl Default for Boltzmann {
    /// ±8, γ = 0.9, at most 200 steps, 1000 draws per kept demonstration. 200 steps
    /// keep more than half of the draws on the paper's task (40 kept none of 1000 from
    /// some cells once the starts were no longer redrawn).
    fn default() -> Self {
        Self { r_progress: 8.0, r_trap: 8.0, gamma: 0.9, max_steps: 200, max_draws: 1000 }
    }
}

/// The expert's soft Q and V on a product, and its policy.
#[derive(Clone, Debug)]
pub struct SoftPolicy {
    /// Q(s̄, a) per product row.
    pub q: Vec<f64>,
    /// V(s̄) per product state.
    pub v: Vec<f64>,
    /// π(s̄, a) = exp(Q − V) per product row; uniform at a final state with rows (the
    /// trap), Q = 0 there.
    pub pi: Vec<f64>,
    /// Iterations of the solve (Newton steps and sweeps).
    pub iterations: usize,
}

impl Boltzmann {
    /// R(q → q') of the transition from product state `i` to `j` (module docs).
    pub fn reward(&self, product: &Product, i: usize, j: usize) -> f64 {
        let dfa = product.dfa();
        let (q, q2) = (product.origin(i).1, product.origin(j).1);
        if q2 == q {
            return 0.0;
        }
        if dfa.is_trap(q2) {
            return -self.r_trap;
        }
        let closer = match (dfa.distance_to_accepting(q2), dfa.distance_to_accepting(q)) {
            (Some(d2), Some(d)) => d2 < d,
            _ => false,
        };
        if dfa.is_accepting(q2) || closer { self.r_progress } else { 0.0 }
    }

    /// The expert's soft Q, V and π on `product` (module docs), solved by
    /// `solvers::Evaluator` under `PolicyModel::MaxEnt` to its default tolerance. An error
    /// when γ is outside (0, 1) or the solve fails.
    pub fn policy(&self, product: &Product) -> Result<SoftPolicy, IrlError> {
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(IrlError::Dimension(format!(
                "the Boltzmann expert's γ = {} must lie in (0, 1)",
                mdp::Short(self.gamma)
            )));
        }
        let m = product.mdp();
        let n = m.n_states();
        let ends: Vec<bool> = (0..n).map(|i| is_final(product, i)).collect();
        // The expected immediate reward of each row does not depend on V.
        let r: Vec<f64> = (0..m.n_rows())
            .map(|row| {
                let i = m.row_state(row);
                let (t, p) = m.transitions(row);
                t.iter().zip(p).map(|(&j, &pr)| pr * self.reward(product, i, j as usize)).sum()
            })
            .collect();
        // The product with every final state absorbing: |A| self-loops of reward 0.
        let mut b = MdpBuilder::new(m.action_names().to_vec());
        let mut r_abs = Vec::with_capacity(m.n_rows());
        for i in 0..n {
            b.add_state(&format!("{i}"), &[]);
        }
        // A model has initial states; the solve does not read them.
        m.initial().for_each(|i| b.set_initial(StateId(i as u32)));
        for i in 0..n {
            let s = StateId(i as u32);
            if ends[i] {
                for a in 0..m.n_actions().max(1) {
                    b.add_row(s, ActionId(a as u32), &[(s, 1.0)]);
                    r_abs.push(0.0);
                }
            } else {
                for row in m.rows(i) {
                    let (t, p) = m.transitions(row);
                    let to: Vec<(StateId, f64)> =
                        t.iter().zip(p).map(|(&j, &pr)| (StateId(j), pr)).collect();
                    b.add_row(s, m.row_action(row), &to);
                    r_abs.push(r[row]);
                }
            }
        }
        let absorbing = b.build()?;
        let mut ev =
            solvers::Evaluator::new(&absorbing, self.gamma, None, solvers::EvalOptions::default())?
                .with_policy_model(solvers::PolicyModel::MaxEnt);
        let sol = ev.solve_q(&r_abs)?;
        let v = sol.v;
        // Q and π on the product's own rows. A final state with rows (the rejecting trap,
        // where the episode of a demonstration ends but the product goes on) acts
        // uniformly, so that π is a distribution at every state with rows (its ȳ is 0
        // whatever it does).
        let mut q = vec![0.0; m.n_rows()];
        let mut pi = vec![0.0; m.n_rows()];
        for i in (0..n).filter(|&i| ends[i]) {
            let k = m.rows(i).len() as f64;
            for row in m.rows(i) {
                pi[row] = 1.0 / k;
            }
        }
        for i in (0..n).filter(|&i| !ends[i]) {
            for row in m.rows(i) {
                let (t, p) = m.transitions(row);
                let ev: f64 = t.iter().zip(p).map(|(&j, &pr)| pr * v[j as usize]).sum();
                q[row] = r[row] + self.gamma * ev;
                pi[row] = (q[row] - v[i]).exp();
            }
        }
        Ok(SoftPolicy { q, v, pi, iterations: sol.iterations })
    }

    /// `n` demonstrations of the expert on `task`'s product with its formula, drawn with
    /// ChaCha8 from `seed` and named `b{seed}-{k}`: [`Boltzmann::draws`] without the
    /// count of draws.
    pub fn demonstrations<L>(
        &self,
        task: &LoadedTask<L>,
        n: usize,
        seed: u64,
    ) -> Result<Vec<Trajectory>, IrlError> {
        Ok(self.draws(task, n, seed)?.demonstrations)
    }

    /// `n` demonstrations with the number of trajectories drawn (module docs,
    /// [`crate::draws`]): each starts in a cell drawn uniformly from S_I, and its
    /// trajectory (at most [`Boltzmann::max_steps`] actions from π, next cells from T)
    /// is redrawn from that same cell until it satisfies φ, so the kept starts stay
    /// uniform. The first `m` of the `n` are the draws with `n = m`. An error when a
    /// start gives no satisfying trajectory in [`Boltzmann::max_draws`] draws.
    pub fn draws<L>(&self, task: &LoadedTask<L>, n: usize, seed: u64) -> Result<Draws, IrlError> {
        let product = task.product(&ltl::BuildOptions::default())?;
        let pi = Rc::new(self.policy(&product)?.pi);
        let limits = Limits { max_steps: self.max_steps, max_attempts: self.max_draws };
        let who = ("the Boltzmann expert", "b");
        draw_conditioned(task, &product, n, seed, limits, who, |_| (), |_| Ok(pi.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> mdp::LoadedTask {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/paper/task.ron");
        mdp::Task::load_with(&path, mdp::Demonstrations::Skip).expect("the paper's task")
    }

    #[test]
    fn soft_values_are_a_fixed_point_and_the_policy_a_distribution() {
        let task = paper();
        let product = task.product(&ltl::BuildOptions::default()).unwrap();
        let e = Boltzmann::default();
        let soft = e.policy(&product).unwrap();
        let m = product.mdp();
        for i in 0..m.n_states() {
            let rows = m.rows(i);
            let sum: f64 = soft.pi[rows.clone()].iter().sum();
            if !rows.is_empty() {
                // A distribution at every state with rows, the trap's uniform.
                assert!((sum - 1.0).abs() < 1e-12, "π at {i} sums to {sum}");
            }
            if is_final(&product, i) {
                let v_final = 4f64.ln() / (1.0 - 0.9);
                assert!((soft.v[i] - v_final).abs() < 1e-12 * v_final, "V({i}) = {}", soft.v[i]);
                continue;
            }
            // The Bellman equation holds at the returned V (independently recomputed).
            let lse = rows
                .clone()
                .map(|row| {
                    let (t, p) = m.transitions(row);
                    t.iter()
                        .zip(p)
                        .map(|(&j, &pr)| {
                            pr * (e.reward(&product, i, j as usize) + e.gamma * soft.v[j as usize])
                        })
                        .sum::<f64>()
                        .exp()
                })
                .sum::<f64>()
                .ln();
            assert!((lse - soft.v[i]).abs() < 1e-9, "V({i}) = {} against {lse}", soft.v[i]);
        }
        // Entering the trap costs 8, entering a green 8 closer to acceptance earns 8.
        let s = |r: usize, c: usize| StateId(((r - 1) * 10 + c - 1) as u32);
        let blue = product.initial_of(s(2, 1)).unwrap();
        let rows: Vec<usize> = m.rows(blue).collect();
        let best = rows.iter().copied().max_by(|&a, &b| soft.q[a].total_cmp(&soft.q[b])).unwrap();
        assert!(soft.pi[best] > 0.25, "the expert prefers a move at blue");
    }

    #[test]
    fn demonstrations_satisfy_the_formula_within_200_steps_and_are_seeded_and_nested() {
        let task = paper();
        let e = Boltzmann::default();
        let demos = e.demonstrations(&task, 8, 3).unwrap();
        let product = task.product(&ltl::BuildOptions::default()).unwrap();
        let lifted = product.lift(&demos).unwrap();
        let mut starts = std::collections::BTreeSet::new();
        for (d, h) in demos.iter().zip(&lifted) {
            assert!(d.actions.len() <= 200 && !d.actions.is_empty(), "{}", d.name);
            assert!(product.is_accepting(*h.states.last().unwrap()), "{} satisfies φ", d.name);
            assert!(task.initial.contains(&d.states[0]));
            d.validate(&task.mdp).unwrap();
            starts.insert(d.states[0]);
        }
        assert!(starts.len() >= 4, "uniform start cells: {starts:?}");
        assert_eq!(e.demonstrations(&task, 8, 3).unwrap(), demos);
        assert_eq!(e.demonstrations(&task, 3, 3).unwrap(), demos[..3].to_vec());
        assert_ne!(e.demonstrations(&task, 8, 4).unwrap(), demos);
        // A 2-step limit keeps nothing: a clear error, not a loop.
        let short = Boltzmann { max_steps: 2, max_draws: 50, ..Boltzmann::default() };
        let err = short.demonstrations(&task, 1, 3).unwrap_err().to_string();
        assert!(err.contains("kept 0 of 1"), "{err}");
    }

    #[test]
    fn rewards_follow_the_dfa_transitions() {
        let task = paper();
        let product = task.product(&ltl::BuildOptions::default()).unwrap();
        let e = Boltzmann::default();
        let dfa = product.dfa();
        let (mut progress, mut trap, mut zero) = (0, 0, 0);
        for i in 0..product.n_states() {
            for j in 0..product.n_states() {
                let (q, q2) = (product.origin(i).1, product.origin(j).1);
                let r = e.reward(&product, i, j);
                match r {
                    8.0 => {
                        progress += 1;
                        assert!(dfa.is_accepting(q2) || q2 != q);
                    }
                    -8.0 => {
                        trap += 1;
                        assert!(dfa.is_trap(q2) && !dfa.is_trap(q));
                    }
                    0.0 => zero += 1,
                    _ => panic!("reward {r}"),
                }
            }
        }
        assert!(progress > 0 && trap > 0 && zero > 0);
    }
}

//! Demonstrations drawn from a stochastic product policy, conditioned on satisfying φ
//! without biasing where they start: what both experts of the robustness study
//! ([`crate::Boltzmann`], [`crate::ShortestPath`]) sample with.
//!
//! Demonstration k = 1, …, n is drawn in three steps from one ChaCha8 stream:
//!
//! ```text
//!   s₀ ~ Uniform(S_I)                          the start cell
//!   c  ~ the expert's per-demonstration choice (a tie-break preference, or nothing)
//!   τ  ~ π_c, T from (s₀, δ(q_I, L(s₀)))       redrawn until τ ends in S̄_F
//! ```
//!
//! A trajectory runs until a final product state (accepting, the rejecting trap, or a
//! state without rows) or `max_steps` actions, and is kept when it ends in S̄_F. Because
//! s₀ is drawn once per demonstration and only τ is redrawn from that same s₀, the kept
//! starts are uniform over S_I whatever the success rate of each start: the kept
//! demonstrations are distributed as P(τ | s₀, τ ⊨ φ) · 1/|S_I|. (Redrawing the start
//! as well, as the study's first version did, weights s₀ by its success rate.) A start
//! that gives no satisfying trajectory in `max_attempts` draws is an error naming it.
//!
//! Every draw reads the stream in order, so the first m of n demonstrations are the
//! demonstrations drawn with n = m (the nested-prefix property).

use crate::IrlError;
use mdp::{LoadedTask, Product, StateId, Trajectory};
use rand::{Rng, SeedableRng};

/// Demonstrations with the count of trajectories drawn to get them.
#[derive(Clone, Debug, PartialEq)]
pub struct Draws {
    /// The kept demonstrations, in order.
    pub demonstrations: Vec<Trajectory>,
    /// Trajectories drawn (kept or not).
    pub drawn: usize,
}

impl Draws {
    /// Trajectories kept: `demonstrations.len()`.
    pub fn kept(&self) -> usize {
        self.demonstrations.len()
    }

    /// kept / drawn, the fraction of draws that satisfied φ (1 when nothing was drawn).
    pub fn acceptance_rate(&self) -> f64 {
        if self.drawn == 0 { 1.0 } else { self.kept() as f64 / self.drawn as f64 }
    }
}

/// How many and how long: the limits of [`draw_conditioned`].
#[derive(Copy, Clone, Debug)]
pub(crate) struct Limits {
    /// Longest trajectory, in actions.
    pub max_steps: usize,
    /// Draws allowed from one start before giving up.
    pub max_attempts: usize,
}

/// Whether product state `i` ends an episode: accepting, the trap, or without rows.
pub(crate) fn is_final(product: &Product, i: usize) -> bool {
    product.is_accepting(i)
        || product.dfa().is_trap(product.origin(i).1)
        || product.mdp().rows(i).is_empty()
}

/// `n` demonstrations on `task`'s `product` (module docs), named `{prefix}{seed}-{k}`.
/// `choose(rng)` draws the per-demonstration choice c, and `policy(c)` gives π_c, one
/// probability per product row (`policy` may cache by c). `who` names the expert in
/// errors.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_conditioned<L, C, P>(
    task: &LoadedTask<L>,
    product: &Product,
    n: usize,
    seed: u64,
    limits: Limits,
    (who, prefix): (&str, &str),
    mut choose: impl FnMut(&mut rand_chacha::ChaCha8Rng) -> C,
    mut policy: P,
) -> Result<Draws, IrlError>
where
    P: FnMut(&C) -> Result<std::rc::Rc<Vec<f64>>, IrlError>,
{
    if task.initial.is_empty() {
        return Err(IrlError::Demonstrations("the task has no initial state".into()));
    }
    let m = product.mdp();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    let mut drawn = 0;
    while out.len() < n {
        let s0 = task.initial[rng.random_range(0..task.initial.len())];
        let start = product.initial_of(s0).ok_or_else(|| {
            IrlError::Demonstrations(format!(
                "{who}: the start {} has no product state",
                task.mdp.state_name(s0.idx())
            ))
        })?;
        let c = choose(&mut rng);
        let pi = policy(&c)?;
        let mut kept = None;
        for _ in 0..limits.max_attempts {
            drawn += 1;
            let mut i = start;
            let mut states = vec![s0];
            let mut actions = Vec::new();
            while !is_final(product, i) && actions.len() < limits.max_steps {
                let row = pick(&mut rng, m.rows(i), |row| pi[row]);
                let (t, p) = m.transitions(row);
                let k = pick(&mut rng, 0..t.len(), |k| p[k]);
                i = t[k] as usize;
                actions.push(m.row_action(row));
                states.push(StateId(product.origin(i).0.0));
            }
            if product.is_accepting(i) {
                kept = Some(Trajectory {
                    name: format!("{prefix}{seed}-{}", out.len() + 1),
                    states,
                    actions,
                });
                break;
            }
        }
        match kept {
            Some(d) => out.push(d),
            None => {
                return Err(IrlError::Demonstrations(format!(
                    "{who} kept {} of {n} demonstrations in {drawn} draws: none of {} draws \
                     from {} satisfies the formula within {} steps",
                    out.len(),
                    limits.max_attempts,
                    task.mdp.state_name(s0.idx()),
                    limits.max_steps
                )));
            }
        }
    }
    Ok(Draws { demonstrations: out, drawn })
}

/// An index of `range` drawn with probability `weight(index)` (the weights sum to 1; the
/// last index takes what rounding leaves).
pub(crate) fn pick(
    rng: &mut impl Rng,
    range: std::ops::Range<usize>,
    weight: impl Fn(usize) -> f64,
) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    let last = range.end.saturating_sub(1);
    for k in range {
        acc += weight(k);
        if u < acc {
            return k;
        }
    }
    last
}

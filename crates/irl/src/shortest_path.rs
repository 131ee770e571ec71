//! A shortest-path expert for any task: walk towards acceptance along the most likely
//! transitions of the product M × A_φ, avoiding the rejecting trap and failed terminal
//! states where it can. The robustness study's second expert on worlds other than the
//! paper's grid (where [`mdp::expert::Expert`] walks the map itself).
//!
//! **Most likely targets.** For a product row r (state s̄, action a), its most likely
//! targets are every s̄' of maximal probability,
//!
//! ```text
//!   ML(r) = { s̄' : T̄(s̄, a, s̄') = max_t T̄(s̄, a, t) }      (ties within 1e-12)
//! ```
//!
//! **Bad states** B: product states whose DFA state is the rejecting trap, and terminal
//! product states that are not accepting (a failed terminal: no rows, not in S̄_F).
//!
//! **Distances.** d(s̄) is the length of a shortest path from s̄ to S̄_F in the graph with
//! an edge s̄ → s̄' for each row r of s̄ and s̄' ∈ ML(r) \ B, found by breadth-first search
//! backwards from S̄_F (d = 0 there); d = ∞ where no such path exists (and on B).
//!
//! **Policy.** At a non-final product state s̄ with rows R(s̄), a row's score is the mean
//! distance over its most likely targets, score(r) = (1/|ML(r)|) Σ_{s̄' ∈ ML(r)} d(s̄')
//! (∞ when one of them is ∞). A row is *safe* when none of its targets of positive
//! probability is in B. Among the rows of finite score, restricted to the safe ones when
//! some safe row has a finite score, the expert takes a row of least score, ties broken
//! by a preference over the actions (the first preferred action among the tied rows).
//! Where no row has a finite score (in particular where d(s̄) = ∞), and at the trap
//! (which keeps its rows in the product), it acts uniformly over R(s̄). For a fixed preference this is a stationary product policy
//! ([`ShortestPath::policy`]), whose satisfaction ȳ (paper Eq. 5) the solver evaluates
//! like any other (`crate::evaluate_policy`).
//!
//! **Demonstrations** ([`ShortestPath::draws`]): per demonstration, a start cell drawn
//! uniformly from S_I, then a preference drawn uniformly from the |A|! orders of the
//! actions (Fisher–Yates on the same ChaCha8 stream), then trajectories under that policy
//! and the true dynamics T, each until a final state or [`ShortestPath::max_steps`]
//! actions, redrawn from the same start until one satisfies φ ([`crate::draws`]).

use crate::IrlError;
use crate::draws::{Draws, Limits, draw_conditioned, is_final};
use mdp::{ActionId, LoadedTask, Product, Trajectory};
use rand::Rng;
use std::collections::{HashMap, VecDeque};
use std::rc::Rc;

/// Probabilities within this of a row's maximum count as most likely.
pub const LIKELY_TOL: f64 = 1e-12;

/// The shortest-path expert's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ShortestPath {
    /// Longest demonstration, in actions.
    pub max_steps: usize,
    /// Draws allowed per demonstration kept (from its start) before giving up.
    pub max_draws: usize,
}

impl Default for ShortestPath {
    /// At most 200 steps, 1000 draws per kept demonstration.
    fn default() -> Self {
        Self { max_steps: 200, max_draws: 1000 }
    }
}

/// What the policy needs of a product, for any preference: d, and each row's score and
/// safety (module docs).
#[derive(Clone, Debug)]
pub struct Plan {
    /// d(s̄) per product state (`None` for ∞).
    pub distance: Vec<Option<usize>>,
    /// score(r) per product row (∞ when a most likely target has d = ∞).
    pub score: Vec<f64>,
    /// Whether row r has no target of positive probability in B.
    pub safe: Vec<bool>,
}

/// ML(r): the targets of `row` of maximal probability (module docs).
pub fn likely_targets(m: &mdp::Mdp, row: usize) -> impl Iterator<Item = usize> + '_ {
    let (t, p) = m.transitions(row);
    let max = p.iter().copied().fold(0.0, f64::max);
    t.iter().zip(p).filter(move |(_, pr)| **pr >= max - LIKELY_TOL).map(|(&j, _)| j as usize)
}

/// Whether product state `i` is bad: the trap, or terminal and not accepting.
fn is_bad(product: &Product, i: usize) -> bool {
    product.dfa().is_trap(product.origin(i).1)
        || (!product.is_accepting(i) && product.mdp().rows(i).is_empty())
}

impl Plan {
    /// d by backward breadth-first search from S̄_F over the most likely edges, and every
    /// row's score and safety (module docs).
    pub fn of(product: &Product) -> Plan {
        let m = product.mdp();
        let n = m.n_states();
        let bad: Vec<bool> = (0..n).map(|i| is_bad(product, i)).collect();
        // Reverse most likely edges j ← i, from non-final states to states outside B.
        let mut rev: Vec<Vec<u32>> = vec![Vec::new(); n];
        for i in (0..n).filter(|&i| !is_final(product, i)) {
            for row in m.rows(i) {
                for j in likely_targets(m, row).filter(|&j| !bad[j]) {
                    rev[j].push(i as u32);
                }
            }
        }
        let mut distance = vec![None; n];
        let mut queue = VecDeque::new();
        for i in (0..n).filter(|&i| product.is_accepting(i)) {
            distance[i] = Some(0);
            queue.push_back(i);
        }
        while let Some(j) = queue.pop_front() {
            let dj = distance[j].unwrap_or(0);
            for &i in &rev[j] {
                if distance[i as usize].is_none() {
                    distance[i as usize] = Some(dj + 1);
                    queue.push_back(i as usize);
                }
            }
        }
        let mut score = vec![f64::INFINITY; m.n_rows()];
        let mut safe = vec![false; m.n_rows()];
        for row in 0..m.n_rows() {
            let (t, p) = m.transitions(row);
            safe[row] = t.iter().zip(p).all(|(&j, &pr)| pr <= 0.0 || !bad[j as usize]);
            let (mut sum, mut count) = (0.0, 0usize);
            for j in likely_targets(m, row) {
                match distance[j] {
                    Some(d) => sum += d as f64,
                    None => sum = f64::INFINITY,
                }
                count += 1;
            }
            score[row] = if count == 0 { f64::INFINITY } else { sum / count as f64 };
        }
        Plan { distance, score, safe }
    }

    /// The expert's policy for `preference` (actions, most preferred first; module
    /// docs), one probability per product row: 1 on the chosen row, or uniform where
    /// no row has a finite score. An error when `preference` is not an order of the
    /// product's actions.
    pub fn policy(&self, product: &Product, preference: &[ActionId]) -> Result<Vec<f64>, IrlError> {
        let m = product.mdp();
        let n_actions = m.n_actions();
        let mut rank = vec![usize::MAX; n_actions];
        for (k, a) in preference.iter().enumerate() {
            match rank.get_mut(a.idx()) {
                Some(r) if *r == usize::MAX => *r = k,
                _ => {
                    return Err(IrlError::Dimension(format!(
                        "the preference {preference:?} is not an order of the {n_actions} actions"
                    )));
                }
            }
        }
        if preference.len() != n_actions {
            return Err(IrlError::Dimension(format!(
                "the preference has {} actions for {n_actions}",
                preference.len()
            )));
        }
        let mut pi = vec![0.0; m.n_rows()];
        for i in 0..m.n_states() {
            let rows = m.rows(i);
            if is_final(product, i) {
                // The trap keeps its rows in the product: act uniformly there (ȳ = 0).
                let u = 1.0 / rows.len().max(1) as f64;
                rows.for_each(|r| pi[r] = u);
                continue;
            }
            let finite = |r: &usize| self.score[*r].is_finite();
            let any_safe = rows.clone().filter(finite).any(|r| self.safe[r]);
            let chosen = rows.clone().filter(finite).filter(|&r| self.safe[r] || !any_safe).min_by(
                |&a, &b| {
                    let (sa, sb) = (self.score[a], self.score[b]);
                    if (sa - sb).abs() <= 1e-9 {
                        rank[m.row_action(a).idx()].cmp(&rank[m.row_action(b).idx()])
                    } else {
                        sa.total_cmp(&sb)
                    }
                },
            );
            match chosen {
                Some(r) => pi[r] = 1.0,
                None => {
                    let u = 1.0 / rows.len() as f64;
                    rows.for_each(|r| pi[r] = u);
                }
            }
        }
        Ok(pi)
    }
}

impl ShortestPath {
    /// The expert's stationary policy on `product` for `preference` ([`Plan::policy`]).
    pub fn policy(&self, product: &Product, preference: &[ActionId]) -> Result<Vec<f64>, IrlError> {
        Plan::of(product).policy(product, preference)
    }

    /// `n` demonstrations on `task`'s product with its formula, drawn with ChaCha8 from
    /// `seed` and named `sp{seed}-{k}`: [`ShortestPath::draws`] without the count.
    pub fn demonstrations<L>(
        &self,
        task: &LoadedTask<L>,
        n: usize,
        seed: u64,
    ) -> Result<Vec<Trajectory>, IrlError> {
        Ok(self.draws(task, n, seed)?.demonstrations)
    }

    /// `n` demonstrations with the number of trajectories drawn (module docs): uniform
    /// starts over S_I, a uniform preference per demonstration, trajectories redrawn
    /// from the same start until one satisfies φ. The first `m` of the `n` are the
    /// draws with `n = m`. An error when a start gives no satisfying trajectory in
    /// [`ShortestPath::max_draws`] draws.
    pub fn draws<L>(&self, task: &LoadedTask<L>, n: usize, seed: u64) -> Result<Draws, IrlError> {
        let product = task.product(&ltl::BuildOptions::default())?;
        let plan = Plan::of(&product);
        let n_actions = product.mdp().n_actions();
        let mut cache: HashMap<Vec<ActionId>, Rc<Vec<f64>>> = HashMap::new();
        let limits = Limits { max_steps: self.max_steps, max_attempts: self.max_draws };
        draw_conditioned(
            task,
            &product,
            n,
            seed,
            limits,
            ("the shortest-path expert", "sp"),
            |rng| random_order(rng, n_actions),
            |pref: &Vec<ActionId>| {
                if let Some(pi) = cache.get(pref) {
                    return Ok(pi.clone());
                }
                let pi = Rc::new(plan.policy(&product, pref)?);
                cache.insert(pref.clone(), pi.clone());
                Ok(pi)
            },
        )
    }
}

/// A uniformly random order of the actions 0..n (Fisher–Yates).
fn random_order(rng: &mut impl Rng, n: usize) -> Vec<ActionId> {
    let mut v: Vec<ActionId> = (0..n as u32).map(ActionId).collect();
    for k in (1..n).rev() {
        let j = rng.random_range(0..=k);
        v.swap(k, j);
    }
    v
}

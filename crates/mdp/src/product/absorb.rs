//! What happens after a terminal state: [`Terminal::Stop`] (the episode ends, value 0,
//! the reading of paper notes "Terminal states") or [`Terminal::Absorb`] (a failed
//! terminal state stays forever and keeps paying its features).
//!
//! The paper calls the yellow cell "absorbing". Read as a state with no actions and value
//! 0 (Stop), ending the episode in a *failed* terminal state (yellow in the DFA's trap)
//! costs nothing further, while every other move keeps paying the step cost `f5_step`: a
//! learned θ with θ₁ ≈ θ₅ then prefers to end the episode in failure (issue 31's loophole,
//! docs/results/robustness.md). Read as absorbing (Absorb), such a state keeps one
//! self-loop row whose features are evaluated by their definitions like any row's, so the
//! step cost keeps being paid: with reward r = θ·f(s̄, absorb) its value is
//! V(s̄) = r / (1 − γ) under either policy model (one action, π = 1).
//!
//! Which states absorb: the terminal product states that are not in S̄_F (the failed
//! ends). Accepting states keep the paper's zero reward ("outgoing loops have zero
//! reward"). The loop reaches nothing, so ȳ, P_max and P_min are those of Stop; only the
//! learner's Q (and so J_mle and the learned θ) changes.

use super::Product;
use serde::{Deserialize, Serialize};

/// What a failed terminal state of the product is (see the module docs).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Terminal {
    /// The episode ends there: no actions, value 0 (the project's reading since the
    /// first release).
    #[default]
    Stop,
    /// The state keeps a self-loop row, action [`ABSORB_ACTION`], whose features count
    /// at every step.
    Absorb,
}

impl Terminal {
    /// The name of the command line and of the JSON: `stop` or `absorb`.
    pub fn name(self) -> &'static str {
        match self {
            Terminal::Stop => "stop",
            Terminal::Absorb => "absorb",
        }
    }

    /// The choice named `stop` or `absorb` ([`Terminal::name`]).
    pub fn from_name(name: &str) -> Option<Terminal> {
        [Terminal::Stop, Terminal::Absorb].into_iter().find(|t| t.name() == name)
    }
}

/// The name of the self-loop action of an absorbing state (primed until it is not an
/// action name of the base MDP).
pub const ABSORB_ACTION: &str = "absorb";

impl Product {
    /// The product with `terminal` applied: itself under [`Terminal::Stop`]; under
    /// [`Terminal::Absorb`], every terminal state outside S̄_F gains one row, a self-loop
    /// with probability 1 taken by the action [`ABSORB_ACTION`] (appended to the action
    /// names when some state absorbs). States keep their numbers; the rows of a state
    /// stay in order, the loop being its only row.
    pub fn with_terminal(self, terminal: Terminal) -> Product {
        if terminal == Terminal::Stop {
            return self;
        }
        let n = self.n_states();
        let failed: Vec<bool> =
            (0..n).map(|i| self.mdp.terminal[i] && !self.accepting[i]).collect();
        if !failed.iter().any(|&f| f) {
            return self;
        }
        let mut p = self;
        let mut name = ABSORB_ACTION.to_string();
        while p.mdp.action_names.contains(&name) {
            name.push('\'');
        }
        let loop_action = p.mdp.action_names.len() as u32;
        p.mdp.action_names.push(name);

        let m = &p.mdp;
        let extra = failed.iter().filter(|&&f| f).count();
        let mut state_row_ptr = Vec::with_capacity(n + 1);
        let mut row_state = Vec::with_capacity(m.n_rows() + extra);
        let mut row_action = Vec::with_capacity(m.n_rows() + extra);
        let mut row_base = Vec::with_capacity(m.n_rows() + extra);
        let mut row_ptr = Vec::with_capacity(m.n_rows() + extra + 1);
        let mut col = Vec::with_capacity(m.n_transitions() + extra);
        let mut prob = Vec::with_capacity(m.n_transitions() + extra);
        row_ptr.push(0);
        for (i, &absorbs) in failed.iter().enumerate() {
            state_row_ptr.push(row_state.len());
            for r in m.rows(i) {
                row_state.push(i as u32);
                row_action.push(m.row_action[r]);
                row_base.push(p.row_base[r]);
                let (t, pr) = m.transitions(r);
                col.extend_from_slice(t);
                prob.extend_from_slice(pr);
                row_ptr.push(col.len());
            }
            if absorbs {
                row_state.push(i as u32);
                row_action.push(loop_action);
                row_base.push(NO_BASE_ROW);
                col.push(i as u32);
                prob.push(1.0);
                row_ptr.push(col.len());
            }
        }
        state_row_ptr.push(row_state.len());
        p.mdp.state_row_ptr = state_row_ptr;
        p.mdp.row_state = row_state;
        p.mdp.row_action = row_action;
        p.mdp.row_ptr = row_ptr;
        p.mdp.col = col;
        p.mdp.prob = prob;
        for (t, &f) in p.mdp.terminal.iter_mut().zip(&failed) {
            *t &= !f;
        }
        p.row_base = row_base;
        p.absorbing = failed;
        p
    }

    /// Whether product state `i` is a failed terminal state made absorbing
    /// ([`Terminal::Absorb`]): its one row is the self-loop.
    pub fn is_absorbing(&self, i: usize) -> bool {
        self.absorbing.get(i).copied().unwrap_or(false)
    }

    /// Whether the episode has ended at product state `i`: a terminal state, or one made
    /// absorbing.
    pub fn has_ended(&self, i: usize) -> bool {
        self.mdp.is_terminal(i) || self.is_absorbing(i)
    }
}

/// `row_base` of a self-loop row, which has no row in M.
pub(super) const NO_BASE_ROW: u32 = u32::MAX;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MdpBuilder;

    /// start --`action`--> {goal: 0.5, pit: 0.5}, goal and pit terminal: with `F goal`,
    /// (pit, trap) is a failed end.
    fn fork(action: &str) -> crate::Mdp {
        let mut b = MdpBuilder::new(vec![action.to_string()]);
        let s0 = b.add_state("start", &[]);
        let goal = b.add_state("goal", &["goal"]);
        let pit = b.add_state("pit", &["pit"]);
        b.add_row(s0, crate::ActionId(0), &[(goal, 0.5), (pit, 0.5)]);
        b.set_terminal(goal);
        b.set_terminal(pit);
        b.set_initial(s0);
        b.build().unwrap()
    }

    #[test]
    fn absorb_gives_each_failed_end_one_self_loop_and_keeps_everything_else() {
        let m = fork("go");
        let stop = Product::build(&m, "F goal", &ltl::BuildOptions::default()).unwrap();
        let absorb = stop.clone().with_terminal(Terminal::Absorb);
        assert_eq!(stop.n_states(), absorb.n_states());
        let failed: Vec<usize> = (0..stop.n_states())
            .filter(|&i| stop.mdp().is_terminal(i) && !stop.is_accepting(i))
            .collect();
        assert_eq!(failed.len(), 1);
        let f = failed[0];
        assert!(absorb.is_absorbing(f) && absorb.has_ended(f) && !absorb.mdp().is_terminal(f));
        assert_eq!(absorb.mdp().n_rows(), stop.mdp().n_rows() + 1);
        let r = absorb.mdp().rows(f).start;
        assert_eq!(absorb.mdp().rows(f).len(), 1);
        assert_eq!(absorb.mdp().transitions(r), (&[f as u32][..], &[1.0][..]));
        assert_eq!(absorb.mdp().action_names()[absorb.mdp().row_action(r).idx()], ABSORB_ACTION);
        assert_eq!(absorb.row_base(r), None);
        assert_eq!(absorb.row_base(0), Some(0));
        // The accepting end stays terminal; reachability of S̄_F is unchanged.
        for i in 0..stop.n_states() {
            assert_eq!(stop.is_accepting(i), absorb.is_accepting(i));
            assert_eq!(stop.can_reach_accepting(i), absorb.can_reach_accepting(i));
            if i != f {
                assert_eq!(stop.mdp().is_terminal(i), absorb.mdp().is_terminal(i));
                assert!(!absorb.is_absorbing(i));
            }
        }
        // Stop is the identity.
        let same = stop.clone().with_terminal(Terminal::Stop);
        assert_eq!(same.mdp().n_rows(), stop.mdp().n_rows());
        assert!((0..same.n_states()).all(|i| !same.is_absorbing(i)));
    }

    #[test]
    fn the_loop_action_is_primed_when_the_model_has_an_action_called_absorb() {
        let m = fork(ABSORB_ACTION);
        let p = Product::build(&m, "F goal", &ltl::BuildOptions::default()).unwrap();
        let a = p.with_terminal(Terminal::Absorb);
        assert_eq!(a.mdp().action_names(), ["absorb", "absorb'"]);
    }

    #[test]
    fn names_round_trip() {
        for t in [Terminal::Stop, Terminal::Absorb] {
            assert_eq!(Terminal::from_name(t.name()), Some(t));
        }
        assert_eq!(Terminal::from_name("halt"), None);
    }
}

//! The Bellman map of a policy model in V-form, Φ(V)(s) = V_model(Q(s,·)) with
//! Q = r + γTV (paper notes, "Solve in V-form"; for paper Eq. 3, V_model = Σ_a π Q with
//! π = softmax(Q)), and the rows of its Jacobian that Newton's method needs.

use crate::PolicyModel;
use crate::linalg::kernels::{max_abs_diff, nan_max};
use crate::model::softmax_into;
use mdp::Mdp;

/// The Bellman map of one policy model on one MDP.
#[derive(Copy, Clone)]
pub(crate) struct Bellman<'a> {
    pub mdp: &'a Mdp,
    pub gamma: f64,
    pub model: PolicyModel,
}

impl Bellman<'_> {
    /// Q(s,·), π(s,·) from V, and returns the model's value of Q(s,·) (0 at a terminal
    /// state).
    #[inline]
    pub(crate) fn state_update(
        &self,
        r: &[f64],
        v: &[f64],
        s: usize,
        q: &mut [f64],
        pi: &mut [f64],
    ) -> f64 {
        let rows = self.mdp.rows(s);
        self.state_update_rows(r, v, s, &mut q[rows.clone()], &mut pi[rows])
    }

    /// [`Bellman::state_update`] into `q` and `pi` holding the values of s's rows only,
    /// in order (the Newton steps on a block keep those of the block's rows alone).
    #[inline]
    pub(crate) fn state_update_rows(
        &self,
        r: &[f64],
        v: &[f64],
        s: usize,
        q: &mut [f64],
        pi: &mut [f64],
    ) -> f64 {
        let mdp = self.mdp;
        let rows = mdp.rows(s);
        if rows.is_empty() {
            return 0.0;
        }
        let (q, pi) = (&mut q[..rows.len()], &mut pi[..rows.len()]);
        let mut max = f64::NEG_INFINITY;
        for (qk, row) in q.iter_mut().zip(rows) {
            let (t, p) = mdp.transitions(row);
            let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * v[s2 as usize]).sum();
            let qr = r[row] + self.gamma * ev;
            *qk = qr;
            max = max.max(qr);
        }
        let (z, mean_q) = softmax_into(q, max, pi);
        self.model.value(max, z, mean_q)
    }

    /// Row s of the Jacobian I − γP_w of G(V) = V − Φ(V) off the diagonal, restricted to
    /// a set of states, with the model's Newton weights w at Φ(s) = `phi` (`q` and
    /// `pi` hold the values of s's rows only, in order): for each transition t out of s's
    /// rows whose target is in the set (`local(t)`, its index there), `sub(index, γ w
    /// p_t)`, the amount to subtract from that entry.
    pub(crate) fn jacobian_row<L>(
        &self,
        s: usize,
        (q, pi): (&[f64], &[f64]),
        phi: f64,
        local: impl Fn(usize) -> Option<L>,
        mut sub: impl FnMut(L, f64),
    ) {
        let (row_ptr, probs) = (self.mdp.row_ptr(), self.mdp.probs());
        for (k, row) in self.mdp.rows(s).enumerate() {
            let wr = self.model.newton_weight(pi[k], q[k], phi);
            for t in row_ptr[row]..row_ptr[row + 1] {
                if let Some(l) = local(t) {
                    sub(l, self.gamma * wr * probs[t]);
                }
            }
        }
    }

    /// Q = r + γ T V, π = softmax(Q) and Φ(V) over every state, into the given
    /// buffers.
    pub(crate) fn apply(
        &self,
        r: &[f64],
        v: &[f64],
        q: &mut [f64],
        pi: &mut [f64],
        phi: &mut [f64],
    ) {
        for (s, phi_s) in phi.iter_mut().enumerate() {
            *phi_s = self.state_update(r, v, s, q, pi);
        }
    }
}

/// ‖Φ(V) − V‖∞ and max(1, ‖V‖∞).
pub(crate) fn gap(v: &[f64], phi: &[f64]) -> (f64, f64) {
    let res = max_abs_diff(v, phi);
    let scale = v.iter().fold(1.0f64, |m, x| nan_max(m, x.abs()));
    (res, scale)
}

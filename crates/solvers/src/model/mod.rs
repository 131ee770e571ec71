//! The policy-model seam: how a state's value V and policy π follow from its Q values,
//! and the weights that the derivative of that map puts into every linear system.
//!
//! A policy model is a map from the Q values of one state's rows to π over those rows and
//! a value V(s). The Q fixed point is then Q(s,a) = r(s,a) + γ Σ_s' T(s,a,s') V(s'), with
//! V = 0 at terminal states, solved in V-form as G(V) = V − Φ(V) = 0 ([`crate::q`]). What
//! the solvers need of a model, and all they know of it:
//!
//! | what | where it is used |
//! |---|---|
//! | π and V from one state's Q ([`PolicyModel::policy_and_value`]) | Φ, every Q solve |
//! | the Newton weight w = ∂V(s)/∂Q(s,a) ([`PolicyModel::newton_weight`]) | Jacobian rows I − γP_w, dQ/dθ's system, the adjoint φ |
//! | the quasi-Newton weight, nonnegative ([`PolicyModel::quasi_weight`]) | the Q solve far from its fixed point, preconditioners |
//! | whether w can be negative ([`PolicyModel::signed_weights`]) | whether the derivative systems need the quasi-Newton preconditioner |
//! | the Bellman residual ([`PolicyModel::bellman_residual`]) | checks and tests |
//!
//! Every model's policy is π = softmax(Q) (paper Eq. 2), so J_mle, dπ/dθ and ȳ are the
//! same functions of Q in every model; the models differ in V, hence in Q.
//!
//! A new model is one file here (its functions, beside those of [`boltzmann`]) and one
//! arm of the `dispatch!` macro below, plus its [`PolicyModel`] variant.

mod boltzmann;
mod max_ent;

use mdp::Mdp;
use serde::{Deserialize, Serialize};

/// Which policy model links Q, V and π. Results written as JSON spell it by its
/// [`PolicyModel::name`] (`boltzmann`, `maxent`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum PolicyModel {
    /// Paper Eq. (3): V(s) = Σ_a π(s,a) Q(s,a) with π = softmax(Q), a Boltzmann policy
    /// over an expected-SARSA fixed point (which may have several solutions for large θ:
    /// paper notes, "Eq. (3) may have no unique solution").
    #[default]
    Boltzmann,
    /// Maximum causal entropy (Ziebart 2010; soft value iteration): V(s) =
    /// log Σ_a exp Q(s,a), π = exp(Q − V) = softmax(Q). Its fixed point is unique (Φ is a
    /// γ-contraction) and its derivative has the nonnegative weights π.
    MaxEnt,
}

/// Runs `$body` with `$m` naming the module of `$model`'s functions: the one place that
/// lists the models.
macro_rules! dispatch {
    ($model:expr, $m:ident => $body:expr) => {
        match $model {
            PolicyModel::Boltzmann => {
                use boltzmann as $m;
                $body
            }
            PolicyModel::MaxEnt => {
                use max_ent as $m;
                $body
            }
        }
    };
}

impl PolicyModel {
    /// Every model, the default first.
    pub const ALL: &'static [PolicyModel] = &[PolicyModel::Boltzmann, PolicyModel::MaxEnt];

    /// The model's name as the front ends spell it (`boltzmann`, `maxent`).
    pub fn name(self) -> &'static str {
        dispatch!(self, m => m::NAME)
    }

    /// π over one state's rows (softmax of `q`, into `pi`) and the state's value V(s)
    /// under this model. `q` is not empty.
    #[inline]
    pub fn policy_and_value(self, q: &[f64], pi: &mut [f64]) -> f64 {
        let max = q.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let (z, mean_q) = softmax_into(q, max, pi);
        self.value(max, z, mean_q)
    }

    /// A state's value from its softmax's pieces: the largest Q `max`, z = Σ_a exp(Q −
    /// max) and Σ_a π Q (`mean_q`), as [`softmax_into`] gives them (the Bellman map's loop
    /// computes them in one pass over the rows, which every model shares).
    #[inline]
    pub(crate) fn value(self, max: f64, z: f64, mean_q: f64) -> f64 {
        dispatch!(self, m => m::value(max, z, mean_q))
    }

    /// The Newton weight of a row, w = ∂V(s)/∂Q(s,a), at policy `pi`, Q value `q` and
    /// state value `v`: the weight of the row in the Jacobian I − γP_w of G and in the
    /// systems of dQ/dθ and of the adjoint φ.
    #[inline]
    pub fn newton_weight(self, pi: f64, q: f64, v: f64) -> f64 {
        dispatch!(self, m => m::newton_weight(pi, q, v))
    }

    /// The Newton and the quasi-Newton weight of a row from its policy `pi` and its
    /// advantage `c` = Q − V, as the Newton steps of the Q solve load them (the Newton
    /// weight from the advantage rounds differently from [`PolicyModel::newton_weight`] in
    /// the last bit; both forms are kept so that the iterates stay as they were).
    #[inline]
    pub(crate) fn step_weights(self, pi: f64, c: f64) -> (f64, f64) {
        dispatch!(self, m => (m::newton_weight_of_advantage(pi, c), m::quasi_weight(pi, c)))
    }

    /// A nonnegative weight close to the Newton weight, for the steps far from the fixed
    /// point and for preconditioners (I − γP_x is then an M-matrix).
    #[inline]
    pub fn quasi_weight(self, pi: f64, c: f64) -> f64 {
        dispatch!(self, m => m::quasi_weight(pi, c))
    }

    /// Whether a Newton weight can be negative (then I − γP_w need not be an M-matrix,
    /// and its iterative solves are preconditioned with the quasi-Newton weights).
    pub fn signed_weights(self) -> bool {
        dispatch!(self, m => m::SIGNED_WEIGHTS)
    }

    /// π = softmax(Q) over every row of `mdp` (paper Eq. 2; every model's policy).
    pub fn policy(self, mdp: &Mdp, q: &[f64]) -> Vec<f64> {
        crate::policy::softmax_policy(mdp, q)
    }

    /// ‖Q − (r + γ T V_Q)‖∞ with V_Q(s) this model's value of Q(s,·) (0 at terminal
    /// states): how far `q` is from the model's fixed point.
    pub fn bellman_residual(self, mdp: &Mdp, r: &[f64], gamma: f64, q: &[f64]) -> f64 {
        let mut pi = vec![0.0; mdp.n_rows()];
        let v: Vec<f64> = (0..mdp.n_states())
            .map(|s| {
                let rows = mdp.rows(s);
                if rows.is_empty() {
                    0.0
                } else {
                    self.policy_and_value(&q[rows.clone()], &mut pi[rows])
                }
            })
            .collect();
        (0..mdp.n_rows())
            .map(|row| {
                let (t, p) = mdp.transitions(row);
                let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * v[s2 as usize]).sum();
                (q[row] - r[row] - gamma * ev).abs()
            })
            .fold(0.0, crate::linalg::kernels::nan_max)
    }
}

impl std::fmt::Display for PolicyModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PolicyModel {
    type Err = String;

    /// `boltzmann` or `maxent` (any case).
    fn from_str(s: &str) -> Result<Self, String> {
        let all = PolicyModel::ALL;
        all.iter().copied().find(|m| m.name().eq_ignore_ascii_case(s)).ok_or_else(|| {
            let names: Vec<&str> = all.iter().map(|m| m.name()).collect();
            format!("unknown policy model `{s}`: expected one of {}", names.join(", "))
        })
    }
}

/// π = softmax(`q`) into `pi`, stably, given the largest Q `max` (subtracted; exp(0) = 1
/// exactly, no call for the largest Q: a quarter of the calls on the grids, where exp was
/// a fifth of the Q solve). Returns z = Σ exp(Q − max) and Σ π Q, from which every
/// model's value follows ([`PolicyModel::value`]); both in one pass after the
/// exponentials (Σ π Q costs a multiply-add a row, cheaper than a second pass for the
/// models that do not read it).
#[inline]
pub(crate) fn softmax_into(q: &[f64], max: f64, pi: &mut [f64]) -> (f64, f64) {
    let mut z = 0.0;
    for (pk, &qk) in pi.iter_mut().zip(q) {
        let d = qk - max;
        let e = if d == 0.0 { 1.0 } else { d.exp() };
        *pk = e;
        z += e;
    }
    let mut mean_q = 0.0;
    for (pk, &qk) in pi.iter_mut().zip(q) {
        *pk /= z;
        mean_q += *pk * qk;
    }
    (z, mean_q)
}

#[cfg(test)]
mod tests {
    use super::PolicyModel;

    /// Names round-trip through `FromStr`, in any case, and are serde's; an unknown name
    /// lists the known.
    #[test]
    fn names_parse_back() {
        for &m in PolicyModel::ALL {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{}\"", m.name()));
            assert_eq!(m.name().parse::<PolicyModel>(), Ok(m));
            assert_eq!(m.name().to_uppercase().parse::<PolicyModel>(), Ok(m));
        }
        let err = "soft".parse::<PolicyModel>().unwrap_err();
        assert!(err.contains("boltzmann"), "{err}");
    }

    /// The Newton weight is ∂V/∂Q: against central differences of V on random Q.
    #[test]
    fn newton_weight_is_the_derivative_of_the_value() {
        let qs: &[&[f64]] = &[&[0.3, -1.2, 2.0], &[5.0, 5.0], &[-40.0, 1e-3, 0.7, 3.1]];
        for &m in PolicyModel::ALL {
            for q in qs {
                let mut pi = vec![0.0; q.len()];
                let v = m.policy_and_value(q, &mut pi);
                for a in 0..q.len() {
                    let h = 1e-6;
                    let at = |d: f64| {
                        let mut qd = q.to_vec();
                        qd[a] += d;
                        m.policy_and_value(&qd, &mut vec![0.0; q.len()])
                    };
                    let fd = (at(h) - at(-h)) / (2.0 * h);
                    let w = m.newton_weight(pi[a], q[a], v);
                    assert!((fd - w).abs() < 1e-7, "{m} {q:?} row {a}: {fd} vs {w}");
                    let (w2, quasi) = m.step_weights(pi[a], q[a] - v);
                    assert!((w2 - w).abs() < 1e-14, "{m}: {w2} vs {w}");
                    assert!(quasi >= 0.0);
                    assert!(m.signed_weights() || w >= 0.0);
                }
            }
        }
    }
}

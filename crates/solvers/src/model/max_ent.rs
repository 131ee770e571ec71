//! The maximum causal entropy model (Ziebart 2010; soft value iteration): V(s) =
//! log Σ_a exp Q(s,a), π(a|s) = exp(Q(s,a) − V(s)) = softmax(Q).
//!
//! Its derivative: ∂V/∂Q(s,a) = π(s,a) ≥ 0, so the Newton weights are π, I − γP_π is an
//! M-matrix, and the derivative of Eq. (7)'s form, (I − γP_π) dV = π·F, is exact (there
//! is no paper/exact split). The Bellman map Φ(V) = log Σ_a exp(r + γTV) is a
//! γ-contraction in the max norm, so its fixed point is unique. Φ is convex in V and
//! Φ(V) = r_π + H(π) + γP_π V at π = softmax(Q(V)) (log-sum-exp = Σ π Q + entropy), so
//! the Newton step (I − γP_π)V' = Φ(V) − γP_π V = r_π + H(π) is soft policy evaluation:
//! Newton's method is soft policy iteration, whose values improve monotonically from any
//! start (the policy improvement theorem of the entropy-regularised MDP), and near the
//! fixed point it converges quadratically.

/// The front ends' name.
pub(super) const NAME: &str = "maxent";

/// w = π is never negative.
pub(super) const SIGNED_WEIGHTS: bool = false;

/// V = log Σ_a exp Q = max Q + log Σ_a exp(Q − max Q).
#[inline]
pub(super) fn value(max: f64, z: f64, _mean_q: f64) -> f64 {
    max + z.ln()
}

/// w(s, a) = ∂V(s)/∂Q(s,a) = π(s,a).
#[inline]
pub(super) fn newton_weight(pi: f64, _q: f64, _v: f64) -> f64 {
    pi
}

/// w = π, whatever the advantage.
#[inline]
pub(super) fn newton_weight_of_advantage(pi: f64, _c: f64) -> f64 {
    pi
}

/// The Newton weight itself: it is nonnegative already.
#[inline]
pub(super) fn quasi_weight(pi: f64, _c: f64) -> f64 {
    pi
}

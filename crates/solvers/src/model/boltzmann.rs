//! Paper Eq. (3), the Boltzmann model: V(s) = Σ_a π(s,a) Q(s,a) with π = softmax(Q).
//!
//! Its derivative: ∂V/∂Q(s,a) = π(s,a)·(1 + Q(s,a) − V(s)) = w (paper notes, "Eq. (7) is
//! an approximation": Eq. 7 takes π for w). w is negative on rows whose Q is more than 1
//! below V, so I − γP_w need not be an M-matrix, and Eq. (3) may have several fixed
//! points for large θ.

/// The front ends' name.
pub(super) const NAME: &str = "boltzmann";

/// w = π(1 + Q − V) is negative where Q < V − 1.
pub(super) const SIGNED_WEIGHTS: bool = true;

/// λ of the quasi-Newton weights π·max(0, 1 + λ(Q − V)).
pub(crate) const QUASI_LAMBDA: f64 = 0.5;

/// V = Σ_a π Q (π = softmax(Q)).
#[inline]
pub(super) fn value(_max: f64, _z: f64, mean_q: f64) -> f64 {
    mean_q
}

/// w(s, a) = π(s,a)·(1 + Q(s,a) − V(s)).
#[inline]
pub(super) fn newton_weight(pi: f64, q: f64, v: f64) -> f64 {
    pi * (1.0 + q - v)
}

/// w = π(1 + c) from the advantage c = Q − V.
#[inline]
pub(super) fn newton_weight_of_advantage(pi: f64, c: f64) -> f64 {
    pi * (1.0 + c)
}

/// The quasi-Newton weight π·max(0, 1 + λc), λ = [`QUASI_LAMBDA`] (λ = 0: soft policy
/// iteration; λ = 1: Newton, clipped at 0).
#[inline]
pub(super) fn quasi_weight(pi: f64, c: f64) -> f64 {
    pi * (1.0 + QUASI_LAMBDA * c).max(0.0)
}

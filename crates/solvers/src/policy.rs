//! The softmax policy of paper Eq. (2), every policy model's π
//! ([`crate::PolicyModel`]), computed stably (log-sum-exp with the maximum subtracted, so
//! |Q| in the thousands neither overflows nor loses the policy).

use mdp::Mdp;

/// π_Q(s, a) = exp Q(s,a) / Σ_ã exp Q(s,ã) for every row (paper Eq. 2).
pub fn softmax_policy(mdp: &Mdp, q: &[f64]) -> Vec<f64> {
    let mut pi = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows(s);
        if rows.is_empty() {
            continue;
        }
        let m = q[rows.clone()].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let mut z = 0.0;
        for r in rows.clone() {
            pi[r] = (q[r] - m).exp();
            z += pi[r];
        }
        for r in rows {
            pi[r] /= z;
        }
    }
    pi
}

/// log π_Q(s, a) = Q(s,a) − log Σ_ã exp Q(s,ã) for every row, without forming π.
pub fn log_softmax_policy(mdp: &Mdp, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows(s);
        if rows.is_empty() {
            continue;
        }
        let m = q[rows.clone()].iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        let lse = m + q[rows.clone()].iter().map(|&x| (x - m).exp()).sum::<f64>().ln();
        for r in rows {
            out[r] = q[r] - lse;
        }
    }
    out
}

//! The probability-one homotopy of [`super::continuation`] on the equations of a set of
//! states, V elsewhere held: the last resort of the Q solve on a small block where the
//! Newton steps stalled, and the local solver of a nonlinear elimination whose Newton
//! steps stalled ([`Newton::eliminate`]).

use super::continuation;
use super::newton::{Newton, row_offsets};
use std::ops::Range;

/// Where [`Newton::homotopy_on`] starts its first curve (the second starts at the other).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Start {
    /// At x = 0.
    Zero,
    /// At the states' current V: the curve then tends to end at the zero nearest to it,
    /// so that a solve reaches the fixed point its own steps were heading for (Eq. 3 may
    /// have several).
    Current,
}

impl Newton<'_, '_> {
    /// The fallback of [`Evaluator::solve_q`] for diagonal block `bi` when its
    /// (quasi-)Newton steps stalled: the probability-one homotopy of
    /// [`super::continuation`] on G(x) = x − Φ(x) over the block (V below it final),
    /// started at V = 0 and, failing that, at the block's current V ([`Start::Zero`]: a
    /// stalled iterate tends to sit next to the ghost that stalled it, where the curve
    /// makes hairpin turns), with the dense Jacobian I − γP_w of the block. On success
    /// the block's V is the zero found, to ‖G‖∞ ≤ `tol_abs`; otherwise V is left as it
    /// was. Returns the steps made.
    ///
    /// [`Evaluator::solve_q`]: crate::Evaluator::solve_q
    pub(crate) fn homotopy(&self, bi: usize, r: &[f64], tol_abs: f64, v: &mut [f64]) -> usize {
        let mdp = self.bell.mdp;
        let cols = mdp.cols();
        let states: Vec<usize> = self.sys.block_range(bi).map(|p| self.sys.state(p)).collect();
        // Q and π of the block's rows: those of its i-th state at row_off[i]..row_off[i + 1].
        let mut row_off = Vec::new();
        row_offsets(mdp, &states, &mut row_off);
        let (mut q, mut pi) = (vec![0.0; row_off[states.len()]], vec![0.0; row_off[states.len()]]);
        let mut local = vec![u32::MAX; mdp.n_states()];
        for (i, &s) in states.iter().enumerate() {
            local[s] = i as u32;
        }
        let in_set = |_: usize, t: usize| Some(local[cols[t] as usize]).filter(|&j| j != u32::MAX);
        let rows = |i: usize| row_off[i]..row_off[i + 1];
        let (zero, steps) =
            self.homotopy_on(r, &states, in_set, (rows, &mut q, &mut pi), v, tol_abs, Start::Zero);
        if let Some(x) = zero {
            for (i, &s) in states.iter().enumerate() {
                v[s] = x[i];
            }
        }
        steps
    }

    /// The homotopy on G(x) = x − Φ(x) over `states` alone, V elsewhere as `v` holds it
    /// (Φ of those states depends on the others only through V, held), from the start
    /// `first` says and then from the other ([`Start`]). `in_set(i, t)` is the index in
    /// `states` of the target of MDP transition `t` out of the i-th state's rows, where it
    /// is one of them; Q and π of the i-th state's rows are written at `rows(i)` of `q`
    /// and `pi`. Returns the zero found to ‖G‖∞ ≤
    /// `tol` (None where neither curve reached one) and the steps made; `v` is as it was.
    pub(crate) fn homotopy_on(
        &self,
        r: &[f64],
        states: &[usize],
        in_set: impl Fn(usize, usize) -> Option<u32>,
        (rows, q, pi): (impl Fn(usize) -> Range<usize>, &mut [f64], &mut [f64]),
        v: &mut [f64],
        tol: f64,
        first: Start,
    ) -> (Option<Vec<f64>>, usize) {
        let n = states.len();
        let stuck: Vec<f64> = states.iter().map(|&s| v[s]).collect();
        let mut steps = 0;
        let mut zero = None;
        let starts = match first {
            Start::Zero => [vec![0.0; n], stuck.clone()],
            Start::Current => [stuck.clone(), vec![0.0; n]],
        };
        for a in starts {
            let out = continuation::track(&a, tol, |x, gx, jac| {
                for (i, &s) in states.iter().enumerate() {
                    v[s] = x[i];
                }
                jac.iter_mut().for_each(|e| *e = 0.0);
                for (i, &s) in states.iter().enumerate() {
                    let (q, pi) = (&mut q[rows(i)], &mut pi[rows(i)]);
                    let phi = self.bell.state_update_rows(r, v, s, q, pi);
                    gx[i] = x[i] - phi;
                    jac[i * n + i] = 1.0;
                    self.bell.jacobian_row(
                        s,
                        (&*q, &*pi),
                        phi,
                        |t| in_set(i, t),
                        |j, a| jac[i * n + j as usize] -= a,
                    );
                }
            });
            steps += out.steps;
            if out.converged {
                zero = Some(out.x);
                break;
            }
        }
        for (i, &s) in states.iter().enumerate() {
            v[s] = stuck[i];
        }
        (zero, steps)
    }
}

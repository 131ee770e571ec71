//! The last resort of the Q solve on a small block where the Newton steps stalled: the
//! probability-one homotopy of [`super::continuation`] on G(x) = x − Φ(x) over the block.

use super::continuation;
use super::newton::Newton;

impl Newton<'_, '_> {
    /// The fallback of [`Evaluator::solve_q`] for diagonal block `bi` when its
    /// (quasi-)Newton steps stalled: the probability-one homotopy of
    /// [`super::continuation`] on G(x) = x − Φ(x) over the block (V below it final),
    /// started at V = 0 and, failing that, at the block's current V, with the dense
    /// Jacobian I − γP_w of the block. On success the block's V is the zero found, to
    /// ‖G‖∞ ≤ `tol_abs`; otherwise V is left as it was. Returns the steps made.
    pub(crate) fn homotopy(&self, bi: usize, r: &[f64], tol_abs: f64, v: &mut [f64]) -> usize {
        let mdp = self.bell.mdp;
        let cols = mdp.cols();
        let states: Vec<usize> = self.sys.block_range(bi).map(|p| self.sys.state(p)).collect();
        let nb = states.len();
        // Q and π of the block's rows: those of its i-th state at row_off[i]..row_off[i + 1].
        let mut row_off = Vec::new();
        super::newton::row_offsets(mdp, &states, &mut row_off);
        let (mut q, mut pi) = (vec![0.0; row_off[nb]], vec![0.0; row_off[nb]]);
        let mut local = vec![u32::MAX; mdp.n_states()];
        for (i, &s) in states.iter().enumerate() {
            local[s] = i as u32;
        }
        let stuck: Vec<f64> = states.iter().map(|&s| v[s]).collect();
        let mut vw = v.to_vec();
        let mut steps = 0;
        // From V = 0 first: the stalled iterate itself tends to sit next to the ghost that
        // stalled it, where the curve makes hairpin turns.
        for a in [vec![0.0; nb], stuck] {
            let out = continuation::track(&a, tol_abs, |x, gx, jac| {
                for (i, &s) in states.iter().enumerate() {
                    vw[s] = x[i];
                }
                jac.iter_mut().for_each(|e| *e = 0.0);
                for (i, &s) in states.iter().enumerate() {
                    let rows = row_off[i]..row_off[i + 1];
                    let (q, pi) = (&mut q[rows.clone()], &mut pi[rows]);
                    let phi = self.bell.state_update_rows(r, &vw, s, q, pi);
                    gx[i] = x[i] - phi;
                    jac[i * nb + i] = 1.0;
                    let in_block =
                        |t: usize| Some(local[cols[t] as usize]).filter(|&j| j != u32::MAX);
                    self.bell.jacobian_row(s, (&*q, &*pi), phi, in_block, |j, a| {
                        jac[i * nb + j as usize] -= a
                    });
                }
            });
            steps += out.steps;
            if out.converged {
                for (i, &s) in states.iter().enumerate() {
                    v[s] = out.x[i];
                }
                break;
            }
        }
        steps
    }
}

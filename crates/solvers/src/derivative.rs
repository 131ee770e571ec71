//! The derivatives: dQ/dθ (paper Eq. 7, and the exact derivative of the fixed point),
//! dπ/dθ (Eq. 8) and dȳ/dθ (Eq. 9 with the π weight the printed equation drops), each
//! column by column, forward (one solve per feature).

use crate::system::Solve;
use crate::y_bar::YBar;
use crate::{Evaluator, Features, GradientMode, QSolution, SolverError};
use mdp::Mdp;

/// dQ/dθ and dV/dθ, column-major with one column per feature.
#[derive(Clone, Debug, PartialEq)]
pub struct DQ {
    /// Number of features k.
    pub k: usize,
    /// dQ/dθ: `dq[j * n_rows + row]`.
    pub dq: Vec<f64>,
    /// dV/dθ: `dv[j * n_states + s]`.
    pub dv: Vec<f64>,
}

impl DQ {
    /// Column j of dQ/dθ.
    pub fn dq_col(&self, j: usize) -> &[f64] {
        let n = self.dq.len() / self.k.max(1);
        &self.dq[j * n..(j + 1) * n]
    }
}

/// c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s) for every row, from ȳ per state.
pub(crate) fn contrast(mdp: &Mdp, y: &[f64]) -> Vec<f64> {
    (0..mdp.n_rows()).map(|r| contrast_row(mdp, y, r)).collect()
}

/// c(r) of [`contrast`] for one row, where a vector over rows is not to be held.
pub(crate) fn contrast_row(mdp: &Mdp, y: &[f64], r: usize) -> f64 {
    let (t, pr) = mdp.transitions(r);
    let ty: f64 = t.iter().zip(pr).map(|(&s2, &p)| p * y[s2 as usize]).sum();
    ty - y[mdp.row_state(r)]
}

impl Evaluator<'_> {
    /// dQ/dθ for all k features from one factorisation of I − γP_x (x = π for the paper's
    /// Eq. (7), x = w for the exact derivative):
    /// (I − γP_x) dV = Σ_a x(s,a) F(s,a), then dQ = F + γ T dV.
    pub fn dq_dtheta(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
    ) -> Result<DQ, SolverError> {
        let mdp = self.mdp;
        let k = features.n_features();
        let x = self.weights_of(sol, mode);
        let prec = self.preconditioner_weights(sol, mode);
        self.q_sys.set_weights_preconditioned(mdp, &x, prec.as_deref())?;
        let n = self.q_sys.n();
        let mut z = vec![0.0; n * k];
        for p in 0..n {
            for r in mdp.rows(self.q_sys.state(p)) {
                let (f, val) = features.row(r);
                for (&j, &fv) in f.iter().zip(val) {
                    z[j as usize * n + p] += x[r] * fv;
                }
            }
        }
        self.q_sys.solve(&mut z, Solve::columns(k))?;
        let ns = mdp.n_states();
        let dv = self.q_sys.scatter(&z, k, ns);
        let nr = mdp.n_rows();
        let mut dq = vec![0.0; nr * k];
        for row in 0..nr {
            let (t, pr) = mdp.transitions(row);
            let (f, val) = features.row(row);
            for (&jf, &fv) in f.iter().zip(val) {
                dq[jf as usize * nr + row] += fv;
            }
            for j in 0..k {
                let ev: f64 = t.iter().zip(pr).map(|(&s2, &p)| p * dv[j * ns + s2 as usize]).sum();
                dq[j * nr + row] += self.gamma * ev;
            }
        }
        Ok(DQ { k, dq, dv })
    }

    /// dπ/dθ of paper Eq. (8): π(s,a)(dQ(s,a) − Σ_ã π(s,ã) dQ(s,ã)), column-major.
    pub fn dpi_dtheta(&self, sol: &QSolution, dq: &DQ) -> Vec<f64> {
        let mdp = self.mdp;
        let nr = mdp.n_rows();
        let mut out = vec![0.0; nr * dq.k];
        for j in 0..dq.k {
            let d = dq.dq_col(j);
            for s in 0..mdp.n_states() {
                let mean: f64 = mdp.rows(s).map(|r| sol.pi[r] * d[r]).sum();
                for r in mdp.rows(s) {
                    out[j * nr + r] = sol.pi[r] * (d[r] - mean);
                }
            }
        }
        out
    }

    /// c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s): the factor that multiplies dQ in Eq. (9).
    pub(crate) fn y_contrast(&self, y: &YBar) -> Vec<f64> {
        contrast(self.mdp, &y.y)
    }

    /// dȳ/dθ of paper Eq. (9) with the π weight the printed equation drops (paper notes,
    /// "Eq. (9) drops π"):
    /// (I − P_π) dȳ = Σ_a π(s,a) (dQ(s,a) − Σ_ã π(s,ã) dQ(s,ã)) Σ_{s'} T(s,a,s') ȳ(s')
    /// on the transient states, 0 elsewhere; it shares the factorisation of ȳ.
    /// Returns `n_states × k`, column-major.
    pub fn dy_dtheta(&mut self, pi: &[f64], y: &YBar, dq: &DQ) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        let c = self.y_contrast(y);
        self.factor_y(pi)?;
        let k = dq.k;
        let yp = self.y_part()?;
        let n = yp.sys.n();
        let mut z = vec![0.0; n * k];
        for j in 0..k {
            let d = dq.dq_col(j);
            for p in 0..n {
                let rows = mdp.rows(yp.sys.state(p));
                // Σ_a π c dQ − (Σ_a π c)(Σ_ã π dQ), and Σ_a π c = 0 on transient states
                // by Eq. (5), so the first term is the whole right-hand side.
                z[j * n + p] = rows.map(|r| pi[r] * c[r] * d[r]).sum();
            }
        }
        yp.sys.solve(&mut z, Solve::columns(k))?;
        Ok(yp.sys.scatter(&z, k, mdp.n_states()))
    }
}

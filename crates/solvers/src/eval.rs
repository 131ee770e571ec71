//! [`Evaluator`]: Q, π, ȳ and their derivatives for one MDP at any θ.
//!
//! Notation (paper Secs. 3–4, paper notes "Solve in V-form"): rows are the enabled
//! state–action pairs, r = Fθ, Q over rows, V(s) = Σ_a π(s,a) Q(s,a) over states (0 at
//! terminal states), P_x(s,s') = Σ_a x(s,a) T(s,a,s').

use crate::system::{SolverOptions, StateSystem, SystemStats};
use crate::{Features, SolverError};
use mdp::Mdp;
use serde::{Deserialize, Serialize};

/// Above this many unknowns in the Q system, [`Evaluator::solve_q`] warms up longer before
/// Newton (on the generated grids, Newton from max |ΔV| ≈ 10⁻³·‖V‖∞ stalls at 45 000
/// states but converges in two steps from 10⁻⁵).
const BIG_Q_SYSTEM: usize = 20_000;

/// Iteration limit of one iterative block solve inside a Newton step: a Newton system
/// that the Krylov method cannot solve quickly is abandoned for fixed-point sweeps.
const NEWTON_MAX_ITERS: usize = 300;

/// Damped or rejected Newton steps after which a solve continues by accelerated sweeps.
const MAX_BAD_NEWTON_STEPS: usize = 5;

/// History length of the Anderson acceleration of the sweeps.
const ANDERSON_DEPTH: usize = 6;

/// Anderson acceleration (type II) of the fixed-point map V ↦ Φ(V): from the last m
/// differences of residuals f = Φ(V) − V and of images Φ(V), the next iterate is
/// Φ(V) − ΔG γ with γ = argmin ‖f − ΔF γ‖₂ (a small regularised least-squares problem).
/// Used where Newton's linear systems cannot be solved (the sweeps alone converge at the
/// rate ρ(γP_w), which can be close to 1).
///
/// ## Reference
/// H. F. Walker and P. Ni, "Anderson acceleration for fixed-point iterations", SIAM J.
/// Numer. Anal. 49(4), 2011.
struct Anderson {
    depth: usize,
    df: std::collections::VecDeque<Vec<f64>>,
    dg: std::collections::VecDeque<Vec<f64>>,
    last: Option<(Vec<f64>, Vec<f64>)>,
}

impl Anderson {
    fn new(depth: usize) -> Self {
        Self { depth, df: Default::default(), dg: Default::default(), last: None }
    }

    fn clear(&mut self) {
        self.df.clear();
        self.dg.clear();
        self.last = None;
    }

    /// The accelerated successor of `x` whose image is `g = Φ(x)`.
    fn step(&mut self, x: &[f64], g: &[f64]) -> Vec<f64> {
        let f: Vec<f64> = g.iter().zip(x).map(|(a, b)| a - b).collect();
        if let Some((f_prev, g_prev)) = self.last.take() {
            self.df.push_back(f.iter().zip(&f_prev).map(|(a, b)| a - b).collect());
            self.dg.push_back(g.iter().zip(&g_prev).map(|(a, b)| a - b).collect());
            if self.df.len() > self.depth {
                self.df.pop_front();
                self.dg.pop_front();
            }
        }
        let m = self.df.len();
        let mut out = g.to_vec();
        if m > 0 {
            // Normal equations (ΔFᵀΔF + εI) γ = ΔFᵀ f, solved by Gaussian elimination.
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let mut a = vec![vec![0.0; m + 1]; m];
            for i in 0..m {
                for j in 0..m {
                    a[i][j] = dot(&self.df[i], &self.df[j]);
                }
                a[i][m] = dot(&self.df[i], &f);
            }
            let trace: f64 = (0..m).map(|i| a[i][i]).sum::<f64>().max(1e-300);
            for (i, row) in a.iter_mut().enumerate() {
                row[i] += 1e-10 * trace;
            }
            for c in 0..m {
                let p =
                    (c..m).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap_or(c);
                a.swap(c, p);
                if a[c][c].abs() < 1e-300 {
                    self.clear();
                    self.last = Some((f, g.to_vec()));
                    return out;
                }
                for i in c + 1..m {
                    let factor = a[i][c] / a[c][c];
                    for j in c..=m {
                        a[i][j] -= factor * a[c][j];
                    }
                }
            }
            let mut gamma = vec![0.0; m];
            for i in (0..m).rev() {
                let s: f64 = (i + 1..m).map(|j| a[i][j] * gamma[j]).sum();
                gamma[i] = (a[i][m] - s) / a[i][i];
            }
            for (gj, dgj) in gamma.iter().zip(&self.dg) {
                for (o, d) in out.iter_mut().zip(dgj) {
                    *o -= gj * d;
                }
            }
        }
        self.last = Some((f, g.to_vec()));
        out
    }
}

/// Which derivative of Q to use.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GradientMode {
    /// Paper Eq. (7): π held fixed, so dV solves (I − γP_π) dV = Σ_a π F.
    Paper,
    /// The true derivative of the fixed point (3): weights w = π(1 + Q − V) in place of π
    /// (paper notes, "Eq. (7) is an approximation").
    #[default]
    Exact,
}

/// How the fixed point of Eq. (3) is found.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum QMethod {
    /// A few fixed-point sweeps, then Newton on the V-form with backtracking.
    #[default]
    Newton,
    /// Plain Boltzmann fixed-point iteration V ← Σ_a π_Q Q (may oscillate for large θ:
    /// paper notes, "Eq. (3) may have no unique solution").
    FixedPoint,
    /// Gauss–Seidel warm-up, then Anderson-accelerated sweeps, no linear solves: what
    /// Newton falls back to when its systems cannot be solved iteratively.
    Anderson,
}

/// Settings of an [`Evaluator`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvalOptions {
    /// Linear solves.
    pub linear: SolverOptions,
    /// Fixed-point method for Q.
    pub q_method: QMethod,
    /// Stop when ‖Φ(V) − V‖∞ ≤ q_tol · max(1, ‖V‖∞).
    pub q_tol: f64,
    /// Largest number of fixed-point sweeps before Newton starts (the warm-up stops early
    /// once ‖Φ(V) − V‖∞ ≤ 10⁻³·max(1, ‖V‖∞)).
    pub warmup_sweeps: usize,
    /// Iteration limit of Newton (or of the fixed-point iteration, times 100).
    pub max_iters: usize,
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self {
            linear: SolverOptions::default(),
            q_method: QMethod::Newton,
            q_tol: 1e-12,
            warmup_sweeps: 50,
            max_iters: 100,
        }
    }
}

/// The solution of Eq. (3) at one θ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QSolution {
    /// Q over rows.
    pub q: Vec<f64>,
    /// V over states (0 at terminal states).
    pub v: Vec<f64>,
    /// π_Q over rows (Eq. 2).
    pub pi: Vec<f64>,
    /// Fixed-point sweeps plus Newton steps made.
    pub iterations: usize,
    /// Final ‖Φ(V) − V‖∞ (the Bellman residual of Q is at most γ times this).
    pub residual: f64,
}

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

/// ȳ of Eq. (5) for one policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct YBar {
    /// Probability of reaching S̄_F, per state.
    pub y: Vec<f64>,
    /// Relative residual of the transient system.
    pub residual: f64,
}

/// Q, π, ȳ and derivatives for one MDP, with every θ-independent structure made once.
pub struct Evaluator<'a> {
    mdp: &'a Mdp,
    gamma: f64,
    opts: EvalOptions,
    q_sys: StateSystem,
    y: Option<YPart>,
    /// Set when an iterative Newton system could not be solved within
    /// `NEWTON_MAX_ITERS`: later solves skip Newton and converge by sweeps.
    newton_off: bool,
}

struct YPart {
    accepting: Vec<bool>,
    sys: StateSystem,
    /// The π of the current factorisation.
    pi: Vec<f64>,
}

impl<'a> Evaluator<'a> {
    /// An evaluator for `mdp` with discount `gamma` ∈ (0, 1). `accepting` and `reach`
    /// (S̄_F and Reach(S̄_F), per state) enable ȳ; pass `None` for a plain MDP.
    pub fn new(
        mdp: &'a Mdp,
        gamma: f64,
        target: Option<(&[bool], &[bool])>,
        opts: EvalOptions,
    ) -> Result<Self, SolverError> {
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(SolverError::Dimension(format!("γ = {gamma} must lie in (0, 1)")));
        }
        let n = mdp.n_states();
        let non_terminal: Vec<bool> = (0..n).map(|s| !mdp.is_terminal(s)).collect();
        let q_sys = StateSystem::new(mdp, &non_terminal, gamma, &opts.linear)?;
        let y = match target {
            None => None,
            Some((accepting, reach)) => {
                if accepting.len() != n || reach.len() != n {
                    return Err(SolverError::Dimension(format!(
                        "accepting/reach have {}/{} entries for {n} states",
                        accepting.len(),
                        reach.len()
                    )));
                }
                let transient: Vec<bool> =
                    (0..n).map(|s| reach[s] && !accepting[s] && !mdp.is_terminal(s)).collect();
                let sys = StateSystem::new(mdp, &transient, 1.0, &opts.linear)?;
                Some(YPart { accepting: accepting.to_vec(), sys, pi: Vec::new() })
            }
        };
        Ok(Self { mdp, gamma, opts, q_sys, y, newton_off: false })
    }

    /// The MDP.
    pub fn mdp(&self) -> &'a Mdp {
        self.mdp
    }

    /// Statistics of the Q system and of the ȳ system.
    pub fn stats(&self) -> (SystemStats, Option<SystemStats>) {
        (self.q_sys.stats().clone(), self.y.as_ref().map(|y| y.sys.stats().clone()))
    }

    /// Q = r + γ T V, π = softmax(Q) and Φ(V) = Σ_a π Q, into the given buffers.
    fn bellman_into(&self, r: &[f64], v: &[f64], q: &mut [f64], pi: &mut [f64], phi: &mut [f64]) {
        let mdp = self.mdp;
        for (s, phi_s) in phi.iter_mut().enumerate() {
            *phi_s = self.state_update(r, v, s, q, pi);
        }
        debug_assert_eq!(phi.len(), mdp.n_states());
    }

    /// Q(s,·), π(s,·) from V, and returns Σ_a π(s,a) Q(s,a) (0 at a terminal state).
    #[inline]
    fn state_update(&self, r: &[f64], v: &[f64], s: usize, q: &mut [f64], pi: &mut [f64]) -> f64 {
        let mdp = self.mdp;
        let rows = mdp.rows(s);
        if rows.is_empty() {
            return 0.0;
        }
        let mut m = f64::NEG_INFINITY;
        for row in rows.clone() {
            let (t, p) = mdp.transitions(row);
            let ev: f64 = t.iter().zip(p).map(|(&s2, &pr)| pr * v[s2 as usize]).sum();
            let qr = r[row] + self.gamma * ev;
            q[row] = qr;
            m = m.max(qr);
        }
        let mut z = 0.0;
        for row in rows.clone() {
            let e = (q[row] - m).exp();
            pi[row] = e;
            z += e;
        }
        let mut acc = 0.0;
        for row in rows {
            pi[row] /= z;
            acc += pi[row] * q[row];
        }
        acc
    }

    /// One nonlinear Gauss–Seidel sweep V(s) ← Σ_a π Q(s,a) in the solve order of the
    /// Q system (sinks of the condensation first); returns max |ΔV| and max |V|.
    fn gauss_seidel_sweep(
        &self,
        r: &[f64],
        v: &mut [f64],
        q: &mut [f64],
        pi: &mut [f64],
    ) -> (f64, f64) {
        let mut change: f64 = 0.0;
        let mut scale: f64 = 1.0;
        for p in 0..self.q_sys.n() {
            let s = self.q_sys.state(p);
            let new = self.state_update(r, v, s, q, pi);
            change = change.max((new - v[s]).abs());
            scale = scale.max(new.abs());
            v[s] = new;
        }
        (change, scale)
    }

    fn gap(v: &[f64], phi: &[f64]) -> (f64, f64) {
        let res = v.iter().zip(phi).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        let scale = v.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        (res, scale)
    }

    /// The fixed point of paper Eq. (3) for rewards `r` (one per row), solved in V-form.
    ///
    /// Newton's method on G(V) = V − Φ(V), whose Jacobian is I − γP_w with
    /// w = π(1 + Q − V) (paper notes, "Eq. (3) may have no unique solution"), started
    /// from nonlinear Gauss–Seidel sweeps and globalised by backtracking on ‖G‖∞.
    ///
    /// The warm-up runs until max |ΔV| ≤ 10⁻³·max(1, ‖V‖∞) on systems of up to 20 000
    /// states, and to 10⁻⁵ (with up to 20× [`EvalOptions::warmup_sweeps`] sweeps) on
    /// larger ones, where a Newton step costs a large factorisation or a Krylov solve and
    /// Newton from farther away was seen to stall. A step that backtracking had to damp
    /// is followed by 20 more sweeps. When an iterative Newton system cannot be solved in
    /// a few hundred Krylov iterations (I − γP_w is not an M-matrix when some w < 0, and
    /// ILU(0)-BiCGSTAB may then stall), this evaluator stops trying Newton and converges
    /// by fixed-point sweeps, now and in later calls.
    /// The Newton systems are solved inexactly, to the relative tolerance
    /// η = min(10⁻², ‖G‖∞/max(1,‖V‖∞)) (but never tighter than needed to finish in this
    /// step), which keeps the quadratic convergence (Dembo, Eisenstat & Steihaug 1982).
    pub fn solve_q(&mut self, r: &[f64]) -> Result<QSolution, SolverError> {
        let mdp = self.mdp;
        if r.len() != mdp.n_rows() {
            return Err(SolverError::Dimension(format!(
                "{} rewards for {} rows",
                r.len(),
                mdp.n_rows()
            )));
        }
        let tol = self.opts.q_tol;
        let mut v = vec![0.0; mdp.n_states()];
        let mut q = vec![0.0; mdp.n_rows()];
        let mut pi = vec![0.0; mdp.n_rows()];
        let mut phi = vec![0.0; mdp.n_states()];
        let mut it = 0;
        let fp_budget = self.opts.max_iters * 100;
        let mut fp_sweeps = 0;
        let (mut res, mut scale);
        // A plain sweep V ← Φ(V).
        macro_rules! sweep {
            () => {{
                std::mem::swap(&mut v, &mut phi);
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                it += 1;
                fp_sweeps += 1;
            }};
        }
        match self.opts.q_method {
            QMethod::FixedPoint => {
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                while res > tol * scale && res.is_finite() && fp_sweeps < fp_budget {
                    sweep!();
                }
            }
            QMethod::Newton | QMethod::Anderson => {
                // Warm up until Newton's region is likely reached, then Newton steps; a
                // rejected step (the Jacobian I − γP_w may be singular or the step may not
                // decrease ‖Φ(V) − V‖∞ far from the solution) falls back to sweeps.
                let big = self.q_sys.n() > BIG_Q_SYSTEM;
                let sweeps_only = self.opts.q_method == QMethod::Anderson;
                let (warm_tol, warm_max) = if sweeps_only {
                    // Anderson needs no long warm-up: that is for Newton's region.
                    (1e-3, self.opts.warmup_sweeps)
                } else if big {
                    (1e-5, 20 * self.opts.warmup_sweeps)
                } else {
                    (1e-3, self.opts.warmup_sweeps)
                };
                let mut n_warm = 0;
                while n_warm < warm_max {
                    let (change, sc) = self.gauss_seidel_sweep(r, &mut v, &mut q, &mut pi);
                    n_warm += 1;
                    if change.is_nan() || change <= warm_tol * sc {
                        break;
                    }
                }
                it += n_warm;
                self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                (res, scale) = Self::gap(&v, &phi);
                let mut newton = 0;
                let n = self.q_sys.n();
                let mut delta = vec![0.0; n];
                let mut w = vec![0.0; mdp.n_rows()];
                let mut v_new = vec![0.0; mdp.n_states()];
                let mut q2 = vec![0.0; mdp.n_rows()];
                let mut pi2 = vec![0.0; mdp.n_rows()];
                let mut phi2 = vec![0.0; mdp.n_states()];
                let mut anderson = Anderson::new(ANDERSON_DEPTH);
                // Damped or rejected Newton steps in this solve: past a few, Newton is not
                // in its region of fast convergence (seen on small MDPs where damped steps
                // and sweeps undid each other) and the solve continues by accelerated sweeps.
                let mut bad_steps = 0;
                while res > tol * scale && res.is_finite() {
                    if newton >= self.opts.max_iters || fp_sweeps >= fp_budget {
                        break;
                    }
                    if self.newton_off && self.opts.q_method != QMethod::Anderson {
                        // Newton's systems cannot be solved iteratively here: plain
                        // sweeps (measured on the N = 300 grid of `cargo xtask
                        // bench-solvers`: 41 s for Q + dQ/dθ, against 71 s with Anderson's
                        // safeguarded steps, which were faster at N = 200).
                        sweep!();
                        continue;
                    }
                    if bad_steps >= MAX_BAD_NEWTON_STEPS || self.opts.q_method == QMethod::Anderson
                    {
                        // Anderson-accelerated sweeps; a step that does not lower the
                        // residual is replaced by a plain one and the history restarts.
                        let candidate = anderson.step(&v, &phi);
                        self.bellman_into(r, &candidate, &mut q2, &mut pi2, &mut phi2);
                        let (res2, scale2) = Self::gap(&candidate, &phi2);
                        it += 1;
                        fp_sweeps += 1;
                        if res2.is_finite() && res2 < res {
                            v.copy_from_slice(&candidate);
                            std::mem::swap(&mut q, &mut q2);
                            std::mem::swap(&mut pi, &mut pi2);
                            std::mem::swap(&mut phi, &mut phi2);
                            (res, scale) = (res2, scale2);
                        } else {
                            anderson.clear();
                            sweep!();
                        }
                        continue;
                    }
                    newton += 1;
                    it += 1;
                    for (row, wr) in w.iter_mut().enumerate() {
                        *wr = pi[row] * (1.0 + q[row] - phi[mdp.row_state(row)]);
                    }
                    for (p, d) in delta.iter_mut().enumerate() {
                        let s = self.q_sys.state(p);
                        *d = phi[s] - v[s];
                    }
                    let eta = (res / scale).min(1e-2).max(0.1 * tol * scale / res).min(1e-2);
                    self.q_sys
                        .set_tolerance(Some((eta.max(self.opts.linear.tol), NEWTON_MAX_ITERS)));
                    let solved = self
                        .q_sys
                        .set_weights(mdp, &w)
                        .and_then(|()| self.q_sys.solve(&mut delta, 1))
                        .is_ok();
                    self.q_sys.set_tolerance(None);
                    if !solved && self.q_sys.stats().n_iterative > 0 {
                        self.newton_off = true;
                    }
                    let mut accepted = false;
                    let mut t = 1.0;
                    if solved {
                        for _ in 0..20 {
                            v_new.copy_from_slice(&v);
                            for (p, d) in delta.iter().enumerate() {
                                v_new[self.q_sys.state(p)] += t * d;
                            }
                            self.bellman_into(r, &v_new, &mut q2, &mut pi2, &mut phi2);
                            let (res2, scale2) = Self::gap(&v_new, &phi2);
                            if res2.is_finite() && res2 < res * (1.0 - 1e-4 * t) {
                                std::mem::swap(&mut v, &mut v_new);
                                std::mem::swap(&mut q, &mut q2);
                                std::mem::swap(&mut pi, &mut pi2);
                                std::mem::swap(&mut phi, &mut phi2);
                                (res, scale) = (res2, scale2);
                                accepted = true;
                                break;
                            }
                            t *= 0.5;
                        }
                    }
                    if !accepted || t < 1.0 {
                        bad_steps += 1;
                    }
                    if accepted && t < 1.0 {
                        // A damped step: Newton's region is not reached yet, so sweep on.
                        for _ in 0..20 {
                            self.gauss_seidel_sweep(r, &mut v, &mut q, &mut pi);
                        }
                        it += 20;
                        self.bellman_into(r, &v, &mut q, &mut pi, &mut phi);
                        (res, scale) = Self::gap(&v, &phi);
                    }
                    if !accepted {
                        let before = res;
                        for _ in 0..20 {
                            sweep!();
                        }
                        if (res.is_nan() || res >= before) && res <= 1e3 * tol * scale {
                            // Both Newton and sweeps stall at the floating-point floor.
                            break;
                        }
                    }
                }
            }
        }
        if res.is_nan() || res > tol * scale {
            return Err(SolverError::NotConverged {
                what: format!("the softmax fixed point of Eq. (3) ({:?})", self.opts.q_method),
                iterations: it,
                residual: res,
            });
        }
        // Report the consistent triple: V = Σ π Q at the returned Q.
        Ok(QSolution { q, v: phi, pi, iterations: it, residual: res })
    }

    /// w(s, a) = π(s,a)·(1 + Q(s,a) − V(s)): the weights of the exact derivative.
    fn exact_weights(mdp: &Mdp, q: &[f64], pi: &[f64], v: &[f64]) -> Vec<f64> {
        (0..mdp.n_rows()).map(|r| pi[r] * (1.0 + q[r] - v[mdp.row_state(r)])).collect()
    }

    /// The per-row weights x of the derivative system in `mode`: π or w.
    pub fn weights(&self, sol: &QSolution, mode: GradientMode) -> Vec<f64> {
        match mode {
            GradientMode::Paper => sol.pi.clone(),
            GradientMode::Exact => Self::exact_weights(self.mdp, &sol.q, &sol.pi, &sol.v),
        }
    }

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
        let x = self.weights(sol, mode);
        self.q_sys.set_weights(mdp, &x)?;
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
        self.q_sys.solve(&mut z, k)?;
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

    fn y_part(&mut self) -> Result<&mut YPart, SolverError> {
        self.y.as_mut().ok_or_else(|| {
            SolverError::Dimension(
                "ȳ needs the accepting states: build the evaluator with them".into(),
            )
        })
    }

    fn factor_y(&mut self, pi: &[f64]) -> Result<(), SolverError> {
        let mdp = self.mdp;
        let y = self.y_part()?;
        if y.pi.as_slice() != pi {
            y.sys.set_weights(mdp, pi)?;
            y.pi = pi.to_vec();
        }
        Ok(())
    }

    /// ȳ of paper Eq. (5) under policy π: 1 on S̄_F, 0 off Reach(S̄_F), and on the
    /// transient states the solution of (I − P_π) ȳ = b, b(s) = Σ_a π Σ_{s'∈S̄_F} T(s,a,s'),
    /// solved block by block over the strongly connected components.
    pub fn y_bar(&mut self, pi: &[f64]) -> Result<YBar, SolverError> {
        let mdp = self.mdp;
        self.factor_y(pi)?;
        let y = self.y_part()?;
        let n = y.sys.n();
        let mut b = vec![0.0; n];
        for (p, bp) in b.iter_mut().enumerate() {
            for r in mdp.rows(y.sys.state(p)) {
                let (t, pr) = mdp.transitions(r);
                let hit: f64 = t
                    .iter()
                    .zip(pr)
                    .filter(|(s2, _)| y.accepting[**s2 as usize])
                    .map(|(_, p)| p)
                    .sum();
                *bp += pi[r] * hit;
            }
        }
        let mut z = b.clone();
        y.sys.solve(&mut z, 1)?;
        let residual = y.sys.residual(&z, &b);
        let mut out: Vec<f64> = y.accepting.iter().map(|&a| if a { 1.0 } else { 0.0 }).collect();
        for (p, zp) in z.iter().enumerate() {
            out[y.sys.state(p)] = *zp;
        }
        Ok(YBar { y: out, residual })
    }

    /// c(s,a) = Σ_{s'} T(s,a,s') ȳ(s') − ȳ(s): the factor that multiplies dQ in Eq. (9).
    fn y_contrast(&self, y: &YBar) -> Vec<f64> {
        let mdp = self.mdp;
        (0..mdp.n_rows())
            .map(|r| {
                let (t, pr) = mdp.transitions(r);
                let ty: f64 = t.iter().zip(pr).map(|(&s2, &p)| p * y.y[s2 as usize]).sum();
                ty - y.y[mdp.row_state(r)]
            })
            .collect()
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
        yp.sys.solve(&mut z, k)?;
        Ok(yp.sys.scatter(&z, k, mdp.n_states()))
    }

    /// dJ/dθ of a scalar objective J(Q, ȳ) by the adjoint method: given the explicit
    /// partial derivatives ∂J/∂Q (per row) and ∂J/∂ȳ (per state, or `None`), two
    /// transposed solves replace the k forward columns:
    ///
    /// ψ = (I − P_π)⁻ᵀ ∂J/∂ȳ on the transient states, α = ∂J/∂Q + ψ(s) π c,
    /// φ = (I − γP_x)⁻ᵀ γ Tᵀα, and dJ/dθ = Fᵀ(α + x φ(s)).
    pub fn adjoint_gradient(
        &mut self,
        sol: &QSolution,
        features: &Features,
        mode: GradientMode,
        dj_dq: &[f64],
        dj_dy: Option<(&YBar, &[f64])>,
    ) -> Result<Vec<f64>, SolverError> {
        let mdp = self.mdp;
        let nr = mdp.n_rows();
        let mut alpha = dj_dq.to_vec();
        if let Some((y, lambda)) = dj_dy {
            let c = self.y_contrast(y);
            self.factor_y(&sol.pi)?;
            let yp = self.y_part()?;
            let n = yp.sys.n();
            let mut psi: Vec<f64> = (0..n).map(|p| lambda[yp.sys.state(p)]).collect();
            yp.sys.solve_transpose(&mut psi, 1)?;
            for (p, &ps) in psi.iter().enumerate() {
                for r in mdp.rows(yp.sys.state(p)) {
                    alpha[r] += ps * sol.pi[r] * c[r];
                }
            }
        }
        let x = self.weights(sol, mode);
        self.q_sys.set_weights(mdp, &x)?;
        let n = self.q_sys.n();
        let mut beta = vec![0.0; mdp.n_states()];
        for (row, &a) in alpha.iter().enumerate() {
            let (t, pr) = mdp.transitions(row);
            for (&s2, &p) in t.iter().zip(pr) {
                beta[s2 as usize] += self.gamma * a * p;
            }
        }
        let mut phi: Vec<f64> = (0..n).map(|p| beta[self.q_sys.state(p)]).collect();
        self.q_sys.solve_transpose(&mut phi, 1)?;
        let phi_state = self.q_sys.scatter(&phi, 1, mdp.n_states());
        let total: Vec<f64> =
            (0..nr).map(|r| alpha[r] + x[r] * phi_state[mdp.row_state(r)]).collect();
        Ok(features.transpose_times(&total))
    }
}

#[cfg(test)]
mod tests {
    use super::Anderson;

    /// On a linear contraction x ↦ Mx + b with spectral radius 0.99, Anderson reaches
    /// 1e-12 in a small fraction of the plain iteration's ~2700 steps.
    #[test]
    fn anderson_accelerates_a_slow_linear_contraction() {
        let n = 50;
        let map = |x: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let left = if i > 0 { x[i - 1] } else { 0.0 };
                    let right = if i + 1 < n { x[i + 1] } else { 0.0 };
                    0.99 * (0.5 * x[i] + 0.25 * (left + right)) + (i as f64).sin()
                })
                .collect()
        };
        let mut aa = Anderson::new(6);
        let mut x = vec![0.0; n];
        let mut steps = 0;
        loop {
            let g = map(&x);
            let res = g.iter().zip(&x).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            if res < 1e-12 {
                break;
            }
            x = aa.step(&x, &g);
            steps += 1;
            assert!(steps < 300, "no convergence in 300 accelerated steps (residual {res})");
        }
    }
}

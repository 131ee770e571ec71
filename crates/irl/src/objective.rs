//! The objectives J_mle (paper Eq. 4) and J_side (Eq. 6) with their gradients.
//!
//! J_mle(θ) = −Σ_{(s̄,a) ∈ h(D)} log π_θ(s̄, a), every demonstrated pair counted (paper
//! notes, "Eq. (4) indexes t from 1"); J_side(θ) = J_mle(θ) − μ·g(ȳ) + λ‖θ‖², with g the
//! sum (the paper's experiment), the mean, or a smooth minimum of ȳ over the initial
//! states (paper notes, "g maps to \[0,1\] in the text, but the experiment uses a sum").
//!
//! Gradients: ∂J_mle/∂Q(s̄,a) = −n(s̄,a) + n(s̄)·π(s̄,a) with n the demonstration counts,
//! then either k forward columns of dQ/dθ and dȳ/dθ (Eqs. 7–9) or the adjoint method
//! (two transposed solves, cost independent of k), chosen by k.

use crate::IrlError;
use serde::{Deserialize, Serialize};
use solvers::{
    DjDy, EvalOptions, Evaluator, Features, GradientMode, GradientRequest, QSolution, Target, YBar,
    log_softmax_policy,
};
use std::time::Instant;

/// The aggregate g(ȳ) over the initial states S̄_I.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Aggregate {
    /// Σ_{s̄ ∈ S̄_I} ȳ(s̄) (the paper's experiment).
    Sum,
    /// The mean over S̄_I.
    Mean,
    /// −τ·log Σ exp(−ȳ/τ), a smooth minimum.
    SoftMin {
        /// Temperature τ > 0.
        tau: f64,
    },
    /// Σ_{s̄ ∈ S̄_I} log(ε + ȳ(s̄)), a worst-case side term (not in the paper): its
    /// gradient 1/(ε + ȳ) is largest where ȳ is smallest, where Σ ȳ's, ∂ȳ/∂θ, vanishes
    /// with ȳ (a cell at 10⁻²⁰ adds nothing to ∇Σ ȳ).
    LogSum {
        /// ε > 0: the floor that keeps log(ε + ȳ) finite at ȳ = 0.
        eps: f64,
    },
}

impl Aggregate {
    /// ∂g/∂ȳ over `n` initial states where it does not depend on ȳ (the sum and the
    /// mean), so that the adjoint of ȳ can be solved beside ȳ itself.
    pub fn constant_gradient(&self, n: usize) -> Option<Vec<f64>> {
        match *self {
            Aggregate::Sum => Some(vec![1.0; n]),
            Aggregate::Mean => Some(vec![1.0 / n.max(1) as f64; n]),
            Aggregate::SoftMin { .. } | Aggregate::LogSum { .. } => None,
        }
    }

    /// g(ȳ) and ∂g/∂ȳ(s̄) for the initial states' values.
    pub fn eval(&self, y_init: &[f64]) -> (f64, Vec<f64>) {
        let n = y_init.len().max(1) as f64;
        match *self {
            Aggregate::Sum => (y_init.iter().sum(), vec![1.0; y_init.len()]),
            Aggregate::Mean => (y_init.iter().sum::<f64>() / n, vec![1.0 / n; y_init.len()]),
            Aggregate::SoftMin { tau } => {
                let m = y_init.iter().fold(f64::INFINITY, |a, &b| a.min(b));
                let e: Vec<f64> = y_init.iter().map(|y| (-(y - m) / tau).exp()).collect();
                let z: f64 = e.iter().sum();
                (m - tau * z.ln(), e.iter().map(|x| x / z).collect())
            }
            Aggregate::LogSum { eps } => (
                y_init.iter().map(|y| (eps + y).ln()).sum(),
                y_init.iter().map(|y| 1.0 / (eps + y)).collect(),
            ),
        }
    }
}

/// How the gradient is assembled: forward or adjoint (the solvers' own setting).
pub use solvers::Assembly as GradientAssembly;

/// What an evaluation of the objective computes beyond J.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Wanted {
    /// ȳ even where J does not need it (μ = 0).
    pub y_bar: bool,
    /// dJ/dθ.
    pub gradient: bool,
}

impl Wanted {
    /// J alone.
    pub const J: Wanted = Wanted { y_bar: false, gradient: false };
    /// J and its gradient.
    pub const GRADIENT: Wanted = Wanted { y_bar: false, gradient: true };
    /// J, its gradient and ȳ.
    pub const ALL: Wanted = Wanted { y_bar: true, gradient: true };
}

/// One learning problem: an MDP (plain or product), features, demonstrated rows, and the
/// side objective's data.
pub struct Problem<'a> {
    /// Features F.
    pub features: Features,
    /// Demonstration count of each row.
    pub counts: Vec<f64>,
    /// γ.
    pub gamma: f64,
    /// μ ≥ 0 (0: J_mle alone).
    pub mu: f64,
    /// g.
    pub g: Aggregate,
    /// λ ≥ 0.
    pub lambda: f64,
    /// `paper` or `exact`.
    pub mode: GradientMode,
    /// Forward or adjoint.
    pub assembly: GradientAssembly,
    /// The initial states S̄_I of g.
    pub initial: Vec<usize>,
    evaluator: Evaluator<'a>,
}

/// Everything one evaluation of the objective produced.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Evaluation {
    /// θ.
    pub theta: Vec<f64>,
    /// J_mle (Eq. 4).
    pub j_mle: f64,
    /// g(ȳ) (NaN when ȳ was not computed).
    pub g: f64,
    /// J_side = J_mle − μ g + λ‖θ‖² (Eq. 6); equals J_mle + λ‖θ‖² when μ = 0.
    pub j: f64,
    /// dJ/dθ (paper-mode: the Eq. 7–9 approximation), when asked for.
    pub gradient: Option<Vec<f64>>,
    /// The Q fixed point.
    #[serde(skip)]
    pub q: Option<QSolution>,
    /// ȳ, when computed.
    #[serde(skip)]
    pub y: Option<YBar>,
    /// Newton iterations of the Q solve.
    pub q_iterations: usize,
    /// Seconds spent.
    pub seconds: f64,
}

impl<'a> Problem<'a> {
    /// A problem on `mdp` with the ȳ target `target` (S̄_F, Reach(S̄_F)) when the side
    /// objective or the satisfaction probability is wanted.
    pub fn new(
        mdp: &'a mdp::Mdp,
        target: Option<Target>,
        features: Features,
        counts: Vec<f64>,
        gamma: f64,
        opts: EvalOptions,
    ) -> Result<Self, IrlError> {
        if features.n_rows() != mdp.n_rows() || counts.len() != mdp.n_rows() {
            return Err(IrlError::Dimension(format!(
                "features have {} rows and counts {} for an MDP of {} rows",
                features.n_rows(),
                counts.len(),
                mdp.n_rows()
            )));
        }
        let evaluator = Evaluator::new(mdp, gamma, target, opts)?;
        Ok(Self {
            features,
            counts,
            gamma,
            mu: 0.0,
            g: Aggregate::Sum,
            lambda: 0.0,
            mode: GradientMode::Exact,
            assembly: GradientAssembly::Auto,
            initial: mdp.initial().collect(),
            evaluator,
        })
    }

    /// The evaluator (for statistics and ȳ of other policies).
    pub fn evaluator(&mut self) -> &mut Evaluator<'a> {
        &mut self.evaluator
    }

    /// Number of features k.
    pub fn k(&self) -> usize {
        self.features.n_features()
    }

    /// J_mle of a solved Q.
    fn j_mle(&self, q: &QSolution) -> f64 {
        let logpi = log_softmax_policy(self.evaluator.mdp(), &q.q);
        -self.counts.iter().zip(&logpi).filter(|(c, _)| **c != 0.0).map(|(c, l)| c * l).sum::<f64>()
    }

    /// ∂J_mle/∂Q(s̄, a) = −n(s̄,a) + n(s̄) π(s̄,a).
    fn dj_dq(&self, q: &QSolution) -> Vec<f64> {
        let mdp = self.evaluator.mdp();
        let mut out = vec![0.0; mdp.n_rows()];
        for s in 0..mdp.n_states() {
            let n_s: f64 = mdp.rows(s).map(|r| self.counts[r]).sum();
            if n_s == 0.0 {
                continue;
            }
            for r in mdp.rows(s) {
                out[r] = -self.counts[r] + n_s * q.pi[r];
            }
        }
        out
    }

    /// Evaluates J at θ, and what `wanted` asks for besides.
    pub fn evaluate(&mut self, theta: &[f64], wanted: Wanted) -> Result<Evaluation, IrlError> {
        let start = Instant::now();
        let k = self.k();
        if theta.len() != k {
            return Err(IrlError::Theta(format!("θ has {} entries for {k} features", theta.len())));
        }
        if theta.iter().any(|t| !t.is_finite()) {
            return Err(IrlError::Theta(format!("θ = {theta:?} is not finite")));
        }
        let r = self.features.reward(theta);
        let q = self.evaluator.solve_q(&r)?;
        let j_mle = self.j_mle(&q);
        let side = self.mu > 0.0;
        let n_states = self.evaluator.mdp().n_states();
        // ∂J/∂ȳ = −μ ∂g/∂ȳ on the initial states, per state.
        let spread = |dg: &[f64]| {
            let mut dj_dy = vec![0.0; n_states];
            for (&s, d) in self.initial.iter().zip(dg) {
                dj_dy[s] -= self.mu * d;
            }
            dj_dy
        };
        let (y, mut gradient) = if wanted.gradient {
            let dj_dq = self.dj_dq(&q);
            let constant = self.g.constant_gradient(self.initial.len()).map(|dg| spread(&dg));
            let of_y = |y: &YBar| {
                let yi: Vec<f64> = self.initial.iter().map(|&s| y.y[s]).collect();
                spread(&self.g.eval(&yi).1)
            };
            let dj_dy = match &constant {
                _ if !side => DjDy::None,
                Some(d) => DjDy::Constant(d),
                None => DjDy::OfY(&of_y),
            };
            let request = GradientRequest {
                features: &self.features,
                mode: self.mode,
                dj_dq: &dj_dq,
                dj_dy,
                assembly: self.assembly,
            };
            let (y, grad) = self.evaluator.gradient(&q, &request)?;
            let y = match y {
                None if wanted.y_bar => Some(self.evaluator.y_bar(&q.pi)?),
                y => y,
            };
            (y, Some(grad))
        } else if side || wanted.y_bar {
            (Some(self.evaluator.y_bar(&q.pi)?), None)
        } else {
            (None, None)
        };
        let g = match &y {
            Some(y) => {
                let yi: Vec<f64> = self.initial.iter().map(|&s| y.y[s]).collect();
                self.g.eval(&yi).0
            }
            None => f64::NAN,
        };
        // No regulariser when λ = 0, so that ‖θ‖² overflowing to ∞ is not 0·∞ = NaN.
        let reg = if self.lambda == 0.0 {
            0.0
        } else {
            self.lambda * theta.iter().map(|t| t * t).sum::<f64>()
        };
        let side_term = if side { self.mu * g } else { 0.0 };
        let j = j_mle + reg - side_term;
        if self.lambda != 0.0 {
            for (gj, t) in gradient.iter_mut().flatten().zip(theta) {
                *gj += 2.0 * self.lambda * t;
            }
        }
        let gradient_finite = gradient.iter().flatten().all(|x| x.is_finite());
        if !j.is_finite() || !gradient_finite {
            // A failed evaluation (exit 1), which the line search takes as a point
            // infinitely bad, never a number printed as `null`.
            let what = if j.is_finite() { "dJ/dθ" } else { "J" };
            return Err(IrlError::Solver(solvers::SolverError::NonFinite(format!(
                "{what} at θ = [{}] (J_mle = {}, μ·g = {}, λ‖θ‖² = {}): θ is too large for \
                 double precision; lower |θ| or rescale the features",
                theta.iter().map(|t| mdp::Short(*t).to_string()).collect::<Vec<_>>().join(", "),
                mdp::Short(j_mle),
                mdp::Short(side_term),
                mdp::Short(reg)
            ))));
        }
        Ok(Evaluation {
            theta: theta.to_vec(),
            j_mle,
            g,
            j,
            gradient,
            q_iterations: q.iterations,
            q: Some(q),
            y,
            seconds: start.elapsed().as_secs_f64(),
        })
    }
}

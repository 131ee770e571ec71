//! The paper's three cases (Sec. 5) and the evaluation of learned policies against a
//! specification.
//!
//! * Case 1: MLIRL in M with Case 1's features; the learned policy ignores the DFA state
//!   and is lifted to the product to be judged (π̄(s̄, a) = π(s, a)).
//! * Case 2: MLIRL (J_mle) in the product M × A_φ with Table 1's features.
//! * Case 3: J_side in the product, μ = 0.01 and g = sum by default.
//!
//! A policy learned on one product can be judged by another specification (Figure 4
//! learns without φ_safe and is judged by the full φ_cs): the product is itself a labelled
//! MDP, so it is multiplied with the second DFA and the policy lifted through the rows.

use crate::IrlError;
use crate::evaluate::{AgainstBest, OverInitial, against_best, evaluate_policy, reachability};
use crate::features::{self, CASE1, FeatureContext, TABLE1};
use crate::objective::{Evaluation, GradientAssembly, Problem, Wanted};
use crate::optim::{self, Optimizer, StopReason, TraceEntry};
use crate::settings::{InitTheta, LearningSettings, LoadedTask};
use ltl::Semantics;
use mdp::{FieldError, LearningSection, Mdp, Product, Terminal};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use solvers::reach::{Extremum, ReachOptions};
use solvers::{
    EvalOptions, Evaluator, Features, GradientMode, PolicyModel, SystemStats, softmax_policy,
};
use std::collections::BTreeSet;
use std::ops::ControlFlow;
use std::time::Instant;

/// One of the paper's cases.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Case {
    /// MLIRL in M.
    One,
    /// MLIRL in the product.
    Two,
    /// J_side in the product.
    Three,
}

impl Case {
    /// From 1, 2 or 3.
    pub fn from_number(n: u8) -> Result<Self, IrlError> {
        match n {
            1 => Ok(Case::One),
            2 => Ok(Case::Two),
            3 => Ok(Case::Three),
            _ => Err(IrlError::Setting(FieldError {
                field: "case".into(),
                message: format!(
                    "{n} is not a case: use 1 (MLIRL in M), 2 (MLIRL in the product) or 3 (J_side)"
                ),
            })),
        }
    }

    /// 1, 2 or 3.
    pub fn number(self) -> u8 {
        match self {
            Case::One => 1,
            Case::Two => 2,
            Case::Three => 3,
        }
    }
}

/// The satisfaction probability of φ from every initial state (paper Fig. 3).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Satisfaction {
    /// (base state name, ȳ) for every initial state, in the task's order.
    pub per_initial: Vec<(String, f64)>,
    /// Minimum over S_I.
    pub min: f64,
    /// Mean over S_I.
    pub mean: f64,
    /// The initial state of the minimum.
    pub argmin: String,
}

/// Everything a fit produced.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FitResult {
    /// 1, 2 or 3.
    pub case: u8,
    /// `paper` or `exact`.
    pub gradient: GradientMode,
    /// `boltzmann` (paper Eq. 3) or `maxent`.
    #[serde(default)]
    pub policy_model: PolicyModel,
    /// What the failed ends of the learning product were: `stop` (value 0) or `absorb`
    /// ([`Terminal`]); always `stop` for Case 1. Left out of the JSON when `stop`.
    #[serde(default, skip_serializing_if = "is_stop")]
    pub terminal: Terminal,
    /// The optimiser.
    pub optimizer: Optimizer,
    /// Feature names, in the order of θ.
    pub features: Vec<String>,
    /// The learned θ.
    pub theta: Vec<f64>,
    /// J_mle at θ (Eq. 4).
    pub j_mle: f64,
    /// The objective minimised at θ (J_side for Case 3).
    pub j: f64,
    /// μ.
    pub mu: f64,
    /// ‖∇J‖₂ at θ (of the gradient the optimiser used).
    pub grad_norm: f64,
    /// Iterations.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
    /// Why the optimiser stopped.
    pub reason: StopReason,
    /// Whether θ is a stationary point, ‖∇J‖₂ ≤ grad_tol (see [`optim::OptimResult`]).
    #[serde(default)]
    pub stationary: bool,
    /// When it is not, whatever the stop reason: the warning to show.
    #[serde(default)]
    pub warning: Option<String>,
    /// The formula learned with (the product's), if any.
    pub learn_formula: Option<String>,
    /// The formula judged by.
    pub eval_formula: String,
    /// ȳ from every initial state under the learned policy.
    pub satisfaction: Satisfaction,
    /// Seconds for the learning.
    pub seconds: f64,
    /// What the linear solves of the learning did (the Q system, and the ȳ system when the
    /// objective used ȳ), accumulated over every evaluation.
    pub solver_stats: SolverStats,
    /// Every iteration.
    pub trace: Vec<TraceEntry>,
    /// The learned policy π_θ on the rows of the judging product
    /// ([`Learner::eval_product`]; Case 1's lifted), from the last evaluation's Q. Not
    /// written with the result: a front end shapes it for its users.
    #[serde(skip)]
    pub policy: Vec<f64>,
    /// The satisfaction against P_max, the best achievable (computed with
    /// [`FitOptions::reach`]).
    #[serde(default)]
    pub p_max: AgainstBest,
}

/// Whether `t` is the default [`Terminal::Stop`] (left out of the JSON, so that results
/// of the default read as before).
fn is_stop(t: &Terminal) -> bool {
    *t == Terminal::Stop
}

/// Statistics of the two systems of an evaluator.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SolverStats {
    /// The Q system (I − γP_x).
    pub q: SystemStats,
    /// The ȳ system (I − P_π) on the transient states, when built.
    pub y: Option<SystemStats>,
}

/// Settings of a fit: the learning settings (the task's, as the command line may have
/// changed them) and the run-time choices a task file does not name.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// γ, μ (used by Case 3 only), g, the gradient, the optimiser, θ₀, the stopping rules
    /// and λ. The features are chosen when the learner is made ([`Learner::new`]).
    pub settings: LearningSettings,
    /// A given θ₀, in place of `settings.init`.
    pub theta0: Option<Vec<f64>>,
    /// Solver settings.
    pub eval: EvalOptions,
    /// Forward or adjoint gradients.
    pub assembly: GradientAssembly,
    /// The stopping rule and budget of P_max, which the learned policy is judged against.
    pub reach: ReachOptions,
}

impl FitOptions {
    /// A fit with `settings`, θ₀ from `settings.init`, the default solver and P_max
    /// settings and the automatic choice of gradient assembly.
    pub fn new(settings: LearningSettings) -> Self {
        Self {
            settings,
            theta0: None,
            eval: EvalOptions::default(),
            assembly: GradientAssembly::Auto,
            reach: ReachOptions::default(),
        }
    }

    /// μ of `case`: the settings' for Case 3, 0 for Cases 1 and 2 (J_mle alone).
    pub fn mu(&self, case: Case) -> f64 {
        if case == Case::Three { self.settings.mu } else { 0.0 }
    }
}

/// How the judging product relates to the learning MDP.
enum EvalKind {
    /// Judged on the learning product itself.
    Same,
    /// The judging product was built on the learning MDP (Case 1: on M; Figure 4: on the
    /// learning product).
    Lifted(Box<Product>),
}

/// A task prepared for one case: the learning MDP, its features and demonstration
/// counts, and the product that judges the learned policy.
pub struct Learner<'t> {
    task: &'t LoadedTask,
    case: Case,
    /// The failed ends of the learning product (always `Stop` for Case 1).
    terminal: Terminal,
    learn_product: Option<Product>,
    learn_formula: Option<String>,
    eval: EvalKind,
    eval_formula: String,
    features: Features,
    counts: Vec<f64>,
}

impl<'t> Learner<'t> {
    /// Prepares `task` for `case`. `features`: names (None: the task's list, or the case's
    /// default); `learn_formula` overrides the task's formula for learning (Cases 2/3) and
    /// `eval_formula` the one that judges (default: the task's). The products are built
    /// within the task's DFA budget (`task.dfa_budget`). Demonstrations are needed by the
    /// objective ([`Learner::problem`]) and by `f1_demo`, not by a policy of a given θ.
    pub fn new(
        task: &'t LoadedTask,
        case: Case,
        features: Option<&[String]>,
        learn_formula: Option<&str>,
        eval_formula: Option<&str>,
    ) -> Result<Self, IrlError> {
        let terminal = task.settings.terminal;
        Self::new_as(task, case, features, learn_formula, eval_formula, terminal)
    }

    /// [`Learner::new`] with the failed ends of the learning product `terminal` instead of
    /// the task's `learning.terminal` ([`Terminal`]; Case 1 learns in M, where it changes
    /// nothing). A fit's settings must then say the same `terminal`
    /// ([`Learner::problem`]).
    pub fn new_as(
        task: &'t LoadedTask,
        case: Case,
        features: Option<&[String]>,
        learn_formula: Option<&str>,
        eval_formula: Option<&str>,
        terminal: Terminal,
    ) -> Result<Self, IrlError> {
        let opts = task.dfa_budget.clone();
        // A formula given over the task's is checked as the task file's is (it parses, is
        // co-safe, names only labels the model carries, has a DFA within the budget), for
        // every front end: a formula no state can satisfy is bad input, not ȳ = 0.
        let given =
            [(learn_formula, "the formula to learn with"), (eval_formula, "the judging formula")];
        for (formula, what) in given {
            if let Some(f) = formula {
                mdp::task::check_formula_within(&task.mdp, f, what, &opts)?;
            }
        }
        let eval_formula = eval_formula.unwrap_or(&task.formula).to_string();
        let names: Vec<String> = match features {
            Some(f) if !f.is_empty() => f.to_vec(),
            _ if !task.settings.features.is_empty() => task.settings.features.clone(),
            _ => match case {
                Case::One => CASE1.iter().map(|s| s.to_string()).collect(),
                _ => TABLE1.iter().map(|s| s.to_string()).collect(),
            },
        };
        // The loaded task checked its demonstrations; a task assembled in code may not have.
        for tau in &task.demonstrations {
            tau.validate(&task.mdp)?;
        }
        match case {
            Case::One => {
                let mdp = &task.mdp;
                let mut counts = vec![0.0; mdp.n_rows()];
                for (l, tau) in task.demonstrations.iter().enumerate() {
                    for (t, (&s, &a)) in tau.states.iter().zip(&tau.actions).enumerate() {
                        let r = mdp.row_of(s.idx(), a).ok_or_else(|| {
                            IrlError::Demonstrations(format!(
                                "trajectory {} ('{}') step {t}: action {} is not enabled at {}",
                                l + 1,
                                tau.name,
                                mdp.action_names().get(a.idx()).map_or("?", |s| s.as_str()),
                                mdp.state_name(s.idx())
                            ))
                        })?;
                        counts[r] += 1.0;
                    }
                }
                let features = features_of(task, &names, mdp, None, &counts)?;
                let eval = Product::build(mdp, &eval_formula, &opts)?;
                Ok(Self {
                    task,
                    case,
                    terminal: Terminal::Stop,
                    learn_product: None,
                    learn_formula: None,
                    eval: EvalKind::Lifted(Box::new(eval)),
                    eval_formula,
                    features,
                    counts,
                })
            }
            Case::Two | Case::Three => {
                let lf = learn_formula.unwrap_or(&task.formula);
                let product = Product::build(&task.mdp, lf, &opts)?.with_terminal(terminal);
                let lifted = product.lift(&task.demonstrations)?;
                let mut counts = vec![0.0; product.mdp().n_rows()];
                for tau in &lifted {
                    for (_, r) in tau.pairs() {
                        counts[r] += 1.0;
                    }
                }
                let features =
                    features_of(task, &names, product.mdp(), Some((&product, lf)), &counts)?;
                let eval = if lf == eval_formula {
                    EvalKind::Same
                } else if terminal == Terminal::Absorb
                    && product.dfa().semantics() == Semantics::Finite
                {
                    // The judging product would read the self-loops as a trace that goes
                    // on (under co-safe semantics they are the label repeating forever,
                    // which is what an absorbing end means).
                    return Err(IrlError::Setting(FieldError {
                        field: "terminal".into(),
                        message: "`Absorb` with a judging formula other than the learning \
                                  formula is not supported under LTLf semantics, where the \
                                  self-loop would extend the trace; use `Stop`, or judge by the \
                                  learning formula"
                            .into(),
                    }));
                } else {
                    EvalKind::Lifted(Box::new(Product::build(product.mdp(), &eval_formula, &opts)?))
                };
                Ok(Self {
                    task,
                    case,
                    terminal,
                    learn_product: Some(product),
                    learn_formula: Some(lf.to_string()),
                    eval,
                    eval_formula,
                    features,
                    counts,
                })
            }
        }
    }

    /// Checks that the task has demonstrations with at least one step in the MDP learned
    /// in, which the objective (J_mle, paper Eq. 4) and the exported problem need; a
    /// policy of a given θ does not. Demonstrations of one state each, or that all end at
    /// their first product state (where φ is decided at once), would make J_mle = 0 at
    /// every θ, and a "learned" θ of zero.
    pub fn check_demonstrations(&self) -> Result<(), IrlError> {
        if self.task.demonstrations.is_empty() {
            return Err(IrlError::Demonstrations(format!(
                "the task {} has no demonstrations: learning needs at least one",
                self.task.path.display()
            )));
        }
        if self.counts.iter().all(|&c| c == 0.0) {
            return Err(no_demonstrated_step(self.task, self.learn_formula.as_deref()));
        }
        Ok(())
    }

    /// The MDP learning happens in (M for Case 1, the product otherwise).
    pub fn learning_mdp(&self) -> &Mdp {
        match &self.learn_product {
            Some(p) => p.mdp(),
            None => &self.task.mdp,
        }
    }

    /// The learning product (Cases 2 and 3).
    pub fn learning_product(&self) -> Option<&Product> {
        self.learn_product.as_ref()
    }

    /// The product that judges the learned policy.
    pub fn eval_product(&self) -> &Product {
        match (&self.eval, &self.learn_product) {
            (EvalKind::Lifted(p), _) => p,
            (EvalKind::Same, Some(p)) => p,
            (EvalKind::Same, None) => unreachable!("Case 1 always judges on a lifted product"),
        }
    }

    /// The features F of the learning MDP.
    pub fn features(&self) -> &Features {
        &self.features
    }

    /// Demonstration count of each row of the learning MDP.
    pub fn counts(&self) -> &[f64] {
        &self.counts
    }

    /// The case.
    pub fn case(&self) -> Case {
        self.case
    }

    /// What the failed ends of the learning product are (`Stop` for Case 1, which learns
    /// in M).
    pub fn terminal(&self) -> Terminal {
        self.terminal
    }

    /// The objective of this case at the given options (checked first: the command line
    /// may have changed the task's settings).
    pub fn problem(&self, opts: &FitOptions) -> Result<Problem<'_>, IrlError> {
        let s = &opts.settings;
        s.check()?;
        self.check_demonstrations()?;
        if self.case != Case::One && s.terminal != self.terminal {
            return Err(IrlError::Setting(FieldError {
                field: "terminal".into(),
                message: format!(
                    "the learner was prepared with terminal `{}` and the fit asks for `{}`; \
                     prepare it with `Learner::new_as(…, terminal)`",
                    self.terminal.name(),
                    s.terminal.name()
                ),
            }));
        }
        let mdp = self.learning_mdp();
        let target =
            self.learn_product.as_ref().map(|p| solvers::Target::new(p.accepting(), p.reach()));
        let mut problem = Problem::new(
            mdp,
            target,
            self.features.clone(),
            self.counts.clone(),
            s.gamma,
            opts.eval.clone(),
        )?;
        problem.mu = opts.mu(self.case);
        problem.g = s.g;
        problem.lambda = s.lambda;
        problem.mode = s.gradient;
        problem.assembly = opts.assembly;
        problem.evaluator().set_policy_model(s.policy_model);
        Ok(problem)
    }

    /// The softmax policy π_θ on the learning MDP's rows, with the options' γ and solver.
    pub fn policy(&self, theta: &[f64], opts: &FitOptions) -> Result<Vec<f64>, IrlError> {
        if theta.len() != self.features.n_features() {
            return Err(IrlError::Theta(format!(
                "{} values for the {} features {}",
                theta.len(),
                self.features.n_features(),
                self.features.names().join(", ")
            )));
        }
        let mdp = self.learning_mdp();
        let mut ev = Evaluator::new(mdp, opts.settings.gamma, None, opts.eval.clone())?
            .with_policy_model(opts.settings.policy_model);
        let q = ev.solve_q(&self.features.reward(theta))?;
        Ok(softmax_policy(mdp, &q.q))
    }

    /// The learned policy π_θ lifted to the rows of the judging product
    /// ([`Learner::eval_product`]; Case 1's policy ignores the DFA state: π̄(s̄, a) =
    /// π(s, a)): what `ltl-irl evaluate --case N --theta …` and `ltl_irl.Task.evaluate`
    /// judge.
    pub fn judged_policy(&self, theta: &[f64], opts: &FitOptions) -> Result<Vec<f64>, IrlError> {
        Ok(self.lift_policy(&self.policy(theta, opts)?))
    }

    /// A policy on the learning MDP's rows, lifted to the judging product's rows.
    pub fn lift_policy(&self, pi: &[f64]) -> Vec<f64> {
        match &self.eval {
            EvalKind::Same => pi.to_vec(),
            // A self-loop of an absorbing state is its state's only row: π = 1.
            EvalKind::Lifted(p) => {
                (0..p.mdp().n_rows()).map(|r| p.row_base(r).map_or(1.0, |b| pi[b])).collect()
            }
        }
    }

    /// The base MDP state of a state of the judging product.
    pub fn base_state(&self, i: usize) -> usize {
        let s = self.eval_product().origin(i).0.idx();
        match (&self.eval, &self.learn_product) {
            (EvalKind::Lifted(_), Some(lp)) => lp.origin(s).0.idx(),
            _ => s,
        }
    }

    /// ȳ over the judging product's states under a policy on the learning MDP's rows
    /// (with the options' γ and solver), and the satisfaction summary over the initial
    /// states.
    pub fn satisfaction(
        &self,
        pi: &[f64],
        opts: &FitOptions,
    ) -> Result<(Vec<f64>, Satisfaction), IrlError> {
        let ep = self.eval_product();
        let e = evaluate_policy(ep, &self.lift_policy(pi), &opts.eval)?;
        let name = |i: usize| self.task.mdp.state_name(self.base_state(i)).to_string();
        let per_initial = e.initial.iter().map(|&i| (name(i), e.y_bar[i])).collect();
        let OverInitial { min, argmin, mean } = e.over_initial;
        let argmin = argmin.map(name).unwrap_or_default();
        Ok((e.y_bar, Satisfaction { per_initial, min, mean, argmin }))
    }

    /// θ₀ from the options: given, seeded random in [−1, 1]^k, or zeros.
    pub fn theta0(&self, opts: &FitOptions) -> Result<Vec<f64>, IrlError> {
        let k = self.features.n_features();
        if let Some(t) = &opts.theta0 {
            if t.len() != k {
                return Err(IrlError::Theta(format!(
                    "θ₀ has {} entries for {k} features",
                    t.len()
                )));
            }
            return Ok(t.clone());
        }
        Ok(match opts.settings.init {
            InitTheta::Random { seed } => {
                let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
                (0..k).map(|_| rng.random_range(-1.0..1.0)).collect()
            }
            InitTheta::Zeros => vec![0.0; k],
        })
    }

    /// Learns θ and judges the learned policy. `on_iter` sees every trace entry.
    pub fn fit(
        &self,
        opts: &FitOptions,
        on_iter: &mut dyn FnMut(&TraceEntry),
    ) -> Result<FitResult, IrlError> {
        self.fit_until(opts, &mut |e| {
            on_iter(e);
            ControlFlow::Continue(())
        })
    }

    /// [`Learner::fit`], where `on_iter` may stop the run by returning
    /// `ControlFlow::Break(())` (see [`optim::minimize_until`]): the result is then that
    /// of the last entry, with [`StopReason::Stopped`].
    pub fn fit_until(
        &self,
        opts: &FitOptions,
        on_iter: &mut dyn FnMut(&TraceEntry) -> ControlFlow<()>,
    ) -> Result<FitResult, IrlError> {
        let start = Instant::now();
        let mut problem = self.problem(opts)?;
        let theta0 = self.theta0(opts)?;
        let mut objective = |theta: &[f64]| -> Result<Evaluation, IrlError> {
            problem.evaluate(theta, Wanted::GRADIENT)
        };
        let s = &opts.settings;
        let result =
            optim::minimize_until(&mut objective, &theta0, s.optimizer, &s.stop_rule(), on_iter)?;
        let seconds = start.elapsed().as_secs_f64();
        let (q_stats, y_stats) = problem.evaluator().stats();
        let last = &result.last;
        // The last evaluation kept its Q; solving it again (the same θ, the same solve)
        // would only be needed if it had not.
        let pi = match &last.q {
            Some(q) => softmax_policy(self.learning_mdp(), &q.q),
            None => self.policy(&last.theta, opts)?,
        };
        let (_, satisfaction) = self.satisfaction(&pi, opts)?;
        let ep = self.eval_product();
        let best = reachability(ep, Extremum::Max, &opts.reach)?;
        let p_max = against_best(ep, &satisfaction.per_initial, &best)?;
        let grad_norm = last
            .gradient
            .as_ref()
            .map_or(f64::NAN, |g| g.iter().map(|x| x * x).sum::<f64>().sqrt());
        Ok(FitResult {
            case: self.case.number(),
            gradient: s.gradient,
            policy_model: s.policy_model,
            terminal: self.terminal,
            optimizer: s.optimizer,
            features: self.features.names().to_vec(),
            theta: last.theta.clone(),
            j_mle: last.j_mle,
            j: last.j,
            mu: opts.mu(self.case),
            grad_norm,
            iterations: result.trace.len().saturating_sub(1),
            evaluations: result.trace.last().map_or(0, |t| t.evaluations),
            reason: result.reason,
            stationary: result.stationary,
            warning: result.warning,
            learn_formula: self.learn_formula.clone(),
            eval_formula: self.eval_formula.clone(),
            satisfaction,
            seconds,
            solver_stats: SolverStats { q: q_stats, y: y_stats },
            trace: result.trace,
            policy: self.lift_policy(&pi),
            p_max,
        })
    }
}

/// The features `names` of the MDP learned in, `mdp` (M, or the product with the
/// formula learned with), whose rows the demonstrations visit `counts` times. Where the
/// task has demonstrations but none gives a pair, the indicator of demonstrated pairs
/// (`f1_demo` or `demo`) is refused with the reason (a task without any is
/// [`features::build`]'s to refuse).
fn features_of(
    task: &LoadedTask,
    names: &[String],
    mdp: &Mdp,
    product: Option<(&Product, &str)>,
    counts: &[f64],
) -> Result<Features, IrlError> {
    let demonstrated: BTreeSet<usize> = (0..counts.len()).filter(|&r| counts[r] > 0.0).collect();
    let learn_formula = product.map(|(_, f)| f);
    if demonstrated.is_empty() && !task.demonstrations.is_empty() {
        if let Some(name) = names.iter().find(|n| *n == "f1_demo" || *n == "demo") {
            return Err(no_demonstrated_pair(name, task, learn_formula));
        }
    }
    let ctx = FeatureContext { mdp, product: product.map(|(p, _)| p), demonstrated: &demonstrated };
    features::build(names, &ctx)
}

/// Why a task's demonstrations give no (state, action) pair in the MDP learned in: M
/// (`learn_formula` `None`, Case 1) or the product with that formula; and the fix.
fn no_step_reason(task: &LoadedTask, learn_formula: Option<&str>) -> (String, &'static str) {
    let n = task.demonstrations.len();
    let (which, has, each) = match n {
        1 => ("the only demonstration".to_string(), "has no step", "it is"),
        n => (format!("none of the {n} demonstrations"), "has a step", "each is"),
    };
    let (where_, fix) = match learn_formula {
        None => (
            format!("({each} a single state, with no action)"),
            "give demonstrations with at least one action",
        ),
        Some(f) => (
            format!(
                "in the product with φ = '{f}' (a demonstration of one state has none, and in \
                 the product a demonstration ends at its first state where φ is satisfied or \
                 can no longer be)"
            ),
            "give demonstrations that act before φ is decided",
        ),
    };
    (format!("{which} of the task {} {has} {where_}", task.path.display()), fix)
}

/// The error of learning where no demonstration has a step ([`no_step_reason`]).
fn no_demonstrated_step(task: &LoadedTask, learn_formula: Option<&str>) -> IrlError {
    let (why, fix) = no_step_reason(task, learn_formula);
    IrlError::Demonstrations(format!(
        "{why}: learning needs at least one demonstrated action; {fix}"
    ))
}

/// The error of the feature `name` (f1_demo) where no demonstration has a step: any use of
/// the learner, learning or a policy of a given θ, needs its column.
fn no_demonstrated_pair(name: &str, task: &LoadedTask, learn_formula: Option<&str>) -> IrlError {
    let (why, fix) = no_step_reason(task, learn_formula);
    IrlError::Feature {
        name: name.to_string(),
        message: format!("is 1 on the demonstrated pairs, and {why}: drop it, or {fix}"),
    }
}

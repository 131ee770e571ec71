//! `ltl_irl.Task`: a model, a co-safe formula, demonstrations and learning settings
//! (`irl::LoadedTask`), read from a task file or assembled in memory
//! (`mdp::LoadedTask::from_parts`), and the calls of `ltl-irl learn`, `objective`,
//! `evaluate` and `product` on it. Each method mirrors its subcommand's module in
//! `crates/app/src/cmd/` and runs with the GIL released.

use crate::dfa::PyDfa;
use crate::errors::{TaskError, bad_input, irl_error, mdp_error};
use crate::model::PyMdp;
use crate::results::{Evaluation, LearnResult, ProductInfo, json_to_py, policy_matrix};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyBool;
use solvers::reach::ReachOptions;
use std::ops::ControlFlow;
use std::path::PathBuf;

/// A task: the labelled MDP M, the co-safe formula φ, the initial states S_I, the
/// demonstrations D and the learning settings.
///
/// Parameters
/// ----------
/// mdp : Mdp
/// formula : str
///     The co-safe specification φ, over the MDP's labels.
/// demonstrations : list
///     Each demonstration is a list of ``(state, action)`` pairs, a pair
///     ``(states, actions)`` of sequences (``len(states)`` = ``len(actions)`` or one
///     more) or a triple ``(name, states, actions)`` (as :attr:`Task.demonstrations` and
///     :mod:`ltl_irl.experts` give them); states and actions by index or by name.
/// initial : sequence of int or str, optional
///     S_I (default: the MDP's initial states).
/// name : str
///     The task's name, used in messages.
/// semantics : str
///     How ``formula`` is read: ``"co-safe"`` (default) or ``"ltlf"`` (finite traces: an
///     episode ends at a terminal state and satisfies φ when the DFA accepts there; the
///     MDP needs a terminal state).
/// gamma, mu, g, tau, eps, gradient, policy_model, terminal, optimizer, step, seed,
/// max_iters, grad_tol, rel_tol, lam, features
///     The learning settings of a task file's ``learning`` section (defaults: γ 0.9,
///     μ 0.01, g ``"sum"`` (or ``"mean"``, ``"soft-min"`` with ``tau``, ``"log-sum"``
///     Σ log(ε + ȳ) with ``eps``, default 1e-3), gradient
///     ``"exact"`` (or ``"paper"``), policy model ``"boltzmann"`` (paper Eq. 3; or
///     ``"maxent"``, maximum causal entropy), terminal ``"stop"`` (a failed terminal
///     state ends the episode with value 0; or ``"absorb"``, it keeps a self-loop whose
///     features, such as the step cost, keep counting), optimizer ``"lbfgs"`` (or ``"gd"`` with ``step``,
///     ``"gd-backtracking"``), θ₀ = 0 (or random with ``seed``), 500 iterations,
///     grad_tol 1e-6, rel_tol 1e-12, λ (``lam``) 0, the case's features).
///
/// Raises
/// ------
/// FormulaError
///     φ does not parse, is not co-safe, or names propositions no state carries.
/// TaskError
///     A demonstration that is not a run of the MDP, an empty S_I, a setting out of range.
#[pyclass(frozen, name = "Task", module = "ltl_irl")]
pub struct PyTask {
    pub(crate) task: irl::LoadedTask,
}

/// The learning settings a call may change.
#[derive(Default)]
struct SettingsKw {
    gamma: Option<f64>,
    mu: Option<f64>,
    g: Option<String>,
    tau: Option<f64>,
    eps: Option<f64>,
    gradient: Option<String>,
    policy_model: Option<String>,
    terminal: Option<String>,
    optimizer: Option<String>,
    step: Option<f64>,
    seed: Option<u64>,
    max_iters: Option<usize>,
    grad_tol: Option<f64>,
    rel_tol: Option<f64>,
    lambda: Option<f64>,
    features: Option<Vec<String>>,
}

impl SettingsKw {
    /// `base` with the given settings over it, checked (`irl::SettingsOverrides::apply`,
    /// the rules of `ltl-irl learn`'s flags, spelt as keywords).
    fn apply(&self, base: &irl::LearningSettings) -> PyResult<irl::LearningSettings> {
        let sp = irl::Spelling::Keywords;
        let named = |e: irl::OverrideError| TaskError::new_err(e.to_string());
        let overrides = irl::SettingsOverrides {
            gamma: self.gamma,
            mu: self.mu,
            g: self
                .g
                .as_deref()
                .map(|g| irl::AggregateName::from_name(g, sp))
                .transpose()
                .map_err(named)?,
            tau: self.tau,
            eps: self.eps,
            gradient: self
                .gradient
                .as_deref()
                .map(|g| irl::gradient_from_name(g, sp))
                .transpose()
                .map_err(named)?,
            policy_model: self
                .policy_model
                .as_deref()
                .map(|m| irl::policy_model_from_name(m, sp))
                .transpose()
                .map_err(named)?,
            terminal: self
                .terminal
                .as_deref()
                .map(|t| irl::terminal_from_name(t, sp))
                .transpose()
                .map_err(named)?,
            optimizer: self
                .optimizer
                .as_deref()
                .map(|o| irl::OptimizerName::from_name(o, sp))
                .transpose()
                .map_err(named)?,
            step: self.step,
            seed: self.seed,
            max_iters: self.max_iters,
            grad_tol: self.grad_tol,
            rel_tol: self.rel_tol,
            lambda: self.lambda,
            features: self.features.clone(),
        };
        overrides.apply(base, sp).map_err(named)
    }
}

/// A trajectory from the normalised `(name, states, actions)` of `ltl_irl._convert`.
fn trajectory(name: String, states: Vec<i64>, actions: Vec<i64>) -> PyResult<mdp::Trajectory> {
    let idx = |v: i64, what: &str| {
        u32::try_from(v).map_err(|_| {
            bad_input(&format!("demonstration {name}"), format!("{what} index {v} is negative"))
        })
    };
    Ok(mdp::Trajectory {
        states: states
            .iter()
            .map(|&s| idx(s, "state").map(mdp::StateId))
            .collect::<PyResult<_>>()?,
        actions: actions
            .iter()
            .map(|&a| idx(a, "action").map(mdp::ActionId))
            .collect::<PyResult<_>>()?,
        name,
    })
}

impl PyTask {
    /// The learner of `case` (with `features` and `formula` over the task's, the failed
    /// ends `terminal`), as `app::cmd::LearnerArgs::learner` prepares it.
    fn learner(
        &self,
        case: u8,
        features: Option<&[String]>,
        formula: Option<&str>,
        terminal: irl::Terminal,
    ) -> PyResult<irl::Learner<'_>> {
        let c = irl::Case::from_number(case).map_err(|e| irl_error(&format!("case {case}"), e))?;
        irl::check_case_formula(c, formula, irl::Spelling::Keywords)
            .map_err(|e| TaskError::new_err(e.to_string()))?;
        irl::Learner::new_as(&self.task, c, features, formula, None, terminal).map_err(|e| {
            irl_error(&format!("preparing Case {case} of {}", self.task.path.display()), e)
        })
    }
}

#[pymethods]
impl PyTask {
    #[new]
    #[pyo3(signature = (mdp, formula, demonstrations, initial = None, *, name = "ltl_irl.Task".to_string(),
        semantics = "co-safe".to_string(),
        gamma = None, mu = None, g = None, tau = None, eps = None, gradient = None, policy_model = None,
        terminal = None, optimizer = None, step = None, seed = None, max_iters = None,
        grad_tol = None, rel_tol = None, lam = None, features = None))]
    fn new(
        py: Python<'_>,
        mdp: &PyMdp,
        formula: String,
        demonstrations: &Bound<'_, PyAny>,
        initial: Option<&Bound<'_, PyAny>>,
        name: String,
        semantics: String,
        gamma: Option<f64>,
        mu: Option<f64>,
        g: Option<String>,
        tau: Option<f64>,
        eps: Option<f64>,
        gradient: Option<String>,
        policy_model: Option<String>,
        terminal: Option<String>,
        optimizer: Option<String>,
        step: Option<f64>,
        seed: Option<u64>,
        max_iters: Option<usize>,
        grad_tol: Option<f64>,
        rel_tol: Option<f64>,
        lam: Option<f64>,
        features: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let kw = SettingsKw {
            gamma,
            mu,
            g,
            tau,
            eps,
            gradient,
            policy_model,
            terminal,
            optimizer,
            step,
            seed,
            max_iters,
            grad_tol,
            rel_tol,
            lambda: lam,
            features,
        };
        let settings = kw.apply(&irl::LearningSettings::default())?;
        let semantics = crate::dfa::semantics_named(&semantics)?;
        let conv = py.import("ltl_irl._convert")?;
        let m = &mdp.mdp;
        let (state_names, action_names) = (m.state_names().to_vec(), m.action_names().to_vec());
        let demos: Vec<(String, Vec<i64>, Vec<i64>)> = conv
            .call_method1("demonstrations", (demonstrations, state_names.clone(), action_names))?
            .extract()?;
        let demos =
            demos.into_iter().map(|(n, s, a)| trajectory(n, s, a)).collect::<PyResult<Vec<_>>>()?;
        let initial: Option<Vec<mdp::StateId>> = match initial {
            None => None,
            Some(i) => {
                let v: Vec<i64> =
                    conv.call_method1("indices", (i, state_names, "initial"))?.extract()?;
                let n = m.n_states();
                Some(
                    v.into_iter()
                        .map(|s| {
                            u32::try_from(s)
                                .ok()
                                .filter(|&s| (s as usize) < n)
                                .map(mdp::StateId)
                                .ok_or_else(|| {
                                    bad_input(
                                        "initial",
                                        format!("state {s} is out of range (0..{n})"),
                                    )
                                })
                        })
                        .collect::<PyResult<_>>()?,
                )
            }
        };
        let mdp = m.clone();
        let task = py
            .detach(|| {
                irl::LoadedTask::from_parts(
                    &name, mdp, &formula, semantics, initial, demos, settings,
                )
            })
            .map_err(|e| mdp_error("assembling the task", e))?;
        Ok(PyTask { task })
    }

    /// Reads a task file (RON) and everything it refers to: its model, S_I, formula,
    /// demonstrations and learning settings (``ltl-irl``'s task files, see
    /// docs/task-format.md).
    ///
    /// Raises
    /// ------
    /// FormulaError, TaskError
    ///     The message names the file, line and field.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let task = py
            .detach(|| irl::Task::load(&path))
            .map_err(|e| mdp_error(&format!("loading task {}", path.display()), e))?;
        Ok(PyTask { task })
    }

    /// The versioned byte form (``pickle``, ``copy.deepcopy``): the model's arrays, the
    /// formula, S_I, the demonstrations and the settings; the file's path is not kept.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce(py, "task", &irl::wire::task_to_bytes(&self.task))
    }

    /// The task of a byte form of :meth:`__reduce__`.
    #[staticmethod]
    fn _from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        let task = py
            .detach(|| irl::wire::task_from_bytes(data))
            .map_err(|e| crate::errors::irl_error("unpickling a task", e))?;
        Ok(PyTask { task })
    }

    /// This task with other demonstrations (each checked against the MDP), for instance
    /// drawn by :mod:`ltl_irl.experts`.
    ///
    /// Parameters
    /// ----------
    /// demonstrations : sequence
    ///     As :class:`Task` takes them: ``(name, states, actions)``, ``(states, actions)``
    ///     or sequences of pairs, by index or by name.
    fn with_demonstrations(
        &self,
        py: Python<'_>,
        demonstrations: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let m = &self.task.mdp;
        let demos: Vec<(String, Vec<i64>, Vec<i64>)> = py
            .import("ltl_irl._convert")?
            .call_method1(
                "demonstrations",
                (demonstrations, m.state_names().to_vec(), m.action_names().to_vec()),
            )?
            .extract()?;
        let demos =
            demos.into_iter().map(|(n, s, a)| trajectory(n, s, a)).collect::<PyResult<Vec<_>>>()?;
        for d in &demos {
            d.validate(m).map_err(|e| mdp_error("with_demonstrations", e))?;
        }
        let mut task = self.task.clone();
        task.demonstrations = demos;
        Ok(PyTask { task })
    }

    /// The task's name.
    #[getter]
    fn name(&self) -> String {
        self.task.task.name.clone()
    }

    /// How the formula is read: ``"co-safe"`` or ``"ltlf"``.
    #[getter]
    fn semantics(&self) -> &'static str {
        self.task.semantics().name()
    }

    /// The formula φ.
    #[getter]
    fn formula(&self) -> String {
        self.task.formula.clone()
    }

    /// The base MDP M (with S_I as its initial states).
    #[getter]
    fn mdp(&self) -> PyMdp {
        PyMdp { mdp: self.task.mdp.clone() }
    }

    /// The demonstrations, as ``(name, states, actions)`` with indices.
    #[getter]
    fn demonstrations(&self) -> Vec<(String, Vec<u32>, Vec<u32>)> {
        self.task
            .demonstrations
            .iter()
            .map(|t| {
                (
                    t.name.clone(),
                    t.states.iter().map(|s| s.0).collect(),
                    t.actions.iter().map(|a| a.0).collect(),
                )
            })
            .collect()
    }

    /// The learning settings, as a dict in the JSON spelling of ``ltl-irl learn``'s
    /// output.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &serde_json::to_value(&self.task.settings).unwrap_or_default())
    }

    /// Learns θ for one of the paper's cases (``ltl-irl learn``) and judges the learned
    /// policy by the task's formula.
    ///
    /// Parameters
    /// ----------
    /// case : int
    ///     1 (MLIRL in M), 2 (MLIRL in the product), 3 (J_side in the product).
    /// mu, optimizer, step, gradient, policy_model, terminal, seed, max_iters
    ///     Override the task's settings (see :class:`Task`).
    /// features : list of str, optional
    ///     Feature names (default: the task's, else the case's: Table 1, or Case 1's).
    /// formula : str, optional
    ///     Learn with this formula instead of the task's (Cases 2 and 3).
    /// callback : callable, optional
    ///     ``callback(iteration, j, grad_norm)`` after every iteration; returning
    ///     ``False`` stops the run (``reason == "stopped"``). An exception in it stops the
    ///     run and is raised.
    ///
    /// Returns
    /// -------
    /// LearnResult
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     Bad settings, features or demonstrations.
    /// SolverError
    ///     A solve that failed.
    #[pyo3(signature = (case = 3, *, mu = None, optimizer = None, step = None, gradient = None,
        policy_model = None, terminal = None, features = None, formula = None, seed = None,
        max_iters = None, callback = None))]
    fn learn(
        &self,
        py: Python<'_>,
        case: u8,
        mu: Option<f64>,
        optimizer: Option<String>,
        step: Option<f64>,
        gradient: Option<String>,
        policy_model: Option<String>,
        terminal: Option<String>,
        features: Option<Vec<String>>,
        formula: Option<String>,
        seed: Option<u64>,
        max_iters: Option<usize>,
        callback: Option<Py<PyAny>>,
    ) -> PyResult<LearnResult> {
        let kw = SettingsKw {
            mu,
            optimizer,
            step,
            gradient,
            policy_model,
            terminal,
            seed,
            max_iters,
            ..Default::default()
        };
        let settings = kw.apply(&self.task.settings)?;
        let mut callback_error: Option<PyErr> = None;
        py.detach(|| -> PyResult<LearnResult> {
            let learner =
                self.learner(case, features.as_deref(), formula.as_deref(), settings.terminal)?;
            let opts = irl::FitOptions::new(settings);
            // The GIL is taken back for the callback, and without one at most every 0.1 s
            // to look for Ctrl-C: two fits on two threads then rarely wait for each other.
            let mut last_check = std::time::Instant::now();
            let mut on_iter = |e: &irl::TraceEntry| -> ControlFlow<()> {
                if callback.is_none() && last_check.elapsed().as_secs_f64() < 0.1 {
                    return ControlFlow::Continue(());
                }
                last_check = std::time::Instant::now();
                Python::attach(|py| {
                    let r = match &callback {
                        Some(cb) => cb
                            .call1(py, (e.iter, e.j, e.grad_norm))
                            .map(|v| v.bind(py).is(PyBool::new(py, false).as_any())),
                        None => Ok(false),
                    };
                    match r.and_then(|stop| py.check_signals().map(|()| stop)) {
                        Ok(false) => ControlFlow::Continue(()),
                        Ok(true) => ControlFlow::Break(()),
                        Err(err) => {
                            callback_error = Some(err);
                            ControlFlow::Break(())
                        }
                    }
                })
            };
            let result = learner.fit_until(&opts, &mut on_iter).map_err(|e| {
                irl_error(&format!("learning Case {case} on {}", self.task.path.display()), e)
            })?;
            if let Some(err) = callback_error.take() {
                return Err(err);
            }
            let pm = learner.eval_product().mdp();
            let json = serde_json::to_value(&result).unwrap_or_default();
            Ok(LearnResult {
                json,
                theta: result.theta,
                policy: policy_matrix(pm, &result.policy),
                policy_shape: (pm.n_states(), pm.n_actions()),
                product_states: pm.state_names().to_vec(),
            })
        })
    }

    /// J_mle (Eq. 4), J_side (Eq. 6) and the gradient of J_side at θ (``ltl-irl
    /// objective``).
    ///
    /// Returns
    /// -------
    /// (float, float, ndarray)
    ///     ``(j_mle, j_side, gradient)``; for Cases 1 and 2, μ = 0 and j_side = J_mle + λ‖θ‖².
    ///     ``policy_model`` and ``terminal`` override the task's (see :class:`Task`).
    #[pyo3(signature = (theta, case = 3, gradient = None, *, mu = None, policy_model = None,
        terminal = None, features = None, formula = None))]
    fn objective<'py>(
        &self,
        py: Python<'py>,
        theta: Vec<f64>,
        case: u8,
        gradient: Option<String>,
        mu: Option<f64>,
        policy_model: Option<String>,
        terminal: Option<String>,
        features: Option<Vec<String>>,
        formula: Option<String>,
    ) -> PyResult<(f64, f64, Bound<'py, PyArray1<f64>>)> {
        let kw = SettingsKw { mu, gradient, policy_model, terminal, ..Default::default() };
        let settings = kw.apply(&self.task.settings)?;
        let theta_v = theta;
        let (j_mle, j, grad) = py.detach(|| -> PyResult<(f64, f64, Vec<f64>)> {
            let terminal = settings.terminal;
            let learner = self.learner(case, features.as_deref(), formula.as_deref(), terminal)?;
            let ro = check_theta(&theta_v, &learner)?;
            let opts = irl::FitOptions::new(settings);
            let mut problem =
                learner.problem(&opts).map_err(|e| irl_error("setting up the objective", e))?;
            let ev = problem
                .evaluate(&ro, irl::Wanted { y_bar: false, gradient: true })
                .map_err(|e| irl_error(&format!("evaluating the objective at θ = {ro:?}"), e))?;
            Ok((ev.j_mle, ev.j, ev.gradient.unwrap_or_default()))
        })?;
        Ok((j_mle, j, grad.into_pyarray(py)))
    }

    /// ȳ of paper Eq. (5) for every product state under a policy (``ltl-irl evaluate``).
    ///
    /// Parameters
    /// ----------
    /// theta : ndarray, optional
    ///     θ of a learned policy of ``case`` (with ``features`` and ``formula``), judged on
    ///     its judging product; when given, ``policy`` is ignored.
    /// policy : str or ndarray
    ///     ``"uniform"``, ``"optimal"`` (attains P_max), ``"pessimal"`` (P_min), or an
    ///     ``(S̄, A)`` array over the task's product (rows of :meth:`Task.product`'s
    ///     states; entries where an action is not enabled are ignored).
    /// policy_model : str, optional
    ///     The model ``theta`` was learned under (default: the task's; see :class:`Task`).
    /// terminal : str, optional
    ///     The failed ends ``theta`` was learned with, ``"stop"`` or ``"absorb"``
    ///     (default: the task's; see :class:`Task`).
    ///
    /// Returns
    /// -------
    /// Evaluation
    #[pyo3(signature = (theta = None, policy = None, case = 3, *, features = None, formula = None,
        policy_model = None, terminal = None))]
    fn evaluate(
        &self,
        py: Python<'_>,
        theta: Option<Vec<f64>>,
        policy: Option<&Bound<'_, PyAny>>,
        case: u8,
        features: Option<Vec<String>>,
        formula: Option<String>,
        policy_model: Option<String>,
        terminal: Option<String>,
    ) -> PyResult<Evaluation> {
        let settings = SettingsKw { policy_model, terminal, ..Default::default() }
            .apply(&self.task.settings)?;
        let spec = match policy {
            _ if theta.is_some() => None,
            None => Some(irl::PolicySpec::Uniform),
            Some(p) => Some(policy_spec(p)?),
        };
        let reach = ReachOptions::default();
        py.detach(|| -> PyResult<Evaluation> {
            let learner;
            let fixed;
            let (product, pi, description) = match (spec, theta) {
                (None, Some(t)) => {
                    let (f, terminal) = (formula.as_deref(), settings.terminal);
                    learner = self.learner(case, features.as_deref(), f, terminal)?;
                    let t = check_theta(&t, &learner)?;
                    let opts = irl::FitOptions::new(settings);
                    let pi = learner
                        .judged_policy(&t, &opts)
                        .map_err(|e| irl_error("solving for the policy of θ (Eq. 3)", e))?;
                    (learner.eval_product(), pi, format!("case {case}, θ = {t:?}"))
                }
                (spec, _) => {
                    let spec = spec.unwrap_or(irl::PolicySpec::Uniform);
                    fixed = self.task.product(&ltl::BuildOptions::default()).map_err(|e| {
                        mdp_error(
                            &format!("building the product of {}", self.task.path.display()),
                            e,
                        )
                    })?;
                    if let Some(extremum) = spec.extremum() {
                        let e = irl::evaluate_extremum(&fixed, extremum, &reach).map_err(plain)?;
                        return Ok(Evaluation {
                            state_names: fixed.mdp().state_names().to_vec(),
                            min: e.over_initial.min,
                            mean: e.over_initial.mean,
                            residual: e.best.gap,
                            initial: e.initial,
                            y_bar: e.best.value,
                            policy: spec.name().to_string(),
                        });
                    }
                    let pi = spec.policy(&fixed, &reach).map_err(plain)?;
                    (&fixed, pi, spec.name().to_string())
                }
            };
            let e = irl::evaluate_policy(product, &pi, &solvers::EvalOptions::default())
                .map_err(|e| irl_error("solving for ȳ (Eq. 5)", e))?;
            Ok(Evaluation {
                state_names: product.mdp().state_names().to_vec(),
                min: e.over_initial.min,
                mean: e.over_initial.mean,
                residual: e.residual,
                initial: e.initial,
                y_bar: e.y_bar,
                policy: description,
            })
        })
    }

    /// The product M × A_φ of the task's MDP with the DFA of its formula (``ltl-irl
    /// product``), with its sizes, state names and DFA.
    fn product(&self, py: Python<'_>) -> PyResult<ProductInfo> {
        let product = py.detach(|| self.task.product(&self.task.dfa_budget)).map_err(|e| {
            mdp_error(&format!("building the product of {}", self.task.path.display()), e)
        })?;
        let dfa = product.dfa();
        let mut per_q = vec![0usize; dfa.n_states()];
        let origin: Vec<(usize, usize)> = (0..product.n_states())
            .map(|i| {
                let (s, q) = product.origin(i);
                per_q[q.idx()] += 1;
                (s.idx(), q.idx())
            })
            .collect();
        let pm = product.mdp();
        Ok(ProductInfo {
            n_states: product.n_states(),
            n_rows: pm.n_rows(),
            n_transitions: pm.n_transitions(),
            mdp_states: self.task.mdp.n_states(),
            dfa_states: dfa.n_states(),
            state_names: pm.state_names().to_vec(),
            per_dfa_state: per_q,
            origin,
            accepting: product.accepting().to_vec(),
            reach: product.reach().to_vec(),
            initial: pm.initial().collect(),
            dfa: Py::new(
                py,
                PyDfa {
                    dfa: dfa.clone(),
                    source: crate::dfa::DfaSource::new(
                        &self.task.formula,
                        &mdp::product::dfa_options(&self.task.mdp, &self.task.dfa_budget),
                    ),
                },
            )?,
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Task({:?}: {} states, formula {:?}, {} demonstrations)",
            self.task.task.name,
            self.task.mdp.n_states(),
            self.task.formula,
            self.task.demonstrations.len()
        )
    }
}

/// θ checked against the learner's features (one finite weight each).
fn check_theta(theta: &[f64], learner: &irl::Learner<'_>) -> PyResult<Vec<f64>> {
    let names = learner.features().names();
    if theta.len() != names.len() || theta.iter().any(|x| !x.is_finite()) {
        return Err(bad_input(
            "theta",
            format!(
                "{} values for the {} features {}; give one finite weight per feature, in that \
                 order",
                theta.len(),
                names.len(),
                names.join(", ")
            ),
        ));
    }
    Ok(theta.to_vec())
}

/// The policy of `evaluate(policy=…)`: a name or a float `(S̄, A)` array.
fn policy_spec(p: &Bound<'_, PyAny>) -> PyResult<irl::PolicySpec> {
    if let Ok(name) = p.extract::<String>() {
        return irl::PolicySpec::from_name(&name).map_err(plain);
    }
    let a: PyReadonlyArray2<'_, f64> = p.extract().map_err(|_| {
        bad_input("policy", "give \"uniform\", \"optimal\", \"pessimal\" or a float (S̄, A) array")
    })?;
    let a = a.as_array();
    let shape = (a.shape()[0], a.shape()[1]);
    Ok(irl::PolicySpec::Array { values: a.iter().copied().collect(), shape })
}

/// An `irl` error that names what it is about itself (`policy: …`, `computing P_max: …`).
fn plain(e: irl::IrlError) -> PyErr {
    crate::errors::exception(e.kind(), e.to_string())
}

//! The result objects of `ltl_irl.Task`: a fit ([`LearnResult`], `irl::FitResult` with
//! P_max), ȳ under a policy ([`Evaluation`], `irl::PolicyEvaluation`) and the product's
//! sizes ([`ProductInfo`]). Arrays are built on access from the Rust values.

use crate::dfa::PyDfa;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

/// `text` (JSON) as Python objects, by the standard library's `json.loads`.
pub fn json_to_py<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).unwrap_or_else(|_| "null".into());
    py.import("json")?.call_method1("loads", (text,))
}

/// A row-major `(rows, cols)` float64 array.
pub fn matrix<'py>(
    py: Python<'py>,
    data: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

/// π per row of `mdp` as an `(S, A)` matrix: entry (s, a) is the probability of a at s
/// (0 where a is not enabled, and on terminal states).
pub fn policy_matrix(mdp: &mdp::Mdp, pi: &[f64]) -> Vec<f64> {
    let n_actions = mdp.n_actions();
    let mut out = vec![0.0; mdp.n_states() * n_actions];
    for r in 0..mdp.n_rows() {
        out[mdp.row_state(r) * n_actions + mdp.row_action(r).idx()] = pi[r];
    }
    out
}

/// What :meth:`Task.learn` returns: θ, J, the trace, the learned policy's satisfaction
/// (per initial state, min, mean, and P_max, the best achievable), and the policy.
#[pyclass(frozen, module = "ltl_irl")]
#[derive(serde::Serialize, serde::Deserialize)]
pub struct LearnResult {
    pub(crate) json: serde_json::Value,
    pub(crate) theta: Vec<f64>,
    pub(crate) policy: Vec<f64>,
    pub(crate) policy_shape: (usize, usize),
    pub(crate) product_states: Vec<String>,
}

impl LearnResult {
    fn field(&self, key: &str) -> &serde_json::Value {
        &self.json[key]
    }
}

/// The format of a learning result's byte form.
const LEARN_RESULT_FORMAT: &str = "ltl-irl-learn-result";

#[pymethods]
impl LearnResult {
    /// The versioned byte form (``pickle``, ``copy.deepcopy``).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce(py, "learn_result", &irl::wire::encode(LEARN_RESULT_FORMAT, self))
    }

    /// The result of a byte form of :meth:`__reduce__`.
    #[staticmethod]
    fn _from_bytes(data: &[u8]) -> PyResult<Self> {
        crate::pickle::decode(LEARN_RESULT_FORMAT, data)
    }

    /// The learned θ (float64, one weight per feature, in the order of ``features``).
    #[getter]
    fn theta<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.theta.clone().into_pyarray(py)
    }

    /// The feature names, in the order of θ.
    #[getter]
    fn features<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, self.field("features"))
    }

    /// J_mle at θ (paper Eq. 4).
    #[getter]
    fn j_mle(&self) -> f64 {
        self.field("j_mle").as_f64().unwrap_or(f64::NAN)
    }

    /// The objective minimised at θ (J_side of Eq. 6 for Case 3, J_mle otherwise).
    #[getter]
    fn j(&self) -> f64 {
        self.field("j").as_f64().unwrap_or(f64::NAN)
    }

    /// μ (0 for Cases 1 and 2).
    #[getter]
    fn mu(&self) -> f64 {
        self.field("mu").as_f64().unwrap_or(f64::NAN)
    }

    /// The policy model learned under: ``"boltzmann"`` (paper Eq. 3) or ``"maxent"``.
    #[getter]
    fn policy_model(&self) -> String {
        self.field("policy_model").as_str().unwrap_or("boltzmann").to_string()
    }

    /// What the failed ends of the learning product were: ``"stop"`` (value 0) or
    /// ``"absorb"`` (a self-loop whose features keep counting); ``"stop"`` for Case 1.
    #[getter]
    fn terminal(&self) -> String {
        self.field("terminal").as_str().unwrap_or("stop").to_string()
    }

    /// The case, 1, 2 or 3.
    #[getter]
    fn case(&self) -> u64 {
        self.field("case").as_u64().unwrap_or(0)
    }

    /// ‖∇J‖₂ at θ.
    #[getter]
    fn grad_norm(&self) -> f64 {
        self.field("grad_norm").as_f64().unwrap_or(f64::NAN)
    }

    /// Iterations of the optimiser.
    #[getter]
    fn iterations(&self) -> u64 {
        self.field("iterations").as_u64().unwrap_or(0)
    }

    /// Why the optimiser stopped: ``gradient-norm``, ``relative-change``,
    /// ``iteration-limit``, ``no-descent`` or ``stopped`` (the callback returned False).
    #[getter]
    fn reason(&self) -> String {
        self.field("reason").as_str().unwrap_or("").to_string()
    }

    /// Every iteration: a list of dicts with ``iter``, ``j_mle``, ``j``, ``g``,
    /// ``grad_norm``, ``theta``, ``step``, ``seconds``, ``evaluations``, ``note``.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, self.field("trace"))
    }

    /// The learned policy's ȳ: a dict with ``per_initial`` (list of (state, ȳ)), ``min``,
    /// ``mean``, ``argmin`` and ``p_max`` (P_max per initial state, its min and mean, the
    /// worst ratio ȳ / P_max and where).
    #[getter]
    fn satisfaction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut s = self.field("satisfaction").clone();
        if let Some(obj) = s.as_object_mut() {
            obj.insert("p_max".into(), self.field("p_max").clone());
        }
        json_to_py(py, &s)
    }

    /// The learned policy on the judging product, shape ``(S̄, A)``: entry (s̄, a) is
    /// π(a | s̄), 0 where a is not enabled and on terminal states.
    #[getter]
    fn policy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix(py, &self.policy, self.policy_shape.0, self.policy_shape.1)
    }

    /// The judging product's state names, the rows of ``policy``.
    #[getter]
    fn product_states(&self) -> Vec<String> {
        self.product_states.clone()
    }

    /// The whole result as JSON text, as ``ltl-irl learn --output`` writes it.
    fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(&self.json).unwrap_or_default();
        s.push('\n');
        s
    }

    fn __repr__(&self) -> String {
        format!(
            "LearnResult(case {}, J = {:.6}, J_mle = {:.6}, {} iterations, {})",
            self.case(),
            self.j(),
            self.j_mle(),
            self.iterations(),
            self.reason()
        )
    }
}

/// What :meth:`Task.evaluate` returns: ȳ of paper Eq. (5), the probability of satisfying
/// the formula from every product state under a policy, with its summary over the
/// product's initial states.
#[pyclass(frozen, module = "ltl_irl")]
pub struct Evaluation {
    pub(crate) y_bar: Vec<f64>,
    pub(crate) state_names: Vec<String>,
    pub(crate) initial: Vec<usize>,
    #[pyo3(get)]
    /// min of ȳ over the initial states.
    pub(crate) min: f64,
    #[pyo3(get)]
    /// Mean of ȳ over the initial states.
    pub(crate) mean: f64,
    #[pyo3(get)]
    /// Relative residual of the ȳ system.
    pub(crate) residual: f64,
    #[pyo3(get)]
    /// The policy: ``uniform``, ``optimal``, ``pessimal``, ``array`` or ``case N, θ = …``.
    pub(crate) policy: String,
}

#[pymethods]
impl Evaluation {
    /// ȳ for every product state (float64), numbered as ``ltl-irl product`` numbers them.
    #[getter]
    fn y_bar<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.y_bar.clone().into_pyarray(py)
    }

    /// The product states' names, indexed like ``y_bar``.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.state_names.clone()
    }

    /// The product's initial states (int64).
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.initial.iter().map(|&s| s as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "Evaluation({} product states, ȳ over {} initial: min {:.6}, mean {:.6}; policy {})",
            self.y_bar.len(),
            self.initial.len(),
            self.min,
            self.mean,
            self.policy
        )
    }
}

/// What :meth:`Task.product` returns: the product M × A_φ (paper Sec. 4.1), its sizes and
/// state names (``ltl-irl product``).
#[pyclass(frozen, module = "ltl_irl")]
pub struct ProductInfo {
    #[pyo3(get)]
    /// Reachable product states.
    pub(crate) n_states: usize,
    #[pyo3(get)]
    /// Product rows (enabled state–action pairs).
    pub(crate) n_rows: usize,
    #[pyo3(get)]
    /// Product transitions.
    pub(crate) n_transitions: usize,
    #[pyo3(get)]
    /// States of M.
    pub(crate) mdp_states: usize,
    #[pyo3(get)]
    /// States of the DFA.
    pub(crate) dfa_states: usize,
    #[pyo3(get)]
    /// Product state names, indexed by product state.
    pub(crate) state_names: Vec<String>,
    #[pyo3(get)]
    /// Product states per DFA state.
    pub(crate) per_dfa_state: Vec<usize>,
    pub(crate) origin: Vec<(usize, usize)>,
    pub(crate) accepting: Vec<bool>,
    pub(crate) reach: Vec<bool>,
    pub(crate) initial: Vec<usize>,
    pub(crate) dfa: Py<PyDfa>,
}

#[pymethods]
impl ProductInfo {
    /// (s, q) of every product state: int64 array of shape ``(S̄, 2)``.
    #[getter]
    fn origin<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let flat: Vec<i64> = self.origin.iter().flat_map(|&(s, q)| [s as i64, q as i64]).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([self.origin.len(), 2])?.into_any())
    }

    /// Whether each product state is accepting (bool array).
    #[getter]
    fn accepting<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.accepting.clone().into_pyarray(py)
    }

    /// Whether each product state can reach an accepting one, Reach(S̄_F) (bool array).
    #[getter]
    fn reach<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.reach.clone().into_pyarray(py)
    }

    /// The product's initial states (int64).
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.initial.iter().map(|&s| s as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    /// The DFA of the task's formula.
    #[getter]
    fn dfa(&self, py: Python<'_>) -> Py<PyDfa> {
        self.dfa.clone_ref(py)
    }

    fn __repr__(&self) -> String {
        format!(
            "ProductInfo({} states, {} rows, {} transitions; M {} states, DFA {} states)",
            self.n_states, self.n_rows, self.n_transitions, self.mdp_states, self.dfa_states
        )
    }
}

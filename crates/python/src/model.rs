//! `ltl_irl.Mdp`: a sparse labelled MDP built by `mdp::MdpBuilder` (checked rows) from
//! arrays or a gymnasium model, or read from any model file a task file accepts.
//!
//! The Python helpers `ltl_irl._convert.transition_rows` (dense `(S, A, S)` arrays and
//! lists of `(s, a, s2, p)` rows) and `ltl_irl._gym.from_gymnasium` (`env.unwrapped.P`)
//! turn their inputs into plain rows; this file only hands the rows to the builder.

use crate::errors::{bad_input, mdp_error};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A sparse labelled MDP: states with names and label sets, actions by name, one row per
/// enabled state–action pair (each a probability distribution, checked to 1e-9),
/// terminal states without rows, and initial states.
///
/// Build one with :meth:`Mdp.from_arrays`, :meth:`Mdp.from_gymnasium` or
/// :meth:`Mdp.load`.
#[pyclass(frozen, name = "Mdp", module = "ltl_irl")]
pub struct PyMdp {
    pub(crate) mdp: mdp::Mdp,
}

/// The sparse rows `(s, a, s2, p)` handed to Python.
type SparseRows<'py> = (
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<i64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The rows of an MDP as [`PyMdp::from_rows`] takes them.
struct Rows {
    n_states: usize,
    src: Vec<i64>,
    act: Vec<i64>,
    dst: Vec<i64>,
    p: Vec<f64>,
}

/// A non-negative index below `n`, or a [`TaskError`](crate::errors::TaskError) naming
/// `what`.
fn index(v: i64, n: usize, what: &str) -> PyResult<u32> {
    if v < 0 || v as u64 >= n as u64 {
        return Err(bad_input(what, format!("index {v} is out of range (0..{n})")));
    }
    Ok(v as u32)
}

impl PyMdp {
    /// Hands the rows to `mdp::MdpBuilder`: entries of one (s, a) form one row (in any
    /// order; the builder merges duplicate targets and drops zeros).
    fn from_rows(
        rows: Rows,
        labels: Vec<Vec<String>>,
        actions: Vec<String>,
        terminal: Vec<i64>,
        initial: Option<Vec<i64>>,
        state_names: Option<Vec<String>>,
    ) -> PyResult<mdp::Mdp> {
        let n = rows.n_states;
        if labels.len() != n {
            return Err(bad_input(
                "labels",
                format!("{} label sets for {n} states; give one per state", labels.len()),
            ));
        }
        let names: Vec<String> = match state_names {
            Some(v) if v.len() != n => {
                return Err(bad_input(
                    "state_names",
                    format!("{} names for {n} states; give one per state", v.len()),
                ));
            }
            Some(v) => v,
            None => (0..n).map(|s| format!("s{s}")).collect(),
        };
        let n_actions = actions.len();
        let mut b = mdp::MdpBuilder::new(actions);
        b.reserve(n, rows.src.len(), rows.src.len());
        for (name, l) in names.into_iter().zip(labels) {
            b.add_state_owned(name, l);
        }
        let mut is_terminal = vec![false; n];
        for &t in &terminal {
            let t = index(t, n, "terminal")?;
            is_terminal[t as usize] = true;
            b.set_terminal(mdp::StateId(t));
        }
        let mut by_row: BTreeMap<(u32, u32), Vec<(mdp::StateId, f64)>> = BTreeMap::new();
        for i in 0..rows.src.len() {
            let s = index(rows.src[i], n, "transitions: source state")?;
            let a = index(rows.act[i], n_actions, "transitions: action")?;
            let t = index(rows.dst[i], n, "transitions: target state")?;
            if is_terminal[s as usize] {
                continue;
            }
            by_row.entry((s, a)).or_default().push((mdp::StateId(t), rows.p[i]));
        }
        for ((s, a), targets) in &by_row {
            b.add_row(mdp::StateId(*s), mdp::ActionId(*a), targets);
        }
        match initial {
            Some(init) => {
                for s in init {
                    b.set_initial(mdp::StateId(index(s, n, "initial")?));
                }
            }
            None => {
                for s in (0..n).filter(|&s| !is_terminal[s]) {
                    b.set_initial(mdp::StateId(s as u32));
                }
            }
        }
        b.build().map_err(|e| mdp_error("building the MDP", e))
    }
}

#[pymethods]
impl PyMdp {
    /// The versioned byte form (``pickle``, ``copy.deepcopy``): the MDP's arrays as they
    /// are.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce(py, "mdp", &irl::wire::encode(irl::wire::MDP_FORMAT, &self.mdp))
    }

    /// The MDP of a byte form of :meth:`__reduce__`.
    #[staticmethod]
    fn _from_bytes(data: &[u8]) -> PyResult<Self> {
        Ok(PyMdp { mdp: crate::pickle::decode(irl::wire::MDP_FORMAT, data)? })
    }

    /// An MDP from arrays.
    ///
    /// Parameters
    /// ----------
    /// transitions : ndarray of shape (S, A, S), or sequence of (s, a, s2, p) rows
    ///     ``T[s, a, s2]``; a state–action pair whose entries are all zero is not enabled.
    ///     In the sparse form entries of one (s, a) make one row (duplicates are added).
    /// labels : sequence of iterables of str
    ///     L(s): the propositions true at each state, one entry per state.
    /// actions : sequence of str, optional
    ///     Action names (default ``a0, a1, …``).
    /// terminal : sequence of int or bool mask, optional
    ///     Terminal states (no actions; their rows in ``transitions`` are ignored).
    /// initial : sequence of int, optional
    ///     Initial states (default: every non-terminal state).
    /// state_names : sequence of str, optional
    ///     State names (default ``s0, s1, …``).
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     A row that is not a distribution, an index out of range, a non-terminal state
    ///     without rows, sizes that do not match.
    #[staticmethod]
    #[pyo3(signature = (transitions, labels, actions = None, terminal = None, initial = None, state_names = None))]
    fn from_arrays(
        py: Python<'_>,
        transitions: &Bound<'_, PyAny>,
        labels: &Bound<'_, PyAny>,
        actions: Option<Vec<String>>,
        terminal: Option<&Bound<'_, PyAny>>,
        initial: Option<Vec<i64>>,
        state_names: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let conv = py.import("ltl_irl._convert")?;
        let (n_states, n_actions, src, act, dst, p): (usize, usize, _, _, _, _) =
            conv.call_method1("transition_rows", (transitions,))?.extract()?;
        let labels: Vec<Vec<String>> = conv.call_method1("label_sets", (labels,))?.extract()?;
        let n_states = n_states.max(labels.len());
        let terminal: Vec<i64> =
            conv.call_method1("state_indices", (terminal, n_states, "terminal"))?.extract()?;
        let actions = match actions {
            Some(a) if a.len() < n_actions => {
                return Err(bad_input(
                    "actions",
                    format!("{} names for {n_actions} actions; give one per action", a.len()),
                ));
            }
            Some(a) => a,
            None => (0..n_actions).map(|a| format!("a{a}")).collect(),
        };
        let rows = Rows { n_states, src, act, dst, p };
        let mdp =
            py.detach(|| Self::from_rows(rows, labels, actions, terminal, initial, state_names))?;
        Ok(PyMdp { mdp })
    }

    /// An MDP from a gymnasium environment with a tabular model ``env.unwrapped.P``
    /// (the toy-text family: FrozenLake, CliffWalking, Taxi).
    ///
    /// Outcomes ``(p, s2, r, done)`` of one (s, a) with the same ``s2`` are merged; a
    /// state reached by a ``done`` outcome is terminal; initial states are those of
    /// ``env.unwrapped.initial_state_distrib`` when it exists (else state 0). Labels come
    /// from ``labels(state) -> iterable of str`` when given, else from
    /// ``env.unwrapped.desc`` (FrozenLake's S/F/H/G as ``s``, ``f``, ``h``, ``g``; other
    /// letters lower-cased), else no labels. Actions are named by the environment's
    /// ``action_names`` when known (FrozenLake: left, down, right, up), else ``a0, …``.
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     The environment has no ``P`` table, or its rows are not distributions.
    #[staticmethod]
    #[pyo3(signature = (env, labels = None))]
    fn from_gymnasium(
        py: Python<'_>,
        env: &Bound<'_, PyAny>,
        labels: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Py<PyAny>> {
        let gym = py.import("ltl_irl._gym")?;
        Ok(gym.call_method1("from_gymnasium", (env, labels))?.unbind())
    }

    /// An MDP from a file of any model kind a task file accepts: a RON MDP (``.ron``), a
    /// Storm DRN file (``.drn``), PRISM explicit files (``.tra``, with ``.lab`` and
    /// optionally ``.sta`` beside it, same stem), or an ASCII grid map (any other file,
    /// with ``legend``).
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    /// legend : dict of str to list of str, optional
    ///     Grid maps: character → labels (required for a map).
    /// terminal : list of str or str, optional
    ///     Grid maps: the labels that make a cell terminal. DRN and PRISM: a
    ///     propositional formula over the labels making states terminal (a task's
    ///     ``terminal`` field).
    /// slip : float
    ///     Grid maps: slip probability in [0, 1).
    /// keep_init : bool
    ///     DRN and PRISM: keep ``init`` as a proposition.
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     The file cannot be read, or its content is not a valid model (the message names
    ///     the file and line).
    #[staticmethod]
    #[pyo3(signature = (path, legend = None, terminal = None, slip = 0.0, keep_init = false))]
    fn load(
        py: Python<'_>,
        path: PathBuf,
        legend: Option<BTreeMap<char, Vec<String>>>,
        terminal: Option<&Bound<'_, PyAny>>,
        slip: f64,
        keep_init: bool,
    ) -> PyResult<Self> {
        let file = mdp::import::ModelFile::by_extension(&path);
        // `terminal` is a formula for a model checker's file, labels for a grid map.
        let (terminal, terminal_labels): (Option<String>, Option<Vec<String>>) = match terminal {
            Some(t) if file.is_imported() => (Some(t.extract()?), None),
            Some(t) => (None, Some(t.extract()?)),
            None => (None, None),
        };
        let opts = mdp::import::LoadOptions {
            legend,
            terminal_labels: terminal_labels.unwrap_or_default(),
            slip,
            terminal: terminal.as_deref(),
            keep_init,
            terminal_in: None,
        };
        let mdp = py
            .detach(|| mdp::import::load(&file, &opts))
            .map_err(|e| mdp_error(&format!("loading the model {}", path.display()), e))?;
        Ok(PyMdp { mdp })
    }

    /// The number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.mdp.n_states()
    }

    /// The number of actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.mdp.n_actions()
    }

    /// The number of rows (enabled state–action pairs).
    #[getter]
    fn n_rows(&self) -> usize {
        self.mdp.n_rows()
    }

    /// The number of transitions (non-zero entries).
    #[getter]
    fn n_transitions(&self) -> usize {
        self.mdp.n_transitions()
    }

    /// Action names, indexed by action.
    #[getter]
    fn actions(&self) -> Vec<String> {
        self.mdp.action_names().to_vec()
    }

    /// State names, indexed by state.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.mdp.state_names().to_vec()
    }

    /// The atomic propositions.
    #[getter]
    fn aps(&self) -> Vec<String> {
        self.mdp.aps().to_vec()
    }

    /// L(s) for every state, as lists of proposition names.
    #[getter]
    fn labels(&self) -> Vec<Vec<String>> {
        (0..self.mdp.n_states())
            .map(|s| self.mdp.label_names(s).map(str::to_string).collect())
            .collect()
    }

    /// The initial states (int64 array).
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        self.mdp.initial().map(|s| s as i64).collect::<Vec<_>>().into_pyarray(py)
    }

    /// Whether each state is terminal (bool array of length S).
    #[getter]
    fn terminal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        (0..self.mdp.n_states())
            .map(|s| self.mdp.is_terminal(s))
            .collect::<Vec<_>>()
            .into_pyarray(py)
    }

    /// The transitions as sparse rows: ``(s, a, s2, p)``, four arrays (int64, int64,
    /// int64, float64) in row order.
    fn rows<'py>(&self, py: Python<'py>) -> SparseRows<'py> {
        let m = &self.mdp;
        let (mut s, mut a, mut t, mut p) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for r in 0..m.n_rows() {
            let (cols, probs) = m.transitions(r);
            for (&c, &q) in cols.iter().zip(probs) {
                s.push(m.row_state(r) as i64);
                a.push(m.row_action(r).idx() as i64);
                t.push(c as i64);
                p.push(q);
            }
        }
        (s.into_pyarray(py), a.into_pyarray(py), t.into_pyarray(py), p.into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Mdp({} states, {} actions, {} rows, {} transitions, {} initial)",
            self.mdp.n_states(),
            self.mdp.n_actions(),
            self.mdp.n_rows(),
            self.mdp.n_transitions(),
            self.mdp.n_initial()
        )
    }
}

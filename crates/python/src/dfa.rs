//! `ltl_irl.Dfa`: the minimal complete DFA of a co-safe or LTLf formula (`ltl::Dfa::build`, paper
//! Sec. 2.2), with `ltl-irl dfa`'s exports.

use crate::errors::{bad_input, ltl_error};
use pyo3::prelude::*;

/// The minimal complete DFA of an LTL formula (Spot's syntax): of a co-safe formula (its
/// accepting states absorbing), or with ``semantics="ltlf"`` of any formula over finite
/// non-empty traces (acceptance read at the end of the trace; docs/ltlf.md); it has at
/// most one rejecting trap.
///
/// Parameters
/// ----------
/// formula : str
///     The formula, e.g. ``"!h U g"`` (co-safe), or ``"G !h & F g"`` with
///     ``semantics="ltlf"``.
/// aps : list of iterables of str, optional
///     The alphabet: label sets (each the propositions true in one letter) to build over,
///     as a product with an MDP does; ``None`` builds over all 2^AP letters.
/// max_states, max_table_entries : int
///     The construction's budget (``ltl-irl dfa --max-states``, ``--max-table-entries``).
/// semantics : str
///     ``"co-safe"`` (default) or ``"ltlf"`` (``ltl-irl dfa --semantics``).
///
/// Raises
/// ------
/// FormulaError
///     The formula does not parse or, in co-safe mode, is not co-safe (the message shows
///     a caret).
/// SolverError
///     The construction reached its budget.
#[pyclass(frozen, name = "Dfa", module = "ltl_irl")]
pub struct PyDfa {
    pub(crate) dfa: ltl::Dfa,
    /// What it was built from, for its byte form (the construction is deterministic: the
    /// same formula and options give the same DFA).
    pub(crate) source: DfaSource,
}

/// A DFA's formula and construction options: its byte form.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct DfaSource {
    formula: String,
    max_states: usize,
    max_table_entries: usize,
    alphabet: Option<Vec<Vec<String>>>,
    /// `co-safe` or `ltlf`.
    semantics: String,
}

/// The semantics named `co-safe` or `ltlf`, or a [`TaskError`](crate::errors::TaskError).
pub(crate) fn semantics_named(name: &str) -> PyResult<ltl::Semantics> {
    ltl::Semantics::from_name(name).ok_or_else(|| {
        bad_input("semantics", format!("`{name}` is not a semantics: use \"co-safe\" or \"ltlf\""))
    })
}

/// The guard form named `sop` or `factored`, or a [`TaskError`](crate::errors::TaskError).
fn guard_form_named(name: &str) -> PyResult<ltl::GuardForm> {
    ltl::GuardForm::from_name(name).ok_or_else(|| {
        bad_input("guards", format!("`{name}` is not a guard form: use \"sop\" or \"factored\""))
    })
}

impl PyDfa {
    /// The export in `format` with guards named `guards`, as text.
    fn text(&self, format: ltl::ExportFormat, guards: &str) -> PyResult<String> {
        let mut bytes = Vec::new();
        // Writing to a vector fails only when out of memory; the text is UTF-8.
        let _ = self.dfa.write_to_as(format, guard_form_named(guards)?, &mut bytes);
        Ok(String::from_utf8(bytes).unwrap_or_default())
    }
}

/// The format of a DFA's byte form.
const DFA_FORMAT: &str = "ltl-irl-dfa";

impl DfaSource {
    /// `formula` under `opts`.
    pub(crate) fn new(formula: &str, opts: &ltl::BuildOptions) -> Self {
        DfaSource {
            formula: formula.to_string(),
            max_states: opts.max_states,
            max_table_entries: opts.max_table_entries,
            alphabet: opts.alphabet.clone(),
            semantics: opts.semantics.name().to_string(),
        }
    }

    fn options(&self) -> PyResult<ltl::BuildOptions> {
        Ok(ltl::BuildOptions {
            max_states: self.max_states,
            max_table_entries: self.max_table_entries,
            alphabet: self.alphabet.clone(),
            semantics: semantics_named(&self.semantics)?,
        })
    }

    /// The DFA.
    fn build(self, py: Python<'_>) -> PyResult<PyDfa> {
        let opts = self.options()?;
        let formula = &self.formula;
        let dfa =
            py.detach(|| ltl::Dfa::build(formula, &opts)).map_err(|e| ltl_error(&e, formula))?;
        Ok(PyDfa { dfa, source: self })
    }
}

#[pymethods]
impl PyDfa {
    #[new]
    #[pyo3(signature = (formula, aps = None, max_states = None, max_table_entries = None,
        semantics = "co-safe".to_string()))]
    fn new(
        py: Python<'_>,
        formula: String,
        aps: Option<Vec<Vec<String>>>,
        max_states: Option<usize>,
        max_table_entries: Option<usize>,
        semantics: String,
    ) -> PyResult<Self> {
        let semantics_name = semantics;
        let d = ltl::BuildOptions::default();
        let opts = ltl::BuildOptions {
            max_states: max_states.unwrap_or(d.max_states),
            max_table_entries: max_table_entries.unwrap_or(d.max_table_entries),
            alphabet: aps,
            semantics: semantics_named(&semantics_name)?,
        };
        DfaSource::new(&formula, &opts).build(py)
    }

    /// The versioned byte form (``pickle``, ``copy.deepcopy``): the formula and the
    /// construction's options; unpickling builds the same DFA again.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<crate::pickle::Reduced<'py>> {
        crate::pickle::reduce(py, "dfa", &irl::wire::encode(DFA_FORMAT, &self.source))
    }

    /// The DFA of a byte form of :meth:`__reduce__`.
    #[staticmethod]
    fn _from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<Self> {
        crate::pickle::decode::<DfaSource>(DFA_FORMAT, data)?.build(py)
    }

    /// The atomic propositions, in bit order (sorted by name).
    #[getter]
    fn aps(&self) -> Vec<String> {
        self.dfa.aps().to_vec()
    }

    /// The number of states.
    #[getter]
    fn n_states(&self) -> usize {
        self.dfa.n_states()
    }

    /// The states' names (their obligations), indexed by state.
    #[getter]
    fn states(&self) -> Vec<String> {
        (0..self.dfa.n_states())
            .map(|q| self.dfa.state_name(ltl::DfaState(q as u32)).to_string())
            .collect()
    }

    /// The initial state.
    #[getter]
    fn initial(&self) -> u32 {
        self.dfa.initial().0
    }

    /// The accepting states (absorbing).
    #[getter]
    fn accepting(&self) -> Vec<u32> {
        (0..self.dfa.n_states() as u32)
            .filter(|&q| self.dfa.is_accepting(ltl::DfaState(q)))
            .collect()
    }

    /// The rejecting trap, as a list of zero or one state.
    #[getter]
    fn rejecting(&self) -> Vec<u32> {
        self.dfa.trap().map(|t| t.0).into_iter().collect()
    }

    /// The edges ``(from, to, guard)``, merged per pair with simplified guards.
    #[getter]
    fn edges(&self) -> Vec<(u32, u32, String)> {
        self.dfa.edges().into_iter().map(|(f, t, g)| (f.0, t.0, g)).collect()
    }

    /// :attr:`edges` with guards in the form named ``guards``: ``"sop"`` (sums of
    /// products, as :attr:`edges`) or ``"factored"`` (``ltl-irl dfa --guards``).
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     ``guards`` is neither ``"sop"`` nor ``"factored"``.
    #[pyo3(signature = (guards = "sop"))]
    fn edges_as(&self, guards: &str) -> PyResult<Vec<(u32, u32, String)>> {
        let form = guard_form_named(guards)?;
        Ok(self.dfa.edges_as(form).into_iter().map(|(f, t, g)| (f.0, t.0, g)).collect())
    }

    /// Whether the finite word ``word`` (a list of label sets, the propositions true at
    /// each step) leads from the initial state to an accepting one.
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     A letter outside the alphabet the DFA was restricted to (``aps``).
    fn accepts(&self, word: Vec<Vec<String>>) -> PyResult<bool> {
        let mut q = self.dfa.initial();
        for (t, labels) in word.iter().enumerate() {
            let letter = self.dfa.letter_of(labels.iter().map(String::as_str));
            q = self.dfa.delta(q, letter).ok_or_else(|| {
                bad_input(
                    &format!("word, step {t}"),
                    format!(
                        "the letter {labels:?} is not in the alphabet the DFA was built over; \
                         add it to `aps`"
                    ),
                )
            })?;
        }
        Ok(self.dfa.is_accepting(q))
    }

    /// The automaton in HOA v1 (``ltl-irl dfa --format hoa``); ``guards="factored"``
    /// writes factored guards instead of sums of products (``--guards``).
    ///
    /// Raises
    /// ------
    /// TaskError
    ///     ``guards`` is neither ``"sop"`` nor ``"factored"``.
    #[pyo3(signature = (guards = "sop"))]
    fn to_hoa(&self, guards: &str) -> PyResult<String> {
        self.text(ltl::ExportFormat::Hoa, guards)
    }

    /// The automaton in Graphviz DOT (``ltl-irl dfa``); ``guards`` as for
    /// :meth:`to_hoa`.
    #[pyo3(signature = (guards = "sop"))]
    fn to_dot(&self, guards: &str) -> PyResult<String> {
        self.text(ltl::ExportFormat::Dot, guards)
    }

    /// The automaton as JSON text (``ltl-irl dfa --format json``): aps, states, initial,
    /// accepting, rejecting, edges with guards (and ``"guards": "factored"`` with
    /// ``guards="factored"``, as for :meth:`to_hoa`).
    #[pyo3(signature = (guards = "sop"))]
    fn to_json(&self, guards: &str) -> PyResult<String> {
        self.text(ltl::ExportFormat::Json, guards)
    }

    fn __repr__(&self) -> String {
        format!(
            "Dfa({} states over {} APs, accepting {:?}, rejecting {:?})",
            self.dfa.n_states(),
            self.dfa.aps().len(),
            self.accepting(),
            self.rejecting()
        )
    }
}

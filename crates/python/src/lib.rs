//! The `ltl_irl` Python package's native module, `ltl_irl._native`: thin PyO3 classes over
//! `ltl` (`Dfa`), `mdp` (`Mdp`, the product) and `irl` (`Task`: learn, objective,
//! evaluate), with NumPy arrays in and out.
//!
//! Architecture invariants: no computation here that a library crate does not already
//! offer (each method mirrors a subcommand of `crates/app/src/cmd/`); every long call
//! runs with the GIL released (`Python::detach`); every library error becomes one of
//! three exceptions carrying the CLI's message (`errors.rs`), and no input makes it panic.
//! The pure-Python half of the package (`python/ltl_irl/`) turns gymnasium models,
//! dense arrays and demonstrations into the plain rows this module takes.

mod dfa;
mod errors;
mod experts;
mod model;
mod pickle;
mod results;
mod task;

use pyo3::prelude::*;

/// Learning from demonstrations with co-safe LTL side information (Wen, Papusha, Topcu,
/// IJCAI 2017): the native part of `ltl_irl`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FormulaError", py.get_type::<errors::FormulaError>())?;
    m.add("TaskError", py.get_type::<errors::TaskError>())?;
    m.add("SolverError", py.get_type::<errors::SolverError>())?;
    m.add_class::<dfa::PyDfa>()?;
    m.add_class::<model::PyMdp>()?;
    m.add_class::<task::PyTask>()?;
    m.add_class::<results::LearnResult>()?;
    m.add_class::<results::Evaluation>()?;
    m.add_class::<results::ProductInfo>()?;
    m.add_function(wrap_pyfunction!(experts::_shortest_path, m)?)?;
    m.add_function(wrap_pyfunction!(experts::_boltzmann, m)?)?;
    Ok(())
}

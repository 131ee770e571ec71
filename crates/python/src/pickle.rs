//! Pickling (and `copy.deepcopy`): each class's `__reduce__` is `(ltl_irl._pickle.<name>,
//! (bytes,))`, the bytes the versioned byte form of `irl::wire` (the model's arrays as
//! they are, so an object rebuilt in another process gives the same results bit for bit),
//! and `ltl_irl._pickle.<name>` calls the class's `_from_bytes`. A byte form of another
//! version is a [`TaskError`](crate::errors::TaskError) that says so.

use crate::errors::irl_error;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

/// What `__reduce__` returns: the function that rebuilds, and its one argument.
pub(crate) type Reduced<'py> = (Bound<'py, PyAny>, (Bound<'py, PyBytes>,));

/// `(ltl_irl._pickle.<function>, (bytes,))`.
pub(crate) fn reduce<'py>(py: Python<'py>, function: &str, bytes: &[u8]) -> PyResult<Reduced<'py>> {
    let f = py.import("ltl_irl._pickle")?.getattr(function)?;
    Ok((f, (PyBytes::new(py, bytes),)))
}

/// The value of a byte form of `format`, or the error that says why not.
pub(crate) fn decode<T: serde::de::DeserializeOwned>(format: &str, bytes: &[u8]) -> PyResult<T> {
    irl::wire::decode(format, bytes).map_err(|e| irl_error("unpickling", e))
}

//! The one place where `env_core::Error` (and any panic) becomes a Python exception.
//!
//! Hierarchy (all exported from `srl_gym`):
//!
//! ```text
//! SrlGymError(Exception)
//! ├── InvalidModelError(SrlGymError, ValueError)     env_core::Error::InvalidModel
//! ├── InvalidInputError(SrlGymError, ValueError)     wrong shape, non-finite, WrongLength, NonFinite
//! │   └── JointLimitError(InvalidInputError)         JointOutOfRange
//! ├── InvalidOptionError(SrlGymError, ValueError)    InvalidOption
//! ├── InvalidStateError(SrlGymError, ValueError)     InvalidState
//! ├── InvalidCallError(SrlGymError, RuntimeError)    InvalidCall
//! ├── SimulationDivergedError(SrlGymError, RuntimeError)  Diverged
//! └── InternalError(SrlGymError, RuntimeError)       a panic caught at the boundary (a bug: report it)
//! ```
//!
//! The classes are created once per interpreter with `type(name, bases, {...})` because several of
//! them have two bases (`ValueError` and the package base), which `create_exception!` cannot express.

use std::panic::{catch_unwind, AssertUnwindSafe};

use env_core::Error;
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

/// The exception classes of the package, created on first use.
struct Classes {
    base: Py<PyType>,
    invalid_model: Py<PyType>,
    invalid_input: Py<PyType>,
    joint_limit: Py<PyType>,
    invalid_option: Py<PyType>,
    invalid_state: Py<PyType>,
    invalid_call: Py<PyType>,
    diverged: Py<PyType>,
    internal: Py<PyType>,
}

static CLASSES: PyOnceLock<Classes> = PyOnceLock::new();

fn new_class(
    py: Python<'_>,
    name: &str,
    doc: &str,
    bases: &[&Bound<'_, PyType>],
) -> PyResult<Py<PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__module__", "srl_gym")?;
    dict.set_item("__doc__", doc)?;
    let bases = PyTuple::new(py, bases)?;
    let class = py.get_type::<PyType>().call1((name, bases, dict))?;
    Ok(class.cast_into::<PyType>()?.unbind())
}

fn classes(py: Python<'_>) -> PyResult<&'static Classes> {
    CLASSES.get_or_try_init(py, || {
        let value_error = py.get_type::<PyValueError>();
        let runtime_error = py.get_type::<PyRuntimeError>();
        let base = new_class(
            py,
            "SrlGymError",
            "Base class of every error raised by srl_gym.",
            &[&py.get_type::<PyException>()],
        )?;
        let b = base.bind(py).clone();
        let invalid_input = new_class(
            py,
            "InvalidInputError",
            "An argument has the wrong shape or contains NaN/inf.",
            &[&b, &value_error],
        )?;
        let joint_limit = new_class(
            py,
            "JointLimitError",
            "A joint value lies outside its position limits.",
            &[invalid_input.bind(py)],
        )?;
        Ok(Classes {
            invalid_model: new_class(
                py,
                "InvalidModelError",
                "A model file could not be parsed or failed validation.",
                &[&b, &value_error],
            )?,
            invalid_input,
            joint_limit,
            invalid_option: new_class(
                py,
                "InvalidOptionError",
                "An option or keyword has a value that is not allowed.",
                &[&b, &value_error],
            )?,
            invalid_state: new_class(
                py,
                "InvalidStateError",
                "A serialized state could not be parsed or does not match the model.",
                &[&b, &value_error],
            )?,
            invalid_call: new_class(
                py,
                "InvalidCallError",
                "An operation was called in a state where it is not allowed.",
                &[&b, &runtime_error],
            )?,
            diverged: new_class(
                py,
                "SimulationDivergedError",
                "The simulation state became invalid (NaN, explosion).",
                &[&b, &runtime_error],
            )?,
            internal: new_class(
                py,
                "InternalError",
                "A bug in srl_gym (a Rust panic caught at the boundary); please report it.",
                &[&b, &runtime_error],
            )?,
            base,
        })
    })
}

/// Adds the exception classes to the native module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    for class in [
        &c.base,
        &c.invalid_model,
        &c.invalid_input,
        &c.joint_limit,
        &c.invalid_option,
        &c.invalid_state,
        &c.invalid_call,
        &c.diverged,
        &c.internal,
    ] {
        let class = class.bind(py);
        m.add(class.name()?, class)?;
    }
    Ok(())
}

fn raise(py: Python<'_>, pick: impl FnOnce(&Classes) -> &Py<PyType>, msg: String) -> PyErr {
    match classes(py) {
        Ok(c) => PyErr::from_type(pick(c).bind(py).clone(), msg),
        Err(e) => e,
    }
}

/// Converts an env-core error into the matching Python exception.
pub fn to_py(py: Python<'_>, err: Error) -> PyErr {
    let msg = match &err {
        Error::WrongLength {
            name,
            got,
            expected,
        } => format!("{name} must have shape ({expected},), got ({got},)"),
        Error::NonFinite { name, index } => {
            format!("{name} must be finite, got a NaN or inf at index {index}")
        }
        other => other.to_string(),
    };
    match err {
        Error::InvalidModel { .. } => raise(py, |c| &c.invalid_model, msg),
        Error::WrongLength { .. } | Error::NonFinite { .. } => raise(py, |c| &c.invalid_input, msg),
        Error::JointOutOfRange { .. } => raise(py, |c| &c.joint_limit, msg),
        Error::InvalidOption { .. } => raise(py, |c| &c.invalid_option, msg),
        Error::InvalidState(_) => raise(py, |c| &c.invalid_state, msg),
        Error::InvalidCall(_) => raise(py, |c| &c.invalid_call, msg),
        Error::Diverged(_) => raise(py, |c| &c.diverged, msg),
        _ => raise(py, |c| &c.base, msg),
    }
}

/// An argument of the wrong shape (a binding-level check: shapes are a NumPy notion).
pub fn shape_error(py: Python<'_>, name: &str, expected: &[usize], got: &[usize]) -> PyErr {
    raise(
        py,
        |c| &c.invalid_input,
        format!(
            "{name} must have shape {}, got {}",
            shape(expected),
            shape(got)
        ),
    )
}

/// An argument that NumPy cannot turn into a float64 array.
pub fn conversion_error(py: Python<'_>, name: &str, expected: &[usize], cause: PyErr) -> PyErr {
    let err = raise(
        py,
        |c| &c.invalid_input,
        format!(
            "{name} must be a float array-like of shape {}: {}",
            shape(expected),
            cause.value(py)
        ),
    );
    err.set_cause(py, Some(cause));
    err
}

/// `(7,)`, `(4, 4)`, `()` — NumPy's way of writing a shape.
fn shape(dims: &[usize]) -> String {
    match dims {
        [] => "()".to_string(),
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = dims.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

/// Runs `f` with the GIL released and turns a panic into [`InternalError`](self) instead of letting
/// it unwind into Python. Every call into env-core goes through here.
pub fn detach_guarded<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    F: FnOnce() -> T + Send,
    T: Send,
{
    match py.detach(move || catch_unwind(AssertUnwindSafe(f))) {
        Ok(value) => Ok(value),
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(raise(
                py,
                |c| &c.internal,
                format!("internal error in srl_gym (please report): {what}"),
            ))
        }
    }
}

/// A preallocated output buffer that cannot be written (borrowed elsewhere, or made non-contiguous).
fn busy(py: Python<'_>, name: &str, cause: impl std::fmt::Display) -> PyErr {
    raise(
        py,
        |c| &c.invalid_call,
        format!("cannot write the {name}: {cause} (is a view of it still being written?)"),
    )
}

/// `result.py_err(py)?`: an env-core result as a Python one (the error through [`to_py`]).
pub trait IntoPyResult<T> {
    /// The value, or the env-core error as the matching Python exception.
    fn py_err(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, Error> {
    fn py_err(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}

/// `array.try_readwrite().or_busy(py, "obs buffer")?`: a failed borrow of a preallocated output
/// buffer as `InvalidCallError` naming the buffer.
pub trait OrBusy<T> {
    /// The value, or `InvalidCallError` "cannot write the `name`: cause".
    fn or_busy(self, py: Python<'_>, name: &str) -> PyResult<T>;
}

impl<T, E: std::fmt::Display> OrBusy<T> for Result<T, E> {
    fn or_busy(self, py: Python<'_>, name: &str) -> PyResult<T> {
        self.map_err(|e| busy(py, name, e))
    }
}

//! [`Shared`]: an env-core object owned by a Python object, used only with the GIL released.
//!
//! Every bound class keeps its core object behind one of these, so each call reads the same:
//! release the GIL → take the lock → run env-core (panics become `InternalError`) → convert its error.

use std::sync::{Mutex, PoisonError};

use pyo3::prelude::*;

use crate::errors::{self, IntoPyResult};

/// A core object behind a mutex. The lock is taken only with the GIL released, so calls from several
/// Python threads neither deadlock nor hold up the interpreter; a panic inside does not poison it for
/// later calls (the panic itself surfaces as `InternalError`).
pub struct Shared<S>(Mutex<S>);

impl<S: Send> Shared<S> {
    /// Wraps `value`.
    pub fn new(value: S) -> Self {
        Self(Mutex::new(value))
    }

    /// Runs `f` on the object with the GIL released.
    pub fn run<T, F>(&self, py: Python<'_>, f: F) -> PyResult<T>
    where
        F: FnOnce(&mut S) -> T + Send,
        T: Send,
    {
        let lock = &self.0;
        errors::detach_guarded(py, move || {
            f(&mut lock.lock().unwrap_or_else(PoisonError::into_inner))
        })
    }

    /// [`Shared::run`] for a fallible `f`: its env-core error becomes the matching Python exception.
    pub fn try_run<T, F>(&self, py: Python<'_>, f: F) -> PyResult<T>
    where
        F: FnOnce(&mut S) -> env_core::Result<T> + Send,
        T: Send,
    {
        self.run(py, f)?.py_err(py)
    }
}

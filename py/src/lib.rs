//! `srl_gym._core`: the thin PyO3 binding of `srl-env-core` (private; use the `srl_gym` package).
//!
//! One file per bound concept: [`gen3`] (the arm model and its rigid-body algorithms); [`spec`] (what
//! [`env`](mod@env) (one environment) and [`batch`] (N environments stepped in parallel) share: sizes, layout,
//! configuration); [`info`] (the keys of a step's info, declared once); [`render`] (frames and
//! cameras); [`expert`] (the expert, planning queries, the planner benchmark); [`constants`] (the
//! core's names and sizes as module attributes); [`shared`] (every call into env-core: GIL released,
//! lock taken, panics caught); [`errors`] maps every env-core error and any panic to the package's
//! exception classes; [`convert`] checks shapes and turns NumPy arrays into fixed-size Rust arrays
//! and back. No physics lives here.
#![warn(missing_docs)]

use pyo3::prelude::*;

pub mod batch;
pub mod constants;
pub mod convert;
pub mod env;
pub mod errors;
pub mod expert;
pub mod gen3;
pub mod info;
pub mod render;
pub mod shared;
pub mod spec;

/// The native module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    constants::register(m)?;
    m.add_class::<gen3::Gen3>()?;
    m.add_class::<spec::EnvSpec>()?;
    m.add_class::<env::Env>()?;
    m.add_class::<batch::BatchEnv>()?;
    m.add_class::<expert::Expert>()?;
    m.add_function(wrap_pyfunction!(expert::plan, m)?)?;
    m.add_function(wrap_pyfunction!(expert::is_valid, m)?)?;
    m.add_function(wrap_pyfunction!(expert::planner_benchmark, m)?)?;
    Ok(())
}

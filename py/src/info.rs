//! The keys of a step's `info`, declared once ([`INFO_FIELDS`]) and used for the single-env dict
//! ([`info_dict`]), the batch columns ([`info_columns`]) and the documented list
//! `srl_gym._core.INFO_FIELDS` that the vector and SB3 adapters and the docs read.
//!
//! Every key is present at `reset` and at every step; a value that is not defined is a documented
//! sentinel (`failure`/`error`: `""`, `tracking_error_yz`: [`UNDEFINED_TRACKING`]), never a missing key.
//! The sentinels compare equal to themselves (no NaN): Gymnasium's env checker compares infos with `==`.

use env_core::env::{RewardTerms, StepInfo};
use numpy::{Element, PyArray1, PyArrayMethods};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyString, PyTuple};

/// Number of reward terms (`RewardTerms::NAMES`).
const TERMS: usize = RewardTerms::NAMES.len();

/// How a field's value is read from a [`StepInfo`]; the variant fixes its dtype and shape.
#[derive(Clone, Copy)]
pub enum Read {
    /// A Python `int`; an `int64` column.
    Int(fn(&StepInfo) -> i64),
    /// A Python `bool`; a `bool` column.
    Bool(fn(&StepInfo) -> bool),
    /// A Python `float`; a `float64` column.
    Float(fn(&StepInfo) -> f64),
    /// A Python `str`; an object column of `str`.
    Str(for<'a> fn(&'a StepInfo) -> &'a str),
    /// A `(4, 3)` float64 array; an `(N, 4, 3)` column.
    Forces(fn(&StepInfo) -> [[f64; 3]; 4]),
    /// A dict `{term: float}` over `RewardTerms::NAMES`; a dict of `(N,)` float64 columns.
    Terms(fn(&StepInfo) -> [f64; TERMS]),
}

impl Read {
    /// The dtype of one value, as documented (`"int64"`, `"bool"`, `"float64"`, `"str"`, ...).
    pub fn dtype(self) -> &'static str {
        match self {
            Read::Int(_) => "int64",
            Read::Bool(_) => "bool",
            Read::Float(_) | Read::Forces(_) => "float64",
            Read::Str(_) => "str",
            Read::Terms(_) => "dict[str, float64]",
        }
    }

    /// The shape of one value (`()` for scalars and for the dict of scalars).
    pub fn shape(self) -> &'static [usize] {
        match self {
            Read::Forces(_) => &[4, 3],
            _ => &[],
        }
    }
}

/// One key of `info`.
pub struct InfoField {
    /// The key.
    pub name: &'static str,
    /// What it means, with units and sentinel.
    pub doc: &'static str,
    /// How to read it.
    pub read: Read,
}

/// Why the episode failed, `""` while it has not. The one place that turns a failure into its name.
fn failure_name(info: &StepInfo) -> &str {
    info.failure.map_or("", |f| f.as_str())
}

/// `tracking_error_yz` where it is not defined (outside stages 3–6, or the main gripper not holding).
/// A distance is never negative; NaN would be more natural but fails Gymnasium's `check_env`, whose
/// determinism check compares infos with `==`.
pub const UNDEFINED_TRACKING: f64 = -1.0;

/// The tracing error, or [`UNDEFINED_TRACKING`] where the core reports it as NaN (undefined).
fn tracking_error_yz(info: &StepInfo) -> f64 {
    if info.tracking_error_yz.is_nan() {
        UNDEFINED_TRACKING
    } else {
        info.tracking_error_yz
    }
}

/// Every key of `info`, in the order of the dict.
pub const INFO_FIELDS: [InfoField; 10] = [
    InfoField {
        name: "stage",
        doc: "current stage, 1..8",
        read: Read::Int(|i| i.stage.number() as i64),
    },
    InfoField {
        name: "stage_name",
        doc: "the stage's name (srl_gym._core.STAGE_NAMES)",
        read: Read::Str(|i| i.stage.name()),
    },
    InfoField {
        name: "is_success",
        doc: "whether the variant was completed",
        read: Read::Bool(|i| i.is_success),
    },
    InfoField {
        name: "cost",
        doc: "1.0 if a robot-human contact happened during the step, else 0.0 (0.0 at reset)",
        read: Read::Float(|i| i.cost),
    },
    InfoField {
        name: "min_human_distance",
        doc: "robot-human distance at the end of the step (m)",
        read: Read::Float(|i| i.min_human_distance),
    },
    InfoField {
        name: "tracking_error_yz",
        doc: "y-z distance of the main gripper from the carrying hand (m); -1.0 outside stages 3-6 or \
              while the main gripper does not hold the tube",
        read: Read::Float(tracking_error_yz),
    },
    InfoField {
        name: "grasp_forces",
        doc: "force on the tube from the right hand, left hand, main gripper, secondary gripper \
              (N, world; zero for a holder that does not hold)",
        read: Read::Forces(|i| i.grasp_forces),
    },
    InfoField {
        name: "reward_terms",
        doc: "the weighted reward terms (srl_gym._core.REWARD_TERMS), summing to the reward; \
              all 0.0 at reset",
        read: Read::Terms(|i| i.reward_terms.values()),
    },
    InfoField {
        name: "failure",
        doc: "why the episode failed (human_contact, tube_dropped, main_grasp_lost, tracing_lost, \
              secondary_grasp_lost, diverged); \"\" while it has not",
        read: Read::Str(failure_name),
    },
    InfoField {
        name: "error",
        doc: "the diverged simulation's message; \"\" unless failure is \"diverged\"",
        read: Read::Str(|i| i.error.as_deref().unwrap_or("")),
    },
];

/// The field keys and the reward-term keys, interned once per process.
struct Keys {
    fields: Vec<Py<PyString>>,
    terms: Vec<Py<PyString>>,
    /// `_key` for every field and term key, the vector form's masks.
    masks: Vec<(Py<PyString>, Py<PyString>)>,
}

fn keys(py: Python<'_>) -> &'static Keys {
    static KEYS: PyOnceLock<Keys> = PyOnceLock::new();
    KEYS.get_or_init(py, || {
        let names = INFO_FIELDS.iter().map(|f| f.name).chain(RewardTerms::NAMES);
        Keys {
            fields: INFO_FIELDS
                .iter()
                .map(|f| PyString::intern(py, f.name).unbind())
                .collect(),
            terms: RewardTerms::NAMES
                .iter()
                .map(|n| PyString::intern(py, n).unbind())
                .collect(),
            masks: names
                .map(|n| {
                    let key = PyString::intern(py, n).unbind();
                    (key, PyString::intern(py, &format!("_{n}")).unbind())
                })
                .collect(),
        }
    })
}

/// `{term: value}` with one value (or column) per reward term.
fn terms_dict<'py, V>(
    py: Python<'py>,
    values: impl IntoIterator<Item = V>,
) -> PyResult<Bound<'py, PyDict>>
where
    V: IntoPyObject<'py>,
{
    let d = PyDict::new(py);
    for (key, value) in keys(py).terms.iter().zip(values) {
        d.set_item(key.bind(py), value)?;
    }
    Ok(d)
}

/// The info as the single env's dict (every key of [`INFO_FIELDS`]).
pub fn info_dict<'py>(py: Python<'py>, info: &StepInfo) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (field, key) in INFO_FIELDS.iter().zip(&keys(py).fields) {
        let key = key.bind(py);
        match field.read {
            Read::Int(f) => d.set_item(key, f(info))?,
            Read::Bool(f) => d.set_item(key, f(info))?,
            Read::Float(f) => d.set_item(key, f(info))?,
            Read::Str(f) => d.set_item(key, f(info))?,
            Read::Forces(f) => {
                let forces = f(info);
                let array = PyArray1::from_slice(py, forces.as_flattened()).reshape([4, 3])?;
                d.set_item(key, array)?
            }
            Read::Terms(f) => d.set_item(key, terms_dict(py, f(info))?)?,
        }
    }
    Ok(d)
}

/// The infos of N envs as columns: `{key: (N, ...) array}` (str keys as object arrays, `reward_terms`
/// as a dict of `(N,)` arrays). With `masks`, every key (nested ones included) has a `_key` beside it:
/// an all-`True` `(N,)` bool array (Gymnasium's vector form, where every env has an info). The masks of
/// one call are one read-only array: 18 arrays cost ~2 µs a call, a fifth of the vector env's own time
/// at N = 1, and read-only, a write meant for one key raises instead of changing them all.
pub fn info_columns<'py>(
    py: Python<'py>,
    infos: &[StepInfo],
    masks: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let n = infos.len();
    let keys = keys(py);
    let d = PyDict::new(py);
    // `from_slice` copies into NumPy's own memory: cheaper than wrapping a Rust allocation.
    let mask = masks.then(|| {
        let all_true = PyArray1::from_slice(py, &vec![true; n]);
        drop(all_true.readwrite().make_nonwriteable());
        all_true
    });
    let set =
        |d: &Bound<'py, PyDict>, key: &Py<PyString>, value: Bound<'py, PyAny>| -> PyResult<()> {
            d.set_item(key.bind(py), value)?;
            if let Some(mask) = &mask {
                let (_, mask_key) = keys
                    .masks
                    .iter()
                    .find(|(k, _)| k.is(key))
                    .ok_or_else(|| PyKeyError::new_err(key.clone_ref(py)))?;
                d.set_item(mask_key.bind(py), mask)?;
            }
            Ok(())
        };
    for (field, key) in INFO_FIELDS.iter().zip(&keys.fields) {
        let value = match field.read {
            Read::Int(f) => column(py, infos.iter().map(f)),
            Read::Bool(f) => column(py, infos.iter().map(f)),
            Read::Float(f) => column(py, infos.iter().map(f)),
            Read::Str(f) => {
                // The values repeat (stage names, "" while nothing failed): one str object per value.
                let mut made: Vec<(&str, Py<PyAny>)> = Vec::new();
                let strings = infos
                    .iter()
                    .map(|i| {
                        let text = f(i);
                        if let Some((_, s)) = made.iter().find(|(t, _)| *t == text) {
                            return s.clone_ref(py);
                        }
                        let s = PyString::new(py, text).into_any().unbind();
                        made.push((text, s.clone_ref(py)));
                        s
                    })
                    .collect::<Vec<Py<PyAny>>>();
                PyArray1::from_vec(py, strings).into_any()
            }
            Read::Forces(f) => {
                let flat: Vec<f64> = infos
                    .iter()
                    .flat_map(|i| f(i).into_iter().flatten())
                    .collect();
                PyArray1::from_slice(py, &flat)
                    .reshape([n, 4, 3])?
                    .into_any()
            }
            Read::Terms(f) => {
                let all: Vec<_> = infos.iter().map(f).collect();
                let terms = PyDict::new(py);
                for (t, term_key) in keys.terms.iter().enumerate() {
                    set(&terms, term_key, column(py, all.iter().map(|v| v[t])))?;
                }
                terms.into_any()
            }
        };
        set(&d, key, value)?;
    }
    Ok(d)
}

/// An `(N,)` array of `values`.
fn column<'py, T: Element>(py: Python<'py>, values: impl Iterator<Item = T>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, &values.collect::<Vec<T>>()).into_any()
}

/// `((name, dtype, shape, doc), ...)` of [`INFO_FIELDS`], the module attribute `INFO_FIELDS`.
pub fn fields_tuple(py: Python<'_>) -> PyResult<Bound<'_, PyTuple>> {
    let rows = INFO_FIELDS
        .iter()
        .map(|f| {
            let shape = PyTuple::new(py, f.read.shape())?;
            PyTuple::new(
                py,
                [
                    f.name.into_pyobject(py)?.into_any(),
                    f.read.dtype().into_pyobject(py)?.into_any(),
                    shape.into_any(),
                    f.doc.into_pyobject(py)?.into_any(),
                ],
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, rows)
}

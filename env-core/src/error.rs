//! The crate's error type: one enum whose variants carry the offending data.

use thiserror::Error as ThisError;

/// Result alias used across the crate.
pub type Result<T> = std::result::Result<T, Error>;

/// Everything that can go wrong in env-core. Mapped to Python exceptions in one place (`py/src/errors.rs`).
#[derive(Debug, Clone, PartialEq, ThisError)]
#[non_exhaustive]
pub enum Error {
    /// A model data file could not be parsed or failed validation.
    #[error("invalid model file: field `{field}`: {reason}")]
    InvalidModel {
        /// Dotted path of the offending field, e.g. `joints[3].axis`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// An input array has the wrong length.
    #[error("`{name}` has length {got}, expected {expected}")]
    WrongLength {
        /// Argument name.
        name: &'static str,
        /// Length received.
        got: usize,
        /// Length required.
        expected: usize,
    },
    /// An input contains NaN or infinity.
    #[error("`{name}` contains a non-finite value at index {index}")]
    NonFinite {
        /// Argument name.
        name: &'static str,
        /// First offending index.
        index: usize,
    },
    /// A joint value lies outside its limits.
    #[error("joint {joint} = {value} is outside [{lower}, {upper}]")]
    JointOutOfRange {
        /// Joint index (0-based).
        joint: usize,
        /// Value received.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// An option or keyword has a value that is not allowed.
    #[error("invalid value for `{name}`: {value}; allowed: {allowed}")]
    InvalidOption {
        /// Option name.
        name: String,
        /// Value received, formatted.
        value: String,
        /// Human-readable list or range of allowed values.
        allowed: String,
    },
    /// The simulation state became invalid (NaN, explosion).
    #[error("simulation diverged: {0}")]
    Diverged(String),
    /// An operation was called in a state where it is not allowed (e.g. `step` after the episode ended).
    #[error("invalid call: {0}")]
    InvalidCall(String),
    /// A serialized state could not be parsed or does not match the model.
    #[error("invalid state: {0}")]
    InvalidState(String),
}

/// Checks that `values` has `expected` entries, all finite.
pub fn check_finite(name: &'static str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(Error::WrongLength {
            name,
            got: values.len(),
            expected,
        });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFinite { name, index }),
        None => Ok(()),
    }
}

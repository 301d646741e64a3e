//! The configuration space: per-dimension joint bounds, validated once, and the checks every planner input
//! goes through (length, finiteness, inside the bounds).

use crate::error::{check_finite, Error, Result};

/// An axis-aligned box of configurations `lower[i] < q[i] < upper[i]` (radians for revolute joints).
///
/// The planners know nothing of robots: a 14-D `Space` is simply the two Gen3 arms' joint limits
/// concatenated (left arm first, by the caller's convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    lower: Vec<f64>,
    upper: Vec<f64>,
}

impl Space {
    /// Builds a space from its bounds.
    ///
    /// # Arguments
    /// * `lower`, `upper` – per-dimension bounds `(dim)`, finite, `lower[i] < upper[i]`.
    ///
    /// # Returns
    /// The space, or [`Error::WrongLength`] (lengths differ or are zero), [`Error::NonFinite`], or
    /// [`Error::InvalidOption`] naming the first dimension where `lower >= upper`.
    ///
    /// # Example
    /// ```
    /// use env_core::planning::Space;
    /// let space = Space::new(&[-1.0, -2.0], &[1.0, 2.0]).unwrap();
    /// assert_eq!(space.dim(), 2);
    /// assert!(Space::new(&[0.0], &[0.0]).is_err());
    /// ```
    pub fn new(lower: &[f64], upper: &[f64]) -> Result<Self> {
        if lower.is_empty() {
            return Err(Error::WrongLength {
                name: "lower",
                got: 0,
                expected: 1,
            });
        }
        check_finite("lower", lower, lower.len())?;
        check_finite("upper", upper, lower.len())?;
        if let Some(i) = (0..lower.len()).find(|&i| lower[i] >= upper[i]) {
            return Err(Error::InvalidOption {
                name: format!("lower[{i}]/upper[{i}]"),
                value: format!("{} / {}", lower[i], upper[i]),
                allowed: "lower < upper".into(),
            });
        }
        Ok(Self {
            lower: lower.to_vec(),
            upper: upper.to_vec(),
        })
    }

    /// Number of dimensions (joints).
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Lower bounds `(dim)`.
    pub fn lower(&self) -> &[f64] {
        &self.lower
    }

    /// Upper bounds `(dim)`.
    pub fn upper(&self) -> &[f64] {
        &self.upper
    }

    /// Checks that `q` has `dim` finite entries inside the bounds (bounds included).
    ///
    /// # Returns
    /// `Ok(())`, or [`Error::WrongLength`], [`Error::NonFinite`] or [`Error::JointOutOfRange`] for the first
    /// offending joint; `name` is the argument name used in the message.
    pub fn check(&self, name: &'static str, q: &[f64]) -> Result<()> {
        check_finite(name, q, self.dim())?;
        for (joint, ((&value, &lower), &upper)) in
            q.iter().zip(&self.lower).zip(&self.upper).enumerate()
        {
            if value < lower || value > upper {
                return Err(Error::JointOutOfRange {
                    joint,
                    value,
                    lower,
                    upper,
                });
            }
        }
        Ok(())
    }
}

//! Options and result of the IK solver.

use crate::model::NQ;

/// Settings of [`solve_ik`](super::solve_ik). Angles in rad, lengths in m.
///
/// The defaults solve random reachable Gen3 poses (near-limit ones included) in a few tens of
/// iterations with ≥ 99.5 % success.
#[derive(Debug, Clone, PartialEq)]
pub struct IkOptions {
    /// Most damped least-squares iterations per attempt (the warm start and each restart).
    pub max_iterations: usize,
    /// Random restarts after the warm start fails; the solve makes at most `1 + max_restarts`
    /// attempts.
    pub max_restarts: usize,
    /// Damping floor λ₀: the damping of each step is `λ² = λ₀² + E`, with `E = ½‖W e‖²` the
    /// current weighted task error (adaptive Levenberg–Marquardt, Sugihara 2011). Keeps steps bounded
    /// near singularities while the iteration stays Gauss–Newton fast near a solution.
    pub damping: f64,
    /// Success: position error of the tool centre point at most this (m).
    pub position_tolerance: f64,
    /// Success: orientation error (angle of `target · current⁻¹`) at most this (rad).
    pub orientation_tolerance: f64,
    /// An attempt stops early once the position error is below this (m). Well below
    /// `position_tolerance`, so a solution reported as successful is robustly inside it.
    pub convergence_position_tolerance: f64,
    /// An attempt stops early once the orientation error is below this (rad) as well.
    pub convergence_orientation_tolerance: f64,
    /// Largest change of any joint in one step (rad); a longer step is scaled down as a whole.
    pub max_step: f64,
    /// Null-space step (rad per iteration) that pushes a limited joint away from a limit it is within
    /// `limit_margin` of; it grows linearly from 0 at the margin to this value at the limit. It moves the
    /// arm along its self-motion (the 7th DoF) and leaves the tool pose unchanged to first order.
    /// It is scaled by `min(1, ‖W e‖ / null_space_error_scale)`, so it fades out as the task converges
    /// (it cannot then hold the error above the convergence tolerances, and a warm-started solve of a
    /// nearby target stays near its seed). 0 disables it.
    pub null_space_gain: f64,
    /// Weighted task error (m) at and above which the null-space push acts at full `null_space_gain`.
    pub null_space_error_scale: f64,
    /// Distance to a joint limit (rad) below which the null-space term acts. Joints farther from
    /// their limits are left where the task puts them (no drift of warm-started solves).
    pub limit_margin: f64,
    /// Weight of the orientation error (m per rad) relative to the position error in the step.
    pub orientation_weight: f64,
    /// Solve for the position only: the orientation takes no part in the step nor in success
    /// (`orientation_error` is still reported).
    pub position_only: bool,
    /// An attempt is abandoned when its error has not fallen by 1 % for this many iterations.
    pub stall_iterations: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            max_restarts: 20,
            damping: 1e-3,
            position_tolerance: 1e-3,
            orientation_tolerance: 0.01,
            convergence_position_tolerance: 1e-6,
            convergence_orientation_tolerance: 1e-5,
            max_step: 0.5,
            null_space_gain: 0.2,
            null_space_error_scale: 0.05,
            limit_margin: 0.3,
            orientation_weight: 0.5,
            position_only: false,
            stall_iterations: 12,
        }
    }
}

/// Outcome of [`solve_ik`](super::solve_ik).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkResult {
    /// The solution (on failure, the best configuration found over all attempts). Always within the
    /// joint limits; continuous joints wrapped into (−π, π].
    pub q: [f64; NQ],
    /// Whether `q` reaches the target within the tolerances of the options.
    pub success: bool,
    /// Distance between the tool centre point at `q` and the target position (m).
    pub position_error: f64,
    /// Angle of the rotation `target · current⁻¹` at `q` (rad).
    pub orientation_error: f64,
    /// Damped least-squares steps taken, all attempts together.
    pub iterations: usize,
    /// Random restarts used (0: the warm start succeeded).
    pub restarts: usize,
}

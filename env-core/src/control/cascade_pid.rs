//! The study's cascade PID (its Equations 1–5), one independent loop pair per joint.
//!
//! Source: the original SRL study (MSc project; see docs/gen3.md), Equations 1–5. Per joint, at
//! step `k` with period `dt`:
//!
//! 1. measured velocity from position differences: `v_k = (q_k − q_{k−1}) / dt`;
//! 2. position loop, PID on `e_p = q_target − q`, gives the velocity command
//!    `v_cmd = kp_pos·e_p + ki_pos·I_p + kd_pos·D_p + qd_ff` (`qd_ff`: optional trajectory velocity);
//! 3. velocity loop, PID on `e_v = v_cmd − v`, gives the torque
//!    `τ = kp_vel·e_v + ki_vel·I_v + kd_vel·D_v + τ_ff`;
//! 4. integrals as running sums `I_k = clamp(I_{k−1} + e_k·dt, ±integral_limit)` — the clamp on the sum
//!    itself is the anti-windup;
//! 5. derivatives of the *errors* through a first-order low-pass filter with coefficient `K_f`:
//!    `D_k = K_f·D_{k−1} + (1 − K_f)·(e_k − e_{k−1}) / dt`. Convention: `K_f` weighs the *previous*
//!    filtered value, so `K_f = 0` is the raw difference quotient and `K_f → 1` filters harder (time
//!    constant `−dt / ln K_f`, 19 ms for `K_f = 0.9` at 500 Hz).
//!
//! Then `τ` is saturated at `±tau_limit`. `τ_ff` is an addition to the study (documented as such): the
//! caller may pass e.g. the gravity torque from RNEA. On the first call after [`CascadePidState::reset`]
//! (or construction) there is no previous sample: `v = 0` and both error differences are 0.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::model::NQ;

/// Per-joint gains of the cascade (every field has one entry per joint).
///
/// Units: `kp_pos` 1/s, `ki_pos` 1/s², `kd_pos` dimensionless (rad/s per rad/s of error rate);
/// `kp_vel` N·m·s/rad, `ki_vel` N·m/rad, `kd_vel` N·m·s²/rad; `k_f` dimensionless in `[0, 1)`;
/// `integral_limit_pos` rad·s (bound on `Σ e_p·dt`), `integral_limit_vel` rad (bound on `Σ e_v·dt`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CascadePidGains {
    /// Position-loop proportional gain, 1/s.
    pub kp_pos: Vec<f64>,
    /// Position-loop integral gain, 1/s².
    pub ki_pos: Vec<f64>,
    /// Position-loop derivative gain, dimensionless.
    pub kd_pos: Vec<f64>,
    /// Velocity-loop proportional gain, N·m·s/rad.
    pub kp_vel: Vec<f64>,
    /// Velocity-loop integral gain, N·m/rad.
    pub ki_vel: Vec<f64>,
    /// Velocity-loop derivative gain, N·m·s²/rad.
    pub kd_vel: Vec<f64>,
    /// Derivative low-pass coefficient `K_f` in `[0, 1)` (weight of the previous filtered value).
    pub k_f: Vec<f64>,
    /// Anti-windup bound on the position-loop integral `|Σ e_p·dt|`, rad·s.
    pub integral_limit_pos: Vec<f64>,
    /// Anti-windup bound on the velocity-loop integral `|Σ e_v·dt|`, rad.
    pub integral_limit_vel: Vec<f64>,
}

impl CascadePidGains {
    /// The environment's gains for a Kinova Gen3 at 500 Hz (physics `dt` = 0.002 s), tuned on the
    /// closed-loop tracing task; also the expert's:
    /// - position loop: `kp_pos` 25 1/s (a 40 ms time constant), `ki_pos` 2 1/s² with
    ///   `integral_limit_pos` 0.1 rad·s, no derivative;
    /// - velocity loop: `kp_vel` 60 N·m·s/rad and `ki_vel` 20 N·m/rad on the large actuators J1–J4,
    ///   12 and 4 on the small J5–J7; no derivative; `integral_limit_vel` 0.5 rad;
    /// - derivative filter `k_f` 0.9 (19 ms).
    ///
    /// Stability of the discrete velocity loop needs roughly `kp_vel·dt / J_eff < 1`, `J_eff` the
    /// joint's inertia plus armature: J1–J4 need `J_eff` > 0.12 kg·m², J5–J7 > 0.024 kg·m².
    pub fn gen3_500hz() -> Self {
        let all = |v: f64| vec![v; NQ];
        // J1–J4 are the Gen3's large actuators, J5–J7 its small ones.
        let large_small = |large: f64, small: f64| -> Vec<f64> {
            (0..NQ).map(|j| if j < 4 { large } else { small }).collect()
        };
        Self {
            kp_pos: all(25.0),
            ki_pos: all(2.0),
            kd_pos: all(0.0),
            kp_vel: large_small(60.0, 12.0),
            ki_vel: large_small(20.0, 4.0),
            kd_vel: all(0.0),
            k_f: all(0.9),
            integral_limit_pos: all(0.1),
            integral_limit_vel: all(0.5),
        }
    }

    /// The same gains on every one of `n_joints` joints.
    #[allow(clippy::too_many_arguments)]
    pub fn uniform(
        n_joints: usize,
        kp_pos: f64,
        ki_pos: f64,
        kd_pos: f64,
        kp_vel: f64,
        ki_vel: f64,
        kd_vel: f64,
        k_f: f64,
        integral_limit_pos: f64,
        integral_limit_vel: f64,
    ) -> Self {
        Self {
            kp_pos: vec![kp_pos; n_joints],
            ki_pos: vec![ki_pos; n_joints],
            kd_pos: vec![kd_pos; n_joints],
            kp_vel: vec![kp_vel; n_joints],
            ki_vel: vec![ki_vel; n_joints],
            kd_vel: vec![kd_vel; n_joints],
            k_f: vec![k_f; n_joints],
            integral_limit_pos: vec![integral_limit_pos; n_joints],
            integral_limit_vel: vec![integral_limit_vel; n_joints],
        }
    }

    /// Number of joints (length of `kp_pos`).
    pub fn n_joints(&self) -> usize {
        self.kp_pos.len()
    }

    /// Checks that every field has `n_joints()` finite entries, `k_f` in `[0, 1)` and non-negative
    /// integral limits.
    ///
    /// # Errors
    /// [`Error::WrongLength`], [`Error::NonFinite`] or [`Error::InvalidOption`].
    pub fn validate(&self) -> Result<()> {
        let n = self.n_joints();
        for (name, values) in self.fields() {
            crate::error::check_finite(name, values, n)?;
        }
        if let Some(k) = self.k_f.iter().find(|k| !(0.0..1.0).contains(*k)) {
            return Err(Error::InvalidOption {
                name: "k_f".into(),
                value: k.to_string(),
                allowed: "[0, 1)".into(),
            });
        }
        let limits = self
            .integral_limit_pos
            .iter()
            .chain(&self.integral_limit_vel);
        if let Some(l) = limits.copied().find(|l| *l < 0.0) {
            return Err(Error::InvalidOption {
                name: "integral_limit".into(),
                value: l.to_string(),
                allowed: ">= 0".into(),
            });
        }
        Ok(())
    }

    /// Checks only that every field has `n` entries (cheap, done on every [`cascade_pid`] call).
    fn check_lengths(&self, n: usize) -> Result<()> {
        match self.fields().into_iter().find(|(_, v)| v.len() != n) {
            Some((name, v)) => Err(Error::WrongLength {
                name,
                got: v.len(),
                expected: n,
            }),
            None => Ok(()),
        }
    }

    fn fields(&self) -> [(&'static str, &[f64]); 9] {
        [
            ("kp_pos", &self.kp_pos),
            ("ki_pos", &self.ki_pos),
            ("kd_pos", &self.kd_pos),
            ("kp_vel", &self.kp_vel),
            ("ki_vel", &self.ki_vel),
            ("kd_vel", &self.kd_vel),
            ("k_f", &self.k_f),
            ("integral_limit_pos", &self.integral_limit_pos),
            ("integral_limit_vel", &self.integral_limit_vel),
        ]
    }
}

/// Controller memory of the cascade, one entry per joint; serialisable (the environment snapshots it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CascadePidState {
    /// Previous measured position `q_{k−1}`, rad.
    pub q_prev: Vec<f64>,
    /// Previous position error `e_{p,k−1}`, rad.
    pub err_pos_prev: Vec<f64>,
    /// Previous velocity error `e_{v,k−1}`, rad/s.
    pub err_vel_prev: Vec<f64>,
    /// Position-loop integral `Σ e_p·dt`, rad·s.
    pub integral_pos: Vec<f64>,
    /// Velocity-loop integral `Σ e_v·dt`, rad.
    pub integral_vel: Vec<f64>,
    /// Filtered derivative of the position error, rad/s.
    pub deriv_pos: Vec<f64>,
    /// Filtered derivative of the velocity error, rad/s².
    pub deriv_vel: Vec<f64>,
    /// Measured velocity of the last call `v_k`, rad/s (output, for logging).
    pub velocity: Vec<f64>,
    /// Velocity command of the last call `v_cmd`, rad/s (output, for logging).
    pub velocity_command: Vec<f64>,
    /// True until the first call after a reset: no previous sample yet.
    pub first: bool,
}

impl CascadePidState {
    /// Fresh state for `n_joints` joints (all zeros, first call pending).
    pub fn new(n_joints: usize) -> Self {
        let z = vec![0.0; n_joints];
        Self {
            q_prev: z.clone(),
            err_pos_prev: z.clone(),
            err_vel_prev: z.clone(),
            integral_pos: z.clone(),
            integral_vel: z.clone(),
            deriv_pos: z.clone(),
            deriv_vel: z.clone(),
            velocity: z.clone(),
            velocity_command: z,
            first: true,
        }
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        self.q_prev.len()
    }

    /// Checks that every buffer has `n_joints()` entries (a deserialised state may not).
    ///
    /// # Errors
    /// [`Error::InvalidState`] naming the first mis-sized buffer.
    pub fn check(&self) -> Result<()> {
        let n = self.n_joints();
        let buffers: [(&str, &[f64]); 8] = [
            ("err_pos_prev", &self.err_pos_prev),
            ("err_vel_prev", &self.err_vel_prev),
            ("integral_pos", &self.integral_pos),
            ("integral_vel", &self.integral_vel),
            ("deriv_pos", &self.deriv_pos),
            ("deriv_vel", &self.deriv_vel),
            ("velocity", &self.velocity),
            ("velocity_command", &self.velocity_command),
        ];
        match buffers.iter().find(|(_, b)| b.len() != n) {
            Some((name, b)) => Err(Error::InvalidState(format!(
                "cascade PID state: `{name}` has {} entries, `q_prev` {n}",
                b.len()
            ))),
            None => Ok(()),
        }
    }

    /// Clears integrals, filters and errors and sets the previous position to `q` (the next call then
    /// measures `v = 0`). Allocation-free.
    ///
    /// # Errors
    /// [`Error::WrongLength`] or [`Error::NonFinite`] for a bad `q`.
    pub fn reset(&mut self, q: &[f64]) -> Result<()> {
        crate::error::check_finite("q", q, self.n_joints())?;
        self.q_prev.copy_from_slice(q);
        for v in [
            &mut self.err_pos_prev,
            &mut self.err_vel_prev,
            &mut self.integral_pos,
            &mut self.integral_vel,
            &mut self.deriv_pos,
            &mut self.deriv_vel,
            &mut self.velocity,
            &mut self.velocity_command,
        ] {
            v.fill(0.0);
        }
        self.first = true;
        Ok(())
    }
}

/// One step of the cascade PID for every joint (Equations 1–5 of the study, see the module docs);
/// writes the saturated torque into `tau_out`. Allocation-free.
///
/// # Arguments
/// * `gains`, `state` — sized for `n` joints (`state` is updated);
/// * `q_target` — position targets, rad (`n`);
/// * `qd_ff` — optional velocity feed-forward added to the velocity command, rad/s (`n`);
/// * `q_measured` — measured positions, rad (`n`);
/// * `dt` — controller period, s (> 0);
/// * `tau_ff` — optional feed-forward torque added before saturation, N·m (`n`), e.g. gravity from RNEA;
/// * `tau_limit` — symmetric torque limits, N·m (`n`, ≥ 0);
/// * `tau_out` — output torques, N·m (`n`).
///
/// # Errors
/// [`Error::WrongLength`] for a mis-sized slice or gain vector, [`Error::NonFinite`] for a non-finite
/// input, [`Error::InvalidOption`] for a bad `dt`, [`Error::InvalidState`] for a mis-sized state. On
/// error nothing is changed. (Gain values are not re-checked here: see [`CascadePidGains::validate`].)
///
/// # Example
/// ```
/// use env_core::control::{cascade_pid, CascadePidGains, CascadePidState};
/// let gains = CascadePidGains::uniform(1, 20.0, 0.0, 0.0, 40.0, 0.0, 0.0, 0.0, 0.0, 0.0);
/// let mut state = CascadePidState::new(1);
/// let mut tau = [0.0];
/// cascade_pid(&gains, &mut state, &[0.1], None, &[0.0], 0.002, None, &[39.0], &mut tau).unwrap();
/// assert!((tau[0] - 39.0).abs() < 1e-12); // 40 · (20 · 0.1 − 0) = 80, saturated at 39
/// ```
#[allow(clippy::too_many_arguments)]
pub fn cascade_pid(
    gains: &CascadePidGains,
    state: &mut CascadePidState,
    q_target: &[f64],
    qd_ff: Option<&[f64]>,
    q_measured: &[f64],
    dt: f64,
    tau_ff: Option<&[f64]>,
    tau_limit: &[f64],
    tau_out: &mut [f64],
) -> Result<()> {
    // Entry checks.
    state.check()?;
    let n = state.n_joints();
    let len = |name: &'static str, got: usize| -> Result<()> {
        if got == n {
            Ok(())
        } else {
            Err(Error::WrongLength {
                name,
                got,
                expected: n,
            })
        }
    };
    gains.check_lengths(n)?;
    crate::error::check_finite("q_target", q_target, n)?;
    crate::error::check_finite("q_measured", q_measured, n)?;
    if let Some(v) = qd_ff {
        crate::error::check_finite("qd_ff", v, n)?;
    }
    if let Some(t) = tau_ff {
        crate::error::check_finite("tau_ff", t, n)?;
    }
    len("tau_limit", tau_limit.len())?;
    len("tau_out", tau_out.len())?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::InvalidOption {
            name: "dt".into(),
            value: dt.to_string(),
            allowed: "finite and > 0".into(),
        });
    }
    cascade_pid_unchecked(
        gains, state, q_target, qd_ff, q_measured, dt, tau_ff, tau_limit, tau_out,
    );
    Ok(())
}

/// [`cascade_pid`] without its entry checks, for the physics step, whose inputs are the simulator's
/// own fixed-size, finite buffers (checked once per step by the divergence test). Lengths must be
/// equal and `dt` finite and positive; nothing is validated here.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn cascade_pid_unchecked(
    gains: &CascadePidGains,
    state: &mut CascadePidState,
    q_target: &[f64],
    qd_ff: Option<&[f64]>,
    q_measured: &[f64],
    dt: f64,
    tau_ff: Option<&[f64]>,
    tau_limit: &[f64],
    tau_out: &mut [f64],
) {
    let n = q_target.len();
    let first = state.first;
    for j in 0..n {
        // (1) Measured velocity from position differences.
        let q = q_measured[j];
        let v = if first {
            0.0
        } else {
            (q - state.q_prev[j]) / dt
        };

        // (2) Position loop → velocity command.
        let e_p = q_target[j] - q;
        let i_p = pid_integral(state.integral_pos[j], e_p, dt, gains.integral_limit_pos[j]);
        let de_p = if first {
            0.0
        } else {
            (e_p - state.err_pos_prev[j]) / dt
        };
        let d_p = low_pass(state.deriv_pos[j], de_p, gains.k_f[j]);
        let v_ff = qd_ff.map_or(0.0, |ff| ff[j]);
        let v_cmd = gains.kp_pos[j] * e_p + gains.ki_pos[j] * i_p + gains.kd_pos[j] * d_p + v_ff;

        // (3) Velocity loop → torque.
        let e_v = v_cmd - v;
        let i_v = pid_integral(state.integral_vel[j], e_v, dt, gains.integral_limit_vel[j]);
        let de_v = if first {
            0.0
        } else {
            (e_v - state.err_vel_prev[j]) / dt
        };
        let d_v = low_pass(state.deriv_vel[j], de_v, gains.k_f[j]);
        let t_ff = tau_ff.map_or(0.0, |ff| ff[j]);
        let tau = gains.kp_vel[j] * e_v + gains.ki_vel[j] * i_v + gains.kd_vel[j] * d_v + t_ff;

        // Saturation.
        let limit = tau_limit[j].abs();
        tau_out[j] = tau.clamp(-limit, limit);

        // Memory.
        state.q_prev[j] = q;
        state.err_pos_prev[j] = e_p;
        state.err_vel_prev[j] = e_v;
        state.integral_pos[j] = i_p;
        state.integral_vel[j] = i_v;
        state.deriv_pos[j] = d_p;
        state.deriv_vel[j] = d_v;
        state.velocity[j] = v;
        state.velocity_command[j] = v_cmd;
    }
    state.first = false;
}

/// Equation 4: running sum `Σ e·dt`, clamped at `±limit` (anti-windup).
#[inline]
fn pid_integral(previous: f64, error: f64, dt: f64, limit: f64) -> f64 {
    (previous + error * dt).clamp(-limit, limit)
}

/// Equation 5: first-order low-pass `K_f·D_{k−1} + (1 − K_f)·raw`.
#[inline]
fn low_pass(previous: f64, raw: f64, k_f: f64) -> f64 {
    k_f * previous + (1.0 - k_f) * raw
}

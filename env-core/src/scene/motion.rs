//! Motion primitives for the avatar's behaviour script: minimum-jerk segments and physiological tremor.
//!
//! - [`MinJerk`]: the minimum-jerk point-to-point profile of Flash & Hogan (1985),
//!   `x(t) = x₀ + (x₁ − x₀)·(10τ³ − 15τ⁴ + 6τ⁵)`, `τ = t/T`, which starts and ends at rest with zero
//!   acceleration; it is the standard model of unconstrained human reaching, and it gives the avatar servo
//!   ([`super::avatar::servo_step`]) a C² reference, so the torso acceleration that loads the arms stays
//!   continuous.
//! - [`Tremor`]: physiological tremor, a sum of a few sinusoids in the 4–10 Hz band (Elble & Koller,
//!   *Tremor*, 1990: physiological tremor of the outstretched hand, 8–12 Hz, sub-millimetre to a few
//!   millimetres) added to the arm channel targets, with frequencies, phases and amplitudes drawn from a seeded
//!   RNG at construction, so an episode's tremor is fixed by its seed.
//!
//! Both are evaluated allocation-free.

use std::f64::consts::TAU;

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::avatar::{Channels, Side, NUM_CHANNELS};
use crate::error::{Error, Result};

/// Normalised minimum-jerk profile: for `tau` in [0, 1] (clamped) returns `(s, ds/dτ, d²s/dτ²)` with
/// `s = 10τ³ − 15τ⁴ + 6τ⁵`, `s(0) = 0`, `s(1) = 1`, first and second derivatives zero at both ends.
pub fn min_jerk_profile(tau: f64) -> (f64, f64, f64) {
    let t = tau.clamp(0.0, 1.0);
    let t2 = t * t;
    let s = t2 * t * (10.0 + t * (-15.0 + 6.0 * t));
    let ds = 30.0 * t2 * (1.0 - t) * (1.0 - t);
    let dds = 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t);
    (s, ds, dds)
}

/// Position, velocity and acceleration of the seven channels at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionSample {
    /// Positions (m, rad).
    pub pos: Channels,
    /// Velocities (m/s, rad/s).
    pub vel: Channels,
    /// Accelerations (m/s², rad/s²).
    pub acc: Channels,
}

/// A minimum-jerk segment from `start` to `end` channel vectors over `duration` seconds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MinJerk {
    /// Channel values at `t = 0`.
    pub start: Channels,
    /// Channel values at `t = duration` and after.
    pub end: Channels,
    /// Duration, s (> 0).
    pub duration: f64,
}

impl MinJerk {
    /// A segment from `start` to `end` lasting `duration` seconds.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for non-finite channel values; [`Error::InvalidOption`] unless `duration` is
    /// finite and positive.
    pub fn new(start: Channels, end: Channels, duration: f64) -> Result<Self> {
        crate::error::check_finite("start", &start, NUM_CHANNELS)?;
        crate::error::check_finite("end", &end, NUM_CHANNELS)?;
        if !(duration.is_finite() && duration > 0.0) {
            return Err(Error::InvalidOption {
                name: "duration".into(),
                value: duration.to_string(),
                allowed: "finite, > 0".into(),
            });
        }
        Ok(Self {
            start,
            end,
            duration,
        })
    }

    /// The segment at time `t` after its start; before 0 it holds `start`, after `duration` it holds `end`,
    /// both at rest. Allocation-free.
    pub fn sample(&self, t: f64) -> MotionSample {
        let (s, ds, dds) = min_jerk_profile(t / self.duration);
        let (k1, k2) = (ds / self.duration, dds / (self.duration * self.duration));
        let mut out = MotionSample {
            pos: self.start,
            vel: [0.0; NUM_CHANNELS],
            acc: [0.0; NUM_CHANNELS],
        };
        for i in 0..NUM_CHANNELS {
            let d = self.end[i] - self.start[i];
            out.pos[i] = self.start[i] + d * s;
            out.vel[i] = d * k1;
            out.acc[i] = d * k2;
        }
        out
    }

    /// Whether the segment has ended at time `t` (relative to its start).
    pub fn is_done(&self, t: f64) -> bool {
        t >= self.duration
    }
}

/// How a [`Tremor`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TremorConfig {
    /// Peak angle per arm channel, rad: the component amplitudes of a channel add up to this.
    pub amplitude_rad: f64,
    /// Sinusoids per arm channel (≥ 1).
    pub components: usize,
    /// Lowest frequency drawn, Hz.
    pub min_hz: f64,
    /// Highest frequency drawn, Hz.
    pub max_hz: f64,
}

impl TremorConfig {
    /// Effective lever arm of the human arm, m, for converting a hand amplitude into joint angles: the three
    /// arm joints (hand Jacobian columns of 0.3–0.6 m each) move the hand together, so with this value the
    /// hand's peak excursion over a few seconds comes out at 0.8–1.1× the requested amplitude (checked in
    /// `tests/avatar.rs` at `stand_grab`).
    pub const HAND_LEVER_M: f64 = 0.75;

    /// A 4–10 Hz tremor, three sinusoids per arm channel, whose hand excursion is about `hand_amplitude_m`
    /// (1–2 mm is physiological): `amplitude_rad = hand_amplitude_m / HAND_LEVER_M`.
    pub fn for_hand_amplitude(hand_amplitude_m: f64) -> Self {
        Self {
            amplitude_rad: hand_amplitude_m / Self::HAND_LEVER_M,
            components: 3,
            min_hz: 4.0,
            max_hz: 10.0,
        }
    }
}

impl Default for TremorConfig {
    /// 1.5 mm at the hand, 4–10 Hz, three sinusoids per channel.
    fn default() -> Self {
        Self::for_hand_amplitude(0.0015)
    }
}

/// One sinusoid of a [`Tremor`]: `amplitude · sin(2π·freq_hz·t + phase)` on channel `channel`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TremorComponent {
    /// Channel index (an arm channel; the lift has no tremor).
    pub channel: usize,
    /// Amplitude, rad.
    pub amplitude: f64,
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Phase, rad.
    pub phase: f64,
}

/// Physiological tremor on the six arm channels: a fixed sum of sinusoids drawn at construction.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Tremor {
    /// The sinusoids, grouped by channel.
    pub components: Vec<TremorComponent>,
}

impl Tremor {
    /// No tremor.
    pub fn none() -> Self {
        Self::default()
    }

    /// Draws a tremor from `rng` according to `config`: per arm channel, `components` sinusoids with
    /// frequencies uniform in `[min_hz, max_hz]`, phases uniform in `[0, 2π)`, and weights uniform in
    /// `[0.5, 1]` scaled so the channel's amplitudes sum to `amplitude_rad`. Same RNG state ⇒ same tremor.
    ///
    /// # Errors
    /// [`Error::InvalidOption`] for a negative or non-finite amplitude, zero components, or a frequency band
    /// that is not `0 < min_hz ≤ max_hz`.
    pub fn new(rng: &mut impl Rng, config: &TremorConfig) -> Result<Self> {
        let invalid = |name: &str, value: String, allowed: &str| Error::InvalidOption {
            name: name.into(),
            value,
            allowed: allowed.into(),
        };
        if !(config.amplitude_rad.is_finite() && config.amplitude_rad >= 0.0) {
            return Err(invalid(
                "amplitude_rad",
                config.amplitude_rad.to_string(),
                "finite, >= 0",
            ));
        }
        if config.components == 0 {
            return Err(invalid("components", "0".into(), ">= 1"));
        }
        if !(config.min_hz > 0.0 && config.min_hz <= config.max_hz && config.max_hz.is_finite()) {
            return Err(invalid(
                "min_hz/max_hz",
                format!("{}..{}", config.min_hz, config.max_hz),
                "0 < min_hz <= max_hz, finite",
            ));
        }
        let mut components = Vec::with_capacity(6 * config.components);
        for side in Side::BOTH {
            for channel in side.arm_channels() {
                let first = components.len();
                let mut total = 0.0;
                for _ in 0..config.components {
                    let weight = rng.random_range(0.5..=1.0);
                    total += weight;
                    components.push(TremorComponent {
                        channel,
                        amplitude: weight,
                        freq_hz: rng.random_range(config.min_hz..=config.max_hz),
                        phase: rng.random_range(0.0..TAU),
                    });
                }
                for c in &mut components[first..] {
                    c.amplitude *= config.amplitude_rad / total;
                }
            }
        }
        Ok(Self { components })
    }

    /// Channel offsets at time `t` (s); the lift entry is 0. Allocation-free.
    pub fn offsets(&self, t: f64) -> Channels {
        let mut out = [0.0; NUM_CHANNELS];
        self.add_to(t, &mut out);
        out
    }

    /// Adds the offsets at time `t` to `channels` (e.g. to a [`MinJerk`] position before it becomes the
    /// servo target). Allocation-free.
    pub fn add_to(&self, t: f64, channels: &mut Channels) {
        for c in &self.components {
            channels[c.channel] += c.amplitude * (TAU * c.freq_hz * t + c.phase).sin();
        }
    }
}

//! The expert's estimate of the tracked worker (docs/expert.md#tracked-worker-filter): a
//! constant-velocity Kalman filter per hand axis that integrates the tracker's own velocity and
//! weighs each new position by the tracker's noise, and detection of dropped frames (a frame
//! repeated bit for bit) with prediction over them, and the hands' acceleration through a manoeuvre
//! (a velocity change beyond the tracker's velocity noise, such as a jerk), which the tracer leads.
//!
//! Its parameters come from the sensor model the configuration states (the tracker's datasheet):
//! the position and velocity noise and whether frames drop. Without position noise and dropouts it
//! is not built, and the expert reads the tracker as is; without position noise its fresh positions
//! are the tracker's own.

use nalgebra::{Point3, Vector3};

use crate::env::perturbation::Perturbation;
use crate::scene::avatar::Channels;

use super::observed::Observed;

/// Variance a hand's position estimate gains per control step beyond the integrated velocity noise
/// (m²): the hand's acceleration within a step, (½ · 2 m/s² · (20 ms)²)², a judgement.
const MODEL_VARIANCE: f64 = 1.6e-7;

/// Standard deviations of the velocity noise beyond which a change of velocity is a manoeuvre.
const MANOEUVRE_SIGMAS: f64 = 5.0;

/// What the filter carries from one control step to the next.
#[derive(Debug, Clone)]
pub(super) struct MocapFilter {
    /// The tracker's position noise variance per axis (m²).
    position_variance: f64,
    /// Variance the estimate gains per step (m²): integrated velocity noise plus the model's.
    step_variance: f64,
    /// Whether the tracker drops frames (only then is a repeated frame taken for a dropout).
    drops_frames: bool,
    /// The tracker's velocity noise (m/s per axis): what an acceleration estimate must exceed.
    velocity_noise: f64,
    /// The control period (s).
    dt: f64,
    /// The state: `None` until the episode's first frame.
    state: Option<FilterState>,
}

#[derive(Debug, Clone)]
struct FilterState {
    /// Estimated hand positions (at the delivered frame's time).
    hand: [Point3<f64>; 2],
    /// Their variance per axis (m²).
    variance: f64,
    /// The last delivered frame (hand positions, velocities, channels, channel velocities).
    frame: Frame,
    /// Frames missed since the last fresh one.
    stale: usize,
    /// Per hand, the acceleration between the last two fresh frames where it stands out of the
    /// velocity noise (a manoeuvre, such as a jerk), else zero (m/s²).
    acceleration: [Vector3<f64>; 2],
}

/// The tracker's values in one observation.
#[derive(Debug, Clone, PartialEq)]
struct Frame {
    hand: [Point3<f64>; 2],
    hand_vel: [Vector3<f64>; 2],
    channels: Channels,
    channel_velocities: Channels,
}

impl Frame {
    fn of(o: &Observed) -> Self {
        Self {
            hand: o.hand,
            hand_vel: o.hand_vel,
            channels: o.channels,
            channel_velocities: o.channel_velocities,
        }
    }
}

impl MocapFilter {
    /// The filter for the tracker `p` describes at control period `dt`; `None` when the tracker has
    /// neither position noise nor dropouts (nothing to estimate).
    pub(super) fn new(p: &Perturbation, dt: f64) -> Option<Self> {
        (p.hand_position_noise > 0.0 || p.mocap_dropout > 0.0).then(|| Self {
            position_variance: p.hand_position_noise.powi(2),
            // Trapezoidal integration of two noisy velocities: ½ (σ_v dt)² per axis.
            step_variance: 0.5 * (p.hand_velocity_noise * dt).powi(2) + MODEL_VARIANCE,
            drops_frames: p.mocap_dropout > 0.0,
            velocity_noise: p.hand_velocity_noise,
            dt,
            state: None,
        })
    }

    /// Hand `h`'s manoeuvre acceleration (m/s²; zero in steady motion and before two fresh frames).
    pub(super) fn acceleration(&self, h: usize) -> Vector3<f64> {
        self.state
            .as_ref()
            .map_or(Vector3::zeros(), |s| s.acceleration[h])
    }

    /// Forgets the episode.
    pub(super) fn reset(&mut self) {
        self.state = None;
    }

    /// Replaces the tracker's values in `o` by the estimate: filtered hand positions and, after
    /// dropped frames, hands and channels predicted over the frames missed.
    pub(super) fn update(&mut self, o: &mut Observed) {
        let frame = Frame::of(o);
        let Some(s) = self.state.as_mut() else {
            self.state = Some(FilterState {
                hand: o.hand,
                variance: self.position_variance,
                frame,
                stale: 0,
                acceleration: [Vector3::zeros(); 2],
            });
            return;
        };
        let dt = self.dt;
        if self.drops_frames && frame == s.frame {
            // A dropped frame: predict over it on the last velocities, measure nothing.
            s.stale += 1;
            for h in 0..2 {
                s.hand[h] += s.frame.hand_vel[h] * dt;
            }
            s.variance += self.step_variance;
            o.hand = s.hand;
            let ahead = s.stale as f64 * dt;
            for c in 0..o.channels.len() {
                o.channels[c] += o.channel_velocities[c] * ahead;
            }
            return;
        }
        // A fresh frame, `stale + 1` periods after the previous fresh one.
        let span = (s.stale + 1) as f64 * dt;
        for h in 0..2 {
            let mean_velocity = 0.5 * (s.frame.hand_vel[h] + frame.hand_vel[h]);
            // The periods already predicted over dropped frames used the old velocity.
            let predicted =
                s.hand[h] + (mean_velocity - s.frame.hand_vel[h]) * span + s.frame.hand_vel[h] * dt;
            s.hand[h] = predicted;
        }
        s.variance += self.step_variance;
        let gain = if self.position_variance > 0.0 {
            s.variance / (s.variance + self.position_variance)
        } else {
            1.0
        };
        for h in 0..2 {
            if gain < 1.0 {
                s.hand[h] += (frame.hand[h] - s.hand[h]) * gain;
            } else {
                s.hand[h] = frame.hand[h];
            }
        }
        s.variance *= 1.0 - gain;
        // Acceleration from the two velocities, kept only beyond MANOEUVRE_SIGMAS standard deviations
        // of their difference's noise: steady motion leads as before, a manoeuvre is led through.
        let threshold = MANOEUVRE_SIGMAS * std::f64::consts::SQRT_2 * self.velocity_noise / span;
        for h in 0..2 {
            let a = (frame.hand_vel[h] - s.frame.hand_vel[h]) / span;
            s.acceleration[h] = if a.norm() > threshold {
                a
            } else {
                Vector3::zeros()
            };
        }
        s.stale = 0;
        s.frame = frame;
        o.hand = s.hand;
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::env::observation::ObservationLayout;
    use crate::env::perturbation::state::gauss;
    use crate::expert::observed::ObservationIndex;

    const DT: f64 = 0.02;

    /// An observation with the hands at `hand` moving at `vel`, the lift at `lift` moving at 0.1 m/s.
    fn observed(hand: Point3<f64>, vel: Vector3<f64>, lift: f64) -> Observed {
        let index = ObservationIndex::new(&ObservationLayout::new());
        let mut o = index.decode(&vec![0.0; index.size()]);
        o.hand = [hand, hand + Vector3::new(0.0, 0.4, 0.0)];
        o.hand_vel = [vel; 2];
        o.channels[0] = lift;
        o.channel_velocities[0] = 0.1;
        o
    }

    /// A filter for a tracker with 1 mm position and 0.01 m/s velocity noise, and a seeded RNG.
    fn noisy_tracker_filter(seed: u64) -> (MocapFilter, ChaCha8Rng) {
        let p = Perturbation {
            hand_position_noise: 1e-3,
            hand_velocity_noise: 0.01,
            ..Perturbation::NONE
        };
        (
            MocapFilter::new(&p, DT).unwrap(),
            ChaCha8Rng::seed_from_u64(seed),
        )
    }

    /// Unit Gaussian noise on each axis.
    fn gauss3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
        Vector3::new(gauss(rng), gauss(rng), gauss(rng))
    }

    #[test]
    fn is_not_built_without_position_noise_or_dropouts() {
        let p = Perturbation {
            hand_velocity_noise: 0.01,
            mocap_latency_steps: 2,
            ..Perturbation::NONE
        };
        assert!(MocapFilter::new(&p, DT).is_none());
    }

    #[test]
    fn predicts_over_a_dropped_frame_and_passes_fresh_ones_without_noise() {
        let p = Perturbation {
            mocap_dropout: 0.1,
            ..Perturbation::NONE
        };
        let mut f = MocapFilter::new(&p, DT).unwrap();
        let v = Vector3::new(0.0, 0.2, -0.1);
        let start = Point3::new(0.3, -0.2, 1.1);
        let mut o = observed(start, v, 0.5);
        f.update(&mut o);
        assert_eq!(o.hand[0], start);
        // The same frame again is a dropout: the hand and channels move on by one period.
        let mut again = observed(start, v, 0.5);
        f.update(&mut again);
        assert!((again.hand[0] - (start + v * DT)).norm() < 1e-12);
        assert!((again.channels[0] - (0.5 + 0.1 * DT)).abs() < 1e-12);
        // A fresh frame without position noise is taken as measured.
        let next = start + v * (2.0 * DT);
        let mut fresh = observed(next, v, 0.5 + 0.2 * DT);
        f.update(&mut fresh);
        assert_eq!(fresh.hand[0], next);
    }

    #[test]
    fn sees_a_manoeuvre_and_not_the_velocity_noise() {
        let (mut f, mut rng) = noisy_tracker_filter(5);
        let start = Point3::new(0.3, -0.2, 1.0);
        let mut noisy = |v: Vector3<f64>| v + gauss3(&mut rng) * 0.01;
        let steady = Vector3::new(0.1, 0.2, 0.0);
        for _ in 0..200 {
            f.update(&mut observed(start, noisy(steady), 0.0));
            assert_eq!(f.acceleration(0), Vector3::zeros());
        }
        // A jerk: 6 m/s² along y for one period.
        let jerked = steady + Vector3::new(0.0, 6.0 * DT, 0.0);
        f.update(&mut observed(start, jerked, 0.0));
        let a = f.acceleration(0);
        assert!((a.y - 6.0).abs() < 1.0 && a.x.abs() < 1.0, "{a}");
    }

    #[test]
    fn reduces_the_position_noise_of_a_moving_hand() {
        let (mut f, mut rng) = noisy_tracker_filter(3);
        let v = Vector3::new(0.05, 0.2, 0.1);
        let (mut raw, mut filtered) = (0.0, 0.0);
        for k in 0..500 {
            let truth = Point3::new(0.3, -0.2, 1.0) + v * (k as f64 * DT);
            let noise = gauss3(&mut rng) * 1e-3;
            let vel_noise = gauss3(&mut rng) * 0.01;
            let mut o = observed(truth + noise, v + vel_noise, 0.0);
            f.update(&mut o);
            if k >= 50 {
                raw += noise.norm_squared();
                filtered += (o.hand[0] - truth).norm_squared();
            }
        }
        assert!(
            filtered < 0.3 * raw,
            "filtered {filtered:.3e} raw {raw:.3e}"
        );
    }
}

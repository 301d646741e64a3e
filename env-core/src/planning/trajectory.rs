//! Time parameterisation of a blended path within per-joint velocity and acceleration limits.
//!
//! The motion along a [`SmoothPath`] alternates two kinds of pieces:
//! - a straight part with unit direction `e`, traversed with a trapezoidal speed profile `ṡ(t)`
//!   (accelerate, cruise, decelerate): `q̇ = e·ṡ`, `q̈ = e·s̈`, so the joint limits become the path limits
//!   `ṡ ≤ min_j v_j/|e_j|` and `|s̈| ≤ min_j a_j/|e_j|`;
//! - a blend of distance `d` at corner speed `v`, traversed at the constant Bézier-parameter rate `v/(2d)`:
//!   `q̇ = v·((1−u)·e_in + u·e_out)` (linear in `u`, so its extremes are the blend's ends) and the constant
//!   `q̈ = v²·(e_out − e_in)/(2d)` (a parabolic blend, as in linear-segments-with-parabolic-blends profiles).
//!
//! Corner speeds are capped by both kinds of limits, then made reachable by a backward and a forward pass
//! (`v_{k+1}² ≤ v_k² + 2·a_k·ℓ_k` and back), the usual scheme of along-path time scaling. The path stops at its
//! ends and at sharp corners (blend distance 0), passes collinear corners at speed. Velocities and
//! accelerations therefore never exceed the limits, by construction.

use crate::error::{Error, Result};

use super::smooth::{unit_direction, SmoothPath};
use super::tree::squared_distance;

/// Cosine above which a sharp corner counts as collinear (passed at speed rather than stopped at).
const COLLINEAR_COS: f64 = 1.0 - 1e-12;

/// One timed piece of the motion.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// Straight part of segment `segment`, from arc length `offset` to `offset + length` along it.
    Line {
        segment: usize,
        offset: f64,
        profile: Trapezoid,
    },
    /// Blend at corner `corner` with distance `d`, entered and left at speed `speed`.
    Blend { corner: usize, d: f64, speed: f64 },
}

/// A trapezoidal speed profile from `v0` to `v1` with peak `peak` and acceleration `accel`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Trapezoid {
    v0: f64,
    v1: f64,
    peak: f64,
    accel: f64,
    length: f64,
    /// Durations of the accelerating, cruising and decelerating phases.
    t1: f64,
    t2: f64,
    t3: f64,
    /// Distances covered by the first two phases.
    s1: f64,
    s2: f64,
}

impl Trapezoid {
    /// The fastest profile covering `length` from `v0` to `v1` within `v_max`, `a_max`; requires
    /// `|v1² − v0²| ≤ 2·a_max·length` and `v0, v1 ≤ v_max`.
    fn new(length: f64, v0: f64, v1: f64, v_max: f64, a_max: f64) -> Self {
        let peak = v_max
            .min((a_max * length + 0.5 * (v0 * v0 + v1 * v1)).sqrt())
            .max(v0)
            .max(v1);
        let (t1, t3) = ((peak - v0) / a_max, (peak - v1) / a_max);
        let s1 = (peak * peak - v0 * v0) / (2.0 * a_max);
        let s3 = (peak * peak - v1 * v1) / (2.0 * a_max);
        let s2 = (length - s1 - s3).max(0.0);
        let t2 = if peak > 0.0 { s2 / peak } else { 0.0 };
        Self {
            v0,
            v1,
            peak,
            accel: a_max,
            length,
            t1,
            t2,
            t3,
            s1,
            s2,
        }
    }

    fn duration(&self) -> f64 {
        self.t1 + self.t2 + self.t3
    }

    /// Distance and speed at time `tau` into the profile.
    #[inline]
    fn at(&self, tau: f64) -> (f64, f64) {
        let (s, v) = if tau < self.t1 {
            (
                self.v0 * tau + 0.5 * self.accel * tau * tau,
                self.v0 + self.accel * tau,
            )
        } else if tau < self.t1 + self.t2 {
            (self.s1 + self.peak * (tau - self.t1), self.peak)
        } else {
            let r = (tau - self.t1 - self.t2).min(self.t3);
            (
                self.s1 + self.s2 + self.peak * r - 0.5 * self.accel * r * r,
                (self.peak - self.accel * r).max(self.v1),
            )
        };
        (s.min(self.length), v.max(0.0))
    }
}

/// A timed motion along a [`SmoothPath`]: positions and velocities at any time, within the joint limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    dim: usize,
    /// Corner points, flat `(n x dim)`.
    waypoints: Vec<f64>,
    /// Unit direction of each segment, flat `((n−1) x dim)`.
    directions: Vec<f64>,
    /// Timed pieces in order, and the start time of each.
    pieces: Vec<Piece>,
    starts: Vec<f64>,
    duration: f64,
}

impl Trajectory {
    /// Times a blended path as fast as the limits allow.
    ///
    /// # Arguments
    /// * `path` – the geometric path (see [`super::smooth()`], or [`SmoothPath::from_waypoints`] for sharp
    ///   corners), at least one point.
    /// * `max_velocity` – per-joint speed limits `(dim)`, finite, > 0 (rad/s).
    /// * `max_acceleration` – per-joint acceleration limits `(dim)`, finite, > 0 (rad/s²).
    ///
    /// # Returns
    /// The trajectory, starting at rest at the first point and ending at rest at the last; or
    /// [`Error::WrongLength`] / [`Error::InvalidOption`] for bad limits or an empty path.
    ///
    /// # Example
    /// ```
    /// use env_core::planning::{SmoothPath, Trajectory};
    /// let path = SmoothPath::from_waypoints(&[0.0, 0.0, 1.0, 0.0], 2);
    /// let traj = Trajectory::new(&path, &[1.0, 1.0], &[1.0, 1.0]).unwrap();
    /// assert!((traj.duration() - 2.0).abs() < 1e-12); // bang-bang over 1 rad at 1 rad/s²
    /// let (mut q, mut qd) = ([0.0; 2], [0.0; 2]);
    /// traj.sample(1.0, &mut q, &mut qd);
    /// assert!((q[0] - 0.5).abs() < 1e-12 && (qd[0] - 1.0).abs() < 1e-12);
    /// ```
    pub fn new(path: &SmoothPath, max_velocity: &[f64], max_acceleration: &[f64]) -> Result<Self> {
        let dim = path.dim();
        validate_limits("max_velocity", max_velocity, dim)?;
        validate_limits("max_acceleration", max_acceleration, dim)?;
        if path.is_empty() {
            return Err(Error::InvalidOption {
                name: "path".into(),
                value: "empty".into(),
                allowed: ">= 1 waypoint".into(),
            });
        }

        // 1. Corner points without repeats, with their blend distances.
        let mut waypoints = Vec::with_capacity(path.waypoints().len());
        let mut blend = Vec::with_capacity(path.len());
        for i in 0..path.len() {
            let w = path.waypoint(i);
            if i > 0 && squared_distance(&waypoints[waypoints.len() - dim..], w) == 0.0 {
                continue;
            }
            waypoints.extend_from_slice(w);
            blend.push(path.blend_distances()[i]);
        }
        let n = blend.len();
        blend[0] = 0.0;
        blend[n - 1] = 0.0;

        // 2. Segment directions, lengths and path-space limits.
        let segments = n - 1;
        let mut directions = vec![0.0; segments * dim];
        let mut length = Vec::with_capacity(segments);
        let mut v_line = Vec::with_capacity(segments);
        let mut a_line = Vec::with_capacity(segments);
        for k in 0..segments {
            let e = &mut directions[k * dim..(k + 1) * dim];
            length.push(unit_direction(
                &waypoints[k * dim..(k + 1) * dim],
                &waypoints[(k + 1) * dim..(k + 2) * dim],
                e,
            ));
            let (mut v, mut a) = (f64::INFINITY, f64::INFINITY);
            for j in 0..dim {
                if e[j] != 0.0 {
                    v = v.min(max_velocity[j] / e[j].abs());
                    a = a.min(max_acceleration[j] / e[j].abs());
                }
            }
            v_line.push(v);
            a_line.push(a);
        }
        for i in 1..n.saturating_sub(1) {
            // Blends never overlap: at most half of either adjacent segment.
            blend[i] = blend[i].clamp(0.0, 0.5 * length[i - 1].min(length[i]));
        }

        // 3. Corner speed caps: rest at the ends and sharp corners, blend limits elsewhere.
        let mut speed = vec![0.0; n];
        for i in 1..n.saturating_sub(1) {
            let (e_in, e_out) = (
                &directions[(i - 1) * dim..i * dim],
                &directions[i * dim..(i + 1) * dim],
            );
            let d = blend[i];
            let cos: f64 = e_in.iter().zip(e_out).map(|(a, b)| a * b).sum();
            let mut cap = v_line[i - 1].min(v_line[i]);
            if d > 0.0 {
                for j in 0..dim {
                    let turn = (e_out[j] - e_in[j]).abs();
                    if turn > 0.0 {
                        cap = cap.min((2.0 * d * max_acceleration[j] / turn).sqrt());
                    }
                }
            } else if cos < COLLINEAR_COS {
                cap = 0.0;
            }
            speed[i] = cap;
        }
        // Straight length between corners k and k+1 (outside the blends).
        let straight: Vec<f64> = (0..segments)
            .map(|k| (length[k] - blend[k] - blend[k + 1]).max(0.0))
            .collect();

        // 4. Backward then forward pass: every straight part can change speed within its acceleration limit.
        for k in (0..segments).rev() {
            speed[k] =
                speed[k].min((speed[k + 1] * speed[k + 1] + 2.0 * a_line[k] * straight[k]).sqrt());
        }
        for k in 0..segments {
            speed[k + 1] =
                speed[k + 1].min((speed[k] * speed[k] + 2.0 * a_line[k] * straight[k]).sqrt());
        }

        // 5. Timed pieces.
        let mut pieces = Vec::with_capacity(2 * segments);
        let mut starts = Vec::with_capacity(2 * segments);
        let mut time = 0.0;
        for k in 0..segments {
            if straight[k] > 0.0 {
                let profile =
                    Trapezoid::new(straight[k], speed[k], speed[k + 1], v_line[k], a_line[k]);
                pieces.push(Piece::Line {
                    segment: k,
                    offset: blend[k],
                    profile,
                });
                starts.push(time);
                time += profile.duration();
            }
            let corner = k + 1;
            if corner < n - 1 && blend[corner] > 0.0 && speed[corner] > 0.0 {
                pieces.push(Piece::Blend {
                    corner,
                    d: blend[corner],
                    speed: speed[corner],
                });
                starts.push(time);
                time += 2.0 * blend[corner] / speed[corner];
            }
        }
        Ok(Self {
            dim,
            waypoints,
            directions,
            pieces,
            starts,
            duration: time,
        })
    }

    /// Total duration, seconds.
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Configuration dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Position and velocity at time `t` (clamped to `[0, duration]`); no allocation.
    ///
    /// # Arguments
    /// * `t` – time, seconds.
    /// * `q_out`, `qd_out` – written with the configuration and joint velocities `(dim)`.
    ///
    /// # Panics
    /// When `q_out` or `qd_out` does not have `dim` entries.
    pub fn sample(&self, t: f64, q_out: &mut [f64], qd_out: &mut [f64]) {
        let dim = self.dim;
        assert!(
            q_out.len() == dim && qd_out.len() == dim,
            "sample: q_out and qd_out must have {dim} entries"
        );
        if self.pieces.is_empty() || t <= 0.0 || t >= self.duration || t.is_nan() {
            let i = if t > 0.0 {
                self.waypoints.len() / dim - 1
            } else {
                0
            };
            q_out.copy_from_slice(&self.waypoints[i * dim..(i + 1) * dim]);
            qd_out.fill(0.0);
            return;
        }
        let p = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        let tau = t - self.starts[p];
        match self.pieces[p] {
            Piece::Line {
                segment,
                offset,
                profile,
            } => {
                let (s, v) = profile.at(tau);
                let w = &self.waypoints[segment * dim..(segment + 1) * dim];
                let e = &self.directions[segment * dim..(segment + 1) * dim];
                for j in 0..dim {
                    q_out[j] = w[j] + e[j] * (offset + s);
                    qd_out[j] = e[j] * v;
                }
            }
            Piece::Blend { corner, d, speed } => {
                let u = (tau * speed / (2.0 * d)).clamp(0.0, 1.0);
                let w = &self.waypoints[corner * dim..(corner + 1) * dim];
                let e_in = &self.directions[(corner - 1) * dim..corner * dim];
                let e_out = &self.directions[corner * dim..(corner + 1) * dim];
                let (w_in, w_out) = (d * (1.0 - u) * (1.0 - u), d * u * u);
                for j in 0..dim {
                    q_out[j] = w[j] - w_in * e_in[j] + w_out * e_out[j];
                    qd_out[j] = speed * ((1.0 - u) * e_in[j] + u * e_out[j]);
                }
            }
        }
    }
}

/// Checks a per-joint limit vector: `dim` entries, finite, > 0.
fn validate_limits(name: &'static str, limits: &[f64], dim: usize) -> Result<()> {
    crate::error::check_finite(name, limits, dim)?;
    match limits.iter().position(|&x| x <= 0.0) {
        Some(j) => Err(Error::InvalidOption {
            name: format!("{name}[{j}]"),
            value: limits[j].to_string(),
            allowed: "> 0".into(),
        }),
        None => Ok(()),
    }
}

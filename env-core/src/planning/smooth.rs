//! Corner smoothing with quadratic Bézier blends, re-checked.
//!
//! The study smoothed the whole path with one global Bézier curve, which can leave the collision-free set.
//! Here each interior corner `p` between unit directions `e_in`, `e_out` is replaced by the quadratic Bézier
//! arc with control points `p − d·e_in`, `p`, `p + d·e_out`, where the blend distance `d` is at most half of
//! either adjacent edge (blends never overlap) and the arc deviates from the corner by at most `d/2`
//! (`|p − B(½)| = d·|e_in − e_out|/4`). The straight parts between arcs are pieces of already-checked edges;
//! every arc is re-checked densely (L∞ spacing ≤ the resolution), and a colliding arc has its `d` halved a few
//! times, then the corner is left sharp. The result is therefore always collision-free at the resolution.
//!
//! A blended path is C¹ with piecewise-constant curvature, which [`super::trajectory`] exploits: traversing
//! an arc at a constant Bézier-parameter rate gives constant joint acceleration (a parabolic blend).

use super::edge::DyadicOrder;
use super::shortcut::remove_collinear;
use super::tree::squared_distance;

/// A path of straight edges whose interior corners are rounded by quadratic Bézier blends.
#[derive(Debug, Clone, PartialEq)]
pub struct SmoothPath {
    dim: usize,
    /// Corner points (the un-smoothed waypoints), flat `(len x dim)`.
    waypoints: Vec<f64>,
    /// Blend distance at each waypoint `(len)`; 0 at the ends and at sharp corners.
    blend: Vec<f64>,
}

impl SmoothPath {
    /// A path with sharp corners (no blends): the motion stops at every corner.
    ///
    /// # Arguments
    /// * `path` – flat waypoints `(len x dim)`, `dim > 0`.
    /// * `dim` – configuration dimension.
    pub fn from_waypoints(path: &[f64], dim: usize) -> Self {
        Self {
            dim,
            waypoints: path.to_vec(),
            blend: vec![0.0; path.len() / dim.max(1)],
        }
    }

    /// Configuration dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of corner points (start and goal included).
    pub fn len(&self) -> usize {
        self.blend.len()
    }

    /// Whether the path has no points.
    pub fn is_empty(&self) -> bool {
        self.blend.is_empty()
    }

    /// Corner point `i` `(dim)`.
    pub fn waypoint(&self, i: usize) -> &[f64] {
        &self.waypoints[i * self.dim..(i + 1) * self.dim]
    }

    /// All corner points, flat `(len x dim)`.
    pub fn waypoints(&self) -> &[f64] {
        &self.waypoints
    }

    /// Blend distance at each corner point `(len)`; 0 where the corner is sharp.
    pub fn blend_distances(&self) -> &[f64] {
        &self.blend
    }

    /// Joint-space (L2) length of the blended curve (arcs by Simpson's rule, 16 intervals).
    pub fn length(&self) -> f64 {
        let n = self.len();
        let mut total = 0.0;
        for k in 0..n.saturating_sub(1) {
            total += squared_distance(self.waypoint(k), self.waypoint(k + 1)).sqrt()
                - self.blend[k]
                - self.blend[k + 1];
        }
        for i in 1..n.saturating_sub(1) {
            let d = self.blend[i];
            if d > 0.0 {
                let c = corner_cos(self.waypoint(i - 1), self.waypoint(i), self.waypoint(i + 1));
                // |B'(u)| = 2d·|(1−u)e_in + u·e_out| = 2d·sqrt((1−u)² + u² + 2u(1−u)c).
                let speed = |u: f64| {
                    2.0 * d
                        * ((1.0 - u) * (1.0 - u) + u * u + 2.0 * u * (1.0 - u) * c)
                            .max(0.0)
                            .sqrt()
                };
                let m = 16;
                let h = 1.0 / m as f64;
                let mut s = speed(0.0) + speed(1.0);
                for k in 1..m {
                    s += if k % 2 == 1 { 4.0 } else { 2.0 } * speed(k as f64 * h);
                }
                total += s * h / 3.0;
            }
        }
        total
    }

    /// Points along the curve, flat, with L∞ spacing at most `resolution` along the arcs (straight parts are
    /// given by their ends): for plotting, and for re-checking the curve independently.
    pub fn densify(&self, resolution: f64) -> Vec<f64> {
        let (n, dim) = (self.len(), self.dim);
        let mut out = Vec::new();
        if n == 0 {
            return out;
        }
        out.extend_from_slice(self.waypoint(0));
        let mut q = vec![0.0; dim];
        let mut e_in = vec![0.0; dim];
        let mut e_out = vec![0.0; dim];
        for i in 1..n {
            let d = self.blend[i];
            if i + 1 < n && d > 0.0 {
                let p = self.blend_frame(i, &mut e_in, &mut e_out);
                let m = arc_samples(d, &e_in, &e_out, resolution);
                for k in 0..=m {
                    bezier_point(p, d, &e_in, &e_out, k as f64 / m as f64, &mut q);
                    out.extend_from_slice(&q);
                }
            } else {
                out.extend_from_slice(self.waypoint(i));
            }
        }
        out
    }

    /// Writes corner `i`'s unit directions in and out; returns the corner point.
    fn blend_frame(&self, i: usize, e_in: &mut [f64], e_out: &mut [f64]) -> &[f64] {
        unit_direction(self.waypoint(i - 1), self.waypoint(i), e_in);
        unit_direction(self.waypoint(i), self.waypoint(i + 1), e_out);
        self.waypoint(i)
    }
}

/// Rounds the corners of a collision-free path with re-checked quadratic Bézier blends.
///
/// # Arguments
/// * `path` – flat waypoints `(len x dim)` whose edges are collision-free (e.g. after [`super::shortcut()`]).
/// * `dim` – configuration dimension.
/// * `max_blend_distance` – largest blend distance `d` (radians); 0 leaves every corner sharp.
/// * `halvings` – how many times a colliding blend's `d` is halved before the corner is left sharp.
/// * `resolution` – L∞ spacing of the checks along each arc.
/// * `is_free` – the caller's configuration validity test.
///
/// # Returns
/// The blended path; every arc has been checked free (repeated and collinear waypoints are dropped first).
///
/// # Example
/// ```
/// use env_core::planning::smooth;
/// let corner = [0.0, 0.0, 1.0, 0.0, 1.0, 1.0];
/// let smoothed = smooth(&corner, 2, 0.2, 4, 0.01, &mut |_q: &[f64]| true);
/// assert_eq!(smoothed.blend_distances(), &[0.0, 0.2, 0.0]);
/// assert!(smoothed.length() < 2.0);
/// ```
pub fn smooth(
    path: &[f64],
    dim: usize,
    max_blend_distance: f64,
    halvings: usize,
    resolution: f64,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> SmoothPath {
    let mut out = SmoothPath::from_waypoints(&remove_collinear(path, dim), dim);
    let n = out.len();
    if n < 3 || max_blend_distance <= 0.0 {
        return out;
    }
    let mut q = vec![0.0; dim];
    let mut e_in = vec![0.0; dim];
    let mut e_out = vec![0.0; dim];
    for i in 1..n - 1 {
        let half_prev = 0.5 * squared_distance(out.waypoint(i - 1), out.waypoint(i)).sqrt();
        let half_next = 0.5 * squared_distance(out.waypoint(i), out.waypoint(i + 1)).sqrt();
        let mut d = max_blend_distance.min(half_prev).min(half_next);
        let p = out.blend_frame(i, &mut e_in, &mut e_out);
        let mut accepted = 0.0;
        for _ in 0..=halvings {
            let m = arc_samples(d, &e_in, &e_out, resolution);
            let free = DyadicOrder::new(m).all(|k| {
                bezier_point(p, d, &e_in, &e_out, k as f64 / m as f64, &mut q);
                is_free(&q)
            });
            if free {
                accepted = d;
                break;
            }
            d *= 0.5;
        }
        out.blend[i] = accepted;
    }
    out
}

/// Number of parameter intervals that keep the L∞ chord along an arc at most `resolution`:
/// `|B'(u)|∞ ≤ 2d·max(|e_in|∞, |e_out|∞)`.
fn arc_samples(d: f64, e_in: &[f64], e_out: &[f64], resolution: f64) -> usize {
    let inf = e_in.iter().chain(e_out).fold(0.0f64, |m, x| m.max(x.abs()));
    ((2.0 * d * inf / resolution).ceil() as usize).max(2)
}

/// `B(u) = p + d·(u²·e_out − (1−u)²·e_in)`, the blend with control points `p − d·e_in`, `p`, `p + d·e_out`.
#[inline]
pub(crate) fn bezier_point(
    p: &[f64],
    d: f64,
    e_in: &[f64],
    e_out: &[f64],
    u: f64,
    out: &mut [f64],
) {
    let (w_in, w_out) = (d * (1.0 - u) * (1.0 - u), d * u * u);
    for (((o, p), a), b) in out.iter_mut().zip(p).zip(e_in).zip(e_out) {
        *o = p - w_in * a + w_out * b;
    }
}

/// Writes the unit vector from `a` to `b` into `out` (zeros when they coincide); returns the distance.
#[inline]
pub(crate) fn unit_direction(a: &[f64], b: &[f64], out: &mut [f64]) -> f64 {
    let len = squared_distance(a, b).sqrt();
    let inv = if len > 0.0 { 1.0 / len } else { 0.0 };
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = (y - x) * inv;
    }
    len
}

/// Cosine of the turn at `p` between `a → p` and `p → b`.
fn corner_cos(a: &[f64], p: &[f64], b: &[f64]) -> f64 {
    let (mut dot, mut n1, mut n2) = (0.0, 0.0, 0.0);
    for k in 0..a.len() {
        let (u, v) = (p[k] - a[k], b[k] - p[k]);
        dot += u * v;
        n1 += u * u;
        n2 += v * v;
    }
    dot / (n1 * n2).sqrt()
}

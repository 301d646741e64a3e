//! Discrete collision checking of a straight joint-space edge at a resolution, in coarse-to-fine
//! (bisection) order so that a colliding edge is usually rejected after a few closure calls.
//!
//! The edge `a → b` is split into `n = ceil(|b − a|∞ / resolution)` equal intervals; the points
//! `a + (i/n)(b − a)` are checked. Unknown end points go first, then the interior points by
//! bisection level: the middle, then the middles of the two halves, and so on (see `DyadicOrder`), each
//! point once, with no allocation.

/// Which end points of an edge still need checking (the interior always does).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeEnds {
    /// Both end points are already known free (e.g. two tree nodes, two path waypoints).
    Known,
    /// The start is known free, the end is new (a tree extension).
    CheckEnd,
    /// Neither is known.
    CheckBoth,
}

/// Checks the interior of the straight edge `a → b`, both ends being already known free.
///
/// # Arguments
/// * `a`, `b` – end configurations `(dim)`, assumed free.
/// * `resolution` – maximum L∞ spacing between checked points (> 0).
/// * `is_free` – the caller's configuration validity test.
///
/// # Returns
/// `true` when every checked point is free; stops at the first colliding one.
///
/// # Example
/// ```
/// use env_core::planning::edge_is_free;
/// // A wall at x = 0.5 for |y| < 1.
/// let mut free = |q: &[f64]| !(q[0] > 0.45 && q[0] < 0.55 && q[1].abs() < 1.0);
/// assert!(!edge_is_free(&[0.0, 0.0], &[1.0, 0.0], 0.01, &mut free));
/// assert!(edge_is_free(&[0.0, 1.5], &[1.0, 1.5], 0.01, &mut free));
/// ```
pub fn edge_is_free(
    a: &[f64],
    b: &[f64],
    resolution: f64,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> bool {
    let mut stack = [0.0; 32];
    let mut heap = Vec::new();
    let buf = if a.len() <= stack.len() {
        &mut stack[..a.len()]
    } else {
        heap.resize(a.len(), 0.0);
        &mut heap[..]
    };
    edge_is_free_with(a, b, resolution, EdgeEnds::Known, buf, is_free)
}

/// Allocation-free form of [`edge_is_free`] with a choice of end points to check.
///
/// # Arguments
/// * `a`, `b` – end configurations `(dim)`.
/// * `resolution` – maximum L∞ spacing between checked points (> 0).
/// * `ends` – which ends are still unknown; they are checked first (the end `b` before the start `a`).
/// * `buf` – scratch `(dim)` for the interpolated configuration.
/// * `is_free` – the caller's configuration validity test.
///
/// # Returns
/// `true` when every checked point is free.
pub fn edge_is_free_with(
    a: &[f64],
    b: &[f64],
    resolution: f64,
    ends: EdgeEnds,
    buf: &mut [f64],
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> bool {
    debug_assert!(a.len() == b.len() && buf.len() == a.len() && resolution > 0.0);
    match ends {
        EdgeEnds::Known => {}
        EdgeEnds::CheckEnd => {
            if !is_free(b) {
                return false;
            }
        }
        EdgeEnds::CheckBoth => {
            if !is_free(b) || !is_free(a) {
                return false;
            }
        }
    }
    let span = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((y - x).abs()));
    let n = (span / resolution).ceil() as usize;
    if n < 2 {
        return true;
    }
    let inv_n = 1.0 / n as f64;
    for i in DyadicOrder::new(n) {
        let t = i as f64 * inv_n;
        for ((q, x), y) in buf.iter_mut().zip(a).zip(b) {
            *q = x + t * (y - x);
        }
        if !is_free(buf) {
            return false;
        }
    }
    true
}

/// The interior indices `1..n` in bisection order: level `k` takes the midpoints
/// `floor(m·n / 2^(k+1))` (m odd) of the level-`k` intervals `[floor(j·n/2^k), floor((j+1)·n/2^k)]`, skipping a
/// midpoint that coincides with an end of its interval (it was taken at a coarser level). Every index appears
/// exactly once; the first is `n/2`. No allocation.
#[derive(Debug, Clone)]
pub(crate) struct DyadicOrder {
    n: u64,
    /// `2^(k+1)` at level `k`.
    den: u64,
    /// Next odd numerator.
    m: u64,
}

impl DyadicOrder {
    /// The order over `1..n` (empty for `n < 2`).
    pub(crate) fn new(n: usize) -> Self {
        Self {
            n: n as u64,
            den: 2,
            m: 1,
        }
    }
}

impl Iterator for DyadicOrder {
    type Item = usize;

    fn next(&mut self) -> Option<usize> {
        loop {
            if self.m >= self.den {
                // Level k done; the next level is needed while some interval is longer than 1 (2^k < n).
                if self.den >= self.n {
                    return None;
                }
                self.den *= 2;
                self.m = 1;
            }
            let (m, n, den) = (self.m, self.n, self.den);
            self.m += 2;
            let i = m * n / den;
            if (m - 1) * n / den < i && i < (m + 1) * n / den {
                return Some(i as usize);
            }
        }
    }
}

/// Number of interior points [`edge_is_free`] checks on a free edge `a → b` (for budgeting and tests).
pub fn edge_interior_checks(a: &[f64], b: &[f64], resolution: f64) -> usize {
    let span = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((y - x).abs()));
    ((span / resolution).ceil() as usize).saturating_sub(1)
}

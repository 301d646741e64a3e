//! Random shortcutting (Geraerts & Overmars, "Creating High-quality Paths for Motion Planning", IJRR 2007,
//! the waypoint-pair variant): pick two waypoints at random and replace the path between them by the straight
//! edge when that edge is collision-free. Candidates are checked at a coarser spacing first and the
//! shortcuts left at the end at the given resolution (restoring the original waypoints where one fails),
//! so every edge returned is free at the resolution; a rejected attempt usually costs a few closure calls
//! thanks to the coarse-to-fine edge check.

use rand::Rng;

use super::edge::{edge_is_free_with, EdgeEnds};
use super::tree::squared_distance;

/// Cosine above which two consecutive edge directions count as collinear.
const COLLINEAR_COS: f64 = 1.0 - 1e-12;

/// How much coarser than the final resolution a candidate shortcut is first checked: most candidates
/// are later replaced by longer ones, so only the shortcuts left in the final path pay for the fine
/// check.
pub const COARSE_FACTOR: f64 = 8.0;

/// Shortens a collision-free path by random shortcuts.
///
/// First drops repeated and collinear interior waypoints (the merged edge is the union of two checked edges,
/// so it needs no new check), then makes `attempts` random attempts: two waypoint indices `i < j - 1` are
/// drawn and, when the edge `i → j` is free at [`COARSE_FACTOR`] × `resolution`, the waypoints between
/// them are removed. Last, every edge of the result that is a shortcut is checked at `resolution`; one
/// that fails gets back the original waypoints between its ends (whose edges were already free). So
/// every edge returned is free at `resolution`, and the fine checks are paid only for the shortcuts
/// that survive.
///
/// # Arguments
/// * `path` – flat waypoints `(len x dim)` whose edges are collision-free; start first, goal last.
/// * `dim` – configuration dimension.
/// * `attempts` – number of random attempts.
/// * `resolution` – L∞ spacing of the collision checks along an edge of the result.
/// * `rng` – the randomness (same seed ⇒ same result).
/// * `is_free` – the caller's configuration validity test.
///
/// # Returns
/// The shortened path, flat, with the same first and last waypoints and no greater length.
///
/// # Example
/// ```
/// use env_core::planning::shortcut;
/// use rand::SeedableRng;
/// let detour = [0.0, 0.0, 0.5, 1.0, 1.0, 0.0];
/// let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
/// let short = shortcut(&detour, 2, 10, 0.01, &mut rng, &mut |_q: &[f64]| true);
/// assert_eq!(short, vec![0.0, 0.0, 1.0, 0.0]);
/// ```
pub fn shortcut<R: Rng + ?Sized>(
    path: &[f64],
    dim: usize,
    attempts: usize,
    resolution: f64,
    rng: &mut R,
    is_free: &mut dyn FnMut(&[f64]) -> bool,
) -> Vec<f64> {
    let base = remove_collinear(path, dim);
    if base.is_empty() {
        return base;
    }
    let row = |i: usize| &base[i * dim..(i + 1) * dim];
    // The kept waypoints, as indices into `base`; an edge between non-consecutive ones is a shortcut.
    let mut kept: Vec<usize> = (0..base.len() / dim).collect();
    let mut buf = vec![0.0; dim];
    let coarse = COARSE_FACTOR * resolution;
    for _ in 0..attempts {
        let n = kept.len();
        if n < 3 {
            break;
        }
        let (x, y) = (rng.random_range(0..n), rng.random_range(0..n));
        let (i, j) = (x.min(y), x.max(y));
        if j < i + 2 {
            continue;
        }
        let (a, b) = (row(kept[i]), row(kept[j]));
        if edge_is_free_with(a, b, coarse, EdgeEnds::Known, &mut buf, is_free) {
            kept.drain(i + 1..j);
        }
    }
    let mut out = Vec::with_capacity(kept.len() * dim);
    out.extend_from_slice(row(kept[0]));
    for pair in kept.windows(2) {
        let (i, j) = (pair[0], pair[1]);
        let restore = j > i + 1
            && !edge_is_free_with(
                row(i),
                row(j),
                resolution,
                EdgeEnds::Known,
                &mut buf,
                is_free,
            );
        if restore {
            out.extend_from_slice(&base[(i + 1) * dim..j * dim]);
        }
        out.extend_from_slice(row(j));
    }
    out
}

/// Drops repeated waypoints and interior waypoints where the path goes straight on; no checks needed.
///
/// # Arguments
/// * `path` – flat waypoints `(len x dim)`.
/// * `dim` – configuration dimension.
///
/// # Returns
/// The same curve with fewer waypoints, same first and last ones.
pub fn remove_collinear(path: &[f64], dim: usize) -> Vec<f64> {
    let n = path.len() / dim;
    let row = |i: usize| &path[i * dim..(i + 1) * dim];
    let mut out = Vec::with_capacity(path.len());
    if n == 0 {
        return out;
    }
    out.extend_from_slice(row(0));
    for i in 1..n {
        let last = &out[out.len() - dim..];
        if squared_distance(last, row(i)) == 0.0 && i + 1 < n {
            continue;
        }
        if i + 1 < n {
            // Keep row(i) unless last → row(i) → row(i+1) is straight.
            let (p, q) = (row(i), row(i + 1));
            let (mut dot, mut n1, mut n2) = (0.0, 0.0, 0.0);
            for k in 0..dim {
                let (u, v) = (p[k] - last[k], q[k] - p[k]);
                dot += u * v;
                n1 += u * u;
                n2 += v * v;
            }
            if n2 == 0.0 || dot >= COLLINEAR_COS * (n1 * n2).sqrt() {
                continue;
            }
        } else if squared_distance(last, row(i)) == 0.0 && out.len() > dim {
            // The goal repeats the previous waypoint: replace it so the goal stays exact.
            let len = out.len();
            out.truncate(len - dim);
        }
        out.extend_from_slice(row(i));
    }
    out
}

//! The tracer's velocity-bounded step (docs/expert.md#hand-tracer): where no orientation of the
//! schedule can be followed smoothly, one control step's joint change that keeps the tool centre
//! point (TCP) on the tracing point as well as the joint velocity limits allow, turning the tool
//! toward the wanted orientation only with what the position leaves free.
//!
//! The step `Δq` minimises `‖J_p Δq − e_p‖² + w² ‖J_o Δq − e_o‖² + λ² ‖Δq‖²` over the box
//! `|Δq_i| ≤ max_step_i` (velocity limit × control period) intersected with the joint ranges, with
//! `e_p` the position error, `e_o` the orientation error (rotation vector, capped at
//! [`MAX_ORIENTATION_ERROR`]) and the small weight `w` = [`ORIENTATION_WEIGHT`] that makes position the
//! primary task. Box-constrained least squares on 7 variables is solved exactly by a primal
//! active-set method (Nocedal & Wright 2006, §16.5): a joint at its velocity bound is held there and
//! the others take over its share of the motion, where a whole step scaled down to the bounds (as the
//! `ee_delta` step does) would slow the TCP with the one saturated joint. The problem is re-linearised
//! [`ITERATIONS`] times (Gauss–Newton), the box always bounding the total step.
//!
//! Near the shoulder singularity (J2 ≈ 0, J1 and J3 aligned) an unbounded position-only solution
//! swings the wrist faster than its 1.22 rad/s limit and the arm falls behind its targets; this step
//! never asks a joint for more than its limit.

use nalgebra::{Isometry3, SMatrix, SVector};

use crate::control::differential_ik::{pose_error, ArmFrames};
use crate::model::{ArmModel, NQ};

type JointVector = SVector<f64, NQ>;
type JointMatrix = SMatrix<f64, NQ, NQ>;

/// Weight of the orientation rows against the position rows (m/rad): an orientation error of
/// [`MAX_ORIENTATION_ERROR`] weighs as 0.6 mm, so it gives way wherever it would cost position.
pub const ORIENTATION_WEIGHT: f64 = 0.02;
/// Largest orientation error one step turns toward (rad): the tool turns gradually.
pub const MAX_ORIENTATION_ERROR: f64 = 0.03;
/// Damping λ (m): a unique, small step where the Jacobian loses rank.
pub const DAMPING: f64 = 0.005;
/// Gauss–Newton re-linearisations of one step.
pub const ITERATIONS: usize = 3;

/// One control step from the joint targets `q` toward the TCP pose `target` (arm base frame), each
/// joint moving at most `max_step` (rad): returns the new targets, within the joint ranges.
pub fn velocity_bounded_step(
    model: &ArmModel,
    q: &[f64; NQ],
    target: &Isometry3<f64>,
    max_step: &[f64; NQ],
) -> [f64; NQ] {
    let lower = max_step.map(|m| -m);
    box_bounded_step(model, q, target, &lower, max_step)
}

/// One control step from the joint targets `q` toward the TCP pose `target` (arm base frame), joint
/// `i` moving by between `lower[i]` and `upper[i]` (rad; the box need not contain 0): returns the new
/// targets, within the joint ranges.
pub fn box_bounded_step(
    model: &ArmModel,
    q: &[f64; NQ],
    target: &Isometry3<f64>,
    lower: &[f64; NQ],
    upper: &[f64; NQ],
) -> [f64; NQ] {
    // The box of the total step, within the joint ranges; where it holds 0 (always for a velocity
    // box: the targets lie within the ranges) the step starts from there, else from its nearest point.
    let room_low = JointVector::from_fn(|i, _| model.lower[i] - q[i]);
    let room_high = JointVector::from_fn(|i, _| model.upper[i] - q[i]);
    let upper = JointVector::from_fn(|i, _| upper[i].min(room_high[i]).max(room_low[i].min(0.0)));
    let lower = JointVector::from_fn(|i, _| lower[i].max(room_low[i]).min(upper[i]));
    let mut dq = JointVector::from_fn(|i, _| 0.0f64.clamp(lower[i], upper[i]));
    for _ in 0..ITERATIONS {
        let at: [f64; NQ] = std::array::from_fn(|i| q[i] + dq[i]);
        let frames = ArmFrames::new(model, &at);
        let e = pose_error(target, &frames.tool);
        let e_p = e.fixed_rows::<3>(0).into_owned();
        let mut e_o = e.fixed_rows::<3>(3).into_owned();
        let angle = e_o.norm();
        if angle > MAX_ORIENTATION_ERROR {
            e_o *= MAX_ORIENTATION_ERROR / angle;
        }
        let j_p = frames.jacobian.fixed_rows::<3>(0).into_owned();
        let j_o = frames.jacobian.fixed_rows::<3>(3).into_owned();
        let w2 = ORIENTATION_WEIGHT * ORIENTATION_WEIGHT;
        let h = j_p.transpose() * j_p
            + j_o.transpose() * j_o * w2
            + JointMatrix::identity() * (DAMPING * DAMPING);
        let g = j_p.transpose() * e_p + j_o.transpose() * e_o * w2;
        let step = box_least_squares(&h, &g, &(lower - dq), &(upper - dq));
        if step.iter().any(|x| !x.is_finite()) {
            break;
        }
        dq += step;
    }
    std::array::from_fn(|i| (q[i] + dq[i]).clamp(model.lower[i], model.upper[i]))
}

/// The minimiser of `½ xᵀ H x − gᵀ x` over `lower ≤ x ≤ upper` (`H` positive definite,
/// `lower ≤ 0 ≤ upper`): primal active set from `x = 0`, each pass either moving to the minimiser
/// over the free variables or stopping at the first bound on the way there (then held), and
/// releasing a held variable whose multiplier shows the objective falls inward.
fn box_least_squares(
    h: &JointMatrix,
    g: &JointVector,
    lower: &JointVector,
    upper: &JointVector,
) -> JointVector {
    let mut x = JointVector::zeros();
    // Per variable: held at its lower (−1) or upper (+1) bound, or free (0).
    let mut held = [0i8; NQ];
    // Each pass holds or releases one variable; a few times NQ passes is ample (cycling cannot go on
    // for ever on a strictly convex problem, the cap only guards against round-off).
    for _ in 0..4 * NQ {
        // Minimiser over the free variables, the held ones fixed at their bounds.
        let mut m = *h;
        let mut rhs = *g;
        for i in (0..NQ).filter(|&i| held[i] != 0) {
            for k in 0..NQ {
                rhs[k] -= h[(k, i)] * x[i];
            }
        }
        for i in (0..NQ).filter(|&i| held[i] != 0) {
            m.row_mut(i).fill(0.0);
            m.column_mut(i).fill(0.0);
            m[(i, i)] = 1.0;
            rhs[i] = x[i];
        }
        let Some(chol) = m.cholesky() else {
            return x;
        };
        let y = chol.solve(&rhs);
        // Toward y as far as the box allows.
        let mut alpha = 1.0;
        let mut blocking = None;
        for i in (0..NQ).filter(|&i| held[i] == 0) {
            let d = y[i] - x[i];
            let room = if y[i] > upper[i] {
                (upper[i] - x[i], 1)
            } else if y[i] < lower[i] {
                (lower[i] - x[i], -1)
            } else {
                continue;
            };
            let a = (room.0 / d).max(0.0);
            if a < alpha {
                alpha = a;
                blocking = Some((i, room.1));
            }
        }
        x += (y - x) * alpha;
        if let Some((i, side)) = blocking {
            x[i] = if side > 0 { upper[i] } else { lower[i] };
            held[i] = side;
            continue;
        }
        // At the free minimiser: release the held variable the objective most wants to move inward.
        let gradient = h * x - g;
        let mut release = None;
        let mut largest = 1e-15;
        for i in (0..NQ).filter(|&i| held[i] != 0 && upper[i] > lower[i]) {
            let inward = f64::from(held[i]) * gradient[i];
            if inward > largest {
                largest = inward;
                release = Some(i);
            }
        }
        match release {
            Some(i) => held[i] = 0,
            None => return x,
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, Vector3};

    use super::*;

    /// The objective of [`box_least_squares`].
    fn objective(h: &JointMatrix, g: &JointVector, x: &JointVector) -> f64 {
        0.5 * (x.transpose() * h * x)[0] - g.dot(x)
    }

    #[test]
    fn box_solution_is_the_unconstrained_one_inside_the_box() {
        let a = SMatrix::<f64, NQ, NQ>::from_fn(|i, k| ((i * 7 + k * 3) % 5) as f64 * 0.1);
        let h = a.transpose() * a + JointMatrix::identity() * 0.1;
        let g = JointVector::from_fn(|i, _| 0.01 * (i as f64 - 3.0));
        let free = h.cholesky().unwrap().solve(&g);
        let wide = JointVector::repeat(10.0);
        let x = box_least_squares(&h, &g, &-wide, &wide);
        assert!((x - free).amax() < 1e-12, "{x} vs {free}");
    }

    #[test]
    fn box_solution_beats_every_feasible_perturbation() {
        let a = SMatrix::<f64, NQ, NQ>::from_fn(|i, k| (((i + 1) * (k + 2)) % 7) as f64 - 3.0);
        let h = a.transpose() * a + JointMatrix::identity() * 1e-3;
        let g = JointVector::from_fn(|i, _| 5.0 * (i as f64 - 2.5));
        let (lower, upper) = (-JointVector::repeat(0.3), JointVector::repeat(0.2));
        let x = box_least_squares(&h, &g, &lower, &upper);
        assert!(x
            .iter()
            .zip(lower.iter().zip(upper.iter()))
            .all(|(v, (l, u))| v >= l && v <= u));
        assert!(
            x.iter().any(|&v| v == 0.2 || v == -0.3),
            "no bound active: {x}"
        );
        let best = objective(&h, &g, &x);
        for i in 0..NQ {
            for d in [-1e-3, 1e-3] {
                let mut y = x;
                y[i] = (y[i] + d).clamp(lower[i], upper[i]);
                assert!(objective(&h, &g, &y) >= best - 1e-12, "joint {i} by {d}");
            }
        }
    }

    #[test]
    fn a_reachable_point_is_reached_within_the_velocity_bounds() {
        let model = ArmModel::gen3();
        let q = [0.3, 0.8, -0.5, 1.2, 0.4, 0.9, -1.0];
        let tool = ArmFrames::new(&model, &q).tool;
        let max_step = model.velocity_limit.map(|v| v * 0.02);
        // 4 mm away, the orientation kept: one step gets there.
        let near = Translation3::from(Vector3::new(0.004, -0.002, 0.001)) * tool;
        let next = velocity_bounded_step(&model, &q, &near, &max_step);
        let reached = ArmFrames::new(&model, &next).tool;
        assert!((reached.translation.vector - near.translation.vector).norm() < 1e-4);
        // 10 cm away: the step stops at the bounds, yet closes part of the distance.
        let far = Translation3::from(Vector3::new(0.1, 0.0, 0.0)) * tool;
        let next = velocity_bounded_step(&model, &q, &far, &max_step);
        for i in 0..NQ {
            assert!((next[i] - q[i]).abs() <= max_step[i] + 1e-12, "joint {i}");
        }
        let moved = ArmFrames::new(&model, &next).tool.translation.vector;
        let before = (far.translation.vector - tool.translation.vector).norm();
        assert!((far.translation.vector - moved).norm() < before - 0.01);
    }

    #[test]
    fn a_box_away_from_zero_bounds_the_step_and_a_wide_box_reaches_the_target() {
        let model = ArmModel::gen3();
        let q = [0.3, 0.8, -0.5, 1.2, 0.4, 0.9, -1.0];
        let tool = ArmFrames::new(&model, &q).tool;
        // The previous step moved every joint by 0.01 rad; this one may change it by 0.004 at most.
        let (lower, upper) = ([0.006; NQ], [0.014; NQ]);
        let still = velocity_bounded_step(&model, &q, &tool, &[0.1; NQ]);
        assert!(still.iter().zip(&q).all(|(a, b)| (a - b).abs() < 1e-9));
        let next = box_bounded_step(&model, &q, &tool, &lower, &upper);
        for i in 0..NQ {
            let dq = next[i] - q[i];
            assert!(
                dq >= lower[i] - 1e-12 && dq <= upper[i] + 1e-12,
                "joint {i}: {dq}"
            );
        }
        // Wide bounds around a reachable point: it is reached, as by the velocity box.
        let near = Translation3::from(Vector3::new(0.003, 0.001, -0.002)) * tool;
        let next = box_bounded_step(&model, &q, &near, &[-0.05; NQ], &[0.05; NQ]);
        let reached = ArmFrames::new(&model, &next).tool;
        assert!((reached.translation.vector - near.translation.vector).norm() < 1e-4);
    }
}

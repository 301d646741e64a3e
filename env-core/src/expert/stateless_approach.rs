//! The approach as a function of the observation (`ExpertOptions::approach_from_observation`, off by
//! default): a labelling mode for imitation learning (docs/expert.md).
//!
//! The default approach follows a timed trajectory planned once: its command at a state depends on the
//! plan's hidden time and on the random route the planner drew, so a learner cannot fit it, and an
//! expert reset before each label would command the first step of a trajectory that starts at rest
//! (≈ 50 times smaller than the steps of the demonstrations). Here every control step starts afresh
//! from the observed joint targets with the RNG at its seed: on the descent segment above the live
//! grasp point it steps down it at the descent's mean speed and closes the gripper at the bottom;
//! elsewhere it plans to the pre-grasp pose and commands the point of the new path one
//! velocity-limited step ahead.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::control::differential_ik::ArmFrames;
use crate::env::config::ControlMode;
use crate::env::reset::folded_pose;
use crate::model::NQ;
use crate::planning::Trajectory;
use crate::task::poses::grasp_candidates;

use super::observed::Observed;
use super::policy::{unwrap_to, Expert};

/// Largest distance of the TCP from the descent line, and angle from a grasp orientation, at which the
/// arm counts as descending (m, rad): beyond them it plans back to the pre-grasp pose.
const DESCENT_TOLERANCE: (f64, f64) = (0.02, 0.1);
/// Clearance of the labels' planned paths from everything (m): twice the planner's 0.02, room for a
/// learner's imitation error (0.06 leaves the folded start invalid).
const LABEL_MARGIN: f64 = 0.04;
/// Farthest the arm may be from the reference path, in velocity-limited control steps, to be led
/// back onto it (beyond, it plans from where it is).
const FOLLOW_TOLERANCE: f64 = 10.0;
/// The gripper closes once the TCP is this close to the grasp point (m), and stays closed within the
/// grasp's capture distance (0.02 m).
const CLOSE_DISTANCE: (f64, f64) = (0.003, 0.02);

impl Expert {
    /// One control step of arm `arm`'s approach, computed from observation `o` alone (no plan, time or
    /// RNG state carried over from earlier steps).
    pub(super) fn approach_from_observation(&mut self, arm: usize, o: &Observed) {
        let observed = match self.codec.mode() {
            ControlMode::JointDelta | ControlMode::EeDelta => o.joint_target,
            _ => o.q,
        };
        self.sync_scene(o);
        self.plan_channels = o.channels;
        // The other arm as observed, not as this expert commanded it: the plan's obstacle too must
        // come from the observation.
        let other = 1 - arm;
        let commanded_other = self.targets[other];
        self.targets[other] = observed[other];
        self.targets[arm] = observed[arm];
        self.gripper[arm] = 0.0;
        self.rng = ChaCha8Rng::seed_from_u64(self.options.seed);
        // Descending in any grasp orientation: go on down (the pre-grasp search below would flicker
        // between candidates as the tube moves, and is not needed there).
        let descending = grasp_candidates(arm)
            .iter()
            .any(|rot| self.descend_from_observation(arm, o, rot));
        if !descending {
            // The pre-grasp pose from IK seeds that do not move with the arm (`pregrasp_ik`), the
            // gripper open (closing, its fingers would meet the tube).
            let mut open = o.gripper;
            open[arm] = 0.0;
            self.scene.set_grippers(open, [o.holds[2], o.holds[3]]);
            // Planned with more room than the planner's margin, so that a learner's imitation error
            // does not touch the worker; with the planner's own where that finds nothing.
            // The pre-grasp pose at the planner's margin: at a larger one the preferred grasp
            // orientation is valid in some scenes and not in others, and the route flips with it.
            let margin = self.scene.margin;
            let pregrasp = self.pregrasp_ik(arm, &o.goal[arm]);
            if let Some((q_pre, _, _)) = pregrasp {
                let q_pre = unwrap_to(&observed[arm], &q_pre, self.limited());
                for m in [LABEL_MARGIN, margin] {
                    self.scene.margin = m;
                    if self.step_along_new_plan(arm, &q_pre) {
                        break;
                    }
                }
            }
            self.scene.margin = margin;
            self.sync_scene(o);
        }
        self.targets[other] = commanded_other;
    }

    /// The TCP pose (world) of arm `arm`'s current targets.
    fn target_tool(&self, arm: usize) -> Isometry3<f64> {
        self.scene.world_from_base(arm) * ArmFrames::new(&self.scene.arm, &self.targets[arm]).tool
    }

    /// On the descent segment (within [`DESCENT_TOLERANCE`] of the line from the pre-grasp point
    /// down to the live grasp point, in the grasp orientation `rot`): the next point down it, the
    /// gripper closing at its bottom. Returns whether it took that step.
    fn descend_from_observation(
        &mut self,
        arm: usize,
        o: &Observed,
        rot: &UnitQuaternion<f64>,
    ) -> bool {
        let tool = self.target_tool(arm);
        let p = Point3::from(tool.translation.vector);
        let goal = o.goal[arm];
        let height = self.options.pregrasp_height;
        let down: Vector3<f64> = rot * Vector3::z();
        let pre = goal - down * height;
        let along = (p - pre).dot(&down);
        let lateral = ((p - pre) - down * along).norm();
        if lateral > DESCENT_TOLERANCE.0
            || along < -DESCENT_TOLERANCE.0
            || tool.rotation.angle_to(rot) > DESCENT_TOLERANCE.1
        {
            return false;
        }
        // The mean speed of the timed descent, along the line (lateral drift corrected on the way).
        let step = height / self.options.descend_time * self.control_dt;
        let next = pre + down * (along + step).min(height);
        let seed = self.targets[arm];
        let Some(q) = self.ik_world(arm, &next, rot, &seed, 0) else {
            return false;
        };
        // At most one velocity-limited step (the environment would clip the joints one by one and
        // leave the line).
        self.targets[arm] = limited_step(&seed, &q, &self.step_limits());
        let distance = (p - goal).norm();
        let holding_on = o.gripper[arm] > 0.5 && distance <= CLOSE_DISTANCE.1;
        if distance <= CLOSE_DISTANCE.0 || holding_on {
            self.gripper[arm] = 1.0;
        }
        true
    }

    /// One velocity-limited control step toward `q_pre`: along the reference path, planned from the
    /// folded pose where every approach starts (a function of the scene, not of where the arm is, so
    /// that nearby states get nearby labels), from its point nearest the arm; if the arm is more than
    /// [`FOLLOW_TOLERANCE`] steps off it, along a path planned from the current targets. `false`
    /// (holding) if no plan is found.
    fn step_along_new_plan(&mut self, arm: usize, q_pre: &[f64; NQ]) -> bool {
        let limits = self.step_limits();
        let start = self.targets[arm];
        let folded = folded_pose(&self.scene.arm, arm);
        self.targets[arm] = folded;
        let goal = unwrap_to(&folded, q_pre, self.limited());
        self.rng = ChaCha8Rng::seed_from_u64(self.options.seed);
        let reference = self.plan_to(arm, &goal);
        self.targets[arm] = start;
        if let Some((trajectory, ..)) = reference {
            let limited = |j| self.scene.arm.is_limited(j);
            if let Some(q) = follow_path(&trajectory, arm, &start, &limits, limited) {
                self.targets[arm] = q;
                return true;
            }
        }
        let Some((trajectory, ..)) = self.plan_to(arm, q_pre) else {
            return false;
        };
        self.targets[arm] = one_step_ahead(&trajectory, arm, &start, &limits);
        true
    }
}

impl Expert {
    /// Per joint, the largest change of one control step at the planned motions' speed (rad).
    fn step_limits(&self) -> [f64; NQ] {
        std::array::from_fn(|j| {
            self.options.velocity_scale * self.scene.arm.velocity_limit[j] * self.control_dt
        })
    }
}

/// `to`, or the point on the way from `from` to it whose largest joint change, in units of `limits`,
/// is 1.
fn limited_step(from: &[f64; NQ], to: &[f64; NQ], limits: &[f64; NQ]) -> [f64; NQ] {
    let ratio = (0..NQ)
        .map(|j| (to[j] - from[j]).abs() / limits[j])
        .fold(1.0, f64::max);
    std::array::from_fn(|j| from[j] + (to[j] - from[j]) / ratio)
}

/// One control step from `start` along `trajectory` (arm `arm`'s part, sampled every 10 ms): from
/// the sample nearest `start` (largest joint difference in units of `limits`), toward the first later
/// sample at least one step away, at most one step. `None` if the nearest sample is more than
/// [`FOLLOW_TOLERANCE`] steps away.
fn follow_path(
    trajectory: &Trajectory,
    arm: usize,
    start: &[f64; NQ],
    limits: &[f64; NQ],
    limited: impl Fn(usize) -> bool,
) -> Option<[f64; NQ]> {
    let mut q = [0.0; 2 * NQ];
    let mut qd = [0.0; 2 * NQ];
    let samples = (trajectory.duration() / 0.01).ceil() as usize + 1;
    let points: Vec<[f64; NQ]> = (0..samples)
        .map(|i| {
            trajectory.sample(
                (i as f64 * 0.01).min(trajectory.duration()),
                &mut q,
                &mut qd,
            );
            let arm_q: [f64; NQ] = std::array::from_fn(|j| q[arm * NQ + j]);
            unwrap_to(start, &arm_q, &limited)
        })
        .collect();
    let steps = |p: &[f64; NQ]| {
        (0..NQ)
            .map(|j| (p[j] - start[j]).abs() / limits[j])
            .fold(0.0, f64::max)
    };
    let (nearest, distance) = points
        .iter()
        .enumerate()
        .map(|(i, p)| (i, steps(p)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if distance > FOLLOW_TOLERANCE {
        return None;
    }
    let ahead = points[nearest + 1..]
        .iter()
        .find(|p| steps(p) >= 1.0)
        .unwrap_or(&points[samples - 1]);
    Some(limited_step(start, ahead, limits))
}

/// Arm `arm`'s configuration on `trajectory` at the first time its largest joint change from `start`,
/// each joint in units of its `limits`, reaches 1 (the end of the trajectory if it never does).
fn one_step_ahead(
    trajectory: &Trajectory,
    arm: usize,
    start: &[f64; NQ],
    limits: &[f64; NQ],
) -> [f64; NQ] {
    let mut q = [0.0; 2 * NQ];
    let mut qd = [0.0; 2 * NQ];
    let mut at = |t: f64| -> ([f64; NQ], f64) {
        trajectory.sample(t, &mut q, &mut qd);
        let arm_q: [f64; NQ] = std::array::from_fn(|j| q[arm * NQ + j]);
        let ratio = (0..NQ)
            .map(|j| (arm_q[j] - start[j]).abs() / limits[j])
            .fold(0.0, f64::max);
        (arm_q, ratio)
    };
    let duration = trajectory.duration();
    // Coarse forward scan, then bisection inside the bracketing interval.
    let dt = 0.02;
    let (mut lo, mut hi) = (0.0, 0.0);
    while hi < duration {
        lo = hi;
        hi = (hi + dt).min(duration);
        if at(hi).1 >= 1.0 {
            break;
        }
    }
    let (end, ratio) = at(hi);
    if ratio < 1.0 {
        return end;
    }
    for _ in 0..20 {
        let mid = 0.5 * (lo + hi);
        if at(mid).1 >= 1.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    at(lo).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::SmoothPath;

    #[test]
    fn one_step_ahead_is_one_velocity_limited_step_or_the_end() {
        // The secondary arm's J1 from 0 to 1 rad, everything else still.
        let mut flat = vec![0.0; 4 * NQ];
        flat[3 * NQ] = 1.0;
        let path = SmoothPath::from_waypoints(&flat, 2 * NQ);
        let traj = Trajectory::new(&path, &[1.0; 2 * NQ], &[1.5; 2 * NQ]).unwrap();
        let limits = [0.01; NQ];
        let q = one_step_ahead(&traj, 1, &[0.0; NQ], &limits);
        assert!((q[0] - 0.01).abs() < 1e-6, "{q:?}");
        let q = one_step_ahead(&traj, 1, &[0.0; NQ], &[2.0; NQ]);
        assert!((q[0] - 1.0).abs() < 1e-9, "{q:?}");
    }
}

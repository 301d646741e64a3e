//! The hand tracer (docs/expert.md): while the worker carries the tube, the main gripper follows the
//! carrying hand's lead point at the grasps' offset along the tube, its orientation turning with the
//! tube's raise; the orientation schedule advances only as fast as the arm can follow smoothly, and
//! no joint target moves faster than the joint's velocity limit (`bounded_step`), nor changes its
//! step faster than the arm can follow (the acceleration bound, the same box step); before the hand
//! exchange the tracing point moves toward the left hand where the hands stand apart (`exchange`).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::control::differential_ik::ArmFrames;
use crate::env::config::ControlMode;
use crate::ik::{solve_ik, IkOptions};
use crate::model::NQ;
use crate::task::poses::grasp_orientation;
use crate::task::Stage;

use super::approach::min_jerk;
use super::observed::Observed;
use super::policy::{unwrap_to, Expert};
use super::redundancy::null_space_limit_step;

mod bounded_step;
mod exchange;
use bounded_step::{box_bounded_step, velocity_bounded_step};

/// Fraction of the joint velocity limits the velocity-bounded step uses: the joint servos need some
/// headroom to follow their targets.
const VELOCITY_MARGIN: f64 = 0.9;

/// Largest change of a joint's target velocity the tracer commands (rad/s²): unperturbed it commands
/// up to 60–80 rad/s² and the arm follows; through a hand jerk its targets reversed the wrist at
/// ≈ 110 rad/s² and the arm lagged them by 20 mm.
const ACCELERATION_LIMIT: f64 = 100.0;

impl Expert {
    /// The grasp orientation actually used by the main gripper (snapped to the grasp pose or its flip).
    fn main_grasp_rotation(&mut self, o: &Observed, s_now: f64) -> UnitQuaternion<f64> {
        if let Some(r) = self.grasp_rot[0] {
            return r;
        }
        let undo =
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -std::f64::consts::PI * s_now);
        let r = undo * o.tool_rot[0];
        let g = grasp_orientation();
        let flip = g * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        let pick = if r.angle_to(&g) <= r.angle_to(&flip) {
            g
        } else {
            flip
        };
        self.grasp_rot[0] = Some(pick);
        pick
    }

    /// One control step of the hand tracer: the main arm's joint targets that put its gripper on the
    /// carrying hand's path (led by the look-ahead), its orientation following the raise schedule.
    pub(super) fn trace(&mut self, o: &Observed) {
        let before = self.targets[0];
        if let Some((point, rot)) = self.trace_unbounded(o) {
            self.bound_acceleration(o, &before, &point, &rot);
        }
    }

    /// Where the targets `self.targets[0]` just computed from `before` would change the joints' step
    /// by more than [`ACCELERATION_LIMIT`] allows against the previous command's step, replaces them
    /// by the step within both the acceleration and the velocity bounds that comes nearest the traced
    /// pose (`point`, `rot`), position first.
    fn bound_acceleration(
        &mut self,
        o: &Observed,
        before: &[f64; NQ],
        point: &Point3<f64>,
        rot: &UnitQuaternion<f64>,
    ) {
        let Some(previous) = self.previous_command(o, before) else {
            return;
        };
        let change = ACCELERATION_LIMIT * self.control_dt * self.control_dt;
        let step: [f64; NQ] = std::array::from_fn(|j| before[j] - previous[j]);
        let new = self.targets[0];
        if (0..NQ).all(|j| (new[j] - before[j] - step[j]).abs() <= change) {
            return;
        }
        let max = self.codec.max_step().map(|m| m * VELOCITY_MARGIN);
        let lower: [f64; NQ] = std::array::from_fn(|j| (step[j] - change).clamp(-max[j], max[j]));
        let upper: [f64; NQ] = std::array::from_fn(|j| (step[j] + change).clamp(-max[j], max[j]));
        let target = self.scene.world_from_base(0).inverse()
            * Isometry3::from_parts(Translation3::from(point.coords), *rot);
        self.targets[0] = box_bounded_step(&self.scene.arm, before, &target, &lower, &upper);
    }

    /// The main arm's command before `before` (the last one), read back from the built-in servo's
    /// observed targets, which lag the commands by the action latency: this observation's under one
    /// step of latency, the previous observation's without. `None` where the observation cannot tell
    /// (more latency, the first step, or a control mode whose observed targets are not the commands).
    fn previous_command(&self, o: &Observed, before: &[f64; NQ]) -> Option<[f64; NQ]> {
        if self.codec.mode() != ControlMode::JointDelta {
            return None;
        }
        let observed = match self.action_latency {
            0 => self.last.as_ref()?.joint_target[0],
            1 => o.joint_target[0],
            _ => return None,
        };
        Some(unwrap_to(before, &observed, |j| {
            self.scene.arm.is_limited(j)
        }))
    }

    /// The tracer's unbounded step; returns the tool pose it traced.
    fn trace_unbounded(&mut self, o: &Observed) -> Option<(Point3<f64>, UnitQuaternion<f64>)> {
        // The carrying hand: the left once it holds and the right has let go.
        let hand = if o.holds[1] && !o.holds[0] { 1 } else { 0 };
        if !o.holds[hand] {
            return None; // nobody to trace (install stage): hold
        }
        let offset = o.arcs[hand] - o.arcs[2];
        let mut lead = self.hand_lead(o, hand);
        if hand == 0 && o.stage == Stage::Exchange {
            // The carrying hand switches to the left soon: meet it halfway (`exchange`).
            let left = self.hand_lead(o, 1);
            let gap = ((left.y - lead.y).powi(2) + (left.z - lead.z).powi(2)).sqrt();
            let w = exchange::left_weight(o.progress, gap);
            if w > 0.0 {
                lead.y += w * (left.y - lead.y);
                lead.z += w * (left.z - lead.z);
            }
        }
        let point = Point3::new(lead.x - offset, lead.y, lead.z);
        let s_goal = match o.stage {
            Stage::Stand => 0.0,
            Stage::Raise => min_jerk(o.progress),
            _ => 1.0,
        };
        let base_rot = self.main_grasp_rotation(o, s_goal);
        // The arms ride on the worker: under a known latency, place them where the worker will be.
        let mut channels = o.channels;
        if self.latency_lead > 0.0 {
            for (c, v) in channels.iter_mut().zip(&o.channel_velocities) {
                *c += v * self.latency_lead;
            }
        }
        let _ = self.scene.set_avatar(&channels);
        // Redundancy (optional): first slide along the self-motion manifold into the joints'
        // comfortable band, then solve the new tracing point from there.
        let seed = if self.options.null_space_step > 0.0 {
            null_space_limit_step(
                &self.scene.arm,
                &mut self.arm_data,
                &self.targets[0],
                self.options.null_space_step,
            )
        } else {
            self.targets[0]
        };
        // Position first: the orientation schedule advances only as far as the arm can follow
        // smoothly (no joint jumping more than `max_joint_jump` in one control step); where it cannot,
        // the orientation waits and catches up later.
        let s_prev = self.trace_s.unwrap_or(s_goal);
        let step = 0.5 * (s_goal - s_prev);
        let mut best: Option<([f64; NQ], f64, f64)> = None;
        for s in [
            s_goal,
            s_prev + step,
            s_prev + 0.5 * step,
            s_prev,
            s_prev - 0.03,
            s_prev + 0.03,
        ] {
            let rot = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI * s)
                * base_rot;
            let Some(q) = self.ik_world(0, &point, &rot, &seed, 0) else {
                continue;
            };
            let jump = (0..NQ).map(|j| (q[j] - seed[j]).abs()).fold(0.0, f64::max);
            let cost = (jump - self.options.max_joint_jump).max(0.0) * 100.0 + (s - s_goal).abs();
            if best.is_none_or(|b| cost < b.2) {
                best = Some((q, s, cost));
            }
            if jump <= self.options.max_joint_jump {
                break;
            }
        }
        let schedule_rot = |s: f64| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI * s) * base_rot
        };
        match best {
            Some((q, s, cost)) if cost < 1.0 => {
                self.targets[0] = if self.within_velocity_limits(&seed, &q) {
                    q
                } else {
                    // Smooth enough for the schedule, yet beyond what a joint can do in one step (the
                    // servos would clip each joint alone, off the path): as far as the limits allow.
                    self.bounded_step(&seed, &point, &schedule_rot(s))
                };
                self.trace_s = Some(s);
                Some((point, schedule_rot(s)))
            }
            _ => {
                // Opt-in (labelling experts): turn from the present orientation toward the schedule's
                // by a bounded angle, so that an arm that drifted off the schedule is led back.
                if self.options.orientation_catch_up > 0.0 {
                    let goal = schedule_rot(s_goal);
                    let present = self.scene.world_from_base(0).rotation
                        * ArmFrames::new(&self.scene.arm, &seed).tool.rotation;
                    let angle = present.angle_to(&goal);
                    let fraction = (self.options.orientation_catch_up / angle.max(1e-9)).min(1.0);
                    let rot = present.try_slerp(&goal, fraction, 1e-9).unwrap_or(goal);
                    if let Some(q) = self.ik_world(0, &point, &rot, &seed, 0) {
                        self.targets[0] = q;
                        return Some((point, rot));
                    }
                }
                // No orientation of the schedule is reachable smoothly: keep the gripper on the hand's
                // path with position-only IK (the grasp is a point attachment), orientation free.
                let base = self.scene.world_from_base(0);
                let target = base.inverse()
                    * Isometry3::from_parts(
                        Translation3::from(point.coords),
                        UnitQuaternion::identity(),
                    );
                let options = IkOptions {
                    max_restarts: 0,
                    position_only: true,
                    ..IkOptions::default()
                };
                let r = solve_ik(
                    &self.scene.arm,
                    &mut self.ik,
                    &target,
                    &seed,
                    &options,
                    &mut self.rng,
                );
                let q = unwrap_to(&seed, &r.q, |j| self.scene.arm.is_limited(j));
                self.targets[0] = if r.success && self.within_velocity_limits(&seed, &q) {
                    q
                } else {
                    // Near a singularity the free-orientation solution can swing the wrist faster
                    // than it turns (or no solution is found): the step the velocity limits allow,
                    // the orientation turning toward the schedule's with what position leaves free.
                    self.bounded_step(&seed, &point, &schedule_rot(s_goal))
                };
                Some((point, schedule_rot(s_goal)))
            }
        }
    }

    /// Where hand `hand` will be after the tracer's look-ahead: led on its velocity and, through a
    /// manoeuvre the filter detects (a jerk), on its acceleration too.
    fn hand_lead(&self, o: &Observed, hand: usize) -> Point3<f64> {
        let mut lead = o.hand[hand] + o.hand_vel[hand] * self.options.lookahead;
        if let Some(filter) = self.mocap.as_ref() {
            lead += filter.acceleration(hand) * (0.5 * self.options.lookahead.powi(2));
        }
        lead
    }

    /// Whether the main arm's joints can move from targets `from` to `to` within one control step.
    fn within_velocity_limits(&self, from: &[f64; NQ], to: &[f64; NQ]) -> bool {
        let max = self.codec.max_step();
        (0..NQ).all(|j| (to[j] - from[j]).abs() <= max[j])
    }

    /// The main arm's velocity-bounded step from targets `seed` toward the world tool pose
    /// (`point`, `rot`): position first, orientation with what is left.
    fn bounded_step(
        &self,
        seed: &[f64; NQ],
        point: &Point3<f64>,
        rot: &UnitQuaternion<f64>,
    ) -> [f64; NQ] {
        let target = self.scene.world_from_base(0).inverse()
            * Isometry3::from_parts(Translation3::from(point.coords), *rot);
        let max_step = self.codec.max_step().map(|m| m * VELOCITY_MARGIN);
        velocity_bounded_step(&self.scene.arm, seed, &target, &max_step)
    }
}

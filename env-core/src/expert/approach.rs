//! The approach of an arm to its grasp point, in phases (docs/expert.md): follow the planned trajectory
//! to the pre-grasp point, descend straight onto the live grasp point (minimum jerk, IK each step),
//! close the gripper. It re-plans when the worker moved or the goal shifted during the follow.

use std::time::Instant;

use nalgebra::{Point3, UnitQuaternion};

use crate::model::NQ;
use crate::planning::Trajectory;

use super::observed::Observed;
use super::policy::{Expert, PlanRecord};

/// Where an arm's approach stands.
#[derive(Debug, Clone)]
pub(super) enum Phase {
    /// Not approaching (or done): the joint targets stay.
    Hold,
    /// Following the planned trajectory (at time `t`) to the pre-grasp point above `goal`.
    Follow {
        trajectory: Trajectory,
        t: f64,
        pregrasp: Point3<f64>,
        goal: Point3<f64>,
        rot: UnitQuaternion<f64>,
    },
    /// Descending from the pre-grasp point onto the grasp point, orientation `rot`.
    Descend {
        from: Point3<f64>,
        to: Point3<f64>,
        rot: UnitQuaternion<f64>,
        t: f64,
    },
    /// At the grasp point, gripper closing.
    Close,
}

/// Minimum-jerk profile 10s³ − 15s⁴ + 6s⁵ on s clamped to [0, 1].
pub(super) fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl Expert {
    /// One control step of arm `arm`'s approach to its sub-goal: (re)plans when it holds or the scene
    /// moved, then follows the trajectory, descends and closes the gripper.
    pub(super) fn approach(&mut self, arm: usize, o: &Observed) {
        if self.options.approach_from_observation {
            self.approach_from_observation(arm, o);
            return;
        }
        let goal = o.goal[arm];
        let moved = (0..7)
            .any(|c| (o.channels[c] - self.plan_channels[c]).abs() > self.options.replan_threshold);
        let replan = match &self.phase[arm] {
            Phase::Hold => true,
            Phase::Follow { goal: g, .. } => moved || (g - goal).norm() > 0.03,
            _ => false,
        };
        if replan {
            self.sync_scene(o);
            self.plan_channels = o.channels;
            let t0 = Instant::now();
            let mut record = PlanRecord {
                stage: o.stage.number(),
                arm,
                success: false,
                time_s: 0.0,
                iterations: 0,
                nodes: 0,
                waypoints: 0,
                duration_s: 0.0,
            };
            if let Some((q_pre, pregrasp, rot)) = self.pregrasp_ik(arm, &goal) {
                if let Some((trajectory, iterations, nodes, waypoints)) = self.plan_to(arm, &q_pre)
                {
                    record = PlanRecord {
                        success: true,
                        iterations,
                        nodes,
                        waypoints,
                        duration_s: trajectory.duration(),
                        ..record
                    };
                    self.phase[arm] = Phase::Follow {
                        trajectory,
                        t: 0.0,
                        pregrasp,
                        goal,
                        rot,
                    };
                }
            }
            record.time_s = t0.elapsed().as_secs_f64();
            self.plans.push(record);
        }
        let dt = self.control_dt;
        match &mut self.phase[arm] {
            Phase::Hold | Phase::Close => {}
            Phase::Follow {
                trajectory,
                t,
                pregrasp,
                goal,
                rot,
            } => {
                *t += dt;
                let mut q = [0.0; 2 * NQ];
                let mut qd = [0.0; 2 * NQ];
                trajectory.sample(*t, &mut q, &mut qd);
                self.targets[arm].copy_from_slice(&q[arm * NQ..(arm + 1) * NQ]);
                if *t >= trajectory.duration() + 0.2 {
                    self.phase[arm] = Phase::Descend {
                        from: *pregrasp,
                        to: *goal,
                        rot: *rot,
                        t: 0.0,
                    };
                }
            }
            Phase::Descend { from, to, rot, t } => {
                *t += dt;
                // The tube may have moved since planning (the worker's grasp drags it): descend onto
                // the live grasp point.
                *to = o.goal[arm];
                let s = min_jerk(*t / self.options.descend_time);
                let p = from.coords.lerp(&to.coords, s);
                let (rot, t_now) = (*rot, *t);
                let seed = self.targets[arm];
                if let Some(q) = self.ik_world(arm, &Point3::from(p), &rot, &seed, 0) {
                    self.targets[arm] = q;
                }
                if t_now >= self.options.descend_time + 0.3 {
                    self.grasp_rot[arm] = Some(rot);
                    self.phase[arm] = Phase::Close;
                    self.gripper[arm] = 1.0;
                }
            }
        }
    }
}

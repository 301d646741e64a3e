//! Where the approach goes and how it gets there: a collision-free pre-grasp configuration behind the
//! grasp point (IK over the candidate grasp orientations, several seeds), and a timed trajectory to
//! it from the planner, the other arm pinned (docs/expert.md).

use nalgebra::{Point3, UnitQuaternion, Vector3};

use crate::env::action::wrap_angle;
use crate::env::reset::folded_pose;
use crate::ik::limit_clearance;
use crate::model::NQ;
use crate::planning::{plan_and_smooth, Space, Trajectory};
use crate::task::poses::grasp_candidates;

use super::observed::Observed;
use super::policy::{unwrap_to, Expert};
use super::redundancy::band_cost;

impl Expert {
    /// Poses the planning scene as observed: the worker's channels, the tube, the grippers.
    pub(super) fn sync_scene(&mut self, o: &Observed) {
        let _ = self.scene.set_avatar(&o.channels);
        self.scene.set_tube(o.tube_pos, o.tube_rot);
        self.scene.set_grippers(o.gripper, [o.holds[2], o.holds[3]]);
    }

    /// Distance between two configurations, continuous joints the short way round.
    fn joint_distance(&self, a: &[f64; NQ], b: &[f64; NQ]) -> f64 {
        (0..NQ)
            .map(|j| {
                let d = if self.scene.arm.is_limited(j) {
                    a[j] - b[j]
                } else {
                    wrap_angle(a[j] - b[j])
                };
                d * d
            })
            .sum::<f64>()
            .sqrt()
    }

    /// A collision-free pre-grasp configuration for `arm` behind `goal` along the approach axis (from
    /// the candidate grasp orientations), preferring short motions with room from the joint limits.
    /// Returns the configuration, the pre-grasp point and the orientation.
    pub(super) fn pregrasp_ik(
        &mut self,
        arm: usize,
        goal: &Point3<f64>,
    ) -> Option<([f64; NQ], Point3<f64>, UnitQuaternion<f64>)> {
        let current = self.targets[arm];
        let other = self.targets[1 - arm];
        type Candidate = ([f64; NQ], Point3<f64>, UnitQuaternion<f64>, f64);
        let mut best: Option<Candidate> = None;
        for (k, rot) in grasp_candidates(arm).into_iter().enumerate() {
            // Later candidates only if the preferred ones found nothing; per-observation labels take
            // the first that works (the grasp and its flip by π about the approach axis are near-ties
            // whose choice flips between nearby scenes, and with it the direction of J7's motion).
            let first_only = self.options.approach_from_observation && k >= 1;
            if (k >= 2 || first_only) && best.is_some() {
                break;
            }
            let pre = goal - rot * Vector3::z() * self.options.pregrasp_height;
            // Per-observation labels: from the folded pose alone, so that the solution moves
            // continuously with the scene (random seeds make nearby scenes pick far-apart branches).
            let attempts = if self.options.approach_from_observation {
                1
            } else {
                4
            };
            for attempt in 0..attempts {
                let seed = match attempt {
                    // Seeded from the observed targets, the solutions of the per-observation
                    // labels would drift with them (into the singular J4 = 0 at full stretch).
                    0 if self.options.approach_from_observation => {
                        folded_pose(&self.scene.arm, arm)
                    }
                    0 => current,
                    1 => folded_pose(&self.scene.arm, arm),
                    _ => {
                        let mut s = current;
                        for (j, v) in s.iter_mut().enumerate() {
                            let (lo, hi) = if self.scene.arm.is_limited(j) {
                                (self.scene.arm.lower[j], self.scene.arm.upper[j])
                            } else {
                                (-3.1, 3.1)
                            };
                            *v = rand::Rng::random_range(&mut self.rng, lo..hi);
                        }
                        s
                    }
                };
                // (no random restarts for per-observation labels: the branch they land on differs
                // between nearby scenes)
                let restarts = if self.options.approach_from_observation {
                    0
                } else {
                    4
                };
                let Some(q) = self.ik_world(arm, &pre, &rot, &seed, restarts) else {
                    continue;
                };
                let q = unwrap_to(&current, &q, self.limited());
                // The grasp pose below must be reachable from it too, and stay clear at the grasp.
                let Some(q_grasp) = self.ik_world(arm, goal, &rot, &q, 0) else {
                    continue;
                };
                let mut full = [0.0; 2 * NQ];
                full[(1 - arm) * NQ..(2 - arm) * NQ].copy_from_slice(&other);
                full[arm * NQ..(arm + 1) * NQ].copy_from_slice(&q);
                if !self.scene.is_valid_within_limits(&full) {
                    continue;
                }
                full[arm * NQ..(arm + 1) * NQ].copy_from_slice(&q_grasp);
                let margin = self.scene.margin;
                self.scene.margin = 0.005;
                let grasp_ok = self.scene.is_valid_within_limits(&full);
                self.scene.margin = margin;
                if !grasp_ok {
                    continue;
                }
                let clearance = limit_clearance(&self.scene.arm, &q).min(0.5);
                let mut cost = self.joint_distance(&q, &current) + 4.0 * (0.5 - clearance);
                if self.options.approach_from_observation {
                    // Labels recomputed from every observation need a well-conditioned descent:
                    // near J2/J4/J6 = 0 the IK solutions of nearby states switch branches.
                    cost += 4.0
                        * (band_cost(&self.scene.arm, &q) + band_cost(&self.scene.arm, &q_grasp));
                }
                if best.as_ref().is_none_or(|b| cost < b.3) {
                    best = Some((q, pre, rot, cost));
                }
            }
        }
        best.map(|(q, p, r, _)| (q, p, r))
    }

    /// Plans arm `arm` (the other pinned, a moving obstacle in general) from its target to `goal_q`.
    pub(super) fn plan_to(
        &mut self,
        arm: usize,
        goal_q: &[f64; NQ],
    ) -> Option<(Trajectory, usize, usize, usize)> {
        let mut start = [0.0; 2 * NQ];
        let mut goal = [0.0; 2 * NQ];
        let mut lower = [0.0; 2 * NQ];
        let mut upper = [0.0; 2 * NQ];
        for a in 0..2 {
            for j in 0..NQ {
                let k = a * NQ + j;
                start[k] = self.targets[a][j];
                goal[k] = if a == arm {
                    goal_q[j]
                } else {
                    self.targets[a][j]
                };
                let (lo, hi) = if a != arm {
                    (start[k] - 1e-9, start[k] + 1e-9)
                } else if self.scene.arm.is_limited(j) {
                    (self.scene.arm.lower[j], self.scene.arm.upper[j])
                } else {
                    (
                        start[k].min(goal[k]) - std::f64::consts::PI,
                        start[k].max(goal[k]) + std::f64::consts::PI,
                    )
                };
                lower[k] = lo;
                upper[k] = hi;
            }
        }
        let space = Space::new(&lower, &upper).ok()?;
        let scene = &mut self.scene;
        let mut is_free = |q: &[f64]| scene.is_valid(q);
        let (result, smooth) = plan_and_smooth(
            self.options.method,
            &space,
            &start,
            &goal,
            &self.options.planner,
            &self.options.postprocess,
            &mut self.rng,
            &mut is_free,
        )
        .ok()?;
        let smooth = smooth.filter(|_| result.success)?;
        let mut vmax = [0.0; 2 * NQ];
        let mut amax = [0.0; 2 * NQ];
        for k in 0..2 * NQ {
            vmax[k] = self.options.velocity_scale * self.scene.arm.velocity_limit[k % NQ];
            amax[k] = self.options.max_acceleration;
        }
        let trajectory = Trajectory::new(&smooth, &vmax, &amax).ok()?;
        Some((
            trajectory,
            result.iterations,
            result.nodes_start_tree + result.nodes_goal_tree,
            smooth.len(),
        ))
    }
}

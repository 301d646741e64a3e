//! The trajectory-based expert of the original study, in closed loop: goal-directional RRT-Connect to
//! a pre-grasp pose, a straight descent, closing the gripper; the hand tracer while carrying; holding
//! otherwise. It acts on the observation alone plus the constant model, in any control mode.

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::control::{cascade_pid, CascadePidGains, CascadePidState};
use crate::dynamics::{rnea, ArmData, BaseMotion};
use crate::env::config::{ControlMode, EnvConfig};
use crate::env::observation::ObservationLayout;
use crate::env::reset::folded_pose;
use crate::env::world::default_pid_gains;
use crate::env::wrap_angle;
use crate::error::Result;
use crate::ik::{limit_clearance, solve_ik, IkOptions, IkWorkspace};
use crate::model::NQ;
use crate::planning::{
    plan_and_smooth, Method, PlannerOptions, PostprocessOptions, Space, Trajectory,
};
use crate::scene::avatar::{Channels, GRAVITY};
use crate::task::poses::{grasp_candidates, grasp_orientation};
use crate::task::Stage;

use super::observed::{ObservationIndex, Observed};
use super::redundancy::null_space_limit_step;
use super::scene::PlanningScene;

/// The expert's settings.
#[derive(Debug, Clone)]
pub struct ExpertOptions {
    /// Planner (the study's goal-directional RRT-Connect by default).
    pub method: Method,
    /// Planner options.
    pub planner: PlannerOptions,
    /// Shortcutting and smoothing.
    pub postprocess: PostprocessOptions,
    /// Fraction of the joint velocity limits used by planned motions.
    pub velocity_scale: f64,
    /// Joint acceleration limit of planned motions (rad/s²).
    pub max_acceleration: f64,
    /// Height of the pre-grasp point above the grasp point (m).
    pub pregrasp_height: f64,
    /// Duration of the straight descent onto the tube (s).
    pub descend_time: f64,
    /// The tracer leads the observed hand by this much (s): hand position + velocity × lead, which
    /// compensates the control delay and the servo lag.
    pub lookahead: f64,
    /// Re-plan when the worker's channels moved more than this since planning (rad or m).
    pub replan_threshold: f64,
    /// Largest joint change per control step the tracer accepts before it holds the orientation
    /// schedule back (rad).
    pub max_joint_jump: f64,
    /// Largest null-space step per control step that keeps the tracing arm's limited joints away
    /// from their limits and from the singular zero (rad; see `redundancy`). 0 (off) by default:
    /// with the joint targets held to the velocity limits the tracer stays clear of the limits
    /// without it (600 seeded Trace/Assembly episodes, worst y–z error 8.7 mm), while at 0.02 the
    /// self-motion it adds near a straight elbow drove J3 to its velocity limit (19 mm).
    pub null_space_step: f64,
    /// Seed of the expert's own RNG (planner, IK restarts).
    pub seed: u64,
}

impl Default for ExpertOptions {
    fn default() -> Self {
        Self {
            method: Method::GoalDirectionalRrtConnect,
            planner: PlannerOptions {
                max_iterations: 2000,
                ..PlannerOptions::default()
            },
            postprocess: PostprocessOptions::default(),
            velocity_scale: 0.6,
            max_acceleration: 1.5,
            pregrasp_height: 0.10,
            descend_time: 1.2,
            lookahead: 0.02,
            replan_threshold: 0.05,
            null_space_step: 0.0,
            max_joint_jump: 0.02,
            seed: 0,
        }
    }
}

/// One planning query the expert made.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PlanRecord {
    /// Stage number (1..8) when planned.
    pub stage: usize,
    /// Which arm moved (0 main, 1 secondary).
    pub arm: usize,
    /// Whether a path was found.
    pub success: bool,
    /// Wall time of IK + planning + smoothing + timing (s).
    pub time_s: f64,
    /// Planner iterations.
    pub iterations: usize,
    /// Nodes in both trees.
    pub nodes: usize,
    /// Waypoints of the smoothed path.
    pub waypoints: usize,
    /// Duration of the timed trajectory (s).
    pub duration_s: f64,
}

#[derive(Debug, Clone)]
enum Phase {
    Hold,
    Follow {
        trajectory: Trajectory,
        t: f64,
        pregrasp: Point3<f64>,
        goal: Point3<f64>,
        rot: UnitQuaternion<f64>,
    },
    Descend {
        from: Point3<f64>,
        to: Point3<f64>,
        rot: UnitQuaternion<f64>,
        t: f64,
    },
    Close,
}

/// The expert for one environment.
#[derive(Debug, Clone)]
pub struct Expert {
    options: ExpertOptions,
    mode: ControlMode,
    control_dt: f64,
    max_joint_delta: f64,
    torque_limit: [f64; NQ],
    index: ObservationIndex,
    scene: PlanningScene,
    ik: IkWorkspace,
    arm_data: ArmData,
    pid_gains: CascadePidGains,
    rng: ChaCha8Rng,
    phase: [Phase; 2],
    targets: [[f64; NQ]; 2],
    gripper: [f64; 2],
    pid: [CascadePidState; 2],
    plan_channels: Channels,
    grasp_rot: [Option<UnitQuaternion<f64>>; 2],
    trace_s: Option<f64>,
    initialized: bool,
    prev_lift_velocity: f64,
    /// Every planning query of the episode.
    pub plans: Vec<PlanRecord>,
    /// The last decoded observation.
    pub last: Option<Observed>,
}

fn unwrap_to(reference: &[f64; NQ], q: &[f64; NQ], limited: impl Fn(usize) -> bool) -> [f64; NQ] {
    let mut out = *q;
    for j in 0..NQ {
        if !limited(j) {
            out[j] = reference[j] + wrap_angle(q[j] - reference[j]);
        }
    }
    out
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

impl Expert {
    /// An expert for environments built with `config`.
    pub fn new(config: &EnvConfig, options: ExpertOptions) -> Result<Self> {
        let scene = PlanningScene::new(config.tube, &[])?;
        let layout = ObservationLayout::new();
        Ok(Self {
            mode: config.control_mode,
            control_dt: config.dt * config.frame_skip as f64,
            max_joint_delta: config.max_joint_delta,
            torque_limit: config.torque_limit,
            index: ObservationIndex::new(&layout),
            ik: IkWorkspace::new(&scene.arm),
            arm_data: ArmData::new(&scene.arm),
            scene,
            pid_gains: default_pid_gains(),
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            phase: [Phase::Hold, Phase::Hold],
            targets: [[0.0; NQ]; 2],
            gripper: [0.0; 2],
            pid: [CascadePidState::new(NQ), CascadePidState::new(NQ)],
            plan_channels: [0.0; 7],
            grasp_rot: [None; 2],
            trace_s: None,
            initialized: false,
            prev_lift_velocity: 0.0,
            plans: Vec::new(),
            last: None,
            options,
        })
    }

    /// Forgets the episode (call at `episode_start`).
    pub fn reset(&mut self) {
        self.phase = [Phase::Hold, Phase::Hold];
        self.initialized = false;
        self.grasp_rot = [None; 2];
        self.trace_s = None;
        self.plans.clear();
        self.last = None;
        self.rng = ChaCha8Rng::seed_from_u64(self.options.seed);
    }

    /// Observation length expected.
    pub fn observation_size(&self) -> usize {
        self.index.size()
    }

    /// The joint targets the expert currently commands (unwrapped).
    pub fn targets(&self) -> &[[f64; NQ]; 2] {
        &self.targets
    }

    /// Computes the 16 action channels for observation `obs`.
    pub fn act(&mut self, obs: &[f32], action: &mut [f32]) {
        let o = self.index.decode(obs);
        if !self.initialized {
            for a in 0..2 {
                self.targets[a] = match self.mode {
                    ControlMode::JointDelta => o.joint_target[a],
                    _ => o.q[a],
                };
                self.gripper[a] = if o.holds[2 + a] {
                    1.0
                } else {
                    o.gripper[a].round()
                };
                let _ = self.pid[a].reset(&o.q[a]);
            }
            self.prev_lift_velocity = o.channel_velocities[0];
            self.initialized = true;
        }
        // Main arm: approach the tube in stage 2, trace while carrying, hold otherwise.
        if o.holds[2] {
            self.phase[0] = Phase::Hold;
            self.gripper[0] = 1.0;
            if o.stage.is_tracing() || o.stage == Stage::Secure {
                self.trace(&o);
            }
        } else if o.stage == Stage::Grasp {
            self.approach(0, &o);
        }
        // Secondary arm: approach the tube's front part in stage 7.
        if o.holds[3] {
            self.phase[1] = Phase::Hold;
            self.gripper[1] = 1.0;
        } else if o.stage == Stage::Secure && o.holds[2] {
            self.approach(1, &o);
        }
        self.compose(&o, action);
        self.prev_lift_velocity = o.channel_velocities[0];
        self.last = Some(o);
    }

    fn limited(&self) -> impl Fn(usize) -> bool + '_ {
        |j| self.scene.arm.is_limited(j)
    }

    /// Solves IK for arm `arm` at a world tool pose, warm-started at `seed` (unwrapped result).
    fn ik_world(
        &mut self,
        arm: usize,
        point: &Point3<f64>,
        rot: &UnitQuaternion<f64>,
        seed: &[f64; NQ],
        restarts: usize,
    ) -> Option<[f64; NQ]> {
        let base = self.scene.world_from_base(arm);
        let target = base.inverse() * Isometry3::from_parts(Translation3::from(point.coords), *rot);
        let options = IkOptions {
            max_restarts: restarts,
            ..IkOptions::default()
        };
        let r = solve_ik(
            &self.scene.arm,
            &mut self.ik,
            &target,
            seed,
            &options,
            &mut self.rng,
        );
        r.success.then(|| unwrap_to(seed, &r.q, self.limited()))
    }

    fn sync_scene(&mut self, o: &Observed) {
        let _ = self.scene.set_avatar(&o.channels);
        self.scene.set_tube(o.tube_pos, o.tube_rot);
        self.scene.set_grippers(o.gripper, [o.holds[2], o.holds[3]]);
    }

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
    fn pregrasp_ik(
        &mut self,
        arm: usize,
        goal: &Point3<f64>,
    ) -> Option<([f64; NQ], Point3<f64>, UnitQuaternion<f64>)> {
        let current = self.targets[arm];
        let other = self.targets[1 - arm];
        type Candidate = ([f64; NQ], Point3<f64>, UnitQuaternion<f64>, f64);
        let mut best: Option<Candidate> = None;
        for (k, rot) in grasp_candidates(arm).into_iter().enumerate() {
            // Later candidates only if the preferred ones found nothing.
            if k >= 2 && best.is_some() {
                break;
            }
            let pre = goal - rot * Vector3::z() * self.options.pregrasp_height;
            for attempt in 0..4 {
                let seed = match attempt {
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
                let Some(q) = self.ik_world(arm, &pre, &rot, &seed, 4) else {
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
                let cost = self.joint_distance(&q, &current) + 4.0 * (0.5 - clearance);
                if best.as_ref().is_none_or(|b| cost < b.3) {
                    best = Some((q, pre, rot, cost));
                }
            }
        }
        best.map(|(q, p, r, _)| (q, p, r))
    }

    /// Plans arm `arm` (the other pinned, a moving obstacle in general) from its target to `goal_q`.
    fn plan_to(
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

    fn approach(&mut self, arm: usize, o: &Observed) {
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

    fn trace(&mut self, o: &Observed) {
        // The carrying hand: the left once it holds and the right has let go.
        let hand = if o.holds[1] && !o.holds[0] { 1 } else { 0 };
        if !o.holds[hand] {
            return; // nobody to trace (install stage): hold
        }
        let offset = o.arcs[hand] - o.arcs[2];
        let lead = o.hand[hand] + o.hand_vel[hand] * self.options.lookahead;
        let point = Point3::new(lead.x - offset, lead.y, lead.z);
        let s_goal = match o.stage {
            Stage::Stand => 0.0,
            Stage::Raise => min_jerk(o.progress),
            _ => 1.0,
        };
        let base_rot = self.main_grasp_rotation(o, s_goal);
        let _ = self.scene.set_avatar(&o.channels);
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
        match best {
            Some((q, s, cost)) if cost < 1.0 => {
                self.targets[0] = q;
                self.trace_s = Some(s);
            }
            _ => {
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
                if r.success {
                    self.targets[0] = unwrap_to(&seed, &r.q, |j| self.scene.arm.is_limited(j));
                } else if let Some((q, s, _)) = best {
                    self.targets[0] = q;
                    self.trace_s = Some(s);
                }
            }
        }
    }

    fn compose(&mut self, o: &Observed, action: &mut [f32]) {
        let lift_acc = (o.channel_velocities[0] - self.prev_lift_velocity) / self.control_dt;
        for a in 0..2 {
            let ch = &mut action[8 * a..8 * a + 8];
            ch[7] = (2.0 * self.gripper[a] - 1.0) as f32;
            match self.mode {
                ControlMode::JointDelta => {
                    for j in 0..NQ {
                        ch[j] = ((self.targets[a][j] - o.joint_target[a][j]) / self.max_joint_delta)
                            .clamp(-1.0, 1.0) as f32;
                    }
                }
                ControlMode::JointPosition => {
                    for j in 0..NQ {
                        let arm = &self.scene.arm;
                        let t = self.targets[a][j];
                        ch[j] = if arm.is_limited(j) {
                            (2.0 * (t - arm.lower[j]) / (arm.upper[j] - arm.lower[j]) - 1.0) as f32
                        } else {
                            (wrap_angle(t) / std::f64::consts::PI) as f32
                        };
                    }
                }
                ControlMode::Torque => {
                    let q = unwrap_to(&self.targets[a], &o.q[a], |j| self.scene.arm.is_limited(j));
                    let r = self.scene.world_from_base(a).rotation.inverse();
                    let base = BaseMotion {
                        linear_velocity: r * Vector3::new(0.0, 0.0, o.channel_velocities[0]),
                        linear_acceleration: r * Vector3::new(0.0, 0.0, lift_acc),
                        ..BaseMotion::fixed(r * GRAVITY)
                    };
                    let ff = *rnea(
                        &self.scene.arm,
                        &mut self.arm_data,
                        &q,
                        &o.qd[a],
                        &[0.0; NQ],
                        &base,
                    );
                    let mut tau = [0.0; NQ];
                    let _ = cascade_pid(
                        &self.pid_gains,
                        &mut self.pid[a],
                        &self.targets[a],
                        None,
                        &q,
                        self.control_dt,
                        Some(&ff),
                        &self.torque_limit,
                        &mut tau,
                    );
                    for j in 0..NQ {
                        ch[j] = (tau[j] / self.torque_limit[j]).clamp(-1.0, 1.0) as f32;
                    }
                }
            }
        }
    }
}

//! The trajectory-based expert of the original study, in closed loop (docs/expert.md): goal-directional
//! RRT-Connect to a pre-grasp pose, a straight descent, closing the gripper; the hand tracer while
//! carrying; holding otherwise. It acts on the observation alone plus the constant model, in any
//! control mode.
//!
//! This file holds the expert's state and what each control step does with it ([`Expert::act`]): which
//! arm approaches the tube (phases in `approach`, planning in `pregrasp`), whether the main arm traces
//! the hand (`tracer`), and the targets turned into the action (`command`).

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::control::{CascadePidGains, CascadePidState};
use crate::dynamics::ArmData;
use crate::env::action::{wrap_angle, ActionCodec};
use crate::env::config::{ControlMode, EnvConfig};
use crate::env::observation::ObservationLayout;
use crate::error::Result;
use crate::ik::{solve_ik, IkOptions, IkWorkspace};
use crate::model::NQ;
use crate::planning::{Method, PlannerOptions, PostprocessOptions};
use crate::scene::avatar::Channels;
use crate::task::Stage;

use super::approach::Phase;
use super::mocap_filter::MocapFilter;
use super::observed::{ObservationIndex, Observed};
use super::scene::PlanningScene;

/// y–z distance (m) between the main gripper and its observed tracing target at which the holding
/// arm starts tracing already in stage 2, before the worker stands. Unperturbed the offset stays below
/// 0.5 mm there (the arm holds still, as in the study); under `"mild"` the tracker's noise puts it at
/// 3 mm (median of 40 episodes' largest), and a hand jerk took it to 19 mm before tracing began. At
/// 5 mm the noise alone started tracing early in many episodes and one of them lost the hand
/// (docs/perturbations.md).
pub const EARLY_TRACE_OFFSET: f64 = 0.01;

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
    /// Where no orientation of the raise schedule is reachable smoothly, first try turning the tool
    /// from its present orientation toward the schedule's by at most this angle per control step
    /// (rad), before freeing the orientation. 0 (off) by default: the expert's own tool stays on its
    /// schedule; a labelling expert reset before each label (imitation's memoryless labels) needs it
    /// to lead a learner that drifted off the schedule back, instead of labelling "keep the drift".
    pub orientation_catch_up: f64,
    /// Seed of the expert's own RNG (planner, IK restarts).
    pub seed: u64,
    /// Lead the tracer by the configuration's known latencies as well (docs/perturbations.md): the
    /// motion-capture latency and the action latency, in control periods, are added to `lookahead`,
    /// as a prototype's controller would add its measured latency, and the tracer places the arms'
    /// mounts where the worker's channels will be after them (channels + velocities × latency). No
    /// effect without them.
    pub compensate_latency: bool,
    /// Estimate the tracked hands with the tracker's known noise and dropouts (`mocap_filter`):
    /// no effect on a tracker without position noise and dropouts.
    pub filter_mocap: bool,
    /// Compute each approach step from the observation alone (`stateless_approach`): re-plan from the
    /// observed targets with the RNG at its seed every step and command one velocity-limited step
    /// along the new path, descend and close by the observed distance to the grasp. A labelling mode
    /// for imitation learning (the label is a function of the observation); off by default.
    pub approach_from_observation: bool,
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
            orientation_catch_up: 0.0,
            max_joint_jump: 0.02,
            seed: 0,
            compensate_latency: true,
            filter_mocap: true,
            approach_from_observation: false,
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

/// The expert for one environment.
#[derive(Debug, Clone)]
pub struct Expert {
    pub(super) options: ExpertOptions,
    pub(super) control_dt: f64,
    /// The environment's action mapping, which the expert inverts.
    pub(super) codec: ActionCodec,
    pub(super) index: ObservationIndex,
    pub(super) scene: PlanningScene,
    pub(super) ik: IkWorkspace,
    pub(super) arm_data: ArmData,
    pub(super) pid_gains: CascadePidGains,
    pub(super) rng: ChaCha8Rng,
    /// Per arm, where its approach stands.
    pub(super) phase: [Phase; 2],
    /// Per arm, the joint targets commanded (unwrapped).
    pub(super) targets: [[f64; NQ]; 2],
    /// Per arm, the gripper target (0 open, 1 closed).
    pub(super) gripper: [f64; 2],
    /// Per arm, the expert's own cascade PID (torque mode).
    pub(super) pid: [CascadePidState; 2],
    /// The worker's channels when the last plan was made.
    pub(super) plan_channels: Channels,
    /// Per arm, the orientation it grasped the tube in.
    pub(super) grasp_rot: [Option<UnitQuaternion<f64>>; 2],
    /// How far the tracer's orientation schedule has advanced (0 … 1).
    pub(super) trace_s: Option<f64>,
    /// Whether the main arm traces already in stage 2: once the carrying hand has moved off the
    /// gripper by more than [`EARLY_TRACE_OFFSET`] while it holds (kept for the rest of the episode).
    pub(super) trace_early: bool,
    pub(super) initialized: bool,
    /// The lift channel's velocity at the last step (its change is the base's acceleration).
    pub(super) prev_lift_velocity: f64,
    /// Every planning query of the episode.
    pub plans: Vec<PlanRecord>,
    /// The last decoded observation.
    pub last: Option<Observed>,
    /// The environment's action latency (env steps, from its perturbation configuration).
    pub(super) action_latency: usize,
    /// Under action latency: the joint targets the commands sent so far will have set when this
    /// one arrives (the observed targets lag behind them); `None` until the episode's first command.
    pub(super) sent_targets: Option<[[f64; NQ]; 2]>,
    /// The configuration's motion-capture plus action latency (s) when compensated, else 0.
    pub(super) latency_lead: f64,
    /// The tracked worker's estimate (`None`: the tracker is read as is).
    pub(super) mocap: Option<MocapFilter>,
}

/// `q` with each continuous joint moved by whole turns to lie within π of `reference`.
pub(super) fn unwrap_to(
    reference: &[f64; NQ],
    q: &[f64; NQ],
    limited: impl Fn(usize) -> bool,
) -> [f64; NQ] {
    let mut out = *q;
    for j in 0..NQ {
        if !limited(j) {
            out[j] = reference[j] + wrap_angle(q[j] - reference[j]);
        }
    }
    out
}

impl Expert {
    /// An expert for environments built with `config`.
    pub fn new(config: &EnvConfig, mut options: ExpertOptions) -> Result<Self> {
        let control_dt = config.dt * config.frame_skip as f64;
        let p = &config.perturbation;
        let latency_steps = p.mocap_latency_steps + p.action_latency_steps;
        let latency_lead = if options.compensate_latency {
            latency_steps as f64 * control_dt
        } else {
            0.0
        };
        if latency_lead > 0.0 {
            options.lookahead += latency_lead;
        }
        let mocap = MocapFilter::new(p, control_dt).filter(|_| options.filter_mocap);
        let scene = PlanningScene::new(config.tube, &[])?;
        let layout = ObservationLayout::new();
        Ok(Self {
            control_dt,
            codec: ActionCodec::new(&scene.arm, config),
            index: ObservationIndex::new(&layout),
            ik: IkWorkspace::new(&scene.arm),
            arm_data: ArmData::new(&scene.arm),
            scene,
            pid_gains: CascadePidGains::gen3_500hz(),
            rng: ChaCha8Rng::seed_from_u64(options.seed),
            phase: [Phase::Hold, Phase::Hold],
            targets: [[0.0; NQ]; 2],
            gripper: [0.0; 2],
            pid: [CascadePidState::new(NQ), CascadePidState::new(NQ)],
            plan_channels: [0.0; 7],
            grasp_rot: [None; 2],
            trace_s: None,
            trace_early: false,
            initialized: false,
            prev_lift_velocity: 0.0,
            plans: Vec::new(),
            last: None,
            options,
            action_latency: p.action_latency_steps,
            sent_targets: None,
            latency_lead,
            mocap,
        })
    }

    /// Forgets the episode (call at `episode_start`).
    pub fn reset(&mut self) {
        self.phase = [Phase::Hold, Phase::Hold];
        self.initialized = false;
        self.grasp_rot = [None; 2];
        self.trace_s = None;
        self.trace_early = false;
        self.plans.clear();
        self.last = None;
        self.sent_targets = None;
        if let Some(filter) = self.mocap.as_mut() {
            filter.reset();
        }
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
        let mut o = self.index.decode(obs);
        if let Some(filter) = self.mocap.as_mut() {
            filter.update(&mut o);
        }
        if !self.initialized {
            for a in 0..2 {
                self.targets[a] = match self.codec.mode() {
                    ControlMode::JointDelta | ControlMode::EeDelta => o.joint_target[a],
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
        // Main arm: approach the tube in stage 2, trace while carrying, hold otherwise; in stage 2,
        // once holding, trace as soon as the hand moves off the gripper (a jerk before the stand).
        if o.holds[2] {
            self.phase[0] = Phase::Hold;
            self.gripper[0] = 1.0;
            // (not in torque mode: there the expert's own 50 Hz PID leaves the holding arm more
            // than the offset off its target at rest, unperturbed)
            if o.stage == Stage::Grasp
                && !self.trace_early
                && self.codec.mode() != ControlMode::Torque
            {
                let off = o.tool_pos[0] - o.goal[0];
                self.trace_early = off.y.hypot(off.z) > EARLY_TRACE_OFFSET;
            }
            let early = o.stage == Stage::Grasp && self.trace_early;
            if o.stage.is_tracing() || o.stage == Stage::Secure || early {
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

    /// Whether joint `j` has position limits (the others are continuous).
    pub(super) fn limited(&self) -> impl Fn(usize) -> bool + '_ {
        |j| self.scene.arm.is_limited(j)
    }

    /// Solves IK for arm `arm` at a world tool pose, warm-started at `seed` (unwrapped result).
    pub(super) fn ik_world(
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
}

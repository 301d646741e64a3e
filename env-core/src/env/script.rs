//! The worker's behaviour: a script over the eight stages that reacts to the robot.
//!
//! Each stage is a minimum-jerk motion of the avatar's seven channels toward a key configuration
//! (randomised per episode), plus tremor. The worker waits where the robot must act first: it does not
//! stand up before the main gripper holds the tube (stage 2), and does not let go before both grippers
//! hold it (stage 7).

use nalgebra::Point3;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::scene::avatar::{
    solve_hand_reach, AvatarModel, Channels, Side, CH_LIFT, DOWN, STAND_GRAB, STAND_HOLDUP,
    STAND_HOLDUP2,
};
use crate::scene::motion::{MinJerk, Tremor, TremorConfig};
use crate::scene::tube::TubeModel;
use crate::task::Stage;

use super::config::Randomization;

/// One duration per stage (s), read by [`Stage`]; 0 for stages that wait for the robot. Serialised as
/// the plain array of the eight stages' durations.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct StageDurations([f64; 8]);

impl StageDurations {
    /// Nominal stage durations before randomisation.
    pub const NOMINAL: StageDurations = StageDurations([4.0, 0.0, 5.0, 8.0, 5.0, 5.0, 0.0, 2.0]);

    /// The duration of `stage` (s).
    pub fn of(&self, stage: Stage) -> f64 {
        self.0[stage.index()]
    }

    /// The durations of the eight stages in order (s).
    pub fn values(&self) -> &[f64; 8] {
        &self.0
    }
}

/// Deepest squat (lift channel, m below standing) the worker uses to reach the tube.
pub const MAX_SQUAT_DEPTH: f64 = 0.74;

/// Arc coordinate (m from the tube centre, toward the front end) where the right hand grips the tube.
pub const RIGHT_HAND_ARC: f64 = 0.75;
/// The main gripper grasps this far behind the hand (m along the tube).
pub const MAIN_GRIPPER_OFFSET: f64 = 1.0;
/// The secondary gripper grasps this far in front of the left hand (m along the tube), as in the study.
pub const SECONDARY_GRIPPER_OFFSET: f64 = 0.19;

/// Everything drawn at reset that shapes one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeParams {
    /// Duration of each stage (s); 0 where the stage waits for the robot.
    pub durations: StageDurations,
    /// Squat depth (m, positive down).
    pub squat_depth: f64,
    /// Tube centre at the start (world; axis along x, resting on the floor).
    pub tube_start: Point3<f64>,
    /// Key configuration at the end of each scripted motion: squat (hand on the tube), stand, raise,
    /// exchange reach (left hand on the tube), exchange done (right arm down), carry (hold pose).
    pub keys: [Channels; 6],
    /// Tremor generator.
    pub tremor: Tremor,
}

/// Index of each key configuration in [`EpisodeParams::keys`].
pub mod key {
    /// Squatting, right hand on the tube.
    pub const SQUAT: usize = 0;
    /// Standing, tube at hanging height.
    pub const STAND: usize = 1;
    /// Tube raised above the head with the right hand.
    pub const RAISE: usize = 2;
    /// Left hand reaches the tube next to the right hand.
    pub const EXCHANGE_REACH: usize = 3;
    /// Right hand released and lowered.
    pub const EXCHANGE_DONE: usize = 4;
    /// Left hand at the assembling position (hold pose).
    pub const HOLD: usize = 5;
}

fn perturbed(rng: &mut impl Rng, base: &Channels, spread: f64, channels: &[usize]) -> Channels {
    let mut out = *base;
    if spread > 0.0 {
        for &c in channels {
            out[c] += rng.random_range(-spread..=spread);
        }
    }
    out
}

/// `c` with the `side` human arm's channels (shoulder1, shoulder2, elbow) set to `arm`.
pub(crate) fn with_arm(mut c: Channels, side: Side, arm: [f64; 3]) -> Channels {
    for (channel, value) in side.arm_channels().into_iter().zip(arm) {
        c[channel] = value;
    }
    c
}

/// The `side` human arm's channels (shoulder1, shoulder2, elbow) of `c`.
pub(crate) fn arm_of(c: &Channels, side: Side) -> [f64; 3] {
    side.arm_channels().map(|channel| c[channel])
}

/// The tube centre that puts the axis point `arc` at `p`, axis along +x.
pub(crate) fn tube_centre_for(p: &Point3<f64>, arc: f64) -> Point3<f64> {
    Point3::new(p.x - arc, p.y, p.z)
}

/// Draws an episode. With randomisation disabled the nominal episode is returned (the RNG is not used).
pub(crate) fn draw_episode(
    avatar: &AvatarModel,
    tube: &TubeModel,
    r: &Randomization,
    rng: &mut impl Rng,
) -> Result<EpisodeParams> {
    let on = r.enabled;
    let mut durations = StageDurations::NOMINAL;
    if on {
        for d in durations.0.iter_mut().filter(|d| **d > 0.0) {
            *d *= 1.0 + rng.random_range(-r.duration_spread..=r.duration_spread);
        }
    }
    let drawn_depth = if on {
        rng.random_range(r.squat_depth[0]..=r.squat_depth[1])
    } else {
        0.5 * (r.squat_depth[0] + r.squat_depth[1])
    };
    let (dx, dy) = if on {
        (
            rng.random_range(-r.tube_offset[0]..=r.tube_offset[0]),
            rng.random_range(-r.tube_offset[1]..=r.tube_offset[1]),
        )
    } else {
        (0.0, 0.0)
    };
    // The tube lies on the floor beside the squatting worker's right hand (hand at its hanging pose,
    // offset by (dx, dy)). A worker whose hand cannot reach the floor there squats deeper.
    let mut squat_depth = drawn_depth;
    let (grip, right_reach, hanging) = loop {
        let mut hanging = DOWN.channels;
        hanging[CH_LIFT] = -squat_depth;
        let hang_hand = crate::scene::avatar::hand_position(
            avatar,
            -squat_depth,
            Side::Right,
            arm_of(&hanging, Side::Right),
        );
        let grip = Point3::new(hang_hand.x + dx, hang_hand.y + dy, tube.radius);
        let (reach, residual) = solve_hand_reach(
            avatar,
            -squat_depth,
            Side::Right,
            grip,
            arm_of(&hanging, Side::Right),
        );
        if residual < 1e-3 || squat_depth >= MAX_SQUAT_DEPTH {
            break (grip, reach, hanging);
        }
        squat_depth = (squat_depth + 0.01).min(MAX_SQUAT_DEPTH);
    };
    let tube_start = tube_centre_for(&grip, RIGHT_HAND_ARC);
    let spread = if on { r.hand_path_spread } else { 0.0 };
    let squat = with_arm(hanging, Side::Right, right_reach);
    let mut stand = perturbed(
        rng,
        &STAND_GRAB.channels,
        spread * 0.5,
        &Side::Right.arm_channels(),
    );
    stand = with_arm(stand, Side::Left, arm_of(&STAND_GRAB.channels, Side::Left));
    let raise = with_arm(
        perturbed(
            rng,
            &STAND_HOLDUP.channels,
            spread,
            &Side::Right.arm_channels(),
        ),
        Side::Left,
        arm_of(&STAND_GRAB.channels, Side::Left),
    );
    // The left hand's reach is computed live from the tube pose at the start of the exchange; here the
    // nominal guess: the left arm at its raised keyframe pose.
    let exchange_reach = with_arm(
        raise,
        Side::Left,
        arm_of(&STAND_HOLDUP.channels, Side::Left),
    );
    let exchange_done = with_arm(
        exchange_reach,
        Side::Right,
        arm_of(&STAND_GRAB.channels, Side::Right),
    );
    let hold_left = perturbed(
        rng,
        &STAND_HOLDUP2.channels,
        spread * 0.5,
        &Side::Left.arm_channels(),
    );
    let hold = with_arm(exchange_done, Side::Left, arm_of(&hold_left, Side::Left));
    let tremor = if on && r.tremor > 0.0 {
        let config = TremorConfig {
            amplitude_rad: rng.random_range(0.0..=r.tremor),
            ..TremorConfig::default()
        };
        Tremor::new(rng, &config)?
    } else {
        Tremor::none()
    };
    for k in [
        &squat,
        &stand,
        &raise,
        &exchange_reach,
        &exchange_done,
        &hold,
    ] {
        for (i, c) in avatar.channels.iter().enumerate() {
            debug_assert!(k[i] >= c.lower - 1e-9 && k[i] <= c.upper + 1e-9);
        }
    }
    Ok(EpisodeParams {
        durations,
        squat_depth,
        tube_start,
        keys: [squat, stand, raise, exchange_reach, exchange_done, hold]
            .map(|k| clamp_channels(avatar, k)),
        tremor,
    })
}

fn clamp_channels(avatar: &AvatarModel, mut c: Channels) -> Channels {
    for (v, spec) in c.iter_mut().zip(&avatar.channels) {
        *v = spec.clamp(*v);
    }
    c
}

/// The left arm's reach onto the tube next to the right hand (the exchange), from the left hand's raised
/// keyframe position projected onto the tube axis.
pub(crate) fn left_exchange_reach(
    avatar: &AvatarModel,
    current: &Channels,
    axis_point_near: impl Fn(&Point3<f64>) -> Point3<f64>,
) -> Channels {
    let lift = current[CH_LIFT];
    let keyed = arm_of(&STAND_HOLDUP.channels, Side::Left);
    let keyed_hand = crate::scene::avatar::hand_position(avatar, lift, Side::Left, keyed);
    let target = axis_point_near(&keyed_hand);
    let (reach, _) = solve_hand_reach(avatar, lift, Side::Left, target, keyed);
    clamp_channels(avatar, with_arm(*current, Side::Left, reach))
}

/// Phase of the worker's script within a stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScriptState {
    /// The motion being executed (None while waiting).
    pub motion: Option<MinJerk>,
    /// Time since the motion started (s).
    pub motion_time: f64,
    /// Sub-phase within the stage (exchange: 0 = left reaches, 1 = right releases and lowers; install:
    /// 0 = holding, 1 = released).
    pub phase: u8,
    /// Time spent in the current phase (s).
    pub phase_time: f64,
    /// The worker's reference of the last step *before* tremor (`None` until the first step: then
    /// the servo target is used). Waiting holds this, so the tremor oscillates about a fixed pose
    /// instead of being summed into a drift.
    #[serde(default)]
    pub reference: Option<Channels>,
}

impl ScriptState {
    /// A script that has not started moving.
    pub(crate) fn idle() -> Self {
        Self {
            motion: None,
            motion_time: 0.0,
            phase: 0,
            phase_time: 0.0,
            reference: None,
        }
    }

    /// Starts a minimum-jerk motion from `from` to `to` over `duration`.
    pub(crate) fn start_motion(
        &mut self,
        from: Channels,
        to: Channels,
        duration: f64,
    ) -> Result<()> {
        self.motion = Some(MinJerk::new(from, to, duration.max(0.05))?);
        self.motion_time = 0.0;
        Ok(())
    }

    /// Whether the current motion (if any) has finished.
    pub(crate) fn motion_done(&self) -> bool {
        self.motion
            .as_ref()
            .is_none_or(|m| m.is_done(self.motion_time))
    }
}

/// The avatar key configuration in force at the start of `stage` (end of the previous stage's motion).
pub(crate) fn key_at_stage_start(params: &EpisodeParams, stage: Stage) -> Channels {
    match stage {
        Stage::Squat => {
            let mut c = STAND_GRAB.channels;
            c[CH_LIFT] = 0.0;
            c
        }
        Stage::Grasp | Stage::Stand => params.keys[key::SQUAT],
        Stage::Raise => params.keys[key::STAND],
        Stage::Exchange => params.keys[key::RAISE],
        Stage::Carry => params.keys[key::EXCHANGE_DONE],
        Stage::Secure | Stage::Install => params.keys[key::HOLD],
    }
}

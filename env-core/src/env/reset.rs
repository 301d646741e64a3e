//! Building the world and the physically consistent start state of any stage: the worker at the
//! stage's key configuration, the tube in the hands that hold it, and the arms solved by IK onto their
//! grasps (collision-free), all at rest. Nothing is teleported once the episode runs.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::collision::{any_within, GroupMask, PairFilter};
use crate::control::CascadePidState;
use crate::dynamics::ArmState;
use crate::error::{Error, Result};
use crate::ik::{limit_clearance, solve_ik, IkOptions, IkWorkspace};
use crate::model::{ArmModel, NQ};
use crate::scene::avatar::{hand_position, AvatarData, AvatarModel, Side};
use crate::scene::grasp::{Grasp, Grasps, Holder};
use crate::scene::tube::TubeState;
use crate::task::poses::{grasp_candidates, grasp_orientation, tracing_orientation};
use crate::task::Stage;

use super::compliance::ComplianceState;
use super::config::EnvConfig;
use super::script::{
    arm_of, draw_episode, key, key_at_stage_start, left_exchange_reach, tube_centre_for, with_arm,
    ScriptState, MAIN_GRIPPER_OFFSET, RIGHT_HAND_ARC, SECONDARY_GRIPPER_OFFSET,
};
use super::state::{EpisodeStatus, Metrics, SimState};
use super::world::World;

/// Clearance kept from the joint limits by the folded start pose (rad).
const FOLD_MARGIN: f64 = 1e-3;

/// The seed's folded arm posture (J2/J4/J6 on their limits), moved `FOLD_MARGIN` inside the limits.
pub(crate) fn folded_pose(arm: &ArmModel, which: usize) -> [f64; NQ] {
    use std::f64::consts::{FRAC_PI_2, PI};
    let sign = if which == 0 { -1.0 } else { 1.0 };
    let j1 = if which == 0 { 1.5 * PI } else { -FRAC_PI_2 };
    [
        j1,
        sign * (arm.upper[1] - FOLD_MARGIN),
        0.0,
        -sign * (arm.upper[3] - FOLD_MARGIN),
        0.0,
        sign * (arm.upper[5] - FOLD_MARGIN),
        FRAC_PI_2,
    ]
}

#[allow(clippy::too_many_arguments)]
/// Solves arm `which` onto the tool pose `(point, orientation)` (world) without touching the human, the
/// other arm or the floor; tries the warm start first, then seeded restarts. `false` if none of them
/// gives a collision-free placement (the arm is then left where the last attempt put it).
fn place_arm(
    world: &mut World,
    state: &mut SimState,
    config: &EnvConfig,
    which: usize,
    point: Point3<f64>,
    orientation: UnitQuaternion<f64>,
    any_approach: bool,
    rng: &mut ChaCha8Rng,
) -> bool {
    let mut ws = IkWorkspace::new(&world.model.arm);
    let base = state.avatar.world_from_mount(Holder::gripper(which).side());
    let options = IkOptions::default();
    let seed = folded_pose(&world.model.arm, which);
    // A parallel gripper grasps the tube equally well turned by π about its approach axis; for the
    // secondary arm's grasp any approach about the tube axis will do (its candidates, in order).
    let flipped = orientation
        * UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI);
    let candidates = grasp_candidates(which);
    // What the arm must not touch when placed: the human, the backpack and the other arm.
    let filter = PairFilter {
        a: GroupMask::ARMS,
        b: GroupMask::AVATAR | GroupMask::OBSTACLE | GroupMask::ARMS,
    };
    // Among collision-free solutions, keep the one with the most room from the joint limits.
    let mut best: Option<([f64; NQ], f64)> = None;
    for attempt in 0..60 {
        let goal = if any_approach {
            candidates[attempt % candidates.len()]
        } else if attempt % 2 == 0 {
            orientation
        } else {
            flipped
        };
        let target = base.inverse() * Isometry3::from_parts(Translation3::from(point.coords), goal);
        let mut q0 = seed;
        if attempt > 1 {
            for (i, q) in q0.iter_mut().enumerate() {
                let (lo, hi) = if world.model.arm.is_limited(i) {
                    (world.model.arm.lower[i], world.model.arm.upper[i])
                } else {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                };
                *q = rand::Rng::random_range(rng, lo..hi);
            }
        }
        let r = solve_ik(&world.model.arm, &mut ws, &target, &q0, &options, rng);
        if !r.success {
            continue;
        }
        state.arms[which] = ArmState {
            q: r.q,
            qd: [0.0; NQ],
        };
        world.refresh_kinematics(state);
        world.refresh_collision(state, config.tube.radius);
        if any_within(
            &world.model.collision,
            &mut world.data.collision,
            0.02,
            &filter,
        )
        .is_none()
        {
            let clearance = limit_clearance(&world.model.arm, &r.q);
            if best.is_none_or(|(_, c)| clearance > c) {
                best = Some((r.q, clearance));
            }
            if clearance > 0.5 {
                break;
            }
        }
    }
    if let Some((q, _)) = best {
        state.arms[which] = ArmState { q, qd: [0.0; NQ] };
        world.refresh_kinematics(state);
        return true;
    }
    false
}

/// Draws of a start state tried at most per reset: a draw (the worker's keys, the tube) whose grasp an
/// arm cannot reach without touching the worker is replaced by the next one. Such draws are rare
/// (2 of 4,000 random 64-bit seeds on Secure-v0), so nearly every seed keeps its first draw.
const START_DRAWS: u64 = 8;

/// The seed of draw `k` of episode `seed` (draw 0 is the seed itself; later ones are decorrelated by
/// a SplitMix64 step).
fn draw_seed(seed: u64, k: u64) -> u64 {
    if k == 0 {
        return seed;
    }
    let mut z = seed.wrapping_add(k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The physically consistent start state of `stage` for episode `seed`: its first draw whose arms can
/// be placed without contact (see [`START_DRAWS`]).
pub(crate) fn initial_state(
    world: &mut World,
    config: &EnvConfig,
    seed: u64,
    stage: Stage,
) -> Result<SimState> {
    for k in 0..START_DRAWS {
        if let Some(state) = drawn_state(world, config, draw_seed(seed, k), stage)? {
            return Ok(state);
        }
    }
    Err(Error::InvalidState(format!(
        "seed {seed}: none of {START_DRAWS} drawn start states of stage {} has a collision-free \
         placement of the arms",
        stage.index() + 1
    )))
}

/// The start state of `stage` drawn from `seed`, or `None` if an arm cannot be placed on its grasp
/// without contact.
fn drawn_state(
    world: &mut World,
    config: &EnvConfig,
    seed: u64,
    stage: Stage,
) -> Result<Option<SimState>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let episode = draw_episode(
        &world.model.avatar,
        &config.tube,
        &config.randomization,
        &mut rng,
    )?;
    let avatar_model: &AvatarModel = &world.model.avatar;
    // The worker's configuration; for stages after the exchange, the left hand's live reach onto the
    // tube as the right hand held it raised.
    let raise_hand = hand_position(
        avatar_model,
        0.0,
        Side::Right,
        arm_of(&episode.keys[key::RAISE], Side::Right),
    );
    let tube_raised = TubeState {
        asleep: false,
        ..TubeState::at_rest(tube_centre_for(&raise_hand, RIGHT_HAND_ARC))
    };
    let reach = left_exchange_reach(avatar_model, &episode.keys[key::RAISE], |p| {
        tube_raised.axis_point(tube_raised.closest_arc(&config.tube, p))
    });
    let mut channels = key_at_stage_start(&episode, stage);
    if stage == Stage::Carry {
        channels = with_arm(channels, Side::Left, arm_of(&reach, Side::Left));
    }
    let mut avatar = AvatarData::new(avatar_model);
    avatar.set_state(avatar_model, &channels)?;
    let left_hand_at_reach =
        hand_position(avatar_model, 0.0, Side::Left, arm_of(&reach, Side::Left));
    let left_arc = tube_raised.closest_arc(&config.tube, &left_hand_at_reach);
    let fold = [
        folded_pose(&world.model.arm, 0),
        folded_pose(&world.model.arm, 1),
    ];
    let mut state = SimState {
        time: 0.0,
        steps: 0,
        arms: [
            ArmState {
                q: fold[0],
                qd: [0.0; NQ],
            },
            ArmState {
                q: fold[1],
                qd: [0.0; NQ],
            },
        ],
        gripper: [0.0; 2],
        gripper_target: [0.0; 2],
        joint_target: fold,
        joint_target_prev: fold,
        substep: 0,
        torque_command: [[0.0; NQ]; 2],
        pid: [CascadePidState::new(NQ), CascadePidState::new(NQ)],
        avatar,
        hand_closed: [false; 2],
        script: ScriptState::idle(),
        tube: TubeState::at_rest(episode.tube_start),
        grasps: Grasps::default(),
        holder_prev: [Point3::origin(); 4],
        stage,
        stage_time: 0.0,
        episode,
        rng: ChaCha8Rng::seed_from_u64(0),
        status: EpisodeStatus::default(),
        metrics: Metrics::default(),
        prev_potential: None,
        lifted: stage >= Stage::Raise,
        ee_goal: None,
        perturbation: None,
        compliance: ComplianceState::start(&config.compliance),
    };
    // The tube and the hands holding it.
    let right = state.avatar.hand(Side::Right);
    let left = state.avatar.hand(Side::Left);
    match stage {
        Stage::Squat => {}
        Stage::Grasp | Stage::Stand => {
            state.set_hand_closed(Side::Right, true);
            *state.grasps.slot_mut(Holder::RightHand) = Some(Grasp {
                offset: nalgebra::Vector3::zeros(),
                arc: state.tube.closest_arc(&config.tube, &right),
                force: Default::default(),
            });
        }
        Stage::Raise | Stage::Exchange => {
            state.tube = TubeState {
                asleep: false,
                ..TubeState::at_rest(tube_centre_for(&right, RIGHT_HAND_ARC))
            };
            state.set_hand_closed(Side::Right, true);
            *state.grasps.slot_mut(Holder::RightHand) = Some(Grasp {
                offset: nalgebra::Vector3::zeros(),
                arc: RIGHT_HAND_ARC,
                force: Default::default(),
            });
        }
        Stage::Carry => {
            state.tube = tube_raised;
            state.set_hand_closed(Side::Left, true);
            *state.grasps.slot_mut(Holder::LeftHand) = Some(Grasp {
                offset: nalgebra::Vector3::zeros(),
                arc: left_arc,
                force: Default::default(),
            });
        }
        Stage::Secure | Stage::Install => {
            state.tube = TubeState {
                asleep: false,
                ..TubeState::at_rest(tube_centre_for(&left, left_arc))
            };
            state.set_hand_closed(Side::Left, true);
            *state.grasps.slot_mut(Holder::LeftHand) = Some(Grasp {
                offset: nalgebra::Vector3::zeros(),
                arc: left_arc,
                force: Default::default(),
            });
        }
    }
    // The arms onto their grasps.
    if stage >= Stage::Stand {
        let main_arc = state
            .grasps
            .get(Holder::RightHand)
            .map_or(RIGHT_HAND_ARC, |g| g.arc)
            - MAIN_GRIPPER_OFFSET;
        let main_arc = if stage >= Stage::Carry {
            RIGHT_HAND_ARC - MAIN_GRIPPER_OFFSET
        } else {
            main_arc
        };
        let orientation = if stage >= Stage::Exchange {
            tracing_orientation(1.0)
        } else {
            grasp_orientation()
        };
        let point = state.tube.axis_point(main_arc);
        if !place_arm(
            world,
            &mut state,
            config,
            0,
            point,
            orientation,
            false,
            &mut rng,
        ) {
            return Ok(None);
        }
        *state.grasps.slot_mut(Holder::MainGripper) = Some(Grasp {
            offset: nalgebra::Vector3::zeros(),
            arc: main_arc,
            force: Default::default(),
        });
        state.gripper = [1.0, 0.0];
        state.gripper_target = [1.0, 0.0];
    }
    if stage == Stage::Install {
        let arc = left_arc + SECONDARY_GRIPPER_OFFSET;
        let point = state.tube.axis_point(arc);
        if !place_arm(
            world,
            &mut state,
            config,
            1,
            point,
            grasp_orientation(),
            true,
            &mut rng,
        ) {
            return Ok(None);
        }
        *state.grasps.slot_mut(Holder::SecondaryGripper) = Some(Grasp {
            offset: nalgebra::Vector3::zeros(),
            arc,
            force: Default::default(),
        });
        state.gripper[1] = 1.0;
        state.gripper_target[1] = 1.0;
    }
    // Controllers at rest on the current configuration; holders' previous points = current.
    for a in 0..2 {
        state.joint_target[a] = state.arms[a].q;
        state.joint_target_prev[a] = state.arms[a].q;
        state.pid[a].reset(&state.arms[a].q)?;
    }
    world.refresh_kinematics(&state);
    for h in Holder::ALL {
        state.holder_prev[h.index()] = world.holder_point(&state, h);
    }
    world.data.human_distance = world.refresh_collision(&state, config.tube.radius);
    state.metrics.stage_start_time[stage.index()] = 0.0;
    // The episode's RNG continues from here (a separate stream, so setup attempts never shift it).
    state.rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_5EED_5EED_5EED);
    Ok(Some(state))
}

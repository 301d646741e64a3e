//! Avatar forward kinematics and the human arm's position IK (hand reach).
//!
//! Semantics are MuJoCo's `mj_kinematics` for the seed's tree (docs/avatar.md): each body is placed in its
//! parent, then its joints act in declaration order, a hinge rotating about its anchor
//! (`T ← T · Trans(p) · Rot(axis, q) · Trans(−p)`), a slide translating along its axis (`T ← T · Trans(q·axis)`).
//! Coupled joints (the legs) take their value from the seed's joint-equality polynomials.
//!
//! The reach IK is damped least squares (Wampler 1986; Nakamura & Hanafusa 1986) on the 3×3 position Jacobian
//! of the hand site, with the joint ranges enforced by clamping after each step.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use super::data::AvatarData;
use super::model::{
    unit_axis, AvatarJoint, AvatarModel, Channels, JointDrive, JointKind, Side, CH_LIFT,
    NUM_CHANNELS,
};

/// Computes every pose in `data` from `data.q` (channel positions) and `data.qd`/`data.qdd` (for the torso's
/// linear velocity and acceleration): joint values (coupled legs included), body and geom poses, hand sites,
/// arm mounts. Allocation-free.
///
/// # Arguments
/// * `model` - a validated avatar model.
/// * `data` - data built from `model` by [`AvatarData::new`]; reads `q`, `qd`, `qdd`, writes the rest.
pub fn avatar_kinematics(model: &AvatarModel, data: &mut AvatarData) {
    avatar_frames(model, data);
    avatar_geom_poses(model, data);
}

/// [`avatar_kinematics`] without the geom poses: joint values, the poses of the bodies the physics
/// reads (the chains from the root to the hands, the torso and the arm mounts' bodies), hand sites, arm
/// mounts and the torso's linear velocity and acceleration — what the physics needs every step. The
/// other bodies (head, pelvis, legs: 7 of the seed's 16, with 4 of its 11 joints) and the geoms (for
/// collision and drawing) follow with [`avatar_geom_poses`], once per environment step; until then
/// their poses are those of the last call of [`avatar_geom_poses`].
pub fn avatar_frames(model: &AvatarModel, data: &mut AvatarData) {
    // Pass 1: joint values, in declaration order (coupling sources come first).
    for (j, joint) in model.joints.iter().enumerate() {
        data.joint_q[j] = match joint.drive {
            JointDrive::Channel(c) => data.q[c],
            JointDrive::Coupled { source, coef } => poly(coef, data.joint_q[source]),
        };
    }

    // Pass 2: the physics' body poses, root to leaves.
    body_poses(model, data, &physics_bodies(model), true);

    // Pass 3: sites, mounts.
    for side in Side::BOTH {
        let s = side.index();
        data.hand_pos[s] = Point3::from(data.world_from_body[model.hands[s]].translation.vector);
        let mount = &model.mounts[s];
        data.world_from_mount[s] = data.world_from_body[mount.body] * mount.body_from_mount();
    }

    // Pass 4: torso (and so mount) linear velocity/acceleration: the lift slide along its world axis.
    let torso_rot = data.world_from_body[model.torso].rotation;
    let lift_axis = model
        .joints
        .iter()
        .find(|j| j.body == model.torso)
        .map_or_else(Vector3::z, |j| torso_rot * unit_axis(j.axis).into_inner());
    data.torso_lin_vel = lift_axis * data.qd[CH_LIFT];
    data.torso_lin_acc = lift_axis * data.qdd[CH_LIFT];
}

/// Writes the poses of the bodies [`avatar_frames`] leaves out, then every geom's world pose from the
/// body poses (run [`avatar_frames`] first).
pub fn avatar_geom_poses(model: &AvatarModel, data: &mut AvatarData) {
    body_poses(model, data, &physics_bodies(model), false);
    for (g, geom) in model.geoms.iter().enumerate() {
        data.world_from_geom[g] = data.world_from_body[geom.body] * geom.body_from_geom();
    }
}

/// Most bodies [`physics_bodies`] tells apart; in a model with more, every body is posed every step.
const TRACKED_BODIES: usize = 64;

/// `needed[b]`: body `b`'s pose is read by the physics every step (the hands, the torso, the mount
/// bodies and their ancestors); all `true` for a model of more than [`TRACKED_BODIES`] bodies. Derived
/// on each call, not stored: the model's fields are public and may be changed in code, and the walk
/// costs tens of ns.
fn physics_bodies(model: &AvatarModel) -> [bool; TRACKED_BODIES] {
    if model.bodies.len() > TRACKED_BODIES {
        return [true; TRACKED_BODIES];
    }
    let mut needed = [false; TRACKED_BODIES];
    let leaves = [model.hands[0], model.hands[1], model.torso];
    let mounts = model.mounts.iter().map(|m| m.body);
    for leaf in leaves.into_iter().chain(mounts) {
        let mut body = Some(leaf);
        while let Some(b) = body.filter(|&b| !needed[b]) {
            needed[b] = true;
            body = model.bodies[b].parent;
        }
    }
    needed
}

/// Poses, root to leaves, of the bodies `b` with `needed[b] == wanted` (a body past
/// [`TRACKED_BODIES`] counts as needed, as all are then); their parents must be posed already or be
/// posed by this call.
/// Joints are grouped by body in increasing body order.
fn body_poses(
    model: &AvatarModel,
    data: &mut AvatarData,
    needed: &[bool; TRACKED_BODIES],
    wanted: bool,
) {
    let mut next_joint = 0;
    for (b, body) in model.bodies.iter().enumerate() {
        let first_joint = next_joint;
        while next_joint < model.joints.len() && model.joints[next_joint].body == b {
            next_joint += 1;
        }
        if needed.get(b).copied().unwrap_or(true) != wanted {
            continue;
        }
        let world_from_parent = body
            .parent
            .map_or_else(Isometry3::identity, |p| data.world_from_body[p]);
        let mut pose = world_from_parent * body.parent_from_body();
        for j in first_joint..next_joint {
            apply_joint(&mut pose, &model.joints[j], data.joint_q[j]);
        }
        data.world_from_body[b] = pose;
    }
}

/// World position of `side`'s hand site for lift `lift` and arm channels `q_arm = [shoulder1, shoulder2,
/// elbow]`, without an [`AvatarData`]. Allocation-free.
pub fn hand_position(model: &AvatarModel, lift: f64, side: Side, q_arm: [f64; 3]) -> Point3<f64> {
    hand_position_jacobian(model, lift, side, q_arm).0
}

/// World position of `side`'s hand site and its 3×3 position Jacobian with respect to
/// `q_arm = [shoulder1, shoulder2, elbow]` (column k = ∂p/∂q_k, m/rad). Allocation-free.
pub fn hand_position_jacobian(
    model: &AvatarModel,
    lift: f64,
    side: Side,
    q_arm: [f64; 3],
) -> (Point3<f64>, Matrix3<f64>) {
    let mut channels: Channels = [0.0; NUM_CHANNELS];
    channels[CH_LIFT] = lift;
    let arm = side.arm_channels();
    for (k, &c) in arm.iter().enumerate() {
        channels[c] = q_arm[k];
    }

    // The chain root → hand, on a fixed-size stack.
    let mut chain = [0usize; AvatarModel::MAX_DEPTH];
    let mut depth = 0;
    let mut at = Some(model.hands[side.index()]);
    while let Some(b) = at {
        if depth == chain.len() {
            break; // validate() rules this out
        }
        chain[depth] = b;
        depth += 1;
        at = model.bodies[b].parent;
    }

    // Forward pass, remembering each arm joint's world anchor and axis.
    let mut anchors = [Point3::origin(); 3];
    let mut axes = [Vector3::zeros(); 3];
    let mut kinds = [JointKind::Hinge; 3];
    let mut pose = Isometry3::identity();
    for &b in chain[..depth].iter().rev() {
        pose *= model.bodies[b].parent_from_body();
        for (j, joint) in model.joints.iter().enumerate().filter(|(_, j)| j.body == b) {
            if let JointDrive::Channel(c) = joint.drive {
                if let Some(k) = arm.iter().position(|&a| a == c) {
                    anchors[k] = pose * Point3::from(joint.pos);
                    axes[k] = pose.rotation * unit_axis(joint.axis).into_inner();
                    kinds[k] = joint.kind;
                }
            }
            apply_joint(&mut pose, joint, joint_value(model, &channels, j));
        }
    }
    let p = Point3::from(pose.translation.vector);
    let mut jac = Matrix3::zeros();
    for k in 0..3 {
        let col = match kinds[k] {
            JointKind::Hinge => axes[k].cross(&(p - anchors[k])),
            JointKind::Slide => axes[k],
        };
        jac.set_column(k, &col);
    }
    (p, jac)
}

/// Options of [`solve_hand_reach_with`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ReachOptions {
    /// Damping λ of the least-squares step, m (`Δq = Jᵀ(JJᵀ + λ²I)⁻¹e`), applied in full while the hand is
    /// farther than `damping_fade` from the target and scaled by `|e| / damping_fade` closer in.
    pub damping: f64,
    /// Distance below which the damping fades linearly to zero, m.
    pub damping_fade: f64,
    /// Iteration limit.
    pub max_iters: usize,
    /// Stop when the hand is this close to the target, m.
    pub tolerance: f64,
    /// Largest joint step per iteration (∞-norm), rad.
    pub max_step: f64,
}

impl Default for ReachOptions {
    fn default() -> Self {
        Self {
            damping: 0.02,
            damping_fade: 0.02,
            max_iters: 200,
            tolerance: 1e-6,
            max_step: 0.3,
        }
    }
}

/// Position IK of `side`'s human arm with [`ReachOptions::default`]; see [`solve_hand_reach_with`].
pub fn solve_hand_reach(
    model: &AvatarModel,
    lift: f64,
    side: Side,
    target_world: Point3<f64>,
    q_init: [f64; 3],
) -> ([f64; 3], f64) {
    solve_hand_reach_with(
        model,
        lift,
        side,
        target_world,
        q_init,
        &ReachOptions::default(),
    )
}

/// Position IK of `side`'s 3-DoF human arm: finds `[shoulder1, shoulder2, elbow]` inside the channel ranges
/// that put the hand site at `target_world`, the torso at `lift`. Allocation-free.
///
/// # Arguments
/// * `q_init` - start (clamped into the ranges); the solution is the one reached from it.
///
/// # Returns
/// The best joint vector found and its residual `|p_hand − target|` in metres. A target out of reach gives
/// the closest posture found and a positive residual; a non-finite target gives the clamped `q_init` and
/// `f64::INFINITY`.
pub fn solve_hand_reach_with(
    model: &AvatarModel,
    lift: f64,
    side: Side,
    target_world: Point3<f64>,
    q_init: [f64; 3],
    options: &ReachOptions,
) -> ([f64; 3], f64) {
    let arm = side.arm_channels();
    let clamp = |q: [f64; 3]| {
        let mut out = q;
        for (k, &c) in arm.iter().enumerate() {
            out[k] = model.channels[c].clamp(if q[k].is_finite() { q[k] } else { 0.0 });
        }
        out
    };
    let mut q = clamp(q_init);
    if !target_world.coords.iter().all(|x| x.is_finite()) || !lift.is_finite() {
        return (q, f64::INFINITY);
    }
    let lambda2 = options.damping * options.damping;
    let (mut best_q, mut best_res) = (q, f64::INFINITY);
    for _ in 0..=options.max_iters {
        let (p, jac) = hand_position_jacobian(model, lift, side, q);
        let e = target_world - p;
        let res = e.norm();
        if res < best_res {
            (best_q, best_res) = (q, res);
        }
        if res < options.tolerance {
            break;
        }
        // Damping fades out near the target (Gauss–Newton's fast final convergence), stays away from it
        // (robust near singular postures).
        let fade = (res / options.damping_fade).min(1.0);
        let jjt = jac * jac.transpose() + Matrix3::identity() * (lambda2 * fade * fade);
        let Some(y) = jjt.lu().solve(&e) else { break };
        let mut dq = jac.transpose() * y;
        let largest = dq.amax();
        if largest > options.max_step {
            dq *= options.max_step / largest;
        }
        q = clamp([q[0] + dq[0], q[1] + dq[1], q[2] + dq[2]]);
    }
    (best_q, best_res)
}

/// Value of joint `j` for channel vector `channels` (couplings evaluated recursively).
fn joint_value(model: &AvatarModel, channels: &Channels, j: usize) -> f64 {
    match model.joints[j].drive {
        JointDrive::Channel(c) => channels[c],
        JointDrive::Coupled { source, coef } => poly(coef, joint_value(model, channels, source)),
    }
}

fn poly(coef: [f64; 3], x: f64) -> f64 {
    coef[0] + x * (coef[1] + x * coef[2])
}

/// `pose ← pose · J(q)` for one joint (see the module docs).
fn apply_joint(pose: &mut Isometry3<f64>, joint: &AvatarJoint, q: f64) {
    let axis = unit_axis(joint.axis);
    match joint.kind {
        JointKind::Slide => *pose *= Translation3::from(axis.into_inner() * q),
        JointKind::Hinge => {
            let p = Vector3::from(joint.pos);
            let rot = UnitQuaternion::from_axis_angle(&axis, q);
            // Trans(p) · Rot · Trans(−p) = (p − Rot·p, Rot)
            let about_anchor = Isometry3::from_parts(Translation3::from(p - rot * p), rot);
            *pose *= about_anchor;
        }
    }
}

//! The flat observation vector and its documented layout (name → slice).
//!
//! Everything a controller needs and nothing hidden: the expert reads exactly this vector. World
//! frame, SI units. Rotations are the first two columns of the rotation matrix (continuous, 6 numbers).

use nalgebra::{Point3, UnitQuaternion, Vector3};

use crate::model::NQ;
use crate::scene::avatar::{Side, NUM_CHANNELS};
use crate::scene::grasp::Holder;
use crate::task::Stage;

use super::state::SimState;
use super::world::World;

/// Indices of the continuous joints (J1, J3, J5, J7) and the limited ones (J2, J4, J6).
pub const CONTINUOUS: [usize; 4] = [0, 2, 4, 6];
/// Limited joints.
pub const LIMITED: [usize; 3] = [1, 3, 5];

/// One named field of the observation: `[start, start + len)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Field name, e.g. `main/q_sincos`.
    pub name: String,
    /// First index.
    pub start: usize,
    /// Number of entries.
    pub len: usize,
    /// What it holds, with units.
    pub doc: &'static str,
}

/// The observation layout.
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationLayout {
    /// Fields in order.
    pub fields: Vec<Field>,
    /// Total length.
    pub size: usize,
}

impl ObservationLayout {
    /// The layout of this environment's observation.
    pub fn new() -> Self {
        let mut fields = Vec::new();
        let mut n = 0;
        let mut add = |name: String, len: usize, doc: &'static str| {
            fields.push(Field {
                name,
                start: n,
                len,
                doc,
            });
            n += len;
        };
        for arm in ["main", "secondary"] {
            add(
                format!("{arm}/q_sincos"),
                8,
                "sin, cos of the continuous joints J1, J3, J5, J7 (interleaved)",
            );
            add(format!("{arm}/q_limited"), 3, "J2, J4, J6 positions (rad)");
            add(format!("{arm}/qd"), NQ, "joint velocities J1..J7 (rad/s)");
            add(
                format!("{arm}/gripper"),
                1,
                "gripper state, 0 open .. 1 closed",
            );
            add(
                format!("{arm}/tool_pos"),
                3,
                "tool centre point position (world, m)",
            );
            add(
                format!("{arm}/tool_rot6"),
                6,
                "tool orientation: rotation-matrix columns x, y (world)",
            );
            add(
                format!("{arm}/joint_target"),
                NQ,
                "current joint targets of the built-in PID (rad, unwrapped)",
            );
        }
        add(
            "avatar/channels".into(),
            NUM_CHANNELS,
            "lift (m), shoulder1, shoulder2, elbow right then left (rad)",
        );
        add(
            "avatar/channel_velocities".into(),
            NUM_CHANNELS,
            "their velocities (m/s, rad/s)",
        );
        add(
            "avatar/hand_pos".into(),
            6,
            "right then left hand position (world, m)",
        );
        add(
            "avatar/hand_vel".into(),
            6,
            "right then left hand velocity (world, m/s)",
        );
        add("tube/pos".into(), 3, "tube centre (world, m)");
        add(
            "tube/rot6".into(),
            6,
            "tube orientation: columns x (the axis) and y",
        );
        add("tube/lin_vel".into(), 3, "tube centre velocity (m/s)");
        add("tube/ang_vel".into(), 3, "tube angular velocity (rad/s)");
        add(
            "grasp/flags".into(),
            4,
            "right hand, left hand, main gripper, secondary gripper hold the tube (0/1)",
        );
        add(
            "grasp/arcs".into(),
            4,
            "their anchor on the tube axis, m from the centre (0 when not holding)",
        );
        add("stage/one_hot".into(), 8, "current stage 1..8");
        add(
            "stage/progress".into(),
            1,
            "time in stage / nominal stage duration (clipped to 2)",
        );
        add(
            "goal/main".into(),
            3,
            "main arm sub-goal point (world, m): its grasp point or tracing target",
        );
        add(
            "goal/secondary".into(),
            3,
            "secondary arm sub-goal point (world, m)",
        );
        add(
            "goal/active".into(),
            2,
            "which arm's sub-goal is active (main, secondary)",
        );
        Self { fields, size: n }
    }

    /// The field called `name`.
    pub fn field(&self, name: &str) -> Option<&Field> {
        self.fields.iter().find(|f| f.name == name)
    }
}

impl Default for ObservationLayout {
    fn default() -> Self {
        Self::new()
    }
}

fn push3(out: &mut [f32], k: &mut usize, v: &Vector3<f64>) {
    for i in 0..3 {
        out[*k + i] = v[i] as f32;
    }
    *k += 3;
}

fn push_rot6(out: &mut [f32], k: &mut usize, q: &UnitQuaternion<f64>) {
    let m = q.to_rotation_matrix();
    for c in 0..2 {
        for r in 0..3 {
            out[*k] = m[(r, c)] as f32;
            *k += 1;
        }
    }
}

/// The sub-goals `(main, secondary, active)` of the current stage.
pub struct SubGoals {
    /// Main arm target point (world).
    pub main: Point3<f64>,
    /// Secondary arm target point (world).
    pub secondary: Point3<f64>,
    /// Which is active.
    pub active: [bool; 2],
}

/// Writes the observation of `state` into `out` (length `layout.size`). Allocation-free.
pub fn write_observation(
    world: &World,
    state: &SimState,
    goals: &SubGoals,
    nominal_duration: f64,
    out: &mut [f32],
) {
    let mut k = 0;
    for arm in 0..2 {
        let s = &state.arms[arm];
        for &j in &CONTINUOUS {
            out[k] = s.q[j].sin() as f32;
            out[k + 1] = s.q[j].cos() as f32;
            k += 2;
        }
        for &j in &LIMITED {
            out[k] = s.q[j] as f32;
            k += 1;
        }
        for j in 0..NQ {
            out[k] = s.qd[j] as f32;
            k += 1;
        }
        out[k] = state.gripper[arm] as f32;
        k += 1;
        push3(out, &mut k, &world.data.tool[arm].coords);
        let tool_rot =
            world.data.world_from_base[arm].rotation * world.data.arms[arm].base_from_tool.rotation;
        push_rot6(out, &mut k, &tool_rot);
        for j in 0..NQ {
            out[k] = state.joint_target[arm][j] as f32;
            k += 1;
        }
    }
    for c in 0..NUM_CHANNELS {
        out[k] = state.avatar.q[c] as f32;
        k += 1;
    }
    for c in 0..NUM_CHANNELS {
        out[k] = state.avatar.qd[c] as f32;
        k += 1;
    }
    for side in [Side::Right, Side::Left] {
        push3(out, &mut k, &state.avatar.hand(side).coords);
    }
    for side in [Side::Right, Side::Left] {
        push3(out, &mut k, &hand_velocity(world, state, side));
    }
    push3(out, &mut k, &state.tube.position.coords);
    push_rot6(out, &mut k, &state.tube.orientation);
    push3(out, &mut k, &state.tube.linear_velocity);
    push3(out, &mut k, &state.tube.angular_velocity);
    for h in Holder::ALL {
        out[k] = if state.grasps.holds(h) { 1.0 } else { 0.0 };
        k += 1;
    }
    for h in Holder::ALL {
        out[k] = state.grasps.get(h).map_or(0.0, |g| g.arc as f32);
        k += 1;
    }
    for st in Stage::ALL {
        out[k] = if st == state.stage { 1.0 } else { 0.0 };
        k += 1;
    }
    out[k] = if nominal_duration > 0.0 {
        (state.stage_time / nominal_duration).min(2.0) as f32
    } else {
        0.0
    };
    k += 1;
    push3(out, &mut k, &goals.main.coords);
    push3(out, &mut k, &goals.secondary.coords);
    out[k] = goals.active[0] as u8 as f32;
    out[k + 1] = goals.active[1] as u8 as f32;
    k += 2;
    debug_assert_eq!(k, out.len());
}

/// World velocity of a hand: the torso's motion plus the arm channels through the hand Jacobian.
pub(crate) fn hand_velocity(world: &World, state: &SimState, side: Side) -> Vector3<f64> {
    let [a, b, c] = side.arm_channels();
    let q = &state.avatar.q;
    let (_, jac) = crate::scene::avatar::hand_position_jacobian(
        &world.model.avatar,
        q[0],
        side,
        [q[a], q[b], q[c]],
    );
    let qd = Vector3::new(state.avatar.qd[a], state.avatar.qd[b], state.avatar.qd[c]);
    jac * qd + Vector3::new(0.0, 0.0, state.avatar.qd[0])
}

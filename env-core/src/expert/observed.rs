//! Decoding the flat observation into the quantities the expert uses (it sees nothing else).

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};

use crate::env::observation::{ObservationLayout, CONTINUOUS, LIMITED};
use crate::model::NQ;
use crate::scene::avatar::Channels;
use crate::task::Stage;

/// The observation, decoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Observed {
    /// Joint positions per arm (continuous joints in (−π, π]).
    pub q: [[f64; NQ]; 2],
    /// Joint velocities per arm.
    pub qd: [[f64; NQ]; 2],
    /// Gripper states.
    pub gripper: [f64; 2],
    /// Tool centre points (world).
    pub tool_pos: [Point3<f64>; 2],
    /// Tool orientations (world).
    pub tool_rot: [UnitQuaternion<f64>; 2],
    /// The built-in PID's joint targets (unwrapped).
    pub joint_target: [[f64; NQ]; 2],
    /// Worker channels.
    pub channels: Channels,
    /// Worker channel velocities.
    pub channel_velocities: Channels,
    /// Hands `[right, left]` (world).
    pub hand: [Point3<f64>; 2],
    /// Hand velocities.
    pub hand_vel: [Vector3<f64>; 2],
    /// Tube centre.
    pub tube_pos: Point3<f64>,
    /// Tube orientation.
    pub tube_rot: UnitQuaternion<f64>,
    /// Grasp flags `[right hand, left hand, main gripper, secondary gripper]`.
    pub holds: [bool; 4],
    /// Grasp anchors on the tube axis (m).
    pub arcs: [f64; 4],
    /// Stage.
    pub stage: Stage,
    /// Stage progress (time / nominal duration).
    pub progress: f64,
    /// Sub-goal points `[main, secondary]`.
    pub goal: [Point3<f64>; 2],
}

/// Offsets of the fields, resolved once from the layout.
#[derive(Debug, Clone)]
pub struct ObservationIndex {
    size: usize,
    arm: [[usize; 6]; 2],
    channels: usize,
    channel_velocities: usize,
    hand_pos: usize,
    hand_vel: usize,
    tube_pos: usize,
    tube_rot: usize,
    flags: usize,
    arcs: usize,
    stage: usize,
    progress: usize,
    goal: [usize; 2],
}

impl ObservationIndex {
    /// Resolves the field offsets of `layout`.
    pub fn new(layout: &ObservationLayout) -> Self {
        let at = |name: &str| {
            layout
                .field(name)
                .unwrap_or_else(|| panic!("observation field `{name}`"))
                .start
        };
        let arm = |p: &str| {
            [
                at(&format!("{p}/q_sincos")),
                at(&format!("{p}/q_limited")),
                at(&format!("{p}/qd")),
                at(&format!("{p}/gripper")),
                at(&format!("{p}/tool_pos")),
                at(&format!("{p}/joint_target")),
            ]
        };
        Self {
            size: layout.size,
            arm: [arm("main"), arm("secondary")],
            channels: at("avatar/channels"),
            channel_velocities: at("avatar/channel_velocities"),
            hand_pos: at("avatar/hand_pos"),
            hand_vel: at("avatar/hand_vel"),
            tube_pos: at("tube/pos"),
            tube_rot: at("tube/rot6"),
            flags: at("grasp/flags"),
            arcs: at("grasp/arcs"),
            stage: at("stage/one_hot"),
            progress: at("stage/progress"),
            goal: [at("goal/main"), at("goal/secondary")],
        }
    }

    /// Observation length.
    pub fn size(&self) -> usize {
        self.size
    }

    /// Decodes `obs`.
    pub fn decode(&self, obs: &[f32]) -> Observed {
        let f = |i: usize| f64::from(obs[i]);
        let p3 = |i: usize| Point3::new(f(i), f(i + 1), f(i + 2));
        let v3 = |i: usize| Vector3::new(f(i), f(i + 1), f(i + 2));
        let rot6 = |i: usize| {
            let x = v3(i).normalize();
            let y = (v3(i + 3) - x * x.dot(&v3(i + 3))).normalize();
            let m = Matrix3::from_columns(&[x, y, x.cross(&y)]);
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m))
        };
        let mut o = Observed {
            q: [[0.0; NQ]; 2],
            qd: [[0.0; NQ]; 2],
            gripper: [0.0; 2],
            tool_pos: [Point3::origin(); 2],
            tool_rot: [UnitQuaternion::identity(); 2],
            joint_target: [[0.0; NQ]; 2],
            channels: [0.0; 7],
            channel_velocities: [0.0; 7],
            hand: [Point3::origin(); 2],
            hand_vel: [Vector3::zeros(); 2],
            tube_pos: p3(self.tube_pos),
            tube_rot: rot6(self.tube_rot),
            holds: [false; 4],
            arcs: [0.0; 4],
            stage: Stage::Squat,
            progress: f(self.progress),
            goal: [p3(self.goal[0]), p3(self.goal[1])],
        };
        for a in 0..2 {
            let [sc, lim, qd, g, tp, jt] = self.arm[a];
            for (k, &j) in CONTINUOUS.iter().enumerate() {
                o.q[a][j] = f(sc + 2 * k).atan2(f(sc + 2 * k + 1));
            }
            for (k, &j) in LIMITED.iter().enumerate() {
                o.q[a][j] = f(lim + k);
            }
            for j in 0..NQ {
                o.qd[a][j] = f(qd + j);
                o.joint_target[a][j] = f(jt + j);
            }
            o.gripper[a] = f(g);
            o.tool_pos[a] = p3(tp);
            o.tool_rot[a] = rot6(tp + 3);
        }
        for c in 0..7 {
            o.channels[c] = f(self.channels + c);
            o.channel_velocities[c] = f(self.channel_velocities + c);
        }
        for s in 0..2 {
            o.hand[s] = p3(self.hand_pos + 3 * s);
            o.hand_vel[s] = v3(self.hand_vel + 3 * s);
        }
        for h in 0..4 {
            o.holds[h] = obs[self.flags + h] > 0.5;
            o.arcs[h] = f(self.arcs + h);
        }
        let stage = (0..8)
            .max_by(|&a, &b| obs[self.stage + a].total_cmp(&obs[self.stage + b]))
            .unwrap_or(0);
        o.stage = Stage::ALL[stage];
        o
    }
}

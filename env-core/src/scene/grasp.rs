//! Compliant grasps: spring–damper attachments between a holder (a human hand or a gripper's tool
//! centre point) and an anchor point on the tube's axis.
//!
//! A grasp is created when the holder closes within `capture_distance` of the tube axis; its tube
//! anchor is the closest axis point at that moment (arc coordinate `s`). While it lasts, a force
//! `F = k (p_holder − p_anchor) + c (v_holder − v_anchor)` pulls the tube toward the holder and `−F`
//! acts on the holder (on an arm through its Jacobian). It is released when the holder opens, or
//! breaks (slips) when the force exceeds `break_force`.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::avatar::Side;
use super::tube::{TubeLoad, TubeModel, TubeState};

/// Who holds the tube.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Holder {
    /// The worker's right hand.
    RightHand = 0,
    /// The worker's left hand.
    LeftHand = 1,
    /// The main (right) arm's gripper.
    MainGripper = 2,
    /// The secondary (left) arm's gripper.
    SecondaryGripper = 3,
}

impl Holder {
    /// All holders in index order.
    pub const ALL: [Holder; 4] = [
        Holder::RightHand,
        Holder::LeftHand,
        Holder::MainGripper,
        Holder::SecondaryGripper,
    ];

    /// The grippers, indexed by arm (0 main, 1 secondary).
    pub const GRIPPERS: [Holder; 2] = [Holder::MainGripper, Holder::SecondaryGripper];

    /// Index into per-holder arrays (`Grasps::slots`, `StepInfo::grasp_forces`, …).
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The gripper of arm `arm` (0 main, 1 secondary; `arm` must be 0 or 1).
    pub const fn gripper(arm: usize) -> Holder {
        Holder::GRIPPERS[arm]
    }

    /// The arm index (0 main, 1 secondary) of a gripper; `None` for a hand.
    pub const fn arm(self) -> Option<usize> {
        match self {
            Holder::RightHand | Holder::LeftHand => None,
            Holder::MainGripper => Some(0),
            Holder::SecondaryGripper => Some(1),
        }
    }

    /// Whether this is one of the worker's hands.
    pub const fn is_hand(self) -> bool {
        self.arm().is_none()
    }

    /// The side of a hand, or the side of the worker on which a gripper's arm is mounted.
    pub const fn side(self) -> Side {
        match self {
            Holder::RightHand => Side::Right,
            Holder::LeftHand => Side::Left,
            Holder::MainGripper => Side::MAIN,
            Holder::SecondaryGripper => Side::SECONDARY,
        }
    }

    /// Short name used in observation layouts and info dicts.
    pub fn name(self) -> &'static str {
        match self {
            Holder::RightHand => "right_hand",
            Holder::LeftHand => "left_hand",
            Holder::MainGripper => "main_gripper",
            Holder::SecondaryGripper => "secondary_gripper",
        }
    }
}

/// Grasp parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GraspModel {
    /// Maximum distance from holder point to tube axis at which closing captures the tube (m).
    pub capture_distance: f64,
    /// Spring stiffness of a hand grasp (N/m).
    pub hand_stiffness: f64,
    /// Damping of a hand grasp (N·s/m).
    pub hand_damping: f64,
    /// Spring stiffness of a gripper grasp (N/m).
    pub gripper_stiffness: f64,
    /// Damping of a gripper grasp (N·s/m).
    pub gripper_damping: f64,
    /// Force above which a grasp slips and is lost (N).
    pub break_force: f64,
}

impl Default for GraspModel {
    fn default() -> Self {
        Self {
            capture_distance: 0.02,
            hand_stiffness: 4000.0,
            hand_damping: 60.0,
            gripper_stiffness: 3000.0,
            gripper_damping: 40.0,
            break_force: 150.0,
        }
    }
}

/// One active grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grasp {
    /// Arc coordinate of the anchor on the tube axis (m from the centre).
    pub arc: f64,
    /// Rest offset of the holder point from the axis anchor, in the tube's body frame (m): a hand
    /// wraps the tube where it closes (no pull toward the axis); a gripper centres it (zero).
    #[serde(default)]
    pub offset: Vector3<f64>,
    /// Last force on the tube from this grasp (world, N); the holder feels the opposite.
    pub force: Vector3<f64>,
}

/// The four holders' grasps.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Grasps {
    /// Active grasp per holder, indexed by `Holder as usize`.
    pub slots: [Option<Grasp>; 4],
}

impl Grasps {
    /// Whether `h` holds the tube.
    pub fn holds(&self, h: Holder) -> bool {
        self.slots[h.index()].is_some()
    }
    /// The grasp of `h`, if it holds.
    pub fn get(&self, h: Holder) -> Option<&Grasp> {
        self.slots[h.index()].as_ref()
    }
    /// The slot of `h` (to make, change or release its grasp).
    pub fn slot_mut(&mut self, h: Holder) -> &mut Option<Grasp> {
        &mut self.slots[h.index()]
    }
    /// Number of active grasps.
    pub fn count(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }
    /// Releases every grasp.
    pub fn clear(&mut self) {
        self.slots = [None; 4];
    }
}

/// Distance from `p` to the tube's axis segment.
pub fn distance_to_axis(model: &TubeModel, tube: &TubeState, p: &Point3<f64>) -> f64 {
    let s = tube.closest_arc(model, p);
    (p - tube.axis_point(s)).norm()
}

/// Updates one holder's grasp from its closing command: captures when `closed` and within reach,
/// releases when open. A hand (`keep_offset`) keeps its offset from the axis as the grasp's rest
/// offset; a gripper centres the tube. Returns `true` if a new grasp was made.
pub fn update_grasp(
    grasp: &GraspModel,
    tube_model: &TubeModel,
    tube: &TubeState,
    slot: &mut Option<Grasp>,
    holder_point: &Point3<f64>,
    closed: bool,
    keep_offset: bool,
) -> bool {
    match (closed, slot.is_some()) {
        (false, true) => {
            *slot = None;
            false
        }
        (true, false)
            if distance_to_axis(tube_model, tube, holder_point) <= grasp.capture_distance =>
        {
            let arc = tube.closest_arc(tube_model, holder_point);
            let offset = if keep_offset {
                tube.orientation.inverse() * (holder_point - tube.axis_point(arc))
            } else {
                Vector3::zeros()
            };
            *slot = Some(Grasp {
                arc,
                offset,
                force: Vector3::zeros(),
            });
            true
        }
        _ => false,
    }
}

/// Computes the grasp force of `holder`, adds it to the tube's `load`, stores it in the grasp and
/// returns it (force on the tube; the holder receives the opposite). Breaks the grasp (sets the slot
/// to `None`) when the force exceeds `break_force`.
#[allow(clippy::too_many_arguments)]
pub fn grasp_force(
    grasp: &GraspModel,
    holder: Holder,
    tube: &TubeState,
    slot: &mut Option<Grasp>,
    holder_point: &Point3<f64>,
    holder_velocity: &Vector3<f64>,
    load: &mut TubeLoad,
) -> Vector3<f64> {
    let Some(g) = slot.as_mut() else {
        return Vector3::zeros();
    };
    let (k, c) = if holder.is_hand() {
        (grasp.hand_stiffness, grasp.hand_damping)
    } else {
        (grasp.gripper_stiffness, grasp.gripper_damping)
    };
    let anchor = tube.axis_point(g.arc) + tube.orientation * g.offset;
    let v_anchor = tube.point_velocity(&anchor);
    let f = k * (holder_point - anchor) + c * (holder_velocity - v_anchor);
    if f.norm() > grasp.break_force {
        *slot = None;
        return Vector3::zeros();
    }
    g.force = f;
    load.add_at(tube, &f, &anchor);
    f
}

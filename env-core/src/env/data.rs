//! The scene's data: everything the steps write besides the serialised [`super::SimState`]
//! (MuJoCo's `mjData`): kinematics and collision scratch, and the per-step outputs. All of it is
//! recomputed from the state (`reset`, `set_state`), so it is never serialised.

use nalgebra::{Isometry3, Point3};

use crate::collision::CollisionData;
use crate::dynamics::ArmData;

use super::model::SceneModel;

/// What each step writes. On every field: what writes it, and when.
#[derive(Debug, Clone)]
pub struct SceneData {
    /// Per-arm kinematics and dynamics scratch `[main, secondary]`: forward kinematics by
    /// `World::refresh_kinematics` (end of each physics step, reset, `set_state`); torques and the
    /// grasp reaction by `physics_step`'s arm stage.
    pub arms: [ArmData; 2],
    /// Collision geom poses and pair masks: `World::refresh_collision` (once per env step in
    /// `contact_check`, at reset and in `set_state`).
    pub collision: CollisionData,
    /// World pose of each arm base: `World::update_bases` (each physics step, with the torso).
    pub world_from_base: [Isometry3<f64>; 2],
    /// Tool centre points (world): `World::update_bases`, with the arm bases.
    pub tool: [Point3<f64>; 2],
    /// Robot–human distance (m): `contact_check` at the end of each env step; reset; `set_state`.
    pub human_distance: f64,
    /// Whether robot and human were in contact in the current env step: cleared by
    /// `SceneData::clear_step_outputs` (env step start, reset, `set_state`), set by `contact_check`.
    pub contact_in_step: bool,
    /// Sum of the normalised effort over the current env step's physics steps: cleared by
    /// `SceneData::clear_step_outputs` (as above), added to by each `physics_step`.
    pub effort_in_step: f64,
    /// Whether the arm–tube pairs of each gripper are masked as holding (`None`: not yet set):
    /// `World::refresh_collision` when a gripper's holding changes.
    pub holding_masked: [Option<bool>; 2],
}

impl SceneData {
    /// Fresh data for `model` (poses at the identity, no contact seen yet).
    pub(crate) fn new(model: &SceneModel) -> Self {
        Self {
            arms: [ArmData::new(&model.arm), ArmData::new(&model.arm)],
            collision: CollisionData::new(&model.collision),
            world_from_base: [Isometry3::identity(); 2],
            tool: [Point3::origin(); 2],
            human_distance: f64::INFINITY,
            contact_in_step: false,
            effort_in_step: 0.0,
            holding_masked: [None; 2],
        }
    }

    /// Clears the per-env-step outputs (`contact_in_step`, `effort_in_step`): when an env step
    /// starts, and at reset / `set_state` (whose info has seen no contact).
    pub(crate) fn clear_step_outputs(&mut self) {
        self.contact_in_step = false;
        self.effort_in_step = 0.0;
    }
}

//! Why an episode failed: a typed, allocation-free reason, and the one test that detects it.
//!
//! The checks run once per environment step, after its physics steps, in a fixed order (the first
//! that holds is the reason): divergence, robot–human contact, tube dropped, main grasp lost, tracing
//! lost, secondary grasp lost. See docs/stages.md for what each stage requires.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::scene::grasp::Holder;
use crate::task::Stage;

use super::config::EnvConfig;
use super::data::SceneData;
use super::state::SimState;

/// Why an episode failed. Serialised (state JSON) and shown (info dicts) as its snake_case name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// A robot–human contact with `terminate_on_contact` set.
    HumanContact,
    /// The lifted tube is held by nobody.
    TubeDropped,
    /// The main gripper let go of the tube from stage 3 on.
    MainGraspLost,
    /// The main gripper no longer follows the carrying hand (tracing error above the tolerance).
    TracingLost,
    /// The secondary gripper let go after the worker released the tube (stage 8).
    SecondaryGraspLost,
    /// The simulation state became invalid (non-finite or absurd values).
    Diverged,
}

impl Failure {
    /// Every failure, in the order in which the step checks them (the module docs).
    pub const ALL: [Failure; 6] = [
        Failure::Diverged,
        Failure::HumanContact,
        Failure::TubeDropped,
        Failure::MainGraspLost,
        Failure::TracingLost,
        Failure::SecondaryGraspLost,
    ];

    /// The snake_case name (`"human_contact"`, `"tube_dropped"`, …), as in the state JSON.
    pub const fn as_str(self) -> &'static str {
        match self {
            Failure::HumanContact => "human_contact",
            Failure::TubeDropped => "tube_dropped",
            Failure::MainGraspLost => "main_grasp_lost",
            Failure::TracingLost => "tracing_lost",
            Failure::SecondaryGraspLost => "secondary_grasp_lost",
            Failure::Diverged => "diverged",
        }
    }

    /// Whether the robot lost the tube: the drop penalty applies to every such ending, so that
    /// letting go (or being dragged off the hand) is never a cheap way out of a stage.
    pub const fn loses_tube(self) -> bool {
        matches!(
            self,
            Failure::TubeDropped
                | Failure::MainGraspLost
                | Failure::TracingLost
                | Failure::SecondaryGraspLost
        )
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The failure of the step that ended in `state`, if any: `diverged` when the physics stopped on an
/// invalid state, else (unless the variant was just completed) the first failed requirement.
/// `tracking_error_yz` is the step's tracing error ([`super::tracking_error_yz`]).
pub(crate) fn detect_failure(
    data: &SceneData,
    state: &SimState,
    config: &EnvConfig,
    diverged: bool,
    tracking_error_yz: f64,
) -> Option<Failure> {
    let holds = |h| state.grasps.holds(h);
    if diverged {
        Some(Failure::Diverged)
    } else if state.status.success {
        None
    } else if data.contact_in_step && config.terminate_on_contact {
        Some(Failure::HumanContact)
    } else if state.lifted && state.grasps.count() == 0 {
        Some(Failure::TubeDropped)
    } else if state.stage >= Stage::Stand && !holds(Holder::MainGripper) {
        Some(Failure::MainGraspLost)
    } else if tracking_error_yz > config.tracing_tolerance {
        // The worker carries the tube; a gripper that does not follow the hand is dragged along.
        Some(Failure::TracingLost)
    } else if state.stage == Stage::Install
        && state.script.phase >= 1
        && !holds(Holder::SecondaryGripper)
    {
        Some(Failure::SecondaryGraspLost)
    } else {
        None
    }
}

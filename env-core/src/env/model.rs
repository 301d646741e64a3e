//! The scene's model: everything that never changes within an episode (MuJoCo's `mjModel`), built
//! once by [`crate::env::Env::new`] from the configuration and shared by the env's clones (the envs of
//! a batch: one copy in cache instead of N) until a model-mismatch episode writes its own.

use crate::collision::CollisionModel;
use crate::control::CascadePidGains;
use crate::dynamics::StepParams;
use crate::error::Result;
use crate::model::ArmModel;
use crate::scene::avatar::AvatarModel;
use crate::scene::collision_world::{build_collision_world, SceneGeoms};

use super::action::ActionCodec;
use super::config::EnvConfig;

/// The constant scene: models of both arms (Gen3), the worker, the collision world, the arms' step
/// parameters and their controller's gains. Written once, when the [`crate::env::Env`] is built.
#[derive(Debug, Clone)]
pub struct SceneModel {
    /// The arm model (both arms are Gen3).
    pub arm: ArmModel,
    /// The worker's model.
    pub avatar: AvatarModel,
    /// The collision model of the whole scene.
    pub collision: CollisionModel,
    /// Indices of the scene's geoms in [`SceneModel::collision`].
    pub geoms: SceneGeoms,
    /// The arms' step parameters (armature, joint damping, torque limits) from the configuration.
    pub step_params: StepParams,
    /// Gains of both arms' cascade PID (joint control modes).
    pub pid_gains: CascadePidGains,
    /// How actions decode into commands under the configuration's control mode and limits.
    pub codec: ActionCodec,
}

impl SceneModel {
    /// The scene for `config`.
    ///
    /// # Errors
    /// A collision model that cannot be built (as [`build_collision_world`]).
    pub(crate) fn build(config: &EnvConfig) -> Result<Self> {
        let arm = ArmModel::gen3();
        let avatar = AvatarModel::default();
        let (collision, geoms) = build_collision_world(&arm, &avatar, &config.tube)?;
        let step_params = StepParams {
            armature: config.armature,
            damping: config.joint_damping,
            torque_limit: config.torque_limit,
        };
        let codec = ActionCodec::new(&arm, config);
        Ok(Self {
            arm,
            avatar,
            collision,
            geoms,
            step_params,
            pid_gains: CascadePidGains::gen3_500hz(),
            codec,
        })
    }
}

//! The SRL world: the avatar, the two arms on its back, the tube, their grasps and the collision world.

pub mod avatar;
pub mod collision_world;

pub mod grasp;
pub mod motion;
pub mod tube;

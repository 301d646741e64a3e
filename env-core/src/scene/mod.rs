//! The SRL world: the avatar, the two arms on its back, the tube and their grasps.

pub mod avatar;

//! The seed's named avatar postures (its MJCF `<keyframe>` keys): seven channel values each, the legs
//! following from the lift. docs/avatar.md lists them with the seed's own leg values.

use serde::Serialize;

use super::model::Channels;

/// A named avatar posture: the seven channel values (the legs follow from the lift).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AvatarKeyframe {
    /// The seed's key name without its `new_` prefix.
    pub name: &'static str,
    /// Channel values, in channel order.
    pub channels: Channels,
}

/// Seed key `stand_grab` (#0): standing, both arms hanging (the initial pose).
pub const STAND_GRAB: AvatarKeyframe = AvatarKeyframe {
    name: "stand_grab",
    channels: [0.0, 0.60, -0.52, -1.05, 0.58, -0.52, -1.05],
};
/// Seed key `stand_holdup` (#1): standing, both arms raised.
pub const STAND_HOLDUP: AvatarKeyframe = AvatarKeyframe {
    name: "stand_holdup",
    channels: [0.0, -2.1, 1.01, -1.3, -1.84, 0.98, -1.3],
};
/// Seed key `stand_holdup2` (#2): standing, right arm down, left arm raised ("stand, hold the tube").
pub const STAND_HOLDUP2: AvatarKeyframe = AvatarKeyframe {
    name: "stand_holdup2",
    channels: [0.0, 0.60, -0.52, -1.05, 0.209, 0.209, 0.2],
};
/// Seed key `down` (#3): squatting (lift −0.67), arms hanging as in [`STAND_GRAB`]. The seed's key stores legs
/// −1.7/−2.8; the equality couplings give −1.675/−2.7265, which is what this model uses.
pub const DOWN: AvatarKeyframe = AvatarKeyframe {
    name: "down",
    channels: [-0.67, 0.60, -0.52, -1.05, 0.58, -0.52, -1.05],
};

/// All keyframes, in the seed's order.
pub const KEYFRAMES: [AvatarKeyframe; 4] = [STAND_GRAB, STAND_HOLDUP, STAND_HOLDUP2, DOWN];

/// The keyframe called `name` (with or without the seed's `new_` prefix).
pub fn keyframe(name: &str) -> Option<&'static AvatarKeyframe> {
    let name = name.strip_prefix("new_").unwrap_or(name);
    KEYFRAMES.iter().find(|k| k.name == name)
}

//! [`AvatarModel::validate`]: the invariants of a resolved avatar model that the kinematics, the servo and
//! the arms' moving-base dynamics rely on.
//!
//! Errors name the entry by its name (`geoms["head"].radius`), so they read the same for the JSON file and
//! for a model changed in code.

use super::model::{
    AvatarModel, GeomShape, JointDrive, JointKind, CHANNEL_NAMES, CH_LIFT, NUM_CHANNELS,
};
use crate::error::{Error, Result};

/// How far from 1 the norm of a quaternion may be (the seed writes the bag plates' 45° as
/// `0.92388, 0.38268`).
pub const QUATERNION_NORM_TOLERANCE: f64 = 1e-4;

/// Below this norm a joint axis counts as zero (axes are normalised on use, so any other length is fine).
const MIN_AXIS_NORM: f64 = 1e-9;

pub(super) fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidModel {
        field: field.into(),
        reason: reason.into(),
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// `v` has only finite entries.
pub(super) fn check_finite(field: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(invalid(
            field,
            format!("must be finite, got {} at index {i}", v[i]),
        )),
        None => Ok(()),
    }
}

/// `q` is a finite (w, x, y, z) quaternion of norm 1 (within [`QUATERNION_NORM_TOLERANCE`]).
pub(super) fn check_unit_quaternion(field: &str, q: &[f64; 4]) -> Result<()> {
    check_finite(field, q)?;
    let n = norm(q);
    if (n - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(invalid(
            field,
            format!(
                "must be a unit quaternion (w, x, y, z), norm 1 within {QUATERNION_NORM_TOLERANCE}; got {q:?}, norm {n}"
            ),
        ));
    }
    Ok(())
}

/// `v` is a finite, non-zero direction.
pub(super) fn check_direction(field: &str, v: &[f64; 3]) -> Result<()> {
    check_finite(field, v)?;
    if norm(v) < MIN_AXIS_NORM {
        return Err(invalid(
            field,
            format!("must be a non-zero direction (normalised on use), got {v:?}"),
        ));
    }
    Ok(())
}

/// `x` is finite and > 0.
pub(super) fn check_positive(field: &str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(field, format!("must be finite and > 0, got {x}")))
    }
}

impl AvatarModel {
    /// Checks the body tree, joints, geoms, channels, mounts, torso and hands.
    ///
    /// Bodies: the first is the only root, every other names an earlier parent, chains are at most
    /// [`AvatarModel::MAX_DEPTH`] deep, positions finite, quaternions unit. Joints: grouped by body in body
    /// order, axes non-zero, anchors finite, driven by a channel or by an earlier joint with finite
    /// coefficients. Geoms: sizes positive, poses finite and unit. Channels: named as [`CHANNEL_NAMES`],
    /// finite `lower <= upper`, positive servo frequency and limits. The torso moves by the lift slide alone
    /// and the mounts ride rigidly on it (so the arm bases move as `axis · lift`).
    ///
    /// # Errors
    /// [`Error::InvalidModel`] naming the first offending field and what is allowed.
    pub fn validate(&self) -> Result<()> {
        self.validate_bodies()?;
        self.validate_joints()?;
        self.validate_geoms()?;
        self.validate_channels()?;
        self.validate_mounts()
    }

    fn body_field(&self, b: usize) -> String {
        format!("bodies[\"{}\"]", self.bodies[b].name)
    }

    fn check_body_index(&self, field: &str, b: usize) -> Result<()> {
        if b < self.bodies.len() {
            Ok(())
        } else {
            Err(invalid(
                field,
                format!(
                    "body index {b} out of range (the model has {} bodies)",
                    self.bodies.len()
                ),
            ))
        }
    }

    fn validate_bodies(&self) -> Result<()> {
        if self.bodies.is_empty() {
            return Err(invalid("bodies", "need at least one body (the root)"));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let field = self.body_field(i);
            match b.parent {
                None if i > 0 => {
                    return Err(invalid(
                        format!("{field}.parent"),
                        "only the first body may be the root (parent null); name its parent",
                    ))
                }
                Some(_) if i == 0 => {
                    return Err(invalid(
                        format!("{field}.parent"),
                        "the first body is the root: its parent must be null",
                    ))
                }
                Some(p) if p >= i => {
                    return Err(invalid(
                        format!("{field}.parent"),
                        format!(
                            "the parent must come before the body; `{}` comes at or after it",
                            self.bodies
                                .get(p)
                                .map_or("<out of range>", |b| b.name.as_str())
                        ),
                    ))
                }
                _ => {}
            }
            check_finite(&format!("{field}.pos"), &b.pos)?;
            check_unit_quaternion(&format!("{field}.quat"), &b.quat)?;
            let (mut depth, mut at) = (1, i);
            while let Some(p) = self.bodies[at].parent {
                depth += 1;
                at = p;
            }
            if depth > Self::MAX_DEPTH {
                return Err(invalid(
                    field,
                    format!(
                        "body chain {depth} deep, at most AvatarModel::MAX_DEPTH = {}",
                        Self::MAX_DEPTH
                    ),
                ));
            }
        }
        self.check_body_index("torso", self.torso)?;
        for (i, &h) in self.hands.iter().enumerate() {
            self.check_body_index(&format!("hands[{i}]"), h)?;
        }
        Ok(())
    }

    fn validate_joints(&self) -> Result<()> {
        let mut last_body = 0;
        for (i, j) in self.joints.iter().enumerate() {
            let field = format!("joints[\"{}\"]", j.name);
            self.check_body_index(&format!("{field}.body"), j.body)?;
            if j.body < last_body {
                return Err(invalid(
                    format!("{field}.body"),
                    format!(
                        "joints must be grouped by body in body order; `{}` comes after a joint of `{}`",
                        self.bodies[j.body].name, self.bodies[last_body].name
                    ),
                ));
            }
            last_body = j.body;
            check_direction(&format!("{field}.axis"), &j.axis)?;
            check_finite(&format!("{field}.pos"), &j.pos)?;
            match j.drive {
                JointDrive::Channel(c) if c >= NUM_CHANNELS => {
                    return Err(invalid(
                        format!("{field}.drive"),
                        format!("channel index {c} out of range 0..{NUM_CHANNELS}"),
                    ))
                }
                JointDrive::Coupled { source, coef } => {
                    if source >= i {
                        return Err(invalid(
                            format!("{field}.drive"),
                            format!(
                                "a coupling's source must be an earlier joint; `{}` is not before `{}`",
                                self.joints.get(source).map_or("<out of range>", |s| s.name.as_str()),
                                j.name
                            ),
                        ));
                    }
                    check_finite(&format!("{field}.drive.coef"), &coef)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    fn validate_geoms(&self) -> Result<()> {
        for g in &self.geoms {
            let field = format!("geoms[\"{}\"]", g.name);
            self.check_body_index(&format!("{field}.body"), g.body)?;
            match g.shape {
                GeomShape::Capsule {
                    radius,
                    half_length,
                } => {
                    check_positive(&format!("{field}.radius"), radius)?;
                    if !(half_length.is_finite() && half_length >= 0.0) {
                        return Err(invalid(
                            format!("{field}.half_length"),
                            format!("must be finite and >= 0, got {half_length}"),
                        ));
                    }
                }
                GeomShape::Sphere { radius } => check_positive(&format!("{field}.radius"), radius)?,
                GeomShape::Box { half_extents } => {
                    for (k, &h) in half_extents.iter().enumerate() {
                        check_positive(&format!("{field}.half_extents[{k}]"), h)?;
                    }
                }
            }
            check_finite(&format!("{field}.pos"), &g.pos)?;
            check_unit_quaternion(&format!("{field}.quat"), &g.quat)?;
        }
        Ok(())
    }

    fn validate_channels(&self) -> Result<()> {
        for (i, c) in self.channels.iter().enumerate() {
            let field = format!("channels[{i}]");
            if c.name != CHANNEL_NAMES[i] {
                return Err(invalid(
                    format!("{field}.name"),
                    format!(
                        "expected `{}` (the channels in order: {}), got `{}`",
                        CHANNEL_NAMES[i],
                        CHANNEL_NAMES.join(", "),
                        c.name
                    ),
                ));
            }
            let field = format!("channels[\"{}\"]", c.name);
            if !(c.lower.is_finite() && c.upper.is_finite() && c.lower <= c.upper) {
                return Err(invalid(
                    format!("{field}.lower/upper"),
                    format!("need finite lower <= upper, got [{}, {}]", c.lower, c.upper),
                ));
            }
            check_positive(&format!("{field}.omega"), c.omega)?;
            check_positive(&format!("{field}.max_velocity"), c.max_velocity)?;
            check_positive(&format!("{field}.max_acceleration"), c.max_acceleration)?;
        }
        Ok(())
    }

    /// The torso moves through the lift slide alone and the mounts ride rigidly on it, so the mount
    /// velocity and acceleration are `axis · lift_dot` and `axis · lift_ddot` (see `kinematics.rs`).
    fn validate_mounts(&self) -> Result<()> {
        let has_joints = |b: usize| self.joints.iter().any(|j| j.body == b);
        let mut at = self.bodies[self.torso].parent;
        while let Some(b) = at {
            if has_joints(b) {
                return Err(invalid(
                    format!("{}.joints", self.body_field(b)),
                    format!(
                        "an ancestor of the torso `{}` must have no joints (the torso moves by the lift alone)",
                        self.bodies[self.torso].name
                    ),
                ));
            }
            at = self.bodies[b].parent;
        }
        let mut torso_joints = self.joints.iter().filter(|j| j.body == self.torso);
        let lift_only = match (torso_joints.next(), torso_joints.next()) {
            (Some(j), None) => {
                j.kind == JointKind::Slide && j.drive == JointDrive::Channel(CH_LIFT)
            }
            _ => false,
        };
        if !lift_only {
            return Err(invalid(
                "torso",
                format!(
                    "the torso `{}` must have exactly one joint, a slide driven by the `lift` channel",
                    self.bodies[self.torso].name
                ),
            ));
        }
        for (i, m) in self.mounts.iter().enumerate() {
            let field = format!("mounts[\"{}\"]", m.name);
            self.check_body_index(&format!("{field}.body"), m.body)?;
            check_finite(&format!("{field}.pos"), &m.pos)?;
            check_unit_quaternion(&format!("{field}.quat"), &m.quat)?;
            let mut at = Some(m.body);
            while let Some(b) = at {
                if b == self.torso {
                    break;
                }
                if has_joints(b) {
                    return Err(invalid(
                        format!("{field}.body"),
                        format!(
                            "the bodies between the torso and mount {i} must be rigid; `{}` has joints",
                            self.bodies[b].name
                        ),
                    ));
                }
                at = self.bodies[b].parent;
            }
            if at.is_none() {
                return Err(invalid(
                    format!("{field}.body"),
                    format!(
                        "a mount must ride on the torso `{}`; `{}` is not the torso or below it",
                        self.bodies[self.torso].name, self.bodies[m.body].name
                    ),
                ));
            }
        }
        Ok(())
    }
}

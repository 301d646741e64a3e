//! The avatar data file (`env-core/data/avatar.json`, schema [`AvatarSpec`]) and its loading: names are
//! resolved to indices, MuJoCo's `fromto`/`zaxis` forms converted to poses, and the result checked by
//! [`AvatarModel::validate`].
//!
//! In the file, entries refer to each other by name: a body to its parent, a joint, geom or mount to its
//! body, a channel (MuJoCo's position actuator) to the joint it drives, a coupling (MuJoCo's joint
//! equality) to its joint and source joint. Every joint is driven by exactly one channel or one coupling.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::model::{
    ArmMount, AvatarBody, AvatarGeom, AvatarJoint, AvatarModel, ChannelSpec, GeomRole, GeomShape,
    JointDrive, JointKind, CHANNEL_NAMES, NUM_CHANNELS,
};
use super::validate::{check_direction, check_finite, invalid};
use crate::error::Result;

/// The project's avatar data file, embedded at compile time.
pub const AVATAR_JSON: &str = include_str!("../../../data/avatar.json");

/// One entry per side of the worker, right (main arm) first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerSide<T> {
    /// The worker's right (−y), the main arm's side.
    pub right: T,
    /// The worker's left (+y), the secondary arm's side.
    pub left: T,
}

/// A body: its parent and its fixed placement there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Unique body name.
    pub name: String,
    /// Parent body name; `null` for the root, which must be the first body.
    pub parent: Option<String>,
    /// Position in the parent frame, m.
    pub pos: [f64; 3],
    /// Orientation in the parent frame, unit quaternion (w, x, y, z).
    pub quat: [f64; 4],
}

/// A joint of a body (applied after the body's placement, in file order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    /// Unique joint name.
    pub name: String,
    /// Name of the body it moves.
    pub body: String,
    /// `hinge` or `slide`.
    pub kind: JointKind,
    /// Axis in the body frame, any non-zero length (normalised on use).
    pub axis: [f64; 3],
    /// Anchor in the body frame, m.
    pub pos: [f64; 3],
}

/// A joint that follows an earlier one: `joint = c0 + c1·source + c2·source²`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingSpec {
    /// Name of the driven joint.
    pub joint: String,
    /// Name of the source joint; it must come earlier in `joints`.
    pub source: String,
    /// Polynomial coefficients `[c0, c1, c2]`.
    pub coef: [f64; 3],
}

/// A position channel and its servo, driving one joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorSpec {
    /// Channel name; the channels come in the order of [`CHANNEL_NAMES`].
    pub name: String,
    /// Name of the joint it drives.
    pub joint: String,
    /// Lower position limit (m for the lift, rad for the arms).
    pub lower: f64,
    /// Upper position limit.
    pub upper: f64,
    /// Servo natural frequency ω, rad/s.
    pub omega: f64,
    /// Velocity limit, symmetric.
    pub max_velocity: f64,
    /// Acceleration limit, symmetric.
    pub max_acceleration: f64,
}

/// A geom's shape and placement, in MuJoCo's forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum GeomShapeSpec {
    /// A capsule between two points of the body frame (MuJoCo's `fromto`).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// `[x1, y1, z1, x2, y2, z2]`, m; the two ends must differ.
        fromto: [f64; 6],
    },
    /// A sphere at `pos` whose frame's z axis points along `zaxis` (MuJoCo's `zaxis`).
    Sphere {
        /// Radius, m.
        radius: f64,
        /// Centre in the body frame, m.
        pos: [f64; 3],
        /// Direction of the geom frame's z axis (non-zero).
        zaxis: [f64; 3],
    },
    /// A box centred at `pos`, oriented by `quat`.
    Box {
        /// Half extents along the geom frame's axes, m.
        half_extents: [f64; 3],
        /// Centre in the body frame, m.
        pos: [f64; 3],
        /// Orientation in the body frame, unit quaternion (w, x, y, z).
        quat: [f64; 4],
    },
}

/// A geom fixed to a body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeomSpec {
    /// Unique geom name.
    pub name: String,
    /// Name of the body it is fixed to.
    pub body: String,
    /// Shape, size and placement.
    pub shape: GeomShapeSpec,
    /// `human`, `bag` or `support`.
    pub role: GeomRole,
    /// Whether the seed let it collide.
    pub seed_contact: bool,
    /// Whether the seed draws it.
    pub visible: bool,
}

/// Where a robot arm's base is bolted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountSpec {
    /// The seed's body name of the arm base.
    pub name: String,
    /// Name of the body it is fixed to (the torso or a rigid descendant of it).
    pub body: String,
    /// Position in that body's frame, m.
    pub pos: [f64; 3],
    /// Orientation in that body's frame, unit quaternion (w, x, y, z).
    pub quat: [f64; 4],
}

/// The avatar data file's schema.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AvatarSpec {
    /// Model name.
    pub name: String,
    /// Where the numbers come from.
    pub source: String,
    /// Free-text notes on the choices made.
    #[serde(default)]
    pub notes: Vec<String>,
    /// Bodies, parents before children.
    pub bodies: Vec<BodySpec>,
    /// Joints, grouped by body in body order; several joints of one body compose in this order.
    pub joints: Vec<JointSpec>,
    /// Joints that follow other joints (the legs).
    pub couplings: Vec<CouplingSpec>,
    /// The seven channels, in channel order.
    pub channels: Vec<ActuatorSpec>,
    /// Geoms.
    pub geoms: Vec<GeomSpec>,
    /// The robot arm mounts.
    pub mounts: PerSide<MountSpec>,
    /// Name of the torso body (it carries the bag and both arms).
    pub torso: String,
    /// Names of the hand bodies; the hand sites are at their origins.
    pub hands: PerSide<String>,
}

/// Unique names of one kind of entry, resolved to their indices.
struct Names<'a> {
    kind: &'static str,
    plural: &'static str,
    index: HashMap<&'a str, usize>,
    listed: String,
}

impl<'a> Names<'a> {
    /// Indexes `names` (in order), rejecting a repeated one; `list` names the JSON array.
    fn new(
        kind: &'static str,
        list: &'static str,
        names: impl Iterator<Item = &'a str>,
    ) -> Result<Self> {
        let mut index = HashMap::new();
        let mut order = Vec::new();
        for (i, name) in names.enumerate() {
            if index.insert(name, i).is_some() {
                return Err(invalid(
                    format!("{list}[{i}].name"),
                    format!("duplicate {kind} name `{name}`; names must be unique"),
                ));
            }
            order.push(name);
        }
        Ok(Self {
            kind,
            plural: list,
            index,
            listed: order.join(", "),
        })
    }

    /// The index of `name`, or an error at `field` listing the known names.
    fn resolve(&self, field: impl Into<String>, name: &str) -> Result<usize> {
        self.index.get(name).copied().ok_or_else(|| {
            invalid(
                field,
                format!(
                    "unknown {kind} `{name}`; the {plural} are: {listed}",
                    kind = self.kind,
                    plural = self.plural,
                    listed = self.listed
                ),
            )
        })
    }
}

impl AvatarModel {
    /// Parses an avatar file (schema [`AvatarSpec`]) and builds the model (see [`AvatarModel::from_spec`]).
    ///
    /// # Errors
    /// [`Error::InvalidModel`](crate::Error::InvalidModel) for malformed JSON, a missing or unknown field,
    /// or any error of [`AvatarModel::from_spec`].
    pub fn from_json(text: &str) -> Result<Self> {
        let spec: AvatarSpec =
            serde_json::from_str(text).map_err(|e| invalid("<avatar file>", e.to_string()))?;
        Self::from_spec(&spec)
    }

    /// Builds and validates the model of a parsed avatar file.
    ///
    /// # Errors
    /// [`Error::InvalidModel`](crate::Error::InvalidModel) naming the field and the allowed values, for a
    /// duplicate or unknown name, a joint driven by no channel or coupling or by two, a wrong number of
    /// channels, a capsule whose ends coincide, a zero sphere `zaxis`, or any check of
    /// [`AvatarModel::validate`].
    pub fn from_spec(spec: &AvatarSpec) -> Result<Self> {
        let body_names = Names::new(
            "body",
            "bodies",
            spec.bodies.iter().map(|b| b.name.as_str()),
        )?;
        let joint_names = Names::new(
            "joint",
            "joints",
            spec.joints.iter().map(|j| j.name.as_str()),
        )?;
        // Nothing refers to geoms, channels or mounts by name; their names need only be unique.
        Names::new("geom", "geoms", spec.geoms.iter().map(|g| g.name.as_str()))?;
        Names::new(
            "channel",
            "channels",
            spec.channels.iter().map(|c| c.name.as_str()),
        )?;
        Names::new(
            "mount",
            "mounts",
            [&spec.mounts.right, &spec.mounts.left]
                .into_iter()
                .map(|m| m.name.as_str()),
        )?;

        let mut bodies = Vec::with_capacity(spec.bodies.len());
        for b in &spec.bodies {
            let parent = match &b.parent {
                Some(p) => Some(body_names.resolve(format!("bodies[\"{}\"].parent", b.name), p)?),
                None => None,
            };
            bodies.push(AvatarBody {
                name: b.name.clone(),
                parent,
                pos: b.pos,
                quat: b.quat,
            });
        }

        let channels = channels(spec)?;
        let drives = joint_drives(spec, &joint_names)?;
        let mut joints = Vec::with_capacity(spec.joints.len());
        for (j, drive) in spec.joints.iter().zip(drives) {
            joints.push(AvatarJoint {
                name: j.name.clone(),
                body: body_names.resolve(format!("joints[\"{}\"].body", j.name), &j.body)?,
                kind: j.kind,
                axis: j.axis,
                pos: j.pos,
                drive,
            });
        }

        let mut geoms = Vec::with_capacity(spec.geoms.len());
        for g in &spec.geoms {
            let body = body_names.resolve(format!("geoms[\"{}\"].body", g.name), &g.body)?;
            geoms.push(AvatarGeom {
                role: g.role,
                seed_contact: g.seed_contact,
                visible: g.visible,
                ..geom_shape(g, body)?
            });
        }

        let mount = |m: &MountSpec| -> Result<ArmMount> {
            Ok(ArmMount {
                name: m.name.clone(),
                body: body_names.resolve(format!("mounts[\"{}\"].body", m.name), &m.body)?,
                pos: m.pos,
                quat: m.quat,
            })
        };
        let model = AvatarModel {
            bodies,
            joints,
            geoms,
            channels,
            mounts: [mount(&spec.mounts.right)?, mount(&spec.mounts.left)?],
            torso: body_names.resolve("torso", &spec.torso)?,
            hands: [
                body_names.resolve("hands.right", &spec.hands.right)?,
                body_names.resolve("hands.left", &spec.hands.left)?,
            ],
        };
        model.validate()?;
        Ok(model)
    }
}

impl Default for AvatarModel {
    /// The seed's avatar, from the embedded data file ([`AVATAR_JSON`]).
    fn default() -> Self {
        Self::from_json(AVATAR_JSON).expect("embedded avatar.json is valid (checked by tests)")
    }
}

/// Each joint's drive, from the channel or coupling that names it (exactly one per joint).
fn joint_drives(spec: &AvatarSpec, joint_names: &Names) -> Result<Vec<JointDrive>> {
    let mut drives: Vec<Option<(String, JointDrive)>> = vec![None; spec.joints.len()];
    let mut set = |field: String, j: usize, drive: JointDrive| {
        if let Some((earlier, _)) = &drives[j] {
            return Err(invalid(
                field,
                format!(
                    "joint `{}` is already driven by {earlier}; a joint follows exactly one channel or coupling",
                    spec.joints[j].name
                ),
            ));
        }
        drives[j] = Some((field, drive));
        Ok(())
    };
    for (c, ch) in spec.channels.iter().enumerate() {
        let field = format!("channels[\"{}\"].joint", ch.name);
        let j = joint_names.resolve(field.clone(), &ch.joint)?;
        set(field, j, JointDrive::Channel(c))?;
    }
    for cp in &spec.couplings {
        let field = format!("couplings[\"{}\"]", cp.joint);
        let j = joint_names.resolve(format!("{field}.joint"), &cp.joint)?;
        let source = joint_names.resolve(format!("{field}.source"), &cp.source)?;
        set(
            format!("{field}.joint"),
            j,
            JointDrive::Coupled {
                source,
                coef: cp.coef,
            },
        )?;
    }
    drives
        .into_iter()
        .zip(&spec.joints)
        .map(|(d, joint)| {
            d.map(|(_, drive)| drive).ok_or_else(|| {
                invalid(
                    format!("joints[\"{}\"]", joint.name),
                    "no channel or coupling drives this joint; name it in one channels[].joint or couplings[].joint",
                )
            })
        })
        .collect()
}

/// The seven channel specs, in file order (their names are checked by [`AvatarModel::validate`]).
fn channels(spec: &AvatarSpec) -> Result<[ChannelSpec; NUM_CHANNELS]> {
    let specs: Vec<ChannelSpec> = spec
        .channels
        .iter()
        .map(|c| ChannelSpec {
            name: c.name.clone(),
            lower: c.lower,
            upper: c.upper,
            omega: c.omega,
            max_velocity: c.max_velocity,
            max_acceleration: c.max_acceleration,
        })
        .collect();
    let got = specs.len();
    specs.try_into().map_err(|_| {
        invalid(
            "channels",
            format!(
                "expected {NUM_CHANNELS} channels ({}), got {got}",
                CHANNEL_NAMES.join(", ")
            ),
        )
    })
}

/// The geom of `g` on body `body`, its placement converted from MuJoCo's forms.
fn geom_shape(g: &GeomSpec, body: usize) -> Result<AvatarGeom> {
    let field = format!("geoms[\"{}\"].shape", g.name);
    Ok(match g.shape {
        GeomShapeSpec::Capsule { radius, fromto } => {
            check_finite(&format!("{field}.capsule.fromto"), &fromto)?;
            let [x1, y1, z1, x2, y2, z2] = fromto;
            if [x1, y1, z1] == [x2, y2, z2] {
                return Err(invalid(
                    format!("{field}.capsule.fromto"),
                    format!(
                        "the two ends coincide at {:?}; a capsule needs distinct ends",
                        [x1, y1, z1]
                    ),
                ));
            }
            AvatarGeom::capsule_fromto(&g.name, body, radius, [x1, y1, z1], [x2, y2, z2])
        }
        GeomShapeSpec::Sphere { radius, pos, zaxis } => {
            check_finite(&format!("{field}.sphere.pos"), &pos)?;
            check_direction(&format!("{field}.sphere.zaxis"), &zaxis)?;
            AvatarGeom::sphere(&g.name, body, radius, pos, zaxis)
        }
        GeomShapeSpec::Box {
            half_extents,
            pos,
            quat,
        } => AvatarGeom {
            name: g.name.clone(),
            body,
            shape: GeomShape::Box { half_extents },
            pos,
            quat,
            role: g.role,
            seed_contact: g.seed_contact,
            visible: g.visible,
        },
    })
}

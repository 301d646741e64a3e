//! The Kinova Gen3 7-DoF arm model (`ArmModel`), read from `env-core/data/gen3.json`.
//!
//! Sources of the numbers (docs/gen3.md): the URDF kinematic chain and link inertials (V12 vision
//! bracelet), the user guide's position limits, the URDF's velocity and effort limits. The Gen3-lite
//! gripper base is merged rigidly into the bracelet link as the original study did, and the tool centre
//! point sits 0.21525 m along the bracelet's −z with `Rx(π)`, so the tool z axis is
//! the approach direction (Kinova's `end_effector_link` convention).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::math::{rpy_to_matrix, Inertia, Transform};

/// Number of joints of the Gen3 arm.
pub const NQ: usize = 7;

/// The project's Gen3 data file, embedded at compile time.
pub const GEN3_JSON: &str = include_str!("../../data/gen3.json");

/// Inertial parameters as written in the data file: mass (kg), CoM (m) and the inertia tensor about the
/// CoM in link axes as `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` (kg·m²).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct InertialSpec {
    /// Mass in kg.
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: [f64; 3],
    /// `[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]` about the CoM.
    pub inertia: [f64; 6],
}

/// A revolute joint (about the child's +z) and the link it moves.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct JointSpec {
    /// Joint name (`joint_1` … `joint_7`).
    pub name: String,
    /// Name of the child link.
    pub child: String,
    /// Parent → child translation at q = 0 (URDF `origin xyz`).
    pub origin_xyz: [f64; 3],
    /// Parent → child rotation (URDF `origin rpy`).
    pub origin_rpy: [f64; 3],
    /// Lower position limit (rad), `null` for a continuous joint.
    pub lower: Option<f64>,
    /// Upper position limit (rad), `null` for a continuous joint.
    pub upper: Option<f64>,
    /// Velocity limit (rad/s).
    pub velocity_limit: f64,
    /// Torque limit (N·m).
    pub torque_limit: f64,
    /// Inertial of the child link.
    pub inertial: InertialSpec,
}

/// A body rigidly attached to a link (merged into its inertia).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AttachmentSpec {
    /// Name of the attached body.
    pub name: String,
    /// Link it is fixed to.
    pub parent: String,
    /// Placement in the parent link frame.
    pub origin_xyz: [f64; 3],
    /// Placement rotation (rpy).
    pub origin_rpy: [f64; 3],
    /// Its inertial in its own frame.
    pub inertial: InertialSpec,
}

/// A fixed frame on a link.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FrameSpec {
    /// Frame name.
    pub name: String,
    /// Link it is fixed to (must be the last link).
    pub parent: String,
    /// Placement in the link frame.
    pub origin_xyz: [f64; 3],
    /// Placement rotation (rpy).
    pub origin_rpy: [f64; 3],
}

/// A collision capsule fixed to a link: the segment `a`–`b` (link frame) swept by `radius`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CapsuleSpec {
    /// Link name (`base_link` … `bracelet_link`).
    pub link: String,
    /// First end point in the link frame (m).
    pub a: [f64; 3],
    /// Second end point in the link frame (m).
    pub b: [f64; 3],
    /// Radius (m).
    pub radius: f64,
}

/// A collision capsule resolved to a link index (0 = base_link, `i + 1` = the link of joint `i`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkCapsule {
    /// Frame index into `ArmData::base_r_link` / `base_p_link`.
    pub frame: usize,
    /// First end point in the link frame (m).
    pub a: Vector3<f64>,
    /// Second end point in the link frame (m).
    pub b: Vector3<f64>,
    /// Radius (m).
    pub radius: f64,
}

/// The base link (not moved by any joint; it rides on the mount).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BaseSpec {
    /// Link name.
    pub name: String,
    /// Its inertial (used for rendering/reporting only; the base is carried by the mount).
    pub inertial: InertialSpec,
}

/// The data file's schema.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Model name.
    pub name: String,
    /// Where the numbers come from.
    pub source: String,
    /// Base link.
    pub base_link: BaseSpec,
    /// The serial chain, base to tip.
    pub joints: Vec<JointSpec>,
    /// Bodies merged into links.
    pub attachments: Vec<AttachmentSpec>,
    /// Collision capsules of the links.
    pub collision_capsules: Vec<CapsuleSpec>,
    /// Free-text note on the collision geometry.
    #[serde(default)]
    pub collision_note: String,
    /// The tool centre point.
    pub tool: FrameSpec,
    /// Rotor armature per joint (kg·m²), added to the mass-matrix diagonal by the step function.
    pub joint_armature: [f64; NQ],
    /// Viscous damping per joint (N·m·s/rad), applied by the step function.
    pub joint_damping: [f64; NQ],
}

/// The immutable arm model: per-joint arrays in chain order (index 0 = joint_1 / shoulder_link).
#[derive(Debug, Clone)]
pub struct ArmModel {
    /// Model name.
    pub name: String,
    /// Joint names.
    pub joint_names: Vec<String>,
    /// Link names, base first: `base_link, shoulder_link, …, bracelet_link` (NQ + 1 entries).
    pub link_names: Vec<String>,
    /// Parent → child placement of each joint at q = 0, as a Plücker transform (parent → child coords).
    pub joint_placement: [Transform; NQ],
    /// Same placement as rotation matrix (parent_R_child at q = 0).
    pub joint_placement_rotation: [Matrix3<f64>; NQ],
    /// Spatial inertia of each moving link in its own frame (attachments merged).
    pub link_inertia: [Inertia; NQ],
    /// Inertia of the base link in its own frame (not part of the dynamics).
    pub base_inertia: Inertia,
    /// Lower position limits (`-inf` for continuous joints).
    pub lower: [f64; NQ],
    /// Upper position limits (`+inf` for continuous joints).
    pub upper: [f64; NQ],
    /// Velocity limits (rad/s).
    pub velocity_limit: [f64; NQ],
    /// Torque limits (N·m).
    pub torque_limit: [f64; NQ],
    /// Rotor armature (kg·m²).
    pub armature: [f64; NQ],
    /// Viscous damping (N·m·s/rad).
    pub damping: [f64; NQ],
    /// Pose of the tool centre point in the bracelet (last link) frame.
    pub bracelet_from_tool: Isometry3<f64>,
    /// Collision capsules (link shells and gripper body).
    pub capsules: Vec<LinkCapsule>,
}

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Error {
    Error::InvalidModel {
        field: field.into(),
        reason: reason.into(),
    }
}

fn check_vec(field: &str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(invalid(field, "must be finite"))
    }
}

fn inertia_from_spec(field: &str, s: &InertialSpec) -> Result<Inertia> {
    check_vec(&format!("{field}.com"), &s.com)?;
    check_vec(&format!("{field}.inertia"), &s.inertia)?;
    if !(s.mass.is_finite() && s.mass > 0.0) {
        return Err(invalid(
            format!("{field}.mass"),
            format!("must be > 0, got {}", s.mass),
        ));
    }
    let [ixx, iyy, izz, ixy, ixz, iyz] = s.inertia;
    let i = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    // Physical validity: positive definite and the triangle inequality on principal moments.
    let eig = i.symmetric_eigenvalues();
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if a <= 0.0
        || b <= 0.0
        || c <= 0.0
        || a + b < c - 1e-12
        || a + c < b - 1e-12
        || b + c < a - 1e-12
    {
        return Err(invalid(format!("{field}.inertia"), "not a physical inertia (must be positive definite and satisfy the triangle inequality)"));
    }
    Ok(Inertia::new(s.mass, Vector3::from(s.com), i))
}

fn placement(field: &str, xyz: [f64; 3], rpy: [f64; 3]) -> Result<(Matrix3<f64>, Vector3<f64>)> {
    check_vec(&format!("{field}.origin_xyz"), &xyz)?;
    check_vec(&format!("{field}.origin_rpy"), &rpy)?;
    Ok((rpy_to_matrix(rpy), Vector3::from(xyz)))
}

impl ArmModel {
    /// The Kinova Gen3 with the Gen3-lite gripper base, from the embedded data file.
    pub fn gen3() -> Self {
        Self::from_json(GEN3_JSON).expect("embedded gen3.json is valid (checked by tests)")
    }

    /// Parses and validates a model file.
    ///
    /// # Errors
    /// [`Error::InvalidModel`] naming the field, for malformed JSON, a wrong number of joints,
    /// non-finite numbers, non-physical inertias, inverted or half-given limits, non-positive
    /// velocity/torque limits, negative armature/damping, or attachments to unknown links.
    pub fn from_json(text: &str) -> Result<Self> {
        let spec: ArmSpec =
            serde_json::from_str(text).map_err(|e| invalid("<file>", e.to_string()))?;
        Self::from_spec(&spec)
    }

    /// Builds the model from a parsed spec (see [`ArmModel::from_json`]).
    pub fn from_spec(spec: &ArmSpec) -> Result<Self> {
        if spec.joints.len() != NQ {
            return Err(invalid(
                "joints",
                format!("expected {NQ} joints, got {}", spec.joints.len()),
            ));
        }
        let mut joint_placement = [Transform::default(); NQ];
        let mut joint_placement_rotation = [Matrix3::identity(); NQ];
        let mut link_inertia = [Inertia::new(1.0, Vector3::zeros(), Matrix3::identity()); NQ];
        let mut lower = [f64::NEG_INFINITY; NQ];
        let mut upper = [f64::INFINITY; NQ];
        let mut velocity_limit = [0.0; NQ];
        let mut torque_limit = [0.0; NQ];
        let mut link_names = vec![spec.base_link.name.clone()];
        for (i, j) in spec.joints.iter().enumerate() {
            let f = format!("joints[{i}]");
            let (r, p) = placement(&f, j.origin_xyz, j.origin_rpy)?;
            joint_placement[i] = Transform::from_pose(&r, &p);
            joint_placement_rotation[i] = r;
            link_inertia[i] = inertia_from_spec(&format!("{f}.inertial"), &j.inertial)?;
            match (j.lower, j.upper) {
                (None, None) => {}
                (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo < hi => {
                    lower[i] = lo;
                    upper[i] = hi;
                }
                _ => {
                    return Err(invalid(
                        format!("{f}.lower/upper"),
                        "give both finite with lower < upper, or both null (continuous)",
                    ))
                }
            }
            if !(j.velocity_limit.is_finite() && j.velocity_limit > 0.0) {
                return Err(invalid(format!("{f}.velocity_limit"), "must be > 0"));
            }
            if !(j.torque_limit.is_finite() && j.torque_limit > 0.0) {
                return Err(invalid(format!("{f}.torque_limit"), "must be > 0"));
            }
            velocity_limit[i] = j.velocity_limit;
            torque_limit[i] = j.torque_limit;
            link_names.push(j.child.clone());
        }
        for (k, a) in spec.attachments.iter().enumerate() {
            let f = format!("attachments[{k}]");
            let Some(li) = link_names
                .iter()
                .position(|n| *n == a.parent)
                .filter(|&li| li > 0)
            else {
                return Err(invalid(
                    format!("{f}.parent"),
                    format!("unknown moving link `{}`", a.parent),
                ));
            };
            let (r, p) = placement(&f, a.origin_xyz, a.origin_rpy)?;
            let body = inertia_from_spec(&format!("{f}.inertial"), &a.inertial)?;
            let in_link = body.transformed_to_parent(&Transform::from_pose(&r, &p));
            link_inertia[li - 1] = link_inertia[li - 1].merged(&in_link);
        }
        if spec.tool.parent != *link_names.last().unwrap() {
            return Err(invalid(
                "tool.parent",
                format!("must be the last link `{}`", link_names.last().unwrap()),
            ));
        }
        let (tr, tp) = placement("tool", spec.tool.origin_xyz, spec.tool.origin_rpy)?;
        for (name, v) in [
            ("joint_armature", &spec.joint_armature),
            ("joint_damping", &spec.joint_damping),
        ] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(invalid(format!("{name}[{i}]"), "must be finite and >= 0"));
            }
        }
        let mut capsules = Vec::with_capacity(spec.collision_capsules.len());
        for (k, c) in spec.collision_capsules.iter().enumerate() {
            let f = format!("collision_capsules[{k}]");
            let Some(frame) = link_names.iter().position(|n| *n == c.link) else {
                return Err(invalid(
                    format!("{f}.link"),
                    format!("unknown link `{}`", c.link),
                ));
            };
            check_vec(&format!("{f}.a"), &c.a)?;
            check_vec(&format!("{f}.b"), &c.b)?;
            if !(c.radius.is_finite() && c.radius > 0.0) {
                return Err(invalid(format!("{f}.radius"), "must be > 0"));
            }
            capsules.push(LinkCapsule {
                frame,
                a: Vector3::from(c.a),
                b: Vector3::from(c.b),
                radius: c.radius,
            });
        }
        Ok(Self {
            name: spec.name.clone(),
            joint_names: spec.joints.iter().map(|j| j.name.clone()).collect(),
            link_names,
            joint_placement,
            joint_placement_rotation,
            link_inertia,
            base_inertia: inertia_from_spec("base_link.inertial", &spec.base_link.inertial)?,
            lower,
            upper,
            velocity_limit,
            torque_limit,
            armature: spec.joint_armature,
            damping: spec.joint_damping,
            bracelet_from_tool: Isometry3::from_parts(
                Translation3::from(tp),
                UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(tr)),
            ),
            capsules,
        })
    }

    /// Whether joint `i` has position limits.
    pub fn is_limited(&self, i: usize) -> bool {
        self.lower[i].is_finite()
    }
}

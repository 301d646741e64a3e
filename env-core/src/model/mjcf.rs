//! Export of an [`ArmModel`] as a standalone MuJoCo MJCF document, so an independent engine can
//! check the project's dynamics on exactly the same rigid-body model.
//!
//! The document holds the rigid-body terms only: nested bodies placed as the joints are at q = 0
//! (`pos`, `quat` as `w x y z`), a hinge about each body's +z, the link inertias (mass, CoM and the
//! principal axes of the CoM inertia, computed here so MuJoCo receives them without a second
//! eigen-decomposition), the collision capsules as non-colliding geoms, a site at the tool centre
//! point and one unit-gear motor per joint. There is no armature, damping, friction or mesh, so
//! MuJoCo's `M(q)`, `qfrc_bias` and `qacc` are directly comparable with
//! [`crba`](crate::dynamics::crba()), [`bias_forces`](crate::dynamics::bias_forces) and
//! [`aba`](crate::dynamics::aba()) (with zero armature). Each MJCF body frame is the URDF link frame.
//!
//! Format reference: MuJoCo XML reference, <https://mujoco.readthedocs.io/en/stable/XMLreference.html>.

use std::fmt::Write as _;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::{ArmModel, NQ};
use crate::dynamics::base::STANDARD_GRAVITY;
use crate::math::Inertia;

/// Formats a float so that it parses back to the same `f64` (Rust's shortest round-trip form).
fn num(x: f64) -> String {
    // `{}` / `{:e}` on f64 give the shortest representation that round-trips; `-0` becomes `0`.
    if x == 0.0 {
        "0".to_string()
    } else if x.abs() < 1e-4 || x.abs() >= 1e15 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Escapes the XML special characters of a name.
fn esc(name: &str) -> String {
    name.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

/// `w x y z` of a rotation matrix.
fn quat(r: &Matrix3<f64>) -> String {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    format!("{} {} {} {}", num(q.w), num(q.i), num(q.j), num(q.k))
}

/// `<inertial>` of a link: CoM, principal axes (right-handed) and principal moments.
fn inertial(out: &mut String, indent: &str, inertia: &Inertia) {
    let eig = inertia.inertia_com.symmetric_eigen();
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let _ = writeln!(
        out,
        "{indent}<inertial pos=\"{}\" quat=\"{}\" mass=\"{}\" diaginertia=\"{}\"/>",
        vec3(&inertia.com),
        quat(&axes),
        num(inertia.mass),
        vec3(&eig.eigenvalues),
    );
}

/// The capsules of link frame `frame` as `<geom>` elements.
fn capsules(out: &mut String, indent: &str, model: &ArmModel, frame: usize) {
    for (k, c) in model.capsules.iter().enumerate() {
        if c.frame != frame {
            continue;
        }
        let _ = writeln!(
            out,
            "{indent}<geom name=\"capsule_{k}\" type=\"capsule\" fromto=\"{} {}\" size=\"{}\"/>",
            vec3(&c.a),
            vec3(&c.b),
            num(c.radius),
        );
    }
}

/// A standalone MJCF document of `model` (see the module docs for what it contains).
///
/// Bodies are named after `model.link_names`, joints after `model.joint_names`; the tool site is
/// `tool_center_point` and the motors carry the joint names. Geoms have `contype = conaffinity = 0`,
/// so nothing collides in this model.
///
/// # Arguments
/// * `model` — the arm to export.
///
/// # Returns
/// The XML text, loadable with `mujoco.MjModel.from_xml_string`.
///
/// # Example
/// ```
/// use env_core::model::{mjcf::arm_to_mjcf, ArmModel};
/// let xml = arm_to_mjcf(&ArmModel::gen3());
/// assert!(xml.starts_with("<mujoco"));
/// assert_eq!(xml.matches("<joint name=").count(), 7);
/// ```
pub fn arm_to_mjcf(model: &ArmModel) -> String {
    let mut out = String::with_capacity(8192);
    let _ = writeln!(out, "<mujoco model=\"{}\">", esc(&model.name));
    out.push_str("  <compiler angle=\"radian\" autolimits=\"true\" inertiafromgeom=\"false\"/>\n");
    let _ = writeln!(
        out,
        "  <option timestep=\"0.002\" integrator=\"Euler\" gravity=\"{}\"/>",
        vec3(&Vector3::from(STANDARD_GRAVITY))
    );
    out.push_str("  <default>\n");
    out.push_str("    <joint type=\"hinge\" axis=\"0 0 1\" armature=\"0\" damping=\"0\" frictionloss=\"0\"/>\n");
    out.push_str(
        "    <geom contype=\"0\" conaffinity=\"0\" group=\"1\" rgba=\"0.75 0.75 0.78 1\"/>\n",
    );
    out.push_str("  </default>\n");
    out.push_str("  <worldbody>\n");

    // The base link is welded to the world at the origin; its inertia does not enter the dynamics.
    let mut indent = String::from("    ");
    let _ = writeln!(out, "{indent}<body name=\"{}\">", esc(&model.link_names[0]));
    indent.push_str("  ");
    inertial(&mut out, &indent, &model.base_inertia);
    capsules(&mut out, &indent, model, 0);

    for i in 0..NQ {
        let _ = writeln!(
            out,
            "{indent}<body name=\"{}\" pos=\"{}\" quat=\"{}\">",
            esc(&model.link_names[i + 1]),
            vec3(&model.joint_placement[i].r),
            quat(&model.joint_placement_rotation[i]),
        );
        indent.push_str("  ");
        inertial(&mut out, &indent, &model.link_inertia[i]);
        if model.is_limited(i) {
            let _ = writeln!(
                out,
                "{indent}<joint name=\"{}\" limited=\"true\" range=\"{} {}\"/>",
                esc(&model.joint_names[i]),
                num(model.lower[i]),
                num(model.upper[i]),
            );
        } else {
            let _ = writeln!(
                out,
                "{indent}<joint name=\"{}\" limited=\"false\"/>",
                esc(&model.joint_names[i])
            );
        }
        capsules(&mut out, &indent, model, i + 1);
    }
    let tool = &model.bracelet_from_tool;
    let _ = writeln!(
        out,
        "{indent}<site name=\"tool_center_point\" pos=\"{}\" quat=\"{} {} {} {}\" size=\"0.01\"/>",
        vec3(&tool.translation.vector),
        num(tool.rotation.w),
        num(tool.rotation.i),
        num(tool.rotation.j),
        num(tool.rotation.k),
    );
    for _ in 0..=NQ {
        indent.truncate(indent.len() - 2);
        let _ = writeln!(out, "{indent}</body>");
    }
    out.push_str("  </worldbody>\n");

    out.push_str("  <actuator>\n");
    for i in 0..NQ {
        let lim = num(model.torque_limit[i]);
        let _ = writeln!(
            out,
            "    <motor name=\"{0}\" joint=\"{0}\" gear=\"1\" ctrlrange=\"-{1} {1}\"/>",
            esc(&model.joint_names[i]),
            lim,
        );
    }
    out.push_str("  </actuator>\n");
    out.push_str("</mujoco>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names of the elements in document order, with `+name` for an opening tag, `-name` for a
    /// closing one; self-closing tags give both.
    fn tags(xml: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut rest = xml;
        while let Some(start) = rest.find('<') {
            let end = start + rest[start..].find('>').expect("unterminated tag");
            let tag = &rest[start + 1..end];
            let name: String = tag
                .trim_start_matches('/')
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if tag.starts_with('/') {
                out.push(format!("-{name}"));
            } else {
                out.push(format!("+{name}"));
                if tag.ends_with('/') {
                    out.push(format!("-{name}"));
                }
            }
            rest = &rest[end + 1..];
        }
        out
    }

    #[test]
    fn gen3_mjcf_has_balanced_tags_and_seven_hinges() {
        let xml = arm_to_mjcf(&ArmModel::gen3());
        let mut stack: Vec<String> = Vec::new();
        for t in tags(&xml) {
            if let Some(name) = t.strip_prefix('+') {
                stack.push(name.to_string());
            } else {
                let name = t.strip_prefix('-').unwrap();
                assert_eq!(stack.pop().as_deref(), Some(name), "unbalanced </{name}>");
            }
        }
        assert!(stack.is_empty(), "unclosed tags: {stack:?}");
        let t = tags(&xml);
        assert_eq!(t.iter().filter(|t| *t == "+joint").count(), 7 + 1); // 7 hinges + the default class
        assert_eq!(xml.matches("<joint name=").count(), NQ);
        assert_eq!(xml.matches("<body ").count(), NQ + 1);
        assert_eq!(xml.matches("<inertial ").count(), NQ + 1);
        assert_eq!(xml.matches("limited=\"true\"").count(), 3); // J2, J4, J6
        assert_eq!(xml.matches("type=\"capsule\"").count(), 9);
        assert!(xml.contains("<site name=\"tool_center_point\""));
        assert!(!xml.contains("mesh"));
        assert!(
            xml.contains("gravity=\"0 0 -9.81\""),
            "gravity from STANDARD_GRAVITY"
        );
    }

    #[test]
    fn principal_axes_reproduce_the_link_inertia() {
        // What MuJoCo reconstructs from `quat` + `diaginertia` must equal the CoM inertia.
        let model = ArmModel::gen3();
        for inertia in &model.link_inertia {
            let eig = inertia.inertia_com.symmetric_eigen();
            let mut axes = eig.eigenvectors;
            if axes.determinant() < 0.0 {
                axes.set_column(2, &(-axes.column(2)));
            }
            let back = axes * Matrix3::from_diagonal(&eig.eigenvalues) * axes.transpose();
            assert!((back - inertia.inertia_com).abs().max() < 1e-15);
            assert!((axes.determinant() - 1.0).abs() < 1e-12);
        }
    }
}

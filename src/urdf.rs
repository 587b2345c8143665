//! The robot model as URDF text, so that a recording carries its robot:
//! `/robot_description` plus `/tf` animate the arm in Foxglove and RViz.
//!
//! What it writes, from a [`Model`]:
//!
//! - links `base_link` (Table 1's base frame {0}), `link1`, `link2`,
//!   `link3` (DH frames 1..3) and `tool0` (the tool frame E): the frame ids
//!   of [`crate::record::frames`], which the recorder publishes on `/tf`
//!   (`world` -> `base_link` is on `/tf_static` and is not in the URDF, so
//!   a `robot_state_publisher` fed this text adds no second parent);
//! - revolute joints named as the model's joints ([`Model::joint_names`],
//!   the names in `/joint_states`), parent frame i-1, child frame i, axis
//!   z_i = (0, 0, 1), and a fixed joint [`TOOL_JOINT`] from `link3` to
//!   `tool0`. A joint's `<origin>` is its modified-DH row (Craig:
//!   Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_offset_i) Tz(d_i)) at q_i = 0, as
//!   [`joint_origins`] takes it from [`kinematics::link_transforms`]; the
//!   joint then turns Rz(q_i), which is the same transform because Rz and
//!   Tz commute. No DH math is repeated here;
//! - `<limit>`: the model's range (rad), velocity limit (rad/s) and torque
//!   limit (N m); `<dynamics damping>`: its viscous friction (N m s/rad).
//!   URDF has no element for the acceleration limit or the rotor
//!   (armature) inertia: both are written as XML comments;
//! - `<inertial>` of link i in link i's own frame (DH frame i, the `/tf`
//!   frame `link{i}`): the mass, the centre of mass at (com, 0, 0) (along
//!   x_i from joint i), and the inertia tensor about the centre of mass
//!   with axes parallel to frame i. The planar model only has izz (about
//!   z_i, the joint axis); the out-of-plane components are written as those
//!   of a thin rod along x_i: ixx = 0, iyy = izz, products 0;
//! - `<visual>` and `<collision>`: a box along x_i from joint i to the next
//!   frame's origin, as long as the link (l_i = the next row's a) and
//!   l_i / 8 wide and deep; `base_link` gets a short cylinder about z_0 at
//!   joint 1.
//!
//! Frames: everything is in the URDF's link frames, which are the DH frames
//! of Table 1 (y of the base frame along gravity, down). The display frame
//! `world` (y up) is the recorder's `/tf_static` parent of `base_link`.
//!
//! Numbers are written with Rust's `{}` formatting of `f64`, the shortest
//! text that reads back as the same double; names are XML-escaped.

use std::fmt::Write as _;

use nalgebra::Isometry3;

use crate::kinematics;
use crate::model::{JointVector, Model, N_JOINTS};
use crate::record::frames;

/// Name of the fixed joint from `link3` to `tool0`.
pub const TOOL_JOINT: &str = "tool0_joint";

/// Name of the material every visual refers to.
const MATERIAL: &str = "pumalab_grey";

/// The `<origin>` of each joint: the transforms 0T1, 1T2, 2T3 and 3TE of
/// [`kinematics::link_transforms`] at q = 0 (each row with its
/// `theta_offset`). Joint i's transform at q_i is `origins[i] * Rz(q_i)`.
pub fn joint_origins(model: &Model) -> [Isometry3<f64>; N_JOINTS + 1] {
    kinematics::link_transforms(model, &JointVector::zeros())
}

/// Link i's length l_i (m): the a of the row after joint i (dh[i+1].a, or
/// the tool's a for the last link), the box that [`to_urdf`] draws.
fn link_length(model: &Model, i: usize) -> f64 {
    model.lengths()[i]
}

/// `s` with the five XML special characters escaped (for attribute values
/// and text alike).
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Text for inside an XML comment: no `--` (and no trailing `-`).
fn comment_text(s: &str) -> String {
    let mut t = s.replace("--", "- -");
    if t.ends_with('-') {
        t.push(' ');
    }
    t
}

/// `<origin xyz=".." rpy=".."/>` of `iso`; rpy is URDF's fixed-axis roll
/// (x), pitch (y), yaw (z): R = Rz(yaw) Ry(pitch) Rx(roll), as nalgebra's
/// `euler_angles` returns them.
fn origin(iso: &Isometry3<f64>) -> String {
    let t = iso.translation.vector;
    let (r, p, y) = iso.rotation.euler_angles();
    // + 0.0 turns -0 into 0.
    let v = [t.x, t.y, t.z, r, p, y].map(|v| v + 0.0);
    format!(
        "<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        v[0], v[1], v[2], v[3], v[4], v[5]
    )
}

/// `<visual>` and `<collision>` with one geometry at one origin.
fn shapes(out: &mut String, origin_xml: &str, geometry: &str) {
    let _ = writeln!(
        out,
        "    <visual>\n      {origin_xml}\n      <geometry>{geometry}</geometry>\n      <material name=\"{MATERIAL}\"/>\n    </visual>"
    );
    let _ = writeln!(
        out,
        "    <collision>\n      {origin_xml}\n      <geometry>{geometry}</geometry>\n    </collision>"
    );
}

/// The model as URDF text (see the module docs for what it holds).
pub fn to_urdf(model: &Model) -> String {
    let mut out = String::new();
    let origins = joint_origins(model);
    let _ = writeln!(out, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        out,
        "<!-- {}: written by pumalab {} from the model file. Link frames are the modified-DH frames of Table 1 (base_link: y along gravity, down). -->",
        comment_text(&model.name),
        crate::record::VERSION
    );
    let _ = writeln!(out, "<robot name=\"{}\">", xml_escape(&model.name));
    let _ = writeln!(
        out,
        "  <material name=\"{MATERIAL}\">\n    <color rgba=\"0.7 0.7 0.72 1\"/>\n  </material>"
    );
    write_base_link(&mut out, model, &origins[0]);
    for i in 0..N_JOINTS {
        write_link(&mut out, model, i);
    }
    let _ = writeln!(
        out,
        "  <link name=\"{}\"/>",
        xml_escape(frames::LINKS[N_JOINTS])
    );
    for (i, joint_origin) in origins.iter().enumerate().take(N_JOINTS) {
        write_joint(&mut out, model, i, joint_origin);
    }
    write_tool_joint(&mut out, &origins[N_JOINTS]);
    let _ = writeln!(out, "</robot>");
    out
}

/// `base_link`: a short cylinder about z0 at joint 1 (`joint1_origin`).
fn write_base_link(out: &mut String, model: &Model, joint1_origin: &Isometry3<f64>) {
    let w0 = link_length(model, 0) / 8.0;
    let _ = writeln!(out, "  <link name=\"{}\">", xml_escape(frames::BASE));
    let base_at = Isometry3::translation(
        joint1_origin.translation.x,
        joint1_origin.translation.y,
        joint1_origin.translation.z,
    );
    shapes(
        out,
        &origin(&base_at),
        &format!("<cylinder radius=\"{}\" length=\"{}\"/>", w0, w0),
    );
    let _ = writeln!(out, "  </link>");
}

/// Link `i` (0-based) of the arm: its inertial and a box along x.
fn write_link(out: &mut String, model: &Model, i: usize) {
    let link = &model.links[i];
    let l = link_length(model, i);
    let w = l / 8.0;
    let _ = writeln!(out, "  <link name=\"{}\">", xml_escape(frames::LINKS[i]));
    let _ = writeln!(
        out,
        "    <!-- inertial in frame {} (DH frame {}): centre of mass on x at com; tensor about it, axes of the link frame; only izz is modelled (thin rod along x: ixx = 0, iyy = izz) -->",
        comment_text(frames::LINKS[i]),
        i + 1
    );
    let _ = writeln!(
        out,
        "    <inertial>\n      <origin xyz=\"{} 0 0\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      <inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>\n    </inertial>",
        link.com, link.mass, link.inertia, link.inertia
    );
    let box_at = Isometry3::translation(l / 2.0, 0.0, 0.0);
    shapes(
        out,
        &origin(&box_at),
        &format!("<box size=\"{} {} {}\"/>", l, w, w),
    );
    let _ = writeln!(out, "  </link>");
}

/// Revolute joint `i` (0-based), named after its link, at `joint_origin`
/// in its parent frame, with its limits and a comment holding its DH row.
fn write_joint(out: &mut String, model: &Model, i: usize, joint_origin: &Isometry3<f64>) {
    let link = &model.links[i];
    let parent = if i == 0 {
        frames::BASE
    } else {
        frames::LINKS[i - 1]
    };
    let _ = writeln!(
        out,
        "  <joint name=\"{}\" type=\"revolute\">",
        xml_escape(&link.name)
    );
    let _ = writeln!(
        out,
        "    <!-- modified-DH row {}: alpha {} rad, a {} m, d {} m, theta = q + {} rad; acceleration limit {} rad/s^2, rotor inertia {} kg m^2 (no URDF element) -->",
        i + 1,
        model.dh[i].alpha,
        model.dh[i].a,
        model.dh[i].d,
        model.dh[i].theta_offset,
        model.qdd_max()[i],
        link.rotor_inertia
    );
    let _ = writeln!(out, "    <parent link=\"{}\"/>", xml_escape(parent));
    let _ = writeln!(
        out,
        "    <child link=\"{}\"/>",
        xml_escape(frames::LINKS[i])
    );
    let _ = writeln!(out, "    {}", origin(joint_origin));
    let _ = writeln!(out, "    <axis xyz=\"0 0 1\"/>");
    let _ = writeln!(
        out,
        "    <limit lower=\"{}\" upper=\"{}\" velocity=\"{}\" effort=\"{}\"/>",
        link.range[0],
        link.range[1],
        model.qd_max()[i],
        link.torque_limit
    );
    let _ = writeln!(
        out,
        "    <dynamics damping=\"{}\" friction=\"0\"/>",
        link.viscous_friction
    );
    let _ = writeln!(out, "  </joint>");
}

/// The fixed joint from the last link to `tool0`, at `tool_origin`.
fn write_tool_joint(out: &mut String, tool_origin: &Isometry3<f64>) {
    let _ = writeln!(
        out,
        "  <joint name=\"{}\" type=\"fixed\">",
        xml_escape(TOOL_JOINT)
    );
    let _ = writeln!(
        out,
        "    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}",
        xml_escape(frames::LINKS[N_JOINTS - 1]),
        xml_escape(frames::LINKS[N_JOINTS]),
        origin(tool_origin)
    );
    let _ = writeln!(out, "  </joint>");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_escaped_and_comments_cannot_close_early() {
        assert_eq!(xml_escape(r#"a&b<c>"d'"#), "a&amp;b&lt;c&gt;&quot;d&apos;");
        assert_eq!(comment_text("x--y-"), "x- -y- ");
        let mut m = Model::puma560_planar();
        m.name = "r&d <\"arm\"> --".into();
        m.links[0].name = "j<1>".into();
        let u = to_urdf(&m);
        assert!(
            u.contains("<robot name=\"r&amp;d &lt;&quot;arm&quot;&gt; --\">"),
            "{u}"
        );
        assert!(
            u.contains("<joint name=\"j&lt;1&gt;\" type=\"revolute\">"),
            "{u}"
        );
        let comments: Vec<&str> = u.split("<!--").skip(1).collect();
        for c in comments {
            let body = c.split("-->").next().unwrap_or("");
            assert!(!body.contains("--"), "`--` inside a comment: {body}");
        }
    }

    #[test]
    fn joint_origin_times_rz_q_is_the_dh_transform() {
        let m = Model::puma560_planar();
        let q = JointVector::new(0.3, -1.1, 2.0);
        let o = joint_origins(&m);
        let t = kinematics::link_transforms(&m, &q);
        for i in 0..N_JOINTS {
            let rz = Isometry3::rotation(nalgebra::Vector3::z() * q[i]);
            let d = (o[i] * rz).to_homogeneous() - t[i].to_homogeneous();
            assert!(d.abs().max() < 1e-15, "joint {i}: {d}");
        }
        assert_eq!(o[N_JOINTS], t[N_JOINTS]);
    }

    #[test]
    fn floats_are_shortest_round_trip() {
        let u = to_urdf(&Model::puma560_planar());
        assert!(u.contains("<mass value=\"17.4\"/>"), "{u}");
        assert!(u.contains("lower=\"-3.8921\" upper=\"0.7505\""), "{u}");
        assert!(
            u.contains(&format!("velocity=\"{}\"", 45f64.to_radians())),
            "{u}"
        );
        assert!(
            !u.contains("\"-0 ") && !u.contains(" -0 ") && !u.contains(" -0\""),
            "{u}"
        );
    }
}

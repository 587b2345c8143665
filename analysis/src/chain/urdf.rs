//! URDF text to plain data ([`Urdf`]: links, joints with origin, axis,
//! `<limit>` and `<mimic>`), with `roxmltree`. Nothing else of the URDF
//! (inertia, geometry, transmissions, gazebo tags) is read.
//!
//! Hostile input: the text is refused above [`MAX_DESCRIPTION_BYTES`]
//! before any parsing, a document with a DTD (`<!DOCTYPE`, hence any entity
//! declaration: no entity expansion, no billion laughs) is refused
//! (roxmltree's default), and the tree is limited to [`MAX_NODES`] nodes.
//! roxmltree parses without recursion into an arena, so deep nesting costs
//! no stack. Every error names the joint, link or attribute.
//!
//! Units: lengths m, angles rad; a limit's `velocity` is rad/s (m/s for a
//! prismatic joint), `effort` N m (N).

use nalgebra::{Isometry3, Translation3, Unit, UnitQuaternion, Vector3};

/// Largest robot description read, bytes (16 MiB; real URDFs are tens of KiB).
pub const MAX_DESCRIPTION_BYTES: usize = 16 << 20;

/// Most XML nodes (elements, attributes' parents, text) in a description.
pub const MAX_NODES: u32 = 1_000_000;

/// A joint's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis, with position limits.
    Revolute,
    /// Rotation about the axis, without position limits.
    Continuous,
    /// Translation along the axis.
    Prismatic,
    /// No motion.
    Fixed,
    /// `floating` or `planar`: several degrees of freedom, not supported.
    Other,
}

/// A joint's `<limit>` as written (absent attributes: None).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct UrdfLimit {
    /// Lower position limit, rad (m).
    pub lower: Option<f64>,
    /// Upper position limit, rad (m).
    pub upper: Option<f64>,
    /// Velocity limit, rad/s (m/s).
    pub velocity: Option<f64>,
    /// Effort limit, N m (N).
    pub effort: Option<f64>,
}

/// One `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfJoint {
    /// Its name (as in `/joint_states`).
    pub name: String,
    /// Its type.
    pub kind: JointKind,
    /// The type as written (for messages).
    pub type_name: String,
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// Child frame in the parent frame at q = 0 (`<origin xyz rpy>`).
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint (child) frame (default x).
    pub axis: Unit<Vector3<f64>>,
    /// `<limit>`, if present.
    pub limit: Option<UrdfLimit>,
    /// The joint named by `<mimic joint>`, if present.
    pub mimic: Option<String>,
}

/// The parts of a URDF a serial chain needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Urdf {
    /// `<robot name>`.
    pub name: String,
    /// Link names in document order.
    pub links: Vec<String>,
    /// Joints in document order.
    pub joints: Vec<UrdfJoint>,
}

impl Urdf {
    /// A joint by name.
    pub fn joint(&self, name: &str) -> Option<&UrdfJoint> {
        self.joints.iter().find(|j| j.name == name)
    }
}

/// Parses `text` (see the module docs for what is refused).
pub fn parse(text: &str) -> Result<Urdf, String> {
    if text.len() > MAX_DESCRIPTION_BYTES {
        return Err(format!(
            "the description is {} bytes, more than the {} read",
            text.len(),
            MAX_DESCRIPTION_BYTES
        ));
    }
    let opts = roxmltree::ParsingOptions {
        allow_dtd: false,
        nodes_limit: MAX_NODES,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(text, opts).map_err(|e| match e {
        roxmltree::Error::DtdDetected => {
            "the description has a DTD (<!DOCTYPE ...>), which is not read (no entity expansion)"
                .to_string()
        }
        e => format!("not well-formed XML: {e}"),
    })?;
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(format!(
            "the root element is <{}>, not <robot>",
            robot.tag_name().name()
        ));
    }
    let mut links = Vec::new();
    let mut joints = Vec::new();
    for e in robot.children().filter(|n| n.is_element()) {
        match e.tag_name().name() {
            "link" => links.push(
                e.attribute("name")
                    .ok_or("a <link> has no name")?
                    .to_string(),
            ),
            "joint" => joints.push(joint(&e)?),
            _ => {}
        }
    }
    Ok(Urdf {
        name: robot.attribute("name").unwrap_or("").to_string(),
        links,
        joints,
    })
}

fn joint(e: &roxmltree::Node) -> Result<UrdfJoint, String> {
    let name = e
        .attribute("name")
        .ok_or("a <joint> has no name")?
        .to_string();
    let type_name = e.attribute("type").unwrap_or("").to_string();
    let kind = match type_name.as_str() {
        "revolute" => JointKind::Revolute,
        "continuous" => JointKind::Continuous,
        "prismatic" => JointKind::Prismatic,
        "fixed" => JointKind::Fixed,
        "floating" | "planar" => JointKind::Other,
        t => return Err(format!("joint {name}: unknown type {t:?}")),
    };
    let child_el = |tag: &str| e.children().find(|c| c.has_tag_name(tag));
    let link_of = |tag: &str| -> Result<String, String> {
        child_el(tag)
            .and_then(|c| c.attribute("link"))
            .map(str::to_string)
            .ok_or_else(|| format!("joint {name}: no <{tag} link=...>"))
    };
    let parent = link_of("parent")?;
    let child = link_of("child")?;
    let origin = match child_el("origin") {
        None => Isometry3::identity(),
        Some(o) => {
            let xyz = triple(o.attribute("xyz"), &name, "origin xyz")?;
            let rpy = triple(o.attribute("rpy"), &name, "origin rpy")?;
            Isometry3::from_parts(
                Translation3::from(xyz),
                UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
            )
        }
    };
    let axis = match child_el("axis").and_then(|a| a.attribute("xyz")) {
        None => Vector3::x_axis(),
        Some(s) => {
            let v = triple(Some(s), &name, "axis xyz")?;
            Unit::try_new(v, 1e-12).ok_or_else(|| format!("joint {name}: axis {s:?} is zero"))?
        }
    };
    let limit = match child_el("limit") {
        None => None,
        Some(l) => {
            let num = |attr: &str| -> Result<Option<f64>, String> {
                l.attribute(attr)
                    .map(|s| number(s, &name, &format!("limit {attr}")))
                    .transpose()
            };
            Some(UrdfLimit {
                lower: num("lower")?,
                upper: num("upper")?,
                velocity: num("velocity")?,
                effort: num("effort")?,
            })
        }
    };
    let mimic = child_el("mimic").map(|m| m.attribute("joint").unwrap_or("").to_string());
    Ok(UrdfJoint {
        name,
        kind,
        type_name,
        parent,
        child,
        origin,
        axis,
        limit,
        mimic,
    })
}

fn number(s: &str, joint: &str, what: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!(
            "joint {joint}: {what} {s:?} is not a finite number"
        )),
    }
}

/// Three numbers separated by whitespace; absent: zeros.
fn triple(s: Option<&str>, joint: &str, what: &str) -> Result<Vector3<f64>, String> {
    let Some(s) = s else {
        return Ok(Vector3::zeros());
    };
    let mut v = Vector3::zeros();
    let mut parts = s.split_whitespace();
    for i in 0..3 {
        let p = parts
            .next()
            .ok_or_else(|| format!("joint {joint}: {what} {s:?} has fewer than 3 numbers"))?;
        v[i] = number(p, joint, what)?;
    }
    if parts.next().is_some() {
        return Err(format!(
            "joint {joint}: {what} {s:?} has more than 3 numbers"
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_joints_and_refuses_dtds() {
        let u = parse(
            r#"<robot name="r"><link name="a"/><link name="b"/>
            <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
            <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 2"/>
            <limit lower="-1" upper="1" velocity="2" effort="3"/></joint></robot>"#,
        )
        .unwrap();
        let j = u.joint("j").unwrap();
        assert_eq!(j.kind, JointKind::Revolute);
        assert_eq!(j.axis.into_inner(), Vector3::z());
        assert_eq!(j.limit.unwrap().effort, Some(3.0));
        assert!(
            (j.origin * nalgebra::Point3::new(1.0, 0.0, 0.0)
                - nalgebra::Point3::new(1.0, 1.0, 0.0))
            .norm()
                < 1e-12
        );
        let bomb = r#"<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa"><!ENTITY b "&a;&a;&a;">]><robot name="&b;"/>"#;
        assert!(parse(bomb).unwrap_err().contains("DTD"));
        assert!(parse(
            "<robot><joint name=\"j\" type=\"revolute\"><parent link=\"a\"/></joint></robot>"
        )
        .unwrap_err()
        .contains("joint j: no <child"));
        assert!(parse("<robot").unwrap_err().contains("not well-formed"));
    }
}

//! A serial kinematic chain from a URDF, for any arm: which joints move the
//! tool, in which order, about which axes ([`Chain::build`]); forward
//! kinematics ([`fk`]), the geometric Jacobian and the singularity measures
//! ([`jacobian`]). The URDF text itself is read by [`urdf`]; reading it from a
//! log or a file is the caller's (`runlog`).
//!
//! The chain runs from the root link (the tip's ancestor without a parent)
//! to the tip: `--tip LINK`, or the child link of the last analyzed joint,
//! followed on through fixed joints while each link has exactly one child
//! joint and it is fixed (so `tool0` or `flange` when they hang off the last
//! link). Fixed joints are folded into the next joint's origin (or into the
//! tail after the last). Revolute, continuous and prismatic joints move; a
//! mimic joint, a floating or planar joint, an analyzed joint that is fixed,
//! missing or off the root-tip path (a branch), a link with two parents and
//! a cycle are refused with a message naming the joint or link. A movable
//! joint on the path that is not analyzed is held at 0 (a warning).
//!
//! Frames: everything is in the root link's frame; units m and rad.

pub mod fk;
pub mod jacobian;
pub mod urdf;

use std::collections::BTreeMap;

use nalgebra::{Isometry3, Unit, Vector3};

pub use jacobian::Measures;
use urdf::{JointKind, Urdf};

/// One moving joint of a [`Chain`].
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// Its URDF name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The joint frame in the previous moving joint's frame (or the root's)
    /// at q = 0, with the fixed joints between them folded in.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Index of its value in the analyzed joint vector; None: held at 0.
    pub q_index: Option<usize>,
}

/// The plane of a planar chain (all revolute axes parallel to `normal`,
/// all prismatic axes perpendicular to it), in the root frame: the task
/// Jacobian is 3 x n, rows (v . e1, v . e2, omega . normal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plane {
    /// In-plane unit vector (x of the root when the normal is z).
    pub e1: Vector3<f64>,
    /// In-plane unit vector, normal x e1.
    pub e2: Vector3<f64>,
    /// The common axis of the revolute joints (with positive z, or x, or y component).
    pub normal: Vector3<f64>,
}

/// A serial chain from the root link to the tip link.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The root link (the frame of every result).
    pub root: String,
    /// The tip link (the tool point is its origin).
    pub tip: String,
    /// The moving joints from root to tip.
    pub joints: Vec<ChainJoint>,
    /// The tip frame in the last moving joint's frame (fixed joints after it).
    pub tail: Isometry3<f64>,
    /// Some for a planar chain (3 x n task Jacobian), None: spatial (6 x n).
    pub plane: Option<Plane>,
    /// Number of analyzed joints (the length of q).
    pub n_q: usize,
}

/// Most links walked up from one link (longer: a cycle).
fn max_depth(urdf: &Urdf) -> usize {
    urdf.joints.len() + 1
}

/// The joint whose child is `link`, by link; Err for a link with two
/// parents or a cycle (found in one pass: each link is walked up once).
fn parents(urdf: &Urdf) -> Result<BTreeMap<&str, usize>, String> {
    let mut parent_of: BTreeMap<&str, usize> = BTreeMap::new();
    for (i, j) in urdf.joints.iter().enumerate() {
        if let Some(&k) = parent_of.get(j.child.as_str()) {
            return Err(format!(
                "link {} has two parent joints, {} and {} (not a tree)",
                j.child, urdf.joints[k].name, j.name
            ));
        }
        parent_of.insert(j.child.as_str(), i);
    }
    // 1: on the walk in progress, 2: known to reach a root.
    let mut state: BTreeMap<&str, u8> = BTreeMap::new();
    let mut walk = Vec::new();
    for j in &urdf.joints {
        let mut at = j.child.as_str();
        walk.clear();
        loop {
            match state.get(at) {
                Some(2) => break,
                Some(_) => {
                    return Err(format!(
                        "the links above {} form a cycle (through link {at})",
                        j.child
                    ));
                }
                None => {}
            }
            state.insert(at, 1);
            walk.push(at);
            match parent_of.get(at) {
                Some(&p) => at = urdf.joints[p].parent.as_str(),
                None => break,
            }
        }
        for l in &walk {
            state.insert(l, 2);
        }
    }
    Ok(parent_of)
}

/// The joints from the root down to `link` (indices, root first).
fn path_to(
    urdf: &Urdf,
    parent_of: &BTreeMap<&str, usize>,
    link: &str,
) -> Result<Vec<usize>, String> {
    let mut path = Vec::new();
    let mut at = link;
    while let Some(&j) = parent_of.get(at) {
        if path.len() >= max_depth(urdf) {
            return Err(format!(
                "the links above {link} form a cycle (through link {at})"
            ));
        }
        path.push(j);
        at = urdf.joints[j].parent.as_str();
    }
    path.reverse();
    Ok(path)
}

/// That `joints` are all in the URDF, none mimics another, and each can
/// move (revolute, continuous or prismatic); Err naming those that fail.
fn check_joints(urdf: &Urdf, joints: &[String]) -> Result<(), String> {
    let missing: Vec<&str> = joints
        .iter()
        .filter(|n| urdf.joint(n).is_none())
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "joint{} {} not in the URDF (it has: {})",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            urdf.joints
                .iter()
                .map(|j| j.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    for name in joints {
        let Some(j) = urdf.joint(name) else { continue };
        if let Some(m) = &j.mimic {
            return Err(format!(
                "joint {name} mimics joint {m}: mimic joints are not supported"
            ));
        }
        if matches!(j.kind, JointKind::Fixed | JointKind::Other) {
            return Err(format!(
                "joint {name} is {} in the URDF, not revolute, continuous or prismatic",
                j.type_name
            ));
        }
    }
    Ok(())
}

/// The moving joints along `path` (URDF joint indices, root first), each
/// with the fixed joints before it folded into its origin; the fixed
/// transform after the last; warnings about the joints that are not among
/// `joints` (held at 0). `from_to` names the chain in errors.
fn moving_joints(
    urdf: &Urdf,
    path: &[usize],
    joints: &[String],
    from_to: &str,
) -> Result<(Vec<ChainJoint>, Isometry3<f64>, Vec<String>), String> {
    let mut warnings = Vec::new();
    let mut acc = Isometry3::identity();
    let mut out = Vec::new();
    for &ji in path {
        let j = &urdf.joints[ji];
        match j.kind {
            JointKind::Fixed => {
                acc *= j.origin;
                continue;
            }
            JointKind::Other => {
                return Err(format!(
                    "joint {} on the chain {from_to} is {}: not supported",
                    j.name, j.type_name
                ));
            }
            _ => {}
        }
        if let Some(m) = &j.mimic {
            return Err(format!(
                "joint {} on the chain mimics joint {m}: mimic joints are not supported",
                j.name
            ));
        }
        let q_index = joints.iter().position(|n| n == &j.name);
        if q_index.is_none() {
            warnings.push(format!(
                "joint {} on the chain {from_to} is not among the analyzed joints: held at 0",
                j.name
            ));
        }
        out.push(ChainJoint {
            name: j.name.clone(),
            kind: j.kind,
            origin: acc * j.origin,
            axis: j.axis,
            q_index,
        });
        acc = Isometry3::identity();
    }
    Ok((out, acc, warnings))
}

impl Chain {
    /// The chain through `joints` (the analyzed joints, in the order of the
    /// q vectors), to `tip` or the default tip; with the warnings about
    /// joints held at 0. Err: why no chain can be built, naming the joint or link.
    pub fn build(
        urdf: &Urdf,
        joints: &[String],
        tip: Option<&str>,
    ) -> Result<(Chain, Vec<String>), String> {
        if joints.is_empty() {
            return Err("no joints to build a chain from".into());
        }
        let parent_of = parents(urdf)?;
        check_joints(urdf, joints)?;
        let tip = match tip {
            Some(t) => {
                if !urdf.links.iter().any(|l| l == t)
                    && !urdf.joints.iter().any(|j| j.child == t || j.parent == t)
                {
                    return Err(format!("--tip {t}: no such link in the URDF"));
                }
                t.to_string()
            }
            None => default_tip(urdf, &parent_of, joints)?,
        };
        let path = path_to(urdf, &parent_of, &tip)?;
        let root = match path.first() {
            Some(&j) => urdf.joints[j].parent.clone(),
            None => tip.clone(),
        };
        for name in joints {
            if !path.iter().any(|&j| &urdf.joints[j].name == name) {
                return Err(format!(
                    "joint {name} is not on the chain from {root} to {tip} (a branch); pass --tip or --joints"
                ));
            }
        }
        let from_to = format!("from {root} to {tip}");
        let (out, tail, warnings) = moving_joints(urdf, &path, joints, &from_to)?;
        let mut chain = Chain {
            root,
            tip,
            joints: out,
            tail,
            plane: None,
            n_q: joints.len(),
        };
        chain.plane = chain.find_plane();
        Ok((chain, warnings))
    }

    /// The plane of motion, if every revolute axis is parallel to the first
    /// and every prismatic axis perpendicular to it (checked at q = 0, which
    /// rotations about parallel axes keep).
    fn find_plane(&self) -> Option<Plane> {
        let q0 = vec![0.0; self.n_q];
        let mut axes = Vec::new();
        self.frames(&q0, &mut axes);
        let first = self
            .joints
            .iter()
            .zip(&axes)
            .find(|(j, _)| j.kind != JointKind::Prismatic)
            .map(|(_, (_, a))| *a)?;
        let mut n = first;
        // A canonical sign: the first nonzero of z, x, y positive.
        let key = [n.z, n.x, n.y]
            .into_iter()
            .find(|c| c.abs() > 1e-12)
            .unwrap_or(1.0);
        if key < 0.0 {
            n = -n;
        }
        for (j, (_, a)) in self.joints.iter().zip(&axes) {
            let ok = match j.kind {
                JointKind::Prismatic => a.dot(&n).abs() < 1e-9,
                _ => a.cross(&n).norm() < 1e-9,
            };
            if !ok {
                return None;
            }
        }
        let e1 = if n.z.abs() > 1.0 - 1e-12 {
            Vector3::x()
        } else {
            Vector3::z().cross(&n).normalize()
        };
        Some(Plane {
            e1,
            e2: n.cross(&e1),
            normal: n,
        })
    }
}

/// The child of the last analyzed joint (the one below all others), then on
/// through single fixed child joints.
fn default_tip(
    urdf: &Urdf,
    parent_of: &BTreeMap<&str, usize>,
    joints: &[String],
) -> Result<String, String> {
    let mut best: Option<(String, Vec<usize>)> = None;
    for name in joints {
        let Some(j) = urdf.joint(name) else { continue };
        let path = path_to(urdf, parent_of, &j.child)?;
        if best.as_ref().is_none_or(|(_, p)| path.len() > p.len()) {
            best = Some((j.child.clone(), path));
        }
    }
    let Some((mut tip, path)) = best else {
        return Err("no analyzed joint in the URDF".into());
    };
    if let Some(off) = joints
        .iter()
        .find(|n| !path.iter().any(|&j| &urdf.joints[j].name == *n))
    {
        return Err(format!(
            "joint {off} is not on the chain to {tip}, the child of the deepest analyzed joint (a branch); pass --tip or --joints"
        ));
    }
    let mut children: BTreeMap<&str, Vec<usize>> = BTreeMap::new();
    for (i, j) in urdf.joints.iter().enumerate() {
        children.entry(j.parent.as_str()).or_default().push(i);
    }
    for _ in 0..max_depth(urdf) {
        match children.get(tip.as_str()).map(Vec::as_slice) {
            Some(&[k]) if urdf.joints[k].kind == JointKind::Fixed => {
                tip = urdf.joints[k].child.clone()
            }
            _ => break,
        }
    }
    Ok(tip)
}

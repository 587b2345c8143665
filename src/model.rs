//! The robot model: DH table, link inertial parameters and limits, loaded
//! from a TOML file in `data/models/` with serde and validated.
//!
//! Frames: all vectors are in Table 1's base frame {0}, whose y axis points
//! along gravity (down). Lengths m, masses kg, inertias kg m^2, torques N m,
//! angles rad, rates rad/s (the file's velocity and acceleration limits are
//! in deg/s and deg/s^2, as the lab simulator's GUI shows them, and are
//! converted on load). The model does no kinematics itself: see
//! [`crate::kinematics`] and [`crate::dynamics`].

use std::path::Path;

use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Number of joints of the planar chain.
pub const N_JOINTS: usize = 3;

/// A joint-space vector: one entry per joint (rad, rad/s, N m, ...).
pub type JointVector = Vector3<f64>;

/// The built-in models, by name, with their TOML text (from `data/models/`).
pub const BUILTIN_MODELS: &[(&str, &str)] = &[
    (
        "puma560_planar",
        include_str!("../data/models/puma560_planar.toml"),
    ),
    (
        "puma560_planar_no_gripper",
        include_str!("../data/models/puma560_planar_no_gripper.toml"),
    ),
];

/// One row of a modified (Craig) DH table: the transform from frame i-1 to
/// frame i is Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d), with
/// theta = q_i + theta_offset for a joint row and theta = theta_offset for the
/// tool row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DhRow {
    /// alpha_{i-1}: twist about x_{i-1}, rad. Must be 0 or +-pi (planar chain).
    pub alpha: f64,
    /// a_{i-1}: distance along x_{i-1}, m.
    pub a: f64,
    /// d_i: offset along z_i, m (no effect on the planar motion).
    pub d: f64,
    /// Constant added to the joint angle, rad.
    pub theta_offset: f64,
}

/// Inertial parameters and limits of one link and its joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Joint name, as recorded in `sensor_msgs/JointState.name`.
    pub name: String,
    /// Link mass, kg.
    pub mass: f64,
    /// Centre of mass along the link's own x axis from its joint, m.
    pub com: f64,
    /// Link inertia about its centre of mass (z axis), kg m^2.
    pub inertia: f64,
    /// Rotor (armature) inertia reflected to the joint, kg m^2.
    pub rotor_inertia: f64,
    /// Viscous friction at the joint, N m s/rad.
    #[serde(default)]
    pub viscous_friction: f64,
    /// Torque limit (symmetric), N m.
    pub torque_limit: f64,
    /// Joint range [min, max], rad.
    pub range: [f64; 2],
    /// Velocity limit, deg/s (converted by [`Model::qd_max`]).
    pub qd_max_deg: f64,
    /// Acceleration limit, deg/s^2 (converted by [`Model::qdd_max`]).
    pub qdd_max_deg: f64,
}

/// A planar 3-DOF revolute chain with its dynamics parameters and limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// One line on what it is.
    #[serde(default)]
    pub description: String,
    /// Magnitude of gravity, m/s^2.
    pub gravity_mps2: f64,
    /// Unit direction of gravity in the base frame {0} (x, y).
    pub gravity_direction: [f64; 2],
    /// DH rows of joints 1..3 (modified convention).
    pub dh: [DhRow; N_JOINTS],
    /// The tool frame E relative to frame 3.
    pub tool: DhRow,
    /// Links 1..3.
    pub links: [Link; N_JOINTS],
}

impl Model {
    /// Parses a model from TOML text; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        let model: Model = toml::from_str(text).map_err(|e| Error::Parse {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        model.validate(file)?;
        Ok(model)
    }

    /// Loads and validates a model file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// A built-in model by name (see [`BUILTIN_MODELS`]).
    pub fn builtin(name: &str) -> Result<Self> {
        let (_, text) = BUILTIN_MODELS
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                let names: Vec<_> = BUILTIN_MODELS.iter().map(|(n, _)| *n).collect();
                Error::invalid(
                    name,
                    "model",
                    format!(
                        "no built-in model `{name}` (built-in: {})",
                        names.join(", ")
                    ),
                )
            })?;
        Self::from_toml_str(text, &format!("built-in model {name}"))
    }

    /// The lab's default model, `puma560_planar`.
    pub fn puma560_planar() -> Self {
        // The built-in text is part of the binary and covered by tests.
        Self::builtin("puma560_planar").expect("built-in model puma560_planar is valid")
    }

    /// Checks ranges: positive lengths, masses and limits, ordered ranges,
    /// planar twists, finite numbers. Errors name `file` and the dotted key.
    pub fn validate(&self, file: &str) -> Result<()> {
        self.validate_gravity(file)?;
        self.validate_dh(file)?;
        for (i, l) in self.links.iter().enumerate() {
            l.validate(file, i)?;
        }
        Ok(())
    }

    /// Gravity: a finite magnitude >= 0 (m/s²) along a unit direction.
    fn validate_gravity(&self, file: &str) -> Result<()> {
        check_finite(file, "gravity_mps2".into(), self.gravity_mps2)?;
        if self.gravity_mps2 < 0.0 {
            return Err(Error::invalid(
                file,
                "gravity_mps2",
                format!("must be >= 0, got {}", self.gravity_mps2),
            ));
        }
        let gd = Vector2::from(self.gravity_direction);
        if !((gd.norm() - 1.0).abs() < 1e-9) {
            return Err(Error::invalid(
                file,
                "gravity_direction",
                format!("must be a unit vector, has norm {}", gd.norm()),
            ));
        }
        Ok(())
    }

    /// The DH rows and the tool row: finite, planar twists (0 or ±pi), and
    /// link lengths (the a of the next row) > 0 m.
    fn validate_dh(&self, file: &str) -> Result<()> {
        let rows = self
            .dh
            .iter()
            .enumerate()
            .map(|(i, r)| (format!("dh[{i}]"), r));
        for (key, row) in rows.chain(std::iter::once(("tool".to_string(), &self.tool))) {
            for (k, v) in [
                ("alpha", row.alpha),
                ("a", row.a),
                ("d", row.d),
                ("theta_offset", row.theta_offset),
            ] {
                check_finite(file, format!("{key}.{k}"), v)?;
            }
            let s = row.alpha.cos();
            if (s.abs() - 1.0).abs() > 1e-9 {
                return Err(Error::invalid(
                    file,
                    format!("{key}.alpha"),
                    format!("must be 0 or +-pi for a planar chain, got {}", row.alpha),
                ));
            }
        }
        // Link lengths are the a of the next row: dh[1].a, dh[2].a, tool.a.
        for (key, a) in [
            ("dh[1].a", self.dh[1].a),
            ("dh[2].a", self.dh[2].a),
            ("tool.a", self.tool.a),
        ] {
            if a <= 0.0 {
                return Err(Error::invalid(
                    file,
                    key,
                    format!("link length must be > 0 m, got {a}"),
                ));
            }
        }
        Ok(())
    }

    /// Link lengths l1, l2, l3 (m): the a of the row after each joint.
    pub fn lengths(&self) -> JointVector {
        Vector3::new(self.dh[1].a, self.dh[2].a, self.tool.a)
    }

    /// Gravity vector in the base frame {0}, m/s^2.
    pub fn gravity(&self) -> Vector2<f64> {
        Vector2::from(self.gravity_direction) * self.gravity_mps2
    }

    /// Velocity limits, rad/s.
    pub fn qd_max(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].qd_max_deg.to_radians())
    }

    /// Acceleration limits, rad/s^2.
    pub fn qdd_max(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].qdd_max_deg.to_radians())
    }

    /// Torque limits, N m.
    pub fn tau_max(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].torque_limit)
    }

    /// Lower joint limits, rad.
    pub fn q_min(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].range[0])
    }

    /// Upper joint limits, rad.
    pub fn q_max(&self) -> JointVector {
        JointVector::from_fn(|i, _| self.links[i].range[1])
    }

    /// Joint names, in order.
    pub fn joint_names(&self) -> [String; N_JOINTS] {
        [
            self.links[0].name.clone(),
            self.links[1].name.clone(),
            self.links[2].name.clone(),
        ]
    }

    /// The model as TOML text (for recording it in a log).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// An error unless `v` is a finite number; it names `file` and `key`.
fn check_finite(file: &str, key: String, v: f64) -> Result<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            file,
            key,
            format!("must be a finite number, got {v}"),
        ))
    }
}

impl Link {
    /// Checks link `i` (0-based) of a model read from `file`: finite
    /// numbers, a name, positive mass and limits, non-negative inertias and
    /// friction, an ordered range.
    fn validate(&self, file: &str, i: usize) -> Result<()> {
        let l = self;
        let bad = |key: String, msg: String| Err(Error::invalid(file, key, msg));
        let k = |f: &str| format!("links[{i}].{f}");
        for (f, v) in [
            ("mass", l.mass),
            ("com", l.com),
            ("inertia", l.inertia),
            ("rotor_inertia", l.rotor_inertia),
            ("viscous_friction", l.viscous_friction),
            ("torque_limit", l.torque_limit),
            ("range", l.range[0]),
            ("range", l.range[1]),
            ("qd_max_deg", l.qd_max_deg),
            ("qdd_max_deg", l.qdd_max_deg),
        ] {
            check_finite(file, k(f), v)?;
        }
        if l.name.trim().is_empty() {
            return bad(k("name"), "must not be empty".into());
        }
        for (f, v) in [
            ("mass", l.mass),
            ("torque_limit", l.torque_limit),
            ("qd_max_deg", l.qd_max_deg),
            ("qdd_max_deg", l.qdd_max_deg),
        ] {
            if v <= 0.0 {
                return bad(k(f), format!("must be > 0, got {v}"));
            }
        }
        for (f, v) in [
            ("inertia", l.inertia),
            ("rotor_inertia", l.rotor_inertia),
            ("viscous_friction", l.viscous_friction),
        ] {
            if v < 0.0 {
                return bad(k(f), format!("must be >= 0, got {v}"));
            }
        }
        if l.range[0] >= l.range[1] {
            return bad(
                k("range"),
                format!(
                    "inverted or empty range [{}, {}]: min must be < max",
                    l.range[0], l.range[1]
                ),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(edit: impl Fn(&mut toml::Table)) -> Result<Model> {
        let mut t: toml::Table = toml::from_str(BUILTIN_MODELS[0].1).unwrap();
        edit(&mut t);
        Model::from_toml_str(&toml::to_string(&t).unwrap(), "m.toml")
    }

    #[test]
    fn builtin_models_load_with_errata_values() {
        let m = Model::puma560_planar();
        assert_eq!(m.lengths(), Vector3::new(0.4318, 0.4331, 0.16));
        assert!((m.qd_max()[2] - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        assert!((m.qdd_max()[0] - std::f64::consts::FRAC_PI_3).abs() < 1e-15);
        let g = Model::builtin("puma560_planar_no_gripper").unwrap();
        assert_eq!(g.tool.a, 0.055);
        assert_eq!(g.links[2].mass, 0.09);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = with(|t| {
            t.insert("colour".into(), toml::Value::from("red"));
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("m.toml") && e.contains("colour"), "{e}");
    }

    #[test]
    fn missing_key_is_named() {
        let e = with(|t| {
            t["links"].as_array_mut().unwrap()[1]
                .as_table_mut()
                .unwrap()
                .remove("mass");
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("m.toml") && e.contains("mass"), "{e}");
    }

    #[test]
    fn bad_values_name_their_key() {
        let e = with(|t| {
            t["links"].as_array_mut().unwrap()[2]
                .as_table_mut()
                .unwrap()
                .insert("mass".into(), (-1.0).into());
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("links[2].mass"), "{e}");
        let e = with(|t| {
            t["dh"].as_array_mut().unwrap()[1]
                .as_table_mut()
                .unwrap()
                .insert("a".into(), 0.0.into());
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("dh[1].a"), "{e}");
        let e = with(|t| {
            let r = toml::Value::Array(vec![1.0.into(), (-1.0).into()]);
            t["links"].as_array_mut().unwrap()[0]
                .as_table_mut()
                .unwrap()
                .insert("range".into(), r);
        })
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("links[0].range") && e.contains("inverted"),
            "{e}"
        );
    }

    #[test]
    fn unknown_builtin_lists_the_known_ones() {
        let e = Model::builtin("kuka").unwrap_err().to_string();
        assert!(e.contains("puma560_planar"), "{e}");
    }
}

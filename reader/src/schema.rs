//! `ros2msg` schema texts: the message definitions that rosbag2 stores in an
//! MCAP Schema record, built from the `.msg` files under `data/msgs/`.
//!
//! Owns the bundled definitions and the text builder. The text is the one
//! Python `rosbags` generates for ROS 2 (`generate_msgdef(name,
//! ros_version=2)`), byte for byte, because readers match on it:
//! - each definition is normalized: comments, blank lines and field
//!   defaults dropped; one space between type and name; constants
//!   (`TYPE NAME=VALUE`, value canonicalized as rosbags does) before fields;
//!   every line ends with `\n`;
//! - message types are spelled `pkg/Type` (a bare name is of the same
//!   package, bare `Header` is `std_msgs/Header`);
//! - after the top-level definition, every transitive dependency once, in
//!   depth-first pre-order of first use: a line of 80 `=`, `MSG: pkg/Type`,
//!   then its definition.
//!
//! The lines are read by the one message-definition grammar,
//! [`super::msg`] (the same one every decoder of `puma-analyze` uses):
//! comment stripping, `TYPE NAME[ DEFAULT]` / `TYPE NAME=VALUE`, type tokens
//! and array kinds, identifiers, primitive names. This module keeps only
//! what is specific to rosbag2's text: constant values canonicalized as
//! rosbags writes them (a string constant's unquoted value runs to the end
//! of the line, `#` included), the `pkg/Type` spelling and the dependency
//! order.
//!
//! It does not parse CDR or check field values (see `cdr` and the message
//! modules); `tests/interop/check_msgdefs.py` checks the output against
//! rosbags.

use std::sync::OnceLock;

use crate::ros2msg::{self as msg, ArrayKind, FieldType, TypeToken, Wire};

/// The `.msg` files pumalab ships, by full type name (`pkg/msg/Type`).
const BUNDLED: &[(&str, &str)] = &[
    (
        "builtin_interfaces/msg/Duration",
        include_str!("../../data/msgs/builtin_interfaces/Duration.msg"),
    ),
    (
        "builtin_interfaces/msg/Time",
        include_str!("../../data/msgs/builtin_interfaces/Time.msg"),
    ),
    (
        "geometry_msgs/msg/Point",
        include_str!("../../data/msgs/geometry_msgs/Point.msg"),
    ),
    (
        "geometry_msgs/msg/Pose",
        include_str!("../../data/msgs/geometry_msgs/Pose.msg"),
    ),
    (
        "geometry_msgs/msg/PoseStamped",
        include_str!("../../data/msgs/geometry_msgs/PoseStamped.msg"),
    ),
    (
        "geometry_msgs/msg/Quaternion",
        include_str!("../../data/msgs/geometry_msgs/Quaternion.msg"),
    ),
    (
        "geometry_msgs/msg/Transform",
        include_str!("../../data/msgs/geometry_msgs/Transform.msg"),
    ),
    (
        "geometry_msgs/msg/TransformStamped",
        include_str!("../../data/msgs/geometry_msgs/TransformStamped.msg"),
    ),
    (
        "geometry_msgs/msg/Twist",
        include_str!("../../data/msgs/geometry_msgs/Twist.msg"),
    ),
    (
        "geometry_msgs/msg/TwistStamped",
        include_str!("../../data/msgs/geometry_msgs/TwistStamped.msg"),
    ),
    (
        "geometry_msgs/msg/Vector3",
        include_str!("../../data/msgs/geometry_msgs/Vector3.msg"),
    ),
    (
        "rosgraph_msgs/msg/Clock",
        include_str!("../../data/msgs/rosgraph_msgs/Clock.msg"),
    ),
    (
        "sensor_msgs/msg/JointState",
        include_str!("../../data/msgs/sensor_msgs/JointState.msg"),
    ),
    (
        "std_msgs/msg/Header",
        include_str!("../../data/msgs/std_msgs/Header.msg"),
    ),
    (
        "std_msgs/msg/String",
        include_str!("../../data/msgs/std_msgs/String.msg"),
    ),
    (
        "tf2_msgs/msg/TFMessage",
        include_str!("../../data/msgs/tf2_msgs/TFMessage.msg"),
    ),
    (
        "trajectory_msgs/msg/JointTrajectory",
        include_str!("../../data/msgs/trajectory_msgs/JointTrajectory.msg"),
    ),
    (
        "trajectory_msgs/msg/JointTrajectoryPoint",
        include_str!("../../data/msgs/trajectory_msgs/JointTrajectoryPoint.msg"),
    ),
];

/// The line between definitions: exactly 80 `=`.
const SEPARATOR: &str =
    "================================================================================";

/// Why a schema text could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SchemaError {
    /// No definition was found for a type.
    #[error("no .msg definition for {type_name}{}", needed_by.as_ref().map(|n| format!(" (a field type of {n})")).unwrap_or_default())]
    UnknownType {
        /// The type looked up, `pkg/msg/Type`.
        type_name: String,
        /// The type whose field needed it, if not the top level.
        needed_by: Option<String>,
    },
    /// A type name is not of the form `pkg/msg/Type`.
    #[error("type name {type_name:?} is not of the form pkg/msg/Type")]
    BadTypeName {
        /// The name given.
        type_name: String,
    },
    /// A line of a definition could not be read.
    #[error("{type_name} line {line}: {reason}: {text:?}")]
    BadLine {
        /// The type whose definition it is.
        type_name: String,
        /// 1-based line number in its `.msg` source.
        line: usize,
        /// The line as written.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// The bundled `.msg` source of `type_name` (`pkg/msg/Type`), as stored
/// under `data/msgs/<pkg>/<Type>.msg`, comments included.
pub fn bundled_definition(type_name: &str) -> Option<&'static str> {
    BUNDLED
        .iter()
        .find(|(name, _)| *name == type_name)
        .map(|(_, src)| *src)
}

/// Full names (`pkg/msg/Type`) of every bundled definition, sorted.
pub fn bundled_type_names() -> impl Iterator<Item = &'static str> {
    BUNDLED.iter().map(|(name, _)| *name)
}

/// Builds the `ros2msg` schema text of `type_name` (`pkg/msg/Type`),
/// taking each definition's `.msg` source from `lookup`.
///
/// # Errors
/// [`SchemaError`] if a type has no definition, a name is malformed, or a
/// line cannot be read.
pub fn schema_text<'a>(
    type_name: &str,
    lookup: impl Fn(&str) -> Option<&'a str>,
) -> Result<String, SchemaError> {
    let src = lookup(type_name).ok_or_else(|| SchemaError::UnknownType {
        type_name: type_name.to_owned(),
        needed_by: None,
    })?;
    let top = normalize(type_name, src)?;
    // Dependencies in order of first use; a slot is taken before its own
    // dependencies are visited, as rosbags does (pre-order).
    let mut deps: Vec<(String, String)> = Vec::new();
    let mut visiting = vec![type_name.to_owned()];
    visit_deps(&top, type_name, &lookup, &mut deps, &mut visiting)?;

    let mut out = top.text;
    for (name, text) in &deps {
        out.push_str(SEPARATOR);
        out.push_str("\nMSG: ");
        out.push_str(&denormalize(name));
        out.push('\n');
        out.push_str(text);
    }
    Ok(out)
}

/// Adds the dependencies of `def` (the definition of `owner`) to `deps`.
fn visit_deps<'a>(
    def: &Definition,
    owner: &str,
    lookup: &impl Fn(&str) -> Option<&'a str>,
    deps: &mut Vec<(String, String)>,
    visiting: &mut Vec<String>,
) -> Result<(), SchemaError> {
    for dep in &def.deps {
        if deps.iter().any(|(name, _)| name == dep) || visiting.contains(dep) {
            continue;
        }
        let src = lookup(dep).ok_or_else(|| SchemaError::UnknownType {
            type_name: dep.clone(),
            needed_by: Some(owner.to_owned()),
        })?;
        let slot = deps.len();
        deps.push((dep.clone(), String::new()));
        let sub = normalize(dep, src)?;
        visiting.push(dep.clone());
        visit_deps(&sub, dep, lookup, deps, visiting)?;
        visiting.pop();
        deps[slot].1 = sub.text;
    }
    Ok(())
}

/// The schema text of a bundled type, built on first use and kept in
/// `cell` (one `static` per message type).
///
/// # Panics
/// If the bundled `.msg` files are inconsistent (a missing dependency or an
/// unreadable line). They are fixed at compile time and a unit test builds
/// every bundled type, so this cannot happen in a tested build.
pub fn bundled_schema_text(cell: &'static OnceLock<String>, type_name: &str) -> &'static str {
    cell.get_or_init(|| match schema_text(type_name, bundled_definition) {
        Ok(text) => text,
        Err(e) => panic!("bundled message definitions under data/msgs are inconsistent: {e}"),
    })
}

/// One definition, normalized.
struct Definition {
    /// Constants then fields, one per line, each ending in `\n`.
    text: String,
    /// Full names of the message types its fields use, in field order.
    deps: Vec<String>,
}

/// Splits `pkg/msg/Type` into `pkg` and `Type`.
fn split_type_name(type_name: &str) -> Result<(&str, &str), SchemaError> {
    match type_name.split('/').collect::<Vec<_>>()[..] {
        [pkg, "msg", name] if !pkg.is_empty() && !name.is_empty() => Ok((pkg, name)),
        _ => Err(SchemaError::BadTypeName {
            type_name: type_name.to_owned(),
        }),
    }
}

/// `pkg/msg/Type` as the schema text spells it: `pkg/Type`.
fn denormalize(type_name: &str) -> String {
    match split_type_name(type_name) {
        Ok((pkg, name)) => format!("{pkg}/{name}"),
        Err(_) => type_name.to_owned(),
    }
}

/// Normalizes the `.msg` source of `type_name` as rosbags prints it. The
/// lines are read by the grammar of [`super::msg`] (comments, `TYPE NAME`,
/// `TYPE NAME DEFAULT`, `TYPE NAME=VALUE`, type tokens); what is decided
/// here is only the spelling of the result.
fn normalize(type_name: &str, source: &str) -> Result<Definition, SchemaError> {
    let (pkg, _) = split_type_name(type_name)?;
    let mut constants = String::new();
    let mut fields = String::new();
    let mut deps = Vec::new();
    for (i, raw) in source.lines().enumerate() {
        let line_no = i + 1;
        let bad = |reason: String| SchemaError::BadLine {
            type_name: type_name.to_owned(),
            line: line_no,
            text: raw.to_owned(),
            reason,
        };
        let code = msg::strip_comment(raw).trim();
        if code.is_empty() {
            continue;
        }
        if msg::is_separator(code) {
            return Err(bad(
                "a section separator: a .msg file defines one type, without `MSG:` sections"
                    .to_owned(),
            ));
        }
        let line = msg::parse_line(code, line_no, Wire::Cdr).map_err(bad)?;
        let (token, array) = msg::parse_type_token(&line.ty, Wire::Cdr).map_err(bad)?;
        let printed = match token {
            TypeToken::Element(element) => FieldType { element, array }.to_string(),
            TypeToken::Named(_) if line.constant.is_some() => {
                return Err(bad("a constant whose type is not a primitive".to_owned()))
            }
            TypeToken::Named(base) => {
                let full = full_type_name(pkg, base).ok_or_else(|| {
                    bad("a type name that is not Type, pkg/Type or pkg/msg/Type".to_owned())
                })?;
                let printed = format!("{}{}", denormalize(&full), array_suffix(array));
                if !deps.contains(&full) {
                    deps.push(full);
                }
                printed
            }
        };
        match &line.constant {
            Some(_) if array != ArrayKind::Single => {
                return Err(bad("a constant whose type is an array".to_owned()))
            }
            Some(value) => {
                let value = constant_value(&printed, value, raw);
                constants.push_str(&format!("{printed} {}={value}\n", line.name));
            }
            None => fields.push_str(&format!("{printed} {}\n", line.name)),
        }
    }
    constants.push_str(&fields);
    Ok(Definition {
        text: constants,
        deps,
    })
}

/// The full name (`pkg/msg/Type`) of the message type `base` used in a
/// definition of package `pkg`: a bare name is of the same package, bare
/// `Header` is `std_msgs/msg/Header`.
fn full_type_name(pkg: &str, base: &str) -> Option<String> {
    let ok = |part: &str| msg::is_identifier(part);
    match base.split('/').collect::<Vec<_>>()[..] {
        ["Header"] => Some("std_msgs/msg/Header".to_owned()),
        [t] if ok(t) => Some(format!("{pkg}/msg/{t}")),
        [p, t] if ok(p) && ok(t) => Some(format!("{p}/msg/{t}")),
        [p, "msg", t] if ok(p) && ok(t) => Some(base.to_owned()),
        _ => None,
    }
}

/// The canonical array suffix: ``, `[N]`, `[<=N]` or `[]`.
fn array_suffix(array: ArrayKind) -> String {
    match array {
        ArrayKind::Single => String::new(),
        ArrayKind::Fixed(n) => format!("[{n}]"),
        ArrayKind::Bounded(n) => format!("[<={n}]"),
        ArrayKind::Unbounded => "[]".to_owned(),
    }
}

/// A constant's value as rosbags prints it: strings unquoted and taken to
/// the end of the line; booleans `True`/`False`; integers in decimal;
/// floats as Python's `repr`. `ty` is the printed type (`string`,
/// `string<=N`, a primitive), `value` the grammar's value (comment removed,
/// trimmed), `raw` the whole source line.
fn constant_value(ty: &str, value: &str, raw: &str) -> String {
    if ty == "string"
        || ty == "wstring"
        || ty.starts_with("string<=")
        || ty.starts_with("wstring<=")
    {
        for q in ['"', '\''] {
            if value.len() >= 2 && value.starts_with(q) && value.ends_with(q) {
                return value[1..value.len() - 1].to_owned();
            }
        }
        // Unquoted, rosbags takes the rest of the line, `#` and all.
        return string_constant_rest(raw).unwrap_or(value).to_owned();
    }
    match value {
        "true" | "True" => "True".to_owned(),
        "false" | "False" => "False".to_owned(),
        _ => {
            if let Some(i) = parse_int(value) {
                i.to_string()
            } else if let Ok(f) = value.parse::<f64>() {
                python_float_repr(f)
            } else {
                value.to_owned()
            }
        }
    }
}

/// `VALUE` of the line `TYPE NAME=VALUE`, trimmed, comment included.
fn string_constant_rest(raw: &str) -> Option<&str> {
    let (_, rest) = raw.trim().split_once(char::is_whitespace)?;
    let (_, value) = rest.split_once('=')?;
    Some(value.trim())
}

/// Parses an integer literal: optional sign, then decimal digits or a
/// `0x`/`0o`/`0b` prefixed number.
fn parse_int(v: &str) -> Option<i128> {
    let (neg, digits) = match v.as_bytes().first() {
        Some(b'-') => (true, &v[1..]),
        Some(b'+') => (false, &v[1..]),
        _ => (false, v),
    };
    let lower = digits.to_ascii_lowercase();
    let (radix, body) = if let Some(b) = lower.strip_prefix("0x") {
        (16, b)
    } else if let Some(b) = lower.strip_prefix("0o") {
        (8, b)
    } else if let Some(b) = lower.strip_prefix("0b") {
        (2, b)
    } else {
        (10, lower.as_str())
    };
    if body.is_empty() || !body.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    let magnitude = i128::from_str_radix(body, radix).ok()?;
    Some(if neg { -magnitude } else { magnitude })
}

/// `x` as Python's `repr(float)`: shortest round-trip digits, positional
/// for decimal exponents in [-4, 16), else `d.ddde+XX`.
fn python_float_repr(x: f64) -> String {
    if x.is_nan() {
        return "nan".to_owned();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.to_owned();
    }
    let sci = format!("{x:e}");
    let (mantissa, exp) = sci.split_once('e').unwrap_or((sci.as_str(), "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    if (-4..16).contains(&exp) {
        let s = format!("{x}");
        if s.contains('.') {
            s
        } else {
            s + ".0"
        }
    } else {
        let sign = if exp < 0 { '-' } else { '+' };
        format!("{mantissa}e{sign}{:02}", exp.abs())
    }
}

/// Definitions only tests use, to check normalization on what pumalab's own
/// definitions lack (constants, defaults, arrays, relative names). The
/// Python check regenerates them with rosbags too.
#[doc(hidden)]
pub const FIXTURES: &[(&str, &str)] = &[
    (
        "pumalab_test_msgs/msg/Quirks",
        "# a comment line\n   # an indented comment\n\nuint8 A=1\nfloat64 B = 1.50   # trailing comment\nint32 C=-007\nint32 H=0x10\nbool T=true\nbool F=False\nfloat64 TINY=1e-7\nfloat64 BIG=1e16\nfloat64 WHOLE=3\nfloat64 HALF=.5\nstring S=\"x#y\"\nstring U=  spaced out  \nbyte b  # trailing\nchar c\nInner inner\nHeader h\nstring<=5 s5\nfloat64[3] arr\nint32[<=4] bnd\nfloat64 d 1.5\nInner[] inners\npumalab_test_msgs/Leaf leaf\nstring Q=\"q#r\"  # a comment after a quoted value\nstring R=a # b\nstring<=05 s05\nfloat64[03] a3\n",
    ),
    (
        "pumalab_test_msgs/msg/Inner",
        "pumalab_test_msgs/Leaf leaf\nbuiltin_interfaces/Time t\n",
    ),
    ("pumalab_test_msgs/msg/Leaf", "float32 v\n"),
];

/// Looks a type up in [`FIXTURES`], then in the bundled definitions.
#[doc(hidden)]
pub fn fixture_definition(type_name: &str) -> Option<&'static str> {
    FIXTURES
        .iter()
        .find(|(name, _)| *name == type_name)
        .map(|(_, src)| *src)
        .or_else(|| bundled_definition(type_name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn separator_is_exactly_80_equals_signs() {
        assert_eq!(SEPARATOR.len(), 80);
        assert!(SEPARATOR.bytes().all(|b| b == b'='));
    }

    #[test]
    fn every_bundled_type_builds() {
        for name in bundled_type_names() {
            let text = schema_text(name, bundled_definition);
            assert!(text.is_ok(), "{name}: {text:?}");
        }
    }

    #[test]
    fn fixture_matches_what_rosbags_generates() {
        // Expected text produced by rosbags 0.11.9 (ROS2_JAZZY store plus
        // FIXTURES) with generate_msgdef(..., ros_version=2).
        let expected = "uint8 A=1\nfloat64 B=1.5\nint32 C=-7\nint32 H=16\nbool T=True\nbool F=False\n\
float64 TINY=1e-07\nfloat64 BIG=1e+16\nfloat64 WHOLE=3\nfloat64 HALF=0.5\nstring S=x#y\nstring U=spaced out\n\
string Q=q#r\nstring R=a # b\n\
byte b\nchar c\npumalab_test_msgs/Inner inner\nstd_msgs/Header h\nstring<=5 s5\nfloat64[3] arr\n\
int32[<=4] bnd\nfloat64 d\npumalab_test_msgs/Inner[] inners\npumalab_test_msgs/Leaf leaf\n\
string<=5 s05\nfloat64[3] a3\n\
================================================================================\nMSG: pumalab_test_msgs/Inner\n\
pumalab_test_msgs/Leaf leaf\nbuiltin_interfaces/Time t\n\
================================================================================\nMSG: pumalab_test_msgs/Leaf\n\
float32 v\n\
================================================================================\nMSG: builtin_interfaces/Time\n\
int32 sec\nuint32 nanosec\n\
================================================================================\nMSG: std_msgs/Header\n\
builtin_interfaces/Time stamp\nstring frame_id\n";
        let got = schema_text("pumalab_test_msgs/msg/Quirks", fixture_definition);
        assert_eq!(got.as_deref(), Ok(expected));
    }

    #[test]
    fn missing_dependency_names_the_type_that_needs_it() {
        let lookup = |name: &str| (name == "a_msgs/msg/A").then_some("B b\n");
        let err = schema_text("a_msgs/msg/A", lookup);
        assert_eq!(
            err,
            Err(SchemaError::UnknownType {
                type_name: "a_msgs/msg/B".to_owned(),
                needed_by: Some("a_msgs/msg/A".to_owned()),
            })
        );
    }

    #[test]
    fn line_without_a_name_is_reported_with_its_number() {
        let lookup = |_: &str| Some("int32 a\nfloat64\n");
        match schema_text("a_msgs/msg/A", lookup) {
            Err(SchemaError::BadLine { line, .. }) => assert_eq!(line, 2),
            other => panic!("expected BadLine, got {other:?}"),
        }
    }

    #[test]
    fn lines_the_grammar_refuses_are_reported_with_their_number() {
        for (src, line) in [
            ("int32 a\nB X=1\n", 2),              // a constant of a message type
            ("int32[2] X=1\n", 1),                // a constant array
            ("int32 a\n===\nMSG: a_msgs/B\n", 2), // sections in one .msg file
            ("int32 a\nfloat64[0] z\n", 2),       // an empty fixed array
            ("int32 a;\n", 1),                    // junk after the name
            ("int32 9a\n", 1),                    // not an identifier
            ("a-b/C c\n", 1),                     // not a package name
            ("a_msgs/srv/C c\n", 1),              // not a message type
        ] {
            match schema_text("a_msgs/msg/A", |_| Some(src)) {
                Err(SchemaError::BadLine { line: got, .. }) => assert_eq!(got, line, "{src:?}"),
                other => panic!("{src:?}: expected BadLine, got {other:?}"),
            }
        }
    }

    #[test]
    fn bad_type_names_are_rejected() {
        for name in ["JointState", "sensor_msgs/JointState", "a/srv/B", "/msg/B"] {
            assert!(
                matches!(
                    schema_text(name, |_| Some("int32 a\n")),
                    Err(SchemaError::BadTypeName { .. })
                ),
                "{name}"
            );
        }
    }

    #[test]
    fn python_float_repr_matches_python() {
        for (x, py) in [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.5, "1.5"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (1.2345678901234568e17, "1.2345678901234568e+17"),
            (1e-4, "0.0001"),
            (1e-5, "1e-05"),
            (0.1, "0.1"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(python_float_repr(x), py);
        }
    }
}

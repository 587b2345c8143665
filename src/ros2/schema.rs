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
//! It does not parse CDR or check field values (see `cdr` and the message
//! modules), and it is not a full `.msg` parser: it knows what pumalab's
//! definitions use, and `tests/interop/check_msgdefs.py` checks the output
//! against rosbags.

use std::sync::OnceLock;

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

/// Primitive type names of ROS 2 `.msg` files (bounded strings aside).
const PRIMITIVES: &[&str] = &[
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32",
    "uint32", "int64", "uint64", "string", "wstring",
];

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
        reason: &'static str,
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
pub(crate) fn bundled_schema_text(
    cell: &'static OnceLock<String>,
    type_name: &str,
) -> &'static str {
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

/// Normalizes the `.msg` source of `type_name` as rosbags prints it.
fn normalize(type_name: &str, source: &str) -> Result<Definition, SchemaError> {
    let (pkg, _) = split_type_name(type_name)?;
    let mut constants = String::new();
    let mut fields = String::new();
    let mut deps = Vec::new();
    for (i, raw) in source.lines().enumerate() {
        let bad = |reason| SchemaError::BadLine {
            type_name: type_name.to_owned(),
            line: i + 1,
            text: raw.to_owned(),
            reason,
        };
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (typ, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| bad("a type without a name"))?;
        let rest = rest.trim_start();
        let name_len = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let (name, after) = rest.split_at(name_len);
        if name.is_empty() {
            return Err(bad("a type without a name"));
        }
        let (base, suffix) = typ.split_at(typ.find('[').unwrap_or(typ.len()));
        let suffix = array_suffix(suffix)
            .ok_or_else(|| bad("an array size that is not [], [N] or [<=N]"))?;

        if let Some(value) = after.trim_start().strip_prefix('=') {
            if !is_primitive(base) || !suffix.is_empty() {
                return Err(bad("a constant whose type is not a primitive"));
            }
            constants.push_str(&format!("{base} {name}={}\n", constant_value(base, value)));
            continue;
        }

        let printed = if is_primitive(base) {
            base.to_owned()
        } else {
            let full = match base.split('/').collect::<Vec<_>>()[..] {
                ["Header"] => "std_msgs/msg/Header".to_owned(),
                [t] if !t.is_empty() => format!("{pkg}/msg/{t}"),
                [p, t] if !p.is_empty() && !t.is_empty() => format!("{p}/msg/{t}"),
                [p, "msg", t] if !p.is_empty() && !t.is_empty() => base.to_owned(),
                _ => {
                    return Err(bad(
                        "a type name that is not Type, pkg/Type or pkg/msg/Type",
                    ))
                }
            };
            let printed = denormalize(&full);
            if !deps.contains(&full) {
                deps.push(full);
            }
            printed
        };
        fields.push_str(&format!("{printed}{suffix} {name}\n"));
    }
    constants.push_str(&fields);
    Ok(Definition {
        text: constants,
        deps,
    })
}

/// Whether `base` (a type without array suffix) is a ROS 2 primitive.
fn is_primitive(base: &str) -> bool {
    PRIMITIVES.contains(&base)
        || base
            .strip_prefix("string<=")
            .or_else(|| base.strip_prefix("wstring<="))
            .is_some_and(|n| n.parse::<u64>().is_ok())
}

/// The canonical array suffix (``, `[]`, `[N]` or `[<=N]`), or `None` if
/// `suffix` is none of them.
fn array_suffix(suffix: &str) -> Option<String> {
    if suffix.is_empty() {
        return Some(String::new());
    }
    let inner = suffix.strip_prefix('[')?.strip_suffix(']')?.trim();
    if inner.is_empty() {
        Some("[]".to_owned())
    } else if let Some(bound) = inner.strip_prefix("<=") {
        Some(format!("[<={}]", bound.trim().parse::<u64>().ok()?))
    } else {
        Some(format!("[{}]", inner.parse::<u64>().ok()?))
    }
}

/// A constant's value as rosbags prints it: strings unquoted and taken to
/// the end of the line; booleans `True`/`False`; integers in decimal;
/// floats as Python's `repr`.
fn constant_value(base: &str, raw: &str) -> String {
    let is_string = base == "string"
        || base == "wstring"
        || base.starts_with("string<=")
        || base.starts_with("wstring<=");
    if is_string {
        let v = raw.trim();
        for q in ['"', '\''] {
            if v.len() >= 2 && v.starts_with(q) && v.ends_with(q) {
                return v[1..v.len() - 1].to_owned();
            }
        }
        return v.to_owned();
    }
    let v = raw.split('#').next().unwrap_or_default().trim();
    match v {
        "true" | "True" => "True".to_owned(),
        "false" | "False" => "False".to_owned(),
        _ => {
            if let Some(i) = parse_int(v) {
                i.to_string()
            } else if let Ok(f) = v.parse::<f64>() {
                python_float_repr(f)
            } else {
                v.to_owned()
            }
        }
    }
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
#[cfg(test)]
pub(crate) const FIXTURES: &[(&str, &str)] = &[
    (
        "pumalab_test_msgs/msg/Quirks",
        "# a comment line\n   # an indented comment\n\nuint8 A=1\nfloat64 B = 1.50   # trailing comment\nint32 C=-007\nint32 H=0x10\nbool T=true\nbool F=False\nfloat64 TINY=1e-7\nfloat64 BIG=1e16\nfloat64 WHOLE=3\nfloat64 HALF=.5\nstring S=\"x#y\"\nstring U=  spaced out  \nbyte b  # trailing\nchar c\nInner inner\nHeader h\nstring<=5 s5\nfloat64[3] arr\nint32[<=4] bnd\nfloat64 d 1.5\nInner[] inners\npumalab_test_msgs/Leaf leaf\n",
    ),
    (
        "pumalab_test_msgs/msg/Inner",
        "pumalab_test_msgs/Leaf leaf\nbuiltin_interfaces/Time t\n",
    ),
    ("pumalab_test_msgs/msg/Leaf", "float32 v\n"),
];

/// Looks a type up in [`FIXTURES`], then in the bundled definitions.
#[cfg(test)]
pub(crate) fn fixture_definition(type_name: &str) -> Option<&'static str> {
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
byte b\nchar c\npumalab_test_msgs/Inner inner\nstd_msgs/Header h\nstring<=5 s5\nfloat64[3] arr\n\
int32[<=4] bnd\nfloat64 d\npumalab_test_msgs/Inner[] inners\npumalab_test_msgs/Leaf leaf\n\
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

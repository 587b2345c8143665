//! Decoding tests: real Jazzy schemas, interop with Python's rosbags and
//! mcap-ros2-support (via `tests/py/gen_cdr.py`), robustness against cut
//! and corrupted messages, and an informal benchmark.
//!
//! The interop tests need `python3` with `rosbags` and `mcap-ros2-support`
//! (`.ci/requirements.txt`); without them they follow the one policy of
//! `tests/support/python.rs` (skipped with a line, required under CI).

#[path = "../../tests/support/python.rs"]
mod python;

use std::sync::OnceLock;
use std::time::Instant;

use puma_analyze::cdr::{decode, CdrError, Extracted, Extractor, Value};
use puma_analyze::ros2msg::{
    ArrayKind, ElementType, FieldType, Primitive, Schema, SchemaError, TypeId,
};
use serde_json::Value as Json;

// ---------------------------------------------------------------------------
// Real definitions. The first three are what rosbags' Jazzy type store
// generates (`generate_msgdef(name, ros_version=2)`); the last ones are in
// the form rosbag2 writes, comments and short names included.

const JOINT_STATE: &str = "std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

const TF_MESSAGE: &str = "geometry_msgs/TransformStamped[] transforms
================================================================================
MSG: geometry_msgs/TransformStamped
std_msgs/Header header
string child_frame_id
geometry_msgs/Transform transform
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: geometry_msgs/Transform
geometry_msgs/Vector3 translation
geometry_msgs/Quaternion rotation
================================================================================
MSG: geometry_msgs/Vector3
float64 x
float64 y
float64 z
================================================================================
MSG: geometry_msgs/Quaternion
float64 x
float64 y
float64 z
float64 w
";

const JOINT_TRAJECTORY: &str = "std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint[] points
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: trajectory_msgs/JointTrajectoryPoint
float64[] positions
float64[] velocities
float64[] accelerations
float64[] effort
builtin_interfaces/Duration time_from_start
================================================================================
MSG: builtin_interfaces/Duration
int32 sec
uint32 nanosec
";

/// control_msgs 5.x (Jazzy) with its comments; the Time and Duration
/// sections are left out to exercise the built-in definitions.
const JTC_STATE: &str = "# This message presents current controller state of JTC

# Header timestamp should be update time of controller state
std_msgs/Header header

string[] joint_names
# The set point, that is, desired state.
trajectory_msgs/JointTrajectoryPoint reference
# Current value of the process (ie: latest sensor measurement on the controlled value).
trajectory_msgs/JointTrajectoryPoint feedback
# The error of the controlled value, essentially reference - feedback (for a regular PID implementation).
trajectory_msgs/JointTrajectoryPoint error
# Current output of the controller.
trajectory_msgs/JointTrajectoryPoint output

string[] multi_dof_joint_names
# The set point, that is, desired state.
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference
# Current value of the process (ie: latest sensor measurement on the controlled value).
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback
# The error of the controlled value, essentially reference - feedback (for a regular PID implementation).
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
# Current output of the controller.
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output

================================================================================
MSG: std_msgs/Header
# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id

================================================================================
MSG: trajectory_msgs/JointTrajectoryPoint
# Each trajectory point specifies either positions[, velocities[, accelerations]]
# or positions[, effort] for the trajectory to be executed.
# All specified values are in the same order as the joint names in JointTrajectory.msg.

# Single DOF joint positions for each joint relative to their \"0\" position.
# The units depend on the specific joint type: radians for revolute or
# continuous joints, and meters for prismatic joints.
float64[] positions

# The rate of change in position of each joint. Units are joint type dependent.
float64[] velocities

# Rate of change in velocity of each joint. Units are joint type dependent.
float64[] accelerations

# The torque or the force to be applied at each joint.
float64[] effort

# Desired time from the trajectory start to arrive at this trajectory point.
builtin_interfaces/Duration time_from_start

================================================================================
MSG: trajectory_msgs/MultiDOFJointTrajectoryPoint
# Each multi-dof joint can specify a transform (up to 6 DOF).
geometry_msgs/Transform[] transforms

# There can be a velocity specified for the origin of the joint.
geometry_msgs/Twist[] velocities

# There can be an acceleration specified for the origin of the joint.
geometry_msgs/Twist[] accelerations

# Desired time from the trajectory start to arrive at this trajectory point.
builtin_interfaces/Duration time_from_start

================================================================================
MSG: geometry_msgs/Transform
# This represents the transform between two coordinate frames in free space.

Vector3 translation
Quaternion rotation

================================================================================
MSG: geometry_msgs/Vector3
# This represents a vector in free space.

# This is semantically different than a point.
# A vector is always anchored at the origin.
# When a transform is applied to a vector, only the rotational component is applied.

float64 x
float64 y
float64 z

================================================================================
MSG: geometry_msgs/Quaternion
# This represents an orientation in free space in quaternion form.

float64 x 0
float64 y 0
float64 z 0
float64 w 1

================================================================================
MSG: geometry_msgs/Twist
# This expresses velocity in free space broken into its linear and angular parts.

Vector3  linear
Vector3  angular
";

/// sensor_msgs/NavSatFix as rosbag2 stores it: constants of several types,
/// a fixed array, a nested type by short name.
const NAV_SAT_FIX: &str = "# Navigation Satellite fix for any Global Navigation Satellite System
#
# Specified using the WGS 84 reference ellipsoid

# header.stamp specifies the ROS time for this measurement (the
#        corresponding satellite time may be reported using the
#        sensor_msgs/TimeReference message).
#
# header.frame_id is the frame of reference reported by the satellite
#        receiver, usually the location of the antenna.  This is a
#        Euclidean frame relative to the vehicle, not a reference
#        ellipsoid.
std_msgs/Header header

# Satellite fix status information.
NavSatStatus status

# Latitude [degrees]. Positive is north of equator; negative is south.
float64 latitude

# Longitude [degrees]. Positive is east of prime meridian; negative is west.
float64 longitude

# Altitude [m]. Positive is above the WGS 84 ellipsoid
# (quiet NaN if no altitude is available).
float64 altitude

# Position covariance [m^2] defined relative to a tangential plane
# through the reported position. The components are East, North, and
# Up (ENU), in row-major order.
#
# Beware: this coordinate system exhibits singularities at the poles.
float64[9] position_covariance

# If the covariance of the fix is known, fill it in completely. If the
# GPS receiver provides the variance of each measurement, put them
# along the diagonal. If only Dilution of Precision is available,
# estimate an approximate covariance from that.

uint8 COVARIANCE_TYPE_UNKNOWN = 0
uint8 COVARIANCE_TYPE_APPROXIMATED = 1
uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
uint8 COVARIANCE_TYPE_KNOWN = 3

uint8 position_covariance_type

================================================================================
MSG: sensor_msgs/NavSatStatus
# Navigation Satellite fix status for any Global Navigation Satellite System.
#
# Whether to output an augmented fix is determined by both the fix
# type and the last time differential corrections were received.  A
# fix is valid when status >= STATUS_FIX.

int8 STATUS_UNKNOWN = -2        # status is not yet set
int8 STATUS_NO_FIX =  -1        # unable to fix position
int8 STATUS_FIX =      0        # unaugmented fix
int8 STATUS_SBAS_FIX = 1        # with satellite-based augmentation
int8 STATUS_GBAS_FIX = 2        # with ground-based augmentation

int8 status

# Bits defining which Global Navigation Satellite System signals were
# used by the receiver.

uint16 SERVICE_GPS =     1
uint16 SERVICE_GLONASS = 2
uint16 SERVICE_COMPASS = 4      # includes BeiDou.
uint16 SERVICE_GALILEO = 8

uint16 service

================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
";

fn parse(name: &str, text: &str) -> Schema {
    Schema::parse(name, text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// `type name` of each field of `ty`, nested types by full name.
fn shape(s: &Schema, ty: &str) -> Vec<String> {
    let id = s.lookup(ty).unwrap_or_else(|| panic!("no type {ty}"));
    s.get(id)
        .fields
        .iter()
        .map(|f| format!("{} {}", show(s, &f.ty), f.name))
        .collect()
}

fn show(s: &Schema, ty: &FieldType) -> String {
    let text = ty.to_string();
    match ty.element {
        ElementType::Nested(id) => {
            text.replacen(&format!("<type {}>", id.index()), &s.get(id).name, 1)
        }
        _ => text,
    }
}

#[test]
fn parses_jazzy_joint_state() {
    let s = parse("sensor_msgs/msg/JointState", JOINT_STATE);
    assert_eq!(s.name(), "sensor_msgs/msg/JointState");
    assert_eq!(
        shape(&s, "sensor_msgs/msg/JointState"),
        [
            "std_msgs/msg/Header header",
            "string[] name",
            "float64[] position",
            "float64[] velocity",
            "float64[] effort"
        ]
    );
    assert_eq!(
        shape(&s, "std_msgs/Header"),
        ["builtin_interfaces/msg/Time stamp", "string frame_id"]
    );
    assert_eq!(
        shape(&s, "builtin_interfaces/msg/Time"),
        ["int32 sec", "uint32 nanosec"]
    );
    assert_eq!(s.types().len(), 3);
}

#[test]
fn parses_jazzy_tf_message_and_joint_trajectory() {
    let tf = parse("tf2_msgs/msg/TFMessage", TF_MESSAGE);
    assert_eq!(
        shape(&tf, "tf2_msgs/msg/TFMessage"),
        ["geometry_msgs/msg/TransformStamped[] transforms"]
    );
    assert_eq!(
        shape(&tf, "geometry_msgs/msg/Transform"),
        [
            "geometry_msgs/msg/Vector3 translation",
            "geometry_msgs/msg/Quaternion rotation"
        ]
    );
    assert_eq!(tf.types().len(), 7);
    let jt = parse("trajectory_msgs/msg/JointTrajectory", JOINT_TRAJECTORY);
    assert_eq!(
        shape(&jt, "trajectory_msgs/msg/JointTrajectoryPoint"),
        [
            "float64[] positions",
            "float64[] velocities",
            "float64[] accelerations",
            "float64[] effort",
            "builtin_interfaces/msg/Duration time_from_start"
        ]
    );
}

#[test]
fn parses_rosbag2_jtc_state_with_comments_defaults_and_builtins() {
    let s = parse("control_msgs/msg/JointTrajectoryControllerState", JTC_STATE);
    let top = shape(&s, "control_msgs/msg/JointTrajectoryControllerState");
    assert_eq!(top.len(), 11);
    assert_eq!(top[2], "trajectory_msgs/msg/JointTrajectoryPoint reference");
    assert_eq!(
        top[10],
        "trajectory_msgs/msg/MultiDOFJointTrajectoryPoint multi_dof_output"
    );
    // `Vector3` and `Quaternion` are short names within geometry_msgs.
    assert_eq!(
        shape(&s, "geometry_msgs/msg/Twist"),
        [
            "geometry_msgs/msg/Vector3 linear",
            "geometry_msgs/msg/Vector3 angular"
        ]
    );
    let q = s.get(
        s.lookup("geometry_msgs/msg/Quaternion")
            .unwrap_or(s.top_id()),
    );
    let defaults: Vec<Option<&str>> = q.fields.iter().map(|f| f.default.as_deref()).collect();
    assert_eq!(defaults, [Some("0"), Some("0"), Some("0"), Some("1")]);
    // Time and Duration have no section: built in.
    assert_eq!(
        shape(&s, "builtin_interfaces/Duration"),
        ["int32 sec", "uint32 nanosec"]
    );
    // Line numbers count from the top of the whole text.
    let header = s.top().field("header").map(|(_, f)| f.line);
    assert_eq!(header, Some(4));
}

#[test]
fn parses_rosbag2_nav_sat_fix_constants() {
    let s = parse("sensor_msgs/msg/NavSatFix", NAV_SAT_FIX);
    let top = s.top();
    let cov = top.field("position_covariance").map(|(_, f)| f.ty.clone());
    assert_eq!(
        cov,
        Some(FieldType {
            element: ElementType::Primitive(Primitive::Float64),
            array: ArrayKind::Fixed(9)
        })
    );
    let consts: Vec<(&str, &str)> = top
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(consts[0], ("COVARIANCE_TYPE_UNKNOWN", "0"));
    let status = s.get(s.lookup("sensor_msgs/NavSatStatus").unwrap_or(s.top_id()));
    let consts: Vec<(&str, &str)> = status
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(
        consts,
        [
            ("STATUS_UNKNOWN", "-2"),
            ("STATUS_NO_FIX", "-1"),
            ("STATUS_FIX", "0"),
            ("STATUS_SBAS_FIX", "1"),
            ("STATUS_GBAS_FIX", "2"),
            ("SERVICE_GPS", "1"),
            ("SERVICE_GLONASS", "2"),
            ("SERVICE_COMPASS", "4"),
            ("SERVICE_GALILEO", "8")
        ]
    );
    assert_eq!(
        shape(&s, "sensor_msgs/NavSatStatus"),
        ["int8 status", "uint16 service"]
    );
}

#[test]
fn unknown_type_error_names_type_field_and_line() {
    let text = JOINT_STATE.replacen("float64[] effort", "Foo bar", 1);
    let err = Schema::parse("sensor_msgs/msg/JointState", &text).unwrap_err();
    assert!(matches!(err, SchemaError::UnknownType { line: 5, .. }));
    assert_eq!(
        err.to_string(),
        "unknown type `Foo` in field `bar` of sensor_msgs/msg/JointState (line 5)"
    );
}

// ---------------------------------------------------------------------------
// Interop with Python.

#[derive(Debug)]
struct Case {
    name: String,
    schema_name: String,
    schema: String,
    cdr: Vec<u8>,
    little_endian: bool,
    expected: Json,
}

/// The cases of `tests/py/gen_cdr.py`, generated once per test binary.
/// `None` when Python's packages are missing outside CI (the policy of
/// `tests/support/python.rs`).
fn python_cases() -> Option<&'static [Case]> {
    static CASES: OnceLock<Result<Vec<Case>, String>> = OnceLock::new();
    if !python::ready(&["rosbags", "mcap_ros2"]) {
        return None;
    }
    match CASES.get_or_init(load_python_cases) {
        Ok(c) => Some(c),
        Err(why) => panic!("Python interop cases unavailable: {why}"),
    }
}

fn load_python_cases() -> Result<Vec<Case>, String> {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/gen_cdr.py");
    let out = python::command()
        .arg(script)
        .output()
        .map_err(|e| format!("cannot run {script}: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "{script} failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let json: Json = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("{script} printed bad JSON: {e}"))?;
    let list = json.as_array().ok_or("gen_cdr.py did not print a list")?;
    list.iter()
        .map(|c| {
            let text = |k: &str| {
                c[k].as_str()
                    .map(str::to_owned)
                    .ok_or(format!("case lacks `{k}`: {c}"))
            };
            Ok(Case {
                name: text("name")?,
                schema_name: text("schema_name")?,
                schema: text("schema")?,
                cdr: hex(&text("cdr")?)?,
                little_endian: c["little_endian"]
                    .as_bool()
                    .ok_or("case lacks `little_endian`")?,
                expected: c["expected"].clone(),
            })
        })
        .collect()
}

fn hex(s: &str) -> Result<Vec<u8>, String> {
    (0..s.len())
        .step_by(2)
        .map(|i| {
            u8::from_str_radix(s.get(i..i + 2).unwrap_or("zz"), 16)
                .map_err(|e| format!("bad hex: {e}"))
        })
        .collect()
}

/// JSON equality, except that floats may differ by one unit in the last
/// place: serde_json's float parser (without `float_roundtrip`) may round
/// Python's shortest representation to a neighbour.
fn json_diff(got: &Json, want: &Json, path: &str) -> Option<String> {
    match (got, want) {
        (Json::Number(a), Json::Number(b)) if a.is_f64() || b.is_f64() => {
            let (x, y) = (
                a.as_f64().unwrap_or(f64::NAN),
                b.as_f64().unwrap_or(f64::NAN),
            );
            let close = x == y || x.to_bits().abs_diff(y.to_bits()) <= 1;
            let same_sign = x.is_sign_negative() == y.is_sign_negative();
            (!(close && same_sign)).then(|| format!("{path}: got {x:?}, want {y:?}"))
        }
        (Json::Array(a), Json::Array(b)) => {
            if a.len() != b.len() {
                return Some(format!(
                    "{path}: got {} elements, want {}",
                    a.len(),
                    b.len()
                ));
            }
            a.iter()
                .zip(b)
                .enumerate()
                .find_map(|(i, (x, y))| json_diff(x, y, &format!("{path}[{i}]")))
        }
        (Json::Object(a), Json::Object(b)) => {
            let keys_a: Vec<&String> = a.keys().collect();
            let keys_b: Vec<&String> = b.keys().collect();
            if keys_a != keys_b {
                return Some(format!("{path}: got fields {keys_a:?}, want {keys_b:?}"));
            }
            a.iter()
                .find_map(|(k, x)| json_diff(x, &b[k], &format!("{path}.{k}")))
        }
        _ => (got != want).then(|| format!("{path}: got {got}, want {want}")),
    }
}

#[test]
fn interop_decode_matches_rosbags_and_mcap_ros2() {
    let Some(cases) = python_cases() else { return };
    assert!(cases.len() >= 100, "only {} cases", cases.len());
    let mut failures = Vec::new();
    let mut big_endian = 0;
    for case in cases {
        assert_eq!(
            case.cdr.get(1) == Some(&1),
            case.little_endian,
            "{}",
            case.name
        );
        big_endian += usize::from(!case.little_endian);
        let result = Schema::parse(&case.schema_name, &case.schema)
            .map_err(|e| e.to_string())
            .and_then(|s| decode(&s, &case.cdr).map_err(|e| e.to_string()));
        match result {
            Ok(v) => failures.extend(
                json_diff(&v.to_json(), &case.expected, "").map(|d| format!("{}: {d}", case.name)),
            ),
            Err(e) => failures.push(format!("{}: {e}", case.name)),
        }
    }
    assert!(big_endian >= 50, "big-endian cases missing");
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Every numeric and string leaf of a schema, as extractor paths.
fn leaf_paths(s: &Schema, id: TypeId, prefix: &str, out: &mut Vec<String>) {
    for f in &s.get(id).fields {
        let path = format!("{prefix}{}", f.name);
        match f.ty.element {
            ElementType::Nested(inner) => leaf_paths(s, inner, &format!("{path}."), out),
            ElementType::WString { .. } => {}
            _ => {
                if f.ty.array != ArrayKind::Single {
                    out.push(format!("{path}[1]"));
                }
                out.push(path);
            }
        }
    }
}

enum Leaf {
    Num(f64),
    Text(String),
}

/// What an extractor path selects, read from a decoded value.
fn select(v: &Value, segs: &[&str], out: &mut Vec<Leaf>) {
    let Some((seg, rest)) = segs.split_first() else {
        match v {
            Value::String(s) => out.push(Leaf::Text(s.clone())),
            other => out.push(Leaf::Num(other.as_f64().unwrap_or(f64::NAN))),
        }
        return;
    };
    let (name, index) = match seg.split_once('[') {
        Some((n, i)) => (n, i.trim_end_matches(']').parse::<usize>().ok()),
        None => (*seg, None),
    };
    let Some(field) = v.get(name) else { return };
    let elements: Vec<Value> = match field {
        Value::Array(a) => a.clone(),
        Value::Bytes(b) => b.iter().map(|&x| Value::U64(u64::from(x))).collect(),
        single => vec![single.clone()],
    };
    for (i, e) in elements.iter().enumerate() {
        if index.is_none_or(|k| k == i) {
            select(e, rest, out);
        }
    }
}

#[test]
fn interop_extractor_agrees_with_decode() {
    let Some(cases) = python_cases() else { return };
    let mut out = Extracted::new();
    let mut checked = 0;
    for case in cases {
        let s = parse(&case.schema_name, &case.schema);
        let mut paths = Vec::new();
        leaf_paths(&s, s.top_id(), "", &mut paths);
        let ex = Extractor::new(&s, &paths).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        ex.extract(&case.cdr, &mut out)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        let value = decode(&s, &case.cdr).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        for (slot, path) in paths.iter().enumerate() {
            let segs: Vec<&str> = path.split('.').collect();
            let mut want = Vec::new();
            select(&value, &segs, &mut want);
            let nums: Vec<f64> = want
                .iter()
                .filter_map(|l| if let Leaf::Num(x) = l { Some(*x) } else { None })
                .collect();
            let texts: Vec<&str> = want
                .iter()
                .filter_map(|l| {
                    if let Leaf::Text(t) = l {
                        Some(t.as_str())
                    } else {
                        None
                    }
                })
                .collect();
            let got = out.numbers(slot);
            let same = got.len() == nums.len()
                && got
                    .iter()
                    .zip(&nums)
                    .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            assert!(
                same,
                "{} `{path}`: extractor {got:?}, decode {nums:?}",
                case.name
            );
            let got_texts: Vec<_> = out.strings(slot, &case.cdr).collect();
            assert_eq!(got_texts, texts, "{} `{path}`", case.name);
            checked += 1;
        }
    }
    assert!(checked > 1000, "only {checked} paths checked");
}

#[test]
fn interop_cut_messages_error_and_never_panic() {
    let Some(cases) = python_cases() else { return };
    let mut out = Extracted::new();
    for case in cases.iter().step_by(3) {
        let s = parse(&case.schema_name, &case.schema);
        let mut paths = Vec::new();
        leaf_paths(&s, s.top_id(), "", &mut paths);
        let ex = Extractor::new(&s, &paths).unwrap_or_else(|e| panic!("{e}"));
        for cut in 0..case.cdr.len() {
            let msg = &case.cdr[..cut];
            // A cut message may still decode when only trailing alignment
            // padding is gone, never otherwise.
            if let Ok(v) = decode(&s, msg) {
                assert_eq!(
                    v.to_json(),
                    case.expected,
                    "{} cut at {cut} decoded to something else",
                    case.name
                );
                assert!(
                    case.cdr[cut..].iter().all(|&b| b == 0),
                    "{} cut at {cut}",
                    case.name
                );
            }
            let _ = ex.extract(msg, &mut out);
        }
    }
}

// ---------------------------------------------------------------------------
// Robustness without Python.

/// Small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Little CDR writer for building messages in tests.
struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn new() -> Self {
        Self {
            buf: vec![0, 1, 0, 0],
        }
    }
    fn align(&mut self, n: usize) {
        while (self.buf.len() - 4) % n != 0 {
            self.buf.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn str(&mut self, s: &str) {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u32(v.len() as u32);
        if !v.is_empty() {
            self.align(8);
        }
        for x in v {
            self.buf.extend_from_slice(&x.to_le_bytes());
        }
    }
}

fn joint_state_msg(joints: usize, t: f64) -> Vec<u8> {
    let mut w = Writer::new();
    w.u32(1_700_000_000);
    w.u32(123_456_789);
    w.str("base_link");
    w.u32(joints as u32);
    for j in 0..joints {
        w.str(&format!("joint_{}", j + 1));
    }
    let q: Vec<f64> = (0..joints).map(|j| (t + j as f64).sin()).collect();
    w.f64s(&q);
    w.f64s(&q);
    w.f64s(&q);
    w.buf
}

#[test]
fn corrupted_messages_never_panic() {
    let schemas = [
        parse("sensor_msgs/msg/JointState", JOINT_STATE),
        parse("tf2_msgs/msg/TFMessage", TF_MESSAGE),
        parse("trajectory_msgs/msg/JointTrajectory", JOINT_TRAJECTORY),
        parse("control_msgs/msg/JointTrajectoryControllerState", JTC_STATE),
        parse("sensor_msgs/msg/NavSatFix", NAV_SAT_FIX),
    ];
    let mut rng = Rng(42);
    let mut out = Extracted::new();
    let seed_msg = joint_state_msg(6, 0.3);
    let mut outcomes = [0usize; 2];
    for round in 0..20_000 {
        let s = &schemas[round % schemas.len()];
        let mut msg = if rng.below(2) == 0 {
            seed_msg.clone()
        } else {
            let len = rng.below(200);
            let mut m = vec![0, 1, 0, 0];
            m.extend((0..len).map(|_| rng.next() as u8));
            m
        };
        for _ in 0..rng.below(4) {
            let i = rng.below(msg.len());
            msg[i] = match rng.below(3) {
                0 => rng.next() as u8,
                1 => 0xff,
                _ => 0,
            };
        }
        outcomes[usize::from(decode(s, &msg).is_ok())] += 1;
        let mut paths = Vec::new();
        leaf_paths(s, s.top_id(), "", &mut paths);
        if let Ok(ex) = Extractor::new(s, &paths) {
            let _ = ex.extract(&msg, &mut out);
        }
    }
    assert!(
        outcomes[0] > 0 && outcomes[1] > 0,
        "fuzzing should produce both outcomes: {outcomes:?}"
    );
}

#[test]
fn declared_length_of_4_gib_is_rejected() {
    let s = parse("sensor_msgs/msg/JointState", JOINT_STATE);
    let mut msg = joint_state_msg(2, 0.0);
    // header 4, stamp 8, frame_id 4 + 10 ("base_link" and NUL), padding 2:
    // the length of `name` is at offset 28.
    msg[28..32].copy_from_slice(&u32::MAX.to_le_bytes());
    let err = decode(&s, &msg).unwrap_err();
    assert!(
        matches!(
            err,
            CdrError::LengthTooLarge {
                declared: u32::MAX,
                offset: 28,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .starts_with("field `name` of sensor_msgs/msg/JointState: declared length 4294967295"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------
// Informal benchmark (prints rates; asserts nothing about time).

#[test]
fn bench_joint_state_informal() {
    let s = parse("sensor_msgs/msg/JointState", JOINT_STATE);
    let msgs: Vec<Vec<u8>> = (0..64).map(|i| joint_state_msg(6, f64::from(i))).collect();
    let iterations = if cfg!(debug_assertions) {
        50_000
    } else {
        1_000_000
    };
    let ex = Extractor::new(
        &s,
        &[
            "header.stamp.sec",
            "header.stamp.nanosec",
            "position",
            "velocity",
            "effort",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut out = Extracted::new();
    let mut checksum = 0.0;
    let start = Instant::now();
    for i in 0..iterations {
        ex.extract(&msgs[i % msgs.len()], &mut out)
            .unwrap_or_else(|e| panic!("{e}"));
        checksum += out.numbers(2)[0];
    }
    let extract_rate = iterations as f64 / start.elapsed().as_secs_f64();
    let few =
        Extractor::new(&s, &["header.stamp.sec", "position[2]"]).unwrap_or_else(|e| panic!("{e}"));
    let mut scalars = [0.0; 2];
    let start = Instant::now();
    for i in 0..iterations {
        few.extract_scalars(&msgs[i % msgs.len()], &mut scalars)
            .unwrap_or_else(|e| panic!("{e}"));
        checksum += scalars[1];
    }
    let scalar_rate = iterations as f64 / start.elapsed().as_secs_f64();
    let start = Instant::now();
    for i in 0..iterations / 10 {
        let v = decode(&s, &msgs[i % msgs.len()]).unwrap_or_else(|e| panic!("{e}"));
        checksum += v
            .get("position")
            .and_then(|p| p.index(0))
            .and_then(Value::as_f64)
            .unwrap_or(0.0);
    }
    let decode_rate = (iterations / 10) as f64 / start.elapsed().as_secs_f64();
    let profile = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    println!(
        "JointState, 6 joints, {} bytes, {profile} build: extract (stamp + 3 arrays) {:.2} M msg/s, \
         extract_scalars (2 fields) {:.2} M msg/s, decode to Value {:.2} M msg/s (checksum {checksum:.3})",
        msgs[0].len(),
        extract_rate / 1e6,
        scalar_rate / 1e6,
        decode_rate / 1e6
    );
}

//! ROS 1 messages through the generic decoders: `decode`, `visit` and the
//! `Extractor` on bytes that rosbags' `serialize_ros1` made, with the
//! definitions a ROS 1 bag carries, give rosbags' own values field by field
//! (floats to the bit); hostile ROS 1 bytes give errors, never a panic or a
//! large allocation.
//!
//! How values compare: the decoded tree is put in the canonical JSON of
//! `tests/py/ros1_decode.py` (messages as objects with rosbags' field names,
//! integers exact whatever their width, `uint8[]` blobs as lists of
//! numbers, floats as the 16 hex digits of their binary64 bits).

#[path = "../../tests/support/python.rs"]
mod python;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use puma_analyze::cdr::{decode, visit, CdrError, Extracted, Extractor, Scalar, Value, Visitor};
use puma_analyze::ros2msg::{Field, Schema, Wire};
use serde_json::{json, Value as J};

/// The system allocator, noting the largest single request of each thread.
struct Tracking;

thread_local! {
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Tracking {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(layout.size())));
        unsafe { System.alloc(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = LARGEST.try_with(|l| l.set(l.get().max(new_size)));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Tracking = Tracking;

/// Largest single allocation hostile input may cause, bytes.
const ALLOCATION_LIMIT: usize = 1 << 20;

fn within_allocation_limit(what: &str, f: impl FnOnce()) {
    LARGEST.with(|l| l.set(0));
    f();
    let largest = LARGEST.with(Cell::get);
    assert!(
        largest <= ALLOCATION_LIMIT,
        "{what}: an allocation of {largest} bytes"
    );
}

fn canon(v: &Value) -> J {
    match v {
        Value::Bool(b) => J::Bool(*b),
        Value::I64(i) => json!(i),
        Value::U64(u) => json!(u),
        Value::F64(x) => json!({ "f64": format!("{:016x}", x.to_bits()) }),
        Value::String(s) => J::String(s.clone()),
        Value::Bytes(b) => J::Array(b.iter().map(|&x| json!(x)).collect()),
        Value::Array(a) => J::Array(a.iter().map(canon).collect()),
        Value::Struct(s) => J::Object(s.iter().map(|(k, v)| (k.to_owned(), canon(v))).collect()),
    }
}

/// The first place where `a` and `b` differ, as a path.
fn first_difference(a: &J, b: &J, path: &str) -> Option<String> {
    match (a, b) {
        (J::Object(x), J::Object(y)) => {
            let kx: Vec<&String> = x.keys().collect();
            let ky: Vec<&String> = y.keys().collect();
            if kx != ky {
                return Some(format!("{path}: fields {kx:?} vs {ky:?}"));
            }
            x.iter()
                .find_map(|(k, v)| first_difference(v, &y[k], &format!("{path}.{k}")))
        }
        (J::Array(x), J::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{path}[{i}]"))),
        _ => (a != b).then(|| format!("{path}: {a} vs {b}")),
    }
}

/// Leaves as `visit` reports them, to compare with the tree's.
#[derive(Default)]
struct Leaves(Vec<J>);

impl Visitor for Leaves {
    fn prim(&mut self, v: Scalar) {
        self.0.push(canon(&match v {
            Scalar::Bool(b) => Value::Bool(b),
            Scalar::I64(i) => Value::I64(i),
            Scalar::U64(u) => Value::U64(u),
            Scalar::F64(f) => Value::F64(f),
        }));
    }
    fn text(&mut self, _: &Field, s: &str) {
        self.0.push(J::String(s.to_owned()));
    }
    fn bytes(&mut self, len: usize) {
        self.0.push(json!({ "bytes": len }));
    }
    fn seq(&mut self, _: usize) {}
}

fn tree_leaves(v: &Value, out: &mut Vec<J>) {
    match v {
        Value::Bytes(b) => out.push(json!({ "bytes": b.len() })),
        Value::Array(a) => a.iter().for_each(|x| tree_leaves(x, out)),
        Value::Struct(s) => s.iter().for_each(|(_, x)| tree_leaves(x, out)),
        other => out.push(canon(other)),
    }
}

fn hex(s: &str) -> Vec<u8> {
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).expect("hex"))
        .collect()
}

fn rosbags_cases() -> Option<Vec<J>> {
    if !python::ready(&["rosbags", "numpy"]) {
        return None;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("cases.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/ros1_decode.py");
    let status = python::command()
        .arg(script)
        .arg(&out)
        .arg("20240501")
        .status()
        .expect("python runs");
    assert!(status.success(), "{script} failed");
    let text = std::fs::read_to_string(&out).expect("cases written");
    Some(serde_json::from_str(&text).expect("cases are JSON"))
}

fn parse(case: &J) -> Schema {
    let ty = case["type"].as_str().expect("type");
    let text = case["definition"].as_str().expect("definition");
    let schema = Schema::parse_ros1(ty, text).unwrap_or_else(|e| panic!("{ty}: {e}\n{text}"));
    assert_eq!(schema.wire(), Wire::Ros1);
    schema
}

#[test]
fn decode_and_visit_give_rosbags_values_to_the_bit() {
    let Some(cases) = rosbags_cases() else { return };
    let mut types = Vec::new();
    for case in &cases {
        let schema = parse(case);
        types.push(schema.name().to_owned());
        let messages = case["messages"].as_array().expect("messages");
        assert!(!messages.is_empty());
        for (k, m) in messages.iter().enumerate() {
            let data = hex(m["data"].as_str().expect("data"));
            let what = format!("{} message {k}", schema.name());
            let value = decode(&schema, &data).unwrap_or_else(|e| panic!("{what}: {e}"));
            let ours = canon(&value);
            if let Some(d) = first_difference(&ours, &m["value"], "") {
                panic!("{what}: ours vs rosbags differ at {d}");
            }
            let mut leaves = Leaves::default();
            visit(&schema, &data, &mut leaves).unwrap_or_else(|e| panic!("{what}: visit: {e}"));
            let mut want = Vec::new();
            tree_leaves(&value, &mut want);
            assert_eq!(leaves.0, want, "{what}: visit and decode differ");
            // Every cut of the message is an error, never a panic or a
            // large allocation.
            within_allocation_limit(&what, || {
                for cut in 0..data.len() {
                    assert!(
                        decode(&schema, &data[..cut]).is_err(),
                        "{what}: cut at {cut} decoded"
                    );
                    assert!(
                        visit(&schema, &data[..cut], &mut Leaves::default()).is_err(),
                        "{what}: cut at {cut} visited"
                    );
                }
            });
        }
        // Constants as rosbags reads them: integers by value, strings verbatim.
        let want: Vec<(String, String)> = case["constants"]
            .as_array()
            .expect("constants")
            .iter()
            .map(|c| {
                (
                    c[0].as_str().unwrap_or("").to_owned(),
                    match &c[2] {
                        J::String(s) => s.clone(),
                        other => other.to_string(),
                    },
                )
            })
            .collect();
        let ours: Vec<(String, String)> = schema
            .top()
            .constants
            .iter()
            .map(|c| (c.name.clone(), c.value.clone()))
            .collect();
        assert_eq!(ours, want, "{}: constants", schema.name());
    }
    for t in [
        "sensor_msgs/msg/JointState",
        "geometry_msgs/msg/PoseStamped",
        "tf2_msgs/msg/TFMessage",
        "trajectory_msgs/msg/JointTrajectory",
        "control_msgs/msg/JointTrajectoryControllerState",
        "std_msgs/msg/String",
        "std_msgs/msg/Float64MultiArray",
        "sensor_msgs/msg/Image",
        "pumatest/msg/Everything",
    ] {
        assert!(types.iter().any(|x| x == t), "no case of {t}: {types:?}");
    }
}

fn numbers(v: Option<&Value>) -> Vec<f64> {
    match v {
        Some(Value::Array(a)) => a.iter().filter_map(Value::as_f64).collect(),
        Some(Value::Bytes(b)) => b.iter().map(|&x| f64::from(x)).collect(),
        Some(x) => x.as_f64().into_iter().collect(),
        None => Vec::new(),
    }
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn extractor_reads_ros1_as_decode_does() {
    let Some(cases) = rosbags_cases() else { return };
    let checks: &[(&str, &[&str])] = &[
        (
            "sensor_msgs/msg/JointState",
            &[
                "header.stamp.sec",
                "header.stamp.nanosec",
                "header.seq",
                "position",
                "velocity",
                "effort",
                "name",
            ],
        ),
        (
            "tf2_msgs/msg/TFMessage",
            &[
                "transforms[*].transform.translation.x",
                "transforms[*].header.stamp.nanosec",
                "transforms[1].child_frame_id",
            ],
        ),
        (
            "control_msgs/msg/JointTrajectoryControllerState",
            &[
                "header.stamp.sec",
                "actual.positions",
                "desired.time_from_start.sec",
                "error.effort",
                "joint_names",
            ],
        ),
        (
            "pumatest/msg/Everything",
            &[
                "tail",
                "u64",
                "i64",
                "by",
                "var_inner[*].ks",
                "outers[*].inners[*].x",
                "names",
                "fixed_inner[1].label",
            ],
        ),
    ];
    let mut seen = 0;
    for case in &cases {
        let schema = parse(case);
        let Some((_, paths)) = checks.iter().find(|(t, _)| *t == schema.name()) else {
            continue;
        };
        seen += 1;
        let ex = Extractor::new(&schema, paths).unwrap_or_else(|e| panic!("{e}"));
        let mut out = Extracted::new();
        for m in case["messages"].as_array().expect("messages") {
            let data = hex(m["data"].as_str().expect("data"));
            let value = decode(&schema, &data).unwrap_or_else(|e| panic!("{e}"));
            ex.extract(&data, &mut out)
                .unwrap_or_else(|e| panic!("{}: {e}", schema.name()));
            for (slot, path) in paths.iter().enumerate() {
                let want = values_at(&value, path);
                let strings: Vec<String> =
                    out.strings(slot, &data).map(|s| s.into_owned()).collect();
                if want.iter().all(|v| matches!(v, Value::String(_))) && !want.is_empty() {
                    let w: Vec<String> = want
                        .iter()
                        .filter_map(|v| v.as_str().map(str::to_owned))
                        .collect();
                    assert_eq!(strings, w, "{}: {path}", schema.name());
                } else {
                    let w: Vec<f64> = want.iter().flat_map(|v| numbers(Some(v))).collect();
                    assert!(
                        same_bits(out.numbers(slot), &w),
                        "{}: {path}: {:?} vs {w:?}",
                        schema.name(),
                        out.numbers(slot)
                    );
                }
            }
        }
    }
    assert_eq!(seen, checks.len());
}

/// The values a path names in a decoded tree (`[*]` and `[N]` as the
/// Extractor reads them; a path without an index takes every element).
fn values_at<'v>(v: &'v Value, path: &str) -> Vec<&'v Value> {
    let mut cur = vec![v];
    for seg in path.split('.') {
        let (name, pick) = match seg.split_once('[') {
            Some((n, rest)) => (n, Some(rest.trim_end_matches(']'))),
            None => (seg, None),
        };
        let mut next = Vec::new();
        for c in cur {
            let Some(f) = c.get(name) else { continue };
            match (f, pick) {
                (Value::Array(a), None | Some("*")) => next.extend(a.iter()),
                (Value::Array(a), Some(i)) => {
                    next.extend(a.get(i.parse::<usize>().unwrap_or(usize::MAX)))
                }
                (other, _) => next.push(other),
            }
        }
        cur = next;
    }
    cur
}

/// A ROS 1 JointState by hand: seq, stamp, frame_id, two names, positions.
fn joint_state() -> Vec<u8> {
    let mut b = Vec::new();
    b.extend(7u32.to_le_bytes());
    b.extend(100i32.to_le_bytes());
    b.extend(5u32.to_le_bytes());
    b.extend(4u32.to_le_bytes());
    b.extend(b"base");
    b.extend(2u32.to_le_bytes());
    for n in ["j1", "j2"] {
        b.extend((n.len() as u32).to_le_bytes());
        b.extend(n.as_bytes());
    }
    for v in [&[0.5f64, -1.0][..], &[1.5], &[]] {
        b.extend((v.len() as u32).to_le_bytes());
        v.iter().for_each(|x| b.extend(x.to_le_bytes()));
    }
    b
}

const JOINT_STATE: &str =
    "Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\
    ================================================================================\n\
    MSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n";

#[test]
fn hand_built_ros1_joint_state_no_padding_no_nul() {
    let s =
        Schema::parse_ros1("sensor_msgs/JointState", JOINT_STATE).unwrap_or_else(|e| panic!("{e}"));
    let msg = joint_state();
    // No header, no padding: 4+8+8 header, 4+6+6 names, 4+16, 4+8, 4.
    assert_eq!(msg.len(), 72);
    let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        v.to_json(),
        json!({"header": {"seq": 7, "stamp": {"sec": 100, "nanosec": 5}, "frame_id": "base"},
               "name": ["j1", "j2"], "position": [0.5, -1.0], "velocity": [1.5], "effort": []})
    );
    // The paths feed.rs reads.
    let ex = Extractor::new(
        &s,
        &[
            "header.stamp.sec",
            "header.stamp.nanosec",
            "position",
            "name",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut out = Extracted::new();
    ex.extract(&msg, &mut out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((out.scalar(0), out.scalar(1)), (100.0, 5.0));
    assert_eq!(out.numbers(2), [0.5, -1.0]);
    assert_eq!(out.strings(3, &msg).collect::<Vec<_>>(), ["j1", "j2"]);
    // The same schema text read as ROS 2 would be CDR, whose header this is not.
    let cdr =
        Schema::parse("sensor_msgs/JointState", JOINT_STATE).unwrap_or_else(|e| panic!("{e}"));
    assert!(decode(&cdr, &msg).is_err());
    // The error of a cut message names field path and offset.
    let err = decode(&s, &msg[..60]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "message too short: field `velocity[0]` of sensor_msgs/msg/JointState needs 8 bytes at offset 60, message has 60"
    );
}

#[test]
fn hostile_ros1_lengths_and_empties_are_errors_without_large_allocations() {
    let s =
        Schema::parse_ros1("sensor_msgs/JointState", JOINT_STATE).unwrap_or_else(|e| panic!("{e}"));
    let msg = joint_state();
    within_allocation_limit("joint state", || {
        for cut in 0..msg.len() {
            assert!(decode(&s, &msg[..cut]).is_err(), "cut {cut}");
        }
        // The `name` length (offset 20) and `position` length overwritten.
        for at in [20, 36] {
            let mut bad = msg.clone();
            bad[at..at + 4].copy_from_slice(&u32::MAX.to_le_bytes());
            let err = decode(&s, &bad).unwrap_err();
            assert!(
                matches!(
                    err,
                    CdrError::LengthTooLarge {
                        declared: u32::MAX,
                        ..
                    }
                ),
                "{err}"
            );
            assert!(
                err.to_string().contains(&format!("at offset {at}")),
                "{err}"
            );
            let ex = Extractor::new(&s, &["effort"]).unwrap_or_else(|e| panic!("{e}"));
            assert!(ex.extract(&bad, &mut Extracted::new()).is_err());
            assert!(visit(&s, &bad, &mut Leaves::default()).is_err());
        }
        for text in [
            "float64[] a\n",
            "string a\n",
            "string[] a\n",
            "uint8[] a\n",
            "p/Inner[] a\n===\nMSG: p/Inner\nfloat64 x\n",
            "p/Empty[] a\n===\nMSG: p/Empty\n",
        ] {
            let s = Schema::parse_ros1("p/T", text).unwrap_or_else(|e| panic!("{e}"));
            let mut bad = u32::MAX.to_le_bytes().to_vec();
            bad.extend([0u8; 12]);
            let err = decode(&s, &bad).unwrap_err();
            assert!(
                matches!(err, CdrError::LengthTooLarge { .. }),
                "{text}: {err}"
            );
        }
        // Empty messages take no bytes: a schema of 2^32-1 of them, or
        // 65535 x 65535 nested, is refused after a bounded count.
        for text in [
            "p/Empty[4294967295] a\n===\nMSG: p/Empty\n",
            "p/Mid[65535] a\n===\nMSG: p/Mid\np/Empty[65535] b\n===\nMSG: p/Empty\n",
        ] {
            let s = Schema::parse_ros1("p/T", text).unwrap_or_else(|e| panic!("{e}"));
            let err = decode(&s, &[1, 2, 3]).unwrap_err();
            assert!(
                matches!(err, CdrError::TooManyEmpty { .. }),
                "{text}: {err}"
            );
            assert!(visit(&s, &[1, 2, 3], &mut Leaves::default()).is_err());
            let ex = Extractor::new(&s, &["a"]);
            assert!(ex.is_err(), "a message field is no path");
        }
        // A few empties are fine.
        let s = Schema::parse_ros1("p/T", "p/Empty[3] a\nuint8 b\n===\nMSG: p/Empty\n")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            decode(&s, &[9]).map(|v| v.to_json()),
            Ok(json!({"a": [{}, {}, {}], "b": 9}))
        );
    });
}

/// What a feed hands on.
#[derive(Default)]
struct Samples(Vec<(f64, Vec<f64>, Vec<f64>)>);

impl puma_analyze::feed::Sink for Samples {
    fn actual(&mut self, t: f64, q: &[f64], qd: &[f64], _qdd: &[f64], _tau: &[f64]) {
        self.0.push((t, q.to_vec(), qd.to_vec()));
    }
    fn reference(&mut self, _: f64, _: &[f64], _: &[f64], _: &[f64]) {}
    fn commanded_torque(&mut self, _: f64, _: &[f64]) {}
    fn pose(&mut self, _: f64, _: &[f64; 3]) {}
    fn pose_reference(&mut self, _: f64, _: &[f64; 3]) {}
}

#[test]
fn feed_reads_a_ros1_joint_state_unchanged() {
    use puma_analyze::feed::{Role, TopicFeed};
    let s =
        Schema::parse_ros1("sensor_msgs/JointState", JOINT_STATE).unwrap_or_else(|e| panic!("{e}"));
    let joints = ["j2".to_string(), "j1".to_string()];
    let mut feed = TopicFeed::new("/joint_states", &s, Role::Actual, &joints)
        .unwrap_or_else(|e| panic!("{e}"));
    let mut out = Samples::default();
    // Stamp 100 s + 5 ns; t0 = 99 s.
    feed.feed(&mut out, &joint_state(), 0, 99_000_000_000)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.0.len(), 1);
    let (t, q, _) = &out.0[0];
    assert!((t - (1.0 + 5e-9)).abs() < 1e-12, "{t}");
    assert_eq!(q, &[-1.0, 0.5], "joints matched by name");
}

//! Unit tests of the CDR decoders on hand-built messages.

use super::cursor::HEADER;
use super::select::plain_layouts;
use super::*;
use crate::ros2msg::{Schema, TypeId};

const JOINT_STATE: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n";

/// Minimal CDR writer for building test messages.
struct W {
    buf: Vec<u8>,
    le: bool,
}

impl W {
    fn new(le: bool) -> Self {
        Self {
            buf: vec![0, u8::from(le), 0, 0],
            le,
        }
    }
    fn align(&mut self, n: usize) -> &mut Self {
        while (self.buf.len() - HEADER) % n != 0 {
            self.buf.push(0);
        }
        self
    }
    fn raw<const N: usize>(&mut self, mut b: [u8; N]) -> &mut Self {
        self.align(N);
        if !self.le {
            b.reverse();
        }
        self.buf.extend_from_slice(&b);
        self
    }
    fn u8(&mut self, v: u8) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn u16(&mut self, v: u16) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn i32(&mut self, v: i32) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn i64(&mut self, v: i64) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn f32(&mut self, v: f32) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn f64(&mut self, v: f64) -> &mut Self {
        self.raw(v.to_le_bytes())
    }
    fn str(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32 + 1);
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
        self
    }
    fn f64s(&mut self, v: &[f64]) -> &mut Self {
        self.u32(v.len() as u32);
        v.iter().for_each(|&x| {
            self.f64(x);
        });
        self
    }
    fn done(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.buf)
    }
}

fn schema(name: &str, text: &str) -> Schema {
    Schema::parse(name, text).unwrap_or_else(|e| panic!("{e}"))
}

fn joint_state(le: bool) -> Vec<u8> {
    W::new(le)
        .i32(-7)
        .u32(500)
        .str("base")
        .u32(2)
        .str("j1")
        .str("joint_two")
        .f64s(&[0.5, -1.25])
        .f64s(&[1e-3, f64::NAN])
        .f64s(&[])
        .done()
}

#[test]
fn joint_state_both_endians() {
    let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
    for le in [true, false] {
        let msg = joint_state(le);
        let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
        let json = v.to_json();
        assert_eq!(json["header"]["stamp"]["sec"], -7);
        assert_eq!(json["header"]["stamp"]["nanosec"], 500);
        assert_eq!(json["header"]["frame_id"], "base");
        assert_eq!(json["name"], serde_json::json!(["j1", "joint_two"]));
        assert_eq!(json["position"], serde_json::json!([0.5, -1.25]));
        assert_eq!(json["velocity"], serde_json::json!([0.001, "NaN"]));
        assert_eq!(json["effort"], serde_json::json!([]));
        assert_eq!(
            v.get("position").and_then(|p| p.index(1)),
            Some(&Value::F64(-1.25))
        );
    }
}

#[test]
fn json_non_finite_and_order() {
    let s = schema("p/msg/T", "float32 b\nfloat64 a\nfloat64 c\nuint8[] d\n");
    let msg = W::new(true)
        .f32(f32::INFINITY)
        .f64(f64::NEG_INFINITY)
        .f64(f64::NAN)
        .u32(2)
        .u8(0)
        .u8(255)
        .done();
    let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        v.to_json(),
        serde_json::json!({"b": "Infinity", "a": "-Infinity", "c": "NaN", "d": [0, 255]})
    );
    let text = serde_json::to_string(&v).unwrap_or_default();
    assert_eq!(
        text, r#"{"b":"Infinity","a":"-Infinity","c":"NaN","d":[0,255]}"#,
        "Serialize keeps field order"
    );
}

#[test]
fn alignment_is_relative_to_the_header_and_empty_arrays_do_not_pad() {
    let s = schema(
        "p/msg/T",
        "uint8 a\nfloat64 b\nuint16 c\nint64[] d\nuint8 e\nuint32 k\nfloat64[] none\nuint8 f\nfloat32[2] g\nbool h\nuint64 i\n",
    );
    for le in [true, false] {
        let msg = W::new(le)
            .u8(1)
            .f64(2.5)
            .u16(3)
            .u32(1)
            .i64(-4)
            .u8(5)
            .u32(10)
            .u32(0) // empty float64[]: no padding to 8 after it
            .u8(6)
            .f32(7.0)
            .f32(8.0)
            .u8(1)
            .raw(9u64.to_le_bytes())
            .done();
        // Offsets after the header: a 0, b 8, c 16, len(d) 20, d[0] 24,
        // e 32, k 36, len(none) 40, f 44 (not 48), g 48 and 52, h 56,
        // i 64..72.
        assert_eq!(msg.len(), HEADER + 72);
        assert_eq!(msg[HEADER + 44], 6);
        assert_eq!(msg[HEADER + 56], 1);
        let v = decode(&s, &msg).unwrap_or_else(|e| panic!("{e}"));
        let got: Vec<String> = v
            .as_struct()
            .map(|st| st.iter().map(|(_, v)| v.to_json().to_string()).collect())
            .unwrap_or_default();
        assert_eq!(
            got,
            [
                "1",
                "2.5",
                "3",
                "[-4]",
                "5",
                "10",
                "[]",
                "6",
                "[7.0,8.0]",
                "true",
                "9"
            ],
            "le={le}"
        );
    }
}

#[test]
fn truncated_at_every_length_errors() {
    let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
    for le in [true, false] {
        let msg = joint_state(le);
        for cut in 0..msg.len() {
            let err = decode(&s, &msg[..cut]);
            assert!(err.is_err(), "prefix of {cut} bytes decoded");
        }
    }
    // Cut off effort's length (4 bytes) and velocity[1] (8 bytes).
    let msg = joint_state(true);
    assert_eq!(msg.len(), 104);
    let err = decode(&s, &msg[..92]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "message too short: field `velocity[1]` of sensor_msgs/msg/JointState needs 8 bytes at offset 92, message has 92"
    );
}

#[test]
fn huge_declared_lengths_are_rejected_before_allocating() {
    let s = schema("p/msg/T", "float64[] a\n");
    let msg = W::new(true).u32(u32::MAX).f64(1.0).done();
    let err = decode(&s, &msg).unwrap_err();
    assert_eq!(
        err.to_string(),
        "field `a` of p/msg/T: declared length 4294967295 at offset 4 needs at least 34359738360 bytes, 12 remain"
    );
    for text in [
        "string a\n",
        "string[] a\n",
        "geometry_msgs/Point[] a\n===\nMSG: geometry_msgs/Point\nfloat64 x\n",
        "uint8[] a\n",
        "wstring a\n",
    ] {
        let s = schema("p/msg/T", text);
        let msg = W::new(false).u32(u32::MAX).u32(0).done();
        assert!(
            matches!(decode(&s, &msg), Err(CdrError::LengthTooLarge { .. })),
            "{text}"
        );
        let ex = Extractor::new(&s, &["a"]);
        if let Ok(ex) = ex {
            assert!(ex.extract(&msg, &mut Extracted::new()).is_err(), "{text}");
        }
    }
}

#[test]
fn bounds_are_enforced() {
    let s = schema("p/msg/T", "int32[<=2] a\nstring<=3 b\n");
    let over = W::new(true).u32(3).i32(1).i32(2).i32(3).str("abc").done();
    assert!(matches!(
        decode(&s, &over),
        Err(CdrError::BoundExceeded {
            declared: 3,
            bound: 2,
            ..
        })
    ));
    let long = W::new(true).u32(1).i32(1).str("abcd").done();
    let err = decode(&s, &long).unwrap_err();
    assert_eq!(
        err.to_string(),
        "field `b` of p/msg/T: length 4 at offset 12 exceeds the bound 3"
    );
    let ok = W::new(true).u32(2).i32(1).i32(2).str("abc").done();
    assert!(decode(&s, &ok).is_ok());
    // The bound counts characters, as rosidl does: 3 characters, 6 bytes.
    let wide = W::new(true).u32(0).str("äöü").done();
    assert!(decode(&s, &wide).is_ok());
    let wider = W::new(true).u32(0).str("äöüx").done();
    assert!(matches!(
        decode(&s, &wider),
        Err(CdrError::BoundExceeded {
            declared: 4,
            bound: 3,
            ..
        })
    ));
}

#[test]
fn strings_lossy_unterminated_and_empty() {
    let s = schema("p/msg/T", "string a\nstring b\nstring c\n");
    let mut w = W::new(true);
    w.u32(3);
    w.buf.extend_from_slice(&[b'h', 0xff, 0]);
    w.u32(0); // empty, some writers omit the NUL
    w.u32(2);
    w.buf.extend_from_slice(b"ok"); // no NUL
    let v = decode(&s, &w.done()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        v.to_json(),
        serde_json::json!({"a": "h\u{fffd}", "b": "", "c": "ok"})
    );
}

#[test]
fn wstring_is_utf16() {
    let s = schema("p/msg/T", "wstring w\nuint8 after\n");
    let mut w = W::new(false);
    w.u32(3).u16(0x68).u16(0xe9).u16(0x263a).u8(9);
    let v = decode(&s, &w.done()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        v.to_json(),
        serde_json::json!({"w": "h\u{e9}\u{263a}", "after": 9})
    );
}

#[test]
fn empty_message_is_one_byte() {
    let s = schema("std_msgs/msg/Empty", "");
    assert_eq!(
        decode(&s, &[0, 1, 0, 0, 0]).map(|v| v.to_json()),
        Ok(serde_json::json!({}))
    );
    let err = decode(&s, &[0, 1, 0, 0]).unwrap_err();
    assert!(
        err.to_string()
            .contains("structure_needs_at_least_one_member"),
        "{err}"
    );
}

#[test]
fn header_errors() {
    let s = schema("std_msgs/msg/Empty", "");
    assert_eq!(decode(&s, &[0, 1]), Err(CdrError::NoHeader { len: 2 }));
    assert_eq!(
        decode(&s, &[0, 3, 0, 0, 0]),
        Err(CdrError::UnsupportedEncapsulation { id: 3 })
    );
}

#[test]
fn extractor_reads_selected_fields() {
    let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
    let paths = [
        "header.stamp.sec",
        "position",
        "velocity[1]",
        "effort[0]",
        "name",
        "name[1]",
        "header.stamp.nanosec",
    ];
    let ex = Extractor::new(&s, &paths).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Extracted::new();
    for le in [true, false] {
        let msg = joint_state(le);
        ex.extract(&msg, &mut out).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(out.numbers(0), [-7.0]);
        assert_eq!(out.numbers(1), [0.5, -1.25]);
        assert!(out.scalar(2).is_nan() && out.numbers(2).len() == 1);
        assert!(
            out.numbers(3).is_empty(),
            "index past the end yields nothing"
        );
        assert_eq!(
            out.strings(4, &msg).collect::<Vec<_>>(),
            ["j1", "joint_two"]
        );
        assert_eq!(out.strings(5, &msg).collect::<Vec<_>>(), ["joint_two"]);
        assert_eq!(out.scalar(6), 500.0);
        let mut scalars = [0.0; 7];
        ex.extract_scalars(&msg, &mut scalars)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(scalars[0], -7.0);
        assert_eq!(scalars[1], -1.25, "last value of a multi-valued path");
        assert!(scalars[3].is_nan() && scalars[4].is_nan());
    }
    // Stops after the last selected field: a message cut after `position` is fine.
    let only = Extractor::new(&s, &["position[0]"]).unwrap_or_else(|e| panic!("{e}"));
    let msg = joint_state(true);
    // header 4, stamp 8, frame_id 4+5, pad 3, name: 4, 4+3, pad 1, 4+10,
    // pad 2, position: length 4, pad 4 (8-byte alignment), 16.
    let end_of_position = 76;
    only.extract(&msg[..end_of_position], &mut out)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(out.numbers(0), [0.5]);
}

#[test]
fn extractor_path_errors() {
    let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
    let cases = [
        ("header", "is a message"),
        ("header.stamp.sec[0]", "is not an array"),
        (
            "header.nope",
            "no field `nope` in std_msgs/msg/Header (fields: stamp, frame_id)",
        ),
        ("position.x", "it has no fields"),
        ("position[x]", "bad index"),
        ("position[1", "must end with `]`"),
        ("", "empty path"),
    ];
    for (path, want) in cases {
        let err = Extractor::new(&s, &[path]).unwrap_err();
        assert!(err.to_string().contains(want), "{path}: {err}");
    }
    let f = schema("p/msg/T", "float64[3] a\n");
    let err = Extractor::new(&f, &["a[3]"]).unwrap_err();
    assert_eq!(
        err.to_string(),
        "bad field path `a[3]` for p/msg/T: index 3 is out of range for `a` (float64[3])"
    );
}

#[test]
fn plain_layout_matches_walking() {
    let text = "uint8 pad\nInner[2] a\nInner b\nfloat64 tail\n===\nMSG: p/Inner\nuint8 x\nfloat64 y\nuint16[3] z\n";
    let s = schema("p/msg/T", text);
    let layouts = plain_layouts(&s);
    let inner = s.lookup("p/Inner").map(TypeId::index).unwrap_or(usize::MAX);
    // uint8 at phase 0, pad to 8, float64, 3 x uint16 -> 22 bytes from phase 0.
    assert_eq!(layouts[inner].map(|l| l[0]), Some(22));
    assert_eq!(layouts[inner].map(|l| l[1]), Some(21));
    let top = s.top_id().index();
    assert!(layouts[top].is_some());
    let mut w = W::new(true);
    w.u8(1);
    for k in 0..3 {
        w.u8(k).f64(f64::from(k)).u16(1).u16(2).u16(3);
    }
    let msg = w.f64(42.0).done();
    let ex = Extractor::new(&s, &["tail", "a[1].y"]).unwrap_or_else(|e| panic!("{e}"));
    let mut out = Extracted::new();
    ex.extract(&msg, &mut out).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((out.scalar(0), out.scalar(1)), (42.0, 1.0));
    assert_eq!(
        decode(&s, &msg).ok().and_then(|v| v.get("tail").cloned()),
        Some(Value::F64(42.0))
    );
}

/// What one extraction gave: the error, or every slot's numbers (as bits,
/// so that NaNs compare) and strings.
fn extraction(
    ex: &Extractor,
    msg: &[u8],
    out: &mut Extracted,
) -> Result<Vec<(Vec<u64>, Vec<String>)>> {
    ex.extract(msg, out)?;
    Ok((0..ex.paths().len())
        .map(|k| {
            (
                out.numbers(k).iter().map(|x| x.to_bits()).collect(),
                out.strings(k, msg).map(|s| s.into_owned()).collect(),
            )
        })
        .collect())
}

/// The calls a [`visit`] made, values as bits (so that NaNs compare).
#[derive(Debug, Default, PartialEq)]
struct Calls(Vec<(u8, u64, String)>);

impl Visitor for Calls {
    fn prim(&mut self, v: Scalar) {
        self.0.push(match v {
            Scalar::Bool(b) => (0, u64::from(b), String::new()),
            Scalar::I64(i) => (1, i as u64, String::new()),
            Scalar::U64(u) => (2, u, String::new()),
            Scalar::F64(f) => (3, f.to_bits(), String::new()),
        });
    }
    fn text(&mut self, field: &crate::ros2msg::Field, s: &str) {
        self.0.push((4, 0, format!("{}={s}", field.name)));
    }
    fn bytes(&mut self, len: usize) {
        self.0.push((5, len as u64, String::new()));
    }
    fn seq(&mut self, len: usize) {
        self.0.push((6, len as u64, String::new()));
    }
}

fn visited(s: &Schema, msg: &[u8], plan: Option<&mut VisitPlan>) -> Result<Calls> {
    let mut calls = Calls::default();
    match plan {
        Some(plan) => visit_planned(s, 7, msg, &mut calls, plan)?,
        None => visit(s, msg, &mut calls)?,
    }
    Ok(calls)
}

/// Every message extracted twice: into one reused [`Extracted`] (which
/// keeps the layout of the last message walked, and reads messages of that
/// layout from its offsets) and into a fresh one (a walk each time); both
/// must give the same values or the same error. The same for
/// [`visit_planned`] with one reused plan against [`visit`]. Returns how
/// many messages the reused [`Extracted`] and plan read from a layout.
fn plan_agrees_with_walking(s: &Schema, ex: &Extractor, msgs: &[Vec<u8>]) -> (usize, usize) {
    let mut reused = Extracted::new();
    let mut plan = VisitPlan::default();
    let mut planned = (0, 0);
    for (i, msg) in msgs.iter().enumerate() {
        planned.0 += usize::from(reused.has_plan_for(ex, msg));
        planned.1 += usize::from(plan.fits(7, msg));
        let a = extraction(ex, msg, &mut reused);
        let b = extraction(ex, msg, &mut Extracted::new());
        assert_eq!(a, b, "message {i}: {msg:?}");
        assert_eq!(
            visited(s, msg, Some(&mut plan)),
            visited(s, msg, None),
            "visit of message {i}: {msg:?}"
        );
    }
    planned
}

/// Each of `variants`, then `base` cut at every length, each right after
/// `base` itself (so that a layout of `base` stands when the variant comes).
fn each_after(base: &[u8], variants: impl IntoIterator<Item = Vec<u8>>) -> Vec<Vec<u8>> {
    let cuts = (0..base.len()).map(|end| base[..end].to_vec());
    variants
        .into_iter()
        .chain(cuts)
        .flat_map(|m| [base.to_vec(), m])
        .collect()
}

#[test]
fn plans_read_what_walking_reads() {
    let s = schema("sensor_msgs/msg/JointState", JOINT_STATE);
    let ex = Extractor::new(
        &s,
        &[
            "header.stamp.sec",
            "header.frame_id",
            "name",
            "position",
            "velocity[1]",
            "effort",
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let js = |frame: &str, names: &[&str], pos: &[f64], le: bool| {
        let mut w = W::new(le);
        w.i32(3).u32(9).str(frame).u32(names.len() as u32);
        for n in names {
            w.str(n);
        }
        w.f64s(pos).f64s(&[1.0, 2.0]).f64s(&[]).done()
    };
    let base = js("base", &["j1", "joint_two"], &[0.5, -1.25], true);
    // The same length, other lengths inside: names of 2 + 9 bytes, then 3 + 8.
    let shifted = js("base", &["j1x", "joint_tw"], &[0.5, -1.25], true);
    assert_eq!(base.len(), shifted.len());
    // The same bytes but a frame_id without its NUL (CDR tolerates it).
    let mut no_nul = base.clone();
    let frame_end = 4 + 8 + 4 + 4; // header, stamp, length, "base"
    no_nul[frame_end] = b'!';
    let mut msgs = vec![
        base.clone(),
        js("base", &["j1", "joint_two"], &[7.0, 8.0], true),
        shifted.clone(),
        base.clone(),
        no_nul,
        base.clone(),
        js("base", &["j1", "joint_two"], &[0.5, -1.25], false),
        base.clone(),
        base[..base.len() - 1].to_vec(),
        js("b", &["j1", "joint_two", "j3"], &[1.0, 2.0, 3.0], true),
    ];
    // Every single-byte change of the message.
    let mut changed = Vec::new();
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    for at in 0..base.len() {
        for _ in 0..4 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let mut m = base.clone();
            m[at] = match rng % 4 {
                0 => 0,
                1 => m[at].wrapping_add(1),
                2 => m[at].wrapping_sub(1),
                _ => (rng >> 8) as u8,
            };
            changed.push(m);
        }
    }
    msgs.extend(each_after(&base, changed));
    let (planned, visits) = plan_agrees_with_walking(&s, &ex, &msgs);
    let half = msgs.len() / 2;
    assert!(
        planned > half,
        "only {planned} extractions of {} from a plan",
        msgs.len()
    );
    assert!(
        visits > half,
        "only {visits} visits of {} from a plan",
        msgs.len()
    );
}

#[test]
fn plans_of_nested_sequences_and_ros1_read_what_walking_reads() {
    let text = "Point[] points\nstring label\n===\nMSG: p/Point\nfloat64[] xs\nint32 id\n";
    for (s, le) in [
        (schema("p/msg/T", text), true),
        (
            Schema::parse_ros1("p/T", text).unwrap_or_else(|e| panic!("{e}")),
            true,
        ),
    ] {
        let ex = Extractor::new(&s, &["points[*].xs", "points[1].id", "label"])
            .unwrap_or_else(|e| panic!("{e}"));
        let ros1 = s.wire() == crate::ros2msg::Wire::Ros1;
        let make = |xs: &[&[f64]], label: &str| -> Vec<u8> {
            let mut b: Vec<u8> = Vec::new();
            if ros1 {
                b.extend((xs.len() as u32).to_le_bytes());
                for (k, x) in xs.iter().enumerate() {
                    b.extend((x.len() as u32).to_le_bytes());
                    x.iter().for_each(|v| b.extend(v.to_le_bytes()));
                    b.extend((k as i32).to_le_bytes());
                }
                b.extend((label.len() as u32).to_le_bytes());
                b.extend(label.as_bytes());
                b
            } else {
                let mut w = W::new(le);
                w.u32(xs.len() as u32);
                for (k, x) in xs.iter().enumerate() {
                    w.f64s(x).i32(k as i32);
                }
                w.str(label).done()
            }
        };
        let base = make(&[&[1.0, 2.0], &[3.0]], "abc");
        let mut msgs = vec![
            base.clone(),
            make(&[&[5.0, 6.0], &[7.0]], "xyz"),
            make(&[&[1.0], &[2.0, 3.0]], "abc"),
            base.clone(),
            make(&[&[1.0, 2.0, 3.0]], "abcdefghijkl"),
            base.clone(),
        ];
        let changed = (0..base.len()).flat_map(|at| {
            [0u8, 1, 0xff].map(|v| {
                let mut m = base.clone();
                m[at] = v;
                m
            })
        });
        msgs.extend(each_after(&base, changed));
        let (planned, visits) = plan_agrees_with_walking(&s, &ex, &msgs);
        let third = msgs.len() / 3;
        assert!(
            planned > third,
            "{}: only {planned} extractions planned",
            s.name()
        );
        assert!(visits > third, "{}: only {visits} visits planned", s.name());
    }
}

#[test]
fn bounded_strings_are_always_walked() {
    // A bounded string's check counts its characters: no plan stands for it.
    let s = schema("p/msg/T", "string<=3 a\nfloat64 b\n");
    let ex = Extractor::new(&s, &["b"]).unwrap_or_else(|e| panic!("{e}"));
    let ok = W::new(true).str("abc").f64(1.0).done();
    // "ab\u{e9}" is 4 bytes and 3 characters; the same 4 bytes as "abcd"
    // are 4 characters, over the bound.
    let three = W::new(true).str("ab\u{e9}").f64(2.0).done();
    let mut four = three.clone();
    four[4 + 4 + 2] = b'c';
    four[4 + 4 + 3] = b'd';
    assert_eq!(three.len(), four.len());
    let planned = plan_agrees_with_walking(&s, &ex, &[ok, three.clone(), four, three]);
    assert_eq!(planned, (0, 0));
}

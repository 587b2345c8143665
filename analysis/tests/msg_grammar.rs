//! The message-definition grammar (`ros2msg`) against the two reference
//! parsers, on definitions no bundled type uses: octal, hex and binary
//! constants, `TRUE`/`FALSE` in any case, bare `time`/`duration`, defaults,
//! and what rosidl refuses.
//!
//! The reference is rosidl's own `.msg` parser (`rosidl_adapter.parser.
//! parse_message_string`, from `ros-jazzy-rosidl-adapter`), which ROS 2's
//! build runs on every `.msg` file: whether a text is accepted, each
//! constant's type and value, each field's type and default must be
//! rosidl's. Each case also says whether rosbags (`get_types_from_msg`)
//! reads it the same: where it does, rosbags' constants and field types
//! must be ours too; where it does not, the case says how, and the test
//! checks that rosbags still differs (so the comments in
//! `src/ros2/msg/literal.rs` stay true). Python through
//! `tests/support/python.rs`; the script is `py/msg_reference.py`.

use puma_analyze::ros2msg::{ElementType, FieldType, Literal, Schema};
use serde_json::Value;

#[path = "../../tests/support/python.rs"]
mod python;

/// How rosbags reads a case, compared with rosidl.
#[derive(Clone, Copy)]
enum Rosbags {
    /// As rosidl does.
    Same,
    /// Otherwise: how.
    Differs(&'static str),
}
use Rosbags::{Differs, Same};

/// Every case is one message's text, read as `pkg/msg/T`.
const CASES: &[(&str, Rosbags)] = &[
    // Accepted by all three, read alike.
    (
        "int32 A=0x1F\nint32 B=-0x10\nint32 C=0b101\nint32 D=00\nint32 E=+5\n",
        Same,
    ),
    (
        "bool A=TRUE\nbool B=tRuE\nbool C=False\nbool D=fAlSe\n",
        Same,
    ),
    (
        "bool a TRUE\nbool b false\nint32 c 0x10\nfloat64 d 1.5\nstring e 'x'\n",
        Same,
    ),
    (
        "time stamp\nduration timeout\ntime[2] stamps\nduration[] gaps\n",
        Same,
    ),
    (
        "uint64 A=18446744073709551615\nint64 B=-9223372036854775808\nbyte C=255\nchar D=0x41\n",
        Same,
    ),
    (
        "float64 A=.5\nfloat64 B=5.\nfloat32 C=1e39\nfloat64 D=1.5e-3\n",
        Same,
    ),
    ("string A='x'\nstring B=  x y  \n", Same),
    (
        "int32[3] a [1, 2, 3]\nstring<=5[<=2] b\nint32[<=4] c\nbool[] d [true, FALSE]\n",
        Same,
    ),
    // Accepted by rosidl, read otherwise by rosbags (or refused).
    (
        "int32 A=017\n",
        Differs("reads C octal: 15, where rosidl's int() gives 17"),
    ),
    (
        "int32 A=0o17\nint32 B=0O17\n",
        Differs("refuses Python's 0o octal"),
    ),
    ("int32 A=0B101\n", Differs("refuses an upper-case 0B")),
    (
        "int32 A=1_000\nint32 B=0x_1f\n",
        Differs("refuses Python's digit separators"),
    ),
    (
        "bool A=1\nbool B=0\n",
        Differs("keeps the integers 1 and 0 for a bool"),
    ),
    (
        "float64 A=nan\nfloat64 B=-Infinity\n",
        Differs("keeps nan and -Infinity as strings"),
    ),
    ("string A=\n", Differs("refuses an empty string constant")),
    (
        "string A=\"q\\\"x\"\n",
        Differs("keeps the backslash of an escaped quote"),
    ),
    (
        "string A=\"a # b\"\n",
        Differs("keeps a quoted #, where rosidl's comment starts"),
    ),
    (
        "string A=1abc\n",
        Differs("refuses a string constant starting with a digit"),
    ),
    (
        "int32[1_0] a\n",
        Differs("refuses a digit separator in a size"),
    ),
    ("string[] a [\"x,y\", 'z', w]\nstring[] b [a,]\n", Same),
    // Refused by rosidl (and so by us).
    ("uint8 A=256\n", Differs("has no range check")),
    ("int8 A=-129\n", Differs("has no range check")),
    ("bool A=2\n", Differs("takes any integer for a bool")),
    ("char A=a\n", Differs("takes a string for a char")),
    ("float64 A=0x10\n", Differs("reads hex for a float")),
    ("time t 5\n", Differs("takes a default on a time field")),
    (
        "string s \"a=b\"\n",
        Differs("reads the `=` as part of a default"),
    ),
    ("int32[<=0] a\n", Differs("takes a bound of 0")),
    ("string<=0 a\n", Differs("takes a bound of 0")),
    (
        "int32[3] a [1, 2]\n",
        Differs("does not check a default's length"),
    ),
    ("int32 a=5\n", Same),
    ("int32 A__B=5\n", Same),
    ("string<=3 A=ab\n", Same),
    ("time A=1\n", Same),
    ("int32 A=5_\n", Same),
    ("string A='it''s'\n", Same),
];

/// Refused by rosidl, read by rosbags and by us on purpose (see the module
/// docs of `pumalab::ros2::msg`): names and layout that change no meaning.
const LENIENT: &[&str] = &["int32 Foo\n", "  int32 a\n", "int32 a__b\n"];

/// A value, as both sides give it.
#[derive(Debug, Clone)]
enum Val {
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    Array(Vec<Val>),
}

impl PartialEq for Val {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Bool(a), Self::Bool(b)) => a == b,
            (Self::Int(a), Self::Int(b)) => a == b,
            (Self::Float(a), Self::Float(b)) => a == b || (a.is_nan() && b.is_nan()),
            (Self::Str(a), Self::Str(b)) => a == b,
            (Self::Array(a), Self::Array(b)) => a == b,
            _ => false,
        }
    }
}

/// What one parser made of a text: `None` when it refused it.
#[derive(Debug, PartialEq)]
struct Parsed {
    constants: Vec<(String, String, Val)>,
    fields: Vec<(String, String, Option<Val>)>,
}

fn from_literal(l: &Literal) -> Val {
    match l {
        Literal::Bool(b) => Val::Bool(*b),
        Literal::Int(i) => Val::Int(*i),
        Literal::Float(f) => Val::Float(*f),
        Literal::Str(s) => Val::Str(s.clone()),
        Literal::Array(a) => Val::Array(a.iter().map(from_literal).collect()),
    }
}

fn from_json(v: &Value) -> Val {
    let (tag, x) = v
        .as_object()
        .and_then(|o| o.iter().next())
        .unwrap_or_else(|| panic!("bad value {v}"));
    match (tag.as_str(), x) {
        ("bool", Value::Bool(b)) => Val::Bool(*b),
        ("int", Value::String(s)) => Val::Int(s.parse().unwrap_or_else(|_| panic!("int {s}"))),
        ("float", Value::String(s)) => Val::Float(match s.as_str() {
            "nan" => f64::NAN,
            "inf" => f64::INFINITY,
            "-inf" => f64::NEG_INFINITY,
            s => s.parse().unwrap_or_else(|_| panic!("float {s}")),
        }),
        ("str", Value::String(s)) => Val::Str(s.clone()),
        ("array", Value::Array(a)) => Val::Array(a.iter().map(from_json).collect()),
        _ => panic!("bad value {v}"),
    }
}

/// rosidl spells the compatibility types `time` and `duration` bare; they
/// are `builtin_interfaces/msg/Time` and `Duration` (to rosbags and us).
fn full_type(ty: &str) -> String {
    for (bare, full) in [
        ("time", "builtin_interfaces/msg/Time"),
        ("duration", "builtin_interfaces/msg/Duration"),
    ] {
        if let Some(rest) = ty.strip_prefix(bare) {
            if rest.is_empty() || rest.starts_with('[') {
                return format!("{full}{rest}");
            }
        }
    }
    ty.to_owned()
}

fn from_python(r: &Value) -> Option<Parsed> {
    if r["ok"] != Value::Bool(true) {
        return None;
    }
    let rows = |key: &str| r[key].as_array().cloned().unwrap_or_default();
    let s = |v: &Value| v.as_str().unwrap_or_default().to_owned();
    Some(Parsed {
        constants: rows("constants")
            .iter()
            .map(|c| (s(&c[0]), full_type(&s(&c[1])), from_json(&c[2])))
            .collect(),
        fields: rows("fields")
            .iter()
            .map(|f| {
                let default = (!f[2].is_null()).then(|| from_json(&f[2]));
                (s(&f[0]), full_type(&s(&f[1])), default)
            })
            .collect(),
    })
}

fn ours(text: &str) -> Result<Parsed, String> {
    let schema = Schema::parse("pkg/msg/T", text).map_err(|e| e.to_string())?;
    let ty = |t: &FieldType| match &t.element {
        ElementType::Nested(id) => {
            let array = t.to_string();
            let suffix = array.find('[').map_or("", |i| &array[i..]);
            format!("{}{suffix}", schema.get(*id).name)
        }
        _ => t.to_string(),
    };
    let top = schema.top();
    Ok(Parsed {
        constants: top
            .constants
            .iter()
            .map(|c| {
                let value = c.literal.as_ref().expect("a ROS 2 constant has a literal");
                (c.name.clone(), ty(&c.ty), from_literal(value))
            })
            .collect(),
        fields: top
            .fields
            .iter()
            .map(|f| {
                (
                    f.name.clone(),
                    ty(&f.ty),
                    f.default_value.as_ref().map(from_literal),
                )
            })
            .collect(),
    })
}

/// Both references' view of `texts`, `None` where the packages are missing
/// (outside CI).
fn references(texts: &[&str]) -> Option<Vec<Value>> {
    if !python::ready(&["rosidl_adapter.parser", "rosbags.typesys"]) {
        return None;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/msg_reference.py");
    let mut child = python::command()
        .arg(script)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run msg_reference.py");
    serde_json::to_writer(child.stdin.take().expect("stdin"), texts).expect("write texts");
    let out = child.wait_with_output().expect("msg_reference.py output");
    assert!(
        out.status.success(),
        "msg_reference.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Vec<Value> = serde_json::from_slice(&out.stdout).expect("JSON from msg_reference.py");
    assert_eq!(v.len(), texts.len());
    Some(v)
}

/// Rosbags gives no defaults: compare constants and field names and types.
fn without_defaults(p: &Parsed) -> Parsed {
    Parsed {
        constants: p.constants.clone(),
        fields: p
            .fields
            .iter()
            .map(|(n, t, _)| (n.clone(), t.clone(), None))
            .collect(),
    }
}

#[test]
fn the_grammar_reads_what_rosidl_reads_and_refuses_what_it_refuses() {
    let texts: Vec<&str> = CASES.iter().map(|(t, _)| *t).collect();
    let Some(refs) = references(&texts) else {
        return;
    };
    for ((text, rosbags), r) in CASES.iter().zip(&refs) {
        let rosidl = from_python(&r["rosidl"]);
        let mine = ours(text);
        match (&rosidl, &mine) {
            (Some(want), Ok(got)) => assert_eq!(got, want, "{text:?}: ours vs rosidl"),
            (None, Err(e)) => {
                // A refusal names its line (every case's line 1).
                assert!(e.contains("(line 1)"), "{text:?}: {e}");
            }
            (Some(_), Err(e)) => panic!("{text:?}: rosidl reads it, ours refuses: {e}"),
            (None, Ok(got)) => panic!(
                "{text:?}: rosidl refuses it ({}), ours reads {got:?}",
                r["rosidl"]["error"]
            ),
        }
        let theirs = from_python(&r["rosbags"]);
        let agrees = match (&theirs, &rosidl) {
            (Some(b), Some(i)) => *b == without_defaults(i),
            (None, None) => true,
            _ => false,
        };
        match rosbags {
            Same => {
                assert!(
                    agrees,
                    "{text:?}: rosbags {} differs from rosidl {}",
                    r["rosbags"], r["rosidl"]
                );
                if let (Some(b), Ok(got)) = (&theirs, &mine) {
                    assert_eq!(*b, without_defaults(got), "{text:?}: ours vs rosbags");
                }
            }
            Differs(how) => assert!(
                !agrees,
                "{text:?}: rosbags now reads it as rosidl does (the case said it {how}): {}",
                r["rosbags"]
            ),
        }
    }
}

#[test]
fn names_and_indentation_are_as_lenient_as_rosbags() {
    let Some(refs) = references(LENIENT) else {
        return;
    };
    for (text, r) in LENIENT.iter().zip(&refs) {
        assert!(
            from_python(&r["rosidl"]).is_none(),
            "{text:?}: rosidl reads it"
        );
        assert!(
            from_python(&r["rosbags"]).is_some(),
            "{text:?}: rosbags refuses it"
        );
        assert!(ours(text).is_ok(), "{text:?}: {:?}", ours(text));
    }
}

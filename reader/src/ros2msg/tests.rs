//! Unit tests of the schema parser.

use super::*;

fn parse(text: &str) -> Schema {
    match Schema::parse("pumatest/msg/Top", text) {
        Ok(s) => s,
        Err(e) => panic!("parse failed: {e}"),
    }
}

fn field<'a>(s: &'a Schema, ty: &str, name: &str) -> &'a Field {
    let id = s.lookup(ty).unwrap_or_else(|| panic!("no type {ty}"));
    s.get(id)
        .field(name)
        .unwrap_or_else(|| panic!("no field {name} in {ty}"))
        .1
}

#[test]
fn primitives_arrays_bounds() {
    let s = parse(
        "bool a\nbyte b\nchar c\nint8 d\nuint64 e\nfloat32[3] f\nfloat64[<=5] g\nint16[] h\n\
         string i\nstring<=10 j\nstring<=4[2] k\nwstring<=3[<=7] l\nstring[] m\n",
    );
    let top = s.top();
    assert_eq!(top.name, "pumatest/msg/Top");
    let shown: Vec<String> = top
        .fields
        .iter()
        .map(|f| format!("{} {}", f.ty, f.name))
        .collect();
    assert_eq!(
        shown,
        [
            "bool a",
            "byte b",
            "char c",
            "int8 d",
            "uint64 e",
            "float32[3] f",
            "float64[<=5] g",
            "int16[] h",
            "string i",
            "string<=10 j",
            "string<=4[2] k",
            "wstring<=3[<=7] l",
            "string[] m"
        ]
    );
}

#[test]
fn comments_constants_defaults() {
    let s = parse(
        "# file comment\n\n  int8 A=-1 # trailing\nint32 B = 7\nstring S=\"x # not a comment\"\n\
         float64 x 1.5  # default then comment\nstring name \"a # b\"\nint32[] v [1, 2]\n#int32 gone\n",
    );
    let top = s.top();
    assert_eq!(top.fields.len(), 3);
    assert_eq!(top.fields[0].default.as_deref(), Some("1.5"));
    // A comment starts at the first `#`, quoted or not, as rosidl reads it
    // (rosbags would keep `"a # b"`): see `lines::cut_comment`.
    assert_eq!(top.fields[1].default.as_deref(), Some("\"a"));
    assert_eq!(
        top.fields[1].default_value,
        Some(Literal::Str("\"a".into()))
    );
    assert_eq!(top.fields[2].default.as_deref(), Some("[1, 2]"));
    let c: Vec<(&str, &str)> = top
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(c, [("A", "-1"), ("B", "7"), ("S", "\"x")]);
    assert_eq!(top.constants[0].line, 3);
}

#[test]
fn resolution_rules() {
    let text = "Header header\nPoint p\ngeometry_msgs/Point q\nother/Point r\ntime t\nbuiltin_interfaces/Duration d\n\
                =====\nMSG: pumatest/Point\nfloat64 x\n\
                ================================================================================\n\
                MSG: geometry_msgs/msg/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\
                ===\nMSG: other/Point\nint8 k\n";
    let s = parse(text);
    let top = s.top();
    let nested = |name: &str| match top.field(name).map(|(_, f)| &f.ty.element) {
        Some(ElementType::Nested(id)) => s.get(*id).name.clone(),
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(nested("header"), "std_msgs/msg/Header");
    assert_eq!(nested("p"), "pumatest/msg/Point", "same package first");
    assert_eq!(nested("q"), "geometry_msgs/msg/Point");
    assert_eq!(nested("r"), "other/msg/Point");
    assert_eq!(nested("t"), "builtin_interfaces/msg/Time");
    assert_eq!(nested("d"), "builtin_interfaces/msg/Duration");
    let stamp = field(&s, "std_msgs/Header", "stamp");
    assert!(matches!(stamp.ty.element, ElementType::Nested(_)));
    // Dependencies precede the types that use them; the top comes last.
    assert_eq!(s.top_id().index(), s.types().len() - 1);
}

#[test]
fn unique_short_name_and_ambiguity() {
    let ok = "Point p\n===\nMSG: geometry_msgs/Point\nfloat64 x\n";
    assert_eq!(
        parse(ok)
            .get(
                parse(ok)
                    .lookup("geometry_msgs/Point")
                    .unwrap_or(TypeId(99))
            )
            .name,
        "geometry_msgs/msg/Point"
    );
    let two = "Point p\n===\nMSG: a/Point\nfloat64 x\n===\nMSG: b/Point\nfloat64 x\n";
    let err = Schema::parse("pumatest/msg/Top", two).unwrap_err();
    assert!(err.to_string().contains("ambiguous type `Point`"), "{err}");
}

#[test]
fn errors_name_type_field_and_line() {
    let text = "std_msgs/Header header\nstring[] name\n\n# c\n\nfloat64[] position\nFoo bar\n";
    let err = Schema::parse("sensor_msgs/msg/JointState", text).unwrap_err();
    assert_eq!(
        err.to_string(),
        "unknown type `Foo` in field `bar` of sensor_msgs/msg/JointState (line 7)"
    );
    let bad = [
        ("int32", "expected `TYPE NAME`"),
        ("int32[x] a", "bad size `x`"),
        ("int32[3 a", "must end with `]`"),
        ("int32<=3 a", "only strings take a bound"),
        ("int32 a-b", "unexpected `-b`"),
        ("int32 9a", "bad field name"),
        ("int32 A=", "has no value"),
        ("Foo A=3", "must have a primitive or string type"),
        ("int32 a\nint32 a", "duplicate field `a`"),
        (
            "int32 a\n=====\nint32 b",
            "must be followed by `MSG: pkg/Type`",
        ),
        ("int32 a\n=====\n", "separator at the end"),
        ("int32[99999999999] a", "exceeds 2^32-1"),
        ("int32[0] a", "at least one element"),
    ];
    for (text, want) in bad {
        let err = Schema::parse("p/msg/T", text).expect_err(text);
        assert!(err.to_string().contains(want), "{text:?}: {err}");
    }
    assert!(matches!(
        Schema::parse("JointState", "").unwrap_err(),
        SchemaError::BadTypeName { .. }
    ));
}

#[test]
fn cycles_are_errors() {
    let text = "A a\n===\nMSG: p/A\nB b\n===\nMSG: p/B\nA[] a\n";
    let err = Schema::parse("p/msg/T", text).unwrap_err();
    assert_eq!(
        err.to_string(),
        "recursive type cycle: p/msg/A -> p/msg/B -> p/msg/A"
    );
    let own = Schema::parse("p/msg/T", "T[] children\n").unwrap_err();
    assert!(matches!(own, SchemaError::Cycle { .. }), "{own}");
}

#[test]
fn deep_nesting_is_an_error_not_a_stack_overflow() {
    let mut text = String::from("T0 x\n");
    for i in 0..10_000 {
        text += &format!("===\nMSG: p/T{i}\nT{} x\n", i + 1);
    }
    text += "===\nMSG: p/T10000\nint8 x\n";
    let err = Schema::parse("p/msg/Top", &text).unwrap_err();
    assert!(matches!(err, SchemaError::TooDeep { .. }), "{err}");
}

#[test]
fn empty_message_and_unreferenced_sections() {
    let s = parse("\n# nothing\n===\nMSG: p/Unused\nFoo garbage\n");
    assert!(s.top().fields.is_empty());
    assert_eq!(s.top().min_wire_bytes, 1);
    assert_eq!(s.types().len(), 1);
}

#[test]
fn crlf_and_tabs() {
    let s = parse("int32\ta\r\nstring b # c\r\n");
    assert_eq!(s.top().fields.len(), 2);
    assert_eq!(s.top().fields[1].name, "b");
}

fn ros1(text: &str) -> Schema {
    Schema::parse_ros1("pumatest/Top", text).unwrap_or_else(|e| panic!("parse failed: {e}"))
}

#[test]
fn ros1_primitives_byte_char_time_and_header() {
    let s = ros1(
        "byte a\nchar b\nbyte[] c\ntime t\nduration d\nHeader h\nPoint p\n\
         ===\nMSG: pumatest/Point\nfloat64 x\n===\nMSG: std_msgs/Header\nuint32 seq\ntime stamp\nstring frame_id\n",
    );
    assert_eq!(s.wire(), Wire::Ros1);
    assert_eq!(s.name(), "pumatest/msg/Top");
    let shown: Vec<String> = s
        .top()
        .fields
        .iter()
        .take(3)
        .map(|f| format!("{} {}", f.ty, f.name))
        .collect();
    assert_eq!(
        shown,
        ["int8 a", "uint8 b", "int8[] c"],
        "ROS 1 meanings of byte and char"
    );
    let nested = |name: &str| match s.top().field(name).map(|(_, f)| &f.ty.element) {
        Some(ElementType::Nested(id)) => s.get(*id),
        other => panic!("{name}: {other:?}"),
    };
    assert_eq!(nested("t").name, "builtin_interfaces/msg/Time");
    let time: Vec<String> = nested("t")
        .fields
        .iter()
        .map(|f| format!("{} {}", f.ty, f.name))
        .collect();
    assert_eq!(
        time,
        ["int32 sec", "uint32 nanosec"],
        "as rosbags reads ROS 1 time"
    );
    assert_eq!(nested("d").name, "builtin_interfaces/msg/Duration");
    assert_eq!(nested("h").name, "std_msgs/msg/Header");
    assert_eq!(nested("h").fields[0].name, "seq");
    assert_eq!(nested("p").name, "pumatest/msg/Point");
    // The ROS 1 Header is built in too, with its seq.
    let s = ros1("Header header\n");
    let h = field(&s, "std_msgs/msg/Header", "seq");
    assert_eq!(h.ty.to_string(), "uint32");
    // The same text in ROS 2 reads `byte` as an octet and has no seq.
    let s2 =
        Schema::parse("pumatest/Top", "byte a\nHeader header\n").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s2.wire(), Wire::Cdr);
    assert_eq!(s2.top().fields[0].ty.to_string(), "byte");
    assert!(s2
        .lookup("std_msgs/Header")
        .is_some_and(|id| s2.get(id).field("seq").is_none()));
}

#[test]
fn ros1_constants_and_what_ros1_does_not_have() {
    let s =
        ros1("string GREETING=hello # world\nstring Q = \"a\" # b\nint32 N=7 # seven\nuint8 x\n");
    let c: Vec<(&str, &str)> = s
        .top()
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(
        c,
        [
            ("GREETING", "hello # world"),
            ("Q", "\"a\" # b"),
            ("N", "7")
        ]
    );
    assert_eq!(s.top().fields.len(), 1);
    for (text, want) in [
        ("string<=5 s", "bounded string"),
        ("int32[<=3] v", "bounded sequence"),
        ("wstring w", "wstring is not a ROS 1 type"),
        ("float64 x 1.5", "ROS 1 fields take no default"),
    ] {
        let err = Schema::parse_ros1("p/T", text).expect_err(text);
        assert!(err.to_string().contains(want), "{text}: {err}");
    }
    // Service definitions are a ROS 2 thing: `---` stays an error in ROS 1.
    assert!(Schema::parse_ros1("p/srv/S_Event", "int8 a\n---\nint8 b\n").is_err());
    // An empty ROS 1 message takes no bytes.
    assert_eq!(ros1("# nothing\n").top().min_wire_bytes, 0);
}

fn constant(text: &str) -> Literal {
    let s = parse(text);
    match &s.top().constants[..] {
        [c] => c
            .literal
            .clone()
            .unwrap_or_else(|| panic!("{text}: no literal")),
        other => panic!("{text}: {other:?}"),
    }
}

fn default(text: &str) -> Literal {
    let s = parse(text);
    match &s.top().fields[..] {
        [f] => f
            .default_value
            .clone()
            .unwrap_or_else(|| panic!("{text}: no default")),
        other => panic!("{text}: {other:?}"),
    }
}

#[test]
fn integer_constants_as_rosidl_reads_them() {
    use Literal::Int;
    for (text, want) in [
        // `int(s)` first: C-style octal is decimal to rosidl (15 to rosbags).
        ("int32 A=017", 17),
        ("int32 A=00", 0),
        ("int32 A=0o17", 15),
        ("int32 A=0O17", 15),
        ("int32 A=-0o17", -15),
        ("int32 A=0x1F", 31),
        ("int32 A=-0x10", -16),
        ("int32 A=0b101", 5),
        ("int32 A=0B101", 5),
        ("int32 A=1_000", 1000),
        ("int32 A=0x_1f", 31),
        ("int32 A=+5", 5),
        ("int32 A = 5  # five", 5),
        ("char A=0x41", 65),
        ("byte A=255", 255),
        ("uint64 A=18446744073709551615", 18_446_744_073_709_551_615),
        ("int64 A=-9223372036854775808", -9_223_372_036_854_775_808),
    ] {
        assert_eq!(constant(text), Int(want), "{text}");
    }
}

#[test]
fn bool_float_and_string_constants() {
    use Literal::{Bool, Float, Str};
    for (text, want) in [
        ("bool A=TRUE", Bool(true)),
        ("bool A=tRuE", Bool(true)),
        ("bool A=True", Bool(true)),
        ("bool A=1", Bool(true)),
        ("bool A=FALSE", Bool(false)),
        ("bool A=fAlSe", Bool(false)),
        ("bool A=0", Bool(false)),
        ("float64 A=.5", Float(0.5)),
        ("float64 A=5.", Float(5.0)),
        ("float64 A=1_0.5", Float(10.5)),
        ("float64 A=-Infinity", Float(f64::NEG_INFINITY)),
        ("float32 A=1e39", Float(1e39)),
        ("float64 A=nan", Float(f64::NAN)),
        ("string A=", Str(String::new())),
        ("string A=  x y  ", Str("x y".into())),
        ("string A=1abc", Str("1abc".into())),
        ("string A='x'", Str("x".into())),
        ("string A=\"q\\\"x\"", Str("q\"x".into())),
        ("wstring A=w", Str("w".into())),
    ] {
        assert_eq!(constant(text), want, "{text}");
    }
}

#[test]
fn defaults_as_rosidl_reads_them() {
    use Literal::{Array, Bool, Int, Str};
    assert_eq!(default("bool a FALSE"), Bool(false));
    assert_eq!(default("bool a True"), Bool(true));
    assert_eq!(default("int32 a\t0x10"), Int(16));
    assert_eq!(
        default("int32[3] a [1, 0o2, 3]"),
        Array(vec![Int(1), Int(2), Int(3)])
    );
    assert_eq!(default("int32[] a []"), Array(vec![]));
    assert_eq!(
        default("bool[<=2] a [TRUE, 0]"),
        Array(vec![Bool(true), Bool(false)])
    );
    assert_eq!(
        default("string[] a [\"x,y\", 'z', w]"),
        Array(vec![Str("x,y".into()), Str("z".into()), Str("w".into())])
    );
    assert_eq!(
        default("string[] a ['a\\'b', \"c\"]"),
        Array(vec![Str("a'b".into()), Str("c".into())])
    );
    assert_eq!(default("string[] a [a,]"), Array(vec![Str("a".into())]));
    assert_eq!(default("string<=3 a \"abc\""), Str("abc".into()));
}

/// What rosidl refuses is an error naming the line and what is wrong with it.
#[test]
fn what_rosidl_refuses_is_an_error_naming_the_line() {
    for (text, want) in [
        (
            "int8 A=-129",
            "`-129` is not an integer in -128..=127 for int8",
        ),
        (
            "uint8 A=256",
            "`256` is not an integer in 0..=255 for uint8",
        ),
        ("uint64 A=18446744073709551616", "for uint64"),
        ("int32 A=0x", "`0x` is not an integer"),
        ("int32 A=5_", "`5_` is not an integer"),
        ("int32 A=- 5", "`- 5` is not an integer"),
        ("char A=a", "`a` is not an integer in 0..=255 for char"),
        ("char A=-1", "for char"),
        ("int32 A=٣", "is not an integer"),
        ("bool A=2", "`2` is not a bool"),
        ("bool A=yes", "`yes` is not a bool"),
        ("float64 A=0x10", "`0x10` is not a floating-point number"),
        ("float64 A=1__0", "is not a floating-point number"),
        ("int32 A=", "constant `A` has no value"),
        ("string A=\"a\"b\"", "unescaped \" inside the string"),
        ("string A='it''s'", "unescaped ' inside the string"),
        ("string<=3 A=ab", "bounded string type"),
        ("int32 a=5", "constant name `a` is not upper snake case"),
        ("int32 A_=5", "constant name `A_`"),
        ("int32 A__B=5", "constant name `A__B`"),
        (
            "time t 5",
            "only primitive and string fields take a default",
        ),
        (
            "Foo f 1\n===\nMSG: p/Foo\nint8 x",
            "only primitive and string fields",
        ),
        ("string s \"a=b\"", "a `=` in the default of field `s`"),
        ("int32 a 5 6", "`5 6` is not an integer"),
        ("int32[3] a [1, 2]", "exactly 3 elements, not 2"),
        ("int32[<=2] a [1,2,3]", "at most 2 elements, not 3"),
        ("int32[] a [1, 2,]", "element 2 of `[1, 2,]`"),
        ("int32[] a 1", "must start with `[`"),
        ("string[] a [,a]", "unexpected `,`"),
        ("string<=2[] a [abc]", "longer than its bound of 2"),
        ("string<=2 a abc", "longer than its bound of 2"),
        ("int32[<=0] a", "bound 0 in `int32[<=0]`"),
        ("string<=0 a", "bound 0 in `string<=0`"),
    ] {
        let text = format!("# line 1\n{text}\n");
        let err = Schema::parse("p/msg/T", &text).expect_err(&text);
        let shown = err.to_string();
        assert!(shown.contains(want), "{text:?}: {shown}");
        assert!(shown.contains("(line 2)"), "{text:?}: {shown}");
    }
}

#[test]
fn sizes_are_read_by_python_int_and_time_is_builtin_interfaces() {
    let s = parse("int32[1_0] a\nstring<=+3 b\nint32[03] c\ntime t\nduration[] d\n");
    let shown: Vec<String> = s.top().fields[..3]
        .iter()
        .map(|f| f.ty.to_string())
        .collect();
    assert_eq!(shown, ["int32[10]", "string<=3", "int32[3]"]);
    let nested = |i: usize| match &s.top().fields[i].ty.element {
        ElementType::Nested(id) => s.get(*id).name.clone(),
        other => panic!("{other:?}"),
    };
    assert_eq!(nested(3), "builtin_interfaces/msg/Time");
    assert_eq!(nested(4), "builtin_interfaces/msg/Duration");
    assert!(Schema::parse("p/msg/T", "int32[0x3] a\n").is_err());
    // ROS 1 texts keep genmsg's rules: no literal, lower-case names pass.
    let r = ros1("int32 lower=5\n");
    assert_eq!(r.top().constants[0].literal, None);
}

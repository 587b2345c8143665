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
    assert_eq!(top.fields[1].default.as_deref(), Some("\"a # b\""));
    assert_eq!(top.fields[2].default.as_deref(), Some("[1, 2]"));
    let c: Vec<(&str, &str)> = top
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(c, [("A", "-1"), ("B", "7"), ("S", "\"x # not a comment\"")]);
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

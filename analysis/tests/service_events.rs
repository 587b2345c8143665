//! rosbag2 service events (`ros2 bag record --services`): an MCAP written
//! by Python `mcap` with `pkg/srv/Name_Event` schemas whose text is the
//! service definition, and CDR events that rosbags serialized, printed by
//! `puma-analyze cat` exactly as rosbags reads them back, listed by `info`
//! with their type; a service text with two `---` lines is an error that
//! names the topic.

#[path = "../../tests/support/python.rs"]
mod python;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use puma_analyze::ros2msg::{ArrayKind, ElementType, Schema};
use serde_json::Value as J;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");

struct Fixture {
    _dir: tempfile::TempDir,
    mcap: PathBuf,
    expected: BTreeMap<String, J>,
}

fn fixture() -> Option<Fixture> {
    if !python::ready(&["rosbags", "mcap", "numpy"]) {
        return None;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let mcap = dir.path().join("services.mcap");
    let expected = dir.path().join("expected.json");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/service_events.py");
    let status = python::command()
        .arg(script)
        .arg(&mcap)
        .arg(&expected)
        .status()
        .expect("python runs");
    assert!(status.success(), "{script} failed");
    let text = std::fs::read_to_string(&expected).expect("expected written");
    let expected = serde_json::from_str(&text).expect("expected is JSON");
    Some(Fixture {
        _dir: dir,
        mcap,
        expected,
    })
}

fn run(args: &[&str], path: &Path) -> Output {
    std::process::Command::new(BIN)
        .args(args)
        .arg(path)
        .output()
        .expect("puma-analyze runs")
}

#[test]
fn cat_prints_rosbags_values_of_service_events() {
    let Some(fx) = fixture() else { return };
    let out = run(&["cat"], &fx.mcap);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let mut got: BTreeMap<String, Vec<J>> = BTreeMap::new();
    for line in stdout.lines() {
        let v: J = serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
        let topic = v["topic"].as_str().expect("topic").to_owned();
        let want_type = &fx.expected[&topic]["type"];
        assert_eq!(&v["type"], want_type, "{topic}");
        got.entry(topic).or_default().push(v["message"].clone());
    }
    assert_eq!(fx.expected.len(), 4, "four decodable topics");
    for (topic, want) in &fx.expected {
        let want = want["messages"].as_array().expect("messages");
        let ours = got.get(topic).map(Vec::as_slice).unwrap_or(&[]);
        assert_eq!(ours.len(), want.len(), "{topic}: message count");
        for (i, (a, b)) in ours.iter().zip(want).enumerate() {
            assert_eq!(a, b, "{topic} message {i}");
        }
    }
    // Request-only and response-only events are there.
    let events = &got["/add_two_ints/_service_event"];
    let sizes: Vec<(usize, usize)> = events
        .iter()
        .map(|e| {
            let n = |k: &str| e[k].as_array().map_or(usize::MAX, Vec::len);
            (n("request"), n("response"))
        })
        .collect();
    assert!(sizes.contains(&(1, 0)) && sizes.contains(&(0, 1)) && sizes.contains(&(1, 1)));
    // The one undecodable topic makes the result partial.
    assert_eq!(out.status.code(), Some(4));
}

#[test]
fn info_lists_service_event_topics_with_their_type() {
    let Some(fx) = fixture() else { return };
    let out = run(&["info", "--json"], &fx.mcap);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: J = serde_json::from_slice(&out.stdout).expect("info --json is JSON");
    let text = v.to_string();
    let topics = find_topics(&v).unwrap_or_else(|| panic!("no topic list in {text}"));
    let type_of = |t: &str| {
        topics
            .iter()
            .find(|x| x["topic"] == t)
            .map(|x| x["type"].clone())
    };
    assert_eq!(
        type_of("/add_two_ints/_service_event"),
        Some(J::from("example_interfaces/srv/AddTwoInts_Event"))
    );
    assert_eq!(
        type_of("/set_pose/_service_event"),
        Some(J::from("pumatest_srv/srv/SetPose_Event"))
    );
    let count = topics
        .iter()
        .find(|x| x["topic"] == "/add_two_ints/_service_event")
        .map(|x| x["count"].clone());
    assert_eq!(count, Some(J::from(12)));
}

/// The array of `{topic, type, ...}` objects in `info --json`.
fn find_topics(v: &J) -> Option<&Vec<J>> {
    match v {
        J::Array(a)
            if a.iter()
                .any(|x| x.get("topic").is_some() && x.get("type").is_some()) =>
        {
            Some(a)
        }
        J::Array(a) => a.iter().find_map(find_topics),
        J::Object(o) => o.values().find_map(find_topics),
        _ => None,
    }
}

#[test]
fn two_separators_are_an_error_naming_the_topic() {
    let Some(fx) = fixture() else { return };
    let out = run(&["cat", "--topic", "/bad/_service_event"], &fx.mcap);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.stdout.is_empty());
    assert!(
        stderr.contains("topic `/bad/_service_event`")
            && stderr.contains("a second `---` (the first is on line 2)")
            && stderr.contains("line 4"),
        "{stderr}"
    );
    assert_eq!(out.status.code(), Some(4), "{stderr}");
}

#[test]
fn event_type_is_built_as_ros2_defines_it() {
    // No Python needed: the structure the parser builds from a .srv text.
    let s = Schema::parse(
        "example_interfaces/srv/AddTwoInts_Event",
        "int64 a\nint64 b\n---\nint64 sum\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let top = s.top();
    assert_eq!(top.name, "example_interfaces/srv/AddTwoInts_Event");
    let names: Vec<&str> = top.fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["info", "request", "response"]);
    let nested = |i: usize| match &top.fields[i].ty.element {
        ElementType::Nested(id) => s.get(*id),
        other => panic!("{other:?}"),
    };
    assert_eq!(nested(0).name, "service_msgs/msg/ServiceEventInfo");
    let info: Vec<String> = nested(0)
        .fields
        .iter()
        .map(|f| format!("{} {}", f.ty, f.name))
        .collect();
    assert_eq!(
        info,
        [
            "uint8 event_type",
            "<type 0> stamp",
            "char[16] client_gid",
            "int64 sequence_number"
        ]
    );
    let consts: Vec<(&str, &str)> = nested(0)
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(
        consts,
        [
            ("REQUEST_SENT", "0"),
            ("REQUEST_RECEIVED", "1"),
            ("RESPONSE_SENT", "2"),
            ("RESPONSE_RECEIVED", "3")
        ]
    );
    assert_eq!(nested(1).name, "example_interfaces/srv/AddTwoInts_Request");
    assert_eq!(top.fields[1].ty.array, ArrayKind::Bounded(1));
    assert_eq!(nested(2).name, "example_interfaces/srv/AddTwoInts_Response");
    assert_eq!(nested(2).fields[0].name, "sum");
    // The parts under their own names.
    for (name, field) in [("AddTwoInts_Request", "b"), ("AddTwoInts_Response", "sum")] {
        let s = Schema::parse(
            &format!("example_interfaces/srv/{name}"),
            "int64 a\nint64 b\n---\nint64 sum\n",
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(s.top().field(field).is_some(), "{name}");
        assert_eq!(s.top().fields.len(), if field == "b" { 2 } else { 1 });
    }
    // `---` in a message definition stays an error.
    let err = Schema::parse("p/msg/T", "int64 a\n---\nint64 b\n").unwrap_err();
    assert!(
        err.to_string().contains("`---` in a message definition"),
        "{err}"
    );
}

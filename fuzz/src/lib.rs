//! Fuzz entry points for puma-analyze's readers of untrusted bytes: ros2msg
//! schema text, CDR messages, MCAP files, ROS 1 bags and rosbag2 sqlite3
//! databases (from robots that crashed, disks that filled up, tools that
//! wrote them wrong).
//!
//! Each function takes one arbitrary input and panics only when the code
//! under test misbehaves: a panic inside puma-analyze, or a broken
//! invariant checked here (a schema that does not survive being written
//! back as text, a message that `cdr::decode` accepts but
//! `cdr::Extractor` reads differently, a recovered file that does not read
//! back whole). Errors returned for bad input are the expected outcome.
//!
//! The libFuzzer targets in `fuzz_targets/` call these, and
//! `analysis/tests/fuzz_regressions.rs` includes this file (`#[path]`) to
//! run the committed seeds and the minimized crashes through the same code
//! in CI, without libFuzzer.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::OnceLock;

use puma_analyze::cdr::{self, Extracted, Extractor, SlotKind, Value};
use puma_analyze::ingest::{self, Decoders, Log, MessageFilter, ReadOptions, RecoverOptions};
use puma_analyze::ros2msg::{ArrayKind, ElementType, FieldType, Schema};
use puma_analyze::runlog::{analyze_log, AnalyzeOptions};

/// The schemas of `cdr_decode`, parsed once; the first input byte picks
/// one (modulo the count). Texts from `fuzz/gen_seeds.py` (ROS 2 Jazzy as
/// rosbag2 stores them, plus a made-up type with fixed and bounded arrays
/// and bounded strings).
pub const SCHEMAS: &[(&str, &str)] = &[
    (
        "sensor_msgs/msg/JointState",
        include_str!("../schemas/JointState.msg"),
    ),
    (
        "tf2_msgs/msg/TFMessage",
        include_str!("../schemas/TFMessage.msg"),
    ),
    (
        "trajectory_msgs/msg/JointTrajectory",
        include_str!("../schemas/JointTrajectory.msg"),
    ),
    (
        "control_msgs/msg/JointTrajectoryControllerState",
        include_str!("../schemas/JointTrajectoryControllerState.msg"),
    ),
    (
        "pumatest/msg/Kitchen",
        include_str!("../schemas/Kitchen.msg"),
    ),
];

/// Extractor paths per schema of [`SCHEMAS`]: what the metrics feeds read,
/// plus indexed and nested picks.
const PATHS: &[&[&str]] = &[
    &[
        "header.stamp.sec",
        "header.stamp.nanosec",
        "header.frame_id",
        "name",
        "position",
        "velocity[1]",
        "effort[*]",
    ],
    &[
        "transforms.header.stamp.sec",
        "transforms[*].child_frame_id",
        "transforms[0].transform.translation.x",
        "transforms.transform.rotation.w",
    ],
    &[
        "header.stamp.nanosec",
        "joint_names[2]",
        "points.positions",
        "points[1].velocities[0]",
        "points.time_from_start.sec",
    ],
    &[
        "header.frame_id",
        "joint_names",
        "reference.positions",
        "feedback.velocities[2]",
        "error.positions",
        "output.effort",
        "multi_dof_reference.transforms.translation.y",
        "multi_dof_output.time_from_start.nanosec",
    ],
    &[
        "flag",
        "i8",
        "u64",
        "f32",
        "short_s",
        "fixed_short_strings[1]",
        "bounded_short_strings",
        "bools[2]",
        "fixed_bytes",
        "bounded_bytes[5]",
        "after_bytes",
        "f64s",
        "p.y",
        "vectors[1].z",
        "times.sec",
        "header.frame_id",
        "points[*].x",
    ],
];

/// `ros2msg_parse`: the input is `TYPE_NAME \n TEXT` (lossy UTF-8).
///
/// A schema that parses must be consistent (every nested type resolved,
/// dependencies before their users, unique field names) and must parse to
/// the same types when written back as canonical text.
pub fn ros2msg_parse(data: &[u8]) {
    let (name, text) = split_once(data, b'\n');
    let name = String::from_utf8_lossy(name);
    let text = String::from_utf8_lossy(text);
    let Ok(schema) = Schema::parse(&name, &text) else {
        return;
    };
    check_schema(&schema);
    let again = Schema::parse(schema.name(), &canonical_text(&schema))
        .unwrap_or_else(|e| panic!("canonical text of {} does not parse: {e}", schema.name()));
    assert_eq!(
        describe(&schema),
        describe(&again),
        "schema changed when written back as text"
    );
}

/// `cdr_decode`: the first byte picks one of [`SCHEMAS`], the rest is a
/// CDR message (encapsulation header included).
pub fn cdr_decode(data: &[u8]) {
    let Some((&pick, msg)) = data.split_first() else {
        return;
    };
    let fixtures = fixtures();
    let (schema, extractor) = &fixtures[usize::from(pick) % fixtures.len()];
    check_message(schema, extractor, msg);
}

/// `cdr_schema`: the input is `TYPE_NAME \n TEXT \0 MESSAGE`: a schema
/// parsed from the input, then a message decoded with it and read by an
/// extractor over (up to 16 of) its leaf fields.
pub fn cdr_schema(data: &[u8]) {
    let (head, msg) = split_once(data, 0);
    let (name, text) = split_once(head, b'\n');
    let Ok(schema) = Schema::parse(
        &String::from_utf8_lossy(name),
        &String::from_utf8_lossy(text),
    ) else {
        return;
    };
    let mut paths = Vec::new();
    leaf_paths(&schema, schema.top_id(), String::new(), 0, &mut paths);
    let extractor = Extractor::new(&schema, &paths)
        .unwrap_or_else(|e| panic!("leaf paths {paths:?} of {} rejected: {e}", schema.name()));
    check_message(&schema, &extractor, msg);
}

/// `ingest`: the input as an MCAP file: what `puma-analyze info` does
/// (open, summary report, every message streamed and decoded), what
/// `analyze` does (one analysis pass, its JSON), and `recover` into a
/// second file, which must read back whole.
pub fn ingest(data: &[u8]) {
    let dir = scratch_dir();
    let input = dir.join("input.mcap");
    let output = dir.join("recovered.mcap");
    std::fs::write(&input, data).expect("writing the scratch input");
    if let Ok(log) = Log::open_with(&input, &read_options()) {
        let _ = serde_json::to_vec(&puma_analyze::commands::info::report(&log));
        read_all(&log);
        if let Ok((report, _)) = analyze_log(&log, &AnalyzeOptions::default()) {
            let _ = serde_json::to_vec(&report);
        }
        let series = AnalyzeOptions {
            series_columns: Some(64),
            ..AnalyzeOptions::default()
        };
        let _ = analyze_log(&log, &series);
    }
    match ingest::recover(&input, &output, &RecoverOptions::new().force(true)) {
        Ok(report) => {
            let log = Log::open_with(&output, &read_options())
                .unwrap_or_else(|e| panic!("recovered file does not open: {e} ({report:?})"));
            assert!(!log.is_partial(), "recovered file is partial: {report:?}");
            assert_eq!(read_all(&log), report.messages, "recovered message count");
        }
        Err(_) => {}
    }
}

/// How the entry points read: no read-ahead thread, so that every
/// allocation happens on the calling thread, where
/// `analysis/tests/fuzz_regressions.rs` checks the largest one (libFuzzer's
/// `-malloc_limit_mb` sees the whole process either way).
fn read_options() -> ReadOptions {
    ReadOptions::new().read_ahead(0)
}

/// `ingest_ros1`: the input is a ROS 1 bag after its `#ROSBAG V2.0\n`
/// line (added here, so that every input reaches the ROS 1 reader).
pub fn ingest_ros1(data: &[u8]) {
    let mut bag = b"#ROSBAG V2.0\n".to_vec();
    bag.extend_from_slice(data);
    ingest_as(&bag, "input.bag");
}

/// `ingest_sqlite3`: the input is a rosbag2 `.db3` file after the SQLite
/// magic (`SQLite format 3\0`, added here). Seeds are rosbags-written bags.
pub fn ingest_sqlite3(data: &[u8]) {
    let mut db = b"SQLite format 3\0".to_vec();
    db.extend_from_slice(data);
    ingest_as(&db, "input.db3");
}

/// A non-MCAP log: info, every message decoded, analyze, and `convert`,
/// whose output must read back whole with every message converted.
fn ingest_as(bytes: &[u8], name: &str) {
    let dir = scratch_dir();
    let input = dir.join(name);
    let output = dir.join("converted.mcap");
    std::fs::write(&input, bytes).expect("writing the scratch input");
    let Ok(log) = Log::open_with(&input, &read_options()) else {
        return;
    };
    let _ = serde_json::to_vec(&puma_analyze::commands::info::report(&log));
    let read = read_all(&log);
    if let Ok((report, _)) = analyze_log(&log, &AnalyzeOptions::default()) {
        let _ = serde_json::to_vec(&report);
    }
    drop(log);
    let opts = puma_analyze::convert::ConvertOptions {
        force: true,
        topics: Vec::new(),
        read: read_options(),
    };
    if let Ok(report) = puma_analyze::convert::convert(&input, &output, &opts) {
        let log = Log::open_with(&output, &read_options())
            .unwrap_or_else(|e| panic!("converted file does not open: {e} ({report:?})"));
        assert!(!log.is_partial(), "converted file is partial: {report:?}");
        let back = read_all(&log);
        assert_eq!(back, report.messages, "converted message count");
        if report.skipped_topics.is_empty() {
            assert_eq!(back, read, "convert wrote other messages than a read gives");
        }
    }
}

/// Stream and decode every message of `log`; returns how many were read.
fn read_all(log: &Log) -> u64 {
    let mut decoders = Decoders::new();
    let mut count = 0;
    let Ok(mut messages) = log.messages(&MessageFilter::new()) else {
        return 0;
    };
    while let Some(m) = messages.next() {
        let Ok(m) = m else { continue };
        count += 1;
        if let Ok(Some(value)) = decoders.decode(m.channel, m.log_time_ns, m.data) {
            let _ = serde_json::to_vec(&value.to_json());
        }
    }
    let _ = decoders.take_issues();
    let _ = messages.stats();
    count
}

/// One scratch directory per thread, reused by every input of that thread:
/// libFuzzer runs one input at a time, but the regression tests run the
/// entry points on parallel threads, which must not share the files.
fn scratch_dir() -> PathBuf {
    thread_local! {
        static DIR: tempfile::TempDir = tempfile::tempdir().expect("creating a scratch dir");
    }
    DIR.with(|d| d.path().to_owned())
}

fn fixtures() -> &'static [(Schema, Extractor)] {
    static FIXTURES: OnceLock<Vec<(Schema, Extractor)>> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        SCHEMAS
            .iter()
            .zip(PATHS)
            .map(|(&(name, text), paths)| {
                let schema = Schema::parse(name, text).unwrap_or_else(|e| panic!("{name}: {e}"));
                let extractor =
                    Extractor::new(&schema, paths).unwrap_or_else(|e| panic!("{name}: {e}"));
                (schema, extractor)
            })
            .collect()
    })
}

fn split_once(data: &[u8], sep: u8) -> (&[u8], &[u8]) {
    match data.iter().position(|&b| b == sep) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (data, &[]),
    }
}

// ---------------------------------------------------------------------------
// Schemas.

fn check_schema(schema: &Schema) {
    assert_eq!(schema.lookup(schema.name()), Some(schema.top_id()));
    for (i, ty) in schema.types().iter().enumerate() {
        let mut names: Vec<&str> = ty.fields.iter().map(|f| f.name.as_str()).collect();
        names.sort_unstable();
        assert!(
            names.windows(2).all(|w| w[0] != w[1]),
            "duplicate field in {}",
            ty.name
        );
        for f in &ty.fields {
            let _ = f.ty.to_string();
            if let ElementType::Nested(id) = f.ty.element {
                assert!(
                    id.index() < i,
                    "{} uses {}, which comes after it",
                    ty.name,
                    schema.get(id).name
                );
            }
        }
    }
}

fn type_text(schema: &Schema, ty: &FieldType) -> String {
    let mut s = match &ty.element {
        ElementType::Primitive(p) => p.name().to_owned(),
        ElementType::String { max_len: None } => "string".to_owned(),
        ElementType::String { max_len: Some(n) } => format!("string<={n}"),
        ElementType::WString { max_len: None } => "wstring".to_owned(),
        ElementType::WString { max_len: Some(n) } => format!("wstring<={n}"),
        ElementType::Nested(id) => schema.get(*id).name.clone(),
    };
    match ty.array {
        ArrayKind::Single => {}
        ArrayKind::Fixed(n) => write!(s, "[{n}]").unwrap(),
        ArrayKind::Bounded(n) => write!(s, "[<={n}]").unwrap(),
        ArrayKind::Unbounded => s.push_str("[]"),
    }
    s
}

/// The schema as rosbag2 would store it: the top type, then one `MSG:`
/// section per other type, full names everywhere.
fn canonical_text(schema: &Schema) -> String {
    let mut out = String::new();
    let top = schema.top_id().index();
    let order = std::iter::once(top).chain((0..schema.types().len()).filter(|&i| i != top));
    for (k, i) in order.enumerate() {
        let ty = &schema.types()[i];
        if k > 0 {
            writeln!(out, "{}\nMSG: {}", "=".repeat(80), ty.name).unwrap();
        }
        for c in &ty.constants {
            writeln!(out, "{} {}={}", type_text(schema, &c.ty), c.name, c.value).unwrap();
        }
        for f in &ty.fields {
            match &f.default {
                Some(d) => writeln!(out, "{} {} {d}", type_text(schema, &f.ty), f.name).unwrap(),
                None => writeln!(out, "{} {}", type_text(schema, &f.ty), f.name).unwrap(),
            }
        }
    }
    out
}

/// Every type by name with its fields and constants, ids replaced by names.
fn describe(schema: &Schema) -> Vec<String> {
    let mut d: Vec<String> = schema
        .types()
        .iter()
        .map(|ty| {
            let mut s = ty.name.clone();
            for c in &ty.constants {
                write!(
                    s,
                    "; const {} {}={}",
                    type_text(schema, &c.ty),
                    c.name,
                    c.value
                )
                .unwrap();
            }
            for f in &ty.fields {
                write!(
                    s,
                    "; {} {} {:?}",
                    type_text(schema, &f.ty),
                    f.name,
                    f.default
                )
                .unwrap();
            }
            s
        })
        .collect();
    d.sort();
    d.insert(0, schema.name().to_owned());
    d
}

/// Up to 16 extractor paths to the primitive and string leaves under type
/// `id`, three levels deep at most; arrays alternately whole and `[0]`.
fn leaf_paths(
    schema: &Schema,
    id: puma_analyze::ros2msg::TypeId,
    prefix: String,
    depth: usize,
    out: &mut Vec<String>,
) {
    for f in &schema.get(id).fields {
        if out.len() >= 16 {
            return;
        }
        let can_index = match f.ty.array {
            ArrayKind::Single => false,
            ArrayKind::Fixed(n) | ArrayKind::Bounded(n) => n > 0,
            ArrayKind::Unbounded => true,
        };
        let seg = if can_index && out.len() % 2 == 1 {
            format!("{prefix}{}[0]", f.name)
        } else {
            format!("{prefix}{}", f.name)
        };
        match f.ty.element {
            ElementType::WString { .. } => {}
            ElementType::Nested(inner) if depth < 3 => {
                leaf_paths(schema, inner, format!("{seg}."), depth + 1, out)
            }
            ElementType::Nested(_) => {}
            _ => out.push(seg),
        }
    }
}

// ---------------------------------------------------------------------------
// Messages.

/// Decode `msg` both ways. Both must return (errors are fine); when
/// `decode` accepts it, the extractor must accept it too and find the same
/// values.
/// Every slot's numbers (as bits) and strings, or the error.
fn extraction(
    extractor: &Extractor,
    msg: &[u8],
    out: &mut Extracted,
) -> Result<Vec<(Vec<u64>, Vec<String>)>, String> {
    extractor.extract(msg, out).map_err(|e| e.to_string())?;
    Ok((0..extractor.paths().len())
        .map(|k| {
            (
                out.numbers(k).iter().map(|x| x.to_bits()).collect(),
                out.strings(k, msg).map(|s| s.into_owned()).collect(),
            )
        })
        .collect())
}

/// The calls a [`cdr::visit`] made (floats as bits).
#[derive(Debug, Default, PartialEq)]
struct Calls(Vec<String>);

impl cdr::Visitor for Calls {
    fn prim(&mut self, v: cdr::Scalar) {
        self.0.push(match v {
            cdr::Scalar::F64(f) => format!("f{}", f.to_bits()),
            other => format!("{other:?}"),
        });
    }
    fn text(&mut self, field: &puma_analyze::ros2msg::Field, s: &str) {
        self.0.push(format!("{}={s}", field.name));
    }
    fn bytes(&mut self, len: usize) {
        self.0.push(format!("bytes {len}"));
    }
    fn seq(&mut self, len: usize) {
        self.0.push(format!("seq {len}"));
    }
}

/// `msg` visited with `plan` (kept across calls), or afresh.
fn visited(
    schema: &Schema,
    msg: &[u8],
    plan: Option<&mut cdr::VisitPlan>,
) -> Result<Calls, String> {
    let mut calls = Calls::default();
    match plan {
        Some(plan) => cdr::visit_planned(schema, 1, msg, &mut calls, plan),
        None => cdr::visit(schema, msg, &mut calls),
    }
    .map_err(|e| e.to_string())?;
    Ok(calls)
}

/// The layout an [`Extracted`] and a [`cdr::VisitPlan`] keep after a walk,
/// used for `msg` again and for `msg` with one byte changed: the same as
/// walking afresh.
fn check_plan(schema: &Schema, extractor: &Extractor, msg: &[u8]) {
    let mut plan = cdr::VisitPlan::default();
    let walked = visited(schema, msg, None);
    assert_eq!(
        visited(schema, msg, Some(&mut plan)),
        walked,
        "visit_planned, first"
    );
    assert_eq!(
        visited(schema, msg, Some(&mut plan)),
        walked,
        "visit_planned, from its plan"
    );
    let mut kept = Extracted::new();
    let first = extraction(extractor, msg, &mut kept);
    assert_eq!(
        extraction(extractor, msg, &mut kept),
        first,
        "the same message read from its plan"
    );
    if msg.is_empty() {
        return;
    }
    let at = usize::from(msg[msg.len() - 1]) * 31 % msg.len();
    let mut changed = msg.to_vec();
    changed[at] ^= 0x01;
    let _ = extraction(extractor, msg, &mut kept);
    assert_eq!(
        extraction(extractor, &changed, &mut kept),
        extraction(extractor, &changed, &mut Extracted::new()),
        "byte {at} changed after a plan of the message"
    );
    assert_eq!(
        visited(schema, &changed, Some(&mut plan)),
        visited(schema, &changed, None),
        "visit: byte {at} changed after a plan of the message"
    );
}

fn check_message(schema: &Schema, extractor: &Extractor, msg: &[u8]) {
    check_plan(schema, extractor, msg);
    let decoded = cdr::decode(schema, msg);
    let mut out = Extracted::new();
    let extracted = extractor.extract(msg, &mut out);
    let mut scalars = vec![0.0; extractor.paths().len()];
    let scalars_ok = extractor.extract_scalars(msg, &mut scalars);
    let Ok(value) = decoded else { return };
    let _ = serde_json::to_vec(&value);
    let _ = value.to_json();
    if let Err(e) = extracted {
        panic!("decode accepts the message, extract fails: {e}");
    }
    assert!(
        scalars_ok.is_ok(),
        "decode accepts the message, extract_scalars fails"
    );
    for (slot, path) in extractor.paths().iter().enumerate() {
        let mut nums = Vec::new();
        let mut strs = Vec::new();
        collect(&value, &segments(path), &mut nums, &mut strs);
        match extractor.slot_kinds()[slot] {
            SlotKind::Numeric => {
                let got = out.numbers(slot);
                assert!(
                    got.len() == nums.len() && got.iter().zip(&nums).all(|(a, b)| same(*a, *b)),
                    "`{path}`: extract {got:?}, decode {nums:?}"
                );
                let last = nums.last().copied().unwrap_or(f64::NAN);
                assert!(
                    same(scalars[slot], last),
                    "`{path}`: extract_scalars {}, decode {last}",
                    scalars[slot]
                );
            }
            SlotKind::Text => {
                let got: Vec<String> = out.strings(slot, msg).map(|s| s.into_owned()).collect();
                assert_eq!(got, strs, "`{path}`: extract vs decode");
                assert!(
                    scalars[slot].is_nan(),
                    "`{path}`: text slot has scalar {}",
                    scalars[slot]
                );
            }
        }
    }
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// `a.b[2].c[*]` -> `[("a", None), ("b", Some(Some(2))), ("c", Some(None))]`.
fn segments(path: &str) -> Vec<(&str, Option<Option<usize>>)> {
    path.split('.')
        .map(|seg| match seg.split_once('[') {
            None => (seg, None),
            Some((name, rest)) => {
                let inner = rest.trim_end_matches(']');
                (name, Some(inner.parse().ok()))
            }
        })
        .collect()
}

/// What an extractor path should yield, read from the decoded value.
fn collect(
    v: &Value,
    segs: &[(&str, Option<Option<usize>>)],
    nums: &mut Vec<f64>,
    strs: &mut Vec<String>,
) {
    let Some((&(name, pick), rest)) = segs.split_first() else {
        if let Some(s) = v.as_str() {
            strs.push(s.to_owned());
        } else if let Some(x) = v.as_f64() {
            nums.push(x);
        }
        return;
    };
    let Some(field) = v.get(name) else { return };
    let at = pick.flatten();
    let takes = |i: usize| at.is_none_or(|k| k == i);
    match field {
        Value::Array(items) => {
            for (_, item) in items.iter().enumerate().filter(|&(i, _)| takes(i)) {
                collect(item, rest, nums, strs);
            }
        }
        Value::Bytes(bytes) => nums.extend(
            bytes
                .iter()
                .enumerate()
                .filter(|&(i, _)| takes(i))
                .map(|(_, &b)| f64::from(b)),
        ),
        other => collect(other, rest, nums, strs),
    }
}

//! A robot description over the 16 MiB limit is refused by its size before
//! its bytes are read: `analyze` warns naming `/robot_description` and the
//! limit (exit 4) in MCAP (chunked and not), ROS 1 and sqlite3, and the
//! stream hands the message out without its data (`Message::withheld`,
//! counted in `StreamStats::withheld`). That the bytes are not copied is
//! measured with this binary's allocator: the most bytes live at once while
//! the description is streamed, which a copy of it would raise by its size.
//!
//! The ROS 1 bag is written by Python rosbags (tests/py/big_description.py),
//! under `tests/support/python.rs`.

#[path = "../../tests/support/python.rs"]
mod python;

#[path = "../../tests/support/cli.rs"]
mod cli;

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use puma_analyze::ingest::{Log, MessageFilter};
use pumalab::ros2::cdr::CdrWriter;
use pumalab::ros2::sensor_msgs::JointState;
use pumalab::ros2::std_msgs::Header;

/// Bytes allocated and not yet freed, and the most of them since the last
/// [`reset_peak`], over every thread (the readers' workers included).
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = System.alloc(l);
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l);
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        let q = System.realloc(p, l, new);
        if !q.is_null() {
            if new >= l.size() {
                let now = LIVE.fetch_add(new - l.size(), Ordering::Relaxed) + new - l.size();
                PEAK.fetch_max(now, Ordering::Relaxed);
            } else {
                LIVE.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// One measurement at a time (the tests of this binary run in parallel).
static MEASURE: Mutex<()> = Mutex::new(());

fn reset_peak() -> usize {
    let now = LIVE.load(Ordering::Relaxed);
    PEAK.store(now, Ordering::Relaxed);
    now
}

/// The limit of `chain::urdf` (16 MiB) and the description: 17 MiB of text.
const LIMIT: u64 = 16 << 20;
const TEXT_BYTES: usize = 17 << 20;
const CAP: u64 = LIMIT + 64;
const T0: u64 = 1_700_000_000_000_000_000;

fn description() -> Vec<u8> {
    let mut w = CdrWriter::new();
    w.write_string(&format!("<{}", "x".repeat(TEXT_BYTES - 1)));
    w.finish().expect("cdr").to_vec()
}

fn joint_state(i: u64) -> Vec<u8> {
    let t = T0 + i * 10_000_000;
    let msg = JointState {
        header: Header::new(t, ""),
        name: ["j1", "j2", "j3"].map(String::from).to_vec(),
        position: (0..3).map(|k| (k as f64 + i as f64 * 1e-2).sin()).collect(),
        velocity: vec![0.1; 3],
        effort: vec![0.0; 3],
    };
    CdrWriter::new().encode(&msg).expect("cdr").to_vec()
}

const STRING: &str = "string data\n";
const JOINT_STATE: &str = "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

fn mcap(path: &Path, chunked: bool) {
    let opts = mcap::WriteOptions::new().profile("ros2");
    let opts = if chunked {
        opts
    } else {
        opts.use_chunks(false)
    };
    let mut w = opts.create(Cursor::new(Vec::new())).expect("writer");
    let s = w
        .add_schema("std_msgs/msg/String", "ros2msg", STRING.as_bytes())
        .expect("schema");
    let d = w
        .add_channel(s, "/robot_description", "cdr", &BTreeMap::new())
        .expect("channel");
    let s = w
        .add_schema(
            "sensor_msgs/msg/JointState",
            "ros2msg",
            JOINT_STATE.as_bytes(),
        )
        .expect("schema");
    let j = w
        .add_channel(s, "/joint_states", "cdr", &BTreeMap::new())
        .expect("channel");
    let header = |channel_id, t| mcap::records::MessageHeader {
        channel_id,
        sequence: 0,
        log_time: t,
        publish_time: t,
    };
    w.write_to_known_channel(&header(d, T0), &description())
        .expect("description");
    for i in 0..100 {
        w.write_to_known_channel(&header(j, T0 + i * 10_000_000), &joint_state(i))
            .expect("joint state");
    }
    w.finish().expect("finish");
    std::fs::write(path, w.into_inner().into_inner()).expect("write");
}

fn sqlite(path: &Path) {
    let c = rusqlite::Connection::open(path).expect("db");
    c.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO topics VALUES (1, '/robot_description', 'std_msgs/msg/String', 'cdr', '');
         INSERT INTO topics VALUES (2, '/joint_states', 'sensor_msgs/msg/JointState', 'cdr', '');",
    )
    .expect("tables");
    let insert = "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?)";
    c.execute(insert, rusqlite::params![T0 as i64, 1, description()])
        .expect("description");
    for i in 0..100u64 {
        let t = (T0 + i * 10_000_000) as i64;
        c.execute(insert, rusqlite::params![t, 2, joint_state(i)])
            .expect("joint state");
    }
}

fn ros1(path: &Path) -> bool {
    if !python::ready(&["rosbags", "numpy"]) {
        return false;
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/big_description.py");
    let status = python::command()
        .arg(script)
        .arg(path)
        .arg(TEXT_BYTES.to_string())
        .status()
        .expect("python runs");
    assert!(status.success(), "{script} failed");
    true
}

/// A log with the description: its format, path, whether the description
/// is read from a chunk, and the description's size (bytes).
struct Fixture {
    name: &'static str,
    path: PathBuf,
    in_chunk: bool,
    size: u64,
}

fn logs(dir: &Path) -> Vec<Fixture> {
    let mut out = Vec::new();
    let cdr = description().len() as u64;
    let mut add = |name, file: &str, in_chunk, size, make: &dyn Fn(&Path) -> bool| {
        let path = dir.join(file);
        if make(&path) {
            out.push(Fixture {
                name,
                path,
                in_chunk,
                size,
            });
        }
    };
    add("mcap chunked", "chunked.mcap", true, cdr, &|p| {
        mcap(p, true);
        true
    });
    add("mcap unchunked", "unchunked.mcap", false, cdr, &|p| {
        mcap(p, false);
        true
    });
    add("sqlite3", "bag.db3", false, cdr, &|p| {
        sqlite(p);
        true
    });
    // ROS 1: a length and the text, no CDR header, no NUL.
    add("ros1", "bag.bag", true, TEXT_BYTES as u64 + 4, &ros1);
    out
}

#[test]
fn an_oversize_description_is_refused_naming_topic_and_limit() {
    let dir = tempfile::tempdir().expect("tempdir");
    for Fixture {
        name, path, size, ..
    } in logs(dir.path())
    {
        let out = cli::run(&["analyze", "--json", path.to_str().expect("utf-8")]);
        assert_eq!(out.code, 4, "{name}: {}", out.stderr);
        let all = format!("{}{}", out.stdout, out.stderr);
        let want = format!(
            "/robot_description: the latest robot description (log time {T0} ns) is {size} bytes, more than the {LIMIT} read"
        );
        assert!(all.contains(&want), "{name}: {all}");
        // The joints are analyzed all the same.
        assert!(all.contains("\"j3\""), "{name}: {all}");
    }
}

#[test]
fn an_oversize_description_is_handed_out_without_its_bytes() {
    let dir = tempfile::tempdir().expect("tempdir");
    for Fixture {
        name,
        path,
        in_chunk,
        size,
    } in logs(dir.path())
    {
        let log = Log::open(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let measure = |filter: MessageFilter| {
            let _one = MEASURE.lock().unwrap_or_else(|e| e.into_inner());
            let base = reset_peak();
            let mut m = log.messages(&filter).expect("messages");
            let mut seen = Vec::new();
            while let Some(x) = m.next() {
                let x = x.expect("message");
                seen.push((x.size, x.data.len(), x.withheld()));
            }
            assert!(m.take_issues().is_empty(), "{name}");
            let stats = m.stats();
            drop(m);
            (
                seen,
                stats,
                PEAK.load(Ordering::Relaxed).saturating_sub(base),
            )
        };
        let topic = MessageFilter::new().topic("/robot_description");
        let (seen, stats, peak) = measure(topic.clone().max_data_bytes(CAP));
        assert_eq!(seen, [(size, 0, true)], "{name}");
        assert_eq!((stats.withheld, stats.withheld_bytes), (1, size), "{name}");
        // Without a cap the same message comes whole (and the measurement
        // sees a copy where the format makes one).
        let (seen, stats, whole_peak) = measure(topic.clone());
        assert_eq!(seen, [(size, size as usize, false)], "{name}");
        assert_eq!(stats.withheld, 0, "{name}");
        if in_chunk {
            // The chunk is decompressed either way (its size live at once,
            // with its compressed bytes); a copy would add the size again.
            assert!(peak < size as usize * 3 / 2, "{name}: {peak} bytes live");
        } else {
            assert!(peak < 1 << 20, "{name}: {peak} bytes live while streaming");
            assert!(whole_peak >= size as usize, "{name}: {whole_peak}");
        }
        // Smaller messages pass the cap untouched.
        let (seen, stats, _) = measure(
            MessageFilter::new()
                .topic("/joint_states")
                .max_data_bytes(CAP),
        );
        assert_eq!(seen.len(), 100, "{name}");
        assert!(seen.iter().all(|&(s, n, w)| s == n as u64 && !w), "{name}");
        assert_eq!(stats.withheld, 0, "{name}");
    }
}

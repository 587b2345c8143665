//! Bags from robots that crashed, disks that filled up and tools that wrote
//! them wrong: one table ([`CASES`]), one row per kind of damage, each with
//! how the input is made (from a real recording of `proj1`, made here with
//! `pumalab::record`, or with the mcap crate's writer and a few patched
//! bytes), the commands run on it, and what each must do: the exact exit
//! status, the words on stderr that say what is wrong and where (file,
//! offset, topic), and for `analyze --json` what the result must hold.
//!
//! The table is the documentation: every row says why it matters. Nothing
//! may panic (status 101) or die of a signal, and no readable data may be
//! dropped without a word. All rows run and every failure is listed at the
//! end; `--nocapture` prints the outcome of each command.
//!
//! `BROKEN_INPUTS_KEEP=1` keeps the inputs (the path is printed).
//!
//! What `tests/ingest.rs` already covers in depth is not repeated: `recover`
//! at every cut, random damage through the library, `cat` on corrupt chunks
//! of the mcap writer's fixtures. ROS 1 bags and rosbag2 sqlite3 databases
//! have rows here too (written in this file: a bag of `std_msgs/String`
//! with [`ros1_bag`], the real recording's messages as a `.db3` with
//! [`db3_of`]), and deeper tables beside their readers' tests, with the
//! same rules: ROS 1 in `tests/ros1.rs` against rosbags (cut at every byte,
//! corrupt bz2/lz4/uncompressed chunks, a lying header length, damaged
//! connections, no index) and sqlite3 in `tests/sqlite.rs` (cut databases,
//! a locked database, a read-only file, WAL files).

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Mutex;

use mcap::records::{op, MessageHeader, Record};
use mcap::{Attachment, WriteOptions};
use pumalab::record::{record_to_path, RecordOptions, Recorder};
use pumalab::scenario::Scenario;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_puma-analyze");
/// Simulation time 0 of every recording, ns.
const T0: u64 = 1_700_000_000_000_000_000;
/// The scenario recorded, and its `--set`.
const SCENARIO: &str = "proj1";
const DURATION: &str = "duration=0.3";
/// Chunks small enough that the 0.3 s recording has a dozen of them.
const CHUNK_BYTES: u64 = 32 << 10;

const ACTUAL: &str = "/joint_actual";
const REFERENCE: &str = "/joint_reference";

// ---------------------------------------------------------------------------
// The table.

/// One kind of broken input.
struct Case {
    /// Names the row in failures and in the printed outcomes.
    name: &'static str,
    /// Writes the input file(s) into the directory; returns them with the
    /// values the expectations name (`{name}` in args and needles).
    build: fn(&Fixtures, &Path) -> Vec<Input>,
    /// The commands run on every input (whose stage they name).
    runs: &'static [Run],
}

/// One input a case built.
struct Input {
    path: PathBuf,
    /// Which runs apply (see [`Run::stages`]); `skip` runs none.
    stage: &'static str,
    /// Values for `{name}` in args and needles; `path` and `file` are set.
    vars: BTreeMap<&'static str, String>,
}

/// A command and what it must do.
struct Run {
    /// Stages of the input this applies to; empty: all.
    stages: &'static [&'static str],
    /// Arguments; `{path}` is the input.
    args: &'static [&'static str],
    /// The exact exit status.
    status: i32,
    /// Each must appear on stderr (after `{var}` substitution).
    stderr: &'static [&'static str],
    /// A check of stdout (`analyze --json`'s report, say).
    stdout: Out,
}

/// What stdout must hold.
#[derive(Clone, Copy)]
enum Out {
    Any,
    /// A substring, after `{var}` substitution.
    Has(&'static str),
    /// A JSON document, checked by the function.
    Json(fn(&Value, &BTreeMap<&'static str, String>) -> Result<(), String>),
}

const INFO: &[&str] = &["info", "{path}"];
const INFO_JSON: &[&str] = &["info", "--json", "{path}"];
const ANALYZE: &[&str] = &["analyze", "--json", "{path}"];
const ANALYZE_TEXT: &[&str] = &["analyze", "{path}"];
const CAT: &[&str] = &["cat", "{path}"];
const EXPORT: &[&str] = &["export", "{path}", "-o", "{out}", "--format", "csv"];
const EXPORT_JSON: &[&str] = &[
    "export", "{path}", "-o", "{out}", "--format", "csv", "--json", "--force",
];

const fn run(
    args: &'static [&'static str],
    status: i32,
    stderr: &'static [&'static str],
    stdout: Out,
) -> Run {
    Run {
        stages: &[],
        args,
        status,
        stderr,
        stdout,
    }
}

const fn at(stages: &'static [&'static str], r: Run) -> Run {
    Run { stages, ..r }
}

const CASES: &[Case] = &[
    // A disk that filled up, a recorder killed mid-write: the file can end
    // anywhere. Cut at every record boundary, inside every record header and
    // in the middle of every record body of a real recording (32 KiB zstd
    // chunks). `info` shows what could be read and where it stops (4);
    // `analyze` fails with a reason while it cannot even tell what to
    // analyze (no channels yet, no joint names), and from then on gives a
    // partial result (4) saying where the file stops; once a chunk of joint
    // data is complete it has samples, and a cut in the summary section
    // loses no sample at all.
    Case {
        name: "truncated at every record boundary and inside every record",
        build: truncations,
        runs: &[
            at(&["magic"], run(INFO, 4, &[], Out::Has("inside the start magic"))),
            at(&["no-channels", "no-metadata", "no-data", "data", "summary"], run(INFO, 4, &[], Out::Has("truncated at byte {cut} "))),
            at(&["whole"], run(INFO, 0, &[], Out::Any)),
            at(&["magic", "no-channels"], run(ANALYZE, 1, &["error: {path}: no joint-state topic found"], Out::Any)),
            at(&["no-metadata"], run(ANALYZE, 1, &["error: {path}: topic /joint_states has no readable message to take joint names from"], Out::Any)),
            at(&["no-data"], run(ANALYZE, 4, &["{path}: truncated at byte {cut} "], Out::Json(partial))),
            at(&["data"], run(ANALYZE, 4, &["{path}: truncated at byte {cut} "], Out::Json(partial_with_samples))),
            at(&["summary"], run(ANALYZE, 4, &["{path}: truncated at byte {cut} inside the summary section"], Out::Json(partial_with_all_samples))),
            at(&["whole"], run(ANALYZE, 0, &[], Out::Json(complete))),
        ],
    },
    // Nothing was ever written: the recorder died before its first flush.
    Case {
        name: "zero-length file",
        build: zero_length,
        runs: &[
            run(INFO, 1, &["error: {path}: empty file (0 bytes), not an MCAP file"], Out::Any),
            run(ANALYZE, 1, &["error: {path}: empty file (0 bytes)"], Out::Any),
            run(CAT, 1, &["error: {path}: empty file (0 bytes)"], Out::Any),
        ],
    },
    // A file that is not MCAP (a bag of ROS 1, a renamed PNG, one flipped
    // bit in the magic): refused at byte 0 with what was found there.
    Case {
        name: "wrong magic",
        build: wrong_magic,
        runs: &[
            run(INFO, 1, &["error: {path}: not an MCAP file: bad magic at byte 0 (found 89 4D 43 41 51"], Out::Any),
            run(ANALYZE, 1, &["error: {path}: not an MCAP file: bad magic at byte 0"], Out::Any),
            run(CAT, 1, &["error: {path}: not an MCAP file: bad magic at byte 0"], Out::Any),
        ],
    },
    // A directory of other things (the wrong folder, a bag still copying).
    Case {
        name: "directory without metadata.yaml and without .mcap files",
        build: empty_dir,
        runs: &[
            run(INFO, 1, &["error: {path}: no .mcap or .db3 files in this directory (a bag directory holds them)"], Out::Any),
            run(ANALYZE, 1, &["error: {path}: no .mcap or .db3 files in this directory (a bag directory holds them)"], Out::Any),
        ],
    },
    // Recordings copied into a folder without the bag's metadata.yaml:
    // `info` reads them as the splits of one bag, in natural order, and
    // says so; `analyze` takes each file as a run.
    Case {
        name: "directory with .mcap files and no metadata.yaml",
        build: dir_of_recordings,
        runs: &[
            run(INFO, 0, &["{path}/metadata.yaml: missing; reading the .mcap and .db3 files in name order"], Out::Has("messages:    {messages2}\n")),
            run(ANALYZE, 0, &[], Out::Json(two_runs)),
        ],
    },
    // A file the user may not read (copied as another user): the error is
    // the system's, with the path. Root reads anything, so as root the row
    // is skipped with a note.
    Case {
        name: "unreadable file (mode 000)",
        build: unreadable,
        runs: &[
            run(INFO, 1, &["error: {path}: Permission denied"], Out::Any),
            run(ANALYZE, 1, &["error: {path}: Permission denied"], Out::Any),
        ],
    },
    // Bit rot in an uncompressed chunk: the CRC catches it; the chunk is
    // skipped with its offset and both CRCs, the rest is read (4). `info`
    // reads the summary only and finds nothing wrong.
    Case {
        name: "flipped byte in an uncompressed chunk (CRC)",
        build: flipped_chunk_uncompressed,
        runs: &[
            run(INFO, 0, &[], Out::Any),
            run(CAT, 4, &["{path}: CRC mismatch in chunk at offset {chunk}: expected ", "1 corrupt chunk(s) skipped"], Out::Any),
            run(ANALYZE, 4, &["{path}: CRC mismatch in chunk at offset {chunk}: expected "], Out::Json(partial_with_samples)),
        ],
    },
    // The same in a zstd chunk (what puma-record and rosbag2 write):
    // decompression fails or the CRC does not match; either way the offset
    // is named and the other chunks are read.
    Case {
        name: "flipped byte in a zstd chunk",
        build: flipped_chunk_zstd,
        runs: &[
            run(CAT, 4, &["{path}: ", "chunk at offset {chunk}"], Out::Any),
            run(ANALYZE, 4, &["{path}: ", "chunk at offset {chunk}"], Out::Json(partial_with_samples)),
        ],
    },
    // A writer without CRCs (many are) and a flipped byte in the schema
    // text of trajectory_msgs/msg/JointTrajectory (every copy): nothing
    // catches it but the schema parser. `cat` skips the two topics of that
    // type with one warning each and prints the rest; `analyze` cannot
    // analyze a topic it cannot decode and says which and why.
    Case {
        name: "flipped byte in a schema record",
        build: flipped_schema,
        runs: &[
            run(CAT, 4, &["topic `/joint_actual`: messages not decoded", "topic `/joint_reference`: messages not decoded"], Out::Has("\"topic\":\"/joint_states\"")),
            run(ANALYZE, 1, &["error: {path}: topic /joint_actual: ", "Float64"], Out::Any),
        ],
    },
    // A flipped byte inside one message of an uncompressed chunk without
    // CRCs (here: the length of a string, now 2^31 bytes): that message is
    // skipped, named by topic and log time; nothing else is lost.
    Case {
        name: "flipped byte in a message inside an uncompressed chunk",
        build: flipped_message,
        runs: &[
            run(CAT, 4, &["topic `/joint_actual`: message at log time {t_bad} ns not decoded"], Out::Any),
            run(ANALYZE, 4, &["{path}: 1 messages on /joint_actual could not be decoded and were skipped; the first (log time {t_bad} ns): ", "header.frame_id"], Out::Json(partial_with_samples)),
        ],
    },
    // A tool that numbered channels wrong: two channel records with the
    // same id and different topics, the messages of both on that id. No
    // reader can tell them apart; mixing a reference into the actual state
    // would make the tracking error zero. The first definition is kept, the
    // conflict is named (id, both topics), the result is partial.
    Case {
        name: "duplicate channel id with different topics",
        build: duplicate_channel_id,
        runs: &[
            run(INFO, 4, &["{path}: channel {id} is defined twice, as `/joint_reference` (schema ", " and as `/joint_actual` (schema "], Out::Any),
            run(CAT, 4, &["channel {id} is defined twice"], Out::Any),
            run(ANALYZE, 4, &["channel {id} is defined twice"], Out::Any),
        ],
    },
    // A channel whose schema id points nowhere: the channel is named with
    // the missing id, and its messages cannot be decoded as the file says
    // (4); `analyze` says so instead of "no schema".
    Case {
        name: "channel whose schema is missing",
        build: missing_schema,
        runs: &[
            run(INFO, 4, &["{path}: channel {id} (`/joint_actual`) references missing schema 99"], Out::Any),
            run(CAT, 4, &["references missing schema 99"], Out::Has("\"topic\":\"/joint_states\"")),
            run(ANALYZE, 1, &["error: {path}: topic /joint_actual names schema 99, which the file does not define"], Out::Any),
        ],
    },
    // Strings that are not UTF-8 (a topic name, a frame_id) from a writer
    // that does not check: shown with U+FFFD, never an error; the topic can
    // still be named on the command line.
    Case {
        name: "non-UTF-8 topic name and frame_id",
        build: non_utf8,
        runs: &[
            run(INFO, 0, &[], Out::Has("/joint_act\u{fffd}al")),
            run(&["cat", "{path}", "--topic", "/ee_pose", "-n", "1"], 0, &[], Out::Has("\"frame_id\":\"w\u{fffd}rld\"")),
            run(&["analyze", "--json", "{path}", "--actual", "/joint_act\u{fffd}al"], 0, &[], Out::Json(actual_is_the_renamed_topic)),
        ],
    },
    // Messages of an encoding nobody here decodes (protobuf from a camera
    // driver): reported once, skipped; `analyze` does not need them, and
    // asked to analyze them it says why it can't.
    Case {
        name: "channel of an unknown encoding (protobuf)",
        build: protobuf_channel,
        runs: &[
            run(CAT, 4, &["topic `/camera`: messages not decoded", "protobuf"], Out::Has("\"topic\":\"/joint_states\"")),
            run(ANALYZE, 0, &[], Out::Json(complete)),
            run(&["analyze", "--json", "{path}", "--actual", "/camera"], 1, &["error: {path}: topic /camera has schema encoding \"protobuf\""], Out::Any),
        ],
    },
    // A sensor that returned NaN and a driver that overflowed to infinity:
    // the samples are counted in a warning, and every statistic stays a
    // finite number (one NaN would poison an RMS).
    Case {
        name: "NaN and infinite values in the joint states",
        build: nan_and_inf,
        runs: &[run(ANALYZE, 0, &["3 actual samples had NaN or infinite values"], Out::Json(finite_statistics))],
    },
    // Bit rot in the header record (the first record after the magic): its
    // opcode and length overwritten, the rest intact. The header holds only
    // the profile and library, but a reader that trusts its length loses
    // the file; here the records after it are found (after a body shaped
    // like a header's), and every command, text or JSON, says what is
    // damaged and where, on stderr and in its JSON, and exits with the
    // partial-result status, with every message read. In the recording
    // (chunked, indexed), in a file without chunks (its messages found by
    // a scan from the header on) and in one without a summary (all of it
    // scanned).
    Case {
        name: "header record's opcode and length overwritten",
        build: damaged_header,
        runs: &[
            run(INFO, 4, &["{path}: bad header record at offset 8: "], Out::Has("profile:     -")),
            run(INFO_JSON, 4, &["{path}: bad header record at offset 8: "], Out::Json(info_names_the_header)),
            run(CAT, 4, &["{path}: bad header record at offset 8: "], Out::Has("\"topic\":\"/joint_states\"")),
            run(ANALYZE_TEXT, 4, &["{path}: bad header record at offset 8: "], Out::Any),
            run(ANALYZE, 4, &["{path}: bad header record at offset 8: "], Out::Json(analysis_names_the_header)),
            run(EXPORT, 4, &["{path}: bad header record at offset 8: "], Out::Any),
            run(EXPORT_JSON, 4, &["{path}: bad header record at offset 8: "], Out::Json(export_names_the_header)),
        ],
    },
    // A clock that jumped back (NTP, a restarted driver): header stamps go
    // backwards while the log time goes on; a warning counts it.
    Case {
        name: "time going backwards",
        build: time_backwards,
        runs: &[run(ANALYZE, 0, &["time went backwards 1 times on the actual topic"], Out::Json(complete))],
    },
    // Two publishers of one topic name with different types: each channel
    // is decoded with its own schema; `analyze` reads the type it
    // understands, and says how many messages of the other type it skipped,
    // instead of decoding them with the wrong schema.
    Case {
        name: "two topics with the same name and different types",
        build: same_topic_two_types,
        runs: &[
            run(INFO, 0, &[], Out::Has("std_msgs/msg/String")),
            run(&["cat", "{path}", "--topic", "/joint_actual"], 0, &[], Out::Has("\"type\":\"std_msgs/msg/String\"")),
            run(ANALYZE, 0, &["20 messages on /joint_actual are std_msgs/msg/String, not trajectory_msgs/msg/JointTrajectory, and were skipped"], Out::Json(complete)),
        ],
    },
    // A ROS 1 recorder killed before it wrote the index (`rosbag record`
    // writes it on close): the bag header's index_pos is 0. The chunks are
    // found by a scan, every message read, and the result is partial (4)
    // because nothing checks that all was found.
    Case {
        name: "ROS 1 bag without its index (recorder killed)",
        build: ros1_unindexed,
        runs: &[
            run(INFO, 4, &["{path}: truncated at byte {size} after a complete record ending at byte {size}: the bag's index (connection and chunk info records) is missing"], Out::Has("messages:    {ros1_messages}\n")),
            run(CAT, 4, &["{path}: "], Out::Has("\"data\":\"message 19\"")),
        ],
    },
    // Bit rot inside a bz2 chunk of an indexed ROS 1 bag: that chunk's
    // messages are lost, with its offset named; the other chunk is read.
    Case {
        name: "ROS 1 bag with a corrupt bz2 chunk",
        build: ros1_corrupt_bz2,
        runs: &[
            run(INFO, 0, &[], Out::Has("messages:    {ros1_messages}\n")),
            run(CAT, 4, &["{path}: bad chunk at offset {chunk}: bz2 decompression failed", "20 message(s) lost"], Out::Has("\"data\":\"message 20\"")),
        ],
    },
    // A ROS 1 bag cut in the middle of its second chunk (a copy that did
    // not finish): the first chunk is read, the cut is named.
    Case {
        name: "ROS 1 bag cut inside a chunk",
        build: ros1_cut,
        runs: &[
            run(INFO, 4, &["{path}: unusable summary: the bag header's index_pos {index_pos} is outside the file's {size} bytes"], Out::Any),
            run(CAT, 4, &["{path}: unusable summary: the bag header's index_pos"], Out::Has("\"data\":\"message 0\"")),
        ],
    },
    // The real recording as a rosbag2 sqlite3 database (Iron and later:
    // definitions in `message_definitions`): read as the MCAP is.
    // Then rows a broken tool left: two naming no `topics` row, one with a
    // NULL timestamp: counted, named by table, skipped; the rest analyzed.
    // And a file named .db3 that is no database at all.
    Case {
        name: "rosbag2 sqlite3: whole, with orphan rows and NULL timestamps, and not SQLite",
        build: db3_cases,
        runs: &[
            at(&["whole"], run(ANALYZE, 0, &[], Out::Json(complete))),
            at(&["bad-rows"], run(INFO, 4, &["{path}: sqlite3 bag: table `messages`: 2 row(s) name topic_id 999, which no `topics` row defines: not read", "{path}: sqlite3 bag: table `messages`: 1 row(s) whose timestamp is NULL"], Out::Any)),
            at(&["bad-rows"], run(ANALYZE, 4, &["2 row(s) name topic_id 999"], Out::Json(partial_with_all_samples))),
            at(&["garbage"], run(INFO, 1, &["error: {path}: not an MCAP file: bad magic at byte 0 (found 74 68 69 73", "named .db3, but no SQLite database either"], Out::Any)),
            at(&["garbage"], run(ANALYZE, 1, &["error: {path}: not an MCAP file: bad magic at byte 0", "named .db3, but no SQLite database either"], Out::Any)),
        ],
    },
    // A blob cut short in the database (a writer that stored the wrong
    // length): that message is skipped, named by topic and log time. (A
    // `.db3` carries no pumalab metadata: `analyze` takes /joint_states.)
    Case {
        name: "rosbag2 sqlite3 with a message blob shorter than its type",
        build: db3_short_blob,
        runs: &[
            run(CAT, 4, &["topic `/joint_states`: message at log time {t_bad} ns not decoded"], Out::Any),
            run(ANALYZE, 4, &["1 messages on /joint_states could not be decoded and were skipped; the first (log time {t_bad} ns)"], Out::Json(partial_with_samples)),
        ],
    },
    // rosbag2's message compression (Foxy to Humble: each message's data
    // one zstd frame) with one frame damaged (bit rot, a copy cut short):
    // that message is skipped, named by file, topic and log time; every
    // other message decompressed and read (MCAP and sqlite3 storage).
    Case {
        name: "rosbag2 message compression with a damaged frame",
        build: damaged_frame,
        runs: &[
            run(CAT, 4, &["{path}: topic `{topic}`: message at log time {t_bad} ns (rosbag2 message compression): damaged zstd frame"], Out::Has("\"log_time\":")),
            at(&["mcap"], run(ANALYZE, 4, &["{path}: topic `{topic}`: message at log time {t_bad} ns"], Out::Json(partial_with_samples))),
            at(&["db3"], run(INFO, 0, &[], Out::Has("compression: zstd, message mode"))),
            at(&["db3"], run(EXPORT, 4, &["{path}: topic `{topic}`: message at log time {t_bad} ns"], Out::Any)),
        ],
    },
    // A split rosbag2 compressed whole (`compression_mode: file`), cut
    // short (a copy that did not finish): decompressed as far as it goes
    // into the private copy, the damage named, and the copy read as a
    // file cut there would be.
    Case {
        name: "rosbag2 whole-file compression cut short",
        build: file_compression_cut,
        runs: &[
            run(INFO, 4, &["{path}: its whole-file zstd compression (rosbag2 `compression_mode: file`): the zstd stream is damaged after ", "read as far as it decompresses", "{path}: truncated at byte"], Out::Has("compression: zstd, file mode")),
            run(CAT, 4, &["{path}: its whole-file zstd compression"], Out::Has("\"topic\":\"/joint_actual\"")),
            run(ANALYZE, 4, &["the zstd stream is damaged after "], Out::Json(partial_with_samples)),
        ],
    },
];

#[test]
fn broken_inputs_give_the_documented_status_and_say_what_is_wrong() {
    let t0 = std::time::Instant::now();
    let dir = tempfile::Builder::new()
        .prefix("broken-inputs-")
        .tempdir()
        .expect("temp dir");
    let fx = Fixtures::new(dir.path());
    let failures = Mutex::new(Vec::<String>::new());
    for (k, case) in CASES.iter().enumerate() {
        let case_dir = dir.path().join(format!("case{k}"));
        std::fs::create_dir(&case_dir).expect("case dir");
        let inputs = (case.build)(&fx, &case_dir);
        assert!(!inputs.is_empty(), "{}: no inputs", case.name);
        let outcomes = Mutex::new(BTreeMap::<String, usize>::new());
        // Two workers: the truncation row alone runs a few hundred commands.
        let next = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..2 {
                s.spawn(|| loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(input) = inputs.get(i) else { break };
                    let applies = |r: &&Run| {
                        input.stage != "skip"
                            && (r.stages.is_empty() || r.stages.contains(&input.stage))
                    };
                    for r in case.runs.iter().filter(applies) {
                        let (line, failure) = check(case, input, r);
                        *outcomes.lock().unwrap().entry(line).or_default() += 1;
                        if let Some(f) = failure {
                            failures.lock().unwrap().push(f);
                        }
                    }
                });
            }
        });
        for (line, n) in outcomes.into_inner().unwrap() {
            let times = if n > 1 {
                format!(" (x{n})")
            } else {
                String::new()
            };
            println!("{:<58} {line}{times}", case.name);
        }
    }
    println!(
        "{} cases in {:.1} s",
        CASES.len(),
        t0.elapsed().as_secs_f64()
    );
    if std::env::var_os("BROKEN_INPUTS_KEEP").is_some() {
        println!("inputs kept in {}", dir.keep().display());
    }
    let failures = failures.into_inner().unwrap();
    assert!(
        failures.is_empty(),
        "{} failure(s):\n\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

/// Runs `r` on `input`; returns the outcome line and a failure, if any.
fn check(case: &Case, input: &Input, r: &Run) -> (String, Option<String>) {
    let subst = |s: &str| {
        input
            .vars
            .iter()
            .fold(s.to_string(), |s, (k, v)| s.replace(&format!("{{{k}}}"), v))
    };
    let args: Vec<String> = r.args.iter().map(|a| subst(a)).collect();
    let out = Command::new(BIN)
        .args(&args)
        .output()
        .expect("running puma-analyze");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let shown = args
        .iter()
        .map(|a| {
            if *a == input.vars["path"] {
                "PATH"
            } else if input.vars.get("out") == Some(a) {
                "OUT"
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ");
    let mut problems = Vec::new();
    match out.status.code() {
        Some(c) if c == r.status => {}
        Some(c) => problems.push(format!("exit status {c}, expected {}", r.status)),
        None => problems.push(format!("killed: {}", out.status)),
    }
    if stderr.contains("panicked") {
        problems.push("panicked".into());
    }
    for needle in r.stderr.iter().map(|n| subst(n)) {
        if !stderr.contains(&needle) {
            problems.push(format!("stderr lacks `{needle}`"));
        }
    }
    match r.stdout {
        Out::Any => {}
        Out::Has(s) => {
            let s = subst(s);
            if !stdout.contains(&s) {
                problems.push(format!("stdout lacks `{s}`"));
            }
        }
        Out::Json(f) => match serde_json::from_str::<Value>(&stdout) {
            Ok(v) => {
                if let Err(e) = f(&v, &input.vars) {
                    problems.push(e);
                }
            }
            Err(e) => problems.push(format!("stdout is not JSON: {e}")),
        },
    }
    let first = stderr
        .lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .replace(&input.vars["path"], "PATH");
    let first = numbers_as_n(&first);
    let first = if first.chars().count() > 110 {
        format!("{}...", first.chars().take(110).collect::<String>())
    } else {
        first
    };
    let line = format!(
        "[{}] {shown} -> {}  {first}",
        input.stage,
        out.status.code().map_or("signal".into(), |c| c.to_string())
    );
    let failure = (!problems.is_empty()).then(|| {
        format!(
            "{} [{}] puma-analyze {}:\n  {}\n  stderr:\n{}\n  stdout (start):\n{}",
            case.name,
            input.stage,
            args.join(" "),
            problems.join("\n  "),
            indent(&stderr, 2000),
            indent(&stdout, 600)
        )
    });
    (line, failure)
}

/// Numbers standing alone as `N`, so that the cuts of one kind print as
/// one line.
fn numbers_as_n(s: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    for c in s.chars().chain(std::iter::once(' ')) {
        if c.is_alphanumeric() || c == '_' {
            word.push(c);
            continue;
        }
        out.push_str(
            if !word.is_empty() && word.bytes().all(|b| b.is_ascii_digit()) {
                "N"
            } else {
                &word
            },
        );
        word.clear();
        out.push(c);
    }
    out.pop();
    out
}

fn indent(s: &str, max: usize) -> String {
    let s: String = s.chars().take(max).collect();
    s.lines()
        .map(|l| format!("    {l}"))
        .collect::<Vec<_>>()
        .join("\n")
}

// ---------------------------------------------------------------------------
// Checks of `analyze --json`.

fn samples(v: &Value) -> u64 {
    v["tracking"]["joint"]
        .as_array()
        .and_then(|j| j.first())
        .and_then(|j| j["samples"].as_u64())
        .unwrap_or(0)
}

fn partial(v: &Value, _: &BTreeMap<&'static str, String>) -> Result<(), String> {
    (v["partial"] == true)
        .then_some(())
        .ok_or_else(|| format!("partial = {}", v["partial"]))
}

fn partial_with_samples(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    partial(v, vars)?;
    (samples(v) > 0)
        .then_some(())
        .ok_or_else(|| "no samples".into())
}

fn partial_with_all_samples(
    v: &Value,
    vars: &BTreeMap<&'static str, String>,
) -> Result<(), String> {
    partial(v, vars)?;
    let want: u64 = vars["samples"].parse().unwrap();
    (samples(v) == want)
        .then_some(())
        .ok_or_else(|| format!("{} samples, the whole file has {want}", samples(v)))
}

/// `info --json` of a file whose header is damaged: partial, the header
/// named in `issues`, every message counted.
fn info_names_the_header(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    partial(v, vars)?;
    names_the_header(&v["issues"])?;
    let want: u64 = vars["messages"].parse().unwrap();
    (v["messages"] == want)
        .then_some(())
        .ok_or_else(|| format!("{} messages, the file has {want}", v["messages"]))
}

/// `analyze --json` of such a file: partial, the header named in
/// `warnings`, every sample analyzed.
fn analysis_names_the_header(
    v: &Value,
    vars: &BTreeMap<&'static str, String>,
) -> Result<(), String> {
    partial_with_all_samples(v, vars)?;
    names_the_header(&v["warnings"])
}

/// `export --json` of such a file: partial, the header named in
/// `warnings`, files written.
fn export_names_the_header(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    partial(v, vars)?;
    names_the_header(&v["warnings"])?;
    let rows: u64 = v["files"]
        .as_array()
        .ok_or("no files")?
        .iter()
        .map(|f| f["rows"].as_u64().unwrap_or(0))
        .sum();
    (rows > 0).then_some(()).ok_or_else(|| "no rows".into())
}

fn names_the_header(list: &Value) -> Result<(), String> {
    let found = list.as_array().into_iter().flatten().any(|w| {
        w.as_str()
            .is_some_and(|w| w.contains("bad header record at offset 8: "))
    });
    found
        .then_some(())
        .ok_or_else(|| format!("no word of the header in {list}"))
}

fn complete(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    if v["partial"] != false {
        return Err(format!("partial = {}", v["partial"]));
    }
    let want: u64 = vars["samples"].parse().unwrap();
    (samples(v) == want)
        .then_some(())
        .ok_or_else(|| format!("{} samples, the recording has {want}", samples(v)))
}

fn two_runs(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    let runs = v.as_array().ok_or("not an array of runs")?;
    if runs.len() != 2 {
        return Err(format!("{} runs", runs.len()));
    }
    runs.iter().try_for_each(|r| complete(r, vars))
}

fn actual_is_the_renamed_topic(
    v: &Value,
    vars: &BTreeMap<&'static str, String>,
) -> Result<(), String> {
    if v["topics"]["actual"] != "/joint_act\u{fffd}al" {
        return Err(format!("actual topic {}", v["topics"]["actual"]));
    }
    complete(v, vars)
}

/// Every number in the tracking tables and peaks is finite (JSON has no
/// NaN: serde_json writes it as null).
fn finite_statistics(v: &Value, vars: &BTreeMap<&'static str, String>) -> Result<(), String> {
    let mut bad = Vec::new();
    for j in v["tracking"]["joint"].as_array().into_iter().flatten() {
        for k in ["rms", "mean", "std", "max_abs", "final"] {
            if !j[k].as_f64().is_some_and(f64::is_finite) {
                bad.push(format!("{}.{k} = {}", j["name"], j[k]));
            }
        }
    }
    for p in v["peaks"].as_array().into_iter().flatten() {
        if !p["peak"].as_f64().is_some_and(f64::is_finite) {
            bad.push(format!("peak {} {} = {}", p["joint"], p["kind"], p["peak"]));
        }
    }
    if !bad.is_empty() {
        return Err(format!("not finite: {}", bad.join(", ")));
    }
    // Three samples are out: the rest is in.
    let want: u64 = vars["samples"].parse().unwrap();
    let n = samples(v);
    (n + 3 >= want && n < want)
        .then_some(())
        .ok_or_else(|| format!("{n} samples of {want}"))
}

// ---------------------------------------------------------------------------
// Fixtures.

/// The real recording every case starts from.
struct Fixtures {
    /// `proj1` for 0.3 s, as `puma-record` writes it but in small chunks.
    real: Vec<u8>,
    /// Its messages.
    msgs: Vec<Msg>,
    /// The paired samples `analyze` finds in it.
    samples: u64,
    /// Its messages.
    messages: usize,
}

impl Fixtures {
    fn new(dir: &Path) -> Fixtures {
        let path = dir.join("real.mcap");
        let scenario = Scenario::load(SCENARIO, &[DURATION.into()]).expect("scenario");
        let opts = RecordOptions {
            chunk_size: CHUNK_BYTES,
            ..RecordOptions::default().start_time_ns(T0)
        };
        record_to_path(
            &scenario,
            &path,
            opts,
            false,
            &AtomicBool::new(false),
            &mut |_, _| {},
        )
        .expect("recording");
        let real = std::fs::read(&path).expect("reading the recording");
        let msgs = read_msgs(&real);
        let out = Command::new(BIN)
            .args(["analyze", "--json"])
            .arg(&path)
            .output()
            .expect("analyze");
        assert!(
            out.status.success(),
            "analyze on the intact recording: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).expect("analyze --json");
        let samples = samples(&v);
        assert!(samples > 250, "{samples} samples in the intact recording");
        Fixtures {
            messages: msgs.len(),
            real,
            msgs,
            samples,
        }
    }

    /// An input at `dir/name` holding `bytes`.
    fn input(&self, dir: &Path, name: &str, bytes: &[u8], stage: &'static str) -> Input {
        let path = dir.join(name);
        std::fs::write(&path, bytes).expect("writing an input");
        self.input_at(path, stage)
    }

    fn input_at(&self, path: PathBuf, stage: &'static str) -> Input {
        // An export's output beside the input, in the test's directory (a
        // run that names `{out}` must never write into the working
        // directory, which is the source tree under `cargo test`).
        let out = path.with_extension("out");
        let vars = BTreeMap::from([
            ("path", path.display().to_string()),
            ("out", out.display().to_string()),
            ("samples", self.samples.to_string()),
            ("messages", self.messages.to_string()),
        ]);
        Input { path, stage, vars }
    }
}

impl Input {
    fn var(mut self, k: &'static str, v: impl ToString) -> Input {
        self.vars.insert(k, v.to_string());
        self
    }
}

/// A message with its channel, as read back.
#[derive(Clone)]
struct Msg {
    topic: String,
    /// Schema name, encoding and text.
    schema: Option<(String, String, Vec<u8>)>,
    encoding: String,
    metadata: BTreeMap<String, String>,
    log_time: u64,
    data: Vec<u8>,
}

fn read_msgs(bytes: &[u8]) -> Vec<Msg> {
    mcap::MessageStream::new(bytes)
        .expect("opening the recording")
        .map(|m| {
            let m = m.expect("reading a message");
            Msg {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| (s.name.clone(), s.encoding.clone(), s.data.to_vec())),
                encoding: m.channel.message_encoding.clone(),
                metadata: m.channel.metadata.clone(),
                log_time: m.log_time,
                data: m.data.into_owned(),
            }
        })
        .collect()
}

/// Writes `msgs` with `opts`, with the metadata and attachments of the real
/// recording first (as `puma-record` does). Channels are made per distinct
/// (topic, schema, encoding), in order of first use.
fn write_msgs(fx: &Fixtures, msgs: &[Msg], opts: WriteOptions) -> Vec<u8> {
    let mut w = opts.create(Cursor::new(Vec::new())).expect("writer");
    let summary = mcap::Summary::read(&fx.real)
        .expect("summary")
        .expect("a summary");
    for idx in &summary.metadata_indexes {
        w.write_metadata(&mcap::read::metadata(&fx.real, idx).expect("metadata"))
            .expect("writing metadata");
    }
    for idx in &summary.attachment_indexes {
        let a = mcap::read::attachment(&fx.real, idx).expect("attachment");
        w.attach(&Attachment {
            data: Cow::Owned(a.data.into_owned()),
            ..a
        })
        .expect("attaching");
    }
    let mut seq = BTreeMap::new();
    for m in msgs {
        let sid = match &m.schema {
            Some((name, enc, data)) => w.add_schema(name, enc, data).expect("schema"),
            None => 0,
        };
        let cid = w
            .add_channel(sid, &m.topic, &m.encoding, &m.metadata)
            .expect("channel");
        let s = seq.entry(cid).or_insert(0u32);
        *s += 1;
        let h = MessageHeader {
            channel_id: cid,
            sequence: *s,
            log_time: m.log_time,
            publish_time: m.log_time,
        };
        w.write_to_known_channel(&h, &m.data).expect("message");
    }
    w.finish().expect("finishing");
    w.into_inner().into_inner()
}

/// Uncompressed chunks of the recording's size, no CRCs anywhere: what a
/// writer that checks nothing leaves.
fn no_crcs() -> WriteOptions {
    WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .chunk_size(Some(CHUNK_BYTES))
        .calculate_chunk_crcs(false)
        .calculate_data_section_crc(false)
        .calculate_summary_section_crc(false)
        .calculate_attachment_crcs(false)
}

/// The records of a file from the magic to the footer: (offset, opcode,
/// total length with the 9-byte opcode and length).
fn records(bytes: &[u8]) -> Vec<(usize, u8, usize)> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len().saturating_sub(8) {
        let opcode = bytes[pos];
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        out.push((pos, opcode, 9 + len));
        pos += 9 + len;
        if opcode == op::FOOTER {
            break;
        }
    }
    out
}

/// A length-prefixed string at `b[at..]`: its bytes' range.
fn string_at(b: &[u8], at: usize) -> std::ops::Range<usize> {
    let n = u32::from_le_bytes(b[at..at + 4].try_into().unwrap()) as usize;
    at + 4..at + 4 + n
}

/// Top-level channel records (data and summary sections of an unchunked
/// file): (offset of the body, id, topic).
fn channel_records(bytes: &[u8]) -> Vec<(usize, u16, Vec<u8>)> {
    records(bytes)
        .into_iter()
        .filter(|r| r.1 == op::CHANNEL)
        .map(|(off, _, _)| {
            let body = off + 9;
            let id = u16::from_le_bytes([bytes[body], bytes[body + 1]]);
            (body, id, bytes[string_at(bytes, body + 4)].to_vec())
        })
        .collect()
}

/// Replaces every occurrence of `from` by `to` (same length).
fn replace_all(bytes: &mut [u8], from: &[u8], to: &[u8]) -> usize {
    assert_eq!(from.len(), to.len());
    let mut n = 0;
    let mut i = 0;
    while i + from.len() <= bytes.len() {
        if &bytes[i..i + from.len()] == from {
            bytes[i..i + to.len()].copy_from_slice(to);
            n += 1;
            i += from.len();
        } else {
            i += 1;
        }
    }
    n
}

fn channel_id(bytes: &[u8], topic: &str) -> u16 {
    let s = mcap::Summary::read(bytes)
        .expect("summary")
        .expect("a summary");
    s.channels
        .values()
        .find(|c| c.topic == topic)
        .map(|c| c.id)
        .unwrap_or_else(|| panic!("no channel {topic}"))
}

// ---------------------------------------------------------------------------
// Builders, one per case.

fn truncations(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let b = &fx.real;
    let recs = records(b);
    let actual = channel_id(b, ACTUAL);
    let end = |r: &(usize, u8, usize)| r.0 + r.2;
    // Where the file starts to be of use.
    let channels_end = end(recs.iter().find(|r| r.1 == op::CHUNK).expect("a chunk"));
    let metadata_end = recs
        .iter()
        .filter(|r| r.1 == op::METADATA)
        .find(|r| &b[string_at(b, r.0 + 9)] == pumalab::record::METADATA_NAME.as_bytes())
        .map(end)
        .expect("pumalab metadata");
    let data_chunk_end = recs
        .iter()
        .filter(|r| r.1 == op::CHUNK)
        .find(|r| {
            let Ok(Record::Chunk { header, data }) =
                mcap::parse_record(op::CHUNK, &b[r.0 + 9..r.0 + r.2])
            else {
                return false;
            };
            mcap::read::ChunkReader::new(header, &data).unwrap().any(
                |m| matches!(m, Ok(Record::Message { header, .. }) if header.channel_id == actual),
            )
        })
        .map(end)
        .expect("a chunk of joint data");
    let data_end = recs
        .iter()
        .find(|r| r.1 == op::DATA_END)
        .map(end)
        .expect("data end");
    assert!(
        channels_end < metadata_end && metadata_end < data_chunk_end && data_chunk_end < data_end
    );
    let mut cuts = vec![4, 8];
    for r in &recs {
        cuts.extend([r.0 + 4, r.0 + 9 + (r.2 - 9) / 2, end(r)]);
    }
    cuts.push(b.len());
    cuts.sort();
    cuts.dedup();
    let n_records = recs.len();
    let inputs: Vec<Input> = cuts
        .into_iter()
        .map(|cut| {
            let stage = match cut {
                c if c < 8 => "magic",
                c if c < channels_end => "no-channels",
                c if c < metadata_end => "no-metadata",
                c if c < data_chunk_end => "no-data",
                c if c < data_end => "data",
                c if c < b.len() => "summary",
                _ => "whole",
            };
            fx.input(dir, &format!("cut-{cut}.mcap"), &b[..cut], stage)
                .var("cut", cut)
        })
        .collect();
    println!(
        "truncation: {} cuts of a {} byte file of {n_records} records",
        inputs.len(),
        b.len()
    );
    inputs
}

fn zero_length(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    vec![fx.input(dir, "empty.mcap", b"", "")]
}

fn wrong_magic(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut b = fx.real.clone();
    b[4] ^= 0x01; // MCAP0 -> MCAQ0
    vec![fx.input(dir, "magic.mcap", &b, "")]
}

fn empty_dir(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let d = dir.join("notes");
    std::fs::create_dir(&d).unwrap();
    std::fs::write(d.join("README.txt"), "not a bag").unwrap();
    vec![fx.input_at(d, "")]
}

fn dir_of_recordings(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let d = dir.join("runs");
    std::fs::create_dir(&d).unwrap();
    std::fs::write(d.join("run_1.mcap"), &fx.real).unwrap();
    std::fs::write(d.join("run_2.mcap"), &fx.real).unwrap();
    let i = fx.input_at(d, "");
    vec![i.var("messages2", 2 * fx.messages)]
}

fn unreadable(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    use std::os::unix::fs::PermissionsExt;
    let i = fx.input(dir, "locked.mcap", &fx.real, "");
    std::fs::set_permissions(&i.path, std::fs::Permissions::from_mode(0o000)).unwrap();
    if std::fs::File::open(&i.path).is_ok() {
        println!("unreadable file: skipped, mode 000 does not stop this user (root) from reading");
        return vec![Input { stage: "skip", ..i }];
    }
    vec![i]
}

/// The offset of the `k`-th chunk and a byte in the middle of its records.
fn chunk_middle(b: &[u8], k: usize) -> (usize, usize) {
    let (off, _, len) = records(b)
        .into_iter()
        .filter(|r| r.1 == op::CHUNK)
        .nth(k)
        .expect("enough chunks");
    (off, off + len - len / 3)
}

fn flipped_chunk_uncompressed(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let opts = WriteOptions::new()
        .profile("ros2")
        .compression(None)
        .chunk_size(Some(CHUNK_BYTES));
    let mut b = write_msgs(fx, &fx.msgs, opts);
    let (chunk, at) = chunk_middle(&b, 3);
    b[at] ^= 0x10;
    vec![fx.input(dir, "flipped.mcap", &b, "").var("chunk", chunk)]
}

fn flipped_chunk_zstd(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut b = fx.real.clone();
    let (chunk, at) = chunk_middle(&b, 3);
    b[at] ^= 0x10;
    vec![fx.input(dir, "flipped.mcap", &b, "").var("chunk", chunk)]
}

fn flipped_schema(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut b = write_msgs(fx, &fx.msgs, no_crcs());
    // In trajectory_msgs/msg/JointTrajectory only (JointState has no
    // `float64[] positions`): 'f' ^ 0x20 = 'F'.
    let n = replace_all(&mut b, b"\nfloat64[] positions", b"\nFloat64[] positions");
    assert!(n >= 2, "the schema is in the data and the summary: {n}");
    vec![fx.input(dir, "schema.mcap", &b, "")]
}

fn flipped_message(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut msgs = fx.msgs.clone();
    let m = msgs
        .iter_mut()
        .filter(|m| m.topic == ACTUAL)
        .nth(100)
        .unwrap();
    // CDR: 4 bytes of encapsulation, stamp (8), then frame_id's length.
    m.data[12 + 3] ^= 0x80;
    let t_bad = m.log_time;
    let b = write_msgs(fx, &msgs, no_crcs());
    vec![fx.input(dir, "message.mcap", &b, "").var("t_bad", t_bad)]
}

fn unchunked_no_crcs() -> WriteOptions {
    no_crcs().use_chunks(false)
}

fn duplicate_channel_id(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut b = write_msgs(fx, &fx.msgs, unchunked_no_crcs());
    let (a, r) = (channel_id(&b, ACTUAL), channel_id(&b, REFERENCE));
    // The reference's channel records and messages now say the actual's id.
    for (body, id, _) in channel_records(&b) {
        if id == r {
            b[body..body + 2].copy_from_slice(&a.to_le_bytes());
        }
    }
    for (off, opcode, _) in records(&b) {
        if opcode == op::MESSAGE && b[off + 9..off + 11] == r.to_le_bytes() {
            b[off + 9..off + 11].copy_from_slice(&a.to_le_bytes());
        }
    }
    vec![fx.input(dir, "dup.mcap", &b, "").var("id", a)]
}

fn missing_schema(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut b = write_msgs(fx, &fx.msgs, unchunked_no_crcs());
    let a = channel_id(&b, ACTUAL);
    for (body, id, _) in channel_records(&b) {
        if id == a {
            b[body + 2..body + 4].copy_from_slice(&99u16.to_le_bytes());
        }
    }
    vec![fx.input(dir, "noschema.mcap", &b, "").var("id", a)]
}

fn non_utf8(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut msgs = fx.msgs.clone();
    for m in msgs.iter_mut().filter(|m| m.topic == "/ee_pose") {
        let n = replace_all(&mut m.data, b"world", b"w\xffrld");
        assert_eq!(n, 1);
    }
    let mut b = write_msgs(fx, &msgs, unchunked_no_crcs());
    for (body, _, topic) in channel_records(&b) {
        if topic == ACTUAL.as_bytes() {
            b[body + 8 + 10] = 0xff; // "/joint_act" then 'u'
        }
    }
    vec![fx.input(dir, "utf8.mcap", &b, "")]
}

fn protobuf_channel(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut msgs = fx.msgs.clone();
    let template = Msg {
        topic: "/camera".into(),
        schema: Some((
            "pkg.Image".into(),
            "protobuf".into(),
            b"\x0a\x05image".to_vec(),
        )),
        encoding: "protobuf".into(),
        metadata: BTreeMap::new(),
        log_time: T0,
        data: vec![0x08, 0x96, 0x01],
    };
    for k in 0..10 {
        let i = msgs.len() * k / 10;
        let log_time = msgs[i].log_time;
        msgs.insert(
            i,
            Msg {
                log_time,
                ..template.clone()
            },
        );
    }
    let b = write_msgs(
        fx,
        &msgs,
        WriteOptions::new()
            .profile("ros2")
            .chunk_size(Some(CHUNK_BYTES)),
    );
    vec![fx.input(dir, "protobuf.mcap", &b, "")]
}

fn damaged_header(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let unchunked = write_msgs(fx, &fx.msgs, unchunked_no_crcs());
    let no_summary = write_msgs(
        fx,
        &fx.msgs,
        WriteOptions::new()
            .profile("ros2")
            .chunk_size(Some(CHUNK_BYTES))
            .emit_summary_records(false)
            .emit_summary_offsets(false),
    );
    [
        ("indexed", fx.real.clone()),
        ("unchunked", unchunked),
        ("no-summary", no_summary),
    ]
    .into_iter()
    .map(|(stage, mut b)| {
        assert_eq!(b[8], op::HEADER);
        b[8..17].fill(0xff);
        let out = dir.join(format!("{stage}-export"));
        fx.input(dir, &format!("{stage}.mcap"), &b, stage)
            .var("out", out.display())
    })
    .collect()
}

fn nan_and_inf(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let scenario = Scenario::load(SCENARIO, &[DURATION.into()]).expect("scenario");
    let mut samples = scenario.run();
    samples[100].q[0] = f64::NAN;
    samples[150].qd[1] = f64::INFINITY;
    samples[200].q[2] = f64::NEG_INFINITY;
    let opts = RecordOptions {
        chunk_size: CHUNK_BYTES,
        ..RecordOptions::default().start_time_ns(T0)
    };
    let mut rec = Recorder::new(Cursor::new(Vec::new()), &scenario, opts).expect("recorder");
    for s in &samples {
        rec.write_sample(s).expect("sample");
    }
    let b = rec.finish().expect("finishing").into_inner();
    vec![fx.input(dir, "nan.mcap", &b, "")]
}

fn time_backwards(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut msgs = fx.msgs.clone();
    let m = msgs
        .iter_mut()
        .filter(|m| m.topic == ACTUAL)
        .nth(150)
        .unwrap();
    // The header stamp (sec, nanosec after the encapsulation) 100 ms back.
    let sec = u32::from_le_bytes(m.data[4..8].try_into().unwrap()) as u64;
    let nsec = u32::from_le_bytes(m.data[8..12].try_into().unwrap()) as u64;
    let t = sec * 1_000_000_000 + nsec - 100_000_000;
    m.data[4..8].copy_from_slice(&((t / 1_000_000_000) as u32).to_le_bytes());
    m.data[8..12].copy_from_slice(&((t % 1_000_000_000) as u32).to_le_bytes());
    let b = write_msgs(
        fx,
        &msgs,
        WriteOptions::new()
            .profile("ros2")
            .chunk_size(Some(CHUNK_BYTES)),
    );
    vec![fx.input(dir, "backwards.mcap", &b, "")]
}

fn same_topic_two_types(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let mut msgs = fx.msgs.clone();
    let template = Msg {
        topic: ACTUAL.into(),
        schema: Some((
            "std_msgs/msg/String".into(),
            "ros2msg".into(),
            b"string data\n".to_vec(),
        )),
        encoding: "cdr".into(),
        metadata: BTreeMap::new(),
        log_time: T0,
        data: [&[0u8, 1, 0, 0, 6, 0, 0, 0][..], b"hello\0"].concat(),
    };
    for k in 0..20 {
        let i = msgs.len() * k / 20 + 1;
        let log_time = msgs[i].log_time;
        msgs.insert(
            i,
            Msg {
                log_time,
                ..template.clone()
            },
        );
    }
    let b = write_msgs(
        fx,
        &msgs,
        WriteOptions::new()
            .profile("ros2")
            .chunk_size(Some(CHUNK_BYTES)),
    );
    vec![fx.input(dir, "twotypes.mcap", &b, "")]
}

// ---------------------------------------------------------------------------
// ROS 1 bags (format 2.0) and rosbag2 sqlite3 databases.

/// One ROS 1 record: header fields, then data.
fn ros1_record(out: &mut Vec<u8>, fields: &[(&str, &[u8])], data: &[u8]) {
    let mut h = Vec::new();
    for (k, v) in fields {
        h.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
        h.extend_from_slice(k.as_bytes());
        h.push(b'=');
        h.extend_from_slice(v);
    }
    out.extend_from_slice(&(h.len() as u32).to_le_bytes());
    out.extend_from_slice(&h);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// A ROS 1 bag of `std_msgs/String` on `/chatter`: `n` messages
/// ("message K" at 1 s + K ms) in chunks of `per_chunk`, chunk data
/// compressed with `compression` ("none" or "bz2"); with the index (the
/// connection and chunk info records after the chunks) when `indexed`.
/// Returns the bytes and the offset of each chunk record.
fn ros1_bag(n: u32, per_chunk: u32, compression: &str, indexed: bool) -> (Vec<u8>, Vec<usize>) {
    const DEF: &[u8] = b"string data\n";
    const MD5: &[u8] = b"992ce8a1687cec8c8bd883ec73ca41d1";
    let conn_data = |out: &mut Vec<u8>| {
        let mut d = Vec::new();
        for (k, v) in [
            ("topic", &b"/chatter"[..]),
            ("type", b"std_msgs/String"),
            ("md5sum", MD5),
            ("message_definition", DEF),
        ] {
            d.extend_from_slice(&((k.len() + 1 + v.len()) as u32).to_le_bytes());
            d.extend_from_slice(k.as_bytes());
            d.push(b'=');
            d.extend_from_slice(v);
        }
        ros1_record(
            out,
            &[
                ("op", &[0x07]),
                ("conn", &0u32.to_le_bytes()),
                ("topic", b"/chatter"),
            ],
            &d,
        );
    };
    let time = |k: u32| {
        let ns = 1_000_000_000u64 + u64::from(k) * 1_000_000;
        let mut t = ((ns / 1_000_000_000) as u32).to_le_bytes().to_vec();
        t.extend_from_slice(&((ns % 1_000_000_000) as u32).to_le_bytes());
        t
    };
    let mut body = Vec::new();
    let mut chunk_pos = Vec::new();
    let mut infos = Vec::new();
    let first_record = 13 + 4096;
    let mut k = 0;
    while k < n {
        let m = per_chunk.min(n - k);
        let mut plain = Vec::new();
        conn_data(&mut plain);
        let mut index = Vec::new();
        for j in k..k + m {
            let text = format!("message {j}");
            let mut data = (text.len() as u32).to_le_bytes().to_vec();
            data.extend_from_slice(text.as_bytes());
            index.extend_from_slice(&time(j));
            index.extend_from_slice(&(plain.len() as u32).to_le_bytes());
            ros1_record(
                &mut plain,
                &[
                    ("op", &[0x02]),
                    ("conn", &0u32.to_le_bytes()),
                    ("time", &time(j)),
                ],
                &data,
            );
        }
        let stored = match compression {
            "bz2" => {
                use std::io::Write;
                let mut e = bzip2::write::BzEncoder::new(Vec::new(), bzip2::Compression::best());
                e.write_all(&plain).unwrap();
                e.finish().unwrap()
            }
            _ => plain.clone(),
        };
        let pos = first_record + body.len();
        chunk_pos.push(pos);
        ros1_record(
            &mut body,
            &[
                ("op", &[0x05]),
                ("compression", compression.as_bytes()),
                ("size", &(plain.len() as u32).to_le_bytes()),
            ],
            &stored,
        );
        ros1_record(
            &mut body,
            &[
                ("op", &[0x04]),
                ("ver", &1u32.to_le_bytes()),
                ("conn", &0u32.to_le_bytes()),
                ("count", &m.to_le_bytes()),
            ],
            &index,
        );
        infos.push((pos as u64, time(k), time(k + m - 1), m));
        k += m;
    }
    let index_pos = first_record + body.len();
    if indexed {
        conn_data(&mut body);
        for (pos, start, end, count) in &infos {
            let mut d = 0u32.to_le_bytes().to_vec();
            d.extend_from_slice(&count.to_le_bytes());
            ros1_record(
                &mut body,
                &[
                    ("op", &[0x06]),
                    ("ver", &1u32.to_le_bytes()),
                    ("chunk_pos", &pos.to_le_bytes()),
                    ("start_time", start),
                    ("end_time", end),
                    ("count", &1u32.to_le_bytes()),
                ],
                &d,
            );
        }
    }
    let mut out = b"#ROSBAG V2.0\n".to_vec();
    let mut header = Vec::new();
    let index_pos = if indexed { index_pos as u64 } else { 0 };
    ros1_record(
        &mut header,
        &[
            ("op", &[0x03]),
            ("index_pos", &index_pos.to_le_bytes()),
            (
                "conn_count",
                &(if indexed { 1u32 } else { 0 }).to_le_bytes(),
            ),
            (
                "chunk_count",
                &(if indexed { infos.len() as u32 } else { 0 }).to_le_bytes(),
            ),
        ],
        &[],
    );
    // The bag header record is padded to 4096 bytes.
    let pad = 4096 - header.len();
    header.truncate(header.len() - 4);
    header.extend_from_slice(&(pad as u32).to_le_bytes());
    header.extend(std::iter::repeat_n(b' ', pad));
    out.extend_from_slice(&header);
    assert_eq!(out.len(), first_record);
    out.extend_from_slice(&body);
    (out, chunk_pos)
}

fn ros1_unindexed(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let (b, _) = ros1_bag(40, 10, "none", false);
    vec![fx
        .input(dir, "killed.bag", &b, "")
        .var("ros1_messages", 40)
        .var("size", b.len())]
}

fn ros1_corrupt_bz2(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let (mut b, chunks) = ros1_bag(40, 20, "bz2", true);
    // A byte in the middle of the first chunk's compressed data.
    let mid = (chunks[0] + chunks[1]) / 2;
    b[mid] ^= 0x5a;
    b[mid + 1] ^= 0xa5;
    vec![fx
        .input(dir, "bitrot.bag", &b, "")
        .var("ros1_messages", 40)
        .var("chunk", chunks[0])]
}

fn ros1_cut(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let (b, chunks) = ros1_bag(40, 20, "none", true);
    let cut = chunks[1] + 200;
    // The bag header's index_pos field.
    let at = b.windows(10).position(|w| w == b"index_pos=").unwrap() + 10;
    let index_pos = u64::from_le_bytes(b[at..at + 8].try_into().unwrap());
    vec![fx
        .input(dir, "cut.bag", &b[..cut], "")
        .var("index_pos", index_pos)
        .var("size", cut)]
}

/// The messages of `fx` as a rosbag2 sqlite3 database (schema version 9:
/// `message_definitions` holds each type's text), then `sql` run on it.
fn db3_of(fx: &Fixtures, path: &Path, sql: &str) {
    let c = rusqlite::Connection::open(path).unwrap();
    c.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (9, 'jazzy');
         CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
         CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
           encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    )
    .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    let mut topics: Vec<String> = Vec::new();
    let mut types: Vec<String> = Vec::new();
    for m in &fx.msgs {
        let Some((ty, enc, text)) = &m.schema else {
            continue;
        };
        if !topics.contains(&m.topic) {
            topics.push(m.topic.clone());
            tx.execute(
                "INSERT INTO topics VALUES (?1, ?2, ?3, 'cdr', '', '')",
                rusqlite::params![topics.len() as i64, m.topic, ty],
            )
            .unwrap();
        }
        if !types.contains(ty) {
            types.push(ty.clone());
            tx.execute(
                "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, type_description_hash) VALUES (?1, ?2, ?3, '')",
                rusqlite::params![ty, enc, String::from_utf8_lossy(text)],
            )
            .unwrap();
        }
        let id = topics.iter().position(|t| *t == m.topic).unwrap() as i64 + 1;
        tx.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)",
            rusqlite::params![id, m.log_time as i64, m.data],
        )
        .unwrap();
    }
    tx.commit().unwrap();
    c.execute_batch(sql).unwrap();
}

fn db3_cases(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let whole = dir.join("whole.db3");
    db3_of(fx, &whole, "");
    let bad = dir.join("bad_rows.db3");
    // The NOT NULL constraint of rosbag2's table is what a broken tool
    // ignores: a table without it.
    db3_of(
        fx,
        &bad,
        "INSERT INTO messages (topic_id, timestamp, data) VALUES (999, 1700000000000000001, x'00010000');
         INSERT INTO messages (topic_id, timestamp, data) VALUES (999, 1700000000000000002, x'00010000');
         CREATE TABLE m2(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
         INSERT INTO m2 SELECT * FROM messages;
         INSERT INTO m2 (topic_id, timestamp, data) VALUES (1, NULL, x'00010000');
         DROP TABLE messages;
         ALTER TABLE m2 RENAME TO messages;
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
    );
    let garbage = dir.join("garbage.db3");
    std::fs::write(&garbage, b"this is no database, whatever its name says\n").unwrap();
    vec![
        fx.input_at(whole, "whole"),
        fx.input_at(bad, "bad-rows"),
        fx.input_at(garbage, "garbage"),
    ]
}

fn db3_short_blob(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    let p = dir.join("short_blob.db3");
    let t_bad = fx
        .msgs
        .iter()
        .filter(|m| m.topic == "/joint_states")
        .nth(100)
        .map(|m| m.log_time)
        .unwrap();
    db3_of(
        fx,
        &p,
        &format!(
            "UPDATE messages SET data = substr(data, 1, 12) WHERE timestamp = {t_bad} \
             AND topic_id = (SELECT id FROM topics WHERE name = '/joint_states');"
        ),
    );
    vec![fx.input_at(p, "").var("t_bad", t_bad)]
}

/// `data` as one zstd frame (rosbag2's message compression).
fn zstd_frame(data: &[u8]) -> Vec<u8> {
    zstd::bulk::compress(data, 3).unwrap()
}

/// A frame cut to half its length and a byte flipped: damaged.
fn damage(frame: &mut Vec<u8>) {
    frame.truncate(frame.len() / 2 + 2);
    let k = frame.len() - 1;
    frame[k] ^= 0x5a;
}

fn damaged_frame(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    // MCAP: the recording with every message compressed, the 50th on the
    // actual topic damaged.
    let mut msgs = fx.msgs.clone();
    let bad = msgs
        .iter()
        .enumerate()
        .filter(|(_, m)| m.topic == ACTUAL)
        .nth(50)
        .map(|(i, _)| i)
        .unwrap();
    for (i, m) in msgs.iter_mut().enumerate() {
        m.data = zstd_frame(&m.data);
        if i == bad {
            damage(&mut m.data);
        }
    }
    let t_mcap = msgs[bad].log_time;
    let mcap = write_msgs(fx, &msgs, WriteOptions::new().profile("ros2"));
    // sqlite3: the same as a .db3 without metadata.yaml, the 100th
    // /joint_states message damaged.
    let db = dir.join("frames.db3");
    db3_of(fx, &db, "");
    let c = rusqlite::Connection::open(&db).unwrap();
    let rows: Vec<(i64, Vec<u8>)> = c
        .prepare("SELECT id, data FROM messages ORDER BY id")
        .unwrap()
        .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let (bad_id, t_db): (i64, i64) = c
        .query_row(
            "SELECT m.id, m.timestamp FROM messages m JOIN topics t ON t.id = m.topic_id \
             WHERE t.name = '/joint_states' ORDER BY m.timestamp LIMIT 1 OFFSET 100",
            [],
            |r| Ok((r.get(0)?, r.get(1)?)),
        )
        .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    for (id, data) in rows {
        let mut frame = zstd_frame(&data);
        if id == bad_id {
            damage(&mut frame);
        }
        tx.execute(
            "UPDATE messages SET data = ?1 WHERE id = ?2",
            rusqlite::params![frame, id],
        )
        .unwrap();
    }
    tx.commit().unwrap();
    drop(c);
    vec![
        fx.input(dir, "frames.mcap", &mcap, "mcap")
            .var("topic", ACTUAL)
            .var("t_bad", t_mcap),
        fx.input_at(db, "db3")
            .var("topic", "/joint_states")
            .var("t_bad", t_db)
            .var("out", dir.join("frames_tables").display()),
    ]
}

fn file_compression_cut(fx: &Fixtures, dir: &Path) -> Vec<Input> {
    // Uncompressed chunks, as rosbag2 writes them under file compression;
    // cut after the first zstd blocks (128 KiB of data each).
    let plain = write_msgs(
        fx,
        &fx.msgs,
        WriteOptions::new()
            .profile("ros2")
            .compression(None)
            .chunk_size(Some(CHUNK_BYTES)),
    );
    let whole = zstd::stream::encode_all(&plain[..], 3).unwrap();
    let cut = &whole[..whole.len() * 6 / 10];
    vec![fx.input(dir, "run_0.mcap.zstd", cut, "")]
}

//! A recorder killed without warning (SIGKILL, power loss): `puma-record`
//! is killed at ten pseudo-random points of an hour-long run, and each time
//! `puma-analyze recover` on the `NAME.mcap.XXXXXX.partial` it left must
//! save every message of every complete chunk, never touch its input, and
//! give a file that `analyze` reads; the recovered `/joint_states` must be a
//! prefix, byte for byte, of an uninterrupted run with the same
//! `--start-time`.
//!
//! SIGINT and SIGTERM, which leave a valid, finished file, are
//! `tests/record/signals.rs` (with one SIGKILL and recover after 1 MiB);
//! this test is about where the kill falls.
//!
//! `PUMALAB_INTERRUPT_SEED=N` picks other kill points (the seed is printed).

// Shared with tests/record.rs (a crate root's `mod` would look in tests/).
#[path = "interop/cargo.rs"]
#[allow(dead_code)]
mod cargo;
#[path = "record/harness.rs"]
#[allow(dead_code)]
mod harness;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use harness::Dir;
use mcap::records::{op, Record};

/// `--start-time` of every run, Unix seconds.
const START_S: &str = "1700000000";
const KILLS: usize = 10;
const DEFAULT_SEED: u64 = 0x5eed_f1ab;
/// Kill points, ms after the start.
const KILL_MS: std::ops::Range<u64> = 200..3000;

/// What was left by one kill and what recover made of it.
struct Killed {
    k: usize,
    after: Duration,
    partial_bytes: u64,
    /// Complete chunk records in the partial file, and their messages (all,
    /// and on `/joint_states`).
    chunks: usize,
    chunk_messages: u64,
    chunk_joint_states: u64,
    /// Messages in the recovered file (all, `/joint_states`).
    recovered: Option<PathBuf>,
    messages: u64,
    joint_states: u64,
    samples: u64,
}

#[test]
fn sigkill_anywhere_loses_no_complete_chunk_and_recover_saves_them() {
    let t0 = Instant::now();
    let analyze = cargo::puma_analyze();
    let seed = std::env::var("PUMALAB_INTERRUPT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(DEFAULT_SEED);
    let mut rng = XorShift(seed | 1);
    let kill_at: Vec<Duration> = (0..KILLS)
        .map(|_| Duration::from_millis(KILL_MS.start + rng.next() % (KILL_MS.end - KILL_MS.start)))
        .collect();
    println!("seed {seed}: kills at {kill_at:?}");
    let d = Dir::new();

    // Record and kill in this thread; check each leftover in another while
    // the next run records.
    let (tx, rx) = std::sync::mpsc::channel::<(usize, Duration, String)>();
    let results = std::thread::scope(|s| {
        let checker = s.spawn(|| {
            rx.into_iter()
                .map(|(k, after, partial)| check_leftover(&d, &analyze, k, after, &partial))
                .collect::<Vec<Killed>>()
        });
        for (k, &after) in kill_at.iter().enumerate() {
            let target = format!("run{k}.mcap");
            let mut child = d.spawn(&[
                "proj1",
                "-o",
                &target,
                "--quiet",
                "--start-time",
                START_S,
                "--set",
                "duration=3600",
            ]);
            std::thread::sleep(after);
            child.kill().expect("SIGKILL");
            let status = child.wait().expect("waiting for puma-record");
            assert!(
                status.code().is_none(),
                "run {k} ended before the kill: {status}"
            );
            assert!(
                !d.path(&target).exists(),
                "run {k}: {target} exists after SIGKILL"
            );
            let partial: Vec<String> = d
                .entries(".")
                .into_iter()
                .filter(|n| n.starts_with(&format!("{target}.")) && n.ends_with(".partial"))
                .collect();
            assert_eq!(partial.len(), 1, "run {k}: leftovers {partial:?}");
            tx.send((k, after, partial[0].clone()))
                .expect("to the checker");
        }
        drop(tx);
        checker.join().expect("the checker panicked")
    });

    let t_kills = t0.elapsed();
    // The uninterrupted run, as long as the longest recovered one.
    let longest = results.iter().map(|r| r.joint_states).max().unwrap_or(0);
    assert!(longest > 0, "no kill left a /joint_states message on disk");
    let duration = format!("duration={}", longest as f64 / 1000.0);
    d.record(&[
        "proj1",
        "-o",
        "full.mcap",
        "--quiet",
        "--start-time",
        START_S,
        "--set",
        &duration,
    ])
    .ok();
    let t_full = t0.elapsed();
    let full = d.read("full.mcap");
    for r in &results {
        let Some(path) = &r.recovered else { continue };
        let recovered = std::fs::read(path).expect("reading the recovered file");
        let n = joint_states_are_a_prefix(&recovered, &full)
            .unwrap_or_else(|e| panic!("run {} (killed after {:?}): {e}", r.k, r.after));
        assert_eq!(n, r.joint_states);
    }

    println!("kill      partial     complete chunks (msgs, /joint_states)  recovered (msgs, /joint_states)  samples");
    for r in &results {
        println!(
            "{:>6} ms {:>10} B  {:>4} ({:>7}, {:>6})                 {:>8}, {:>6}                 {:>6}",
            r.after.as_millis(),
            r.partial_bytes,
            r.chunks,
            r.chunk_messages,
            r.chunk_joint_states,
            r.messages,
            r.joint_states,
            r.samples
        );
    }
    println!(
        "{KILLS} kills and checks {:.1} s, uninterrupted run {:.1} s, prefixes {:.1} s",
        t_kills.as_secs_f64(),
        (t_full - t_kills).as_secs_f64(),
        (t0.elapsed() - t_full).as_secs_f64()
    );
}

/// Recover on the leftover of kill `k`, and everything that must hold of it.
fn check_leftover(d: &Dir, analyze: &Path, k: usize, after: Duration, partial: &str) -> Killed {
    let before = d.read(partial);
    let (chunks, chunk_messages, chunk_joint_states) = complete_chunks(&before);
    let killed = Killed {
        k,
        after,
        partial_bytes: before.len() as u64,
        chunks,
        chunk_messages,
        chunk_joint_states,
        recovered: None,
        messages: 0,
        joint_states: 0,
        samples: 0,
    };
    let what = format!(
        "run {k} killed after {after:?} ({} bytes on disk)",
        before.len()
    );
    let out = format!("recovered{k}.mcap");
    let o = run(d, analyze, &["recover", partial, "-o", &out, "--json"]);
    if before.len() < 8 {
        // Nothing reached the disk (the recorder writes through a 1 MiB buffer).
        assert_eq!(o.status.code(), Some(1), "{what}: recover: {}", stderr(&o));
        println!("{what}: nothing to recover: {}", stderr(&o).trim());
        return killed;
    }
    // 4: the input was cut off, which is what it is.
    assert_eq!(o.status.code(), Some(4), "{what}: recover: {}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("recover --json");

    // The input is never written, not even when asked to.
    let link = d.path(&format!("link{k}.mcap"));
    std::os::unix::fs::symlink(d.path(partial), &link).expect("symlink");
    for target in [partial.to_string(), link.display().to_string()] {
        let o = run(d, analyze, &["recover", partial, "-o", &target, "--force"]);
        assert_eq!(
            o.status.code(),
            Some(1),
            "{what}: recover -o {target}: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("refusing to write over the input"),
            "{what}: recover -o {target}: {}",
            stderr(&o)
        );
    }
    assert!(
        d.read(partial) == before,
        "{what}: recover changed its input"
    );

    // Every message of every complete chunk, in a valid file.
    let buf = d.read(&out);
    let (messages, joint_states) =
        count_messages(&buf).unwrap_or_else(|e| panic!("{what}: {out}: {e}"));
    assert_eq!(
        report["messages"].as_u64(),
        Some(messages),
        "{what}: recover's report"
    );
    assert!(
        messages >= chunk_messages && joint_states >= chunk_joint_states,
        "{what}: recovered {messages} messages ({joint_states} /joint_states), the {chunks} complete chunks hold {chunk_messages} ({chunk_joint_states})"
    );

    // And `analyze` reads it: a whole file (0; 3 only with --fail-on-violation).
    let o = run(d, analyze, &["analyze", "--json", &out]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{what}: analyze {out}: {}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("analyze --json");
    let samples = v["tracking"]["joint"][0]["samples"].as_u64().unwrap_or(0);
    assert!(
        samples > 0 || joint_states == 0,
        "{what}: analyze found no samples:\n{v}"
    );
    assert_eq!(v["partial"], false, "{what}");

    std::fs::remove_file(d.path(partial)).expect("removing the partial file");
    Killed {
        recovered: Some(d.path(&out)),
        messages,
        joint_states,
        samples,
        ..killed
    }
}

fn run(d: &Dir, exe: &Path, args: &[&str]) -> Output {
    Command::new(exe)
        .args(args)
        .current_dir(d.path("."))
        .stdin(Stdio::null())
        .output()
        .expect("running puma-analyze")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The complete chunk records of a file cut anywhere, read here by their
/// opcode and length: (chunks, their messages, those on `/joint_states`).
fn complete_chunks(b: &[u8]) -> (usize, u64, u64) {
    let (mut chunks, mut messages, mut joint_states) = (0, 0, 0);
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut pos = 8usize;
    while pos + 9 <= b.len() {
        let opcode = b[pos];
        let len = u64::from_le_bytes(b[pos + 1..pos + 9].try_into().unwrap());
        let Some(end) = (pos as u64 + 9)
            .checked_add(len)
            .filter(|&e| e <= b.len() as u64)
        else {
            break; // cut off inside this record
        };
        let end = end as usize;
        if opcode == op::CHUNK {
            let Ok(Record::Chunk { header, data }) =
                mcap::parse_record(op::CHUNK, &b[pos + 9..end])
            else {
                panic!("complete chunk at {pos} does not parse");
            };
            chunks += 1;
            for r in mcap::read::ChunkReader::new(header, &data).expect("chunk") {
                match r.unwrap_or_else(|e| panic!("chunk at {pos}: {e}")) {
                    Record::Channel(c) => {
                        topics.insert(c.id, c.topic);
                    }
                    Record::Message { header, .. } => {
                        messages += 1;
                        if topics
                            .get(&header.channel_id)
                            .is_some_and(|t| t == "/joint_states")
                        {
                            joint_states += 1;
                        }
                    }
                    _ => {}
                }
            }
        }
        pos = end;
    }
    (chunks, messages, joint_states)
}

/// Messages in a whole MCAP file, CRCs checked, and those on
/// `/joint_states`; the statistics must agree.
fn count_messages(buf: &[u8]) -> Result<(u64, u64), String> {
    let opts = mcap::read::Options::ValidateChunkCrcs.into();
    let (mut all, mut js) = (0, 0);
    for m in mcap::MessageStream::new_with_options(buf, opts).map_err(|e| e.to_string())? {
        let m = m.map_err(|e| format!("message {all}: {e}"))?;
        all += 1;
        js += u64::from(m.channel.topic == "/joint_states");
    }
    let summary = mcap::Summary::read(buf)
        .map_err(|e| e.to_string())?
        .ok_or("no summary")?;
    let stats = summary.stats.ok_or("no statistics")?;
    if stats.message_count != all {
        return Err(format!(
            "statistics say {} messages, {all} read",
            stats.message_count
        ));
    }
    Ok((all, js))
}

/// Checks that the `/joint_states` of `recovered` are the first ones of
/// `full`, byte for byte (sequence, times, data); returns how many.
fn joint_states_are_a_prefix(recovered: &[u8], full: &[u8]) -> Result<u64, String> {
    let js = |buf| {
        mcap::MessageStream::new(buf)
            .expect("opening")
            .map(|m| m.expect("reading"))
            .filter(|m| m.channel.topic == "/joint_states")
    };
    let mut reference = js(full);
    let mut n = 0;
    for a in js(recovered) {
        let Some(b) = reference.next() else {
            return Err(format!(
                "{} /joint_states recovered, more than the uninterrupted run's {n}",
                n + 1
            ));
        };
        let key = |m: &mcap::Message| (m.sequence, m.log_time, m.publish_time);
        if key(&a) != key(&b) || a.data != b.data {
            return Err(format!(
                "recovered /joint_states #{n} differs from the uninterrupted run's: (seq, log, publish) {:?} vs {:?}, {} vs {} bytes",
                key(&a),
                key(&b),
                a.data.len(),
                b.data.len()
            ));
        }
        n += 1;
    }
    Ok(n)
}

/// xorshift64: the kill points, the same for a seed on every machine.
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
}

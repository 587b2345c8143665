//! Stopping a run: SIGINT and SIGTERM finish a valid file, SIGKILL leaves
//! the partial file, which `puma-analyze recover` turns into a valid one.

use std::process::{Command, Stdio};
use std::time::Duration;

use crate::harness::{send_signal, wait_for_partial, wait_with_timeout, Dir};
use crate::read::*;
use crate::{START_NS, START_S};

/// A run that would take an hour of simulated time.
const LONG: [&str; 8] = [
    "proj1",
    "-o",
    "run.mcap",
    "--quiet",
    "--start-time",
    START_S,
    "--set",
    "duration=3600",
];

/// A long run stopped by `signal` after about a second.
fn stopped_run_is_a_valid_finished_file(signal: &str, code: i32, quiet: bool) {
    let d = Dir::new();
    let mut args = vec![
        "proj1",
        "-o",
        "run.mcap",
        "--json",
        "--start-time",
        START_S,
        "--set",
        "duration=3600",
    ];
    if quiet {
        args.push("--quiet");
    }
    let child = d.spawn(&args);
    std::thread::sleep(Duration::from_millis(1000));
    send_signal(&child, signal);
    let r = wait_with_timeout(child, Duration::from_secs(60));
    assert_eq!(
        r.code(),
        Some(code),
        "exit status after SIG{signal}; stderr:\n{}",
        r.stderr
    );
    assert!(
        r.stderr.contains(&format!("stopped by SIG{signal}")),
        "stderr:\n{}",
        r.stderr
    );
    assert_eq!(d.entries("."), ["run.mcap"], "after SIG{signal}");

    let summary_json = json(r.stdout.lines().last().unwrap_or(""));
    assert_eq!(summary_json["interrupted"], true, "{summary_json}");
    let ticks = summary_json["ticks"]
        .as_u64()
        .expect("ticks in the --json summary");
    assert!(ticks > 10 && ticks < 3_600_001, "ticks = {ticks}");

    let buf = d.read("run.mcap");
    let s = summary(&buf);
    let stats = s.stats.as_ref().expect("statistics");
    let msgs = messages(&buf);
    assert_eq!(
        stats.message_count,
        msgs.len() as u64,
        "statistics vs messages read"
    );
    let counts = counts_by_topic(&buf);
    let every = |n: u64| ticks.div_ceil(n);
    for (topic, want) in [
        ("/joint_states", ticks),
        ("/joint_reference", ticks),
        ("/joint_actual", ticks),
        ("/ee_pose", ticks),
        ("/ee_pose_desired", ticks),
        ("/ee_twist", ticks),
        ("/ee_twist_desired", ticks),
        ("/tf", every(20)),
        ("/clock", every(10)),
        ("/tf_static", 1),
        ("/robot_description", 1),
    ] {
        assert_eq!(
            counts.get(topic).copied(),
            Some(want),
            "{topic} after {ticks} ticks"
        );
        assert_eq!(
            on(&msgs, topic).count() as u64,
            want,
            "{topic} messages read"
        );
    }
    let last = on(&msgs, "/joint_states").last().expect("joint states");
    assert_eq!(last.log_time, START_NS + (ticks - 1) * 1_000_000);
}

#[test]
fn sigint_stops_with_130_and_a_valid_finished_file() {
    stopped_run_is_a_valid_finished_file("INT", 130, false);
}

#[test]
fn sigterm_stops_with_143_and_a_valid_finished_file() {
    stopped_run_is_a_valid_finished_file("TERM", 143, true);
}

#[test]
fn sigkill_leaves_only_a_partial_file() {
    let d = Dir::new();
    let mut child = d.spawn(&LONG);
    // Killed once something reached the disk (and at least a second in).
    std::thread::sleep(Duration::from_millis(1000));
    wait_for_partial(&d, "run.mcap", 1, Duration::from_secs(60));
    child.kill().expect("SIGKILL");
    child.wait().expect("waiting for puma-record");
    let left = d.entries(".");
    assert_eq!(left.len(), 1, "left: {left:?}");
    let name = &left[0];
    let random = name
        .strip_prefix("run.mcap.")
        .and_then(|n| n.strip_suffix(".partial"));
    assert!(
        random.is_some_and(|r| r.len() == 6),
        "expected run.mcap.XXXXXX.partial, found {name}"
    );
    let buf = d.read(name);
    assert!(
        buf.starts_with(b"\x89MCAP0\r\n"),
        "{name} does not start with the MCAP magic"
    );
}

#[test]
fn recover_makes_the_partial_file_a_prefix_of_the_uninterrupted_run() {
    let d = Dir::new();
    let mut child = d.spawn(&LONG);
    // Wait for a few chunks to be on disk, then kill.
    let partial = wait_for_partial(&d, "run.mcap", 1 << 20, Duration::from_secs(120));
    child.kill().expect("SIGKILL");
    child.wait().expect("waiting for puma-record");

    let analyze = crate::cargo::puma_analyze();
    let o = Command::new(&analyze)
        .args(["recover", &partial, "-o", "recovered.mcap"])
        .current_dir(d.path("."))
        .stdin(Stdio::null())
        .output()
        .expect("running puma-analyze recover");
    let stderr = String::from_utf8_lossy(&o.stderr);
    // 4: a partial result (the file was cut), which is what it is.
    assert!(
        matches!(o.status.code(), Some(0 | 4)),
        "puma-analyze recover {partial}: {}\n{stderr}",
        o.status
    );
    let buf = d.read("recovered.mcap");
    let recovered = messages(&buf);
    assert_eq!(
        summary(&buf).stats.expect("statistics").message_count,
        recovered.len() as u64
    );
    let js = on(&recovered, "/joint_states").count();
    assert!(
        js > 1000,
        "only {js} joint states recovered from {} bytes",
        d.read(&partial).len()
    );

    // The same run, uninterrupted, just long enough: ticks 0..=js.
    let duration = format!("duration={}", js as f64 / 1000.0);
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
    let full = messages(&d.read("full.mcap"));
    let mut topics: Vec<&str> = recovered.iter().map(|m| m.topic.as_str()).collect();
    topics.sort();
    topics.dedup();
    assert!(
        topics.contains(&"/joint_states") && topics.len() == 11,
        "recovered topics {topics:?}"
    );
    for topic in topics {
        let (a, b): (Vec<&Msg>, Vec<&Msg>) =
            (on(&recovered, topic).collect(), on(&full, topic).collect());
        assert!(
            a.len() <= b.len(),
            "{topic}: {} recovered, {} in the full run",
            a.len(),
            b.len()
        );
        if let Some(k) = (0..a.len()).find(|&k| a[k] != b[k]) {
            panic!(
                "{topic}: recovered message #{k} differs from the uninterrupted run's:\n{:?}\n{:?}",
                a[k], b[k]
            );
        }
    }
}

//! The command line: `--set`, `--all`, `--start-time`, `--force`, the
//! temporary file, and the refusals of bad input.

use crate::harness::Dir;
use crate::read::*;
use crate::{START_NS, START_S};

#[test]
fn set_overrides_reach_the_metadata_and_the_first_joint_state() {
    let d = Dir::new();
    d.record(&[
        "proj2_tuned",
        "-o",
        "run.mcap",
        "--quiet",
        "--start-time",
        START_S,
        "--set",
        "controller=none",
        "--set",
        "duration=0.6",
        "--set",
        "initial.q=[0.0,0.0,-1.57]",
        "--set",
        "gains.kp=[800,600,200]",
    ])
    .ok();
    let buf = d.read("run.mcap");
    let md = metadata(&buf, "pumalab");
    assert_eq!(
        md.get("controller").map(String::as_str),
        Some("none"),
        "metadata: {md:?}"
    );
    assert_eq!(
        md["duration_s"].parse::<f64>().ok(),
        Some(0.6),
        "duration_s = {}",
        md["duration_s"]
    );
    assert_eq!(
        json(&md["gains.kp"]),
        serde_json::json!([800.0, 600.0, 200.0])
    );
    assert_eq!(
        json(&md["initial.q_rad"]),
        serde_json::json!([0.0, 0.0, -1.57])
    );
    assert_eq!(md["start_time_ns"], START_NS.to_string());

    // 0.6 s at 1 kHz: ticks 0..=600.
    assert_eq!(counts_by_topic(&buf)["/joint_states"], 601);
    let msgs = messages(&buf);
    let js: Vec<&Msg> = on(&msgs, "/joint_states").collect();
    assert_eq!(js.len(), 601);
    let (stamp, frame, names, q, qd, tau) = decode_joint_state(&js[0].data);
    assert_eq!(stamp, START_NS);
    assert_eq!(frame, "");
    assert_eq!(names, ["q1", "q2", "q3"]);
    assert_eq!(q, [0.0, 0.0, -1.57], "first /joint_states position");
    assert_eq!(qd, [0.0, 0.0, 0.0]);
    assert_eq!(tau.len(), 3);
}

#[test]
fn all_records_every_builtin_that_list_names() {
    let d = Dir::new();
    let list = d.record(&["--list"]).ok();
    let names: Vec<&str> = list
        .stdout
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert!(
        names.len() >= 7 && names.contains(&"proj2_tuned"),
        "--list printed:\n{}",
        list.stdout
    );

    // The directory does not exist yet: --all creates it.
    d.record(&["--all", "-o", "runs", "--quiet", "--start-time", START_S])
        .ok();
    let mut want: Vec<String> = names.iter().map(|n| format!("{n}.mcap")).collect();
    want.sort();
    assert_eq!(d.entries("runs"), want, "--all -o runs wrote these files");
    for name in &names {
        let buf = d.read(&format!("runs/{name}.mcap"));
        assert_eq!(
            metadata(&buf, "pumalab")["scenario"],
            *name,
            "runs/{name}.mcap records another scenario"
        );
        assert!(summary(&buf).stats.expect("statistics").message_count > 0);
    }
}

#[test]
fn same_start_time_gives_identical_bytes_and_another_shifts_every_stamp_exactly() {
    let d = Dir::new();
    let args = |out: &'static str, start: &'static str| {
        [
            "proj1",
            "-o",
            out,
            "--quiet",
            "--set",
            "duration=1.5",
            "--start-time",
            start,
        ]
    };
    d.record(&args("a.mcap", START_S)).ok();
    d.record(&args("b.mcap", START_S)).ok();
    // Half a second later: the nanosec field carries into sec at tick 500.
    d.record(&args("c.mcap", "1700000001.5")).ok();
    let (a, b, c) = (d.read("a.mcap"), d.read("b.mcap"), d.read("c.mcap"));
    assert!(
        a == b,
        "two runs with --start-time {START_S} differ ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    assert_ne!(a, c);

    const SHIFT_NS: u64 = 1_500_000_000;
    let (ma, mc) = (messages(&a), messages(&c));
    assert_eq!(ma.len(), mc.len());
    for (x, y) in ma.iter().zip(&mc) {
        assert_eq!(
            (&x.topic, x.sequence),
            (&y.topic, y.sequence),
            "message order differs"
        );
        assert_eq!(
            y.log_time,
            x.log_time + SHIFT_NS,
            "{} #{}: log_time",
            x.topic,
            x.sequence
        );
        assert_eq!(
            y.publish_time,
            x.publish_time + SHIFT_NS,
            "{} #{}: publish_time",
            x.topic,
            x.sequence
        );
        let (sx, sy) = (stamps(x), stamps(y));
        assert_eq!(
            sy,
            sx.iter().map(|s| s + SHIFT_NS).collect::<Vec<_>>(),
            "{} #{}: header stamps",
            x.topic,
            x.sequence
        );
    }
    // The simulation itself does not depend on the start time.
    for (x, y) in on(&ma, "/joint_states").zip(on(&mc, "/joint_states")) {
        assert_eq!(decode_joint_state(&x.data).3, decode_joint_state(&y.data).3);
    }
    for (buf, msgs, start) in [(&a, &ma, START_NS), (&c, &mc, START_NS + SHIFT_NS)] {
        let clock = on(msgs, "/clock").next().expect("a /clock message");
        assert_eq!(
            (clock.log_time, stamps(clock)[0]),
            (start, start),
            "first /clock message"
        );
        assert_eq!(metadata(buf, "pumalab")["start_time_ns"], start.to_string());
        assert_eq!(
            summary(buf).stats.expect("statistics").message_start_time,
            start
        );
    }
}

#[test]
fn existing_output_is_kept_without_force_and_replaced_with_it() {
    let d = Dir::new();
    let old = b"not a recording, and precious".to_vec();
    std::fs::write(d.path("run.mcap"), &old).unwrap();
    let r = d.record(&[
        "proj1",
        "-o",
        "run.mcap",
        "--quiet",
        "--set",
        "duration=0.2",
    ]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert!(
        r.stderr.contains("run.mcap") && r.stderr.contains("--force"),
        "stderr: {}",
        r.stderr
    );
    assert_eq!(d.read("run.mcap"), old, "the existing file was changed");
    assert_eq!(d.entries("."), ["run.mcap"], "something was left beside it");

    // --all refuses the same way, before recording anything.
    std::fs::create_dir(d.path("runs")).unwrap();
    std::fs::write(d.path("runs/proj3.mcap"), &old).unwrap();
    let r = d.record(&["--all", "-o", "runs", "--quiet"]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert_eq!(d.entries("runs"), ["proj3.mcap"]);
    assert_eq!(d.read("runs/proj3.mcap"), old);

    d.record(&[
        "proj1",
        "-o",
        "run.mcap",
        "--quiet",
        "--set",
        "duration=0.2",
        "--force",
    ])
    .ok();
    let buf = d.read("run.mcap");
    assert_eq!(counts_by_topic(&buf)["/joint_states"], 201);
    assert_eq!(d.entries("."), ["run.mcap", "runs"]);
}

#[test]
fn failing_runs_leave_neither_the_target_nor_a_partial_file() {
    let d = Dir::new();
    // Refused while loading: nothing is created.
    let r = d.record(&[
        "proj1",
        "-o",
        "out/run.mcap",
        "--quiet",
        "--set",
        "servo_rate=0",
    ]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert!(!d.path("out/run.mcap").exists());
    // Fails while recording (the state overflows to inf at the first
    // step): the temporary file was already written and must be gone.
    let r = d.record(&[
        "proj1",
        "-o",
        "out/run.mcap",
        "--quiet",
        "--set",
        "initial.qd=[1e200,1e200,1e200]",
    ]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert!(r.stderr.contains("non-finite"), "stderr: {}", r.stderr);
    assert_eq!(
        d.entries("out"),
        Vec::<String>::new(),
        "left behind in out/"
    );
    // And a failure with --force keeps the old file.
    std::fs::write(d.path("out/run.mcap"), b"old").unwrap();
    let r = d.record(&[
        "proj1",
        "-o",
        "out/run.mcap",
        "--quiet",
        "--force",
        "--set",
        "initial.qd=[1e200,1e200,1e200]",
    ]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert_eq!(d.entries("out"), ["run.mcap"]);
    assert_eq!(d.read("out/run.mcap"), b"old");
}

/// Runs `puma-record ARGS`, expects exit 1, nothing written, and every one
/// of `needles` in the message.
fn assert_refused(args: &[&str], needles: &[&str]) -> String {
    let d = Dir::new();
    let mut all = args.to_vec();
    all.extend(["-o", "run.mcap", "--quiet"]);
    let r = d.record(&all);
    assert_eq!(
        r.code(),
        Some(1),
        "puma-record {args:?}: expected exit 1\nstderr: {}",
        r.stderr
    );
    for n in needles {
        assert!(
            r.stderr.contains(n),
            "puma-record {args:?}: the message does not say `{n}`:\n{}",
            r.stderr
        );
    }
    let left: Vec<String> = d
        .entries(".")
        .into_iter()
        .filter(|e| e.contains(".mcap"))
        .collect();
    assert!(left.is_empty(), "puma-record {args:?} left {left:?}");
    r.stderr
}

#[test]
fn negative_gain_is_refused_naming_the_key() {
    assert_refused(
        &["proj2_tuned", "--set", "gains.kp=[800,-600,200]"],
        &["proj2_tuned", "gains.kp[1]", "-600"],
    );
}

#[test]
fn unknown_key_is_refused_naming_it() {
    assert_refused(
        &["proj2_tuned", "--set", "gains.kq=[1,2,3]"],
        &["proj2_tuned", "kq", "gains"],
    );
    assert_refused(&["proj1", "--set", "colour=blue"], &["proj1", "colour"]);
}

#[test]
fn unreachable_circle_is_refused_naming_the_point() {
    // Centre 0.8 (the report's typo, ERRATA): the start point (1.0, 0.35) m
    // is out of reach.
    assert_refused(
        &["proj2_tuned", "--set", "trajectory.centre=[0.8,0.35]"],
        &[
            "proj2_tuned",
            "`trajectory",
            "1.0000 m, 0.3500 m",
            "unreachable",
        ],
    );
}

#[test]
fn final_time_below_the_limits_bound_is_refused() {
    assert_refused(
        &["proj1", "--set", "trajectory.tf=1.0"],
        &["proj1", "trajectory.tf", "below the minimum"],
    );
}

#[test]
fn zero_servo_rate_is_refused() {
    assert_refused(
        &["proj1", "--set", "servo_rate=0"],
        &["proj1", "servo_rate", "got 0"],
    );
}

#[test]
fn missing_scenario_file_is_refused_naming_it() {
    assert_refused(
        &["no/such/dir/scenario.toml"],
        &["no/such/dir/scenario.toml", "No such file"],
    );
    assert_refused(
        &["no_such_builtin"],
        &["no_such_builtin", "built-in", "proj2_tuned"],
    );
}

/// Regression test: `Error::Io` shows its `source` in its message and also
/// returns it from `source()`, so `{:#}` printed the OS error twice
/// ("x.toml: No such file or directory (os error 2): No such file or
/// directory (os error 2)").
#[test]
fn missing_scenario_file_error_says_why_once() {
    let err = assert_refused(&["no/such/dir/scenario.toml"], &["No such file"]);
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn malformed_toml_is_refused_naming_the_file_and_line() {
    let d = Dir::new();
    std::fs::write(d.path("bad.toml"), "name = \"bad\"\nmodel = [\n").unwrap();
    let r = d.record(&["bad.toml", "-o", "run.mcap", "--quiet"]);
    assert_eq!(r.code(), Some(1), "stderr: {}", r.stderr);
    assert!(
        r.stderr.contains("bad.toml") && r.stderr.contains("line 2"),
        "stderr: {}",
        r.stderr
    );
    assert_eq!(d.entries("."), ["bad.toml"]);
}

//! `puma-analyze report` and `figures`: every figure of every built-in run
//! exists, is a PNG of the stated size, is not blank and has text; the
//! numbers in REPORT.md equal `analyze --json`'s for the same runs; the
//! report never overwrites a file it did not write.

use std::path::{Path, PathBuf};
use std::process::Command;

use pumalab::scenario::BUILTIN_SCENARIOS;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
}

fn report(dir: &Path) -> std::process::Output {
    bin()
        .args(["report", "-q", "--start-time", "1700000000", "-o"])
        .arg(dir)
        .output()
        .unwrap()
}

/// (width, height, variance of luminance, dark pixels in the top 6 %).
fn png_stats(path: &Path) -> (u32, u32, f64, usize) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let (w, h) = (info.width, info.height);
    let lum: Vec<f64> = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|p| {
            if ch >= 3 {
                (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0
            } else {
                p[0] as f64
            }
        })
        .collect();
    let mean = lum.iter().sum::<f64>() / lum.len() as f64;
    let var = lum.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / lum.len() as f64;
    let band = (h as f64 * 0.06) as usize * w as usize;
    let dark = lum[..band].iter().filter(|l| **l < 100.0).count();
    (w, h, var, dark)
}

#[test]
fn report_renders_every_figure_and_its_numbers_match_analyze() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let o = report(&out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (name, _) in BUILTIN_SCENARIOS {
        assert!(
            out.join("runs").join(format!("{name}.mcap")).is_file(),
            "{name}"
        );
        for kind in [
            "joint_angles",
            "torques",
            "velocity_acceleration",
            "operational",
            "position_error",
            "xy_path",
        ] {
            let p = out.join("figures").join(format!("{name}_{kind}.png"));
            let (w, h, var, dark) = png_stats(&p);
            assert_eq!((w, h), (1600, 1000), "{}", p.display());
            assert!(var > 100.0, "{} looks blank (variance {var})", p.display());
            assert!(
                dark > 500,
                "{}: no title text ({dark} dark pixels)",
                p.display()
            );
        }
    }
    for f in [
        "config_i_unit_rate_velocities.png",
        "config_ii_unit_rate_velocities.png",
        "config_iii_unit_rate_velocities.png",
        "cubic_test_profile.png",
        "proj3_timing_law.png",
        "proj1_tf_methods.png",
        "proj2_gain_tradeoff.png",
    ] {
        let (w, h, var, dark) = png_stats(&out.join("figures").join(f));
        assert!(
            w >= 1000 && h >= 700 && var > 100.0 && dark > 300,
            "{f}: {w}x{h}, variance {var}, {dark} dark"
        );
    }
    let captions = std::fs::read_to_string(out.join("figures/CAPTIONS.md")).unwrap();
    for fig in [
        "Figure 2",
        "Figure 5",
        "Figures 6-7",
        "Figure 10",
        "Figure 15",
        "Figure 18b",
        "Figure 19",
        "Figure 20b",
    ] {
        assert!(
            captions.contains(&format!("| {fig} |")),
            "{fig} missing from CAPTIONS.md"
        );
    }

    // REPORT.md's tables carry analyze --json's numbers (to the 4 digits printed).
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    for name in ["proj1", "proj2_tuned", "proj3"] {
        let o = bin()
            .args(["analyze", "--json"])
            .arg(out.join("runs").join(format!("{name}.mcap")))
            .output()
            .unwrap();
        assert!(o.status.success());
        let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let section = md
            .split(&format!("## {name}\n"))
            .nth(1)
            .unwrap()
            .split("\n## ")
            .next()
            .unwrap();
        let rows: Vec<Vec<String>> = section
            .lines()
            .filter(|l| l.starts_with("| "))
            .map(|l| {
                l.trim_matches('|')
                    .split('|')
                    .map(|c| c.trim().to_string())
                    .collect()
            })
            .collect();
        let close = |cell: &str, v: f64| {
            let c: f64 = cell
                .parse()
                .unwrap_or_else(|_| panic!("{name}: `{cell}` is not a number"));
            (c - v).abs() <= 5e-4 * v.abs().max(1e-300) + 1e-12
        };
        for jt in j["tracking"]["joint"].as_array().unwrap() {
            let n = jt["name"].as_str().unwrap();
            let row = rows
                .iter()
                .find(|r| r[0] == n)
                .unwrap_or_else(|| panic!("{name}: no row for {n}"));
            for (col, key) in [(1, "rms"), (2, "mean"), (3, "std"), (4, "max_abs")] {
                assert!(
                    close(&row[col], jt[key].as_f64().unwrap()),
                    "{name} {n} {key}: {} vs {}",
                    row[col],
                    jt[key]
                );
            }
        }
        for op in j["tracking"]["operational"].as_array().unwrap() {
            let a = op["axis"].as_str().unwrap();
            let row = rows.iter().find(|r| r[0] == a).unwrap();
            assert!(
                close(&row[1], op["rms"].as_f64().unwrap()),
                "{name} {a} rms"
            );
        }
        for t in j["tf"].as_array().unwrap() {
            let jn = t["joint"].as_str().unwrap();
            let row = rows
                .iter()
                .find(|r| {
                    r.len() > 10
                        && r[1].trim_end_matches(" *") == jn
                        && r[0] == t["move"].to_string()
                })
                .unwrap();
            assert!(
                close(&row[3], t["tf_vel"].as_f64().unwrap())
                    && close(&row[4], t["tf_acc"].as_f64().unwrap())
            );
            assert_eq!(row[5], t["binding"].as_str().unwrap_or("-"));
        }
        let n_viol = j["violations"].as_array().unwrap().len();
        assert_eq!(
            section.contains("Limit violations: none."),
            n_viol == 0,
            "{name}"
        );
    }
}

#[test]
fn report_never_overwrites_a_file_it_did_not_write() {
    use std::sync::atomic::AtomicBool;
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    std::fs::create_dir_all(&runs).unwrap();
    let s = pumalab::scenario::Scenario::load("proj1", &["duration=0.5".into()]).unwrap();
    pumalab::record::record_to_path(
        &s,
        &runs.join("proj1.mcap"),
        pumalab::record::RecordOptions::default(),
        false,
        &AtomicBool::new(false),
        &mut |_, _| {},
    )
    .unwrap();
    let with_runs = |out: &Path| {
        bin()
            .args(["report", "-q", "--runs"])
            .arg(&runs)
            .arg("-o")
            .arg(out)
            .output()
            .unwrap()
    };
    let out: PathBuf = tmp.path().join("r");
    std::fs::create_dir_all(out.join("figures")).unwrap();
    std::fs::write(
        out.join("figures/proj1_torques.png"),
        "not a figure of ours",
    )
    .unwrap();
    let o = with_runs(&out);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("not written by puma-analyze report"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("figures/proj1_torques.png")).unwrap(),
        "not a figure of ours"
    );
    assert!(!out.join("REPORT.md").exists());
    // Its own files it replaces: the same report twice.
    let out2 = tmp.path().join("r2");
    assert!(with_runs(&out2).status.success());
    let o = with_runs(&out2);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read_to_string(out2.join("REPORT.md"))
        .unwrap()
        .contains("## proj1"));
    // The recordings it was given are untouched and nothing else is in runs/.
    assert_eq!(std::fs::read_dir(&runs).unwrap().count(), 1);
}

/// Two recordings of one scenario in `--runs` once drew their figures into
/// the same staging files, and moving the second into place failed.
#[test]
fn two_recordings_of_one_scenario_each_get_their_figures_in_the_report() {
    use std::sync::atomic::AtomicBool;
    let tmp = tempfile::tempdir().unwrap();
    let runs = tmp.path().join("runs");
    for (file, duration) in [("a.mcap", "duration=0.5"), ("b.mcap", "duration=0.7")] {
        let s = pumalab::scenario::Scenario::load("proj1", &[duration.into()]).unwrap();
        pumalab::record::record_to_path(
            &s,
            &runs.join(file),
            pumalab::record::RecordOptions::default(),
            false,
            &AtomicBool::new(false),
            &mut |_, _| {},
        )
        .unwrap();
    }
    let out = tmp.path().join("r");
    let o = bin()
        .args(["report", "-q", "--runs"])
        .arg(&runs)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    let sections: Vec<&str> = md.split("\n## proj1\n").skip(1).collect();
    assert_eq!(sections.len(), 2, "{md}");
    // Each section shows its own run's figures, which exist, and no two
    // sections one figure.
    let mut seen = std::collections::BTreeSet::new();
    for s in &sections {
        let figs: Vec<&str> = s
            .split("](figures/")
            .skip(1)
            .map(|r| &r[..r.find(')').unwrap()])
            .collect();
        assert!(figs.iter().any(|f| f.ends_with("_torques.png")), "{figs:?}");
        for f in figs {
            assert!(out.join("figures").join(f).is_file(), "{f}");
            assert!(seen.insert(f.to_lowercase()), "{f} shown twice");
        }
    }
}

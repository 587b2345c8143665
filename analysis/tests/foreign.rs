//! `analyze` on a bag that a foreign tool wrote: Python `rosbags` writes a
//! rosbag2 directory (MCAP storage) with sinusoids whose tracking error,
//! lag, peaks and limit crossings are known in closed form
//! (`py/foreign_sinusoids.py`), and `analyze --json` must find them.

use std::f64::consts::PI;
use std::process::Command;

#[path = "../../tests/support/python.rs"]
mod python;

#[test]
fn analyze_finds_the_closed_form_statistics_of_a_rosbags_bag() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("bag");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/foreign_sinusoids.py");
    let o = python::command().arg(script).arg(&bag).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (f, d, rate, dur) = (
        p["f"].as_f64().unwrap(),
        p["d"].as_f64().unwrap(),
        p["rate"].as_f64().unwrap(),
        p["duration"].as_f64().unwrap(),
    );
    let w = 2.0 * PI * f;
    let (qd_lim, tau_lim) = (1.0, 30.0);
    let o = Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
        .args([
            "analyze",
            "--json",
            "--qd-max",
            &qd_lim.to_string(),
            "--tau-max",
            &tau_lim.to_string(),
        ])
        .arg(&bag)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["topics"]["actual"], "/joint_states");
    assert_eq!(j["topics"]["reference"], "/command");
    assert!((j["duration_s"].as_f64().unwrap() - dur).abs() < 1e-9);
    let dt = 1.0 / rate;
    for name in ["j1", "j2"] {
        let a = p["A"][name].as_f64().unwrap();
        let t = j["tracking"]["joint"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == name)
            .unwrap();
        // e = A (sin w(t+d) - sin wt) = 2 A sin(wd/2) cos(w(t + d/2)).
        let amp = 2.0 * a * (w * d / 2.0).sin();
        let rms = t["rms"].as_f64().unwrap();
        assert!(
            (rms - amp / 2f64.sqrt()).abs() < 2e-3 * amp,
            "{name} rms {rms} vs {}",
            amp / 2f64.sqrt()
        );
        assert!(
            (t["max_abs"].as_f64().unwrap() - amp).abs() < 1e-3 * amp,
            "{name} max"
        );
        assert!(t["mean"].as_f64().unwrap().abs() < 2e-3 * amp);
        assert!(
            (t["lag_s"].as_f64().unwrap() - d).abs() < 0.5 * dt,
            "{name} lag {}",
            t["lag_s"]
        );
    }
    // Velocity: only j1 (A w = 0.8 pi > 1) crosses |qdot| <= 1, around each
    // zero of sin(wt): intervals |cos(wt)| > c with c = 1 / (A w).
    let v: Vec<&serde_json::Value> = j["violations"].as_array().unwrap().iter().collect();
    let vel: Vec<_> = v.iter().filter(|x| x["kind"] == "velocity").collect();
    assert_eq!(vel.len(), 1, "{v:?}");
    assert_eq!(vel[0]["joint"], "j1");
    let a1 = p["A"]["j1"].as_f64().unwrap();
    let c = qd_lim / (a1 * w);
    let half_width = (c.acos()) / w; // |cos(w t)| > c for |t - k pi/w| < acos(c)/w
    let period = PI / w;
    let n_int = (dur / period).floor() as u64 + 1;
    assert_eq!(vel[0]["n_intervals"].as_u64().unwrap(), n_int);
    // The first interval starts at t = 0 and the last ends at t = dur: both are halves.
    let want = half_width * 2.0 * (n_int - 1) as f64;
    let got = vel[0]["duration_s"].as_f64().unwrap();
    assert!(
        (got - want).abs() < (n_int as f64 + 1.0) * dt,
        "velocity duration {got} vs {want}"
    );
    assert!((vel[0]["peak"].as_f64().unwrap().abs() - a1 * w).abs() < 1e-6);
    // Torque: no commanded torque in the bag, so the measured effort is
    // checked (T_j1 = 40 > 30 N m crosses, T_j2 = 12 does not).
    let tau: Vec<_> = v.iter().filter(|x| x["kind"] == "torque").collect();
    assert_eq!(tau.len(), 1);
    assert_eq!(tau[0]["joint"], "j1");
    let t1 = p["T"]["j1"].as_f64().unwrap();
    let s = tau_lim / t1;
    let each = (PI - 2.0 * s.asin()) / w; // |sin(wt)| > s
    let n_tau = (dur / period).round() as u64;
    assert_eq!(tau[0]["n_intervals"].as_u64().unwrap(), n_tau);
    assert!(
        (tau[0]["duration_s"].as_f64().unwrap() - n_tau as f64 * each).abs()
            < (n_tau as f64 + 1.0) * dt
    );
    assert!(j["analysis_warnings"].is_null());
    assert!(j["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("effort")));
    // Operational: the desired pose runs d ahead on a circle of radius r.
    let r = p["r"].as_f64().unwrap();
    let x = j["tracking"]["operational"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["axis"] == "x")
        .unwrap();
    let amp = 2.0 * r * (w * d / 2.0).sin();
    assert!((x["rms"].as_f64().unwrap() - amp / 2f64.sqrt()).abs() < 2e-3 * amp);
    let alpha = j["tracking"]["operational"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["axis"] == "alpha")
        .unwrap();
    assert!(
        (alpha["mean"].as_f64().unwrap() - w * d).abs() < 1e-9,
        "alpha error is w d"
    );
}

/// `analyze --json` on `bag` with extra flags: the joints' tracking entries.
fn joint_stats(bag: &std::path::Path, flags: &[&str]) -> Vec<serde_json::Value> {
    let o = Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
        .args(["analyze", "--json"])
        .args(flags)
        .arg(bag)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    j["tracking"]["joint"].as_array().unwrap().clone()
}

/// Issue 14: three joints with a reference sin(pi t) (period 2 s) and the
/// actual 0.02 s behind; the lag came out 0.020 s for two joints and a
/// period off (-1.980 s) for the third. Every joint's lag is 0.020 s, with
/// the default bound (a quarter period), with a bound wider than a period
/// (the peak nearest zero), and null with the reason under a bound below it.
#[test]
fn the_lag_of_a_periodic_reference_is_the_peak_nearest_zero_on_every_joint() {
    if !python::ready(&["rosbags", "numpy"]) {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let bag = tmp.path().join("bag");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/py/foreign_periodic.py");
    let o = python::command().arg(script).arg(&bag).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (d, period) = (p["d"].as_f64().unwrap(), p["period"].as_f64().unwrap());
    let names: Vec<&str> = p["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap())
        .collect();
    for (flags, bound) in [(&[][..], period / 4.0), (&["--max-lag", "2.4"][..], 2.4)] {
        let stats = joint_stats(&bag, flags);
        assert_eq!(stats.len(), 3, "{stats:?}");
        for (s, name) in stats.iter().zip(&names) {
            assert_eq!(s["name"], *name);
            let lag = s["lag_s"]
                .as_f64()
                .unwrap_or_else(|| panic!("{flags:?}: {s}"));
            assert!((lag - d).abs() < 1e-3, "{flags:?} {name}: lag {lag} s");
            assert!(s["lag_reason"].is_null(), "{s}");
            let b = s["lag_bound_s"].as_f64().unwrap();
            assert!(
                (b - bound).abs() < 0.05 * bound,
                "{flags:?} {name}: bound {b}"
            );
        }
    }
    for s in joint_stats(&bag, &["--max-lag", "0.01"]) {
        assert!(s["lag_s"].is_null(), "{s}");
        let why = s["lag_reason"].as_str().unwrap();
        assert!(
            why.contains("search bound") && why.contains("--max-lag"),
            "{why}"
        );
    }
    // The text report says why.
    let o = Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
        .args(["analyze", "--max-lag", "0.01"])
        .arg(&bag)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("No lag for j1: the correlation is highest at the search bound"),
        "{text}"
    );
    // A bound must be a positive number of seconds.
    let o = Command::new(env!("CARGO_BIN_EXE_puma-analyze"))
        .args(["analyze", "--max-lag", "0"])
        .arg(&bag)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

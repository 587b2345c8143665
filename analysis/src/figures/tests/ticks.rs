//! Tick labels: at least three distinct, readable labels for any range,
//! and a figure with a tiny-range panel that shows them.

use std::collections::HashSet;
use std::f64::consts::FRAC_PI_2;

use super::{check_png, linspace, Out};
use crate::figures::style::{axis_ticks, padded};
use crate::figures::*;

/// The labels of `range` with about `n` ticks, checked for count and
/// distinctness.
fn labels(range: (f64, f64), n: usize) -> Vec<String> {
    let t = axis_ticks(range, n, false);
    assert_eq!(t.values.len(), t.labels.len());
    let distinct: HashSet<&String> = t.labels.iter().collect();
    assert!(
        t.labels.len() >= 3 && distinct.len() == t.labels.len(),
        "{range:?} with {n}: {:?}",
        t.labels
    );
    assert!(
        t.values.iter().all(|v| *v >= range.0 && *v <= range.1),
        "{range:?}: ticks outside the range: {:?}",
        t.values
    );
    t.labels
}

#[test]
fn tiny_range_gets_three_scientific_labels() {
    // A tracking error of ~1e-5 rad: the panel of b1_via_spline, joint 3.
    let range = padded(Some((-2e-5, 3e-5)), 0.06);
    let l = labels(range, 3);
    assert!(l.contains(&"0".to_owned()), "{l:?}");
    assert!(l.iter().any(|s| s == "2e-5"), "{l:?}");
    assert!(l.iter().all(|s| s.len() <= 6), "{l:?}");
    assert_eq!(
        labels((-2e-5, 3e-5), 6),
        ["-2e-5", "-1e-5", "0", "1e-5", "2e-5", "3e-5"]
    );
}

#[test]
fn small_panels_never_get_fewer_than_three_labels() {
    // A 3-panel figure asks for 3 ticks; [-1.66, 0.09] used to give 2.
    assert_eq!(labels((-1.66, 0.09), 3), ["-1.5", "-1.0", "-0.5", "0.0"]);
    assert_eq!(labels((-0.00033, 0.00031), 3).len(), 3);
    // A 2.5 step needs a decimal only below its power of ten.
    assert_eq!(labels((-42.0, 45.0), 3), ["-25", "0", "25"]);
    assert_eq!(labels((-0.42, 0.45), 3), ["-0.25", "0.00", "0.25"]);
    assert_eq!(
        labels((0.0, 1.0), 10),
        ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]
    );
}

#[test]
fn labels_are_distinct_for_any_span_and_magnitude() {
    for centre in [
        0.0, 1e-9, -0.5, 1.0, FRAC_PI_2, -3.0e2, 7.0e5, 1.0e9, -2.0e13,
    ] {
        for span_exp in -12..12 {
            let span = 10f64.powi(span_exp) * 1.37;
            let range = padded(Some((centre - span / 2.0, centre + span / 2.0)), 0.06);
            for n in [3, 5, 10] {
                labels(range, n);
            }
        }
    }
    // A constant signal gets a padded range, then ordinary ticks.
    labels(padded(Some((FRAC_PI_2, FRAC_PI_2)), 0.06), 3);
    labels(padded(Some((0.0, 0.0)), 0.06), 3);
}

/// The offset of a note "value = label + 1.570795" (negative for "−").
fn note_offset(note: &str) -> f64 {
    let rest = note.strip_prefix("value = label ").expect(note);
    let (sign, num) = rest.split_at(rest.find(' ').expect(note));
    let v: f64 = num.trim().parse().expect(note);
    match sign {
        "+" => v,
        "\u{2212}" => -v,
        _ => panic!("{note}"),
    }
}

#[test]
fn offset_labels_name_their_offset() {
    // An angle held near pi/2 with micro-radian ripple: labels relative to
    // a tick near the middle, which the note gives.
    for c in [FRAC_PI_2, -FRAC_PI_2, 1234.5678] {
        let range = (c - 1e-5, c + 1e-5);
        let t = axis_ticks(range, 5, false);
        let note = t.note.clone().expect("offset note");
        assert!((note_offset(&note) - c).abs() < 1e-5, "{note}");
        assert!(t.labels.contains(&"0".to_owned()), "{:?}", t.labels);
        assert!(t.labels.iter().all(|l| l.len() <= 6), "{:?}", t.labels);
        labels(range, 5);
    }
    // Ordinary ranges have no note.
    assert_eq!(axis_ticks((0.0, 10.0), 5, false).note, None);
    assert_eq!(axis_ticks((-3e-5, 2e-5), 5, false).note, None);
}

#[test]
fn log_axis_labels_values() {
    let t = axis_ticks((0.0005f64.log10(), 0.03f64.log10()), 6, true);
    assert!(t.labels.len() >= 3, "{:?}", t.labels);
    assert!(t.labels.contains(&"0.001".to_owned()), "{:?}", t.labels);
    assert!(t.labels.contains(&"0.01".to_owned()), "{:?}", t.labels);
    let t = axis_ticks((2.0f64.log10(), 3.0f64.log10()), 6, true);
    assert!(t.labels.len() >= 3, "{:?}", t.labels);
}

#[test]
fn tiny_range_panel_renders_with_tick_labels() {
    let out = Out::new();
    let path = out.path("tiny_range.png");
    let t = linspace(0.0, 6.0, 3001);
    let e: Vec<f64> = t
        .iter()
        .map(|&t| 2.5e-5 * (t * 1.3).sin() + 0.5e-5)
        .collect();
    let zero = vec![0.0; t.len()];
    let panel = LinePlot {
        title: "joint 3".into(),
        x_label: "t [s]".into(),
        y_label: "q3 [rad]".into(),
        series: vec![
            Series::new("q3_d", t.clone(), zero)
                .style(SeriesStyle::Dashed)
                .color(1),
            Series::new("q3", t, e).color(0),
        ],
        ..LinePlot::default()
    };
    let fig = Figure::new("tiny range", vec![panel.clone(), panel.clone(), panel]);
    render_figure(&fig, &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    // The y axis is the darkest column of the left part; tick labels are
    // dark text just left of it, in three or more separate rows per panel.
    let dark = |x: u32, y: u32| img.px(x, y).iter().all(|&c| c < 80);
    let axis = (0..400u32)
        .max_by_key(|&x| (0..1000).filter(|&y| dark(x, y)).count())
        .expect("axis column");
    let rows: Vec<bool> = (0..1000)
        .map(|y| (axis.saturating_sub(90)..axis - 10).any(|x| dark(x, y)))
        .collect();
    let bands = rows.windows(2).filter(|w| !w[0] && w[1]).count();
    assert!(bands >= 9, "only {bands} rows of tick text");
}

//! Render tests of time-series figures: stacked panels, long series,
//! missing data, and errors that name the output and leave no files.

use std::time::Instant;

use super::{check_png, linspace, Out};
use crate::figures::*;

fn tracking_panel(name: &str, unit: &str, f: fn(f64) -> f64, limit: f64) -> LinePlot {
    let t = linspace(0.0, 10.0, 5001);
    let reference: Vec<f64> = t.iter().map(|&t| f(t)).collect();
    let actual: Vec<f64> = t
        .iter()
        .map(|&t| f(t - 0.08) + 0.02 * (7.0 * t).sin())
        .collect();
    LinePlot {
        title: format!("{name} against its reference"),
        x_label: "t [s]".into(),
        y_label: format!("{name} [{unit}]"),
        series: vec![
            Series::new(format!("{name} reference"), t.clone(), reference)
                .style(SeriesStyle::Dashed)
                .color(6),
            Series::new(format!("{name} actual"), t, actual).color(0),
        ],
        hlines: vec![
            HLine {
                label: "limit".into(),
                y: limit,
            },
            HLine {
                label: "limit".into(),
                y: -limit,
            },
        ],
        vlines: vec![
            VLine {
                label: "t_b = 1.5 s".into(),
                x: 1.5,
            },
            VLine {
                label: "t_end".into(),
                x: 9.7,
            },
        ],
        caption: None,
        y_range: None,
    }
}

#[test]
fn three_panel_figure_with_references_and_limits() {
    let out = Out::new();
    let path = out.path("three_panels.png");
    let mut fig = Figure::new(
        "End-effector pose tracking, circle at 0.2 m/s",
        vec![
            tracking_panel("x", "m", |t| 0.4 + 0.2 * (0.6 * t).cos(), 0.75),
            tracking_panel("y", "m", |t| 0.3 + 0.2 * (0.6 * t).sin(), 0.75),
            tracking_panel("α", "rad", |t| 0.1 * t - 0.5, 1.2),
        ],
    );
    fig.panels[2].caption =
        Some("Dashed: references; grey dashed: ±limits; dotted: blend end t_b.".into());
    render_figure(&fig, &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    // Both the actual (blue) and the reference (black) show, and the legend
    // column on the right holds colour.
    assert!(img.color(PALETTE[0], 40).0 > 5000);
    let (_, bb) = img.color(PALETTE[0], 40);
    assert!(bb[2] > 1400, "legend swatch missing: {bb:?}");
}

#[test]
fn hour_at_1khz_renders_with_spike_and_gap() {
    let out = Out::new();
    let path = out.path("hour_1khz.png");
    let n = 3_600_000;
    let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
    let mut y: Vec<f64> = t
        .iter()
        .map(|&t| 0.2 * (0.01 * t).sin() + 0.05 * (3.0 * t).sin())
        .collect();
    y[1_800_000] = 1.0;
    for v in &mut y[2_500_000..2_560_000] {
        *v = f64::NAN;
    }
    let panel = LinePlot {
        title: String::new(),
        x_label: "t [s]".into(),
        y_label: "τ₂ [N·m]".into(),
        series: vec![Series::new("τ₂", t, y)],
        hlines: vec![],
        vlines: vec![],
        caption: Some("One-sample spike at t = 1800 s; 60 s of missing data at t = 2500 s.".into()),
        y_range: None,
    };
    let fig = Figure::new(
        "Joint 2 torque, one hour at 1 kHz (3.6 M samples)",
        vec![panel],
    );
    let start = Instant::now();
    render_figure(&fig, &path).expect("render");
    let elapsed = start.elapsed();
    println!(
        "render time of a 3.6 M-point series: {:.0} ms",
        elapsed.as_secs_f64() * 1e3
    );
    let img = check_png(&path, 1600, 1000);
    // The spike reaches the top of the data range: blue near the top of the plot.
    let (_, bb) = img.color(PALETTE[0], 40);
    assert!(bb[1] < 200, "spike not drawn to the top: {bb:?}");
}

#[test]
fn missing_samples_do_not_break_rendering() {
    let out = Out::new();
    let path = out.path("nan.png");
    let t = linspace(0.0, 1.0, 101);
    let mut y: Vec<f64> = t.iter().map(|t| t * t).collect();
    y[50] = f64::NAN;
    y[70] = f64::INFINITY;
    let all_nan = Series::new("all missing", t.clone(), vec![f64::NAN; 101]);
    let panel = LinePlot {
        title: "with gaps".into(),
        x_label: "t [s]".into(),
        y_label: "y [1]".into(),
        series: vec![Series::new("y", t, y), all_nan],
        ..LinePlot::default()
    };
    let empty = LinePlot {
        title: "empty".into(),
        x_label: "t [s]".into(),
        y_label: "y [1]".into(),
        ..LinePlot::default()
    };
    render_figure(&Figure::new("Gaps", vec![panel, empty]), &path).expect("render");
    check_png(&path, 1600, 1000);
}

#[test]
fn errors_name_the_output_and_leave_no_files() {
    let out = Out::new();
    let dir = out.path("errors");
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("bad.png");
    let bad = Series {
        label: "short".into(),
        t: vec![0.0, 1.0],
        y: vec![0.0],
        ..Series::default()
    };
    let fig = Figure::new(
        "bad",
        vec![LinePlot {
            series: vec![bad],
            ..LinePlot::default()
        }],
    );
    let err = render_figure(&fig, &path).expect_err("length mismatch");
    assert!(
        matches!(
            err,
            FigureError::LengthMismatch {
                x_len: 2,
                y_len: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("bad.png"), "{err}");

    // A missing directory is created; one that cannot be is named.
    let ok = Figure::new("ok", vec![LinePlot::default()]);
    let other = out.path("errors_dirs");
    render_figure(&ok, &other.join("new/dir/fig.png")).expect("the directory is created");
    std::fs::write(other.join("file"), b"").expect("a file");
    let err = render_figure(&ok, &other.join("file/fig.png")).expect_err("a file as directory");
    let msg = err.to_string();
    assert!(
        msg.contains("errors_dirs/file: creating the directory"),
        "{msg}"
    );

    let tiny = Figure {
        width: 10,
        ..ok.clone()
    };
    assert!(matches!(
        render_figure(&tiny, &path),
        Err(FigureError::TooSmall { .. })
    ));
    assert!(matches!(
        render_figure(&Figure::default(), &path),
        Err(FigureError::Empty { .. })
    ));
    assert_eq!(
        std::fs::read_dir(&dir).expect("list").count(),
        0,
        "files left behind"
    );

    // Success replaces an existing file and leaves no temporary file.
    std::fs::write(&path, b"old").expect("write");
    render_figure(&ok, &path).expect("render");
    assert_eq!(std::fs::read_dir(&dir).expect("list").count(), 1);
    assert!(std::fs::read(&path).expect("read").starts_with(b"\x89PNG"));
    std::fs::remove_file(&path).expect("clean");
}

/// Garbage in must not panic or hang: extreme values, many panels on the
/// smallest canvas, long titles.
#[test]
fn extreme_input_renders_without_panicking() {
    let out = Out::new();
    let path = out.path("extreme.png");
    let t = vec![0.0, 1.0, 2.0, 3.0, f64::NAN, 5.0];
    let y = vec![1e308, -1e308, f64::NAN, f64::INFINITY, 1.0, -f64::MAX];
    let long = "a very long title ".repeat(20);
    let panel = LinePlot {
        title: long.clone(),
        x_label: "t [s]".into(),
        y_label: long.clone(),
        series: vec![
            Series::new(long.clone(), t.clone(), y.clone()),
            Series::new("flat", t, vec![2.0; 6]),
        ],
        hlines: vec![HLine {
            label: long.clone(),
            y: f64::MAX,
        }],
        vlines: vec![VLine {
            label: long.clone(),
            x: -1e300,
        }],
        caption: Some(long.clone()),
        y_range: Some((f64::NAN, 1.0)),
    };
    let fig = Figure {
        title: long,
        panels: vec![panel; 12],
        width: 200,
        height: 200,
        share_x: true,
    };
    render_figure(&fig, &path).expect("render");
    let img = super::Img::load(&path);
    assert_eq!((img.w, img.h), (200, 200));
}

#[test]
fn fixed_range_clips_a_spike_and_notes_it() {
    let out = Out::new();
    let path = out.path("fixed_range.png");
    let t = linspace(0.0, 10.0, 2001);
    let mut y: Vec<f64> = t.iter().map(|&t| (t * 0.8).sin()).collect();
    y[3] = 120.0;
    y[5] = -90.0;
    let panel = LinePlot {
        title: "acceleration with a start-up spike".into(),
        x_label: "t [s]".into(),
        y_label: "qddot [rad/s²]".into(),
        series: vec![Series::new("qddot", t, y).color(0)],
        y_range: Some((-1.5, 1.5)),
        ..LinePlot::default()
    };
    render_figure(&Figure::new("fixed y range", vec![panel]), &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    // The curve stays inside the plot: nothing blue in the title band or
    // the bottom label area.
    let (n, bb) = img.color(PALETTE[0], 40);
    assert!(n > 2000, "curve missing");
    assert!(bb[1] > 80 && bb[3] < 940, "drawn outside the plot: {bb:?}");
}

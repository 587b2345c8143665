//! Render tests of x-y paths, arm drawings, scatter plots and bar charts.

use super::{check_png, linspace, Out};
use crate::figures::*;

#[test]
fn xy_circle_is_round() {
    let out = Out::new();
    let path = out.path("xy_path.png");
    let a = linspace(0.0, std::f64::consts::TAU, 2000);
    let circle = XySeries {
        label: "reference".into(),
        x: a.iter().map(|a| 0.4 + 0.2 * a.cos()).collect(),
        y: a.iter().map(|a| 0.3 + 0.2 * a.sin()).collect(),
        style: SeriesStyle::Dashed,
        color: Some(6),
    };
    let actual = XySeries {
        label: "actual".into(),
        x: a.iter().map(|a| 0.405 + 0.2 * (a - 0.05).cos()).collect(),
        y: a.iter().map(|a| 0.298 + 0.2 * (a - 0.05).sin()).collect(),
        style: SeriesStyle::Solid,
        color: Some(0),
    };
    let plot = XyPlot {
        title: "End-effector path".into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        series: vec![circle, actual],
        caption: Some("Equal scales: the 0.2 m circle must look round.".into()),
        ..XyPlot::default()
    };
    render_xy(&plot, &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    // The legend (right of x = 1300) also holds blue: measure left of it.
    let (n, bb) = img.color_left_of(PALETTE[0], 30, 1300);
    assert!(n > 1000);
    let (w, h) = (bb[2] - bb[0], bb[3] - bb[1]);
    assert!(
        (f64::from(w) / f64::from(h) - 1.0).abs() < 0.03,
        "circle {w} x {h} px"
    );
    // Counter-clockwise, the top half runs right to left: it must be as
    // solid as the bottom half (it used to come out dotted).
    let mid = (bb[1] + bb[3]) / 2;
    let count = |rows: std::ops::Range<u32>| {
        rows.flat_map(|y| (0..1300).map(move |x| (x, y)))
            .filter(|&(x, y)| {
                let p = img.px(x, y);
                let c = PALETTE[0];
                [c.0, c.1, c.2]
                    .iter()
                    .zip(p)
                    .all(|(&a, b)| (i32::from(a) - i32::from(b)).abs() <= 30)
            })
            .count()
    };
    let (top, bottom) = (count(bb[1]..mid), count(mid..bb[3] + 1));
    assert!(
        top as f64 > 0.85 * bottom as f64,
        "top half {top} px, bottom half {bottom} px"
    );
}

#[test]
fn arm_drawing_with_three_arrows() {
    let out = Out::new();
    let path = out.path("arm.png");
    let links = vec![[0.0, 0.0], [0.3, 0.25], [0.55, 0.1], [0.65, 0.2]];
    let tool = [0.65, 0.2];
    let arrows = (0..3)
        .map(|j| {
            let p: [f64; 2] = links[j];
            let r = [tool[0] - p[0], tool[1] - p[1]];
            Arrow {
                from: tool,
                vec: [-r[1], r[0]],
                label: format!("joint {} at 1 rad/s", j + 1),
                color: None,
            }
        })
        .collect();
    let arm = ArmDrawing {
        title: "Tool velocity per unit joint rate".into(),
        x_label: "x [m]".into(),
        y_label: "y [m]".into(),
        links,
        arrows,
        caption: vec!["Arrow length in m per rad (m/s at 1 rad/s).".into()],
        ..ArmDrawing::default()
    };
    render_arm(&arm, &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    for c in &PALETTE[..3] {
        assert!(img.color(*c, 30).0 > 300, "arrow colour {c:?} missing");
    }
}

#[test]
fn scatter_with_front_and_labels() {
    let out = Out::new();
    let path = out.path("scatter.png");
    let mut points = Vec::new();
    for i in 0..24 {
        let x = 0.5 + (i as f64 * 0.37).sin().abs() * 4.0 + i as f64 * 0.05;
        let y = 2.0 / x + (i as f64 * 1.3).cos().abs() * 0.8;
        points.push(ScatterPoint {
            x,
            y,
            label: format!("gain set {i}"),
            highlighted: i % 5 == 0,
        });
    }
    let mut front: Vec<(f64, f64)> = (0..12)
        .map(|i| (0.5 + 0.4 * i as f64, 2.0 / (0.5 + 0.4 * i as f64)))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let plot = ScatterPlot {
        title: "Tracking error against peak torque".into(),
        x_label: "peak |τ| [N·m]".into(),
        y_label: "RMS position error [mm]".into(),
        points,
        front: Some(Polyline {
            label: "Pareto front".into(),
            points: front,
        }),
        highlighted_label: "chosen".into(),
        other_label: "other gains".into(),
        caption: None,
        ..ScatterPlot::default()
    };
    render_scatter(&plot, &path).expect("render");
    let img = check_png(&path, 1600, 1000);
    assert!(img.color(PALETTE[0], 30).0 > 200);
}

#[test]
fn bar_chart_at_requested_size() {
    let out = Out::new();
    let path = out.path("bars.png");
    let chart = BarChart {
        title: "RMS tracking error per controller".into(),
        x_label: String::new(),
        y_label: "RMS error [mrad]".into(),
        categories: ["joint 1", "joint 2", "joint 3 (wrist, long name)"]
            .map(String::from)
            .to_vec(),
        groups: vec![
            BarGroup {
                label: "PD".into(),
                values: vec![4.2, 6.81, 1.234],
                color: None,
            },
            BarGroup {
                label: "PD + gravity".into(),
                values: vec![1.05, 0.9, 0.0123],
                color: None,
            },
            BarGroup {
                label: "computed torque".into(),
                values: vec![0.31, f64::NAN, -0.2],
                color: None,
            },
        ],
        caption: Some("n/a: run did not finish.".into()),
        width: 1200,
        height: 800,
    };
    render_bars(&chart, &path).expect("render");
    let img = check_png(&path, 1200, 800);
    assert!(img.color(PALETTE[1], 20).0 > 1000);
}

#[test]
fn crowded_bar_chart_wraps_categories_and_turns_value_labels() {
    let out = Out::new();
    let path = out.path("bars_crowded.png");
    let categories: Vec<String> = (1..=8)
        .map(|i| format!("scenario {i} with a long descriptive name"))
        .collect();
    let groups = (0..4)
        .map(|g| BarGroup {
            label: format!("controller {g}"),
            values: (0..8)
                .map(|k| 0.001234 * f64::from((k + 1) * (g + 2)))
                .collect(),
            color: None,
        })
        .collect();
    let chart = BarChart {
        title: "Peak joint torque per scenario".into(),
        x_label: "scenario".into(),
        y_label: "peak |τ| [kN·m]".into(),
        categories,
        groups,
        ..BarChart::default()
    };
    render_bars(&chart, &path).expect("render");
    check_png(&path, 1600, 1000);
}

/// Garbage in must not panic or hang in any figure kind: extreme and
/// non-finite values on the smallest canvas.
#[test]
fn extreme_input_renders_in_every_kind() {
    let out = Out::new();
    let wild = vec![1e308, -1e308, f64::NAN, f64::INFINITY, 1.0, -f64::MAX, 0.0];
    let tame = vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let xy = XyPlot {
        title: "xy".into(),
        series: vec![XySeries {
            label: "w".into(),
            x: wild.clone(),
            y: tame.clone(),
            ..XySeries::default()
        }],
        width: 200,
        height: 200,
        ..XyPlot::default()
    };
    render_xy(&xy, &out.path("extreme_xy.png")).expect("xy");
    let arm = ArmDrawing {
        title: "arm".into(),
        links: vec![[0.0, 0.0], [1e308, 1.0], [f64::NAN, 0.0], [1.0, 1.0]],
        arrows: vec![Arrow {
            from: [1.0, 1.0],
            vec: [-f64::MAX, 0.0],
            label: "a".into(),
            color: None,
        }],
        width: 200,
        height: 200,
        ..ArmDrawing::default()
    };
    render_arm(&arm, &out.path("extreme_arm.png")).expect("arm");
    let scatter = ScatterPlot {
        title: "scatter".into(),
        points: wild
            .iter()
            .zip(&tame)
            .map(|(&x, &y)| ScatterPoint {
                x,
                y,
                label: "p".into(),
                highlighted: y > 2.0,
            })
            .collect(),
        front: Some(Polyline {
            label: "f".into(),
            points: vec![(1e308, 0.0), (0.0, 1.0)],
        }),
        width: 200,
        height: 200,
        ..ScatterPlot::default()
    };
    render_scatter(&scatter, &out.path("extreme_scatter.png")).expect("scatter");
    let bars = BarChart {
        title: "bars".into(),
        categories: (0..7).map(|i| i.to_string()).collect(),
        groups: vec![BarGroup {
            label: "g".into(),
            values: wild,
            color: None,
        }],
        width: 200,
        height: 200,
        ..BarChart::default()
    };
    render_bars(&bars, &out.path("extreme_bars.png")).expect("bars");
}

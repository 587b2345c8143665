//! `puma-analyze compare A B [C...]`: the runs' metrics side by side with
//! the differences to the first run (B - A, C - A, ...), as markdown or
//! `--json`; with `-o DIR`, overlay figures of the joint angles, the
//! torques and the tool's x-y path (references drawn once, dashed; each
//! run's actual in its own colour). The metrics are those of
//! [`crate::sweep::run_metrics`], from the same analysis as `analyze`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use serde::Serialize;

use super::{expand_paths, print_stdout, Context, RunArgs, Status};
use crate::figures::{
    render_figure, render_xy, Figure, HLine, LinePlot, Series, SeriesStyle, XyPlot, XySeries,
};
use crate::report::figures::Rendered;
use crate::report::tables::num;
use crate::report::{analyze_runs, AnalyzedRun};
use crate::series::Signal;
use crate::sweep::run_metrics;

/// Arguments of `compare`.
#[derive(Debug, Clone, clap::Args)]
pub struct CompareArgs {
    /// The runs A, B, C, ... (at least two): MCAP files, ROS 1 bags, rosbag2
    /// .db3 files or bag directories (mcap or sqlite3), or directories holding
    /// any of them.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
    /// Print JSON instead of markdown.
    #[arg(long)]
    pub json: bool,
    /// Write overlay figures into this directory (created if missing; figures in it are replaced).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Worker threads (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Topics, joints, limits and model of the runs.
    #[command(flatten)]
    pub run: RunArgs,
}

/// One compared run.
#[derive(Debug, Clone, Serialize)]
pub struct ComparedRun {
    /// A, B, C, ... (R27, R28, ... past Z).
    pub id: String,
    /// The path analyzed.
    pub source: String,
    /// Run name.
    pub name: String,
    /// Controller, from the file's parameters.
    pub controller: Option<String>,
    /// kp, from the file's parameters.
    pub gains_kp: Option<String>,
    /// kv, from the file's parameters.
    pub gains_kv: Option<String>,
    /// Log duration, s.
    pub duration_s: f64,
}

/// One metric across the runs.
#[derive(Debug, Clone, Serialize)]
pub struct MetricRow {
    /// The metric (as in sweep.parquet).
    pub metric: String,
    /// Its unit.
    pub unit: String,
    /// Per run, in order.
    pub values: Vec<Option<f64>>,
    /// Per run after the first: value - first value.
    pub differences: Vec<Option<f64>>,
    /// A count, printed without decimals.
    #[serde(skip)]
    pub integer: bool,
}

/// What `compare --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// The runs.
    pub runs: Vec<ComparedRun>,
    /// The metrics any run has.
    pub metrics: Vec<MetricRow>,
    /// Figures written (with -o).
    pub figures: Vec<Rendered>,
}

fn run_id(i: usize) -> String {
    if i < 26 {
        char::from(b'A' + i as u8).to_string()
    } else {
        format!("R{}", i + 1)
    }
}

/// The runs' metrics side by side.
pub fn compare(runs: &[AnalyzedRun]) -> Comparison {
    let n_joints = runs
        .iter()
        .map(|r| r.report.joints.len())
        .max()
        .unwrap_or(0);
    let per_run: Vec<_> = runs
        .iter()
        .map(|r| run_metrics(&r.report, n_joints))
        .collect();
    let mut metrics = Vec::new();
    for (k, m) in per_run
        .first()
        .map(Vec::as_slice)
        .unwrap_or_default()
        .iter()
        .enumerate()
    {
        let values: Vec<Option<f64>> = per_run.iter().map(|ms| ms[k].value).collect();
        if values.iter().all(Option::is_none) {
            continue;
        }
        let differences = values
            .iter()
            .skip(1)
            .map(|v| Some(v.as_ref()? - values[0]?))
            .collect();
        metrics.push(MetricRow {
            metric: m.name.clone(),
            unit: m.unit.into(),
            values,
            differences,
            integer: m.integer,
        });
    }
    let runs = runs
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let p = &r.report.parameters;
            ComparedRun {
                id: run_id(i),
                source: r.report.source.clone(),
                name: r.report.name.clone(),
                controller: p.get("controller").cloned(),
                gains_kp: p.get("gains.kp").cloned(),
                gains_kv: p.get("gains.kv").cloned(),
                duration_s: r.report.duration_s,
            }
        })
        .collect();
    Comparison {
        runs,
        metrics,
        figures: Vec::new(),
    }
}

/// The comparison as markdown tables.
pub fn markdown(c: &Comparison) -> String {
    let mut s = format!("# Comparison of {} runs\n\n", c.runs.len());
    let cell = |v: &Option<String>| v.as_deref().unwrap_or("-").replace('|', "/");
    s.push_str("| run | log | name | controller | kp | kv | duration [s] |\n|---|---|---|---|---|---|---|\n");
    for r in &c.runs {
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {} | {} | {} |",
            r.id,
            r.source,
            r.name,
            cell(&r.controller),
            cell(&r.gains_kp),
            cell(&r.gains_kv),
            num(r.duration_s)
        );
    }
    let first = c.runs.first().map_or("A", |r| r.id.as_str());
    let mut head = vec!["metric".to_string(), "unit".into(), first.to_string()];
    for r in c.runs.iter().skip(1) {
        head.push(r.id.clone());
        head.push(format!("{} - {first}", r.id));
    }
    let _ = writeln!(
        s,
        "\n| {} |\n|{}|",
        head.join(" | "),
        head.iter().map(|_| "---").collect::<Vec<_>>().join("|")
    );
    for m in &c.metrics {
        let opt = |v: &Option<f64>| {
            v.map_or("-".into(), |v| {
                if m.integer {
                    format!("{v:.0}")
                } else {
                    num(v)
                }
            })
        };
        let mut cells = vec![
            m.metric.clone(),
            m.unit.replace('|', "/"),
            opt(&m.values[0]),
        ];
        for (v, d) in m.values.iter().skip(1).zip(&m.differences) {
            cells.push(opt(v));
            cells.push(opt(d));
        }
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    s.push_str("\nrms_error: RMS of the tool's position error |e_xy| where the log has poses, else of the joint error vector; peak_*_share: peak |value| / limit; violations: (joint, limit) pairs violated.\n");
    s
}

/// Palette index of run `i`: every colour but black, which is the references'.
fn run_color(i: usize) -> usize {
    [0, 1, 2, 3, 4, 5, 7][i % 7]
}
const REFERENCE_COLOR: usize = 6;

fn same_signal(a: &Signal, b: &Signal) -> bool {
    a.t.len() == b.t.len()
        && a.t.iter().zip(&b.t).all(|(x, y)| (x - y).abs() <= 1e-9)
        && a.y
            .iter()
            .zip(&b.y)
            .all(|(x, y)| (x - y).abs() <= 1e-9 * (1.0 + x.abs()))
}

fn labels(runs: &[AnalyzedRun]) -> Vec<String> {
    let names: Vec<&str> = runs.iter().map(|r| r.report.name.as_str()).collect();
    let unique = names
        .iter()
        .all(|n| names.iter().filter(|m| *m == n).count() == 1);
    runs.iter()
        .enumerate()
        .map(|(i, r)| {
            let name = if unique {
                r.report.name.clone()
            } else {
                Path::new(&r.report.source)
                    .file_stem()
                    .map_or(r.report.name.clone(), |s| s.to_string_lossy().into_owned())
            };
            format!("{}: {name}", run_id(i))
        })
        .collect()
}

/// Per joint: each run's `actual` signal in its colour, over the distinct
/// `reference` signals (dashed, the first in black).
fn overlay_panels(
    runs: &[AnalyzedRun],
    labels: &[String],
    actual: &str,
    reference: Option<&str>,
    sym: &str,
    unit: &str,
    limit_key: Option<&str>,
) -> Vec<LinePlot> {
    let n = runs.iter().map(|r| r.data.joints.len()).max().unwrap_or(0);
    let mut panels = Vec::new();
    for k in 1..=n {
        let mut series = Vec::new();
        let mut refs: Vec<&Signal> = Vec::new();
        for (i, r) in runs.iter().enumerate() {
            let Some(sig) = reference.and_then(|p| r.data.signal(&format!("{p}{k}"))) else {
                continue;
            };
            if refs.iter().any(|s| same_signal(s, sig)) {
                continue;
            }
            let (label, color) = if refs.is_empty() {
                (format!("{sym}{k}_d (reference)"), REFERENCE_COLOR)
            } else {
                (format!("{sym}{k}_d ({})", labels[i]), run_color(i))
            };
            series.push(
                Series::new(label, sig.t.clone(), sig.y.clone())
                    .style(SeriesStyle::Dashed)
                    .color(color),
            );
            refs.push(sig);
        }
        for (i, r) in runs.iter().enumerate() {
            if let Some(sig) = r.data.signal(&format!("{actual}{k}")) {
                series.push(
                    Series::new(
                        format!("{sym}{k} ({})", labels[i]),
                        sig.t.clone(),
                        sig.y.clone(),
                    )
                    .color(run_color(i)),
                );
            }
        }
        if series.is_empty() {
            continue;
        }
        let joint = runs
            .iter()
            .find_map(|r| r.data.joints.get(k - 1))
            .cloned()
            .unwrap_or_default();
        let limit = limit_key
            .and_then(|key| runs[0].data.parameters.get(key))
            .and_then(|v| serde_json::from_str::<Vec<f64>>(v).ok())
            .and_then(|v| v.get(k - 1).copied());
        let shared = limit_key.is_some_and(|key| {
            runs.iter()
                .all(|r| r.data.parameters.get(key) == runs[0].data.parameters.get(key))
        });
        let hlines = limit.map_or_else(Vec::new, |l| {
            let whose = if shared {
                String::new()
            } else {
                format!(" ({})", run_id(0))
            };
            let label = format!("limit ±{} {unit}{whose}", num(l));
            vec![
                HLine {
                    label: label.clone(),
                    y: l,
                },
                HLine { label, y: -l },
            ]
        });
        panels.push(LinePlot {
            title: format!("joint {k} ({joint})"),
            x_label: "t [s]".into(),
            y_label: format!("{sym}{k} [{unit}]"),
            series,
            hlines,
            ..LinePlot::default()
        });
    }
    panels
}

/// The overlay of the tool paths: each distinct desired path once (dashed;
/// the first in the reference colour, others in their run's), then each
/// run's actual path in its colour.
fn path_series(runs: &[AnalyzedRun], labels: &[String]) -> Vec<XySeries> {
    let mut series = Vec::new();
    let mut refs: Vec<&(Vec<f64>, Vec<f64>)> = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        let Some(p) = &r.data.path_desired else {
            continue;
        };
        if refs.iter().any(|q| {
            q.0.len() == p.0.len()
                && q.0
                    .iter()
                    .zip(&p.0)
                    .chain(q.1.iter().zip(&p.1))
                    .all(|(a, b)| (a - b).abs() <= 1e-9)
        }) {
            continue;
        }
        let (label, color) = if refs.is_empty() {
            ("desired path".to_string(), REFERENCE_COLOR)
        } else {
            (format!("desired path ({})", labels[i]), run_color(i))
        };
        series.push(XySeries {
            label,
            x: p.0.clone(),
            y: p.1.clone(),
            style: SeriesStyle::Dashed,
            color: Some(color),
        });
        refs.push(p);
    }
    for (i, r) in runs.iter().enumerate() {
        if let Some((x, y)) = &r.data.path {
            series.push(XySeries {
                label: format!("tool path ({})", labels[i]),
                x: x.clone(),
                y: y.clone(),
                style: SeriesStyle::Solid,
                color: Some(run_color(i)),
            });
        }
    }
    series
}

/// The overlay figures into `dir`.
pub fn overlay_figures(runs: &[AnalyzedRun], dir: &Path) -> Result<Vec<Rendered>> {
    std::fs::create_dir_all(dir)?;
    let labels = labels(runs);
    let ids = runs
        .iter()
        .enumerate()
        .map(|(i, _)| run_id(i))
        .collect::<Vec<_>>()
        .join(", ");
    let mut out = Vec::new();
    let angles = overlay_panels(runs, &labels, "q", Some("q_d"), "q", "rad", None);
    if !angles.is_empty() {
        render_figure(
            &Figure::new(
                format!("Joint angles of runs {ids} (references dashed)"),
                angles,
            ),
            &dir.join("compare_joint_angles.png"),
        )?;
        out.push(Rendered { file: "compare_joint_angles.png".into(), caption: format!("Joint angles of runs {ids}, each in its colour, over the reference (dashed; a run whose reference differs has its own)."), report_figure: None });
    }
    let cmd = runs.iter().any(|r| r.data.signal("tau_cmd1").is_some());
    let torques = overlay_panels(
        runs,
        &labels,
        if cmd { "tau_cmd" } else { "tau" },
        None,
        "tau",
        "N m",
        Some("limits.tau_max_nm"),
    );
    if !torques.is_empty() {
        render_figure(
            &Figure::new(
                format!(
                    "{} torques of runs {ids}",
                    if cmd { "Commanded" } else { "Joint" }
                ),
                torques,
            ),
            &dir.join("compare_torques.png"),
        )?;
        out.push(Rendered {
            file: "compare_torques.png".into(),
            caption: format!(
                "{} joint torques of runs {ids}, with the limits (dashed; run A's where they differ).",
                if cmd { "Commanded" } else { "Measured" }
            ),
            report_figure: None,
        });
    }
    if runs.iter().any(|r| r.data.path.is_some()) {
        let series = path_series(runs, &labels);
        let plot = XyPlot {
            title: format!("Tool paths of runs {ids} in the x-y plane"),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series,
            ..XyPlot::default()
        };
        render_xy(&plot, &dir.join("compare_xy_path.png"))?;
        out.push(Rendered {
            file: "compare_xy_path.png".into(),
            caption: format!(
                "The tool's path of runs {ids} against the desired path (dashed), display frame."
            ),
            report_figure: None,
        });
    }
    Ok(out)
}

/// Runs `compare`.
pub fn run(args: &CompareArgs, ctx: &Context) -> Result<Status> {
    let paths = expand_paths(&args.paths)?;
    if paths.len() < 2 {
        bail!("compare needs at least two runs, got {}", paths.len());
    }
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let opts = args.run.options()?;
    let runs = analyze_runs(&paths, &opts, &ctx.read, jobs, &|_| {})?;
    let mut partial = false;
    for r in &runs {
        for w in &r.report.analysis.warnings {
            ctx.warn(format!("{}: {w}", r.report.source));
        }
        partial |= r
            .report
            .analysis
            .warnings
            .iter()
            .any(|w| w.contains("incomplete"));
    }
    let mut c = compare(&runs);
    if let Some(dir) = &args.output {
        c.figures = overlay_figures(&runs, dir)?;
    }
    let mut out = String::new();
    if args.json {
        let _ = writeln!(out, "{}", serde_json::to_string_pretty(&c)?);
    } else {
        out.push_str(&markdown(&c));
        if let Some(dir) = &args.output {
            out.push('\n');
            for f in &c.figures {
                let _ = writeln!(out, "{}", dir.join(&f.file).display());
            }
        }
    }
    print_stdout(&out)?;
    Ok(Status::partial_if(partial))
}

//! What a sweep writes from its analyzed runs: the rows and their
//! outcomes ([`Summary`]), the polars table of `sweep.parquet` and
//! `sweep.csv` and the `--json` document (`SWEEP.md` is written by
//! `markdown.rs`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Result;
use polars::prelude::{Column, DataFrame, NamedFrom, Series};
use pumalab::scenario::Scenario;
use serde_json::{json, Map, Value};

use crate::metrics::limits::LimitKind;
use crate::report::tables::num;
use crate::runlog::RunReport;
use crate::sweep::{self, Grid, Metric, Outcome};

/// One run of the sweep.
pub struct Row {
    /// Relative to DIR: `runs/NNN.mcap`.
    pub file: String,
    /// The gains used, as the recording's `gains.kp` parameter (JSON).
    pub gains_kp: String,
    /// The gains used, `gains.kv`.
    pub gains_kv: String,
    /// `ok` or `diverged`.
    pub status: String,
    /// Why the run has no analysis.
    pub error: Option<String>,
    /// The analysis (None when the run diverged).
    pub report: Option<RunReport>,
}

fn vec_json(v: &[f64]) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

impl Row {
    /// A row for `file`, recorded from `scenario`, not yet analyzed.
    pub fn new(file: String, scenario: &Scenario) -> Self {
        Row {
            file,
            gains_kp: vec_json(scenario.gains.kp.as_slice()),
            gains_kv: vec_json(scenario.gains.kv.as_slice()),
            status: "ok".into(),
            error: None,
            report: None,
        }
    }

    /// The run number as in its file name (`007`).
    pub fn run_name(&self) -> String {
        Path::new(&self.file)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }
}

/// The sweep, analyzed: rows, their metrics and outcomes, the best run and
/// the Pareto front.
pub struct Summary {
    /// Scenario name or path as given.
    pub scenario: String,
    /// Fixed overrides.
    pub set: Vec<String>,
    /// The grid.
    pub grid: Grid,
    /// The runs, in grid order.
    pub rows: Vec<Row>,
    /// Each run's metrics (all None for a diverged run).
    pub metrics: Vec<Vec<Metric>>,
    /// The metric minimized.
    pub objective: String,
    /// The limits a best run must respect.
    pub limits: Vec<LimitKind>,
    /// Per run: objective, torque share, within limits.
    pub outcomes: Vec<Outcome>,
    /// The best run.
    pub best: Option<usize>,
    /// The runs on the Pareto front of objective against torque share, by rising share.
    pub pareto: Vec<usize>,
    /// `--start-time`, Unix s.
    pub start_time_s: f64,
}

pub(super) fn metric(ms: &[Metric], name: &str) -> Option<f64> {
    ms.iter().find(|m| m.name == name).and_then(|m| m.value)
}

impl Summary {
    /// Computes metrics, outcomes, the best run and the front.
    pub fn new(
        scenario: &str,
        set: &[String],
        grid: &Grid,
        rows: Vec<Row>,
        objective: &str,
        limits: &[LimitKind],
        start_time_s: f64,
    ) -> Self {
        let n_joints = rows
            .iter()
            .filter_map(|r| r.report.as_ref())
            .map(|r| r.joints.len())
            .max()
            .unwrap_or(3);
        let metrics: Vec<Vec<Metric>> = rows
            .iter()
            .map(|r| {
                r.report.as_ref().map_or_else(
                    || sweep::metric_columns(n_joints),
                    |rep| sweep::run_metrics(rep, n_joints),
                )
            })
            .collect();
        let outcomes: Vec<Outcome> = rows
            .iter()
            .zip(&metrics)
            .map(|(r, m)| Outcome {
                objective: metric(m, objective).unwrap_or(f64::NAN),
                peak_torque_share: metric(m, "peak_torque_share").unwrap_or(f64::NAN),
                within_limits: r
                    .report
                    .as_ref()
                    .is_some_and(|rep| sweep::within_limits(rep, limits)),
            })
            .collect();
        let best = sweep::best(&outcomes);
        let pareto = sweep::pareto_front(
            &outcomes
                .iter()
                .map(|o| (o.peak_torque_share, o.objective))
                .collect::<Vec<_>>(),
        );
        Summary {
            scenario: scenario.into(),
            set: set.to_vec(),
            grid: grid.clone(),
            rows,
            metrics,
            objective: objective.into(),
            limits: limits.to_vec(),
            outcomes,
            best,
            pareto,
            start_time_s,
        }
    }

    pub(super) fn limits_text(&self) -> String {
        self.limits
            .iter()
            .map(|k| sweep::kind_name(*k))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn operational(&self) -> bool {
        self.metrics
            .iter()
            .any(|m| metric(m, "rms_position").is_some())
    }

    /// The objective with its meaning and unit, for axis labels.
    pub fn objective_label(&self) -> String {
        let space = if self.operational() {
            "position error |e_xy| [m]"
        } else {
            "joint error |e_q| [rad]"
        };
        match self.objective.as_str() {
            "rms_error" => format!("RMS {space}"),
            "max_abs_error" => format!("max {space}"),
            o => {
                let unit = self
                    .metrics
                    .first()
                    .and_then(|m| m.iter().find(|m| m.name == o))
                    .map_or("-", |m| m.unit);
                format!("{o} [{unit}]")
            }
        }
    }

    /// One line naming the best run (or saying there is none).
    pub fn best_line(&self) -> String {
        match self.best {
            Some(i) => {
                let r = &self.rows[i];
                let o = &self.outcomes[i];
                format!(
                    "best: run {} ({}): gains kp {}, kv {}; {} = {}, peak |tau|/limit = {}",
                    r.run_name(),
                    self.grid.label(i),
                    r.gains_kp,
                    r.gains_kv,
                    self.objective,
                    num(o.objective),
                    num(o.peak_torque_share)
                )
            }
            None => format!(
                "best: none of the {} runs stays within the {} limits",
                self.rows.len(),
                self.limits_text()
            ),
        }
    }

    pub(super) fn command_line(&self) -> String {
        let q = |s: &str| {
            if s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "._-=/,".contains(c))
            {
                s.to_string()
            } else {
                format!("'{}'", s.replace('\'', "'\\''"))
            }
        };
        let mut c = format!("puma-analyze sweep {}", q(&self.scenario));
        for s in &self.set {
            let _ = write!(c, " --set {}", q(s));
        }
        for g in self.grid.to_args() {
            let _ = write!(c, " --grid {}", q(&g));
        }
        let _ = write!(
            c,
            " --start-time {} --minimize {} --limits {} -o DIR",
            self.start_time_s,
            self.objective,
            q(&self.limits_text().replace(' ', ""))
        );
        c
    }
}

enum AxisKind {
    Int,
    Float,
    Bool,
    Text,
}

fn axis_kind(values: &[toml::Value]) -> AxisKind {
    use toml::Value as V;
    if values.iter().all(|v| matches!(v, V::Integer(_))) {
        AxisKind::Int
    } else if values
        .iter()
        .all(|v| matches!(v, V::Integer(_) | V::Float(_)))
    {
        AxisKind::Float
    } else if values.iter().all(|v| matches!(v, V::Boolean(_))) {
        AxisKind::Bool
    } else {
        AxisKind::Text
    }
}

pub(super) fn text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => sweep::value_text(v),
    }
}

/// The table: one row per run, one column per swept key, then the metrics.
pub fn frame(s: &Summary) -> Result<DataFrame> {
    let n = s.rows.len();
    let str_col = |name: &str, f: &dyn Fn(usize) -> Option<String>| -> Column {
        Series::new(name.into(), (0..n).map(f).collect::<Vec<_>>()).into()
    };
    let mut cols: Vec<Column> = vec![
        Series::new("run".into(), (0..n as u64).collect::<Vec<_>>()).into(),
        str_col("file", &|i| Some(s.rows[i].file.clone())),
    ];
    for (k, a) in s.grid.axes.iter().enumerate() {
        let vals: Vec<&toml::Value> = (0..n).map(|i| s.grid.point(i)[k]).collect();
        let name = a.name.as_str().into();
        let col: Column = match axis_kind(&a.values) {
            AxisKind::Int => Series::new(
                name,
                vals.iter().map(|v| v.as_integer()).collect::<Vec<_>>(),
            )
            .into(),
            AxisKind::Float => Series::new(
                name,
                vals.iter()
                    .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                    .collect::<Vec<_>>(),
            )
            .into(),
            AxisKind::Bool => {
                Series::new(name, vals.iter().map(|v| v.as_bool()).collect::<Vec<_>>()).into()
            }
            AxisKind::Text => {
                Series::new(name, vals.iter().map(|v| text(v)).collect::<Vec<_>>()).into()
            }
        };
        cols.push(col);
    }
    cols.push(str_col("gains_kp", &|i| Some(s.rows[i].gains_kp.clone())));
    cols.push(str_col("gains_kv", &|i| Some(s.rows[i].gains_kv.clone())));
    cols.push(str_col("status", &|i| Some(s.rows[i].status.clone())));
    cols.push(str_col("error", &|i| s.rows[i].error.clone()));
    cols.push(
        Series::new(
            "within_limits".into(),
            (0..n)
                .map(|i| {
                    s.rows[i]
                        .report
                        .as_ref()
                        .map(|_| s.outcomes[i].within_limits)
                })
                .collect::<Vec<_>>(),
        )
        .into(),
    );
    cols.push(
        Series::new(
            "pareto".into(),
            (0..n).map(|i| s.pareto.contains(&i)).collect::<Vec<_>>(),
        )
        .into(),
    );
    cols.push(
        Series::new(
            "best".into(),
            (0..n).map(|i| s.best == Some(i)).collect::<Vec<_>>(),
        )
        .into(),
    );
    let names = s.metrics.first().cloned().unwrap_or_default();
    for (k, m) in names.iter().enumerate() {
        let name = m.name.as_str().into();
        let vals = s.metrics.iter().map(|row| row.get(k).and_then(|m| m.value));
        cols.push(if m.integer {
            Series::new(name, vals.map(|v| v.map(|v| v as u64)).collect::<Vec<_>>()).into()
        } else {
            Series::new(name, vals.collect::<Vec<_>>()).into()
        });
    }
    Ok(DataFrame::new(n, cols)?)
}

fn row_json(s: &Summary, i: usize) -> Value {
    let r = &s.rows[i];
    let values: Map<String, Value> = s
        .grid
        .axes
        .iter()
        .zip(s.grid.point(i))
        .map(|(a, v)| {
            (
                a.name.clone(),
                serde_json::to_value(v).unwrap_or(Value::Null),
            )
        })
        .collect();
    let metrics: Map<String, Value> = s.metrics[i]
        .iter()
        .map(|m| {
            (
                m.name.clone(),
                m.value.map_or(Value::Null, |v| {
                    if m.integer {
                        json!(v as u64)
                    } else {
                        json!(v)
                    }
                }),
            )
        })
        .collect();
    let parse = |t: &str| serde_json::from_str::<Value>(t).unwrap_or(Value::String(t.into()));
    json!({
        "run": i,
        "file": r.file,
        "values": values,
        "gains_kp": parse(&r.gains_kp),
        "gains_kv": parse(&r.gains_kv),
        "status": r.status,
        "error": r.error,
        "within_limits": r.report.as_ref().map(|_| s.outcomes[i].within_limits),
        "pareto": s.pareto.contains(&i),
        "best": s.best == Some(i),
        "metrics": metrics,
    })
}

/// The `--json` document.
pub fn json(s: &Summary, dir: &Path, figure: Option<&str>) -> Value {
    let mut files: Vec<String> = ["sweep.parquet", "sweep.csv", "SWEEP.md"]
        .iter()
        .map(|f| dir.join(f).display().to_string())
        .collect();
    files.extend(figure.map(|f| dir.join(f).display().to_string()));
    json!({
        "scenario": s.scenario,
        "set": s.set,
        "grid": s.grid.to_args(),
        "runs": s.rows.len(),
        "objective": s.objective,
        "limits": s.limits.iter().map(|k| sweep::kind_name(*k)).collect::<Vec<_>>(),
        "best": s.best.map(|i| row_json(s, i)),
        "pareto": s.pareto,
        "rows": (0..s.rows.len()).map(|i| row_json(s, i)).collect::<Vec<_>>(),
        "output": dir.display().to_string(),
        "files": files,
    })
}

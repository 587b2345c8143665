//! Parameter sweeps and run comparisons, as pure functions: the grid of
//! scenario values to try (from `--grid KEY=VALUES` flags or a sweep file),
//! its cartesian product as `--set` overrides per run, the flat scalar
//! metrics of a run (one name, unit and value each: the columns of
//! `sweep.parquet` and the rows of `compare`), the choice of the best run
//! and the Pareto front of error against torque.
//!
//! The metrics and limit kinds are in `metrics` (re-exported here).
//!
//! No files and no simulation here: `commands::sweep` records and analyzes
//! the runs, `commands::compare` tabulates the metrics of existing logs.

mod metrics;

pub use metrics::{
    kind_name, metric_columns, metric_names, parse_limit_kinds, run_metrics, within_limits, Metric,
};

/// Most runs one sweep may ask for.
pub const MAX_RUNS: usize = 100_000;

/// Why a grid, a sweep file or a sweep option is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A `--grid` argument does not parse.
    #[error("--grid {arg:?}: {message}")]
    Grid {
        /// The argument as given.
        arg: String,
        /// What is wrong with it.
        message: String,
    },
    /// A sweep file does not parse or has wrong keys.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong, with the key.
        message: String,
    },
    /// The same scenario value is swept by two axes.
    #[error("`{first}` and `{second}` both sweep `{key}`; give its values once")]
    Duplicate {
        /// The scenario key (or gain scale) swept twice.
        key: String,
        /// The first axis.
        first: String,
        /// The second axis.
        second: String,
    },
    /// The grid has more combinations than [`MAX_RUNS`].
    #[error("the grid has more than {MAX_RUNS} combinations ({sizes})")]
    TooLarge {
        /// The axis sizes, `kp: 10 x kv: 10`.
        sizes: String,
    },
    /// A gain scale that is not a finite number >= 0.
    #[error("`{axis}` = {value}: a gain scale must be a finite number >= 0")]
    Scale {
        /// The axis.
        axis: String,
        /// The value as written.
        value: String,
    },
    /// An unknown name in `--limits`.
    #[error(
        "--limits: unknown limit `{0}` (expected position, velocity, acceleration, torque or all)"
    )]
    LimitKind(String),
}

/// The result type of this module.
pub type Result<T, E = SweepError> = std::result::Result<T, E>;

/// A scenario gain vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Gain {
    /// `gains.kp`.
    Kp,
    /// `gains.kv`.
    Kv,
}

impl Gain {
    /// The scenario key.
    pub fn key(self) -> &'static str {
        match self {
            Gain::Kp => "gains.kp",
            Gain::Kv => "gains.kv",
        }
    }
}

/// What an axis changes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A scenario value, set like `--set KEY=VALUE` (dotted key).
    Set(String),
    /// A factor on the scenario's gain vector (after the other overrides).
    Scale(Gain),
}

impl Target {
    /// The target of an axis name: `kp`/`kv` are `gains.kp`/`gains.kv`,
    /// `kp_scale`/`kv_scale` scale them, anything else is a dotted key.
    pub fn of(name: &str) -> Result<Self, String> {
        Ok(match name {
            "kp" => Target::Set(Gain::Kp.key().into()),
            "kv" => Target::Set(Gain::Kv.key().into()),
            "kp_scale" | "gains.kp_scale" => Target::Scale(Gain::Kp),
            "kv_scale" | "gains.kv_scale" => Target::Scale(Gain::Kv),
            key => {
                let ok = |p: &str| {
                    !p.is_empty()
                        && p.chars()
                            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                };
                if !key.split('.').all(ok) {
                    return Err(format!("`{key}` is not a dotted scenario key (letters, digits, `_`, `-` between dots)"));
                }
                Target::Set(key.into())
            }
        })
    }

    fn describe(&self) -> String {
        match self {
            Target::Set(k) => k.clone(),
            Target::Scale(g) => format!("{} scale", g.key()),
        }
    }
}

/// One swept value: its name (the table column), target and values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The name as written (`kp`, `kv_scale`, `trajectory.timing.period`).
    pub name: String,
    /// What it changes.
    pub target: Target,
    /// The values, in order.
    pub values: Vec<toml::Value>,
}

/// A value as TOML text (`800.0`, `[800.0, 600.0, 200.0]`, `"up"`).
pub fn value_text(v: &toml::Value) -> String {
    v.to_string()
}

/// A `--set`-style value: TOML, or a bare string when it is not TOML.
fn parse_value(text: &str) -> toml::Value {
    match toml::from_str::<toml::Table>(&format!("v = {text}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.into()),
    }
}

/// Splits at `,` and `;` outside brackets, braces and quotes.
fn split_values(text: &str) -> Vec<&str> {
    let (mut depth, mut quote, mut start) = (0i32, None, 0);
    let mut out = Vec::new();
    for (i, c) in text.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',' | ';') if depth == 0 => {
                out.push(text[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(text[start..].trim());
    out
}

impl Axis {
    /// Parses `KEY=V1,V2,...` (or `;` between values): each value is TOML
    /// as in `--set` (`0.5`, `[800, 600, 200]`, `"up"`).
    pub fn parse(arg: &str) -> Result<Self> {
        let err = |message: String| SweepError::Grid {
            arg: arg.into(),
            message,
        };
        let (name, values) = arg
            .split_once('=')
            .ok_or_else(|| err("expected KEY=VALUES, e.g. kp_scale=0.5,1,2".into()))?;
        let name = name.trim();
        let target = Target::of(name).map_err(err)?;
        let parts = split_values(values);
        if let Some(i) = parts.iter().position(|p| p.is_empty()) {
            return Err(err(format!(
                "value {} is empty (values are separated by `,` or `;`)",
                i + 1
            )));
        }
        Ok(Axis {
            name: name.into(),
            target,
            values: parts.into_iter().map(parse_value).collect(),
        })
    }
}

/// The values to try; the runs are their cartesian product.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Grid {
    /// The axes, the first varying slowest.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Adds an axis; refuses a second axis on the same target.
    pub fn push(&mut self, axis: Axis) -> Result<()> {
        if let Some(a) = self.axes.iter().find(|a| a.target == axis.target) {
            return Err(SweepError::Duplicate {
                key: axis.target.describe(),
                first: a.name.clone(),
                second: axis.name,
            });
        }
        self.axes.push(axis);
        Ok(())
    }

    /// The grid of `--grid` flags, in their order.
    pub fn from_args(args: &[String]) -> Result<Self> {
        let mut g = Grid::default();
        for a in args {
            g.push(Axis::parse(a)?)?;
        }
        Ok(g)
    }

    /// Number of runs (1 for no axes).
    pub fn len(&self) -> Result<usize> {
        let too_large = || SweepError::TooLarge {
            sizes: self
                .axes
                .iter()
                .map(|a| format!("{}: {}", a.name, a.values.len()))
                .collect::<Vec<_>>()
                .join(" x "),
        };
        let n = self
            .axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()))
            .ok_or_else(too_large)?;
        if n > MAX_RUNS {
            return Err(too_large());
        }
        Ok(n)
    }

    /// Whether the grid has no axes.
    pub fn is_empty(&self) -> bool {
        self.axes.is_empty()
    }

    /// The value of each axis in run `i` (row-major: the last axis varies fastest).
    pub fn point(&self, i: usize) -> Vec<&toml::Value> {
        let mut rest = i;
        let mut out: Vec<&toml::Value> = self
            .axes
            .iter()
            .rev()
            .map(|a| {
                let n = a.values.len().max(1);
                let v = &a.values[rest % n];
                rest /= n;
                v
            })
            .collect();
        out.reverse();
        out
    }

    /// `name=value, ...` of run `i`.
    pub fn label(&self, i: usize) -> String {
        self.axes
            .iter()
            .zip(self.point(i))
            .map(|(a, v)| format!("{}={}", a.name, value_text(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The `--set` overrides of run `i`'s scenario values (not the scales).
    pub fn set_overrides(&self, i: usize) -> Vec<String> {
        self.axes
            .iter()
            .zip(self.point(i))
            .filter_map(|(a, v)| match &a.target {
                Target::Set(key) => Some(format!("{key}={}", value_text(v))),
                Target::Scale(_) => None,
            })
            .collect()
    }

    /// The `--set` overrides that scale the gains of run `i`, given the
    /// scenario's gains once the other overrides are applied.
    pub fn scale_overrides(&self, i: usize, kp: &[f64], kv: &[f64]) -> Result<Vec<String>> {
        let mut out = Vec::new();
        for (a, v) in self.axes.iter().zip(self.point(i)) {
            let Target::Scale(g) = a.target else { continue };
            let f = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(n) => *n as f64,
                _ => f64::NAN,
            };
            if !(f.is_finite() && f >= 0.0) {
                return Err(SweepError::Scale {
                    axis: a.name.clone(),
                    value: value_text(v),
                });
            }
            let base = if g == Gain::Kp { kp } else { kv };
            let scaled: Vec<String> = base.iter().map(|b| format!("{:?}", b * f)).collect();
            out.push(format!("{}=[{}]", g.key(), scaled.join(", ")));
        }
        Ok(out)
    }

    /// The grid as `--grid` arguments that reproduce it.
    pub fn to_args(&self) -> Vec<String> {
        self.axes
            .iter()
            .map(|a| {
                format!(
                    "{}={}",
                    a.name,
                    a.values
                        .iter()
                        .map(value_text)
                        .collect::<Vec<_>>()
                        .join(";")
                )
            })
            .collect()
    }
}

/// A sweep file: the scenario, fixed overrides and the grid, in TOML:
///
/// ```toml
/// scenario = "proj2_tuned"   # optional
/// [set]                      # fixed overrides, dotted keys
/// duration = 5.0
/// [grid]                     # each key: the array of values to try
/// "gains.kp" = [[800, 600, 200], [26400, 22400, 1700]]
/// kv_scale = [0.5, 1, 2]
/// ```
///
/// Keys nest (`[grid.gains] kp = ...` is `gains.kp`); the axes come in
/// key order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepFile {
    /// Scenario name or path.
    pub scenario: Option<String>,
    /// Fixed `KEY=VALUE` overrides.
    pub set: Vec<String>,
    /// The grid.
    pub grid: Grid,
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => flatten(&key, sub, out),
            v => out.push((key, v.clone())),
        }
    }
}

impl SweepFile {
    /// Parses a sweep file; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self> {
        let err = |message: String| SweepError::File {
            file: file.into(),
            message,
        };
        let table: toml::Table = toml::from_str(text).map_err(|e| err(e.to_string()))?;
        let mut out = SweepFile::default();
        for (k, v) in &table {
            match (k.as_str(), v) {
                ("scenario", toml::Value::String(s)) => out.scenario = Some(s.clone()),
                ("scenario", v) => {
                    return Err(err(format!(
                        "`scenario` must be a string (a built-in name or a path), got {v}"
                    )))
                }
                ("set", toml::Value::Table(t)) => {
                    let mut kv = Vec::new();
                    flatten("", t, &mut kv);
                    out.set = kv
                        .into_iter()
                        .map(|(k, v)| format!("{k}={}", value_text(&v)))
                        .collect();
                }
                ("grid", toml::Value::Table(t)) => {
                    let mut kv = Vec::new();
                    flatten("", t, &mut kv);
                    for (name, v) in kv {
                        let toml::Value::Array(values) = v else {
                            return Err(err(format!(
                                "`grid.{name}`: expected an array of the values to try, got {v}"
                            )));
                        };
                        if values.is_empty() {
                            return Err(err(format!("`grid.{name}`: no values")));
                        }
                        let target =
                            Target::of(&name).map_err(|m| err(format!("`grid.{name}`: {m}")))?;
                        out.grid
                            .push(Axis {
                                name,
                                target,
                                values,
                            })
                            .map_err(|e| err(e.to_string()))?;
                    }
                }
                ("set" | "grid", v) => return Err(err(format!("`{k}` must be a table, got {v}"))),
                (k, _) => {
                    return Err(err(format!(
                        "unknown key `{k}` (expected scenario, [set], [grid])"
                    )))
                }
            }
        }
        Ok(out)
    }
}

/// What the best-run choice and the Pareto front look at, per run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// The value to minimize (NaN: not eligible).
    pub objective: f64,
    /// Peak |torque| / limit, max over joints (NaN: unknown).
    pub peak_torque_share: f64,
    /// Within the limits that count.
    pub within_limits: bool,
}

/// The run with the lowest objective among those within their limits;
/// ties go to the lower torque share, then to the earlier run.
pub fn best(runs: &[Outcome]) -> Option<usize> {
    let key = |o: &Outcome| {
        (
            o.objective,
            if o.peak_torque_share.is_nan() {
                f64::INFINITY
            } else {
                o.peak_torque_share
            },
        )
    };
    (0..runs.len())
        .filter(|&i| runs[i].within_limits && runs[i].objective.is_finite())
        .min_by(|&a, &b| {
            let (ka, kb) = (key(&runs[a]), key(&runs[b]));
            ka.0.total_cmp(&kb.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(a.cmp(&b))
        })
}

/// The points (x, y) on the Pareto front of minimizing both, by rising x:
/// no other point is as low in both and lower in one. Non-finite points are
/// left out; of equal points the first is kept.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
            .then(a.cmp(&b))
    });
    let mut front = Vec::new();
    let mut lowest = f64::INFINITY;
    for i in idx {
        if points[i].1 < lowest {
            lowest = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vals(a: &Axis) -> Vec<String> {
        a.values.iter().map(value_text).collect()
    }

    #[test]
    fn grid_values_split_outside_brackets() {
        let a = Axis::parse("kp=[800,600,200];[26400, 22400, 1700]").unwrap();
        assert_eq!(a.target, Target::Set("gains.kp".into()));
        assert_eq!(vals(&a), ["[800, 600, 200]", "[26400, 22400, 1700]"]);
        let a = Axis::parse("kp=[800,600,200],[1,2,3]").unwrap();
        assert_eq!(a.values.len(), 2);
        let a = Axis::parse("kp_scale=0.25,0.5,1,2").unwrap();
        assert_eq!(a.target, Target::Scale(Gain::Kp));
        assert_eq!(vals(&a), ["0.25", "0.5", "1", "2"]);
        let a = Axis::parse("initial.elbow=up,\"down\"").unwrap();
        assert_eq!(
            a.values,
            [
                toml::Value::String("up".into()),
                toml::Value::String("down".into())
            ]
        );
        let a = Axis::parse("trajectory.timing={law = \"constant\", period = 4.0};{law = \"constant\", period = 5.0}").unwrap();
        assert_eq!(a.values.len(), 2);
        assert!(Axis::parse("kp").is_err());
        assert!(Axis::parse("kp=1,,2").is_err());
        assert!(Axis::parse("gains..kp=1").is_err());
    }

    #[test]
    fn duplicate_targets_are_refused() {
        let e = Grid::from_args(&["kp=1,2".into(), "gains.kp=3".into()]).unwrap_err();
        assert!(e.to_string().contains("gains.kp"), "{e}");
        // A scale on top of swept gains is allowed.
        assert!(Grid::from_args(&["kp=1,2".into(), "kp_scale=1,2".into()]).is_ok());
    }

    #[test]
    fn points_are_the_cartesian_product_last_axis_fastest() {
        let g = Grid::from_args(&["kp=1,2,3".into(), "kv=10,20".into()]).unwrap();
        assert_eq!(g.len().unwrap(), 6);
        let all: Vec<Vec<String>> = (0..6).map(|i| g.set_overrides(i)).collect();
        assert_eq!(all[0], ["gains.kp=1", "gains.kv=10"]);
        assert_eq!(all[1], ["gains.kp=1", "gains.kv=20"]);
        assert_eq!(all[5], ["gains.kp=3", "gains.kv=20"]);
        let mut uniq = all.clone();
        uniq.sort();
        uniq.dedup();
        assert_eq!(uniq.len(), 6);
        assert_eq!(g.label(3), "kp=2, kv=20");
        assert_eq!(Grid::default().len().unwrap(), 1);
    }

    #[test]
    fn huge_grids_are_refused() {
        let many = (0..1000)
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(",");
        let g = Grid::from_args(&[format!("kp={many}"), format!("kv={many}")]).unwrap();
        assert!(matches!(g.len(), Err(SweepError::TooLarge { .. })));
    }

    #[test]
    fn scales_multiply_the_scenario_gains() {
        let g = Grid::from_args(&["kp_scale=0.5,2".into(), "duration=1.0".into()]).unwrap();
        assert_eq!(g.set_overrides(1), ["duration=1.0"]);
        assert_eq!(
            g.scale_overrides(1, &[100.0, 10.0, 1.0], &[0.0; 3])
                .unwrap(),
            ["gains.kp=[200.0, 20.0, 2.0]"]
        );
        let bad = Grid::from_args(&["kv_scale=-1".into()]).unwrap();
        assert!(bad.scale_overrides(0, &[1.0; 3], &[1.0; 3]).is_err());
    }

    #[test]
    fn grid_args_round_trip() {
        let g =
            Grid::from_args(&["kp=[1, 2, 3];[4, 5, 6]".into(), "kv_scale=0.5,1".into()]).unwrap();
        assert_eq!(Grid::from_args(&g.to_args()).unwrap(), g);
    }

    #[test]
    fn sweep_files_flatten_dotted_keys() {
        let f = SweepFile::from_toml_str(
            "scenario = \"proj2_tuned\"\n[set]\nduration = 1.0\n[grid]\n\"gains.kp\" = [[1, 2, 3], [4, 5, 6]]\nkv_scale = [0.5, 1]\n[grid.trajectory.timing]\nperiod = [4.0, 5.0]\n",
            "s.toml",
        )
        .unwrap();
        assert_eq!(f.scenario.as_deref(), Some("proj2_tuned"));
        assert_eq!(f.set, ["duration=1.0"]);
        let names: Vec<_> = f.grid.axes.iter().map(|a| a.name.as_str()).collect();
        assert_eq!(names, ["gains.kp", "kv_scale", "trajectory.timing.period"]);
        assert_eq!(f.grid.len().unwrap(), 8);
        for bad in [
            "[grid]\nkp = 1.0\n",
            "[grid]\nkp = []\n",
            "grid = 1\n",
            "jobs = 2\n",
            "[grid]\nkp = [1]\n\"gains.kp\" = [2]\n",
        ] {
            let e = SweepFile::from_toml_str(bad, "s.toml").unwrap_err();
            assert!(e.to_string().starts_with("s.toml: "), "{e}");
        }
    }

    fn o(objective: f64, share: f64, within: bool) -> Outcome {
        Outcome {
            objective,
            peak_torque_share: share,
            within_limits: within,
        }
    }

    #[test]
    fn best_is_the_lowest_error_within_limits() {
        let runs = [
            o(1.0, 0.5, true),
            o(0.1, 2.0, false),
            o(0.5, 0.9, true),
            o(f64::NAN, 0.1, true),
            o(0.5, 0.8, true),
        ];
        assert_eq!(best(&runs), Some(4), "ties go to the lower torque share");
        assert_eq!(best(&[o(0.1, 2.0, false)]), None);
        assert_eq!(best(&[]), None);
        assert_eq!(best(&[o(0.2, 0.5, true), o(0.2, 0.5, true)]), Some(0));
    }

    #[test]
    fn pareto_front_keeps_the_non_dominated_points() {
        let pts = [
            (0.5, 1.0),
            (1.0, 0.5),
            (0.7, 0.9),
            (0.8, 1.2),
            (2.0, 0.1),
            (0.5, 1.0),
            (f64::NAN, 0.0),
            (2.5, 0.1),
        ];
        assert_eq!(pareto_front(&pts), [0, 2, 1, 4]);
        // Brute force: a point is on the front iff nothing dominates it.
        let dominated = |i: usize| {
            pts.iter().enumerate().any(|(j, q)| {
                j != i && q.0 <= pts[i].0 && q.1 <= pts[i].1 && (q.0 < pts[i].0 || q.1 < pts[i].1)
            })
        };
        for i in [0, 1, 2, 4] {
            assert!(!dominated(i));
        }
        for i in [3, 7] {
            assert!(dominated(i));
        }
    }
}

//! Topic tables: decoded messages flattened into columns (one row a
//! message), written as Parquet or CSV through polars. Nested fields are
//! joined with `.`; numeric arrays that sit beside a joint-name array of the
//! same length (`name` in JointState, `joint_names` in trajectories) get the
//! joint names as suffixes (`position.q1`), others their index
//! (`position.0`). Every table starts with `log_time_ns` (absolute) and
//! `t_s` (s since the log's start). Columns that appear later are null in
//! earlier rows. No MCAP reading here: `commands::export` feeds values.

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::*;
use polars_io::prelude::{CsvWriter, ParquetCompression, ParquetWriter};
use polars_io::SerWriter;

use crate::cdr::Value;

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Format {
    /// Apache Parquet (zstd).
    Parquet,
    /// Comma-separated values.
    Csv,
}

impl Format {
    /// File extension.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Parquet => "parquet",
            Format::Csv => "csv",
        }
    }
}

#[derive(Debug, Clone)]
enum Col {
    F64(Vec<Option<f64>>),
    I64(Vec<Option<i64>>),
    U64(Vec<Option<u64>>),
    Bool(Vec<Option<bool>>),
    Str(Vec<Option<String>>),
}

impl Col {
    fn len(&self) -> usize {
        match self {
            Col::F64(v) => v.len(),
            Col::I64(v) => v.len(),
            Col::U64(v) => v.len(),
            Col::Bool(v) => v.len(),
            Col::Str(v) => v.len(),
        }
    }

    fn pad(&mut self, n: usize) {
        match self {
            Col::F64(v) => v.resize(n, None),
            Col::I64(v) => v.resize(n, None),
            Col::U64(v) => v.resize(n, None),
            Col::Bool(v) => v.resize(n, None),
            Col::Str(v) => v.resize(n, None),
        }
    }
}

#[derive(Debug, Clone)]
enum Cell {
    F(f64),
    I(i64),
    U(u64),
    B(bool),
    S(String),
}

/// Builds one topic's table row by row.
#[derive(Debug, Default)]
pub struct TableBuilder {
    order: Vec<String>,
    cols: BTreeMap<String, Col>,
    rows: usize,
    row: Vec<(String, Cell)>,
}

fn names_of(s: &crate::cdr::Struct) -> Option<Vec<String>> {
    let v = s.get("name").or_else(|| s.get("joint_names"))?;
    match v {
        Value::Array(a) => a.iter().map(|x| x.as_str().map(str::to_string)).collect(),
        _ => None,
    }
}

fn flatten(prefix: &str, v: &Value, names: Option<&[String]>, out: &mut Vec<(String, Cell)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Bool(b) => out.push((prefix.to_string(), Cell::B(*b))),
        Value::I64(i) => out.push((prefix.to_string(), Cell::I(*i))),
        Value::U64(u) => out.push((prefix.to_string(), Cell::U(*u))),
        Value::F64(f) => out.push((prefix.to_string(), Cell::F(*f))),
        Value::String(s) => out.push((prefix.to_string(), Cell::S(s.clone()))),
        Value::Bytes(b) => {
            // Byte blobs (images, point clouds) are not tabular: keep the length.
            out.push((key("len"), Cell::U(b.len() as u64)));
        }
        Value::Array(items) => {
            let named = names.filter(|n| {
                n.len() == items.len()
                    && items
                        .iter()
                        .all(|i| !matches!(i, Value::Struct(_) | Value::String(_)))
            });
            for (i, item) in items.iter().enumerate() {
                let k = match named {
                    Some(n) => key(&n[i]),
                    None => key(&i.to_string()),
                };
                flatten(&k, item, None, out);
            }
        }
        Value::Struct(s) => {
            let n = names_of(s);
            for (k, item) in s.iter() {
                let is_name_field = matches!(k, "name" | "joint_names");
                flatten(
                    &key(k),
                    item,
                    if is_name_field { None } else { n.as_deref() },
                    out,
                );
            }
        }
    }
}

fn flatten_json(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, Cell)>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        serde_json::Value::Null => {}
        serde_json::Value::Bool(b) => out.push((prefix.to_string(), Cell::B(*b))),
        serde_json::Value::Number(n) => out.push((
            prefix.to_string(),
            if let Some(u) = n.as_u64() {
                Cell::U(u)
            } else if let Some(i) = n.as_i64() {
                Cell::I(i)
            } else {
                Cell::F(n.as_f64().unwrap_or(f64::NAN))
            },
        )),
        serde_json::Value::String(s) => out.push((prefix.to_string(), Cell::S(s.clone()))),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .for_each(|(i, x)| flatten_json(&key(&i.to_string()), x, out)),
        serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| flatten_json(&key(k), x, out)),
    }
}

impl TableBuilder {
    /// Adds one JSON-encoded message as a row.
    pub fn push_json(&mut self, log_time_ns: u64, t_s: f64, message: &serde_json::Value) {
        let mut row = vec![
            ("log_time_ns".to_string(), Cell::U(log_time_ns)),
            ("t_s".to_string(), Cell::F(t_s)),
        ];
        flatten_json("", message, &mut row);
        self.push_row(row);
    }

    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rows so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds one message as a row.
    pub fn push(&mut self, log_time_ns: u64, t_s: f64, message: &Value) {
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(("log_time_ns".into(), Cell::U(log_time_ns)));
        row.push(("t_s".into(), Cell::F(t_s)));
        flatten("", message, None, &mut row);
        self.push_row(row);
    }

    fn push_row(&mut self, mut row: Vec<(String, Cell)>) {
        let n = self.rows;
        for (k, cell) in row.drain(..) {
            let col = self.cols.entry(k.clone()).or_insert_with(|| {
                self.order.push(k.clone());
                let mut c = match &cell {
                    Cell::F(_) => Col::F64(Vec::new()),
                    Cell::I(_) => Col::I64(Vec::new()),
                    Cell::U(_) => Col::U64(Vec::new()),
                    Cell::B(_) => Col::Bool(Vec::new()),
                    Cell::S(_) => Col::Str(Vec::new()),
                };
                c.pad(n);
                c
            });
            if col.len() > n {
                continue; // the same key twice in one row: keep the first
            }
            match (col, cell) {
                (Col::F64(v), Cell::F(x)) => v.push(Some(x)),
                (Col::F64(v), Cell::I(x)) => v.push(Some(x as f64)),
                (Col::F64(v), Cell::U(x)) => v.push(Some(x as f64)),
                (Col::I64(v), Cell::I(x)) => v.push(Some(x)),
                (Col::U64(v), Cell::U(x)) => v.push(Some(x)),
                (Col::Bool(v), Cell::B(x)) => v.push(Some(x)),
                (Col::Str(v), Cell::S(x)) => v.push(Some(x)),
                (c, _) => c.pad(n + 1), // type changed between messages: null
            }
        }
        self.rows += 1;
        for c in self.cols.values_mut() {
            c.pad(self.rows);
        }
        self.row = row;
    }

    /// The rows so far as a DataFrame; the builder starts over empty.
    pub fn take_frame(&mut self) -> PolarsResult<DataFrame> {
        std::mem::take(self).into_frame()
    }

    /// The table as a polars DataFrame, columns in first-seen order.
    pub fn into_frame(mut self) -> PolarsResult<DataFrame> {
        let mut columns = Vec::with_capacity(self.order.len());
        for name in &self.order {
            let Some(c) = self.cols.remove(name) else {
                continue;
            };
            let n = PlSmallStr::from(name.as_str());
            let s = match c {
                Col::F64(v) => Series::new(n, v),
                Col::I64(v) => Series::new(n, v),
                Col::U64(v) => Series::new(n, v),
                Col::Bool(v) => Series::new(n, v),
                Col::Str(v) => Series::new(n, v),
            };
            columns.push(s.into());
        }
        DataFrame::new(self.rows, columns)
    }
}

enum Batched {
    Parquet(polars_io::parquet::write::BatchedWriter<std::fs::File>),
    Csv(polars_io::csv::write::BatchedWriter<std::fs::File>),
}

/// Rows per batch written.
pub const BATCH_ROWS: usize = 65_536;

/// Streams one topic's rows into a Parquet or CSV file in batches of
/// [`BATCH_ROWS`], so memory stays bounded. The first batch fixes the
/// columns; columns first seen later are dropped (and counted).
pub struct TopicWriter {
    path: std::path::PathBuf,
    tmp: crate::atomic::AtomicFile,
    format: Format,
    /// The row builder: push rows into it, then call [`TopicWriter::maybe_flush`].
    pub table: TableBuilder,
    writer: Option<(Batched, Schema)>,
    /// Columns seen after the first batch and not written.
    pub dropped: std::collections::BTreeSet<String>,
    /// Rows written.
    pub rows: u64,
}

impl TopicWriter {
    /// A writer of `path` (through a temporary file beside it).
    pub fn create(path: &Path, format: Format) -> anyhow::Result<Self> {
        let tmp = crate::atomic::AtomicFile::new(path)?;
        Ok(TopicWriter {
            path: path.to_path_buf(),
            tmp,
            format,
            table: TableBuilder::new(),
            writer: None,
            dropped: Default::default(),
            rows: 0,
        })
    }

    /// Writes a batch when enough rows are buffered.
    pub fn maybe_flush(&mut self) -> anyhow::Result<()> {
        if self.table.rows() >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        use anyhow::Context as _;
        if self.table.rows() == 0 {
            return Ok(());
        }
        let df = self.table.take_frame()?;
        let what = || format!("writing {}", self.path.display());
        if self.writer.is_none() {
            let schema = df.schema().as_ref().clone();
            let file = self.tmp.try_clone()?;
            let w = match self.format {
                Format::Parquet => Batched::Parquet(
                    ParquetWriter::new(file)
                        .with_compression(ParquetCompression::Zstd(None))
                        .batched(&schema)
                        .map_err(anyhow::Error::from)
                        .with_context(what)?,
                ),
                Format::Csv => Batched::Csv(
                    CsvWriter::new(file)
                        .include_header(true)
                        .batched(&schema)
                        .map_err(anyhow::Error::from)
                        .with_context(what)?,
                ),
            };
            self.writer = Some((w, schema));
        }
        let Some((w, schema)) = &mut self.writer else {
            return Ok(());
        };
        let height = df.height();
        for name in df.get_column_names() {
            if schema.get(name.as_str()).is_none() {
                self.dropped.insert(name.to_string());
            }
        }
        let mut cols = Vec::with_capacity(schema.len());
        for (name, dtype) in schema.iter() {
            let c = match df.column(name.as_str()) {
                Ok(c) => c
                    .cast(dtype)
                    .unwrap_or_else(|_| Column::full_null(name.clone(), height, dtype)),
                Err(_) => Column::full_null(name.clone(), height, dtype),
            };
            cols.push(c);
        }
        let aligned = DataFrame::new(height, cols)?;
        match w {
            Batched::Parquet(p) => p
                .write_batch(&aligned)
                .map_err(anyhow::Error::from)
                .with_context(what)?,
            Batched::Csv(c) => c
                .write_batch(&aligned)
                .map_err(anyhow::Error::from)
                .with_context(what)?,
        }
        self.rows += height as u64;
        Ok(())
    }

    /// Writes what is left and renames the file into place.
    pub fn finish(mut self) -> anyhow::Result<u64> {
        use anyhow::Context as _;
        self.flush()?;
        let what = || format!("writing {}", self.path.display());
        match &mut self.writer {
            Some((Batched::Parquet(p), _)) => {
                p.finish().map_err(anyhow::Error::from).with_context(what)?;
            }
            Some((Batched::Csv(c), _)) => {
                c.finish().map_err(anyhow::Error::from).with_context(what)?
            }
            None => {}
        }
        self.writer = None;
        self.tmp.commit(crate::atomic::Replace::Yes)?;
        Ok(self.rows)
    }
}

/// Writes `df` to `path` in `format` via a temporary file in the same
/// directory, renamed into place when complete.
pub fn write_frame(df: &mut DataFrame, path: &Path, format: Format) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let tmp = crate::atomic::AtomicFile::new(path)?;
    let mut file = tmp.try_clone()?;
    match format {
        Format::Parquet => {
            ParquetWriter::new(&mut file)
                .with_compression(ParquetCompression::Zstd(None))
                .finish(df)
                .map_err(anyhow::Error::from)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        Format::Csv => {
            CsvWriter::new(&mut file)
                .include_header(true)
                .finish(df)
                .map_err(anyhow::Error::from)
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    tmp.commit(crate::atomic::Replace::Yes)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros2msg::Schema;

    #[test]
    fn joint_state_columns_are_named_by_joint() {
        let schema = Schema::parse("sensor_msgs/msg/JointState", "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n").unwrap();
        let mut w = pumalab::ros2::CdrWriter::new();
        let msg = pumalab::ros2::sensor_msgs::JointState {
            header: pumalab::ros2::std_msgs::Header::new(5, "f"),
            name: vec!["q1".into(), "q2".into()],
            position: vec![1.0, 2.0],
            velocity: vec![],
            effort: vec![3.0, 4.0],
        };
        let v = crate::cdr::decode(&schema, w.encode(&msg).unwrap()).unwrap();
        let mut t = TableBuilder::new();
        t.push(7, 0.5, &v);
        t.push(8, 0.6, &v);
        let df = t.into_frame().unwrap();
        let names: Vec<String> = df
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect();
        for c in [
            "log_time_ns",
            "t_s",
            "header.stamp.sec",
            "header.frame_id",
            "name.0",
            "position.q1",
            "position.q2",
            "effort.q2",
        ] {
            assert!(names.contains(&c.to_string()), "{c} not in {names:?}");
        }
        assert_eq!(df.height(), 2);
        let p2 = df.column("position.q2").unwrap().f64().unwrap().get(1);
        assert_eq!(p2, Some(2.0));
    }
}

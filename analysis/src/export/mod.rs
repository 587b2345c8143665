//! Topic tables: decoded messages flattened into columns (one row a
//! message), written as Parquet or CSV through polars. Nested fields are
//! joined with `.`; numeric arrays that sit beside a joint-name array of the
//! same length (`name` in JointState, `joint_names` in trajectories) get the
//! joint names as suffixes (`position.q1`), others their index
//! (`position.0`). Every table starts with `log_time_ns` (absolute) and
//! `t_s` (s since the log's start). Columns that appear later are null in
//! earlier rows. No MCAP reading here: `commands::export` feeds values.
//!
//! Modules: [`flatten`] (the generic naming of a decoded message's cells),
//! [`shape`] (the fast path's leaves and shape of CDR bytes), [`table`]
//! (the column builders both paths fill), [`writer`] (batched Parquet/CSV
//! files of one topic).

pub mod flatten;
pub mod shape;
pub mod table;
pub mod writer;

use std::path::Path;

use polars::prelude::*;
use polars_io::prelude::{CsvWriter, ParquetCompression, ParquetWriter};
use polars_io::SerWriter;

pub use table::TableBuilder;
pub use writer::{TopicWriter, BATCH_ROWS};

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

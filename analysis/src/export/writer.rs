//! One topic's table file: rows buffered in a [`TableBuilder`] and written
//! as Parquet (zstd) or CSV in batches of [`BATCH_ROWS`], through a
//! temporary file renamed into place by [`TopicWriter::finish`]. The first
//! batch fixes the columns and their types.

use std::path::Path;

use polars::prelude::*;
use polars_io::prelude::{CsvWriter, ParquetCompression, ParquetWriter};
use polars_io::SerWriter;

use super::{Format, TableBuilder};

enum Batched {
    Parquet(Box<polars_io::parquet::write::BatchedWriter<std::fs::File>>),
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
            table: TableBuilder::with_capacity(BATCH_ROWS),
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
                Format::Parquet => Batched::Parquet(Box::new(
                    ParquetWriter::new(file)
                        .with_compression(ParquetCompression::Zstd(None))
                        .batched(&schema)
                        .map_err(anyhow::Error::from)
                        .with_context(what)?,
                )),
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

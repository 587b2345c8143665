//! One topic's table: rows buffered in a [`TableBuilder`] and handed on in
//! batches of [`BATCH_ROWS`] to its [`Target`]: a Parquet (zstd) or CSV
//! file, through a temporary file renamed into place by
//! [`TopicWriter::finish`]; memory (the batches, returned by `finish`); or
//! a channel (each batch sent as it fills, for a reader in bounded memory).
//! The first batch fixes the columns and their types, whatever the target.

use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;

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

/// Where a topic's table goes.
#[derive(Debug, Clone)]
pub enum Target {
    /// A Parquet or CSV file (written through a temporary file beside it).
    File {
        /// The file.
        path: PathBuf,
        /// Its format.
        format: Format,
    },
    /// Memory: the batches, returned by [`TopicWriter::finish`].
    Memory,
    /// A channel: each batch is sent as it fills; a hung-up receiver stops
    /// the writer ([`bag_reader::cancel::Cancelled`]).
    Stream(SyncSender<DataFrame>),
}

/// The open end of a [`Target`].
enum Out {
    File {
        path: PathBuf,
        tmp: crate::atomic::AtomicFile,
        format: Format,
        writer: Option<Batched>,
    },
    Memory(Vec<DataFrame>),
    Stream(SyncSender<DataFrame>),
}

/// What a finished [`TopicWriter`] gives.
#[derive(Debug, Default)]
pub struct Finished {
    /// Rows written.
    pub rows: u64,
    /// The batches, for [`Target::Memory`] (else empty).
    pub frames: Vec<DataFrame>,
}

/// Streams one topic's rows into its [`Target`] in batches (of
/// [`BATCH_ROWS`] unless told), so memory stays bounded. The first batch
/// fixes the columns; columns first seen later are dropped (and counted).
pub struct TopicWriter {
    out: Out,
    batch_rows: usize,
    /// The row builder: push rows into it, then call [`TopicWriter::maybe_flush`].
    pub table: TableBuilder,
    schema: Option<Schema>,
    /// Columns seen after the first batch and not written.
    pub dropped: std::collections::BTreeSet<String>,
    /// Rows written.
    pub rows: u64,
}

impl TopicWriter {
    /// A writer of `path` (through a temporary file beside it).
    pub fn create(path: &Path, format: Format) -> anyhow::Result<Self> {
        Self::to(
            Target::File {
                path: path.to_path_buf(),
                format,
            },
            BATCH_ROWS,
        )
    }

    /// A writer to `target` in batches of `batch_rows` (at least 1).
    pub fn to(target: Target, batch_rows: usize) -> anyhow::Result<Self> {
        let out = match target {
            Target::File { path, format } => Out::File {
                tmp: crate::atomic::AtomicFile::new(&path)?,
                path,
                format,
                writer: None,
            },
            Target::Memory => Out::Memory(Vec::new()),
            Target::Stream(tx) => Out::Stream(tx),
        };
        let batch_rows = batch_rows.max(1);
        Ok(TopicWriter {
            out,
            batch_rows,
            table: TableBuilder::with_capacity(batch_rows.min(BATCH_ROWS)),
            schema: None,
            dropped: Default::default(),
            rows: 0,
        })
    }

    /// Writes a batch when enough rows are buffered.
    pub fn maybe_flush(&mut self) -> anyhow::Result<()> {
        if self.table.rows() >= self.batch_rows {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        if self.table.rows() == 0 {
            return Ok(());
        }
        let df = self.table.take_frame()?;
        let schema = self
            .schema
            .get_or_insert_with(|| df.schema().as_ref().clone());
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
        match &mut self.out {
            Out::File {
                path,
                tmp,
                format,
                writer,
            } => write_batch(path, tmp, *format, writer, schema, &aligned)?,
            Out::Memory(frames) => frames.push(aligned),
            Out::Stream(tx) => tx
                .send(aligned)
                .map_err(|_| bag_reader::cancel::Cancelled)?,
        }
        self.rows += height as u64;
        Ok(())
    }

    /// Writes what is left: a file is renamed into place, memory's batches
    /// are returned.
    pub fn finish(mut self) -> anyhow::Result<Finished> {
        use anyhow::Context as _;
        self.flush()?;
        let rows = self.rows;
        match self.out {
            Out::File {
                path, tmp, writer, ..
            } => {
                let what = || format!("writing {}", path.display());
                match writer {
                    Some(Batched::Parquet(p)) => {
                        p.finish().map_err(anyhow::Error::from).with_context(what)?;
                    }
                    Some(Batched::Csv(mut c)) => {
                        c.finish().map_err(anyhow::Error::from).with_context(what)?
                    }
                    None => {}
                }
                tmp.commit(crate::atomic::Replace::Yes)?;
                Ok(Finished {
                    rows,
                    frames: Vec::new(),
                })
            }
            Out::Memory(frames) => Ok(Finished { rows, frames }),
            Out::Stream(_) => Ok(Finished {
                rows,
                frames: Vec::new(),
            }),
        }
    }
}

/// Writes one batch into a file, opening its batched writer (with the
/// columns of `schema`) at the first.
fn write_batch(
    path: &Path,
    tmp: &crate::atomic::AtomicFile,
    format: Format,
    writer: &mut Option<Batched>,
    schema: &Schema,
    batch: &DataFrame,
) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let what = || format!("writing {}", path.display());
    if writer.is_none() {
        let file = tmp.try_clone()?;
        *writer = Some(match format {
            Format::Parquet => Batched::Parquet(Box::new(
                ParquetWriter::new(file)
                    .with_compression(ParquetCompression::Zstd(None))
                    .batched(schema)
                    .map_err(anyhow::Error::from)
                    .with_context(what)?,
            )),
            Format::Csv => Batched::Csv(
                CsvWriter::new(file)
                    .include_header(true)
                    .batched(schema)
                    .map_err(anyhow::Error::from)
                    .with_context(what)?,
            ),
        });
    }
    match writer {
        Some(Batched::Parquet(p)) => p
            .write_batch(batch)
            .map_err(anyhow::Error::from)
            .with_context(what),
        Some(Batched::Csv(c)) => c
            .write_batch(batch)
            .map_err(anyhow::Error::from)
            .with_context(what),
        None => Ok(()),
    }
}

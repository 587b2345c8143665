//! The functions of `pumalab._native`, each the library call behind one
//! `puma-analyze` command (the Python package documents them): `info`,
//! `read` and `batches` (export's tables), `schema`, `messages` (cat),
//! `analyze`, `table` and `table_schema` (analyze --table), `joints`,
//! `figures` and `convert`. Each opens its log inside the released call,
//! so that opening a large or damaged file also runs without the GIL.

use std::path::PathBuf;

use bag_reader::ingest::{IngestError, Log, MessageFilter, ReadOptions};
use polars::prelude::DataFrame;
use puma_analyze::cli::Command;
use puma_analyze::commands::analyze as analyze_cmd;
use puma_analyze::commands::cat::{self, parse_time};
use puma_analyze::commands::export::memory::{self, Selection};
use puma_analyze::commands::info as info_cmd;
use puma_analyze::commands::{fleet_table, Context, Warnings};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::call::released;
use crate::stream::Stream;
use crate::table::NativeTable;
use crate::{errors, flags};

/// Registers the functions.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(info, m)?)?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(schema, m)?)?;
    m.add_function(wrap_pyfunction!(batches, m)?)?;
    m.add_function(wrap_pyfunction!(messages, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(table, m)?)?;
    m.add_function(wrap_pyfunction!(table_schema, m)?)?;
    m.add_function(wrap_pyfunction!(joints, m)?)?;
    m.add_function(wrap_pyfunction!(figures, m)?)?;
    m.add_function(wrap_pyfunction!(convert, m)?)?;
    m.add_function(wrap_pyfunction!(run_flags, m)?)?;
    Ok(())
}

/// How logs are opened: the bundled definitions, then `msg_path`'s.
fn read_options(msg_path: Option<Vec<PathBuf>>) -> ReadOptions {
    ReadOptions {
        msg_path: msg_path.unwrap_or_default(),
        ..Default::default()
    }
}

/// A quiet context that collects the warnings.
fn context(read: ReadOptions) -> (Context, Warnings) {
    let w = Warnings::default();
    let ctx = Context {
        quiet: true,
        read,
        collect: Some(w.clone()),
    };
    (ctx, w)
}

/// `start`/`end` (as `cat` takes them) as a window of Unix times, ns.
fn window(
    py: Python<'_>,
    start: Option<String>,
    end: Option<String>,
) -> PyResult<(Option<cat::TimeArg>, Option<cat::TimeArg>)> {
    let parse = |name: &str, v: Option<String>| -> PyResult<Option<cat::TimeArg>> {
        v.map(|s| parse_time(&s).map_err(|e| errors::argument(py, name, e)))
            .transpose()
    };
    Ok((parse("start", start)?, parse("end", end)?))
}

/// The selection of `topics` (each checked against the log) in a window.
fn selection(
    log: &Log,
    topics: Option<Vec<String>>,
    window: (Option<cat::TimeArg>, Option<cat::TimeArg>),
) -> anyhow::Result<Selection> {
    let topics = topics.unwrap_or_default();
    let available = log.topics();
    let missing: Vec<String> = topics
        .iter()
        .filter(|t| !available.contains(t))
        .cloned()
        .collect();
    if !missing.is_empty() {
        let e = anyhow::Error::from(IngestError::UnknownTopics { missing, available });
        return Err(e.context(log.path.display().to_string()));
    }
    let t0 = log.time_range_ns().map_or(0, |r| r.0);
    Ok(Selection {
        topics,
        start_ns: window.0.map(|t| t.resolve(t0)),
        end_ns: window.1.map(|t| t.resolve(t0)),
    })
}

/// `info --json`, as JSON text.
#[pyfunction]
#[pyo3(signature = (path, msg_path=None))]
fn info(py: Python<'_>, path: PathBuf, msg_path: Option<Vec<PathBuf>>) -> PyResult<String> {
    released(py, || {
        let log = Log::open_with(&path, &read_options(msg_path))?;
        Ok(serde_json::to_string(&info_cmd::report(&log))?)
    })
}

/// The tables of `read`: `([(topic, type, table)], partial, warnings)`.
type Tables = (
    Vec<(String, Option<String>, NativeTable)>,
    bool,
    Vec<String>,
);

/// Every selected topic's table, as `export` builds it.
#[pyfunction]
#[pyo3(signature = (path, topics=None, start=None, end=None, msg_path=None))]
fn read(
    py: Python<'_>,
    path: PathBuf,
    topics: Option<Vec<String>>,
    start: Option<String>,
    end: Option<String>,
    msg_path: Option<Vec<PathBuf>>,
) -> PyResult<Tables> {
    let window = window(py, start, end)?;
    released(py, || {
        let read = read_options(msg_path);
        let log = Log::open_with(&path, &read)?;
        let sel = selection(&log, topics, window)?;
        let (ctx, _) = context(read);
        let set = memory::read_tables(&log, &sel, &ctx)?;
        let tables = set
            .tables
            .into_iter()
            .map(|t| {
                let table = NativeTable::new(t.batches, &DataFrame::empty());
                (t.topic, t.type_name, table)
            })
            .collect();
        Ok((tables, set.partial, set.warnings))
    })
}

/// The columns of one topic's table (a table of no rows), from its first
/// batch, which fixes them; `None` when no message of it decodes.
#[pyfunction]
#[pyo3(signature = (path, topic, msg_path=None))]
fn schema(
    py: Python<'_>,
    path: PathBuf,
    topic: String,
    msg_path: Option<Vec<PathBuf>>,
) -> PyResult<Option<NativeTable>> {
    released(py, || {
        let read = read_options(msg_path);
        let log = Log::open_with(&path, &read)?;
        let sel = selection(&log, Some(vec![topic.clone()]), (None, None))?;
        let (ctx, _) = context(read);
        let (tx, rx) = std::sync::mpsc::sync_channel(0);
        let first = std::thread::scope(|s| {
            let worker = s.spawn(|| {
                memory::stream_table(
                    &log,
                    &topic,
                    &sel,
                    puma_analyze::export::BATCH_ROWS,
                    tx,
                    &ctx,
                )
            });
            let first = rx.recv().ok();
            drop(rx);
            let ended = worker.join();
            match (first, ended) {
                (Some(df), _) => Ok(Some(df)),
                (None, Ok(Ok(_))) => Ok(None),
                (None, Ok(Err(e))) => Err(e),
                (None, Err(_)) => Err(anyhow::anyhow!(
                    "internal error: the schema's reader stopped"
                )),
            }
        })?;
        Ok(first.map(|df| NativeTable::new(vec![df.head(Some(0))], &DataFrame::empty())))
    })
}

/// One topic's table, batch by batch.
#[pyfunction]
#[pyo3(signature = (path, topic, batch_rows, start=None, end=None, msg_path=None))]
fn batches(
    py: Python<'_>,
    path: PathBuf,
    topic: String,
    batch_rows: usize,
    start: Option<String>,
    end: Option<String>,
    msg_path: Option<Vec<PathBuf>>,
) -> PyResult<Stream> {
    if batch_rows == 0 {
        return Err(errors::argument(py, "batch_rows", "must be at least 1"));
    }
    let window = window(py, start, end)?;
    let read = read_options(msg_path);
    let (log, sel) = released(py, || {
        let log = Log::open_with(&path, &read)?;
        let sel = selection(&log, Some(vec![topic.clone()]), window)?;
        Ok((log, sel))
    })?;
    Stream::batches(move |tx| {
        let (ctx, _) = context(read);
        let s = memory::stream_table(&log, &topic, &sel, batch_rows, tx, &ctx)?;
        Ok((s.partial, s.warnings))
    })
    .map_err(|e| errors::to_py(py, &e))
}

/// Lines of `cat` per chunk sent.
const LINES_PER_CHUNK: usize = 512;

/// Decoded messages as `cat`'s lines.
#[pyfunction]
#[pyo3(signature = (path, topics=None, start=None, end=None, msg_path=None))]
fn messages(
    py: Python<'_>,
    path: PathBuf,
    topics: Option<Vec<String>>,
    start: Option<String>,
    end: Option<String>,
    msg_path: Option<Vec<PathBuf>>,
) -> PyResult<Stream> {
    let window = window(py, start, end)?;
    let read = read_options(msg_path);
    let (log, sel) = released(py, || {
        let log = Log::open_with(&path, &read)?;
        let sel = selection(&log, topics, window)?;
        Ok((log, sel))
    })?;
    Stream::lines(move |tx| {
        let (ctx, warnings) = context(read);
        let mut filter = MessageFilter::new().topics(sel.topics.iter().cloned());
        filter.start_ns = sel.start_ns;
        filter.end_ns = sel.end_ns;
        let mut chunk = Vec::with_capacity(LINES_PER_CHUNK);
        let printed = cat::lines(&log, &filter, None, &ctx, &mut |line| {
            chunk.push(String::from_utf8_lossy(line).into_owned());
            if chunk.len() >= LINES_PER_CHUNK {
                let full = std::mem::replace(&mut chunk, Vec::with_capacity(LINES_PER_CHUNK));
                tx.send(full).map_err(|_| bag_reader::cancel::Cancelled)?;
            }
            Ok(())
        })?;
        if !chunk.is_empty() {
            tx.send(chunk).map_err(|_| bag_reader::cancel::Cancelled)?;
        }
        Ok((printed.partial, warnings.take()))
    })
    .map_err(|e| errors::to_py(py, &e))
}

/// The keywords of the analysis (`RunArgs`' flags), for the Python side.
#[pyfunction]
fn run_flags() -> Vec<(String, bool)> {
    flags::run_flags()
}

/// `analyze PATHS --json [flags]` parsed.
fn analyze_args(
    py: Python<'_>,
    function: &str,
    paths: &[PathBuf],
    jobs: Option<u32>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<analyze_cmd::AnalyzeArgs> {
    let mut args: Vec<std::ffi::OsString> = vec!["analyze".into(), "--json".into()];
    if let Some(j) = jobs {
        args.push(format!("--jobs={j}").into());
    }
    args.extend(flags::argv(function, kwargs, &flags::run_flags())?);
    args.push("--".into());
    args.extend(paths.iter().map(|p| p.clone().into_os_string()));
    match flags::parse(py, args, kwargs)? {
        Command::Analyze(a) => {
            // The values clap takes but the analysis refuses (NaN limits).
            if let Err(e) = a.options() {
                let msg = pumalab::error::chain_message(e.chain());
                let name = msg
                    .trim_start_matches("--")
                    .split(':')
                    .next()
                    .unwrap_or("arguments")
                    .replace('-', "_");
                return Err(errors::argument(py, &name, msg));
            }
            Ok(a)
        }
        _ => Err(errors::base(py, "internal error: not analyze".into())),
    }
}

/// `analyze --json` of `paths` (one object for one run, an array for more).
#[pyfunction]
#[pyo3(signature = (paths, msg_path=None, **kwargs))]
fn analyze(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    msg_path: Option<Vec<PathBuf>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let args = analyze_args(py, "analyze", &paths, Some(1), kwargs)?;
    released(py, || {
        let (ctx, _) = context(read_options(msg_path));
        let reports = analyze_cmd::reports(&args, &ctx)?;
        Ok(if reports.len() == 1 {
            serde_json::to_string(&reports[0])?
        } else {
            serde_json::to_string(&reports)?
        })
    })
}

/// `analyze --table`'s rows of `paths`: `(table, partial, warnings)`.
/// With `single_thread`, each log is analyzed on one thread (no decode
/// thread beside it), as `--jobs` > 1 does: for a cluster's workers.
#[pyfunction]
#[pyo3(signature = (paths, jobs=None, msg_path=None, single_thread=false, **kwargs))]
fn table(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    jobs: Option<u32>,
    msg_path: Option<Vec<PathBuf>>,
    single_thread: bool,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(NativeTable, bool, Vec<String>)> {
    if jobs == Some(0) {
        return Err(errors::argument(py, "jobs", "must be at least 1"));
    }
    let args = analyze_args(py, "table", &paths, jobs, kwargs)?;
    released(py, || {
        let (ctx, warnings) = context(read_options(msg_path));
        let decode_thread = single_thread.then_some(false);
        let reports = analyze_cmd::reports_with(&args, &ctx, decode_thread)?;
        let partial = reports.iter().any(|r| r.partial);
        let df = fleet_table::frame(&reports)?;
        Ok((
            NativeTable::new(vec![df], &DataFrame::empty()),
            partial,
            warnings.take(),
        ))
    })
}

/// The columns of `analyze --table` for runs of up to `joints` joints (a
/// table of no rows).
#[pyfunction]
fn table_schema(py: Python<'_>, joints: usize) -> PyResult<NativeTable> {
    let df = fleet_table::frame_with_joints(&[], joints).map_err(|e| errors::to_py(py, &e))?;
    Ok(NativeTable::new(vec![df], &DataFrame::empty()))
}

/// The joints `analyze` would analyze in `path`, read from its flags, its
/// parameters or its first joint-state message.
#[pyfunction]
#[pyo3(signature = (path, msg_path=None, **kwargs))]
fn joints(
    py: Python<'_>,
    path: PathBuf,
    msg_path: Option<Vec<PathBuf>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Vec<String>> {
    let args = analyze_args(py, "joints", std::slice::from_ref(&path), None, kwargs)?;
    released(py, || {
        let opts = args.options()?;
        let log = Log::open_with(&path, &read_options(msg_path))?;
        puma_analyze::runlog::joints(&log, &opts)
    })
}

/// `figures PATHS -o OUT --json`, as JSON text.
#[pyfunction]
#[pyo3(signature = (paths, output, jobs=None, msg_path=None, **kwargs))]
fn figures(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    output: PathBuf,
    jobs: Option<u32>,
    msg_path: Option<Vec<PathBuf>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let mut args: Vec<std::ffi::OsString> = vec!["figures".into(), "--json".into()];
    let mut out = std::ffi::OsString::from("--output=");
    out.push(&output);
    args.push(out);
    if let Some(j) = jobs {
        args.push(format!("--jobs={j}").into());
    }
    args.extend(flags::argv("figures", kwargs, &flags::run_flags())?);
    args.push("--".into());
    args.extend(paths.iter().map(|p| p.clone().into_os_string()));
    let Command::Figures(fa) = flags::parse(py, args, kwargs)? else {
        return Err(errors::base(py, "internal error: not figures".into()));
    };
    released(py, || {
        let (ctx, _) = context(read_options(msg_path));
        let v = puma_analyze::commands::figures::render(&fa, &ctx)?;
        Ok(serde_json::to_string(&v)?)
    })
}

/// `convert SRC -o DST --json`, as JSON text.
#[pyfunction]
#[pyo3(signature = (src, dst, topics=None, force=false, msg_path=None))]
fn convert(
    py: Python<'_>,
    src: PathBuf,
    dst: PathBuf,
    topics: Option<Vec<String>>,
    force: bool,
    msg_path: Option<Vec<PathBuf>>,
) -> PyResult<String> {
    released(py, || {
        let opts = bag_reader::convert::ConvertOptions {
            force,
            topics: topics.unwrap_or_default(),
            read: read_options(msg_path),
        };
        let r = bag_reader::convert::convert_with_progress(&src, &dst, &opts, &mut |_, _| {})?;
        Ok(serde_json::to_string(&r)?)
    })
}

//! `pumalab._native`: the Python extension module under the `pumalab`
//! package (`python/pumalab/`), one thin layer over the library the
//! `puma-analyze` commands use. Each function here opens the log, calls the
//! command's library function with the GIL released ([`call`]), and hands
//! back Arrow tables ([`table`]), JSON text (which the Python side parses)
//! or iterators ([`stream`]). The Python package adds the documented API,
//! the warnings and the engines (Ray, Dask, Spark) on top.
//!
//! Modules: [`call`] (the GIL, Ctrl-C and the cancel flag), [`errors`]
//! (Rust errors as `pumalab.errors` exceptions), [`flags`] (keyword
//! arguments as the commands' flags, parsed by their clap definitions),
//! [`table`] (the Arrow C stream of a table), [`stream`] (`batches` and
//! `messages`, off a worker thread) and [`api`] (the functions).

use pyo3::prelude::*;

mod api;
mod call;
mod errors;
mod flags;
mod stream;
mod table;

/// The module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<table::NativeTable>()?;
    m.add_class::<stream::Stream>()?;
    api::register(m)?;
    m.add("BATCH_ROWS", puma_analyze::export::BATCH_ROWS)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! A table for Python: polars batches (the export pass's, each of the same
//! columns) exported through the Arrow PyCapsule interface
//! (`__arrow_c_stream__`), so that pyarrow, polars, pandas (through
//! pyarrow) and DuckDB take it without copying the columns. Strings and
//! binaries are Arrow's view types (`string_view`, `binary_view`), polars'
//! own layout, so nothing is converted on the way.

use std::sync::Arc;

use polars::prelude::{CompatLevel, DataFrame};
use polars_arrow::array::{Array, StructArray};
use polars_arrow::datatypes::{ArrowDataType, Field as ArrowField};
use polars_arrow::ffi::{export_iterator, ArrowArrayStream};
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

/// One table: its batches (at least one, of zero rows for a schema alone).
#[pyclass(frozen, module = "pumalab._native")]
pub struct NativeTable {
    batches: Arc<Vec<DataFrame>>,
    fields: Vec<ArrowField>,
    rows: usize,
}

impl NativeTable {
    /// The table of `batches` (the first gives the columns; `schema` the
    /// columns when there is none).
    pub fn new(batches: Vec<DataFrame>, schema: &DataFrame) -> Self {
        let first = batches.first().unwrap_or(schema);
        let fields = first
            .columns()
            .iter()
            .map(|c| c.field().to_arrow(CompatLevel::newest()))
            .collect();
        let rows = batches.iter().map(|b| b.height()).sum();
        NativeTable {
            batches: Arc::new(batches),
            fields,
            rows,
        }
    }

    /// The table's batches as one Arrow C stream of struct arrays.
    fn stream(&self) -> ArrowArrayStream {
        let dtype = ArrowDataType::Struct(self.fields.clone());
        let field = ArrowField::new("".into(), dtype.clone(), false);
        let batches = self.batches.clone();
        let iter = (0..batches.len()).flat_map(move |i| {
            let mut df = batches[i].clone();
            df.rechunk_mut();
            let dtype = dtype.clone();
            df.iter_chunks(CompatLevel::newest(), false)
                .map(move |rb| {
                    let len = rb.len();
                    let arrays = rb.into_arrays();
                    Ok(Box::new(StructArray::new(dtype.clone(), len, arrays, None))
                        as Box<dyn Array>)
                })
                .collect::<Vec<_>>()
        });
        export_iterator(Box::new(iter), field)
    }
}

#[pymethods]
impl NativeTable {
    /// Rows.
    #[getter]
    fn num_rows(&self) -> usize {
        self.rows
    }

    /// The column names, in order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.fields.iter().map(|f| f.name.to_string()).collect()
    }

    /// Batches.
    #[getter]
    fn num_batches(&self) -> usize {
        self.batches.len()
    }

    /// The Arrow PyCapsule interface: an `ArrowArrayStream` of the
    /// batches (`requested_schema` is not applied: the columns are given
    /// as they are, which the protocol allows).
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        PyCapsule::new_with_value(py, self.stream(), c"arrow_array_stream")
    }
}

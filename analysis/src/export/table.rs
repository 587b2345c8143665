//! One topic's table under construction: columns in first-seen order, each
//! typed by its first cell (a float column also takes integers; a cell of
//! another type is null), null where a row lacks the column, the first of
//! two cells of one name kept.
//!
//! Rows come in three ways: [`TableBuilder::push`] (a decoded CDR tree),
//! [`TableBuilder::push_json`], and the fast path [`TableBuilder::push_cdr`],
//! which reads the CDR bytes with [`crate::cdr::visit`] into a [`Scan`] and
//! works out column names only once per message shape (per batch): the
//! first message of a shape goes through the generic path, which fixes the
//! column of each leaf; later ones put their leaves straight into those
//! columns. Both paths apply the same rules ([`Column::put`]), so the
//! frames are the same.

use std::collections::HashMap;

use polars::prelude::*;
use polars_arrow::array::{BooleanArray, MutablePlString};
use polars_arrow::bitmap::{Bitmap, MutableBitmap};
use polars_arrow::datatypes::ArrowDataType;

use super::flatten::{flatten, flatten_json, Cell};
use super::shape::{Leaf, Scan};
use crate::cdr::{CdrError, Value};
use crate::ros2msg::Schema;

/// A cell borrowed from a row or a scan.
#[derive(Debug, Clone, Copy)]
enum CellRef<'a> {
    F(f64),
    I(i64),
    U(u64),
    B(bool),
    S(&'a str),
}

impl Cell {
    fn as_ref(&self) -> CellRef<'_> {
        match self {
            Cell::F(x) => CellRef::F(*x),
            Cell::I(x) => CellRef::I(*x),
            Cell::U(x) => CellRef::U(*x),
            Cell::B(x) => CellRef::B(*x),
            Cell::S(x) => CellRef::S(x),
        }
    }
}

/// A column's values; a null is stored as the type's default, marked in
/// [`Column::valid`].
enum Data {
    F64(Vec<f64>),
    I64(Vec<i64>),
    U64(Vec<u64>),
    Bool(MutableBitmap),
    Str(MutablePlString),
}

/// One column: its values so far (`len` of them), and which are set
/// (`None` while none is null).
struct Column {
    name: PlSmallStr,
    data: Data,
    valid: Option<MutableBitmap>,
    len: usize,
}

/// Initial capacity of a column, unless the builder is given one.
const CAPACITY: usize = 1024;

impl Column {
    fn new(name: &str, first: CellRef<'_>, capacity: usize) -> Self {
        let data = match first {
            CellRef::F(_) => Data::F64(Vec::with_capacity(capacity)),
            CellRef::I(_) => Data::I64(Vec::with_capacity(capacity)),
            CellRef::U(_) => Data::U64(Vec::with_capacity(capacity)),
            CellRef::B(_) => Data::Bool(MutableBitmap::with_capacity(capacity)),
            CellRef::S(_) => Data::Str(MutablePlString::with_capacity(capacity)),
        };
        Column {
            name: PlSmallStr::from(name),
            data,
            valid: None,
            len: 0,
        }
    }

    fn null(&mut self) {
        match &mut self.data {
            Data::F64(v) => v.push(0.0),
            Data::I64(v) => v.push(0),
            Data::U64(v) => v.push(0),
            Data::Bool(v) => v.push(false),
            Data::Str(v) => v.push_value_ignore_validity(""),
        }
        let len = self.len;
        self.valid
            .get_or_insert_with(|| {
                let mut m = MutableBitmap::with_capacity(len.max(CAPACITY));
                m.extend_constant(len, true);
                m
            })
            .push(false);
        self.len += 1;
    }

    fn pad(&mut self, n: usize) {
        while self.len < n {
            self.null();
        }
    }

    /// Puts `cell` in row `row`: nulls up to it, then the value (or null
    /// if its type does not fit). A second cell for the row is ignored.
    #[inline]
    fn put(&mut self, row: usize, cell: CellRef<'_>) {
        if self.len > row {
            return; // the same key twice in one row: keep the first
        }
        self.pad(row);
        match (&mut self.data, cell) {
            (Data::F64(v), CellRef::F(x)) => v.push(x),
            (Data::F64(v), CellRef::I(x)) => v.push(x as f64),
            (Data::F64(v), CellRef::U(x)) => v.push(x as f64),
            (Data::I64(v), CellRef::I(x)) => v.push(x),
            (Data::U64(v), CellRef::U(x)) => v.push(x),
            (Data::Bool(v), CellRef::B(x)) => v.push(x),
            (Data::Str(v), CellRef::S(x)) => v.push_value_ignore_validity(x),
            _ => {
                // type changed between messages: null
                self.null();
                return;
            }
        }
        if let Some(valid) = &mut self.valid {
            valid.push(true);
        }
        self.len += 1;
    }

    fn finish(mut self, rows: usize) -> polars::prelude::Column {
        self.pad(rows);
        let valid: Option<Bitmap> = self.valid.map(Into::into);
        let name = self.name;
        let s = match self.data {
            Data::F64(v) => Float64Chunked::from_vec_validity(name, v, valid).into_series(),
            Data::I64(v) => Int64Chunked::from_vec_validity(name, v, valid).into_series(),
            Data::U64(v) => UInt64Chunked::from_vec_validity(name, v, valid).into_series(),
            Data::Bool(v) => {
                let a = BooleanArray::new(ArrowDataType::Boolean, v.into(), valid);
                BooleanChunked::with_chunk(name, a).into_series()
            }
            Data::Str(v) => {
                let a = v.freeze().with_validity(valid);
                StringChunked::with_chunk(name, a).into_series()
            }
        };
        s.into()
    }
}

/// Marks a leaf whose column is taken by an earlier cell of its row.
const SKIP: u32 = u32::MAX;

/// Most shapes remembered per batch; messages of further shapes take the
/// generic path.
const MAX_SHAPES: usize = 4096;

/// Builds one topic's table row by row.
#[derive(Default)]
pub struct TableBuilder {
    names: Vec<String>,
    index: HashMap<String, usize>,
    cols: Vec<Column>,
    rows: usize,
    row: Vec<(String, Cell)>,
    scan: Scan,
    /// The layout of the last message scanned (most repeat it).
    plan: crate::cdr::VisitPlan,
    /// Shape -> index in `maps`.
    shapes: HashMap<Vec<u8>, usize>,
    /// The column of each cell of a shape (`log_time_ns`, `t_s`, then the
    /// leaves), for this batch's columns.
    maps: Vec<Vec<u32>>,
    /// The last shape met and its map (most topics keep one shape).
    last: Option<(Vec<u8>, usize)>,
    /// Rows a new column has room for (0: [`CAPACITY`]).
    capacity: usize,
}

impl std::fmt::Debug for TableBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TableBuilder")
            .field("columns", &self.names)
            .field("rows", &self.rows)
            .finish_non_exhaustive()
    }
}

impl TableBuilder {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty table whose columns are sized for `rows` rows from the
    /// start (no regrowing while a batch of that size fills).
    pub fn with_capacity(rows: usize) -> Self {
        TableBuilder {
            capacity: rows,
            ..Self::default()
        }
    }

    /// Rows so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds one JSON-encoded message as a row.
    pub fn push_json(&mut self, log_time_ns: u64, t_s: f64, message: &serde_json::Value) {
        let mut row = self.start_row(log_time_ns, t_s);
        flatten_json("", message, &mut row);
        self.push_row(&row);
        self.row = row;
    }

    /// Adds one message as a row.
    pub fn push(&mut self, log_time_ns: u64, t_s: f64, message: &Value) {
        let mut row = self.start_row(log_time_ns, t_s);
        flatten("", message, None, &mut row);
        self.push_row(&row);
        self.row = row;
    }

    /// Adds one CDR message of `schema` (its bytes, header included) from
    /// channel `channel` as a row: the same row as [`TableBuilder::push`]
    /// of its decoded tree, and the same error as [`crate::cdr::decode`]
    /// (no row then).
    pub fn push_cdr(
        &mut self,
        channel: usize,
        schema: &Schema,
        data: &[u8],
        log_time_ns: u64,
        t_s: f64,
    ) -> Result<(), CdrError> {
        self.scan.reset(channel);
        crate::cdr::visit_planned(
            schema,
            channel as u64 + 1,
            data,
            &mut self.scan,
            &mut self.plan,
        )?;
        let known = match &mut self.last {
            Some((shape, i)) if *shape == self.scan.shape => Some(*i),
            last => {
                let i = self.shapes.get(&self.scan.shape).copied();
                if let Some(i) = i {
                    let shape = &mut last.get_or_insert_with(|| (Vec::new(), i)).0;
                    shape.clear();
                    shape.extend_from_slice(&self.scan.shape);
                    if let Some((_, j)) = last {
                        *j = i;
                    }
                }
                i
            }
        };
        if let Some(map) = known.and_then(|i| self.maps.get(i)) {
            if map.len() == self.scan.leaves.len() + 2 {
                let n = self.rows;
                put(&mut self.cols, map[0], n, CellRef::U(log_time_ns));
                put(&mut self.cols, map[1], n, CellRef::F(t_s));
                for (&c, leaf) in map[2..].iter().zip(&self.scan.leaves) {
                    let cell = match *leaf {
                        Leaf::F(x) => CellRef::F(x),
                        Leaf::I(x) => CellRef::I(x),
                        Leaf::U(x) => CellRef::U(x),
                        Leaf::B(x) => CellRef::B(x),
                        Leaf::S(a, b) => CellRef::S(self.scan.str(a, b)),
                    };
                    put(&mut self.cols, c, n, cell);
                }
                self.rows += 1;
                return Ok(());
            }
        }
        // A new shape: the generic path names the cells.
        let value = crate::cdr::decode(schema, data)?;
        let mut row = self.start_row(log_time_ns, t_s);
        flatten("", &value, None, &mut row);
        self.push_row(&row);
        if row.len() == self.scan.leaves.len() + 2 && self.shapes.len() < MAX_SHAPES {
            let mut seen = vec![false; self.cols.len()];
            let map = row
                .iter()
                .map(|(k, _)| match self.index.get(k) {
                    Some(&c) if !seen[c] => {
                        seen[c] = true;
                        c as u32
                    }
                    _ => SKIP,
                })
                .collect();
            self.shapes.insert(self.scan.shape.clone(), self.maps.len());
            self.maps.push(map);
        }
        self.row = row;
        Ok(())
    }

    fn start_row(&mut self, log_time_ns: u64, t_s: f64) -> Vec<(String, Cell)> {
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        row.push(("log_time_ns".into(), Cell::U(log_time_ns)));
        row.push(("t_s".into(), Cell::F(t_s)));
        row
    }

    fn push_row(&mut self, row: &[(String, Cell)]) {
        let n = self.rows;
        for (k, cell) in row {
            let c = match self.index.get(k) {
                Some(&c) => c,
                None => {
                    let c = self.cols.len();
                    let capacity = if self.capacity > 0 {
                        self.capacity
                    } else {
                        CAPACITY
                    };
                    self.cols.push(Column::new(k, cell.as_ref(), capacity));
                    self.names.push(k.clone());
                    self.index.insert(k.clone(), c);
                    c
                }
            };
            self.cols[c].put(n, cell.as_ref());
        }
        self.rows += 1;
    }

    /// The rows so far as a DataFrame; the builder starts over empty (with
    /// the same capacity).
    pub fn take_frame(&mut self) -> PolarsResult<DataFrame> {
        let capacity = self.capacity;
        std::mem::replace(self, Self::with_capacity(capacity)).into_frame()
    }

    /// The table as a polars DataFrame, columns in first-seen order.
    pub fn into_frame(self) -> PolarsResult<DataFrame> {
        let rows = self.rows;
        let columns = self.cols.into_iter().map(|c| c.finish(rows)).collect();
        DataFrame::new(rows, columns)
    }
}

#[inline]
fn put(cols: &mut [Column], c: u32, row: usize, cell: CellRef<'_>) {
    if let Some(col) = cols.get_mut(c as usize) {
        col.put(row, cell);
    }
}

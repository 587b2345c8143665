//! The generic flattening of one decoded message (a CDR [`Value`] tree or a
//! JSON value) into `(column name, cell)` pairs, in message order: nested
//! fields joined with `.`, numeric arrays beside a same-length joint-name
//! array (`name`, else `joint_names`) suffixed by joint name, other arrays
//! by index, byte blobs as their length (`.len`).

use crate::cdr::Value;

/// One value of a row.
#[derive(Debug, Clone)]
pub enum Cell {
    /// A float.
    F(f64),
    /// A signed integer.
    I(i64),
    /// An unsigned integer (also byte-blob lengths).
    U(u64),
    /// A bool.
    B(bool),
    /// A string.
    S(String),
}

fn names_of(s: &crate::cdr::Struct) -> Option<Vec<String>> {
    let v = s.get("name").or_else(|| s.get("joint_names"))?;
    match v {
        Value::Array(a) => a.iter().map(|x| x.as_str().map(str::to_string)).collect(),
        _ => None,
    }
}

/// The column name of `k` under `prefix` (`prefix.k`, or `k` at the top).
fn child(prefix: &str, k: &str) -> String {
    if prefix.is_empty() {
        k.to_string()
    } else {
        format!("{prefix}.{k}")
    }
}

/// Appends the cells of `v` (named under `prefix`) to `out`.
pub fn flatten(prefix: &str, v: &Value, names: Option<&[String]>, out: &mut Vec<(String, Cell)>) {
    let key = |k: &str| child(prefix, k);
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

/// Appends the cells of a JSON value (named under `prefix`) to `out`;
/// nulls give no cell.
pub fn flatten_json(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, Cell)>) {
    let key = |k: &str| child(prefix, k);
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

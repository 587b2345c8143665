//! The values of a ROS 2 text: a constant's `VALUE` and a field's default,
//! read into a [`Literal`] as rosidl reads them (`rosidl_adapter.parser`,
//! `parse_value_string` and `parse_primitive_value_string`, Jazzy 4.6.6),
//! not as rosbags does: where the two differ, this follows rosidl, since
//! rosidl is what builds the types whose texts rosbag2 records. The
//! differences, each checked against both (`analysis/tests/msg_grammar.rs`):
//!
//! - integers are Python's `int(s)`, then `int(s, 0)`: `017` is decimal 17
//!   (rosbags reads C octal: 15); `0o17`, `0O17`, `0B101`, `1_000` and
//!   `0x_1f` are numbers (rosbags refuses them); `0x1F`, `-0x10`, `0b101`
//!   are read alike. The value must fit the type (`uint8 A=256` is an
//!   error; rosbags keeps 256);
//! - `bool` takes `true`, `false` in any case, `1` and `0`, nothing else
//!   (rosbags takes any integer: `bool A=2`);
//! - `byte` and `char` are integers 0..=255 (`char A=a` is an error);
//! - floats are Python's `float(s)`: `nan`, `inf`, `-Infinity`, `1_0.5`
//!   are numbers (rosbags keeps `nan` as a string); `0x10` is an error; no
//!   range check for `float32` (the value is kept as a double, as rosidl);
//! - a string loses one pair of outer quotes; an unescaped quote of the same
//!   kind inside is an error; `\"` (or `\'`) becomes the quote (rosbags
//!   keeps the backslash); an empty constant `string S=` is the empty string
//!   (rosbags refuses it); the bound of `string<=N` counts characters;
//! - an array default is `[a, b]` with the count of a fixed array exactly,
//!   of a bounded one at most; string elements split as rosidl splits them,
//!   quotes and commas included.
//!
//! Digits are ASCII only: Python's `int` and `float` also take other Unicode
//! decimal digits (`int32 A=٣` is 3 to rosidl), which are refused here.

use super::{ArrayKind, ElementType, FieldType, Primitive};

/// A value of a ROS 2 text, as rosidl reads it (see the [module docs](self)).
#[derive(Debug, Clone)]
pub enum Literal {
    /// `bool`.
    Bool(bool),
    /// Any integer type, `byte` and `char` included (every range fits).
    Int(i128),
    /// `float32` or `float64`, as a double (rosidl does not round a
    /// `float32` value).
    Float(f64),
    /// `string` or `wstring`, quotes and escapes removed.
    Str(String),
    /// An array default, one literal per element.
    Array(Vec<Literal>),
}

/// Floats compare by their bits, so that a `nan` default equals itself and
/// `Literal` is `Eq` like the field and constant holding it.
impl PartialEq for Literal {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Bool(a), Self::Bool(b)) => a == b,
            (Self::Int(a), Self::Int(b)) => a == b,
            (Self::Float(a), Self::Float(b)) => a.to_bits() == b.to_bits(),
            (Self::Str(a), Self::Str(b)) => a == b,
            (Self::Array(a), Self::Array(b)) => a == b,
            _ => false,
        }
    }
}

impl Eq for Literal {}

type Res<T> = std::result::Result<T, String>;

/// Whether `name` is a constant name as rosidl (and rosbags) take it:
/// `^[A-Z]([A-Z0-9_]?[A-Z0-9]+)*$`, upper case, no `__`, no trailing `_`.
pub(super) fn is_constant_name(name: &str) -> bool {
    let b = name.as_bytes();
    b.first().is_some_and(u8::is_ascii_uppercase)
        && b.iter()
            .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || *c == b'_')
        && !name.contains("__")
        && !name.ends_with('_')
}

/// The value `text` (comment removed, trimmed) of a field or constant of
/// type `ty`, as rosidl's `parse_value_string` reads it. Only primitives,
/// strings and arrays of them take a value.
pub(super) fn parse_value(ty: &FieldType, text: &str) -> Res<Literal> {
    // rosidl replaces every tab of the text with a space before it reads it.
    let text = text.replace('\t', " ");
    if matches!(ty.element, ElementType::Nested(_)) {
        return Err("only primitive and string fields take a default".into());
    }
    let (size, bounded) = match ty.array {
        ArrayKind::Single => return parse_element(&ty.element, &text),
        ArrayKind::Fixed(n) => (Some(n), false),
        ArrayKind::Bounded(n) => (Some(n), true),
        ArrayKind::Unbounded => (None, false),
    };
    let inner = text
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(|| format!("array value `{text}` must start with `[` and end with `]`"))?;
    let items: Vec<String> = match ty.element {
        ElementType::String { .. } | ElementType::WString { .. } => split_strings(inner)?,
        _ if inner.is_empty() => Vec::new(),
        _ => inner.split(',').map(str::to_owned).collect(),
    };
    match size {
        Some(n) if !bounded && items.len() != n => {
            return Err(format!(
                "array value `{text}` must have exactly {n} elements, not {}",
                items.len()
            ))
        }
        Some(n) if bounded && items.len() > n => {
            return Err(format!(
                "array value `{text}` must have at most {n} elements, not {}",
                items.len()
            ))
        }
        _ => {}
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| {
            parse_element(&ty.element, item.trim())
                .map_err(|e| format!("element {i} of `{text}`: {e}"))
        })
        .collect::<Res<Vec<_>>>()
        .map(Literal::Array)
}

/// One primitive or string value (rosidl's `parse_primitive_value_string`).
fn parse_element(element: &ElementType, s: &str) -> Res<Literal> {
    let p = match element {
        ElementType::Primitive(p) => *p,
        ElementType::String { max_len } | ElementType::WString { max_len } => {
            return parse_string(s, *max_len).map(Literal::Str)
        }
        ElementType::Nested(_) => {
            return Err("only primitive and string fields take a default".into())
        }
    };
    let (lo, hi): (i128, i128) = match p {
        Primitive::Bool => {
            return match s.to_ascii_lowercase().as_str() {
                "true" | "1" => Ok(Literal::Bool(true)),
                "false" | "0" => Ok(Literal::Bool(false)),
                _ => Err(format!(
                    "`{s}` is not a bool: `true`/`1` or `false`/`0`, in any case"
                )),
            }
        }
        Primitive::Float32 | Primitive::Float64 => {
            return python_float(s)
                .map(Literal::Float)
                .ok_or_else(|| format!("`{s}` is not a floating-point number"))
        }
        Primitive::Byte | Primitive::Char | Primitive::Uint8 => (0, u8::MAX.into()),
        Primitive::Int8 => (i8::MIN.into(), i8::MAX.into()),
        Primitive::Int16 => (i16::MIN.into(), i16::MAX.into()),
        Primitive::Uint16 => (0, u16::MAX.into()),
        Primitive::Int32 => (i32::MIN.into(), i32::MAX.into()),
        Primitive::Uint32 => (0, u32::MAX.into()),
        Primitive::Int64 => (i64::MIN.into(), i64::MAX.into()),
        Primitive::Uint64 => (0, u64::MAX.into()),
    };
    let range = || format!("an integer in {lo}..={hi} for {}", p.name());
    if s.is_empty() {
        return Err(format!("no value: expected {}", range()));
    }
    match python_int(s, true) {
        Some(v) if (lo..=hi).contains(&v) => Ok(Literal::Int(v)),
        _ => Err(format!("`{s}` is not {}", range())),
    }
}

/// Python's `int(s)` and, with `prefixed`, then `int(s, 0)`, as rosidl
/// tries them for a value (a size is `int(s)` alone): a sign, then decimal
/// digits (leading zeros allowed), or with `prefixed` `0x`/`0o`/`0b` (any
/// case) and digits of that base; single `_` between digits (and after the
/// prefix). `None` if `s` is none of these or does not fit an `i128`.
pub(super) fn python_int(s: &str, prefixed: bool) -> Option<i128> {
    let s = s.trim();
    let (neg, body) = match s.as_bytes().first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let lower = body.get(..2).map(str::to_ascii_lowercase);
    let (radix, digits) = match lower.as_deref().filter(|_| prefixed) {
        Some("0x") => (16, &body[2..]),
        Some("0o") => (8, &body[2..]),
        Some("0b") => (2, &body[2..]),
        _ => (10, body),
    };
    // After a base prefix an `_` may come first (`0x_1f`); elsewhere only
    // between two digits.
    let digits = match digits.strip_prefix('_') {
        Some(rest) if radix != 10 => rest,
        _ => digits,
    };
    let clean = without_underscores(digits, |c| c.is_digit(radix), |_| false)?;
    let v = i128::from_str_radix(&clean, radix).ok()?;
    Some(if neg { -v } else { v })
}

/// Python's `float(s)`: Rust's reading (which takes `inf`, `infinity` and
/// `nan` in any case, like Python), after Python's single `_` between two
/// digits is removed.
fn python_float(s: &str) -> Option<f64> {
    let clean = without_underscores(
        s.trim(),
        |c| c.is_ascii_digit(),
        |c| "+-.eEinfatyINFATY".contains(c),
    )?;
    clean.parse::<f64>().ok()
}

/// `s` without its underscores, if each stands between two `digit`s and
/// every other character is a `digit` or passes `other`; `None` for an
/// empty `s`.
fn without_underscores(
    s: &str,
    digit: impl Fn(char) -> bool,
    other: impl Fn(char) -> bool,
) -> Option<String> {
    let chars: Vec<char> = s.chars().collect();
    if chars.is_empty() {
        return None;
    }
    let mut out = String::with_capacity(s.len());
    for (i, &c) in chars.iter().enumerate() {
        if c == '_' {
            let before = i.checked_sub(1).and_then(|j| chars.get(j)).copied();
            let after = chars.get(i + 1).copied();
            if !(before.is_some_and(&digit) && after.is_some_and(&digit)) {
                return None;
            }
        } else if digit(c) || other(c) {
            out.push(c);
        } else {
            return None;
        }
    }
    Some(out)
}

/// A string value: one pair of outer quotes removed, then the escaped quote
/// of that kind unescaped; an unescaped one inside is an error. `max_len`
/// in characters, as rosidl counts.
fn parse_string(s: &str, max_len: Option<usize>) -> Res<String> {
    let mut value = s.to_owned();
    for q in ['"', '\''] {
        if s.starts_with(q) && s.ends_with(q) {
            let chars: Vec<char> = s.chars().collect();
            let inner: String = py_slice(&chars, 1, chars.len().saturating_sub(1))
                .iter()
                .collect();
            let mut prev = None;
            for c in inner.chars() {
                if c == q && prev != Some('\\') {
                    return Err(format!("unescaped {q} inside the string `{s}`"));
                }
                prev = Some(c);
            }
            value = inner.replace(&format!("\\{q}"), &q.to_string());
            break;
        }
    }
    match max_len {
        Some(n) if value.chars().count() > n => Err(format!(
            "string `{value}` is longer than its bound of {n} characters"
        )),
        _ => Ok(value),
    }
}

/// The elements of a string array's value between its brackets, split as
/// rosidl's `parse_string_array_value_string` splits them (its quirks
/// included, since they decide which texts are valid).
fn split_strings(inner: &str) -> Res<Vec<String>> {
    let mut s: Vec<char> = inner.chars().collect();
    let mut values = Vec::new();
    let lstrip = |s: &mut Vec<char>| {
        let n = s.iter().take_while(|&&c| c == ' ').count();
        s.drain(..n);
    };
    while !s.is_empty() {
        lstrip(&mut s);
        match s.first() {
            Some(',') => return Err(format!("unexpected `,` at the start of `{inner}`")),
            None => return Err(format!("bad string array `[{inner}]`")),
            Some(_) => {}
        }
        let mut quoted = false;
        for q in ['"', '\''] {
            if s.first() == Some(&q) {
                quoted = true;
                let end = matching_end_quote(&s, q)
                    .ok_or_else(|| format!("string `{inner}` is not quoted properly"))?;
                let value: String = py_slice(&s, 1, end + 1).iter().collect();
                values.push(value.replace(&format!("\\{q}"), &q.to_string()));
                s.drain(..(end + 2).min(s.len()));
            }
        }
        if !quoted {
            match s.iter().position(|&c| c == ',') {
                None => {
                    values.push(s.iter().collect());
                    s.clear();
                }
                Some(i) => {
                    values.push(s[..i].iter().collect());
                    s.drain(..i);
                }
            }
        }
        lstrip(&mut s);
        if s.first() == Some(&',') {
            s.remove(0);
        }
    }
    Ok(values)
}

/// rosidl's `find_matching_end_quote`, index arithmetic included: the index
/// (into `s`, minus one) of the quote closing the one at `s[0]`.
fn matching_end_quote(s: &[char], q: char) -> Option<usize> {
    let mut s = s;
    let mut base = 0;
    while !s.is_empty() {
        let end = s[1..].iter().position(|&c| c == q)?;
        if s.get(end..end + 2) != Some(&['\\', q][..]) {
            return Some(base + end);
        }
        s = py_slice(s, end + 2, s.len());
        base = end + 2;
    }
    None
}

/// Python's `s[start:end]` for non-negative bounds: clamped, never failing.
fn py_slice(s: &[char], start: usize, end: usize) -> &[char] {
    let end = end.min(s.len());
    s.get(start.min(end)..end).unwrap_or(&[])
}

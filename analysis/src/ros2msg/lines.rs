//! The line level of a schema text: comments, sections (`====` + `MSG:`),
//! field and constant lines and type tokens, before any type is resolved.

use super::{ArrayKind, ElementType, Primitive, Result, SchemaError};

/// Built-in sections, used when the schema text does not carry them.
pub(super) const BUILTINS: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "builtin_interfaces/msg/Duration",
        "int32 sec\nuint32 nanosec\n",
    ),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
];

/// One line that defines a field or constant, before type resolution.
#[derive(Debug)]
pub(super) struct RawLine {
    pub(super) ty: String,
    pub(super) name: String,
    /// `Some` for a constant.
    pub(super) constant: Option<String>,
    pub(super) default: Option<String>,
    pub(super) line: usize,
}

#[derive(Debug)]
pub(super) struct Section {
    pub(super) name: String,
    pub(super) lines: Vec<RawLine>,
    pub(super) builtin: bool,
}

/// `pkg/Type` -> `pkg/msg/Type`; `pkg/sub/Type` unchanged; else `None`.
pub(super) fn normalize_full_name(name: &str) -> Option<String> {
    let parts: Vec<&str> = name.split('/').collect();
    let ok = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    match parts.as_slice() {
        [pkg, ty] if ok(pkg) && ok(ty) => Some(format!("{pkg}/msg/{ty}")),
        [pkg, sub, ty] if ok(pkg) && ok(sub) && ok(ty) => Some(name.to_owned()),
        _ => None,
    }
}

pub(super) fn is_separator(line: &str) -> bool {
    line.len() >= 3 && line.bytes().all(|b| b == b'=')
}

/// Text before the comment of `line`. A `#` inside a quoted value (a quote
/// opening right after whitespace, `=`, `[` or `,`) is not a comment.
pub(super) fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    let mut prev = ' ';
    let mut escaped = false;
    for (i, c) in line.char_indices() {
        match quote {
            Some(q) => {
                if escaped {
                    escaped = false;
                } else if c == '\\' {
                    escaped = true;
                } else if c == q {
                    quote = None;
                }
            }
            None => {
                if c == '#' {
                    return &line[..i];
                }
                if (c == '"' || c == '\'') && (prev.is_whitespace() || "=[,".contains(prev)) {
                    quote = Some(c);
                }
            }
        }
        prev = c;
    }
    line
}

pub(super) fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

pub(super) fn split_sections(top_name: &str, text: &str) -> Result<Vec<Section>> {
    let mut sections = vec![Section {
        name: top_name.to_owned(),
        lines: Vec::new(),
        builtin: false,
    }];
    let mut awaiting_msg: Option<usize> = None; // line of the separator
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let code = strip_comment(raw).trim();
        if code.is_empty() {
            continue;
        }
        if is_separator(code) {
            awaiting_msg = Some(line_no);
            continue;
        }
        if let Some(sep_line) = awaiting_msg.take() {
            let name = code
                .strip_prefix("MSG:")
                .map(str::trim)
                .and_then(normalize_full_name)
                .ok_or_else(|| SchemaError::Syntax {
                    message: sections.last().map(|s| s.name.clone()).unwrap_or_default(),
                    line: line_no,
                    reason: format!(
                        "the separator on line {sep_line} must be followed by `MSG: pkg/Type`"
                    ),
                    text: code.to_owned(),
                })?;
            sections.push(Section {
                name,
                lines: Vec::new(),
                builtin: false,
            });
            continue;
        }
        let section = sections.len() - 1;
        let parsed = parse_line(code, line_no).map_err(|reason| SchemaError::Syntax {
            message: sections[section].name.clone(),
            line: line_no,
            reason,
            text: code.to_owned(),
        })?;
        sections[section].lines.push(parsed);
    }
    if let Some(sep_line) = awaiting_msg {
        return Err(SchemaError::Syntax {
            message: sections.last().map(|s| s.name.clone()).unwrap_or_default(),
            line: sep_line,
            reason: "separator at the end of the schema, with no `MSG: pkg/Type` after it".into(),
            text: "=".repeat(3),
        });
    }
    Ok(sections)
}

/// Parse `TYPE NAME`, `TYPE NAME DEFAULT` or `TYPE NAME=VALUE` (comment
/// already removed, trimmed, non-empty).
pub(super) fn parse_line(code: &str, line: usize) -> std::result::Result<RawLine, String> {
    let (ty, rest) = code
        .split_once(char::is_whitespace)
        .ok_or_else(|| "expected `TYPE NAME`".to_owned())?;
    let rest = rest.trim_start();
    let name_len = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    let (name, after) = rest.split_at(name_len);
    if !is_identifier(name) {
        return Err(format!(
            "bad field name `{}`",
            rest.split_whitespace().next().unwrap_or("")
        ));
    }
    let after_trim = after.trim_start();
    let (constant, default) = if let Some(value) = after_trim.strip_prefix('=') {
        (Some(value.trim().to_owned()), None)
    } else if after_trim.is_empty() {
        (None, None)
    } else if after.starts_with(char::is_whitespace) {
        (None, Some(after_trim.to_owned()))
    } else {
        return Err(format!("unexpected `{after}` after field name `{name}`"));
    };
    if constant.as_deref() == Some("") {
        return Err(format!("constant `{name}` has no value"));
    }
    Ok(RawLine {
        ty: ty.to_owned(),
        name: name.to_owned(),
        constant,
        default,
        line,
    })
}

/// What a type token names before resolution.
pub(super) enum TypeToken<'a> {
    Element(ElementType),
    Named(&'a str),
}

/// Split `base[...]` into element token and array kind.
pub(super) fn parse_type_token(
    tok: &str,
) -> std::result::Result<(TypeToken<'_>, ArrayKind), String> {
    let (base, array) = match tok.find('[') {
        None => (tok, ArrayKind::Single),
        Some(open) => {
            let inner = tok[open + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("array type `{tok}` must end with `]`"))?;
            let kind = if inner.is_empty() {
                ArrayKind::Unbounded
            } else if let Some(n) = inner.strip_prefix("<=") {
                ArrayKind::Bounded(parse_count(n, tok)?)
            } else {
                match parse_count(inner, tok)? {
                    0 => {
                        return Err(format!(
                            "fixed array `{tok}` must have at least one element"
                        ))
                    }
                    n => ArrayKind::Fixed(n),
                }
            };
            (&tok[..open], kind)
        }
    };
    let (base_name, bound) = match base.split_once("<=") {
        Some((b, n)) => (b, Some(parse_count(n, tok)?)),
        None => (base, None),
    };
    let element = match base_name {
        "string" => TypeToken::Element(ElementType::String { max_len: bound }),
        "wstring" => TypeToken::Element(ElementType::WString { max_len: bound }),
        _ if bound.is_some() => {
            return Err(format!("only strings take a bound, not `{base_name}`"))
        }
        _ => match Primitive::from_name(base_name) {
            Some(p) => TypeToken::Element(ElementType::Primitive(p)),
            None if base_name.is_empty() || base_name.contains(['<', '>', '=', ']']) => {
                return Err(format!("bad type `{tok}`"))
            }
            None => TypeToken::Named(base_name),
        },
    };
    Ok((element, array))
}

pub(super) fn parse_count(s: &str, tok: &str) -> std::result::Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .map_err(|_| format!("bad size `{s}` in type `{tok}`"))
        .and_then(|n| {
            u32::try_from(n)
                .map(|_| n)
                .map_err(|_| format!("size {n} in `{tok}` exceeds 2^32-1"))
        })
}

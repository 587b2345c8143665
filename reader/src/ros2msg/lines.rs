//! The line level of a schema text: comments, sections (`====` + `MSG:`),
//! field and constant lines and type tokens, before any type is resolved.

use super::{ArrayKind, ElementType, Primitive, Result, SchemaError, Wire};

/// Built-in sections of the ROS 2 grammar, used when the schema text does
/// not carry them.
const BUILTINS_ROS2: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "builtin_interfaces/msg/Duration",
        "int32 sec\nuint32 nanosec\n",
    ),
    (
        "std_msgs/msg/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    (
        "service_msgs/msg/ServiceEventInfo",
        "uint8 REQUEST_SENT=0\nuint8 REQUEST_RECEIVED=1\nuint8 RESPONSE_SENT=2\n\
         uint8 RESPONSE_RECEIVED=3\nuint8 event_type\nbuiltin_interfaces/Time stamp\n\
         char[16] client_gid\nint64 sequence_number\n",
    ),
];

/// Built-in sections of the ROS 1 grammar: `time` and `duration` as rosbags
/// reads them (see the [module docs](super#ros-1)), and ROS 1's Header.
const BUILTINS_ROS1: &[(&str, &str)] = &[
    ("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "builtin_interfaces/msg/Duration",
        "int32 sec\nuint32 nanosec\n",
    ),
    (
        "std_msgs/msg/Header",
        "uint32 seq\ntime stamp\nstring frame_id\n",
    ),
];

/// The built-in sections of `wire`'s grammar.
pub(super) fn builtins(wire: Wire) -> &'static [(&'static str, &'static str)] {
    match wire {
        Wire::Cdr => BUILTINS_ROS2,
        Wire::Ros1 => BUILTINS_ROS1,
    }
}

/// One line that defines a field or constant, before type resolution.
#[derive(Debug)]
pub(crate) struct RawLine {
    pub(crate) ty: String,
    pub(crate) name: String,
    /// `Some` for a constant.
    pub(crate) constant: Option<String>,
    pub(crate) default: Option<String>,
    pub(crate) line: usize,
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

/// Whether `line` (comment removed, trimmed) is a section separator: three
/// or more `=` and nothing else.
pub(crate) fn is_separator(line: &str) -> bool {
    line.len() >= 3 && line.bytes().all(|b| b == b'=')
}

/// Text before the comment of `line`. A `#` inside a quoted value (a quote
/// opening right after whitespace, `=`, `[` or `,`) is not a comment.
pub(crate) fn strip_comment(line: &str) -> &str {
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

/// Text before the first `#` of `line`, quoted or not: how rosidl's
/// `parse_message_string` (and genmsg) cut a comment, so that
/// `string S="a # b"` is the constant `"a`. rosbags keeps a `#` inside
/// quotes; rosidl is followed here, as it builds the types rosbag2 records.
/// (The rosbags spelling of [`super::super::schema`] keeps
/// [`strip_comment`].)
pub(crate) fn cut_comment(line: &str) -> &str {
    line.split_once('#').map_or(line, |(code, _)| code)
}

/// Whether `s` is a field, constant or type-name part: ASCII letter or `_`,
/// then letters, digits, `_`.
pub(crate) fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// What a top-level name of the form `pkg/srv/Name_Suffix` asks of a
/// service definition (request, `---`, response).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ServicePart {
    /// `_Event`: the service event type built from both parts.
    Event,
    /// `_Request`: the part before `---`.
    Request,
    /// `_Response`: the part after `---`.
    Response,
}

/// `pkg/srv/Name_Event` -> (`pkg/srv/Name`, Event), and so on.
fn service_part(top_name: &str) -> Option<(&str, ServicePart)> {
    let (_, sub, _) = split3(top_name)?;
    if sub != "srv" {
        return None;
    }
    [
        ("_Event", ServicePart::Event),
        ("_Request", ServicePart::Request),
        ("_Response", ServicePart::Response),
    ]
    .into_iter()
    .find_map(|(suffix, part)| top_name.strip_suffix(suffix).map(|base| (base, part)))
}

fn split3(name: &str) -> Option<(&str, &str, &str)> {
    let mut it = name.split('/');
    let r = (it.next()?, it.next()?, it.next()?);
    it.next().is_none().then_some(r)
}

/// A ROS 1 string constant, `string NAME=VALUE`: the value is the rest of
/// the line, `#` included, trimmed (as genmsg reads it).
fn ros1_string_constant(raw: &str, line: usize) -> Option<RawLine> {
    let rest = raw.trim_start().strip_prefix("string")?;
    if !rest.starts_with(char::is_whitespace) {
        return None;
    }
    let (name, value) = rest.split_once('=')?;
    let name = name.trim();
    if !is_identifier(name) || value.trim().is_empty() {
        return None;
    }
    Some(RawLine {
        ty: "string".into(),
        name: name.to_owned(),
        constant: Some(value.trim().to_owned()),
        default: None,
        line,
    })
}

fn section(name: String) -> Section {
    Section {
        name,
        lines: Vec::new(),
        builtin: false,
    }
}

/// The sections of `text` whose top-level type is `top_name`, in `wire`'s
/// grammar. Section 0 is the top-level type. A service definition (a top
/// part with one `---` line) under a `pkg/srv/Name_Event`, `_Request` or
/// `_Response` name gives that type (see the [module docs](super#services)).
pub(super) fn split_sections(top_name: &str, text: &str, wire: Wire) -> Result<Vec<Section>> {
    // Service events are a ROS 2 (rosbag2) thing.
    let service = service_part(top_name).filter(|_| wire == Wire::Cdr);
    let mut sections = vec![section(top_name.to_owned())];
    let mut awaiting_msg: Option<usize> = None; // line of the separator
    let mut split: Option<usize> = None; // line of the service's `---`
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let code = cut_comment(raw).trim();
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
            sections.push(section(name));
            continue;
        }
        if code == "---" {
            split = Some(service_divider(
                top_name,
                service,
                split,
                line_no,
                code,
                &mut sections,
            )?);
            continue;
        }
        let section = sections.len() - 1;
        let parsed = match wire {
            Wire::Ros1 => ros1_string_constant(raw, line_no).map(Ok),
            Wire::Cdr => None,
        }
        .unwrap_or_else(|| parse_line(code, line_no, wire))
        .map_err(|reason| SchemaError::Syntax {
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
    if let (Some((base, part)), Some(_)) = (service, split) {
        arrange_service(&mut sections, top_name, base, part);
    }
    Ok(sections)
}

/// A `---` line (line `line_no`) of the definition of `top_name`: in a
/// service definition the one between request and response, whose line is
/// returned (section 0 becomes the request, a response section follows);
/// anywhere else, or a second one, an error.
fn service_divider(
    top_name: &str,
    service: Option<(&str, ServicePart)>,
    split: Option<usize>,
    line_no: usize,
    code: &str,
    sections: &mut Vec<Section>,
) -> Result<usize> {
    if let (Some((base, _)), None) = (service, split) {
        if sections.len() == 1 {
            sections[0].name = format!("{base}_Request");
            sections.push(section(format!("{base}_Response")));
            return Ok(line_no);
        }
    }
    Err(SchemaError::Syntax {
        message: top_name.to_owned(),
        line: line_no,
        reason: match split {
            Some(first) => format!(
                "a second `---` (the first is on line {first}): a service definition \
                 has one, between request and response"
            ),
            None if service.is_some() => {
                "`---` after the dependencies: a service's `---` comes before them".into()
            }
            None => "`---` in a message definition (only `pkg/srv/Name_Event`, \
                     `_Request` and `_Response` types are service definitions)"
                .into(),
        },
        text: code.to_owned(),
    })
}

/// Put the sections of a service definition (request, response, then the
/// dependencies) in the order `part` of service `base` wants: the type
/// named `top_name` first (an `_Event` section made of the other two).
fn arrange_service(sections: &mut Vec<Section>, top_name: &str, base: &str, part: ServicePart) {
    match part {
        ServicePart::Request => sections[0].name = top_name.to_owned(),
        ServicePart::Response => sections.swap(0, 1),
        ServicePart::Event => {
            let field = |ty: String, name: &str| RawLine {
                ty,
                name: name.to_owned(),
                constant: None,
                default: None,
                line: 0,
            };
            let mut event = section(top_name.to_owned());
            event.lines = vec![
                field("service_msgs/msg/ServiceEventInfo".into(), "info"),
                field(format!("{base}_Request[<=1]"), "request"),
                field(format!("{base}_Response[<=1]"), "response"),
            ];
            sections.insert(0, event);
        }
    }
}

/// Parse `TYPE NAME`, `TYPE NAME DEFAULT` or `TYPE NAME=VALUE` (comment
/// already removed, trimmed, non-empty).
pub(crate) fn parse_line(
    code: &str,
    line: usize,
    wire: Wire,
) -> std::result::Result<RawLine, String> {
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
    } else if after.starts_with(char::is_whitespace) && wire == Wire::Ros1 {
        return Err(format!(
            "unexpected `{after_trim}` after field name `{name}` (ROS 1 fields take no default)"
        ));
    } else if after.starts_with(char::is_whitespace) {
        if after_trim.contains('=') {
            // rosidl reads every line with a `=` as a constant, named by
            // what comes before it (rosbags takes it as a default).
            return Err(format!(
                "a `=` in the default of field `{name}`: rosidl reads the line as a constant \
                 named `{}`",
                format!("{name}{after}")
                    .split('=')
                    .next()
                    .unwrap_or_default()
                    .trim()
            ));
        }
        (None, Some(after_trim.to_owned()))
    } else {
        return Err(format!("unexpected `{after}` after field name `{name}`"));
    };
    // `string S=` is the empty string in ROS 2, as rosidl reads it.
    let may_be_empty = wire == Wire::Cdr && (ty == "string" || ty == "wstring");
    if constant.as_deref() == Some("") && !may_be_empty {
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
pub(crate) enum TypeToken<'a> {
    Element(ElementType),
    Named(&'a str),
}

/// Split `base[...]` into element token and array kind.
pub(crate) fn parse_type_token(
    tok: &str,
    wire: Wire,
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
                if wire == Wire::Ros1 {
                    return Err(format!("bounded sequence `{tok}` is not ROS 1 syntax"));
                }
                ArrayKind::Bounded(parse_bound(n, tok)?)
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
        Some(_) if wire == Wire::Ros1 => {
            return Err(format!("bounded string `{tok}` is not ROS 1 syntax"))
        }
        Some((b, n)) => (b, Some(parse_bound(n, tok)?)),
        None => (base, None),
    };
    let element = match base_name {
        // ROS 1 meanings: `byte` is signed, `char` unsigned (rosbags alike).
        "byte" if wire == Wire::Ros1 => TypeToken::Element(ElementType::Primitive(Primitive::Int8)),
        "char" if wire == Wire::Ros1 => {
            TypeToken::Element(ElementType::Primitive(Primitive::Uint8))
        }
        "wstring" if wire == Wire::Ros1 => {
            return Err(format!("`{tok}`: wstring is not a ROS 1 type"))
        }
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

/// A bound `N` of `T[<=N]` or `string<=N`: at least 1, as rosidl requires.
fn parse_bound(s: &str, tok: &str) -> std::result::Result<usize, String> {
    match parse_count(s, tok)? {
        0 => Err(format!("bound 0 in `{tok}`: a bound must be at least 1")),
        n => Ok(n),
    }
}

/// A size or bound in a type token: a decimal integer as Python's `int()`
/// reads it, which rosidl uses (`[+3]`, `[03]`, `[1_0]`), at most 2^32-1.
pub(super) fn parse_count(s: &str, tok: &str) -> std::result::Result<usize, String> {
    super::literal::python_int(s, false)
        .filter(|&n| n >= 0)
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| format!("bad size `{s}` in type `{tok}`"))
        .and_then(|n| {
            u32::try_from(n)
                .map(|_| n)
                .map_err(|_| format!("size {n} in `{tok}` exceeds 2^32-1"))
        })
}

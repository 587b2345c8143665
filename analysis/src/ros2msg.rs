//! Parser for the `ros2msg` schema encoding, as rosbag2 writes it into MCAP.
//!
//! Owns: turning a concatenated message definition (the top-level type's
//! `.msg` text, then one section per dependency introduced by a line of `=`
//! and `MSG: pkg/Type`) into a [`Schema`]: every type reachable from the top,
//! with its fields resolved to primitives, strings or other types of the same
//! schema. `builtin_interfaces/msg/Time`, `builtin_interfaces/msg/Duration`
//! and `std_msgs/msg/Header` are known even when the text omits their section.
//!
//! Does not own: the wire format (see [`crate::cdr`]), `ros2idl` schemas,
//! reading MCAP files.

use std::collections::HashMap;
use std::fmt;
use std::sync::Arc;

/// Result of schema parsing.
pub type Result<T, E = SchemaError> = std::result::Result<T, E>;

/// Deepest chain of nested message types accepted. Real ROS 2 types nest
/// fewer than ten levels; the limit bounds the recursion of every decoder.
pub const MAX_NESTING: usize = 64;

/// Why a schema could not be parsed. Every variant names the type and the
/// 1-based line of the whole schema text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SchemaError {
    /// A field names a type that is neither primitive nor in the schema.
    #[error("unknown type `{ty}` in field `{field}` of {message} (line {line})")]
    UnknownType {
        /// The type as written.
        ty: String,
        /// The field that uses it.
        field: String,
        /// The message type holding the field.
        message: String,
        /// Line in the schema text.
        line: usize,
    },
    /// A short type name matches several sections of the schema.
    #[error("ambiguous type `{ty}` in field `{field}` of {message} (line {line}): could be {candidates}")]
    AmbiguousType {
        /// The type as written.
        ty: String,
        /// The field that uses it.
        field: String,
        /// The message type holding the field.
        message: String,
        /// Line in the schema text.
        line: usize,
        /// The matching full names, comma separated.
        candidates: String,
    },
    /// A line is not a field, constant, comment or section header.
    #[error("bad definition in {message} (line {line}): {reason}: `{text}`")]
    Syntax {
        /// The message type being parsed.
        message: String,
        /// Line in the schema text.
        line: usize,
        /// What was wrong.
        reason: String,
        /// The offending line, comment removed.
        text: String,
    },
    /// Two fields of one type share a name.
    #[error("duplicate field `{field}` in {message} (line {line})")]
    DuplicateField {
        /// The repeated name.
        field: String,
        /// The message type.
        message: String,
        /// Line of the second definition.
        line: usize,
    },
    /// A type contains itself, directly or through other types.
    #[error("recursive type cycle: {cycle}")]
    Cycle {
        /// The types of the cycle, `a -> b -> a`.
        cycle: String,
    },
    /// Types nest deeper than [`MAX_NESTING`].
    #[error("types nest deeper than {MAX_NESTING} levels: {chain}")]
    TooDeep {
        /// The chain of types, outermost first (abridged).
        chain: String,
    },
    /// The top-level type name is not `pkg/Type` or `pkg/msg/Type`.
    #[error("bad top-level type name `{name}`: expected `pkg/msg/Type` or `pkg/Type`")]
    BadTypeName {
        /// The name given.
        name: String,
    },
}

/// A fixed-size ROS 2 primitive type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// `bool`, one byte, 0 or 1.
    Bool,
    /// `byte`, an unsigned octet.
    Byte,
    /// `char`, an unsigned 8-bit integer in ROS 2.
    Char,
    /// `int8`.
    Int8,
    /// `uint8`.
    Uint8,
    /// `int16`.
    Int16,
    /// `uint16`.
    Uint16,
    /// `int32`.
    Int32,
    /// `uint32`.
    Uint32,
    /// `int64`.
    Int64,
    /// `uint64`.
    Uint64,
    /// `float32`.
    Float32,
    /// `float64`.
    Float64,
}

impl Primitive {
    /// The primitive named `name` in `.msg` syntax, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Self::Bool,
            "byte" => Self::Byte,
            "char" => Self::Char,
            "int8" => Self::Int8,
            "uint8" => Self::Uint8,
            "int16" => Self::Int16,
            "uint16" => Self::Uint16,
            "int32" => Self::Int32,
            "uint32" => Self::Uint32,
            "int64" => Self::Int64,
            "uint64" => Self::Uint64,
            "float32" => Self::Float32,
            "float64" => Self::Float64,
            _ => return None,
        })
    }

    /// The `.msg` name of the primitive.
    pub fn name(self) -> &'static str {
        match self {
            Self::Bool => "bool",
            Self::Byte => "byte",
            Self::Char => "char",
            Self::Int8 => "int8",
            Self::Uint8 => "uint8",
            Self::Int16 => "int16",
            Self::Uint16 => "uint16",
            Self::Int32 => "int32",
            Self::Uint32 => "uint32",
            Self::Int64 => "int64",
            Self::Uint64 => "uint64",
            Self::Float32 => "float32",
            Self::Float64 => "float64",
        }
    }

    /// Size on the wire in bytes, which is also its CDR alignment.
    pub fn size_bytes(self) -> usize {
        match self {
            Self::Bool | Self::Byte | Self::Char | Self::Int8 | Self::Uint8 => 1,
            Self::Int16 | Self::Uint16 => 2,
            Self::Int32 | Self::Uint32 | Self::Float32 => 4,
            Self::Int64 | Self::Uint64 | Self::Float64 => 8,
        }
    }
}

/// Index of a message type inside one [`Schema`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TypeId(usize);

impl TypeId {
    /// Position in [`Schema::types`].
    pub fn index(self) -> usize {
        self.0
    }
}

/// The type of one element of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ElementType {
    /// A fixed-size primitive.
    Primitive(Primitive),
    /// `string` or `string<=N` (`max_len` in characters, as rosidl counts).
    String {
        /// The bound, if any.
        max_len: Option<usize>,
    },
    /// `wstring` or `wstring<=N` (`max_len` in characters).
    WString {
        /// The bound, if any.
        max_len: Option<usize>,
    },
    /// Another message type of the same schema.
    Nested(TypeId),
}

/// Whether and how a field repeats its element.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    /// A single element: `T name`.
    Single,
    /// Exactly N elements, no length on the wire: `T[N] name`.
    Fixed(usize),
    /// Up to N elements, length on the wire: `T[<=N] name`.
    Bounded(usize),
    /// Any number of elements, length on the wire: `T[] name`.
    Unbounded,
}

/// Element type plus array kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    /// Type of one element.
    pub element: ElementType,
    /// How the element repeats.
    pub array: ArrayKind,
}

/// One field of a message type, as it appears on the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    /// Field name.
    pub name: String,
    /// Resolved type.
    pub ty: FieldType,
    /// Default value as written after the name, if any (not on the wire).
    pub default: Option<String>,
    /// 1-based line in the schema text (0 for built-in types).
    pub line: usize,
}

/// A constant, `TYPE NAME=VALUE`: kept for reference, not on the wire.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Constant {
    /// Constant name.
    pub name: String,
    /// Its type (a primitive or a string, never an array).
    pub ty: FieldType,
    /// The value as written, trimmed.
    pub value: String,
    /// 1-based line in the schema text.
    pub line: usize,
}

/// One resolved message type.
#[derive(Debug, Clone, PartialEq)]
pub struct MessageType {
    /// Full name, `pkg/msg/Type`.
    pub name: String,
    /// Fields in wire order. Empty for a type like `std_msgs/msg/Empty`,
    /// which CDR still encodes as one dummy byte.
    pub fields: Vec<Field>,
    /// Constants in definition order.
    pub constants: Vec<Constant>,
    /// Field names shared by every decoded value of this type.
    pub(crate) field_names: Arc<[String]>,
    /// Fewest bytes one value can take on the wire (alignment ignored).
    pub(crate) min_wire_bytes: usize,
}

impl MessageType {
    /// The field called `name`, with its position.
    pub fn field(&self, name: &str) -> Option<(usize, &Field)> {
        self.fields.iter().enumerate().find(|(_, f)| f.name == name)
    }
}

/// A parsed `ros2msg` schema: the top-level type and every type it uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Schema {
    top: TypeId,
    types: Vec<MessageType>,
    by_name: HashMap<String, TypeId>,
}

/// Another name for [`Schema`]: the registry of message types of one schema.
pub type MessageRegistry = Schema;

impl Schema {
    /// Parse the schema text `text` whose top-level type is `type_name`
    /// (the MCAP schema name: `pkg/msg/Type` or `pkg/Type`).
    ///
    /// Only types reachable from the top-level type are resolved; a section
    /// nothing refers to may hold anything that parses line by line.
    pub fn parse(type_name: &str, text: &str) -> Result<Self> {
        let top_name =
            normalize_full_name(type_name.trim()).ok_or_else(|| SchemaError::BadTypeName {
                name: type_name.to_owned(),
            })?;
        let sections = split_sections(&top_name, text)?;
        let mut resolver = Resolver::new(sections);
        let top = resolver.resolve(0, &mut Vec::new())?;
        Ok(resolver.finish(top))
    }

    /// The top-level type.
    pub fn top(&self) -> &MessageType {
        &self.types[self.top.0]
    }

    /// Id of the top-level type.
    pub fn top_id(&self) -> TypeId {
        self.top
    }

    /// Full name of the top-level type, `pkg/msg/Type`.
    pub fn name(&self) -> &str {
        &self.top().name
    }

    /// The type with id `id`.
    ///
    /// # Panics
    /// If `id` comes from another schema and is out of range.
    pub fn get(&self, id: TypeId) -> &MessageType {
        &self.types[id.0]
    }

    /// Id of the type called `name` (`pkg/msg/Type` or `pkg/Type`).
    pub fn lookup(&self, name: &str) -> Option<TypeId> {
        let full = normalize_full_name(name)?;
        self.by_name.get(&full).copied()
    }

    /// Every resolved type; dependencies come before the types using them.
    pub fn types(&self) -> &[MessageType] {
        &self.types
    }
}

impl fmt::Display for FieldType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.element {
            ElementType::Primitive(p) => f.write_str(p.name())?,
            ElementType::String { max_len } => write_bounded(f, "string", *max_len)?,
            ElementType::WString { max_len } => write_bounded(f, "wstring", *max_len)?,
            ElementType::Nested(id) => write!(f, "<type {}>", id.0)?,
        }
        match self.array {
            ArrayKind::Single => Ok(()),
            ArrayKind::Fixed(n) => write!(f, "[{n}]"),
            ArrayKind::Bounded(n) => write!(f, "[<={n}]"),
            ArrayKind::Unbounded => f.write_str("[]"),
        }
    }
}

fn write_bounded(f: &mut fmt::Formatter<'_>, base: &str, max: Option<usize>) -> fmt::Result {
    match max {
        Some(n) => write!(f, "{base}<={n}"),
        None => f.write_str(base),
    }
}

// ---------------------------------------------------------------------------
// Line level: sections and raw definitions.

/// Built-in sections, used when the schema text does not carry them.
const BUILTINS: &[(&str, &str)] = &[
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
struct RawLine {
    ty: String,
    name: String,
    /// `Some` for a constant.
    constant: Option<String>,
    default: Option<String>,
    line: usize,
}

#[derive(Debug)]
struct Section {
    name: String,
    lines: Vec<RawLine>,
    builtin: bool,
}

/// `pkg/Type` -> `pkg/msg/Type`; `pkg/sub/Type` unchanged; else `None`.
fn normalize_full_name(name: &str) -> Option<String> {
    let parts: Vec<&str> = name.split('/').collect();
    let ok = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    match parts.as_slice() {
        [pkg, ty] if ok(pkg) && ok(ty) => Some(format!("{pkg}/msg/{ty}")),
        [pkg, sub, ty] if ok(pkg) && ok(sub) && ok(ty) => Some(name.to_owned()),
        _ => None,
    }
}

fn is_separator(line: &str) -> bool {
    line.len() >= 3 && line.bytes().all(|b| b == b'=')
}

/// Text before the comment of `line`. A `#` inside a quoted value (a quote
/// opening right after whitespace, `=`, `[` or `,`) is not a comment.
fn strip_comment(line: &str) -> &str {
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

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn split_sections(top_name: &str, text: &str) -> Result<Vec<Section>> {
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
fn parse_line(code: &str, line: usize) -> std::result::Result<RawLine, String> {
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
enum TypeToken<'a> {
    Element(ElementType),
    Named(&'a str),
}

/// Split `base[...]` into element token and array kind.
fn parse_type_token(tok: &str) -> std::result::Result<(TypeToken<'_>, ArrayKind), String> {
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

fn parse_count(s: &str, tok: &str) -> std::result::Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .map_err(|_| format!("bad size `{s}` in type `{tok}`"))
        .and_then(|n| {
            u32::try_from(n)
                .map(|_| n)
                .map_err(|_| format!("size {n} in `{tok}` exceeds 2^32-1"))
        })
}

// ---------------------------------------------------------------------------
// Type resolution.

struct Resolver {
    sections: Vec<Section>,
    by_name: HashMap<String, usize>,
    done: Vec<Option<TypeId>>,
    types: Vec<MessageType>,
}

impl Resolver {
    fn new(mut sections: Vec<Section>) -> Self {
        for (name, text) in BUILTINS {
            if !sections.iter().any(|s| s.name == *name) {
                let lines = text.lines().filter_map(|l| parse_line(l, 0).ok()).collect();
                sections.push(Section {
                    name: (*name).to_owned(),
                    lines,
                    builtin: true,
                });
            }
        }
        let mut by_name = HashMap::new();
        for (i, s) in sections.iter().enumerate() {
            // The first section of a name wins; later duplicates are ignored.
            by_name.entry(s.name.clone()).or_insert(i);
        }
        let done = vec![None; sections.len()];
        Self {
            sections,
            by_name,
            done,
            types: Vec::new(),
        }
    }

    fn finish(self, top: TypeId) -> Schema {
        let by_name = self
            .types
            .iter()
            .enumerate()
            .map(|(i, t)| (t.name.clone(), TypeId(i)))
            .collect();
        Schema {
            top,
            types: self.types,
            by_name,
        }
    }

    /// Resolve section `idx`; `stack` holds the sections being resolved.
    fn resolve(&mut self, idx: usize, stack: &mut Vec<usize>) -> Result<TypeId> {
        if let Some(id) = self.done[idx] {
            return Ok(id);
        }
        if let Some(pos) = stack.iter().position(|&s| s == idx) {
            let mut names: Vec<&str> = stack[pos..]
                .iter()
                .map(|&s| self.sections[s].name.as_str())
                .collect();
            names.push(&self.sections[idx].name);
            return Err(SchemaError::Cycle {
                cycle: names.join(" -> "),
            });
        }
        if stack.len() >= MAX_NESTING {
            let names: Vec<&str> = stack
                .iter()
                .take(5)
                .map(|&s| self.sections[s].name.as_str())
                .collect();
            return Err(SchemaError::TooDeep {
                chain: format!("{} -> ...", names.join(" -> ")),
            });
        }
        stack.push(idx);
        let result = self.resolve_fields(idx, stack);
        stack.pop();
        let (fields, constants) = result?;
        let min_wire_bytes = if fields.is_empty() {
            1
        } else {
            fields.iter().fold(0usize, |acc, f| {
                acc.saturating_add(self.min_field_bytes(&f.ty))
            })
        };
        let field_names: Arc<[String]> = fields.iter().map(|f| f.name.clone()).collect();
        let id = TypeId(self.types.len());
        self.types.push(MessageType {
            name: self.sections[idx].name.clone(),
            fields,
            constants,
            field_names,
            min_wire_bytes,
        });
        self.done[idx] = Some(id);
        Ok(id)
    }

    fn min_field_bytes(&self, ty: &FieldType) -> usize {
        let element = match &ty.element {
            ElementType::Primitive(p) => p.size_bytes(),
            ElementType::String { .. } | ElementType::WString { .. } => 4,
            ElementType::Nested(id) => self.types[id.0].min_wire_bytes,
        };
        match ty.array {
            ArrayKind::Single => element,
            ArrayKind::Fixed(n) => element.saturating_mul(n),
            ArrayKind::Bounded(_) | ArrayKind::Unbounded => 4,
        }
    }

    fn resolve_fields(
        &mut self,
        idx: usize,
        stack: &mut Vec<usize>,
    ) -> Result<(Vec<Field>, Vec<Constant>)> {
        let lines = std::mem::take(&mut self.sections[idx].lines);
        let result = self.resolve_lines(idx, &lines, stack);
        self.sections[idx].lines = lines;
        result
    }

    fn resolve_lines(
        &mut self,
        idx: usize,
        lines: &[RawLine],
        stack: &mut Vec<usize>,
    ) -> Result<(Vec<Field>, Vec<Constant>)> {
        let mut fields: Vec<Field> = Vec::new();
        let mut constants = Vec::new();
        let message = self.sections[idx].name.clone();
        for raw in lines {
            let syntax = |reason: String| SchemaError::Syntax {
                message: message.clone(),
                line: raw.line,
                reason,
                text: raw.ty.clone() + " " + &raw.name,
            };
            let (token, array) = parse_type_token(&raw.ty).map_err(syntax)?;
            if let Some(value) = &raw.constant {
                let element = match token {
                    TypeToken::Element(
                        e @ (ElementType::Primitive(_)
                        | ElementType::String { .. }
                        | ElementType::WString { .. }),
                    ) if array == ArrayKind::Single => e,
                    _ => {
                        return Err(syntax(format!(
                            "constant `{}` must have a primitive or string type",
                            raw.name
                        )))
                    }
                };
                constants.push(Constant {
                    name: raw.name.clone(),
                    ty: FieldType { element, array },
                    value: value.clone(),
                    line: raw.line,
                });
                continue;
            }
            if fields.iter().any(|f| f.name == raw.name) {
                return Err(SchemaError::DuplicateField {
                    field: raw.name.clone(),
                    message: message.clone(),
                    line: raw.line,
                });
            }
            let element = match token {
                TypeToken::Element(e) => e,
                TypeToken::Named(name) => {
                    let target = self.find_section(idx, name, raw)?;
                    ElementType::Nested(self.resolve(target, stack)?)
                }
            };
            fields.push(Field {
                name: raw.name.clone(),
                ty: FieldType { element, array },
                default: raw.default.clone(),
                line: raw.line,
            });
        }
        Ok((fields, constants))
    }

    /// The section a type token of section `from` refers to.
    fn find_section(&self, from: usize, ty: &str, raw: &RawLine) -> Result<usize> {
        let from_name = &self.sections[from].name;
        let unknown = || SchemaError::UnknownType {
            ty: ty.to_owned(),
            field: raw.name.clone(),
            message: from_name.clone(),
            line: raw.line,
        };
        let lookup = |full: &str| self.by_name.get(full).copied();
        // ROS 1 aliases.
        let aliased = match ty {
            "time" => Some("builtin_interfaces/msg/Time"),
            "duration" => Some("builtin_interfaces/msg/Duration"),
            _ => None,
        };
        if let Some(full) = aliased {
            return lookup(full).ok_or_else(unknown);
        }
        if ty.contains('/') {
            let full = normalize_full_name(ty).ok_or_else(unknown)?;
            return lookup(&full).ok_or_else(unknown);
        }
        if !is_identifier(ty) {
            return Err(unknown());
        }
        let pkg = from_name.split('/').next().unwrap_or_default();
        if let Some(i) = lookup(&format!("{pkg}/msg/{ty}")) {
            return Ok(i);
        }
        if ty == "Header" {
            if let Some(i) = lookup("std_msgs/msg/Header") {
                return Ok(i);
            }
        }
        let short = |s: &Section| s.name.rsplit('/').next() == Some(ty);
        let mut matches: Vec<usize> = (0..self.sections.len())
            .filter(|&i| {
                !self.sections[i].builtin
                    && short(&self.sections[i])
                    && self.by_name.get(&self.sections[i].name) == Some(&i)
            })
            .collect();
        if matches.is_empty() {
            matches = (0..self.sections.len())
                .filter(|&i| self.sections[i].builtin && short(&self.sections[i]))
                .collect();
        }
        match matches.as_slice() {
            [] => Err(unknown()),
            [one] => Ok(*one),
            many => Err(SchemaError::AmbiguousType {
                ty: ty.to_owned(),
                field: raw.name.clone(),
                message: from_name.clone(),
                line: raw.line,
                candidates: many
                    .iter()
                    .map(|&i| self.sections[i].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Schema {
        match Schema::parse("pumatest/msg/Top", text) {
            Ok(s) => s,
            Err(e) => panic!("parse failed: {e}"),
        }
    }

    fn field<'a>(s: &'a Schema, ty: &str, name: &str) -> &'a Field {
        let id = s.lookup(ty).unwrap_or_else(|| panic!("no type {ty}"));
        s.get(id)
            .field(name)
            .unwrap_or_else(|| panic!("no field {name} in {ty}"))
            .1
    }

    #[test]
    fn primitives_arrays_bounds() {
        let s = parse(
            "bool a\nbyte b\nchar c\nint8 d\nuint64 e\nfloat32[3] f\nfloat64[<=5] g\nint16[] h\n\
             string i\nstring<=10 j\nstring<=4[2] k\nwstring<=3[<=7] l\nstring[] m\n",
        );
        let top = s.top();
        assert_eq!(top.name, "pumatest/msg/Top");
        let shown: Vec<String> = top
            .fields
            .iter()
            .map(|f| format!("{} {}", f.ty, f.name))
            .collect();
        assert_eq!(
            shown,
            [
                "bool a",
                "byte b",
                "char c",
                "int8 d",
                "uint64 e",
                "float32[3] f",
                "float64[<=5] g",
                "int16[] h",
                "string i",
                "string<=10 j",
                "string<=4[2] k",
                "wstring<=3[<=7] l",
                "string[] m"
            ]
        );
    }

    #[test]
    fn comments_constants_defaults() {
        let s = parse(
            "# file comment\n\n  int8 A=-1 # trailing\nint32 B = 7\nstring S=\"x # not a comment\"\n\
             float64 x 1.5  # default then comment\nstring name \"a # b\"\nint32[] v [1, 2]\n#int32 gone\n",
        );
        let top = s.top();
        assert_eq!(top.fields.len(), 3);
        assert_eq!(top.fields[0].default.as_deref(), Some("1.5"));
        assert_eq!(top.fields[1].default.as_deref(), Some("\"a # b\""));
        assert_eq!(top.fields[2].default.as_deref(), Some("[1, 2]"));
        let c: Vec<(&str, &str)> = top
            .constants
            .iter()
            .map(|c| (c.name.as_str(), c.value.as_str()))
            .collect();
        assert_eq!(c, [("A", "-1"), ("B", "7"), ("S", "\"x # not a comment\"")]);
        assert_eq!(top.constants[0].line, 3);
    }

    #[test]
    fn resolution_rules() {
        let text = "Header header\nPoint p\ngeometry_msgs/Point q\nother/Point r\ntime t\nbuiltin_interfaces/Duration d\n\
                    =====\nMSG: pumatest/Point\nfloat64 x\n\
                    ================================================================================\n\
                    MSG: geometry_msgs/msg/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\
                    ===\nMSG: other/Point\nint8 k\n";
        let s = parse(text);
        let top = s.top();
        let nested = |name: &str| match top.field(name).map(|(_, f)| &f.ty.element) {
            Some(ElementType::Nested(id)) => s.get(*id).name.clone(),
            other => panic!("{name}: {other:?}"),
        };
        assert_eq!(nested("header"), "std_msgs/msg/Header");
        assert_eq!(nested("p"), "pumatest/msg/Point", "same package first");
        assert_eq!(nested("q"), "geometry_msgs/msg/Point");
        assert_eq!(nested("r"), "other/msg/Point");
        assert_eq!(nested("t"), "builtin_interfaces/msg/Time");
        assert_eq!(nested("d"), "builtin_interfaces/msg/Duration");
        let stamp = field(&s, "std_msgs/Header", "stamp");
        assert!(matches!(stamp.ty.element, ElementType::Nested(_)));
        // Dependencies precede the types that use them; the top comes last.
        assert_eq!(s.top_id().index(), s.types().len() - 1);
    }

    #[test]
    fn unique_short_name_and_ambiguity() {
        let ok = "Point p\n===\nMSG: geometry_msgs/Point\nfloat64 x\n";
        assert_eq!(
            parse(ok)
                .get(
                    parse(ok)
                        .lookup("geometry_msgs/Point")
                        .unwrap_or(TypeId(99))
                )
                .name,
            "geometry_msgs/msg/Point"
        );
        let two = "Point p\n===\nMSG: a/Point\nfloat64 x\n===\nMSG: b/Point\nfloat64 x\n";
        let err = Schema::parse("pumatest/msg/Top", two).unwrap_err();
        assert!(err.to_string().contains("ambiguous type `Point`"), "{err}");
    }

    #[test]
    fn errors_name_type_field_and_line() {
        let text = "std_msgs/Header header\nstring[] name\n\n# c\n\nfloat64[] position\nFoo bar\n";
        let err = Schema::parse("sensor_msgs/msg/JointState", text).unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown type `Foo` in field `bar` of sensor_msgs/msg/JointState (line 7)"
        );
        let bad = [
            ("int32", "expected `TYPE NAME`"),
            ("int32[x] a", "bad size `x`"),
            ("int32[3 a", "must end with `]`"),
            ("int32<=3 a", "only strings take a bound"),
            ("int32 a-b", "unexpected `-b`"),
            ("int32 9a", "bad field name"),
            ("int32 A=", "has no value"),
            ("Foo A=3", "must have a primitive or string type"),
            ("int32 a\nint32 a", "duplicate field `a`"),
            (
                "int32 a\n=====\nint32 b",
                "must be followed by `MSG: pkg/Type`",
            ),
            ("int32 a\n=====\n", "separator at the end"),
            ("int32[99999999999] a", "exceeds 2^32-1"),
            ("int32[0] a", "at least one element"),
        ];
        for (text, want) in bad {
            let err = Schema::parse("p/msg/T", text).expect_err(text);
            assert!(err.to_string().contains(want), "{text:?}: {err}");
        }
        assert!(matches!(
            Schema::parse("JointState", "").unwrap_err(),
            SchemaError::BadTypeName { .. }
        ));
    }

    #[test]
    fn cycles_are_errors() {
        let text = "A a\n===\nMSG: p/A\nB b\n===\nMSG: p/B\nA[] a\n";
        let err = Schema::parse("p/msg/T", text).unwrap_err();
        assert_eq!(
            err.to_string(),
            "recursive type cycle: p/msg/A -> p/msg/B -> p/msg/A"
        );
        let own = Schema::parse("p/msg/T", "T[] children\n").unwrap_err();
        assert!(matches!(own, SchemaError::Cycle { .. }), "{own}");
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let mut text = String::from("T0 x\n");
        for i in 0..10_000 {
            text += &format!("===\nMSG: p/T{i}\nT{} x\n", i + 1);
        }
        text += "===\nMSG: p/T10000\nint8 x\n";
        let err = Schema::parse("p/msg/Top", &text).unwrap_err();
        assert!(matches!(err, SchemaError::TooDeep { .. }), "{err}");
    }

    #[test]
    fn empty_message_and_unreferenced_sections() {
        let s = parse("\n# nothing\n===\nMSG: p/Unused\nFoo garbage\n");
        assert!(s.top().fields.is_empty());
        assert_eq!(s.top().min_wire_bytes, 1);
        assert_eq!(s.types().len(), 1);
    }

    #[test]
    fn crlf_and_tabs() {
        let s = parse("int32\ta\r\nstring b # c\r\n");
        assert_eq!(s.top().fields.len(), 2);
        assert_eq!(s.top().fields[1].name, "b");
    }
}

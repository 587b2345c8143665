//! The one message-definition grammar: the `ros2msg` encoding, as rosbag2
//! writes it into MCAP, and its ROS 1 dialect `ros1msg`, as a ROS 1 bag's
//! connections carry it.
//!
//! Owns: turning a concatenated message definition (the top-level type's
//! `.msg` text, then one section per dependency introduced by a line of `=`
//! and `MSG: pkg/Type`) into a [`Schema`]: every type reachable from the top,
//! with its fields resolved to primitives, strings or other types of the same
//! schema. `builtin_interfaces/msg/Time`, `builtin_interfaces/msg/Duration`
//! and `std_msgs/msg/Header` are known even when the text omits their section.
//! The schema records its [`Wire`] format, which the decoders follow.
//!
//! Used by both crates: the recorder's schema texts
//! ([`super::schema`] reads `data/msgs/*.msg` with this module's line
//! level, crate-visible: `strip_comment`, `parse_line`, `parse_type_token`,
//! `is_identifier`, `is_separator`) and every decoder of `puma-analyze`
//! (re-exported there as `puma_analyze::ros2msg`).
//!
//! Does not own: the wire format (`puma-analyze`'s `cdr` decoders, this
//! crate's [`super::cdr`] encoder), `ros2idl` schemas, reading MCAP files or
//! bags, or the rosbag2 spelling of a schema text ([`super::schema`]).
//!
//! # Names
//! Every type is named `pkg/msg/Type` (`pkg/srv/Type` for services), also
//! in ROS 1, whose `pkg/Type` names are normalized as rosbags does.
//!
//! # ROS 1
//! [`Schema::parse_ros1`] reads the `ros1msg` grammar: primitives as in
//! ROS 2, `byte` is `int8` and `char` is `uint8` (ROS 1's meanings, and
//! rosbags'), no bounded strings or sequences, no `wstring`, no default
//! values; a string constant `string NAME=VALUE` takes the rest of the line,
//! `#` included, trimmed; a bare `Header` is `std_msgs/Header`, other bare
//! names are looked up in the using type's package. `time` and `duration`
//! are `builtin_interfaces/msg/Time` and `builtin_interfaces/msg/Duration`,
//! each `int32 sec` then `uint32 nanosec`: what rosbags makes of them when
//! it reads ROS 1 (the wire has the same two 4-byte words; ROS 1 time's
//! `uint32 secs` reads as rosbags reads it, negative past 2038, and a
//! normalized duration's `nsecs` is in 0..1e9). So `header.stamp.sec` and
//! `header.stamp.nanosec` name the stamp in both ROS versions; ROS 1's
//! `std_msgs/Header` has `uint32 seq` before them (built in too).
//!
//! # Values and what rosidl refuses
//! A ROS 2 text's constants and defaults are read as rosidl reads them
//! ([`Literal`]; the differences with rosbags are listed in `literal.rs`):
//! a value its type cannot hold is an error naming the line, as are a
//! constant name that is not upper snake case (`^[A-Z]([A-Z0-9_]?[A-Z0-9]+)*$`,
//! rosbags alike), a constant of type `string<=N` (rosidl's constants are
//! unbounded), a default on a field of a message type or `time`/`duration`,
//! a `=` in a default (rosidl reads such a line as a constant), and a bound
//! `[<=0]` or `string<=0`. A comment starts at the first `#`, inside quotes
//! too (rosidl; rosbags keeps a quoted `#`). Sizes and bounds are read by
//! Python's `int()`, as rosidl does: `[1_0]` is 10.
//!
//! Left as lenient as rosbags, on purpose: field names need not be lower
//! snake case (rosidl's rule) and type names need not be `UpperCamel`, and a
//! line may be indented, since texts written by other tools than rosidl
//! (ROS 1 names carried into ROS 2 bags, hand-written `--msg-path` files)
//! have them and rosbags reads them: refusing those would lose data without
//! changing what a message means.
//!
//! A bare `time` or `duration` in a ROS 2 text is
//! `builtin_interfaces/msg/Time` or `Duration`, as rosbags reads it.
//! rosidl's parser takes both as "compatibility" primitives but gives them no
//! layout (its `.idl` conversion has no type for them and fails), so no
//! rosidl-built type has one and rosbags' meaning is the only one there is.
//!
//! ROS 1 texts keep genmsg's rules, not checked here: their constants have
//! no [`Constant::literal`].
//!
//! # Services
//! rosbag2 (Jazzy and later, `--services`) records `/NAME/_service_event`
//! with schema name `pkg/srv/Name_Event` and the *service* definition as
//! text: request fields, a line `---`, response fields, then `MSG:`
//! sections. Such a text gives the event type as ROS 2 defines it:
//! `service_msgs/msg/ServiceEventInfo info` (built in: `event_type` with
//! its four constants, `stamp`, `char[16] client_gid`, `sequence_number`),
//! `pkg/srv/Name_Request[<=1] request`, `pkg/srv/Name_Response[<=1]
//! response`. Under a `pkg/srv/Name_Request` or `_Response` name the same
//! text gives that part. A second `---` is an error; an `_Event` text
//! without `---` is read as a message definition.

use std::collections::HashMap;
use std::fmt;
use std::sync::Arc;

mod error;
mod lines;
mod literal;
mod resolve;
#[cfg(test)]
mod tests;

pub use error::SchemaError;
pub(crate) use lines::{
    is_identifier, is_separator, parse_line, parse_type_token, strip_comment, TypeToken,
};
use lines::{normalize_full_name, split_sections};
pub use literal::Literal;
use resolve::Resolver;

/// Result of schema parsing.
pub type Result<T, E = SchemaError> = std::result::Result<T, E>;

/// Deepest chain of nested message types accepted. Real ROS 2 types nest
/// fewer than ten levels; the limit bounds the recursion of every decoder.
pub const MAX_NESTING: usize = 64;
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
    /// The default as rosidl reads it (see [`Literal`]); `Some` exactly when
    /// [`Field::default`] is (ROS 1 fields take no default).
    pub default_value: Option<Literal>,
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
    /// The value as rosidl reads it (see [`Literal`]): always `Some` in a
    /// ROS 2 text, `None` in ROS 1, whose constants follow genmsg's rules.
    pub literal: Option<Literal>,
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
    field_names: Arc<[String]>,
    /// Fewest bytes one value can take on the wire (alignment ignored).
    min_wire_bytes: usize,
}

impl MessageType {
    /// The field called `name`, with its position.
    pub fn field(&self, name: &str) -> Option<(usize, &Field)> {
        self.fields.iter().enumerate().find(|(_, f)| f.name == name)
    }

    /// The field names in wire order, one shared allocation that every
    /// decoded value of this type can hold.
    pub fn field_names(&self) -> &Arc<[String]> {
        &self.field_names
    }

    /// Fewest bytes one value of this type can take on the wire (alignment
    /// ignored): what a decoder checks a length field against before it
    /// allocates.
    pub fn min_wire_bytes(&self) -> usize {
        self.min_wire_bytes
    }
}

/// A parsed `ros2msg` schema: the top-level type and every type it uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Schema {
    top: TypeId,
    types: Vec<MessageType>,
    by_name: HashMap<String, TypeId>,
    wire: Wire,
}

/// The wire format of a schema's messages, which also decides the grammar
/// its text is read in (see the [module docs](self#ros-1)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wire {
    /// ROS 2 CDR with a `ros2msg` schema.
    #[default]
    Cdr,
    /// ROS 1 serialization with a `ros1msg` schema.
    Ros1,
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
        Self::parse_with(type_name, text, Wire::Cdr)
    }

    /// Parse a `ros1msg` schema (a ROS 1 connection's `message_definition`)
    /// whose top-level type is `type_name` (`pkg/Type`), for messages in
    /// the ROS 1 wire format.
    pub fn parse_ros1(type_name: &str, text: &str) -> Result<Self> {
        Self::parse_with(type_name, text, Wire::Ros1)
    }

    /// Parse `text` in the grammar of `wire`.
    pub fn parse_with(type_name: &str, text: &str, wire: Wire) -> Result<Self> {
        let top_name =
            normalize_full_name(type_name.trim()).ok_or_else(|| SchemaError::BadTypeName {
                name: type_name.to_owned(),
            })?;
        let sections = split_sections(&top_name, text, wire)?;
        let mut resolver = Resolver::new(sections, wire);
        let top = resolver.resolve(0, &mut Vec::new())?;
        Ok(resolver.finish(top))
    }

    /// The wire format (and grammar) of this schema.
    pub fn wire(&self) -> Wire {
        self.wire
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

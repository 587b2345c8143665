//! Why a schema does not parse: [`SchemaError`], naming the type and line.

use super::MAX_NESTING;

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

//! Type resolution: the sections of a schema text into [`MessageType`]s,
//! every field's type found (same package first, `Header`, unique short
//! names), cycles and too-deep nesting refused.

use std::collections::HashMap;
use std::sync::Arc;

use super::lines::{
    builtins, is_identifier, normalize_full_name, parse_line, parse_type_token, RawLine, Section,
    TypeToken,
};
use super::literal::{is_constant_name, parse_value};
use super::{
    ArrayKind, Constant, ElementType, Field, FieldType, MessageType, Result, Schema, SchemaError,
    TypeId, Wire, MAX_NESTING,
};

pub(super) struct Resolver {
    sections: Vec<Section>,
    by_name: HashMap<String, usize>,
    done: Vec<Option<TypeId>>,
    types: Vec<MessageType>,
    wire: Wire,
}

impl Resolver {
    pub(super) fn new(mut sections: Vec<Section>, wire: Wire) -> Self {
        for (name, text) in builtins(wire) {
            if !sections.iter().any(|s| s.name == *name) {
                let lines = text
                    .lines()
                    .filter_map(|l| parse_line(l, 0, wire).ok())
                    .collect();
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
            wire,
        }
    }

    pub(super) fn finish(self, top: TypeId) -> Schema {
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
            wire: self.wire,
        }
    }

    /// Resolve section `idx`; `stack` holds the sections being resolved.
    pub(super) fn resolve(&mut self, idx: usize, stack: &mut Vec<usize>) -> Result<TypeId> {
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
            // CDR's dummy byte; nothing in ROS 1.
            usize::from(self.wire == Wire::Cdr)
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

    pub(super) fn min_field_bytes(&self, ty: &FieldType) -> usize {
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

    pub(super) fn resolve_fields(
        &mut self,
        idx: usize,
        stack: &mut Vec<usize>,
    ) -> Result<(Vec<Field>, Vec<Constant>)> {
        let lines = std::mem::take(&mut self.sections[idx].lines);
        let result = self.resolve_lines(idx, &lines, stack);
        self.sections[idx].lines = lines;
        result
    }

    pub(super) fn resolve_lines(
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
            let (token, array) = parse_type_token(&raw.ty, self.wire).map_err(syntax)?;
            if let Some(value) = &raw.constant {
                constants.push(self.constant(raw, value, token, array, &syntax)?);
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
            let ty = FieldType { element, array };
            // Only ROS 2 lines have defaults (`parse_line` refuses them in
            // ROS 1); a message type (`time` included) takes none in rosidl.
            let default_value = match &raw.default {
                None => None,
                Some(text) => Some(
                    parse_value(&ty, text)
                        .map_err(|e| syntax(format!("bad default of field `{}`: {e}", raw.name)))?,
                ),
            };
            fields.push(Field {
                name: raw.name.clone(),
                ty,
                default: raw.default.clone(),
                default_value,
                line: raw.line,
            });
        }
        Ok((fields, constants))
    }

    /// The constant of line `raw`, `TYPE NAME=value`, its type already
    /// parsed (`token`, `array`); `syntax` makes the error naming the line.
    fn constant(
        &self,
        raw: &RawLine,
        value: &str,
        token: TypeToken<'_>,
        array: ArrayKind,
        syntax: &dyn Fn(String) -> SchemaError,
    ) -> Result<Constant> {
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
        let ty = FieldType { element, array };
        // rosidl's rules for ROS 2 texts (see the module docs of
        // `msg`); ROS 1 constants keep genmsg's.
        let literal = if self.wire == Wire::Cdr {
            if !is_constant_name(&raw.name) {
                return Err(syntax(format!(
                    "constant name `{}` is not upper snake case (A-Z, 0-9, single `_` \
                     between them, as rosidl and rosbags require)",
                    raw.name
                )));
            }
            if let ElementType::String { max_len: Some(_) }
            | ElementType::WString { max_len: Some(_) } = ty.element
            {
                return Err(syntax(format!(
                    "constant `{}` has a bounded string type: rosidl's constants are \
                     `string` or `wstring`",
                    raw.name
                )));
            }
            let literal = parse_value(&ty, value)
                .map_err(|e| syntax(format!("bad value of constant `{}`: {e}", raw.name)))?;
            Some(literal)
        } else {
            None
        };
        Ok(Constant {
            name: raw.name.clone(),
            ty,
            value: value.to_owned(),
            literal,
            line: raw.line,
        })
    }

    /// The section a type token of section `from` refers to.
    pub(super) fn find_section(&self, from: usize, ty: &str, raw: &RawLine) -> Result<usize> {
        let from_name = &self.sections[from].name;
        let unknown = || SchemaError::UnknownType {
            ty: ty.to_owned(),
            field: raw.name.clone(),
            message: from_name.clone(),
            line: raw.line,
        };
        let lookup = |full: &str| self.by_name.get(full).copied();
        // ROS 1 aliases (accepted in both grammars); in ROS 1 a bare
        // `Header` is always std_msgs/Header, as genmsg and rosbags read it.
        let aliased = match ty {
            "time" => Some("builtin_interfaces/msg/Time"),
            "duration" => Some("builtin_interfaces/msg/Duration"),
            "Header" if self.wire == Wire::Ros1 => Some("std_msgs/msg/Header"),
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

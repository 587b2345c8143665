//! Decoding messages by channel: `cdr` with a `ros2msg` schema and `ros1`
//! (ROS 1 bags) with a `ros1msg` schema through [`crate::ros2msg`] and
//! [`crate::cdr`] (the parsed schema carries its [`Wire`] format, which the
//! decoders follow), `json` (with a `jsonschema` or no schema) through
//! serde_json. The parsed schema is cached per channel; a channel that
//! cannot be decoded is reported once (an issue naming its topic and the
//! reason) and its messages are skipped.

use std::sync::Arc;

use serde::Serialize;

use super::error::IngestError;
use super::log::Channel;
use crate::ros2msg::Wire;
use crate::{cdr, ros2msg};

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// From CDR.
    Cdr(cdr::Value),
    /// From the ROS 1 wire format.
    Ros1(cdr::Value),
    /// From JSON.
    Json(serde_json::Value),
}

impl Decoded {
    /// As a JSON value (CDR values in the conventions of [`crate::cdr`]).
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Decoded::Cdr(v) | Decoded::Ros1(v) => v.to_json(),
            Decoded::Json(v) => v.clone(),
        }
    }

    /// The value tree of a message decoded with a schema (CDR or ROS 1).
    pub fn value(&self) -> Option<&cdr::Value> {
        match self {
            Decoded::Cdr(v) | Decoded::Ros1(v) => Some(v),
            Decoded::Json(_) => None,
        }
    }
}

impl Serialize for Decoded {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Decoded::Cdr(v) | Decoded::Ros1(v) => v.serialize(s),
            Decoded::Json(v) => v.serialize(s),
        }
    }
}

/// How one channel decodes.
#[derive(Debug, Clone)]
pub enum DecoderKind {
    /// CDR with this parsed schema.
    Cdr(Arc<ros2msg::Schema>),
    /// The ROS 1 wire format with this parsed (`ros1msg`) schema.
    Ros1(Arc<ros2msg::Schema>),
    /// JSON.
    Json,
    /// Not decodable, and why.
    Unsupported(String),
}

impl DecoderKind {
    /// The parsed schema of a CDR or ROS 1 channel, whose [`Wire`] the
    /// decoders of [`crate::cdr`] follow.
    pub fn schema(&self) -> Option<&Arc<ros2msg::Schema>> {
        match self {
            DecoderKind::Cdr(s) | DecoderKind::Ros1(s) => Some(s),
            _ => None,
        }
    }
}

/// Per-channel decoders, built on first use.
#[derive(Debug, Default)]
pub struct Decoders {
    slots: Vec<Option<DecoderKind>>,
    issues: Vec<IngestError>,
}

impl Decoders {
    /// No decoders yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The decoder of `channel`, built (and, if unsupported, reported) on
    /// the first call.
    pub fn kind(&mut self, channel: &Channel) -> &DecoderKind {
        if self.slots.len() <= channel.id {
            self.slots.resize(channel.id + 1, None);
        }
        let issues = &mut self.issues;
        self.slots[channel.id].get_or_insert_with(|| {
            let kind = build(channel);
            if let DecoderKind::Unsupported(reason) = &kind {
                issues.push(IngestError::UnsupportedChannel {
                    topic: channel.topic.clone(),
                    reason: reason.clone(),
                });
            }
            kind
        })
    }

    /// Decode one message of `channel`: `Ok(None)` when the channel cannot
    /// be decoded (reported once through [`Decoders::take_issues`]).
    pub fn decode(
        &mut self,
        channel: &Channel,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<Option<Decoded>, IngestError> {
        let err = |reason: String| IngestError::Decode {
            topic: channel.topic.clone(),
            log_time_ns,
            reason,
        };
        match self.kind(channel) {
            DecoderKind::Cdr(schema) => cdr::decode(schema, data)
                .map(|v| Some(Decoded::Cdr(v)))
                .map_err(|e| err(e.to_string())),
            DecoderKind::Ros1(schema) => cdr::decode(schema, data)
                .map(|v| Some(Decoded::Ros1(v)))
                .map_err(|e| err(e.to_string())),
            DecoderKind::Json => serde_json::from_slice(data)
                .map(|v| Some(Decoded::Json(v)))
                .map_err(|e| err(format!("invalid JSON: {e}"))),
            DecoderKind::Unsupported(_) => Ok(None),
        }
    }

    /// Whether [`Decoders::take_issues`] has something to give.
    pub fn has_issues(&self) -> bool {
        !self.issues.is_empty()
    }

    /// Channels found undecodable since the last call, one issue each.
    pub fn take_issues(&mut self) -> Vec<IngestError> {
        std::mem::take(&mut self.issues)
    }
}

/// The wire format a channel's `message_encoding` names, with the schema
/// encoding it needs.
fn wire_of(message_encoding: &str) -> Option<(Wire, &'static str)> {
    match message_encoding {
        "cdr" => Some((Wire::Cdr, "ros2msg")),
        "ros1" => Some((Wire::Ros1, "ros1msg")),
        _ => None,
    }
}

/// The parsed schema of a `cdr` (`ros2msg`) or `ros1` (`ros1msg`) channel,
/// or why there is none (a sentence naming the schema, not the topic).
pub fn channel_schema(channel: &Channel) -> Result<ros2msg::Schema, String> {
    let enc = channel.message_encoding.as_str();
    let Some((wire, wanted)) = wire_of(enc) else {
        return Err(format!(
            "message encoding `{enc}` is not supported (cdr, ros1 and json are)"
        ));
    };
    let Some(schema) = &channel.schema else {
        return Err(if channel.schema_id != 0 {
            format!(
                "{enc} channel names schema {}, which the file does not define",
                channel.schema_id
            )
        } else {
            format!("{enc} channel without a schema")
        });
    };
    if schema.encoding.is_empty() && schema.data.is_empty() {
        return Err(format!(
            "no definition of {} was found (pass --msg-path DIR)",
            schema.name
        ));
    }
    if schema.encoding != wanted {
        return Err(format!(
            "schema encoding `{}` of {} is not supported for {enc} messages (only {wanted})",
            schema.encoding, schema.name
        ));
    }
    let text = String::from_utf8_lossy(&schema.data);
    ros2msg::Schema::parse_with(&schema.name, &text, wire)
        .map_err(|e| format!("schema {} does not parse: {e}", schema.name))
}

fn build(channel: &Channel) -> DecoderKind {
    let unsupported = |r: String| DecoderKind::Unsupported(r);
    match channel.message_encoding.as_str() {
        "cdr" | "ros1" => match channel_schema(channel) {
            Ok(s) if s.wire() == Wire::Ros1 => DecoderKind::Ros1(Arc::new(s)),
            Ok(s) => DecoderKind::Cdr(Arc::new(s)),
            Err(reason) => unsupported(reason),
        },
        "json" => match &channel.schema {
            None => DecoderKind::Json,
            Some(s) if s.encoding == "jsonschema" || s.encoding.is_empty() => DecoderKind::Json,
            Some(s) => unsupported(format!("json channel with `{}` schema", s.encoding)),
        },
        "" => unsupported("no message encoding".into()),
        other => unsupported(format!(
            "message encoding `{other}` is not supported (cdr, ros1 and json are)"
        )),
    }
}

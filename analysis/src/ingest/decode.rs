//! Decoding messages by channel: `cdr` with a `ros2msg` schema through
//! [`crate::ros2msg`] and [`crate::cdr`], `json` (with a `jsonschema` or
//! no schema) through serde_json. The parsed schema is cached per channel;
//! a channel that cannot be decoded is reported once (an issue naming its
//! topic and the reason) and its messages are skipped.

use std::sync::Arc;

use serde::Serialize;

use super::error::IngestError;
use super::log::Channel;
use crate::{cdr, ros2msg};

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub enum Decoded {
    /// From CDR.
    Cdr(cdr::Value),
    /// From JSON.
    Json(serde_json::Value),
}

impl Decoded {
    /// As a JSON value (CDR values in the conventions of [`crate::cdr`]).
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            Decoded::Cdr(v) => v.to_json(),
            Decoded::Json(v) => v.clone(),
        }
    }
}

impl Serialize for Decoded {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Decoded::Cdr(v) => v.serialize(s),
            Decoded::Json(v) => v.serialize(s),
        }
    }
}

/// How one channel decodes.
#[derive(Debug, Clone)]
pub enum DecoderKind {
    /// CDR with this parsed schema.
    Cdr(Arc<ros2msg::Schema>),
    /// JSON.
    Json,
    /// Not decodable, and why.
    Unsupported(String),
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
            DecoderKind::Json => serde_json::from_slice(data)
                .map(|v| Some(Decoded::Json(v)))
                .map_err(|e| err(format!("invalid JSON: {e}"))),
            DecoderKind::Unsupported(_) => Ok(None),
        }
    }

    /// Channels found undecodable since the last call, one issue each.
    pub fn take_issues(&mut self) -> Vec<IngestError> {
        std::mem::take(&mut self.issues)
    }
}

fn build(channel: &Channel) -> DecoderKind {
    let unsupported = |r: String| DecoderKind::Unsupported(r);
    match channel.message_encoding.as_str() {
        "cdr" => {
            let Some(schema) = &channel.schema else {
                return unsupported(if channel.schema_id != 0 {
                    format!(
                        "cdr channel names schema {}, which the file does not define",
                        channel.schema_id
                    )
                } else {
                    "cdr channel without a schema".into()
                });
            };
            if schema.encoding != "ros2msg" {
                return unsupported(format!(
                    "schema encoding `{}` of {} is not supported (only ros2msg)",
                    schema.encoding, schema.name
                ));
            }
            let text = String::from_utf8_lossy(&schema.data);
            match ros2msg::Schema::parse(&schema.name, &text) {
                Ok(s) => DecoderKind::Cdr(Arc::new(s)),
                Err(e) => unsupported(format!("schema {} does not parse: {e}", schema.name)),
            }
        }
        "json" => match &channel.schema {
            None => DecoderKind::Json,
            Some(s) if s.encoding == "jsonschema" || s.encoding.is_empty() => DecoderKind::Json,
            Some(s) => unsupported(format!("json channel with `{}` schema", s.encoding)),
        },
        "" => unsupported("no message encoding".into()),
        other => unsupported(format!(
            "message encoding `{other}` is not supported (cdr and json are)"
        )),
    }
}

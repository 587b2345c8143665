//! A bag's connections as the summary's channels and schemas (one channel
//! per connection, as `mcap convert` does; one schema per distinct type and
//! definition), and the connection-to-channel map the stream reads by.

use std::collections::BTreeMap;
use std::sync::Arc;

use mcap::records::Channel;

use super::records::Connection;
use crate::ingest::error::{IngestError, Result};
use crate::ingest::summary::{FileSummary, Schema};

/// The channel metadata key holding the bag's connection id.
pub(super) const CONNECTION_ID: &str = "ros1_connection_id";
/// Marks a connection without a channel in [`ConnMap`].
const NONE: u16 = u16::MAX;
/// Most connections a bag may have: channel ids are u16 (and schema id 0
/// means none, so distinct schemas must fit in 1..=65535 too).
pub(super) const MAX_CONNECTIONS: usize = u16::MAX as usize;

/// Connection records by id, first definition kept.
#[derive(Default)]
pub(super) struct Connections {
    by_conn: BTreeMap<u32, Connection>,
    /// Ids defined again differently: the first two definitions.
    conflicts: BTreeMap<u32, (String, String)>,
}

fn describe(c: &Connection) -> String {
    format!("`{}` ({}, md5sum {})", c.topic, c.msg_type, c.md5sum)
}

impl Connections {
    pub(super) fn add(&mut self, c: Connection) {
        match self.by_conn.get(&c.conn) {
            None => {
                self.by_conn.insert(c.conn, c);
            }
            Some(old) => {
                let same = old.topic == c.topic
                    && old.msg_type == c.msg_type
                    && old.md5sum == c.md5sum
                    && old.definition == c.definition;
                if !same {
                    let (first, second) = (describe(old), describe(&c));
                    self.conflicts.entry(c.conn).or_insert((first, second));
                }
            }
        }
    }

    pub(super) fn contains(&self, conn: u32) -> bool {
        self.by_conn.contains_key(&conn)
    }

    pub(super) fn len(&self) -> usize {
        self.by_conn.len()
    }

    /// Fill `s.channels` and `s.schemas` (channel ids in connection id
    /// order from 0; schema ids from 1), report conflicting definitions,
    /// and return the connection-to-channel map. `Err` for a bag with more
    /// connections than channel ids.
    pub(super) fn fill(self, s: &mut FileSummary) -> Result<BTreeMap<u32, u16>> {
        if self.by_conn.len() > MAX_CONNECTIONS {
            return Err(IngestError::UnsupportedBag {
                path: s.path.clone(),
                reason: format!(
                    "{} connections, more than the {MAX_CONNECTIONS} channels a log can hold",
                    self.by_conn.len()
                ),
            });
        }
        let mut schema_ids: BTreeMap<(String, Vec<u8>), u16> = BTreeMap::new();
        let mut map = BTreeMap::new();
        for (i, (conn, c)) in self.by_conn.into_iter().enumerate() {
            // At most MAX_CONNECTIONS channels and schemas (checked above).
            let id = i as u16;
            let next = schema_ids.len() as u16 + 1;
            let key = (c.msg_type.clone(), c.definition);
            let schema_id = match schema_ids.get(&key) {
                Some(&sid) => sid,
                None => {
                    s.schemas.insert(
                        next,
                        Arc::new(Schema {
                            id: next,
                            name: key.0.clone(),
                            encoding: "ros1msg".into(),
                            data: key.1.clone(),
                        }),
                    );
                    schema_ids.insert(key, next);
                    next
                }
            };
            let mut metadata = BTreeMap::new();
            metadata.insert("md5sum".to_owned(), c.md5sum);
            if let Some(v) = c.callerid {
                metadata.insert("callerid".to_owned(), v);
            }
            if let Some(v) = c.latching {
                metadata.insert("latching".to_owned(), v);
            }
            metadata.insert(CONNECTION_ID.to_owned(), conn.to_string());
            s.channels.insert(
                id,
                Channel {
                    id,
                    schema_id,
                    topic: c.topic,
                    message_encoding: "ros1".into(),
                    metadata,
                },
            );
            map.insert(conn, id);
        }
        for (conn, (first, second)) in self.conflicts {
            if let Some(&channel) = map.get(&conn) {
                s.issues.push(IngestError::ConflictingChannel {
                    path: s.path.clone(),
                    channel,
                    first,
                    second,
                });
            }
        }
        let st = &mut s.statistics;
        st.channel_count = s.channels.len() as u32;
        st.schema_count = s.schemas.len() as u16;
        Ok(map)
    }
}

/// The channel id an issue names for a connection without a channel (the
/// connection id, where it fits).
pub(super) fn issue_channel(conn: u32) -> u16 {
    u16::try_from(conn).unwrap_or(u16::MAX)
}

/// Connection id to channel id, for the stream: dense when the ids are
/// small (they count from 0 in every writer), a map otherwise.
pub(super) enum ConnMap {
    Dense(Vec<u16>),
    Sparse(BTreeMap<u32, u16>),
}

/// Dense up to this many connection ids (128 KiB of table).
const DENSE_MAX: u32 = 1 << 16;

impl ConnMap {
    /// The map of a summary's channels, from their [`CONNECTION_ID`].
    pub(super) fn of(s: &FileSummary) -> Self {
        let pairs: Vec<(u32, u16)> = s
            .channels
            .values()
            .filter_map(|c| Some((c.metadata.get(CONNECTION_ID)?.parse().ok()?, c.id)))
            .collect();
        let max = pairs.iter().map(|p| p.0).max().unwrap_or(0);
        if max < DENSE_MAX {
            let mut v = vec![NONE; max as usize + 1];
            for (conn, id) in pairs {
                v[conn as usize] = id;
            }
            ConnMap::Dense(v)
        } else {
            ConnMap::Sparse(pairs.into_iter().collect())
        }
    }

    #[inline]
    pub(super) fn get(&self, conn: u32) -> Option<u16> {
        match self {
            ConnMap::Dense(v) => v.get(conn as usize).copied().filter(|&c| c != NONE),
            ConnMap::Sparse(m) => m.get(&conn).copied(),
        }
    }
}

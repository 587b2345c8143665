//! ROS 1 bag records from byte slices (no I/O): the framing of records
//! (`header_len u32, header, data_len u32, data`), the header fields
//! (`field_len u32, name=value`), and the typed headers of each `op` this
//! reader uses. Every length is checked against the bytes there are;
//! nothing here allocates by a length field.

/// `op` of a message data record.
pub(super) const OP_MESSAGE: u8 = 0x02;
/// `op` of the bag header record.
pub(super) const OP_BAG_HEADER: u8 = 0x03;
/// `op` of an index data record.
pub(super) const OP_INDEX_DATA: u8 = 0x04;
/// `op` of a chunk record.
pub(super) const OP_CHUNK: u8 = 0x05;
/// `op` of a chunk info record.
pub(super) const OP_CHUNK_INFO: u8 = 0x06;
/// `op` of a connection record.
pub(super) const OP_CONNECTION: u8 = 0x07;

/// Bytes of one index data entry (time sec, nsec, offset: u32 each).
pub(super) const INDEX_ENTRY: usize = 12;
/// Bytes of one chunk info entry (conn, count: u32 each).
pub(super) const CHUNK_INFO_ENTRY: usize = 8;

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let s = b.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// A ROS 1 time (`sec u32, nsec u32`) in ns.
pub(super) fn time_ns(b: &[u8]) -> Option<u64> {
    if b.len() != 8 {
        return None;
    }
    let sec = u64::from(u32_at(b, 0)?);
    let nsec = u64::from(u32_at(b, 4)?);
    // At most (2^32 - 1) * 10^9 + 2^32 - 1 < 2^64: no overflow.
    Some(sec * 1_000_000_000 + nsec)
}

fn u32_field(v: &[u8]) -> Option<u32> {
    (v.len() == 4).then(|| u32_at(v, 0)).flatten()
}

fn u64_field(v: &[u8]) -> Option<u64> {
    let a: [u8; 8] = v.try_into().ok()?;
    Some(u64::from_le_bytes(a))
}

/// Calls `f(name, value)` for each field of a record header; `Err` when
/// the fields do not tile the header exactly or one has no `=`.
pub(super) fn each_field<'a>(
    header: &'a [u8],
    mut f: impl FnMut(&'a [u8], &'a [u8]),
) -> Result<(), String> {
    let mut pos = 0usize;
    while pos < header.len() {
        let Some(len) = u32_at(header, pos) else {
            return Err(format!(
                "header field at byte {pos} of the header: its length is cut off"
            ));
        };
        let start = pos + 4;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= header.len())
            .ok_or_else(|| {
                format!(
                    "header field at byte {pos} of the header declares {len} bytes, {} are left",
                    header.len() - start
                )
            })?;
        let field = &header[start..end];
        let Some(eq) = field.iter().position(|&b| b == b'=') else {
            return Err(format!(
                "header field at byte {pos} of the header has no `=`"
            ));
        };
        f(&field[..eq], &field[eq + 1..]);
        pos = end;
    }
    Ok(())
}

/// The `op` of a record header.
pub(super) fn op(header: &[u8]) -> Result<u8, String> {
    let mut op = None;
    each_field(header, |n, v| {
        if n == b"op" {
            op = Some(v);
        }
    })?;
    match op {
        Some(&[b]) => Ok(b),
        Some(v) => Err(format!("field `op` has {} bytes, not 1", v.len())),
        None => Err("no `op` field".into()),
    }
}

fn need<T>(v: Option<T>, name: &str, what: &str) -> Result<T, String> {
    v.ok_or_else(|| format!("field `{name}` missing or not a {what}"))
}

/// Field values of one header, by name, for the typed parsers below.
#[derive(Default)]
struct Found<'a> {
    fields: [Option<&'a [u8]>; 6],
}

fn find<'a>(header: &'a [u8], names: &[&[u8]]) -> Result<Found<'a>, String> {
    let mut found = Found::default();
    each_field(header, |n, v| {
        if let Some(i) = names.iter().position(|&w| w == n) {
            if i < found.fields.len() {
                found.fields[i] = Some(v);
            }
        }
    })?;
    Ok(found)
}

impl<'a> Found<'a> {
    fn u32(&self, i: usize, name: &str) -> Result<u32, String> {
        need(self.fields[i].and_then(u32_field), name, "u32")
    }
    fn u64(&self, i: usize, name: &str) -> Result<u64, String> {
        need(self.fields[i].and_then(u64_field), name, "u64")
    }
    fn time(&self, i: usize, name: &str) -> Result<u64, String> {
        need(self.fields[i].and_then(time_ns), name, "time")
    }
    fn bytes(&self, i: usize, name: &str) -> Result<&'a [u8], String> {
        need(self.fields[i], name, "string")
    }
    fn text(&self, i: usize) -> Option<String> {
        self.fields[i].map(|v| String::from_utf8_lossy(v).into_owned())
    }
}

/// The bag header record's fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct BagHeader {
    /// Offset of the index section (0: not written).
    pub index_pos: u64,
    pub conn_count: u32,
    pub chunk_count: u32,
}

pub(super) fn bag_header(header: &[u8]) -> Result<BagHeader, String> {
    let f = find(header, &[b"index_pos", b"conn_count", b"chunk_count"])?;
    Ok(BagHeader {
        index_pos: f.u64(0, "index_pos")?,
        conn_count: f.u32(1, "conn_count")?,
        chunk_count: f.u32(2, "chunk_count")?,
    })
}

/// A chunk record's header: compression as written, uncompressed size.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ChunkHead {
    pub compression: String,
    /// Bytes of the records once decompressed.
    pub size: u32,
}

pub(super) fn chunk_header(header: &[u8]) -> Result<ChunkHead, String> {
    let f = find(header, &[b"compression", b"size"])?;
    let compression = f.bytes(0, "compression")?;
    Ok(ChunkHead {
        compression: String::from_utf8_lossy(compression).into_owned(),
        size: f.u32(1, "size")?,
    })
}

/// An index data record's header: connection, entry count.
pub(super) fn index_data_header(header: &[u8]) -> Result<(u32, u32), String> {
    let f = find(header, &[b"ver", b"conn", b"count"])?;
    let ver = f.u32(0, "ver")?;
    if ver != 1 {
        return Err(format!("index data version {ver}, only 1 is read"));
    }
    Ok((f.u32(1, "conn")?, f.u32(2, "count")?))
}

/// The times (ns) of an index data record's entries.
pub(super) fn index_times(data: &[u8]) -> impl Iterator<Item = u64> + '_ {
    data.chunks_exact(INDEX_ENTRY)
        .filter_map(|e| time_ns(&e[..8]))
}

/// A chunk info record: where its chunk is, its time range, and the
/// messages per connection (from its data).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct ChunkInfo {
    pub chunk_pos: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// (connection, messages) in record order.
    pub counts: Vec<(u32, u32)>,
}

/// A chunk info record's header fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct ChunkInfoHeader {
    pub chunk_pos: u64,
    pub start_ns: u64,
    pub end_ns: u64,
    /// Connections counted in the data.
    pub count: u32,
}

pub(super) fn chunk_info_header(header: &[u8]) -> Result<ChunkInfoHeader, String> {
    let f = find(
        header,
        &[b"ver", b"chunk_pos", b"start_time", b"end_time", b"count"],
    )?;
    let ver = f.u32(0, "ver")?;
    if ver != 1 {
        return Err(format!("chunk info version {ver}, only 1 is read"));
    }
    Ok(ChunkInfoHeader {
        chunk_pos: f.u64(1, "chunk_pos")?,
        start_ns: f.time(2, "start_time")?,
        end_ns: f.time(3, "end_time")?,
        count: f.u32(4, "count")?,
    })
}

pub(super) fn chunk_info(header: &[u8], data: &[u8]) -> Result<ChunkInfo, String> {
    let h = chunk_info_header(header)?;
    let count = h.count as usize;
    if count.checked_mul(CHUNK_INFO_ENTRY) != Some(data.len()) {
        return Err(format!(
            "{count} connection counts declared, the data holds {} bytes",
            data.len()
        ));
    }
    let counts = data
        .chunks_exact(CHUNK_INFO_ENTRY)
        .filter_map(|e| Some((u32_at(e, 0)?, u32_at(e, 4)?)))
        .collect();
    Ok(ChunkInfo {
        chunk_pos: h.chunk_pos,
        start_ns: h.start_ns,
        end_ns: h.end_ns,
        counts,
    })
}

/// A connection record: its header and the connection header in its data.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Connection {
    pub conn: u32,
    pub topic: String,
    /// Message type, e.g. `sensor_msgs/JointState`.
    pub msg_type: String,
    pub md5sum: String,
    /// The `message_definition` text (with its `MSG:` sections).
    pub definition: Vec<u8>,
    pub callerid: Option<String>,
    pub latching: Option<String>,
}

pub(super) fn connection(header: &[u8], data: &[u8]) -> Result<Connection, String> {
    let h = find(header, &[b"conn", b"topic"])?;
    let conn = h.u32(0, "conn")?;
    let topic = String::from_utf8_lossy(h.bytes(1, "topic")?).into_owned();
    let d = find(
        data,
        &[
            b"type",
            b"md5sum",
            b"message_definition",
            b"callerid",
            b"latching",
            b"topic",
        ],
    )
    .map_err(|e| format!("connection header in the data: {e}"))?;
    let msg_type = String::from_utf8_lossy(d.bytes(0, "type")?).into_owned();
    Ok(Connection {
        conn,
        topic,
        msg_type,
        md5sum: d.text(1).unwrap_or_default(),
        definition: d.fields[2].map(<[u8]>::to_vec).unwrap_or_default(),
        callerid: d.text(3),
        latching: d.text(4),
    })
}

/// The fields every record in a chunk is read by, in one pass over its
/// header: `op`, and `conn` and `time` (message data records).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Common {
    pub op: Option<u8>,
    pub conn: Option<u32>,
    pub time_ns: Option<u64>,
}

#[inline]
pub(super) fn common(header: &[u8]) -> Result<Common, String> {
    let mut c = Common {
        op: None,
        conn: None,
        time_ns: None,
    };
    let mut op_field = None;
    each_field(header, |n, v| match n {
        b"op" => op_field = Some(v),
        b"conn" => c.conn = u32_field(v),
        b"time" => c.time_ns = time_ns(v),
        _ => {}
    })?;
    c.op = match op_field {
        Some(&[b]) => Some(b),
        Some(v) => return Err(format!("field `op` has {} bytes, not 1", v.len())),
        None => return Err("no `op` field".into()),
    };
    Ok(c)
}

/// A message data record's header: connection, receive time (ns).
#[cfg(test)]
pub(super) fn message_header(header: &[u8]) -> Result<(u32, u64), String> {
    let c = common(header)?;
    let conn = need(c.conn, "conn", "u32")?;
    let time = need(c.time_ns, "time", "time")?;
    Ok((conn, time))
}

/// One record framed in a slice: where it starts, its header, its data.
pub(super) type Framed<'a> = (usize, &'a [u8], &'a [u8]);

/// The records of a slice (a chunk's records), in order; stops after the
/// first framing error, which it yields.
pub(super) struct RecordIter<'a> {
    data: &'a [u8],
    pos: usize,
    failed: bool,
}

impl<'a> RecordIter<'a> {
    pub(super) fn new(data: &'a [u8]) -> Self {
        RecordIter {
            data,
            pos: 0,
            failed: false,
        }
    }
}

impl<'a> Iterator for RecordIter<'a> {
    type Item = Result<Framed<'a>, String>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.pos >= self.data.len() {
            return None;
        }
        let at = self.pos;
        let d = self.data;
        let framed = (|| {
            let hl = u32_at(d, at).ok_or("its header length is cut off")? as usize;
            let hs = at + 4;
            let he = hs
                .checked_add(hl)
                .filter(|&e| e <= d.len())
                .ok_or_else(|| {
                    format!("its header declares {hl} bytes, {} are left", d.len() - hs)
                })?;
            let dl = u32_at(d, he).ok_or("its data length is cut off")? as usize;
            let ds = he + 4;
            let de = ds
                .checked_add(dl)
                .filter(|&e| e <= d.len())
                .ok_or_else(|| {
                    format!("its data declares {dl} bytes, {} are left", d.len() - ds)
                })?;
            Ok::<_, String>((&d[hs..he], &d[ds..de], de))
        })();
        match framed {
            Ok((h, body, end)) => {
                self.pos = end;
                Some(Ok((at, h, body)))
            }
            Err(e) => {
                self.failed = true;
                Some(Err(format!("record at byte {at} of the chunk: {e}")))
            }
        }
    }
}

/// The header the summary shows for every bag (a bag names no writer).
pub(super) fn header_record() -> mcap::records::Header {
    mcap::records::Header {
        profile: "ros1".into(),
        library: "rosbag 2.0".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn field(out: &mut Vec<u8>, name: &str, value: &[u8]) {
        out.extend_from_slice(&((name.len() + 1 + value.len()) as u32).to_le_bytes());
        out.extend_from_slice(name.as_bytes());
        out.push(b'=');
        out.extend_from_slice(value);
    }

    fn time(sec: u32, nsec: u32) -> Vec<u8> {
        [sec.to_le_bytes(), nsec.to_le_bytes()].concat()
    }

    #[test]
    fn message_header_and_time() {
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_MESSAGE]);
        field(&mut h, "conn", &7u32.to_le_bytes());
        field(&mut h, "time", &time(3, 5));
        assert_eq!(op(&h), Ok(OP_MESSAGE));
        assert_eq!(message_header(&h), Ok((7, 3_000_000_005)));
        // Largest time fits.
        assert_eq!(
            time_ns(&time(u32::MAX, u32::MAX)),
            Some(u64::from(u32::MAX) * 1_000_000_000 + u64::from(u32::MAX))
        );
    }

    #[test]
    fn bad_fields_are_errors_not_panics() {
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_MESSAGE]);
        h.extend_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        assert!(message_header(&h).is_err());
        assert!(op(&[1, 0]).is_err());
        let mut no_eq = Vec::new();
        no_eq.extend_from_slice(&3u32.to_le_bytes());
        no_eq.extend_from_slice(b"abc");
        assert!(op(&no_eq).is_err());
        // A u32 field of the wrong width.
        let mut w = Vec::new();
        field(&mut w, "op", &[OP_MESSAGE]);
        field(&mut w, "conn", &[1, 2]);
        field(&mut w, "time", &time(0, 0));
        assert!(message_header(&w).is_err());
    }

    #[test]
    fn record_iter_stops_at_framing_error() {
        let mut d = Vec::new();
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_MESSAGE]);
        for _ in 0..2 {
            d.extend_from_slice(&(h.len() as u32).to_le_bytes());
            d.extend_from_slice(&h);
            d.extend_from_slice(&2u32.to_le_bytes());
            d.extend_from_slice(b"ab");
        }
        d.extend_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        let recs: Vec<_> = RecordIter::new(&d).collect();
        assert_eq!(recs.len(), 3);
        assert!(recs[0].is_ok() && recs[1].is_ok());
        assert!(recs[2]
            .as_ref()
            .is_err_and(|e| e.contains("record at byte")));
    }

    #[test]
    fn chunk_info_checks_its_counts() {
        let mut h = Vec::new();
        field(&mut h, "op", &[OP_CHUNK_INFO]);
        field(&mut h, "ver", &1u32.to_le_bytes());
        field(&mut h, "chunk_pos", &4117u64.to_le_bytes());
        field(&mut h, "start_time", &time(1, 0));
        field(&mut h, "end_time", &time(2, 0));
        field(&mut h, "count", &2u32.to_le_bytes());
        let data = [0u32, 5, 1, 6]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect::<Vec<_>>();
        let ci = chunk_info(&h, &data).expect("parses");
        assert_eq!(ci.chunk_pos, 4117);
        assert_eq!((ci.start_ns, ci.end_ns), (1_000_000_000, 2_000_000_000));
        assert_eq!(ci.counts, vec![(0, 5), (1, 6)]);
        assert!(chunk_info(&h, &data[..12]).is_err());
    }
}

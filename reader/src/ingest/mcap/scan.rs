//! The linear scanner: walks a file's data section record by record from
//! the start, through a buffered reader, decompressing one chunk at a time.
//!
//! Used where there is no usable summary (a truncated or unfinished file),
//! by `recover`, to walk a file's layout and to find messages stored
//! outside chunks. The record after the magic is checked to be a header
//! ([`header_at`]); a damaged one is reported and skipped. It never
//! fails on bad data: a truncated file ends with [`Finish::Truncated`], a
//! corrupt chunk becomes [`Event::BadChunk`] and the scan goes on with the
//! next record, and only I/O errors are returned as `Err`.

use mcap::records::{
    op, AttachmentHeader, Channel, ChunkHeader, Header, MessageHeader, Metadata, SchemaHeader,
};

use super::chunk::{self, ChunkFault, Decompressor};
use super::records::{self, Bytes, RecordIter, MESSAGE_HEADER, RECORD_PREFIX};
use crate::ingest::error::{opcode_name, Cut, IngestError, Result};
use crate::ingest::file::BagFile;
use crate::ingest::options::ReadOptions;

/// Attachment headers longer than this are reported as bad records.
const ATTACHMENT_PREFIX_MAX: u64 = 1 << 20;
/// Bytes read of a chunk that is not decompressed, for its header.
const CHUNK_HEADER_PREFIX_MAX: u64 = 4096;
/// Bytes read where the header record belongs, to find its end when its
/// opcode or length is damaged.
const HEADER_PREFIX_MAX: u64 = 64 << 10;
/// Where the header record starts: right after the magic.
const HEADER_AT: u64 = 8;

/// What to read.
#[derive(Debug, Clone)]
pub(crate) struct ScanOptions {
    /// Decompress chunks and report the records inside; otherwise chunks
    /// are skipped, only their header read ([`Event::ChunkSkipped`]).
    pub decode_chunks: bool,
    pub verify_crcs: bool,
    pub max_record_bytes: u64,
    /// Sorted, disjoint `[start, end)` byte ranges that start at record
    /// boundaries and are jumped over unread (known chunks and indexes).
    pub skip: Vec<(u64, u64)>,
    /// End of the data section, if known: the scan ends there.
    pub stop_at: Option<u64>,
    /// Report only messages outside chunks (and the end): other records
    /// are skipped unread.
    pub messages_only: bool,
    /// When the file ends inside a chunk, decompress what is there and
    /// report its complete records ([`ChunkSeen::salvaged`]): unverified,
    /// since the chunk's CRC covers bytes that were never written.
    pub salvage: bool,
}

impl ScanOptions {
    /// Every record of the whole file, chunks decompressed: a summary
    /// built by scanning a file that has none.
    pub(crate) fn for_summary(read: &ReadOptions) -> Self {
        ScanOptions {
            decode_chunks: true,
            verify_crcs: read.verify_crcs,
            max_record_bytes: read.max_record_bytes,
            skip: Vec::new(),
            stop_at: None,
            messages_only: false,
            salvage: false,
        }
    }

    /// As [`ScanOptions::for_summary`], and a chunk the file ends inside
    /// salvaged: `recover`'s walk of a cut-off file.
    pub(crate) fn for_recover(read: &ReadOptions) -> Self {
        ScanOptions {
            salvage: true,
            ..ScanOptions::for_summary(read)
        }
    }

    /// Where the messages outside chunks lie, up to `data_end` (the end of
    /// the data section): chunks not decompressed, the known ones and
    /// indexes in `skip` jumped over.
    pub(crate) fn for_layout(read: &ReadOptions, skip: Vec<(u64, u64)>, data_end: u64) -> Self {
        ScanOptions {
            decode_chunks: false,
            verify_crcs: read.verify_crcs,
            max_record_bytes: read.max_record_bytes,
            skip,
            stop_at: Some(data_end),
            messages_only: true,
            salvage: false,
        }
    }

    /// The messages outside chunks, read up to `stop_at`: the stream's
    /// loose runs, the known chunks and indexes in `skip` jumped over.
    pub(crate) fn for_loose(read: &ReadOptions, skip: Vec<(u64, u64)>, stop_at: u64) -> Self {
        ScanOptions {
            decode_chunks: true,
            verify_crcs: read.verify_crcs,
            max_record_bytes: read.max_record_bytes,
            skip,
            stop_at: Some(stop_at),
            messages_only: true,
            salvage: false,
        }
    }
}

/// A chunk whose records passed the checks.
#[derive(Debug, Clone)]
pub(crate) struct ChunkSeen {
    pub offset: u64,
    /// Record length, prefix included.
    pub length: u64,
    pub header: ChunkHeader,
    /// Read from a cut-off chunk: the complete records of what was written.
    pub salvaged: bool,
}

/// How the scan ended.
#[derive(Debug, Clone)]
pub(crate) enum Finish {
    /// At the data end record (offset of that record).
    DataEnd(u64),
    /// At a footer found before any data end record.
    Footer(u64),
    /// At [`ScanOptions::stop_at`].
    StopAt,
    /// The file is cut off.
    Truncated(Cut),
}

/// One step of the scan. Borrowed data lives until the next call.
#[derive(Debug)]
pub(crate) enum Event<'a> {
    Header(Header),
    Schema {
        header: SchemaHeader,
        data: &'a [u8],
        chunk: Option<u64>,
    },
    Channel {
        channel: Channel,
        chunk: Option<u64>,
    },
    /// `offset` is the message record's offset, or its chunk's inside chunks.
    /// `size` is the data's length in the file: `data` is empty when the
    /// scanner withheld it ([`Scanner::message_cap`]).
    Message {
        header: MessageHeader,
        data: &'a [u8],
        offset: u64,
        chunk: Option<u64>,
        size: u64,
    },
    ChunkStart(ChunkSeen),
    ChunkEnd,
    /// A chunk that cannot be used; `messages` is what it held, if the
    /// records inside could be counted.
    BadChunk {
        error: IngestError,
        messages: Option<u64>,
    },
    /// A chunk not decompressed ([`ScanOptions::decode_chunks`] off): its
    /// place and its header, `None` when that does not parse.
    ChunkSkipped {
        offset: u64,
        length: u64,
        header: Option<ChunkHeader>,
    },
    MessageIndex {
        offset: u64,
        length: u64,
        channel: u16,
        count: u64,
    },
    Metadata(Metadata),
    /// Call [`Scanner::copy_attachment`] before the next event to read the data.
    Attachment {
        offset: u64,
        length: u64,
        header: AttachmentHeader,
        data_len: u64,
    },
    BadRecord(IngestError),
    /// Any other record (summary records in the data section, private
    /// records, unknown opcodes).
    Other,
    End(Finish),
}

enum State {
    Records,
    InChunk {
        offset: u64,
        in_buf: bool,
        start: usize,
        end: usize,
        pos: usize,
    },
    Done,
}

struct PendingAttachment {
    data_start: u64,
    data_len: u64,
    header_bytes: Vec<u8>,
}

/// The scanner over one file.
pub(crate) struct Scanner {
    file: BagFile,
    opts: ScanOptions,
    state: State,
    skip_i: usize,
    /// Where the next record starts (after the one just reported).
    next: u64,
    /// Offset and length of the record just reported.
    span: (u64, u64),
    /// How the scan ends after the salvaged chunk's records.
    pending_end: Option<Finish>,
    /// The record at [`HEADER_AT`] is still to be checked ([`header_at`]).
    header_pending: bool,
    body: Vec<u8>,
    chunk_buf: Vec<u8>,
    decompressor: Decompressor,
    attachment: Option<PendingAttachment>,
    /// Messages outside chunks with more data bytes than this are reported
    /// without their data, which is not read.
    message_cap: Option<u64>,
}

impl Scanner {
    /// Scan `file` from just after the start magic (checked by the caller).
    pub(crate) fn new(file: BagFile, opts: ScanOptions) -> Self {
        Scanner {
            file,
            opts,
            state: State::Records,
            skip_i: 0,
            next: mcap::MAGIC.len() as u64,
            span: (0, 0),
            pending_end: None,
            header_pending: true,
            body: Vec::new(),
            chunk_buf: Vec::new(),
            decompressor: Decompressor::new(),
            attachment: None,
            message_cap: None,
        }
    }

    /// Report messages outside chunks whose data is larger than `cap` bytes
    /// with their header and size only: the data is jumped over, never read
    /// (inside a chunk it is already in memory, and handed out as it is).
    pub(crate) fn message_cap(mut self, cap: Option<u64>) -> Self {
        self.message_cap = cap;
        self
    }

    /// Start at `offset` (a record boundary) instead of after the magic.
    pub(crate) fn start_at(mut self, offset: u64) -> Self {
        self.next = offset;
        self.header_pending = offset == HEADER_AT;
        self
    }

    /// Stream the data of the attachment just reported to `sink`, in pieces;
    /// returns whether its CRC matched (true when no CRC is stored).
    pub(crate) fn copy_attachment(
        &mut self,
        mut sink: impl FnMut(&[u8]) -> Result<()>,
    ) -> Result<bool> {
        let Some(att) = self.attachment.take() else {
            return Ok(true);
        };
        let mut hasher = crc32fast::Hasher::new();
        hasher.update(&att.header_bytes);
        self.file.seek(att.data_start)?;
        let mut left = att.data_len;
        let mut piece = vec![0u8; 64 * 1024];
        while left > 0 {
            let n = left.min(piece.len() as u64) as usize;
            self.file.read_exact(&mut piece[..n])?;
            hasher.update(&piece[..n]);
            sink(&piece[..n])?;
            left -= n as u64;
        }
        let mut crc = [0u8; 4];
        self.file.read_exact(&mut crc)?;
        let crc = u32::from_le_bytes(crc);
        Ok(crc == 0 || crc == hasher.finalize())
    }

    /// Offset and length of the last record read at the top level (the
    /// chunk, for events inside a chunk).
    pub(crate) fn span(&self) -> (u64, u64) {
        self.span
    }

    /// The next event; `None` after [`Event::End`].
    pub(crate) fn next_event(&mut self) -> Option<Result<Event<'_>>> {
        self.attachment = None;
        if let State::InChunk {
            offset,
            in_buf,
            start,
            end,
            pos,
        } = self.state
        {
            let data = if in_buf {
                &self.chunk_buf[..]
            } else {
                &self.body[start..end]
            };
            match RecordIter::new(&data[pos..]).next() {
                None | Some(Err(_)) => {
                    self.state = State::Records;
                    return Some(Ok(Event::ChunkEnd));
                }
                Some(Ok((_, opcode, body))) => {
                    let new_pos = pos + RECORD_PREFIX + body.len();
                    self.state = State::InChunk {
                        offset,
                        in_buf,
                        start,
                        end,
                        pos: new_pos,
                    };
                    let chunk = Some(offset);
                    // The chunk was validated: these parse.
                    let ev = match opcode {
                        op::MESSAGE => {
                            records::message(body).map(|(header, data)| Event::Message {
                                header,
                                data,
                                offset,
                                chunk,
                                size: data.len() as u64,
                            })
                        }
                        op::SCHEMA => {
                            records::schema(body)
                                .ok()
                                .map(|(header, data)| Event::Schema {
                                    header,
                                    data,
                                    chunk,
                                })
                        }
                        op::CHANNEL => records::channel(body)
                            .ok()
                            .map(|channel| Event::Channel { channel, chunk }),
                        _ => None,
                    };
                    return Some(Ok(ev.unwrap_or(Event::Other)));
                }
            }
        }
        if matches!(self.state, State::Done) {
            return None;
        }
        Some(self.next_record())
    }

    /// Pass `r` on, ending the scan if it is an error.
    fn check<T>(&mut self, r: Result<T>) -> Result<T> {
        if r.is_err() {
            self.state = State::Done;
        }
        r
    }

    fn end(&mut self, end: Finish) -> Event<'static> {
        self.state = State::Done;
        Event::End(end)
    }

    fn bad_record(&self, offset: u64, opcode: u8, reason: String) -> Event<'static> {
        Event::BadRecord(IngestError::BadRecord {
            path: self.file.path().to_owned(),
            offset,
            opcode,
            reason,
        })
    }

    fn next_record(&mut self) -> Result<Event<'_>> {
        if let Some(end) = self.pending_end.take() {
            return Ok(self.end(end));
        }
        loop {
            let pos = self.next;
            if self.opts.stop_at.is_some_and(|s| pos >= s) {
                return Ok(self.end(Finish::StopAt));
            }
            if self.header_pending && pos == HEADER_AT {
                self.header_pending = false;
                match self.first_header(pos)? {
                    Some(ev) => return Ok(ev),
                    // Skipped, or cut off: read on from `self.next`.
                    None => continue,
                }
            }
            if self.skip_known(pos) {
                continue;
            }
            if pos == self.file.len() {
                return Ok(self.end(Finish::Truncated(Cut::AfterRecord { offset: pos })));
            }
            let (opcode, len) = match self.file.record_header_at(pos) {
                Ok(h) => h,
                Err(IngestError::Truncated { cut, .. }) => return self.cut_off(pos, cut),
                Err(e) => return self.check(Err(e)),
            };
            let length = RECORD_PREFIX as u64 + len;
            self.next = pos + length;
            self.span = (pos, length);
            if self.opts.messages_only
                && !matches!(opcode, op::MESSAGE | op::CHUNK | op::DATA_END | op::FOOTER)
            {
                continue;
            }
            return self.record(pos, opcode, len);
        }
    }

    /// The record at [`HEADER_AT`], checked by [`header_at`]: its event, or
    /// `None` when it is skipped ([`ScanOptions::messages_only`]) or cut
    /// off, the scan going on from `self.next`.
    fn first_header(&mut self, pos: u64) -> Result<Option<Event<'static>>> {
        let r = header_at(&mut self.file, self.opts.max_record_bytes);
        match self.check(r)? {
            HeaderAt::Header(header, next) => {
                self.next = next;
                self.span = (pos, next - pos);
                if self.opts.messages_only {
                    return Ok(None);
                }
                Ok(Some(Event::Header(header)))
            }
            HeaderAt::Bad(e, resume) => {
                if let Some(next) = resume {
                    self.next = next;
                    self.span = (pos, next - pos);
                }
                Ok(Some(Event::BadRecord(e)))
            }
            HeaderAt::Cut(_) => Ok(None),
        }
    }

    /// Whether a range of [`ScanOptions::skip`] starts at `pos`: then the
    /// scan goes on at its end.
    #[inline]
    fn skip_known(&mut self, pos: u64) -> bool {
        while self.skip_i < self.opts.skip.len() && self.opts.skip[self.skip_i].0 < pos {
            self.skip_i += 1;
        }
        if let Some(&(start, end)) = self.opts.skip.get(self.skip_i) {
            if start == pos && end > pos {
                self.skip_i += 1;
                self.next = end;
                return true;
            }
        }
        false
    }

    /// The file ends inside the record at `pos`: the end, after the
    /// complete records of a cut-off chunk when salvaging.
    fn cut_off(&mut self, pos: u64, cut: Cut) -> Result<Event<'static>> {
        if let Cut::Record {
            opcode: op::CHUNK, ..
        } = cut
        {
            if self.opts.salvage && self.opts.decode_chunks {
                let r = self.salvage(pos);
                if let Some(seen) = self.check(r)? {
                    self.pending_end = Some(Finish::Truncated(cut));
                    return Ok(Event::ChunkStart(seen));
                }
            }
        }
        Ok(self.end(Finish::Truncated(cut)))
    }

    /// The event of the record at `pos` with this opcode and body length
    /// (its place already noted in `self.next` and `self.span`).
    #[inline]
    fn record(&mut self, pos: u64, opcode: u8, len: u64) -> Result<Event<'_>> {
        let too_large = len > self.opts.max_record_bytes;
        match opcode {
            // Checked (and reported) by `header_at`, which found no
            // better place to read on from.
            op::HEADER if pos == HEADER_AT => Ok(Event::Other),
            op::CHUNK if !self.opts.decode_chunks => self.skipped_chunk(pos, len),
            op::CHUNK if too_large => Ok(Event::BadChunk {
                error: self.too_large(pos, opcode, len),
                messages: None,
            }),
            op::CHUNK => self.chunk(pos, len),
            op::DATA_END => Ok(self.end(Finish::DataEnd(pos))),
            op::FOOTER => Ok(self.end(Finish::Footer(pos))),
            op::MESSAGE_INDEX => self.message_index(pos, len),
            op::ATTACHMENT => self.attachment(pos, len),
            op::MESSAGE
                if !too_large
                    && self
                        .message_cap
                        .is_some_and(|c| len > c.saturating_add(MESSAGE_HEADER as u64)) =>
            {
                self.withheld_message(pos, len)
            }
            op::HEADER | op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA => {
                if too_large {
                    return Ok(Event::BadRecord(self.too_large(pos, opcode, len)));
                }
                self.small_record(pos, opcode, len)
            }
            _ => Ok(Event::Other),
        }
    }

    /// The record at `pos` is longer than [`ScanOptions::max_record_bytes`].
    fn too_large(&self, offset: u64, opcode: u8, len: u64) -> IngestError {
        IngestError::RecordTooLarge {
            path: self.file.path().to_owned(),
            offset,
            opcode,
            len,
            limit: self.opts.max_record_bytes,
        }
    }

    /// A chunk not decompressed: its header, from the first bytes.
    fn skipped_chunk(&mut self, pos: u64, len: u64) -> Result<Event<'static>> {
        let r = self
            .file
            .read_vec(len.min(CHUNK_HEADER_PREFIX_MAX), &mut self.body);
        self.check(r)?;
        let header = records::chunk_header_prefix(&self.body).map(|(h, _)| h);
        Ok(Event::ChunkSkipped {
            offset: pos,
            length: RECORD_PREFIX as u64 + len,
            header,
        })
    }

    /// A message index: its channel and count, the entries unread.
    fn message_index(&mut self, pos: u64, len: u64) -> Result<Event<'static>> {
        let opcode = op::MESSAGE_INDEX;
        let mut pre = [0u8; 6];
        if len < 6 {
            return Ok(self.bad_record(pos, opcode, format!("body of {len} bytes is too short")));
        }
        let r = self.file.read_exact(&mut pre);
        self.check(r)?;
        let channel = u16::from_le_bytes([pre[0], pre[1]]);
        let bytes = u64::from(u32::from_le_bytes([pre[2], pre[3], pre[4], pre[5]]));
        if bytes % 16 != 0 || bytes > len - 6 {
            return Ok(self.bad_record(
                pos,
                opcode,
                format!("records array of {bytes} bytes does not fit"),
            ));
        }
        Ok(Event::MessageIndex {
            offset: pos,
            length: RECORD_PREFIX as u64 + len,
            channel,
            count: bytes / 16,
        })
    }

    /// A message above [`Scanner::message_cap`]: its header and size, the
    /// data jumped over.
    fn withheld_message(&mut self, pos: u64, len: u64) -> Result<Event<'static>> {
        let r = self.file.read_vec(MESSAGE_HEADER as u64, &mut self.body);
        self.check(r)?;
        let ev = records::message(&self.body).map(|(header, _)| Event::Message {
            header,
            data: &[],
            offset: pos,
            chunk: None,
            size: len - MESSAGE_HEADER as u64,
        });
        Ok(ev.unwrap_or(Event::Other))
    }

    /// A header, schema, channel, message or metadata record, read whole.
    #[inline]
    fn small_record(&mut self, pos: u64, opcode: u8, len: u64) -> Result<Event<'_>> {
        let r = self.file.read_vec(len, &mut self.body);
        self.check(r)?;
        let body = &self.body[..];
        let ev = match opcode {
            op::HEADER => records::header(body).map(Event::Header),
            op::SCHEMA => records::schema(body).map(|(header, data)| Event::Schema {
                header,
                data,
                chunk: None,
            }),
            op::CHANNEL => records::channel(body).map(|channel| Event::Channel {
                channel,
                chunk: None,
            }),
            op::MESSAGE => records::message(body)
                .map(|(header, data)| Event::Message {
                    header,
                    data,
                    offset: pos,
                    chunk: None,
                    size: data.len() as u64,
                })
                .ok_or_else(|| "message record shorter than 22 bytes".to_owned()),
            _ => records::metadata(body).map(Event::Metadata),
        };
        Ok(match ev {
            Ok(ev) => ev,
            Err(reason) => Event::BadRecord(IngestError::BadRecord {
                path: self.file.path().to_owned(),
                offset: pos,
                opcode,
                reason,
            }),
        })
    }

    fn attachment(&mut self, pos: u64, len: u64) -> Result<Event<'_>> {
        let length = RECORD_PREFIX as u64 + len;
        let prefix = len.min(ATTACHMENT_PREFIX_MAX);
        let r = self.file.read_vec(prefix, &mut self.body);
        self.check(r)?;
        let (header, data_len, header_len) = match records::attachment_header(&self.body) {
            Ok(h) => h,
            Err(reason) => return Ok(self.bad_record(pos, op::ATTACHMENT, reason)),
        };
        if (header_len as u64)
            .checked_add(data_len)
            .and_then(|n| n.checked_add(4))
            != Some(len)
        {
            return Ok(self.bad_record(
                pos,
                op::ATTACHMENT,
                format!("data length {data_len} does not match the record length {len}"),
            ));
        }
        self.attachment = Some(PendingAttachment {
            data_start: pos + RECORD_PREFIX as u64 + header_len as u64,
            data_len,
            header_bytes: self.body[..header_len].to_vec(),
        });
        Ok(Event::Attachment {
            offset: pos,
            length,
            header,
            data_len,
        })
    }

    fn chunk(&mut self, offset: u64, len: u64) -> Result<Event<'_>> {
        let length = RECORD_PREFIX as u64 + len;
        let path = self.file.path().to_owned();
        let r = self.file.read_vec(len, &mut self.body);
        self.check(r)?;
        let (header, range) = match records::chunk(&self.body) {
            Ok(h) => h,
            Err(reason) => {
                let error = IngestError::BadChunk {
                    path,
                    offset,
                    reason,
                };
                return Ok(Event::BadChunk {
                    error,
                    messages: None,
                });
            }
        };
        let fault = |f: ChunkFault| f.at(&path, offset);
        let limit = self.opts.max_record_bytes;
        let in_buf = match self.decompressor.decompress(
            &header,
            &self.body[range.clone()],
            limit,
            &mut self.chunk_buf,
        ) {
            Ok(b) => b,
            Err(f) => {
                return Ok(Event::BadChunk {
                    error: fault(f),
                    messages: None,
                })
            }
        };
        let data = if in_buf {
            &self.chunk_buf[..]
        } else {
            &self.body[range.clone()]
        };
        if self.opts.verify_crcs {
            if let Err(f) = chunk::check_crc(&header, data) {
                let messages = Some(chunk::count_messages_lenient(data, |_, _| true));
                return Ok(Event::BadChunk {
                    error: fault(f),
                    messages,
                });
            }
        }
        match chunk::validate(data) {
            Ok(_) => {}
            Err(f) => {
                let messages = Some(chunk::count_messages_lenient(data, |_, _| true));
                return Ok(Event::BadChunk {
                    error: fault(f),
                    messages,
                });
            }
        };
        self.state = State::InChunk {
            offset,
            in_buf,
            start: range.start,
            end: range.end,
            pos: 0,
        };
        Ok(Event::ChunkStart(ChunkSeen {
            offset,
            length,
            header,
            salvaged: false,
        }))
    }

    /// The complete records of the chunk cut off at `offset`, if its header
    /// was written and some records decompress.
    fn salvage(&mut self, offset: u64) -> Result<Option<ChunkSeen>> {
        let body_start = offset + RECORD_PREFIX as u64;
        let avail = self
            .file
            .len()
            .saturating_sub(body_start)
            .min(self.opts.max_record_bytes);
        self.file.seek(body_start)?;
        self.file.read_vec(avail, &mut self.body)?;
        let Some((header, data_start)) = records::chunk_header_prefix(&self.body) else {
            return Ok(None);
        };
        let end = self
            .body
            .len()
            .min(data_start.saturating_add(header.compressed_size as usize));
        let limit = header.uncompressed_size.min(self.opts.max_record_bytes);
        let in_buf = match chunk::decompress_prefix(
            &header.compression,
            &self.body[data_start..end],
            limit,
            &mut self.chunk_buf,
        ) {
            Some(b) => b,
            None => return Ok(None),
        };
        let (start, data_end) = if in_buf {
            (0, self.chunk_buf.len())
        } else {
            (data_start, end)
        };
        let data = if in_buf {
            &self.chunk_buf[..]
        } else {
            &self.body[start..data_end]
        };
        let complete = chunk::complete_prefix(data);
        if complete == 0 {
            return Ok(None);
        }
        let (start, data_end) = if in_buf {
            (0, complete)
        } else {
            (start, start + complete)
        };
        if in_buf {
            self.chunk_buf.truncate(complete);
        }
        self.state = State::InChunk {
            offset,
            in_buf,
            start,
            end: data_end,
            pos: 0,
        };
        let length = RECORD_PREFIX as u64 + avail;
        Ok(Some(ChunkSeen {
            offset,
            length,
            header,
            salvaged: true,
        }))
    }
}

/// What is where the header record belongs (right after the magic).
pub(crate) enum HeaderAt {
    /// The header record, and where the next record starts.
    Header(Header, u64),
    /// Another record, or a header that does not parse or whose length is
    /// wrong: the issue, and where the records after it start if that
    /// could be found (after its declared length, or after a body shaped
    /// like a header's, when a record starts there).
    Bad(IngestError, Option<u64>),
    /// A header record that runs past the end of the file (a file cut off
    /// inside it, or its length damaged with nothing found after it): the
    /// issue, for a reader that knows the file is not truncated.
    Cut(IngestError),
}

/// Reads and checks the record where the header belongs. The header
/// carries only the profile and library, but a damaged one must not cost
/// the records after it: when its opcode or length is overwritten, the
/// next record is looked for after the declared length and after a body
/// shaped like a header's (two length-prefixed strings). A record of
/// another known opcode is left to be read as what it says it is (a writer
/// that wrote no header).
pub(crate) fn header_at(file: &mut BagFile, limit: u64) -> Result<HeaderAt> {
    let pos = HEADER_AT;
    let body_at = pos + RECORD_PREFIX as u64;
    let path = file.path().to_owned();
    let issue = |reason: String| IngestError::BadRecord {
        path: path.clone(),
        offset: pos,
        opcode: op::HEADER,
        reason,
    };
    let (opcode, len, fits) = match file.record_header_at(pos) {
        Ok((opcode, len)) => (opcode, len, true),
        Err(IngestError::Truncated {
            cut:
                Cut::Record {
                    opcode,
                    declared_len,
                    ..
                },
            ..
        }) => (opcode, declared_len, false),
        Err(IngestError::Truncated { .. }) => {
            return Ok(HeaderAt::Cut(issue(
                "the file ends inside its opcode and length".into(),
            )))
        }
        Err(e) => return Err(e),
    };
    let declared_end = body_at.saturating_add(len);
    let after_declared = fits && starts_record(file, declared_end)?;
    let mut body = Vec::new();
    if opcode == op::HEADER && fits && len <= limit {
        file.seek(body_at)?;
        file.read_vec(len, &mut body)?;
        if let Ok(h) = records::header(&body) {
            if after_declared || declared_end == file.len() {
                return Ok(HeaderAt::Header(h, declared_end));
            }
        }
    }
    let after_shaped = match header_shaped_end(file, body_at)? {
        Some(end) if end != declared_end && starts_record(file, end)? => Some(end),
        _ => None,
    };
    // Where to read on when the record is not a usable header.
    let resume = after_declared.then_some(declared_end).or(after_shaped);
    let reason = if opcode == op::HEADER {
        if !fits {
            if after_shaped.is_none() {
                return Ok(HeaderAt::Cut(issue(format!(
                    "it declares {len} bytes, more than the file has after it"
                ))));
            }
            format!("it declares {len} bytes, more than the file has after it")
        } else if len > limit {
            format!("it declares {len} bytes, above the limit of {limit}")
        } else {
            match records::header(&body) {
                // Not followed by a record, but nothing better found (a
                // file cut off inside the next record).
                Ok(h) if after_shaped.is_none() => return Ok(HeaderAt::Header(h, declared_end)),
                Ok(_) => format!("it declares {len} bytes, but no record starts after them"),
                Err(reason) => reason,
            }
        }
    } else if (op::FOOTER..=op::DATA_END).contains(&opcode) {
        let reason = format!(
            "no header record after the magic: the file starts with a {} record",
            opcode_name(opcode)
        );
        return Ok(HeaderAt::Bad(issue(reason), None));
    } else {
        format!(
            "found opcode {opcode:#04x} ({}) declaring {len} bytes where the header record belongs",
            opcode_name(opcode)
        )
    };
    let reason = match resume {
        Some(next) => format!("{reason}; read on from byte {next}, where the next record starts"),
        None => format!("{reason}; no record found after it"),
    };
    Ok(HeaderAt::Bad(issue(reason), resume))
}

/// Whether a record other than a header starts at `offset`: a known opcode
/// whose length fits in the file.
fn starts_record(file: &mut BagFile, offset: u64) -> Result<bool> {
    if offset.saturating_add(RECORD_PREFIX as u64) > file.len() {
        return Ok(false);
    }
    match file.record_header_at(offset) {
        Ok((opcode, _)) => Ok((op::FOOTER..=op::DATA_END).contains(&opcode)),
        Err(IngestError::Truncated { .. }) => Ok(false),
        Err(e) => Err(e),
    }
}

/// Where a header body (profile, then library, each a length-prefixed
/// string) starting at `body_at` ends, if the bytes there can be one.
fn header_shaped_end(file: &mut BagFile, body_at: u64) -> Result<Option<u64>> {
    let n = file.len().saturating_sub(body_at).min(HEADER_PREFIX_MAX);
    let mut buf = vec![0u8; n as usize];
    file.read_at(body_at, &mut buf)?;
    let mut b = Bytes::new(&buf);
    let shaped = b.string("profile").and_then(|_| b.string("library"));
    Ok(shaped.ok().map(|_| body_at + b.pos() as u64))
}

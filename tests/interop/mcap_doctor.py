#!/usr/bin/env python3
"""Structural checks of an MCAP file, as `mcap doctor` makes them, and more.

Reads the file byte by byte (record framing parsed here, record bodies with
the `mcap` package's record classes) and checks that:

- the file starts and ends with the magic, starts with a Header and ends
  with a Footer; the data section ends with DataEnd, whose data section CRC
  is the CRC-32 of every byte before it;
- every Chunk's compressed size, uncompressed size and CRC agree with its
  contents, its start/end times are the first/last log times of its
  messages, and the Message Index records after it list exactly the
  messages of each channel in it, each offset pointing at a Message record
  with that channel and log time;
- every message's channel, and every channel's schema, was defined before;
- the Chunk Index records point at the Chunk records (offset, length,
  times, sizes, compression, message index offsets and length), and so do
  the Attachment Index and Metadata Index records at theirs;
- the Statistics record equals what the full linear read counts;
- the summary repeats every Schema and Channel of the data section, its
  records are grouped by opcode, and the Summary Offset records point at
  exactly those groups; the Footer's summary start, summary offset start
  and summary CRC are right;
- `mcap.stream_reader.StreamReader(validate_crcs=True)` reads the whole file
  (it checks the chunk and data section CRCs its own way) and finds as many
  messages.

Usage: mcap_doctor.py FILE...   (exit status 1 when a check fails)
"""

from __future__ import annotations

import struct
import sys
import zlib
from collections import Counter, defaultdict
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path

try:
    import zstandard
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import (
        Channel,
        Chunk,
        ChunkIndex,
        DataEnd,
        Footer,
        Header,
        Message,
        MessageIndex,
        Metadata,
        MetadataIndex,
        AttachmentIndex,
        Schema,
        Statistics,
        SummaryOffset,
    )
    from mcap.stream_reader import StreamReader
except ImportError as exc:  # pragma: no cover - setup problem
    print(f"missing Python package ({exc}); pip install -r .ci/requirements.txt", file=sys.stderr)
    sys.exit(2)

MAGIC = b"\x89MCAP0\r\n"
SUMMARY_OPCODES = {Opcode.SCHEMA, Opcode.CHANNEL, Opcode.STATISTICS, Opcode.CHUNK_INDEX,
                   Opcode.ATTACHMENT_INDEX, Opcode.METADATA_INDEX}


@dataclass
class Rec:
    """One record: where it starts, its opcode and body."""

    offset: int
    opcode: int
    body: bytes

    @property
    def size(self) -> int:
        """Bytes of the whole record: opcode, length and body."""
        return 9 + len(self.body)

    @property
    def end(self) -> int:
        return self.offset + self.size

    def parse(self):
        stream = ReadDataStream(BytesIO(self.body))
        if self.opcode == Opcode.MESSAGE:
            return Message.read(stream, len(self.body))
        cls = {
            Opcode.HEADER: Header, Opcode.FOOTER: Footer, Opcode.SCHEMA: Schema,
            Opcode.CHANNEL: Channel, Opcode.CHUNK: Chunk, Opcode.MESSAGE_INDEX: MessageIndex,
            Opcode.CHUNK_INDEX: ChunkIndex, Opcode.ATTACHMENT_INDEX: AttachmentIndex,
            Opcode.STATISTICS: Statistics, Opcode.METADATA: Metadata,
            Opcode.METADATA_INDEX: MetadataIndex, Opcode.SUMMARY_OFFSET: SummaryOffset,
            Opcode.DATA_END: DataEnd,
        }[self.opcode]
        return cls.read(stream)


def split_records(buf: bytes, start: int, end: int) -> list[Rec]:
    """The records in buf[start:end], which must tile it exactly."""
    out = []
    pos = start
    while pos < end:
        if pos + 9 > end:
            raise ValueError(f"offset {pos}: truncated record header")
        opcode = buf[pos]
        (length,) = struct.unpack_from("<Q", buf, pos + 1)
        if pos + 9 + length > end:
            raise ValueError(f"offset {pos}: record (opcode 0x{opcode:02x}) of {length} bytes "
                             f"runs past the end ({end})")
        out.append(Rec(pos, opcode, buf[pos + 9:pos + 9 + length]))
        pos += 9 + length
    return out


def opname(opcode: int) -> str:
    try:
        return Opcode(opcode).name
    except ValueError:
        return f"0x{opcode:02x}"


class Doctor:
    """Collects the problems of one file."""

    def __init__(self, path: Path):
        self.path = path
        self.problems: list[str] = []

    def fail(self, what: str) -> None:
        if len(self.problems) < 50:
            self.problems.append(what)
        elif len(self.problems) == 50:
            self.problems.append("(more problems not shown)")

    def check(self, ok: bool, what: str) -> bool:
        if not ok:
            self.fail(what)
        return ok

    def run(self) -> list[str]:
        try:
            self._run(self.path.read_bytes())
        except Exception as exc:  # noqa: BLE001 - a malformed file is a finding
            self.fail(f"cannot parse: {type(exc).__name__}: {exc}")
        try:
            self._stream_reader()
        except Exception as exc:  # noqa: BLE001
            self.fail(f"mcap StreamReader(validate_crcs=True): {type(exc).__name__}: {exc}")
        return self.problems

    # The whole file, linearly.
    def _run(self, buf: bytes) -> None:
        c = self.check
        if not (c(buf.startswith(MAGIC), "no leading magic") and c(buf.endswith(MAGIC), "no trailing magic")):
            return
        recs = split_records(buf, len(MAGIC), len(buf) - len(MAGIC))
        c(recs[0].opcode == Opcode.HEADER, f"first record is {opname(recs[0].opcode)}, not HEADER")
        c(recs[-1].opcode == Opcode.FOOTER, f"last record is {opname(recs[-1].opcode)}, not FOOTER")
        ends = [i for i, r in enumerate(recs) if r.opcode == Opcode.DATA_END]
        if not c(len(ends) == 1, f"{len(ends)} DATA_END records"):
            return
        data, summary_part, footer_rec = recs[:ends[0]], recs[ends[0] + 1:-1], recs[-1]
        data_end = recs[ends[0]]
        crc = data_end.parse().data_section_crc
        c(crc != 0, "DataEnd has no data section CRC (0)")
        want = zlib.crc32(buf[:data_end.offset])
        c(crc in (0, want), f"DataEnd data_section_crc {crc:08X}, computed {want:08X}")
        c(not any(r.opcode == Opcode.HEADER for r in recs[1:]), "a second HEADER record")
        found = self._data_section(buf, data)
        self._summary(buf, summary_part, footer_rec, found)

    def _data_section(self, buf: bytes, recs: list[Rec]) -> dict:
        c = self.check
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        counts: Counter = Counter()
        times: list[int] = []
        chunks = []  # (chunk rec, chunk, message index recs)
        attachments, metadata = [], []
        last_log_time = -1
        unordered = 0

        def define(rec, where: str) -> None:
            if isinstance(rec, Schema):
                c(rec.id != 0, f"{where}: schema id 0")
                old = schemas.setdefault(rec.id, rec)
                c(old == rec, f"{where}: schema {rec.id} redefined differently")
            else:
                c(rec.schema_id == 0 or rec.schema_id in schemas,
                  f"{where}: channel {rec.id} ({rec.topic}) uses schema {rec.schema_id}, not defined before")
                old = channels.setdefault(rec.id, rec)
                c(old == rec, f"{where}: channel {rec.id} redefined differently")

        def message(m: Message, where: str) -> None:
            nonlocal last_log_time, unordered
            c(m.channel_id in channels, f"{where}: message on channel {m.channel_id}, not defined before")
            counts[m.channel_id] += 1
            times.append(m.log_time)
            if m.log_time < last_log_time:
                unordered += 1
            last_log_time = m.log_time

        i = 0
        while i < len(recs):
            r = recs[i]
            where = f"offset {r.offset} ({opname(r.opcode)})"
            if r.opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                define(r.parse(), where)
            elif r.opcode == Opcode.MESSAGE:
                message(r.parse(), where)
            elif r.opcode == Opcode.CHUNK:
                chunk = r.parse()
                j = i + 1
                while j < len(recs) and recs[j].opcode == Opcode.MESSAGE_INDEX:
                    j += 1
                indexes = recs[i + 1:j]
                inner = self._chunk(r, chunk, indexes, where)
                for rec in inner:
                    if isinstance(rec, (Schema, Channel)):
                        define(rec, f"{where}, inside")
                    elif isinstance(rec, Message):
                        message(rec, f"{where}, inside")
                chunks.append((r, chunk, indexes))
                i = j
                continue
            elif r.opcode == Opcode.MESSAGE_INDEX:
                self.fail(f"{where}: MESSAGE_INDEX not after a chunk")
            elif r.opcode == Opcode.ATTACHMENT:
                attachments.append((r, self._attachment(r, where)))
            elif r.opcode == Opcode.METADATA:
                metadata.append((r, r.parse()))
            elif r.opcode in (Opcode.FOOTER, Opcode.DATA_END) or r.opcode in SUMMARY_OPCODES - {Opcode.SCHEMA, Opcode.CHANNEL}:
                self.fail(f"{where}: in the data section")
            i += 1
        c(unordered == 0, f"{unordered} messages have a log time below their predecessor's (file order)")
        return {"schemas": schemas, "channels": channels, "counts": counts, "times": times,
                "chunks": chunks, "attachments": attachments, "metadata": metadata}

    def _chunk(self, r: Rec, chunk: Chunk, indexes: list[Rec], where: str) -> list:
        c = self.check
        c(chunk.compression in ("", "zstd", "lz4"), f"{where}: compression {chunk.compression!r}")
        if chunk.compression == "zstd":
            raw = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "":
            raw = chunk.data
        else:
            import lz4.frame
            raw = lz4.frame.decompress(chunk.data)
        c(len(raw) == chunk.uncompressed_size,
          f"{where}: uncompressed_size {chunk.uncompressed_size}, found {len(raw)}")
        crc = zlib.crc32(raw)
        c(chunk.uncompressed_crc != 0, f"{where}: no chunk CRC (0)")
        c(chunk.uncompressed_crc in (0, crc), f"{where}: uncompressed_crc {chunk.uncompressed_crc:08X}, computed {crc:08X}")
        inner = split_records(raw, 0, len(raw))
        parsed = []
        by_channel: dict[int, list[tuple[int, int]]] = defaultdict(list)
        at_offset: dict[int, Message] = {}
        for ir in inner:
            if ir.opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE):
                rec = ir.parse()
                parsed.append(rec)
                if isinstance(rec, Message):
                    by_channel[rec.channel_id].append((rec.log_time, ir.offset))
                    at_offset[ir.offset] = rec
            else:
                self.fail(f"{where}: a {opname(ir.opcode)} record inside a chunk")
        log_times = [t for entries in by_channel.values() for t, _ in entries]
        if log_times:
            c((chunk.message_start_time, chunk.message_end_time) == (min(log_times), max(log_times)),
              f"{where}: chunk times {chunk.message_start_time}..{chunk.message_end_time}, "
              f"messages {min(log_times)}..{max(log_times)}")
        indexed: dict[int, list[tuple[int, int]]] = {}
        for ix in indexes:
            mi = ix.parse()
            c(mi.channel_id not in indexed, f"{where}: two message indexes for channel {mi.channel_id}")
            indexed[mi.channel_id] = list(mi.records)
            for log_time, off in mi.records:
                m = at_offset.get(off)
                if not c(m is not None, f"{where}: message index of channel {mi.channel_id} points at "
                                        f"offset {off}, where no message record starts"):
                    continue
                c(m.channel_id == mi.channel_id and m.log_time == log_time,
                  f"{where}: index entry ({log_time}, {off}) of channel {mi.channel_id} points at a message "
                  f"of channel {m.channel_id} at {m.log_time}")
        for ch, entries in by_channel.items():
            c(sorted(indexed.get(ch, [])) == sorted(entries),
              f"{where}: the message index of channel {ch} ({len(indexed.get(ch, []))} entries) differs "
              f"from the chunk's {len(entries)} messages of that channel")
        for ch in indexed.keys() - by_channel.keys():
            c(not indexed[ch], f"{where}: message index for channel {ch}, which has no message in the chunk")
        return parsed

    def _attachment(self, r: Rec, where: str) -> dict:
        b = r.body
        log_time, create_time = struct.unpack_from("<QQ", b, 0)
        pos = 16
        fields = []
        for _ in range(2):
            (n,) = struct.unpack_from("<I", b, pos)
            fields.append(b[pos + 4:pos + 4 + n].decode())
            pos += 4 + n
        (size,) = struct.unpack_from("<Q", b, pos)
        pos += 8 + size
        (crc,) = struct.unpack_from("<I", b, pos)
        self.check(pos + 4 == len(b), f"{where}: {len(b) - pos - 4} bytes after the attachment CRC")
        want = zlib.crc32(b[:pos])
        self.check(crc in (0, want), f"{where}: attachment CRC {crc:08X}, computed {want:08X}")
        return {"log_time": log_time, "create_time": create_time, "name": fields[0],
                "media_type": fields[1], "data_size": size}

    def _summary(self, buf: bytes, recs: list[Rec], footer_rec: Rec, found: dict) -> None:
        c = self.check
        footer = footer_rec.parse()
        offsets = [r for r in recs if r.opcode == Opcode.SUMMARY_OFFSET]
        summary = [r for r in recs if r.opcode != Opcode.SUMMARY_OFFSET]
        c(recs == summary + offsets, "SUMMARY_OFFSET records are not all after the summary records")
        c(footer.summary_start == (summary[0].offset if summary else 0),
          f"footer summary_start {footer.summary_start}, summary starts at {summary[0].offset if summary else 0}")
        c(footer.summary_offset_start == (offsets[0].offset if offsets else 0),
          f"footer summary_offset_start {footer.summary_offset_start}, "
          f"summary offsets start at {offsets[0].offset if offsets else 0}")
        if footer.summary_start:
            want = zlib.crc32(buf[footer.summary_start:footer_rec.offset + 9 + 16])
            c(footer.summary_crc != 0, "footer has no summary CRC (0)")
            c(footer.summary_crc in (0, want), f"footer summary_crc {footer.summary_crc:08X}, computed {want:08X}")
        for r in summary:
            c(r.opcode in SUMMARY_OPCODES, f"offset {r.offset}: {opname(r.opcode)} in the summary section")

        # Groups by opcode, and the summary offsets that point at them.
        groups = []
        for r in summary:
            if groups and groups[-1][0] == r.opcode:
                groups[-1][2] = r.end
            else:
                groups.append([r.opcode, r.offset, r.end])
        ops = [g[0] for g in groups]
        c(len(ops) == len(set(ops)), f"summary records not grouped by opcode: {[opname(o) for o in ops]}")
        want_offsets = sorted((g[0], g[1], g[2] - g[1]) for g in groups)
        got_offsets = sorted((so.group_opcode, so.group_start, so.group_length) for so in (r.parse() for r in offsets))
        c(got_offsets == want_offsets, f"summary offsets {got_offsets}, groups {want_offsets}")

        parsed = defaultdict(list)
        for r in summary:
            parsed[r.opcode].append((r, r.parse()))
        schemas = {s.id: s for _, s in parsed[Opcode.SCHEMA]}
        channels = {ch.id: ch for _, ch in parsed[Opcode.CHANNEL]}
        for kind, got, want in (("schema", schemas, found["schemas"]), ("channel", channels, found["channels"])):
            differ = sorted(k for k in got.keys() | want.keys() if got.get(k) != want.get(k))
            c(not differ, f"summary {kind}s {differ} are missing or differ from the data section's")
        for ch in channels.values():
            c(ch.schema_id == 0 or ch.schema_id in schemas, f"summary channel {ch.id}: schema {ch.schema_id} missing")

        # Chunk indexes.
        cis = [ci for _, ci in parsed[Opcode.CHUNK_INDEX]]
        chunks = found["chunks"]
        c(len(cis) == len(chunks), f"{len(cis)} chunk indexes for {len(chunks)} chunks")
        by_offset = {r.offset: (r, ch, ix) for r, ch, ix in chunks}
        for ci in cis:
            where = f"chunk index -> {ci.chunk_start_offset}"
            hit = by_offset.get(ci.chunk_start_offset)
            if not c(hit is not None, f"{where}: no chunk record starts there"):
                continue
            r, chunk, indexes = hit
            c(ci.chunk_length == r.size, f"{where}: chunk_length {ci.chunk_length}, record is {r.size}")
            mi_offsets = {ix.parse().channel_id: ix.offset for ix in indexes}
            c(dict(ci.message_index_offsets) == mi_offsets,
              f"{where}: message_index_offsets {dict(ci.message_index_offsets)}, found {mi_offsets}")
            mi_length = (indexes[-1].end - r.end) if indexes else 0
            c(ci.message_index_length == mi_length, f"{where}: message_index_length {ci.message_index_length}, found {mi_length}")
            for field, want in (("compression", chunk.compression), ("compressed_size", len(chunk.data)),
                                ("uncompressed_size", chunk.uncompressed_size),
                                ("message_start_time", chunk.message_start_time),
                                ("message_end_time", chunk.message_end_time)):
                c(getattr(ci, field) == want, f"{where}: {field} {getattr(ci, field)!r}, chunk has {want!r}")

        # Attachment and metadata indexes.
        ais = [ai for _, ai in parsed[Opcode.ATTACHMENT_INDEX]]
        c(len(ais) == len(found["attachments"]), f"{len(ais)} attachment indexes for {len(found['attachments'])} attachments")
        att = {r.offset: (r, a) for r, a in found["attachments"]}
        for ai in ais:
            hit = att.get(ai.offset)
            if not c(hit is not None, f"attachment index -> {ai.offset}: no attachment starts there"):
                continue
            r, a = hit
            got = {"length": ai.length, **{k: getattr(ai, k) for k in a}}
            c(got == {"length": r.size, **a}, f"attachment index {got} vs record {a} ({r.size} bytes)")
        mis = [mi for _, mi in parsed[Opcode.METADATA_INDEX]]
        c(len(mis) == len(found["metadata"]), f"{len(mis)} metadata indexes for {len(found['metadata'])} metadata records")
        meta = {r.offset: (r, m) for r, m in found["metadata"]}
        for mi in mis:
            hit = meta.get(mi.offset)
            if c(hit is not None, f"metadata index -> {mi.offset}: no metadata record starts there"):
                c((mi.length, mi.name) == (hit[0].size, hit[1].name),
                  f"metadata index ({mi.length}, {mi.name!r}) vs record ({hit[0].size}, {hit[1].name!r})")

        # Statistics against the linear read.
        stats = [s for _, s in parsed[Opcode.STATISTICS]]
        if not c(len(stats) == 1, f"{len(stats)} statistics records"):
            return
        s = stats[0]
        times = found["times"]
        want = {
            "message_count": len(times),
            "schema_count": len(found["schemas"]),
            "channel_count": len(found["channels"]),
            "attachment_count": len(found["attachments"]),
            "metadata_count": len(found["metadata"]),
            "chunk_count": len(chunks),
            "message_start_time": min(times) if times else 0,
            "message_end_time": max(times) if times else 0,
        }
        got = {k: getattr(s, k) for k in want}
        c(got == want, f"statistics {got}, linear read {want}")
        counts = {ch: n for ch, n in s.channel_message_counts.items() if n}
        c(counts == dict(found["counts"]), f"statistics channel_message_counts {counts}, linear read {dict(found['counts'])}")
        self.message_count = len(times)

    def _stream_reader(self) -> None:
        with open(self.path, "rb") as f:
            n = sum(1 for r in StreamReader(f, validate_crcs=True).records if isinstance(r, Message))
        if hasattr(self, "message_count"):
            self.check(n == self.message_count, f"StreamReader read {n} messages, the byte-level read {self.message_count}")


def main() -> int:
    paths = [Path(p) for p in sys.argv[1:]]
    if not paths:
        print(__doc__, file=sys.stderr)
        return 2
    bad = 0
    for p in paths:
        problems = Doctor(p).run()
        for what in problems:
            print(f"{p}: {what}")
        print(f"{p}: {'FAILED' if problems else 'ok'}")
        bad += bool(problems)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())

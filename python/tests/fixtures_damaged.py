"""Damaged inputs for test_errors.py (owned by the core API's tests): the
constructions of ``analysis/tests/broken_inputs.rs`` ported to Python, and
the runner that puts each through pumalab's calls in a child interpreter.

Builders (each writes into a directory and returns ``[(name, path)]``):
a short ``proj1`` recording rewritten with 32 KiB zstd chunks (as the Rust
table's fixture) cut at every record boundary, inside every record header
and in the middle of every record body; a zero-length file; wrong magic; a
directory of other things; a flipped byte in a zstd chunk and in an
uncompressed chunk (CRC); a flipped byte in the schema text; a duplicate
channel id; a channel whose schema is missing; the header record's opcode
and length overwritten; garbage; ROS 1 bags cut short, without their index
and with a corrupt bz2 chunk; ``.db3`` files that are no database, cut
short, with orphan rows and with a short blob.

``python fixtures_damaged.py INPUTS.json`` (the runner) runs ``info``,
``read`` (also ``strict=True``), ``messages``, ``batches`` and ``analyze``
on each input and prints one JSON outcome per call: what was returned or
raised, the warnings and the result's ``.warnings``. It exits 0 unless the
interpreter dies (a crash is the parent's failure to see).
"""

from __future__ import annotations

import io
import json
import os
import shutil
import sqlite3
import struct
import sys
import warnings
from pathlib import Path
from typing import Any, Dict, List, Tuple

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END, OP_FOOTER = 1, 3, 4, 5, 6, 15, 2
CHUNK_BYTES = 32 << 10

Inputs = List[Tuple[str, Path]]


# ---------------------------------------------------------------------------
# MCAP


def records(b: bytes) -> List[Tuple[int, int, int]]:
    """``(offset, opcode, total length)`` of each record after the magic."""
    out = []
    pos = 8
    while pos + 9 <= len(b) - 8:
        opcode = b[pos]
        (n,) = struct.unpack_from("<Q", b, pos + 1)
        out.append((pos, opcode, 9 + n))
        pos += 9 + n
        if opcode == OP_FOOTER:
            break
    return out


def rewrite(src: Path, chunk_size: int = CHUNK_BYTES, compression: str = "zstd", chunked: bool = True,
            crcs: bool = True) -> bytes:
    """``src``'s metadata, attachments and messages written again by Python
    ``mcap`` (chunk size, compression, chunking and CRCs as asked)."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    comp = {"zstd": CompressionType.ZSTD, "none": CompressionType.NONE}[compression]
    out = io.BytesIO()
    w = Writer(out, chunk_size=chunk_size, compression=comp, use_chunking=chunked, enable_crcs=crcs)
    w.start(profile="ros2", library="fixtures_damaged.py")
    with open(src, "rb") as f:
        r = make_reader(f)
        for m in r.iter_metadata():
            w.add_metadata(m.name, dict(m.metadata))
        for a in r.iter_attachments():
            w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        schemas: Dict[int, int] = {}
        channels: Dict[int, int] = {}
        for schema, channel, msg in r.iter_messages(log_time_order=True):
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = w.register_channel(channel.topic, channel.message_encoding,
                                                          schemas[schema.id], dict(channel.metadata))
            w.add_message(channels[channel.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
    w.finish()
    return out.getvalue()


def _chunk_middle(b: bytes, k: int) -> Tuple[int, int]:
    chunks = [r for r in records(b) if r[1] == OP_CHUNK]
    off, _, n = chunks[min(k, len(chunks) - 1)]
    return off, off + n - n // 3


def truncations(base: bytes, d: Path, most: int = 60) -> Inputs:
    """``base`` cut at record boundaries, inside record headers and in the
    middle of record bodies: every such cut up to the end of the second
    chunk (where a reader first has channels and data), then an even
    sample of the rest (``most`` cuts in all)."""
    cuts = {4, 8, len(base)}
    recs = records(base)
    for off, _, n in recs:
        cuts.update([off + 4, off + 9 + (n - 9) // 2, off + n])
    chunk_ends = [off + n for off, op, n in recs if op == OP_CHUNK]
    early_end = chunk_ends[1] if len(chunk_ends) > 1 else len(base)
    early = sorted(c for c in cuts if c <= early_end)
    rest = sorted(c for c in cuts if c > early_end)
    room = max(1, most - len(early))
    step = max(1, len(rest) // room)
    chosen = early + rest[::step] + [len(base) - 1, len(base)]
    out = []
    for cut in sorted(set(c for c in chosen if c <= len(base))):
        p = d / f"cut-{cut}.mcap"
        p.write_bytes(base[:cut])
        out.append((f"cut-{cut}", p))
    return out


def _channel_records(b: bytes) -> List[Tuple[int, int, bytes]]:
    """``(body offset, id, topic)`` of top-level channel records."""
    out = []
    for off, op, _ in records(b):
        if op == OP_CHANNEL:
            body = off + 9
            (cid,) = struct.unpack_from("<H", b, body)
            (n,) = struct.unpack_from("<I", b, body + 4)
            out.append((body, cid, b[body + 8:body + 8 + n]))
    return out


def mcap_cases(src: Path, d: Path) -> Dict[str, Inputs]:
    """Every MCAP case, by name; ``src`` is a short real recording."""
    base = rewrite(src)
    cases: Dict[str, Inputs] = {}

    def one(name: str, data: bytes, file: str) -> Inputs:
        p = d / file
        p.write_bytes(data)
        return [(name, p)]

    td = d / "cuts"
    td.mkdir()
    cases["truncated"] = truncations(base, td)
    cases["empty"] = one("empty", b"", "empty.mcap")
    bad = bytearray(base)
    bad[4] ^= 0x01
    cases["wrong magic"] = one("wrong-magic", bytes(bad), "magic.mcap")
    cases["garbage"] = one("garbage", os.urandom(1) * 0 + b"this is not a log at all\n" * 40, "garbage.mcap")
    notes = d / "notes"
    notes.mkdir()
    (notes / "README.txt").write_text("not a bag")
    cases["directory of other things"] = [("notes-dir", notes)]
    z = bytearray(base)
    _, at = _chunk_middle(base, 3)
    z[at] ^= 0x10
    cases["flipped byte in a zstd chunk"] = one("zstd-flip", bytes(z), "zstd_flip.mcap")
    plain = bytearray(rewrite(src, compression="none"))
    _, at = _chunk_middle(bytes(plain), 3)
    plain[at] ^= 0x10
    cases["flipped byte in an uncompressed chunk"] = one("crc", bytes(plain), "crc.mcap")
    nocrc = bytearray(rewrite(src, compression="none", crcs=False))
    k = bytes(nocrc).find(b"\nfloat64[] positions")
    assert k > 0
    nocrc = bytearray(bytes(nocrc).replace(b"\nfloat64[] positions", b"\nFloat64[] positions"))
    cases["flipped byte in a schema"] = one("schema-flip", bytes(nocrc), "schema.mcap")
    unchunked = rewrite(src, compression="none", chunked=False, crcs=False)
    chans = _channel_records(unchunked)
    ids = {t: i for _, i, t in chans}
    actual, reference = ids[b"/joint_actual"], ids[b"/joint_reference"]
    dup = bytearray(unchunked)
    for body, cid, _ in chans:
        if cid == reference:
            dup[body:body + 2] = struct.pack("<H", actual)
    for off, op, _ in records(unchunked):
        if op == OP_MESSAGE and struct.unpack_from("<H", unchunked, off + 9)[0] == reference:
            dup[off + 9:off + 11] = struct.pack("<H", actual)
    cases["duplicate channel id"] = one("dup-channel", bytes(dup), "dup.mcap")
    miss = bytearray(unchunked)
    for body, cid, _ in chans:
        if cid == actual:
            miss[body + 2:body + 4] = struct.pack("<H", 99)
    cases["missing schema"] = one("missing-schema", bytes(miss), "noschema.mcap")
    hdr = []
    for name, data in [("header-indexed", base), ("header-unchunked", unchunked)]:
        h = bytearray(data)
        assert h[8] == OP_HEADER
        h[8:17] = b"\xff" * 9
        hdr += one(name, bytes(h), f"{name}.mcap")
    cases["header overwritten"] = hdr
    return cases


# ---------------------------------------------------------------------------
# ROS 1 and sqlite3


def ros1_cases(ros1_bag: Path, d: Path) -> Inputs:
    """A real ROS 1 bag (uncompressed chunks) cut short at many places,
    without its index, and rewritten with a corrupt bz2 chunk."""
    b = ros1_bag.read_bytes()
    out: Inputs = []
    for frac in (0.0005, 0.002, 0.01, 0.2, 0.5, 0.9, 0.999):
        cut = max(1, int(len(b) * frac))
        p = d / f"ros1-cut-{cut}.bag"
        p.write_bytes(b[:cut])
        out.append((f"ros1-cut-{cut}", p))
    at = b.index(b"index_pos=") + len(b"index_pos=")
    (index_pos,) = struct.unpack_from("<Q", b, at)
    un = bytearray(b[:index_pos])
    un[at:at + 8] = struct.pack("<Q", 0)
    p = d / "ros1-unindexed.bag"
    p.write_bytes(bytes(un))
    out.append(("ros1-unindexed", p))
    # bz2 chunks, one byte pair flipped in the middle of the first chunk.
    from rosbags.rosbag1 import Reader, Writer

    bz = d / "ros1-bz2.bag"
    with Reader(ros1_bag) as r:
        w = Writer(bz)
        w.set_compression(Writer.CompressionFormat.BZ2)
        w.chunk_threshold = 64 << 10
        conns = {}
        with w:
            for c in r.connections:
                conns[c.id] = w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
            for c, t, raw in r.messages():
                w.write(conns[c.id], t, raw)
    with Reader(bz) as r:
        chunks = sorted(c.pos for c in r.chunk_infos)
    data = bytearray(bz.read_bytes())
    mid = (chunks[0] + chunks[1]) // 2 if len(chunks) > 1 else chunks[0] + 200
    data[mid] ^= 0x5A
    data[mid + 1] ^= 0xA5
    p = d / "ros1-bz2-rot.bag"
    p.write_bytes(bytes(data))
    out.append(("ros1-bz2-rot", p))
    bad = d / "ros1-garbage.bag"
    bad.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 300)
    out.append(("ros1-header-zeros", bad))
    return out


def db3_cases(db3: Path, d: Path) -> Inputs:
    out: Inputs = []
    g = d / "garbage.db3"
    g.write_bytes(b"this is no database, whatever its name says\n")
    out.append(("db3-garbage", g))
    data = db3.read_bytes()
    for frac in (0.3, 0.7):
        p = d / f"cut-{frac}.db3"
        p.write_bytes(data[:int(len(data) * frac)])
        out.append((f"db3-cut-{frac}", p))
    rows = d / "bad_rows.db3"
    shutil.copy(db3, rows)
    c = sqlite3.connect(rows)
    c.executescript(
        """
        INSERT INTO messages (topic_id, timestamp, data) VALUES (999, 1700000000000000001, x'00010000');
        CREATE TABLE m2(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, data BLOB);
        INSERT INTO m2 SELECT * FROM messages;
        INSERT INTO m2 (topic_id, timestamp, data) VALUES (1, NULL, x'00010000');
        DROP TABLE messages;
        ALTER TABLE m2 RENAME TO messages;
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
        """
    )
    c.commit()
    c.close()
    out.append(("db3-bad-rows", rows))
    short = d / "short_blob.db3"
    shutil.copy(db3, short)
    c = sqlite3.connect(short)
    c.execute(
        "UPDATE messages SET data = substr(data, 1, 12) WHERE id = (SELECT m.id FROM messages m JOIN topics t "
        "ON t.id = m.topic_id WHERE t.name = '/joint_states' ORDER BY m.timestamp LIMIT 1 OFFSET 100)"
    )
    c.commit()
    c.close()
    out.append(("db3-short-blob", short))
    return out


# ---------------------------------------------------------------------------
# The runner (in a child interpreter)


def _outcome(call: str, f: Any) -> Dict[str, Any]:
    import pumalab

    o: Dict[str, Any] = {"call": call}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            r = f()
            o["ok"] = True
            o["partial"] = getattr(r, "partial", r.get("partial") if isinstance(r, dict) else None)
            o["result_warnings"] = list(getattr(r, "warnings", []) or [])
            if isinstance(r, dict) and call == "analyze":
                o["result_warnings"] = list(r.get("warnings", []))
            o["rows"] = getattr(r, "rows", None)
        except (KeyboardInterrupt, SystemExit):
            raise
        except BaseException as e:  # noqa: B902 (a PanicException is a BaseException)
            o["ok"] = False
            o["error"] = type(e).__name__
            o["mro"] = [c.__name__ for c in type(e).__mro__]
            o["is_pumalab"] = isinstance(e, pumalab.Error)
            o["msg"] = str(e)
    o["warnings"] = [{"category": w.category.__name__, "message": str(w.message)} for w in caught]
    return o


class _Done:
    """An exhausted iterator's status (``partial``, ``warnings``, ``rows``)."""

    def __init__(self, it: Any, rows: int):
        self.partial = it.partial
        self.warnings = it.warnings
        self.rows = rows


def run(path: str) -> List[Dict[str, Any]]:
    import pumalab

    def drain(it: Any) -> _Done:
        rows = 0
        for x in it:
            rows += getattr(x, "num_rows", 1)
        return _Done(it, rows)

    def read(strict: bool = False) -> Any:
        t = pumalab.read(path, strict=strict)
        t.rows = sum(v.num_rows for v in t.values())  # type: ignore[attr-defined]
        return t

    out = [
        _outcome("info", lambda: pumalab.info(path)),
        _outcome("read", read),
        _outcome("read_strict", lambda: read(True)),
        _outcome("messages", lambda: drain(pumalab.messages(path))),
        _outcome("batches", lambda: drain(pumalab.batches(path, "/joint_states", batch_rows=500))),
        _outcome("analyze", lambda: pumalab.analyze(path)),
    ]
    for o in out:
        o["path"] = path
    return out


def main() -> None:
    paths = json.loads(Path(sys.argv[1]).read_text())
    results = [o for p in paths for o in run(p)]
    json.dump(results, sys.stdout)


if __name__ == "__main__":
    main()

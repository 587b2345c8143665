#!/usr/bin/env python3
"""Independent checks of puma-analyze's ingest with Python's mcap readers
(for analysis/tests/ingest.rs).

    ingest_check.py compare-cat INPUT CAT_NDJSON [--topic T]... [--start NS] [--end NS] [--limit N]
    ingest_check.py validate FILE

compare-cat: decodes INPUT (an .mcap file or a bag directory, splits in
metadata.yaml order) with mcap-ros2-support, in log-time order per file,
applies the same filter as `puma-analyze cat` (start inclusive, end
exclusive, ns), and compares every line of CAT_NDJSON with it exactly: key
order, integers, and floats bit for bit (both sides are re-serialized by
Python after json.loads, which rounds correctly; NaN and infinities are the
strings "NaN", "Infinity", "-Infinity", uint8[] are lists). Prints
{"compared": N}; exits 1 and prints the first differences otherwise.

validate: reads FILE with mcap's SeekingReader and NonSeekingReader, both
validating CRCs, through every message; prints the counts as JSON.

Needs: pip install mcap mcap-ros2-support pyyaml
"""

import argparse
import json
import math
import sys
from pathlib import Path

import yaml
from mcap.reader import NonSeekingReader, SeekingReader, make_reader
from mcap_ros2.decoder import DecoderFactory


def to_json(v):
    if v is None or isinstance(v, (bool, str)):
        return v
    if isinstance(v, int):
        return v
    if isinstance(v, float):
        if math.isnan(v):
            return "NaN"
        if math.isinf(v):
            return "Infinity" if v > 0 else "-Infinity"
        return v
    if isinstance(v, (bytes, bytearray, memoryview)):
        return list(bytes(v))
    if isinstance(v, (list, tuple)):
        return [to_json(x) for x in v]
    slots = getattr(v, "__slots__", None)
    if slots is not None:
        return {k: to_json(getattr(v, k)) for k in slots}
    raise TypeError(f"cannot convert {type(v)}")


def files_of(path):
    p = Path(path)
    if p.is_file():
        return [p]
    meta = p / "metadata.yaml"
    if meta.exists():
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return [p / f for f in info["relative_file_paths"]]
    return sorted(p.glob("*.mcap"))


def canon(obj):
    return json.dumps(obj, ensure_ascii=False, allow_nan=False)


def compare_cat(args):
    expected = []
    topics = set(args.topic or [])
    for f in files_of(args.input):
        with open(f, "rb") as fh:
            reader = make_reader(fh, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
                if topics and channel.topic not in topics:
                    continue
                if args.start is not None and message.log_time < args.start:
                    continue
                if args.end is not None and message.log_time >= args.end:
                    continue
                expected.append(
                    {
                        "log_time": message.log_time,
                        "topic": channel.topic,
                        "type": schema.name if schema else None,
                        "message": to_json(decoded),
                    }
                )
    if args.limit is not None:
        expected = expected[: args.limit]
    got = [json.loads(line) for line in Path(args.cat).read_text(encoding="utf-8").splitlines() if line]
    diffs = []
    if len(got) != len(expected):
        diffs.append(f"line count: cat {len(got)}, mcap_ros2 {len(expected)}")
    for i, (g, e) in enumerate(zip(got, expected)):
        if canon(g) != canon(e):
            diffs.append(f"line {i + 1}:\n  cat:       {canon(g)[:400]}\n  mcap_ros2: {canon(e)[:400]}")
        if len(diffs) > 5:
            break
    if diffs:
        print("\n".join(diffs), file=sys.stderr)
        sys.exit(1)
    print(json.dumps({"compared": len(got)}))


def validate(args):
    with open(args.file, "rb") as fh:
        r = SeekingReader(fh, validate_crcs=True)
        summary = r.get_summary()
        n = sum(1 for _ in r.iter_messages(log_time_order=True))
    with open(args.file, "rb") as fh:
        r2 = NonSeekingReader(fh, validate_crcs=True)
        n2 = sum(1 for _ in r2.iter_messages())
    stats = summary.statistics if summary else None
    print(
        json.dumps(
            {
                "messages": n,
                "messages_linear": n2,
                "summary_messages": stats.message_count if stats else None,
                "channels": len(summary.channels) if summary else None,
                "chunks": len(summary.chunk_indexes) if summary else None,
                "attachments": len(summary.attachment_indexes) if summary else None,
                "metadata": len(summary.metadata_indexes) if summary else None,
            }
        )
    )


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("compare-cat")
    c.add_argument("input")
    c.add_argument("cat")
    c.add_argument("--topic", action="append")
    c.add_argument("--start", type=int)
    c.add_argument("--end", type=int)
    c.add_argument("--limit", type=int)
    v = sub.add_parser("validate")
    v.add_argument("file")
    args = ap.parse_args()
    if args.cmd == "compare-cat":
        compare_cat(args)
    else:
        validate(args)


if __name__ == "__main__":
    main()

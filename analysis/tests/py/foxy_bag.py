#!/usr/bin/env python3
"""rosbags' reading of a Dashing-to-Foxy rosbag2 bag (types named `pkg/Type`,
metadata.yaml version 4), the reference of analysis/tests/rosbag2_layouts.rs.

Usage: foxy_bag.py BAG CAT_NDJSON MSG_FILE...

Reads BAG with rosbags' Reader, deserializes every message with the Jazzy
type store plus each MSG_FILE (`.../<pkg>/msg/<Type>.msg`), and compares
with `puma-analyze cat`'s NDJSON line by line: topic, log time, the type as
the bag spells it, every field. Prints {"compared": N} or exits 1 naming
the differences.

Needs: pip install rosbags numpy
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


def full_name(name):
    """`pkg/Type` as `pkg/msg/Type` (how rosbags' type store keys it)."""
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else name


def to_json(v):
    if v is None or isinstance(v, (bool, str, int)):
        return v
    if isinstance(v, float):
        if math.isnan(v):
            return "NaN"
        if math.isinf(v):
            return "Infinity" if v > 0 else "-Infinity"
        return v
    if isinstance(v, np.ndarray):
        return [to_json(x) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [to_json(x) for x in v]
    fields = getattr(v, "__dataclass_fields__", None)
    if fields is not None:
        return {k: to_json(getattr(v, k)) for k in fields if k != "__msgtype__"}
    raise TypeError(f"cannot convert {type(v)}")


def canon(obj):
    return json.dumps(obj, ensure_ascii=False, allow_nan=False, sort_keys=True)


def main():
    bag, cat, msg_files = sys.argv[1], sys.argv[2], sys.argv[3:]
    ts = get_typestore(Stores.ROS2_JAZZY)
    for f in msg_files:
        p = Path(f)
        ts.register(get_types_from_msg(p.read_text(), f"{p.parent.parent.name}/msg/{p.stem}"))
    expected = []
    with Reader(bag) as r:
        for c, t, data in r.messages():
            msg = ts.deserialize_cdr(data, full_name(c.msgtype))
            expected.append({"log_time": t, "topic": c.topic, "type": c.msgtype, "message": to_json(msg)})
    got = [json.loads(x) for x in Path(cat).read_text(encoding="utf-8").splitlines() if x]
    diffs = []
    if len(got) != len(expected):
        diffs.append(f"line count: cat {len(got)}, rosbags {len(expected)}")
    for i, (g, e) in enumerate(zip(got, expected)):
        if canon(g) != canon(e):
            diffs.append(f"line {i + 1}:\n  cat:     {canon(g)[:400]}\n  rosbags: {canon(e)[:400]}")
        if len(diffs) > 5:
            break
    if diffs:
        print("\n".join(diffs), file=sys.stderr)
        sys.exit(1)
    print(json.dumps({"compared": len(got)}))


if __name__ == "__main__":
    main()

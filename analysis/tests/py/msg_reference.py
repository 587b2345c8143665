"""What rosidl's and rosbags' .msg parsers make of each definition text.

Reads a JSON array of `.msg` texts (one message each) on stdin; prints a
JSON array with one object per text:

    {"rosidl": R, "rosbags": R}

where R is {"ok": false, "error": "..."} or {"ok": true, "constants":
[[name, type, value]], "fields": [[name, type, default]]} (rosbags keeps no
defaults: null). Types are spelled as rosidl prints them (`int32[3]`,
`string<=5[<=2]`, `time`; rosbags' names in full, `builtin_interfaces/msg/Time`).
Values are tagged so that JSON keeps them exact: {"bool": b}, {"int": "17"},
{"float": repr}, {"str": s}, {"array": [...]}.

rosidl: `rosidl_adapter.parser.parse_message_string` (ros-jazzy-rosidl-adapter),
the parser ROS 2's build runs on every .msg file. rosbags:
`rosbags.typesys.get_types_from_msg`. Used by analysis/tests/msg_grammar.rs.
"""

import contextlib
import io
import json
import sys

from rosbags.typesys import get_types_from_msg
from rosidl_adapter.parser import parse_message_string


def tag(v):
    if isinstance(v, bool):
        return {"bool": v}
    if isinstance(v, int):
        return {"int": str(v)}
    if isinstance(v, float):
        return {"float": repr(v)}
    if isinstance(v, str):
        return {"str": v}
    if isinstance(v, list):
        return {"array": [tag(x) for x in v]}
    raise TypeError(f"value {v!r}")


def rosidl(text):
    try:
        # rosidl prints the line it fails on to stderr before raising.
        with contextlib.redirect_stderr(io.StringIO()):
            m = parse_message_string("pkg", "T", text)
    except Exception as e:  # every refusal, whatever its class
        return {"ok": False, "error": f"{type(e).__name__}: {e}"}
    return {
        "ok": True,
        "constants": [[c.name, c.type, tag(c.value)] for c in m.constants],
        "fields": [
            [f.name, str(f.type), None if f.default_value is None else tag(f.default_value)]
            for f in m.fields
        ],
    }


def rosbags_type(desc):
    kind, rest = desc
    kind = int(kind)
    if kind == 1:  # BASE: (name, string bound)
        name, bound = rest
        return f"{name}<={bound}" if bound else name
    if kind == 2:  # NAME
        return rest
    inner, n = rest
    if kind == 3:  # ARRAY
        return f"{rosbags_type(inner)}[{n}]"
    return f"{rosbags_type(inner)}[<={n}]" if n else f"{rosbags_type(inner)}[]"


def rosbags(text):
    try:
        consts, fields = get_types_from_msg(text, "pkg/msg/T")["pkg/msg/T"]
    except Exception as e:
        return {"ok": False, "error": f"{type(e).__name__}: {e}"}
    return {
        "ok": True,
        "constants": [[c[0], c[1], tag(c[2])] for c in consts],
        "fields": [[f[0], rosbags_type(f[1]), None] for f in fields],
    }


def main():
    texts = json.load(sys.stdin)
    json.dump([{"rosidl": rosidl(t), "rosbags": rosbags(t)} for t in texts], sys.stdout)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Check pumalab's ROS 2 schema texts and CDR bytes against Python readers.

What it checks, in a directory written by the Rust test
`ros2::tests::dump_msgdefs_for_python_check` (PUMALAB_DUMP_MSGDEFS=<dir>):

- <dir>/<pkg>__msg__<Type>.msg: each schema text equals, byte for byte,
  rosbags' `generate_msgdef(type, ros_version=2)` for ROS 2 Jazzy.
- <dir>/fixtures/: the Rust normalizer's output for test-only definitions
  (constants, defaults, arrays, relative names) equals what rosbags makes
  of the same sources.
- <dir>/cdr/<case>.cdr + .json: each encoded message deserializes with
  rosbags (`deserialize_cdr`) and with mcap_ros2 (from pumalab's own schema
  text) to the field values in the JSON, and rosbags re-serializes it to
  the same bytes.

Usage:
    python3 tests/interop/check_msgdefs.py DIR   # check a dump
    python3 tests/interop/check_msgdefs.py       # run the Rust dump into a
                                                 # temp dir, then check it

Needs: pip install rosbags mcap mcap-ros2-support
Exit status: 0 all match, 1 a mismatch (type/case and first difference
printed), 2 usage or setup error.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

try:
    from mcap_ros2._dynamic import generate_dynamic
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
except ImportError as exc:  # pragma: no cover - setup problem
    print(f"missing Python package ({exc}); pip install rosbags mcap mcap-ros2-support",
          file=sys.stderr)
    sys.exit(2)

REPO = Path(__file__).resolve().parents[2]


def type_of(path: Path) -> str:
    """'sensor_msgs__msg__JointState.msg' -> 'sensor_msgs/msg/JointState'."""
    return path.stem.replace("__", "/")


def first_difference(expected: str, got: str) -> str:
    """Line number and both versions of the first line that differs."""
    exp_lines = expected.splitlines(keepends=True)
    got_lines = got.splitlines(keepends=True)
    for i in range(max(len(exp_lines), len(got_lines))):
        e = exp_lines[i] if i < len(exp_lines) else "<end of text>"
        g = got_lines[i] if i < len(got_lines) else "<end of text>"
        if e != g:
            return f"line {i + 1}:\n  rosbags: {e!r}\n  pumalab: {g!r}"
    return "texts differ in a way splitlines() hides (line endings?)"


def check_texts(label: str, expected_by_type: dict[str, str], files: list[Path]) -> list[str]:
    """Compare each file's text with the expected text of its type."""
    failures = []
    for path in files:
        typename = type_of(path)
        got = path.read_text(encoding="utf-8")
        if typename not in expected_by_type:
            failures.append(f"{label} {typename}: rosbags has no such type")
            continue
        expected = expected_by_type[typename]
        if got != expected:
            failures.append(f"{label} {typename}: {first_difference(expected, got)}")
    return failures


def check_schemas(dump: Path) -> tuple[list[str], int]:
    files = sorted(dump.glob("*.msg"))
    if not files:
        return [f"no schema texts (*.msg) in {dump}"], 0
    ts = get_typestore(Stores.ROS2_JAZZY)
    expected = {}
    for path in files:
        typename = type_of(path)
        if typename in ts.fielddefs:
            expected[typename] = ts.generate_msgdef(typename, ros_version=2)[0]
    return check_texts("schema", expected, files), len(files)


def check_fixtures(dump: Path) -> tuple[list[str], int]:
    srcs = sorted((dump / "fixtures").glob("*.src"))
    files = sorted((dump / "fixtures").glob("*.msg"))
    if not srcs or not files:
        return [f"no normalizer fixtures in {dump / 'fixtures'}"], 0
    ts = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for src in srcs:
        types.update(get_types_from_msg(src.read_text(encoding="utf-8"), type_of(src)))
    ts.register(types)
    expected = {type_of(p): ts.generate_msgdef(type_of(p), ros_version=2)[0] for p in files}
    return check_texts("fixture", expected, files), len(files)


def compare(path: str, expected, got) -> str | None:
    """First place where a decoded value differs from the expected JSON."""
    if isinstance(expected, dict):
        for key, value in expected.items():
            if not hasattr(got, key):
                return f"{path}.{key}: missing in decoded message"
            diff = compare(f"{path}.{key}", value, getattr(got, key))
            if diff:
                return diff
        return None
    if isinstance(expected, list):
        got_list = got.tolist() if hasattr(got, "tolist") else list(got)
        if len(got_list) != len(expected):
            return f"{path}: length {len(got_list)}, expected {len(expected)}"
        for i, (e, g) in enumerate(zip(expected, got_list)):
            diff = compare(f"{path}[{i}]", e, g)
            if diff:
                return diff
        return None
    if isinstance(expected, float) or isinstance(got, float):
        same = float(got) == float(expected) and (
            math.copysign(1.0, float(got)) == math.copysign(1.0, float(expected)))
        return None if same else f"{path}: {got!r}, expected {expected!r}"
    return None if got == expected else f"{path}: {got!r}, expected {expected!r}"


def check_cdr(dump: Path) -> tuple[list[str], int]:
    cases = sorted((dump / "cdr").glob("*.json"))
    if not cases:
        return [f"no CDR cases in {dump / 'cdr'}"], 0
    ts = get_typestore(Stores.ROS2_JAZZY)
    failures = []
    for case in cases:
        spec = json.loads(case.read_text(encoding="utf-8"))
        typename, value = spec["type"], spec["value"]
        data = case.with_suffix(".cdr").read_bytes()
        label = f"cdr {case.stem} ({typename})"
        try:
            msg = ts.deserialize_cdr(data, typename)
        except Exception as exc:  # noqa: BLE001 - report any decoder failure
            failures.append(f"{label}: rosbags cannot deserialize: {exc}")
            continue
        diff = compare("msg", value, msg)
        if diff:
            failures.append(f"{label}: rosbags decoded {diff}")
        again = ts.serialize_cdr(msg, typename)
        if bytes(again) != data:
            at = next((i for i, (a, b) in enumerate(zip(again, data)) if a != b),
                      min(len(again), len(data)))
            failures.append(f"{label}: rosbags re-serializes differently from byte {at} "
                            f"(rosbags {len(again)} bytes, pumalab {len(data)})")
        schema_file = dump / f"{typename.replace('/', '__')}.msg"
        try:
            decoders = generate_dynamic(typename, schema_file.read_text(encoding="utf-8"))
            decoded = decoders[typename](data)
        except Exception as exc:  # noqa: BLE001 - report any decoder failure
            failures.append(f"{label}: mcap_ros2 cannot decode with pumalab's schema: {exc}")
            continue
        diff = compare("msg", value, decoded)
        if diff:
            failures.append(f"{label}: mcap_ros2 decoded {diff}")
    return failures, len(cases)


def dump_from_rust(dump: Path) -> None:
    """Run the Rust dump test so that it writes into `dump`."""
    env = dict(os.environ, PUMALAB_DUMP_MSGDEFS=str(dump))
    cmd = ["cargo", "test", "-p", "pumalab", "--lib", "--",
           "ros2::tests::dump_msgdefs_for_python_check", "--exact"]
    result = subprocess.run(cmd, cwd=REPO, env=env, check=False)
    if result.returncode != 0:
        print(f"{' '.join(cmd)} failed with exit code {result.returncode}", file=sys.stderr)
        sys.exit(2)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", nargs="?", type=Path,
                        help="dump directory (default: run the Rust dump into a temp dir)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="pumalab-msgdefs-") as tmp:
        dump = args.dir
        if dump is None:
            dump = Path(tmp)
            dump_from_rust(dump)
        if not dump.is_dir():
            print(f"{dump}: not a directory", file=sys.stderr)
            return 2
        failures = []
        counts = {}
        for name, check in (("schema texts", check_schemas),
                            ("normalizer fixtures", check_fixtures),
                            ("CDR cases", check_cdr)):
            found, counts[name] = check(dump)
            failures += found
    for failure in failures:
        print(f"MISMATCH {failure}")
    summary = ", ".join(f"{n} {name}" for name, n in counts.items())
    print(f"checked {summary}: {'FAILED' if failures else 'all match rosbags/mcap_ros2 (ROS 2 Jazzy)'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

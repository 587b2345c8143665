#!/usr/bin/env python3
"""Check the URDF that puma-record writes on /robot_description with an
independent parser, yourdfpy.

For every RECORDING.mcap (read with mcap + mcap-ros2-support, CRCs checked):

1. /robot_description is one std_msgs/msg/String, at the recording's first
   log time, on a channel offered transient local and reliable; yourdfpy
   loads it and `validate()` passes; its actuated joints are the names in
   /joint_states, its links the frames of /tf.
2. At every /tf message, yourdfpy's forward kinematics at the /joint_states
   positions of the same log time gives every recorded transform
   (parent -> child), to 1e-9.
3. With `--frames FRAMES.json` (written by tests/interop.rs from
   `pumalab::kinematics::link_frames`: {model name: [{"q": [..], "frames":
   {link: 4x4}}]}), yourdfpy's pose of every link in base_link at each of
   those configurations equals pumalab's, to 1e-9, for the recording's
   robot.

Usage: check_urdf.py RECORDING.mcap... [--frames FRAMES.json]
Needs: pip install -r .ci/requirements.txt
Exit status: 0 all pass, 1 a check failed (each failure printed), 2 usage
or setup error.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
from pathlib import Path

try:
    import numpy as np
    import yourdfpy
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
except ImportError as exc:  # pragma: no cover - setup problem
    print(f"missing Python package ({exc}); pip install -r .ci/requirements.txt", file=sys.stderr)
    sys.exit(2)

TOL = 1e-9


def quat_matrix(t) -> np.ndarray:
    """4x4 of a geometry_msgs/Transform."""
    x, y, z, w = t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w
    m = np.eye(4)
    m[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m[:3, 3] = [t.translation.x, t.translation.y, t.translation.z]
    return m


class Report:
    def __init__(self) -> None:
        self.failures: list[str] = []

    def check(self, ok: bool, what) -> bool:
        if not ok:
            self.failures.append(what() if callable(what) else what)
        return ok


def check_recording(path: Path, frames: dict | None, rep: Report) -> str:
    ck = lambda ok, what: rep.check(ok, lambda: f"{path.name}: {what() if callable(what) else what}")
    desc, first_time, qos = [], None, ""
    joint_states: dict[int, tuple[list[str], list[float]]] = {}
    tfs = []
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            if first_time is None:
                first_time = message.log_time
            if channel.topic == "/robot_description":
                desc.append((schema.name, message.log_time, decoded.data))
                qos = channel.metadata.get("offered_qos_profiles", "")
            elif channel.topic == "/joint_states":
                joint_states[message.log_time] = (list(decoded.name), list(decoded.position))
            elif channel.topic == "/tf":
                tfs.append((message.log_time, decoded))
    if not ck(len(desc) == 1, f"{len(desc)} /robot_description messages"):
        return "no URDF"
    schema_name, log_time, text = desc[0]
    ck(schema_name == "std_msgs/msg/String", f"/robot_description type {schema_name}")
    ck(log_time == first_time, f"/robot_description at {log_time}, the recording starts at {first_time}")
    qos_lines = {line.strip().lstrip("- ").strip() for line in qos.splitlines()}
    ck({"durability: 1", "reliability: 1"} <= qos_lines, f"/robot_description QoS {qos!r}")

    robot = yourdfpy.URDF.load(io.BytesIO(text.encode("utf-8")), build_scene_graph=True, load_meshes=False)
    ck(robot.validate(), lambda: f"yourdfpy validate() fails: {robot.errors}")
    names = next(iter(joint_states.values()))[0] if joint_states else []
    ck(list(robot.actuated_joint_names) == names,
       f"URDF joints {robot.actuated_joint_names}, /joint_states names {names}")

    worst, n_tf = 0.0, 0
    for t, tf in tfs:
        if not ck(t in joint_states, f"/tf at {t} without /joint_states"):
            continue
        jn, q = joint_states[t]
        robot.update_cfg(dict(zip(jn, map(float, q))))
        for tr in tf.transforms:
            parent, child = tr.header.frame_id, tr.child_frame_id
            if not ck(child in robot.link_map and parent in robot.link_map, f"/tf {parent} -> {child} not in the URDF"):
                continue
            got = robot.get_transform(frame_to=child, frame_from=parent)
            d = float(np.max(np.abs(got - quat_matrix(tr.transform))))
            worst = max(worst, d)
            ck(d < TOL, lambda: f"t = {t}: {parent} -> {child}: yourdfpy FK differs from /tf by {d:.3g}")
        n_tf += 1
    ck(n_tf > 10, f"only {n_tf} /tf messages compared")

    n_random = 0
    if frames is not None:
        cases = frames.get(robot.robot.name)
        if ck(cases, f"no configurations for robot {robot.robot.name!r} in --frames"):
            for k, case in enumerate(cases):
                robot.update_cfg(dict(zip(robot.actuated_joint_names, map(float, case["q"]))))
                for link, want in case["frames"].items():
                    got = robot.get_transform(frame_to=link, frame_from="base_link")
                    d = float(np.max(np.abs(got - np.array(want))))
                    worst = max(worst, d)
                    ck(d < TOL, lambda: f"#{k} q = {case['q']}: {link}: yourdfpy FK differs from pumalab's by {d:.3g}")
                n_random += 1
    return f"{n_tf} /tf messages and {n_random} random configurations, worst difference {worst:.3g}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recordings", nargs="+", type=Path)
    ap.add_argument("--frames", type=Path, help="pumalab's link frames at random configurations (JSON)")
    args = ap.parse_args()
    frames = json.loads(args.frames.read_text(encoding="utf-8")) if args.frames else None
    rep = Report()
    ok = 0
    for path in args.recordings:
        before = len(rep.failures)
        try:
            note = check_recording(path, frames, rep)
        except Exception as exc:  # a reader or parser error is a failure of that file
            rep.failures.append(f"{path.name}: {type(exc).__name__}: {exc}")
            note = "error"
        good = len(rep.failures) == before
        ok += good
        print(f"{path.name}: {'ok' if good else 'FAILED'} ({note})")
    for f in rep.failures[:50]:
        print(f"FAIL {f}")
    print(f"checked {len(args.recordings)} recordings: {ok} ok")
    return 0 if ok == len(args.recordings) else 1


if __name__ == "__main__":
    sys.exit(main())

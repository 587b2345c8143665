#!/usr/bin/env python3
"""rosbag2 sqlite3 bags written and read by Python rosbags, the independent
reference of puma-analyze's sqlite3 reader (analysis/tests/sqlite.rs).

    sqlite_bags.py make OUTDIR
    sqlite_bags.py read BAG [--topic T]... [--start NS] [--end NS]
    sqlite_bags.py compare-cat BAG CAT_NDJSON [--msgdef TYPE=FILE]...
    sqlite_bags.py joints OUTDIR N
    sqlite_bags.py schema-texts TYPE...

make: writes with rosbags' Writer (storage plugin sqlite3) seeded random
JointState, control_msgs JointTrajectoryControllerState, PoseStamped,
tf2_msgs/TFMessage and String messages, some sharing a timestamp:
OUTDIR/v9 and OUTDIR/v8 (bag versions 9 and 8: rosbags writes the Iron
tables, `message_definitions`, `schema`, `metadata`, for both); OUTDIR/humble
(a copy of v9 whose `message_definitions`, `schema` and `metadata` tables
are dropped with sqlite3, metadata.yaml version 5: what Humble writes);
OUTDIR/split (two .db3 splits listed in one metadata.yaml); OUTDIR/custom
(Humble-style, a type `my_pkg/msg/Thing` of no bundled package) with its
definition in OUTDIR/custom_msgs/my_pkg/msg/Thing.msg; OUTDIR/wal (v9's
database switched to WAL mode). Prints a JSON manifest.

read: every message as rosbags' Reader gives it (topic, timestamp, data as
hex), in its order, filtered (start inclusive, end exclusive, ns), as JSON.

compare-cat: deserializes every message of BAG with rosbags and compares it
with `puma-analyze cat`'s NDJSON line by line (topic, log time, type, every
field; floats bit for bit after json round-trips, NaN/inf as strings,
uint8 arrays as lists). Prints {"compared": N} or exits 1 with differences.

joints: the same N 1 kHz JointState + controller-state messages written as
OUTDIR/joints_db3 (sqlite3) and OUTDIR/joints_mcap (mcap).

schema-texts: rosbags' generate_msgdef(TYPE, ros_version=2) text of each
TYPE, as a JSON object.

Needs: pip install rosbags numpy pyyaml
"""

import argparse
import json
import math
import random
import shutil
import sqlite3
import sys
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import Reader, Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_cdr  # noqa: E402  (control_msgs' JointTrajectoryControllerState text)
from ingest_fixtures import make as make_common  # noqa: E402

TS = get_typestore(Stores.ROS2_JAZZY)
JTC = "control_msgs/msg/JointTrajectoryControllerState"
TS.register(get_types_from_msg(gen_cdr.JTC_STATE, JTC))
THING = "my_pkg/msg/Thing"
THING_MSG = "# A type only --msg-path defines.\nstd_msgs/Header header\nint32[] counts\nstring label\nVec v\n"
VEC_MSG = "float64 x\nfloat32 y\n"
TS.register(get_types_from_msg(VEC_MSG, "my_pkg/msg/Vec"))
TS.register(get_types_from_msg(THING_MSG, THING))
T = TS.types
T0 = 1_700_000_000_000_000_000

TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/controller_state": JTC,
    "/pose": "geometry_msgs/msg/PoseStamped",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/chatter": "std_msgs/msg/String",
}


def point(rng, n):
    return T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.array([rng.uniform(-3, 3) for _ in range(n)]),
        velocities=np.array([rng.uniform(-1, 1) for _ in range(n)]),
        accelerations=np.array([], dtype=np.float64),
        effort=np.array([], dtype=np.float64),
        time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=rng.randint(0, 999_999_999)),
    )


def make(topic, rng, t_ns):
    if topic in ("/joint_states", "/pose", "/chatter"):
        return make_common(topic, rng, t_ns)
    hdr = T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=t_ns // 10**9, nanosec=t_ns % 10**9), frame_id="base"
    )
    if topic == "/controller_state":
        mp = T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"]
        empty = mp(transforms=[], velocities=[], accelerations=[],
                   time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
        return T[JTC](header=hdr, joint_names=["j1", "j2", "j3"], reference=point(rng, 3), feedback=point(rng, 3),
                      error=point(rng, 3), output=point(rng, 0), multi_dof_joint_names=[],
                      multi_dof_reference=empty, multi_dof_feedback=empty, multi_dof_error=empty,
                      multi_dof_output=empty)
    if topic == "/tf":
        g = T
        tr = g["geometry_msgs/msg/TransformStamped"](
            header=hdr, child_frame_id="link1",
            transform=g["geometry_msgs/msg/Transform"](
                translation=g["geometry_msgs/msg/Vector3"](x=rng.random(), y=0.5, z=-1.0),
                rotation=g["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=rng.random(), w=1.0)))
        return g["tf2_msgs/msg/TFMessage"](transforms=[tr] * rng.randint(0, 3))
    if topic == "/thing":
        return T[THING](header=hdr, counts=np.array([rng.randint(-5, 5) for _ in range(rng.randint(0, 4))], dtype=np.int32),
                        label=rng.choice(["a", "μ", ""]), v=T["my_pkg/msg/Vec"](x=rng.random(), y=float(np.float32(0.25))))
    raise KeyError(topic)


def write_bag(path, seed, n, start, version=9, topics=None, plugin=StoragePlugin.SQLITE3):
    rng = random.Random(seed)
    topics = topics or TOPICS
    w = Writer(path, version=version, storage_plugin=plugin)
    t = start
    with w:
        conns = {tp: w.add_connection(tp, ty, typestore=TS) for tp, ty in topics.items()}
        for i in range(n):
            if i % 9 != 4:  # every ninth message shares the previous one's timestamp
                t += rng.randint(1, 2_000_000)
            tp = rng.choice(list(topics))
            w.write(conns[tp], t, TS.serialize_cdr(make(tp, rng, t), topics[tp]))
    return {"start": start, "end": t}


def db_of(bag):
    return next(Path(bag).glob("*.db3"))


def make_all(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    man = {}
    man["v9"] = write_bag(out / "v9", 1, 400, T0, 9)
    man["v8"] = write_bag(out / "v8", 2, 200, T0, 8)
    shutil.copytree(out / "v9", out / "humble")
    humble(out / "humble")
    # Two splits: write two bags, move the second's database beside the first.
    write_bag(out / "split", 3, 150, T0, 9)
    write_bag(out / "split_b", 4, 120, T0 + 10**12, 9)
    shutil.move(str(db_of(out / "split_b")), str(out / "split" / "split_1.db3"))
    shutil.rmtree(out / "split_b")
    meta_path = out / "split" / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    info = meta["rosbag2_bagfile_information"]
    info["relative_file_paths"] = ["split.db3", "split_1.db3"]
    info["message_count"] = 270
    meta_path.write_text(yaml.safe_dump(meta))
    write_bag(out / "custom", 5, 60, T0, 9, topics={"/thing": THING, "/chatter": "std_msgs/msg/String"})
    humble(out / "custom")
    msgs = out / "custom_msgs" / "my_pkg" / "msg"
    msgs.mkdir(parents=True)
    (msgs / "Thing.msg").write_text(THING_MSG)
    (msgs / "Vec.msg").write_text(VEC_MSG)
    shutil.copytree(out / "v9", out / "wal")
    con = sqlite3.connect(db_of(out / "wal"))
    con.execute("PRAGMA journal_mode=WAL")
    con.close()
    print(json.dumps(man))


def humble(bag):
    con = sqlite3.connect(db_of(bag))
    for t in ("message_definitions", "schema", "metadata"):
        con.execute(f"DROP TABLE {t}")
    con.commit()
    con.execute("VACUUM")
    con.close()
    meta_path = Path(bag) / "metadata.yaml"
    meta = yaml.safe_load(meta_path.read_text())
    meta["rosbag2_bagfile_information"]["version"] = 5
    meta_path.write_text(yaml.safe_dump(meta))


def read(args):
    out = []
    with Reader(args.bag) as r:
        conns = [c for c in r.connections if not args.topic or c.topic in args.topic]
        for c, t, data in r.messages(connections=conns, start=args.start, stop=args.end):
            out.append([c.topic, t, bytes(data).hex()])
    print(json.dumps(out))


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
    return json.dumps(obj, ensure_ascii=False, allow_nan=False)


def compare_cat(args):
    expected = []
    with Reader(args.bag) as r:
        for c, t, data in r.messages():
            expected.append({"log_time": t, "topic": c.topic, "type": c.msgtype,
                             "message": to_json(TS.deserialize_cdr(data, c.msgtype))})
    got = [json.loads(x) for x in Path(args.cat).read_text(encoding="utf-8").splitlines() if x]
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


def joints(args):
    """N messages at 1 kHz of a 3-joint arm following a sine, state and controller state."""
    out = Path(args.out)
    n = args.n
    for name, plugin in (("joints_db3", StoragePlugin.SQLITE3), ("joints_mcap", StoragePlugin.MCAP)):
        w = Writer(out / name, version=9, storage_plugin=plugin)
        with w:
            js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=TS)
            cs = w.add_connection("/controller_state", JTC, typestore=TS)
            for i in range(n):
                t = T0 + i * 1_000_000
                q = [math.sin(i * 1e-3 * (k + 1)) for k in range(3)]
                hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9), frame_id="")
                msg = T["sensor_msgs/msg/JointState"](header=hdr, name=["j1", "j2", "j3"], position=np.array(q),
                                                      velocity=np.array([math.cos(i * 1e-3)] * 3), effort=np.array([0.0] * 3))
                w.write(js, t, TS.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
                if i % 10 == 0:
                    p = T["trajectory_msgs/msg/JointTrajectoryPoint"]
                    d = T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)
                    ref = p(positions=np.array([x + 0.01 for x in q]), velocities=np.array([0.0] * 3),
                            accelerations=np.array([], dtype=np.float64), effort=np.array([], dtype=np.float64), time_from_start=d)
                    fb = p(positions=np.array(q), velocities=np.array([0.0] * 3), accelerations=np.array([], dtype=np.float64),
                           effort=np.array([], dtype=np.float64), time_from_start=d)
                    mp = T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](transforms=[], velocities=[], accelerations=[], time_from_start=d)
                    m = T[JTC](header=hdr, joint_names=["j1", "j2", "j3"], reference=ref, feedback=fb, error=fb, output=fb,
                               multi_dof_joint_names=[], multi_dof_reference=mp, multi_dof_feedback=mp, multi_dof_error=mp, multi_dof_output=mp)
                    w.write(cs, t, TS.serialize_cdr(m, JTC))
    print(json.dumps({"messages": n + (n + 9) // 10}))


def schema_texts(args):
    print(json.dumps({t: TS.generate_msgdef(t, ros_version=2)[0] for t in args.types}))


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("make").add_argument("out")
    r = sub.add_parser("read")
    r.add_argument("bag")
    r.add_argument("--topic", action="append")
    r.add_argument("--start", type=int)
    r.add_argument("--end", type=int)
    c = sub.add_parser("compare-cat")
    c.add_argument("bag")
    c.add_argument("cat")
    j = sub.add_parser("joints")
    j.add_argument("out")
    j.add_argument("n", type=int)
    s = sub.add_parser("schema-texts")
    s.add_argument("types", nargs="*")
    args = ap.parse_args()
    if args.cmd == "make":
        make_all(args.out)
    elif args.cmd == "read":
        read(args)
    elif args.cmd == "compare-cat":
        compare_cat(args)
    elif args.cmd == "joints":
        joints(args)
    else:
        schema_texts(args)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Write one set of joint messages in every layout the Python `mcap`
writer (mcap 1.6.0, `mcap.writer.Writer`) can give it, for
analysis/tests/layouts.rs: the same messages must give the same `info`,
`cat` and `analyze` results whatever the layout.

    layouts.py OUTDIR

The messages (CDR and schemas from rosbags' Jazzy typestore), N samples
at RATE Hz from T0, log time = header stamp:

  /joint_states   sensor_msgs/msg/JointState, joints [j1, j2]:
                  q_j = A_j sin(w t), qdot_j = A_j w cos(w t)
  /joint_command  trajectory_msgs/msg/JointTrajectory, one point:
                  q_d_j = A_j sin(w (t + D)), qdot_d_j = A_j w cos(w (t + D))

with w = 2 pi F over a whole number of periods, so that the tracking error
e_j = 2 A_j sin(w D / 2) cos(w (t + D / 2)) has, over the N samples, an
RMS of exactly 2 A_j sin(w D / 2) / sqrt(2), a mean of 0 and (D = 2 / RATE:
t + D / 2 falls on a sample) a maximum |e| of exactly 2 A_j sin(w D / 2).

Layouts: every compression (none, lz4, zstd) with chunking, unchunked,
every IndexType flag on its own and none, statistics and summary offsets
on and off, schemas and channels repeated in the summary or not, chunks of
a few messages and of all of them, and the messages written in log-time
order, all of one topic first (either topic), in reverse and shuffled.
`inorder` (zstd, every index, the writer's defaults) is the canonical one.

Prints a JSON manifest on stdout: the parameters, the closed-form values
per joint, and per layout its file, options and write order.
"""

import itertools
import json
import math
import random
import sys
from pathlib import Path

import numpy as np
from mcap.writer import CompressionType, IndexType, Writer
from rosbags.typesys import Stores, get_typestore

RATE = 100.0
N = 400  # 4 s: two periods of F
F = 0.5
D = 2 / RATE
A = {"j1": 0.8, "j2": 0.3}
JOINTS = ["j1", "j2"]
T0 = 1_700_000_000_000_000_000
ACTUAL = "/joint_states"
REFERENCE = "/joint_command"

TS = get_typestore(Stores.ROS2_JAZZY)
JS = "sensor_msgs/msg/JointState"
JT = "trajectory_msgs/msg/JointTrajectory"


def messages():
    """(topic, log time, CDR) of every message, in log-time order (the
    actual before the reference at each tick)."""
    T = TS.types
    w = 2 * math.pi * F
    out = []
    for k in range(N):
        t = k / RATE
        ns = T0 + k * 10_000_000
        hdr = T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000),
            frame_id="base",
        )
        js = T[JS](
            header=hdr,
            name=JOINTS,
            position=np.array([A[j] * math.sin(w * t) for j in JOINTS]),
            velocity=np.array([A[j] * w * math.cos(w * t) for j in JOINTS]),
            effort=np.array([], dtype=np.float64),
        )
        td = t + D
        pt = T["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=np.array([A[j] * math.sin(w * td) for j in JOINTS]),
            velocities=np.array([A[j] * w * math.cos(w * td) for j in JOINTS]),
            accelerations=np.array([], dtype=np.float64),
            effort=np.array([], dtype=np.float64),
            time_from_start=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        )
        jt = T[JT](header=hdr, joint_names=JOINTS, points=[pt])
        out.append((ACTUAL, ns, bytes(TS.serialize_cdr(js, JS))))
        out.append((REFERENCE, ns, bytes(TS.serialize_cdr(jt, JT))))
    return out


def ordered(msgs, order):
    if order == "inorder":
        return list(msgs)
    if order == "reference_first":
        return [m for m in msgs if m[0] == REFERENCE] + [m for m in msgs if m[0] == ACTUAL]
    if order == "actual_first":
        return [m for m in msgs if m[0] == ACTUAL] + [m for m in msgs if m[0] == REFERENCE]
    if order == "reversed":
        return list(reversed(msgs))
    if order == "shuffled":
        out = list(msgs)
        random.Random(14).shuffle(out)
        return out
    raise ValueError(order)


COMPRESSION = {"none": CompressionType.NONE, "lz4": CompressionType.LZ4, "zstd": CompressionType.ZSTD}
INDEXES = {
    "all": IndexType.ALL,
    "none": IndexType.NONE,
    "chunk": IndexType.CHUNK,
    "message": IndexType.MESSAGE,
    "chunk+message": IndexType.CHUNK | IndexType.MESSAGE,
    "attachment+metadata": IndexType.ATTACHMENT | IndexType.METADATA,
}
ORDERS = ["inorder", "reference_first", "actual_first", "reversed", "shuffled"]
# A few messages per chunk (each message is about 100 bytes), some dozens,
# and all in one.
CHUNK_SIZES = {"tiny": 256, "small": 4096, "one": 1 << 20}


def layouts():
    """Name -> writer options and order. Every option value appears with
    every order where it matters; the rest is pairwise."""
    out = {}

    def add(order, compression="zstd", chunking=True, index="all", stats=True,
            offsets=True, schemas=True, channels=True, chunk="small"):
        name = "-".join([
            order,
            f"{compression}-{chunk}" if chunking else "unchunked",
            f"idx_{index}",
            *([] if stats else ["nostats"]),
            *([] if offsets else ["nooffsets"]),
            *([] if schemas else ["noschemas"]),
            *([] if channels else ["nochannels"]),
        ]).replace("+", "_")
        out[name] = dict(order=order, compression=compression, use_chunking=chunking,
                         index_types=index, use_statistics=stats,
                         use_summary_offsets=offsets, repeat_schemas=schemas,
                         repeat_channels=channels, chunk_size=CHUNK_SIZES[chunk])

    add("inorder", chunk="one")  # canonical: the writer's defaults
    for order, index in itertools.product(ORDERS, INDEXES):
        add(order, index=index)
        add(order, chunking=False, index=index)
    for order, compression, chunk in itertools.product(ORDERS, COMPRESSION, CHUNK_SIZES):
        add(order, compression=compression, chunk=chunk, index="none")
        add(order, compression=compression, chunk=chunk)
    for order, (stats, offsets, schemas, channels) in itertools.product(
            ORDERS, itertools.product([True, False], repeat=4)):
        add(order, index="none", stats=stats, offsets=offsets, schemas=schemas,
            channels=channels, chunk="tiny")
        add(order, chunking=False, stats=stats, offsets=offsets, schemas=schemas,
            channels=channels)
    return out


def write(path, msgs, opt):
    with open(path, "wb") as f:
        w = Writer(
            f,
            chunk_size=opt["chunk_size"],
            compression=COMPRESSION[opt["compression"]],
            index_types=INDEXES[opt["index_types"]],
            repeat_channels=opt["repeat_channels"],
            repeat_schemas=opt["repeat_schemas"],
            use_chunking=opt["use_chunking"],
            use_statistics=opt["use_statistics"],
            use_summary_offsets=opt["use_summary_offsets"],
        )
        w.start(profile="ros2", library="layouts.py")
        ids = {}
        for topic, typ in ((ACTUAL, JS), (REFERENCE, JT)):
            text, _ = TS.generate_msgdef(typ, ros_version=2)
            sid = w.register_schema(name=typ, encoding="ros2msg", data=text.encode())
            ids[topic] = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
        seq = {t: 0 for t in ids}
        for topic, ns, data in ordered(msgs, opt["order"]):
            seq[topic] += 1
            w.add_message(channel_id=ids[topic], log_time=ns, data=data, publish_time=ns,
                          sequence=seq[topic])
        w.finish()


def main(out):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    msgs = messages()
    w = 2 * math.pi * F
    amp = {j: 2 * A[j] * math.sin(w * D / 2) for j in JOINTS}
    manifest = {
        "rate": RATE, "n": N, "f": F, "d": D, "a": A, "t0": T0,
        "actual": ACTUAL, "reference": REFERENCE,
        "messages": len(msgs),
        "expected": {j: {"rms": amp[j] / math.sqrt(2), "max_abs": amp[j], "mean": 0.0,
                         "lag_s": D, "samples": N} for j in JOINTS},
        "canonical": "inorder-zstd-one-idx_all",
        "layouts": {},
    }
    for name, opt in layouts().items():
        path = out / f"{name}.mcap"
        write(path, msgs, opt)
        manifest["layouts"][name] = dict(opt, file=str(path))
    print(json.dumps(manifest, indent=1))


if __name__ == "__main__":
    main(sys.argv[1])

#!/usr/bin/env python3
"""rosbag2 bags with rosbag2's own compression, written by Python rosbags,
for puma-analyze's tests of it (analysis/tests/compressed.rs).

    compressed_bags.py make OUTDIR
    compressed_bags.py mcap-read FILE

make: the same seeded messages (50 std_msgs/String on /chatter, 300
JointState at 1 kHz on /joint_states, a control_msgs
JointTrajectoryControllerState every 10th ms on /controller_state) written
six times with rosbags' Writer (version 9): OUTDIR/{sqlite3,mcap}_{none,
file,message}: storage plugin sqlite3 or mcap, compression mode none, file
(each split one zstd stream, `NAME_0.db3.zstd`) or message (each message's
data one zstd frame), format zstd. Prints a JSON manifest: per bag its files
and message count.

mcap-read: every message of an MCAP file as Python `mcap`'s reader gives
it (topic, log time, data as hex), in log-time order, as JSON; the reader
checks the CRCs.

rosbags' Reader (sqlite_bags.py read / compare-cat) reads all six.

Needs: pip install rosbags mcap numpy
"""

import argparse
import json
import math
import random
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

sys.path.insert(0, str(Path(__file__).resolve().parent))
import gen_cdr  # noqa: E402  (control_msgs' JointTrajectoryControllerState text)

TS = get_typestore(Stores.ROS2_JAZZY)
JTC = "control_msgs/msg/JointTrajectoryControllerState"
TS.register(get_types_from_msg(gen_cdr.JTC_STATE, JTC))
T = TS.types
T0 = 1_700_000_000_000_000_000

MODES = {
    "none": CompressionMode.NONE,
    "file": CompressionMode.FILE,
    "message": CompressionMode.MESSAGE,
}
PLUGINS = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}


def messages():
    """(topic, type, log time ns, message) in write order, the same every call."""
    rng = random.Random(20)
    out = []
    for i in range(300):
        t = T0 + i * 1_000_000
        q = [math.sin(i * 1e-3 * (k + 1)) + rng.uniform(-1e-3, 1e-3) for k in range(3)]
        hdr = T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9), frame_id="")
        js = T["sensor_msgs/msg/JointState"](
            header=hdr, name=["j1", "j2", "j3"], position=np.array(q),
            velocity=np.array([math.cos(i * 1e-3 * (k + 1)) for k in range(3)]), effort=np.array([0.0] * 3))
        out.append(("/joint_states", "sensor_msgs/msg/JointState", t, js))
        if i % 10 == 0:
            p = T["trajectory_msgs/msg/JointTrajectoryPoint"]
            d = T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)
            empty = np.array([], dtype=np.float64)
            ref = p(positions=np.array([x + 0.01 for x in q]), velocities=np.array([0.0] * 3),
                    accelerations=empty, effort=empty, time_from_start=d)
            fb = p(positions=np.array(q), velocities=np.array([0.0] * 3), accelerations=empty,
                   effort=empty, time_from_start=d)
            mp = T["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
                transforms=[], velocities=[], accelerations=[], time_from_start=d)
            m = T[JTC](header=hdr, joint_names=["j1", "j2", "j3"], reference=ref, feedback=fb, error=fb,
                       output=fb, multi_dof_joint_names=[], multi_dof_reference=mp, multi_dof_feedback=mp,
                       multi_dof_error=mp, multi_dof_output=mp)
            out.append(("/controller_state", JTC, t + 1, m))
        if i % 6 == 0:
            text = f"message {i // 6}: " + "μ" * rng.randint(0, 9) + "x" * rng.randint(0, 200)
            out.append(("/chatter", "std_msgs/msg/String", t + 2, T["std_msgs/msg/String"](data=text)))
    return out


def write(path, plugin, mode):
    w = Writer(path, version=9, storage_plugin=PLUGINS[plugin])
    if mode != "none":
        w.set_compression(MODES[mode], CompressionFormat.ZSTD)
    conns = {}
    with w:
        for topic, ty, t, msg in messages():
            if topic not in conns:
                conns[topic] = w.add_connection(topic, ty, typestore=TS)
            w.write(conns[topic], t, TS.serialize_cdr(msg, ty))


def make(args):
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    man = {}
    for plugin in PLUGINS:
        for mode in MODES:
            bag = out / f"{plugin}_{mode}"
            write(bag, plugin, mode)
            man[bag.name] = {
                "files": sorted(p.name for p in bag.iterdir() if p.name != "metadata.yaml"),
                "messages": len(messages()),
            }
    print(json.dumps(man))


def mcap_read(args):
    from mcap.reader import make_reader

    out = []
    with open(args.file, "rb") as f:
        r = make_reader(f)
        for _schema, channel, message in r.iter_messages(log_time_order=True):
            out.append([channel.topic, message.log_time, bytes(message.data).hex()])
    print(json.dumps(out))


def main():
    ap = argparse.ArgumentParser()
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("make").add_argument("out")
    sub.add_parser("mcap-read").add_argument("file")
    args = ap.parse_args()
    {"make": make, "mcap-read": mcap_read}[args.cmd](args)


if __name__ == "__main__":
    main()

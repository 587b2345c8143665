#!/usr/bin/env python3
"""The same joint data in every format a ROS user holds, written by Python
rosbags: OUTDIR/joints.bag (ROS 1, lz4 chunks, Noetic types),
OUTDIR/joints_db3 (rosbag2 sqlite3) and OUTDIR/joints_mcap (rosbag2 MCAP),
both with Jazzy types. N messages at 1 kHz on /joint_states
(sensor_msgs JointState: three joints, position, velocity, effort) and
/joint_reference (trajectory_msgs JointTrajectory, one point: the desired
positions, velocities, accelerations, effort), with seeded tracking errors.
analysis/tests/formats.rs checks that `analyze` gives the same numbers on
all three and on their conversions.

Usage: same_joints.py OUTDIR N [--ros1-only]
(SAME_JOINTS_ROS1_COMPRESSION=none writes the ROS 1 bag uncompressed;
benches/formats_bench.py uses both.)
Needs: pip install rosbags numpy
"""
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Writer as Writer1
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
from rosbags.typesys import Stores, get_typestore

T0 = 1_700_000_000_000_000_000
NAMES = ["joint1", "joint2", "joint3"]


def samples(n):
    rng = np.random.default_rng(7)
    for i in range(n):
        t = i * 1e-3
        qd = [0.5 * math.sin(1.3 * t + k) for k in range(3)]
        vd = [0.65 * math.cos(1.3 * t + k) for k in range(3)]
        ad = [-0.845 * math.sin(1.3 * t + k) for k in range(3)]
        q = [x + 0.002 * math.sin(3 * t) + float(rng.normal(0, 1e-4)) for x in qd]
        v = [x + float(rng.normal(0, 1e-3)) for x in vd]
        tau = [float(2 * x) for x in ad]
        yield T0 + i * 1_000_000, q, v, tau, qd, vd, ad


def messages(ts, ros1):
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Duration = ts.types["builtin_interfaces/msg/Duration"]
    JointState = ts.types["sensor_msgs/msg/JointState"]
    JT = ts.types["trajectory_msgs/msg/JointTrajectory"]
    JTP = ts.types["trajectory_msgs/msg/JointTrajectoryPoint"]

    def header(stamp, seq):
        time = Time(sec=stamp // 1_000_000_000, nanosec=stamp % 1_000_000_000)
        if ros1:
            return Header(seq=seq, stamp=time, frame_id="")
        return Header(stamp=time, frame_id="")

    for seq, (stamp, q, v, tau, qd, vd, ad) in enumerate(samples(N)):
        js = JointState(
            header=header(stamp, seq),
            name=NAMES,
            position=np.array(q),
            velocity=np.array(v),
            effort=np.array(tau),
        )
        point = JTP(
            positions=np.array(qd),
            velocities=np.array(vd),
            accelerations=np.array(ad),
            effort=np.array([2 * a for a in ad]),
            time_from_start=Duration(sec=0, nanosec=0),
        )
        jt = JT(header=header(stamp, seq), joint_names=NAMES, points=[point])
        yield stamp, js, jt


def main():
    global N
    out = Path(sys.argv[1])
    N = int(sys.argv[2])
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    import os

    w = Writer1(out / "joints.bag")
    if os.environ.get("SAME_JOINTS_ROS1_COMPRESSION", "lz4") == "lz4":
        w.set_compression(Writer1.CompressionFormat.LZ4)
    with w:
        a = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts1)
        r = w.add_connection("/joint_reference", "trajectory_msgs/msg/JointTrajectory", typestore=ts1)
        for stamp, js, jt in messages(ts1, True):
            w.write(a, stamp, ts1.serialize_ros1(js, "sensor_msgs/msg/JointState"))
            w.write(r, stamp, ts1.serialize_ros1(jt, "trajectory_msgs/msg/JointTrajectory"))
    if "--ros1-only" in sys.argv[3:]:
        return
    ts2 = get_typestore(Stores.ROS2_JAZZY)
    for name, plugin in [("joints_db3", StoragePlugin.SQLITE3), ("joints_mcap", StoragePlugin.MCAP)]:
        with Writer2(out / name, version=9, storage_plugin=plugin) as w:
            a = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts2)
            r = w.add_connection("/joint_reference", "trajectory_msgs/msg/JointTrajectory", typestore=ts2)
            for stamp, js, jt in messages(ts2, False):
                w.write(a, stamp, ts2.serialize_cdr(js, "sensor_msgs/msg/JointState"))
                w.write(r, stamp, ts2.serialize_cdr(jt, "trajectory_msgs/msg/JointTrajectory"))


if __name__ == "__main__":
    main()

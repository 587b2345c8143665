#!/usr/bin/env python3
"""Writes a rosbag2 bag (MCAP storage) with Python rosbags whose three
joints follow a periodic reference, the case of issue 14 where analyze put
one joint's lag a whole period off:

  /command       trajectory_msgs/msg/JointTrajectory, one point, joints [j1, j2, j3]:
                 q_d_j = C_j + A_j sin(pi t)        (period 2 s)
  /joint_states  sensor_msgs/msg/JointState, the same joints:
                 q_j = C_j + A_j sin(pi (t - D))    (D = 0.02 s behind)

at RATE Hz for DURATION s. Usage: foreign_periodic.py OUT_DIR, prints the
parameters as JSON.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

RATE = 1000.0
DURATION = 10.0
W = math.pi
NAMES = ["j1", "j2", "j3"]
A = [0.5, 1.0, 0.2]
C = [0.0, 0.3, -1.0]
D = 0.02
T0 = 1_600_000_000_000_000_000


def main(out):
    ts = get_typestore(Stores.ROS2_JAZZY)
    JS = ts.types["sensor_msgs/msg/JointState"]
    JT = ts.types["trajectory_msgs/msg/JointTrajectory"]
    JTP = ts.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Dur = ts.types["builtin_interfaces/msg/Duration"]
    empty = np.array([], dtype=np.float64)
    with Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP) as wr:
        c_js = wr.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        c_cmd = wr.add_connection("/command", "trajectory_msgs/msg/JointTrajectory", typestore=ts)
        for k in range(int(DURATION * RATE) + 1):
            t = k / RATE
            ns = T0 + round(t * 1e9)
            hdr = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="")
            q = np.array([c + a * math.sin(W * (t - D)) for a, c in zip(A, C)])
            js = JS(header=hdr, name=NAMES, position=q, velocity=empty, effort=empty)
            wr.write(c_js, ns, ts.serialize_cdr(js, "sensor_msgs/msg/JointState"))
            q_d = np.array([c + a * math.sin(W * t) for a, c in zip(A, C)])
            pt = JTP(positions=q_d, velocities=empty, accelerations=empty, effort=empty,
                     time_from_start=Dur(sec=0, nanosec=0))
            jt = JT(header=hdr, joint_names=NAMES, points=[pt])
            wr.write(c_cmd, ns, ts.serialize_cdr(jt, "trajectory_msgs/msg/JointTrajectory"))
    print(json.dumps({"rate": RATE, "duration": DURATION, "period": 2 * math.pi / W,
                      "names": NAMES, "A": A, "C": C, "d": D}))


if __name__ == "__main__":
    main(sys.argv[1])

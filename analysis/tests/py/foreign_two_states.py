#!/usr/bin/env python3
"""Writes a rosbag2 bag (MCAP storage) with Python rosbags, as a robot whose
driver publishes two sensor_msgs/msg/JointState topics and no tool pose:

  /arm/state             the arm: q_j = A_j sin(w t), effort_j = T_j cos(w t)
  /arm/target            the reference: q_d_j = A_j sin(w t) + E_j (a constant
                         error E_j, so e_q = E_j exactly), no effort

at RATE Hz for DURATION s. Usage: foreign_two_states.py OUT_DIR; prints the
parameters as JSON.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

RATE = 200.0
DURATION = 4.0
F = 0.5
A = [0.6, 0.4, 0.2]
T = [30.0, 20.0, 5.0]
E = [0.004, -0.002, 0.001]
NAMES = ["shoulder", "elbow", "wrist"]
T0 = 1_650_000_000_000_000_000


def main(out):
    ts = get_typestore(Stores.ROS2_JAZZY)
    JS = ts.types["sensor_msgs/msg/JointState"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    w = 2 * math.pi * F
    n = int(DURATION * RATE) + 1
    empty = np.array([], dtype=np.float64)
    with Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP) as wr:
        c_a = wr.add_connection("/arm/state", "sensor_msgs/msg/JointState", typestore=ts)
        c_d = wr.add_connection("/arm/target", "sensor_msgs/msg/JointState", typestore=ts)
        for k in range(n):
            t = k / RATE
            ns = T0 + round(t * 1e9)
            hdr = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="")
            q = np.array([a * math.sin(w * t) for a in A])
            qd = np.array([a * w * math.cos(w * t) for a in A])
            eff = np.array([tt * math.cos(w * t) for tt in T])
            wr.write(c_a, ns, ts.serialize_cdr(JS(header=hdr, name=NAMES, position=q, velocity=qd, effort=eff), "sensor_msgs/msg/JointState"))
            ref = JS(header=hdr, name=NAMES, position=q + np.array(E), velocity=qd, effort=empty)
            wr.write(c_d, ns, ts.serialize_cdr(ref, "sensor_msgs/msg/JointState"))
    print(json.dumps({"rate": RATE, "duration": DURATION, "A": A, "T": T, "E": E, "names": NAMES}))


if __name__ == "__main__":
    main(sys.argv[1])

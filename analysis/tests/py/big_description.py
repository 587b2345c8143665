#!/usr/bin/env python3
"""A ROS 1 bag with an oversize /robot_description, for
analysis/tests/description_size.rs (rosbags' rosbag1 Writer).

Usage: big_description.py OUT.bag DESCRIPTION_BYTES

Writes 100 sensor_msgs/JointState messages at 100 Hz (joints j1..j3) and,
first, one std_msgs/String on /robot_description whose text is
DESCRIPTION_BYTES bytes long.

Needs: pip install rosbags numpy
"""

import sys

import numpy as np
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types
T0 = 1_700_000_000_000_000_000
JS = "sensor_msgs/msg/JointState"
STR = "std_msgs/msg/String"


def main():
    out, size = sys.argv[1], int(sys.argv[2])
    with Writer(out) as w:
        d = w.add_connection("/robot_description", STR, typestore=TS)
        c = w.add_connection("/joint_states", JS, typestore=TS)
        w.write(d, T0, TS.serialize_ros1(T[STR](data="<" + "x" * (size - 1)), STR))
        for i in range(100):
            t = T0 + i * 10_000_000
            q = np.sin(np.arange(3) + i * 1e-2)
            hdr = T["std_msgs/msg/Header"](
                seq=i, stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9), frame_id=""
            )
            msg = T[JS](header=hdr, name=["j1", "j2", "j3"], position=q, velocity=np.cos(q), effort=np.zeros(3))
            w.write(c, t, TS.serialize_ros1(msg, JS))


if __name__ == "__main__":
    main()

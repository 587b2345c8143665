#!/usr/bin/env python3
"""The speed baseline of puma-analyze's ROS 1 reader: a 20-minute, 1 kHz
sensor_msgs/JointState bag (1.2 M messages, six joints), written with
Python rosbags, and the time rosbags' Reader.messages() takes over every
message of it.

    ros1_bench.py write OUT.bag [none|lz4] [SECONDS]
    ros1_bench.py read BAG

`read` prints messages, seconds and messages per second. The Rust side is
the ignored test `raw_read_speed` of analysis/tests/ros1.rs.

Needs: pip install rosbags numpy
"""

import sys
import time

import numpy as np
from rosbags.rosbag1 import Reader, Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types
T0 = 1_700_000_000_000_000_000
JS = 'sensor_msgs/msg/JointState'


def write(path, compression, seconds):
    w = Writer(path)
    if compression == 'lz4':
        w.set_compression(Writer.CompressionFormat.LZ4)
    names = [f'joint_{i + 1}' for i in range(6)]
    with w:
        c = w.add_connection('/joint_states', JS, typestore=TS)
        for i in range(seconds * 1000):
            t = T0 + i * 1_000_000
            q = np.sin(np.arange(6) + i * 1e-3)
            msg = T[JS](
                header=T['std_msgs/msg/Header'](
                    seq=i,
                    stamp=T['builtin_interfaces/msg/Time'](sec=t // 10**9, nanosec=t % 10**9),
                    frame_id='base_link',
                ),
                name=names,
                position=q,
                velocity=np.cos(q),
                effort=np.zeros(6),
            )
            w.write(c, t, TS.serialize_ros1(msg, JS))


def read(path):
    t = time.perf_counter()
    n = 0
    size = 0
    with Reader(path) as r:
        for _, _, raw in r.messages():
            n += 1
            size += len(raw)
    s = time.perf_counter() - t
    print(f'{n} messages ({size} bytes) in {s:.3f} s: {n / s / 1e6:.3f} M msg/s')


def main():
    if sys.argv[1] == 'write':
        seconds = int(sys.argv[4]) if len(sys.argv) > 4 else 1200
        write(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else 'none', seconds)
    else:
        read(sys.argv[2])


if __name__ == '__main__':
    main()

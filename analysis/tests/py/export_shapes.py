#!/usr/bin/env python3
"""Writes a rosbag2 bag (MCAP storage) with Python rosbags whose messages
change shape, for the test that `export`'s fast CDR path gives the tables
of the generic path:

  /js     sensor_msgs/msg/JointState, 70 000 messages (more than one batch):
          joint names that change (2, 3 and, after the first batch, 4 joints:
          a column that is dropped), a duplicated name, empty velocities,
          NaN and infinities
  /img    sensor_msgs/msg/Image: byte blobs of varying length
  /str    std_msgs/msg/String: varying, non-ASCII text; every 10th message
          cut short (not decodable)
  /multi  std_msgs/msg/Int32MultiArray: nested labels, varying length
  /flag   std_msgs/msg/Bool
  /tf     tf2_msgs/msg/TFMessage: 0 to 3 transforms
  /bad    std_msgs/msg/Float64: every message cut short (no table)

Usage: export_shapes.py OUT_DIR
"""
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

T0 = 1_650_000_000_000_000_000


def main(out):
    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]

    def hdr(ns, frame=""):
        return Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id=frame)

    def ser(msg, name):
        return ts.serialize_cdr(msg, name)

    with Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP) as wr:
        conns = {}
        for topic, ty in [
            ("/js", "sensor_msgs/msg/JointState"),
            ("/img", "sensor_msgs/msg/Image"),
            ("/str", "std_msgs/msg/String"),
            ("/multi", "std_msgs/msg/Int32MultiArray"),
            ("/flag", "std_msgs/msg/Bool"),
            ("/tf", "tf2_msgs/msg/TFMessage"),
            ("/bad", "std_msgs/msg/Float64"),
        ]:
            conns[topic] = (wr.add_connection(topic, ty, typestore=ts), ty)

        def put(topic, ns, msg=None, raw=None):
            c, ty = conns[topic]
            wr.write(c, ns, raw if raw is not None else ser(msg, ty))

        JS = T["sensor_msgs/msg/JointState"]
        empty = np.array([], dtype=np.float64)
        for k in range(70_000):
            ns = T0 + k * 1_000_000
            if k >= 66_000:
                names = ["a", "b", "c", "d"]
            elif k % 11 == 0:
                names = ["a", "a"]
            elif k % 7 == 3:
                names = ["a", "b", "c"]
            else:
                names = ["a", "b"]
            n = len(names)
            pos = np.array([k * 1e-3 + j for j in range(n)], dtype=np.float64)
            if k % 17 == 5:
                pos[0] = np.nan
            if k % 19 == 6:
                pos[-1] = -np.inf if k % 2 else np.inf
            vel = empty if k % 13 == 0 else np.array([0.5 * j for j in range(n)], dtype=np.float64)
            eff = np.array([1.0 * j - k for j in range(n)], dtype=np.float64)
            put("/js", ns, JS(header=hdr(ns, "base" if k % 3 else ""), name=names, position=pos, velocity=vel, effort=eff))
            if k % 100 == 0:
                j = k // 100
                Image = T["sensor_msgs/msg/Image"]
                data = np.arange(j % 23, dtype=np.uint8)
                put("/img", ns, Image(header=hdr(ns, "cam"), height=1, width=j % 23, encoding="mono8", is_bigendian=j % 2, step=j % 23, data=data))
                String = T["std_msgs/msg/String"]
                raw = ser(String(data=f"msg {j} ünïcødé ✓" * (j % 4)), "std_msgs/msg/String")
                put("/str", ns, raw=raw[:-3] if j % 10 == 9 else raw)
                Dim = T["std_msgs/msg/MultiArrayDimension"]
                Layout = T["std_msgs/msg/MultiArrayLayout"]
                M = T["std_msgs/msg/Int32MultiArray"]
                dims = [Dim(label=f"d{i}", size=i + 1, stride=2 * i + 1) for i in range(j % 3)]
                put("/multi", ns, M(layout=Layout(dim=dims, data_offset=j), data=np.array([-(2**31) + j, 2**31 - 1 - j][: j % 3], dtype=np.int32)))
                put("/flag", ns, T["std_msgs/msg/Bool"](data=bool(j % 2)))
                TF = T["tf2_msgs/msg/TFMessage"]
                TS = T["geometry_msgs/msg/TransformStamped"]
                Tr = T["geometry_msgs/msg/Transform"]
                V3 = T["geometry_msgs/msg/Vector3"]
                Q = T["geometry_msgs/msg/Quaternion"]
                tfs = [TS(header=hdr(ns, f"f{i}"), child_frame_id=f"c{i}", transform=Tr(translation=V3(x=i, y=j, z=-1.0), rotation=Q(x=0.0, y=0.0, z=0.0, w=1.0))) for i in range(j % 4)]
                put("/tf", ns, TF(transforms=tfs))
                raw = ser(T["std_msgs/msg/Float64"](data=float(j)), "std_msgs/msg/Float64")
                put("/bad", ns, raw=raw[:6])


if __name__ == "__main__":
    main(sys.argv[1])

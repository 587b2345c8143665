#!/usr/bin/env python3
"""Writes a rosbag2 bag (MCAP storage) with Python rosbags, as a foreign
robot would, carrying signals whose statistics are known in closed form:

  /joint_states  sensor_msgs/msg/JointState, joints listed as [j2, j1]:
                 q_j = A_j sin(w t), qdot_j = A_j w cos(w t), effort_j = T_j sin(w t)
  /command       trajectory_msgs/msg/JointTrajectory, one point, joints [j1, j2]:
                 q_d_j = A_j sin(w (t + d)), qdot_d_j = A_j w cos(w (t + d))
  /tool_pose, /tool_pose_desired  geometry_msgs/msg/PoseStamped: a circle and
                 the same circle d ahead.

at RATE Hz for DURATION s. Usage: foreign_sinusoids.py OUT_DIR, prints the
parameters as JSON.
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

RATE = 500.0
DURATION = 8.0
F = 0.5
A = {"j1": 0.8, "j2": 0.3}
T = {"j1": 40.0, "j2": 12.0}
D = 0.02
R = 0.1
T0 = 1_600_000_000_000_000_000


def main(out):
    ts = get_typestore(Stores.ROS2_JAZZY)
    JS = ts.types["sensor_msgs/msg/JointState"]
    JT = ts.types["trajectory_msgs/msg/JointTrajectory"]
    JTP = ts.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    PS = ts.types["geometry_msgs/msg/PoseStamped"]
    Pose = ts.types["geometry_msgs/msg/Pose"]
    Point = ts.types["geometry_msgs/msg/Point"]
    Quat = ts.types["geometry_msgs/msg/Quaternion"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Dur = ts.types["builtin_interfaces/msg/Duration"]
    w = 2 * math.pi * F
    n = int(DURATION * RATE) + 1
    with Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP) as wr:
        c_js = wr.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        c_cmd = wr.add_connection("/command", "trajectory_msgs/msg/JointTrajectory", typestore=ts)
        c_p = wr.add_connection("/tool_pose", "geometry_msgs/msg/PoseStamped", typestore=ts)
        c_pd = wr.add_connection("/tool_pose_desired", "geometry_msgs/msg/PoseStamped", typestore=ts)
        for k in range(n):
            t = k / RATE
            ns = T0 + round(t * 1e9)
            hdr = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="world")
            js = JS(header=hdr, name=["j2", "j1"],
                    position=np.array([A["j2"] * math.sin(w * t), A["j1"] * math.sin(w * t)]),
                    velocity=np.array([A["j2"] * w * math.cos(w * t), A["j1"] * w * math.cos(w * t)]),
                    effort=np.array([T["j2"] * math.sin(w * t), T["j1"] * math.sin(w * t)]))
            wr.write(c_js, ns, ts.serialize_cdr(js, "sensor_msgs/msg/JointState"))
            td = t + D
            pt = JTP(positions=np.array([A["j1"] * math.sin(w * td), A["j2"] * math.sin(w * td)]),
                     velocities=np.array([A["j1"] * w * math.cos(w * td), A["j2"] * w * math.cos(w * td)]),
                     accelerations=np.array([], dtype=np.float64), effort=np.array([], dtype=np.float64),
                     time_from_start=Dur(sec=0, nanosec=0))
            wr.write(c_cmd, ns, ts.serialize_cdr(JT(header=hdr, joint_names=["j1", "j2"], points=[pt]), "trajectory_msgs/msg/JointTrajectory"))
            for conn, tt in ((c_p, t), (c_pd, td)):
                b = w * tt
                pose = Pose(position=Point(x=0.5 + R * math.cos(b), y=0.2 + R * math.sin(b), z=0.0),
                            orientation=Quat(x=0.0, y=0.0, z=math.sin(b / 2), w=math.cos(b / 2)))
                wr.write(conn, ns, ts.serialize_cdr(PS(header=hdr, pose=pose), "geometry_msgs/msg/PoseStamped"))
    print(json.dumps({"rate": RATE, "duration": DURATION, "f": F, "A": A, "T": T, "d": D, "r": R}))


if __name__ == "__main__":
    main(sys.argv[1])

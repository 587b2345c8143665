#!/usr/bin/env python3
"""Writes a rosbag2 bag (MCAP storage) with Python rosbags, as a UR5e's
driver would, with no tool pose:

  /robot_description   std_msgs/msg/String: the URDF text of DESCRIPTION
                       (or, with a third argument N, a <robot> of N bytes)
  /joint_states        sensor_msgs/msg/JointState: q(t), qdot(t), effort
  /scaled_joint_trajectory_controller/controller_state
                       control_msgs/msg/JointTrajectoryControllerState:
                       reference q_d(t) = Q0 + A sin(w t), feedback q(t) = q_d(t) - E sin(w2 t),
                       both with their derivatives; output: the effort TAU sin(w2 t)

at RATE Hz for DURATION s, all with the same stamps. Prints JSON: the
names, and the statistics of the tool-space error FK(q_d) - FK(q) per axis
x, y, z, position (norm) and orientation (rotation angle), with the UR5e's
standard-DH forward kinematics in numpy (independent of the URDF).

DESCRIPTION "-" is the UR5e's URDF from the same DH table (limits: pi rad/s
and 150 N m for the first three joints, 2 pi rad/s and 28 N m for the wrist).

Usage: any_arm_bag.py OUT_DIR DESCRIPTION [N_BYTES]
"""
import json
import math
import os
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from gen_cdr import JTC_STATE  # noqa: E402

RATE = 100.0
DURATION = 3.0
W = 2 * math.pi * 0.4
W2 = 2 * math.pi * 1.1
NAMES = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
Q0 = np.array([0.3, -1.2, 1.4, -1.7, -1.5, 0.2])
A = np.array([0.5, 0.3, 0.4, 0.6, 0.5, 0.8])
E = np.array([0.01, -0.02, 0.015, 0.03, -0.01, 0.02])
TAU = np.array([60.0, 90.0, 40.0, 8.0, 5.0, 3.0])
T0 = 1_700_000_000_000_000_000
DH_D = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996]
DH_A = [0, -0.425, -0.3922, 0, 0, 0]
DH_ALPHA = [math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0]


def fk(q):
    T = np.eye(4)
    for th, d, a, al in zip(q, DH_D, DH_A, DH_ALPHA):
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def ur5e_urdf():
    """Joint i's origin is DH row i-1's Tz(d) Tx(a) Rx(alpha), tool0 row 6's."""
    rows = [(f"{a} 0 {d}", f"{al} 0 0") for d, a, al in zip(DH_D, DH_A, DH_ALPHA)]
    origins = [("0 0 0", "0 0 0")] + rows[:5]
    s = '<?xml version="1.0"?>\n<robot name="ur5e">\n  <link name="base_link"/>\n'
    parent = "base_link"
    for i, (name, (xyz, rpy)) in enumerate(zip(NAMES, origins)):
        v, e = (math.pi, 150) if i < 3 else (2 * math.pi, 28)
        s += (f'  <link name="link{i + 1}"/>\n  <joint name="{name}" type="revolute"><parent link="{parent}"/>'
              f'<child link="link{i + 1}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>'
              f'<limit lower="{-2 * math.pi}" upper="{2 * math.pi}" velocity="{v}" effort="{e}"/></joint>\n')
        parent = f"link{i + 1}"
    xyz, rpy = rows[5]
    s += (f'  <link name="tool0"/>\n  <joint name="tool0_joint" type="fixed"><parent link="{parent}"/>'
          f'<child link="tool0"/><origin xyz="{xyz}" rpy="{rpy}"/></joint>\n</robot>\n')
    return s


def angle(Ra, Rd):
    R = Ra.T @ Rd
    s = 0.5 * np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    c = 0.5 * (np.trace(R) - 1.0)
    return math.atan2(s, c)


def stats(e):
    e = np.asarray(e)
    k = int(np.argmax(np.abs(e)))
    return {"rms": float(np.sqrt(np.mean(e * e))), "mean": float(np.mean(e)), "std": float(np.std(e)),
            "max_abs": float(np.abs(e[k])), "final": float(e[-1]), "samples": int(e.size)}


def main(out, description, n_bytes=None):
    ts = get_typestore(Stores.ROS2_JAZZY)
    ts.register(get_types_from_msg(JTC_STATE, "control_msgs/msg/JointTrajectoryControllerState"))
    JS = ts.types["sensor_msgs/msg/JointState"]
    Str = ts.types["std_msgs/msg/String"]
    CS = ts.types["control_msgs/msg/JointTrajectoryControllerState"]
    Pt = ts.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    MPt = ts.types["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"]
    Header = ts.types["std_msgs/msg/Header"]
    Time = ts.types["builtin_interfaces/msg/Time"]
    Dur = ts.types["builtin_interfaces/msg/Duration"]
    if description == "-":
        text = ur5e_urdf()
    elif n_bytes is None:
        text = Path(description).read_text()
    else:
        text = "<robot name='big'>" + " " * (n_bytes - 27) + "</robot>"
    empty = np.array([], dtype=np.float64)

    def point(q, v=empty, effort=empty):
        return Pt(positions=q, velocities=v, accelerations=empty, effort=effort, time_from_start=Dur(sec=0, nanosec=0))

    mpt = MPt(transforms=[], velocities=[], accelerations=[], time_from_start=Dur(sec=0, nanosec=0))
    n = int(DURATION * RATE) + 1
    err = {k: [] for k in ["x", "y", "z", "position", "orientation"]}
    with Writer(Path(out), version=9, storage_plugin=StoragePlugin.MCAP) as wr:
        c_desc = wr.add_connection("/robot_description", "std_msgs/msg/String", typestore=ts)
        c_js = wr.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts)
        c_cs = wr.add_connection("/scaled_joint_trajectory_controller/controller_state",
                                 "control_msgs/msg/JointTrajectoryControllerState", typestore=ts)
        wr.write(c_desc, T0, ts.serialize_cdr(Str(data=text), "std_msgs/msg/String"))
        del text
        for k in range(n):
            t = k / RATE
            ns = T0 + round(t * 1e9)
            hdr = Header(stamp=Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000), frame_id="")
            qd = Q0 + A * math.sin(W * t)
            q = qd - E * math.sin(W2 * t)
            v_d = A * W * math.cos(W * t)
            v = v_d - E * W2 * math.cos(W2 * t)
            effort = TAU * math.sin(W2 * t)
            wr.write(c_js, ns, ts.serialize_cdr(JS(header=hdr, name=NAMES, position=q, velocity=v, effort=effort), "sensor_msgs/msg/JointState"))
            cs = CS(header=hdr, joint_names=NAMES, reference=point(qd, v_d), feedback=point(q, v), error=point(qd - q),
                    output=point(empty, effort=effort), multi_dof_joint_names=[], multi_dof_reference=mpt, multi_dof_feedback=mpt,
                    multi_dof_error=mpt, multi_dof_output=mpt)
            wr.write(c_cs, ns, ts.serialize_cdr(cs, "control_msgs/msg/JointTrajectoryControllerState"))
            Ta, Td = fk(q), fk(qd)
            e = Td[:3, 3] - Ta[:3, 3]
            for i, ax in enumerate("xyz"):
                err[ax].append(e[i])
            err["position"].append(float(np.linalg.norm(e)))
            err["orientation"].append(angle(Ta[:3, :3], Td[:3, :3]))
    print(json.dumps({"names": NAMES, "tool": {k: stats(v) for k, v in err.items()}}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]) if len(sys.argv) > 3 else None)

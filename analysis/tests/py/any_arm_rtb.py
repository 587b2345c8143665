#!/usr/bin/env python3
"""The independent kinematics of analysis/tests/any_arm.rs: a UR5e from its
published standard DH parameters and a Franka Panda from Franka's modified
DH parameters (flange d = 0.107), as Robotics Toolbox for Python DHRobots.
For SEED-seeded random configurations (uniform in [-pi, pi]) prints JSON:
per arm the configurations q, the tool pose fkine(q) as a row-major 4x4,
the base-frame Jacobian jacob0(q) (6 x n, row-major), manipulability(q)
(Yoshikawa, all axes) and the smallest singular value of jacob0(q); the
UR5e also at the known singular configurations given as JSON on argv[3].

Usage: any_arm_rtb.py SEED COUNT SINGULAR_JSON
"""
import json
import math
import sys

import numpy as np
from roboticstoolbox import DHRobot, RevoluteDH, RevoluteMDH
from spatialmath import SE3

PI = math.pi


def ur5e():
    d = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996]
    a = [0, -0.425, -0.3922, 0, 0, 0]
    alpha = [PI / 2, 0, 0, PI / 2, -PI / 2, 0]
    return DHRobot([RevoluteDH(d=d[i], a=a[i], alpha=alpha[i]) for i in range(6)], name="UR5e")


def panda():
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    alpha = [0, -PI / 2, PI / 2, PI / 2, -PI / 2, PI / 2, PI / 2]
    links = [RevoluteMDH(a=a[i], d=d[i], alpha=alpha[i]) for i in range(7)]
    return DHRobot(links, tool=SE3.Tz(0.107), name="Panda")


def sample(robot, qs):
    out = {"q": [], "T": [], "J": [], "manipulability": [], "sigma_min": []}
    for q in qs:
        q = np.asarray(q, dtype=float)
        J = robot.jacob0(q)
        out["q"].append(q.tolist())
        out["T"].append(robot.fkine(q).A.reshape(-1).tolist())
        out["J"].append(J.reshape(-1).tolist())
        out["manipulability"].append(float(robot.manipulability(q)))
        out["sigma_min"].append(float(np.linalg.svd(J, compute_uv=False).min()))
    return out


def main(seed, count, singular):
    rng = np.random.default_rng(seed)
    arms = {"ur5e": ur5e(), "panda": panda()}
    res = {}
    for name, robot in arms.items():
        qs = rng.uniform(-PI, PI, size=(count, robot.n))
        res[name] = sample(robot, qs)
    res["ur5e_singular"] = sample(arms["ur5e"], singular)
    print(json.dumps(res))


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), json.loads(sys.argv[3]))

#!/usr/bin/env python3
"""Writes the bundled ROS 2 (Jazzy) message definitions under data/msgs/.

One `<pkg>/<Type>.msg` per message type of the packages below, holding only
that type's own section of `rosbags`' normalized definition
(`typestore.generate_msgdef(name, ros_version=2)` up to its first `====`
line): constants, then fields, one per line, dependencies spelled
`pkg/Type`. puma-analyze embeds the tree at compile time and rebuilds a
type's full `ros2msg` text (with every dependency) from these files, for
rosbag2 sqlite3 bags that keep no definitions (Humble and earlier).

Files that already exist are never rewritten: the recorder includes some
of them (`src/ros2/schema.rs`) and `tests/interop/check_msgdefs.py` checks
its schema texts. They carry comments, defaults and bare type names, so they
differ from the generated text as files; the full schema texts built from
them equal rosbags' (`analysis/tests/sqlite.rs` checks every bundled type).

control_msgs is not in rosbags' Jazzy store: its JointTrajectoryControllerState
(control_msgs 4.x, the Jazzy release) is registered from the text below first.

Run from anywhere: `python3 data/msgs/generate.py` (needs rosbags 0.11.9, see
.ci/requirements.txt). `--check` writes nothing and fails if a file is missing.
"""

import sys
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

OUT = Path(__file__).resolve().parent

PACKAGES = [
    "action_msgs",
    "actionlib_msgs",
    "builtin_interfaces",
    "control_msgs",
    "diagnostic_msgs",
    "geometry_msgs",
    "nav_msgs",
    "rcl_interfaces",
    "rosgraph_msgs",
    "sensor_msgs",
    "service_msgs",
    "shape_msgs",
    "std_msgs",
    "tf2_msgs",
    "trajectory_msgs",
    "unique_identifier_msgs",
    "visualization_msgs",
]

# control_msgs/msg/JointTrajectoryControllerState, control_msgs 4.x (Jazzy),
# from ros-controls/control_msgs (Apache-2.0).
JTC_STATE = """\
std_msgs/Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint reference
trajectory_msgs/JointTrajectoryPoint feedback
trajectory_msgs/JointTrajectoryPoint error
trajectory_msgs/JointTrajectoryPoint output
string[] multi_dof_joint_names
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output
"""

SEPARATOR = "=" * 80


def typestore():
    ts = get_typestore(Stores.ROS2_JAZZY)
    name = "control_msgs/msg/JointTrajectoryControllerState"
    if name not in ts.fielddefs:
        ts.register(get_types_from_msg(JTC_STATE, name))
    return ts


def own_section(full_text):
    """The top-level definition of a generated text, without its dependencies."""
    return full_text.split(SEPARATOR + "\n", 1)[0]


def main(argv):
    check = "--check" in argv
    ts = typestore()
    names = sorted(n for n in ts.fielddefs if n.split("/")[0] in PACKAGES and "/msg/" in n)
    written = kept = missing = 0
    for name in names:
        pkg, _, typ = name.split("/")
        path = OUT / pkg / f"{typ}.msg"
        text = own_section(ts.generate_msgdef(name, ros_version=2)[0])
        if path.exists():
            kept += 1
            continue
        if check:
            missing += 1
            print(f"missing {path.relative_to(OUT)}", file=sys.stderr)
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        written += 1
    print(f"{len(names)} types: {written} written, {kept} kept, {missing} missing")
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

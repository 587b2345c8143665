#!/usr/bin/env python3
"""Make CDR test cases for puma-analyze's decoder (analysis/tests/decode.rs).

For each message type, builds seeded random messages from rosbags' field
definitions, serializes them with rosbags (little and big endian) and prints
one JSON list of cases:

    {"name", "schema_name", "schema", "cdr" (hex), "little_endian", "expected"}

`expected` is what rosbags deserializes, in the JSON conventions of
puma_analyze::cdr: structs as objects, arrays (uint8 too) as lists, NaN and
infinities as the strings "NaN", "Infinity", "-Infinity". Every case is also
decoded with mcap-ros2-support from the same schema text, and the script
fails if the two Python decoders disagree.

Needs: pip install rosbags mcap mcap-ros2-support
"""

import json
import math
import random
import sys

import numpy as np
from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.interfaces import Nodetype

SEP = "=" * 80
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

# control_msgs is not in rosbags' Jazzy store: its Jazzy definition, as
# rosbag2 stores it (comments kept).
JTC_STATE = """# This message presents current controller state of JTC

# Header timestamp should be update time of controller state
std_msgs/Header header

string[] joint_names
# The set point, that is, desired state.
trajectory_msgs/JointTrajectoryPoint reference
# Current value of the process (ie: latest sensor measurement on the controlled value).
trajectory_msgs/JointTrajectoryPoint feedback
# The error of the controlled value, essentially reference - feedback (for a regular PID implementation).
trajectory_msgs/JointTrajectoryPoint error
# Current output of the controller.
trajectory_msgs/JointTrajectoryPoint output

string[] multi_dof_joint_names
# The set point, that is, desired state.
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_reference
# Current value of the process (ie: latest sensor measurement on the controlled value).
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_feedback
# The error of the controlled value, essentially reference - feedback (for a regular PID implementation).
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_error
# Current output of the controller.
trajectory_msgs/MultiDOFJointTrajectoryPoint multi_dof_output
"""

# A made-up type using every feature of the format.
KITCHEN = """# Every primitive, bounded strings, fixed arrays, constants and defaults.
int8 LOW=-128 # constant
uint64 HIGH = 18446744073709551615
string GREETING="hello # not a comment"
bool flag true
byte b
char c
int8 i8
uint8 u8 200
int16 i16
uint16 u16
int32 i32 -5
uint32 u32
int64 i64
uint64 u64
float32 f32 1.5
float64 f64
string s "default # value"
string<=5 short_s
string<=3[2] fixed_short_strings
string<=4[<=3] bounded_short_strings
bool[3] bools
int8[] i8s
char[2] chars
uint8[4] fixed_bytes
byte[<=6] bounded_bytes
uint8 after_bytes   # checks alignment after a byte array
int16[<=3] i16s
float32[2] f32s [1.0, 2.0]
uint64[] u64s
float64[<=4] f64s
Point p
geometry_msgs/Vector3[2] vectors
builtin_interfaces/Time[<=2] times
Header header
Point[] points
===
MSG: pumatest/Point
# short names resolve within the package first
float32 x
int64 y
"""

# rosbag2 keeps the comments of every section; these are the real ones.
COMMENTED = {
    "sensor_msgs/msg/JointState": """# This is a message that holds data to describe the state of a set of torque controlled joints.
#
# The state of each joint (revolute or prismatic) is defined by:
#  * the position of the joint (rad or m),
#  * the velocity of the joint (rad/s or m/s) and
#  * the effort that is applied in the joint (Nm or N).
#
# Each joint is uniquely identified by its name
# The header specifies the time at which the joint states were recorded. All the joint states
# in one message have to be recorded at the same time.
#
# This message consists of a multiple arrays, one for each part of the joint state.
# The goal is to make each of the fields optional. When e.g. your joints have no
# effort associated with them, you can leave the effort array empty.
#
# All arrays in this message should have the same size, or be empty.
# This is the only way to uniquely associate the joint name with the correct
# states.

std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort
""",
    "std_msgs/msg/Header": """# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id
""",
    "builtin_interfaces/msg/Time": """# This message communicates ROS Time defined here:
# https://design.ros2.org/articles/clock_and_time.html

# The seconds component, valid over all int32 values.
int32 sec

# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component.
# e.g.
# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}
# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}
uint32 nanosec
""",
    "geometry_msgs/msg/Quaternion": """# This represents an orientation in free space in quaternion form.

float64 x 0
float64 y 0
float64 z 0
float64 w 1
""",
}

TYPES = [
    "sensor_msgs/msg/JointState",
    "tf2_msgs/msg/TFMessage",
    "trajectory_msgs/msg/JointTrajectory",
    "control_msgs/msg/JointTrajectoryControllerState",
    "sensor_msgs/msg/Imu",
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/NavSatFix",
    "sensor_msgs/msg/PointCloud2",
    "geometry_msgs/msg/PoseStamped",
    "visualization_msgs/msg/MarkerArray",
    "diagnostic_msgs/msg/DiagnosticArray",
    "rcl_interfaces/msg/Log",
    "std_msgs/msg/Empty",
    "pumatest/msg/Kitchen",
]

INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint8": (0, 2**8 - 1),
    # Where the Python libraries differ from ROS 2 (both are unsigned
    # octets), stay in the range all agree on: rosbags packs a scalar byte
    # as int8, mcap-ros2 reads char as int8.
    "byte": (0, 127),
    "char": (0, 127),
    "uint16": (0, 2**16 - 1),
    "uint32": (0, 2**32 - 1),
    "uint64": (0, 2**64 - 1),
}
DTYPES = {
    "bool": np.bool_,
    "byte": np.uint8,
    "char": np.uint8,
    "int8": np.int8,
    "int16": np.int16,
    "int32": np.int32,
    "int64": np.int64,
    "uint8": np.uint8,
    "uint16": np.uint16,
    "uint32": np.uint32,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, -0.0, 5e-324, 1e300, 0.1]
STRINGS = ["", "base_link", "joint_1", "ünïcødé ✓", "a b\tc", "x" * 40]


class Gen:
    """Random values for rosbags field descriptions."""

    def __init__(self, ts, seed):
        self.ts = ts
        self.rng = random.Random(seed)

    def base(self, typ, bound):
        rng = self.rng
        if typ == "bool":
            return rng.random() < 0.5
        if typ in INT_RANGES:
            lo, hi = INT_RANGES[typ]
            return rng.choice([lo, hi, 0, rng.randint(lo, hi)])
        if typ in ("float32", "float64"):
            x = rng.choice(SPECIAL_FLOATS) if rng.random() < 0.3 else rng.uniform(-1e3, 1e3)
            if typ == "float32":
                with np.errstate(over="ignore"):
                    x = float(np.float32(x))  # 1e300 becomes inf, 5e-324 becomes 0
            return x
        if typ == "string":
            s = rng.choice(STRINGS)
            return s[:bound] if bound else s
        raise ValueError(f"no generator for {typ}")

    def length(self, bound):
        return self.rng.randint(0, bound if bound else 3)

    def value(self, desc):
        kind, arg = desc
        if kind == Nodetype.BASE:
            return self.base(*arg)
        if kind == Nodetype.NAME:
            return self.message(arg)
        sub, n = arg
        if kind == Nodetype.SEQUENCE:
            n = self.length(n)
        items = [self.value(sub) for _ in range(n)]
        if sub[0] == Nodetype.BASE and sub[1][0] != "string":
            return np.array(items, dtype=DTYPES[sub[1][0]])
        return items

    def message(self, typename):
        _, fields = self.ts.fielddefs[typename]
        values = {name: self.value(desc) for name, desc in fields}
        return self.ts.types[typename](**values)


def jsonable(value):
    """rosbags or mcap-ros2 objects -> puma_analyze::cdr JSON conventions."""
    if isinstance(value, float) or isinstance(value, np.floating):
        value = float(value)
        if math.isnan(value):
            return "NaN"
        if math.isinf(value):
            return "Infinity" if value > 0 else "-Infinity"
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, str):
        return value
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, "__msgtype__"):  # rosbags: its dataclass also holds the constants
        names = [name for name, _ in TYPESTORE.fielddefs[value.__msgtype__][1]]
    else:  # mcap-ros2
        names = getattr(value, "__slots__", None)
    if names is None:
        raise TypeError(f"cannot convert {type(value)}")
    return {
        name: jsonable(getattr(value, name))
        for name in names
        if name not in ("__msgtype__", "structure_needs_at_least_one_member")
    }


def schema_text(ts, typename, top_text=None):
    """The definition rosbag2 would store: top text, then MSG sections."""
    generated, _ = ts.generate_msgdef(typename, ros_version=2)
    sections = generated.split(SEP + "\n")
    out = [top_text if top_text is not None else sections[0]]
    for section in sections[1:]:
        head, _, body = section.partition("\n")
        name = head.removeprefix("MSG: ").strip()
        full = name.replace("/", "/msg/", 1) if name.count("/") == 1 else name
        body = COMMENTED.get(full, body)
        out.append(f"{SEP}\nMSG: {name}\n{body}")
    return "\n".join(s if s.endswith("\n") else s + "\n" for s in out)


def main():
    ts = TYPESTORE
    ts.register(get_types_from_msg(JTC_STATE, "control_msgs/msg/JointTrajectoryControllerState"))
    kitchen_top, _, point = KITCHEN.partition("===\n")
    ts.register(get_types_from_msg(point.partition("\n")[2], "pumatest/msg/Point"))
    ts.register(get_types_from_msg(kitchen_top, "pumatest/msg/Kitchen"))

    cases = []
    for t_index, typename in enumerate(TYPES):
        # (variant, text given to puma-analyze, text given to mcap-ros2)
        full = schema_text(ts, typename)
        variants = [("generated", full, full)]
        if typename in COMMENTED:
            commented = schema_text(ts, typename, COMMENTED[typename])
            variants.append(("rosbag2", commented, commented))
        if typename == "control_msgs/msg/JointTrajectoryControllerState":
            commented = schema_text(ts, typename, JTC_STATE)
            variants = [("rosbag2", commented, commented)]
        if typename == "pumatest/msg/Kitchen":
            # Without the Header, Time and Duration sections: built in.
            vector3 = SEP + "\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
            # mcap-ros2 follows rosidl: no ROS 1 `Header` alias.
            mcap_top = kitchen_top.replace("\nHeader header", "\nstd_msgs/Header header")
            variants = [("handwritten", KITCHEN + vector3, schema_text(ts, typename, mcap_top))]
        for variant, text, mcap_text in variants:
            mcap_decoder = generate_dynamic(typename, mcap_text)[typename]
            gen = Gen(ts, seed=1000 * t_index + len(variant))
            for k in range(4):
                msg = gen.message(typename)
                for le in (True, False):
                    cdr = bytes(ts.serialize_cdr(msg, typename, little_endian=le))
                    expected = jsonable(ts.deserialize_cdr(cdr, typename))
                    other = jsonable(mcap_decoder(cdr))
                    if other != expected:
                        sys.exit(f"rosbags and mcap-ros2 disagree on {typename} #{k}:\n{expected}\n{other}")
                    cases.append(
                        {
                            "name": f"{typename} {variant} #{k} {'le' if le else 'be'}",
                            "schema_name": typename,
                            "schema": text,
                            "cdr": cdr.hex(),
                            "little_endian": le,
                            "expected": expected,
                        }
                    )
    json.dump(cases, sys.stdout)


if __name__ == "__main__":
    main()

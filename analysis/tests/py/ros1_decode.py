"""ROS 1 messages made by rosbags, for tests/ros1_decode.rs.

Usage: ros1_decode.py OUT.json SEED

For each case: the ROS 1 type name (`pkg/Type`), its message definition as
a ROS 1 bag's connection carries it (`typestore.generate_msgdef(name,
ros_version=1)` for store types, hand-written text for the custom ones),
several messages of random values serialized with `serialize_ros1` (hex),
and what rosbags' `deserialize_ros1` reads back from those bytes, in a
canonical JSON: messages as objects, arrays (numpy too) as lists, ints and
bools as they are, strings as they are, floats as
{"f64": "<16 hex digits of the IEEE-754 binary64 bits>"} (float32 values
widened exactly, as Python does), so the Rust side compares to the bit.
A message without fields is {} (rosbags' dummy field
`structure_needs_at_least_one_member`, which takes no bytes in ROS 1, is
left out).
"""

import dataclasses
import json
import random
import struct
import sys

import numpy as np
from rosbags.interfaces import Nodetype as T
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

SEP = "=" * 80

# Not in rosbags' ROS 1 store: the ROS 1 (noetic) definitions.
CONTROLLER_STATE = """Header header
string[] joint_names
trajectory_msgs/JointTrajectoryPoint desired
trajectory_msgs/JointTrajectoryPoint actual
trajectory_msgs/JointTrajectoryPoint error  # Redundant, but useful
"""
TF_MESSAGE = "geometry_msgs/TransformStamped[] transforms\n"

# Custom types: every primitive, arrays of all kinds, constants (a string
# constant whose value holds a `#`), comments, non-ASCII text, an empty
# message, nested arrays of messages with arrays.
CUSTOM_TOP = """# Every ROS 1 primitive, and arrays of them.
int8 MIN_I8=-128
uint16 PORT = 8080 # a comment after a constant
string GREETING=hello # not a comment in ROS 1
bool b
byte by
char ch
int8 i8
uint8 u8
int16 i16
uint16 u16
int32 i32
uint32 u32
int64 i64
uint64 u64
float32 f32
float64 f64
string s
time t
duration d
Header header
float64[3] fixed_f64
int16[] var_i16
uint8[] blob
uint8[4] fixed_blob
byte[] bytes_signed
char[2] chars
bool[] flags
string[] names
string[2] pair
time[] times
Inner inner
Inner[2] fixed_inner
Inner[] var_inner
pumatest/Outer[] outers
Empty nothing
Empty[] nothings
float32 tail
"""
CUSTOM_INNER = """# A nested message with arrays.
float32 x
int64[] ks
string label
"""
CUSTOM_OUTER = """Inner[] inners
duration[2] spans
uint8 code
"""
CUSTOM_EMPTY = "# no fields\n"


def custom_definition(store):
    header = store.generate_msgdef("std_msgs/msg/Header", ros_version=1)[0]
    parts = [CUSTOM_TOP]
    for name, text in [
        ("pumatest/Inner", CUSTOM_INNER),
        ("pumatest/Outer", CUSTOM_OUTER),
        ("pumatest/Empty", CUSTOM_EMPTY),
        ("std_msgs/Header", header),
    ]:
        parts.append(f"{SEP}\nMSG: {name}\n{text}")
    return "".join(parts)


INT_RANGES = {
    "int8": (-(2**7), 2**7 - 1),
    "byte": (-(2**7), 2**7 - 1),  # rosbags: `byte` is signed
    "uint8": (0, 2**8 - 1),
    "char": (0, 2**8 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
DTYPES = {
    "bool": np.bool_,
    "byte": np.int8,
    "char": np.uint8,
    "int8": np.int8,
    "uint8": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}
SPECIAL = [0.0, -0.0, float("inf"), float("-inf"), float("nan"), 5e-324, 1.7976931348623157e308]
SPECIAL32 = [0.0, -0.0, float("inf"), float("-inf"), float("nan"), 1e-45, 3.4028234663852886e38]
TEXT = ["", "a", "joint_1", "Gelenk ä ö ü ß", "łódź", "日本語", "emoji 🤖", "tab\tnew\nline", "nul\x00inside", "ends with nul\x00"]


class Gen:
    def __init__(self, store, seed):
        self.store = store
        self.rng = random.Random(seed)

    def f64(self):
        if self.rng.random() < 0.2:
            return self.rng.choice(SPECIAL)
        while True:
            x = struct.unpack("<d", struct.pack("<Q", self.rng.getrandbits(64)))[0]
            if x == x:
                return x

    def f32(self):
        if self.rng.random() < 0.2:
            return float(np.float32(self.rng.choice(SPECIAL32)))
        while True:
            x = struct.unpack("<f", struct.pack("<I", self.rng.getrandbits(32)))[0]
            if x == x:
                return x

    def base(self, name):
        if name == "bool":
            return self.rng.random() < 0.5
        if name in INT_RANGES:
            lo, hi = INT_RANGES[name]
            if self.rng.random() < 0.25:
                return self.rng.choice([lo, hi, 0])
            return self.rng.randint(lo, hi)
        if name == "float64":
            return self.f64()
        if name == "float32":
            return self.f32()
        if name == "string":
            return self.rng.choice(TEXT) + self.rng.choice(["", str(self.rng.randint(0, 99))])
        raise ValueError(name)

    def array(self, sub, n):
        kind, rest = sub
        if kind == T.BASE and rest[0] != "string":
            values = [self.base(rest[0]) for _ in range(n)]
            return np.array(values, dtype=DTYPES[rest[0]])
        return [self.value(sub) for _ in range(n)]

    def value(self, desc):
        kind, rest = desc
        if kind == T.BASE:
            return self.base(rest[0])
        if kind == T.NAME:
            return self.message(rest)
        sub, n = rest
        if kind == T.ARRAY:
            return self.array(sub, n)
        return self.array(sub, self.rng.choice([0, 1, 2, 3, 5]))

    def message(self, typename):
        _, fields = self.store.fielddefs[typename]
        cls = self.store.types[typename]
        return cls(**{name: self.value(desc) for name, desc in fields})


def canon(v, store):
    if dataclasses.is_dataclass(v):
        # The fields of the type, not the constants (which types registered
        # at run time list among the dataclass fields), nor the dummy field
        # rosbags gives a message without fields (it takes no bytes in ROS 1;
        # puma-analyze decodes such a message as {}).
        return {
            name: canon(getattr(v, name), store)
            for name, _ in store.fielddefs[v.__msgtype__][1]
            if name != "structure_needs_at_least_one_member"
        }
    if isinstance(v, np.ndarray):
        return [canon(x, store) for x in v.tolist()]
    if isinstance(v, (list, tuple)):
        return [canon(x, store) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return {"f64": struct.pack(">d", float(v)).hex()}
    if isinstance(v, str):
        return v
    raise TypeError(type(v))


def main():
    out, seed = sys.argv[1], int(sys.argv[2])
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg(CONTROLLER_STATE, "control_msgs/msg/JointTrajectoryControllerState"))
    store.register(get_types_from_msg(TF_MESSAGE, "tf2_msgs/msg/TFMessage"))
    custom = {
        "pumatest/msg/Inner": CUSTOM_INNER,
        "pumatest/msg/Outer": CUSTOM_OUTER,
        "pumatest/msg/Empty": CUSTOM_EMPTY,
        "pumatest/msg/Everything": CUSTOM_TOP,
    }
    for name, text in custom.items():
        store.register(get_types_from_msg(text, name))
    gen = Gen(store, seed)
    cases = []
    for typename in [
        "sensor_msgs/msg/JointState",
        "geometry_msgs/msg/PoseStamped",
        "tf2_msgs/msg/TFMessage",
        "trajectory_msgs/msg/JointTrajectory",
        "control_msgs/msg/JointTrajectoryControllerState",
        "std_msgs/msg/String",
        "std_msgs/msg/Float64MultiArray",
        "sensor_msgs/msg/Image",
        "pumatest/msg/Everything",
    ]:
        if typename == "pumatest/msg/Everything":
            definition = custom_definition(store)
        else:
            definition = store.generate_msgdef(typename, ros_version=1)[0]
        messages = []
        for _ in range(6):
            msg = gen.message(typename)
            if typename == "sensor_msgs/msg/Image":
                msg.data = np.frombuffer(gen.rng.randbytes(gen.rng.randint(0, 3000)), dtype=np.uint8)
            raw = bytes(store.serialize_ros1(msg, typename))
            back = store.deserialize_ros1(raw, typename)
            messages.append({"data": raw.hex(), "value": canon(back, store)})
        consts = store.fielddefs[typename][0]
        cases.append(
            {
                "type": typename.replace("/msg/", "/"),
                "definition": definition,
                "constants": [[n, t, v] for n, t, v in consts],
                "messages": messages,
            }
        )
    with open(out, "w", encoding="utf-8") as f:
        json.dump(cases, f, ensure_ascii=False)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Write rosbag2 MCAP bags with Python rosbags for puma-analyze's ingest
tests (analysis/tests/ingest.rs).

    ingest_fixtures.py OUTDIR

Writes, with rosbags' Writer (version 9, storage plugin mcap), seeded
random messages of many ROS 2 Jazzy types (strings with non-ASCII text,
NaN and infinities, float32 values, uint64 beyond 2^53, byte arrays,
nested sequences):

- OUTDIR/plain: uncompressed chunks (several: some messages are 20 KB);
- OUTDIR/zstd: zstd chunks (CompressionMode.STORAGE);
- OUTDIR/split: one bag in three splits whose metadata.yaml order
  (z_part, a_part, m_part) is not their name order.

Some messages are written slightly out of log-time order, so chunks hold
unsorted messages. Log times are unique. Prints a JSON manifest on stdout:
per bag its files, message count, first and last log time, and per topic
its type and count.

Needs: pip install rosbags numpy pyyaml
"""

import json
import random
import shutil
import sys
from pathlib import Path

import numpy as np
import yaml
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types
T0 = 1_700_000_000_000_000_000

WORDS = ["joint", "Gelenk", "μ", "°", "ä²", "link\t1", 'quote"', "back\\slash", "", "日本"]
SPECIAL = [float("nan"), float("inf"), float("-inf"), -0.0, 5e-324, 1.7976931348623157e308, 0.1]


def f64(rng):
    if rng.random() < 0.15:
        return rng.choice(SPECIAL)
    return rng.uniform(-1e3, 1e3)


def f32(rng):
    return float(np.float32(rng.uniform(-10, 10)))


def stamp(t_ns):
    return T["builtin_interfaces/msg/Time"](sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)


def header(t_ns, rng):
    return T["std_msgs/msg/Header"](stamp=stamp(t_ns), frame_id=rng.choice(WORDS))


def make(kind, rng, t_ns):
    if kind == "/joint_states":
        n = rng.randint(0, 4)
        return T["sensor_msgs/msg/JointState"](
            header=header(t_ns, rng),
            name=[rng.choice(WORDS) for _ in range(n)],
            position=np.array([f64(rng) for _ in range(n)], dtype=np.float64),
            velocity=np.array([f64(rng) for _ in range(rng.randint(0, n))], dtype=np.float64),
            effort=np.array([f64(rng) for _ in range(n)], dtype=np.float64),
        )
    if kind == "/chatter":
        return T["std_msgs/msg/String"](data=" ".join(rng.choice(WORDS) for _ in range(rng.randint(0, 5))))
    if kind == "/pose":
        g = T
        return g["geometry_msgs/msg/PoseStamped"](
            header=header(t_ns, rng),
            pose=g["geometry_msgs/msg/Pose"](
                position=g["geometry_msgs/msg/Point"](x=f64(rng), y=f64(rng), z=f64(rng)),
                orientation=g["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=f64(rng), w=1.0),
            ),
        )
    if kind == "/blob":
        n = rng.choice([0, 3, 20_000])
        layout = T["std_msgs/msg/MultiArrayLayout"](
            dim=[T["std_msgs/msg/MultiArrayDimension"](label="x", size=n, stride=1)], data_offset=0
        )
        return T["std_msgs/msg/UInt8MultiArray"](
            layout=layout, data=np.frombuffer(rng.randbytes(n), dtype=np.uint8).copy()
        )
    if kind == "/imu":
        cov = np.array([f64(rng) for _ in range(9)], dtype=np.float64)
        v3 = T["geometry_msgs/msg/Vector3"]
        return T["sensor_msgs/msg/Imu"](
            header=header(t_ns, rng),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
            orientation_covariance=cov,
            angular_velocity=v3(x=f64(rng), y=f64(rng), z=f64(rng)),
            angular_velocity_covariance=cov.copy(),
            linear_acceleration=v3(x=f64(rng), y=0.0, z=9.81),
            linear_acceleration_covariance=cov.copy(),
        )
    if kind == "/trajectory":
        P = T["trajectory_msgs/msg/JointTrajectoryPoint"]
        D = T["builtin_interfaces/msg/Duration"]
        pts = [
            P(
                positions=np.array([f64(rng) for _ in range(3)]),
                velocities=np.array([f64(rng) for _ in range(3)]),
                accelerations=np.array([], dtype=np.float64),
                effort=np.array([f64(rng)]),
                time_from_start=D(sec=rng.randint(-5, 5), nanosec=rng.randint(0, 999_999_999)),
            )
            for _ in range(rng.randint(0, 3))
        ]
        return T["trajectory_msgs/msg/JointTrajectory"](
            header=header(t_ns, rng), joint_names=["j1", "j2", "j3"], points=pts
        )
    if kind == "/polygon":
        p32 = T["geometry_msgs/msg/Point32"]
        return T["geometry_msgs/msg/PolygonStamped"](
            header=header(t_ns, rng),
            polygon=T["geometry_msgs/msg/Polygon"](points=[p32(x=f32(rng), y=f32(rng), z=f32(rng)) for _ in range(3)]),
        )
    if kind == "/big":
        return T["std_msgs/msg/UInt64"](data=rng.choice([0, 2**53 + 1, 2**64 - 1, rng.getrandbits(64)]))
    if kind == "/int":
        return T["std_msgs/msg/Int64"](data=rng.choice([-(2**63), 2**63 - 1, rng.getrandbits(63) - 2**62]))
    if kind == "/flag":
        return T["std_msgs/msg/Bool"](data=rng.random() < 0.5)
    raise KeyError(kind)


TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/chatter": "std_msgs/msg/String",
    "/pose": "geometry_msgs/msg/PoseStamped",
    "/blob": "std_msgs/msg/UInt8MultiArray",
    "/imu": "sensor_msgs/msg/Imu",
    "/trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/polygon": "geometry_msgs/msg/PolygonStamped",
    "/big": "std_msgs/msg/UInt64",
    "/int": "std_msgs/msg/Int64",
    "/flag": "std_msgs/msg/Bool",
}


def times(rng, n, start):
    """n unique log times from `start`, 1 ms apart, some pairs swapped."""
    t = [start + i * 1_000_000 + rng.randint(0, 999) for i in range(n)]
    for i in range(0, n - 1, 7):
        if rng.random() < 0.5:
            t[i], t[i + 1] = t[i + 1], t[i]
    return t


def write_bag(path, seed, n, start, compress, topics=None):
    rng = random.Random(seed)
    names = list(topics or TOPICS)
    w = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compress:
        w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    counts = {t: 0 for t in names}
    ts = times(rng, n, start)
    with w:
        conns = {t: w.add_connection(t, TOPICS[t], typestore=TS) for t in names}
        for t_ns in ts:
            topic = rng.choice(names)
            msg = make(topic, rng, t_ns)
            w.write(conns[topic], t_ns, TS.serialize_cdr(msg, TOPICS[topic]))
            counts[topic] += 1
    return {
        "message_count": n,
        "start": min(ts),
        "end": max(ts),
        "topics": {t: {"type": TOPICS[t], "count": c} for t, c in counts.items()},
    }


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    manifest = {}
    for name, seed, compress in [("plain", 1, False), ("zstd", 2, True)]:
        d = out / name
        shutil.rmtree(d, ignore_errors=True)
        m = write_bag(d, seed, 1500, T0, compress)
        m["files"] = [str(d / f"{name}.mcap")]
        manifest[name] = m

    # Three splits of one log, renamed so that name order is not log order.
    split = out / "split"
    shutil.rmtree(split, ignore_errors=True)
    split.mkdir()
    parts = ["z_part", "a_part", "m_part"]
    total = {"message_count": 0, "topics": {}, "files": []}
    start = T0
    for i, part in enumerate(parts):
        tmp = out / f"_tmp_{part}"
        shutil.rmtree(tmp, ignore_errors=True)
        m = write_bag(tmp, 10 + i, 200, start, compress=(i % 2 == 1), topics=["/joint_states", "/chatter", "/big"])
        shutil.move(tmp / f"{tmp.name}.mcap", split / f"{part}.mcap")
        if i == 0:
            meta = (tmp / "metadata.yaml").read_text()
        shutil.rmtree(tmp)
        total["message_count"] += m["message_count"]
        total.setdefault("start", m["start"])
        total["end"] = m["end"]
        for t, v in m["topics"].items():
            total["topics"].setdefault(t, {"type": v["type"], "count": 0})["count"] += v["count"]
        total["files"].append(str(split / f"{part}.mcap"))
        start = m["end"] + 1_000_000
    # metadata.yaml listing the splits in log order, as rosbag2 does.
    info = yaml.safe_load(meta)
    bag = info["rosbag2_bagfile_information"]
    bag["relative_file_paths"] = [f"{p}.mcap" for p in parts]
    bag["files"] = [{"path": f"{p}.mcap"} for p in parts]
    bag["message_count"] = total["message_count"]
    (split / "metadata.yaml").write_text(yaml.safe_dump(info))
    manifest["split"] = total
    json.dump(manifest, sys.stdout)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Write the fuzz crate's schema texts and seed corpus.

    python3 fuzz/gen_seeds.py [PUMA_RECORD]

Run from the repository root. Writes:

- fuzz/schemas/*.msg: the ros2msg texts the `cdr_decode` target parses once
  (ROS 2 Jazzy, as rosbag2 stores them: rosbags' `generate_msgdef` with the
  real comments; control_msgs' JointTrajectoryControllerState, which
  rosbags lacks, and the made-up `pumatest/msg/Kitchen` with fixed and
  bounded arrays and bounded strings come from analysis/tests/py/gen_cdr.py);
- fuzz/seeds/ros2msg_parse/: `TYPE_NAME \\n TEXT`;
- fuzz/seeds/cdr_decode/: one byte picking the schema (its index in
  SCHEMAS below, as in fuzz/src/lib.rs), then a CDR message from rosbags;
- fuzz/seeds/cdr_schema/: `TYPE_NAME \\n TEXT \\0 CDR`;
- fuzz/seeds/ingest/: MCAP files: a pumalab recording (puma-record, a few
  ms of proj1), rosbag2 bags written by rosbags (plain and zstd chunks), a
  file from the `mcap` writer with lz4 chunks, a JSON channel, metadata and
  an attachment, and truncated copies of each;
- fuzz/seeds/ingest_ros1/: small ROS 1 bags by rosbags (none, bz2, lz4
  chunks; unindexed; cut), after their `#ROSBAG V2.0\\n` line;
- fuzz/seeds/ingest_sqlite3/: small rosbag2 sqlite3 databases (with and
  without message definitions), after the SQLite magic;
- rosbag2's own compression, by rosbags: in fuzz/seeds/ingest/, splits
  compressed whole (`rosbags-file-mcap.mcap.zstd`, `rosbags-file-db3.db3.zstd`,
  read through the private decompressed copy) and an MCAP file whose
  messages are zstd frames (`rosbags-message.mcap`); in
  fuzz/seeds/ingest_sqlite3/, a database whose messages are zstd frames
  (`rosbags-message`).

`--only-new-formats` writes only the last three; `--only-compression` the last.

Deterministic: seeded messages, fixed start times.
Needs: pip install rosbags mcap mcap-ros2-support numpy
"""

import json
import random
import shutil
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "analysis" / "tests" / "py"))

import gen_cdr  # noqa: E402
import ingest_fixtures  # noqa: E402
from mcap.writer import CompressionType, Writer as McapWriter  # noqa: E402
from rosbags.typesys import get_types_from_msg  # noqa: E402

FUZZ = ROOT / "fuzz"
SEP = gen_cdr.SEP

# (file stem, type name); the order is the index the first byte of a
# `cdr_decode` input picks (modulo the count).
SCHEMAS = [
    ("JointState", "sensor_msgs/msg/JointState"),
    ("TFMessage", "tf2_msgs/msg/TFMessage"),
    ("JointTrajectory", "trajectory_msgs/msg/JointTrajectory"),
    ("JointTrajectoryControllerState", "control_msgs/msg/JointTrajectoryControllerState"),
    ("Kitchen", "pumatest/msg/Kitchen"),
]

# Small hand-written schemas for features rosbags cannot serialize (wstring)
# or that real types lack (constants, empty types, deep nesting).
HANDWRITTEN = {
    "wide": (
        "pumatest/msg/Wide",
        "wstring w\nwstring<=3 short_w\nwstring[] ws\nuint8 tail\n",
    ),
    "constants": (
        "pumatest/msg/Constants",
        "int32 A=1\nstring S='x # y'\nfloat64 F = 1e3\nbool flag true\nEmpty e\nEmpty[2] es\n"
        f"{SEP}\nMSG: pumatest/Empty\n",
    ),
    "literals": (
        "pumatest/msg/Literals",
        "int32 A=017\nint32 B=0o17\nint32 C=-0x1F\nint32 D=0b1_01\nbool E=TRUE\nbool F=fAlSe\n"
        "float64 G=nan\nstring H=\"q\\\"x\"\nstring I=\nbool flag FALSE\n"
        "int32[<=3] v [1, 0x2, 0o3]\nstring[] s [\"a,b\", 'c', d]\ntime t\nduration[2] d\n",
    ),
    "nested": (
        "pumatest/msg/A",
        f"B[<=2] b\nint64 x\n{SEP}\nMSG: pumatest/B\nC c\nfloat32[3] f\n"
        f"{SEP}\nMSG: pumatest/C\nint8 i\nstring<=2[<=2] s\n",
    ),
}


def typestore():
    ts = gen_cdr.TYPESTORE
    name = "control_msgs/msg/JointTrajectoryControllerState"
    if name not in ts.types:
        ts.register(get_types_from_msg(gen_cdr.JTC_STATE, name))
        kitchen_top, _, point = gen_cdr.KITCHEN.partition("===\n")
        ts.register(get_types_from_msg(point.partition("\n")[2], "pumatest/msg/Point"))
        ts.register(get_types_from_msg(kitchen_top, "pumatest/msg/Kitchen"))
    return ts


def schema_texts(ts):
    """Type name -> schema text, as the fuzz targets parse it."""
    texts = {}
    for _, name in SCHEMAS:
        if name == "control_msgs/msg/JointTrajectoryControllerState":
            texts[name] = gen_cdr.schema_text(ts, name, gen_cdr.JTC_STATE)
        elif name == "pumatest/msg/Kitchen":
            vector3 = SEP + "\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
            texts[name] = gen_cdr.KITCHEN + vector3
        else:
            texts[name] = gen_cdr.schema_text(ts, name, gen_cdr.COMMENTED.get(name))
    return texts


def fresh(d):
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    return d


def wide_message():
    """A little-endian `pumatest/msg/Wide` (wstring: u32 count of UTF-16 units)."""
    def wstr(s, out):
        units = s.encode("utf-16-le")
        while len(out) % 4:
            out.append(0)
        out += struct.pack("<I", len(units) // 2) + units

    out = bytearray()
    wstr("µ✓x", out)
    wstr("ab", out)
    while len(out) % 4:
        out.append(0)
    out += struct.pack("<I", 2)
    wstr("", out)
    wstr("z", out)
    out.append(7)
    return b"\x00\x01\x00\x00" + bytes(out)


def cdr_seeds(ts, texts):
    d1 = fresh(FUZZ / "seeds" / "cdr_decode")
    d2 = fresh(FUZZ / "seeds" / "cdr_schema")
    for i, (stem, name) in enumerate(SCHEMAS):
        gen = gen_cdr.Gen(ts, seed=100 + i)
        for k in range(2):
            msg = gen.message(name)
            for le in (True, False):
                cdr = bytes(ts.serialize_cdr(msg, name, little_endian=le))
                tag = f"{stem}-{k}-{'le' if le else 'be'}"
                (d1 / tag).write_bytes(bytes([i]) + cdr)
                if k == 0 and stem in ("JointState", "TFMessage", "Kitchen"):
                    (d2 / tag).write_bytes(f"{name}\n{texts[name]}".encode() + b"\0" + cdr)
    name, text = HANDWRITTEN["wide"]
    (d2 / "wide-le").write_bytes(f"{name}\n{text}".encode() + b"\0" + wide_message())
    name, text = HANDWRITTEN["constants"]
    (d2 / "constants-le").write_bytes(f"{name}\n{text}".encode() + b"\0" + b"\0\x01\0\0\x07\x08\x09")


def ros2msg_seeds(texts):
    d = fresh(FUZZ / "seeds" / "ros2msg_parse")
    for stem, name in SCHEMAS:
        (d / stem).write_bytes(f"{name}\n{texts[name]}".encode())
    for stem, (name, text) in HANDWRITTEN.items():
        (d / stem).write_bytes(f"{name}\n{text}".encode())


def truncate(src, dst_dir, fractions):
    data = src.read_bytes()
    for f in fractions:
        (dst_dir / f"{src.stem}-cut{int(f * 100)}").write_bytes(data[: int(len(data) * f)])


def rosbags_bag(out, name, seed, n, compress, topics):
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / name
        ingest_fixtures.write_bag(bag, seed, n, ingest_fixtures.T0, compress, topics)
        (mcap,) = bag.glob("*.mcap")
        dst = out / f"{name}.mcap"
        shutil.copyfile(mcap, dst)
        return dst


def mcap_writer_file(out, ts):
    """lz4 chunks, a JSON channel, a controller-state topic, metadata, an
    attachment; written by the `mcap` library, not rosbag2."""
    dst = out / "mcap-lz4.mcap"
    name = "control_msgs/msg/JointTrajectoryControllerState"
    text = gen_cdr.schema_text(ts, name, gen_cdr.JTC_STATE)
    gen = gen_cdr.Gen(ts, seed=7)
    with open(dst, "wb") as f:
        w = McapWriter(f, compression=CompressionType.LZ4, chunk_size=1024)
        w.start(profile="ros2", library="gen_seeds.py")
        sid = w.register_schema(name=name, encoding="ros2msg", data=text.encode())
        ctrl = w.register_channel(topic="/controller_state", message_encoding="cdr", schema_id=sid)
        js = w.register_channel(topic="/events", message_encoding="json", schema_id=0)
        t0 = 1_700_000_000_000_000_000
        for k in range(4):
            cdr = bytes(ts.serialize_cdr(gen.message(name), name))
            w.add_message(ctrl, log_time=t0 + k * 1_000_000, publish_time=t0 + k * 1_000_000, data=cdr, sequence=k)
            event = json.dumps({"k": k, "ok": k % 2 == 0}).encode()
            w.add_message(js, log_time=t0 + k * 1_000_000 + 1, publish_time=t0, data=event, sequence=k)
        w.add_metadata("pumalab", {"scenario": "proj1", "joints": "joint_1,joint_2,joint_3"})
        w.add_attachment(create_time=t0, log_time=t0, name="note.txt", media_type="text/plain", data=b"hello")
        w.finish()
    return dst


def ingest_seeds(ts, puma_record):
    d = fresh(FUZZ / "seeds" / "ingest")
    files = []
    if puma_record:
        dst = d / "pumalab-proj1.mcap"
        subprocess.run(
            [puma_record, "proj1", "--set", "duration=0.003", "--start-time", "1700000000",
             "-q", "--force", "-o", str(dst)],
            check=True,
        )
        files.append(dst)
    files.append(rosbags_bag(d, "rosbags-plain", 1, 12, False, ["/joint_states", "/trajectory", "/chatter"]))
    files.append(rosbags_bag(d, "rosbags-zstd", 2, 12, True, ["/joint_states", "/pose", "/big"]))
    files.append(mcap_writer_file(d, ts))
    for f in files:
        truncate(f, d, [0.5, 0.9])


def ros1_seeds():
    """Small ROS 1 bags by rosbags (none, bz2, lz4 chunks; an unindexed
    one), without their `#ROSBAG V2.0\\n` line (the target adds it), and cut
    copies."""
    from rosbags.rosbag1 import Writer as Writer1
    from rosbags.typesys import Stores, get_typestore

    d = fresh(FUZZ / "seeds" / "ingest_ros1")
    ts1 = get_typestore(Stores.ROS1_NOETIC)
    String = ts1.types["std_msgs/msg/String"]
    JointState = ts1.types["sensor_msgs/msg/JointState"]
    Header = ts1.types["std_msgs/msg/Header"]
    Time = ts1.types["builtin_interfaces/msg/Time"]
    import numpy as np

    t0 = 1_700_000_000_000_000_000
    with tempfile.TemporaryDirectory() as tmp:
        for comp in ["none", "bz2", "lz4"]:
            path = Path(tmp) / f"{comp}.bag"
            w = Writer1(path)
            if comp != "none":
                w.set_compression(getattr(Writer1.CompressionFormat, comp.upper()))
            w.chunk_threshold = 256
            with w:
                js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts1)
                st = w.add_connection("/status", "std_msgs/msg/String", typestore=ts1, callerid="/a")
                for k in range(6):
                    t = t0 + (k * 7 % 6) * 1_000_000
                    msg = JointState(
                        header=Header(seq=k, stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id=""),
                        name=["j1", "j2"],
                        position=np.array([0.1 * k, -0.2]),
                        velocity=np.array([], dtype=np.float64),
                        effort=np.array([1.0, 2.0]),
                    )
                    w.write(js, t, ts1.serialize_ros1(msg, "sensor_msgs/msg/JointState"))
                    w.write(st, t + 1, ts1.serialize_ros1(String(data=f"s{k}"), "std_msgs/msg/String"))
            data = path.read_bytes()
            assert data.startswith(b"#ROSBAG V2.0\n")
            body = data[13:]
            (d / f"rosbags-{comp}").write_bytes(body)
            for f in [0.5, 0.9]:
                (d / f"rosbags-{comp}-cut{int(f * 100)}").write_bytes(body[: int(len(body) * f)])
            if comp == "none":
                # Unindexed: cut where the index starts, index_pos zeroed.
                index_pos = struct.unpack_from("<Q", data, data.index(b"index_pos=") + 10)[0]
                cut = bytearray(data[:index_pos])
                at = cut.index(b"index_pos=") + 10
                cut[at : at + 8] = bytes(8)
                (d / "rosbags-unindexed").write_bytes(bytes(cut[13:]))


def sqlite3_seeds():
    """A small rosbag2 sqlite3 database by rosbags (definitions in the bag)
    and one without its message_definitions table (Humble), without the
    SQLite magic (the target adds it)."""
    import sqlite3

    from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
    from rosbags.typesys import Stores, get_typestore

    d = fresh(FUZZ / "seeds" / "ingest_sqlite3")
    ts2 = get_typestore(Stores.ROS2_JAZZY)
    String = ts2.types["std_msgs/msg/String"]
    t0 = 1_700_000_000_000_000_000
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / "bag"
        with Writer2(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as w:
            c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=ts2)
            for k in range(5):
                w.write(c, t0 + k * 1_000_000, ts2.serialize_cdr(String(data=f"m{k}"), "std_msgs/msg/String"))
        (db,) = bag.glob("*.db3")
        con = sqlite3.connect(db)
        con.execute("VACUUM")
        con.close()
        data = db.read_bytes()
        assert data.startswith(b"SQLite format 3\0")
        (d / "rosbags-v9").write_bytes(data[16:])
        con = sqlite3.connect(db)
        con.execute("DROP TABLE IF EXISTS message_definitions")
        con.commit()
        con.execute("VACUUM")
        con.close()
        (d / "rosbags-humble").write_bytes(db.read_bytes()[16:])


def compression_seeds():
    """rosbag2's file and message compression of a few String and
    JointState messages, written by rosbags; added to the seeds of
    `ingest` and `ingest_sqlite3` (the files are replaced, the rest kept)."""
    import numpy as np
    from rosbags.rosbag2 import StoragePlugin, Writer as Writer2
    from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
    from rosbags.typesys import Stores, get_typestore

    ts2 = get_typestore(Stores.ROS2_JAZZY)
    T = ts2.types
    t0 = 1_700_000_000_000_000_000

    def write(path, plugin, mode):
        w = Writer2(path, version=9, storage_plugin=plugin)
        w.set_compression(mode, CompressionFormat.ZSTD)
        with w:
            c = w.add_connection("/chatter", "std_msgs/msg/String", typestore=ts2)
            js = w.add_connection("/joint_states", "sensor_msgs/msg/JointState", typestore=ts2)
            for k in range(5):
                t = t0 + k * 1_000_000
                w.write(c, t, ts2.serialize_cdr(T["std_msgs/msg/String"](data=f"m{k}"), "std_msgs/msg/String"))
                hdr = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=t // 10**9, nanosec=t % 10**9), frame_id="")
                msg = T["sensor_msgs/msg/JointState"](header=hdr, name=["j1", "j2"], position=np.array([0.1 * k, -0.2]),
                                                      velocity=np.array([0.0, 1.0]), effort=np.array([], dtype=np.float64))
                w.write(js, t + 1, ts2.serialize_cdr(msg, "sensor_msgs/msg/JointState"))

    ingest = FUZZ / "seeds" / "ingest"
    sqlite = FUZZ / "seeds" / "ingest_sqlite3"
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        write(tmp / "fm", StoragePlugin.MCAP, CompressionMode.FILE)
        shutil.copyfile(next((tmp / "fm").glob("*.mcap.zstd")), ingest / "rosbags-file-mcap.mcap.zstd")
        truncate(ingest / "rosbags-file-mcap.mcap.zstd", ingest, [0.6])
        write(tmp / "fd", StoragePlugin.SQLITE3, CompressionMode.FILE)
        shutil.copyfile(next((tmp / "fd").glob("*.db3.zstd")), ingest / "rosbags-file-db3.db3.zstd")
        write(tmp / "mm", StoragePlugin.MCAP, CompressionMode.MESSAGE)
        shutil.copyfile(next((tmp / "mm").glob("*.mcap")), ingest / "rosbags-message.mcap")
        write(tmp / "md", StoragePlugin.SQLITE3, CompressionMode.MESSAGE)
        data = next((tmp / "md").glob("*.db3")).read_bytes()
        assert data.startswith(b"SQLite format 3\0")
        (sqlite / "rosbags-message").write_bytes(data[16:])


def main():
    if sys.argv[1:2] == ["--only-compression"]:
        compression_seeds()
        return
    if sys.argv[1:2] == ["--only-new-formats"]:
        ros1_seeds()
        sqlite3_seeds()
        compression_seeds()
        return
    puma_record = sys.argv[1] if len(sys.argv) > 1 else None
    ts = typestore()
    texts = schema_texts(ts)
    schemas = fresh(FUZZ / "schemas")
    for stem, name in SCHEMAS:
        (schemas / f"{stem}.msg").write_text(texts[name])
    ros2msg_seeds(texts)
    cdr_seeds(ts, texts)
    ingest_seeds(ts, puma_record)
    ros1_seeds()
    sqlite3_seeds()
    compression_seeds()


if __name__ == "__main__":
    main()

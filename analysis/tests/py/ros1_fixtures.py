#!/usr/bin/env python3
"""Write ROS 1 bags (format 2.0) with Python rosbags for puma-analyze's
ROS 1 reader tests (analysis/tests/ros1.rs).

    ros1_fixtures.py OUTDIR

Writes, with rosbags' rosbag1 Writer and ROS 1 Noetic types, the same
seeded messages into

- OUTDIR/none.bag, OUTDIR/bz2.bag, OUTDIR/lz4.bag: chunks uncompressed,
  bz2 and lz4 (LZ4 frames), a small chunk threshold so there are many
  chunks; connections: /joint_states (sensor_msgs/JointState), /cmd_vel
  (geometry_msgs/Twist, latching), and two on /status (std_msgs/String,
  callerids /alpha and /beta); log times are written out of order, so
  chunks hold unsorted messages and overlap in time; every log time is
  unique;
- OUTDIR/unindexed.bag: none.bag cut where its index starts, with the bag
  header's index_pos zeroed (a recorder that died before closing);
- OUTDIR/small.bag: a few messages in six uncompressed chunks (for the
  cut-at-every-byte test);
- OUTDIR/empty.bag: a closed bag with one connection and no message.

Prints a JSON manifest on stdout: per bag its size, index_pos, and the
chunk offsets and messages per chunk (from the chunk info records, via
the Reader).

Needs: pip install rosbags numpy
"""

import json
import random
import struct
import sys
from pathlib import Path

import numpy as np
from rosbags.rosbag1 import Reader, Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS1_NOETIC)
T = TS.types
T0 = 1_700_000_000_000_000_000


def header(seq, t):
    return T['std_msgs/msg/Header'](
        seq=seq,
        stamp=T['builtin_interfaces/msg/Time'](sec=t // 10**9, nanosec=t % 10**9),
        frame_id='base_link',
    )


def joint_state(rng, seq, t):
    n = 6
    return T['sensor_msgs/msg/JointState'](
        header=header(seq, t),
        name=[f'joint_{i + 1}' for i in range(n)],
        position=np.array([rng.uniform(-3, 3) for _ in range(n)]),
        velocity=np.array([rng.uniform(-1, 1) for _ in range(n)]),
        effort=np.array([], dtype=np.float64),
    )


def twist(rng):
    v3 = T['geometry_msgs/msg/Vector3']
    return T['geometry_msgs/msg/Twist'](
        linear=v3(x=rng.random(), y=rng.random(), z=0.0),
        angular=v3(x=0.0, y=0.0, z=rng.uniform(-1, 1)),
    )


def string(text):
    return T['std_msgs/msg/String'](data=text)


def messages(seed, count):
    """(slot, time_ns, typename, message) in write order."""
    rng = random.Random(seed)
    out = []
    for i in range(count):
        # 1 ms apart, unique; every 7th message is written 30 ms late, so
        # chunks are unsorted and overlap in time.
        t = T0 + i * 1_000_000 + rng.randrange(1000)
        if i % 7 == 3:
            t += 30_000_000 + 500
        k = i % 5
        if k in (0, 1, 2):
            out.append((0, t, 'sensor_msgs/msg/JointState', joint_state(rng, i, t)))
        elif k == 3:
            out.append((1, t, 'geometry_msgs/msg/Twist', twist(rng)))
        else:
            slot = 2 + (i // 5) % 2
            out.append((slot, t, 'std_msgs/msg/String', string(f'status {i} ü' * (1 + i % 3))))
    return out


def write(path, msgs, compression=None, threshold=4096):
    w = Writer(path)
    if compression is not None:
        w.set_compression(compression)
    # rosbags 0.11.9 has no setter: the attribute is read at each write.
    w.chunk_threshold = threshold
    with w:
        conns = [
            w.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=TS),
            w.add_connection('/cmd_vel', 'geometry_msgs/msg/Twist', typestore=TS, latching=1),
            w.add_connection('/status', 'std_msgs/msg/String', typestore=TS, callerid='/alpha'),
            w.add_connection('/status', 'std_msgs/msg/String', typestore=TS, callerid='/beta'),
        ]
        for slot, t, typename, msg in msgs:
            w.write(conns[slot], t, TS.serialize_ros1(msg, typename))


def index_pos(data):
    """The bag header's index_pos and where its value is."""
    at = data.index(b'index_pos=') + len(b'index_pos=')
    return struct.unpack_from('<Q', data, at)[0], at


def describe(path):
    data = path.read_bytes()
    pos, _ = index_pos(data)
    entry = {'size': len(data), 'index_pos': pos}
    if pos:
        with Reader(path) as r:
            entry['chunks'] = sorted(c.pos for c in r.chunk_infos)
            entry['chunk_messages'] = {
                str(c.pos): sum(c.connection_counts.values()) for c in r.chunk_infos
            }
    return entry


def main():
    out = Path(sys.argv[1])
    out.mkdir(parents=True, exist_ok=True)
    msgs = messages(11, 400)
    write(out / 'none.bag', msgs)
    write(out / 'bz2.bag', msgs, Writer.CompressionFormat.BZ2)
    write(out / 'lz4.bag', msgs, Writer.CompressionFormat.LZ4)
    data = bytearray((out / 'none.bag').read_bytes())
    pos, at = index_pos(data)
    data[at:at + 8] = struct.pack('<Q', 0)
    (out / 'unindexed.bag').write_bytes(bytes(data[:pos]))
    write(out / 'small.bag', messages(5, 12), threshold=300)
    with Writer(out / 'empty.bag') as w:
        w.add_connection('/joint_states', 'sensor_msgs/msg/JointState', typestore=TS)
    manifest = {name: describe(out / name) for name in
                ['none.bag', 'bz2.bag', 'lz4.bag', 'unindexed.bag', 'small.bag', 'empty.bag']}
    json.dump(manifest, sys.stdout)


if __name__ == '__main__':
    main()

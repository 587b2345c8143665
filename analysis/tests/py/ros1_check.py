#!/usr/bin/env python3
"""The independent reference for puma-analyze's ROS 1 reader tests
(analysis/tests/ros1.rs): what Python rosbags' rosbag1 Reader finds in a
bag.

    ros1_check.py BAG [--topic T]... [--start NS] [--stop NS]

Prints one JSON object: `topics` (per topic: its type as written in the
bag, e.g. sensor_msgs/JointState, and its message count), `start_ns`,
`end_ns` (first and last log time), `message_count`, and `messages`: every
message of Reader.messages() for the connections of the topics asked for
(all without --topic) and the time range [start, stop), in the Reader's
order, as [topic, log time ns, hex of the raw bytes].

Needs: pip install rosbags
"""

import argparse
import json
import sys

from rosbags.rosbag1 import Reader


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('bag')
    ap.add_argument('--topic', action='append', default=[])
    ap.add_argument('--start', type=int)
    ap.add_argument('--stop', type=int)
    a = ap.parse_args()
    with Reader(a.bag) as r:
        topics = {}
        for c in r.connections:
            t = topics.setdefault(c.topic, {'types': set(), 'count': 0})
            # The type as the bag writes it (rosbags normalizes to /msg/).
            t['types'].add(c.msgtype.replace('/msg/', '/'))
            t['count'] += c.msgcount
        conns = [c for c in r.connections if not a.topic or c.topic in a.topic]
        msgs = [
            [c.topic, t, bytes(raw).hex()]
            for c, t, raw in r.messages(connections=conns, start=a.start, stop=a.stop)
        ]
        times = [t for _, t, _ in r.messages()]
        out = {
            'topics': {k: {'types': sorted(v['types']), 'count': v['count']}
                       for k, v in topics.items()},
            'message_count': r.message_count,
            'start_ns': min(times) if times else None,
            'end_ns': max(times) if times else None,
            'messages': msgs,
        }
    json.dump(out, sys.stdout)


if __name__ == '__main__':
    main()

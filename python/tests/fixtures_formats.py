"""The same recording in other formats, and the other inputs the core API
tests read (owned by the core API's tests: test_read.py, test_api.py,
test_errors.py, test_host.py).

- :func:`ros1_bag_of`: an MCAP recording's messages as a ROS 1 bag (format
  2.0, Noetic types), written by Python rosbags (``cdr_to_ros1``), as
  ``rosbags-convert`` would;
- :func:`db3_of`: the same messages as a rosbag2 sqlite3 database (schema
  version 9, definitions in ``message_definitions``), the CDR bytes copied,
  as ``analysis/tests/broken_inputs.rs``'s ``db3_of`` writes it;
- :func:`service_events_bag`: ``analysis/tests/py/service_events.py``'s MCAP
  of rosbag2 service-event topics.
"""

from __future__ import annotations

import sqlite3
import subprocess
import sys
from pathlib import Path
from typing import Any, Dict, List, Tuple

#: The repository's ``analysis/tests/py`` (the Rust tests' Python fixtures).
ANALYSIS_PY: Path = Path(__file__).resolve().parents[2] / "analysis" / "tests" / "py"


def mcap_messages(path: Path) -> List[Tuple[str, str, str, bytes, int, bytes]]:
    """``(topic, schema name, schema encoding, schema text, log time, data)``
    of every message of an MCAP file, in log-time order (Python ``mcap``)."""
    from mcap.reader import make_reader

    out = []
    with open(path, "rb") as f:
        for schema, channel, m in make_reader(f).iter_messages(log_time_order=True):
            out.append((channel.topic, schema.name, schema.encoding, schema.data, m.log_time, m.data))
    return out


def ros1_bag_of(src: Path, dst: Path) -> Path:
    """``src`` (a ROS 2 MCAP recording) as a ROS 1 bag at ``dst``."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ros2 = get_typestore(Stores.ROS2_JAZZY)
    ros1 = get_typestore(Stores.ROS1_NOETIC)
    # Noetic's store of rosbags has no tf2_msgs.
    ros1.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms\n", "tf2_msgs/msg/TFMessage"))
    conns: Dict[str, Any] = {}
    w = Writer(dst)
    with w:
        for topic, ty, _, _, t, data in mcap_messages(src):
            if topic not in conns:
                conns[topic] = w.add_connection(topic, ty, typestore=ros1)
            w.write(conns[topic], t, ros2.cdr_to_ros1(data, ty))
    return dst


def db3_of(src: Path, dst: Path) -> Path:
    """``src`` (an MCAP recording of CDR messages) as a rosbag2 sqlite3
    database at ``dst`` (schema version 9)."""
    c = sqlite3.connect(dst)
    c.executescript(
        """
        CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        INSERT INTO schema VALUES (9, 'jazzy');
        CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
        CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
          serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL, type_description_hash TEXT NOT NULL);
        CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
          encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
        CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
        """
    )
    topics: Dict[str, int] = {}
    types: set = set()
    with c:
        for topic, ty, enc, text, t, data in mcap_messages(src):
            if topic not in topics:
                topics[topic] = len(topics) + 1
                c.execute("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '', '')", (topics[topic], topic, ty))
            if ty not in types:
                types.add(ty)
                c.execute(
                    "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, "
                    "type_description_hash) VALUES (?, ?, ?, '')",
                    (ty, enc, text.decode("utf-8", "replace")),
                )
            c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)", (topics[topic], t, data))
    c.close()
    return dst


def service_events_bag(dst: Path) -> Path:
    """``service_events.py``'s MCAP of service-event topics at ``dst``."""
    subprocess.run(
        [sys.executable, str(ANALYSIS_PY / "service_events.py"), str(dst), str(dst.with_suffix(".json"))],
        check=True,
        capture_output=True,
    )
    return dst

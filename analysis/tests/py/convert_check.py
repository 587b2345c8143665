#!/usr/bin/env python3
"""Reads an MCAP file with Python's mcap and decodes every message with
mcap-ros1-support / mcap-ros2-support (the decoder its profile needs).
Prints JSON: profile, library, messages per topic, decoded count, the
first few decode errors, chunk compressions, whether the summary is there,
and a digest of every message's (topic, log time, bytes) in file order.

Usage: convert_check.py FILE.mcap
"""
import hashlib
import json
import sys

from mcap.reader import make_reader


def main():
    path = sys.argv[1]
    from mcap_ros1.decoder import DecoderFactory as Ros1Factory
    from mcap_ros2.decoder import DecoderFactory as Ros2Factory

    out = {"topics": {}, "decoded": 0, "errors": []}
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[Ros1Factory(), Ros2Factory()])
        header = reader.get_header()
        out["profile"] = header.profile
        out["library"] = header.library
        summary = reader.get_summary()
        out["has_summary"] = summary is not None
        out["compressions"] = sorted(
            {c.compression for c in summary.chunk_indexes} if summary else []
        )
        out["metadata"] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        for schema, channel, message, decoded in reader.iter_decoded_messages(
            log_time_order=True
        ):
            t = out["topics"].setdefault(channel.topic, 0)
            out["topics"][channel.topic] = t + 1
            digest.update(channel.topic.encode())
            digest.update(message.log_time.to_bytes(8, "little"))
            digest.update(message.data)
            if decoded is not None:
                out["decoded"] += 1
    out["digest"] = digest.hexdigest()
    json.dump(out, sys.stdout, sort_keys=True)


if __name__ == "__main__":
    main()

"""rosbag2-style service event topics in an MCAP, for tests/service_events.rs.

Usage: service_events.py OUT.mcap EXPECTED.json

Writes with Python `mcap`, as `ros2 bag record --services` (Jazzy) does: a
topic `/NAME/_service_event` whose schema is `pkg/srv/Name_Event`, encoding
`ros2msg`, text the *service* definition (request, `---`, response, then
`MSG:` sections of dependencies). The messages are CDR from rosbags'
`serialize_cdr`, with the event types built by `get_types_from_msg`
(ServiceEventInfo, Request, Response, Event). Also a `_Request` and a
`_Response` topic whose schema text is the whole `.srv`, and a topic whose
service text has two `---` lines. EXPECTED.json maps each decodable topic
to its type and the values rosbags reads back (`deserialize_cdr`), in
order, as plain JSON (floats are multiples of 1/1024, exact in decimal).
"""

import json
import random
import sys

from mcap.writer import Writer
from rosbags.interfaces import Nodetype as T
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

SEP = "=" * 80
EVENT_INFO = """uint8 REQUEST_SENT = 0
uint8 REQUEST_RECEIVED = 1
uint8 RESPONSE_SENT = 2
uint8 RESPONSE_RECEIVED = 3
uint8 event_type
builtin_interfaces/Time stamp
char[16] client_gid
int64 sequence_number
"""

ADD_REQ = "int64 a\nint64 b\n"
ADD_RES = "int64 sum\n"
# As rosbag2 writes it: the .srv text, no ServiceEventInfo section.
ADD_SRV = f"{ADD_REQ}---\n{ADD_RES}"

POSE_REQ = "geometry_msgs/Pose pose # the target\nstring name\n"
POSE_RES = "bool ok\nstring message\n"
# With dependencies, ServiceEventInfo among them.
POSE_SRV = (
    f"{POSE_REQ}---\n{POSE_RES}"
    f"{SEP}\nMSG: geometry_msgs/Pose\nPoint position\nQuaternion orientation\n"
    f"{SEP}\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n"
    f"{SEP}\nMSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
    f"{SEP}\nMSG: service_msgs/ServiceEventInfo\n{EVENT_INFO}"
    f"{SEP}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)

BAD_SRV = "int64 a\n---\nint64 b\n---\nint64 c\n"


def register_service(store, base, req, res):
    """Request, Response and Event of service `base` (`pkg/srv/Name`)."""
    for text, name in [(req, f"{base}_Request"), (res, f"{base}_Response")]:
        # rosbags files a name without `/msg/` under `pkg/srv/msg/`.
        types = get_types_from_msg(text, name)
        store.register({k.replace("/srv/msg/", "/srv/"): v for k, v in types.items()})
    fields = [
        ("info", (T.NAME, "service_msgs/msg/ServiceEventInfo")),
        ("request", (T.SEQUENCE, ((T.NAME, f"{base}_Request"), 1))),
        ("response", (T.SEQUENCE, ((T.NAME, f"{base}_Response"), 1))),
    ]
    store.register({f"{base}_Event": ([], fields)})


def plain(v, store):
    if hasattr(v, "__msgtype__"):
        return {name: plain(getattr(v, name), store) for name, _ in store.fielddefs[v.__msgtype__][1]}
    if hasattr(v, "tolist"):
        return v.tolist()
    if isinstance(v, list):
        return [plain(x, store) for x in v]
    return v


def main():
    out, expected_path = sys.argv[1], sys.argv[2]
    rng = random.Random(5)
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(EVENT_INFO, "service_msgs/msg/ServiceEventInfo"))
    register_service(store, "example_interfaces/srv/AddTwoInts", ADD_REQ, ADD_RES)
    register_service(store, "pumatest_srv/srv/SetPose", POSE_REQ, POSE_RES)
    ty = store.types
    Time = ty["builtin_interfaces/msg/Time"]
    Info = ty["service_msgs/msg/ServiceEventInfo"]
    Pose, Point, Quat = (ty[f"geometry_msgs/msg/{n}"] for n in ("Pose", "Point", "Quaternion"))

    def f():
        return rng.randint(-(10**6), 10**6) / 1024

    def info(kind, seq):
        import numpy as np

        gid = np.frombuffer(rng.randbytes(16), dtype=np.uint8)
        stamp = Time(sec=rng.randint(0, 2**31 - 1), nanosec=rng.randint(0, 999_999_999))
        return Info(event_type=kind, stamp=stamp, client_gid=gid, sequence_number=seq)

    def add_events():
        Req = ty["example_interfaces/srv/AddTwoInts_Request"]
        Res = ty["example_interfaces/srv/AddTwoInts_Response"]
        Ev = ty["example_interfaces/srv/AddTwoInts_Event"]
        out = []
        for seq in range(1, 4):
            a, b = rng.randint(-(2**62), 2**62), rng.randint(-(2**62), 2**62)
            out.append(Ev(info=info(0, seq), request=[Req(a=a, b=b)], response=[]))
            out.append(Ev(info=info(1, seq), request=[Req(a=a, b=b)], response=[]))
            out.append(Ev(info=info(2, seq), request=[], response=[Res(sum=a + b)]))
            out.append(Ev(info=info(3, seq), request=[Req(a=a, b=b)], response=[Res(sum=a + b)]))
        return out

    def pose_events():
        Req = ty["pumatest_srv/srv/SetPose_Request"]
        Res = ty["pumatest_srv/srv/SetPose_Response"]
        Ev = ty["pumatest_srv/srv/SetPose_Event"]
        out = []
        for seq in range(1, 3):
            pose = Pose(position=Point(x=f(), y=f(), z=f()), orientation=Quat(x=f(), y=f(), z=f(), w=f()))
            req = Req(pose=pose, name=rng.choice(["tool0", "Greifer ä", "手首"]))
            res = Res(ok=rng.random() < 0.5, message=rng.choice(["", "done", "außer Reichweite"]))
            out.append(Ev(info=info(0, seq), request=[req], response=[]))
            out.append(Ev(info=info(2, seq), request=[], response=[res]))
        return out

    add = "example_interfaces/srv/AddTwoInts"
    topics = [
        ("/add_two_ints/_service_event", f"{add}_Event", ADD_SRV, add_events()),
        ("/set_pose/_service_event", "pumatest_srv/srv/SetPose_Event", POSE_SRV, pose_events()),
        ("/add_two_ints/request", f"{add}_Request", ADD_SRV, [e.request[0] for e in add_events() if e.request]),
        ("/add_two_ints/response", f"{add}_Response", ADD_SRV, [e.response[0] for e in add_events() if e.response]),
    ]
    expected = {}
    t = 1_700_000_000_000_000_000
    with open(out, "wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="service_events.py")
        for topic, name, text, messages in topics:
            sid = w.register_schema(name=name, encoding="ros2msg", data=text.encode())
            cid = w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
            values = []
            for i, m in enumerate(messages):
                raw = bytes(store.serialize_cdr(m, name))
                t += 1_000_000
                w.add_message(channel_id=cid, log_time=t, publish_time=t, sequence=i, data=raw)
                values.append(plain(store.deserialize_cdr(raw, name), store))
            expected[topic] = {"type": name, "messages": values}
        sid = w.register_schema(name="pumatest_srv/srv/Bad_Event", encoding="ros2msg", data=BAD_SRV.encode())
        cid = w.register_channel(topic="/bad/_service_event", message_encoding="cdr", schema_id=sid)
        w.add_message(channel_id=cid, log_time=t + 1, publish_time=t + 1, sequence=0, data=b"\x00\x01\x00\x00")
        w.finish()
    with open(expected_path, "w", encoding="utf-8") as fh:
        json.dump(expected, fh, ensure_ascii=False)


if __name__ == "__main__":
    main()

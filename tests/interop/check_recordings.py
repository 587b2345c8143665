#!/usr/bin/env python3
"""Check puma-record's bags with the Python ROS 2 and MCAP readers.

DIR holds the output of `puma-record --all --start-time 1700000000 -o DIR`.
For every DIR/*.mcap:

1. mcap + mcap-ros2-support (`make_reader(validate_crcs=True)` with the ROS 2
   decoder factory) decode every message of every channel; the counts per
   channel equal the summary's statistics.
2. rosbags' `AnyReader` opens the bare .mcap (default typestore ROS 2 Jazzy)
   and deserializes every message with the typestore it builds from the
   file's schemas; rosbags' own Jazzy typestore deserializes the same bytes
   to the same values.
3. The structural checks of `mcap_doctor.py` (CRCs, message and chunk
   indexes, statistics, summary offsets, footer).
4. The decoded values are what pumalab means them to be, recomputed here
   from the recorded joint states and the model attachment: /ee_pose and
   /ee_twist (and the desired ones from /joint_reference) by the forward
   kinematics of Eq. 1.3.1 in the display frame, /tf composed from
   /tf_static to tool0 lands on /ee_pose, /robot_description is URDF text
   once at the start, /joint_actual repeats
   /joint_states, applied torques within the model's limits, every stamp
   is the log time, /clock is the log time, sequences count from 1, the
   metadata and attachments name the scenario; and, when `--puma-analyze`
   names a binary that has a `cat` subcommand, every message of
   `puma-analyze cat FILE` (NDJSON: log_time, topic, type, message) equals,
   float for float, what mcap-ros2-support decoded.

Usage: check_recordings.py DIR [--puma-analyze PATH]
Needs: pip install -r .ci/requirements.txt
Exit status: 0 all pass, 1 a check failed (each failure printed), 2 usage
or setup error.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tomllib
from collections import Counter, defaultdict, deque
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

try:
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
except ImportError as exc:  # pragma: no cover - setup problem
    print(f"missing Python package ({exc}); pip install -r .ci/requirements.txt", file=sys.stderr)
    sys.exit(2)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from mcap_doctor import Doctor  # noqa: E402

TOL = 1e-9
PER_TICK = ("/joint_states", "/joint_reference", "/joint_actual", "/ee_pose", "/ee_pose_desired",
            "/ee_twist", "/ee_twist_desired")
TF_CHAIN = [("base_link", "link1"), ("link1", "link2"), ("link2", "link3"), ("link3", "tool0")]


class Report:
    """Failures of one file, by check, the first few of each kept."""

    def __init__(self, path: Path):
        self.path = path
        self.failures: dict[str, list[str]] = defaultdict(list)
        self.counts: Counter = Counter()
        self.notes: list[str] = []

    def fail(self, check: str, what: str) -> None:
        self.counts[check] += 1
        if len(self.failures[check]) < 10:
            self.failures[check].append(what)

    def check(self, check: str, ok: bool, what) -> bool:
        if not ok:
            self.fail(check, what() if callable(what) else what)
        return ok

    def text(self) -> str:
        """The failures, then a line with the verdict and what was checked."""
        lines = []
        for check, items in self.failures.items():
            lines += [f"FAIL {self.path.name}: {check}: {what}" for what in items]
            if self.counts[check] > len(items):
                lines.append(f"FAIL {self.path.name}: {check}: ... {self.counts[check] - len(items)} more")
        status = "FAILED" if self.failures else "ok"
        lines.append(f"{self.path.name}: {status} ({'; '.join(self.notes)})")
        return "\n".join(lines)


# ------------------------------------------------------------ value helpers

def stamp_ns(t) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


def same_float(a: float, b: float) -> bool:
    """Exactly equal, sign of zero included; NaN is never expected."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def diff_values(path: str, a, b) -> str | None:
    """First difference between two decoded values (objects with fields,
    dataclasses, sequences, numpy arrays, numbers, strings), or None."""
    if isinstance(a, np.ndarray):
        a = a.tolist()
    if isinstance(b, np.ndarray):
        b = b.tolist()
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        if not (isinstance(a, (list, tuple)) and isinstance(b, (list, tuple))):
            return f"{path}: {a!r} vs {b!r}"
        if len(a) != len(b):
            return f"{path}: length {len(a)} vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = diff_values(f"{path}[{i}]", x, y)
            if d:
                return d
        return None
    fa, fb = fields_of(a), fields_of(b)
    if fa is not None or fb is not None:
        if fa != fb:
            return f"{path}: fields {fa} vs {fb}"
        for f in fa:
            d = diff_values(f"{path}.{f}", getattr(a, f), getattr(b, f))
            if d:
                return d
        return None
    if isinstance(a, float) or isinstance(b, float):
        ok = isinstance(a, (int, float)) and isinstance(b, (int, float)) and same_float(float(a), float(b))
        return None if ok else f"{path}: {a!r} vs {b!r}"
    return None if a == b and type(a) is type(b) else f"{path}: {a!r} vs {b!r}"


def fields_of(v) -> list[str] | None:
    """Message field names of a decoded message object, else None."""
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return [f.name for f in dataclasses.fields(v) if not f.name.startswith("__")]
    slots = getattr(type(v), "__slots__", None)
    if slots is not None and not isinstance(v, (int, float, str, bytes)):
        return list(slots)
    return None


def diff_json(path: str, want, got) -> str | None:
    """First difference between a decoded value `want` and its JSON `got`."""
    if isinstance(want, (bytes, bytearray)):
        want = list(want)
    fw = fields_of(want)
    if fw is not None:
        if not isinstance(got, dict):
            return f"{path}: expected an object, got {got!r}"
        if set(got) != set(fw):
            return f"{path}: keys {sorted(got)}, expected {sorted(fw)}"
        for f in fw:
            d = diff_json(f"{path}.{f}", getattr(want, f), got[f])
            if d:
                return d
        return None
    if isinstance(want, (list, tuple, np.ndarray)):
        want = list(want)
        if not isinstance(got, list) or len(got) != len(want):
            return f"{path}: {got!r}, expected {len(want)} items"
        for i, (w, g) in enumerate(zip(want, got)):
            d = diff_json(f"{path}[{i}]", w, g)
            if d:
                return d
        return None
    if isinstance(want, float):
        if math.isnan(want):
            return f"{path}: NaN in the recording"
        ok = isinstance(got, (int, float)) and not isinstance(got, bool) and same_float(want, float(got))
        return None if ok else f"{path}: {got!r}, expected {want!r}"
    if isinstance(want, bool) or isinstance(got, bool):
        return None if want is got else f"{path}: {got!r}, expected {want!r}"
    if isinstance(want, int):
        # Integers must stay JSON integers: a u64 stamp as a float loses digits.
        ok = isinstance(got, int) and got == want
        return None if ok else f"{path}: {got!r}, expected the integer {want!r}"
    return None if got == want else f"{path}: {got!r}, expected {want!r}"


# ------------------------------------------------------------- kinematics

class Kinematics:
    """Eq. 1.3.1 for Table 1's chain, in the display frame (y up)."""

    def __init__(self, model: dict):
        dh, tool = model["dh"], model["tool"]
        offsets = [row["theta_offset"] for row in dh] + [tool["theta_offset"]]
        twists = [row["alpha"] for row in dh] + [tool["alpha"]]
        if dh[0]["a"] != 0 or any(t != 0 for t in twists) or \
                [round(o, 12) for o in offsets] != [0, round(-math.pi / 2, 12), 0, 0]:
            raise ValueError("the model is not Table 1's chain (a0 = 0, alphas 0, theta offsets 0, -pi/2, 0): "
                             "Eq. 1.3.1 does not apply")
        self.l1, self.l2, self.l3 = dh[1]["a"], dh[2]["a"], tool["a"]
        self.tau_max = [link["torque_limit"] for link in model["links"]]
        self.names = [link["name"] for link in model["links"]]

    def pose(self, q):
        """(x, y, alpha) in the display frame."""
        q1, q12, q123 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
        x = self.l1 * math.cos(q1) + self.l2 * math.sin(q12) + self.l3 * math.sin(q123)
        y_base = self.l1 * math.sin(q1) - self.l2 * math.cos(q12) - self.l3 * math.cos(q123)
        return x, -y_base, -(q123 - math.pi / 2)

    def twist(self, q, qd):
        """(xdot, ydot, alphadot) in the display frame: d/dt of pose()."""
        q1, q12, q123 = q[0], q[0] + q[1], q[0] + q[1] + q[2]
        w1, w12, w123 = qd[0], qd[0] + qd[1], qd[0] + qd[1] + qd[2]
        xd = -self.l1 * math.sin(q1) * w1 + self.l2 * math.cos(q12) * w12 + self.l3 * math.cos(q123) * w123
        yd_base = self.l1 * math.cos(q1) * w1 + self.l2 * math.sin(q12) * w12 + self.l3 * math.sin(q123) * w123
        return xd, -yd_base, -w123


def qmul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def qrot(q, v):
    x, y, z, w = qmul(qmul(q, (v[0], v[1], v[2], 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return x, y, z


def close(a, b, tol=TOL) -> bool:
    return len(a) == len(b) and all(abs(x - y) <= tol for x, y in zip(a, b))


def quat_of(o):
    return o.x, o.y, o.z, o.w


# ------------------------------------------------ check 4: pumalab's values

class PumalabValues:
    """Recomputes what the recorder means each message to hold."""

    name = "pumalab values"

    def __init__(self, rep: Report, kin: Kinematics):
        self.rep, self.kin = rep, kin
        self.group_time = None
        self.group: dict[str, object] = {}
        self.static = None
        self.seq: dict[str, int] = {}
        self.ticks = 0

    def feed(self, topic: str, message, decoded) -> None:
        self.rep.check(self.name, message.sequence == self.seq.get(topic, 0) + 1,
                       lambda: f"{topic}: sequence {message.sequence} after {self.seq.get(topic, 0)}")
        self.seq[topic] = message.sequence
        self.rep.check(self.name, message.publish_time == message.log_time,
                       lambda: f"{topic}: publish_time {message.publish_time} != log_time {message.log_time}")
        if message.log_time != self.group_time:
            self.flush()
            self.group_time = message.log_time
        self.rep.check(self.name, topic not in self.group, lambda: f"{topic}: two messages at {message.log_time}")
        self.group[topic] = decoded
        if topic == "/tf_static":
            self.static = decoded

    def finish(self) -> None:
        self.flush()
        self.rep.notes.append(f"{self.ticks} ticks recomputed")

    def abort(self) -> None:
        pass

    def flush(self) -> None:
        if not self.group:
            return
        g, t = self.group, self.group_time
        self.group = {}
        ck = lambda ok, what: self.rep.check(self.name, ok, lambda: f"t = {t}: {what() if callable(what) else what}")
        missing = [tp for tp in PER_TICK if tp not in g]
        if not ck(not missing, f"no {missing} at this log time (topics {sorted(g)})"):
            return
        self.ticks += 1
        for topic, m in g.items():
            if topic == "/clock":
                ck(stamp_ns(m.clock) == t, f"/clock {stamp_ns(m.clock)}")
            elif topic in ("/tf", "/tf_static"):
                for tr in m.transforms:
                    ck(stamp_ns(tr.header.stamp) == t, f"{topic} {tr.child_frame_id}: stamp {stamp_ns(tr.header.stamp)}")
            elif topic == "/robot_description":
                # std_msgs/String, no stamp: the URDF, once, at the start
                # (check_urdf.py checks what it says).
                ck(self.ticks == 1, "/robot_description after the first tick")
                ck(m.data.startswith("<?xml") and "<robot " in m.data, "/robot_description is not URDF")
            else:
                ck(stamp_ns(m.header.stamp) == t, f"{topic}: header stamp {stamp_ns(m.header.stamp)}")
        for topic in ("/ee_pose", "/ee_pose_desired", "/ee_twist", "/ee_twist_desired"):
            ck(g[topic].header.frame_id == "world", f"{topic}: frame_id {g[topic].header.frame_id!r}")

        js, ref, act = g["/joint_states"], g["/joint_reference"], g["/joint_actual"]
        q, qd, tau = list(js.position), list(js.velocity), list(js.effort)
        ck(list(js.name) == self.kin.names, f"/joint_states names {js.name}")
        ck(len(q) == len(qd) == len(tau) == 3 and all(map(math.isfinite, q + qd + tau)),
           f"/joint_states q {q}, qd {qd}, effort {tau}")
        ck(all(abs(x) <= lim for x, lim in zip(tau, self.kin.tau_max)),
           f"/joint_states effort {tau} beyond the torque limits {self.kin.tau_max}")
        for name, traj in (("/joint_reference", ref), ("/joint_actual", act)):
            ck(list(traj.joint_names) == self.kin.names and len(traj.points) == 1,
               f"{name}: joint_names {traj.joint_names}, {len(traj.points)} points")
            if len(traj.points) == 1:
                tfs = traj.points[0].time_from_start
                ck((tfs.sec, tfs.nanosec) == (0, 0), f"{name}: time_from_start {tfs}")
        p = act.points[0]
        ck((list(p.positions), list(p.velocities), list(p.effort)) == (q, qd, tau),
           "/joint_actual differs from /joint_states")
        ck(len(p.accelerations) == 3 and all(map(math.isfinite, p.accelerations)), f"/joint_actual qdd {p.accelerations}")

        r = ref.points[0]
        for topic, qq, qqd in (("/ee_pose", q, qd), ("/ee_pose_desired", list(r.positions), list(r.velocities))):
            x, y, a = self.kin.pose(qq)
            pos, o = g[topic].pose.position, g[topic].pose.orientation
            ck(close((pos.x, pos.y, pos.z), (x, y, 0.0)), lambda: f"{topic} position {(pos.x, pos.y, pos.z)}, "
                                                                  f"FK {(x, y, 0.0)}")
            want = (0.0, 0.0, math.sin(a / 2), math.cos(a / 2))
            got = quat_of(o)
            ck(close(got, want) or close(got, tuple(-w for w in want)),
               lambda: f"{topic} orientation {got}, yaw {a} wants {want}")
            tw_topic = topic.replace("pose", "twist")
            xd, yd, ad = self.kin.twist(qq, qqd)
            tw = g[tw_topic].twist
            got = (tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z)
            ck(close(got, (xd, yd, 0.0, 0.0, 0.0, ad)), lambda: f"{tw_topic} {got}, J qd {(xd, yd, ad)}")

        if "/tf" in g and self.static is not None:
            self.check_tf(g["/tf"], g["/ee_pose"], ck)

    def check_tf(self, tf, pose, ck) -> None:
        st = self.static.transforms
        if not ck(len(st) == 1 and (st[0].header.frame_id, st[0].child_frame_id) == ("world", "base_link"),
                  "/tf_static is not world -> base_link"):
            return
        chain = [(tr.header.frame_id, tr.child_frame_id) for tr in tf.transforms]
        if not ck(chain == TF_CHAIN, f"/tf chain {chain}"):
            return
        rot, pos = (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0)
        for tr in [st[0]] + list(tf.transforms):
            tt, tq = tr.transform.translation, quat_of(tr.transform.rotation)
            ck(abs(sum(c * c for c in tq) - 1.0) < 1e-12, f"{tr.child_frame_id}: quaternion {tq} not unit")
            step = qrot(rot, (tt.x, tt.y, tt.z))
            pos = tuple(p + s for p, s in zip(pos, step))
            rot = qmul(rot, tq)
        p = pose.pose.position
        ck(close(pos, (p.x, p.y, 0.0)), lambda: f"/tf world -> tool0 origin {pos}, /ee_pose {(p.x, p.y, p.z)}")
        o = pose.pose.orientation
        a = 2 * math.atan2(o.z, o.w)
        axis = qrot(rot, (1.0, 0.0, 0.0))
        ck(close(axis, (math.cos(a), math.sin(a), 0.0)), lambda: f"/tf tool0 x axis {axis}, /ee_pose yaw {a}")


# ---------------------------------------------- check 4: puma-analyze cat

def supports_cat(exe: Path) -> bool:
    try:
        r = subprocess.run([str(exe), "cat", "--help"], capture_output=True, text=True, timeout=60, check=False)
    except OSError:
        return False
    return r.returncode == 0 and "Usage" in r.stdout


class CatComparison:
    """Compares `puma-analyze cat FILE` with mcap-ros2-support's decoding,
    message by message on each topic (any interleaving of topics)."""

    name = "puma-analyze cat"

    def __init__(self, rep: Report, exe: Path, path: Path):
        self.rep = rep
        self.proc = subprocess.Popen([str(exe), "cat", str(path)], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.ours: dict[str, deque] = defaultdict(deque)
        self.theirs: dict[str, deque] = defaultdict(deque)
        self.compared = 0
        self.lines = 0
        self.broken = False

    def _read_line(self) -> bool:
        line = self.proc.stdout.readline()
        if not line:
            return False
        self.lines += 1
        try:
            rec = json.loads(line)
            topic = rec["topic"]
        except (ValueError, KeyError, TypeError) as exc:
            if not self.broken:
                self.rep.fail(self.name, f"line {self.lines} is not {{log_time, topic, type, message}} JSON ({exc}): {line[:200]!r}")
            self.broken = True
            return True
        self.theirs[topic].append(rec)
        self._match(topic)
        return True

    def feed(self, topic: str, schema_name: str, message, decoded) -> None:
        if self.broken:
            return
        self.ours[topic].append((schema_name, message, decoded))
        while not self.theirs[topic] and self._read_line():
            pass
        self._match(topic)

    def _match(self, topic: str) -> None:
        ours, theirs = self.ours[topic], self.theirs[topic]
        while ours and theirs:
            schema_name, message, decoded = ours.popleft()
            rec = theirs.popleft()
            self.compared += 1
            where = f"{topic} #{message.sequence}"
            log_time = rec.get("log_time")
            self.rep.check(self.name, isinstance(log_time, int) and log_time == message.log_time,
                           lambda: f"{where}: log_time {rec.get('log_time')!r}, file has {message.log_time}")
            self.rep.check(self.name, rec.get("type") == schema_name, lambda: f"{where}: type {rec.get('type')!r}, file has {schema_name}")
            for key in ("publish_time", "sequence"):
                if key in rec:
                    self.rep.check(self.name, rec[key] == getattr(message, key),
                                   lambda: f"{where}: {key} {rec[key]!r}, file has {getattr(message, key)}")
            d = diff_json("message", decoded, rec.get("message"))
            self.rep.check(self.name, d is None, lambda: f"{where}: {d}")

    def abort(self) -> None:
        """Stops `cat` when the messages cannot all be compared."""
        self.proc.kill()
        self.proc.communicate()

    def finish(self) -> None:
        if not self.broken:
            while self._read_line():
                pass
        self.proc.stdout.close()
        err = self.proc.stderr.read()
        code = self.proc.wait()
        self.rep.check(self.name, code == 0, lambda: f"exit status {code}: {err.strip()[:500]}")
        left_ours = {t: len(q) for t, q in self.ours.items() if q}
        left_theirs = {t: len(q) for t, q in self.theirs.items() if q}
        self.rep.check(self.name, not left_ours, lambda: f"messages cat did not print: {left_ours}")
        self.rep.check(self.name, not left_theirs, lambda: f"messages cat printed that the file lacks: {left_theirs}")
        self.rep.notes.append(f"puma-analyze cat: {self.compared} messages compared")


# ------------------------------------------------------------- the checks

def attachments_and_metadata(rep: Report, path: Path):
    with path.open("rb") as f:
        reader = make_reader(f)
        att = {a.name: a for a in reader.iter_attachments()}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    ck = lambda ok, what: rep.check("inputs", ok, what)
    model = scenario = None
    if ck({"model.toml", "scenario.toml"} <= att.keys(), f"attachments {sorted(att)}"):
        model = tomllib.loads(att["model.toml"].data.decode())
        scenario = tomllib.loads(att["scenario.toml"].data.decode())
        ck(scenario.get("name") == path.stem, f"scenario.toml name {scenario.get('name')!r}, file {path.stem}")
    ck(meta.get("rosbag2", {}).get("ROS_DISTRO") == "jazzy", f"rosbag2 metadata {meta.get('rosbag2')}")
    md = meta.get("pumalab", {})
    ck(md.get("scenario") == path.stem, f"pumalab metadata scenario {md.get('scenario')!r}")
    return model, md


def check_mcap_ros2(rep: Report, path: Path, consumers) -> None:
    """Check 1, feeding every decoded message to the check-4 consumers."""
    name = "mcap-ros2-support"
    counts: Counter = Counter()
    first = None
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if not rep.check(name, summary is not None and summary.statistics is not None, "no summary statistics"):
            for c in consumers:
                c.abort()
            return
        try:
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=False):
                counts[channel.id] += 1
                first = message.log_time if first is None else min(first, message.log_time)
                rep.check(name, schema is not None and schema.encoding == "ros2msg" and channel.message_encoding == "cdr",
                          lambda: f"{channel.topic}: encodings {channel.message_encoding}/{schema and schema.encoding}")
                for c in consumers:
                    if isinstance(c, CatComparison):
                        c.feed(channel.topic, schema.name, message, decoded)
                    else:
                        c.feed(channel.topic, message, decoded)
        except Exception as exc:  # noqa: BLE001 - any decoder failure is a finding
            rep.fail(name, f"decoding failed after {sum(counts.values())} messages: {type(exc).__name__}: {exc}")
            for c in consumers:
                c.abort()
            return
    stats = summary.statistics
    want = {k: v for k, v in stats.channel_message_counts.items() if v}
    rep.check(name, dict(counts) == want, lambda: f"decoded per channel {dict(counts)}, statistics {want}")
    rep.check(name, sum(counts.values()) == stats.message_count,
              lambda: f"decoded {sum(counts.values())} messages, statistics {stats.message_count}")
    rep.notes.append(f"mcap-ros2-support decoded {sum(counts.values())} messages")
    for c in consumers:
        c.finish()


def check_rosbags(rep: Report, path: Path, jazzy) -> None:
    """Check 2."""
    name = "rosbags"
    counts: Counter = Counter()
    try:
        with AnyReader([path], default_typestore=jazzy) as reader:
            want = Counter({c.topic: c.msgcount for c in reader.connections})
            for conn, timestamp, raw in reader.messages(connections=reader.connections):
                counts[conn.topic] += 1
                own = reader.deserialize(raw, conn.msgtype)
                ref = jazzy.deserialize_cdr(raw, conn.msgtype)
                d = diff_values("msg", own, ref)
                rep.check(name, d is None, lambda: f"{conn.topic} at {timestamp}: the file's schema and Jazzy's "
                                                   f"decode differently: {d}")
    except Exception as exc:  # noqa: BLE001 - any reader failure is a finding
        rep.fail(name, f"{type(exc).__name__}: {exc} (after {sum(counts.values())} messages)")
        return
    rep.check(name, counts == want, lambda: f"read per topic {dict(counts)}, connections say {dict(want)}")
    rep.notes.append(f"rosbags read {sum(counts.values())}")


def check_file(path: Path, analyze: Path | None) -> tuple[bool, str]:
    """All checks of one file: (passed, report text)."""
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    rep = Report(path)
    # 3. structure
    problems = Doctor(path).run()
    for p in problems:
        rep.fail("structure", p)
    if not problems:
        rep.notes.append("structure ok")
    # 2. rosbags
    check_rosbags(rep, path, jazzy)
    # 1 and 4. mcap-ros2-support, with pumalab's values and puma-analyze cat
    model, md = attachments_and_metadata(rep, path)
    consumers = []
    if model is not None:
        try:
            consumers.append(PumalabValues(rep, Kinematics(model)))
        except (KeyError, ValueError) as exc:
            rep.fail("pumalab values", f"model.toml: {exc}")
    if analyze is not None:
        consumers.append(CatComparison(rep, analyze, path))
    check_mcap_ros2(rep, path, consumers)
    return not rep.failures, rep.text()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", type=Path, help="directory of puma-record --all output")
    parser.add_argument("--puma-analyze", type=Path, metavar="PATH",
                        help="puma-analyze binary; its `cat` output is compared when it has that subcommand")
    args = parser.parse_args()
    files = sorted(args.dir.glob("*.mcap"))
    if not files:
        print(f"{args.dir}: no .mcap files", file=sys.stderr)
        return 2
    analyze = args.puma_analyze
    if analyze is not None and not supports_cat(analyze):
        print(f"note: {analyze} has no `cat` subcommand yet: the comparison with puma-analyze cat is skipped")
        analyze = None
    elif analyze is None:
        print("note: no --puma-analyze given: the comparison with puma-analyze cat is skipped")
    # One process per file, as many at once as there are CPUs, largest first.
    with ProcessPoolExecutor(max_workers=min(len(files), os.cpu_count() or 1)) as pool:
        jobs = {p: pool.submit(check_file, p, analyze) for p in sorted(files, key=lambda p: -p.stat().st_size)}
        results = [jobs[p].result() for p in files]
    for _, text in results:
        print(text)
    ok = [passed for passed, _ in results]
    print(f"checked {len(files)} recordings: {sum(ok)} ok, {len(ok) - sum(ok)} failed"
          f"{'' if analyze else ' (puma-analyze cat not compared)'}")
    return 0 if all(ok) else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Baseline for the analyze benchmark: the core statistics of `puma-analyze
analyze` computed in Python with `mcap` + `mcap-ros2-support` on the same
file (tracking error per joint and operational axis: RMS, mean, std,
max |e| and when; samples over the velocity, acceleration and torque
limits). Prints JSON. Usage: analyze_baseline.py FILE.mcap
"""
import json
import math
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


class Acc:
    def __init__(self):
        self.n = 0
        self.mean = 0.0
        self.m2 = 0.0
        self.sumsq = 0.0
        self.max_abs = -1.0
        self.t_max = float("nan")

    def push(self, t, e):
        self.n += 1
        d = e - self.mean
        self.mean += d / self.n
        self.m2 += d * (e - self.mean)
        self.sumsq += e * e
        if abs(e) > self.max_abs:
            self.max_abs, self.t_max = abs(e), t

    def out(self):
        n = max(self.n, 1)
        return {"rms": math.sqrt(self.sumsq / n), "mean": self.mean, "std": math.sqrt(max(self.m2 / n, 0.0)),
                "max_abs": self.max_abs, "t_max_abs": self.t_max, "samples": self.n}


def yaw(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def main(path):
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        t0 = summary.statistics.message_start_time
        meta = {}
        for m in reader.iter_metadata():
            if m.name == "pumalab":
                meta = m.metadata
        lim = {k: json.loads(meta[k]) for k in ("limits.qd_max_radps", "limits.qdd_max_radps2", "limits.tau_max_nm")}
        joint = [Acc() for _ in range(3)]
        ops = [Acc() for _ in range(3)]
        over = {"velocity": [0] * 3, "acceleration": [0] * 3, "torque": [0] * 3}
        act, ref, pose, pose_d = {}, {}, {}, {}
        topics = ["/joint_actual", "/joint_reference", "/ee_pose", "/ee_pose_desired"]
        for _schema, _channel, message, msg in reader.iter_decoded_messages(topics=topics):
            topic = _channel.topic
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            t = (stamp - t0) * 1e-9
            if topic == "/joint_actual":
                p = msg.points[0]
                for j in range(3):
                    if abs(p.velocities[j]) > lim["limits.qd_max_radps"][j]:
                        over["velocity"][j] += 1
                    if abs(p.accelerations[j]) > lim["limits.qdd_max_radps2"][j]:
                        over["acceleration"][j] += 1
                act[stamp] = list(p.positions)
            elif topic == "/joint_reference":
                p = msg.points[0]
                for j in range(3):
                    if abs(p.effort[j]) > lim["limits.tau_max_nm"][j]:
                        over["torque"][j] += 1
                ref[stamp] = list(p.positions)
            elif topic == "/ee_pose":
                pose[stamp] = (msg.pose.position.x, msg.pose.position.y, yaw(msg.pose.orientation))
            else:
                pose_d[stamp] = (msg.pose.position.x, msg.pose.position.y, yaw(msg.pose.orientation))
            # Pair as soon as both sides of a stamp are there (bounded memory).
            for a, r, accs, wrap in ((act, ref, joint, False), (pose, pose_d, ops, True)):
                if stamp in a and stamp in r:
                    qa, qr = a.pop(stamp), r.pop(stamp)
                    for i in range(3):
                        e = qr[i] - qa[i]
                        if wrap and i == 2:
                            e = (e + math.pi) % (2 * math.pi) - math.pi
                        accs[i].push(t, e)
        print(json.dumps({"joint": [a.out() for a in joint], "operational": [a.out() for a in ops], "samples_over": over}))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])

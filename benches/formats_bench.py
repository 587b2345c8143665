#!/usr/bin/env python3
"""Benchmark of `puma-analyze analyze` on the same 20-minute, 1 kHz joint
log in every format (issue 11), measured side by side in one run: a ROS 1
bag (uncompressed and lz4 chunks), a rosbag2 sqlite3 bag and a rosbag2 MCAP
bag, all written by Python rosbags (analysis/tests/py/same_joints.py:
/joint_states and /joint_reference, 2 x N messages), with Python rosbags
reading and deserializing every message of the same files as the baseline.
Prints a Markdown table for BENCHMARKS.md with the load average.

Usage: benches/formats_bench.py [--bin DIR] [--n N] [--work DIR] [--skip-python]
  --bin DIR   directory holding a release puma-analyze (default target/release)
  --n N       messages per topic (default 1200000: 20 minutes at 1 kHz)
"""
import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

from benchlib import loadavg, run

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


BASELINE = r"""
import sys
from pathlib import Path
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
n = 0
with AnyReader([Path(sys.argv[1])], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as r:
    for conn, t, raw in r.messages():
        r.deserialize(raw, conn.msgtype)
        n += 1
print(n)
"""


def make(work, n):
    work.mkdir(parents=True, exist_ok=True)
    marker = work / f"done-{n}"
    if marker.exists():
        return
    for p in ["joints.bag", "joints_db3", "joints_mcap", "joints_none.bag"]:
        q = work / p
        if q.is_dir():
            shutil.rmtree(q)
        elif q.exists():
            q.unlink()
    subprocess.run(
        [sys.executable, str(ROOT / "analysis/tests/py/same_joints.py"), str(work), str(n)],
        check=True,
    )
    # The uncompressed ROS 1 variant: the same bag converted by rosbags'
    # own tooling is not available offline, so write it again uncompressed.
    env = dict(os.environ, SAME_JOINTS_ROS1_COMPRESSION="none")
    tmp = work / "none"
    tmp.mkdir(exist_ok=True)
    subprocess.run(
        [sys.executable, str(ROOT / "analysis/tests/py/same_joints.py"), str(tmp), str(n), "--ros1-only"],
        check=True,
        env=env,
    )
    (tmp / "joints.bag").rename(work / "joints_none.bag")
    shutil.rmtree(tmp)
    marker.touch()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"))
    ap.add_argument("--n", type=int, default=1_200_000)
    ap.add_argument("--work", default="/tmp/pumalab-formats-bench")
    ap.add_argument("--skip-python", action="store_true")
    a = ap.parse_args()
    work = Path(a.work)
    make(work, a.n)
    exe = str(Path(a.bin) / "puma-analyze")
    inputs = [
        ("ROS 1 bag, uncompressed", work / "joints_none.bag"),
        ("ROS 1 bag, lz4 chunks", work / "joints.bag"),
        ("rosbag2 sqlite3", work / "joints_db3"),
        ("rosbag2 MCAP (rosbags: uncompressed)", work / "joints_mcap"),
    ]
    before = loadavg()
    rows = []
    for name, path in inputs:
        cmd = [exe, "analyze", "--json", "--actual", "/joint_states",
               "--reference", "/joint_reference", str(path)]
        best = min((run(cmd, ok=(0, 3)) for _ in range(3)), key=lambda r: r.wall_s)
        py = None
        if not a.skip_python and "MCAP" not in name:
            py = run([sys.executable, "-c", BASELINE, str(path)])
        rows.append((name, path, best, py))
    msgs = 2 * a.n
    print(f"{msgs} messages per file ({a.n} per topic); load average {before} before, {loadavg()} after\n")
    print("| input | size | analyze wall (best of 3) | M msg/s | user s | peak RSS | rosbags read + deserialize | speed-up |")
    print("|---|---|---|---|---|---|---|---|")
    for name, path, m, py in rows:
        wall, rss, user = m.wall_s, m.rss_mib, m.user_s
        size = sum(f.stat().st_size for f in ([path] if path.is_file() else path.iterdir()))
        pys = f"{py.wall_s:.1f} s, {py.rss_mib:.0f} MiB" if py else "-"
        ratio = f"{py.wall_s / wall:.0f}x" if py else "-"
        print(f"| {name} | {size / 2**20:.0f} MiB | {wall:.2f} s | {msgs / wall / 1e6:.2f} | {user:.2f} | {rss:.0f} MiB | {pys} | {ratio} |")


if __name__ == "__main__":
    main()

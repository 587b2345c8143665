#!/usr/bin/env python3
"""Benchmark of puma-analyze on a one-hour 1 kHz pumalab recording, with
the Python baseline (analyze_baseline.py: mcap + mcap-ros2-support) measured
in the same run. Prints a Markdown table for BENCHMARKS.md.

Usage: benches/analyze_bench.py [--bin DIR] [--seconds S] [--work DIR] [--skip-python]
  --bin DIR      directory holding release puma-record and puma-analyze
                 (default: target/release)
  --seconds S    simulated duration of the recording (default 3600)
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def run(cmd, **kw):
    """Runs cmd, returns (wall s, peak RSS MiB, stdout bytes)."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)
    out = p.stdout.read()
    err = p.stderr.read()
    _, status, ru = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) not in (0, 3):
        sys.exit(f"{' '.join(map(str, cmd))} failed: {err.decode(errors='replace')}")
    return dt, ru.ru_maxrss / 1024.0, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(HERE.parent / "target" / "release"))
    ap.add_argument("--seconds", type=float, default=3600.0)
    ap.add_argument("--work", default="/tmp/pumalab-bench")
    ap.add_argument("--skip-python", action="store_true")
    a = ap.parse_args()
    b = Path(a.bin)
    work = Path(a.work)
    work.mkdir(parents=True, exist_ok=True)
    f = work / f"proj2_{int(a.seconds)}s.mcap"
    if not f.exists():
        dt, rss, _ = run([b / "puma-record", "proj2_tuned", "--set", f"duration={a.seconds}", "--start-time", "1700000000", "-q", "-o", f])
        print(f"recorded {f} in {dt:.1f} s (peak RSS {rss:.0f} MiB)", file=sys.stderr)
    size = f.stat().st_size
    info = min(run([b / "puma-analyze", "info", f])[0] for _ in range(5))
    info_rss = run([b / "puma-analyze", "info", f])[1]
    best = None
    for _ in range(2):
        dt, rss, out = run([b / "puma-analyze", "analyze", "--json", f])
        if best is None or dt < best[0]:
            best = (dt, rss, out)
    dt, rss, out = best
    rep = json.loads(out)
    msgs = rep["messages"]
    fig_dir = work / "figures"
    fig_t, fig_rss, fig_out = run([b / "puma-analyze", "figures", "--json", "-o", fig_dir, f])
    n_figs = len(json.loads(fig_out))
    rows = [
        ("file", f"{size / 1e6:.0f} MB, {a.seconds:.0f} s simulated at 1 kHz"),
        ("info (reads the summary)", f"{info:.3f} s, peak RSS {info_rss:.0f} MiB"),
        ("analyze --json", f"{dt:.2f} s for {msgs} messages = {msgs / dt / 1e6:.2f} M msg/s, peak RSS {rss:.0f} MiB"),
        ("figures (analysis + render)", f"{fig_t:.2f} s for {n_figs} figures ({fig_t / max(n_figs, 1):.2f} s per figure incl. the pass over the log), peak RSS {fig_rss:.0f} MiB"),
    ]
    if not a.skip_python:
        pt, prss, _ = run([sys.executable, HERE / "analyze_baseline.py", f])
        rows.append(("Python baseline (mcap + mcap-ros2-support)", f"{pt:.1f} s = {msgs / pt / 1e3:.0f} k msg/s, peak RSS {prss:.0f} MiB"))
        rows.append(("analyze speed-up over Python", f"{pt / dt:.1f}x"))
    print("| measurement | result |\n|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()

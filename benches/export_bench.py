#!/usr/bin/env python3
"""Benchmark of `puma-analyze export` against `puma-analyze analyze` of the
same file in the same run (issue 13, goal 1), Parquet and CSV, best of N,
interleaved. With --baseline, the same exports by another build of
puma-analyze run alongside, and both builds' files are compared byte for
byte.

The file is a 20-minute proj2_tuned recording (8.58 M messages), recorded
once with puma-record if it is missing.

Prints a Markdown table for BENCHMARKS.md with the load average.

Usage: benches/export_bench.py [--bin DIR] [--baseline FILE] [--file MCAP] [--repeat N]
  --bin DIR        directory holding release puma-record and puma-analyze
                   (default target/release)
  --baseline FILE  another puma-analyze binary (e.g. a build of an older commit)
  --file MCAP      the log (default target/bench/p2_20min.mcap)
  --repeat N       runs of each command (default 3)
"""
import argparse
import json
import filecmp
import shutil
import subprocess
import sys
from pathlib import Path

from benchlib import loadavg, run

ROOT = Path(__file__).resolve().parent.parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"))
    ap.add_argument("--baseline")
    ap.add_argument("--file", default=str(ROOT / "target" / "bench" / "p2_20min.mcap"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--work", default="/tmp/pumalab-export-bench")
    a = ap.parse_args()
    log = Path(a.file)
    analyze = str(Path(a.bin) / "puma-analyze")
    if not log.exists():
        log.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(
            [str(Path(a.bin) / "puma-record"), "proj2_tuned", "--set", "duration=1200",
             "-q", "-o", str(log)],
            check=True,
        )
    info = subprocess.run([analyze, "info", "--json", str(log)], check=True,
                          capture_output=True, text=True).stdout
    messages = json.loads(info)["messages"]
    work = Path(a.work)
    bins = {"this build": analyze}
    if a.baseline:
        bins["baseline"] = a.baseline
    commands = {("analyze --json", "this build"): [analyze, "analyze", "--json", str(log)]}
    for who, b in bins.items():
        for fmt in ("parquet", "csv"):
            out = work / f"{who.replace(' ', '_')}-{fmt}"
            commands[(f"export {fmt}", who)] = [b, "export", str(log), "-o", str(out),
                                                "--format", fmt, "--force", "-q"]
    before = loadavg()
    best = {}
    for _ in range(a.repeat):
        for key, cmd in commands.items():
            r = run(cmd)
            if key not in best or r.wall_s < best[key].wall_s:
                best[key] = r
    after = loadavg()
    same = ""
    if a.baseline:
        for fmt in ("parquet", "csv"):
            x, y = work / f"this_build-{fmt}", work / f"baseline-{fmt}"
            names = sorted(p.name for p in x.iterdir())
            if names != sorted(p.name for p in y.iterdir()):
                sys.exit(f"{fmt}: the builds wrote different files")
            _, mismatch, errors = filecmp.cmpfiles(x, y, names, shallow=False)
            if mismatch or errors:
                sys.exit(f"{fmt}: files differ between the builds: {mismatch + errors}")
        same = "; every file byte-identical between the builds"
    base = best[("analyze --json", "this build")].wall_s
    print(f"{log.name}: {messages} messages, {log.stat().st_size / 1e6:.0f} MB; "
          f"best of {a.repeat}; load average {before} before, {after} after{same}\n")
    print("| command | build | wall | CPU (user+sys) | M msg/s (wall) | peak RSS | wall / analyze's |")
    print("|---|---|---|---|---|---|---|")
    for (what, who), r in best.items():
        print(f"| {what} | {who} | {r.wall_s:.2f} s | {r.user_s + r.sys_s:.2f} s | "
              f"{messages / r.wall_s / 1e6:.2f} | {r.rss_mib:.0f} MiB | {r.wall_s / base:.2f}x |")
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()

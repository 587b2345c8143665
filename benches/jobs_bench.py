#!/usr/bin/env python3
"""Benchmark of `puma-analyze analyze DIR --table` over many logs with
`--jobs 1` and `--jobs 2` (issue 13, goal 2), in one run, interleaved,
best of 3; checks that both write the same table. The logs are short
pumalab recordings (proj2_tuned, a different duration each so that they
differ), recorded once into the work directory.

Prints a Markdown table for BENCHMARKS.md with the load average.

Usage: benches/jobs_bench.py [--bin DIR] [--files N] [--seconds S] [--work DIR]
  --bin DIR    directory holding release puma-record and puma-analyze
               (default target/release)
  --files N    logs (default 100)
  --seconds S  simulated seconds of the first log (default 20; log k has S + k/10)
"""
import argparse
import subprocess
import sys
from pathlib import Path

from benchlib import loadavg, run

ROOT = Path(__file__).resolve().parent.parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"))
    ap.add_argument("--files", type=int, default=100)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--work", default="/tmp/pumalab-jobs-bench")
    a = ap.parse_args()
    work = Path(a.work)
    runs = work / f"runs-{a.files}-{a.seconds}"
    record = str(Path(a.bin) / "puma-record")
    analyze = str(Path(a.bin) / "puma-analyze")
    if not (runs / "done").exists():
        runs.mkdir(parents=True, exist_ok=True)
        for k in range(a.files):
            subprocess.run(
                [record, "proj2_tuned", "--set", f"duration={a.seconds + k / 10}",
                 "--start-time", "1700000000", "-q", "--force",
                 "-o", str(runs / f"run{k:03}.mcap")],
                check=True,
            )
        (runs / "done").touch()
    size = sum(f.stat().st_size for f in runs.glob("*.mcap"))
    before = loadavg()
    best = {}
    tables = {}
    for _ in range(3):
        for jobs in (1, 2):
            table = work / f"table{jobs}.csv"
            r = run([analyze, "analyze", "--jobs", str(jobs), "--table", str(table), str(runs)])
            if jobs not in best or r.wall_s < best[jobs].wall_s:
                best[jobs] = r
            tables[jobs] = table.read_bytes()
    if tables[1] != tables[2]:
        sys.exit("--jobs 1 and --jobs 2 wrote different tables")
    print(f"{a.files} logs, {size / 2**20:.0f} MiB; best of 3; load average {before} before, {loadavg()} after; tables identical\n")
    print("| --jobs | wall s | CPU s | peak RSS | speed-up over --jobs 1 |")
    print("|---|---|---|---|---|")
    for jobs in (1, 2):
        m = best[jobs]
        wall = m.wall_s
        print(f"| {jobs} | {wall:.2f} | {m.user_s + m.sys_s:.2f} | {m.rss_mib:.0f} MiB | {best[1].wall_s / wall:.2f}x |")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""A/B of two puma-analyze builds on one log: `analyze --json`, `export`
(Parquet) and `cat --topic /joint_states`, interleaved, best of N, stdout
compared. Usage: ab_bench.py OLD_BINARY NEW_BINARY FILE [N=3]; prints a
Markdown table for BENCHMARKS.md (temporary outputs go under /tmp)."""
import subprocess, sys, time, os, tempfile, shutil
old, new, f = sys.argv[1], sys.argv[2], sys.argv[3]
n = int(sys.argv[4]) if len(sys.argv) > 4 else 3
tasks = {
    "analyze --json": lambda b, d: [b, "analyze", f, "--json"],
    "export (parquet)": lambda b, d: [b, "export", f, "-o", d, "--force"],
    "cat --topic /joint_states": lambda b, d: [b, "cat", f, "--topic", "/joint_states"],
}
best = {(t, w): 1e9 for t in tasks for w in ("old", "new")}
outs = {}
for i in range(n):
    for t, cmd in tasks.items():
        for w, b in (("old", old), ("new", new)) if i % 2 == 0 else (("new", new), ("old", old)):
            d = tempfile.mkdtemp()
            t0 = time.perf_counter()
            r = subprocess.run(cmd(b, d), stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
            dt = time.perf_counter() - t0
            if t != "export (parquet)":
                outs.setdefault(t, {})[w] = r.stdout
            shutil.rmtree(d)
            best[(t, w)] = min(best[(t, w)], dt)
load = os.getloadavg()
print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}; best of {n}, interleaved")
print("| task | old s | new s | new / old | same stdout |\n|---|---|---|---|---|")
for t in tasks:
    o, nw = best[(t, "old")], best[(t, "new")]
    same = "" if t not in outs else ("yes" if outs[t]["old"] == outs[t]["new"] else "NO")
    print(f"| `{t}` | {o:.3f} | {nw:.3f} | {nw/o:.3f} | {same} |")

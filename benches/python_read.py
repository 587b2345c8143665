#!/usr/bin/env python3
"""The Python package's speed and memory (issue 22, section 3), every figure
a ratio against a baseline measured in the same run, one after the other.

Per FILE (an MCAP, a ROS 1 bag or a rosbag2 ``.db3``; a ``.db3`` is given
to rosbags as its bag directory):

- ``pumalab.read(FILE)`` of every topic, then ``polars.DataFrame`` of each
  table (best of N): messages/s, and the ratio against the release
  ``puma-analyze analyze FILE --json`` wall time (best of N);
- rosbags decoding every message (``AnyReader``, ``deserialize`` each;
  once; with ``--rosbags-seconds S`` only the messages of the log's first
  S seconds, the speed-ups then being ratios of rates, rosbags' open
  left out of its rate): the speed-up of
  ``pumalab.read`` over it;
- ``/joint_states`` as a DataFrame: ``pumalab.read(FILE,
  "/joint_states")[...].to_polars()`` (best of N) against rosbags
  (``AnyReader`` on that connection only, deserialize, pandas; once), and
  against the floor (best of N): for MCAP, libzstd (python-zstandard)
  decompressing every chunk's bytes already in memory, one thread (the
  chunk records are collected with ``mcap``'s ``StreamReader``, not
  timed); for a ROS 1 bag (uncompressed chunks: nothing to decompress),
  reading the file's bytes; for a ``.db3``, Python ``sqlite3`` fetching
  every row of that topic (``SELECT timestamp, data FROM messages WHERE
  topic_id = ?``);
- the peak RSS of ``pumalab.read(FILE)`` in a fresh interpreter
  (the kernel's ``VmHWM`` after the read, as ``ru_maxrss`` would give in a
  process not forked from a larger one; ``import pumalab`` only, no pyarrow
  before it) against the Arrow payload (the sum of ``pa.table(t).nbytes``):
  RSS / (1.5 x payload + 50 MB).

With ``--fleet DIR`` (logs): ``pumalab.table(paths, jobs=1)`` against
``jobs=2`` (interleaved, best of N) and ``jobs=2`` against ``puma-analyze
analyze DIR --jobs 2 --table T.parquet``; when ``pumalab.ray`` /
``pumalab.dask`` import, their ``analyze_bags`` on 1 and 2 workers
(cluster start-up not timed), and ``pumalab.ray.read_bags`` against
``ray.data.read_mcap`` on the first MCAP FILE.

Prints a Markdown table per part, then one JSON document of every figure.

Usage: benches/python_read.py [--bin DIR] [--repeat N] [--fleet DIR]
                              [--skip-rosbags] [--rosbags-seconds S]
                              [--no-engines] FILE...
  --bin DIR  directory of the release puma-analyze (default target/release)
"""
import argparse
import gc
import json
import os
import resource
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import loadavg, run

import pumalab

ROOT = Path(__file__).resolve().parent.parent
MB = 1e6


def best_of(n, fn):
    """(best wall s, last result) of n calls of fn."""
    best, out = float("inf"), None
    for _ in range(n):
        out = None
        gc.collect()
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def kind(path):
    s = str(path)
    if s.endswith(".mcap"):
        return "mcap"
    if s.endswith(".bag"):
        return "ros1"
    if s.endswith(".db3"):
        return "db3"
    sys.exit(f"{path}: not an .mcap, .bag or .db3 file")


def rosbags_path(path):
    """What rosbags' AnyReader opens for FILE: a .db3's bag directory."""
    p = Path(path)
    if p.suffix == ".db3":
        if not (p.parent / "metadata.yaml").exists():
            sys.exit(f"{p}: rosbags needs the bag directory's metadata.yaml beside it")
        return p.parent
    return p


def read_all(path):
    """pumalab.read of every topic, then polars of each table; the time of
    each step and the messages."""
    import polars as pl

    t0 = time.perf_counter()
    tables = pumalab.read(path)
    t1 = time.perf_counter()
    frames = {k: pl.DataFrame(t) for k, t in tables.items()}
    t2 = time.perf_counter()
    rows = sum(f.height for f in frames.values())
    return {"read_s": t1 - t0, "polars_s": t2 - t1, "rows": rows}


def joint_states_pumalab(path):
    df = pumalab.read(path, "/joint_states")["/joint_states"].to_polars()
    return df.height


def rosbags_typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def window(r, seconds):
    """AnyReader.messages' start/stop keywords for the first `seconds` of the log."""
    return {} if seconds is None else {"start": r.start_time, "stop": r.start_time + int(seconds * 1e9)}


def rosbags_all(path, seconds=None):
    """rosbags decoding every message (of the first `seconds`); messages."""
    from rosbags.highlevel import AnyReader

    n = 0
    t0 = time.perf_counter()
    with AnyReader([rosbags_path(path)], default_typestore=rosbags_typestore()) as r:
        opened = time.perf_counter() - t0
        for conn, _t, raw in r.messages(**window(r, seconds)):
            r.deserialize(raw, conn.msgtype)
            n += 1
    return n, opened


def rosbags_joint_states(path, seconds=None):
    """/joint_states (of the first `seconds`) as a pandas DataFrame through rosbags; rows."""
    import pandas as pd
    from rosbags.highlevel import AnyReader

    cols = {"log_time_ns": []}
    t0 = time.perf_counter()
    with AnyReader([rosbags_path(path)], default_typestore=rosbags_typestore()) as r:
        opened = time.perf_counter() - t0
        conns = [c for c in r.connections if c.topic == "/joint_states"]
        for conn, t, raw in r.messages(connections=conns, **window(r, seconds)):
            m = r.deserialize(raw, conn.msgtype)
            cols["log_time_ns"].append(t)
            for field in ("position", "velocity", "effort"):
                for name, v in zip(m.name, getattr(m, field)):
                    cols.setdefault(f"{field}.{name}", []).append(float(v))
    return len(pd.DataFrame(cols)), opened


def mcap_chunks(path):
    """Every chunk record of an MCAP (compressed bytes in memory)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    with open(path, "rb") as f:
        return [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]


def floor_fn(path):
    """(what the floor is, a function timing it) for FILE's format."""
    k = kind(path)
    if k == "mcap":
        import zstandard

        chunks = mcap_chunks(path)
        if any(c.compression not in ("zstd", "") for c in chunks):
            sys.exit(f"{path}: chunks other than zstd or none")
        d = zstandard.ZstdDecompressor()

        def mcap_floor():
            total = 0
            for c in chunks:
                if c.compression == "zstd":
                    total += len(d.decompress(c.data, max_output_size=c.uncompressed_size))
                else:
                    total += len(c.data)
            return total

        return f"libzstd decompressing {len(chunks)} chunks in memory, one thread", mcap_floor
    if k == "ros1":

        def ros1_floor():
            total = 0
            with open(path, "rb", buffering=0) as f:
                while b := f.read(1 << 22):
                    total += len(b)
            return total

        return "reading the file (uncompressed chunks)", ros1_floor

    def db3_floor():
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            (tid,) = con.execute("SELECT id FROM topics WHERE name = '/joint_states'").fetchone()
            total = 0
            for _ts, data in con.execute("SELECT timestamp, data FROM messages WHERE topic_id = ?", (tid,)):
                total += len(data)
            return total
        finally:
            con.close()

    return "Python sqlite3 fetching the topic's rows", db3_floor


# The peak RSS is the kernel's VmHWM of the child's own address space:
# ru_maxrss would do, but Linux keeps a process's ru_maxrss across fork and
# execve, so a child of this (large) process starts with the parent's peak.
PEAK = r"""
def peak():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) * 1024
"""

RSS_CHILD = PEAK + r"""
import json, resource, sys
import pumalab
tables = pumalab.read(sys.argv[1])
rss = peak()
maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
import pyarrow as pa
payload = sum(pa.table(t).nbytes for t in tables.values())
print(json.dumps({"rss_bytes": rss, "ru_maxrss_bytes": maxrss, "payload_bytes": payload}))
"""

BASE_CHILD = PEAK + r"""
import json
import pumalab
print(json.dumps({"rss_bytes": peak()}))
"""


def child(code, *args):
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], check=True, stdout=subprocess.PIPE)
    return json.loads(out.stdout)


def bench_file(path, a):
    f = {"file": str(path), "format": kind(path), "bytes": os.path.getsize(path), "load_before": loadavg()}
    analyze = str(Path(a.bin) / "puma-analyze")
    f["analyze_s"] = min(run([analyze, "analyze", str(path), "--json"]).wall_s for _ in range(a.repeat))
    splits = []
    for _ in range(a.repeat):
        gc.collect()
        splits.append(read_all(path))
    b = min(splits, key=lambda s: s["read_s"] + s["polars_s"])
    f["read_s"], f["read_native_s"], f["read_polars_s"] = b["read_s"] + b["polars_s"], b["read_s"], b["polars_s"]
    f["messages"] = b["rows"]
    f["read_msgs_per_s"] = b["rows"] / f["read_s"]
    f["read_over_analyze"] = f["read_s"] / f["analyze_s"]
    gc.collect()
    f["js_pumalab_s"], f["js_rows"] = best_of(a.repeat, lambda: joint_states_pumalab(path))
    what, fl = floor_fn(path)
    f["floor_what"] = what
    f["floor_s"], _ = best_of(a.repeat, fl)
    f["js_over_floor"] = f["js_pumalab_s"] / f["floor_s"]
    base = child(BASE_CHILD)["rss_bytes"]
    r = child(RSS_CHILD, path)
    f["rss_import_bytes"], f["rss_bytes"], f["payload_bytes"] = base, r["rss_bytes"], r["payload_bytes"]
    f["rss_over_goal"] = r["rss_bytes"] / (1.5 * r["payload_bytes"] + 50 * MB)
    if not a.skip_rosbags:
        # With --rosbags-seconds, rosbags reads the first S seconds only and
        # the speed-ups compare rates (messages or rows per second).
        gc.collect()
        t0 = time.perf_counter()
        n, opened = rosbags_all(path, a.rosbags_seconds)
        f["rosbags_all_s"] = time.perf_counter() - t0
        f["rosbags_all_msgs"], f["rosbags_all_open_s"] = n, opened
        if a.rosbags_seconds is None and n != f["messages"]:
            print(f"warning: {path}: rosbags decoded {n} messages, pumalab's tables {f['messages']} rows", file=sys.stderr)
        # a window's rate leaves out the open (in rosbags' favour)
        spent = f["rosbags_all_s"] - (opened if a.rosbags_seconds is not None else 0)
        f["speedup_all"] = f["read_msgs_per_s"] / (n / spent)
        gc.collect()
        t0 = time.perf_counter()
        rows, opened = rosbags_joint_states(path, a.rosbags_seconds)
        f["rosbags_js_s"] = time.perf_counter() - t0
        f["rosbags_js_rows"], f["rosbags_js_open_s"] = rows, opened
        spent = f["rosbags_js_s"] - (opened if a.rosbags_seconds is not None else 0)
        if a.rosbags_seconds is None and rows != f["js_rows"]:
            print(f"warning: {path}: rosbags /joint_states {rows} rows, pumalab {f['js_rows']}", file=sys.stderr)
        f["speedup_js"] = (f["js_rows"] / f["js_pumalab_s"]) / (rows / spent)
    f["load_after"] = loadavg()
    return f


def bench_fleet(fleet, a):
    paths = sorted(str(p) for p in Path(fleet).iterdir() if p.suffix in (".mcap", ".bag", ".db3"))
    r = {"fleet": str(fleet), "bags": len(paths), "load_before": loadavg()}
    analyze = str(Path(a.bin) / "puma-analyze")
    best = {}
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.repeat):
            for what in (("py1", "py2", "cli2") if i % 2 == 0 else ("cli2", "py2", "py1")):
                gc.collect()
                t0 = time.perf_counter()
                if what == "cli2":
                    run([analyze, "analyze", str(fleet), "--jobs", "2", "--table", f"{tmp}/t.parquet"])
                else:
                    t = pumalab.table(paths, jobs=1 if what == "py1" else 2)
                    rows[what] = t.num_rows
                dt = time.perf_counter() - t0
                best[what] = min(best.get(what, float("inf")), dt)
        import pyarrow.parquet as pq

        rows["cli2"] = pq.read_table(f"{tmp}/t.parquet").num_rows
    if len(set(rows.values())) != 1:
        print(f"warning: fleet rows differ: {rows}", file=sys.stderr)
    r.update({f"{k}_s": v for k, v in best.items()})
    r["table_speedup_2_over_1"] = best["py1"] / best["py2"]
    r["table_overhead_vs_cli"] = best["py2"] / best["cli2"] - 1
    if not a.no_engines:
        r.update(bench_engines(paths, a))
    r["load_after"] = loadavg()
    return r


def bench_engines(paths, a):
    """analyze_bags on 1 and 2 workers of Ray and Dask, and Ray's read_bags
    against ray.data.read_mcap, when pumalab has those modules."""
    out = {}
    try:
        import pumalab.ray as pray
    except ImportError as e:
        out["ray"] = f"skipped: {e}"
    else:
        import ray

        for w in (1, 2):
            ray.init(num_cpus=w, include_dashboard=False, log_to_driver=False)
            try:
                _count(pray.analyze_bags(paths[:2]))
                out[f"ray_analyze_{w}w_s"], _ = best_of(a.repeat, lambda: _count(pray.analyze_bags(paths)))
                if w == 2 and a.mcap:
                    # warm-up of both read paths on a small bag (not timed)
                    ray.data.read_mcap(paths[0]).materialize().count()
                    pray.read_bags([paths[0]], "/joint_states").materialize().count()
                    out["ray_read_mcap_s"], out["ray_read_mcap_rows"] = best_of(
                        1, lambda: _count(ray.data.read_mcap(a.mcap)))
                    out["ray_read_bags_js_s"], out["ray_read_bags_js_rows"] = best_of(
                        1, lambda: _count(pray.read_bags([a.mcap], "/joint_states")))
                    topics = _topic_names(a.mcap)
                    out["ray_read_bags_all_s"], out["ray_read_bags_all_rows"] = best_of(
                        1, lambda: sum(_count(pray.read_bags([a.mcap], t)) for t in topics))
            finally:
                ray.shutdown()
        out["ray_analyze_2_over_1"] = out["ray_analyze_1w_s"] / out["ray_analyze_2w_s"]
        if "ray_read_mcap_s" in out:
            out["ray_read_mcap_over_read_bags_js"] = out["ray_read_mcap_s"] / out["ray_read_bags_js_s"]
            out["ray_read_mcap_over_read_bags_all"] = out["ray_read_mcap_s"] / out["ray_read_bags_all_s"]
    try:
        import pumalab.dask as pdask
    except ImportError as e:
        out["dask"] = f"skipped: {e}"
    else:
        import distributed

        for w in (1, 2):
            with distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True) as cl, distributed.Client(cl):
                _count(pdask.analyze_bags(paths[:2]))
                out[f"dask_analyze_{w}w_s"], _ = best_of(a.repeat, lambda: _count(pdask.analyze_bags(paths)))
        out["dask_analyze_2_over_1"] = out["dask_analyze_1w_s"] / out["dask_analyze_2w_s"]
    return out


def _topic_names(path):
    """The topics of a log, from ``pumalab.info``."""
    return [t["topic"] if "topic" in t else t["name"] for t in pumalab.info(path)["topics"]]


def _count(x):
    """Rows of a Ray Dataset, a Dask DataFrame or anything with a length."""
    if hasattr(x, "count") and hasattr(x, "materialize"):
        # materialized first: count() alone may answer from the read
        # tasks' metadata without running them
        return x.materialize().count()
    if hasattr(x, "compute"):
        return len(x.compute())
    return len(x)


def verdict(ok):
    return "**met**" if ok else "not met"


def nan(f, k):
    return f.get(k, float("nan"))


def report(files, fleet):
    print("\n`pumalab.read` of every topic, then `polars.DataFrame` of each table:\n")
    print("| file | messages | read + polars s (read, polars) | M msg/s (goal) | `analyze --json` s | read / analyze (goal <= 1.5) | rosbags, every message: messages, s | speed-up in msg/s (goal) |")
    print("|---|---|---|---|---|---|---|---|")
    for f in files:
        db3 = f["format"] == "db3"
        g_rate, g_all = (1.5e6, 15) if db3 else (3e6, 40)
        ra = nan(f, "speedup_all")
        print(
            f"| {Path(f['file']).name} | {f['messages']} | {f['read_s']:.2f} ({f['read_native_s']:.2f}, {f['read_polars_s']:.3f}) "
            f"| {f['read_msgs_per_s']/1e6:.2f} (>= {g_rate/1e6:.1f}): {verdict(f['read_msgs_per_s'] >= g_rate)} "
            f"| {f['analyze_s']:.2f} | {f['read_over_analyze']:.2f}: {verdict(f['read_over_analyze'] <= 1.5)} "
            f"| {f.get('rosbags_all_msgs', '-')}, {nan(f, 'rosbags_all_s'):.1f} | {ra:.1f}x (>= {g_all}x): {verdict(ra >= g_all)} |"
        )
    print("\n`/joint_states` as a DataFrame (pumalab: `read(f, \"/joint_states\")[...].to_polars()`):\n")
    print("| file | rows | pumalab s | rosbags + pandas: rows, s | speed-up in rows/s (goal) | floor s | floor | pumalab / floor (goal <= 1.3) |")
    print("|---|---|---|---|---|---|---|---|")
    for f in files:
        g_js = 15 if f["format"] == "db3" else 30
        rj = nan(f, "speedup_js")
        print(
            f"| {Path(f['file']).name} | {f['js_rows']} | {f['js_pumalab_s']:.3f} | {f.get('rosbags_js_rows', '-')}, {nan(f, 'rosbags_js_s'):.1f} "
            f"| {rj:.0f}x (>= {g_js}x): {verdict(rj >= g_js)} | {f['floor_s']:.3f} | {f['floor_what']} "
            f"| {f['js_over_floor']:.2f}: {verdict(f['js_over_floor'] <= 1.3)} |"
        )
    print("\nPeak RSS of `pumalab.read(f)` in a fresh interpreter:\n")
    print("| file | interpreter + `import pumalab` MB | peak RSS MB | Arrow payload MB | RSS / (1.5 payload + 50 MB) (goal <= 1) |")
    print("|---|---|---|---|---|")
    for f in files:
        print(
            f"| {Path(f['file']).name} | {f['rss_import_bytes']/MB:.0f} | {f['rss_bytes']/MB:.0f} | {f['payload_bytes']/MB:.0f} "
            f"| {f['rss_over_goal']:.2f}: {verdict(f['rss_over_goal'] <= 1.0)} |"
        )
    print()
    for f in files:
        print(f"- {Path(f['file']).name}: {f['format']}, {f['bytes']/MB:.1f} MB; load {f['load_before']} before, {f['load_after']} after")
    if fleet:
        r = fleet
        print(f"\n{r['bags']} bags ({r['fleet']}); load {r['load_before']} before, {r['load_after']} after\n")
        print("| what | s | ratio | goal |\n|---|---|---|---|")
        print(f"| `pumalab.table(paths, jobs=1)` | {r['py1_s']:.3f} | | |")
        print(f"| `pumalab.table(paths, jobs=2)` | {r['py2_s']:.3f} | jobs=1 / jobs=2 = {r['table_speedup_2_over_1']:.2f} | >= 1.7: {verdict(r['table_speedup_2_over_1'] >= 1.7)} |")
        print(f"| `puma-analyze analyze DIR --jobs 2 --table t.parquet` | {r['cli2_s']:.3f} | pumalab / CLI - 1 = {100*r['table_overhead_vs_cli']:+.1f} % | <= 10 %: {verdict(r['table_overhead_vs_cli'] <= 0.10)} |")
        for eng in ("ray", "dask"):
            if f"{eng}_analyze_1w_s" in r:
                print(f"| `pumalab.{eng}.analyze_bags`, 1 / 2 workers | {r[f'{eng}_analyze_1w_s']:.3f} / {r[f'{eng}_analyze_2w_s']:.3f} | {r[f'{eng}_analyze_2_over_1']:.2f} | >= 1.7: {verdict(r[f'{eng}_analyze_2_over_1'] >= 1.7)} |")
            elif eng in r:
                print(f"| `pumalab.{eng}` | | {r[eng]} | |")
        if "ray_read_mcap_s" in r:
            print(f"| `ray.data.read_mcap(f).materialize()` (raw bytes, {r['ray_read_mcap_rows']} rows) | {r['ray_read_mcap_s']:.2f} | | |")
            for k, what in (("js", "`/joint_states`"), ("all", "every topic, one Dataset each, one after the other")):
                v = r[f"ray_read_mcap_over_read_bags_{k}"]
                print(f"| `pumalab.ray.read_bags([f], topic).materialize()`, {what} ({r[f'ray_read_bags_{k}_rows']} rows) | {r[f'ray_read_bags_{k}_s']:.2f} | read_mcap / read_bags = {v:.2f} | > 1: {verdict(v > 1)} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--bin", default=str(ROOT / "target" / "release"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--fleet")
    ap.add_argument("--skip-rosbags", action="store_true")
    ap.add_argument("--rosbags-seconds", type=float, default=None,
                    help="rosbags reads the first S seconds of each log only; speed-ups compare rates")
    ap.add_argument("--no-engines", action="store_true")
    a = ap.parse_args()
    a.mcap = next((f for f in a.files if f.endswith(".mcap")), None)
    print(f"pumalab {pumalab.__version__} from {pumalab.__file__}; python {sys.version.split()[0]}; load {loadavg()}", file=sys.stderr)
    files = []
    for p in a.files:
        files.append(bench_file(p, a))
        print(json.dumps(files[-1]), file=sys.stderr, flush=True)
    fleet = bench_fleet(a.fleet, a) if a.fleet else None
    report(files, fleet)
    print("\n```json\n" + json.dumps({"files": files, "fleet": fleet}, indent=1) + "\n```")


if __name__ == "__main__":
    main()

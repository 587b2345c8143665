"""pumalab in a host process (owned by the core API's tests): the GIL is
released while a call reads (threads run side by side, a Python thread
keeps running); Ctrl-C stops a long read with ``KeyboardInterrupt`` soon
after the signal, and the interpreter goes on; importing or calling
pumalab installs no signal handler; calls from many threads at once give
the same results; forked and spawned workers read as the parent does.
"""

from __future__ import annotations

import multiprocessing as mp
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Dict, List

import pytest

import pumalab



def _sigint_default() -> None:
    """In a child before exec: SIGINT at its default, so that Python
    installs its own handler as in a terminal (a shell's background job,
    as CI may run, starts with SIGINT ignored, which Python keeps)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _rows(path: str) -> int:
    return sum(t.num_rows for t in pumalab.read(path).values())


@pytest.fixture(scope="module")
def one_read_s(long_recording: Path) -> float:
    """The best of three wall times of one read of the long recording."""
    _rows(str(long_recording))
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        _rows(str(long_recording))
        best = min(best, time.perf_counter() - t0)
    return best


def test_a_python_thread_runs_while_a_read_runs(long_recording: Path, one_read_s: float) -> None:
    """A pure-Python counter makes progress during a read: the GIL is released."""
    stop = threading.Event()
    count = [0]

    def counter() -> None:
        while not stop.is_set():
            count[0] += 1

    th = threading.Thread(target=counter)
    th.start()
    time.sleep(0.05)
    before = count[0]
    t0 = time.perf_counter()
    _rows(str(long_recording))
    during = count[0] - before
    dt = time.perf_counter() - t0
    stop.set()
    th.join()
    # Alone, the counter counts millions per second; with the GIL held by
    # the read, it would not move (a switch interval is 5 ms).
    rate = during / dt
    print(f"counter during a {dt:.3f} s read: {during} ({rate:.0f}/s)")
    assert during > 10_000, during


PROC_READS = r"""
import sys, time
import pumalab
best = float("inf")
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter()
    pumalab.read(sys.argv[1])
    best = min(best, time.perf_counter() - t0)
print(best)
"""


def test_two_threads_read_side_by_side(long_recording: Path) -> None:
    """Two reads started at once in two threads run at the same time: each
    call's interval (entry to return) overlaps the other's for most of the
    shorter one. A call that held the GIL while reading would keep the
    other thread out of its own call until it returned (no overlap). Not
    a timing ratio: the machine may be too busy for a speed-up, never for
    the overlap."""
    spans: List[tuple] = []
    go = threading.Barrier(2)

    def one() -> None:
        go.wait()
        t0 = time.perf_counter()
        n = _rows(str(long_recording))
        spans.append((t0, time.perf_counter(), n))

    ths = [threading.Thread(target=one) for _ in range(2)]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    (a0, a1, na), (b0, b1, nb) = spans
    assert na == nb > 100_000
    overlap = min(a1, b1) - max(a0, b0)
    shorter = min(a1 - a0, b1 - b0)
    print(f"reads of {a1 - a0:.3f} s and {b1 - b0:.3f} s overlap for {overlap:.3f} s")
    assert overlap > 0.5 * shorter, spans


CTRL_C = r"""
import os, signal, sys, threading, time
import pumalab
path = sys.argv[1]
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
t0 = time.perf_counter()
n = sum(t.num_rows for t in pumalab.read(path).values())
one = time.perf_counter() - t0
sent = []
def interrupt():
    time.sleep(min(0.5, one / 3))
    sent.append(time.perf_counter())
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=interrupt, daemon=True).start()
try:
    t0 = time.perf_counter()
    pumalab.read(path)
    print("NOT INTERRUPTED", time.perf_counter() - t0, one)
    sys.exit(3)
except KeyboardInterrupt:
    latency = time.perf_counter() - sent[0]
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
again = sum(t.num_rows for t in pumalab.read(path).values())
it = pumalab.batches(path, "/joint_states", batch_rows=1000)
b = sum(x.num_rows for x in it)
print(f"one={one:.3f} latency={latency:.4f} rows={n} again={again} batches={b}")
sys.exit(0 if again == n else 4)
"""


def test_ctrl_c_stops_a_long_read(long_recording: Path) -> None:
    r = subprocess.run([sys.executable, "-c", CTRL_C, str(long_recording)], capture_output=True, text=True, preexec_fn=_sigint_default,
                       timeout=120)
    print(r.stdout.strip())
    assert r.returncode == 0, f"status {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
    fields = dict(kv.split("=") for kv in r.stdout.split())
    latency = float(fields["latency"])
    assert latency < 0.5, f"KeyboardInterrupt {latency:.3f} s after SIGINT"
    assert int(fields["batches"]) == 25001


CTRL_C_ITER = r"""
import os, signal, sys, threading, time
import pumalab
path = sys.argv[1]
sent = []
def interrupt():
    time.sleep(0.2)
    sent.append(time.perf_counter())
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=interrupt, daemon=True).start()
try:
    for m in pumalab.messages(path):
        pass
    sys.exit(3)
except KeyboardInterrupt:
    latency = time.perf_counter() - sent[0]
n = sum(1 for _ in pumalab.messages(path, "/clock"))
print(f"latency={latency:.4f} clock={n}")
"""


def test_ctrl_c_stops_iterating_messages(long_recording: Path) -> None:
    r = subprocess.run([sys.executable, "-c", CTRL_C_ITER, str(long_recording)], capture_output=True, preexec_fn=_sigint_default,
                       text=True, timeout=120)
    print(r.stdout.strip())
    assert r.returncode == 0, f"status {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
    fields = dict(kv.split("=") for kv in r.stdout.split())
    assert float(fields["latency"]) < 0.5
    assert int(fields["clock"]) == 2501


def test_no_signal_handler_is_installed(recording: Path) -> None:
    code = (
        "import signal, sys\n"
        "before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}\n"
        "import pumalab\n"
        "after_import = {s: signal.getsignal(s) for s in before}\n"
        "pumalab.read(sys.argv[1]); list(pumalab.messages(sys.argv[1], '/tf')); pumalab.analyze(sys.argv[1])\n"
        "after_calls = {s: signal.getsignal(s) for s in before}\n"
        "assert signal.getsignal(signal.SIGINT) is signal.default_int_handler\n"
        "assert before == after_import == after_calls, (before, after_import, after_calls)\n"
        "print('ok')\n"
    )
    r = subprocess.run([sys.executable, "-c", code, str(recording)], capture_output=True, text=True, preexec_fn=_sigint_default, timeout=60)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr[-3000:]
    # And in this process.
    before = signal.getsignal(signal.SIGINT)
    pumalab.read(recording, "/tf")
    assert signal.getsignal(signal.SIGINT) is before


def _digest(tables: Any) -> Dict[str, Any]:
    import pyarrow as pa

    return {t: pa.table(v).to_pydict() for t, v in tables.items()}


def test_threads_read_the_same_and_different_files(formats: Dict[str, Path]) -> None:
    want = {k: _digest(pumalab.read(p, ["/joint_states", "/tf"])) for k, p in formats.items()}
    jobs = ["mcap", "mcap", "ros1", "db3", "mcap", "db3", "ros1", "mcap"]
    got: Dict[int, Any] = {}
    errors: List[BaseException] = []
    barrier = threading.Barrier(4)

    def work(i: int) -> None:
        try:
            if i < 4:
                barrier.wait()
            kind = jobs[i]
            got[i] = (kind, _digest(pumalab.read(formats[kind], ["/joint_states", "/tf"])))
        except BaseException as e:  # noqa: B902
            errors.append(e)

    ths = [threading.Thread(target=work, args=(i,)) for i in range(len(jobs))]
    for t in ths[:4]:
        t.start()
    for t in ths[:4]:
        t.join()
    for t in ths[4:]:
        t.start()
    for t in ths[4:]:
        t.join()
    assert not errors, errors
    assert len(got) == len(jobs)
    for i, (kind, d) in got.items():
        assert d == want[kind], (i, kind)


def test_threads_mix_calls(recording: Path) -> None:
    """read, batches, messages and analyze at once, in four threads."""
    want_analysis = pumalab.analyze(recording)
    want_rows = pumalab.read(recording, "/joint_states")["/joint_states"].num_rows
    out: Dict[str, Any] = {}

    calls = {
        "read": lambda: pumalab.read(recording, "/joint_states")["/joint_states"].num_rows,
        "batches": lambda: sum(b.num_rows for b in pumalab.batches(recording, "/joint_states", batch_rows=64)),
        "messages": lambda: sum(1 for _ in pumalab.messages(recording, "/joint_states")),
        "analyze": lambda: pumalab.analyze(recording),
    }
    ths = [threading.Thread(target=lambda k=k, f=f: out.__setitem__(k, f())) for k, f in calls.items()]
    for t in ths:
        t.start()
    for t in ths:
        t.join()
    assert out["read"] == out["batches"] == out["messages"] == want_rows
    assert out["analyze"] == want_analysis


def _child_rows(path: str) -> int:
    return sum(t.num_rows for t in pumalab.read(path).values())


@pytest.mark.parametrize("method", ["fork", "spawn"])
def test_worker_processes(recording: Path, method: str) -> None:
    if method not in mp.get_all_start_methods():
        pytest.skip(f"no {method} here")
    want = _child_rows(str(recording))  # the parent has read first
    ctx = mp.get_context(method)
    import warnings

    with warnings.catch_warnings():
        # Python 3.12 warns of fork in a process with threads.
        warnings.simplefilter("ignore", DeprecationWarning)
        with ctx.Pool(2) as pool:
            got = pool.map(_child_rows, [str(recording)] * 3, chunksize=1)
    assert got == [want] * 3
    # The parent still reads after its children.
    assert _child_rows(str(recording)) == want

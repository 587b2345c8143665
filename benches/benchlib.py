"""What the Python bench scripts share: the load average, and a command
run with its wall time and its resource usage (the child's peak RSS and
CPU)."""
import os
import subprocess
import sys
import time
from typing import NamedTuple


class Measured(NamedTuple):
    wall_s: float
    user_s: float
    sys_s: float
    rss_mib: float


def loadavg():
    return " ".join(open("/proc/loadavg").read().split()[:3])


def run(cmd, ok=(0,)):
    """Runs cmd (stdout discarded); exits naming it when its status is not
    in `ok`."""
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    err = p.stderr.read()
    _, status, ru = os.wait4(p.pid, 0)
    dt = time.perf_counter() - t0
    if os.waitstatus_to_exitcode(status) not in ok:
        sys.exit(f"{' '.join(map(str, cmd))} failed: {err.decode(errors='replace')}")
    return Measured(dt, ru.ru_utime, ru.ru_stime, ru.ru_maxrss / 1024.0)

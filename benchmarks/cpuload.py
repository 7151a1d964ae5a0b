"""How much of the machine other processes used while we timed frames (the suite shares the CPUs).

    with OtherLoad() as load: ...timed work...
    load.pct  # CPU time used by other processes (and hypervisor steal), % of all CPUs x wall time
"""
import os
import resource
import time


def _machine_busy_s() -> float:
    """Busy (non-idle, incl. steal) CPU seconds of the whole machine since boot; 0 if unknown."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return 0.0
    return (sum(v) - v[3] - v[4]) / os.sysconf("SC_CLK_TCK")


def _own_s() -> float:
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


class OtherLoad:
    pct = 0.0

    def __enter__(self):
        self._start = (_machine_busy_s(), _own_s(), time.perf_counter())
        return self

    def __exit__(self, *exc):
        machine, own, wall = (b - a for a, b in zip(self._start, (_machine_busy_s(), _own_s(), time.perf_counter())))
        self.pct = 100 * max(machine - own, 0.0) / max(wall * (os.cpu_count() or 1), 1e-9)

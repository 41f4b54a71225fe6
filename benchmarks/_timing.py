"""Timing helpers shared by the benchmark scripts (run as ``python benchmarks/bench_*.py``)."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeats: int) -> float:
    """Median wall time of ``repeats`` calls of ``fn()``, seconds."""
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def installed_env(**extra: str) -> dict:
    """This environment with bytecode caching on, as an installed package has it, and ``extra`` set.

    A shell that sets ``PYTHONDONTWRITEBYTECODE`` makes every command compile the
    project's modules anew (about 0.1 s).
    """
    import os

    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra)
    return env


def timed_command(cmd: list[str], env: dict | None = None):
    """Run ``cmd``: (wall seconds, peak resident memory in MB, the finished process).

    Memory from ``/usr/bin/time -v`` where it exists, else ``getrusage`` of the children.
    """
    import re
    import subprocess
    from pathlib import Path

    timed = Path("/usr/bin/time").exists()
    start = time.perf_counter()
    proc = subprocess.run(["/usr/bin/time", "-v", *cmd] if timed else cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if timed:
        m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
        rss = int(m.group(1)) / 1024 if m else float("nan")
    else:
        import resource

        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return wall, rss, proc

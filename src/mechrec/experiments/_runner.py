"""A generic, resumable batch runner on Dask with a Parquet result store.

A study is a list of *task specs* (plain dicts with a unique integer ``task_id``)
and a top-level function ``func(batch: list[dict]) -> list[dict]`` that returns one
or more result rows per spec, each carrying its ``task_id``. :func:`run_tasks`
skips the specs whose ids are already in the :class:`ResultStore`, groups the rest
into batches (so scheduling overhead stays small), runs them in-process, on an
embedded :class:`distributed.LocalCluster`, or on an existing scheduler, and appends
each finished batch to the store as one Parquet file. Killing the run loses at
most the batches in flight; running it again resumes.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np


class ResultStore:
    """A directory of Parquet parts, one per finished batch.

    Parts are written to a temporary name and renamed, so a part on disk is always
    complete.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)

    def parts(self) -> list[Path]:
        return sorted(self.path.glob("part-*.parquet"))

    def read(self, columns=None):
        import pandas as pd

        parts = self.parts()
        if not parts:
            return pd.DataFrame(columns=columns)
        frame = pd.concat([pd.read_parquet(p, columns=columns) for p in parts], ignore_index=True)
        return frame

    def done(self) -> set[int]:
        """``task_id`` of every stored row."""
        frame = self.read(columns=["task_id"])
        return set(int(t) for t in frame["task_id"])

    def append(self, rows: Sequence[dict]) -> Path | None:
        import pandas as pd

        if not rows:
            return None
        frame = pd.DataFrame(list(rows))
        first = int(frame["task_id"].min())
        name = f"part-{first:09d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.path / f".{name}.tmp"
        frame.to_parquet(tmp, index=False)
        os.replace(tmp, self.path / name)
        return self.path / name


def batches(specs: Sequence[dict], size: int) -> list[list[dict]]:
    """Consecutive batches of at most ``size`` specs."""
    size = max(1, int(size))
    return [list(specs[i:i + size]) for i in range(0, len(specs), size)]


@contextmanager
def dask_client(scheduler: str | None = None, *, workers: int = 2, processes: bool = True):
    """A :class:`distributed.Client`: to ``scheduler`` if given, else an embedded LocalCluster.

    Workers are single-threaded (the kernels are NumPy-bound; processes avoid the GIL).
    Embedded workers start without Dask's ``MALLOC_TRIM_THRESHOLD_=65536``: it turns
    off glibc's adaptive memory mapping, and the large NSGA-II runs of a study then
    spend 1.3-1.5x longer in page faults (``benchmarks/bench_study.py --glibc-malloc``).
    """
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        client = Client(scheduler)
        try:
            yield client
        finally:
            client.close()
        return
    with dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes,
                               dashboard_address=None, silence_logs=40)
    client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_tasks(
    func: Callable[[list[dict]], list[dict]],
    specs: Sequence[dict],
    store: ResultStore,
    *,
    batch_size: int = 20,
    client=None,
    progress: bool = True,
    desc: str = "tasks",
) -> int:
    """Run every spec not yet in ``store``; returns the number of specs run now.

    Parameters
    ----------
    func : callable
        Top-level (importable) function of a batch of specs returning result rows.
    specs : sequence of dict
        Each with a unique int ``task_id``.
    store : ResultStore
    batch_size : int
        Specs per Dask task.
    client : distributed.Client, optional
        Run on it; in-process (no Dask) when None.
    progress : bool
        Show a tqdm bar on stderr.
    """
    from tqdm import tqdm

    ids = np.array([s["task_id"] for s in specs], dtype=np.int64)
    if len(np.unique(ids)) != len(ids):
        raise ValueError("task ids must be unique")
    done = store.done()
    todo = [s for s in specs if s["task_id"] not in done]
    with tqdm(total=len(specs), initial=len(specs) - len(todo), desc=desc, unit="task",
              disable=not progress, dynamic_ncols=True) as bar:
        if client is None:
            for batch in batches(todo, batch_size):
                store.append(func(batch))
                bar.update(len(batch))
        else:
            from distributed import as_completed

            futures = client.map(func, batches(todo, batch_size), pure=False)
            for future in as_completed(futures):
                rows = future.result()
                store.append(rows)
                bar.update(len({r["task_id"] for r in rows}))
                future.release()
    return len(todo)

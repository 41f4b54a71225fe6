"""Throughput of the parameterized study (runs/s) with 1 and 2 Dask workers.

The same seeded sample of study runs is run on an embedded LocalCluster with 1 and
then 2 single-threaded worker processes (cluster start-up excluded; each worker's
one-off imports, topology atlas and compiled kernels are warmed up first), and the full study's
duration is extrapolated from each rate. The machine's load average is printed
too: other processes on a shared machine slow both columns. The CPU time the
workers used during each pass (``time.process_time`` in every worker) gives the
rate the same workers would reach on cores of their own.

A second table splits the per-run time (measured inside the worker) by the
mechanism and precision, i.e. by the number of detections N (μ = 200N, L = N(N+1)/2):
each of the 12 (mechanism, Pr) cells is 1/12 of the full study, so the mean over
cells of their mean run time, times 116,640 / workers, is the full study's
duration on an otherwise idle machine, whatever the sample happened to draw.

The workers are started as ``mechrec experiment parameterized`` starts them
(:func:`mechrec.experiments.dask_client`): without Dask's ``MALLOC_TRIM_THRESHOLD_=65536``,
which turns off glibc's adaptive mmap threshold (a six- or eight-bar run then spends
almost as long in page faults as in NumPy).

Run: ``python benchmarks/bench_study.py [--sample 200] [--seed 0] [--workers 1,2]``
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time

from mechrec.experiments import ResultStore, dask_client, n_runs, run_batch, run_tasks, study_specs


def warm(_):
    """A worker's one-off set-up: the truths, and one study run (imports; compiled kernels, with Numba)."""
    from mechrec.experiments import truth_mechanism
    from mechrec.experiments._parameterized import MECHANISMS, run_one, run_spec

    for name in MECHANISMS:
        truth_mechanism(name)
    run_one(run_spec(8, 0))
    return True


def cpu_seconds():
    return time.process_time()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sample", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batch-size", type=int, default=5)
    ap.add_argument("--workers", default="1,2",
                    help="comma-separated numbers of workers, one pass each (default 1,2; the per-cell table is of the "
                         "first pass)")
    args = ap.parse_args()
    specs = study_specs(args.seed, args.sample)
    print(f"## Study throughput ({len(specs)} sampled runs, seed {args.seed}, batch {args.batch_size}, "
          f"workers as the study command starts them)\n")
    print(f"load average before: {os.getloadavg()[0]:.2f}\n")
    print("| workers | wall (s) | runs/s | full study (116,640 runs) | worker CPU s per run | "
          "full study on idle cores | load average after |")
    print("|---|---|---|---|---|---|---|")
    rows = None
    for workers in (int(w) for w in args.workers.split(",")):
        with contextlib.ExitStack() as stack:
            tmp = stack.enter_context(tempfile.TemporaryDirectory())
            client = stack.enter_context(dask_client(workers=workers))
            client.run(warm, None)
            cpu = client.run(cpu_seconds)
            start = time.perf_counter()
            run_tasks(run_batch, specs, ResultStore(tmp), batch_size=args.batch_size, client=client, progress=False)
            wall = time.perf_counter() - start
            cpu = sum(after - cpu[w] for w, after in client.run(cpu_seconds).items()) / len(specs)
            if rows is None:
                rows = ResultStore(tmp).read()
        rate = len(specs) / wall
        print(f"| {workers} | {wall:.1f} | {rate:.2f} | {n_runs() / rate / 3600:.1f} h | {cpu:.3f} | "
              f"{n_runs() * cpu / workers / 3600:.1f} h | {os.getloadavg()[0]:.2f} |", flush=True)

    print("\n## Per-run wall time by cell (first pass, seconds inside the worker)\n")
    print("| mechanism | Pr | N | runs | median s | mean s | share of the study's time |")
    print("|---|---|---|---|---|---|---|")
    cells = rows.groupby(["mechanism", "precision"]).agg(
        n=("n_detections", "first"), runs=("seconds", "size"), median=("seconds", "median"), mean=("seconds", "mean"))
    cells = cells.reset_index().sort_values(["n", "mechanism"])
    total = cells["mean"].sum()
    for c in cells.itertuples():
        print(f"| {c.mechanism} | {c.precision} | {c.n} | {c.runs} | {c.median:.3f} | {c.mean:.3f} | "
              f"{c.mean / total:.0%} |")
    per_run = cells["mean"].mean()
    missing = "" if len(cells) == 12 else f" (only {len(cells)} of the 12 cells sampled: biased)"
    print(f"\ngrid-weighted mean run time {per_run:.3f} s{missing}; full study at that rate: "
          f"{n_runs() * per_run / 3600:.1f} h on 1 worker, {n_runs() * per_run / 2 / 3600:.1f} h on 2 "
          f"without contention; per-run median {rows['seconds'].median():.3f} s, mean {rows['seconds'].mean():.3f} s")

if __name__ == "__main__":
    main()

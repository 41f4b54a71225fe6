"""Study runs of two versions of mechrec side by side: identical results, and CPU time per run.

Each version runs in a worker process of its own, started with its own
``PYTHONPATH`` (a source tree of the version, e.g. a ``git worktree`` of the old
commit); the same study runs (``run_one(run_spec(...))``, seeded sample of the
full study, ``--per-cell`` runs from each of the 12 (mechanism, Pr) cells) are sent
to the two workers in turn, old then new, one process busy at a time, and each
worker reports the run's record, a SHA-256 over the candidates' genomes and
objectives (the post-processed, ranked final population), the hypervolume of the
final population on the noise-free objectives, and the run's CPU time
(``time.process_time`` in the worker). Passes alternate ``--repeat`` times; the
CPU time of a run is its median over the passes.

The script fails (exit status 1) when any run differs between the versions in its
record (all fields but the wall time ``seconds``), its digest or its hypervolume.
It prints the CPU seconds per run of each version per cell (mean over the cell's
runs of the medians) and grid-weighted (mean over the cells: each cell is 1/12 of
the study), and the full study's duration projected on 2 idle cores.

Run: ``python benchmarks/compare_study.py --old /path/to/old/src --new src [--per-cell 5] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

WORKER = r"""
import hashlib, json, sys, time
import numpy as np
import mechrec.experiments._parameterized as study
from mechrec.evolve import hypervolume

captured = {}
_optimise = study.optimise

def optimise(problem, **kw):
    genomes, f = _optimise(problem, **kw)
    captured["problem"], captured["genomes"], captured["f"] = problem, genomes, f
    return genomes, f

study.optimise = optimise
for name in study.MECHANISMS:  # one-off set-up (imports, compilation) outside the timed runs
    study.truth_mechanism(name)
study.run_one(study.run_spec(int(sys.argv[1]), 0))
print(json.dumps({"ready": True}), flush=True)
for line in sys.stdin:
    spec = json.loads(line)
    start = time.process_time()
    row = study.run_one(spec)
    cpu = time.process_time() - start
    h = hashlib.sha256()
    for a in (captured["genomes"], captured["f"]):
        h.update(str(a.shape).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    g = captured["genomes"]
    hv = hypervolume(g, captured["problem"]) if len(g) else 0.0
    row.pop("seconds")
    print(json.dumps({"row": row, "digest": h.hexdigest(), "hv": hv, "cpu": cpu}), flush=True)
"""


class Worker:
    """One version's worker process: a spec in, its result out."""

    def __init__(self, src: str, extra_path: str | None):
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (os.path.abspath(src), extra_path) if p)
        warm_up = "8"  # a run of the study (any) before the timed ones
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER, warm_up], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, env=env, text=True)
        assert json.loads(self.proc.stdout.readline())["ready"]

    def run(self, spec: dict) -> dict:
        self.proc.stdin.write(json.dumps(spec) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def cell_specs(per_cell: int, seed: int, sample: int) -> dict:
    """The first ``per_cell`` runs of each (mechanism, Pr) cell in the study's seeded sample of ``sample`` runs."""
    from mechrec.experiments._parameterized import _grid, study_specs, truth_mechanism

    cells: dict = {}
    for spec in study_specs(seed, sample):
        key = (spec["mechanism"], _grid()[spec["tuple_index"]].precision)
        if len(cells.setdefault(key, [])) < per_cell:
            cells[key].append(spec)
    n = {key: len(truth_mechanism(key[0]).joints) for key in cells}
    return dict(sorted(cells.items(), key=lambda kv: (n[kv[0]], kv[0])))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="source directory (PYTHONPATH) of the old version")
    ap.add_argument("--new", required=True, help="source directory (PYTHONPATH) of the new version")
    ap.add_argument("--new-extra-path", default=None, help="more PYTHONPATH for the new version only")
    ap.add_argument("--per-cell", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sample", type=int, default=5000, help="the study sample the runs are taken from")
    ap.add_argument("--study-cores", type=int, default=2)
    args = ap.parse_args()
    import numpy as np

    from mechrec.experiments import n_runs

    cells = cell_specs(args.per_cell, args.seed, args.sample)
    old, new = Worker(args.old, None), Worker(args.new, args.new_extra_path)
    cpu = {key: {"old": [[] for _ in specs], "new": [[] for _ in specs]} for key, specs in cells.items()}
    differ = 0
    n_det = {}
    print(f"load average before: {os.getloadavg()[0]:.2f}", flush=True)
    try:
        for rep in range(args.repeat):
            for key, specs in cells.items():
                for k, spec in enumerate(specs):
                    a, b = old.run(spec), new.run(spec)
                    n_det[key] = a["row"]["n_detections"]
                    cpu[key]["old"][k].append(a["cpu"])
                    cpu[key]["new"][k].append(b["cpu"])
                    if rep == 0 and (a["row"] != b["row"] or a["digest"] != b["digest"] or a["hv"] != b["hv"]):
                        differ += 1
                        print(f"DIFFERENT: task {spec['task_id']} {key}: {a} != {b}", flush=True)
    finally:
        old.close()
        new.close()
    runs = sum(len(s) for s in cells.values())
    print(f"load average after: {os.getloadavg()[0]:.2f}\n")
    print(f"{runs} study runs ({args.per_cell} per cell, seed {args.seed}), {args.repeat} alternations: "
          f"{runs - differ} identical (record, candidates' digest, hypervolume), {differ} different\n")
    print("| mechanism | Pr | N | runs | old CPU s | new CPU s | old / new |")
    print("|---|---|---|---|---|---|---|")
    means = {"old": [], "new": []}
    for key, c in cpu.items():
        o = float(np.mean([np.median(t) for t in c["old"]]))
        w = float(np.mean([np.median(t) for t in c["new"]]))
        means["old"].append(o)
        means["new"].append(w)
        print(f"| {key[0]} | {key[1]} | {n_det[key]} | {len(c['old'])} | {o:.3f} | {w:.3f} | {o / w:.2f} |")
    o, w = float(np.mean(means["old"])), float(np.mean(means["new"]))
    hours = n_runs() / args.study_cores / 3600
    print(f"\ngrid-weighted CPU s per run: old {o:.3f}, new {w:.3f} ({o / w:.2f}×); full study "
          f"({n_runs():,} runs) on {args.study_cores} idle cores: old {o * hours:.2f} h, new {w * hours:.2f} h")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()

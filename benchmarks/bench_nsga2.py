"""One Table-1 NSGA-II run: mechrec.evolve vs pymoo's NSGA2 configured the same way.

Part 1 (time): median wall time of one run at N = 4, 6, 8, 10, 12 detections, both
engines side by side (interleaved) in this process.
Part 2 (quality): over many seeds at N = 8, the hypervolume of the final population
(noise-free objectives, nondominated points, reference = the worst value each
objective can take on that problem) and the success rate (truth among the
post-processed candidates, design.md) of both engines.

pymoo is configured as Table 1: μ = λ = 200N, 21 pymoo generations (the initial one
plus 20), binary random sampling, uniform crossover p = 0.9, bit-flip mutation with
per-bit probability 0.05 (= mechrec's redraw with p_m = 0.1), k = 0.05μ tournament
on (rank, crowding), RankAndCrowding survival, no duplicate elimination. The noise
of §3.2.3 is drawn afresh at every evaluation (pymoo evaluates only offspring, so
survivors keep the noise of their own generation: the one unavoidable difference).

Part 3 (time, mechrec only): the study's largest problems, N = 14 and 20 (a six- and
the eight-bar at Pr = 0.5), where pymoo takes tens of seconds per run.

Wall times are medians; the CPU time of mechrec's runs (``time.process_time``) is
printed too, because on a shared machine wall time also counts waiting for a core.
The load average is printed before and after.

Run: ``python benchmarks/bench_nsga2.py [--reps 5] [--seeds 20] [--large-reps 3]``
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from mechrec.evolve import TABLE1, Problem, nsga2, rank_feasible
from mechrec.evolve._pymoo import hypervolume, pymoo_nsga2
from mechrec.experiments import DetectionParams, parameterized_detections
from mechrec.model import atlas, first_match, to_mechanism

MID = dict(dmu_joint=-0.2, sigma_tp_joint=0.1, sigma_fp_joint=0.1, dmu_connection=-0.3,
           sigma_tp_connection=0.1, sigma_fp_connection=0.1)
# (mechanism, precision) giving exactly N detections
SIZES = {4: ("four-bar", 0.9), 6: ("four-bar", 0.7), 8: ("watt-ternary-ground", 0.9),
         10: ("watt-ternary-ground", 0.7), 12: ("eight-bar-01", 10 / 12),
         14: ("watt-ternary-ground", 0.5), 20: ("eight-bar-01", 0.5)}
PYMOO_SIZES = (4, 6, 8, 10, 12)


def make_problem(n, seed):
    name, pr = SIZES[n]
    truth = atlas()[name].mechanism(rng=0)
    det = parameterized_detections(truth, DetectionParams(pr, **MID), rng=seed)
    assert det.n == n
    return Problem.from_detections(det.joint_strength, det.connection_strength, det.positions, d_min=20), det, truth


def pymoo_run(problem, seed):
    return pymoo_nsga2(problem, seed=seed)


def ours_run(problem, seed):
    return nsga2(problem, rng=seed).population


def success(pop, problem, det, truth):
    genomes, _ = rank_feasible(pop, problem)
    same = genomes[:, :problem.n].sum(axis=1) == truth.n_joints
    mechs = [to_mechanism(g, det.positions)[0] for g in genomes[same]]
    return first_match(mechs, truth) is not None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--large-reps", type=int, default=3)
    args = ap.parse_args()

    print(f"load average before: {os.getloadavg()[0]:.2f}\n")
    print(f"## Time of one Table-1 run (median of {args.reps}, interleaved)\n")
    print("| N | L | μ | mechrec.evolve (s) | mechrec CPU (s) | pymoo NSGA2 (s) | speed-up |")
    print("|---|---|---|---|---|---|---|")
    for n in PYMOO_SIZES:
        problem, _, _ = make_problem(n, 0)
        ours_run(problem, 0)  # warm-up (imports, caches)
        t_ours, c_ours, t_pymoo = [], [], []
        for rep in range(args.reps):
            t, c = time.perf_counter(), time.process_time()
            ours_run(problem, rep)
            t_ours.append(time.perf_counter() - t)
            c_ours.append(time.process_time() - c)
            t = time.perf_counter()
            pymoo_run(problem, rep)
            t_pymoo.append(time.perf_counter() - t)
        a, b = np.median(t_ours), np.median(t_pymoo)
        print(f"| {n} | {problem.length} | {TABLE1.population_size(n)} | {a:.3f} | {np.median(c_ours):.3f} | "
              f"{b:.3f} | {b / a:.1f}x |", flush=True)
    print(f"\nload average: {os.getloadavg()[0]:.2f}")

    print(f"\n## The study's largest problems, mechrec only (median of {args.large_reps})\n")
    print("| N | L | μ | mechrec.evolve (s) | mechrec CPU (s) |")
    print("|---|---|---|---|---|")
    for n in (n for n in SIZES if n not in PYMOO_SIZES):
        problem, _, _ = make_problem(n, 0)
        t_ours, c_ours = [], []
        for rep in range(args.large_reps):
            t, c = time.perf_counter(), time.process_time()
            ours_run(problem, rep)
            t_ours.append(time.perf_counter() - t)
            c_ours.append(time.process_time() - c)
        print(f"| {n} | {problem.length} | {TABLE1.population_size(n)} | {np.median(t_ours):.3f} | "
              f"{np.median(c_ours):.3f} |", flush=True)

    print(f"\n## Quality at N = 8 over {args.seeds} seeds (problem and run seeded alike)\n")
    hv = {"mechrec.evolve": [], "pymoo NSGA2": []}
    ok = {"mechrec.evolve": 0, "pymoo NSGA2": 0}
    for seed in range(args.seeds):
        problem, det, truth = make_problem(8, seed)
        for name, run in (("mechrec.evolve", ours_run), ("pymoo NSGA2", pymoo_run)):
            pop = run(problem, seed)
            hv[name].append(hypervolume(pop, problem))
            ok[name] += success(pop, problem, det, truth)
    ratio = np.array(hv["mechrec.evolve"]) / np.array(hv["pymoo NSGA2"])
    print("| engine | median hypervolume | success rate |")
    print("|---|---|---|")
    for name in hv:
        print(f"| {name} | {np.median(hv[name]):.5f} | {ok[name] / args.seeds:.2f} |")
    print(f"\nhypervolume ratio mechrec/pymoo per seed: median {np.median(ratio):.3f}, "
          f"min {ratio.min():.3f}, max {ratio.max():.3f}; mechrec >= pymoo in {int((ratio >= 1).sum())}"
          f"/{args.seeds} seeds")
    print(f"\nload average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()

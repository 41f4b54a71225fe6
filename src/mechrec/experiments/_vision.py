"""The vision-based study (paper §4.2.2, Table 3, Figure 6).

Train the detector on a split's training images, then run the whole recognizer
``runs`` times (different seeds) on each test image and report Table 3's measures:
success rate in total and on solved images, top-1/3/5 accuracy, and the average
time per run, per detected joint and per connection. Beyond the paper, every image
is diagnosed for the stage that loses it:

* ``missed joint``: a true joint has no detection within the match tolerance
  (the method cannot recover from it, §4.3.3);
* ``no candidates``: every true joint was detected, but the run ended with no
  candidate (nothing feasible, or the image judged to hold no linkage:
  :func:`mechrec.recognition._pipeline.no_linkage_reason`); counted in runs;
* ``search``: every true joint was detected and the truth scores higher on the
  ranking's likelihood than the run's first candidate, but the optimizer (with its
  local search) never met it: counted in runs;
* ``ranking``: the run's first candidate scores at least as high as the truth would:
  the evidence (detections, connections, ground strengths) prefers another
  hypothesis, whether or not the truth was among the candidates; counted in runs;
* with either, ``connections`` counts the detected true joints' pairs the
  connection strengths misclassify at 0.5 (a true edge below, a false pair above).

The report sums the runs lost at each stage above the per-image table
(:func:`run_stages`). Results stored before the truth's score was recorded are
diagnosed as before:
``connections`` when a pair is misclassified, else ``optimizer`` (never found) or
``ranking``.

Tasks are (image, run) pairs run on Dask through :func:`run_tasks` with the
Parquet store, so an interrupted study resumes. Detection and connections are
deterministic, so a worker computes them once per image (cached) and each run
times the optimisation on top of them; a run's time is detection + connections +
its own optimisation, as the paper measured whole runs.
"""

from __future__ import annotations

import json
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

from mechrec.experiments._real import detector_scores, group_table

PAPER_TABLE3 = {
    "success rate, total": "79.5%",
    "success rate, solved images": "91.8%",
    "top-1 accuracy": "50.9%",
    "top-3 accuracy": "79.2%",
    "top-5 accuracy": "88.0%",
    "average time": "4.11 ± 3.98 s",
    "average time per joint": "0.57 ± 0.24 s",
    "average time per connection": "0.219 ± 0.013 s",
}


def read_splits(split, held_out: str | None = None) -> tuple[list[str], list[str]]:
    """(train stems, test stems) from a split file.

    A ``.json`` object with ``train``/``test`` lists (``mechrec synth --preset
    mech130``'s ``splits/mech130.json``; with ``held_out``, its
    ``held_out[family]`` entry), or a ``*train*.txt`` file whose sibling with
    ``test`` in place of ``train`` lists the test images.
    """
    from mechrec.errors import InputError

    path = Path(split)
    if not path.is_file():
        raise InputError("no such split file", path=path)
    if path.suffix == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise InputError(f"invalid JSON at line {exc.lineno}: {exc.msg}", path=path) from None
        if held_out is not None:
            if not isinstance(data, dict) or held_out not in data.get("held_out", {}):
                known = ", ".join(data.get("held_out", {})) if isinstance(data, dict) else ""
                raise InputError(f"no held-out split for {held_out!r} (known: {known})", path=path)
            data = data["held_out"][held_out]
        if not isinstance(data, dict) or not all(isinstance(data.get(k), list) for k in ("train", "test")):
            raise InputError("expected an object with 'train' and 'test' lists", path=path)
        return [Path(s).stem for s in data["train"]], [Path(s).stem for s in data["test"]]
    if "train" not in path.name:
        raise InputError("a .txt split must be the training list (its name contains 'train')", path=path)
    test = path.with_name(path.name.replace("train", "test"))
    from mechrec.vision._data import read_split

    if not test.is_file():
        raise InputError(f"no test list beside it ({test.name})", path=path)
    return read_split(path), read_split(test)


@lru_cache(maxsize=256)  # a few small arrays per test image; diagnosis and Figure 6 reuse them
def _prepared(image_path: str, model_path: str):
    """Detections and connections of one image (cached per worker)."""
    from mechrec.recognition._pipeline import RecognitionSettings, prepare
    from mechrec.vision import DetectorModel, load_image

    model = DetectorModel.load(model_path)
    t = time.perf_counter()
    prep = prepare(load_image(image_path), model=model, settings=RecognitionSettings())
    return prep, time.perf_counter() - t


def run_batch(batch: list[dict]) -> list[dict]:
    """Run (image, seed) specs; one result row each. Top-level so Dask can ship it."""
    from mechrec.model import first_match, load_annotation
    from mechrec.recognition._pipeline import RecognitionSettings, no_linkage_reason, optimize

    rows = []
    for spec in batch:
        truth = load_annotation(spec["annotation"]).mechanism
        prep, t_prep = _prepared(spec["image"], spec["model"])
        t = time.perf_counter()
        settings = RecognitionSettings(top=None)
        cands = optimize(prep, settings=settings, rng=np.random.default_rng(spec["seed"]))
        if no_linkage_reason(prep, cands, settings=settings) is not None:
            cands = []  # as recognize_array: the image is judged to hold no linkage
        t_opt = time.perf_counter() - t
        rank = first_match([c.mechanism for c in cands], truth)
        n = len(prep.xy)
        best = cands[0].extra.get("score", np.nan) if cands else np.nan
        false_used, marks_used = _false_joints(cands[0].mechanism, truth, spec.get("marks", ())) if cands else (0, 0)
        rows.append({
            "task_id": spec["task_id"], "image": spec["stem"], "run": spec["run"], "seed": spec["seed"],
            "style": spec["style"], "topology": spec["topology"], "n_detections": n,
            "conventions": spec.get("conventions", ""), "source": spec.get("source", ""),
            "fold": spec.get("fold", ""),
            "n_candidates": len(cands), "rank": -1 if rank is None else int(rank),
            "time_s": t_prep + t_opt, "time_prepare_s": t_prep, "time_optimize_s": t_opt,
            "truth_score": _truth_score(prep, truth), "best_score": float(best),
            "false_used": false_used, "marks_used": marks_used,
        })
    return rows


def _false_joints(candidate, truth, marks) -> tuple[int, int]:
    """How many of a candidate's joints match no true joint, and how many of those lie on a
    labelled non-joint mark (a coupler point, a centre of gravity: the label's ``distractors``),
    both within the match tolerance."""
    from mechrec.model import match_tolerance

    det = _detection_of(truth, candidate.positions)
    false = np.setdiff1d(np.arange(candidate.n_joints), list(det.values()))
    return len(false), _on_marks(candidate.positions[false], marks, match_tolerance(truth))


def _on_marks(xy, marks, tol: float) -> int:
    """How many points ``xy`` (n, 2) lie within ``tol`` of one of the ``marks`` ([x, y, ...])."""
    marks = np.asarray([m[:2] for m in marks], float).reshape(-1, 2)
    if not len(xy) or not len(marks):
        return 0
    return int((np.hypot(*(np.asarray(xy)[:, None, :] - marks[None]).transpose(2, 0, 1)).min(axis=1) <= tol).sum())


def _detection_of(truth, xy) -> dict[int, int]:
    """Each true joint's detection (Hungarian on distance, within the match tolerance);
    joints without one are left out."""
    from mechrec.model import assign_points, match_tolerance

    mapping, dist = assign_points(truth.positions, xy)
    tol = match_tolerance(truth)
    return {i: int(mapping[i]) for i in range(truth.n_joints) if dist[i] <= tol}


def truth_genome(prep, truth):
    """The true mechanism as a genome over the detections, or None when a true joint has no
    detection within the match tolerance (each detection matched to one joint at most)."""
    from mechrec.model import encode

    det = _detection_of(truth, prep.xy)
    if len(det) < truth.n_joints:
        return None
    return encode([det[i] for i in range(truth.n_joints)], [(det[i], det[j]) for i, j in truth.edges], len(prep.xy))


def _truth_score(prep, truth) -> float:
    """The ranking's score of the truth on these detections (NaN when a joint was missed):
    against the best candidate's, it tells a search that missed a better hypothesis from
    evidence that prefers a wrong one."""
    from mechrec.recognition._ranking import detection_groups, hypothesis_scores

    g = truth_genome(prep, truth)
    if g is None:
        return float("nan")
    return float(hypothesis_scores(g[None], prep.probability, prep.conn, prep.ground_strength, ground=prep.ground,
                                   groups=detection_groups(prep.conn))[0])


def diagnose(annotation, model_path) -> dict:
    """Which stage loses an image: detections and connections against the truth."""
    from mechrec.model import load_annotation, match_tolerance

    ann = load_annotation(annotation)
    truth = ann.mechanism
    image_path = Path(annotation).parent / (ann.image or f"{Path(annotation).stem}.png")
    prep, _ = _prepared(str(image_path), str(model_path))
    det_of = _detection_of(truth, prep.xy)
    out = {"missed_joints": truth.n_joints - len(det_of), "false_detections": len(prep.xy) - len(det_of),
           "true_joints": truth.n_joints, "detections": len(prep.xy),
           "missed": [i for i in range(truth.n_joints) if i not in det_of],
           "bad_true_edges": 0, "bad_false_pairs": 0, "weakest_true_edge": float("nan"),
           "strongest_false_pair": float("nan")}
    marks = [m for m in ann.extra.get("distractors") or [] if isinstance(m, list) and len(m) >= 2]
    false = np.setdiff1d(np.arange(len(prep.xy)), list(det_of.values()))
    out["false_at_marks"] = _on_marks(prep.xy[false], marks, match_tolerance(truth))
    edges = set(truth.edges)
    true_s, false_s = [], []
    for i in range(truth.n_joints):
        for j in range(i + 1, truth.n_joints):
            if i in det_of and j in det_of:
                s = float(prep.conn[det_of[i], det_of[j]])
                (true_s if (i, j) in edges else false_s).append(s)
                if (i, j) in edges and s < 0.5:
                    out["bad_true_edges"] += 1
                elif (i, j) not in edges and s >= 0.5:
                    out["bad_false_pairs"] += 1
    if true_s:
        out["weakest_true_edge"] = min(true_s)
    if false_s:
        out["strongest_false_pair"] = max(false_s)
    return out


def study_specs(data_dir, stems, *, runs: int, seed: int, model_path, sources=None, fold: str = "",
                first_task: int = 0) -> list[dict]:
    """One spec per (test image, run); seeds from SeedSequence(seed), recorded.

    ``sources`` maps an image to its source repository and ``fold`` names the part it is
    scored in (both only reported); task ids start at ``first_task``, so that several
    folds can share one result store.
    """
    from mechrec.model import load_annotation

    data_dir = Path(data_dir)
    children = np.random.SeedSequence(seed).spawn(len(stems) * runs)
    specs = []
    for k, stem in enumerate(stems):
        ann_path = data_dir / f"{stem}.json"
        ann = load_annotation(ann_path)
        tags = ann.extra.get("conventions")
        marks = [m[:2] for m in ann.extra.get("distractors") or [] if isinstance(m, list) and len(m) >= 2]
        for r in range(runs):
            child = children[k * runs + r]
            specs.append({
                "task_id": first_task + k * runs + r, "stem": stem, "run": r,
                "seed": int(child.generate_state(1, np.uint64)[0] >> np.uint64(1)),
                "annotation": str(ann_path), "image": str(data_dir / (ann.image or f"{stem}.png")),
                "model": str(model_path), "style": ann.style or "", "topology": ann.topology or "",
                "conventions": ";".join(tags) if isinstance(tags, list) else "",
                "source": (sources or {}).get(stem, ""), "fold": fold, "marks": marks,
            })
    return specs


def table3(frame) -> dict[str, str]:
    """Table 3's measures from the result rows."""
    rank = frame["rank"].to_numpy()
    found = rank > 0
    per_image = frame.assign(found=found).groupby("image")["found"].any()
    solved = frame["image"].isin(per_image[per_image].index).to_numpy()
    t = frame["time_s"].to_numpy()
    n = np.maximum(frame["n_detections"].to_numpy(), 1)
    tj, tc = t / n, t / np.maximum(n * (n - 1) / 2, 1)

    def pct(x):
        return f"{100 * float(np.mean(x)) if len(x) else float('nan'):.1f}%"

    return {
        "success rate, total": pct(found),
        "success rate, solved images": pct(found[solved]),
        "top-1 accuracy": pct(rank == 1),
        "top-3 accuracy": pct((rank >= 1) & (rank <= 3)),
        "top-5 accuracy": pct((rank >= 1) & (rank <= 5)),
        "average time": f"{t.mean():.2f} ± {t.std():.2f} s",
        "average time per joint": f"{tj.mean():.3f} ± {tj.std():.3f} s",
        "average time per connection": f"{tc.mean():.4f} ± {tc.std():.4f} s",
    }


STAGES = ("detector", "no candidates", "search", "ranking", "connections", "optimizer")
"""The stages a run can be lost at (:func:`run_stages`); the last two only for stores
written before the truth's score was recorded."""


def run_stages(runs, diagnosis: dict) -> np.ndarray:
    """The stage that loses each run of one image, ``(R,)`` str ('' for a run whose
    first candidate is the truth; see the module docstring).

    ``runs`` are the image's result rows (``rank``, and ``truth_score`` and
    ``best_score`` when recorded), ``diagnosis`` its :func:`diagnose` counts.
    """
    r = runs["rank"].to_numpy()
    lost = r != 1
    out = np.full(len(r), "", dtype=object)
    if diagnosis.get("missed_joints"):
        out[lost] = "detector"
    elif "truth_score" in runs and runs["truth_score"].notna().all():
        # no candidate at all (nothing feasible, or the image judged to hold no linkage); else the truth
        # scored above the best candidate: the search missed it; else the evidence preferred another
        none = lost & (runs["n_candidates"].to_numpy() == 0) if "n_candidates" in runs else np.zeros_like(lost)
        out[none] = "no candidates"
        missed = lost & ~none & ~(runs["best_score"].to_numpy() >= runs["truth_score"].to_numpy() - 1e-9)
        out[missed] = "search"
        out[lost & ~none & ~missed] = "ranking"
    elif diagnosis.get("bad_true_edges") or diagnosis.get("bad_false_pairs"):
        out[lost] = "connections"
    else:
        out[lost & (r > 0)] = "ranking"
        out[lost & (r <= 0)] = "optimizer"
    return out


def report_markdown(frame, diagnosis: dict[str, dict], *, title: str, trained: str) -> str:
    """Table 3 beside the paper's values, then per-image results and diagnosis."""
    import pandas as pd

    from mechrec.recognition._pipeline import RecognitionSettings

    ours = table3(frame)
    n_img = frame["image"].nunique()
    runs = int(frame.groupby("image").size().max()) if len(frame) else 0
    lines = [f"# {title}", "",
             f"{n_img} test images × {runs} runs; detector: {trained}.", "",
             "A missed joint counts a true joint with no detection kept for the optimizer (the detector's "
             f"maxima after the calibrated-probability filter, the {RecognitionSettings().max_joints}-joint "
             f"cap and the {RecognitionSettings().min_joints}-joint minimum, within the match tolerance).", "",
             "| measure | mechrec | paper (Table 3) |", "|---|---|---|"]
    lines += [f"| {k} | {ours[k]} | {PAPER_TABLE3[k]} |" for k in PAPER_TABLE3]
    recall, precision = detector_scores(diagnosis, list(dict.fromkeys(frame["image"])))
    if recall is not None:
        lines += ["", f"Detector: recall {100 * recall:.1f}% of the true joints, precision {precision:.2f} "
                  "(true joints among the detections kept for the optimizer)."]
    for column, name, multi in (("fold", "fold", False), ("source", "source", False), ("topology", "topology", False),
                                ("style", "style", False), ("conventions", "drawing convention", True)):
        if column in frame and frame[column].fillna("").astype(str).str.len().any():
            lines += group_table(frame, column, name, multi=multi, diagnosis=diagnosis)
    frame = frame.reset_index(drop=True)
    lost_at = pd.Series("", index=frame.index, dtype=object)  # each run's stage, '' where it is not lost
    for stem, g in frame.groupby("image"):
        lost_at[g.index] = run_stages(g, diagnosis.get(stem, {}))
    lines += ["", "## Where the runs are lost", "",
              "Each run whose first candidate is not the truth, by the stage that loses it (per image below).", "",
              "| stage | runs not at rank 1 | of them never found | images |", "|---|---:|---:|---:|"]
    lost = frame[lost_at != ""]
    for name, rows in [*((n, lost[lost_at[lost.index] == n]) for n in STAGES), ("all", lost)]:
        if len(rows) or name == "all":
            count = f"{len(rows)} of {len(frame)}" if name == "all" else f"{len(rows)}"
            lines.append(f"| {name} | {count} | {int((rows['rank'] <= 0).sum())} | {rows['image'].nunique()} |")
    lines += ["", "## Per image", "",
              "| image | style | topology | detections | found | top-1 | median rank | stage that loses it |",
              "|---|---|---|---|---|---|---|---|"]
    for stem, g in frame.groupby("image"):
        r = g["rank"].to_numpy()
        dg = diagnosis.get(stem, {})
        st = lost_at[g.index].to_numpy()
        if not (st != "").any():
            stage = "—"
        elif dg.get("missed_joints"):
            stage = f"missed joint ({dg['missed_joints']})"
        else:
            stage = ", ".join(f"{name} ({int((st == name).sum())} of {len(r)} runs)" for name in STAGES
                              if (st == name).any())
            if (dg.get("bad_true_edges") or dg.get("bad_false_pairs")) and not (st == "connections").any():
                stage += (f"; connections {dg['bad_true_edges']} true edges weak, "
                          f"{dg['bad_false_pairs']} false pairs strong")
        if dg.get("missed"):
            stage += f": true joints {dg['missed']} not detected"
        med = int(np.median(r[r > 0])) if (r > 0).any() else "—"
        lines.append(f"| {stem} | {g['style'].iloc[0]} | {g['topology'].iloc[0]} | {int(g['n_detections'].iloc[0])} "
                     f"| {100 * (r > 0).mean():.0f}% | {100 * (r == 1).mean():.0f}% | {med} | {stage} |")
    lines += lost_details(frame, diagnosis, lost_at)
    return "\n".join(lines) + "\n"


def lost_details(frame, diagnosis: dict[str, dict], lost_at) -> list[str]:
    """A row per image with a lost run: what each stage got wrong there.

    detector: the true joints with no detection and the false detections kept (of them at
    a labelled non-joint mark); connections: the weakest true edge against the strongest
    false pair among the detected true joints; the first candidates: how many of their
    joints are false (median over the runs), and how many of those sit on a mark.
    """
    rows = []
    for stem, g in frame.groupby("image"):
        st = lost_at[g.index].to_numpy()
        if not (st != "").any():
            continue
        dg = diagnosis.get(stem, {})
        if "true_joints" not in dg:
            continue
        lost = g[st != ""]
        false_used = f"{np.median(lost['false_used']):.0f}" if "false_used" in lost else "—"
        marks_used = f"{np.median(lost['marks_used']):.0f}" if "marks_used" in lost else "—"
        stages = ", ".join(sorted(set(st[st != ""])))
        rows.append(f"| {stem} | {stages} | {dg['missed'] or '—'} | {dg['false_detections']} "
                    f"({dg['false_at_marks']}) | {dg['weakest_true_edge']:.2f} / {dg['strongest_false_pair']:.2f} "
                    f"| {false_used} ({marks_used}) |")
    if not rows:
        return []
    return ["", "## Lost figures, stage by stage", "",
            "Per image with a run not at rank 1. *False kept*: detections kept for the optimizer that are no true "
            "joint (in brackets: of them on a labelled non-joint mark). *Edges*: the weakest true edge's "
            "connection strength against the strongest false pair's, among the detected true joints (0.5 "
            "separates them). *False in first*: joints of the lost runs' first candidates that are no true joint, "
            "median (on a mark).", "",
            "| image | lost at | true joints not detected | false kept (at marks) | edges: weakest true / "
            "strongest false | false in first (at marks) |", "|---|---|---|---|---|---|", *rows]


def figure6(path, frame, data_dir, model_path, *, max_images: int | None = 6, stems=None,
            show_truth: bool = False) -> None:
    """Figure 6-style sheet: raw image, detections and connections, found solution.

    One row per image: ``stems`` (default: the frame's first ``max_images``); with
    ``show_truth`` the ground truth is drawn in green over the raw image."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from mechrec.model import first_match, load_annotation
    from mechrec.recognition._overlay import _draw_candidate
    from mechrec.recognition._pipeline import RecognitionSettings, optimize
    from mechrec.vision import load_image

    stems = list(dict.fromkeys(frame["image"]))[:max_images] if stems is None else list(stems)
    if not stems:
        return
    fig, axes = plt.subplots(len(stems), 3, figsize=(11, 3.4 * len(stems)), squeeze=False)
    for row, stem in zip(axes, stems, strict=True):
        ann_path = Path(data_dir) / f"{stem}.json"
        ann = load_annotation(ann_path)
        image = load_image(Path(data_dir) / (ann.image or f"{stem}.png"))
        prep, _ = _prepared(str(Path(data_dir) / (ann.image or f"{stem}.png")), str(model_path))
        seed = int(frame[frame["image"] == stem]["seed"].iloc[0])
        cands = optimize(prep, settings=RecognitionSettings(top=None), rng=np.random.default_rng(seed))
        rank = first_match([c.mechanism for c in cands], ann.mechanism)
        faded = 1 - 0.55 * (1 - np.asarray(image, float))
        for ax in row:
            ax.imshow(faded if ax is not row[0] else image, cmap="gray" if image.ndim == 2 else None, vmin=0, vmax=1)
            ax.set_xticks([])
            ax.set_yticks([])
        row[0].set_title(f"{stem} ({ann.style}, {ann.topology})", fontsize=8)
        if show_truth:
            from types import SimpleNamespace

            _draw_candidate(row[0], SimpleNamespace(mechanism=ann.mechanism), color="tab:green")
            row[0].set_title(f"{stem} ({ann.style}, {ann.topology}), truth in green", fontsize=8)
        n = len(prep.xy)
        smax = max(float(prep.strength.max()), 1e-9) if n else 1.0
        for i in range(n):
            for j in range(i + 1, n):
                s = prep.conn[i, j]
                if s > 0.1:
                    row[1].plot(*prep.xy[[i, j]].T, color=plt.cm.Reds(0.3 + 0.7 * s), lw=0.5 + 3 * s)
        for k in range(n):
            s = max(float(prep.strength[k]), 0) / smax
            row[1].plot(*prep.xy[k], "o", ms=3 + 9 * s, mfc=plt.cm.Reds(0.3 + 0.7 * s), mec="k")
        row[1].set_title(f"{n} detections and connections", fontsize=8)
        if rank is not None:
            _draw_candidate(row[2], cands[rank - 1])
            row[2].set_title(f"ground truth found at rank {rank}", fontsize=8)
        elif cands:
            _draw_candidate(row[2], cands[0], color="tab:blue")
            row[2].set_title("truth not found; best candidate", fontsize=8)
        else:
            row[2].set_title("no feasible candidate", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run_vision(data_dir, split, out, *, runs: int = 100, seed: int = 0, held_out=None, model=None,
               degraded: int = 1, scheduler=None, workers: int = 2, batch_size: int = 10,
               progress: bool = True, baseline=None) -> dict:
    """Train both detector stages (unless ``model`` is given), run the study, write the report
    (beside an earlier study's folder ``baseline`` when given, :func:`comparison_markdown`).

    Returns paths and numbers.
    """
    if baseline is not None:
        read_study(baseline)  # an unusable baseline fails before the work starts

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    train_stems, test_stems = read_splits(split, held_out)
    model_path = Path(model) if model else out / "model.npz"
    if model is None and not model_path.exists():
        from mechrec.vision._data import load_training_image

        images = [load_training_image(Path(data_dir) / f"{s}.json") for s in train_stems]
        _train_and_save(model_path, images, degraded=degraded, seed=seed, progress=progress,
                        info={"study": "vision", "split": str(split), "held_out": held_out, "seed": seed})
    specs = study_specs(data_dir, test_stems, runs=runs, seed=seed, model_path=model_path)
    store, wall = _run_specs(specs, out / "results", scheduler=scheduler, workers=workers, batch_size=batch_size,
                             progress=progress)
    title = f"Vision study: {Path(split).name}" + (f", held-out family {held_out}" if held_out else "")
    trained = (f"the given model {model}" if model else f"trained on the split's {len(train_stems)} training images")
    return _report(out, store, specs, data_dir, {s: model_path for s in test_stems}, title=title, trained=trained,
                   wall=wall, progress=progress, baseline=baseline)


LOST_ROWS = 8
"""Images per page of the lost-figure sheets (``lost-K.png``)."""


def _report(out, store, specs, data_dir, model_of: dict, *, title, trained, wall, progress, baseline=None) -> dict:
    """Read the study's runs back, diagnose each image with its model, write table3.md,
    diagnosis.json, figure6.png and the sheets of lost figures (truth, detections, what
    was found); with ``baseline`` (an earlier study's folder) also comparison.md."""
    from tqdm import tqdm

    frame = store.read()
    frame = frame[frame["task_id"].isin([s["task_id"] for s in specs])].sort_values("task_id")
    stems = list(model_of)
    diagnosis = {s: diagnose(Path(data_dir) / f"{s}.json", model_of[s])
                 for s in tqdm(stems, desc="diagnosis", disable=not progress, unit="img")}
    (out / "diagnosis.json").write_text(json.dumps(_plain(diagnosis), indent=1, allow_nan=False), encoding="utf-8")
    md = report_markdown(frame, diagnosis, title=title, trained=trained)
    if baseline is not None:
        base_frame, base_diagnosis = read_study(baseline)
        comparison = comparison_markdown(frame, diagnosis, base_frame, base_diagnosis, baseline=baseline)
        (out / "comparison.md").write_text(comparison, encoding="utf-8")
        md += "\n" + comparison
    lost = [s for s, g in frame.groupby("image", sort=False) if (g["rank"] != 1).any()]
    sheets = []
    for page, start in enumerate(range(0, len(lost), LOST_ROWS), start=1):
        part = lost[start:start + LOST_ROWS]
        by_model: dict[str, list[str]] = {}
        for s in part:
            by_model.setdefault(str(model_of[s]), []).append(s)
        for k, (m, group) in enumerate(by_model.items()):
            name = f"lost-{page}.png" if len(by_model) == 1 else f"lost-{page}{chr(97 + k)}.png"
            figure6(out / name, frame, data_dir, m, stems=group, show_truth=True)
            sheets.append(name)
    if sheets:
        md += ("\n## Sheets of the lost figures\n\nEach row: the figure with the truth in green; the detections "
               "and connections; what the first run found.\n\n" + "".join(f"![{n}]({n})\n" for n in sheets))
    (out / "table3.md").write_text(md, encoding="utf-8")
    first = stems[0] if stems else None
    if first is not None:
        same = [s for s in stems if model_of[s] == model_of[first]]
        figure6(out / "figure6.png", frame[frame["image"].isin(same)], data_dir, model_of[first])
    return {"table3": out / "table3.md", "figure6": out / "figure6.png", "measures": table3(frame),
            "wall_s": wall, "n_runs": len(frame), "lost_sheets": [out / n for n in sheets],
            **({"comparison": out / "comparison.md"} if baseline is not None else {})}


def _plain(x):
    """A diagnosis as strict JSON values: numpy scalars and arrays as numbers and lists, NaN as null."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if hasattr(x, "tolist"):
        return _plain(x.tolist())
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def read_study(folder) -> tuple:
    """An earlier vision study's runs (its ``results/`` store) and ``diagnosis.json``."""
    from mechrec.errors import InputError
    from mechrec.experiments._runner import ResultStore
    from mechrec.model import read_json

    folder = Path(folder)
    if not (folder / "results").is_dir():
        raise InputError("not a vision study folder (no results/)", path=folder)
    if not (folder / "diagnosis.json").is_file():
        raise InputError("the study has no diagnosis.json (re-run it to write one)", path=folder)
    return ResultStore(folder / "results").read(), read_json(folder / "diagnosis.json")


def comparison_markdown(frame, diagnosis, base_frame, base_diagnosis, *, baseline) -> str:
    """This study beside an earlier one on the images both scored: overall, per fold,
    style and drawing convention (:func:`~mechrec.experiments._real.group_measures`),
    each measure as *before → after*."""
    from mechrec.experiments._real import group_measures

    common = sorted(set(frame["image"]) & set(base_frame["image"]))
    frame = frame[frame["image"].isin(common)].assign(part="all")
    base_frame = base_frame[base_frame["image"].isin(common)].assign(part="all")
    keys = ("success", "top1", "top5", "recall", "precision")

    def cell(before, after, key):
        a, b = (before or {}).get(key), after.get(key)
        if a is None or b is None:
            return "—"
        return f"{a:.2f} → {b:.2f}" if key == "precision" else f"{100 * a:.1f} → {100 * b:.1f}"

    lines = ["## Beside the baseline", "", f"Baseline: the study in `{baseline}`, on the {len(common)} images "
             "both scored; each cell is *baseline → this study*."]
    for column, name, multi in (("part", "part", False), ("fold", "fold", False), ("style", "style", False),
                                ("conventions", "drawing convention", True)):
        if column not in frame:
            continue
        before = {r["group"]: r for r in group_measures(base_frame, column, multi=multi, diagnosis=base_diagnosis)}
        lines += ["", f"| {name} | images | success % | top-1 % | top-5 % | detector recall % | precision |",
                  "|---|---:|---:|---:|---:|---:|---:|"]
        lines += [f"| {r['group']} | {r['images']} | " + " | ".join(cell(before.get(r["group"]), r, k) for k in keys)
                  + " |" for r in group_measures(frame, column, multi=multi, diagnosis=diagnosis)]
    return "\n".join(lines) + "\n"


def run_vision_folds(data_dir, folds, out, *, runs: int = 5, seed: int = 0, model=None, synthetic=None,
                     synthetic_split=None, real_weight: float = 3.0, degraded: int = 1, scheduler=None,
                     workers: int = 2, batch_size: int = 10, progress: bool = True, baseline=None,
                     second_stage_from=None) -> dict:
    """Score each fold of a source-split set (:func:`mechrec.experiments._real.read_folds`).

    Each fold is scored with a detector trained on the other folds' images plus the
    synthetic training images of ``synthetic`` (a ``mechrec synth`` folder, restricted
    to ``synthetic_split`` when given), each real figure of weight ``real_weight``
    (:attr:`~mechrec.vision.joints._train.TrainingImage.weight`) (with
    ``second_stage_from``, a model file, only the second stage, on that model's first
    stage and with its connection classifier), saved as
    ``out/fold-K/model.npz`` and reused when present (the missing ones are trained
    ``workers`` at a time, in processes of their own); or, with ``model``, every fold
    with that one model (a model that saw none of the set, such as the shipped one,
    scores every fold honestly). Runs of all folds share one resumable store; the
    report gives Table 3 overall and per fold, source, topology and drawing convention,
    beside an earlier study's folder ``baseline`` when given (:func:`comparison_markdown`).
    """
    from mechrec.errors import InputError
    from mechrec.experiments._real import read_folds

    if baseline is not None:
        read_study(baseline)  # an unusable baseline fails before the work starts
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    spec = read_folds(folds)
    parts = spec["folds"]
    if model is None and synthetic is None:
        raise InputError("training a model per fold needs --synthetic DIR (or give --model)", path=folds)
    if model is None:
        jobs = []
        for k in range(1, len(parts) + 1):
            model_path = out / f"fold-{k}" / "model.npz"
            if not model_path.exists():
                train = [s for j, p in enumerate(parts, start=1) if j != k for s in p]
                model_path.parent.mkdir(parents=True, exist_ok=True)
                jobs.append(dict(model_path=model_path, data_dir=data_dir, stems=train, synthetic=synthetic,
                                 synthetic_split=synthetic_split, real_weight=real_weight, degraded=degraded,
                                 seed=seed, base=second_stage_from,
                                 info={"study": "vision", "folds": str(folds), "fold": k,
                                       "real_weight": real_weight}))
        _train_folds(jobs, workers=max(1, workers), progress=progress)
    specs, model_of, first = [], {}, 0
    for k, stems in enumerate(parts, start=1):
        model_path = Path(model) if model is not None else out / f"fold-{k}" / "model.npz"
        fold_specs = study_specs(data_dir, stems, runs=runs, seed=seed + k, model_path=model_path,
                                 sources=spec.get("sources"), fold=f"fold {k}", first_task=first)
        first += len(fold_specs)
        specs += fold_specs
        model_of.update({s: model_path for s in stems})
    store, wall = _run_specs(specs, out / "results", scheduler=scheduler, workers=workers, batch_size=batch_size,
                             progress=progress)
    title = f"Vision study: {len(parts)} folds by source ({Path(folds).name})"
    trained = (f"the given model {model}, for every fold" if model else
               "per fold, trained on the other folds and the synthetic training images")
    return _report(out, store, specs, data_dir, model_of, title=title, trained=trained, wall=wall, progress=progress,
                   baseline=baseline)


def _train_folds(jobs: list[dict], *, workers: int, progress: bool) -> None:
    """Train the fold models of ``jobs`` (:func:`_train_fold` keywords), ``workers`` at a time.

    One process per model when ``workers`` > 1 (each loads its own images; a model's
    training is single-threaded), with a bar over the models; in-process otherwise,
    with the stages' own bars.
    """
    if not jobs:
        return
    if workers == 1 or len(jobs) == 1:
        for job in jobs:
            _train_fold(**job, progress=progress)
        return
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from multiprocessing import get_context

    from tqdm import tqdm

    with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=get_context("spawn")) as pool:
        futures = [pool.submit(_train_fold, **job, progress=False) for job in jobs]
        for fut in tqdm(as_completed(futures), total=len(futures), desc="training fold models", unit="model",
                        disable=not progress):
            fut.result()


def _train_fold(model_path, data_dir, stems, synthetic, synthetic_split, *, real_weight=1.0, degraded, seed,
                progress, info, base=None):
    """Train both detector stages on real images ``stems`` (of ``real_weight``) plus a synthetic folder's
    images; with ``base`` (a model file), only the second stage on that model's first stage."""
    from mechrec.vision._data import annotation_paths, load_training_image

    images = [load_training_image(Path(data_dir) / f"{s}.json", weight=real_weight) for s in stems]
    images += [load_training_image(p) for p in annotation_paths(synthetic, synthetic_split)]
    _train_and_save(model_path, images, degraded=degraded, seed=seed, progress=progress, info=info, base=base)


def _train_and_save(model_path: Path, images, *, degraded, seed, progress, info, base=None) -> None:
    """Train the detector's stages and save the model, complete or not at all (a temporary name, renamed)."""
    from mechrec.vision._stages import train_detector

    if base is not None:
        from mechrec.vision import DetectorModel

        base = DetectorModel.load(base)
    detector = train_detector(images, degraded=degraded, rng=seed, progress=progress, info=info, base=base)
    tmp = model_path.with_name(".model.tmp.npz")
    detector.save(tmp)
    tmp.replace(model_path)


def _run_specs(specs, results, *, scheduler, workers, batch_size, progress):
    """Run the specs not yet in the store at ``results``, in-process or on Dask; the store and the wall time."""
    from mechrec.experiments._runner import ResultStore, dask_client, run_tasks

    store = ResultStore(results)
    t = time.perf_counter()
    if workers == 0 and not scheduler:
        run_tasks(run_batch, specs, store, batch_size=batch_size, progress=progress, desc="vision runs")
    else:
        with dask_client(scheduler, workers=workers) as client:
            run_tasks(run_batch, specs, store, batch_size=batch_size, client=client, progress=progress,
                      desc="vision runs")
    return store, time.perf_counter() - t

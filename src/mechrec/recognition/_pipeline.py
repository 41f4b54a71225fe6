"""From an image to ranked mechanisms: detection, connections, NSGA-II (paper §3).

:func:`recognize_image` is the whole system of the paper end to end, and what
``mechrec recognize`` and the web page call. Its stages:

1. **Detection** (:func:`mechrec.vision.detect`): joints with strength, ground
   strength and pin radius, in the input image's pixels. The model's calibration
   turns each strength into the probability that it is a joint; the ``max_joints``
   most probable above ``min_probability`` are kept (the genome grows as N², and
   the paper's method cannot use more than a few spurious joints anyway), and never
   fewer than ``min_joints``.
2. **Connections**: the probability that two detected joints share a rigid body,
   from the model's connection classifier (:mod:`mechrec.vision.links._classifier`: the
   paper's normalised geodesic time among 23 cues of ink along and beside
   the segment between them); for a model without one, or with
   ``learned_links=False``, the paper's normalised geodesic time mapped to [0, 1]
   (:func:`mechrec.vision.connection_strengths`).
3. **Optimisation** (:func:`mechrec.evolve.recognize`): NSGA-II with the paper's
   Table 1, ``runs`` independent runs merged, post-processed (§3.2.4).
4. **Ground flags**: a candidate's joint is flagged ground when the ground-pivot
   detector is confident (``ground_strength >= ground_threshold``); every other
   joint follows the graph rule of design.md (a joint on exactly one body is ground).
   A candidate with no ground joint at all (a frame drawn as a bar, read as one more
   body) is replaced by its readings with each of its bodies as the frame
   (:mod:`mechrec.recognition._frame`).
   The ranking weighs every candidate's ground joints against the detector's ground
   strengths, and charges a small prior cost for each moving body
   (:func:`mechrec.recognition._ranking.likelihood_scores`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from mechrec.model import (
    Candidate,
    Detections,
    Joint,
    Mechanism,
    Recognition,
    kutzbach,
    scaled_d_min,
)
from mechrec.recognition._frame import with_drawn_frames
from mechrec.recognition._ranking import rerank
from mechrec.vision.links._classifier import DETECTION_FLOOR, MAX_JOINTS, MIN_JOINTS, MIN_PROBABILITY, select_detections


@dataclass(frozen=True)
class RecognitionSettings:
    """Settings of the pipeline beyond the detector model and NSGA-II's Table 1."""

    max_joints: int = MAX_JOINTS
    """Keep at most this many detections, most probable first (default 14): the genome
    grows as N², and a fragment of another figure beside an eight-bar must not crowd
    out its joints. Chosen in ``docs/recognition/settings.md``."""
    detection_floor: float = DETECTION_FLOOR
    """Strength (log-odds) above which a two-stage model's detections are candidates
    (default −3; the paper keeps maxima above 0, as a first-stage-only model does).
    Low, because the optimizer can drop a false joint but never recover a missed one;
    the calibrated probability and ``max_joints`` decide which reach it
    (``docs/recognition/settings.md``)."""
    joint_calibration: tuple[float, float, float] | None = None
    """Platt scaling of a detection into the probability that it is a joint; None:
    the model's own (``DetectorModel.joint_calibration``, fitted when it was trained)."""
    min_probability: float = MIN_PROBABILITY
    """Detections less probable than this are dropped before the optimizer (default
    0.04): low enough for faint true pins, high enough to keep the search small
    (``docs/recognition/settings.md``)."""
    min_joints: int = MIN_JOINTS
    """Keep at least this many detections (default 5; the most probable above
    ``detection_floor``), however improbable: the smallest linkage has four joints,
    and a figure whose pivots the detector reads faintly would otherwise offer the
    optimizer fewer (``docs/recognition/settings.md``)."""
    supported_selection: bool = False
    """Let a detection the probability leaves out, which an ink segment links to a probable
    joint, take a free place or that of a selected detection no ink links to anything
    (:mod:`mechrec.recognition._select`, beyond the paper). Off by default: on the real
    folds it raised detector recall 79.4 → 82.2 % and top-5, but lowered top-1 and the
    ``mech130`` test split (``docs/recognition/settings.md``)."""
    learned_links: bool = True
    """Use the model's learned connection classifier (:mod:`mechrec.vision.links._classifier`)
    when it has one; otherwise, or when False, the paper's geodesic time (with the
    straight-segment coverage of :mod:`mechrec.vision.links._connections`)."""
    ground_threshold: float = 6.0
    """Ground-pivot strength (log-odds) above which a joint is flagged ground for the
    optimizer and in the candidates (default 6). High, because a wrong flag is a hard
    constraint the truth cannot meet; weaker ground evidence enters the ranking
    instead (:mod:`mechrec.recognition._ranking`; ``docs/recognition/settings.md``)."""
    runs: int = 1
    top: int | None = 10
    """Candidates kept in the result (None: all)."""
    ranking: str = "likelihood"
    """Order of the feasible set: 'likelihood' (mechrec) or 'paper' (f2 first, §3.2.4)."""
    seed_population: bool = True
    """Seed NSGA-II with hypotheses read off the strengths (beyond the paper)."""
    archive: int = 20
    """The best of every feasible hypothesis the optimizer evaluated, by the ranking's
    likelihood (without its ground term), that join the final population: this many
    (beyond the paper; 0 for none)."""
    climb: int = 5
    """The best this many feasible hypotheses (by the ranking's likelihood) are climbed
    on it by local search, and every hypothesis met is a candidate too (default 5;
    0 for none; :mod:`mechrec.evolve._local`, beyond the paper). It finds large
    linkages the runs lost, for about a fifth more optimizer time
    (``docs/recognition/settings.md``)."""
    frame_edges: bool = False
    """Keep the paper's connection strengths between two confident ground pivots.
    The frame is implicit and never an edge (design.md), so by default they are
    zeroed: a shared hatched base line must not join two pivots into a drawn body.
    The connection classifier needs no such rule (it is trained with pivot pairs
    as non-edges), so its strengths are never zeroed."""
    max_side: int = 2000
    """Images larger than this on a side are downscaled for detection."""
    min_link_evidence: float | None = 0.5
    """"No linkage here" (beyond the paper): when the best candidate's edges have a mean
    connection strength below this, the image holds too little evidence of rigid links
    and the result has no candidates (:func:`linkage_evidence`); None to keep them.
    Below every figure of ``mech130``, above most images without a linkage
    (``docs/recognition/settings.md``)."""
    max_unexplained_joints: int | None = 5
    """"No linkage here", too: more confident joint detections (probability above
    0.5) than the best candidate has joints, by more than this, is a texture or a
    page of clutter, not a figure; None for no limit (``docs/recognition/settings.md``)."""


def _ground_flags(ground_strength: np.ndarray | None, n: int, threshold: float) -> np.ndarray:
    if ground_strength is None:
        return np.zeros(n, bool)
    return np.asarray(ground_strength, float) >= threshold


def _with_ground(cand: Candidate, flags: np.ndarray) -> Candidate:
    mech = cand.mechanism
    joints = tuple(Joint(j.x, j.y, bool(flags[d])) for j, d in zip(mech.joints, cand.detection_indices, strict=True))
    m = Mechanism(joints, mech.bodies)
    return replace(cand, mechanism=m, dof=kutzbach(m))


@dataclass(frozen=True)
class Prepared:
    """Detections and connection strengths of one image: the deterministic stages."""

    width: int
    height: int
    xy: np.ndarray  # (N, 2) input pixels
    strength: np.ndarray  # (N,)
    ground_strength: np.ndarray  # (N,)
    radius: np.ndarray  # (N,)
    conn: np.ndarray  # (N, N)
    probability: np.ndarray  # (N,) calibrated probability that a detection is a joint
    ground: np.ndarray  # (N,) bool: confident ground pivots
    timing_s: dict


def prepare(image: np.ndarray, *, model=None, settings: RecognitionSettings = RecognitionSettings(),
            progress=None) -> Prepared:
    """Detection and connections (stages 1, 2 and the ground flags of 4)."""
    from mechrec.vision import default_model, detect, ink_gray
    from mechrec.vision._image import paper_normalize
    from mechrec.vision.links._classifier import connection_matrix

    t0 = time.perf_counter()
    h, w = image.shape[:2]
    if progress is not None:
        progress("detect")
    model = model or default_model()
    floor = settings.detection_floor if model.verifier is not None else 0.0
    # one ink gray and one stretched copy of it serve both stages (as detect and
    # connection_matrix would compute them)
    gray = ink_gray(image)
    normalized = paper_normalize(gray)
    det = detect(normalized, model, min_strength=floor, normalized=True)
    calibration = settings.joint_calibration or model.joint_calibration
    keep, probability = select_detections(det.strength, calibration=calibration,
                                          max_joints=settings.max_joints, min_probability=settings.min_probability,
                                          min_joints=settings.min_joints, reserve=det.repeated)
    if settings.supported_selection and len(det.xy) > len(keep):
        from mechrec.recognition._select import supported_selection
        from mechrec.vision import line_coverage
        from mechrec.vision.links._classifier import joint_probability

        every = joint_probability(det.strength, calibration=calibration)
        keep = supported_selection(keep, every, det.xy, det.radius,
                                   lambda idx: line_coverage(gray, det.xy[idx], every[idx], det.radius[idx]),
                                   max_joints=settings.max_joints)
        probability = every[keep]
    xy, strength = det.xy[keep], det.strength[keep]
    gstrength, radius = det.ground_strength[keep], det.radius[keep]
    t1 = time.perf_counter()
    if progress is not None:
        progress("connect")
    n = len(xy)
    # other joints are lightened in proportion to the probability that they are joints:
    # the second stage's log-odds strengths are not on the [0, 1] scale the cost expects
    # (docs/recognition/settings.md)
    links = model.links if settings.learned_links else None
    conn = (connection_matrix(gray, xy, probability, radius, links=links, normalized=normalized) if n >= 2
            else np.zeros((n, n)))
    flags = _ground_flags(gstrength, n, settings.ground_threshold)
    if not settings.frame_edges and links is None:
        conn[np.ix_(flags, flags)] = 0.0
    t2 = time.perf_counter()
    return Prepared(int(w), int(h), xy, strength, gstrength, radius, conn, probability, flags,
                    {"detect": t1 - t0, "connect": t2 - t1})


def optimize(prep: Prepared, *, settings: RecognitionSettings = RecognitionSettings(), rng=None) -> list[Candidate]:
    """NSGA-II, post-processing and ranking (stages 3 and 4)."""
    from mechrec.evolve import recognize as evolve_recognize
    from mechrec.recognition._ranking import detection_groups, genome_scores, hypothesis_scores

    if len(prep.xy) < 4:
        return []

    groups = detection_groups(prep.conn)

    def scorer(genomes):
        return genome_scores(genomes, prep.probability, prep.conn, groups=groups)

    def full_scorer(genomes):
        return hypothesis_scores(genomes, prep.probability, prep.conn, prep.ground_strength, ground=prep.ground,
                                 groups=groups)

    cands = evolve_recognize(prep.strength, prep.conn, prep.xy, d_min=scaled_d_min(prep.width, prep.height),
                             ground=prep.ground, runs=settings.runs, seed_population=settings.seed_population,
                             seed_leave_one_out=settings.seed_population,
                             components=groups,
                             archive_scorer=scorer if settings.archive else None, archive_size=settings.archive,
                             climb_scorer=full_scorer if settings.climb else None, climb_starts=settings.climb,
                             rng=rng)
    cands = with_drawn_frames(_with_ground(c, prep.ground) for c in cands)
    return rerank(cands, prep.probability, prep.conn, prep.ground_strength, ranking=settings.ranking,
                  limit=settings.top, groups=groups)


def recognize_array(
    image: np.ndarray,
    *,
    model=None,
    settings: RecognitionSettings = RecognitionSettings(),
    rng=None,
    name: str | None = None,
    progress=None,
) -> Recognition:
    """Recognise the mechanism in an image array ((H, W) or (H, W, 3), [0, 1]).

    ``progress`` is an optional callable taking a stage name ('detect', 'connect',
    'optimize', 'done'); the web page uses it to report where recognition is.
    """
    prep = prepare(image, model=model, settings=settings, progress=progress)
    if progress is not None:
        progress("optimize")
    t = time.perf_counter()
    candidates = optimize(prep, settings=settings, rng=rng)
    t_opt = time.perf_counter() - t
    extra = {"detection_radius": [float(r) for r in prep.radius]}
    reason = no_linkage_reason(prep, candidates, settings=settings)
    if reason is not None:
        candidates, extra["no_linkage"] = [], reason
    if progress is not None:
        progress("done")
    iu = np.triu_indices(len(prep.xy), 1)
    conns = tuple((int(i), int(j), float(prep.conn[i, j])) for i, j in zip(*iu, strict=True))
    timing = {**prep.timing_s, "optimize": t_opt}
    timing["total"] = sum(timing.values())
    return Recognition(
        Detections(prep.xy, prep.strength, prep.ground_strength, conns),
        tuple(candidates),
        image=name,
        width=prep.width,
        height=prep.height,
        timing_s=timing,
        extra={**extra, **_model_version(model)},
    )


def _model_version(model) -> dict[str, str]:
    """``{"model_version": ...}`` of the detector model used (design.md), when it has one."""
    from mechrec.vision import default_model

    version = (model or default_model()).version
    return {} if version is None else {"model_version": version}


def linkage_evidence(prep: Prepared, candidate: Candidate) -> tuple[float, int]:
    """How much of a linkage the image shows for ``candidate``: the mean connection
    strength of its edges (evidence of rigid links) and how many more confident joint
    detections (probability above 0.5) there are than it has joints (unexplained pins)."""
    d = candidate.detection_indices
    links = [prep.conn[d[i], d[j]] for i, j in candidate.edges]
    strong = int(np.count_nonzero(np.asarray(prep.probability) > 0.5))
    return (float(np.mean(links)) if links else 0.0), strong - len(d)


def no_linkage_reason(prep: Prepared, candidates, *, settings: RecognitionSettings = RecognitionSettings()):
    """Why the image holds no linkage (a sentence), or None when its best candidate
    has the evidence :attr:`RecognitionSettings.min_link_evidence` and
    :attr:`RecognitionSettings.max_unexplained_joints` ask for."""
    if not candidates:
        return None
    links, unexplained = linkage_evidence(prep, candidates[0])
    if settings.min_link_evidence is not None and links < settings.min_link_evidence:
        return (f"too little evidence of rigid links (mean connection strength {links:.2f} of the best "
                f"hypothesis, below {settings.min_link_evidence:g})")
    if settings.max_unexplained_joints is not None and unexplained > settings.max_unexplained_joints:
        return (f"{unexplained} more joint-like marks than the best hypothesis uses (a texture or clutter, "
                f"not a linkage figure)")
    return None


def _rescaled(rec: Recognition, sx: float, sy: float, width: int, height: int) -> Recognition:
    """The same result in pixels ``sx`` (``sy``) times larger: the file's own."""
    def joints(m):
        return Mechanism(tuple(Joint(j.x * sx, j.y * sy, j.ground) for j in m.joints), m.bodies)

    det = rec.detections
    xy = det.xy * np.array([sx, sy])
    cands = tuple(replace(c, mechanism=joints(c.mechanism)) for c in rec.candidates)
    radius = [r * (sx + sy) / 2 for r in rec.extra.get("detection_radius", [])]
    return replace(rec, detections=replace(det, xy=xy), candidates=cands, width=width, height=height,
                   extra={**rec.extra, "detection_radius": radius, "downscaled_by": [sx, sy]})


def recognize_image(path, *, model=None, settings: RecognitionSettings = RecognitionSettings(), rng=None,
                    progress=None) -> Recognition:
    """Recognise the mechanism in an image file (any common format).

    Images larger than ``settings.max_side`` are reduced while decoded; coordinates
    are reported in the file's own pixels.
    """
    from mechrec.vision import load_image_scaled

    image, (w, h) = load_image_scaled(path, max_side=settings.max_side)
    rec = recognize_array(image, model=model, settings=settings, rng=rng, name=Path(path).name, progress=progress)
    if (image.shape[1], image.shape[0]) != (w, h):
        rec = _rescaled(rec, w / image.shape[1], h / image.shape[0], w, h)
    return rec

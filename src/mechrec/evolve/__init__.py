"""NSGA-II recognition engine: detections to ranked mechanism hypotheses (paper §3.2).

The one call the recognition pipeline needs::

    from mechrec.evolve import recognize, TABLE1
    candidates = recognize(joint_strength,        # (N,)
                           connection_strength,   # (N, N) symmetric
                           positions,             # (N, 2) pixels
                           d_min=20.0, runs=1, rng=0)
    candidates[0].mechanism, candidates[0].objectives, candidates[0].detection_indices

``recognize`` builds a :class:`Problem`, runs ``runs`` independent :func:`nsga2`
runs with :data:`TABLE1` (μ = 200N, λ = μ, 20 generations, uniform crossover 0.9,
uniform mutation 0.1, tournament 0.05μ, noise σ = 0.02 on the strengths every
generation), merges the final populations and post-processes them (§3.2.4:
feasible only, duplicates removed, sorted connection strength first) into
:class:`mechrec.model.Candidate` objects, the ``candidates`` of a recognition result.
Same ``rng`` → same candidates.

Lower-level pieces: :func:`objectives` (f1..f5 of a ``(P, L)`` population; the
choices the paper leaves open are listed in :mod:`mechrec.evolve._objectives`),
:func:`constraints`, :func:`nsga2`, :func:`optimise`, :func:`rank_feasible`,
:func:`to_candidates`, :func:`crowding_distance`, :func:`pareto_ranks`; and the
reference it is validated against, :func:`pymoo_nsga2` (pymoo's NSGA2 set up as
Table 1) with :func:`hypervolume`.
"""

from mechrec.evolve._nsga2 import (
    RunResult,
    bernoulli_mask,
    nsga2,
    random_bits,
    tournament,
    uniform_crossover,
    uniform_mutation,
)
from mechrec.evolve._objectives import (
    OBJECTIVES,
    SIGNS,
    Problem,
    constraints,
    masked_edges,
    minimisation_form,
    objectives,
    strength_objectives,
)
from mechrec.evolve._postprocess import canonical, rank_feasible, to_candidates
from mechrec.evolve._pymoo import hypervolume, pymoo_nsga2
from mechrec.evolve._recognize import evidence_seeds, optimise, recognize
from mechrec.evolve._settings import TABLE1, NSGA2Settings
from mechrec.evolve._sorting import crowding_distance, pareto_ranks, survival_order

__all__ = [
    "OBJECTIVES",
    "SIGNS",
    "TABLE1",
    "NSGA2Settings",
    "Problem",
    "RunResult",
    "bernoulli_mask",
    "canonical",
    "constraints",
    "crowding_distance",
    "evidence_seeds",
    "hypervolume",
    "masked_edges",
    "minimisation_form",
    "nsga2",
    "objectives",
    "optimise",
    "pareto_ranks",
    "pymoo_nsga2",
    "random_bits",
    "rank_feasible",
    "recognize",
    "strength_objectives",
    "survival_order",
    "to_candidates",
    "tournament",
    "uniform_crossover",
    "uniform_mutation",
]

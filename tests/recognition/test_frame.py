import numpy as np

from mechrec.model import Candidate, Joint, Mechanism, kutzbach
from mechrec.recognition._frame import frame_readings, with_drawn_frames
from mechrec.recognition._ranking import drawn_frame_tilt, frame_pairs, likelihood_scores, rerank

# A four-bar drawn with its frame as a bar: pivots 0 and 3 on a level base, 1 and 2 above.
XY = np.array([[0, 100], [30, 20], [110, 10], [120, 100]], float)
LOOP = [(0, 1), (1, 2), (2, 3), (3, 0)]


def _cand(edges, used=(0, 1, 2, 3)):
    joints = [Joint(*XY[d]) for d in used]
    local = {d: k for k, d in enumerate(used)}
    mech = Mechanism.from_edges(joints, [(local[i], local[j]) for i, j in edges])
    return Candidate(mech, 0, tuple((local[i], local[j]) for i, j in edges), kutzbach(mech), True, {}, tuple(used))


def test_a_closed_loop_without_ground_is_read_with_each_body_as_the_frame():
    loop = _cand(LOOP)
    assert not loop.mechanism.ground_mask().any() and loop.dof == 1
    readings = frame_readings(loop)
    assert len(readings) == 4
    frames = set()
    for r in readings:
        assert len(r.mechanism.bodies) == 3 and r.dof == 1 and len(r.edges) == 3
        ground = tuple(np.flatnonzero(r.mechanism.ground_mask()))
        assert ground == tuple(sorted(r.extra["frame_drawn"]))
        frames.add(ground)
    assert frames == {(0, 1), (1, 2), (2, 3), (0, 3)}


def test_a_candidate_with_a_ground_joint_is_left_as_it_is():
    chain = _cand([(0, 1), (1, 2), (2, 3)])
    assert frame_readings(chain) == [chain]


def test_readings_already_among_the_candidates_are_not_repeated():
    chain = _cand([(0, 1), (1, 2), (2, 3)])  # the reading with the base 0-3 as the frame
    out = with_drawn_frames([chain, _cand(LOOP)])
    assert len(out) == 4 and out[0] is chain
    keys = {frozenset(tuple(sorted(e)) for e in c.edges) for c in out}
    assert len(keys) == 4


def test_the_level_drawn_frame_ranks_first_when_no_ground_symbol_tells():
    q = np.full(4, 0.8)
    conn = np.full((4, 4), 0.01)
    for i, j in LOOP:
        conn[i, j] = conn[j, i] = 0.99  # every bar drawn alike, the frame too
    g = np.full(4, -5.0)  # no ground symbol anywhere
    readings = with_drawn_frames([_cand(LOOP)])
    ranked = rerank(readings, q, conn, g)
    assert set(np.flatnonzero(ranked[0].mechanism.ground_mask())) == {0, 3}
    # every reading explains the same pairs (its frame's as the frame's), so only the tilt differs
    base = likelihood_scores(readings, q, conn, g, level_weight=0)
    assert np.allclose(base, base[0])


def test_the_tilt_is_that_of_the_drawn_frame_pairs():
    q = np.full(4, 0.8)
    conn = np.full((4, 4), 0.01)
    for i, j in LOOP:
        conn[i, j] = conn[j, i] = 0.99
    cands = [_cand([(0, 1), (1, 2), (2, 3)]), _cand([(1, 2), (2, 3), (3, 0)])]  # frames 0-3 and 0-1
    from mechrec.model import encode

    genomes = np.array([encode(c.detection_indices, c.edges, 4) for c in cands], bool)
    on = np.array([c.mechanism.ground_mask() for c in cands])
    tilt = drawn_frame_tilt(cands, frame_pairs(genomes, on, q, conn), 4)
    assert np.isclose(tilt[0], 0.0)
    assert np.isclose(tilt[1], 80 / np.hypot(30, 80))
    # a frame drawn only as symbols (its pair unlikely) has no tilt to charge
    conn[0, 3] = conn[3, 0] = 0.01
    tilt = drawn_frame_tilt(cands[:1], frame_pairs(genomes[:1], on[:1], q, conn), 4)
    assert tilt[0] == 0.0

import numpy as np

from mechrec.model import Candidate, Joint, Mechanism, instantaneous_analysis, kutzbach
from mechrec.recognition._ranking import BODY_COST, detection_groups, likelihood_scores, rerank

# Seven detections: a four-bar 0-1-2-3 (pivots 0, 3) and a dyad 4-5-6 (pivots 4, 6).
XY = np.array([[0, 0], [20, 60], [90, 70], [100, 0], [200, 0], [230, 50], [260, 0]], float)


def _cand(edges, used):
    joints = [Joint(*XY[d]) for d in used]
    local = {d: k for k, d in enumerate(used)}
    mech = Mechanism.from_edges(joints, [(local[i], local[j]) for i, j in edges])
    return Candidate(mech, 0, tuple((local[i], local[j]) for i, j in edges), kutzbach(mech), True, {}, tuple(used))


def _evidence():
    q = np.full(7, 0.8)  # at the ranking's JOINT_CAP
    conn = np.full((7, 7), 0.01)
    for i, j in [(0, 1), (1, 2), (2, 3), (4, 5), (5, 6)]:
        conn[i, j] = conn[j, i] = 0.99
    return q, conn


def test_a_candidate_with_an_immobile_body_ranks_after_one_whose_bodies_all_move():
    q, conn = _evidence()
    conn[3, 4] = conn[4, 3] = 0.3  # the dyad's pivot 4 is drawn on the four-bar's base: one group of detections
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    with_dyad = _cand([(0, 1), (1, 2), (2, 3), (4, 5), (5, 6)], [0, 1, 2, 3, 4, 5, 6])
    # Kutzbach says 1 for both (the dyad is a structure: 0 DOF), and the dyad explains more evidence ...
    assert kutzbach(with_dyad.mechanism) == 1 and instantaneous_analysis(with_dyad.mechanism).immobile_bodies
    s = likelihood_scores([four_bar, with_dyad], q, conn)
    assert s[1] > s[0]
    # ... but cannot move, so the four-bar comes first
    ranked = rerank([with_dyad, four_bar], q, conn)
    assert [c.detection_indices for c in ranked] == [(0, 1, 2, 3), (0, 1, 2, 3, 4, 5, 6)]
    assert [c.rank for c in ranked] == [1, 2]


def test_ground_evidence_prefers_the_hypothesis_whose_pivots_carry_ground_symbols():
    q, conn = _evidence()
    for i, j in [(1, 3), (3, 0)]:
        conn[i, j] = conn[j, i] = 0.99
    a = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])  # pivots 0 and 3
    b = _cand([(1, 0), (0, 3), (3, 2)], [0, 1, 2, 3])  # pivots 1 and 2
    assert set(a.mechanism.ground) == {0, 3} and set(b.mechanism.ground) == {1, 2}
    g = np.array([5.0, -5.0, -5.0, 5.0, 0, 0, 0])
    sa, sb = likelihood_scores([a, b], q, conn, level_weight=0)
    assert np.isclose(sa, sb)  # the connections alone cannot tell them apart
    ga, gb = likelihood_scores([a, b], q, conn, g, level_weight=0)
    assert np.isclose(ga - gb, 2 * 0.5 * 4.0 * 4)  # four joints, each +-0.5 * clip(5, 4): symbols are drawn
    assert rerank([b, a], q, conn, g)[0].mechanism.ground == a.mechanism.ground


def test_edges_to_a_doubtful_detection_are_discounted_by_its_probability():
    # detection 4 (a letter beside the link, say) has strong conditional connections to 0 and 1
    q, conn = _evidence()
    q[4] = 0.2
    conn[0, 4] = conn[4, 0] = conn[1, 4] = conn[4, 1] = 0.99
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    joints = [Joint(*XY[d]) for d in (0, 1, 2, 3, 4)]
    mech = Mechanism(tuple(joints), ((0, 1, 4), (1, 2), (2, 3)))
    with_letter = Candidate(mech, 0, mech.edges, kutzbach(mech), True, {}, (0, 1, 2, 3, 4))
    s = likelihood_scores([four_bar, with_letter], q, conn)
    # the letter's two edges would add 2 * logit(0.99) = 9.2 and its joint term logit(0.2) = -1.4;
    # discounted by sqrt(0.2 * 0.8) they add 2 * logit(0.40) = -0.8
    expected = np.log(0.2 / 0.8) + 2 * np.log(0.99 * np.sqrt(0.16) / (1 - 0.99 * np.sqrt(0.16)))
    assert np.isclose(s[1] - s[0], expected)
    assert s[0] > s[1]


def test_detections_with_no_plausible_link_to_a_candidate_do_not_count_for_or_against_it():
    # the dyad 4-5-6 is a fragment of another figure: no pair to the four-bar reaches 0.2
    q, conn = _evidence()
    assert detection_groups(conn).tolist() == [0, 0, 0, 0, 1, 1, 1]
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    joined = _cand([(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6)], [0, 1, 2, 3, 4, 5, 6])  # a false edge 3-4
    s_alone, s_joined = likelihood_scores([four_bar, joined], q, conn)
    assert s_alone > s_joined
    # the four-bar's score is what it would be on a page without the fragment
    (s_page,) = likelihood_scores([four_bar], q[:4], conn[:4, :4])
    assert np.isclose(s_alone, s_page)
    # once the fragment is linked (pair 3-4 plausible), leaving its joints out costs
    conn[3, 4] = conn[4, 3] = 0.3
    assert detection_groups(conn).tolist() == [0] * 7
    (s_linked,) = likelihood_scores([four_bar], q, conn)
    assert s_linked < s_alone - 3 * np.log(1 / 0.1)


def test_a_candidate_with_two_bodies_on_top_of_each_other_ranks_after_one_without():
    from mechrec.recognition._ranking import OVERLAP_DEGREES, min_body_angle

    # detection 4 is a point marked on the link 2-3 (a coupler point): a body 3-4 would lie along 2-3
    xy = np.vstack([XY[:4], [[94.0, 42.0]]])
    q, conn = np.full(5, 0.9), np.full((5, 5), 0.01)
    for i, j in [(0, 1), (1, 2), (2, 3), (3, 4), (2, 4), (1, 4)]:
        conn[i, j] = conn[j, i] = 0.99

    def cand(edges, used):
        joints = [Joint(*xy[d], ground=d in (0, 3)) for d in used]
        local = {d: k for k, d in enumerate(used)}
        mech = Mechanism.from_edges(joints, [(local[i], local[j]) for i, j in edges])
        return Candidate(mech, 0, tuple((local[i], local[j]) for i, j in edges), kutzbach(mech), True, {},
                         tuple(used))

    four_bar = cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    with_point = cand([(0, 1), (1, 2), (2, 3), (1, 4), (3, 4)], [0, 1, 2, 3, 4])  # a dyad 1-4-3 along 2-3
    assert kutzbach(with_point.mechanism) == 1 and not instantaneous_analysis(with_point.mechanism).immobile_bodies
    assert min_body_angle(with_point.mechanism) < OVERLAP_DEGREES < min_body_angle(four_bar.mechanism)
    s = likelihood_scores([four_bar, with_point], q, conn)
    assert s[1] > s[0]  # the point explains more evidence ...
    assert rerank([with_point, four_bar], q, conn)[0].detection_indices == (0, 1, 2, 3)  # ... but cannot be drawn
    assert min_body_angle(Mechanism.from_edges([Joint(0, 0), Joint(1, 0)], [(0, 1)])) == 180.0


def test_genome_scores_are_the_log_likelihood_of_the_detections_in_the_groups_touched():
    from math import log, sqrt

    from mechrec.experiments import DetectionParams, parameterized_detections
    from mechrec.model import atlas, encode
    from mechrec.recognition._pipeline import Prepared, RecognitionSettings, optimize
    from mechrec.recognition._ranking import JOINT_CAP, genome_scores

    truth = atlas()["watt-binary-ground"].mechanism(rng=0)
    det = parameterized_detections(truth, DetectionParams(0.9, -0.2, 0.1, 0.1, -0.4, 0.1, 0.1), rng=0)
    n = len(det.positions)
    q = np.clip(det.joint_strength, 0.05, 0.95)
    q[:2] = 0.99  # above JOINT_CAP: the cap is exercised
    conn = det.connection_strength
    prep = Prepared(800, 600, det.positions, det.joint_strength, np.zeros(n), np.full(n, 5.0), conn, q,
                    np.zeros(n, bool), {})
    cands = optimize(prep, settings=RecognitionSettings(top=None), rng=0)
    assert len(cands) > 3
    groups = detection_groups(conn)

    def by_hand(used, edges):  # every joint and pair of the touched groups: used or not
        live = [i for i in range(n) if groups[i] in {groups[u] for u in used}]
        qc = [min(x, JOINT_CAP) for x in q]
        total = 0.0
        for a, i in enumerate(live):
            total += log(qc[i]) if i in used else log(1 - qc[i])
            for k in live[a + 1:]:
                p = min(max(conn[i, k] * sqrt(qc[i] * qc[k]), 1e-3), 1 - 1e-3)
                total += log(p) if (i, k) in edges else log(1 - p)
        return total

    expected, genomes = [], []
    for c in cands:
        used = [int(d) for d in c.detection_indices]
        edges = {tuple(sorted((used[a], used[b]))) for a, b in c.edges}
        expected.append(by_hand(set(used), edges))
        genomes.append(encode(used, edges, n))
    np.testing.assert_allclose(genome_scores(np.array(genomes), q, conn, mark_weight=0.0), expected, atol=1e-9)
    np.testing.assert_allclose(likelihood_scores(cands, q, conn, body_cost=0.0, mark_weight=0.0, frame_weight=0.0),
                               expected, atol=1e-9)
    bodies = np.array([len(c.mechanism.bodies) for c in cands])
    np.testing.assert_allclose(likelihood_scores(cands, q, conn, mark_weight=0.0, frame_weight=0.0),
                               np.array(expected) - BODY_COST * bodies, atol=1e-9)

    def frame_by_hand(c):  # pairs of the candidate's ground joints that are no edge: likely ones explained
        used = [int(d) for d in c.detection_indices]
        on = [d for d, g in zip(used, c.mechanism.ground_mask(), strict=True) if g]
        edges = {tuple(sorted((used[a], used[b]))) for a, b in c.edges}
        qc = [min(x, JOINT_CAP) for x in q]
        total = 0.0
        for a, i in enumerate(sorted(on)):
            for k in sorted(on)[a + 1:]:
                p = min(max(conn[i, k] * sqrt(qc[i] * qc[k]), 1e-3), 1 - 1e-3)
                total += max(0.0, log(p / (1 - p))) if (i, k) not in edges else 0.0
        return total

    frames = [frame_by_hand(c) for c in cands]
    np.testing.assert_allclose(likelihood_scores(cands, q, conn, mark_weight=0.0),
                               np.array(expected) - BODY_COST * bodies + frames, atol=1e-9)

    def marks_by_hand(used, edges):  # each left-out detection of the touched groups: its best edge
        live = [i for i in range(n) if groups[i] in {groups[u] for u in used}]
        qc = [min(x, JOINT_CAP) for x in q]

        def lg(i, k):
            p = min(max(conn[i, k] * sqrt(qc[i] * qc[k]), 1e-3), 1 - 1e-3)
            return log(p / (1 - p))
        return sum(max([lg(k, a) + lg(k, b) for a, b in edges if lg(k, a) > 0 and lg(k, b) > 0], default=0.0)
                   for k in live if k not in used)

    # a mark: a detection left out of the first candidate, linked strongly to both ends of one of its edges
    used0 = set(cands[0].detection_indices)
    k = next(i for i in range(n) if i not in used0 and groups[i] == groups[cands[0].detection_indices[0]])
    a, b = (cands[0].detection_indices[e] for e in cands[0].edges[0])
    conn = conn.copy()
    conn[k, [a, b]] = conn[[a, b], k] = 0.99
    expected = [by_hand({int(d) for d in c.detection_indices},
                        {tuple(sorted((c.detection_indices[a], c.detection_indices[b]))) for a, b in c.edges})
                for c in cands]
    marks = [marks_by_hand({int(d) for d in c.detection_indices},
                           {tuple(sorted((c.detection_indices[a], c.detection_indices[b]))) for a, b in c.edges})
             for c in cands]
    assert marks[0] > 0  # the term is exercised
    np.testing.assert_allclose(genome_scores(np.array(genomes), q, conn), np.add(expected, marks), atol=1e-9)


def test_joint_cap_keeps_two_confident_false_detections_from_outbidding_the_four_bar(monkeypatch):
    from mechrec.model import encode
    from mechrec.recognition import _ranking
    from mechrec.recognition._ranking import JOINT_CAP, genome_scores

    # held-out scan 0110 of mech130: a four-bar 0-1-2-3 drawn with full-strength edges, and two false
    # detections 4, 5 on the ground symbols under pivots 2 and 1, as confident as the joints.
    q = np.array([0.99, 0.99, 0.98, 0.97, 0.97, 0.92])
    conn = np.zeros((6, 6))
    for (i, j), c in {(0, 1): 1.0, (0, 3): 1.0, (2, 3): 1.0, (1, 5): 0.7, (2, 4): 0.7, (4, 5): 0.96}.items():
        conn[i, j] = conn[j, i] = c
    truth = encode([0, 1, 2, 3], [(0, 1), (0, 3), (2, 3)], 6)
    padded = encode(range(6), [(0, 1), (0, 3), (2, 3), (1, 5), (2, 4), (4, 5), (3, 4)], 6)
    assert JOINT_CAP < 0.9
    capped = genome_scores(np.array([truth, padded]), q, conn)
    monkeypatch.setattr(_ranking, "JOINT_CAP", 1.0)
    raw = genome_scores(np.array([truth, padded]), q, conn)
    assert raw[1] > raw[0]  # trusting 0.97 outright, leaving the false pair out costs more than a 0.0 edge
    assert capped[0] > capped[1]


def test_of_two_hypotheses_the_evidence_scores_alike_the_one_with_fewer_bodies_ranks_first():
    # held-out scan 0117 of mech130: two false detections 4, 5 (a point on a thin construction line,
    # read at the cap) hang a dyad on the four-bar 0-1-2-3 with two weak edges.
    q, conn = _evidence()
    conn[2, 4] = conn[4, 2] = conn[4, 5] = conn[5, 4] = 0.35
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    with_dyad = _cand([(0, 1), (1, 2), (2, 3), (2, 4), (4, 5)], [0, 1, 2, 3, 4, 5])  # 5: a third pivot
    assert len(with_dyad.mechanism.bodies) == len(four_bar.mechanism.bodies) + 2
    assert kutzbach(with_dyad.mechanism) == 1 and not instantaneous_analysis(with_dyad.mechanism).immobile_bodies
    s0 = likelihood_scores([four_bar, with_dyad], q, conn, body_cost=0.0)
    assert 0 < s0[1] - s0[0] < 2 * BODY_COST  # the evidence alone takes the dyad in, by less than its prior
    ranked = rerank([with_dyad, four_bar], q, conn)
    assert [c.detection_indices for c in ranked] == [(0, 1, 2, 3), (0, 1, 2, 3, 4, 5)]


def test_a_coupler_point_on_the_coupler_is_a_mark_on_that_body_not_the_joint_of_a_dyad():
    # held-out scan 0114 of mech130 (its detector's own numbers): the four-bar 0-1-2-3 (pivots 0, 3),
    # a traced coupler point 4 drawn as a dot with thin lines to both coupler joints 1 and 2, and a
    # link number 5 on the line from 4 to 2. Reading 4 as a third pivot and 5 as a joint made a dyad
    # 4-5-2 of those lines, a six-bar that explained the coupler point's strong pairs.
    from mechrec.recognition._ranking import MARK_WEIGHT, mark_scores

    q = np.array([0.98, 0.99, 0.99, 0.96, 0.90, 0.134])
    conn = np.full((6, 6), 0.001)
    for (i, j), c in {(0, 1): 1.0, (1, 2): 1.0, (2, 3): 0.998, (1, 4): 0.999, (2, 4): 0.774,
                      (4, 5): 0.999, (2, 5): 1.0, (3, 5): 0.854}.items():
        conn[i, j] = conn[j, i] = c
    ground = np.array([3.1, -7.7, -7.6, 4.6, 3.4, -6.9])
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    six_bar = _cand([(0, 1), (1, 2), (2, 3), (4, 5), (2, 5)], [0, 1, 2, 3, 4, 5])
    assert kutzbach(six_bar.mechanism) == 1 and not instantaneous_analysis(six_bar.mechanism).immobile_bodies
    # with the ground evidence as strong against as for (no floor), only the marks tell them apart
    plain = likelihood_scores([four_bar, six_bar], q, conn, ground, mark_weight=0.0, ground_floor=-4.0)
    assert plain[1] > plain[0]  # without marks the dyad wins
    assert MARK_WEIGHT > 0
    marked = likelihood_scores([four_bar, six_bar], q, conn, ground, ground_floor=-4.0)
    assert marked[0] > marked[1]
    ranked = rerank([six_bar, four_bar], q, conn, ground)
    assert [c.detection_indices for c in ranked] == [(0, 1, 2, 3), (0, 1, 2, 3, 4, 5)]
    # the mark is 4 on the coupler 1-2, with the logits of its two discounted pairs; 5 is too doubtful
    # a detection for its pairs to be more likely than not
    from mechrec.model import edge_pairs, encode
    rows, cols = edge_pairs(6)
    qc = np.minimum(q, 0.8)
    pt = conn[rows, cols] * np.sqrt(qc[rows] * qc[cols])
    g = np.array([encode([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)], 6)])
    lg = lambda p: np.log(p / (1 - p))  # noqa: E731
    expected = lg(0.999 * 0.8) + lg(0.774 * 0.8)
    np.testing.assert_allclose(mark_scores(g, pt, 6), [expected])
    assert mark_scores(np.array([encode(range(6), [(0, 1), (1, 2), (2, 3), (4, 5), (2, 5)], 6)]), pt, 6)[0] == 0.0


def test_a_joint_the_evidence_reads_as_a_joint_stays_one_when_it_could_be_a_mark():
    # a Watt six-bar: the ternary coupler 1-2-4 of the four-bar 0-1-2-3, whose third joint 4 also
    # holds the dyad 4-5-6 (pivot 6). Leaving 4 out as a mark of the coupler explains its coupler
    # pairs, but not its link to 5.
    q, conn = _evidence()
    for i, j in [(1, 4), (2, 4)]:
        conn[i, j] = conn[j, i] = 0.99
    six_bar = _cand([(0, 1), (1, 2), (2, 3), (1, 4), (2, 4), (4, 5), (5, 6)], list(range(7)))
    four_bar = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])
    assert kutzbach(six_bar.mechanism) == 1
    s = likelihood_scores([four_bar, six_bar], q, conn)
    assert s[1] > s[0]
    assert likelihood_scores([four_bar], q, conn)[0] > likelihood_scores([four_bar], q, conn, mark_weight=0.0)[0]


def test_hypothesis_scores_of_bare_genomes_are_the_candidates_likelihood_scores():
    from mechrec.experiments import DetectionParams, parameterized_detections
    from mechrec.model import atlas, encode
    from mechrec.recognition._pipeline import Prepared, RecognitionSettings, optimize
    from mechrec.recognition._ranking import hypothesis_scores

    truth = atlas()["stephenson-ternary-ground"].mechanism(rng=0)
    det = parameterized_detections(truth, DetectionParams(0.9, -0.2, 0.1, 0.1, -0.4, 0.1, 0.1), rng=1)
    n = len(det.positions)
    q = np.clip(det.joint_strength, 0.05, 0.95)
    conn = det.connection_strength
    ground = np.random.default_rng(0).normal(0, 4, n)
    flags = ground > 5  # some joints flagged ground, as the pipeline's confident ground pivots
    prep = Prepared(800, 600, det.positions, det.joint_strength, ground, np.full(n, 5.0), conn, q, flags, {})
    cands = optimize(prep, settings=RecognitionSettings(top=None, climb=0), rng=0)
    assert len(cands) > 3
    genomes = np.array([encode(c.detection_indices, [(c.detection_indices[a], c.detection_indices[b])
                                                     for a, b in c.edges], n) for c in cands])
    np.testing.assert_allclose(hypothesis_scores(genomes, q, conn, ground, ground=flags),
                               likelihood_scores(cands, q, conn, ground), atol=1e-9)


def test_a_frame_drawn_between_the_pivots_is_evidence_for_the_frame_not_for_a_fourth_body():
    """A four-bar whose frame is drawn as a bar between its pivots 0 and 3: the strong 0-3 pair is the
    frame's, so the four-bar outranks the floating four-body loop that reads the frame bar as a link."""
    from mechrec.recognition._ranking import hypothesis_scores

    q = np.full(4, 0.8)
    conn = np.full((4, 4), 0.01)
    for i, j in [(0, 1), (1, 2), (2, 3), (0, 3)]:
        conn[i, j] = conn[j, i] = 0.99
    truth, loop = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3]), _cand([(0, 1), (1, 2), (2, 3), (0, 3)], [0, 1, 2, 3])
    assert list(truth.mechanism.ground_mask()) == [True, False, False, True]
    assert not loop.mechanism.ground_mask().any()
    with_frame = likelihood_scores([truth, loop], q, conn)
    without = likelihood_scores([truth, loop], q, conn, frame_weight=0.0)
    assert without[1] > without[0]  # the frame bar, read as a body, wins without the frame term
    assert with_frame[0] > with_frame[1]
    # a frame drawn only as symbols (an unlikely 0-3 pair) costs the four-bar nothing
    conn[0, 3] = conn[3, 0] = 0.01
    np.testing.assert_allclose(likelihood_scores([truth], q, conn),
                               likelihood_scores([truth], q, conn, frame_weight=0.0))
    # bare genomes score alike
    from mechrec.model import encode

    genomes = np.array([encode([0, 1, 2, 3], [(0, 1), (1, 2), (2, 3)], 4)])
    np.testing.assert_allclose(hypothesis_scores(genomes, q, conn), likelihood_scores([truth], q, conn))


def test_a_missing_ground_symbol_is_weak_evidence_and_a_drawn_one_strong():
    from mechrec.recognition._ranking import GROUND_FLOOR

    q, conn = _evidence()
    a = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])  # pivots 0 and 3
    faint = np.array([-1.0, 0, 0, 0, 0, 0, 0])
    absent = np.array([-9.0, 0, 0, 0, 0, 0, 0])
    drawn = np.array([9.0, 0, 0, 0, 0, 0, 0])
    s_faint, s_absent, s_drawn = (likelihood_scores([a], q, conn, g)[0] for g in (faint, absent, drawn))
    assert GROUND_FLOOR == -1.0
    assert np.isclose(s_absent, s_faint)  # no symbol at pivot 0: no worse than a doubtful one
    assert np.isclose(s_drawn - s_faint, 0.5 * (4.0 - GROUND_FLOOR))  # a drawn symbol counts up to the clip


def test_where_the_figure_draws_ground_symbols_a_pivot_without_one_counts_against_it():
    from mechrec.recognition._ranking import symbols_drawn

    q, conn = _evidence()
    a = _cand([(0, 1), (1, 2), (2, 3)], [0, 1, 2, 3])  # pivots 0 and 3
    drawn_elsewhere = np.array([-9.0, 0, 0, 0, 6.0, 0, 6.0])  # the dyad's pivots 4 and 6 carry symbols
    faint_elsewhere = np.array([-1.0, 0, 0, 0, 6.0, 0, 6.0])
    assert symbols_drawn(drawn_elsewhere) and not symbols_drawn(np.array([-9.0, 0, 0, 0, 6.0, 0, 0]))
    s_absent, s_faint = (likelihood_scores([a], q, conn, g)[0] for g in (drawn_elsewhere, faint_elsewhere))
    assert np.isclose(s_faint - s_absent, 0.5 * (4.0 - 1.0))  # -9 counts as -4 there, not as the floor


def test_detection_groups_are_scipys_connected_components_numbered_alike():
    from scipy.sparse.csgraph import connected_components

    rng = np.random.default_rng(0)
    for trial in range(300):
        n = int(rng.integers(1, 16))
        conn = rng.random((n, n))
        if trial % 2:
            conn = (conn + conn.T) / 2  # symmetric, as the pipeline's; the others are read as undirected too
        expected = connected_components(conn >= 0.8, directed=False)[1]
        assert detection_groups(conn, 0.8).tolist() == expected.tolist()
    assert detection_groups(np.zeros((0, 0))).shape == (0,)

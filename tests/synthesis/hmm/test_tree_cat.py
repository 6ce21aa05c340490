"""Decision trees and cluster adaptive training on constructed data with known structure."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synthesis.hmm.cat import CATStream, Segments
from synthesis.hmm.generation import expression_lambda, state_boundaries
from synthesis.hmm.training import viterbi_segmentation
from synthesis.hmm.tree import Stats, grow_tree


def frames_stats(values):
    values = np.atleast_2d(values)
    return len(values), values.sum(0), (values**2).sum(0)


def make_stats(groups):
    n, s1, s2 = zip(*(frames_stats(g) for g in groups), strict=True)
    return Stats(np.array(n, float), np.array(s1), np.array(s2))


def test_tree_splits_on_the_question_that_matters(rng):
    # 200 segments; question 3 decides the mean, the others are noise
    answers = rng.random((200, 6)) > 0.5
    groups = [rng.normal(5.0 if a[3] else -5.0, 1.0, (10, 2)) for a in answers]
    tree, leaf = grow_tree(make_stats(groups), answers, min_occupancy=5)
    assert tree.question[0] == 3
    assert tree.n_leaves <= 4
    assert_allclose(tree.leaves_of(answers), leaf)


def test_routing_contexts_matches_walking_the_tree_one_context_at_a_time(rng):
    """``leaves_of`` moves every context a level per step; walking each context down by itself
    is the independent reference, on a deep tree with unbalanced branches."""
    answers = rng.random((300, 12)) > 0.5
    mean = 4.0 * answers[:, 0] + 2.0 * (answers[:, 0] & answers[:, 5]) + 1.0 * (~answers[:, 0] & answers[:, 7])
    groups = [rng.normal(m + 0.5 * a[9], 0.3, (20, 2)) for m, a in zip(mean, answers, strict=True)]
    tree, leaf = grow_tree(make_stats(groups), answers, min_occupancy=5)
    assert tree.n_leaves >= 5

    def walk(context):
        node = 0
        while tree.question[node] >= 0:
            node = tree.yes[node] if context[tree.question[node]] else tree.no[node]
        return tree.leaf[node]

    assert list(tree.leaves_of(answers)) == [walk(a) for a in answers] == list(leaf)
    single, _ = grow_tree(make_stats(groups[:3]), answers[:3], min_occupancy=50)
    assert single.n_leaves == 1 and list(single.leaves_of(answers[:4])) == [0] * 4


def test_mdl_stops_on_pure_noise(rng):
    answers = rng.random((100, 8)) > 0.5
    groups = [rng.normal(0.0, 1.0, (10, 3)) for _ in answers]
    tree, _ = grow_tree(make_stats(groups), answers)
    assert tree.n_leaves == 1


def test_min_occupancy_is_respected(rng):
    answers = np.zeros((50, 1), bool)
    answers[:2, 0] = True
    groups = [rng.normal(10.0 if a[0] else 0.0, 0.1, (3, 1)) for a in answers]
    tree, _ = grow_tree(make_stats(groups), answers, min_occupancy=10)
    assert tree.n_leaves == 1  # the 6 frames on the "yes" side are too few


def synthetic_cat_data(rng, n_emotions=3, per_cell=40, dims=2):
    """Contexts answer one question (q0); the bias depends on q0, and each emotion adds its own
    offset that also depends on q0."""
    answers, emotion, groups, truth = [], [], [], []
    bias = {False: np.array([0.0, 1.0]), True: np.array([4.0, -2.0])}
    offset = rng.normal(0, 3, (n_emotions, 2, dims))
    for e in range(n_emotions):
        for q in (False, True):
            for _ in range(per_cell):
                mean = bias[q] + offset[e, int(q)]
                groups.append(rng.normal(mean, 0.3, (8, dims)))
                answers.append([q, rng.random() > 0.5])
                emotion.append(e)
                truth.append(mean)
    seg = Segments(np.array(answers), np.array(emotion), np.zeros(len(groups), int), make_stats(groups))
    return seg, np.array(truth)


def test_cat_recovers_emotion_dependent_means(rng):
    seg, truth = synthetic_cat_data(rng)
    stream = CATStream(n_states=1, n_emotions=3, min_occupancy=5).fit(seg)
    assert_allclose(stream.segment_means(seg), truth, atol=0.15)
    # the log-likelihood never falls over the re-estimation rounds
    assert np.all(np.diff(stream.log_likelihood_) > -1e-6)
    # predictions for the training contexts equal the training means (eq. 11)
    for e in range(3):
        rows = seg.emotion == e
        mean, variance = stream.predict(seg.answers[rows], 0, stream.weights_[e])
        assert_allclose(mean, stream.segment_means(seg)[rows], atol=1e-9)
        assert np.all(variance > 0)


def test_interpolated_weights_give_interpolated_means(rng):
    seg, _ = synthetic_cat_data(rng)
    stream = CATStream(n_states=1, n_emotions=3, min_occupancy=5).fit(seg)
    row = seg.answers[:1]
    a, _ = stream.predict(row, 0, stream.weights_[0])
    b, _ = stream.predict(row, 0, stream.weights_[1])
    mix, _ = stream.predict(row, 0, 0.5 * (stream.weights_[0] + stream.weights_[1]))
    assert_allclose(mix, 0.5 * (a + b), atol=1e-9)  # means are linear in lambda


def test_expression_lambda_interpolates_and_extrapolates():
    lambdas = np.hstack([np.ones((6, 1)), np.eye(6)])
    assert_allclose(expression_lambda(np.eye(6)[4], lambdas), lambdas[4])
    mix = expression_lambda(np.array([0, 0, 0, 0, 0.5, 0.5]), lambdas)
    assert_allclose(mix, [1, 0, 0, 0, 0, 0.5, 0.5])
    beyond = expression_lambda(np.array([0, 0, 1.5, 0, 0, 0]), lambdas)
    assert_allclose(beyond, [1, -0.5, 0, 1.5, 0, 0, 0])
    from synthesis.errors import UsageError

    with pytest.raises(UsageError, match="all zero"):
        expression_lambda(np.zeros(6), lambdas)
    with pytest.raises(UsageError, match=">= 0"):
        expression_lambda(-np.eye(6)[0], lambdas)


@pytest.mark.parametrize("frames", [0, 3, 5, 12, 40])
def test_state_boundaries_cover_the_phone(frames):
    bounds = state_boundaries(frames, np.array([1.0, 2.0, 4.0, 2.0, 1.0]))
    assert bounds[0] == 0 and bounds[-1] == frames and np.all(np.diff(bounds) >= 0)
    if frames >= 5:
        assert np.all(np.diff(bounds) >= 1)
    if frames == 40:
        assert_allclose(np.diff(bounds), [4, 8, 16, 8, 4], atol=1)


def test_viterbi_finds_planted_state_changes():
    means = np.array([[0.0], [5.0], [10.0]])
    obs = np.array([[0.1], [-0.2], [5.1], [4.9], [5.0], [9.8], [10.2]])
    assert_allclose(viterbi_segmentation(obs, means, np.ones_like(means)), [0, 2, 5, 7])

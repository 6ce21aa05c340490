"""Generation of AAM parameter trajectories for any point of the expression space (section 4)."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import numpy as np

from synthesis import EMOTIONS
from synthesis.errors import UsageError
from synthesis.frontend.labels import PAUSE
from synthesis.frontend.questions import answer_matrix, question_set
from synthesis.hmm.cat import CATStream
from synthesis.hmm.features import MODEL_RATE
from synthesis.hmm.gv import GlobalVariance, mlpg_gv, speech_frames
from synthesis.hmm.mlpg import mlpg


def expression_lambda(weights: np.ndarray, emotion_lambdas: np.ndarray) -> np.ndarray:
    """CAT weights for expression weights w (one per emotion, >= 0, not all zero).

    lambda(w) = sum_e w_e lambda_e + (1 - sum_e w_e) lambda_neutral: an emotion alone gives its own
    lambda, weights summing to 1 interpolate, and larger weights extrapolate away from neutral.

    Parameters
    ----------
    weights : ndarray of shape (n_emotions,)
    emotion_lambdas : ndarray of shape (n_emotions, 1 + n_emotions)

    Returns
    -------
    ndarray of shape (1 + n_emotions,)
    """
    weights = np.asarray(weights, float)
    if weights.shape != (len(emotion_lambdas),):
        raise UsageError(f"{len(weights)} expression weights given, {len(emotion_lambdas)} expected")
    if np.any(weights < 0):
        raise UsageError("expression weights must be >= 0")
    if not weights.any():
        raise UsageError("the expression weights are all zero: give at least one emotion a weight, e.g. happy=1")
    neutral = emotion_lambdas[EMOTIONS.index("neutral")]
    mixed = weights @ emotion_lambdas + (1 - weights.sum()) * neutral
    mixed[0] = 1.0  # the bias cluster
    return mixed


def state_boundaries(n_frames: int, state_durations: np.ndarray) -> np.ndarray:
    """Split a phone of ``n_frames`` frames among its states in proportion to their predicted
    durations, every state getting at least one frame when there are enough."""
    d = np.maximum(np.asarray(state_durations, float), 1e-3)
    k = len(d)
    if n_frames >= k:
        extra = n_frames - k
        cuts = np.round(np.cumsum(d) / d.sum() * extra).astype(int)
        return np.concatenate([[0], cuts + np.arange(1, k + 1)]).astype(int)
    return np.concatenate([np.arange(n_frames + 1), np.full(k - n_frames, n_frames)])


def generate_trajectory(
    stream: CATStream,
    duration: CATStream,
    inventory: tuple[str, ...],
    contexts: list,
    phone_frames: list[int] | None,
    lam: np.ndarray,
    gv: GlobalVariance | None = None,
    constrain: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, list[int]]:
    """Static parameters at MODEL_RATE for a phone sequence.

    Parameters
    ----------
    contexts : list of Context
    phone_frames : list of int, optional
        Frames of each phone (from the audio's timings); ``None`` takes them from the duration model.
    lam : ndarray of shape (1 + n_emotions,)
    gv : GlobalVariance, optional
        The stream's global-variance model: generation then considers the GV of the expression
        ``lam`` (:func:`synthesis.hmm.gv.mlpg_gv`); ``None`` is plain MLPG.
    constrain : callable, optional
        ``constrain(plain, with_gv)`` -> trajectory: what GV may not change, applied to its result
        with plain MLPG's beside it (``synthesis.lip_closure.keep_closures``: the lips' closures).

    Returns
    -------
    static : ndarray of shape (T, D)
    phone_frames : list of int
    """
    asked = np.union1d(stream.asked_questions(), duration.asked_questions())
    answers = answer_matrix(contexts, question_set(inventory), asked)
    durations, _ = duration.predict(answers, 0, lam)  # (n_phones, n_states)
    durations = np.maximum(durations, 0.2)
    if phone_frames is None:
        phone_frames = [max(int(round(d.sum())), 1) for d in durations]
    n_states = stream.n_states
    state_means = [stream.predict(answers, s, lam) for s in range(n_states)]
    means, variances = [], []
    for i, frames in enumerate(phone_frames):
        bounds = state_boundaries(frames, durations[i])
        for s in range(n_states):
            count = bounds[s + 1] - bounds[s]
            if count:
                means.append(np.repeat(state_means[s][0][i : i + 1], count, axis=0))
                variances.append(np.repeat(state_means[s][1][i : i + 1], count, axis=0))
    means, variances = np.vstack(means), np.vstack(variances)
    plain = mlpg(means, variances)
    if gv is None:
        return plain, list(phone_frames)
    speech = speech_frames(phone_frames, [c.phone == PAUSE for c in contexts])
    static = mlpg_gv(
        means, variances, gv.log_mean(lam), gv.log_variances, modelled=gv.modelled, gv_frames=speech, start=plain
    )
    if constrain is not None:
        static = constrain(plain, static)
    return static, list(phone_frames)


def phone_frames_from_times(phones, total: float) -> list[int]:
    """Model frames per phone from phone times in seconds, summing to the utterance's length."""
    edges = [int(round(p.start * MODEL_RATE)) for p in phones] + [int(round(total * MODEL_RATE))]
    return [max(b - a, 0) for a, b in itertools.pairwise(edges)]

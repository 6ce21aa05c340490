"""Generation of AAM parameter trajectories for any point of the expression space (section 4)."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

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


@dataclass
class StatePlan:
    """How many frames each state of each phone takes: one plan for every stream of a voice.

    Attributes
    ----------
    answers : ndarray of shape (n_phones, Q) of bool
        The phones' answers to the voice's questions.
    phone_frames : list of int
        Frames of each phone.
    state_frames : ndarray of shape (n_phones, n_states), int
    pauses : list of bool
        Whether each phone is a pause.
    """

    answers: np.ndarray
    phone_frames: list[int]
    state_frames: np.ndarray
    pauses: list[bool]

    @property
    def n_frames(self) -> int:
        return int(self.state_frames.sum())

    def speech(self) -> np.ndarray:
        """Which frames are speech, not pause: ndarray (T,) of bool."""
        return speech_frames(self.phone_frames, self.pauses)


def plan_states(
    duration: CATStream,
    inventory: tuple[str, ...],
    contexts: list,
    phone_frames: list[int] | None,
    lam: np.ndarray,
    asked: np.ndarray,
) -> StatePlan:
    """The state durations of a phone sequence by the duration model in the expression ``lam``.

    Parameters
    ----------
    contexts : list of Context
    phone_frames : list of int, optional
        Frames of each phone (from a speech synthesizer's timings), which the states then share in
        proportion to their predicted durations; ``None`` takes them from the duration model.
    asked : ndarray of int
        The questions any stream's trees ask (only those are answered).
    """
    answers = answer_matrix(contexts, question_set(inventory), np.union1d(asked, duration.asked_questions()))
    durations, _ = duration.predict(answers, 0, lam)  # (n_phones, n_states)
    durations = np.maximum(durations, 0.2)
    if phone_frames is None:
        phone_frames = [max(int(round(d.sum())), 1) for d in durations]
    state_frames = np.array(
        [np.diff(state_boundaries(frames, durations[i])) for i, frames in enumerate(phone_frames)], int
    ).reshape(len(phone_frames), durations.shape[1])
    return StatePlan(answers, list(phone_frames), state_frames, [c.phone == PAUSE for c in contexts])


def expand(stream: CATStream, plan: StatePlan, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A stream's Gaussians frame by frame along the plan: means and variances, (T, dims) each."""
    predicted = [stream.predict(plan.answers, s, lam) for s in range(stream.n_states)]
    means = np.stack([m for m, _ in predicted], axis=1)  # (P, S, dims)
    variances = np.stack([v for _, v in predicted], axis=1)
    # Frames in order: phone by phone, state by state within each phone; each (phone, state) row
    # repeated for its frames.
    rows = np.repeat(np.arange(plan.state_frames.size), plan.state_frames.ravel())
    dims = means.shape[2]
    return means.reshape(-1, dims)[rows], variances.reshape(-1, dims)[rows]


def generate_trajectory(
    stream: CATStream,
    duration: CATStream,
    inventory: tuple[str, ...],
    contexts: list,
    phone_frames: list[int] | None,
    lam: np.ndarray,
    gv: GlobalVariance | None = None,
    constrain: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    plan: StatePlan | None = None,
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
    plan : StatePlan, optional
        The state durations, when the caller has planned them already (for several streams);
        ``contexts`` and ``phone_frames`` are then not looked at.

    Returns
    -------
    static : ndarray of shape (T, D)
    phone_frames : list of int
    """
    if plan is None:
        plan = plan_states(duration, inventory, contexts, phone_frames, lam, stream.asked_questions())
    means, variances = expand(stream, plan, lam)
    plain = mlpg(means, variances)
    if gv is None:
        return plain, plan.phone_frames
    static = plain.copy()
    count = plain.shape[1]
    whole = np.zeros(count, bool) if gv.whole_utterance is None else gv.whole_utterance
    target = gv.log_mean(lam)
    # The dimensions are independent in GV generation: the speech-framed ones and the whole-utterance
    # ones (the head's pose) are generated apart, each over its own frames, each from its own
    # columns of the observations (one block of D per window: static, delta, ...).
    for group, frames in ((~whole, plan.speech()), (whole, None)):
        dims = np.flatnonzero(group & gv.modelled)
        if not len(dims):
            continue
        columns = np.concatenate([block * count + dims for block in range(means.shape[1] // count)])
        static[:, dims] = mlpg_gv(
            means[:, columns],
            variances[:, columns],
            target[dims],
            gv.log_variances[dims],
            gv_frames=frames,
            start=plain[:, dims],
        )
    if constrain is not None:
        static = constrain(plain, static)
    return static, plan.phone_frames


def phone_frames_from_times(phones, total: float) -> list[int]:
    """Model frames per phone from phone times in seconds, summing to the utterance's length."""
    edges = [int(round(p.start * MODEL_RATE)) for p in phones] + [int(round(total * MODEL_RATE))]
    return [max(b - a, 0) for a, b in itertools.pairwise(edges)]

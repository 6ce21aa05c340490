"""Training a voice: CAT-HMMs over AAM parameters (and state durations) from a corpus."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from synthesis import EMOTIONS
from synthesis.aam.model import AAM
from synthesis.corpus import Corpus
from synthesis.errors import UsageError
from synthesis.frontend.espeak import speak
from synthesis.frontend.labels import PAUSE, TimedPhone, contexts, transfer_words
from synthesis.frontend.questions import answer_matrix, question_set
from synthesis.hmm.cat import CATStream, Segments
from synthesis.hmm.features import MODEL_RATE, to_model_rate, with_deltas
from synthesis.hmm.gv import GlobalVariance
from synthesis.hmm.tree import Stats

N_STATES = 5


@dataclass
class PhoneOccurrence:
    clip: str
    emotion: int
    start: int  # model frame
    end: int
    context_row: int
    pause: bool = False


@dataclass
class TrainingData:
    observations: dict[str, np.ndarray]  # clip id -> (T, 2D)
    phones: list[PhoneOccurrence]
    answers: np.ndarray  # (n_phones, Q)
    inventory: tuple[str, ...]


def clip_phones(corpus: Corpus, clip: dict) -> list[TimedPhone]:
    """A clip's timed phones (label file) with word indices from espeak-ng's reading of its text."""
    from synthesis.actor.corpus import read_labels

    labels = read_labels(corpus.root / clip["labels"])
    reference = speak(clip["text"]).phones
    rate = 22050.0
    timed = [TimedPhone(p.name, p.start / rate, p.end / rate, p.word_index) for p in reference]
    return transfer_words(labels, timed)


def prepare(corpus: Corpus, aam: AAM, progress: Callable[[int], None] | None = None) -> TrainingData:
    """Encode every training sentence with the AAM and cut it into phone occurrences."""
    clips = corpus.clips("speech", "train")
    if not clips:
        raise UsageError(f"{corpus.root} has no training sentences")
    observations, phones, all_contexts = {}, [], []
    for clip in clips:
        if clip["emotion"] not in EMOTIONS:
            raise UsageError(f"clip {clip['id']} has emotion {clip['emotion']!r}, not one of {', '.join(EMOTIONS)}")
        images, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        params = np.array([aam.encode(img, pts) for img, pts in zip(images, landmarks, strict=True)])
        params /= aam.mode_sd_  # one scale for every dimension
        timed = clip_phones(corpus, clip)
        duration = timed[-1].end
        observations[clip["id"]] = with_deltas(to_model_rate(params, corpus.fps, duration))
        clip_contexts = contexts(timed)
        for phone, context in zip(timed, clip_contexts, strict=True):
            start, end = int(round(phone.start * MODEL_RATE)), int(round(phone.end * MODEL_RATE))
            if end > start:
                emotion = EMOTIONS.index(clip["emotion"])
                pause = context.phone == PAUSE
                phones.append(PhoneOccurrence(clip["id"], emotion, start, end, len(all_contexts), pause))
                all_contexts.append(context)
        if progress:
            progress(1)
    inventory = tuple(sorted({c.phone for c in all_contexts}))
    answers = answer_matrix(all_contexts, question_set(inventory))
    return TrainingData(observations, phones, answers, inventory)


def uniform_segmentation(n_frames: int, n_states: int = N_STATES) -> np.ndarray:
    """State boundaries of a phone of ``n_frames`` frames: ndarray (n_states + 1,), equal shares."""
    return np.round(np.linspace(0, n_frames, n_states + 1)).astype(int)


def segment_stats(data: TrainingData, boundaries: list[np.ndarray]):
    """Segments of the AAM stream (one per phone and state) and of the duration stream (one per phone)."""
    rows_answers, emotion, state, n, s1, s2 = [], [], [], [], [], []
    durations = []
    for phone, bounds in zip(data.phones, boundaries, strict=True):
        obs = data.observations[phone.clip][phone.start : phone.end]
        for s in range(N_STATES):
            frames = obs[bounds[s] : bounds[s + 1]]
            rows_answers.append(phone.context_row)
            emotion.append(phone.emotion)
            state.append(s)
            n.append(len(frames))
            s1.append(frames.sum(0) if len(frames) else np.zeros(obs.shape[1]))
            s2.append((frames**2).sum(0) if len(frames) else np.zeros(obs.shape[1]))
        durations.append(np.diff(bounds).astype(float))
    answers = data.answers[np.array(rows_answers)]
    stream = Segments(
        answers, np.array(emotion), np.array(state), Stats(np.array(n, float), np.array(s1), np.array(s2))
    )
    d = np.array(durations)
    phone_emotion = np.array([p.emotion for p in data.phones])
    duration = Segments(
        data.answers[[p.context_row for p in data.phones]],
        phone_emotion,
        np.zeros(len(d), int),
        Stats(np.ones(len(d)), d, d**2),
    )
    return stream, duration


def viterbi_segmentation(obs: np.ndarray, means: np.ndarray, variances: np.ndarray) -> np.ndarray:
    """Best left-to-right segmentation of a phone's frames into its states.

    Parameters
    ----------
    obs : ndarray (n, D)
    means, variances : ndarray (n_states, D)

    Returns
    -------
    ndarray (n_states + 1,) of boundaries; a state may take no frame only when n < n_states.
    """
    n, k = len(obs), len(means)
    if n < k:
        return np.concatenate([np.arange(n + 1), np.full(k - n, n)])
    loglik = -0.5 * (
        ((obs[:, None, :] - means[None]) ** 2 / variances[None]).sum(-1) + np.log(variances).sum(-1)[None]
    )  # (n, k)
    score = np.full((n, k), -np.inf)
    back = np.zeros((n, k), int)
    score[0, 0] = loglik[0, 0]
    for t in range(1, n):
        stay = score[t - 1]
        move = np.concatenate([[-np.inf], score[t - 1, :-1]])
        back[t] = np.where(move > stay, 1, 0)
        score[t] = np.maximum(stay, move) + loglik[t]
    states = np.zeros(n, int)
    states[-1] = k - 1
    for t in range(n - 1, 0, -1):
        states[t - 1] = states[t] - back[t, states[t]]
    # states never decrease, so state s begins at the first frame labelled s or more
    return np.concatenate([[0], np.searchsorted(states, np.arange(1, k), side="left"), [n]]).astype(int)


def train_streams(
    data: TrainingData,
    *,
    realign: int = 0,
    mdl_factor: float = 2.0,
    min_occupancy: float = 10.0,
    progress: Callable[[int], None] | None = None,
) -> tuple[CATStream, CATStream, list]:
    """Fit the AAM stream and the duration stream, re-aligning the states ``realign`` times."""
    boundaries = [uniform_segmentation(p.end - p.start) for p in data.phones]
    for round_ in range(realign + 1):
        stream_segments, duration_segments = segment_stats(data, boundaries)
        stream = CATStream(N_STATES, len(EMOTIONS), mdl_factor, min_occupancy).fit(stream_segments, progress)
        if round_ == realign:
            break
        boundaries = _realign(stream, data)
    duration = CATStream(1, len(EMOTIONS), mdl_factor, min_occupancy=5.0).fit(duration_segments)
    return stream, duration, boundaries


def fit_global_variance(stream: CATStream, data: TrainingData) -> GlobalVariance:
    """The stream's GV model from every training sentence's static parameters over its speech
    frames (pauses left out, as generation takes it: ``gv.speech_frames``), in the trained CAT
    weights."""
    emotion_of = {p.clip: p.emotion for p in data.phones}
    clips = [clip for clip in data.observations if clip in emotion_of]
    speech = {clip: np.zeros(len(data.observations[clip]), bool) for clip in clips}
    for phone in data.phones:
        if not phone.pause:
            speech[phone.clip][phone.start : phone.end] = True
    dims = next(iter(data.observations.values())).shape[1] // 2
    trajectories = [data.observations[clip][:, :dims] for clip in clips]
    emotions = np.array([emotion_of[c] for c in clips])
    return GlobalVariance.fit(trajectories, emotions, stream.weights_, [speech[c] for c in clips])


def _realign(stream: CATStream, data: TrainingData) -> list[np.ndarray]:
    answers = data.answers[[p.context_row for p in data.phones]]
    per_state = []
    for s in range(N_STATES):
        means = np.zeros((len(data.phones), stream.means_[s][0].shape[1]))
        variances = np.zeros_like(means)
        for e in range(len(EMOTIONS)):
            rows = np.array([p.emotion == e for p in data.phones])
            if rows.any():
                m, v = stream.predict(answers[rows], s, stream.weights_[e])
                means[rows], variances[rows] = m, v
        per_state.append((means, variances))
    boundaries = []
    for i, phone in enumerate(data.phones):
        obs = data.observations[phone.clip][phone.start : phone.end]
        means = np.stack([per_state[s][0][i] for s in range(N_STATES)])
        variances = np.stack([per_state[s][1][i] for s in range(N_STATES)])
        boundaries.append(viterbi_segmentation(obs, means, variances))
    return boundaries

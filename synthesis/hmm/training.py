"""Training a voice: CAT-HMMs over AAM parameters, state durations and (with speech) WORLD's
acoustic features, from a corpus."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from synthesis import EMOTIONS
from synthesis.aam.model import AAM
from synthesis.acoustics.world import AcousticFeatures
from synthesis.corpus import Corpus
from synthesis.errors import UsageError
from synthesis.frontend.espeak import speak
from synthesis.frontend.labels import PAUSE, TimedPhone, contexts, transfer_words
from synthesis.frontend.questions import answer_matrix, question_set
from synthesis.hmm.acoustic import GV_STREAMS, STREAMS, SpeechModel, speech_observations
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
    # clip id -> stream name -> (T, dims), for the clips whose audio trains the speech streams
    speech: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    # clip id -> (T,) bool: log F0's voiced frames
    voiced: dict[str, np.ndarray] = field(default_factory=dict)
    # one line per clip whose audio was left out of the speech streams, naming it and why
    speech_notes: list[str] = field(default_factory=list)


def clip_phones(corpus: Corpus, clip: dict) -> list[TimedPhone]:
    """A clip's timed phones (label file) with word indices from espeak-ng's reading of its text."""
    from synthesis.actor.corpus import read_labels

    labels = read_labels(corpus.root / clip["labels"])
    reference = speak(clip["text"]).phones
    rate = 22050.0
    timed = [TimedPhone(p.name, p.start / rate, p.end / rate, p.word_index) for p in reference]
    return transfer_words(labels, timed)


def prepare(
    corpus: Corpus,
    aam: AAM,
    progress: Callable[[int], None] | None = None,
    *,
    speech: bool = False,
    problems: dict[str, str] | None = None,
) -> TrainingData:
    """Encode every training sentence with the AAM and cut it into phone occurrences; with
    ``speech``, analyse its audio with WORLD too (``audio_problem`` names the clips left out)."""
    clips = corpus.clips("speech", "train")
    if not clips:
        raise UsageError(f"{corpus.root} has no training sentences")
    observations, phones, all_contexts = {}, [], []
    speech_observations_of, voiced = {}, {}
    if problems is None:  # the caller may have checked the audio already (train_voice does, before its progress)
        problems = speech_problems(corpus, clips) if speech else {}
    notes = [
        f"clip {clip_id}: {problem}; its audio is left out of the speech streams"
        for clip_id, problem in problems.items()
    ]
    for clip in clips:
        if clip["emotion"] not in EMOTIONS:
            raise UsageError(f"clip {clip['id']} has emotion {clip['emotion']!r}, not one of {', '.join(EMOTIONS)}")
        images, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        params = np.array([aam.encode(img, pts) for img, pts in zip(images, landmarks, strict=True)])
        params /= aam.mode_sd_  # one scale for every dimension
        timed = clip_phones(corpus, clip)
        duration = timed[-1].end
        observations[clip["id"]] = with_deltas(to_model_rate(params, corpus.fps, duration))
        if speech and clip["id"] not in problems:
            features = clip_speech(corpus, clip, duration)
            speech_observations_of[clip["id"]] = speech_observations(features)
            voiced[clip["id"]] = features.voiced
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
    return TrainingData(observations, phones, answers, inventory, speech_observations_of, voiced, notes)


# A recording is unusable when it is this quiet (dBFS RMS), this much of it sits at full scale,
# or its labels run this far past its end (seconds).
SILENT_DBFS = -50.0
CLIPPED_FRACTION = 0.001
LABEL_OVERRUN = 0.1


def audio_problem(audio: np.ndarray, rate: int, label_end: float) -> str | None:
    """Why a clip's audio cannot train the speech streams, or ``None``.

    Parameters
    ----------
    audio : ndarray of shape (n,), int16
    label_end : float
        Seconds at which its last labelled phone ends.
    """
    if len(audio) == 0:
        return "its audio is empty"
    samples = audio.astype(np.float64) / 32768.0
    level = 10 * np.log10(max(np.mean(samples**2), 1e-20))
    if level < SILENT_DBFS:
        return f"its audio is silent ({level:.0f} dBFS)"
    clipped = np.mean(np.abs(audio.astype(np.int32)) >= 32767)
    if clipped > CLIPPED_FRACTION:
        return f"its audio is clipped ({100 * clipped:.1f}% of samples at full scale)"
    length = len(audio) / rate
    if label_end > length + LABEL_OVERRUN:
        return f"its labels end at {label_end:.2f} s but its audio at {length:.2f} s (mislabelled?)"
    return None


def speech_problems(corpus: Corpus, clips: list[dict]) -> dict[str, str]:
    """Why each clip whose audio cannot train the speech streams cannot: clip id -> reason.

    Cheap (the audio and the labels' end are read, nothing analysed), so ``train`` can refuse a
    corpus with no usable audio before it starts. Raises ``UsageError`` when no clip is usable.
    """
    from synthesis.actor.corpus import read_labels
    from synthesis.media import read_wav

    problems = {}
    for clip in clips:
        if not clip.get("audio"):
            problems[clip["id"]] = "it has no audio"
            continue
        try:
            audio, rate = read_wav(corpus.root / clip["audio"])
        except (OSError, EOFError, ValueError) as error:
            problems[clip["id"]] = f"its audio cannot be read ({error})"
            continue
        labels = read_labels(corpus.root / clip["labels"])
        problem = audio_problem(audio, rate, labels[-1][2] if labels else 0.0)
        if problem:
            problems[clip["id"]] = problem
    if clips and len(problems) == len(clips):
        first, reason = next(iter(problems.items()))
        raise UsageError(
            f"no training sentence of {corpus.root} has usable audio ({len(problems)} clips; clip {first}: {reason}): "
            "train the face alone with --streams video, or fix the recordings"
        )
    return problems


def clip_speech(corpus: Corpus, clip: dict, duration: float) -> AcousticFeatures:
    """A clip's WORLD features over ``duration`` seconds of model frames (its audio checked by
    ``speech_problems``)."""
    from synthesis.acoustics.world import analyse
    from synthesis.media import read_wav

    audio, rate = read_wav(corpus.root / clip["audio"])
    return analyse(audio, rate).fitted(int(round(duration * MODEL_RATE)))


def uniform_segmentation(n_frames: int, n_states: int = N_STATES) -> np.ndarray:
    """State boundaries of a phone of ``n_frames`` frames: ndarray (n_states + 1,), equal shares."""
    return np.round(np.linspace(0, n_frames, n_states + 1)).astype(int)


def stream_segments(
    data: TrainingData,
    boundaries: list[np.ndarray],
    observations: dict[str, np.ndarray],
    counted: dict[str, np.ndarray] | None = None,
) -> Segments:
    """One stream's segments (one per phone and state) from its observations per clip.

    Parameters
    ----------
    observations : dict of clip id to ndarray (T, dims)
        Phones of clips missing here are left out (a clip without usable audio).
    counted : dict of clip id to ndarray (T,) of bool, optional
        Which frames count (log F0's voiced frames); default all.
    """
    rows_answers, emotion, state, n, s1, s2 = [], [], [], [], [], []
    for phone, bounds in zip(data.phones, boundaries, strict=True):
        if phone.clip not in observations:
            continue
        obs = observations[phone.clip][phone.start : phone.end]
        keep = counted[phone.clip][phone.start : phone.end] if counted is not None else None
        for s in range(N_STATES):
            frames = obs[bounds[s] : bounds[s + 1]]
            if keep is not None:
                frames = frames[keep[bounds[s] : bounds[s + 1]]]
            rows_answers.append(phone.context_row)
            emotion.append(phone.emotion)
            state.append(s)
            n.append(len(frames))
            s1.append(frames.sum(0) if len(frames) else np.zeros(obs.shape[1]))
            s2.append((frames**2).sum(0) if len(frames) else np.zeros(obs.shape[1]))
    answers = data.answers[np.array(rows_answers)]
    return Segments(answers, np.array(emotion), np.array(state), Stats(np.array(n, float), np.array(s1), np.array(s2)))


def segment_stats(data: TrainingData, boundaries: list[np.ndarray]):
    """Segments of the AAM stream (one per phone and state) and of the duration stream (one per phone)."""
    stream = stream_segments(data, boundaries, data.observations)
    d = np.array([np.diff(bounds).astype(float) for bounds in boundaries])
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


# The speech streams' tree-growing criteria: a spectrum has many more dimensions than a face, and
# MDL's penalty grows with them, so at the face's factor of 2 the default corpus's mel-cepstrum got
# 370 leaves over its 35 trees and pocketsphinx heard 80% of its words wrong; at 0.5 (2358 leaves)
# 48%, and lower factors gained no more (measured on the default corpus, 24 unseen sentences).
SPEECH_MDL_FACTOR = 0.5
SPEECH_MIN_OCCUPANCY = 5.0
# What the states are aligned on when a voice has speech: the spectrum marks a phone's states
# (closure, burst, transition) far more sharply than the face does.
ALIGNMENT_STREAMS = ("mcep", "bap")


def align_states(
    data: TrainingData,
    realign: int,
    *,
    mdl_factor: float = 2.0,
    min_occupancy: float = 10.0,
    progress: Callable[[int], None] | None = None,
) -> list[np.ndarray]:
    """Every phone's state boundaries: equal shares, then ``realign`` rounds of Viterbi alignment
    under streams trained on the current ones (the spectrum's when the data has speech, the face's
    otherwise). Phones of clips outside the aligning streams keep their boundaries."""
    boundaries = [uniform_segmentation(p.end - p.start) for p in data.phones]
    for _ in range(realign):
        if data.speech:
            models = []
            for name in ALIGNMENT_STREAMS:
                observations = {clip: obs[name] for clip, obs in data.speech.items()}
                segments = stream_segments(data, boundaries, observations)
                stream = CATStream(N_STATES, len(EMOTIONS), SPEECH_MDL_FACTOR, SPEECH_MIN_OCCUPANCY, shared_bias=True)
                models.append((stream.fit(segments, progress), observations))
        else:
            segments = stream_segments(data, boundaries, data.observations)
            stream = CATStream(N_STATES, len(EMOTIONS), mdl_factor, min_occupancy).fit(segments, progress)
            models = [(stream, data.observations)]
        boundaries = realigned_boundaries(data, models, boundaries)
    return boundaries


def alignment_rounds(realign: int, speech: bool) -> int:
    """Tree-growing rounds (of N_STATES steps) that ``align_states`` takes."""
    return realign * (len(ALIGNMENT_STREAMS) if speech else 1)


def train_streams(
    data: TrainingData,
    *,
    realign: int = 0,
    mdl_factor: float = 2.0,
    min_occupancy: float = 10.0,
    progress: Callable[[int], None] | None = None,
    boundaries: list[np.ndarray] | None = None,
) -> tuple[CATStream, CATStream, list]:
    """Fit the AAM stream and the duration stream on ``boundaries`` (by default ``align_states``
    with ``realign`` rounds)."""
    if boundaries is None:
        boundaries = align_states(data, realign, mdl_factor=mdl_factor, min_occupancy=min_occupancy, progress=progress)
    stream_segments, duration_segments = segment_stats(data, boundaries)
    stream = CATStream(N_STATES, len(EMOTIONS), mdl_factor, min_occupancy).fit(stream_segments, progress)
    duration = CATStream(1, len(EMOTIONS), mdl_factor, min_occupancy=5.0).fit(duration_segments)
    return stream, duration, boundaries


def train_speech(
    data: TrainingData,
    boundaries: list[np.ndarray],
    *,
    mdl_factor: float = SPEECH_MDL_FACTOR,
    min_occupancy: float = SPEECH_MIN_OCCUPANCY,
    progress: Callable[[int], None] | None = None,
) -> SpeechModel:
    """The acoustic streams on the AAM stream's state segmentation, and their GV models."""
    streams = {}
    for name in STREAMS:
        per_clip = {clip: obs[name] for clip, obs in data.speech.items()}
        counted = data.voiced if name == "lf0" else None
        segments = stream_segments(data, boundaries, per_clip, counted)
        stream = CATStream(N_STATES, len(EMOTIONS), mdl_factor, min_occupancy, shared_bias=True)
        streams[name] = stream.fit(segments, progress)
    model = SpeechModel(streams)
    speech = _speech_frames(data)
    for name in GV_STREAMS:
        clips = list(data.speech)
        frames = [speech[c] & data.voiced[c] if name == "lf0" else speech[c] for c in clips]
        usable = [i for i, f in enumerate(frames) if f.sum() >= 2]
        dims = data.speech[clips[0]][name].shape[1] // 3
        model.gv[name] = GlobalVariance.fit(
            [data.speech[clips[i]][name][:, :dims] for i in usable],
            np.array([_emotion_of(data)[clips[i]] for i in usable]),
            streams[name].weights_,
            [frames[i] for i in usable],
        )
    return model


def _emotion_of(data: TrainingData) -> dict[str, int]:
    return {p.clip: p.emotion for p in data.phones}


def _speech_frames(data: TrainingData) -> dict[str, np.ndarray]:
    """Per clip, its non-pause frames: ndarray (T,) of bool (``gv.speech_frames`` in training)."""
    speech = {clip: np.zeros(len(obs), bool) for clip, obs in data.observations.items()}
    for phone in data.phones:
        if not phone.pause:
            speech[phone.clip][phone.start : phone.end] = True
    return speech


def fit_global_variance(
    stream: CATStream, data: TrainingData, whole_utterance: np.ndarray | None = None
) -> GlobalVariance:
    """The stream's GV model from every training sentence's static parameters over its speech
    frames (pauses left out, as generation takes it: ``gv.speech_frames``), in the trained CAT
    weights; the ``whole_utterance`` dimensions (D,) of bool over every frame instead."""
    emotion_of = _emotion_of(data)
    clips = [clip for clip in data.observations if clip in emotion_of]
    speech = _speech_frames(data)
    dims = next(iter(data.observations.values())).shape[1] // 2
    trajectories = [data.observations[clip][:, :dims] for clip in clips]
    emotions = np.array([emotion_of[c] for c in clips])
    model = GlobalVariance.fit(trajectories, emotions, stream.weights_, [speech[c] for c in clips])
    if whole_utterance is None or not np.any(whole_utterance):
        return model
    whole = np.asarray(whole_utterance, bool)
    everywhere = GlobalVariance.fit(trajectories, emotions, stream.weights_)
    model.cluster_log_means[:, whole] = everywhere.cluster_log_means[:, whole]
    model.log_variances[whole] = everywhere.log_variances[whole]
    model.whole_utterance = whole
    return model


def _realign(stream: CATStream, data: TrainingData) -> list[np.ndarray]:
    return realigned_boundaries(data, [(stream, data.observations)])


def realigned_boundaries(
    data: TrainingData, models: list[tuple[CATStream, dict[str, np.ndarray]]], current: list[np.ndarray]
) -> list[np.ndarray]:
    """Every phone's best state boundaries under the streams' joint likelihood (Viterbi).

    Parameters
    ----------
    models : list of (CATStream, observations per clip)
        The streams whose likelihoods are summed (diagonal Gaussians: their observation vectors
        laid side by side). Phones of clips missing from a stream's observations keep that
        stream out of their alignment.
    current : list of ndarray (n_states + 1,)
        Each phone's boundaries now, kept for phones that no stream observes.
    """
    answers = data.answers[[p.context_row for p in data.phones]]
    emotions = np.array([p.emotion for p in data.phones])
    predicted = []  # per model: per state (means (P, D), variances (P, D))
    for stream, _ in models:
        per_state = []
        for s in range(N_STATES):
            dims = stream.means_[s][0].shape[1]
            means, variances = np.zeros((len(data.phones), dims)), np.ones((len(data.phones), dims))
            for e in np.unique(emotions):
                rows = emotions == e
                means[rows], variances[rows] = stream.predict(answers[rows], s, stream.weights_[e])
            per_state.append((means, variances))
        predicted.append(per_state)
    boundaries = []
    for i, phone in enumerate(data.phones):
        used = [k for k, (_, obs) in enumerate(models) if phone.clip in obs]
        if not used:
            boundaries.append(current[i])
            continue
        obs = np.hstack([models[k][1][phone.clip][phone.start : phone.end] for k in used])
        means = np.stack([np.concatenate([predicted[k][s][0][i] for k in used]) for s in range(N_STATES)])
        variances = np.stack([np.concatenate([predicted[k][s][1][i] for k in used]) for s in range(N_STATES)])
        boundaries.append(viterbi_segmentation(obs, means, variances))
    return boundaries

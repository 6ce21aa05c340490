"""Objective tests of a voice on held-out sentences (issue 5's acceptance figures).

Trajectories: generated lip landmarks against the recorded ones, beside a baseline that plays
each emotion's mean parameter trajectory per phone, time-normalised, through the same AAM; both
are decoded from parameters, so the AAM's own representation error counts against both alike.
Expression: a linear classifier trained on recorded clips' landmark statistics recognises the
emotion of synthesised clips.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from synthesis import EMOTIONS
from synthesis.corpus import Corpus
from synthesis.frontend.labels import contexts
from synthesis.hmm.features import to_video_rate
from synthesis.hmm.generation import expression_lambda, generate_trajectory, phone_frames_from_times
from synthesis.hmm.training import clip_phones
from synthesis.lip_closure import keep_closures
from synthesis.pointsets import inner_lip_pairs
from synthesis.voice import Voice

BASELINE_POINTS = 10


def pose_modes(voice: Voice) -> np.ndarray:
    """Indices of the AAM's head-pose parameters (none for a base model)."""
    return voice.aam.pose_modes


def shapes_of(voice: Voice, params: np.ndarray, pose_free: bool) -> np.ndarray:
    """Decoded model-frame shapes (frames, V, 2), with the head-pose parameters zeroed if asked:
    head motion is not predictable from text, and it moves the projected lips."""
    params = np.array(params, float)
    if pose_free:
        params[:, pose_modes(voice)] = 0.0
    return np.stack([voice.aam.decode(p)[0] for p in params])


def recorded_params(voice: Voice, corpus: Corpus, clip: dict) -> np.ndarray:
    """The AAM parameters of every frame of a recorded clip: (frames, n_modes)."""
    landmarks = corpus.landmarks(clip)
    images = corpus.frames(clip)
    return np.array([voice.aam.encode(img, pts) for img, pts in zip(images, landmarks, strict=True)])


def recorded_shapes(voice: Voice, corpus: Corpus, clip: dict, pose_free: bool = False) -> np.ndarray:
    """Model-frame shapes of a recorded clip: (frames, V, 2); with ``pose_free`` the clip is encoded
    with the AAM and decoded with its pose parameters zeroed."""
    if pose_free:
        return shapes_of(voice, recorded_params(voice, corpus, clip), True)
    landmarks = corpus.landmarks(clip)
    return np.stack([voice.aam.to_model_frame(p) for p in landmarks[:, voice.aam.point_index_]])


def generate_for_clip(
    voice: Voice,
    corpus: Corpus,
    clip: dict,
    weights: np.ndarray | None = None,
    pose_free: bool = False,
    gv: bool = True,
) -> np.ndarray:
    """Model-frame shapes generated for a clip's own phones and timings: (frames, V, 2); ``gv`` as
    ``Synthesizer.synthesize``'s."""
    timed = clip_phones(corpus, clip)
    if weights is None:
        weights = np.eye(len(EMOTIONS))[EMOTIONS.index(clip["emotion"])]
    lam = expression_lambda(weights, voice.stream.weights_)
    frames = phone_frames_from_times(timed, timed[-1].end)
    gv_model = voice.gv if gv else None
    closures = partial(keep_closures, voice.aam)
    static, _ = generate_trajectory(
        voice.stream, voice.duration, voice.inventory, contexts(timed), frames, lam, gv_model, closures
    )
    params = to_video_rate(static, corpus.fps, clip["frames"]) * voice.aam.mode_sd_
    return shapes_of(voice, params, pose_free)


def lip_points(voice: Voice) -> np.ndarray:
    groups = voice.aam.groups_
    return np.array(groups["lips_outer"] + groups["lips_inner"])


def lip_opening(voice: Voice, shapes: np.ndarray) -> np.ndarray:
    inner = voice.aam.groups_["lips_inner"]
    upper, lower = inner_lip_pairs(inner)
    return (shapes[:, lower, 1] - shapes[:, upper, 1]).mean(axis=1)


class PhoneMeanBaseline:
    """Each (emotion, phone)'s mean AAM-parameter trajectory over the training sentences,
    time-normalised to BASELINE_POINTS samples and stretched to each test phone's length.

    It is played like the voice's own output: :meth:`predict` gives parameters, which are decoded
    with the same AAM. Phones never seen with an emotion fall back to the phone over all emotions,
    then to the mean over all phones.
    """

    def __init__(self, voice: Voice, corpus: Corpus):
        sums: dict = {}
        for clip in corpus.clips("speech", "train"):
            params = recorded_params(voice, corpus, clip)
            for phone in clip_phones(corpus, clip):
                a, b = _phone_span(phone, corpus.fps, len(params))
                if b <= a:
                    continue
                normalised = _resample(params[a:b], BASELINE_POINTS)
                for key in ((clip["emotion"], _base(phone.name)), (None, _base(phone.name)), (None, None)):
                    total, count = sums.get(key, (0.0, 0))
                    sums[key] = (total + normalised, count + 1)
        self.means = {k: total / count for k, (total, count) in sums.items()}
        self.n_modes = voice.aam.n_modes

    def predict(self, corpus: Corpus, clip: dict) -> np.ndarray:
        """Parameters of every frame of ``clip``: ndarray of shape (frames, n_modes)."""
        out = np.zeros((clip["frames"], self.n_modes))
        for phone in clip_phones(corpus, clip):
            a, b = _phone_span(phone, corpus.fps, clip["frames"])
            if b <= a:
                continue
            key = next(
                k
                for k in ((clip["emotion"], _base(phone.name)), (None, _base(phone.name)), (None, None))
                if k in self.means
            )
            out[a:b] = _resample(self.means[key], b - a)
        return out


def _phone_span(phone, fps: float, n_frames: int) -> tuple[int, int]:
    """The frames [a, b) a timed phone covers in a clip of ``n_frames``."""
    a, b = int(phone.start * fps), max(int(np.ceil(phone.end * fps)), 1)
    return min(a, n_frames - 1), min(b, n_frames)


def _base(name: str) -> str:
    from synthesis.frontend.phones import normalise_phone

    return normalise_phone(name)


def _resample(piece: np.ndarray, n: int) -> np.ndarray:
    source = np.linspace(0, 1, len(piece))
    target = np.linspace(0, 1, n)
    flat = piece.reshape(len(piece), -1)
    return np.stack([np.interp(target, source, flat[:, d]) for d in range(flat.shape[1])], 1).reshape(
        (n, *piece.shape[1:])
    )


@dataclass
class TrajectoryReport:
    rmse_model: float
    rmse_baseline: float
    lip_opening_correlation: float
    frames: int

    @property
    def improvement(self) -> float:
        return 1 - self.rmse_model / self.rmse_baseline


def trajectory_report(
    voice: Voice, corpus: Corpus, pose_free: bool = False, baseline: PhoneMeanBaseline | None = None
) -> TrajectoryReport:
    """Lip-landmark RMSE (model frame, pixels) of the voice and of the baseline on the held-out
    sentences, and the lip-opening correlation.

    Both the voice's and the baseline's landmarks are decoded from their parameters. By default
    they are compared with the recorded landmarks as they are. With ``pose_free`` the head-pose
    parameters are zeroed in all three, and the recording is seen through the AAM: head motion is
    not predictable from text, and it moves the projected lips. ``baseline`` may be passed in when
    one was built already (it encodes every training frame; both readings use the same one).
    """
    baseline = baseline or PhoneMeanBaseline(voice, corpus)
    lips = lip_points(voice)
    errors_model, errors_base, open_gen, open_rec = [], [], [], []
    for clip in corpus.clips("speech", "test"):
        recorded = recorded_shapes(voice, corpus, clip, pose_free)
        generated = generate_for_clip(voice, corpus, clip, pose_free=pose_free)
        played = shapes_of(voice, baseline.predict(corpus, clip), pose_free)
        errors_model.append(((generated[:, lips] - recorded[:, lips]) ** 2).sum(-1).ravel())
        errors_base.append(((played[:, lips] - recorded[:, lips]) ** 2).sum(-1).ravel())
        open_gen.append(lip_opening(voice, generated))
        open_rec.append(lip_opening(voice, recorded))
    rmse = np.sqrt(np.concatenate(errors_model).mean())
    rmse_base = np.sqrt(np.concatenate(errors_base).mean())
    r = np.corrcoef(np.concatenate(open_gen), np.concatenate(open_rec))[0, 1]
    return TrajectoryReport(float(rmse), float(rmse_base), float(r), int(sum(len(o) for o in open_gen)))


def clip_features(shapes: np.ndarray) -> np.ndarray:
    """Landmark statistics of a clip: mean and standard deviation of every coordinate, and the
    mean frame-to-frame motion (head-motion energy in the model frame)."""
    flat = shapes.reshape(len(shapes), -1)
    motion = np.sqrt((np.diff(flat, axis=0) ** 2).sum(1)).mean() if len(flat) > 1 else 0.0
    return np.concatenate([flat.mean(0), flat.std(0), [motion]])


class EmotionClassifier:
    """Shrinkage linear discriminant analysis on standardised clip features."""

    def __init__(self, shrinkage: float = 0.3):
        self.shrinkage = shrinkage

    def fit(self, features: np.ndarray, labels: np.ndarray) -> EmotionClassifier:
        self.mean_ = features.mean(0)
        self.scale_ = features.std(0) + 1e-9
        x = (features - self.mean_) / self.scale_
        self.classes_ = np.unique(labels)
        self.centroids_ = np.stack([x[labels == c].mean(0) for c in self.classes_])
        within = sum(
            np.cov((x[labels == c] - self.centroids_[i]).T, bias=True) * (labels == c).sum()
            for i, c in enumerate(self.classes_)
        ) / len(x)
        cov = (1 - self.shrinkage) * within + self.shrinkage * np.eye(x.shape[1]) * np.trace(within) / x.shape[1]
        self.precision_ = np.linalg.pinv(cov)
        return self

    def scores(self, features: np.ndarray) -> np.ndarray:
        """Discriminant scores (n, n_classes): larger is more likely."""
        x = (features - self.mean_) / self.scale_
        w = self.centroids_ @ self.precision_
        return x @ w.T - 0.5 * np.sum(w * self.centroids_, axis=1)

    def predict(self, features: np.ndarray) -> np.ndarray:
        return self.classes_[np.argmax(self.scores(features), axis=1)]

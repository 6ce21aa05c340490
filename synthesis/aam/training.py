"""Training data for the AAMs: the hand-labelled frames of the paper, chosen from a corpus."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis.aam.procrustes import apply, generalised_procrustes, similarity
from synthesis.corpus import Corpus
from synthesis.errors import UsageError


@dataclass
class Sample:
    """Frames with their landmarks: images of shape (n, H, W, 3) uint8, landmarks (n, n_points, 2)."""

    images: np.ndarray
    landmarks: np.ndarray

    def __len__(self) -> int:
        return len(self.images)


@dataclass
class TrainingSet:
    """What an AAM is built from.

    Attributes
    ----------
    frames : Sample
        The labelled training frames (the paper's 71), spread over emotions and visemes.
    rotation : Sample or None
        The head-rotation clip (section 3.1).
    blink : Sample or None
        The blink clip (section 3.2).
    groups : dict of str to list of int
        Point groups, indexing the landmarks' second axis.
    face_points, extension_points : ndarray of int
    """

    frames: Sample
    rotation: Sample | None
    blink: Sample | None
    groups: dict
    face_points: np.ndarray
    extension_points: np.ndarray

    @classmethod
    def from_corpus(cls, corpus: Corpus, n_frames: int = 71, clip_stride: int = 1) -> TrainingSet:
        """The corpus's rotation and blink clips and ``n_frames`` training frames from its speech.

        Frames are chosen per emotion (equal shares) by farthest-point sampling of the face shapes
        after Procrustes alignment, so that mouth shapes and expressions are spread out rather
        than drawn at random. Only ``train`` clips are used.
        """
        if n_frames < 6:
            raise UsageError(f"--train-frames {n_frames} must be >= 6 (one per emotion)")
        face = corpus.face_points
        speech = corpus.clips("speech", "train")
        if not speech:
            raise UsageError(f"{corpus.root} has no training speech clips")
        emotions = sorted({c["emotion"] for c in speech}, key=corpus.index["emotions"].index)
        shares = np.full(len(emotions), n_frames // len(emotions))
        shares[: n_frames % len(emotions)] += 1
        chosen: list[tuple[dict, int]] = []
        for emotion, share in zip(emotions, shares, strict=True):
            pool = [(clip, i) for clip in speech if clip["emotion"] == emotion for i in range(clip["frames"])]
            shapes = np.stack([corpus.landmarks(clip)[i, face] for clip, i in pool])
            chosen += [pool[k] for k in farthest_point_sample(shapes, int(share))]
        frames = _gather(corpus, chosen)

        def whole(kind):
            clips = corpus.clips(kind)
            if not clips:
                return None
            clip = clips[0]
            return _gather(corpus, [(clip, i) for i in range(0, clip["frames"], clip_stride)])

        return cls(frames, whole("rotation"), whole("blink"), corpus.groups, face, corpus.extension_points)


def farthest_point_sample(shapes: np.ndarray, n: int) -> list[int]:
    """Indices of ``n`` shapes chosen greedily, each farthest from those already chosen.

    Shapes are compared after similarity alignment to their mean; the first pick is the shape
    closest to the mean, so the choice is deterministic.
    """
    if n > len(shapes):
        raise UsageError(f"asked for {n} training frames but only {len(shapes)} are available")
    mean, _ = generalised_procrustes(shapes, n_iter=3)
    aligned = np.stack([apply(similarity(s, mean), s) for s in shapes]).reshape(len(shapes), -1)
    distance = np.linalg.norm(aligned - mean.ravel(), axis=1)
    chosen = [int(np.argmin(distance))]
    nearest = np.linalg.norm(aligned - aligned[chosen[0]], axis=1)
    while len(chosen) < n:
        pick = int(np.argmax(nearest))
        chosen.append(pick)
        nearest = np.minimum(nearest, np.linalg.norm(aligned - aligned[pick], axis=1))
    return chosen


def _gather(corpus: Corpus, picks: list[tuple[dict, int]]) -> Sample:
    by_clip: dict[str, list[int]] = {}
    clips = {}
    for clip, index in picks:
        by_clip.setdefault(clip["id"], []).append(index)
        clips[clip["id"]] = clip
    images, landmarks = [], []
    order = []
    for clip_id, indices in by_clip.items():
        clip = clips[clip_id]
        frames = corpus.frames(clip)
        points = corpus.landmarks(clip)
        images.append(frames[indices])
        landmarks.append(points[indices])
        order += [(clip_id, i) for i in indices]
    return Sample(np.concatenate(images), np.concatenate(landmarks))

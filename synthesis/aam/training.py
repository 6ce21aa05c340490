"""Training data for the AAMs: the hand-labelled frames of the paper, chosen from a corpus."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synthesis.aam.procrustes import apply, generalised_procrustes, similarity
from synthesis.corpus import Corpus
from synthesis.errors import ArgumentError, UsageError
from synthesis.progress import Progress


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
    def from_corpus(
        cls, corpus: Corpus, n_frames: int = 71, clip_stride: int = 1, progress: Progress | None = None
    ) -> TrainingSet:
        """The corpus's rotation and blink clips and ``n_frames`` training frames from its speech.

        Frames are chosen per emotion (equal shares) by farthest-point sampling of the face shapes
        after Procrustes alignment, so that mouth shapes and expressions are spread out rather
        than drawn at random. Only ``train`` clips are used. ``progress`` is told the number of
        clips to decode, and each one decoded (decoding is most of the time).
        """
        if n_frames < 6:
            raise ArgumentError("n_frames", n_frames, "must be >= 6 (one per emotion)")
        face = corpus.face_points
        speech = corpus.clips("speech", "train")
        if not speech:
            raise UsageError(f"{corpus.root} has no training speech clips")
        emotions = sorted({c["emotion"] for c in speech}, key=corpus.index["emotions"].index)
        available = sum(c["frames"] for c in speech)
        if n_frames > available:
            # Farthest-point sampling of more frames than there are would only repeat them, at a
            # cost that grows with the square of the request.
            raise ArgumentError("n_frames", n_frames, f"exceeds the {available} frames of the training speech clips")
        shares = np.full(len(emotions), n_frames // len(emotions))
        shares[: n_frames % len(emotions)] += 1
        chosen: list[tuple[dict, int]] = []
        for emotion, share in zip(emotions, shares, strict=True):
            pool = [(clip, i) for clip in speech if clip["emotion"] == emotion for i in range(clip["frames"])]
            shapes = np.stack([corpus.landmarks(clip)[i, face] for clip, i in pool])
            chosen += [pool[k] for k in farthest_point_sample(shapes, int(share))]
        if progress is not None:
            decoded = {clip["id"] for clip, _ in chosen}
            progress.start(len(decoded) + sum(1 for kind in ("rotation", "blink") if corpus.clips(kind)))
        tick = progress.tick if progress is not None else None
        frames = _gather(corpus, chosen, tick)

        def whole(kind):
            clips = corpus.clips(kind)
            if not clips:
                return None
            clip = clips[0]
            return _gather(corpus, [(clip, i) for i in range(0, clip["frames"], clip_stride)], tick)

        return cls(frames, whole("rotation"), whole("blink"), corpus.groups, face, corpus.extension_points)

    @classmethod
    def from_labelled(cls, images: list[np.ndarray], landmarks: list[np.ndarray], scheme) -> TrainingSet:
        """Hand-labelled frames of one recording, without rotation or blink clips.

        Parameters
        ----------
        images : list of ndarray of shape (H, W, 3), uint8 RGB, all of one size
        landmarks : list of ndarray of shape (n_points, 2)
        scheme : PointScheme
            The labels' scheme (synthesis.pointsets).
        """
        sizes = {image.shape[:2] for image in images}
        if len(sizes) > 1:
            listed = ", ".join(f"{w}x{h}" for h, w in sorted(sizes))
            raise UsageError(f"the labelled images differ in size ({listed}): use frames of one recording")
        face = np.array(sorted(i for g in scheme.face_groups for i in scheme.groups[g]))
        extension = np.array(sorted(i for g in scheme.extension_groups for i in scheme.groups[g]), int)
        frames = Sample(np.stack(images).astype(np.uint8), np.stack(landmarks).astype(float))
        return cls(frames, None, None, scheme.groups, face, extension)

    @classmethod
    def from_images(cls, images) -> TrainingSet:
        """The image files (PNG or JPEG) of the directory ``images``, with an iBUG ``.pts`` file
        of the same name beside each."""
        import cv2

        from synthesis.pointsets import check_point_counts, read_pts

        directory = Path(images)
        if not directory.is_dir():
            raise ArgumentError("images", str(directory), "is not a directory")
        paths = sorted(p for p in directory.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
        if not paths:
            raise ArgumentError("images", str(directory), "holds no .png or .jpg images")
        pixels, shapes = [], {}
        for path in paths:
            pts = path.with_suffix(".pts")
            if not pts.is_file():
                raise UsageError(f"{path.name} has no {pts.name} beside it: label it, or move it out of {directory}")
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if image is None:
                raise UsageError(f"{path} cannot be read as an image")
            pixels.append(cv2.cvtColor(image, cv2.COLOR_BGR2RGB))
            shapes[pts.name] = read_pts(pts)
        scheme = check_point_counts(shapes, str(directory))
        for (name, points), image in zip(shapes.items(), pixels, strict=True):
            height, width = image.shape[:2]
            if points.min() < -0.5 or points[:, 0].max() > width - 0.5 or points[:, 1].max() > height - 0.5:
                raise UsageError(f"{name} has points outside its {width}x{height} image")
        return cls.from_labelled(pixels, list(shapes.values()), scheme)


IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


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


def _gather(corpus: Corpus, picks: list[tuple[dict, int]], tick=None) -> Sample:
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
        if tick is not None:
            tick(1)
    return Sample(np.concatenate(images), np.concatenate(landmarks))


def buildable_kind(kind: str, data: TrainingSet) -> tuple[str, str]:
    """The kind of AAM to build from ``data``: ``kind`` itself when the data allow it, otherwise
    the richest kind they do allow, with a note saying what is missing and what is built.

    decomp and regions need the rotation and blink clips (sections 3.1-3.2); full needs them and
    extension points (hair, ears, neck: section 3.4), which the iBUG 68-point scheme lacks.
    """
    missing = [name for name, clip in (("rotation", data.rotation), ("blink", data.blink)) if clip is None]
    no_extension = kind == "full" and not len(data.extension_points)
    if kind == "base" or not (missing or no_extension):
        return kind, ""
    fallback = "base" if missing else "regions"
    lacks = [f"no {name} clip" for name in missing]
    if no_extension:
        lacks.append("no extension points (hair, ears, neck), as in the 68-point iBUG scheme")
    if missing:
        hint = "add the clips with import-recording --kind rotation / --kind blink"
    else:
        hint = "label in the 106-point scheme"
    note = f"a {kind} model needs what the corpus lacks: {'; '.join(lacks)}; building {fallback} instead ({hint})"
    return fallback, note

"""Section 5.1's experiment: reconstruction error of each AAM over every frame of a corpus.

The error of a frame is the mean over the reference frame's pixels of the RGB distance (0-255
scale) between the input image warped onto the model's mean shape and the appearance the model
generates from the frame's parameters: the paper's per-pixel L2 difference, averaged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from synthesis.aam.model import AAM, KINDS
from synthesis.aam.training import TrainingSet
from synthesis.corpus import Corpus


def default_mode_counts(max_modes: int) -> list[int]:
    """5, 7, 9, ... up to ``max_modes`` (always included)."""
    counts = list(range(5, max_modes + 1, 2))
    if not counts or counts[-1] != max_modes:
        counts.append(max_modes)
    return sorted(set(counts))


@dataclass
class ReconstructionResult:
    modes: list[int]
    mean_error: dict[str, list[float]]
    sentence_max_error: dict[str, list[float]]
    sentence_ids: list[str]
    frames: int

    def as_json(self) -> dict:
        return {
            "modes": self.modes,
            "mean_error": self.mean_error,
            "sentence_max_error": self.sentence_max_error,
            "sentences": self.sentence_ids,
            "frames": self.frames,
            "error": "mean over reference pixels of the RGB distance (0-255) between the input warped onto "
            "the mean shape and the generated appearance",
        }


def frame_errors(model: AAM, shapes: np.ndarray, appearances: np.ndarray) -> np.ndarray:
    """Reconstruction error of each frame.

    Parameters
    ----------
    shapes : ndarray of shape (n, 2V)
        Model-frame shapes.
    appearances : ndarray of shape (n, 3P)
        The frames warped onto the reference frame.

    Returns
    -------
    ndarray of shape (n,)
    """
    params = model.encode_normalised(shapes, appearances)
    if model.teeth_ is None:
        difference = (appearances - model.mean_appearance_) - params @ model.appearance_modes_
    else:  # the static teeth depend on the shape, frame by frame
        difference = appearances - np.stack([model.reconstruct_appearance(c).ravel() for c in params])
    difference = difference.reshape(len(params), -1, 3)
    # Each pixel's RGB distance by one contraction: np.linalg.norm over an axis of 3 took three
    # times as long as the encoding.
    return np.sqrt(np.einsum("npk,npk->np", difference, difference)).mean(axis=1)


def run_reconstruction(
    corpus: Corpus,
    kinds=KINDS,
    mode_counts: list[int] | None = None,
    train_frames: int = 71,
    progress: Callable[[int, int], Callable[[int], None]] | None = None,
) -> tuple[ReconstructionResult, dict[str, AAM]]:
    """Build every (kind, mode count) model and measure it on every frame of the corpus.

    Returns the result and the models at the largest mode count.
    """
    mode_counts = mode_counts or default_mode_counts(17)
    data = TrainingSet.from_corpus(corpus, train_frames)
    models = {(kind, m): AAM(kind, m).fit(data) for kind in kinds for m in mode_counts}
    reference_model = next(iter(models.values()))
    clips = corpus.index["clips"]
    total = sum(c["frames"] for c in clips)
    tick = progress(total, len(clips)) if progress else None
    sums = dict.fromkeys(models, 0.0)
    sentence_ids, sentence_max = [], {kind: [] for kind in kinds}
    for clip in clips:
        images, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        points = landmarks[:, reference_model.point_index_]
        # Every model of one training set shares its mean shape, so frames are sampled once.
        shapes = np.stack([reference_model.to_model_frame(p).ravel() for p in points])
        appearances = np.stack(
            [reference_model.reference_.sample(img, p).ravel() for img, p in zip(images, points, strict=True)]
        )
        for key, model in models.items():
            errors = frame_errors(model, shapes, appearances)
            sums[key] += float(errors.sum())
            if clip["kind"] == "speech" and key[1] == mode_counts[-1]:
                sentence_max[key[0]].append(float(errors.max()))
        if clip["kind"] == "speech":
            sentence_ids.append(clip["id"])
        if tick:
            tick(len(images))
    mean_error = {kind: [sums[(kind, m)] / total for m in mode_counts] for kind in kinds}
    result = ReconstructionResult(list(mode_counts), mean_error, sentence_max, sentence_ids, total)
    return result, {kind: models[(kind, mode_counts[-1])] for kind in kinds}

"""Attention-check material: trapping cards and deliberately broken clips.

Trapping cards follow ITU-T P.910's crowd method: a synthesized sentence plays, and part-way
through a card replaces the face for a while, saying which answer to give (in audio-only clips the
card is spoken instead). Broken clips are gold items' obvious losers: the face is exaggerated far
outside the model's range and runs backwards against the speech.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np


def card_frame(lines: list[str], size: int) -> np.ndarray:
    """A white card with dark centred text: ndarray of shape (size, size, 3), uint8 RGB."""
    frame = np.full((size, size, 3), 245, np.uint8)
    cv2.rectangle(
        frame, (size // 16, size // 16), (size - size // 16, size - size // 16), (31, 95, 191), max(size // 64, 1)
    )
    scale = size / 420
    heights = [cv2.getTextSize(line, cv2.FONT_HERSHEY_DUPLEX, scale, 1)[0] for line in lines]
    total = sum(h for _, h in heights) + (len(lines) - 1) * int(18 * scale)
    y = (size - total) // 2
    for line, (width, height) in zip(lines, heights, strict=True):
        y += height
        thickness = max(int(round(2 * scale)), 1)
        cv2.putText(
            frame, line, ((size - width) // 2, y), cv2.FONT_HERSHEY_DUPLEX, scale, (29, 35, 48), thickness, cv2.LINE_AA
        )
        y += int(18 * scale)
    return frame


@dataclass
class CardedSynthesis:
    """A synthesis whose frames show ``card`` from ``start`` for ``frames_shown`` frames."""

    base: object
    card: np.ndarray
    start: int
    frames_shown: int

    def __getattr__(self, name):
        return getattr(self.base, name)

    def frames(self):
        for i, frame in enumerate(self.base.frames()):
            yield self.card if self.start <= i < self.start + self.frames_shown else frame


def with_card(result, lines: list[str], *, seconds: float = 2.0) -> CardedSynthesis:
    """``result`` (a ``voice.Synthesis``) with a card over its middle ``seconds``.

    Raises ``ValueError`` if the clip is shorter than the card plus half a second either side.
    """
    n_shown = int(round(seconds * result.fps))
    if result.n_frames < n_shown + result.fps:
        raise ValueError(
            f"the clip has {result.n_frames} frames; a {seconds:g}-s card needs {n_shown + int(result.fps)}"
        )
    start = (result.n_frames - n_shown) // 2
    return CardedSynthesis(result, card_frame(lines, result.size), start, n_shown)


def broken(result, *, gain: float = 3.0, rng: np.random.Generator | None = None):
    """``result`` made unmistakably wrong: every non-pose parameter times ``gain`` plus jitter, and
    the frames in reverse order, so that the lips no longer follow the speech.

    Parameters
    ----------
    result : voice.Synthesis
    gain : float
        Exaggeration of the deformation parameters (1 keeps them).
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    params = np.array(result.params, float)
    n_pose = getattr(result.aam, "n_pose", 0)
    deformation = params[:, n_pose:]
    spread = deformation.std(axis=0, keepdims=True) + 1e-9
    params[:, n_pose:] = gain * deformation + rng.normal(0.0, 1.0, deformation.shape) * spread
    return replace(result, params=params[::-1].copy())

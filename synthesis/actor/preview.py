"""A contact sheet of the actor: emotions by visemes, head rotations, and a blink."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from synthesis import EMOTIONS
from synthesis.actor.render import ActorRenderer, FrameControls

VISEMES = {
    "rest": (0.0, 0, 0, 0.6, 0),
    "a (open)": (0.85, 0, 0.1, 0, 0),
    "u (round)": (0.22, 0.95, 0, 0, 0),
    "i (spread)": (0.18, 0, 0.7, 0, 0),
    "m (closed)": (0.12, 0, 0, 1, 0),
    "f (lip-teeth)": (0.14, 0, 0, 0, 1),
}
POSES = {
    "yaw -20": (-20, 0, 0),
    "yaw -10": (-10, 0, 0),
    "yaw +10": (10, 0, 0),
    "yaw +20": (20, 0, 0),
    "pitch -12": (0, -12, 0),
    "pitch +12": (0, 12, 0),
}
BLINKS = {"open": 0.0, "blink .25": 0.25, "blink .5": 0.5, "blink .75": 0.75, "blink 1": 1.0, "": None}


def _tile(renderer: ActorRenderer, controls: FrameControls, label: str, side: int) -> np.ndarray:
    frame, _ = renderer.render(controls)
    s = renderer.size
    # The head and shoulders fill most of the frame; crop a little to show the face larger.
    crop = frame[int(0.05 * s) : int(0.85 * s), int(0.1 * s) : int(0.9 * s)]
    tile = cv2.resize(crop, (side, side), interpolation=cv2.INTER_AREA)
    cv2.rectangle(tile, (0, side - 18), (side, side), (0, 0, 0), -1)
    cv2.putText(tile, label, (4, side - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (255, 255, 255), 1, cv2.LINE_AA)
    return tile


def contact_sheet(renderer: ActorRenderer, path: Path, side: int = 150) -> np.ndarray:
    """Write a PNG grid: six emotion rows by six visemes, then a row of poses and a row of blinks.

    Returns
    -------
    ndarray of shape (rows * side, 6 * side, 3), uint8 RGB
    """
    rows = []
    for e, emotion in enumerate(EMOTIONS):
        weights = np.eye(len(EMOTIONS))[e]
        rows.append(
            [
                _tile(
                    renderer,
                    FrameControls(np.array(v, float), weights, 0.0, np.zeros(5)),
                    f"{emotion} / {name}",
                    side,
                )
                for name, v in VISEMES.items()
            ]
        )
    neutral = np.eye(len(EMOTIONS))[0]
    rows.append(
        [
            _tile(renderer, FrameControls(np.zeros(5), neutral, 0.0, np.array([*a, 0, 0], float)), name, side)
            for name, a in POSES.items()
        ]
    )
    blink_row = []
    for name, closure in BLINKS.items():
        if closure is None:
            blink_row.append(np.zeros((side, side, 3), np.uint8))
        else:
            blink_row.append(_tile(renderer, FrameControls(np.zeros(5), neutral, closure, np.zeros(5)), name, side))
    rows.append(blink_row)
    sheet = np.vstack([np.hstack(row) for row in rows])
    if not cv2.imwrite(str(path), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {path}")
    return sheet

"""Each emotion's face in a corpus of the default actor, against neutral (issue 26).

    .venv/bin/python benchmarks/actor_expressions.py CORPUS

Over the speech clips' frames whose mouth is at rest (the truth's jaw, rounding and spreading
all below 0.03: the silences before and after the sentence), from the landmarks of the rendered
frames: mouth-corner height above the line where the lips meet, brow height above the eyes and
eye opening, in face units (1/45 of the inter-ocular distance), per emotion and as a difference
from neutral. A neutral mouth's corners sit on that line, not above it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe

EMOTIONS = ("neutral", "tender", "angry", "afraid", "happy", "sad")


def measures(points: np.ndarray, groups: dict) -> np.ndarray:
    """(n_frames, 3): corner height, brow height, eye opening, in face units."""
    lo, li = groups["lips_outer"], groups["lips_inner"]
    eyes = [groups["eye_left"], groups["eye_right"]]
    brows = [groups["brow_left"], groups["brow_right"]]
    eye_centres = [points[:, e].mean(1) for e in eyes]
    unit = np.linalg.norm(eye_centres[0] - eye_centres[1], axis=1) / 45
    meeting = 0.5 * (points[:, li[3], 1] + points[:, li[9], 1])
    corners = 0.5 * (points[:, lo[0], 1] + points[:, lo[8], 1])
    brow = np.mean([c[:, 1] - points[:, b, 1].mean(1) for c, b in zip(eye_centres, brows, strict=True)], axis=0)
    opening = np.mean([points[:, e[10 - k], 1] - points[:, e[k], 1] for e in eyes for k in range(1, 5)], axis=0)
    return np.column_stack([meeting - corners, brow, opening]) / unit[:, None]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", type=Path)
    args = parser.parse_args()
    index = json.loads((args.corpus / "corpus.json").read_text())
    rows = defaultdict(list)
    for clip in index["clips"]:
        if clip["kind"] != "speech":
            continue
        truth = np.load(args.corpus / clip["truth"])
        quiet = np.abs(truth["visemes"][:, :3]).max(1) < 0.03
        if quiet.any():
            rows[clip["emotion"]].append(
                measures(np.load(args.corpus / clip["landmarks"])[quiet], index["point_groups"])
            )
    means = {e: np.concatenate(rows[e]).mean(0) for e in EMOTIONS if rows[e]}
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(f"corpus: {args.corpus}")
    print("| emotion | frames | mouth corners above the lips' line | brow height | eye opening |")
    print("|---|---|---|---|---|")
    for emotion, (corner, brow, eye) in means.items():
        n = sum(len(r) for r in rows[emotion])
        if emotion == "neutral":
            print(f"| neutral | {n} | {corner:+.1f} | {brow:.1f} | {eye:.1f} |")
        else:
            d = means[emotion] - means["neutral"]
            print(
                f"| {emotion} | {n} | {corner:+.1f} ({d[0]:+.1f}) | {brow:.1f} ({d[1]:+.1f}) | {eye:.1f} ({d[2]:+.1f}) |"
            )


if __name__ == "__main__":
    main()

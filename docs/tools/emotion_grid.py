"""Draw docs/images/tour-emotions.png: one synthesized sentence in each of the six emotions,
five frames each, from the embedded default voice (built on first use).

    .venv/bin/python docs/tools/emotion_grid.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from synthesis import EMOTIONS  # noqa: E402
from synthesis.defaults import ensure_default_voice  # noqa: E402
from synthesis.voice import Synthesizer  # noqa: E402

TEXT = "I never thought I would see this place again."


def main() -> None:
    synthesizer = Synthesizer(ensure_default_voice())
    rows = []
    for emotion in EMOTIONS:
        result = synthesizer.synthesize(TEXT, {emotion: 1.0}, size=192)
        picks = np.linspace(0.15, 0.85, 5) * (result.n_frames - 1)
        frames = [result.aam.render(result.params[int(i)], result.size) for i in picks]
        label = np.full((192, 110, 3), 255, np.uint8)
        cv2.putText(label, emotion, (8, 100), cv2.FONT_HERSHEY_SIMPLEX, 0.7, (30, 30, 30), 2, cv2.LINE_AA)
        rows.append(np.hstack([label, *frames]))
    grid = np.vstack(rows)
    out = ROOT / "docs" / "images" / "tour-emotions.png"
    cv2.imwrite(str(out), cv2.cvtColor(grid, cv2.COLOR_RGB2BGR))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

"""Draw docs/images/fidelity-frames.png and docs/images/fidelity-mouth.png (issue 18).

    .venv/bin/python docs/tools/fidelity_sheet.py [--voice var/voices/default] [--corpus var/corpus/default]

fidelity-frames.png: for one held-out sentence in each emotion, three frames side by side as
recorded by the actor, reconstructed (encoded and rendered back at the frame's own placement by
the voice's AAM) and synthesized by the voice from the sentence's text (the same festival timing,
so the frames correspond), at 2x.

fidelity-mouth.png: the mouth of every frame of one held-out sentence's first 2.9 s, recorded
above synthesized, with the audio's loudness per frame drawn under them (the speech is the
recording's; the synthesized clip has the same timing), at 2x.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from synthesis import EMOTIONS  # noqa: E402
from synthesis.aam.fidelity import reconstruct  # noqa: E402
from synthesis.corpus import Corpus  # noqa: E402
from synthesis.media import read_wav  # noqa: E402
from synthesis.voice import Synthesizer  # noqa: E402

WHITE = (255, 255, 255)


def label(image: np.ndarray, text: str, at=(6, 18)) -> np.ndarray:
    out = image.copy()
    cv2.putText(out, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.5, WHITE, 1, cv2.LINE_AA)
    return out


def frames_sheet(synthesizer: Synthesizer, corpus: Corpus) -> np.ndarray:
    aam = synthesizer.voice.aam
    rows = []
    for emotion in EMOTIONS:
        clip = next(c for c in corpus.clips("speech", "test") if c["emotion"] == emotion)
        recorded, landmarks = corpus.frames(clip), corpus.landmarks(clip)
        result = synthesizer.synthesize(clip["text"], {emotion: 1.0}, speech=False, fps=corpus.fps)
        synthesized = list(result.frames())
        cells = []
        for share in (0.3, 0.5, 0.7):
            i = int(share * (min(len(recorded), len(synthesized)) - 1))
            rebuilt, _, _ = reconstruct(aam, recorded[i], landmarks[i])
            crop = (slice(16, 240), slice(24, 232))  # the head
            cells.append(
                np.hstack(
                    [
                        label(recorded[i][crop], f"{emotion} rec." if share == 0.3 else "rec."),
                        label(rebuilt[crop], "rebuilt"),
                        label(synthesized[i][crop], "synth."),
                        np.full((224, 6, 3), 255, np.uint8),
                    ]
                )
            )
        rows.append(np.hstack(cells))
    return np.vstack(rows)


def mouth_sheet(synthesizer: Synthesizer, corpus: Corpus) -> np.ndarray:
    clip = next(c for c in corpus.clips("speech", "test") if c["emotion"] == "neutral")
    recorded = corpus.frames(clip)
    result = synthesizer.synthesize(clip["text"], {"neutral": 1.0}, speech=False, fps=corpus.fps)
    synthesized = list(result.frames())
    audio, rate = read_wav(corpus.root / clip["audio"])
    n = min(len(recorded), len(synthesized), int(2.9 * corpus.fps))
    per_frame = rate / corpus.fps
    loudness = np.array(
        [np.sqrt(np.mean(audio[int(i * per_frame) : int((i + 1) * per_frame)].astype(float) ** 2)) for i in range(n)]
    )
    loudness /= max(loudness.max(), 1e-9)
    box = (slice(138, 182), slice(92, 154))  # the mouth at 256 x 256
    lines = []
    per_line = 24
    for start in range(0, n, per_line):
        stop = min(start + per_line, n)
        top = np.hstack([recorded[i][box] for i in range(start, stop)])
        bottom = np.hstack([synthesized[i][box] for i in range(start, stop)])
        width = top.shape[1]
        plot = np.full((40, width, 3), 255, np.uint8)
        cell = box[1].stop - box[1].start
        points = np.array(
            [[int((i - start + 0.5) * cell), int(37 - 34 * loudness[i])] for i in range(start, stop)], np.int32
        )
        cv2.polylines(plot, [points], False, (200, 40, 40), 2, cv2.LINE_AA)
        for i in range(start, stop):
            cv2.line(plot, ((i - start) * cell, 0), ((i - start) * cell, 39), (220, 220, 220), 1)
        line = np.vstack([top, bottom, plot, np.full((8, width, 3), 255, np.uint8)])
        if line.shape[1] < per_line * cell:
            line = np.hstack([line, np.full((line.shape[0], per_line * cell - line.shape[1], 3), 255, np.uint8)])
        lines.append(line)
    return np.vstack(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    args = parser.parse_args()
    synthesizer = Synthesizer(args.voice)
    corpus = Corpus.open(args.corpus)
    images = ROOT / "docs" / "images"
    for name, sheet in (("fidelity-frames.png", frames_sheet), ("fidelity-mouth.png", mouth_sheet)):
        picture = cv2.resize(sheet(synthesizer, corpus), None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        cv2.imwrite(str(images / name), cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
        print(f"wrote {images / name} ({picture.shape[1]}x{picture.shape[0]})")


if __name__ == "__main__":
    main()

"""Draw docs/images/tracking.png: a held-out sentence tracked from a perturbed start.

    .venv/bin/python docs/tools/tracking_sheet.py [--corpus var/corpus/default] [--clip angry_test_001]

Eight frames spread over the sentence; the tracker's points in green, the true points in red
(where they differ by more than a pixel the red shows), each frame's error in the corner.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def main() -> None:
    import cv2
    import numpy as np

    from synthesis.aam import AAM, TrainingSet
    from synthesis.corpus import Corpus
    from synthesis.fitting import AAMFitter
    from synthesis.fitting.evaluation import interocular, normalised_error, perturbed_start
    from synthesis.fitting.tracking import FaceTracker

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--clip", default="angry_test_001")
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "docs" / "images" / "tracking.png")
    args = parser.parse_args()
    corpus = Corpus.open(args.corpus)
    data = TrainingSet.from_corpus(corpus)
    model = AAM("base").fit(data)
    fitter = AAMFitter().fit(model, data.frames.landmarks[:, model.point_index_])
    tracker = FaceTracker(fitter, corpus.index["n_points"]).fit(list(data.frames.images), list(data.frames.landmarks))
    clip = corpus.clip(args.clip)
    frames, truth = corpus.frames(clip), corpus.landmarks(clip)
    start = perturbed_start(model.mean_shape_, truth[0][model.point_index_], np.random.default_rng(0))
    track = tracker.track(frames, corpus.fps, start=start)
    tiles = []
    for index in np.linspace(0, len(frames) - 1, 8).astype(int):
        tile = cv2.resize(frames[index], None, fx=2, fy=2, interpolation=cv2.INTER_CUBIC)
        tile = cv2.cvtColor(tile, cv2.COLOR_RGB2BGR)
        for points, colour in ((truth[index], (40, 40, 230)), (track.landmarks[index], (40, 200, 40))):
            for x, y in points:
                cv2.circle(tile, (int(round(2 * x)), int(round(2 * y))), 2, colour, -1, cv2.LINE_AA)
        vertices = model.point_index_
        iod = interocular(truth[index], corpus.groups)
        error = normalised_error(track.landmarks[index, vertices], truth[index, vertices], iod)
        tile = np.ascontiguousarray(tile[60:-60, 60:-60])
        label = f"frame {index}: {error * 100:.2f}% IOD"
        cv2.putText(tile, label, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(tile, label, (8, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
        tiles.append(tile)
    sheet = np.vstack([np.hstack(tiles[:4]), np.hstack(tiles[4:])])
    # Smaller on disk: the sheet is for reading the fit, not for pixel peeping.
    sheet = cv2.resize(sheet, None, fx=0.75, fy=0.75, interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(args.output), sheet, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()

"""Landmarks without hand labels, against the default actor's own (issue 20, item 1).

    .venv/bin/python benchmarks/auto_landmarks.py [CORPUS] [--picture docs/images/autolabel.png]

For each held-out speech clip of the corpus and for its rotation clip, with the ground truth
withheld: dlib's 68 points on every frame on its own, and the product's path (dlib on frames
chosen to cover the clip, a person-specific AAM built from them, every frame tracked;
``fitting.autolabel``, ``fitting.recording``). Each frame's error is the mean distance over the
48 points the iBUG scheme shares with the project's (``SHARED_68_106``) as a fraction of the true
inter-ocular distance; the table gives the median and 95th percentile over frames, per clip set
and per group of points.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from synthesis.corpus import Corpus  # noqa: E402
from synthesis.fitting.autolabel import SHARED_68_106, LandmarkDetector, automatic_labels, shared_point_errors  # noqa: E402
from synthesis.fitting.recording import track_recording  # noqa: E402
from synthesis.media import stream_video  # noqa: E402
from synthesis.pointsets import scheme_for  # noqa: E402

A, B = np.array(SHARED_68_106).T
GROUP_OF = {name: [k for k, (a, _) in enumerate(SHARED_68_106) if a in members] for name, members in scheme_for(68).groups.items()}  # fmt: skip
REGIONS = {
    "face edge": ["face_edge"],
    "brows": ["brow_left", "brow_right"],
    "nose": ["nose_bridge", "nose_base"],
    "eyes": ["eye_left", "eye_right"],
    "lips": ["lips_outer", "lips_inner"],
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", type=Path, nargs="?", default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--picture", type=Path, help="write a frame of the rotation clip with both sets of points")
    args = parser.parse_args()
    corpus = Corpus.open(args.corpus)
    sets = {"held-out speech clips": corpus.clips("speech", "test"), "rotation clip": corpus.clips("rotation")}
    detector = LandmarkDetector()
    rows, seconds = [], {}
    for name, clips in sets.items():
        dlib_alone, tracked, frames = [], [], 0
        start = time.perf_counter()
        for clip in clips:
            video, truth = corpus.root / clip["video"], corpus.landmarks(clip)
            _, images = stream_video(video)
            for index, image in enumerate(images):
                found = detector.detect(image)
                if found is not None:
                    dlib_alone.append(shared_point_errors(found, truth[index]))
            labels = automatic_labels(video, detector=detector)
            recording = track_recording(video, labels, f"automatic landmarks of {video}")
            tracked += [shared_point_errors(lm, t) for lm, t in zip(recording.track.landmarks, truth, strict=True)]
            frames += len(truth)
            if args.picture and name == "rotation clip":
                picture(video, truth, recording.track.landmarks, args.picture)
        seconds[name] = time.perf_counter() - start
        for method, errors in (("dlib on every frame", dlib_alone), ("dlib labels + AAM tracking", tracked)):
            e = np.array(errors)
            per_frame = e.mean(1)
            regions = {
                r: np.median(e[:, [k for g in groups for k in GROUP_OF[g]]].mean(1)) for r, groups in REGIONS.items()
            }
            rows.append(
                (name, len(clips), frames, method, len(e), np.median(per_frame), np.percentile(per_frame, 95), regions)
            )
    print(f"# automatic landmarks, {datetime.date.today()}, {describe()}")
    print(f"# command: .venv/bin/python benchmarks/auto_landmarks.py {args.corpus}")
    print("| clips | n | frames | method | frames found | median | 95th percentile | " + " | ".join(REGIONS) + " |")
    print("|---|---|---|---|---|---|---|" + "---|" * len(REGIONS))
    for name, n, frames, method, found, median, p95, regions in rows:
        cells = " | ".join(f"{100 * v:.2f}%" for v in regions.values())
        print(f"| {name} | {n} | {frames} | {method} | {found} | {100 * median:.2f}% | {100 * p95:.2f}% | {cells} |")
    print("# seconds per clip set (both methods): " + ", ".join(f"{k} {v:.0f}" for k, v in seconds.items()))
    return 0


def picture(video: Path, truth: np.ndarray, tracked: np.ndarray, out: Path) -> None:
    """The rotation clip's most turned frame, 3x: the truth's shared points red, the tracked green."""
    import cv2

    nose = truth[:, 30, 0] - truth[:, [0, 16], 0].mean(1)
    index = int(np.argmax(np.abs(nose)))
    _, images = stream_video(video)
    image = next(img for k, img in enumerate(images) if k == index)
    big = cv2.resize(np.ascontiguousarray(image[:, :, ::-1]), None, fx=3, fy=3, interpolation=cv2.INTER_CUBIC)
    for points, colour in ((truth[index][B], (40, 40, 230)), (tracked[index][A], (60, 200, 60))):
        for x, y in points * 3:
            cv2.circle(big, (int(round(x + 1)), int(round(y + 1))), 3, colour, -1, cv2.LINE_AA)
    cv2.imwrite(str(out), big)


if __name__ == "__main__":
    sys.exit(main())

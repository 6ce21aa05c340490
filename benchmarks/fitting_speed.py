"""AAM fitting speed and accuracy, side by side with menpofit's alternating inverse-compositional
fitter on the same frames, the same starts and a model of the same size.

    .venv/bin/python benchmarks/fitting_speed.py [--corpus var/corpus/default] [--noise 0.1]

Both sides build a 17-mode model (menpofit: 17 shape + 17 appearance components, scales 0.5 and
1) from the same 71 labelled training frames, and fit every frame of the held-out test sentences:
once per frame from a perturbed start (menpofit's noise convention, ``noise=0.1``), and once
warm-started through each sentence from a perturbed start on its first frame. One core
(``taskset -c 0``), one BLAS thread. menpofit is installed on first use into var/peers/menpofit
(``pip install menpo menpofit "numpy<2" "scipy<1.14"``). Targets (issue 6): error <= 2% of the
inter-ocular distance on >= 98% of frames, >= 200 frames/s tracking at 256x256, and >= 5x
menpofit at equal or better accuracy.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import rerun_on_one_core  # noqa: E402


def summary(errors) -> str:
    import numpy as np

    errors = np.asarray(errors)
    finite = errors[np.isfinite(errors)]
    failed = len(errors) - len(finite)
    return (
        f"mean {finite.mean() * 100:5.2f}%  median {np.median(errors) * 100:5.2f}%  "
        f"<=2%: {np.mean(errors <= 0.02) * 100:5.1f}% of frames" + (f"  ({failed} fits failed)" if failed else "")
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--noise", type=float, default=0.1)
    parser.add_argument("--no-peer", action="store_true", help="measure ours only")
    parser.add_argument("--refine", type=int, default=3, help="alternating iterations of the accurate variant")
    args = parser.parse_args()
    rerun_on_one_core()

    import cv2
    import numpy as np
    from machine import describe
    from menpofit_peer import run_peer

    from synthesis.aam import AAM, TrainingSet
    from synthesis.corpus import Corpus
    from synthesis.fitting import AAMFitter
    from synthesis.fitting.evaluation import interocular, normalised_error, perturbed_start
    from synthesis.fitting.tracking import FaceTracker
    from synthesis.pointsets import write_pts

    corpus = Corpus.open(args.corpus)
    data = TrainingSet.from_corpus(corpus)
    model = AAM("base").fit(data)
    vertices = model.point_index_
    fitter = AAMFitter().fit(model, data.frames.landmarks[:, vertices])
    tracker = FaceTracker(fitter, corpus.index["n_points"]).fit(list(data.frames.images), list(data.frames.landmarks))
    clips = corpus.clips("speech", "test")
    images, truths, iods, clip_first = [], [], [], []
    for clip in clips:
        clip_first.append(len(images))
        for image, points in zip(corpus.frames(clip), corpus.landmarks(clip), strict=True):
            images.append(image)
            truths.append(points[vertices])
            iods.append(interocular(points, corpus.groups))
    rng = np.random.default_rng(0)
    starts = np.stack([perturbed_start(model.mean_shape_, truth, rng, args.noise) for truth in truths])

    begin = time.perf_counter()
    per_frame = [fitter.align(image, start).shape for image, start in zip(images, starts, strict=True)]
    ours_per_frame_s = (time.perf_counter() - begin) / len(images)
    accurate = AAMFitter(refine=args.refine).fit(model, data.frames.landmarks[:, vertices])
    begin = time.perf_counter()
    refined = [accurate.align(image, start).shape for image, start in zip(images, starts, strict=True)]
    ours_refined_s = (time.perf_counter() - begin) / len(images)
    tracked, reinitialised = [], 0
    begin = time.perf_counter()
    for k in range(len(clips)):
        first = clip_first[k]
        last = clip_first[k + 1] if k + 1 < len(clips) else len(images)
        track = tracker.track(images[first:last], corpus.fps, start=starts[first])
        tracked += list(track.landmarks[:, vertices])
        reinitialised += int(track.reinitialised.sum())
    ours_tracking_s = (time.perf_counter() - begin) / len(images)

    def errors(shapes):
        # A fit that failed outright (NaN) counts as an infinite error.
        values = [normalised_error(s, t, d) for s, t, d in zip(shapes, truths, iods, strict=True)]
        return [np.inf if np.isnan(v) else v for v in values]

    peer = None
    if not args.no_peer:
        with tempfile.TemporaryDirectory() as scratch:
            scratch = Path(scratch)
            (scratch / "train").mkdir()
            (scratch / "test").mkdir()
            for i, (image, points) in enumerate(zip(data.frames.images, data.frames.landmarks, strict=True)):
                cv2.imwrite(str(scratch / "train" / f"{i:03d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
                write_pts(scratch / "train" / f"{i:03d}.pts", points[vertices])
            for i, image in enumerate(images):
                cv2.imwrite(str(scratch / "test" / f"{i:04d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
            np.save(scratch / "starts.npy", starts)
            (scratch / "clips.json").write_text(json.dumps(clip_first))
            width, height = model.reference_.size
            peer = run_peer("menpofit_fit.py", scratch, model.n_modes, f"{float(np.hypot(width, height)):.1f}")
            if peer is not None:
                peer["per_frame"] = np.load(scratch / "peer_per_frame.npy")
                peer["tracked"] = np.load(scratch / "peer_tracked.npy")

    print(f"date: {datetime.date.today()}  machine: {describe()}  (one core, one BLAS thread)")
    print(
        f"model: base AAM, {model.n_modes} modes, {model.reference_.n_pixels} pixels, built from "
        f"{len(data.frames)} frames; test: {len(images)} frames of {len(clips)} held-out sentences at "
        f"{images[0].shape[1]}x{images[0].shape[0]}; starts perturbed with noise {args.noise}"
    )
    print(f"{'':38s} {'fps':>7s}   error / inter-ocular distance")
    rows = [
        ("ours, per frame from perturbed start", ours_per_frame_s, errors(per_frame)),
        (f"ours + {args.refine} alternating its, per frame", ours_refined_s, errors(refined)),
        ("ours, tracking (warm start)", ours_tracking_s, errors(tracked)),
    ]
    if peer:
        rows += [
            ("menpofit AIC, per frame", peer["per_frame_s"], errors(peer["per_frame"])),
            ("menpofit AIC, tracking", peer["tracking_s"], errors(peer["tracked"])),
        ]
    for name, seconds, errs in rows:
        print(f"{name:38s} {1 / seconds:7.1f}   {summary(errs)}")
    print(f"ours, tracking: {reinitialised} re-initialisations after the first frame of each sentence")
    if peer:
        print(
            f"speed-up of ours over menpofit: per frame x{peer['per_frame_s'] / ours_per_frame_s:.1f} "
            f"(with refinement x{peer['per_frame_s'] / ours_refined_s:.1f}), "
            f"tracking x{peer['tracking_s'] / ours_tracking_s:.1f}"
        )


if __name__ == "__main__":
    main()

"""Peer side of benchmarks/fitting_speed.py: runs inside the menpofit venv (numpy < 2), never
imported by the product. Builds a HolisticAAM of the same size from the same labelled frames and
fits menpofit's alternating inverse-compositional algorithm from the same starts, per frame and
warm-started through each clip. Writes the fitted shapes (x, y) and timings."""

import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore")
import menpo.io as mio  # noqa: E402
from menpo.shape import PointCloud  # noqa: E402
from menpofit.aam import AlternatingInverseCompositional, HolisticAAM, LucasKanadeAAMFitter  # noqa: E402


def main():
    root, n_modes, diagonal = Path(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3])
    train = [mio.import_image(p) for p in sorted((root / "train").glob("*.png"))]
    aam = HolisticAAM(
        train,
        group="PTS",
        diagonal=diagonal,
        scales=(0.5, 1.0),
        max_shape_components=n_modes,
        max_appearance_components=n_modes,
        verbose=False,
    )
    fitter = LucasKanadeAAMFitter(
        aam, lk_algorithm_cls=AlternatingInverseCompositional, n_shape=n_modes, n_appearance=n_modes
    )
    images = [mio.import_image(p) for p in sorted((root / "test").glob("*.png"))]
    starts = np.load(root / "starts.npy")  # (n, V, 2) x, y
    clip_starts = json.loads((root / "clips.json").read_text())  # first frame of each clip
    failures = {"per_frame": 0, "tracking": 0}

    def fit(image, initial, kind):
        # menpofit's fit can diverge until its SVD fails: that frame counts as a failure (NaN).
        try:
            return fitter.fit_from_shape(image, PointCloud(initial)).final_shape.points
        except (np.linalg.LinAlgError, ValueError):
            failures[kind] += 1
            return np.full_like(initial, np.nan)

    per_frame = []
    start = time.perf_counter()
    for image, shape in zip(images, starts, strict=True):
        per_frame.append(fit(image, shape[:, ::-1], "per_frame")[:, ::-1])
    per_frame_s = (time.perf_counter() - start) / len(images)
    tracked = []
    start = time.perf_counter()
    previous = None
    for index, image in enumerate(images):
        initial = starts[index][:, ::-1] if index in clip_starts else previous
        shape = fit(image, initial, "tracking")
        if not np.isnan(shape).any():
            previous = shape
        tracked.append(shape[:, ::-1])
    tracking_s = (time.perf_counter() - start) / len(images)
    np.save(root / "peer_per_frame.npy", np.array(per_frame))
    np.save(root / "peer_tracked.npy", np.array(tracked))
    print(json.dumps({"per_frame_s": per_frame_s, "tracking_s": tracking_s, "n": len(images), "failures": failures}))


if __name__ == "__main__":
    main()

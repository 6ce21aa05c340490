"""Peer side of benchmarks/aam_speed.py: runs inside the menpofit venv (numpy < 2), never imported
by the product. Reads PNG + PTS files, builds a holistic AAM of the same size, times instance()
(rendering) and warp + project (encoding with known landmarks), prints JSON."""

import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

warnings.filterwarnings("ignore")
import menpo.io as mio  # noqa: E402
from menpo.transform import PiecewiseAffine  # noqa: E402
from menpofit.aam import HolisticAAM  # noqa: E402


def main():
    root, n_modes, diagonal, repeats = (
        Path(sys.argv[1]),
        int(sys.argv[2]),
        float(sys.argv[3]),
        int(sys.argv[4]),
    )
    train = [mio.import_image(p) for p in sorted((root / "train").glob("*.png"))]
    tests = [mio.import_image(p) for p in sorted((root / "test").glob("*.png"))]
    start = time.perf_counter()
    aam = HolisticAAM(
        train,
        group="PTS",
        diagonal=diagonal,
        scales=(1.0,),
        max_shape_components=n_modes,
        max_appearance_components=n_modes,
    )
    build = time.perf_counter() - start
    shape_model, appearance_model = aam.shape_models[0], aam.appearance_models[0]
    template = appearance_model.mean()
    source = template.landmarks[next(iter(template.landmarks.keys()))]
    rng = np.random.default_rng(0)
    weights = rng.standard_normal((repeats, n_modes))
    start = time.perf_counter()
    for w in weights:
        aam.instance(shape_weights=w * 0.1, appearance_weights=w)
    render = (time.perf_counter() - start) / repeats
    start = time.perf_counter()
    count = 0
    for image in tests:
        shape = image.landmarks["PTS"]
        shape_model.set_target(shape)
        warped = image.warp_to_mask(template.mask, PiecewiseAffine(source, shape), warp_landmarks=False)
        appearance_model.project(warped)
        count += 1
    encode = (time.perf_counter() - start) / count
    print(
        json.dumps(
            {
                "build_s": build,
                "render_s": render,
                "encode_s": encode,
                "n_pixels": int(template.mask.n_true()),
                "n_train": len(train),
                "n_test": count,
            }
        )
    )


if __name__ == "__main__":
    main()

"""Reconstruction on pixels: every held-out frame encoded and rendered back at its own placement.

    .venv/bin/python benchmarks/reconstruction_fidelity.py [--corpus var/corpus/default] [--kinds base,full]
        [--stride 1] [--picture docs/images/reconstruction-fidelity.png]

For each AAM kind (built from the corpus's training clips, as ``build-aam`` does): SSIM and PSNR
over the head's box, the mean absolute error inside the head, and the mean error in a 4-px band
around the inner face's outline, the inner lips' (the teeth) and the head's outline against the
backdrop, each beside its ratio to the interior's (``synthesis.aam.fidelity``). With
``--picture``: for one frame, recording | reconstruction | error x4 per kind, at 2x.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--kinds", default="base,decomp,regions,full")
    parser.add_argument("--stride", type=int, default=1, help="score every STRIDE-th held-out frame (default all)")
    parser.add_argument("--picture", type=Path, help="write a picture of one frame per kind")
    args = parser.parse_args()

    import cv2
    import numpy as np
    from machine import describe

    from synthesis.aam import AAM, TrainingSet
    from synthesis.aam.fidelity import OUTLINES, frame_fidelity, reconstruct
    from synthesis.corpus import Corpus

    corpus = Corpus.open(args.corpus)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    test = corpus.clips("speech", "test")
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(f"corpus: {args.corpus}, {len(test)} held-out clips, every {args.stride}. frame")
    training = TrainingSet.from_corpus(corpus)
    header = f"{'kind':8s} {'frames':>6s} {'SSIM':>6s} {'min':>6s} {'PSNR':>6s} {'inside':>7s}"
    header += "".join(f" {name + ' band':>16s}" for name in OUTLINES)
    print(header)
    picture_rows = []
    for kind in kinds:
        started = time.perf_counter()
        model = AAM(kind).fit(training)
        scores = []
        for clip in test:
            frames, landmarks = corpus.frames(clip), corpus.landmarks(clip)
            for i in range(0, len(frames), args.stride):
                scores.append(frame_fidelity(model, frames[i], landmarks[i]))
        ssim = np.array([s.ssim for s in scores])
        interior = np.mean([s.interior for s in scores])
        cells = []
        for name in OUTLINES:
            band = np.nanmean([s.bands[name] for s in scores])
            cells.append(f" {band:7.2f} ({band / interior:4.2f}x)")
        print(
            f"{kind:8s} {len(scores):6d} {ssim.mean():6.3f} {ssim.min():6.3f} "
            f"{np.mean([s.psnr for s in scores]):6.2f} {interior:7.2f}"
            + "".join(cells)
            + f"   ({time.perf_counter() - started:.0f} s)",
            flush=True,
        )
        if args.picture:
            clip = test[0]
            index = len(corpus.frames(clip)) // 2
            image = corpus.frames(clip)[index]
            rendered, _, _ = reconstruct(model, image, corpus.landmarks(clip)[index])
            error = np.clip(np.abs(image.astype(int) - rendered.astype(int)) * 4, 0, 255).astype(np.uint8)
            row = np.hstack([image, rendered, error])
            cv2.putText(row, kind, (image.shape[1] + 6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (255, 255, 255), 1)
            picture_rows.append(row)
    print("errors: mean absolute RGB error (0-255) per pixel; a band's ratio is to the interior's")
    if args.picture:
        sheet = cv2.resize(np.vstack(picture_rows), None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST)
        args.picture.parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(args.picture), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
        print(f"picture: {args.picture}")


if __name__ == "__main__":
    main()

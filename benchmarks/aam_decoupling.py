"""How cleanly each AAM separates pose and blinking (issue 4's decoupling figures).

    .venv/bin/python benchmarks/aam_decoupling.py [--corpus var/corpus/default]

Encodes every frame of the corpus with base, decomp and regions and prints: R^2 of the true yaw
and pitch on the two pose parameters (and on the base model's best two single modes), the largest
inner-lip gap change when a pose parameter sweeps +-2 sd, R^2 of the eyelid closure on the blink
parameter (and on the base model's best single mode), the ceiling for any one coordinate of a
model (R^2 of the closure on all of its parameters at once: no linear combination of them, so no
re-parameterisation of the same model, predicts it better), and the regions model's leakage.
"""

from __future__ import annotations

import argparse
import datetime
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    args = parser.parse_args()
    import numpy as np
    from machine import describe

    from synthesis.aam import AAM, TrainingSet
    from synthesis.aam.evaluation import (
        best_single_mode,
        encode_clips,
        lip_gap_change,
        r_squared,
        region_leakage,
    )
    from synthesis.corpus import Corpus

    corpus = Corpus.open(args.corpus)
    data = TrainingSet.from_corpus(corpus)
    print(f"date: {datetime.date.today()}  machine: {describe()}  corpus: {args.corpus}")
    clips = corpus.clips()
    blink_clip = corpus.clips("blink")
    for kind in ("base", "decomp", "regions"):
        model = AAM(kind).fit(data)
        params, truth = encode_clips(model, corpus, clips)
        blink_params, blink_truth = encode_clips(model, corpus, blink_clip)
        if kind == "base":
            yaw_mode, yaw_r2 = best_single_mode(params, truth["yaw"])
            pitch_mode, pitch_r2 = best_single_mode(params, truth["pitch"])
            blink_mode, blink_r2 = best_single_mode(params, truth["eyelid_closure"])
            _, clip_r2 = best_single_mode(blink_params, blink_truth["eyelid_closure"])
            both = (
                r_squared(params[:, [yaw_mode, pitch_mode]], truth["yaw"]),
                r_squared(params[:, [yaw_mode, pitch_mode]], truth["pitch"]),
            )
            ceiling = r_squared(params, truth["eyelid_closure"])
            print(
                f"base: best single mode for yaw mode{yaw_mode + 1} R2={yaw_r2:.3f}, pitch mode{pitch_mode + 1} "
                f"R2={pitch_r2:.3f}; those two together: yaw R2={both[0]:.3f}, pitch R2={both[1]:.3f}; "
                f"eyelid closure: mode{blink_mode + 1} R2={blink_r2:.3f} (blink clip alone {clip_r2:.3f}), ceiling over all "
                f"{model.n_modes} parameters {ceiling:.3f}"
            )
            continue
        yaw = r_squared(params[:, :2], truth["yaw"])
        pitch = r_squared(params[:, :2], truth["pitch"])
        gaps = [lip_gap_change(model, i) for i in range(2)]
        blink = r_squared(params[:, [2]], truth["eyelid_closure"])
        ceiling = r_squared(params, truth["eyelid_closure"])
        blink_clip_r2 = r_squared(blink_params[:, [2]], blink_truth["eyelid_closure"])
        per_emotion = []
        for name in corpus.index["emotions"]:
            rows = np.concatenate([np.full(c["frames"], c["emotion"] == name) for c in clips])
            if rows.any() and name != "neutral":
                per_emotion.append(f"{name} {r_squared(params[rows][:, [2]], truth['eyelid_closure'][rows]):.2f}")
        print(
            f"{kind}: pose yaw R2={yaw:.3f} pitch R2={pitch:.3f}; lip-gap change over +-2 sd: "
            f"pose1 {gaps[0]:.3f} px, pose2 {gaps[1]:.3f} px; blink R2={blink:.3f} over all frames, "
            f"{blink_clip_r2:.3f} on the blink clip; within emotions: {', '.join(per_emotion)}; ceiling over all "
            f"{model.n_modes} parameters {ceiling:.3f}"
        )
        if kind == "regions":
            leak = region_leakage(model)
            print(
                f"regions leakage: lower modes move upper-only vertices by {leak['lower_modes_on_upper']:.2e} px, "
                f"upper modes move lower-only vertices by {leak['upper_modes_on_lower']:.2e} px"
            )


if __name__ == "__main__":
    main()

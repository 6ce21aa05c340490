"""Choose the decision trees' MDL factor on a validation split, never on the held-out sentences.

    .venv/bin/python benchmarks/voice_tuning.py [--factors 1,2,3,4,6] [--corpus var/corpus/default]

Makes a view of the corpus under var/bench/ in which the held-out test sentences are left out
altogether and one training sentence per emotion becomes the test split (the validation
sentences). For each factor it trains a voice on the remaining training sentences, with the
default voice's AAM, and prints the trajectory figures of benchmarks/voice_quality.py on the
validation sentences: against the recorded landmarks as they are, and with head pose factored out.
"""

from __future__ import annotations

import argparse
import datetime
import json
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def validation_view(corpus_dir: Path, out: Path) -> Path:
    """A corpus directory sharing ``corpus_dir``'s clips, with the last training sentence of each
    emotion as its test split and the original test sentences removed."""
    index = json.loads((corpus_dir / "corpus.json").read_text())
    last_train: dict[str, dict] = {}
    for clip in index["clips"]:
        if clip["kind"] == "speech" and clip["split"] == "train":
            last_train[clip["emotion"]] = clip
    validation = {id(c) for c in last_train.values()}
    clips = []
    for clip in index["clips"]:
        if clip["kind"] == "speech" and clip["split"] == "test":
            continue
        clips.append({**clip, "split": "test" if id(clip) in validation else clip["split"]})
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    (out / "clips").symlink_to((corpus_dir / "clips").resolve())
    (out / "corpus.json").write_text(json.dumps({**index, "clips": clips}))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default", help="its AAM is reused")
    parser.add_argument("--factors", default="1,2,3,4,6")
    args = parser.parse_args()
    from machine import describe

    from synthesis.corpus import Corpus
    from synthesis.voice import load_voice, train_voice
    from synthesis.voice_evaluation import PhoneMeanBaseline, trajectory_report

    work = ROOT / "var" / "bench" / "voice-tuning"
    view = validation_view(args.corpus, work / "corpus")
    corpus = Corpus.open(view)
    aam = load_voice(args.voice).aam
    n_train = len(corpus.clips("speech", "train"))
    n_valid = len(corpus.clips("speech", "test"))
    print(f"date: {datetime.date.today()}  machine: {describe()}  corpus: {args.corpus}")
    print(f"training sentences {n_train}, validation sentences {n_valid} (the held-out test sentences left out)")
    baseline = None
    for factor in (float(f) for f in args.factors.split(",")):
        out = work / f"voice-mdl-{factor:g}"
        if out.exists():
            shutil.rmtree(out)
        start = time.perf_counter()
        voice = train_voice(view, aam, out, mdl_factor=factor)
        seconds = time.perf_counter() - start
        if baseline is None:  # it depends on the AAM only, which every factor shares
            baseline = PhoneMeanBaseline(voice, corpus)
        as_is = trajectory_report(voice, corpus, baseline=baseline)
        pose_free = trajectory_report(voice, corpus, pose_free=True, baseline=baseline)
        print(
            f"MDL factor {factor:g}: {voice.stream.n_leaves()} leaves, trained in {seconds:.1f} s; validation lip RMSE "
            f"{as_is.rmse_model:.3f} px against the baseline's {as_is.rmse_baseline:.3f} ({100 * as_is.improvement:.1f}% "
            f"lower), pose factored out {pose_free.rmse_model:.3f} against {pose_free.rmse_baseline:.3f} "
            f"({100 * pose_free.improvement:.1f}% lower)"
        )


if __name__ == "__main__":
    main()

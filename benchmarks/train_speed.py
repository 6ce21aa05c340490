"""How training time grows with corpus size (issue 5).

    .venv/bin/python benchmarks/train_speed.py [--sizes 5,10,20]

Records default-actor corpora of N sentences per emotion under var/bench/ (kept for reuse), builds
one full AAM from each, and times ``train`` (AAM encoding of every frame, tree building, CAT
re-estimation, duration model).
"""

from __future__ import annotations

import argparse
import datetime
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="5,10,20")
    args = parser.parse_args()
    from machine import describe

    from synthesis.aam import AAM, TrainingSet
    from synthesis.actor.corpus import record_corpus
    from synthesis.corpus import Corpus
    from synthesis.voice import train_voice

    bench = ROOT / "var" / "bench"
    bench.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in (int(x) for x in args.sizes.split(",")):
        corpus_dir = bench / f"corpus-{n}"
        if not (corpus_dir / "corpus.json").is_file():
            record_corpus(corpus_dir, sentences_per_emotion=n)
        corpus = Corpus.open(corpus_dir)
        aam = AAM("full").fit(TrainingSet.from_corpus(corpus))
        with tempfile.TemporaryDirectory(dir=bench) as scratch:
            start = time.perf_counter()
            voice = train_voice(corpus_dir, aam, Path(scratch) / "voice")
            seconds = time.perf_counter() - start
        frames = sum(c["frames"] for c in corpus.clips("speech", "train"))
        rows.append((n, voice.info["sentences"], frames, voice.info["phones"], voice.info["leaves"], seconds))
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print("sentences/emotion  training sentences  video frames  phones  leaves  train time")
    for n, sentences, frames, phones, leaves, seconds in rows:
        print(f"{n:17d}  {sentences:18d}  {frames:12d}  {phones:6d}  {leaves:6d}  {seconds:8.1f} s")


if __name__ == "__main__":
    main()

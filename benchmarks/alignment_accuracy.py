"""How well phones are timed in speech the aligners did not make (issue 20, item 2).

    .venv/bin/python benchmarks/alignment_accuracy.py [CORPUS] [--sentences 20]

Two voices with known phone timings, neither of them espeak-ng's own output:

- the default actor's recordings (``record-corpus``: festival's HMM voice restyled per emotion,
  its ``.lab`` files the synthesizer's own segment times), ``--sentences`` speech clips spread
  over the six emotions;
- Debian's festival with ``cmu_us_slt_arctic_hts`` as it comes, the same sentences, its segment
  times as festival reports them.

Each is aligned to its transcript by the forced aligner (pocketsphinx, ``frontend.forced``) and
by the DTW aligner (espeak-ng's speech warped onto the recording, ``frontend.alignment``). The
figures: the median (and mean, 95th percentile) absolute phone-onset error over every phone the
truth and the alignment share (``alignment.onset_errors``), and the shares within 20 and 50 ms.
pocketsphinx times phones in 10 ms frames, so its errors cluster at multiples of 5 ms.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from synthesis.actor.corpus import read_labels  # noqa: E402
from synthesis.frontend import festival  # noqa: E402
from synthesis.frontend.alignment import onset_errors  # noqa: E402
from synthesis.importing import align_transcript  # noqa: E402
from synthesis.media import read_wav  # noqa: E402

ALIGNERS = ("pocketsphinx", "dtw")


def actor_clips(corpus: Path, n: int) -> list[dict]:
    """``n`` speech clips, taken in turn from each emotion so that all six are represented."""
    index = json.loads((corpus / "corpus.json").read_text())
    by_emotion: dict[str, list[dict]] = {}
    for clip in index["clips"]:
        if clip["kind"] == "speech":
            by_emotion.setdefault(clip["emotion"], []).append(clip)
    out, round_ = [], 0
    while len(out) < n and any(round_ < len(v) for v in by_emotion.values()):
        out += [clips[round_] for clips in by_emotion.values() if round_ < len(clips)]
        round_ += 1
    return out[:n]


def voices(corpus: Path, n: int):
    """(voice, transcript, audio, rate, true phones as (name, onset)) of every test utterance."""
    for clip in actor_clips(corpus, n):
        audio, rate = read_wav(corpus / clip["audio"])
        truth = [(name, start) for name, start, _ in read_labels(corpus / clip["labels"])]
        yield "default actor (festival slt, restyled per emotion)", clip["text"], audio, rate, truth
    for clip in actor_clips(corpus, n):
        speech = festival.speak(clip["text"])
        truth = [(p.name, p.start / speech.sample_rate) for p in speech.phones]
        yield "festival cmu_us_slt_arctic_hts, as it comes", clip["text"], speech.audio, speech.sample_rate, truth


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", type=Path, nargs="?", default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--sentences", type=int, default=20)
    args = parser.parse_args()
    if not (args.corpus / "corpus.json").is_file():
        print(f"{args.corpus}: not a corpus; record one with python -m synthesis record-corpus", file=sys.stderr)
        return 2
    errors: dict[tuple[str, str], list[np.ndarray]] = {}
    seconds: dict[tuple[str, str], float] = {}
    counts: dict[str, int] = {}
    for voice, text, audio, rate, truth in voices(args.corpus, args.sentences):
        counts[voice] = counts.get(voice, 0) + 1
        for aligner in ALIGNERS:
            start = time.perf_counter()
            aligned = align_transcript(text, audio, rate, aligner=aligner)
            seconds[voice, aligner] = seconds.get((voice, aligner), 0.0) + time.perf_counter() - start
            errors.setdefault((voice, aligner), []).append(onset_errors(truth, [(p.name, p.start) for p in aligned]))
    print(f"# alignment accuracy, {datetime.date.today()}, {describe()}")
    print(f"# command: .venv/bin/python benchmarks/alignment_accuracy.py {args.corpus} --sentences {args.sentences}")
    print(
        "| voice | sentences | aligner | phones matched | median onset error | mean | 95th percentile "
        "| within 20 ms | within 50 ms | s per sentence |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (voice, aligner), parts in errors.items():
        e = np.abs(np.concatenate(parts))
        print(
            f"| {voice} | {counts[voice]} | {aligner} | {len(e)} | {1000 * np.median(e):.1f} ms | "
            f"{1000 * np.mean(e):.1f} ms | {1000 * np.percentile(e, 95):.0f} ms | "
            f"{100 * np.mean(e <= 0.020):.0f}% | {100 * np.mean(e <= 0.050):.0f}% | "
            f"{seconds[voice, aligner] / counts[voice]:.2f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())

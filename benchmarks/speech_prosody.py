"""What a listener's instruments measure of each emotion's voice in a corpus's recordings (issue 26).

    .venv/bin/python benchmarks/speech_prosody.py CORPUS

Per emotion, over its speech clips: median F0 and F0 range (10th to 90th percentile of the voiced
frames, semitones) by WORLD's DIO + StoneMask (``pyworld``, not the synthesizer's own contour),
level (RMS over the speech, dB re full scale) and speaking rate (phones per second of speech, from
the clip's labels), so that the emotions' deliveries can be checked against what was asked.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from synthesis import EMOTIONS  # noqa: E402
from synthesis.actor.corpus import read_labels  # noqa: E402
from synthesis.media import read_wav  # noqa: E402


def clip_prosody(root: Path, clip: dict) -> tuple[np.ndarray, float, float]:
    import pyworld

    audio, rate = read_wav(root / clip["audio"])
    phones = [p for p in read_labels(root / clip["labels"]) if not p[0].startswith("_")]
    start, end = phones[0][1], phones[-1][2]
    x = audio[int(start * rate) : int(end * rate)].astype(np.float64)
    f0, times = pyworld.dio(x, rate, f0_floor=70, f0_ceil=500)
    f0 = pyworld.stonemask(x, f0, times, rate)
    level = 20 * np.log10(np.sqrt(np.mean(x**2)) / 32768)
    return 12 * np.log2(f0[f0 > 0] / 100), level, len(phones) / (end - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", type=Path)
    args = parser.parse_args()
    index = json.loads((args.corpus / "corpus.json").read_text())
    pitch, level, rate = defaultdict(list), defaultdict(list), defaultdict(list)
    for clip in index["clips"]:
        if clip["kind"] == "speech":
            semitones, dB, phones_per_second = clip_prosody(args.corpus, clip)
            pitch[clip["emotion"]].append(semitones)
            level[clip["emotion"]].append(dB)
            rate[clip["emotion"]].append(phones_per_second)
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(f"corpus: {args.corpus} ({index.get('speech', 'espeak-ng en-us')})")
    print("| emotion | clips | median F0 (Hz) | F0 range p10-p90 (semitones) | level (dBFS) | phones/s |")
    print("|---|---|---|---|---|---|")
    for emotion in EMOTIONS:
        if not pitch[emotion]:
            continue
        all_f0 = np.concatenate(pitch[emotion])
        ranges = [np.subtract(*np.percentile(p, [90, 10])) for p in pitch[emotion]]
        print(
            f"| {emotion} | {len(pitch[emotion])} | {100 * 2 ** (np.median(all_f0) / 12):.0f} | "
            f"{np.mean(ranges):.1f} | {np.mean(level[emotion]):.1f} | {np.mean(rate[emotion]):.1f} |"
        )


if __name__ == "__main__":
    main()

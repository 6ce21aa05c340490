"""How intelligible the default actor's voice is: pocketsphinx's word error rate (issue 26).

    .venv/bin/python benchmarks/speech_wer.py CORPUS [CORPUS ...] [--split test|all] [--peers]

For each corpus (``python -m synthesis record-corpus``), every speech clip of the split is
transcribed by pocketsphinx (PyPI, CMU's US English models; ``synthesis.recognition``) and scored
against its text: word errors / reference words, overall and per emotion. ``--peers`` adds, for
the same sentences, festival's HMM voice as it comes (no emotion) and espeak-ng at its defaults,
so that the instrument's own limits (British spellings, rare words) are visible beside them.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from synthesis.media import read_wav  # noqa: E402
from synthesis.recognition import Recogniser, word_errors  # noqa: E402


def corpus_wer(recogniser: Recogniser, root: Path, split: str) -> tuple[dict, list]:
    index = json.loads((root / "corpus.json").read_text())
    clips = [c for c in index["clips"] if c["kind"] == "speech" and (split == "all" or c["split"] == split)]
    totals: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    examples = []
    for clip in clips:
        audio, rate = read_wav(root / clip["audio"])
        heard = recogniser.transcribe(audio, rate)
        errors, n = word_errors(clip["text"], heard)
        for key in (clip["emotion"], "all"):
            totals[key][0] += errors
            totals[key][1] += n
        examples.append((clip["emotion"], clip["text"], heard, errors, n))
    return {"speech": index.get("speech", "espeak-ng en-us (recorded before the field)"), **totals}, examples


def peer_wer(recogniser: Recogniser, sentences: list[str]) -> dict[str, float]:
    from synthesis.frontend import espeak, festival

    out = {}
    for name, speak in (("festival cmu_us_slt_arctic_hts, as it comes", festival.speak), ("espeak-ng", espeak.speak)):
        errors = n = 0
        for text in sentences:
            speech = speak(text)
            e, k = word_errors(text, recogniser.transcribe(speech.audio, speech.sample_rate))
            errors, n = errors + e, n + k
        out[name] = errors / n
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpora", type=Path, nargs="+")
    parser.add_argument("--split", choices=("test", "all"), default="test")
    parser.add_argument("--peers", action="store_true")
    parser.add_argument("--examples", type=int, default=3, help="transcripts to show per corpus")
    args = parser.parse_args()
    recogniser = Recogniser()
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(f"command: python benchmarks/speech_wer.py {' '.join(map(str, args.corpora))} --split {args.split}")
    sentences: set[str] = set()
    for root in args.corpora:
        totals, examples = corpus_wer(recogniser, root, args.split)
        speech = totals.pop("speech")
        cells = ", ".join(f"{k} {e / n:.0%}" for k, (e, n) in sorted(totals.items()) if k != "all")
        e, n = totals["all"]
        print(f"{root} ({speech}): WER {e / n:.1%} ({e}/{n} words, {len(examples)} clips); {cells}")
        for emotion, text, heard, errors, n in examples[: args.examples]:
            print(f"    {emotion}: {text!r} -> {heard!r} ({errors}/{n})")
        sentences |= {text for _, text, _, _, _ in examples}
    if args.peers:
        for name, rate in peer_wer(recogniser, sorted(sentences)).items():
            print(f"peer {name}: WER {rate:.1%} on the same {len(sentences)} sentences")


if __name__ == "__main__":
    main()

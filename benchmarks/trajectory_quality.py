"""Objective figures of a voice on model parameters: lip-landmark RMSE against a baseline, recognition (issue 5).

    .venv/bin/python benchmarks/trajectory_quality.py [--voice var/voices/default] [--corpus var/corpus/default]

Prints: lip-landmark RMSE of the model and of the per-phone mean-trajectory baseline, against the
recorded landmarks as they are and with head pose factored out; the lip-opening correlation; emotion recognition of synthesised clips by a classifier trained on
recorded clips; and where a 50/50 happy-sad interpolation lands on that classifier's scores.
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
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument(
        "--extra-sentences",
        type=int,
        default=6,
        help="unseen sentences per emotion synthesised for the recognition test",
    )
    args = parser.parse_args()
    import numpy as np
    from machine import describe

    from synthesis import EMOTIONS
    from synthesis.actor.sentences import load_sentences
    from synthesis.corpus import Corpus
    from synthesis.voice import Synthesizer, load_voice
    from synthesis.voice_evaluation import (
        EmotionClassifier,
        PhoneMeanBaseline,
        clip_features,
        generate_for_clip,
        recorded_shapes,
        trajectory_report,
    )

    voice = load_voice(args.voice)
    corpus = Corpus.open(args.corpus)
    print(f"date: {datetime.date.today()}  machine: {describe()}  voice: {args.voice} ({voice.aam.kind} AAM)")
    baseline = PhoneMeanBaseline(voice, corpus)  # encodes every training frame: built once for both
    for pose_free, label in ((False, "recorded landmarks as they are"), (True, "head pose factored out")):
        report = trajectory_report(voice, corpus, pose_free=pose_free, baseline=baseline)
        print(f"held-out sentences: {len(corpus.clips('speech', 'test'))} clips, {report.frames} frames; {label}")
        print(
            f"  lip landmark RMSE: model {report.rmse_model:.3f} px, per-phone mean-trajectory baseline "
            f"{report.rmse_baseline:.3f} px -> {100 * report.improvement:.1f}% lower; lip-opening correlation "
            f"{report.lip_opening_correlation:.3f}"
        )

    train = corpus.clips("speech", "train")
    features = np.stack([clip_features(recorded_shapes(voice, corpus, c)) for c in train])
    labels = np.array([c["emotion"] for c in train])
    classifier = EmotionClassifier().fit(features, labels)
    synthesizer = Synthesizer(voice)
    used = {c["text"] for c in corpus.index["clips"]}
    unseen = [s for s in load_sentences() if s not in used][: args.extra_sentences]
    test_features, test_labels = [], []
    for clip in corpus.clips("speech", "test"):
        test_features.append(clip_features(generate_for_clip(voice, corpus, clip)))
        test_labels.append(clip["emotion"])
    for text in unseen:
        for emotion in EMOTIONS:
            result = synthesizer.synthesize(text, {emotion: 1.0})
            test_features.append(clip_features(result.landmarks()))
            test_labels.append(emotion)
    predicted = classifier.predict(np.stack(test_features))
    accuracy = float(np.mean(predicted == np.array(test_labels)))
    print(f"emotion recognition of {len(test_labels)} synthesised clips: {100 * accuracy:.1f}% (chance 16.7%)")
    confusion = {
        e: {f: int(np.sum((np.array(test_labels) == e) & (predicted == f))) for f in EMOTIONS} for e in EMOTIONS
    }
    print("confusion (rows true, columns predicted):", " ".join(EMOTIONS))
    for e in EMOTIONS:
        print(f"  {e:8s}", " ".join(f"{confusion[e][f]:3d}" for f in EMOTIONS))
    happy, sad = list(classifier.classes_).index("happy"), list(classifier.classes_).index("sad")
    rows = []
    for weights in ({"happy": 1.0}, {"happy": 0.5, "sad": 0.5}, {"sad": 1.0}):
        scores = np.mean(
            [classifier.scores(clip_features(synthesizer.synthesize(t, weights).landmarks())[None])[0] for t in unseen],
            axis=0,
        )
        rows.append(scores[happy] - scores[sad])
    print(
        f"happy-minus-sad score: happy {rows[0]:.2f}, 50/50 {rows[1]:.2f}, sad {rows[2]:.2f} "
        f"({'between' if min(rows[0], rows[2]) < rows[1] < max(rows[0], rows[2]) else 'NOT between'})"
    )


if __name__ == "__main__":
    main()

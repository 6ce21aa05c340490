"""What a viewer gets from a voice, against the actor's own recordings of the same sentences.

    .venv/bin/python benchmarks/voice_quality.py [--voice var/voices/default] [--corpus var/corpus/default]
        [--per-emotion 10] [--takes 3] [--json var/bench/voice_quality.json]

Sentences that are not in the corpus (``--per-emotion`` per emotion) are recorded by the default
actor and synthesized by the voice with and without GV, from the same festival timing, so the
three clips of a sentence are frame for frame comparable. The actor's head motion and blinks are
random, so each sentence is recorded ``--takes`` times with other seeds and the recordings'
per-emotion figures are the mean over the takes. Every clip is rendered and measured by
an instrument that is not the model: dlib's 68 points on the rendered frames
(``synthesis.face_measures``). Reported:

- the inner-lip gap (pixels at the clips' size) at the middle of every /p b m/ and /f v/ phone and
  in the leading and trailing silences;
- per emotion, the within-sentence spread (SD) of the yaw, pitch and roll proxies and of the head's
  position in the frame (pixels), the mean brow height,
  eye opening and mouth-corner height, and the mouth-opening range (5th to 95th percentile of the
  lip gap), each as synthesized over recorded;
- emotion recognition by a shrinkage-LDA classifier trained on the corpus's recordings (as the
  detector sees them): its leave-one-out rate on those, and its rate on the new recordings and on
  the synthesized clips, with the confusion matrices.

Needs the ``landmarks`` extra (dlib).
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

SYSTEMS = ("recorded", "gv", "no-gv")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--per-emotion", type=int, default=10, help="unseen sentences per emotion (default 10)")
    parser.add_argument("--seed", type=int, default=11, help="the new recordings' head motion and blinks")
    parser.add_argument(
        "--takes",
        type=int,
        default=3,
        help="recordings of each sentence (seeds SEED, SEED+1, ...): the actor's sway and blinks are random, "
        "so one take's spreads vary by about 15%% from seed to seed; the per-emotion figures use their mean "
        "(default 3; the lip gaps and the recognition use the first take)",
    )
    parser.add_argument("--json", type=Path, default=ROOT / "var" / "bench" / "voice_quality.json")
    parser.add_argument(
        "--timing",
        choices=("festival", "model"),
        default="festival",
        help="the synthesized clips' phone timing: festival's, as the recordings' (default; the figures in "
        "docs/synthesis.md), or the voice's duration model, as its own speech is timed",
    )
    args = parser.parse_args()

    import numpy as np
    from machine import describe

    from synthesis import EMOTIONS
    from synthesis.actor.render import ActorRenderer, FrameControls
    from synthesis.actor.sentences import load_sentences
    from synthesis.actor.sessions import speech_script
    from synthesis.corpus import Corpus
    from synthesis.face_measures import (
        BILABIALS,
        LABIODENTALS,
        FaceMeasures,
        clip_expression_features,
        detect_clip,
        phone_frames,
        silence_frames,
    )
    from synthesis.fitting.autolabel import LandmarkDetector
    from synthesis.voice import Synthesizer
    from synthesis.voice_evaluation import EmotionClassifier

    started = time.perf_counter()
    synthesizer = Synthesizer(args.voice)
    corpus = Corpus.open(args.corpus)
    size = int(corpus.index["size"][0])
    detector = LandmarkDetector(upsample=0)
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(f"voice: {args.voice} ({synthesizer.voice.aam.kind} AAM, GV model: {synthesizer.voice.gv is not None})")

    # The classifier learns the emotions from the corpus's recordings, as the detector sees them.
    train_features, train_labels = [], []
    for clip in corpus.clips("speech"):
        train_features.append(clip_expression_features(detect_clip(corpus.frames(clip), detector)))
        train_labels.append(clip["emotion"])
    train_features, train_labels = np.stack(train_features), np.array(train_labels)
    loo = []
    for i in range(len(train_labels)):
        keep = np.arange(len(train_labels)) != i
        model = EmotionClassifier().fit(train_features[keep], train_labels[keep])
        loo.append(model.predict(train_features[i : i + 1])[0])
    classifier = EmotionClassifier().fit(train_features, train_labels)

    used = {c["text"] for c in corpus.index["clips"]}
    unseen = [s for s in load_sentences() if s not in used]
    needed = args.per_emotion * len(EMOTIONS)
    if len(unseen) < needed:
        raise SystemExit(f"only {len(unseen)} sentences are not in the corpus; ask for fewer with --per-emotion")
    if args.takes < 1:
        raise SystemExit(f"--takes {args.takes}: record each sentence at least once")
    renderer = ActorRenderer(size)
    take_rngs = [np.random.default_rng(args.seed + take) for take in range(args.takes)]

    def recording(script):
        """The actor's frames of one take of a sentence (a generator)."""
        return (
            renderer.render(
                FrameControls(script.visemes[i], script.emotion[i], float(script.blink[i]), script.pose[i])
            )[0]
            for i in range(script.n_frames)
        )

    clips = []  # one dict per (sentence, emotion): per system its measures, phones and features
    for k, text in enumerate(unseen[:needed]):
        emotion = EMOTIONS[k % len(EMOTIONS)]
        weights = np.eye(len(EMOTIONS))[EMOTIONS.index(emotion)]
        scripts = [speech_script(text, weights, corpus.fps, size, rng) for rng in take_rngs]
        script = scripts[0]
        recorded = recording(script)
        entry = {"text": text, "emotion": emotion, "systems": {}}
        sources = {"recorded": (recorded, script.phones, script.n_frames)}
        for system, gv in (("gv", True), ("no-gv", False)):
            result = synthesizer.synthesize(
                text,
                {emotion: 1.0},
                speech=False,
                gv=gv,
                engine="festival" if args.timing == "festival" else "model",
                fps=corpus.fps,
                size=size,
            )
            sources[system] = (result.frames(), result.phones, result.n_frames)
        for system, (frames, phones, n_frames) in sources.items():
            points = detect_clip(frames, detector)
            entry["systems"][system] = {
                "points": points,
                "measures": FaceMeasures.from_points(points),
                "bilabial": phone_frames(phones, corpus.fps, n_frames, BILABIALS),
                "labiodental": phone_frames(phones, corpus.fps, n_frames, LABIODENTALS),
                "silence": silence_frames(phones, corpus.fps, n_frames),
            }
        # The other takes: the same sentence and timing, other head motion and blinks.
        entry["recorded_takes"] = [entry["systems"]["recorded"]["measures"]] + [
            FaceMeasures.from_points(detect_clip(recording(other), detector)) for other in scripts[1:]
        ]
        clips.append(entry)
        print(f"  {k + 1}/{needed} {emotion:8s} {text[:50]}", flush=True)

    report = {
        "date": str(datetime.date.today()),
        "machine": describe(),
        "voice": str(args.voice),
        "timing": args.timing,
        "takes": args.takes,
        "clips": len(clips),
        "size": size,
        "missed_frames": {},
        "lip_gap": {},
        "per_emotion": {},
        "recognition": {},
    }
    for system in SYSTEMS:
        points = np.concatenate([c["systems"][system]["points"] for c in clips])
        report["missed_frames"][system] = int(np.isnan(points).any(axis=(1, 2)).sum())

    # Lip gap at the phones where the lips close or touch the teeth, and at rest.
    print(f"\ninner-lip gap, pixels at {size}x{size} (mean over phones / frames):")
    print(f"  {'where':12s}" + "".join(f"{s:>10s}" for s in SYSTEMS))
    for where in ("bilabial", "labiodental", "silence"):
        row = {}
        for system in SYSTEMS:
            gaps = np.concatenate(
                [c["systems"][system]["measures"].lip_gap[c["systems"][system][where]] for c in clips]
            )
            row[system] = float(np.nanmean(gaps))
        report["lip_gap"][where] = row
        print(f"  {where:12s}" + "".join(f"{row[s]:10.2f}" for s in SYSTEMS))

    # Per emotion: motion and expression, synthesized over recorded.
    def per_clip(system, emotion, statistic, take=None):
        """The statistic's mean over the emotion's clips; for the recordings, each clip's mean over
        its takes (or one take's)."""
        values = []
        for c in clips:
            if c["emotion"] != emotion:
                continue
            if system != "recorded":
                values.append(statistic(c["systems"][system]["measures"]))
            elif take is None:
                values.append(np.nanmean([statistic(m) for m in c["recorded_takes"]]))
            else:
                values.append(statistic(c["recorded_takes"][take]))
        return float(np.nanmean(values))

    statistics = {
        "yaw_sd": lambda m: np.nanstd(m.yaw),
        "pitch_sd": lambda m: np.nanstd(m.pitch),
        "roll_sd": lambda m: np.nanstd(m.roll),
        "position_sd": lambda m: np.hypot(np.nanstd(m.position_x), np.nanstd(m.position_y)),
        "brow_height": lambda m: np.nanmean(m.brow_height),
        "eye_opening": lambda m: np.nanmean(m.eye_opening),
        "corner_height": lambda m: np.nanmean(m.corner_height),
        "mouth_range": lambda m: np.nanpercentile(m.lip_gap, 95) - np.nanpercentile(m.lip_gap, 5),
    }
    print(
        f"\nper emotion, synthesized / recorded (GV; no GV in brackets; recorded: the mean over {args.takes} "
        f"take{'s' if args.takes > 1 else ''} of each sentence):"
    )
    print(f"  {'emotion':8s}" + "".join(f"{name:>14s}" for name in statistics))
    for emotion in EMOTIONS:
        row = {}
        for name, statistic in statistics.items():
            row[name] = {system: per_clip(system, emotion, statistic) for system in SYSTEMS}
        report["per_emotion"][emotion] = row
        cells = []
        for name in statistics:
            values = row[name]
            cells.append(f"{values['gv'] / values['recorded']:.2f} ({values['no-gv'] / values['recorded']:.2f})")
        print(f"  {emotion:8s}" + "".join(f"{cell:>14s}" for cell in cells))
    if args.takes > 1:
        # How far one take alone would move the ratios: the reference's own sampling spread.
        report["single_take_ratios"] = {}
        print("  GV over one take alone, lowest-highest over the takes:")
        for emotion in EMOTIONS:
            spans = {}
            for name, statistic in statistics.items():
                gv_value = report["per_emotion"][emotion][name]["gv"]
                ratios = [gv_value / per_clip("recorded", emotion, statistic, take) for take in range(args.takes)]
                spans[name] = [float(min(ratios)), float(max(ratios))]
            report["single_take_ratios"][emotion] = spans
            print(f"  {emotion:8s}" + "".join(f"{f'{lo:.2f}-{hi:.2f}':>14s}" for lo, hi in spans.values()))
    # The instrument's floor: the same spreads on the corpus's blink clip, whose head is still.
    still = next((c for c in corpus.index["clips"] if c["kind"] == "blink"), None)
    if still is not None:
        floor = FaceMeasures.from_points(detect_clip(corpus.frames(still), detector))
        report["detector_floor"] = {
            name: float(statistics[name](floor)) for name in ("yaw_sd", "pitch_sd", "roll_sd", "position_sd")
        }
        print(
            "  the detector's floor (a still head, the blink clip): "
            + ", ".join(f"{k} {v:.4f}" for k, v in report["detector_floor"].items())
        )
    print("  recorded values:")
    for emotion in EMOTIONS:
        row = report["per_emotion"][emotion]
        print(f"  {emotion:8s}" + "".join(f"{row[name]['recorded']:14.4f}" for name in statistics))

    # Emotion recognition.
    labels = np.array([c["emotion"] for c in clips])
    loo = np.array(loo)
    report["recognition"]["leave_one_out"] = {"rate": float(np.mean(loo == train_labels)), "n": len(loo)}
    print(f"\nemotion recognition (classifier trained on {len(train_labels)} corpus recordings, dlib landmarks):")
    print(f"  leave-one-out on those recordings: {100 * np.mean(loo == train_labels):.1f}%")
    for system in SYSTEMS:
        features = np.stack([clip_expression_features(c["systems"][system]["points"]) for c in clips])
        predicted = classifier.predict(features)
        per = {e: float(np.mean(predicted[labels == e] == e)) for e in EMOTIONS}
        confusion = [[int(np.sum((labels == e) & (predicted == f))) for f in EMOTIONS] for e in EMOTIONS]
        rate = float(np.mean(predicted == labels))
        report["recognition"][system] = {"rate": rate, "per_emotion": per, "confusion": confusion}
        print(f"  {system:9s} {100 * rate:5.1f}%  " + " ".join(f"{e[:3]} {100 * per[e]:3.0f}%" for e in EMOTIONS))
        print("    confusion (rows true, columns predicted): " + " ".join(e[:3] for e in EMOTIONS))
        for e, counts in zip(EMOTIONS, confusion, strict=True):
            print(f"    {e:8s}" + " ".join(f"{n:3d}" for n in counts))
    report["seconds"] = time.perf_counter() - started
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=1) + "\n")
    print(f"\n{report['seconds']:.0f} s; figures in {args.json}")


if __name__ == "__main__":
    main()

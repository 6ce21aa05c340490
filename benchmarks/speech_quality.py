"""How the voice's own speech compares with the recordings it learned from (issue 19).

    .venv/bin/python benchmarks/speech_quality.py [--voice var/voices/default] [--corpus var/corpus/default]
        [--unseen 60] [--peers] [--json var/bench/speech_quality.json]

1. On the corpus's held-out sentences, with each recording's own phone durations imposed so that
   frames line up: mel-cepstral distortion (dB, c1-c24 of a warped cepstrum of WORLD's envelope),
   F0 RMSE (cents, frames voiced in both) and V/UV error (%) for (a) WORLD analysis-resynthesis of
   the recording, (b) the CAT model's speech, (c) espeak-ng's waveform with the emotion's prosody
   settings (its own timing, so aligned to the recording by DTW on the mel-cepstra). Every signal,
   the recording included, is measured by the same analysis of its waveform.
2. Interpolation: F0 mean (geometric, Hz), F0 range (s.d. in semitones) and speaking rate (phones
   per second of speech) of happy, sad, happy=0.5 + sad=0.5, angry and angry=1.5, over 10 unseen
   sentences, measured on the generated audio.
3. Intelligibility: pocketsphinx's word error rate on ``--unseen`` sentences that are not in the
   corpus (spread over the emotions), beside the recordings' own on the held-out sentences; with
   ``--peers``, festival's HMM voice (cmu_us_slt_arctic_hts, as it comes) and espeak-ng on the same
   unseen sentences, with their speed.
4. Emotion in the audio alone: a linear classifier on per-clip F0, energy and mel-cepstral
   statistics, trained on the corpus's recordings, recognises the model's speech of the unseen
   sentences.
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


def audio_features(audio, rate):
    """Per-clip statistics for the audio emotion classifier: log-F0 mean, s.d., 10th and 90th
    percentiles and voiced fraction; frame energy (c0) mean and s.d.; mel-cepstral means c1-c12."""
    import numpy as np

    from synthesis.acoustics.measures import measured

    f0, mc = measured(audio, rate)
    voiced = f0 > 0
    lf0 = np.log(f0[voiced]) if voiced.any() else np.zeros(1)
    loud = mc[:, 0] > np.percentile(mc[:, 0], 30)  # speech frames, not the silence around it
    return np.concatenate(
        [
            [lf0.mean(), lf0.std(), np.percentile(lf0, 10), np.percentile(lf0, 90), voiced.mean()],
            [mc[loud, 0].mean(), mc[loud, 0].std()],
            mc[loud, 1:13].mean(0),
        ]
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--unseen", type=int, default=60, help="unseen sentences for the WER and the classifier")
    parser.add_argument("--peers", action="store_true", help="festival's HMM voice and espeak-ng on the same")
    parser.add_argument("--json", type=Path, default=ROOT / "var" / "bench" / "speech_quality.json")
    args = parser.parse_args()

    import numpy as np
    from machine import describe

    from synthesis import EMOTIONS
    from synthesis.acoustics.measures import compare, dtw_path, measured, speech_statistics
    from synthesis.acoustics.world import analyse, synthesise
    from synthesis.actor.expression import prosody_for
    from synthesis.actor.sentences import load_sentences
    from synthesis.corpus import Corpus
    from synthesis.frontend import espeak
    from synthesis.frontend.labels import contexts, is_pause
    from synthesis.hmm.acoustic import generate_speech
    from synthesis.hmm.generation import expand, expression_lambda, phone_frames_from_times, plan_states
    from synthesis.hmm.training import clip_phones
    from synthesis.media import read_wav
    from synthesis.recognition import Recogniser, word_errors
    from synthesis.voice import Synthesizer
    from synthesis.voice_evaluation import EmotionClassifier

    corpus = Corpus.open(args.corpus)
    synthesizer = Synthesizer(args.voice)
    voice = synthesizer.voice
    if voice.speech is None:
        raise SystemExit(f"{args.voice} has no speech streams: train it with --streams av")
    asked = np.union1d(voice.stream.asked_questions(), voice.speech.asked_questions())
    report = {"date": str(datetime.date.today()), "machine": describe(), "voice": str(args.voice)}
    print(f"date: {report['date']}  machine: {report['machine']}")
    print(f"command: python benchmarks/speech_quality.py --voice {args.voice} --corpus {args.corpus}")

    # 1. frame measures on the held-out sentences, the recordings' timing imposed
    held_out = corpus.clips("speech", "test")
    rows = {"vocoder": [], "model": [], "model-no-gv": [], "espeak": []}
    for clip in held_out:
        audio, rate = read_wav(corpus.root / clip["audio"])
        reference = measured(audio, rate)
        rows["vocoder"].append(compare(reference, measured(synthesise(analyse(audio, rate)), 22050)))
        vector = np.eye(len(EMOTIONS))[EMOTIONS.index(clip["emotion"])]
        lam = expression_lambda(vector, voice.stream.weights_)
        timed = clip_phones(corpus, clip)
        frames = phone_frames_from_times(timed, timed[-1].end)
        plan = plan_states(voice.duration, voice.inventory, contexts(timed), frames, lam, asked)
        state_means = {name: expand(stream, plan, lam) for name, stream in voice.speech.streams.items()}
        for system, gv in (("model", True), ("model-no-gv", False)):
            wave = synthesise(generate_speech(voice.speech, state_means, lam, plan.speech(), gv))
            rows[system].append(compare(reference, measured(wave, 22050)))
        spoken = espeak.speak(clip["text"], prosody=prosody_for(vector))
        theirs = measured(spoken.audio, spoken.sample_rate)
        rows["espeak"].append(compare(reference, theirs, dtw_path(reference[1][:, 1:], theirs[1][:, 1:])))
    table = {
        system: {key: float(np.nanmean([r[key] for r in found])) for key in found[0]} for system, found in rows.items()
    }
    report["frames"] = {"clips": len(held_out), **table}
    print(f"\n1. held-out sentences ({len(held_out)}), the recordings' phone durations imposed:")
    print(f"  {'system':14s} {'MCD dB':>7s} {'F0 RMSE cents':>14s} {'V/UV %':>7s}")
    for system, values in table.items():
        print(f"  {system:14s} {values['mcd_db']:7.2f} {values['f0_rmse_cents']:14.0f} {values['vuv_error_pct']:7.1f}")

    used = {c["text"] for c in corpus.index["clips"]}
    unseen = [s for s in load_sentences() if s not in used][: args.unseen]

    # 2. interpolation and extrapolation
    settings = {
        "happy": {"happy": 1.0},
        "sad": {"sad": 1.0},
        "happy=0.5+sad=0.5": {"happy": 0.5, "sad": 0.5},
        "angry": {"angry": 1.0},
        "angry=1.5": {"angry": 1.5},
    }
    measures = {}
    for name, weights in settings.items():
        stats = []
        for text in unseen[:10]:
            result = synthesizer.synthesize(text, weights)
            f0, _ = measured(result.audio, result.sample_rate)
            speech_time = sum(p.end - p.start for p in result.phones if not is_pause(p.name))
            phones = sum(not is_pause(p.name) for p in result.phones)
            stats.append({**speech_statistics(f0), "rate_phones_per_s": phones / speech_time})
        measures[name] = {key: float(np.mean([s[key] for s in stats])) for key in stats[0]}
    report["interpolation"] = measures
    print("\n2. interpolation (10 unseen sentences; measured on the generated audio):")
    print(f"  {'weights':20s} {'F0 mean Hz':>10s} {'F0 range st':>11s} {'phones/s':>8s}")
    for name, values in measures.items():
        print(
            f"  {name:20s} {values['f0_mean_hz']:10.1f} {values['f0_range_st']:11.2f} {values['rate_phones_per_s']:8.2f}"
        )
    checks = {}
    for key in ("f0_mean_hz", "f0_range_st", "rate_phones_per_s"):
        low, high = sorted([measures["happy"][key], measures["sad"][key]])
        checks[f"mix {key} between happy and sad"] = low <= measures["happy=0.5+sad=0.5"][key] <= high
    neutral = {}
    for text in unseen[:10]:
        result = synthesizer.synthesize(text, {"neutral": 1.0})
        f0, _ = measured(result.audio, result.sample_rate)
        speech_time = sum(p.end - p.start for p in result.phones if not is_pause(p.name))
        phones = sum(not is_pause(p.name) for p in result.phones)
        for key, value in {**speech_statistics(f0), "rate_phones_per_s": phones / speech_time}.items():
            neutral.setdefault(key, []).append(value)
    neutral = {key: float(np.mean(values)) for key, values in neutral.items()}
    measures["neutral"] = neutral
    for key in ("f0_mean_hz", "f0_range_st", "rate_phones_per_s"):
        direction = np.sign(measures["angry"][key] - neutral[key])
        checks[f"angry=1.5 {key} beyond angry (away from neutral)"] = bool(
            direction * (measures["angry=1.5"][key] - measures["angry"][key]) > 0
        )
    report["interpolation_checks"] = checks
    print(
        f"  {'neutral':20s} {neutral['f0_mean_hz']:10.1f} {neutral['f0_range_st']:11.2f} {neutral['rate_phones_per_s']:8.2f}"
    )
    for check, ok in checks.items():
        print(f"  {'yes' if ok else 'NO '}  {check}")

    # 3. intelligibility
    recogniser = Recogniser()
    errors = words = 0
    for clip in held_out:
        audio, rate = read_wav(corpus.root / clip["audio"])
        e, n = word_errors(clip["text"], recogniser.transcribe(audio, rate))
        errors, words = errors + e, words + n
    wer = {"recordings (held-out)": errors / words}
    model_features, model_labels = [], []
    errors = words = 0
    spent = spoken_seconds = 0.0
    for k, text in enumerate(unseen):
        emotion = EMOTIONS[k % len(EMOTIONS)]
        t0 = time.perf_counter()
        result = synthesizer.synthesize(text, {emotion: 1.0})
        _ = result.audio
        spent += time.perf_counter() - t0
        spoken_seconds += len(result.audio) / result.sample_rate
        e, n = word_errors(text, recogniser.transcribe(result.audio, result.sample_rate))
        errors, words = errors + e, words + n
        model_features.append(audio_features(result.audio, result.sample_rate))
        model_labels.append(emotion)
    wer["model (unseen), face parameters included"] = errors / words
    speed = {"model (unseen), face parameters included": spent / spoken_seconds}
    if args.peers:
        from synthesis.frontend import festival

        for name, speak in (
            ("festival slt-hts, as it comes (unseen)", festival.speak),
            ("espeak-ng (unseen)", espeak.speak),
        ):
            errors = words = 0
            spent = seconds = 0.0
            for text in unseen:
                t0 = time.perf_counter()
                speech = speak(text)
                spent += time.perf_counter() - t0
                seconds += len(speech.audio) / speech.sample_rate
                e, n = word_errors(text, recogniser.transcribe(speech.audio, speech.sample_rate))
                errors, words = errors + e, words + n
            wer[name] = errors / words
            speed[name] = spent / seconds
    report["wer"], report["seconds_per_second_of_speech"] = wer, speed
    print(
        f"\n3. word error rate of pocketsphinx ({len(unseen)} unseen sentences; {len(held_out)} held-out recordings):"
    )
    for name, rate in wer.items():
        extra = f"  ({speed[name]:.3f} s per second of speech, front end included)" if name in speed else ""
        print(f"  {name:42s} {rate:6.1%}{extra}")

    # 4. emotion in the audio alone
    train_features, train_labels = [], []
    for clip in corpus.clips("speech"):
        audio, rate = read_wav(corpus.root / clip["audio"])
        train_features.append(audio_features(audio, rate))
        train_labels.append(clip["emotion"])
    classifier = EmotionClassifier().fit(np.stack(train_features), np.array(train_labels))
    predicted = classifier.predict(np.stack(model_features))
    labels = np.array(model_labels)
    per_emotion = {e: float(np.mean(predicted[labels == e] == e)) for e in EMOTIONS}
    report["audio_recognition"] = {"all": float(np.mean(predicted == labels)), **per_emotion}
    print(f"\n4. audio emotion recognition of the model's unseen sentences: {np.mean(predicted == labels):.0%}")
    print("  " + ", ".join(f"{e} {v:.0%}" for e, v in per_emotion.items()))
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(report, indent=1))
    print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()

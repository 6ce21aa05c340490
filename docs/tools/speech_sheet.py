"""Draw docs/images/speech-spectrograms.png (issue 19).

    .venv/bin/python docs/tools/speech_sheet.py [--voice var/voices/default] [--corpus var/corpus/default]

One held-out sentence of the default corpus in one emotion, as four spectrograms (0-8 kHz, 5 ms
frames) with the F0 that WORLD's tracker finds in each drawn over them in white: the actor's
recording, its WORLD analysis-resynthesis, the voice's own speech with the recording's phone
durations imposed (so the panels line up), and espeak-ng with the emotion's prosody (its own
timing). Below them, the same sentence from the voice in happy, sad and happy=0.5 + sad=0.5 (its
own timing): their F0 tracks on one axis.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from synthesis import EMOTIONS  # noqa: E402
from synthesis.acoustics.measures import measured  # noqa: E402
from synthesis.acoustics.world import SAMPLE_RATE, analyse, resample, synthesise, to_float  # noqa: E402
from synthesis.actor.expression import prosody_for  # noqa: E402
from synthesis.corpus import Corpus  # noqa: E402
from synthesis.frontend import espeak  # noqa: E402
from synthesis.frontend.labels import contexts  # noqa: E402
from synthesis.hmm.acoustic import generate_speech  # noqa: E402
from synthesis.hmm.generation import expand, expression_lambda, phone_frames_from_times, plan_states  # noqa: E402
from synthesis.hmm.training import clip_phones  # noqa: E402
from synthesis.media import read_wav  # noqa: E402
from synthesis.voice import Synthesizer  # noqa: E402


def spectrogram(audio: np.ndarray, rate: int) -> np.ndarray:
    """Log-magnitude STFT (freq bins up to 8 kHz, frames of 5 ms), 25 ms Hann windows."""
    x = resample(to_float(audio), rate)
    hop, size = SAMPLE_RATE // 200, 512
    window = np.hanning(size)
    frames = [x[i : i + size] * window for i in range(0, len(x) - size, hop)]
    spectrum = np.abs(np.fft.rfft(np.array(frames), axis=1)).T
    top = int(8000 / (SAMPLE_RATE / 2) * spectrum.shape[0])
    return 20 * np.log10(spectrum[:top] + 1e-6)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--emotion", default="happy", choices=EMOTIONS)
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "images" / "speech-spectrograms.png")
    args = parser.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    corpus = Corpus.open(args.corpus)
    synthesizer = Synthesizer(args.voice)
    voice = synthesizer.voice
    clip = next(c for c in corpus.clips("speech", "test") if c["emotion"] == args.emotion)
    recorded, rate = read_wav(corpus.root / clip["audio"])
    vector = np.eye(len(EMOTIONS))[EMOTIONS.index(args.emotion)]
    lam = expression_lambda(vector, voice.stream.weights_)
    timed = clip_phones(corpus, clip)
    asked = np.union1d(voice.stream.asked_questions(), voice.speech.asked_questions())
    plan = plan_states(
        voice.duration, voice.inventory, contexts(timed), phone_frames_from_times(timed, timed[-1].end), lam, asked
    )
    means = {name: expand(stream, plan, lam) for name, stream in voice.speech.streams.items()}
    spoken = espeak.speak(clip["text"], prosody=prosody_for(vector))
    panels = [
        ("recorded (festival's HMM voice, the actor)", recorded, rate),
        ("WORLD analysis-resynthesis", synthesise(analyse(recorded, rate)), SAMPLE_RATE),
        (
            "the voice's own speech, recording's phone durations",
            synthesise(generate_speech(voice.speech, means, lam, plan.speech())),
            SAMPLE_RATE,
        ),
        ("espeak-ng with the emotion's prosody (own timing)", spoken.audio, spoken.sample_rate),
    ]
    figure, axes = plt.subplots(len(panels) + 1, 1, figsize=(10, 2.1 * (len(panels) + 1)), constrained_layout=True)
    longest = max(len(a) / r for _, a, r in panels)
    for axis, (title, audio, audio_rate) in zip(axes, panels, strict=False):
        image = spectrogram(audio, audio_rate)
        seconds = image.shape[1] / 200
        axis.imshow(
            image, origin="lower", aspect="auto", cmap="magma", extent=(0, seconds, 0, 8), vmin=image.max() - 80
        )
        f0, _ = measured(audio, audio_rate)
        t = np.arange(len(f0)) / 200
        axis.plot(t, np.where(f0 > 0, f0 / 1000 * 10, np.nan), color="white", linewidth=1.2)  # F0 x 10 on the kHz axis
        axis.set_xlim(0, longest)
        axis.set_title(title, fontsize=9, loc="left")
        axis.set_ylabel("kHz (F0 x10)", fontsize=8)
    tracks = axes[-1]
    for label, weights, colour in (
        ("happy", {"happy": 1.0}, "tab:orange"),
        ("sad", {"sad": 1.0}, "tab:blue"),
        ("happy=0.5 + sad=0.5", {"happy": 0.5, "sad": 0.5}, "tab:green"),
    ):
        result = synthesizer.synthesize(clip["text"], weights, engine="model")
        f0, _ = measured(result.audio, result.sample_rate)
        tracks.plot(np.arange(len(f0)) / 200, np.where(f0 > 0, f0, np.nan), color=colour, label=label, linewidth=1.2)
    tracks.set_ylabel("F0 Hz", fontsize=8)
    tracks.set_xlabel("seconds")
    tracks.set_xlim(0, longest)
    tracks.legend(fontsize=8, loc="upper right")
    tracks.set_title(f"the voice's own timing and F0 in three expressions: {clip['text']!r}", fontsize=9, loc="left")
    figure.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()

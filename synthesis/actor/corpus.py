"""Record the default actor's corpus into the documented format (docs/corpus-format.md).

The corpus is written into a temporary directory beside ``out`` and renamed when complete, so an
interrupted recording leaves nothing behind under the requested name.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synthesis import EMOTIONS, __version__
from synthesis.actor.render import ActorRenderer, FrameControls
from synthesis.actor.sentences import load_sentences
from synthesis.actor.sessions import ClipScript, blink_script, rotation_script, speech_script
from synthesis.actor.speech import ENGINES
from synthesis.errors import ArgumentError, UsageError
from synthesis.files import check_new_directory, staged_directory
from synthesis.frontend import festival
from synthesis.media import VideoWriter, write_wav

# Frame sides the actor renders: from 64 (room for the features) to 1024 (16 times the default's work
# per frame, for detail the 256-pixel photograph does not have).
MIN_SIZE, MAX_SIZE = 64, 1024

FORMAT = "vtts-corpus"
FORMAT_VERSION = 1
HTK_UNITS = 10_000_000  # HTS label times are in 100 ns
# corpus.json's "speech": which voice spoke the corpus (training reads it to choose say's engine)
SPEECH_ENGINES = {"festival": f"festival {festival.VOICE}", "espeak": "espeak-ng en-us"}


@dataclass(frozen=True)
class CorpusPlan:
    """Which clips to record: (clip id, emotion, sentence, split) for each sentence."""

    sentences: list[tuple[str, str, str, str]]

    @classmethod
    def build(cls, sentences_per_emotion: int, test_fraction: float, sentence_list: list[str]) -> CorpusPlan:
        """Held-out test sentences are the same in every emotion (so a recognition study compares
        like with like); training sentences differ between emotions where the list allows."""
        if sentences_per_emotion < 1:
            raise ArgumentError("sentences_per_emotion", sentences_per_emotion, "must be >= 1")
        if not 0 <= test_fraction < 1:  # NaN fails this too
            raise ArgumentError("test_fraction", test_fraction, "must be in [0, 1)")
        n_test = int(round(sentences_per_emotion * test_fraction))
        if sentences_per_emotion >= 2 and test_fraction > 0:
            n_test = max(n_test, 1)
        n_test = min(n_test, sentences_per_emotion - 1) if sentences_per_emotion > 1 else 0
        n_train = sentences_per_emotion - n_test
        if n_test + n_train > len(sentence_list):
            raise ArgumentError(
                "sentences_per_emotion", sentences_per_emotion, f"exceeds the {len(sentence_list)} shipped sentences"
            )
        test, pool = sentence_list[:n_test], sentence_list[n_test:]
        rows = []
        for e, emotion in enumerate(EMOTIONS):
            for i in range(n_train):
                text = pool[(e * n_train + i) % len(pool)]
                rows.append((f"{emotion}_{i + 1:03d}", emotion, text, "train"))
            for j, text in enumerate(test):
                rows.append((f"{emotion}_test_{j + 1:03d}", emotion, text, "test"))
        return cls(rows)


def write_labels(path: Path, phones: list) -> None:
    """HTS-style mono label file: ``start end phone`` per line, times in 100 ns."""
    lines = [f"{round(s * HTK_UNITS)} {round(e * HTK_UNITS)} {name}" for name, s, e, _ in phones]
    path.write_text("\n".join(lines) + "\n")


def read_labels(path: Path) -> list[tuple[str, float, float]]:
    """Read a mono label file back as (phone, start, end) in seconds."""
    rows = []
    for line in path.read_text().splitlines():
        if line.strip():
            start, end, name = line.split()[:3]
            rows.append((name, int(start) / HTK_UNITS, int(end) / HTK_UNITS))
    return rows


def record_clip(
    renderer: ActorRenderer,
    script: ClipScript,
    directory: Path,
    clip_id: str,
    tick: Callable[[int], None] | None = None,
) -> dict:
    """Render one clip and write its files; returns its ``corpus.json`` entry (paths relative)."""
    clips = directory / "clips"
    audio_path = clips / f"{clip_id}.wav" if script.audio is not None else None
    if audio_path is not None:
        write_wav(audio_path, script.audio, script.sample_rate)
    landmarks = np.zeros((script.n_frames, renderer.identity.n_points, 2), np.float32)
    closure = np.zeros(script.n_frames, np.float32)
    lip_gap = np.zeros(script.n_frames, np.float32)
    with VideoWriter(clips / f"{clip_id}.mp4", (renderer.size, renderer.size), script.fps, audio_path) as video:
        for i in range(script.n_frames):
            controls = FrameControls(script.visemes[i], script.emotion[i], float(script.blink[i]), script.pose[i])
            frame, points = renderer.render(controls)
            video.write(frame)
            landmarks[i] = points
            _, _, face = renderer.controls_to_shape(controls)
            # Closure relative to the same frame with the eyes open, so expression (wide or narrowed
            # eyes) does not count as closing them.
            unblinked = FrameControls(controls.visemes, controls.emotion, 0.0, controls.pose)
            open_aperture = renderer.rig.eye_aperture(renderer.controls_to_shape(unblinked)[2])
            closure[i] = 1 - renderer.rig.eye_aperture(face) / max(open_aperture, 1e-6)
            lip_gap[i] = renderer.rig.lip_gap(face)
            if tick:
                tick(1)
    np.save(clips / f"{clip_id}.landmarks.npy", landmarks)
    truth = {
        "pose": script.pose.astype(np.float32),
        "blink": script.blink.astype(np.float32),
        "eyelid_closure": closure,
        "visemes": script.visemes.astype(np.float32),
        "viseme_names": np.array(["jaw", "round", "spread", "closure", "labiodental"]),
        "emotion": script.emotion.astype(np.float32),
        "emotion_names": np.array(EMOTIONS),
        "lip_gap": lip_gap,
        "pose_names": np.array(["yaw", "pitch", "roll", "dx", "dy"]),
    }
    entry = {
        "id": clip_id,
        "kind": script.kind,
        "emotion": script.emotion_name,
        "text": script.text,
        "split": "train",
        "frames": script.n_frames,
        "video": f"clips/{clip_id}.mp4",
        "audio": f"clips/{clip_id}.wav" if audio_path else None,
        "landmarks": f"clips/{clip_id}.landmarks.npy",
        "labels": None,
        "truth": f"clips/{clip_id}.truth.npz",
    }
    if script.phones:
        write_labels(clips / f"{clip_id}.lab", script.phones)
        entry["labels"] = f"clips/{clip_id}.lab"
        truth["phone_names"] = np.array([p[0] for p in script.phones])
        truth["phone_times"] = np.array([[p[1], p[2]] for p in script.phones], np.float64)
        truth["phone_words"] = np.array([p[3] for p in script.phones], np.int32)
    np.savez(clips / f"{clip_id}.truth.npz", **truth)
    return entry


def record_corpus(
    out: Path,
    *,
    sentences_per_emotion: int,
    seed: int = 0,
    size: int = 256,
    fps: float = 25,
    test_fraction: float = 0.2,
    progress: Callable[[int, int], Callable[[int], None]] | None = None,
    preview: bool = False,
    speech: str = "festival",
) -> dict:
    """Record the default actor's corpus into ``out``.

    Parameters
    ----------
    out : Path
        A directory that does not exist yet, or is empty.
    sentences_per_emotion : int
    seed : int
        From 0 to 2**32 - 1.
        Everything random (head motion, blinks) comes from this seed: one seed, identical files.
    size, fps : frame side in pixels (even, 64-1024) and frame rate (1-120).
    test_fraction : float
        Share of each emotion's sentences held out (the same sentences in every emotion).
    progress : callable, optional
        ``progress(total_frames, n_clips)`` returns a ``tick(n_frames)`` callback.
    speech : {"festival", "espeak"}
        The actor's voice: festival's HMM voice (US English, natural), or espeak-ng's formant
        synthesis (the voice of corpora recorded before festival; needs no system package).

    Returns
    -------
    dict
        The corpus.json content.
    """
    if not (MIN_SIZE <= size <= MAX_SIZE) or size % 2:
        raise ArgumentError("size", size, f"must be an even number from {MIN_SIZE} to {MAX_SIZE}")
    if not 1 <= fps <= 120:  # NaN fails this too
        raise ArgumentError("fps", fps, "must be between 1 and 120")
    if not 0 <= seed < 2**32:
        raise ArgumentError("seed", seed, "must be a whole number from 0 to 4294967295")
    if speech not in ENGINES:
        raise ArgumentError("speech", speech, f"must be one of {', '.join(ENGINES)}")
    if speech == "festival" and not festival.available():
        raise UsageError(f"the actor speaks with festival's voice {festival.VOICE}: {festival.INSTALL_HINT}")
    out = Path(out)
    check_new_directory(out)
    plan = CorpusPlan.build(sentences_per_emotion, test_fraction, load_sentences())
    rng = np.random.default_rng(seed)
    renderer = ActorRenderer(size)
    scripts: list[tuple[str, ClipScript, str]] = [
        ("rotation", rotation_script(fps, size), "train"),
        ("blink", blink_script(fps), "train"),
    ]
    for clip_id, emotion, text, split in plan.sentences:
        weights = np.eye(len(EMOTIONS))[EMOTIONS.index(emotion)]
        scripts.append((clip_id, speech_script(text, weights, fps, size, rng, speech), split))
    with staged_directory(out) as temporary:
        tick = progress(sum(s.n_frames for _, s, _ in scripts), len(scripts)) if progress else None
        (temporary / "clips").mkdir()
        clips = []
        for clip_id, script, split in scripts:
            entry = record_clip(renderer, script, temporary, clip_id, tick)
            entry["split"] = split
            clips.append(entry)
        corpus = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "generator": f"synthesis {__version__} default actor",
            "seed": seed,
            "speech": SPEECH_ENGINES[speech],
            "fps": fps,
            "size": [size, size],
            "emotions": list(EMOTIONS),
            "n_points": renderer.identity.n_points,
            "point_groups": renderer.identity.groups,
            "face_groups": renderer.identity.face_groups,
            "extension_groups": renderer.identity.extension_groups,
            "clips": clips,
        }
        (temporary / "corpus.json").write_text(json.dumps(corpus, indent=1) + "\n")
        if preview:
            from synthesis.actor.preview import contact_sheet

            contact_sheet(renderer, temporary / "preview.png")
    return corpus

"""Factories for study tests: real media clips (ffmpeg-encoded), stimuli, and studies made by specs."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from evalsite.studies.models import Sentence, Stimulus, System
from evalsite.studies.services import stimulus_create, study_create
from evalsite.studies.spec import plan_study
from synthesis.media import VideoWriter, write_wav

CODES = {"completed": "C-DONE", "failed_attention": "C-ATTN", "no_consent": "C-NOCON"}
_serial = itertools.count()


def make_clip(
    path: Path, seconds: float, *, video: bool = True, audio: bool = True, size: int = 64, colour=(90, 120, 200)
) -> Path:
    """A real clip: a coloured square moving over ``seconds`` at 25 fps, with a tone when ``audio``."""
    path = Path(path)
    wav = path.with_suffix(".tone.wav")
    rate = 16000
    t = np.arange(int(seconds * rate)) / rate
    write_wav(wav, (np.sin(2 * np.pi * 440 * t) * 8000).astype(np.int16), rate)
    if not video:
        wav.replace(path)
        return path
    n = max(int(round(seconds * 25)), 1)
    with VideoWriter(path, (size, size), 25, wav if audio else None) as out:
        for i in range(n):
            frame = np.full((size, size, 3), 30, np.uint8)
            x = int(i * (size - 16) / max(n - 1, 1))
            frame[24:40, x : x + 16] = colour
            out.write(frame)
    wav.unlink()
    return path


class ClipLibrary:
    """One encoded clip per (modality, duration), copied into each stimulus (encoding is the slow part)."""

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        self._clips: dict[tuple, Path] = {}

    def clip(self, modality: str, seconds: float) -> Path:
        key = (modality, seconds)
        if key not in self._clips:
            suffix = ".wav" if modality == "audio" else ".mp4"
            path = self.directory / f"{modality}-{seconds:g}{suffix}"
            make_clip(path, seconds, video=modality != "audio", audio=modality != "video")
            self._clips[key] = path
        return self._clips[key]


def add_stimuli(
    library: ClipLibrary,
    *,
    systems: list[str],
    sentences: list[str],
    emotions: list[str],
    modalities: list[str] = ("av",),
    seconds: float = 0.2,
) -> list[Stimulus]:
    """A stimulus for every combination, each a real file in MEDIA_ROOT."""
    out = []
    for slug in systems:
        system, _ = System.objects.get_or_create(slug=slug, defaults={"name": f"System {slug}"})
        for key in sentences:
            sentence, _ = Sentence.objects.get_or_create(key=key, defaults={"text": f"The sentence called {key}."})
            for emotion in emotions:
                for modality in modalities:
                    out.append(
                        stimulus_create(
                            path=library.clip(modality, seconds),
                            system=system,
                            sentence=sentence,
                            emotion=emotion,
                            modality=modality,
                        )
                    )
    return out


def add_trap(library: ClipLibrary, *, system: str, answer: str, modality: str = "av", seconds: float = 0.2) -> Stimulus:
    system_obj, _ = System.objects.get_or_create(slug=system, defaults={"name": system})
    return stimulus_create(
        path=library.clip(modality, seconds),
        system=system_obj,
        sentence=None,
        emotion="",
        modality=modality,
        role=Stimulus.Role.TRAP,
        trap_answer=answer,
    )


def create_study(**spec):
    """A study from a spec (through the same validation as ``manage.py create_study``)."""
    spec.setdefault("slug", f"study-{next(_serial)}")
    spec.setdefault("codes", CODES)
    return study_create(plan=plan_study(spec))

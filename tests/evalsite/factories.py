"""Factories for study tests: real media clips (ffmpeg-encoded), stimuli, and studies made by specs."""

from __future__ import annotations

import datetime as dt
import itertools
from pathlib import Path

import numpy as np

from evalsite.participation import services
from evalsite.studies.models import Sentence, Stimulus, System
from evalsite.studies.normalise import SUFFIX, normalise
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
            raw = self.directory / f"{modality}-{seconds:g}.raw{suffix}"
            make_clip(raw, seconds, video=modality != "audio", audio=modality != "video")
            # Normalised once here, so that each stimulus made from it is a copy (as the site's
            # own syntheses are); the import tests normalise files of their own.
            path = self.directory / f"{modality}-{seconds:g}{SUFFIX[modality]}"
            normalise(raw, path, modality)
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


def bare_stimuli(*, systems, sentences, emotions, modalities=("av",)) -> None:
    """Stimulus rows without files, for analysis tests that never play anything."""
    stimuli = []
    for slug in systems:
        system, _ = System.objects.get_or_create(slug=slug, defaults={"name": slug})
        for key in sentences:
            sentence, _ = Sentence.objects.get_or_create(key=key, defaults={"text": f"Sentence {key}."})
            for emotion in emotions:
                for modality in modalities:
                    stimuli.append(
                        Stimulus(
                            system=system,
                            sentence=sentence,
                            emotion=emotion,
                            modality=modality,
                            duration=2.0,
                            checksum="0" * 64,
                            file=f"stimuli/none-{slug}-{key}-{emotion}-{modality}.mp4",
                        )
                    )
    Stimulus.objects.bulk_create(stimuli)


def record_answers(study, answers_by_item: dict, *, status="completed", seed: int = 0, prefix: str = "r") -> None:
    """Store canonical answers as responses: the k-th answer of every item comes from rater k.

    For preference items the screen order alternates between raters, and the on-screen answer is
    derived from the canonical one, as the participant API would have stored it.
    """
    import datetime as dt

    from evalsite.participation.models import Assignment, Response, Session

    now = dt.datetime(2026, 12, 1, tzinfo=dt.UTC)
    n_raters = max(len(v) for v in answers_by_item.values())
    sessions = Session.objects.bulk_create(
        Session(study=study, participant_id=f"{prefix}{k}", seed=seed + k, status=status, started=now, last_seen=now)
        for k in range(n_raters)
    )
    assignments, canonical = [], []
    positions = [0] * n_raters
    for item_id, answers in answers_by_item.items():
        for k, answer in enumerate(answers):
            assignments.append(
                Assignment(
                    session=sessions[k],
                    item_id=item_id,
                    position=positions[k],
                    swapped=bool(k % 2),
                    served=now,
                    answered=now,
                )
            )
            positions[k] += 1
            canonical.append(answer)
    assignments = Assignment.objects.bulk_create(assignments, batch_size=2000)
    screen = {"first": ("left", "right"), "second": ("right", "left")}
    Response.objects.bulk_create(
        (
            Response.answering(
                a,
                answer=screen[c][int(a.swapped)] if c in screen else c,
                canonical=c,
                response_ms=3000,
                played={},
                created=now,
            )
            for a, c in zip(assignments, canonical, strict=True)
        ),
        batch_size=2000,
    )
    # The rating counters, as the participation services keep them with every answer (a session
    # that failed its attention checks does not count).
    if status != "failed_attention":
        from django.db.models import F

        from evalsite.studies.models import Item

        for item_id, answers in answers_by_item.items():
            swapped = sum(k % 2 for k in range(len(answers)))
            Item.objects.filter(pk=item_id, role="test").update(
                complete_ratings=F("complete_ratings") + len(answers), complete_swapped=F("complete_swapped") + swapped
            )


_T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.UTC)


def take_study(study, participant: str, seed: int, answers: int | None = None, *, now=None):
    """A participant taking a preference study through the participants' own path (services):
    ``answers`` items (all by default) at random, 30 s apart, clips fully played. Returns the session."""
    rng = np.random.default_rng(seed)
    session = services.session_start(
        study=study, participant_id=participant, consent=True, now=now or _T0, seed=seed
    ).session
    clock, given = now or _T0, 0
    while (current := services.current_assignment(session, now=clock)) is not None and given != answers:
        clock += dt.timedelta(seconds=30)
        services.response_record(
            session=session, item=current.item.pk, answer=str(rng.choice(["left", "right", "none"])),
            response_ms=900, played={"left": 9.0, "right": 9.0}, now=clock,
        )  # fmt: skip
        given += 1
    return session


def preference_study_with_checks(library, *, ratings_per_item: int):
    """A preference study (two stimuli per item, swapped orders) with a practice item and a trap
    card: the rows that loaders and exports must tell apart from rated ones."""
    add_stimuli(library, systems=["base", "full"], sentences=["s1", "s2", "s3"], emotions=["happy", "sad"])
    add_stimuli(library, systems=["base", "full"], sentences=["s0"], emotions=["happy"])  # for practice
    add_trap(library, system="cards", answer="angry")
    return create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=["s1", "s2", "s3"],
        emotions=["happy", "sad"],
        ratings_per_item=ratings_per_item,
        items_per_participant=4,
        practice={"first": {"system": "base", "sentence": "s0", "emotion": "happy"},
                  "second": {"system": "full", "sentence": "s0", "emotion": "happy"}},
        traps=[{"first": {"system": "cards", "role": "trap"},
                "second": {"system": "base", "sentence": "s2", "emotion": "sad"}}],
    )  # fmt: skip

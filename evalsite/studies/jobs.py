"""Background synthesis of stimuli: a declared task, run by django-tasks' database worker."""

from __future__ import annotations

import tempfile
from pathlib import Path

from django.db import transaction
from django.utils import timezone
from django_tasks import task

from evalsite.studies.models import Sentence, Stimulus, SynthesisJob, System
from evalsite.studies.services import stimulus_create
from synthesis import EMOTIONS

SUFFIX = {"av": ".mp4", "video": ".mp4", "audio": ".m4a"}
TRAP_SYSTEM = "attention-cards"
BROKEN_SYSTEM = "broken-clips"
# Systems that make attention checks, not stimuli to rate: the sentence action and the item
# generation leave them out.
CHECK_SYSTEMS = (TRAP_SYSTEM, BROKEN_SYSTEM)


def rated_synthesizers():
    """The synthesizer systems whose clips are rated (not the attention checks' systems)."""
    return System.objects.filter(source=System.Source.SYNTHESIZER).exclude(slug__in=CHECK_SYSTEMS)


def validate_job(emotions, modalities, size) -> None:
    for emotion in emotions:
        if emotion not in EMOTIONS:
            raise ValueError(f"emotion {emotion!r} is not one of {', '.join(EMOTIONS)}")
    for modality in modalities:
        if modality not in SUFFIX:
            raise ValueError(f"modality {modality!r} is not one of av, video, audio")
    if not emotions or not modalities:
        raise ValueError("give at least one emotion and one modality")
    if not 32 <= size <= 1024 or size % 2:
        raise ValueError(f"size {size} must be an even number of pixels between 32 and 1024")


def synthesis_job_create(
    *,
    system: System,
    sentences: list[Sentence],
    emotions: list[str],
    modalities: list[str],
    size: int = 256,
    trap_answers: list[str] = (),
    enqueue: bool = True,
) -> SynthesisJob:
    """Record a job and queue it for the worker once the transaction commits (``enqueue=False``:
    the caller runs it itself). ``trap_answers``: trapping cards to make too, in ``modalities``,
    spoken with ``system``'s voice."""
    if system.source != System.Source.SYNTHESIZER:
        raise ValueError(f"system {system.slug!r} is not a synthesizer system")
    if not sentences and not trap_answers:
        raise ValueError("give at least one sentence")
    validate_job(emotions or ["neutral"], modalities, size)
    if unknown := [a for a in trap_answers if a not in card_answers()]:
        raise ValueError(
            f"a trapping card asks for an answer of a task kind ({', '.join(card_answers())}), not {unknown[0]!r}"
        )
    with transaction.atomic():
        job = SynthesisJob.objects.create(
            system=system,
            emotions=list(emotions),
            modalities=list(modalities),
            trap_answers=list(trap_answers),
            size=size,
            total=job_total(len(sentences), emotions, modalities, trap_answers),
        )
        job.sentences.set(sentences)
        if enqueue:
            transaction.on_commit(lambda: run_synthesis_job.enqueue(job.pk))
    return job


def card_answers() -> list[str]:
    """What a trapping card can ask for: any task kind's canonical answers."""
    from evalsite.tasks import KINDS

    return list(dict.fromkeys(a for kind in KINDS.values() for a in kind.all_canonical_answers()))


def job_total(n_sentences: int, emotions, modalities, trap_answers) -> int:
    """How many clips a job makes: every sentence in every emotion and modality, and each card
    in each modality."""
    return (n_sentences * len(emotions) + len(trap_answers)) * len(modalities)


def voice_for(system: System):
    """The system's voice directory, or the embedded default voice (built on first use)."""
    if system.voice:
        return Path(system.voice)
    from synthesis.defaults import ensure_default_voice

    return ensure_default_voice()


def stimulus_exists(*, system: System, sentence: Sentence, emotion: str, modality: str) -> bool:
    return Stimulus.objects.filter(
        system=system, sentence=sentence, emotion=emotion, modality=modality, role=Stimulus.Role.TEST
    ).exists()


def stimuli_synthesize(
    *, synthesizer, system: System, sentence: Sentence, emotion: str, modalities, size: int, scratch: Path
) -> list[Stimulus]:
    """Store ``sentence`` in ``emotion`` in each of ``modalities`` that has no stimulus yet,
    synthesizing it once for all of them."""
    from synthesis.output import write_synthesis

    missing = [
        m for m in modalities if not stimulus_exists(system=system, sentence=sentence, emotion=emotion, modality=m)
    ]
    if not missing:
        return []
    # The front end's timing is the recordings' (the default actor's corpus was spoken with it), so
    # every system's clip of a sentence lasts as long as its recording: none is told by its length.
    result = synthesizer.synthesize(sentence.text, {emotion: 1.0}, durations="front-end", size=size)
    made = []
    for modality in missing:
        path = Path(scratch) / f"clip{SUFFIX[modality]}"
        write_synthesis(result, path, modality)
        made.append(stimulus_create(path=path, system=system, sentence=sentence, emotion=emotion, modality=modality))
    return made


def synthesis_job_run(job: SynthesisJob, progress=None) -> SynthesisJob:
    """Render every (sentence, emotion, modality) of the job that has no stimulus yet."""
    from synthesis.voice import Synthesizer

    job.status, job.done, job.message = SynthesisJob.Status.RUNNING, 0, ""
    job.save(update_fields=["status", "done", "message"])
    try:
        synthesizer = Synthesizer(voice_for(job.system))
        with tempfile.TemporaryDirectory() as scratch:
            for sentence in job.sentences.order_by("key"):
                for emotion in job.emotions:
                    stimuli_synthesize(
                        synthesizer=synthesizer,
                        system=job.system,
                        sentence=sentence,
                        emotion=emotion,
                        modalities=job.modalities,
                        size=job.size,
                        scratch=Path(scratch),
                    )
                    job.done += len(job.modalities)
                    job.save(update_fields=["done"])
                    if progress is not None:
                        progress.update(len(job.modalities))
        for answer in job.trap_answers:
            missing = [m for m in job.modalities if not trap_exists(answer, m)]
            if missing:
                trap_stimuli_create(answers=[answer], modalities=missing, size=job.size, voice=voice_for(job.system))
            job.done += len(job.modalities)
            job.save(update_fields=["done"])
            if progress is not None:
                progress.update(len(job.modalities))
        job.status = SynthesisJob.Status.DONE
    except Exception as error:  # the job records why it stopped; the worker carries on
        job.status, job.message = SynthesisJob.Status.FAILED, f"{type(error).__name__}: {error}"
    job.finished = timezone.now()
    job.save(update_fields=["status", "message", "finished"])
    return job


CARRIER_TEXT = "Please look at the screen now, and listen to this short sentence until it ends."


def trap_card_lines(answer: str) -> tuple[list[str], str]:
    """What a trapping card shows, and what an audio-only card says, for a canonical ``answer``
    (preference traps use "first": the card sits in the video to choose)."""
    if answer == "first":
        return ["Attention check:", "choose THIS video"], "This is an attention check. Choose this recording."
    shown = answer.capitalize() if answer in EMOTIONS else answer
    return ["Attention check:", f"please answer {shown}"], f"This is an attention check. Please answer {shown}."


def trap_exists(answer: str, modality: str) -> bool:
    return Stimulus.objects.filter(role=Stimulus.Role.TRAP, trap_answer=answer, modality=modality).exists()


def trap_stimuli_create(*, answers: list[str], modalities: list[str], size: int = 256, voice=None) -> list[Stimulus]:
    """Trapping-card stimuli (system "attention-cards") for each answer and modality."""
    from synthesis.cards import with_card
    from synthesis.output import write_synthesis
    from synthesis.voice import Synthesizer

    validate_job(["neutral"], modalities, size)
    system, _ = System.objects.get_or_create(
        slug=TRAP_SYSTEM, defaults={"name": "Attention-check cards", "source": System.Source.SYNTHESIZER}
    )
    synthesizer = Synthesizer(voice or voice_for(system))
    carrier = synthesizer.synthesize(CARRIER_TEXT, {"neutral": 1.0}, size=size)
    out = []
    with tempfile.TemporaryDirectory() as scratch:
        for answer in answers:
            lines, spoken = trap_card_lines(answer)
            for modality in modalities:
                path = Path(scratch) / f"trap{SUFFIX[modality]}"
                if modality == "audio":
                    write_synthesis(synthesizer.synthesize(spoken, {"neutral": 1.0}, size=size), path, "audio")
                else:
                    write_synthesis(with_card(carrier, lines), path, modality)
                out.append(
                    stimulus_create(
                        path=path,
                        system=system,
                        sentence=None,
                        modality=modality,
                        role=Stimulus.Role.TRAP,
                        trap_answer=answer,
                    )
                )
    return out


def broken_stimuli_create(
    *, sentences: list[Sentence], emotions: list[str], modalities: list[str], size: int = 256, voice=None
) -> list[Stimulus]:
    """Deliberately broken clips (system "broken-clips", role "broken") for gold items: a gold
    pair of original footage against one of these has an obvious right answer."""
    from synthesis.cards import broken
    from synthesis.output import write_synthesis
    from synthesis.voice import Synthesizer

    validate_job(emotions, modalities, size)
    system, _ = System.objects.get_or_create(
        slug=BROKEN_SYSTEM, defaults={"name": "Deliberately broken clips", "source": System.Source.SYNTHESIZER}
    )
    synthesizer = Synthesizer(voice or voice_for(system))
    out = []
    with tempfile.TemporaryDirectory() as scratch:
        for sentence in sentences:
            for emotion in emotions:
                result = broken(synthesizer.synthesize(sentence.text, {emotion: 1.0}, durations="front-end", size=size))
                for modality in modalities:
                    path = Path(scratch) / f"broken{SUFFIX[modality]}"
                    write_synthesis(result, path, modality)
                    out.append(
                        stimulus_create(
                            path=path,
                            system=system,
                            sentence=sentence,
                            emotion=emotion,
                            modality=modality,
                            role=Stimulus.Role.BROKEN,
                        )
                    )
    return out


@task()
def run_synthesis_job(job_id: int) -> str:
    job = synthesis_job_run(SynthesisJob.objects.get(pk=job_id))
    return job.status

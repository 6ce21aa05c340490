"""Writes for studies and stimuli: add a stimulus file, create a study from a validated spec."""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path

from django.conf import settings
from django.db import transaction

from evalsite.studies.models import Item, Sentence, Stimulus, Study, System
from evalsite.studies.normalise import SUFFIX, normalise, read_normalised
from evalsite.studies.spec import StudyPlan

MEDIA_SUFFIXES = {".mp4", ".m4a", ".wav", ".webm", ".mp3", ".ogg"}


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def system_get_or_create(*, slug: str, name: str = "", source: str = System.Source.EXTERNAL) -> System:
    system, _ = System.objects.get_or_create(slug=slug, defaults={"name": name or slug, "source": source})
    return system


def sentence_get_or_create(*, key: str, text: str) -> Sentence:
    sentence, created = Sentence.objects.get_or_create(key=key, defaults={"text": text})
    if not created and text and sentence.text != text:
        raise ValueError(f"sentence {key!r} exists with a different text: {sentence.text!r}")
    return sentence


def stimulus_create(
    *,
    path: Path,
    system: System,
    sentence: Sentence | None,
    emotion: str = "",
    modality: str = Stimulus.Modality.AUDIOVISUAL,
    role: str = Stimulus.Role.TEST,
    trap_answer: str = "",
) -> Stimulus:
    """Store a media file under an opaque name, re-encoded as its modality's one format, and record it.

    The file is normalised first (``normalise``: one container and codec per modality, metadata
    stripped, size a function of duration), so a file ffmpeg cannot read, or one whose streams
    contradict ``modality``, is refused before anything is stored. A file normalise wrote
    already (the site's own syntheses, a re-import) is stored as it is.
    """
    path = given = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MEDIA_SUFFIXES:
        raise ValueError(
            f"{path}: {suffix or 'no suffix'} is not a media type the site serves ({', '.join(sorted(MEDIA_SUFFIXES))})"
        )
    with tempfile.TemporaryDirectory(prefix="vtts-stimulus-") as scratch:
        facts = read_normalised(path)
        if facts is None:
            normalised = Path(scratch) / f"normalised{SUFFIX[modality]}"
            facts = normalise(path, normalised, modality)
            path = normalised
        stimulus = Stimulus(
            system=system,
            sentence=sentence,
            emotion=emotion,
            modality=modality,
            role=role,
            trap_answer=trap_answer,
            duration=facts.duration,
            width=facts.size[0] if facts.size else None,
            height=facts.size[1] if facts.size else None,
            checksum=sha256_of(path),
        )
        name = f"stimuli/{stimulus.public_id}{SUFFIX[modality]}"
        target = Path(settings.MEDIA_ROOT) / name
        _copy_whole(path, target, given.name)
    stimulus.file.name = name
    try:
        stimulus.save()
    except Exception:
        target.unlink(missing_ok=True)
        raise
    return stimulus


def _copy_whole(path: Path, target: Path, shown: str) -> None:
    """Copy ``path`` to ``target`` through a temporary name and a rename, so a full disk never
    leaves a truncated stimulus. Raises ``OSError`` naming the file and the directory (a full
    disk, a read-only or missing media directory), having left nothing behind; ``shown`` is
    the name the user knows the file by."""
    staged = None
    with open(path, "rb") as source:  # (a source that cannot be read is its own error)
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=target.parent, prefix=".incoming.", delete=False) as staged:
                shutil.copyfileobj(source, staged)
                staged.flush()
                os.fsync(staged.fileno())
            Path(staged.name).replace(target)
        except OSError as error:
            if staged is not None:
                Path(staged.name).unlink(missing_ok=True)
            raise OSError(error.errno, f"cannot store {shown} in {target.parent}: {error.strerror}") from None


@transaction.atomic
def study_create(*, plan: StudyPlan) -> Study:
    """Create the study and its items from a validated plan (see ``spec.plan_study``)."""
    study = Study.objects.create(**plan.study_fields)
    Item.objects.bulk_create(Item(study=study, **fields) for fields in plan.items)
    return study


@transaction.atomic
def study_copy(study: Study, *, purpose: Study.CopyPurpose) -> Study:
    """A copy of ``study`` and its items under a new slug, closed to participants and linked to
    ``study`` (``dry_run_of``), so that the admin lists it apart and no real answer lands in it.

    ``purpose``: "dry run" (the design page's simulated raters) or "try" (a staff member taking
    the study as a participant would). A try copy sends its participant to no platform: it has
    no completion address, and ends on the completion code.
    """
    label = purpose.replace(" ", "-")
    n = Study.objects.filter(slug__startswith=f"{study.slug}-{label}-").count() + 1
    copy = Study.objects.get(pk=study.pk)
    copy.pk = None
    copy.slug, copy.title = f"{study.slug}-{label}-{n}", f"[{purpose} {n}] {study.title}"
    copy.is_open, copy.dry_run_of, copy.copy_purpose = False, study, purpose
    copy.stopped_at, copy.stopped_reason, copy.settled_items = None, "", []
    if purpose == Study.CopyPurpose.TRY:
        copy.platform, copy.completion_url = Study.Platform.GENERIC, ""
    copy.save()
    items = list(Item.objects.filter(study=study))
    for item in items:
        item.pk, item.study, item.complete_ratings, item.complete_swapped = None, copy, 0, 0
    Item.objects.bulk_create(items)
    return copy

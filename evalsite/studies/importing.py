"""Importing other systems' files from a CSV manifest, optionally rescaled to a common face height.

The paper scaled every system's samples so that the face was about 200 px high before showing
them side by side; OpenCV's bundled frontal-face detector measures the face here.
"""

from __future__ import annotations

import csv
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from django.core.exceptions import ValidationError
from django.db import transaction

from evalsite.studies.models import Sentence, Stimulus, System
from evalsite.studies.services import MEDIA_SUFFIXES, sentence_get_or_create, stimulus_create
from synthesis import EMOTIONS

COLUMNS = ("file", "system", "sentence", "text", "emotion", "modality")
REQUIRED = ("file", "system", "modality")


@dataclass
class ManifestRow:
    line: int
    path: Path
    system: str
    sentence: str
    text: str
    emotion: str
    modality: str


def read_manifest(path: Path) -> list[ManifestRow]:
    """Every row checked before anything is imported; ``ValueError`` lists each bad row by line.

    The checks: a file of a served media type exists; system and sentence are slugs within their
    model fields (no markup, no slashes); emotion and modality are known; a new sentence has its
    text on its first row (later rows may leave it out, and may not contradict it); and no
    system/sentence/emotion/modality appears twice, in the manifest or among stored stimuli.
    """
    path = Path(path)
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.DictReader(handle)
        header = reader.fieldnames or []
        if missing := [c for c in REQUIRED if c not in header]:
            raise ValueError(f"{path}: the header lacks {', '.join(missing)} (columns: {', '.join(COLUMNS)})")
        rows, problems = [], []
        texts = dict(Sentence.objects.values_list("key", "text"))
        first_line: dict[tuple, int] = {}
        for line, record in enumerate(reader, start=2):
            clean = dict.fromkeys(COLUMNS, "") | {k: (v or "").strip() for k, v in record.items() if k}
            row = ManifestRow(line, path.parent / clean["file"], *(clean[c] for c in COLUMNS[1:]))
            problems += [f"line {line}: {problem}" for problem in _row_problems(row, clean["file"], texts)]
            key = (row.system, row.sentence, row.emotion, row.modality)
            if key in first_line:
                earlier = first_line[key]
                problems.append(f"line {line}: the same system, sentence, emotion and modality as line {earlier}")
            first_line.setdefault(key, line)
            rows.append(row)
    problems += _stored_already(rows)
    if problems:
        raise ValueError("; ".join(problems))
    if not rows:
        raise ValueError(f"{path}: the manifest has no rows")
    return rows


def _row_problems(row: ManifestRow, file: str, texts: dict[str, str]) -> list[str]:
    """What is wrong with one row; ``texts`` (sentence key -> text) learns the new sentences."""
    problems = []
    if not file or not row.path.is_file():
        problems.append(f"no file {file!r}")
    elif row.path.suffix.lower() not in MEDIA_SUFFIXES:
        problems.append(f"{row.path.name} is not a media type the site serves")
    for name, value, field in (
        ("system", row.system, System._meta.get_field("slug")),
        ("sentence", row.sentence, Sentence._meta.get_field("key")),
    ):
        if not value:
            if name == "system":
                problems.append("no system")
            continue
        try:
            field.clean(value, None)
        except ValidationError:
            problems.append(
                f"{name} {value[:60]!r} must be at most {field.max_length} letters, digits, '-' and '_' "
                "(no spaces, markup or slashes)"
            )
    if row.emotion and row.emotion not in EMOTIONS:
        problems.append(f"emotion {row.emotion!r} is not one of {', '.join(EMOTIONS)}")
    if row.modality not in Stimulus.Modality.values:
        problems.append(f"modality {row.modality!r} is not av, video or audio")
    if row.sentence:
        known = texts.get(row.sentence)
        if known is None and not row.text:
            problems.append(f"sentence {row.sentence!r} is new: give its text (on its first row)")
        elif known is not None and row.text and row.text != known:
            problems.append(f"sentence {row.sentence!r} has the text {known!r} already, not {row.text!r}")
        elif known is None:
            texts[row.sentence] = row.text
    return problems


def _stored_already(rows: list[ManifestRow]) -> list[str]:
    """Rows whose system/sentence/emotion/modality has a stored test stimulus already."""
    systems = {row.system for row in rows}
    stored = set(
        Stimulus.objects.filter(system__slug__in=systems, role=Stimulus.Role.TEST).values_list(
            "system__slug", "sentence__key", "emotion", "modality"
        )
    )
    return [
        f"line {row.line}: system {row.system!r} has a stimulus for this sentence, emotion and modality already"
        for row in rows
        if (row.system, row.sentence or None, row.emotion, row.modality) in stored
    ]


def face_height(path: Path, samples: int = 8) -> float | None:
    """Median height in pixels of the largest frontal face over a few frames; None if none is found."""
    import cv2
    import imageio_ffmpeg

    detector = cv2.CascadeClassifier(str(Path(cv2.data.haarcascades) / "haarcascade_frontalface_default.xml"))
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    width, height = meta["size"]
    heights = []
    for i, raw in enumerate(reader):
        if i % 5:
            continue
        frame = np.frombuffer(raw, np.uint8).reshape(height, width, 3)
        gray = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
        faces = detector.detectMultiScale(gray, scaleFactor=1.1, minNeighbors=5, minSize=(24, 24))
        if len(faces):
            heights.append(max(faces, key=lambda f: f[2] * f[3])[3])
        if len(heights) >= samples:
            break
    reader.close()
    return float(np.median(heights)) if heights else None


def rescale_video(source: Path, target: Path, factor: float) -> None:
    """Scale a video by ``factor`` (even dimensions), re-encoding H.264 and copying the audio."""
    import imageio_ffmpeg

    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error", "-y", "-i", str(source),
            "-vf", f"scale=trunc(iw*{factor:.6f}/2)*2:trunc(ih*{factor:.6f}/2)*2",
            "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "18", "-preset", "veryfast",
            "-c:a", "copy", "-movflags", "+faststart", str(target),
        ],
        check=True,
        capture_output=True,
    )  # fmt: skip


def stimuli_import(*, rows: list[ManifestRow], face_px: int | None = None, progress=None) -> list[Stimulus]:
    """Import every row in one transaction; with ``face_px``, videos are first scaled so that the
    detected face is about that many pixels high (a video with no detectable face is refused)."""
    created: list[Stimulus] = []
    try:
        with tempfile.TemporaryDirectory() as scratch, transaction.atomic():
            for row in rows:
                created.append(_import_row(row, face_px, Path(scratch)))
                if progress is not None:
                    progress.update(1)
    except Exception:
        # The rows are rolled back; so are the files already copied into the media store.
        for stimulus in created:
            Path(stimulus.file.path).unlink(missing_ok=True)
        raise
    return created


def _import_row(row: ManifestRow, face_px: int | None, scratch: Path) -> Stimulus:
    path = row.path
    if face_px and row.modality != Stimulus.Modality.AUDIO:
        measured = face_height(path)
        if measured is None:
            raise ValueError(f"line {row.line}: no face found in {path.name}, so it cannot be scaled")
        path = scratch / f"scaled-{row.line}.mp4"
        rescale_video(row.path, path, face_px / measured)
    system, _ = System.objects.get_or_create(slug=row.system, defaults={"name": row.system})
    sentence = sentence_get_or_create(key=row.sentence, text=row.text) if row.sentence else None
    try:
        return stimulus_create(path=path, system=system, sentence=sentence, emotion=row.emotion, modality=row.modality)
    except ValueError as error:
        raise ValueError(f"line {row.line}: {error}") from None

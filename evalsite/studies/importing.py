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
    """Every row checked before anything is imported; ``ValueError`` lists each bad row by line."""
    path = Path(path)
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.DictReader(handle)
        header = reader.fieldnames or []
        if missing := [c for c in REQUIRED if c not in header]:
            raise ValueError(f"{path}: the header lacks {', '.join(missing)} (columns: {', '.join(COLUMNS)})")
        rows, problems = [], []
        for line, record in enumerate(reader, start=2):
            clean = dict.fromkeys(COLUMNS, "") | {k: (v or "").strip() for k, v in record.items() if k}
            file = path.parent / clean["file"]
            if not clean["file"] or not file.is_file():
                problems.append(f"line {line}: no file {clean['file']!r}")
            elif file.suffix.lower() not in MEDIA_SUFFIXES:
                problems.append(f"line {line}: {file.name} is not a media type the site serves")
            if not clean["system"]:
                problems.append(f"line {line}: no system")
            if clean["emotion"] and clean["emotion"] not in EMOTIONS:
                problems.append(f"line {line}: emotion {clean['emotion']!r} is not one of {', '.join(EMOTIONS)}")
            if clean["modality"] not in Stimulus.Modality.values:
                problems.append(f"line {line}: modality {clean['modality']!r} is not av, video or audio")
            new_sentence = clean["sentence"] and not Sentence.objects.filter(key=clean["sentence"]).exists()
            if new_sentence and not clean["text"]:
                problems.append(f"line {line}: sentence {clean['sentence']!r} is new: give its text")
            rows.append(
                ManifestRow(
                    line,
                    file,
                    clean["system"],
                    clean["sentence"],
                    clean["text"],
                    clean["emotion"],
                    clean["modality"],
                )
            )
    if problems:
        raise ValueError("; ".join(problems))
    if not rows:
        raise ValueError(f"{path}: the manifest has no rows")
    return rows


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

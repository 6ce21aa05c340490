"""A folder of recordings into a corpus in one command (``import-corpus``): each clip found by its
layout is tracked, aligned and added as ``import-recording`` adds one; an interrupted import
resumes where it stopped (a clip already in the corpus, by its source, is skipped).

Layouts (docs/corpus-format.md, "Importing a folder"):

``plain``    ``clips.csv`` in the folder: ``video``, ``transcript``, ``emotion``, ``kind`` and
             optionally ``audio`` and ``split``; paths relative to the folder.
``ravdess``  RAVDESS file names ``MM-VV-EE-II-SS-RR-AA.mp4`` (modality 01: audio-video; statements
             01 "Kids are talking by the door", 02 "Dogs are sitting by the door").
``crema-d``  CREMA-D file names ``AAAA_SSS_EEE_LL.flv`` (twelve sentence codes; audio-video files).
``mead``     MEAD's ``<actor>/video/front/<emotion>/level_<n>/<nnn>.mp4``, with the sentences in a
             ``transcripts.csv`` (``emotion``, ``number``, ``transcript``) the user provides: MEAD's
             sentence list is not part of its video release.

The corpora's emotions are mapped onto the six here; the others are left out (and counted).
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from synthesis import EMOTIONS
from synthesis.errors import UsageError

LAYOUTS = ("plain", "ravdess", "crema-d", "mead")
KINDS = ("speech", "rotation", "blink")

# Each corpus's emotion codes -> the six here, None for those left out (RAVDESS 07-08: disgust,
# surprised). RAVDESS's "calm" is the nearest to tender (low arousal, positive); no corpus has
# tender itself.
RAVDESS_EMOTIONS = {
    "01": "neutral",
    "02": "tender",
    "03": "happy",
    "04": "sad",
    "05": "angry",
    "06": "afraid",
    "07": None,
    "08": None,
}  # fmt: skip  (disgust, surprised)
RAVDESS_STATEMENTS = {"01": "Kids are talking by the door.", "02": "Dogs are sitting by the door."}
CREMA_EMOTIONS = {"NEU": "neutral", "HAP": "happy", "SAD": "sad", "ANG": "angry", "FEA": "afraid", "DIS": None}
CREMA_SENTENCES = {
    "IEO": "It's eleven o'clock.", "TIE": "That is exactly what happened.", "IOM": "I'm on my way to the meeting.",
    "IWW": "I wonder what this is about.", "TAI": "The airplane is almost full.",
    "MTI": "Maybe tomorrow it will be cold.", "IWL": "I would like a new alarm clock.",
    "ITH": "I think I have a doctor's appointment.", "DFA": "Don't forget a jacket.",
    "ITS": "I think I've seen this before.", "TSI": "The surface is slick.",
    "WSI": "We'll stop in a couple of minutes.",
}  # fmt: skip
MEAD_EMOTIONS = {"neutral": "neutral", "happy": "happy", "sad": "sad", "angry": "angry", "fear": "afraid",
                 "contempt": None, "disgusted": None, "surprised": None}  # fmt: skip


@dataclass(frozen=True)
class ClipSource:
    """One recording to import: where it is, what is said, how it is meant."""

    video: Path
    transcript: str
    emotion: str
    kind: str = "speech"
    split: str = "train"
    audio: Path | None = None
    source: str = ""  # the path relative to the folder: the clip's name in the corpus's entries


def find_clips(folder: Path, layout: str) -> tuple[list[ClipSource], dict[str, int]]:
    """The folder's clips in ``layout`` and how many were left out, by reason.

    Raises ``UsageError`` naming the file and what is wrong: an unknown layout, a missing or
    malformed ``clips.csv``, a listed file that does not exist, an unknown emotion or kind.
    """
    folder = Path(folder)
    if layout not in LAYOUTS:
        raise UsageError(f"--layout {layout!r} is not one of {', '.join(LAYOUTS)}")
    if not folder.is_dir():
        raise UsageError(f"{folder} is not a folder")
    skipped: dict[str, int] = {}
    finder = {"plain": _plain, "ravdess": _ravdess, "crema-d": _crema, "mead": _mead}[layout]
    clips = list(finder(folder, skipped))
    if not clips:
        raise UsageError(f"no clips of the {layout} layout found in {folder}")
    for clip in clips:
        for path in (clip.video, clip.audio):
            if path is not None and not path.is_file():
                raise UsageError(f"{path} is listed but does not exist")
    return clips, skipped


def _plain(folder: Path, skipped: dict) -> Iterator[ClipSource]:
    listing = folder / "clips.csv"
    if not listing.is_file():
        raise UsageError(f"{listing} does not exist: the plain layout lists its clips there (docs/corpus-format.md)")
    with open(listing, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    header = set(rows[0]) if rows else set()
    missing = sorted({"video", "transcript", "emotion", "kind"} - header)
    if missing:
        raise UsageError(f"{listing} has no {', '.join(missing)} column: give video, transcript, emotion, kind")
    for line, row in enumerate(rows, start=2):
        emotion, kind = row["emotion"].strip() or "neutral", row["kind"].strip() or "speech"
        if kind not in KINDS:
            raise UsageError(f"{listing} line {line}: kind {kind!r} is not one of {', '.join(KINDS)}")
        if emotion not in EMOTIONS:
            raise UsageError(f"{listing} line {line}: emotion {emotion!r} is not one of {', '.join(EMOTIONS)}")
        audio = (row.get("audio") or "").strip()
        yield ClipSource(
            folder / row["video"].strip(),
            row["transcript"].strip(),
            emotion,
            kind,
            (row.get("split") or "train").strip() or "train",
            folder / audio if audio else None,
            row["video"].strip(),
        )


def _ravdess(folder: Path, skipped: dict) -> Iterator[ClipSource]:
    pattern = re.compile(r"^(\d\d)-(\d\d)-(\d\d)-(\d\d)-(\d\d)-(\d\d)-(\d\d)\.mp4$")
    for path in sorted(folder.rglob("*.mp4")):
        match = pattern.match(path.name)
        if match is None:
            _count(skipped, "not a RAVDESS file name")
            continue
        modality, channel, emotion, _, statement, _, _ = match.groups()
        if modality != "01" or channel != "01":
            _count(skipped, "not an audio-video speech file (modality 01, vocal channel 01)")
            continue
        if RAVDESS_EMOTIONS.get(emotion) is None or statement not in RAVDESS_STATEMENTS:
            _count(skipped, "an emotion left out (disgust, surprised)")
            continue
        yield ClipSource(path, RAVDESS_STATEMENTS[statement], RAVDESS_EMOTIONS[emotion], source=_rel(path, folder))


def _crema(folder: Path, skipped: dict) -> Iterator[ClipSource]:
    pattern = re.compile(r"^(\d{4})_([A-Z]{3})_([A-Z]{3})_([A-Z]{2})\.(flv|mp4)$")
    for path in sorted(p for p in folder.rglob("*") if p.suffix in (".flv", ".mp4")):
        match = pattern.match(path.name)
        if match is None:
            _count(skipped, "not a CREMA-D file name")
            continue
        _, sentence, emotion, _, _ = match.groups()
        if CREMA_EMOTIONS.get(emotion) is None or sentence not in CREMA_SENTENCES:
            _count(skipped, "an emotion left out (disgust)")
            continue
        yield ClipSource(path, CREMA_SENTENCES[sentence], CREMA_EMOTIONS[emotion], source=_rel(path, folder))


def _mead(folder: Path, skipped: dict) -> Iterator[ClipSource]:
    listing = folder / "transcripts.csv"
    if not listing.is_file():
        raise UsageError(
            f"{listing} does not exist: MEAD's videos come without their sentences; list them as emotion, number, "
            "transcript (docs/corpus-format.md)"
        )
    with open(listing, newline="", encoding="utf-8") as handle:
        texts = {(r["emotion"].strip(), int(r["number"])): r["transcript"].strip() for r in csv.DictReader(handle)}
    for path in sorted(folder.rglob("video/front/*/level_*/*.mp4")):
        emotion = path.parent.parent.name
        if MEAD_EMOTIONS.get(emotion) is None:
            _count(skipped, "an emotion left out (contempt, disgusted, surprised)")
            continue
        text = texts.get((emotion, int(path.stem))) if path.stem.isdigit() else None
        if text is None:
            _count(skipped, "no transcript in transcripts.csv")
            continue
        yield ClipSource(path, text, MEAD_EMOTIONS[emotion], source=_rel(path, folder))


def _rel(path: Path, folder: Path) -> str:
    return str(path.relative_to(folder))


def _count(skipped: dict, reason: str) -> None:
    skipped[reason] = skipped.get(reason, 0) + 1


def import_folder(folder: Path, corpus_dir: Path, layout: str, *, aligner: str = "pocketsphinx", progress=None) -> dict:
    """Import every clip of ``folder`` into ``corpus_dir``; returns counts (imported, already
    there, left out by reason). ``progress``: a ``Progress`` told the number of clips and each one."""
    from synthesis.importing import import_recording, imported_sources
    from synthesis.media import video_info

    clips, skipped = find_clips(folder, layout)
    done = imported_sources(corpus_dir)
    todo = [clip for clip in clips if clip.source not in done]
    # Every file is opened before the first is imported: a broken one found an hour in would
    # leave a half-imported folder to sort out.
    for clip in todo:
        try:
            video_info(clip.video)
        except ValueError as error:
            raise UsageError(f"{error}: give a video file that ffmpeg can read, or leave it out") from error
    if progress is not None:
        progress.start(len(todo))
    for clip in todo:
        import_recording(
            clip.video,
            None,
            corpus_dir,
            transcript=clip.transcript if clip.kind == "speech" else "",
            emotion=clip.emotion if clip.kind == "speech" else "neutral",
            kind=clip.kind,
            split=clip.split,
            aligner=aligner,
            audio=clip.audio,
            source=clip.source,
        )
        if progress is not None:
            progress.tick(1)
    return {"imported": len(todo), "already there": len(clips) - len(todo), "left out": skipped}

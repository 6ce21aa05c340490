"""Importing a user's recording into a corpus (docs/corpus-format.md).

A video with a few hand-labelled frames and its transcript becomes one clip: every frame tracked
with a person-specific AAM, the video re-encoded in the corpus's format with the audio muxed in,
a WAV of exactly the video's length, and phone timings found by aligning espeak-ng's speech of
the transcript to the recording. Importing again into the same corpus adds a clip, so a corpus
can grow to a rotation clip, a blink clip and sentences in each emotion, as the paper recorded.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from synthesis import EMOTIONS
from synthesis.corpus import CORPUS_FORMAT, Corpus
from synthesis.errors import ArgumentError, UsageError
from synthesis.files import check_parent, staged_directory
from synthesis.media import VideoWriter, read_audio, stream_video, video_info, write_wav
from synthesis.pointsets import scheme_for

KINDS = ("speech", "rotation", "blink")
SPLITS = ("train", "test")
AUDIO_RATE = 16000


def import_recording(
    video: Path,
    labels_dir: Path | None,
    corpus_dir: Path,
    *,
    transcript: str = "",
    emotion: str = "neutral",
    kind: str = "speech",
    split: str = "train",
    model=None,
    refine: int = 0,
    progress: Callable[[int], None] | None = None,
    on_start: Callable[[int], None] | None = None,
    aligner: str = "pocketsphinx",
    label_progress: Callable[[int], None] | None = None,
    on_label_start: Callable[[int], None] | None = None,
    audio: Path | None = None,
    source: str = "",
) -> dict:
    """Track ``video``, align its speech, and add it to the corpus at ``corpus_dir`` (created if new).

    ``labels_dir``: hand-labelled frames (``<frame-index>.pts``); None to find landmarks with dlib
    (``fitting.autolabel``, reporting to ``label_progress`` and ``on_label_start``). ``audio``: the
    speech in a file of its own (as some corpora ship it), instead of the video's sound track.
    ``source``: what the clip was imported from, kept in its entry (``import-corpus`` resumes by it).

    ``aligner``: how the phones are timed, ``"pocketsphinx"`` (forced alignment with its US
    English model: ``frontend.forced``) or ``"dtw"`` (espeak-ng's speech of the transcript warped
    onto the recording: ``frontend.alignment``, for other languages).

    Returns the clip's ``corpus.json`` entry. Nothing is written under ``corpus_dir`` until the
    clip is complete; a failure leaves the corpus as it was.
    """
    from synthesis.fitting.recording import track_recording

    _check_options(emotion, kind, split, transcript)
    if aligner not in ALIGNERS:
        raise ArgumentError("aligner", aligner, f"is not one of {', '.join(ALIGNERS)}")
    if aligner == "pocketsphinx" and kind == "speech":
        forced_aligner()  # (a missing pocketsphinx is said before the tracking, not after it)
    corpus_dir = Path(corpus_dir)
    existing = _existing_index(corpus_dir)
    if not Path(video).is_file():
        raise UsageError(f"video {str(video)!r} does not exist")
    if kind == "speech":
        check_transcript(transcript, audio or video)
    # What can be checked before tracking is: the labels' scheme, the video's rate and size.
    from synthesis.fitting.autolabel import labels_for

    labels, labelled_by = labels_for(video, labels_dir, progress=label_progress, on_start=on_label_start)
    scheme = scheme_for(len(next(iter(labels.values()))), source=labelled_by)
    try:
        info = video_info(video)
    except ValueError as error:
        raise UsageError(f"{error}: give a video file that ffmpeg can read") from error
    width, height = info["size"]
    # yuv420p needs even sides: drop a last odd row or column (no landmark moves).
    size = (width - width % 2, height - height % 2)
    index = existing or _new_index(info["fps"], size, scheme)
    _check_compatible(index, info["fps"], size, scheme, corpus_dir)
    clip_id = _clip_id(index, kind, emotion)
    recording = track_recording(
        video, labels, labels_dir or labelled_by, model=model, refine=refine, progress=progress, on_start=on_start
    )
    track = recording.track
    text = transcript if kind == "speech" else ""
    if existing is None:
        with staged_directory(corpus_dir) as staged:
            entry = _write_clip(staged, video, clip_id, track, size, text, emotion, kind, split, aligner, audio)
            entry.update({"source": source} if source else {})
            index["clips"].append(entry)
            (staged / "corpus.json").write_text(json.dumps(index, indent=1))
    else:
        # Hidden inside the corpus, so that moving the files in is a rename on one file system.
        with tempfile.TemporaryDirectory(prefix=".import-", dir=corpus_dir) as work:
            entry = _write_clip(Path(work), video, clip_id, track, size, text, emotion, kind, split, aligner, audio)
            entry.update({"source": source} if source else {})
            index["clips"].append(entry)
            _add_to_corpus(Path(work), corpus_dir, index)
    return entry


# Word errors (of the transcript's words) above which a transcript is not what is said: the default
# actor's synthetic speech scores 22-27% against its own sentences, an unrelated sentence near 100%.
MISMATCH_WER = 0.85
_recogniser = None


def check_transcript(transcript: str, media: Path) -> None:
    """Refuse a transcript that pocketsphinx's recogniser hardly hears in ``media``'s speech
    (a wrong file, a shifted list) before the clip is tracked and aligned to it."""
    global _recogniser
    from synthesis.recognition import Recogniser, word_errors

    try:
        audio = read_audio(media, AUDIO_RATE)
    except ValueError as error:
        raise UsageError(f"{error}: a speech clip needs the recording's sound") from error
    _recogniser = _recogniser or Recogniser()
    heard = _recogniser.transcribe(audio, AUDIO_RATE)
    errors, n = word_errors(transcript, heard)
    if n and errors / n > MISMATCH_WER:
        raise UsageError(
            f"{media}: the speech does not sound like the transcript {transcript!r} (heard {heard!r}; {errors} of "
            f"{n} words differ): check that the transcript is what is said"
        )


def imported_sources(corpus_dir: Path) -> set[str]:
    """The ``source`` of every clip already in the corpus at ``corpus_dir`` (none if it is new)."""
    index = _existing_index(Path(corpus_dir))
    return {clip["source"] for clip in (index or {}).get("clips", []) if clip.get("source")}


def _check_options(emotion: str, kind: str, split: str, transcript: str) -> None:
    if emotion not in EMOTIONS:
        raise ArgumentError("emotion", emotion, f"is not one of {', '.join(EMOTIONS)}")
    if kind not in KINDS:
        raise ArgumentError("kind", kind, f"is not one of {', '.join(KINDS)}")
    if split not in SPLITS:
        raise ArgumentError("split", split, f"is not one of {', '.join(SPLITS)}")
    if kind == "speech" and not transcript.strip():
        raise ArgumentError("transcript", transcript, "is empty: give the words spoken in the video")
    if kind != "speech" and emotion != "neutral":
        raise ArgumentError("emotion", emotion, f"is not for a {kind} clip, which is neutral: leave it out")


def _existing_index(corpus_dir: Path) -> dict | None:
    if (corpus_dir / "corpus.json").is_file():
        return Corpus.open(corpus_dir).index
    if corpus_dir.exists() and (not corpus_dir.is_dir() or any(corpus_dir.iterdir())):
        raise UsageError(
            f"-o {str(corpus_dir)!r} exists but is not a corpus: give a new directory or an existing corpus"
        )
    check_parent(corpus_dir)
    return None


def _new_index(fps: float, size: tuple[int, int], scheme) -> dict:
    return {
        "format": CORPUS_FORMAT,
        "version": 1,
        "generator": "synthesis import-recording",
        "fps": fps,
        "size": list(size),
        "emotions": list(EMOTIONS),
        **scheme.corpus_fields(),
        "clips": [],
    }


def _check_compatible(index: dict, fps: float, size, scheme, corpus_dir: Path) -> None:
    if abs(float(index["fps"]) - fps) > 1e-3:
        raise UsageError(f"the video runs at {fps:g} fps but the corpus {corpus_dir} at {index['fps']:g}: convert it")
    if list(index["size"]) != list(size):
        raise UsageError(
            f"the video is {size[0]}x{size[1]} but the corpus {corpus_dir} is {index['size'][0]}x{index['size'][1]}"
        )
    if index["n_points"] != scheme.n_points:
        raise UsageError(f"the labels have {scheme.n_points} points but the corpus {corpus_dir} {index['n_points']}")


def _clip_id(index: dict, kind: str, emotion: str) -> str:
    taken = {clip["id"] for clip in index["clips"]}
    if kind != "speech":
        if kind in taken:
            raise UsageError(f"the corpus already has a {kind} clip: a corpus holds one")
        return kind
    number = 1
    while f"{emotion}_{number:03d}" in taken:
        number += 1
    return f"{emotion}_{number:03d}"


def _write_clip(
    work: Path,
    video: Path,
    clip_id: str,
    track,
    size,
    transcript: str,
    emotion: str,
    kind: str,
    split: str,
    aligner: str = "pocketsphinx",
    audio_file: Path | None = None,
) -> dict:
    clips = work / "clips"
    clips.mkdir()
    width, height = size
    n_frames = len(track.fit_error)
    duration = n_frames / track.fps
    audio_path = None
    labels_path = None
    if kind == "speech":
        audio = _audio_of_length(audio_file or video, duration)
        audio_path = clips / f"{clip_id}.wav"
        write_wav(audio_path, audio, AUDIO_RATE)
        labels_path = clips / f"{clip_id}.lab"
        write_phone_labels(labels_path, transcript, audio, AUDIO_RATE, aligner=aligner)
    _, frames = stream_video(video)
    written = 0
    with VideoWriter(clips / f"{clip_id}.mp4", size, track.fps, audio_path) as writer:
        for frame in frames:
            if written == n_frames:
                break
            writer.write(np.ascontiguousarray(frame[:height, :width]))
            written += 1
    if written != n_frames:
        raise UsageError(f"{video} gave {written} frames on a second reading but {n_frames} on the first")
    np.save(clips / f"{clip_id}.landmarks.npy", track.landmarks.astype(np.float32))
    return {
        "id": clip_id,
        "kind": kind,
        "emotion": emotion,
        "text": transcript,
        "split": split,
        "frames": n_frames,
        "video": f"clips/{clip_id}.mp4",
        "audio": f"clips/{clip_id}.wav" if audio_path else None,
        "landmarks": f"clips/{clip_id}.landmarks.npy",
        "labels": f"clips/{clip_id}.lab" if labels_path else None,
        "truth": None,
        "tracking": {
            "fit_error_median": float(np.median(track.fit_error)),
            "reinitialised": int(track.reinitialised.sum()),
            "lost": int(track.lost.sum()),
        },
    }


def _audio_of_length(video: Path, duration: float) -> np.ndarray:
    """The video's audio, mono at 16 kHz, cut or padded with silence to ``duration`` seconds."""
    try:
        audio = read_audio(video, AUDIO_RATE)
    except ValueError as error:
        raise UsageError(f"{error}: a speech clip needs the recording's sound") from error
    n = int(round(duration * AUDIO_RATE))
    return np.pad(audio[:n], (0, max(0, n - len(audio))))


def write_phone_labels(
    path: Path, transcript: str, audio: np.ndarray, sample_rate: int, *, aligner: str = "pocketsphinx"
) -> list:
    """Time the phones of ``transcript`` in ``audio`` with ``aligner`` and write them as a mono label file."""
    from synthesis.actor.corpus import write_labels

    try:
        aligned = align_transcript(transcript, audio, sample_rate, aligner=aligner)
    except ValueError as error:
        raise UsageError(
            f"the transcript's speech and the recording's cannot be aligned ({error}): check that the transcript "
            "is what is said in the video"
        ) from error
    phones = [(p.name, p.start, p.end, -1) for p in aligned]
    write_labels(path, phones)
    return phones


ALIGNERS = ("pocketsphinx", "dtw")
_forced = None


def forced_aligner():
    """The process's pocketsphinx aligner, loaded on first use (``UsageError`` without pocketsphinx)."""
    global _forced
    if _forced is None:
        from synthesis.frontend.forced import ForcedAligner

        _forced = ForcedAligner()
    return _forced


def align_transcript(transcript: str, audio: np.ndarray, sample_rate: int, *, aligner: str = "pocketsphinx") -> list:
    """The phones of ``transcript`` in ``audio`` (list of ``AlignedPhone``, contiguous over the audio).

    ``"pocketsphinx"``: forced alignment with pocketsphinx's US English model (one model loaded
    per process); ``"dtw"``: espeak-ng's speech of the transcript warped onto the recording.
    Raises ``ValueError`` when no alignment is found.
    """
    if aligner == "pocketsphinx":
        return forced_aligner().align(transcript, audio, sample_rate)
    from synthesis.frontend.alignment import align_phones
    from synthesis.frontend.analysis import merge_pauses
    from synthesis.frontend.espeak import speak
    from synthesis.frontend.labels import TimedPhone

    reference = speak(transcript)
    rate = reference.sample_rate
    timed = merge_pauses([TimedPhone(p.name, p.start / rate, p.end / rate, p.word_index) for p in reference.phones])
    return align_phones(reference.audio, rate, [(p.name, p.start, p.end) for p in timed], audio, sample_rate)


def _add_to_corpus(work: Path, corpus_dir: Path, index: dict) -> None:
    """Move a new clip's files into an existing corpus, then replace corpus.json in one rename."""
    clips = corpus_dir / "clips"
    clips.mkdir(exist_ok=True)
    moved = []
    try:
        for path in sorted((work / "clips").iterdir()):
            destination = clips / path.name
            if destination.exists():
                raise UsageError(f"{destination} exists already: the corpus index does not list it; move it away")
            os.replace(path, destination)
            moved.append(destination)
        temporary = corpus_dir / ".corpus.json.partial"
        temporary.write_text(json.dumps(index, indent=1))
        os.replace(temporary, corpus_dir / "corpus.json")
    except BaseException:
        for path in moved:
            path.unlink(missing_ok=True)
        raise

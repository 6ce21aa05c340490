"""Reading a corpus in the documented format (docs/corpus-format.md)."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path, PurePosixPath

import numpy as np

from synthesis.errors import ModelFileError, UsageError
from synthesis.files import check_format

CORPUS_FORMAT = "vtts-corpus"
CORPUS_VERSIONS = {1}


@dataclass
class Corpus:
    """A corpus directory: its index and lazy access to clip data."""

    root: Path
    index: dict

    @classmethod
    def open(cls, root: Path) -> Corpus:
        root = Path(root)
        path = root / "corpus.json"
        if not path.is_file():
            raise UsageError(f"{str(root)!r} is not a corpus: it has no corpus.json (record one with record-corpus)")
        try:
            index = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            raise ModelFileError(f"{path} is not valid JSON ({error}): the corpus is damaged") from error
        check_format(
            index,
            source=path,
            expected=CORPUS_FORMAT,
            versions=CORPUS_VERSIONS,
            what="a corpus index",
            remedy="record it again with this version",
        )
        check_index(index, root, path)
        return cls(root, index)

    @property
    def fps(self) -> float:
        return float(self.index["fps"])

    @property
    def groups(self) -> dict[str, list[int]]:
        return self.index["point_groups"]

    @cached_property
    def face_points(self) -> np.ndarray:
        return np.array(sorted(i for g in self.index["face_groups"] for i in self.groups[g]))

    @cached_property
    def extension_points(self) -> np.ndarray:
        return np.array(sorted(i for g in self.index.get("extension_groups", []) for i in self.groups[g]), int)

    def clips(self, kind: str | None = None, split: str | None = None) -> list[dict]:
        return [
            c
            for c in self.index["clips"]
            if (kind is None or c["kind"] == kind) and (split is None or c["split"] == split)
        ]

    def clip(self, clip_id: str) -> dict:
        for entry in self.index["clips"]:
            if entry["id"] == clip_id:
                return entry
        raise UsageError(f"the corpus has no clip {clip_id!r}")

    def landmarks(self, clip: dict) -> np.ndarray:
        """ndarray of shape (frames, n_points, 2), float64."""
        return np.load(self.root / clip["landmarks"], allow_pickle=False).astype(float)

    def truth(self, clip: dict) -> dict[str, np.ndarray] | None:
        if not clip.get("truth"):
            return None
        with np.load(self.root / clip["truth"], allow_pickle=False) as data:
            return {k: data[k] for k in data.files}

    def frames(self, clip: dict, indices=None) -> np.ndarray:
        """Decoded RGB frames: ndarray of shape (n, height, width, 3), uint8."""
        from synthesis.media import read_video

        frames = read_video(self.root / clip["video"])
        return frames if indices is None else frames[np.asarray(indices)]


CLIP_KINDS = ("rotation", "blink", "speech")
SPLITS = ("train", "test")
CLIP_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]*")
# Bounds that no real recording reaches and that keep a damaged number from starting hours of work.
MAX_SIDE, MAX_POINTS = 8192, 10_000


def check_index(index: dict, root: Path, source: Path) -> None:
    """Refuse a corpus.json whose fields are missing, of the wrong type or out of range, whose
    paths leave the corpus directory or name missing files, or whose frame counts their landmark
    arrays do not have; each message names the field (and the clip)."""
    from synthesis import EMOTIONS
    from synthesis.fields import FieldChecker

    check = FieldChecker(source, "fix the field, or record or import the corpus again")
    check.number(index, "fps", 1, 120)
    size = check.get(index, "size", list)
    if len(size) != 2 or not all(isinstance(v, int) and not isinstance(v, bool) and 16 <= v <= MAX_SIDE for v in size):
        raise check.fail("size", f"is {size!r}, expected [width, height] in pixels, 16 to {MAX_SIDE}")
    emotions = check.strings(index, "emotions")
    unknown = [e for e in emotions if e not in EMOTIONS]
    if not emotions or unknown:
        raise check.fail("emotions", f"has {unknown or 'none'}, expected names among {', '.join(EMOTIONS)}")
    n_points = check.number(index, "n_points", 3, MAX_POINTS, integer=True)
    groups = check.get(index, "point_groups", dict)
    for name, indices in groups.items():
        if not (
            isinstance(indices, list)
            and all(isinstance(i, int) and not isinstance(i, bool) and 0 <= i < n_points for i in indices)
        ):
            raise check.fail(f"point_groups.{name}", f"must be a list of point indices from 0 to {n_points - 1}")
    for key, optional in (("face_groups", False), ("extension_groups", True)):
        missing = [g for g in check.strings(index, key, optional=optional) if g not in groups]
        if missing:
            raise check.fail(key, f"names groups that point_groups does not have: {', '.join(missing)}")
    clips = check.get(index, "clips", list)
    if not clips:
        raise check.fail("clips", "is empty")
    seen: set[str] = set()
    for n, clip in enumerate(clips):
        where = f"clips[{n}]."
        check.mapping(clip, f"clips[{n}]")
        clip_id = check.get(clip, "id", str, where)
        if not CLIP_ID.fullmatch(clip_id):
            raise check.fail(f"{where}id", f"is {clip_id!r}: use letters, digits, '_', '-' and '.' only")
        if clip_id in seen:
            raise check.fail(f"{where}id", f"{clip_id!r} is given twice: clip ids must be unique")
        seen.add(clip_id)
        where = f"clip {clip_id!r} "
        check.choice(clip, "kind", CLIP_KINDS, where)
        check.choice(clip, "emotion", emotions, where)
        check.get(clip, "text", str, where)
        check.choice(clip, "split", SPLITS, where)
        frames = check.number(clip, "frames", 1, 10**8, where, integer=True)
        for key in ("video", "landmarks", "audio", "labels", "truth"):
            _check_path(check, clip, key, root, where, optional=key not in ("video", "landmarks"))
        shape = _array_shape(root / clip["landmarks"])
        if shape != (frames, n_points, 2):
            raise check.fail(
                f"{where}frames",
                f"is {frames} but its landmarks array {clip['landmarks']} has shape {shape}, "
                f"expected ({frames}, {n_points}, 2)",
            )


def _check_path(check, clip: dict, key: str, root: Path, where: str, *, optional: bool) -> None:
    """A path relative to the corpus directory, without '..', naming a file that exists."""
    value = check.get(clip, key, str, where, optional=optional)
    if value is None:
        return
    relative = PurePosixPath(value)
    if relative.is_absolute() or ".." in relative.parts or "\\" in value:
        raise check.fail(f"{where}{key}", f"is {value!r}: paths must lie inside the corpus directory")
    if not (root / relative).is_file():
        raise check.fail(f"{where}{key}", f"names {value!r}, which does not exist in the corpus")


def _array_shape(path: Path) -> tuple | None:
    """The shape of an .npy file from its header alone (memory-mapped; nothing is read)."""
    try:
        return tuple(np.load(path, mmap_mode="r", allow_pickle=False).shape)
    except (OSError, ValueError, EOFError):
        return None

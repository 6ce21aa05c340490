"""Reading a corpus in the documented format (docs/corpus-format.md)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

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

"""TRACK.npz: a tracked video's arrays plus JSON metadata with a format version (no pickle)."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from synthesis import __version__
from synthesis.errors import ModelFileError, UsageError
from synthesis.files import check_format, write_npz
from synthesis.fitting.tracking import Track

FORMAT = "vtts-track"
VERSION = 1
META_KEY = "__meta__"
ARRAYS = ("landmarks", "params", "fit_error", "reinitialised", "lost", "fps")


def save_track(path: Path, track: Track, *, video: str, scheme: str, labelled: list[int]) -> None:
    """Write ``track`` to ``path`` atomically."""
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "written_by": f"synthesis {__version__}",
        "video": video,
        "scheme": scheme,
        "labelled_frames": [int(i) for i in labelled],
    }
    write_npz(path, {**track.arrays(), META_KEY: np.array(json.dumps(meta))})


def load_track(path: Path) -> tuple[Track, dict]:
    """Read a TRACK.npz back: the track and its metadata. Refuses other or damaged files."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"track file {str(path)!r} does not exist: make one with track")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        meta = json.loads(str(arrays.pop(META_KEY)))
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as error:
        raise ModelFileError(f"{path} is not a readable track file ({error}): track the video again") from error
    check_format(meta, source=path, expected=FORMAT, versions={VERSION}, what="a track", remedy="track it again")
    missing = [name for name in ARRAYS if name not in arrays]
    if missing:
        raise ModelFileError(f"{path} lacks {', '.join(missing)}: track the video again")
    track = Track(**{name: arrays[name] for name in ARRAYS[:-1]}, fps=float(arrays["fps"]))
    return track, meta

"""TRACK.npz: a tracked video's arrays plus JSON metadata with a format version (no pickle)."""

from __future__ import annotations

from pathlib import Path

from synthesis import __version__
from synthesis.errors import ModelFileError
from synthesis.files import read_npz_with_meta, write_npz_with_meta
from synthesis.fitting.tracking import Track

FORMAT = "vtts-track"
VERSION = 1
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
    write_npz_with_meta(path, track.arrays(), meta)


def load_track(path: Path) -> tuple[Track, dict]:
    """Read a TRACK.npz back: the track and its metadata. Refuses other or damaged files."""
    meta, arrays = read_npz_with_meta(
        path,
        noun="track",
        what="a track",
        expected=FORMAT,
        versions={VERSION},
        make="make one with track",
        remedy="track the video again",
    )
    missing = [name for name in ARRAYS if name not in arrays]
    if missing:
        raise ModelFileError(f"{path} lacks {', '.join(missing)}: track the video again")
    track = Track(**{name: arrays[name] for name in ARRAYS[:-1]}, fps=float(arrays["fps"]))
    return track, meta

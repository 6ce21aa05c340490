"""Output paths that are checked before any work starts, and written atomically.

Every command writes its output to a temporary path beside the target and renames it when it is
complete, so an interrupted or failed run leaves nothing under the requested name.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from synthesis.errors import UsageError


def check_parent(path: Path) -> None:
    """Refuse a path whose directory is missing or is not a directory."""
    parent = Path(path).parent
    if not parent.exists():
        raise UsageError(f"directory {str(parent)!r} does not exist: create it first")
    if not parent.is_dir():
        raise UsageError(f"{str(parent)!r} is not a directory: choose a path inside a directory")


def check_output(path: Path, *, overwrite: bool = False, flag: str = "-o") -> None:
    """Refuse an output file that exists (unless ``overwrite``) or whose directory is missing.

    The file is only replaced at the end, by the atomic rename of a complete new one, so a run
    that fails or is interrupted keeps the existing file even with ``overwrite``.
    """
    path = Path(path)
    check_parent(path)
    if path.is_dir():
        raise UsageError(f"{flag} {str(path)!r} is a directory: give a file name")
    if path.exists() and not overwrite:
        raise UsageError(f"{flag} {str(path)!r} exists: choose another name, or add --overwrite to replace it")


def check_new_directory(path: Path) -> None:
    """Refuse an output directory that exists and is not empty, or whose parent is missing."""
    path = Path(path)
    if path.exists() and (not path.is_dir() or any(path.iterdir())):
        raise UsageError(f"output {str(path)!r} exists and is not empty: choose a new directory or remove it")
    check_parent(path)


@contextmanager
def staged_directory(path: Path) -> Iterator[Path]:
    """A temporary directory beside ``path``, renamed to ``path`` when the block completes and
    removed if it raises. ``path`` must pass :func:`check_new_directory`."""
    path = Path(path)
    check_new_directory(path)
    temporary = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent))
    try:
        yield temporary
        if path.exists():
            path.rmdir()
        temporary.rename(path)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise


def check_format(meta: dict, *, source: Path | str, expected: str, versions: set[int], what: str, remedy: str) -> None:
    """Refuse metadata of another format, or of a version this software does not read.

    ``what`` names the kind of file in messages ("an AAM model"), ``remedy`` says what to do.
    """
    from synthesis.errors import ModelFileError

    if not isinstance(meta, dict):
        raise ModelFileError(f"{source} is not {what}: it holds a JSON {type(meta).__name__}, not an object")
    if meta.get("format") != expected:
        raise ModelFileError(f"{source} is not {what} (format={meta.get('format')!r})")
    if meta.get("version") not in versions:
        readable = ", ".join(str(v) for v in sorted(versions))
        raise ModelFileError(
            f"{source} has format version {meta.get('version')!r}; this software reads version {readable}: {remedy}"
        )


def write_npz(path: Path, arrays: dict) -> None:
    """Write ``arrays`` as an uncompressed ``.npz`` (no pickle) to a temporary file beside
    ``path``, then rename it into place."""
    import numpy as np

    path = Path(path)
    check_parent(path)
    fd, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **arrays)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


META_KEY = "__meta__"


def write_npz_with_meta(path: Path, arrays: dict, meta: dict) -> None:
    """:func:`write_npz` with ``meta`` stored as JSON under ``__meta__``."""
    import json

    import numpy as np

    write_npz(path, {**arrays, META_KEY: np.array(json.dumps(meta))})


def read_npz_with_meta(
    path: Path, *, noun: str, what: str, expected: str, versions: set[int], make: str, remedy: str
) -> tuple[dict, dict]:
    """Read a file written by :func:`write_npz_with_meta`: (metadata, arrays), no pickle.

    ``noun`` names the file in messages ("model"), ``what`` its kind ("an AAM model"), ``make``
    how to get one and ``remedy`` what to do with a bad one. A missing file is a UsageError; an
    unreadable file, one without metadata, damaged metadata or another format or version is a
    ModelFileError.
    """
    import json
    import zipfile

    import numpy as np

    from synthesis.errors import ModelFileError

    path = Path(path)
    if not path.is_file():
        raise UsageError(f"{noun} file {str(path)!r} does not exist: {make}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as error:
        raise ModelFileError(f"{path} is not a readable {noun} file ({error}): {remedy}") from error
    if META_KEY not in arrays:
        raise ModelFileError(f"{path} is an .npz file but not {what} (no metadata)")
    try:
        meta = json.loads(str(arrays.pop(META_KEY)))
    except json.JSONDecodeError as error:
        raise ModelFileError(f"{path}: its metadata is damaged ({error})") from error
    check_format(meta, source=path, expected=expected, versions=versions, what=what, remedy=remedy)
    return meta, arrays

"""Landmark schemes and hand-labelled landmark files (iBUG ``.pts``).

Two schemes are understood, told apart by their number of points:

``ibug68``   the common 68-point scheme of the iBUG 300-W annotations (face only);
``vtts106``  the project's own 106 points (docs/corpus-format.md): the face in the same order of
             contours with more points per contour, then hair, ears and neck (paper section 3.4).

A ``.pts`` file stores ``x y`` per point with the pixel centres at 1-based coordinates (the
Matlab convention of the iBUG files, which menpo also follows); in memory the origin is 0-based.
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from synthesis.errors import ArgumentError, UsageError

IDENTITY_FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "identity" / "astronaut.json"


@dataclass(frozen=True)
class PointScheme:
    """A labelling scheme: named groups of point indices, and which groups are the face proper."""

    name: str
    n_points: int
    groups: dict
    face_groups: tuple[str, ...]
    extension_groups: tuple[str, ...]

    def corpus_fields(self) -> dict:
        """The scheme's fields of ``corpus.json``."""
        return {
            "n_points": self.n_points,
            "point_groups": {k: list(v) for k, v in self.groups.items()},
            "face_groups": list(self.face_groups),
            "extension_groups": list(self.extension_groups),
        }


def _ibug68() -> PointScheme:
    spans = {
        "face_edge": (0, 17),
        "brow_left": (17, 22),
        "brow_right": (22, 27),
        "nose_bridge": (27, 31),
        "nose_base": (31, 36),
        "eye_left": (36, 42),
        "eye_right": (42, 48),
        "lips_outer": (48, 60),
        "lips_inner": (60, 68),
    }
    groups = {name: list(range(a, b)) for name, (a, b) in spans.items()}
    return PointScheme("ibug68", 68, groups, tuple(groups), ())


@cache
def _vtts106() -> PointScheme:
    data = json.loads(IDENTITY_FIXTURE.read_text())
    return PointScheme(
        "vtts106",
        len(data["points"]),
        {k: list(v) for k, v in data["groups"].items()},
        tuple(data["face_groups"]),
        tuple(data["extension_groups"]),
    )


def inner_lip_pairs(inner: list[int]) -> tuple[list[int], list[int]]:
    """The inner lips' facing points: (upper, lower), five each, paired top to bottom.

    ``inner`` is the 12-point inner-lip contour (the ``lips_inner`` group): the left corner, five
    points along the upper lip, the right corner, then five back along the lower lip, so the
    upper lip's k-th point faces the lower lip's k-th from the other end.
    """
    return list(inner[1:6]), list(inner[11:6:-1])


def scheme_for(n_points: int, source: str = "the labels") -> PointScheme:
    """The scheme with ``n_points`` points; a UsageError naming the count otherwise."""
    for scheme in (_ibug68(), _vtts106()):
        if scheme.n_points == n_points:
            return scheme
    raise UsageError(
        f"{source} have {n_points} points per frame: use the 68-point iBUG scheme or the project's "
        f"{_vtts106().n_points}-point scheme (docs/corpus-format.md)"
    )


def read_pts(path: Path) -> np.ndarray:
    """Read an iBUG ``.pts`` file: ndarray of shape (n_points, 2), (x, y), 0-based pixels."""
    path = Path(path)
    try:
        text = path.read_text()
    except UnicodeDecodeError as error:
        raise UsageError(f"{path} is not a text .pts file") from error
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    try:
        begin, end = lines.index("{"), lines.index("}")
    except ValueError as error:
        raise UsageError(f"{path} is not a .pts file: it has no {{ ... }} block of points") from error
    declared = None
    for line in lines[:begin]:
        if line.lower().startswith("n_points"):
            declared = int(line.split(":", 1)[1])
    points = []
    for number, line in enumerate(lines[begin + 1 : end], start=begin + 2):
        fields = line.split()
        try:
            x, y = float(fields[0]), float(fields[1])
        except (IndexError, ValueError) as error:
            raise UsageError(f"{path}, line {number}: {line!r} is not 'x y'") from error
        if not (np.isfinite(x) and np.isfinite(y)):
            raise UsageError(f"{path}, line {number}: {line!r} is not a finite point")
        points.append((x - 1, y - 1))
    if declared is not None and declared != len(points):
        raise UsageError(f"{path} declares n_points: {declared} but lists {len(points)} points")
    if not points:
        raise UsageError(f"{path} has no points")
    return np.array(points)


def write_pts(path: Path, points: np.ndarray) -> None:
    """Write ``points`` (n_points, 2) as an iBUG ``.pts`` file, atomically."""
    path = Path(path)
    body = "\n".join(f"{x + 1:.3f} {y + 1:.3f}" for x, y in np.asarray(points, float))
    text = f"version: 1\nn_points: {len(points)}\n{{\n{body}\n}}\n"
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def read_labelled_frames(labels: Path) -> dict[int, np.ndarray]:
    """The ``<frame-index>.pts`` files of the directory ``labels``, by frame index (0-based).

    Every file must hold the same number of points, in a known scheme.
    """
    directory = Path(labels)
    if not directory.is_dir():
        raise ArgumentError("labels", str(directory), "is not a directory of <frame-index>.pts files")
    frames: dict[int, np.ndarray] = {}
    for path in sorted(directory.glob("*.pts")):
        if not path.stem.isdigit():
            raise UsageError(f"{path.name}: label files are named by frame index from 0, like 0.pts or 000120.pts")
        index = int(path.stem)
        if index in frames:
            raise UsageError(f"{directory} labels frame {index} twice")
        frames[index] = read_pts(path)
    if not frames:
        raise ArgumentError("labels", str(directory), "holds no .pts files")
    check_point_counts({f"{i}.pts": p for i, p in frames.items()}, str(directory))
    return dict(sorted(frames.items()))


def check_point_counts(shapes: dict[str, np.ndarray], where: str) -> PointScheme:
    """All shapes have the same number of points, of a known scheme; returns the scheme."""
    counts = {name: len(points) for name, points in shapes.items()}
    first_name, first = next(iter(counts.items()))
    for name, count in counts.items():
        if count != first:
            raise UsageError(
                f"{where}: {first_name} has {first} points but {name} has {count}: label every frame in one scheme"
            )
    return scheme_for(first, source=f"the labels in {where}")

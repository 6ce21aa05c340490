"""One MP4 from ffmpeg's H.264 MP4 and AAC M4A, joined here rather than by another ffmpeg.

``say`` encodes the picture while the frames are rendered and the sound as soon as the voice has
spoken; the last step puts the two streams into one file. Run as ``ffmpeg -c copy`` that step
cost 25-40 ms of wall time at the end of every clip, most of it the process's start, on a path
whose whole budget is 0.5 s. Joining the two files is a small, fully specified job (ISO/IEC
14496-12): take each file's one track as ffmpeg wrote it, give the tracks their numbers and one
movie time scale, lay their samples out in interleaved chunks of about a second, and write the
movie box before the media data (as ``+faststart`` does).

Only the files ffmpeg writes for ``synthesis.output`` are expected: one track each, 32-bit
(version 0) headers, one edit each at most. Anything else raises :class:`Unsupported`, and the
caller falls back to ffmpeg (``synthesis.output._mux``).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

# Boxes whose payload is a list of boxes (the ones a track's path to its sample table crosses).
CONTAINERS = {b"moov", b"trak", b"mdia", b"minf", b"stbl", b"edts"}
# Samples of both tracks are laid out in chunks of about this length, video then sound, as
# ffmpeg's muxer interleaves (a player reading from the front finds both streams together).
CHUNK_SECONDS = 1.0
# The movie's time scale: milliseconds, as ffmpeg writes for the picture alone. Track durations
# and edits are rounded to it (under a millisecond; the samples keep their own time scales).
MOVIE_TIMESCALE = 1000


class Unsupported(ValueError):
    """A file this joiner does not take apart (the caller uses ffmpeg instead)."""


@dataclass
class _Box:
    kind: bytes
    payload: bytes | None  # a leaf's payload
    children: list[_Box] | None  # a container's boxes

    def to_bytes(self) -> bytes:
        body = self.payload if self.children is None else b"".join(child.to_bytes() for child in self.children)
        return struct.pack(">I4s", 8 + len(body), self.kind) + body

    def child(self, kind: bytes) -> _Box:
        found = [c for c in self.children or [] if c.kind == kind]
        if len(found) != 1:
            raise Unsupported(f"{len(found)} {kind.decode()} boxes in {self.kind.decode()}")
        return found[0]

    def find(self, *path: bytes) -> _Box:
        box = self
        for kind in path:
            box = box.child(kind)
        return box


def _parse(data: bytes, start: int, end: int, containers: set[bytes]) -> list[_Box]:
    boxes = []
    while start < end:
        if end - start < 8:
            raise Unsupported("a truncated box header")
        size, kind = struct.unpack_from(">I4s", data, start)
        header = 8
        if size == 1:
            size, header = struct.unpack_from(">Q", data, start + 8)[0], 16
        elif size == 0:
            size = end - start
        if size < header or start + size > end:
            raise Unsupported(f"a {kind!r} box of {size} bytes does not fit")
        if kind in containers:
            boxes.append(_Box(kind, None, _parse(data, start + header, start + size, containers)))
        elif kind == b"mdat":
            boxes.append(_Box(kind, None, None))  # the samples are read by their offsets
        else:
            boxes.append(_Box(kind, data[start + header : start + size], None))
        start += size
    return boxes


def _full_box(box: _Box) -> bytes:
    """A full box's payload after its version and flags (version 0 only: 32-bit fields)."""
    if box.payload[0] != 0:
        raise Unsupported(f"{box.kind.decode()} version {box.payload[0]}")
    return box.payload[4:]


@dataclass
class _Track:
    """One file's single track: its box, time scale, and its samples' bytes and decode times."""

    trak: _Box
    timescale: int
    samples: list[bytes]
    times: list[int]  # decode time of each sample, in the track's time scale

    @classmethod
    def read(cls, path: Path) -> tuple[_Track, _Box, _Box]:
        """The file's track, its movie box and its file-type box."""
        data = Path(path).read_bytes()
        top = _parse(data, 0, len(data), CONTAINERS)
        kinds = [b.kind for b in top]
        if b"moof" in kinds or kinds.count(b"moov") != 1 or b"ftyp" not in kinds:
            raise Unsupported(f"{path}: not a plain MP4 (boxes {kinds})")
        moov = next(b for b in top if b.kind == b"moov")
        traks = [c for c in moov.children if c.kind == b"trak"]
        if len(traks) != 1:
            raise Unsupported(f"{path}: {len(traks)} tracks")
        trak = traks[0]
        stbl = trak.find(b"mdia", b"minf", b"stbl")
        mdhd = _full_box(trak.find(b"mdia", b"mdhd"))
        (timescale,) = struct.unpack_from(">I", mdhd, 8)
        sizes = _sample_sizes(stbl.child(b"stsz"))
        offsets = _sample_offsets(stbl, sizes)
        samples = [data[o : o + s] for o, s in zip(offsets, sizes, strict=True)]
        if any(len(s) != n for s, n in zip(samples, sizes, strict=True)):
            raise Unsupported(f"{path}: samples beyond the end of the file")
        times = _decode_times(stbl.child(b"stts"), len(sizes))
        ftyp = next(b for b in top if b.kind == b"ftyp")
        return cls(trak, timescale, samples, times), moov, ftyp


def _sample_sizes(stsz: _Box) -> list[int]:
    body = _full_box(stsz)
    size, count = struct.unpack_from(">II", body, 0)
    return [size] * count if size else list(struct.unpack_from(f">{count}I", body, 8))


def _sample_offsets(stbl: _Box, sizes: list[int]) -> list[int]:
    """Every sample's position in the file, from the chunk offsets and samples per chunk."""
    kinds = [c.kind for c in stbl.children]
    if b"stco" in kinds:
        body = _full_box(stbl.child(b"stco"))
        chunks = list(struct.unpack_from(f">{struct.unpack_from('>I', body)[0]}I", body, 4))
    elif b"co64" in kinds:
        body = _full_box(stbl.child(b"co64"))
        chunks = list(struct.unpack_from(f">{struct.unpack_from('>I', body)[0]}Q", body, 4))
    else:
        raise Unsupported("no chunk offsets")
    body = _full_box(stbl.child(b"stsc"))
    (entries,) = struct.unpack_from(">I", body)
    runs = [struct.unpack_from(">III", body, 4 + 12 * i)[:2] for i in range(entries)]
    offsets, sample = [], 0
    for index, first in enumerate(runs):
        last_chunk = runs[index + 1][0] - 1 if index + 1 < len(runs) else len(chunks)
        for chunk in range(first[0], last_chunk + 1):
            position = chunks[chunk - 1]
            for _ in range(first[1]):
                if sample == len(sizes):
                    raise Unsupported("the chunks hold more samples than the table")
                offsets.append(position)
                position += sizes[sample]
                sample += 1
    if sample != len(sizes):
        raise Unsupported("the chunks hold fewer samples than the table")
    return offsets


def _decode_times(stts: _Box, count: int) -> list[int]:
    body = _full_box(stts)
    (entries,) = struct.unpack_from(">I", body)
    times, now = [], 0
    for i in range(entries):
        run, delta = struct.unpack_from(">II", body, 4 + 8 * i)
        for _ in range(run):
            times.append(now)
            now += delta
    if len(times) != count:
        raise Unsupported("the time table and the sample table disagree")
    return times


def _retimed_trak(track: _Track, track_id: int, movie_scale_of_file: int, chunks: list[tuple[int, int, int]]) -> _Box:
    """The track's box with its number, its durations in the movie's time scale and the new chunk
    layout (``chunks``: (window, first sample, sample count) per chunk; offsets filled in later)."""
    children = []
    for box in track.trak.children:
        if box.kind == b"tkhd":
            body = _full_box(box)
            created, modified, _, reserved, duration = struct.unpack_from(">IIIII", body)
            duration = int(round(duration * MOVIE_TIMESCALE / movie_scale_of_file))
            head = struct.pack(">IIIII", created, modified, track_id, reserved, duration)
            box = _Box(b"tkhd", box.payload[:4] + head + body[20:], None)
        elif box.kind == b"edts":
            elst = box.child(b"elst")
            body = _full_box(elst)
            (entries,) = struct.unpack_from(">I", body)
            edits = bytearray(body)
            for i in range(entries):
                (segment,) = struct.unpack_from(">I", body, 4 + 12 * i)
                struct.pack_into(">I", edits, 4 + 12 * i, int(round(segment * MOVIE_TIMESCALE / movie_scale_of_file)))
            box = _Box(b"edts", None, [_Box(b"elst", elst.payload[:4] + bytes(edits), None)])
        elif box.kind == b"mdia":
            box = _with_chunks(box, chunks)
        children.append(box)
    return _Box(b"trak", None, children)


def _with_chunks(mdia: _Box, chunks: list[tuple[int, int, int]]) -> _Box:
    minf = mdia.child(b"minf")
    stbl = minf.child(b"stbl")
    table = []
    for box in stbl.children:
        if box.kind in (b"stco", b"co64"):
            continue
        if box.kind == b"stsc":
            runs = []  # (first chunk, samples per chunk), merged where the count repeats
            for number, (_, _, count) in enumerate(chunks, start=1):
                if not runs or runs[-1][1] != count:
                    runs.append((number, count))
            body = struct.pack(">I", len(runs)) + b"".join(struct.pack(">III", first, n, 1) for first, n in runs)
            box = _Box(b"stsc", b"\0\0\0\0" + body, None)
        table.append(box)
    # Placeholder offsets, the same size as the real ones (filled in once the layout is known).
    table.append(_Box(b"stco", b"\0\0\0\0" + struct.pack(f">I{len(chunks)}I", len(chunks), *[0] * len(chunks)), None))
    minf = _Box(b"minf", None, [_Box(b"stbl", None, table) if c.kind == b"stbl" else c for c in minf.children])
    return _Box(b"mdia", None, [minf if c.kind == b"minf" else c for c in mdia.children])


def _chunking(track: _Track, seconds: float) -> list[tuple[int, int, int]]:
    """(window, first sample, count) of each chunk: the samples whose decode time falls in each
    window of ``seconds``."""
    chunks: dict[int, list[int]] = {}
    for index, time in enumerate(track.times):
        chunks.setdefault(int(time / track.timescale // seconds), []).append(index)
    return [(window, members[0], len(members)) for window, members in sorted(chunks.items())]


def join(video: Path, sound: Path, out: Path) -> None:
    """Write ``out``: the picture's track and the sound's track of two single-track MP4 files,
    interleaved, movie box first. Raises :class:`Unsupported` for files it does not take apart.

    Parameters
    ----------
    video, sound : Path
        ffmpeg's MP4 of the H.264 stream and M4A of the AAC stream.
    out : Path
        The file to write (the caller's temporary path; written in one go).
    """
    picture, picture_moov, ftyp = _Track.read(video)
    speech, speech_moov, _ = _Track.read(sound)
    scales = []
    for moov in (picture_moov, speech_moov):
        body = _full_box(moov.child(b"mvhd"))
        scales.append(struct.unpack_from(">I", body, 8)[0])
    tracks = [picture, speech]
    layouts = [_chunking(track, CHUNK_SECONDS) for track in tracks]
    traks = [
        _retimed_trak(track, number, scale, layout)
        for number, (track, scale, layout) in enumerate(zip(tracks, scales, layouts, strict=True), start=1)
    ]
    mvhd = _full_box(picture_moov.child(b"mvhd"))
    created, modified = struct.unpack_from(">II", mvhd)
    # The movie lasts as long as its longest track as presented (the tracks' headers, edits
    # applied), not as its media: the sound's media holds the encoder's priming samples.
    duration = max(struct.unpack_from(">I", _full_box(trak.child(b"tkhd")), 16)[0] for trak in traks)
    movie_header = bytearray(mvhd)
    struct.pack_into(">IIII", movie_header, 0, created, modified, MOVIE_TIMESCALE, duration)
    struct.pack_into(">I", movie_header, len(movie_header) - 4, len(tracks) + 1)  # next track number
    extras = [c for c in picture_moov.children if c.kind not in (b"mvhd", b"trak")]
    moov = _Box(b"moov", None, [_Box(b"mvhd", b"\0\0\0\0" + bytes(movie_header), None), *traks, *extras])
    head = ftyp.to_bytes() + moov.to_bytes()  # its length is final: the offsets have their size
    # The media data: per window, the picture's chunk then the sound's.
    order = _interleaved(layouts)
    position = len(head) + 8
    offsets: list[list[int]] = [[] for _ in tracks]
    pieces = []
    for _, number, first, count in order:
        offsets[number].append(position)
        chunk = b"".join(tracks[number].samples[first : first + count])
        pieces.append(chunk)
        position += len(chunk)
    if position > 2**32 - 1:
        raise Unsupported("over 4 GiB: needs 64-bit chunk offsets")
    for trak, chunk_offsets in zip(traks, offsets, strict=True):
        stbl = trak.find(b"mdia", b"minf", b"stbl")
        stco = stbl.child(b"stco")
        stco.payload = b"\0\0\0\0" + struct.pack(f">I{len(chunk_offsets)}I", len(chunk_offsets), *chunk_offsets)
    head = ftyp.to_bytes() + moov.to_bytes()
    media = b"".join(pieces)
    with open(out, "wb") as handle:
        handle.write(head)
        handle.write(struct.pack(">I4s", 8 + len(media), b"mdat"))
        handle.write(media)


def _interleaved(layouts: list[list[tuple[int, int, int]]]) -> list[tuple[int, int, int, int]]:
    """The chunks of all tracks in the order they are written: (window, track, first sample,
    count), by window, the picture's chunk first."""
    return sorted(
        (window, number, first, count) for number, layout in enumerate(layouts) for window, first, count in layout
    )

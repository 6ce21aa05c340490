"""Every stimulus re-encoded on the way in, so that its file tells nothing about its system.

Participants could tell systems apart without watching: an import kept the source's MP4 tags
(title, artist, comment), one system's audio was WAV and another's M4A, and file sizes ranked the
systems of a sentence (issue 22, item 4). Here every file, whatever it came as, becomes the one
container and codecs of its modality:

- ``av``: MP4, H.264 (yuv420p) + AAC mono, ``+faststart``;
- ``video``: the same without an audio track;
- ``audio``: M4A, AAC mono.

All container and stream metadata is dropped and the muxer and encoders run bit-exact, so no tag,
handler name or encoder version differs between systems. A video's duration is its frames / fps
and the audio is cut to it, so clips of one sentence differ by whole frames only, as their
content does.

File size is a function of the duration alone: the video is encoded at a constant bit rate (with
filler, at a rate well above what a talking head needs at its resolution), and the file is padded
to the rates' ceiling with an ISO BMFF ``free`` box at the end, which players skip. The box
starts with ``MARKER`` and the file's facts, so a file this module wrote is recognised and stored
as it is (normalising it again would change nothing but the time it takes).
"""

from __future__ import annotations

import math
import os
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

MARKER = b"vtts-stimulus-1\0"
SUFFIX = {"av": ".mp4", "video": ".mp4", "audio": ".m4a"}
AUDIO_RATE = 44100
AUDIO_BITS = 96_000
# The video's constant bit rate per pixel per frame. The demo's 256 px heads need about 0.05 at
# CRF 20; 0.2 leaves room for detailed recordings before the rate costs quality.
BITS_PER_PIXEL = 0.2
MIN_VIDEO_BITS = 200_000
# Room for the header boxes (their sample tables grow with the duration; see _target_size).
HEADER_BYTES = 16 * 1024
HEADER_BYTES_PER_SECOND = 1_200


# Our box: size, "free", MARKER, the facts, zeros to the padded size, then where the box begins.
_FACTS = struct.Struct(">dII")  # duration in seconds, width, height (0 for audio)
_OVERHEAD = 8 + len(MARKER) + _FACTS.size + 8


@dataclass(frozen=True)
class Normalised:
    """What a normalised file holds: its duration in seconds and its frame size (None for audio)."""

    duration: float
    size: tuple[int, int] | None


def read_normalised(path: Path) -> Normalised | None:
    """What :func:`normalise` recorded in ``path``'s last box; None if it did not write the file."""
    path = Path(path)
    try:
        with open(path, "rb") as handle:
            end = handle.seek(0, os.SEEK_END)
            if end < 8:
                return None
            handle.seek(end - 8)
            offset = int.from_bytes(handle.read(8), "big")  # where our box begins, stored at its end
            if not 0 < offset < end - _OVERHEAD:
                return None
            handle.seek(offset)
            head = handle.read(_OVERHEAD - 8)
    except OSError:
        return None
    if head[4:8] != b"free" or not head[8:].startswith(MARKER) or int.from_bytes(head[:4], "big") != end - offset:
        return None
    seconds, width, height = _FACTS.unpack(head[8 + len(MARKER) :])
    return Normalised(seconds, (width, height) if width else None)


def normalise(source: Path, target: Path, modality: str) -> Normalised:
    """Re-encode ``source`` as the canonical file of ``modality`` at ``target``.

    Raises ``ValueError`` naming the file when ffmpeg cannot read it or it lacks the streams the
    modality needs.
    """
    import imageio_ffmpeg

    from synthesis.media import probe_media

    source, target = Path(source), Path(target)
    try:
        facts = probe_media(source)
    except ValueError:
        raise ValueError(f"{source.name}: not a media file ffmpeg can read") from None
    if modality != "audio" and not facts["has_video"]:
        raise ValueError(f"{source.name}: has no video stream but modality is {modality!r}")
    if modality == "av" and not facts["has_audio"]:
        raise ValueError(f"{source.name}: has no audio stream but modality is 'av' (use 'video' for silent clips)")
    if modality == "audio" and facts["has_video"]:
        raise ValueError(f"{source.name}: has a video stream but modality is 'audio'")
    if modality == "audio" and not facts["has_audio"]:
        raise ValueError(f"{source.name}: has no audio stream but modality is 'audio'")
    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error", "-y", "-i", str(source)]
    command += ["-map_metadata", "-1", "-map_chapters", "-1", "-sn", "-dn", "-fflags", "+bitexact"]
    video_bits = 0
    if modality == "audio":
        command += ["-map", "0:a:0", "-vn"]
    else:
        width, height = (v - v % 2 for v in facts["size"])
        fps = _frame_rate(source)
        duration = _video_duration(source, fps)
        video_bits = max(MIN_VIDEO_BITS, int(BITS_PER_PIXEL * width * height * fps))
        command += ["-map", "0:v:0", "-t", f"{duration:.6f}", "-vf", f"crop={width}:{height}:0:0"]
        # Constant bit rate with filler (x264's CBR HRD): the video stream's size, not only the
        # file's, is the same for every system's clip of a duration.
        command += ["-c:v", "libx264", "-pix_fmt", "yuv420p", "-preset", "veryfast", "-x264-params", "nal-hrd=cbr"]
        rate = str(video_bits)
        command += ["-b:v", rate, "-minrate", rate, "-maxrate", rate, "-bufsize", rate, "-flags:v", "+bitexact"]
        if modality == "av":
            command += ["-map", "0:a:0"]
        else:
            command += ["-an"]
    if modality != "video":
        command += ["-c:a", "aac", "-b:a", str(AUDIO_BITS), "-ac", "1", "-ar", str(AUDIO_RATE), "-flags:a", "+bitexact"]
    staged = target.with_name(f".{target.name}.encoding{target.suffix}")
    command += ["-movflags", "+faststart", "-f", "mp4" if modality != "audio" else "ipod", str(staged)]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=600)
        if result.returncode != 0:
            reason = (result.stderr.strip().splitlines() or ["ffmpeg failed"])[-1]
            raise ValueError(f"{source.name}: cannot be re-encoded ({reason})")
        out = probe_media(staged)
        facts = Normalised(
            out["duration"] if modality == "audio" else duration, None if modality == "audio" else (width, height)
        )
        _pad(staged, _target_size(facts.duration, video_bits, modality), facts)
        staged.replace(target)
    finally:
        staged.unlink(missing_ok=True)
    return facts


def _target_size(seconds: float, video_bits: int, modality: str) -> int:
    """The padded size: the bit-rate ceilings times the duration, plus the header's room."""
    bits = video_bits + (AUDIO_BITS * 1.15 if modality != "video" else 0)  # AAC overshoots its rate a little
    return HEADER_BYTES + math.ceil(seconds * (bits / 8 + HEADER_BYTES_PER_SECOND))


def _pad(path: Path, size: int, facts: Normalised) -> None:
    """Append our ``free`` box, bringing the file to ``size`` bytes (to the next 64 KiB step if the
    encode overshot the ceiling, which the VBV buffer should not allow)."""
    current = path.stat().st_size
    if current + _OVERHEAD > size:
        step = 64 * 1024
        size = (current + _OVERHEAD + step - 1) // step * step
    box = size - current
    width, height = facts.size or (0, 0)
    payload = MARKER + _FACTS.pack(facts.duration, width, height) + bytes(box - _OVERHEAD) + struct.pack(">Q", current)
    with open(path, "ab") as handle:
        handle.write(struct.pack(">I", box) + b"free" + payload)


def _frame_rate(path: Path) -> float:
    from synthesis.media import video_info

    fps = video_info(path).get("fps")
    if not fps or not math.isfinite(fps) or fps <= 0:
        raise ValueError(f"{path.name}: its frame rate cannot be read")
    return float(fps)


def _video_duration(path: Path, fps: float) -> float:
    """The video stream's duration as whole frames: frames counted by decoding, over the rate."""
    from synthesis.media import probe

    frames = probe(path)["frames"]
    if frames <= 0:
        raise ValueError(f"{path.name}: its video has no frames")
    return frames / fps

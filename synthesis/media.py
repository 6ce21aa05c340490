"""Writing audio and video: WAV files, and H.264 MP4 through imageio-ffmpeg's bundled ffmpeg."""

from __future__ import annotations

import wave
from collections.abc import Iterable, Iterator
from pathlib import Path

import cv2
import numpy as np

# x264 at superfast with macroblock-tree rate control and a 10-frame lookahead put back (both are
# what veryfast has over superfast for a static-camera talking head): 30% less encoder CPU than
# veryfast for 20% larger files at the same CRF (PSNR 45.6 against 45.9 dB on the 10 s benchmark
# sentence); plain superfast doubles the size.
X264_PARAMS = "mbtree=1:rc-lookahead=10"
# Frames up to this many pixels get one encoder thread: the renderer keeps the other core busy,
# and x264's frame threads only pre-empt it (0.50 s against 0.51-0.61 s for `say` at 256x256).
# Larger frames (an imported recording) leave x264 its own thread count.
SINGLE_THREAD_PIXELS = 512 * 512


def x264_options(size: tuple[int, int]) -> list[str]:
    """ffmpeg's output options for libx264 at a frame size (width, height)."""
    params = X264_PARAMS + (":threads=1" if size[0] * size[1] <= SINGLE_THREAD_PIXELS else "")
    return ["-preset", "superfast", "-x264-params", params]


# ffmpeg's AAC with the fast coder: half the CPU of the default two-loop search, and on espeak's
# 22 kHz speech at 96 kb/s no worse (SNR 40.5 dB against 39.3 dB after decoding).
AAC_OPTIONS = ["-b:a", "96k", "-aac_coder", "fast"]


def write_wav(path: Path, audio: np.ndarray, sample_rate: int) -> None:
    """Write 16-bit mono PCM.

    Parameters
    ----------
    audio : ndarray of shape (n_samples,), int16
    """
    audio = np.asarray(audio)
    if audio.dtype != np.int16:
        raise ValueError(f"audio dtype {audio.dtype} must be int16")
    with wave.open(str(path), "wb") as handle:
        handle.setnchannels(1)
        handle.setsampwidth(2)
        handle.setframerate(int(sample_rate))
        handle.writeframes(audio.tobytes())


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    """Read 16-bit mono PCM: (audio of shape (n_samples,) int16, sample_rate)."""
    with wave.open(str(path), "rb") as handle:
        if handle.getsampwidth() != 2 or handle.getnchannels() != 1:
            raise ValueError(f"{path} is not 16-bit mono PCM")
        return np.frombuffer(handle.readframes(handle.getnframes()), np.int16).copy(), handle.getframerate()


class VideoWriter:
    """Stream RGB frames into an H.264 (yuv420p) MP4 with +faststart, optionally muxing AAC audio.

    Parameters
    ----------
    path : Path
    size : (width, height)
        Both multiples of 2 (yuv420p); the frames must have this size.
    fps : float
    audio : Path, optional
        A WAV file to mux as AAC.
    crf : int
        x264 constant rate factor (lower is better; 18 is visually lossless).
    """

    def __init__(self, path: Path, size: tuple[int, int], fps: float, audio: Path | None = None, crf: int = 18):
        import imageio_ffmpeg

        width, height = size
        if width % 2 or height % 2:
            raise ValueError(f"{size=} must be even in both dimensions for yuv420p")
        self.size = (int(width), int(height))
        self._writer = imageio_ffmpeg.write_frames(
            str(path),
            self.size,
            fps=fps,
            codec="libx264",
            # Frames arrive as planar YUV 4:2:0, converted here by OpenCV: ffmpeg's own RGB
            # conversion would cost the encoder's process more than the conversion costs this one,
            # and the pipe carries half the bytes.
            pix_fmt_in="yuv420p",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=["-crf", str(crf), *x264_options(self.size), "-movflags", "+faststart"]
            + (AAC_OPTIONS if audio else []),
            audio_path=str(audio) if audio else None,
            audio_codec="aac" if audio else None,
        )
        self._writer.send(None)
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        """Append one frame: ndarray of shape (height, width, 3), uint8 RGB."""
        if frame.shape != (self.size[1], self.size[0], 3) or frame.dtype != np.uint8:
            raise ValueError(f"frame of shape {frame.shape} {frame.dtype} must be {self.size[::-1]} x 3 uint8")
        self._writer.send(cv2.cvtColor(frame, cv2.COLOR_RGB2YUV_I420))
        self.frames += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_video(path: Path, frames: Iterable[np.ndarray], fps: float, audio: Path | None = None) -> int:
    """Write all ``frames`` to ``path``; returns the number written."""
    writer = None
    for frame in frames:
        if writer is None:
            writer = VideoWriter(path, (frame.shape[1], frame.shape[0]), fps, audio)
        writer.write(frame)
    if writer is None:
        raise ValueError("no frames to write")
    writer.close()
    return writer.frames


def probe(path: Path) -> dict:
    """Stream facts of a media file from ffmpeg's own report: codecs, size, duration, frame count.

    Returns
    -------
    dict with ``video_codec``, ``pix_fmt``, ``size``, ``fps``, ``audio_codec`` (or None), ``duration``
    (seconds, from the container) and ``frames`` (decoded).
    """
    import re
    import subprocess

    import imageio_ffmpeg

    exe = imageio_ffmpeg.get_ffmpeg_exe()
    result = subprocess.run(
        [exe, "-hide_banner", "-i", str(path), "-map", "0:v:0", "-f", "null", "-"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    log = result.stderr
    video = re.search(r"Video: (\w+)[^,]*, (\w+)[^,]*(?:\([^)]*\))?, (\d+)x(\d+)", log)
    fps = re.search(r"(\d+(?:\.\d+)?) fps", log)
    audio = re.search(r"Audio: (\w+)", log)
    duration = re.search(r"Duration: (\d+):(\d+):(\d+\.\d+)", log)
    frames = re.findall(r"frame=\s*(\d+)", log)
    if not video:
        raise ValueError(f"{path}: no video stream found")
    h, m, s = duration.groups() if duration else (0, 0, 0)
    return {
        "video_codec": video.group(1),
        "pix_fmt": video.group(2),
        "size": (int(video.group(3)), int(video.group(4))),
        "fps": float(fps.group(1)) if fps else None,
        "audio_codec": audio.group(1) if audio else None,
        "duration": int(h) * 3600 + int(m) * 60 + float(s),
        "frames": int(frames[-1]) if frames else 0,
    }


def probe_media(path: Path) -> dict:
    """Duration and streams of any media file ffmpeg reads, audio-only files included.

    Returns
    -------
    dict with ``duration`` (seconds), ``has_video``, ``has_audio`` and ``size`` ((width, height)
    or None). Raises ``ValueError`` naming the file when ffmpeg finds no media in it.
    """
    import re
    import subprocess

    import imageio_ffmpeg

    result = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True, text=True, timeout=60
    )
    log = result.stderr
    duration = re.search(r"Duration: (\d+):(\d+):(\d+\.\d+)", log)
    video = re.search(r"Stream #\S+.*Video: .*?, (\d+)x(\d+)", log)
    has_audio = re.search(r"Stream #\S+.*Audio: ", log) is not None
    if not duration or (video is None and not has_audio):
        raise ValueError(f"{path}: not a media file ffmpeg can read")
    h, m, s = duration.groups()
    return {
        "duration": int(h) * 3600 + int(m) * 60 + float(s),
        "has_video": video is not None,
        "has_audio": has_audio,
        "size": (int(video.group(1)), int(video.group(2))) if video else None,
    }


def read_video(path: Path) -> np.ndarray:
    """All frames of a video: ndarray of shape (n_frames, height, width, 3), uint8 RGB."""
    _, frames = stream_video(path)
    frames = list(frames)
    if not frames:
        raise ValueError(f"{path}: has no video frames")
    return np.stack(frames)


def stream_video(path: Path) -> tuple[dict, Iterator[np.ndarray]]:
    """A video's properties and its frames one at a time (uint8 RGB, (height, width, 3)).

    Returns
    -------
    info : dict
        As :func:`video_info`.
    frames : iterator of ndarray
    """
    reader, info = _open_reader(path)
    width, height = info["size"]

    def frames() -> Iterator[np.ndarray]:
        try:
            for frame in reader:
                yield np.frombuffer(frame, np.uint8).reshape(height, width, 3)
        finally:
            reader.close()

    return info, frames()


def video_info(path: Path) -> dict:
    """A video's ``fps`` (float), ``size`` ((width, height)) and ``frames`` (an estimate from its
    duration), read from its header; the decoder is stopped straight away."""
    reader, info = _open_reader(path)
    reader.close()
    return info


def _open_reader(path: Path):
    """imageio-ffmpeg's frame reader, started, and the video's properties."""
    import imageio_ffmpeg

    try:
        reader = imageio_ffmpeg.read_frames(str(path))
        meta = next(reader)
    except (OSError, StopIteration, RuntimeError) as error:
        raise ValueError(f"{path}: cannot be read as a video ({str(error).splitlines()[0]})") from error
    fps = float(meta.get("fps") or 0)
    if fps <= 0:
        reader.close()
        raise ValueError(f"{path}: has no frame rate")
    frames = int(round(float(meta.get("duration") or 0) * fps))
    return reader, {"fps": fps, "size": tuple(meta["size"]), "frames": frames}


def read_audio(path: Path, sample_rate: int = 16000) -> np.ndarray:
    """The first audio track of a media file, mono at ``sample_rate``: ndarray (n,), int16.

    Raises ValueError when the file has no audio.
    """
    import subprocess

    import imageio_ffmpeg

    command = [
        imageio_ffmpeg.get_ffmpeg_exe(),
        "-v",
        "error",
        "-i",
        str(path),
        "-vn",
        "-ac",
        "1",
        "-ar",
        str(sample_rate),
        "-f",
        "s16le",
        "-",
    ]
    result = subprocess.run(command, capture_output=True, check=False)
    if result.returncode != 0 or not result.stdout:
        reason = result.stderr.decode(errors="replace").strip().splitlines()
        raise ValueError(f"{path}: has no readable audio track ({reason[-1] if reason else 'empty'})")
    return np.frombuffer(result.stdout, np.int16).copy()

"""Writing a synthesis to disk: MP4 (H.264 + AAC, +faststart), silent MP4, WAV or M4A; atomically."""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

from synthesis.media import AAC_OPTIONS, VideoWriter, write_wav


def write_synthesis(result, path: Path, modality: str = "av") -> None:
    """Write ``result`` (a ``voice.Synthesis``) to ``path`` via a temporary file beside it."""
    path = Path(path)
    with tempfile.TemporaryDirectory(prefix=".synthesis.", dir=path.parent) as scratch:
        scratch = Path(scratch)
        wav = scratch / "speech.wav"
        staged = scratch / f"out{path.suffix.lower()}"
        size = (result.size, result.size)
        if modality == "av" and getattr(result, "audio_pending", False):
            # The voice is still speaking: render and encode the picture meanwhile, then mux.
            silent = scratch / "picture.mp4"
            with VideoWriter(silent, size, result.fps) as out:
                for frame in result.frames():
                    out.write(frame)
            write_wav(wav, result.audio, result.sample_rate)
            _mux(silent, wav, staged)
            os.replace(staged, path)
            return
        if modality != "video":
            write_wav(wav, result.audio, result.sample_rate)
        if modality == "audio":
            if path.suffix.lower() == ".wav":
                os.replace(wav, staged)
            else:
                _encode_m4a(wav, staged)
        else:
            with VideoWriter(staged, size, result.fps, wav if modality == "av" else None) as out:
                for frame in result.frames():
                    out.write(frame)
        os.replace(staged, path)


def _mux(video: Path, wav: Path, out: Path) -> None:
    """``video``'s H.264 stream as it is, with ``wav`` as AAC, into a faststart MP4."""
    _encode_aac([video, wav], out, ["-map", "0:v", "-map", "1:a", "-c:v", "copy"])


def _encode_m4a(wav: Path, out: Path) -> None:
    _encode_aac([wav], out)


def _encode_aac(inputs: list[Path], out: Path, options: list[str] = ()) -> None:
    """ffmpeg from ``inputs`` to ``out`` with the sound as AAC (the project's settings) and the
    index at the front (faststart), after ``options``."""
    import imageio_ffmpeg

    sources = [argument for path in inputs for argument in ("-i", str(path))]
    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-nostdin",
            "-loglevel",
            "error",
            "-y",
            *sources,
            *options,
            "-c:a",
            "aac",
            *AAC_OPTIONS,
            "-movflags",
            "+faststart",
            str(out),
        ],
        check=True,
    )

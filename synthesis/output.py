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
        write_wav(wav, result.audio, result.sample_rate)
        staged = scratch / f"out{path.suffix.lower()}"
        if modality == "audio":
            if path.suffix.lower() == ".wav":
                os.replace(wav, staged)
            else:
                _encode_m4a(wav, staged)
        else:
            with VideoWriter(staged, (result.size, result.size), result.fps, wav if modality == "av" else None) as out:
                for frame in result.frames():
                    out.write(frame)
        os.replace(staged, path)


def _encode_m4a(wav: Path, out: Path) -> None:
    import imageio_ffmpeg

    subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-nostdin",
            "-loglevel",
            "error",
            "-y",
            "-i",
            str(wav),
            "-c:a",
            "aac",
            *AAC_OPTIONS,
            "-movflags",
            "+faststart",
            str(out),
        ],
        check=True,
    )

"""Writing a synthesis to disk: MP4 (H.264 + AAC, +faststart), silent MP4, WAV or M4A; atomically."""

from __future__ import annotations

import os
import subprocess
import tempfile
from concurrent.futures import Future, ThreadPoolExecutor, wait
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
            # The voice is still speaking: render and encode the picture meanwhile, encode the
            # sound as soon as it is there (ffmpeg on the other core, while frames are still
            # rendered), then put the two streams together as they are.
            silent, sound = scratch / "picture.mp4", scratch / "speech.m4a"
            encoding = None
            try:
                with VideoWriter(silent, size, result.fps) as out:
                    for frame in result.frames():
                        out.write(frame)
                        if encoding is None and not result.audio_pending:
                            encoding = _start_sound(result, wav, sound)
            finally:
                if encoding is not None:  # let it finish before its directory goes
                    wait([encoding])
            (encoding or _start_sound(result, wav, sound)).result()
            _mux(silent, sound, staged)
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


def _start_sound(result, wav: Path, out: Path) -> Future:
    """Encode ``result``'s audio as AAC into ``out`` in a thread of its own (ffmpeg's work does not
    hold the interpreter): a future whose ``result()`` raises what the encoding raised."""

    def encode() -> None:
        write_wav(wav, result.audio, result.sample_rate)
        _encode_m4a(wav, out)

    pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="vtts-sound")
    future = pool.submit(encode)
    pool.shutdown(wait=False)  # the thread ends with its one task
    return future


def _mux(video: Path, sound: Path, out: Path) -> None:
    """``video``'s H.264 stream and ``sound``'s AAC stream, both as they are, into a faststart MP4:
    joined in this process (``synthesis.mp4join``: the same packets and timestamps as ffmpeg's
    stream copy, without a process's start at the end of every clip), by ffmpeg for files the
    joiner does not take apart."""
    from synthesis.mp4join import Unsupported, join

    try:
        join(video, sound, out)
    except Unsupported:
        _ffmpeg([video, sound], out, ["-map", "0:v", "-map", "1:a", "-c", "copy"])


def _encode_m4a(wav: Path, out: Path) -> None:
    """``wav`` as AAC (the project's settings) in a faststart M4A."""
    _ffmpeg([wav], out, ["-c:a", "aac", *AAC_OPTIONS])


def _ffmpeg(inputs: list[Path], out: Path, options: list[str]) -> None:
    """ffmpeg from ``inputs`` to ``out`` with ``options`` and the index at the front (faststart)."""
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
            "-movflags",
            "+faststart",
            str(out),
        ],
        check=True,
    )

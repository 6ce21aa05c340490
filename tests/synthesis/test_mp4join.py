"""The in-process MP4 join against ffmpeg's own stream copy of the same two files."""

import struct
import subprocess

import imageio_ffmpeg
import numpy as np
import pytest

from synthesis import output
from synthesis.media import VideoWriter, probe, write_wav
from synthesis.mp4join import CHUNK_SECONDS, Unsupported, join


def packets(path) -> list[str]:
    """ffmpeg's checksum and timestamps of every packet of every stream (framemd5, stream copy)."""
    run = subprocess.run(
        [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-v",
            "error",
            "-i",
            str(path),
            "-map",
            "0",
            "-c",
            "copy",
            "-f",
            "framemd5",
            "-",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    return [line for line in run.stdout.splitlines() if not line.startswith("#")]


def movie_seconds(path) -> float:
    """The movie header's duration (mvhd, version 0)."""
    data = path.read_bytes()
    at = data.index(b"mvhd")
    timescale, duration = struct.unpack_from(">II", data, at + 16)
    return duration / timescale


def top_boxes(path) -> list[bytes]:
    data, kinds, offset = path.read_bytes(), [], 0
    while offset < len(data):
        size, kind = struct.unpack_from(">I4s", data, offset)
        kinds.append(kind)
        offset += size
    return kinds


@pytest.fixture
def streams(tmp_path, rng):
    """A 3.4 s picture (H.264 MP4) and sound (AAC M4A) as synthesis.output makes them."""
    video = tmp_path / "picture.mp4"
    with VideoWriter(video, (64, 48), 25) as writer:
        for i in range(85):
            frame = np.full((48, 64, 3), (i * 3) % 256, np.uint8)
            frame[:, : 1 + i % 64] = rng.integers(0, 255, (48, 1 + i % 64, 3), dtype=np.uint8)
            writer.write(frame)
    rate = 22050
    t = np.arange(int(3.4 * rate)) / rate
    wav = tmp_path / "speech.wav"
    write_wav(wav, (8000 * np.sin(2 * np.pi * 220 * t) * (t < 3.1)).astype(np.int16), rate)
    sound = tmp_path / "speech.m4a"
    output._encode_m4a(wav, sound)
    return video, sound


def test_the_join_has_ffmpegs_packets_and_timestamps(streams, tmp_path):
    video, sound = streams
    ours, theirs = tmp_path / "ours.mp4", tmp_path / "theirs.mp4"
    join(video, sound, ours)
    output._ffmpeg([video, sound], theirs, ["-map", "0:v", "-map", "1:a", "-c", "copy"])
    assert packets(ours) == packets(theirs)
    assert probe(ours) == probe(theirs)
    # The movie as long as its longest track as presented, not the sound's media with its priming.
    assert movie_seconds(ours) == pytest.approx(movie_seconds(theirs), abs=1e-3)
    # faststart: the movie box before the media data
    assert top_boxes(ours) == [b"ftyp", b"moov", b"mdat"]


def test_samples_are_interleaved_in_chunks_of_about_a_second(streams, tmp_path):
    video, sound = streams
    ours = tmp_path / "ours.mp4"
    join(video, sound, ours)
    data = ours.read_bytes()
    offsets = []
    for start in [i for i in range(len(data) - 4) if data[i : i + 4] == b"stco"]:
        (count,) = struct.unpack_from(">I", data, start + 8)
        offsets.append(list(struct.unpack_from(f">{count}I", data, start + 12)))
    picture, speech = offsets
    # 3.4 s in windows of CHUNK_SECONDS: a chunk per window and track, each window's picture first.
    windows = int(np.ceil(3.4 / CHUNK_SECONDS))
    assert len(picture) == len(speech) == windows
    assert all(p < s for p, s in zip(picture, speech, strict=True))
    assert all(s < p for s, p in zip(speech, picture[1:], strict=False))


def test_files_it_does_not_take_apart_are_refused_and_ffmpeg_joins_them(streams, tmp_path):
    video, sound = streams
    two_tracks = tmp_path / "av.mp4"
    output._ffmpeg([video, sound], two_tracks, ["-map", "0:v", "-map", "1:a", "-c", "copy"])
    with pytest.raises(Unsupported, match="2 tracks"):
        join(two_tracks, sound, tmp_path / "out.mp4")
    truncated = tmp_path / "truncated.mp4"
    truncated.write_bytes(video.read_bytes()[:-500])
    with pytest.raises(Unsupported):
        join(truncated, sound, tmp_path / "out.mp4")
    # output._mux falls back to ffmpeg's stream copy, which takes the two-track file's video.
    out = tmp_path / "fallback.mp4"
    output._mux(two_tracks, sound, out)
    assert probe(out)["audio_codec"] == "aac" and probe(out)["frames"] == 85

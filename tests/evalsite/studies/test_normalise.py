"""Stimuli re-encoded on the way in: one format per modality, no metadata, size set by duration."""

from __future__ import annotations

import re
import subprocess

import imageio_ffmpeg
import pytest

from evalsite.studies.normalise import normalise, read_normalised
from synthesis.media import probe, probe_media
from tests.evalsite.factories import make_clip

FFMPEG = imageio_ffmpeg.get_ffmpeg_exe()


def tagged(source, target, **tags):
    options = [x for k, v in tags.items() for x in ("-metadata", f"{k}={v}")]
    subprocess.run(
        [FFMPEG, "-loglevel", "error", "-y", "-i", str(source), "-c", "copy", *options, str(target)], check=True
    )
    return target


def report(path) -> str:
    return subprocess.run([FFMPEG, "-hide_banner", "-i", str(path)], capture_output=True, text=True).stderr


@pytest.fixture(scope="module")
def clips(tmp_path_factory):
    root = tmp_path_factory.mktemp("normalise")
    blue = make_clip(root / "blue.mp4", 1.2, colour=(90, 120, 200))
    busy = make_clip(root / "busy.mp4", 1.2, size=96, colour=(250, 20, 20))
    tags = {"title": "System FULL", "artist": "lab", "comment": "the original"}
    return root, tagged(blue, root / "tagged.mp4", **tags), busy


@pytest.fixture(scope="module")
def tagged_audio(clips):
    root = clips[0]
    tone = make_clip(root / "tone.wav", 1.2, video=False)
    out = root / "tagged.m4a"
    options = ["-metadata", "title=System FULL", "-metadata", "artist=lab", "-metadata", "comment=the original"]
    subprocess.run([FFMPEG, "-loglevel", "error", "-y", "-i", str(tone), "-c:a", "aac", *options, str(out)], check=True)
    return out


def test_tags_are_gone_and_the_format_is_the_modalitys(clips, tagged_audio, tmp_path):
    _, video, _ = clips
    assert "System FULL" in report(video) and "System FULL" in report(tagged_audio)
    for modality, suffix in [("av", ".mp4"), ("video", ".mp4"), ("audio", ".m4a")]:
        source = tagged_audio if modality == "audio" else video
        out = tmp_path / f"out{suffix}"
        facts = normalise(source, out, modality)
        text = report(out)
        for leak in ("System FULL", "artist", "comment", "title"):
            assert leak not in text, (modality, leak)
        assert not re.search(r"Lav[fc]\d", text), text  # no encoder versions (bit-exact muxing)
        streams = probe_media(out)
        assert streams["has_video"] == (modality != "audio") and streams["has_audio"] == (modality != "video")
        if modality != "audio":
            info = probe(out)
            assert (info["video_codec"], info["pix_fmt"]) == ("h264", "yuv420p")
            assert info["frames"] == 30 and facts.duration == pytest.approx(30 / 25)
        assert read_normalised(out) == facts


def test_the_size_depends_on_duration_not_content(clips, tmp_path):
    root, plain, busy = clips
    # Same duration and frame size, different pictures: the same number of bytes.
    other = make_clip(root / "other.mp4", 1.2, colour=(10, 250, 10))
    a = normalise(plain, tmp_path / "a.mp4", "av")
    b = normalise(other, tmp_path / "b.mp4", "av")
    assert a == b and (tmp_path / "a.mp4").stat().st_size == (tmp_path / "b.mp4").stat().st_size
    # A longer clip is larger (size follows duration).
    longer = make_clip(root / "longer.mp4", 2.0)
    normalise(longer, tmp_path / "c.mp4", "av")
    assert (tmp_path / "c.mp4").stat().st_size > (tmp_path / "a.mp4").stat().st_size
    # The file plays: every frame decodes.
    assert probe(tmp_path / "a.mp4")["frames"] == 30
    del busy


def test_only_our_own_box_is_recognised(clips, tmp_path):
    _, source, _ = clips
    assert read_normalised(source) is None
    out = tmp_path / "out.mp4"
    normalise(source, out, "av")
    data = bytearray(out.read_bytes())
    data[-30] ^= 0xFF  # damage inside the padding is fine
    (tmp_path / "padding.mp4").write_bytes(data)
    assert read_normalised(tmp_path / "padding.mp4") is not None
    (tmp_path / "cut.mp4").write_bytes(bytes(data[:-1]))  # truncated: the box no longer ends the file
    assert read_normalised(tmp_path / "cut.mp4") is None
    (tmp_path / "tiny.mp4").write_bytes(b"abc")
    assert read_normalised(tmp_path / "tiny.mp4") is None


def test_streams_the_modality_needs_are_required(clips, tmp_path):
    root, source, _ = clips
    silent = make_clip(root / "silent.mp4", 0.4, audio=False)
    with pytest.raises(ValueError, match="no audio stream but modality is 'av'"):
        normalise(silent, tmp_path / "x.mp4", "av")
    with pytest.raises(ValueError, match="has a video stream but modality is 'audio'"):
        normalise(source, tmp_path / "x.m4a", "audio")
    (root / "junk.mp4").write_bytes(b"not media")
    with pytest.raises(ValueError, match=r"junk\.mp4"):
        normalise(root / "junk.mp4", tmp_path / "x.mp4", "video")
    assert not list(tmp_path.iterdir())  # nothing left behind

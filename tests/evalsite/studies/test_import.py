"""Importing other systems' files from a manifest, rescaled to a common face height."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from evalsite.studies.importing import face_height, read_manifest, stimuli_import
from evalsite.studies.models import Stimulus
from synthesis.media import VideoWriter, write_wav
from tests.evalsite.factories import make_clip
from tests.evalsite.helpers import ROOT, manage

pytestmark = pytest.mark.django_db


@pytest.fixture(scope="module")
def face_video(tmp_path_factory):
    """A 1-s clip of the (public-domain) astronaut photograph."""
    image = cv2.cvtColor(cv2.imread(str(ROOT / "fixtures" / "identity" / "astronaut.png")), cv2.COLOR_BGR2RGB)
    frame = np.ascontiguousarray(cv2.resize(image[:360, 40:400], (360, 360)))
    out = tmp_path_factory.mktemp("faces") / "astronaut.mp4"
    wav = out.with_suffix(".wav")
    write_wav(wav, np.zeros(16000, np.int16), 16000)
    with VideoWriter(out, (360, 360), 25, wav) as writer:
        for _ in range(25):
            writer.write(frame)
    return out


def manifest(tmp_path, rows):
    path = tmp_path / "manifest.csv"
    path.write_text("file,system,sentence,text,emotion,modality\n" + "\n".join(rows) + "\n")
    return path


@pytest.mark.slow
def test_videos_are_scaled_to_the_face_height(face_video, tmp_path, media_root):
    original = face_height(face_video)
    assert original is not None and original > 60
    (tmp_path / "clip.mp4").write_bytes(face_video.read_bytes())
    rows = read_manifest(manifest(tmp_path, ["clip.mp4,other-group,s1,The first sentence.,happy,av"]))
    [stimulus] = stimuli_import(rows=rows, face_px=150)
    scaled = face_height(stimulus.file.path)
    assert scaled == pytest.approx(150, rel=0.12)
    assert stimulus.width == stimulus.height and abs(stimulus.width - 360 * 150 / original) <= 2
    assert stimulus.system.slug == "other-group" and stimulus.sentence.text == "The first sentence."


def test_every_bad_row_is_named_and_nothing_is_imported(tmp_path, media_root, clip_library):
    (tmp_path / "ok.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    rows = [
        "ok.mp4,sys,s1,Text.,happy,av",
        "missing.mp4,sys,s2,Text.,happy,av",
        "ok.mp4,sys,s3,Text.,joy,av",
        "ok.mp4,sys,s4,,sad,stereo",
    ]
    with pytest.raises(ValueError) as error:
        read_manifest(manifest(tmp_path, rows))
    text = str(error.value)
    for fragment in [
        "line 3: no file 'missing.mp4'",
        "line 4: emotion 'joy'",
        "line 5: modality 'stereo'",
        "line 5: sentence 's4' is new",
    ]:
        assert fragment in text
    assert Stimulus.objects.count() == 0


def test_a_failure_part_way_rolls_back_rows_and_files(tmp_path, media_root, clip_library):
    (tmp_path / "ok.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    # Declared "av" but silent: refused when probed, after the first row's file was copied.
    make_clip(tmp_path / "silent.mp4", 0.2, audio=False)
    rows = read_manifest(manifest(tmp_path, ["ok.mp4,sys,s1,Text.,happy,av", "silent.mp4,sys,s2,Text.,happy,av"]))
    with pytest.raises(ValueError, match=r"line 3: .*no audio stream"):
        stimuli_import(rows=rows)
    assert Stimulus.objects.count() == 0
    assert not list((media_root / "stimuli").glob("*.mp4"))


def test_no_face_no_scaling(tmp_path, media_root, clip_library):
    (tmp_path / "square.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    rows = read_manifest(manifest(tmp_path, ["square.mp4,sys,s1,Text.,happy,av"]))
    with pytest.raises(ValueError, match=r"no face found in square\.mp4"):
        stimuli_import(rows=rows, face_px=200)


@pytest.mark.slow
def test_import_command(tmp_path, clip_library):
    (tmp_path / "a.wav").write_bytes(clip_library.clip("audio", 0.2).read_bytes())
    path = manifest(tmp_path, ["a.wav,published,s1,A sentence.,sad,audio"])
    env = {
        "DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}",
        "DJANGO_MEDIA_ROOT": str(tmp_path / "media"),
        "DJANGO_SECRET_KEY": "k" * 50,
    }
    assert manage("migrate", env=env).returncode == 0
    result = manage("import_stimuli", str(path), env=env)
    assert result.returncode == 0 and "imported 1 stimuli" in result.stdout, result.stderr
    bad = manage("import_stimuli", str(tmp_path / "nope.csv"), env=env)
    assert bad.returncode == 2 and "cannot read" in bad.stderr and "Traceback" not in bad.stderr


def test_a_full_disk_is_a_clear_error_and_leaves_nothing(tmp_path, media_root, clip_library, monkeypatch):
    import errno
    import shutil

    (tmp_path / "ok.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    (tmp_path / "ok2.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    rows = read_manifest(manifest(tmp_path, ["ok.mp4,sys,s1,Text.,happy,av", "ok2.mp4,sys,s2,Text.,happy,av"]))
    real_copy, calls = shutil.copyfileobj, []

    def copy_until_full(source, target, *args):
        # The boundary: the second file meets a full disk part-way (the real copy runs first).
        calls.append(1)
        if len(calls) == 2:
            target.write(source.read(100))
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_copy(source, target, *args)

    monkeypatch.setattr(shutil, "copyfileobj", copy_until_full)
    with pytest.raises(OSError, match=r"cannot store ok2\.mp4 in .*: No space left on device"):
        stimuli_import(rows=rows)
    assert Stimulus.objects.count() == 0
    assert list((media_root / "stimuli").iterdir()) == []  # neither the first file nor a partial second


@pytest.fixture
def mounted_stimuli(media_root):
    """A real file system of its own at MEDIA_ROOT/stimuli (a small tmpfs), for full-disk and
    read-only tests; ``mount(size=..., read_only=...)`` (re)mounts it. Needs mount privileges."""
    import subprocess

    where = media_root / "stimuli"
    where.mkdir(parents=True)
    mounted = []

    def mount(size: int, read_only: bool = False) -> Path:
        options = f"size={size}" + (",ro" if read_only else "")
        command = ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)]
        if mounted:
            command = ["mount", "-o", f"remount,{options}", str(where)]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            pytest.skip(f"cannot mount a file system here: {done.stderr.strip()}")
        mounted.append(where)
        return where

    yield mount
    if mounted:
        subprocess.run(["umount", "-l", str(where)], check=True)


@pytest.mark.slow
def test_a_read_only_media_directory_is_a_clear_error_and_leaves_nothing(tmp_path, clip_library, mounted_stimuli):
    (tmp_path / "ok.mp4").write_bytes(clip_library.clip("av", 0.2).read_bytes())
    rows = read_manifest(manifest(tmp_path, ["ok.mp4,sys,s1,Text.,happy,av"]))
    stimuli = mounted_stimuli(size=1 << 20, read_only=True)  # a real read-only file system: root too is refused
    with pytest.raises(OSError, match=r"cannot store ok\.mp4 in .*stimuli: Read-only file system"):
        stimuli_import(rows=rows)
    assert Stimulus.objects.count() == 0 and list(stimuli.iterdir()) == []
    # The command says so in one line and exits 2.
    env = {
        "DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}",
        "DJANGO_MEDIA_ROOT": str(stimuli.parent),
        "DJANGO_SECRET_KEY": "k" * 50,
    }
    assert manage("migrate", env=env).returncode == 0
    refused = manage("import_stimuli", str(tmp_path / "manifest.csv"), env=env)
    message = [line for line in refused.stderr.splitlines() if "nothing imported" in line]
    assert refused.returncode == 2 and "Traceback" not in refused.stderr, refused.stderr
    assert message == [f"CommandError: nothing imported: cannot store ok.mp4 in {stimuli}: Read-only file system"]


def test_a_really_full_disk_is_a_clear_error_and_leaves_nothing(tmp_path, clip_library, mounted_stimuli):
    clip = clip_library.clip("av", 0.2).read_bytes()
    for name in ("ok.mp4", "ok2.mp4"):
        (tmp_path / name).write_bytes(clip)
    rows = read_manifest(manifest(tmp_path, ["ok.mp4,sys,s1,Text.,happy,av", "ok2.mp4,sys,s2,Text.,happy,av"]))
    page = 4096
    # Room for the first clip and part of the second: the second meets a full disk mid-copy.
    stimuli = mounted_stimuli(size=(len(clip) * 3 // 2 // page + 1) * page)
    with pytest.raises(OSError, match=r"cannot store ok2\.mp4 in .*stimuli: No space left on device"):
        stimuli_import(rows=rows)
    assert Stimulus.objects.count() == 0
    assert list(stimuli.iterdir()) == []  # neither the first file nor a partial second

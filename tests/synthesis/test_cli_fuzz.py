"""Every command with bad input: one line naming it, exit status 2, no traceback, nothing written.

Issue 22, item 9. The inputs are the ones an attacker or a careless user tried (non-finite and
out-of-range numbers, repeated flags, outputs that exist) and a generated set of malformed files:
corpus indexes with each field given the wrong type, an unknown emotion, a path outside the
corpus or a frame count its landmarks do not have; voice files that are not objects or lack a
field; model and track files that are not what they claim.

Commands run in process through ``synthesis.cli.main`` (an uncaught exception fails the test, which
is what a traceback would be); a few run as real subprocesses in tests/synthesis/test_cli.py.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from synthesis import cli


def tree(root: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``root`` with its size and modification time."""
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns) for p in root.rglob("*")}


def refused(capsys, root: Path, *argv, expect: str = "") -> str:
    """Run a command that must be refused; returns its one line."""
    before = tree(root)
    status = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert status == 2, (argv, err)
    assert len(lines) == 1 and "error" in lines[0], (argv, err)
    assert expect in lines[0], (argv, lines[0])
    assert tree(root) == before, f"{argv} wrote {set(tree(root)) ^ set(before)}"
    return lines[0]


# ---------------------------------------------------------------- say


@pytest.mark.parametrize(
    "weights, named",
    [
        (["happy=inf"], "happy=inf"),
        (["happy=-inf"], "happy=-inf"),
        (["happy=nan"], "happy=nan"),
        (["happy=1e309"], "happy=1e309"),
        (["happy=100"], "happy=100"),
        (["happy=-1"], "happy=-1"),
        (["happy=0", "sad=0"], "all zero"),
        (["happy=0.5", "happy=0.5"], "happy"),
        (["HAPPY=1", "happy=1"], "happy"),
        (["joy=1"], "joy"),
        (["happy=lots"], "lots"),
        (["=1"], "''"),
    ],
)
def test_say_refuses_weights_outside_the_documented_range(capsys, tmp_path, weights, named):
    argv = ["say", "hello", "-o", tmp_path / "out.mp4"]
    for weight in weights:
        argv += ["--emotion", weight]
    refused(capsys, tmp_path, *argv, expect=named)


@pytest.mark.parametrize(
    "options, named",
    [
        (["--size", "100000"], "--size 100000"),
        (["--size", "63"], "--size 63"),
        (["--size", "-256"], "--size -256"),
        (["--fps", "inf"], "--fps inf"),
        (["--fps", "nan"], "--fps nan"),
        (["--fps", "0"], "--fps 0"),
        (["-o", "{dir}/out.avi"], ".avi"),
        (["-o", "{dir}/missing/out.mp4"], "missing"),
        (["--modality", "audio", "-o", "{dir}/out.mp4"], "audio"),
    ],
)
def test_say_refuses_bad_options_before_any_work(capsys, tmp_path, options, named):
    options = [o.replace("{dir}", str(tmp_path)) for o in options]
    argv = ["say", "hello", *options]
    if "-o" not in options:
        argv += ["-o", tmp_path / "out.mp4"]
    refused(capsys, tmp_path, *argv, expect=named)


def test_say_refuses_empty_text(capsys, tmp_path):
    refused(capsys, tmp_path, "say", "   ", "-o", tmp_path / "out.mp4", expect="TEXT")


def test_say_and_track_keep_an_existing_output_unless_told(capsys, tmp_path, small_voice, small_corpus):
    existing = tmp_path / "out.mp4"
    existing.write_bytes(b"a clip the user wants to keep")
    refused(capsys, tmp_path, "say", "hello", "--voice", small_voice, "-o", existing, expect="--overwrite")
    wav = tmp_path / "out.wav"
    wav.write_bytes(b"keep me")
    refused(capsys, tmp_path, "say", "hi", "--voice", small_voice, "--modality", "audio", "-o", wav, expect="exists")
    track = tmp_path / "track.npz"
    track.write_bytes(b"an earlier track")
    clip = small_corpus[0] / "clips" / "rotation.mp4"
    labels = tmp_path / "labels"
    labels.mkdir()
    refused(capsys, tmp_path, "track", clip, "--labels", labels, "-o", track, expect="--overwrite")
    model = tmp_path / "model.npz"
    model.write_bytes(b"an earlier model")
    refused(capsys, tmp_path, "build-aam", small_corpus[0], "-o", model, expect="--overwrite")


def test_overwrite_replaces_an_existing_output(capsys, tmp_path, small_voice):
    existing = tmp_path / "out.wav"
    existing.write_bytes(b"old")
    status = cli.main(
        ["say", "hi", "--voice", str(small_voice), "--modality", "audio", "-o", str(existing), "--overwrite"]
    )
    assert status == 0, capsys.readouterr().err
    assert existing.read_bytes()[:4] == b"RIFF"
    assert [p.name for p in tmp_path.iterdir()] == ["out.wav"]  # no temporary left beside it


# ---------------------------------------------------------------- voice files


def _voice_copy(small_voice: Path, tmp_path: Path, meta) -> Path:
    voice = tmp_path / "voice"
    shutil.copytree(small_voice, voice)
    (voice / "voice.json").write_text(meta if isinstance(meta, str) else json.dumps(meta))
    return voice


def _voice_variants(small_voice: Path):
    good = json.loads((small_voice / "voice.json").read_text())
    yield "list", []
    yield "string", "text"
    yield "number", 3
    yield "null", None
    yield "not json", "{"
    yield "binary", "\udcff"
    for field in set(good) - {"written_by", "info"}:  # those two are informative
        yield f"no {field}", {k: v for k, v in good.items() if k != field}
    for field, bad in [
        ("inventory", 7),
        ("inventory", [1, 2]),
        ("fps", "fast"),
        ("fps", float("inf")),
        ("fps", -25),
        ("stream", []),
        ("duration", "x"),
        ("info", []),
        ("emotions", "neutral"),
        ("version", "1"),
        ("model_rate", None),
        ("gv", "yes"),
    ]:
        yield f"{field}={bad!r}", {**good, field: bad}


@pytest.fixture(scope="module")
def voice_variants(small_voice):
    return list(_voice_variants(small_voice))


def test_say_refuses_every_malformed_voice_file(capsys, tmp_path, small_voice, voice_variants):
    for name, meta in voice_variants:
        case = tmp_path / name.replace("/", "_")
        case.mkdir()
        if meta == "\udcff":
            voice = _voice_copy(small_voice, case, "")
            (voice / "voice.json").write_bytes(b"\xff\xfe\x00garbage")
        else:
            voice = _voice_copy(small_voice, case, meta)
        line = refused(capsys, case, "say", "hello", "--voice", voice, "-o", case / "out.mp4")
        assert "voice.json" in line, (name, line)


def test_say_refuses_a_voice_whose_arrays_are_damaged(capsys, tmp_path, small_voice):
    voice = _voice_copy(small_voice, tmp_path, json.loads((small_voice / "voice.json").read_text()))
    (voice / "cat.npz").write_bytes(b"PK\x03\x04 not really a zip")
    refused(capsys, tmp_path, "say", "hello", "--voice", voice, "-o", tmp_path / "out.mp4", expect="cat.npz")
    (voice / "cat.npz").unlink()
    refused(capsys, tmp_path, "say", "hello", "--voice", voice, "-o", tmp_path / "out.mp4", expect="cat.npz")
    shutil.copy(small_voice / "cat.npz", voice / "cat.npz")
    (voice / "aam.npz").write_bytes(np.zeros(100, np.uint8).tobytes())
    refused(capsys, tmp_path, "say", "hello", "--voice", voice, "-o", tmp_path / "out.mp4", expect="aam.npz")


# ---------------------------------------------------------------- record-corpus


@pytest.mark.parametrize(
    "options, named",
    [
        (["--sentences-per-emotion", "2", "--seed", "-1"], "--seed -1"),
        (["--sentences-per-emotion", "2", "--seed", str(2**64)], "--seed"),
        (["--sentences-per-emotion", "0"], "--sentences-per-emotion 0"),
        (["--sentences-per-emotion", "100000"], "--sentences-per-emotion 100000"),
        (["--sentences-per-emotion", "2", "--size", "100000"], "--size 100000"),
        (["--sentences-per-emotion", "2", "--size", "65"], "--size 65"),
        (["--sentences-per-emotion", "2", "--fps", "nan"], "--fps nan"),
        (["--sentences-per-emotion", "2", "--fps", "1e9"], "--fps"),
        (["--sentences-per-emotion", "2", "--test-fraction", "2"], "--test-fraction 2"),
        (["--sentences-per-emotion", "2", "--test-fraction", "nan"], "--test-fraction nan"),
    ],
)
def test_record_corpus_refuses_bad_options(capsys, tmp_path, options, named):
    refused(capsys, tmp_path, "record-corpus", tmp_path / "corpus", *options, expect=named)


# ---------------------------------------------------------------- corpus files


def _corpus_variants(index: dict):
    """(name, what the message must name, a mutated corpus.json)."""

    def clip_with(**changes):
        clips = [dict(c) for c in index["clips"]]
        speech = next(i for i, c in enumerate(clips) if c["kind"] == "speech")
        clips[speech].update(changes)
        return {**index, "clips": clips}

    yield "list", "corpus.json", []
    yield "not json", "corpus.json", "{"
    for field in ["fps", "size", "emotions", "n_points", "point_groups", "face_groups", "clips"]:
        yield f"no {field}", field, {k: v for k, v in index.items() if k != field}
    for field, bad in [
        ("fps", "fast"),
        ("fps", float("nan")),
        ("fps", 0),
        ("size", [256]),
        ("size", ["a", "b"]),
        ("size", [10**9, 10**9]),
        ("emotions", "neutral"),
        ("emotions", ["neutral", "joy"]),
        ("n_points", "106"),
        ("n_points", -1),
        ("point_groups", []),
        ("point_groups", {"face_edge": "all"}),
        ("point_groups", {**index["point_groups"], "face_edge": [0, 10**6]}),
        ("face_groups", ["no_such_group"]),
        ("extension_groups", "hair"),
        ("clips", {}),
        ("clips", []),
        ("clips", [1, 2]),
    ]:
        yield f"{field}={bad!r}"[:60], field, {**index, field: bad}
    for field, bad in [
        ("id", 5),
        ("kind", "dance"),
        ("emotion", "joy"),
        ("text", 3),
        ("split", "validation"),
        ("frames", "many"),
        ("frames", 10**9),
        ("frames", -3),
        ("frames", 1.5),
        ("video", "../outside.mp4"),
        ("video", "/etc/passwd"),
        ("video", 12),
        ("video", "clips/missing.mp4"),
        ("landmarks", "../../landmarks.npy"),
        ("landmarks", "clips/missing.npy"),
        ("audio", "/etc/hostname"),
        ("labels", "../x.lab"),
        ("truth", "/dev/zero"),
    ]:
        yield f"clip {field}={bad!r}", field, clip_with(**{field: bad})
    speech = next(c for c in index["clips"] if c["kind"] == "speech")
    yield "frames its landmarks lack", "landmarks array", clip_with(frames=speech["frames"] + 1)
    first = index["clips"][0]
    yield "clip without id", "id", {**index, "clips": [{k: v for k, v in first.items() if k != "id"}]}
    yield "clip twice", "twice", {**index, "clips": [*index["clips"], first]}


@pytest.fixture
def corpus_variants(small_corpus, tmp_path):
    """Each malformed index in a corpus directory of its own, sharing the real clips."""
    index = json.loads((small_corpus[0] / "corpus.json").read_text())
    cases = []
    for n, (name, named, content) in enumerate(_corpus_variants(index)):
        root = tmp_path / f"c{n}"
        root.mkdir()
        (root / "clips").symlink_to(small_corpus[0] / "clips")
        text = content if isinstance(content, str) else json.dumps(content)
        (root / "corpus.json").write_text(text)
        cases.append((name, named, root))
    return cases


def test_build_aam_refuses_every_malformed_corpus_index(capsys, tmp_path, corpus_variants):
    for name, named, root in corpus_variants:
        line = refused(capsys, tmp_path, "build-aam", root, "-o", tmp_path / "out.npz", "--train-frames", "12")
        assert named in line, (name, line)


def test_train_and_reconstruction_refuse_a_malformed_corpus_too(capsys, tmp_path, corpus_variants, small_voice):
    _, named, root = next(c for c in corpus_variants if c[0] == "clip video='../outside.mp4'")
    refused(capsys, tmp_path, "train", root, "--aam", small_voice / "aam.npz", "-o", tmp_path / "v", expect=named)
    refused(capsys, tmp_path, "reconstruction", root, "-o", tmp_path / "r", expect=named)


@pytest.mark.parametrize(
    "options, named",
    [
        (["--train-frames", str(10**9)], "--train-frames"),
        (["--train-frames", "2"], "--train-frames 2"),
        (["--modes", "0"], "--modes 0"),
        (["--modes", str(10**6)], "--modes"),
        (["-o", "{dir}/model.txt"], ".npz"),
    ],
)
def test_build_aam_refuses_bad_options(capsys, tmp_path, small_corpus, options, named):
    options = [o.replace("{dir}", str(tmp_path)) for o in options]
    argv = ["build-aam", small_corpus[0], *options]
    if "-o" not in options:
        argv += ["-o", tmp_path / "model.npz"]
    refused(capsys, tmp_path, *argv, expect=named)


# ---------------------------------------------------------------- model and track files


def _bad_npz_files(root: Path) -> list[Path]:
    files = {
        "empty.npz": b"",
        "text.npz": b"not a model",
        "zip.npz": b"PK\x03\x04garbage",
    }
    out = []
    for name, content in files.items():
        (root / name).write_bytes(content)
        out.append(root / name)
    np.savez(root / "plain.npz", x=np.arange(3))
    np.savez(root / "wrongmeta.npz", __meta__=np.array("[1, 2]"))
    np.savez(root / "othermeta.npz", __meta__=np.array(json.dumps({"format": "vtts-aam", "version": 999})))
    out += [root / "plain.npz", root / "wrongmeta.npz", root / "othermeta.npz"]
    return out


def test_track_train_and_import_refuse_malformed_model_files(capsys, tmp_path, small_corpus):
    bad_dir = tmp_path / "bad"
    bad_dir.mkdir()
    clip = small_corpus[0] / "clips" / "rotation.mp4"
    labels = tmp_path / "labels"
    labels.mkdir()
    for bad in _bad_npz_files(bad_dir):
        refused(capsys, tmp_path, "track", clip, "--labels", labels, "--aam", bad, "-o", tmp_path / "t.npz")
        refused(capsys, tmp_path, "train", small_corpus[0], "--aam", bad, "-o", tmp_path / "voice")


def test_track_refuses_malformed_labels(capsys, tmp_path, small_corpus):
    clip = small_corpus[0] / "clips" / "rotation.mp4"
    for n, content in enumerate(
        [
            "not a pts file",
            "version: 1\nn_points: 68\n{\n1 2\n}\n",
            "version: 1\nn_points: 3\n{\n1 2\n3 4\nnan 6\n}\n",
            "version: 1\nn_points: 1000000000\n{\n}\n",
        ]
    ):
        labels = tmp_path / f"labels{n}"
        labels.mkdir()
        (labels / "0.pts").write_text(content)
        refused(capsys, tmp_path, "track", clip, "--labels", labels, "-o", tmp_path / "t.npz", expect="0.pts")
    refused(capsys, tmp_path, "track", clip, "--labels", tmp_path / "none", "-o", tmp_path / "t.npz", expect="none")
    refused(capsys, tmp_path, "track", tmp_path / "no.mp4", "--labels", labels, "-o", tmp_path / "t.npz")
    refused(
        capsys, tmp_path, "track", clip, "--labels", labels, "--refine", "11", "-o", tmp_path / "t.npz", expect="11"
    )


def test_import_recording_refuses_bad_options(capsys, tmp_path, small_corpus):
    clip = small_corpus[0] / "clips" / "rotation.mp4"
    labels = tmp_path / "labels"
    labels.mkdir()
    common = [clip, "--labels", labels, "-o", tmp_path / "corpus"]
    refused(capsys, tmp_path, "import-recording", *common, "--emotion", "joy", expect="joy")
    refused(capsys, tmp_path, "import-recording", *common, "--split", "validation", expect="validation")
    refused(capsys, tmp_path, "import-recording", *common, "--kind", "speech", "--transcript", " ", expect="transcript")
    refused(
        capsys, tmp_path, "import-recording", *common, "--transcript", "Hi.", "--aligner", "mfa", expect="--aligner"
    )

"""From a folder of your own recordings to a voice that speaks (issue 20, items 3-4): import-corpus
(landmarks found by dlib, tracked, phones aligned), resumed, then build-voice and say. The
"recordings" are the small corpus's clips (the default actor with another seed and head motion),
their landmarks withheld: only the videos and a clips.csv go into the folder."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest

from synthesis.corpus import Corpus
from synthesis.corpus_import import find_clips
from synthesis.errors import UsageError
from tests.synthesis.fitting.test_autolabel import shared_errors
from tests.synthesis.fitting.test_cli import assert_usage_error, run

pytest.importorskip("dlib", reason="the landmarks extra: pip install '.[landmarks]'")


@pytest.fixture(scope="module")
def recordings(small_corpus, tmp_path_factory):
    """Two training sentences (neutral and happy), the rotation and the blink clip, as a user's folder."""
    corpus = Corpus.open(small_corpus[0])
    chosen = [next(c for c in corpus.clips("speech", "train") if c["emotion"] == e) for e in ("neutral", "happy")]
    chosen += corpus.clips("rotation") + corpus.clips("blink")
    folder = tmp_path_factory.mktemp("my-recordings")
    rows = []
    for n, clip in enumerate(chosen):
        name = f"take {n:02d}.mp4"
        shutil.copy(corpus.root / clip["video"], folder / name)
        rows.append(
            {"video": name, "transcript": clip.get("text", ""), "emotion": clip["emotion"], "kind": clip["kind"]}
        )
    with open(folder / "clips.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, ["video", "transcript", "emotion", "kind"])
        writer.writeheader()
        writer.writerows(rows)
    return folder, corpus, chosen


@pytest.mark.slow
def test_a_folder_becomes_a_corpus_then_a_voice_that_speaks(recordings, tmp_path):
    folder, truth_corpus, chosen = recordings
    mine = tmp_path / "mine"
    result = run("import-corpus", folder, "-o", mine)
    assert result.returncode == 0, result.stderr
    assert f"{len(chosen)} clips imported, 0 already there" in result.stdout
    corpus = Corpus.open(mine)
    assert corpus.index["n_points"] == 68 and len(corpus.clips()) == len(chosen)
    assert sorted(c["kind"] for c in corpus.clips()) == sorted(c["kind"] for c in chosen)
    for clip, original in zip(corpus.clips(), chosen, strict=True):
        errors = shared_errors(corpus.landmarks(clip), truth_corpus.landmarks(original))
        assert np.median(errors) < 0.05, (clip["id"], np.median(errors))
    # Interrupted or not, a second run finds everything there.
    again = run("import-corpus", folder, "-o", mine)
    assert again.returncode == 0 and f"0 clips imported, {len(chosen)} already there" in again.stdout
    # One step to a voice: full is asked for, the 68-point scheme has no hair, ears or neck.
    voice = tmp_path / "voice"
    result = run("build-voice", mine, "-o", voice, "--modes", "8")
    assert result.returncode == 0, result.stderr
    assert "building regions instead" in result.stderr and "AAM regions" in result.stdout
    out = tmp_path / "hello.mp4"
    result = run("say", "Hello there.", "--voice", voice, "-o", out)
    assert result.returncode == 0, result.stderr
    from synthesis.media import probe

    info = probe(out)
    assert info["video_codec"] == "h264" and info["audio_codec"] == "aac" and info["duration"] > 0.5


def test_bad_folders_are_refused_naming_the_file(recordings, tmp_path):
    folder, _, _ = recordings
    bad = tmp_path / "bad"
    bad.mkdir()
    assert_usage_error(run("import-corpus", bad, "-o", tmp_path / "c"), "clips.csv does not exist")
    (bad / "clips.csv").write_text("video,emotion\nx.mp4,happy\n")
    assert_usage_error(run("import-corpus", bad, "-o", tmp_path / "c"), "has no kind, transcript column")
    (bad / "clips.csv").write_text("video,transcript,emotion,kind\ngone.mp4,Hi.,happy,speech\n")
    assert_usage_error(run("import-corpus", bad, "-o", tmp_path / "c"), "gone.mp4 is listed but does not exist")
    (bad / "clips.csv").write_text("video,transcript,emotion,kind\nx.mp4,Hi.,joyful,speech\n")
    assert_usage_error(run("import-corpus", bad, "-o", tmp_path / "c"), "emotion 'joyful' is not one of")
    (bad / "broken.mp4").write_bytes(b"not a video")
    (bad / "clips.csv").write_text("video,transcript,emotion,kind\nbroken.mp4,Hi.,happy,speech\n")
    assert_usage_error(run("import-corpus", bad, "-o", tmp_path / "c"), "broken.mp4")
    # A transcript that is not what is said: refused before any tracking.
    shutil.copy(folder / "take 00.mp4", bad / "take.mp4")
    (bad / "clips.csv").write_text(
        "video,transcript,emotion,kind\ntake.mp4,Seven umbrellas glowed in the attic,happy,speech\n"
    )
    result = run("import-corpus", bad, "-o", tmp_path / "c")
    assert result.returncode == 2 and "does not sound like the transcript" in result.stderr.strip().splitlines()[-1]
    assert "Traceback" not in result.stderr
    result = run("import-corpus", folder, "-o", tmp_path / "c", "--layout", "voxceleb")
    assert result.returncode == 2 and "invalid choice: 'voxceleb'" in result.stderr
    assert not (tmp_path / "c").exists()  # nothing half-written


def test_the_public_corpora_layouts_read_their_file_names(tmp_path):
    for name in ("01-01-05-01-02-01-12.mp4", "01-01-07-01-01-01-12.mp4", "02-01-03-01-01-01-12.mp4"):
        (tmp_path / "ravdess" / "Actor_12").mkdir(parents=True, exist_ok=True)
        (tmp_path / "ravdess" / "Actor_12" / name).write_bytes(b"")
    clips, skipped = find_clips(tmp_path / "ravdess", "ravdess")
    assert [(c.emotion, c.transcript) for c in clips] == [("angry", "Dogs are sitting by the door.")]
    assert sum(skipped.values()) == 2
    (tmp_path / "crema").mkdir()
    for name in ("1001_DFA_ANG_XX.flv", "1001_IEO_DIS_HI.flv", "1002_TSI_FEA_LO.flv"):
        (tmp_path / "crema" / name).write_bytes(b"")
    clips, skipped = find_clips(tmp_path / "crema", "crema-d")
    assert [(c.emotion, c.transcript) for c in clips] == [
        ("angry", "Don't forget a jacket."), ("afraid", "The surface is slick.")
    ]  # fmt: skip
    assert skipped == {"an emotion left out (disgust)": 1}
    mead = tmp_path / "mead" / "M003" / "video" / "front"
    for emotion in ("fear", "contempt"):
        (mead / emotion / "level_1").mkdir(parents=True)
        (mead / emotion / "level_1" / "001.mp4").write_bytes(b"")
    with pytest.raises(UsageError, match="MEAD's videos come without their sentences"):
        find_clips(tmp_path / "mead", "mead")
    (tmp_path / "mead" / "transcripts.csv").write_text("emotion,number,transcript\nfear,1,She had your dark suit.\n")
    clips, skipped = find_clips(tmp_path / "mead", "mead")
    assert [(c.emotion, c.transcript) for c in clips] == [("afraid", "She had your dark suit.")]
    assert skipped == {"an emotion left out (contempt, disgusted, surprised)": 1}

"""``track``, ``import-recording`` and ``build-aam --images`` as a user runs them."""

from __future__ import annotations

import itertools
import shutil

import cv2
import numpy as np
import pytest

from synthesis.corpus import Corpus
from synthesis.fitting.evaluation import interocular, normalised_error
from synthesis.fitting.trackfile import load_track
from synthesis.pointsets import scheme_for, write_pts
from tests.synthesis.cli_helpers import assert_usage_error
from tests.synthesis.cli_helpers import run_cli as run


@pytest.fixture(scope="module")
def recording(small_corpus, tmp_path_factory):
    """A held-out clip of the small corpus as a user's recording: its video and 6 labelled frames."""
    corpus = Corpus.open(small_corpus[0])
    clip = corpus.clips("speech", "test")[0]
    root = tmp_path_factory.mktemp("recording")
    shutil.copy(corpus.root / clip["video"], root / "video.mp4")
    landmarks = corpus.landmarks(clip)
    (root / "labels").mkdir()
    labelled = np.linspace(0, clip["frames"] - 1, 6).astype(int)
    for index in labelled:
        write_pts(root / "labels" / f"{index}.pts", landmarks[index])
    return root, clip, landmarks, labelled


@pytest.mark.slow
def test_track_builds_from_the_labelled_frames_and_tracks_the_rest(recording, tmp_path):
    root, clip, truth, labelled = recording
    out = tmp_path / "track.npz"
    result = run("track", root / "video.mp4", "--labels", root / "labels", "-o", out)
    assert result.returncode == 0, result.stderr
    assert "6 labelled" in result.stdout and "0 lost" in result.stdout
    track, meta = load_track(out)
    assert meta["scheme"] == "vtts106" and meta["labelled_frames"] == [int(i) for i in labelled]
    assert track.landmarks.shape == truth.shape and track.fps == 25.0
    assert track.params.shape[0] == clip["frames"] and track.fit_error.shape == (clip["frames"],)
    scheme = scheme_for(106)
    face = sorted(i for g in scheme.face_groups for i in scheme.groups[g])
    unlabelled = np.setdiff1d(np.arange(clip["frames"]), labelled)
    errors = np.array(
        [
            normalised_error(track.landmarks[i, face], truth[i, face], interocular(truth[i], scheme.groups))
            for i in unlabelled
        ]
    )
    assert np.mean(errors <= 0.02) >= 0.98, np.sort(errors)[-3:]
    assert [p.name for p in tmp_path.iterdir()] == ["track.npz"]  # no temporary file left


@pytest.mark.slow
def test_track_errors_name_the_problem(recording, tmp_path):
    root, _, truth, _ = recording
    out = tmp_path / "t.npz"
    (tmp_path / "junk.mp4").write_bytes(b"not a video at all")
    assert_usage_error(run("track", tmp_path / "junk.mp4", "--labels", root / "labels", "-o", out), "junk.mp4")
    assert_usage_error(run("track", root / "video.mp4", "--labels", tmp_path / "none", "-o", out), "--labels")
    mixed = tmp_path / "mixed"
    shutil.copytree(root / "labels", mixed)
    write_pts(mixed / "3.pts", truth[3][:68])
    assert_usage_error(run("track", root / "video.mp4", "--labels", mixed, "-o", out), "3.pts has 68")
    beyond = tmp_path / "beyond"
    shutil.copytree(root / "labels", beyond)
    write_pts(beyond / "5000.pts", truth[0])
    assert_usage_error(run("track", root / "video.mp4", "--labels", beyond, "-o", out), "5000.pts labels frame 5000")
    assert_usage_error(run("track", root / "video.mp4", "--labels", root / "labels", "-o", tmp_path / "t.txt"), ".npz")
    assert not out.exists()


@pytest.mark.slow
def test_track_refuses_a_video_without_the_face(recording, tmp_path):
    root, clip, _, labelled = recording
    # The labelled frames are the real ones, every other frame is blank: the face is never found.
    frames = np.full((clip["frames"], 160, 160, 3), 128, np.uint8)
    from synthesis.media import read_video, write_video

    real = read_video(root / "video.mp4")
    frames[labelled] = real[labelled]
    write_video(tmp_path / "blank.mp4", frames, 25)
    result = run("track", tmp_path / "blank.mp4", "--labels", root / "labels", "-o", tmp_path / "t.npz")
    assert result.returncode == 2
    assert "no face found in" in result.stderr.strip().splitlines()[-1]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "t.npz").exists()


@pytest.mark.slow
def test_import_recording_then_build_train_and_say(recording, tmp_path):
    root, clip, _, _ = recording
    corpus_dir = tmp_path / "mine"
    common = ["--labels", root / "labels", "--transcript", clip["text"]]
    result = run("import-recording", root / "video.mp4", *common, "--emotion", "happy", "-o", corpus_dir)
    assert result.returncode == 0, result.stderr
    # A second take goes into the same corpus as another clip.
    result = run("import-recording", root / "video.mp4", *common, "--emotion", "sad", "-o", corpus_dir)
    assert result.returncode == 0, result.stderr
    corpus = Corpus.open(corpus_dir)
    assert [c["id"] for c in corpus.clips()] == ["happy_001", "sad_001"]
    entry = corpus.clip("happy_001")
    assert entry["frames"] == clip["frames"] and entry["text"] == clip["text"]
    assert corpus.landmarks(entry).shape == (clip["frames"], 106, 2)
    from synthesis.actor.corpus import read_labels
    from synthesis.media import probe, read_wav

    phones = read_labels(corpus.root / entry["labels"])
    assert phones[0][1] == 0 and all(a[2] == b[1] for a, b in itertools.pairwise(phones))
    audio, rate = read_wav(corpus.root / entry["audio"])
    assert abs(len(audio) / rate - clip["frames"] / 25) < 1e-3
    assert abs(phones[-1][2] - clip["frames"] / 25) < 1e-3
    info = probe(corpus.root / entry["video"])
    assert info["video_codec"] == "h264" and info["audio_codec"] == "aac"
    # The rest of the pipeline works on it as on the default corpus.
    assert run("build-aam", corpus_dir, "-o", tmp_path / "aam.npz", "--train-frames", 20).returncode == 0
    result = run("train", corpus_dir, "--aam", tmp_path / "aam.npz", "-o", tmp_path / "voice")
    assert result.returncode == 0, result.stderr
    assert "no training sentences in neutral, tender, angry, afraid;" in result.stdout
    assert_usage_error(
        run("say", "Hi.", "--emotion", "angry=1", "--voice", tmp_path / "voice", "-o", tmp_path / "a.mp4"),
        "no training sentences in angry",
    )
    result = run("say", "Hello there.", "--emotion", "happy=1", "--voice", tmp_path / "voice", "-o", tmp_path / "h.mp4")
    assert result.returncode == 0, result.stderr
    assert probe(tmp_path / "h.mp4")["video_codec"] == "h264"


@pytest.mark.slow
def test_import_recording_refusals_leave_the_corpus_as_it_was(recording, tmp_path):
    root = recording[0]
    out = tmp_path / "c"
    assert_usage_error(
        run("import-recording", root / "video.mp4", "--labels", root / "labels", "-o", out), "--transcript is empty"
    )
    assert_usage_error(
        run(
            "import-recording",
            root / "video.mp4",
            "--labels",
            root / "labels",
            "--transcript",
            "x",
            "--emotion",
            "bored",
            "-o",
            out,
        ),
        "--emotion 'bored'",
    )
    assert not out.exists()


@pytest.mark.slow
def test_build_aam_from_labelled_images(recording, tmp_path):
    root, clip, truth, _ = recording
    from synthesis.media import read_video

    frames = read_video(root / "video.mp4")
    images = tmp_path / "images"
    images.mkdir()
    for index in range(0, clip["frames"], 4):
        cv2.imwrite(str(images / f"f{index:03d}.png"), cv2.cvtColor(frames[index], cv2.COLOR_RGB2BGR))
        write_pts(images / f"f{index:03d}.pts", truth[index])
    n_images = len(range(0, clip["frames"], 4))
    result = run("build-aam", "--images", images, "-o", tmp_path / "m.npz", "--modes", 8)
    assert result.returncode == 0, result.stderr
    assert f"built from {n_images} frames" in result.stdout
    assert_usage_error(
        run("build-aam", "--images", images, "-o", tmp_path / "m2.npz", "--modes", n_images),
        f"--modes {n_images} needs at least {n_images + 1} labelled frames",
    )
    # No rotation or blink clip in a set of images: a decomp model is not possible, and the note
    # says so and what is built instead.
    result = run("build-aam", "--images", images, "-o", tmp_path / "m2.npz", "--kind", "decomp", "--modes", 8)
    assert result.returncode == 0, result.stderr
    assert "no rotation clip; no blink clip; building base instead" in result.stderr
    assert "AAM base" in result.stdout
    (tmp_path / "m2.npz").unlink()
    (images / "f000.pts").unlink()
    assert_usage_error(run("build-aam", "--images", images, "-o", tmp_path / "m2.npz"), "f000.png has no f000.pts")


# The 106-point contours subsampled to the iBUG 68-point scheme's counts, contour by contour.
IBUG_FROM_VTTS = (
    list(range(0, 17))  # face edge, 17 in both
    + list(range(17, 27))  # brows, 5 + 5
    + list(range(27, 36))  # nose bridge 4, nose base 5
    + [36 + k for k in (0, 1, 3, 5, 6, 8)]  # eye: corner, 2 upper, corner, 2 lower
    + [46 + k for k in (0, 1, 3, 5, 6, 8)]
    + [56 + k for k in (0, 1, 3, 4, 5, 7, 8, 9, 11, 12, 13, 15)]  # outer lips: corner, 5, corner, 5
    + [72 + k for k in (0, 2, 3, 4, 6, 8, 9, 10)]  # inner lips: corner, 3, corner, 3
)


@pytest.mark.slow
def test_track_any_size_rate_and_format_with_68_point_labels(recording, tmp_path):
    """An MJPEG AVI of odd size at 30 fps, labelled in the iBUG 68-point scheme."""
    import imageio_ffmpeg

    from synthesis.media import read_video

    root, clip, truth, labelled = recording
    assert len(IBUG_FROM_VTTS) == 68
    width, height = 241, 181
    scale = np.array([width / 160, height / 160])
    frames = [cv2.resize(f, (width, height), interpolation=cv2.INTER_AREA) for f in read_video(root / "video.mp4")]
    writer = imageio_ffmpeg.write_frames(
        str(tmp_path / "odd.avi"),
        (width, height),
        fps=30,
        codec="mjpeg",
        pix_fmt_out="yuvj444p",
        macro_block_size=1,
        output_params=["-q:v", "2"],
        ffmpeg_log_level="error",
    )
    writer.send(None)
    for frame in frames:
        writer.send(np.ascontiguousarray(frame))
    writer.close()
    points = truth[:, IBUG_FROM_VTTS] * scale
    (tmp_path / "labels").mkdir()
    for index in labelled:
        write_pts(tmp_path / "labels" / f"{index:06d}.pts", points[index])
    out = tmp_path / "odd.npz"
    result = run("track", tmp_path / "odd.avi", "--labels", tmp_path / "labels", "-o", out)
    assert result.returncode == 0, result.stderr
    track, meta = load_track(out)
    assert meta["scheme"] == "ibug68" and track.fps == 30.0
    assert track.landmarks.shape == (clip["frames"], 68, 2)
    groups = scheme_for(68).groups
    unlabelled = np.setdiff1d(np.arange(clip["frames"]), labelled)
    errors = np.array(
        [normalised_error(track.landmarks[i], points[i], interocular(points[i], groups)) for i in unlabelled]
    )
    assert np.mean(errors <= 0.02) >= 0.98, np.sort(errors)[-3:]

"""The recorded corpus: its format, and that its ground truth and its pictures agree."""

import hashlib
import itertools
import json

import cv2
import imageio_ffmpeg
import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.actor.corpus import CorpusPlan, read_labels, record_corpus
from synthesis.actor.expression import ACTIONS, mixed_actions
from synthesis.actor.sentences import load_sentences
from synthesis.errors import UsageError
from synthesis.media import probe, read_wav


def frames_of(path):
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    width, height = meta["size"]
    return np.stack([np.frombuffer(f, np.uint8).reshape(height, width, 3) for f in reader])


def clip(corpus, clip_id):
    return next(c for c in corpus["clips"] if c["id"] == clip_id)


def speech_clips(corpus):
    return [c for c in corpus["clips"] if c["kind"] == "speech"]


def test_corpus_json_follows_the_documented_format(small_corpus):
    root, corpus = small_corpus
    on_disk = json.loads((root / "corpus.json").read_text())
    assert on_disk == corpus
    assert corpus["fps"] == 25 and corpus["size"] == [160, 160] and corpus["emotions"] == list(EMOTIONS)
    kinds = [c["kind"] for c in corpus["clips"]]
    assert kinds.count("rotation") == 1 and kinds.count("blink") == 1 and kinds.count("speech") == 18
    required = {"id", "kind", "emotion", "text", "split", "frames", "video", "audio", "landmarks", "labels"}
    required.add("truth")
    for entry in corpus["clips"]:
        assert required <= entry.keys()
        for key in ("video", "landmarks", "truth"):
            assert (root / entry[key]).is_file()
        landmarks = np.load(root / entry["landmarks"], allow_pickle=False)
        assert landmarks.shape == (entry["frames"], corpus["n_points"], 2)
    for entry in speech_clips(corpus):
        assert entry["text"] and (root / entry["audio"]).is_file() and (root / entry["labels"]).is_file()
    assert not any(root.parent.glob(".small.*.partial"))


def test_test_sentences_are_shared_by_all_emotions_and_unseen_in_training(small_corpus):
    _, corpus = small_corpus
    test = {(c["emotion"], c["text"]) for c in speech_clips(corpus) if c["split"] == "test"}
    train_texts = {c["text"] for c in speech_clips(corpus) if c["split"] == "train"}
    test_texts = {text for _, text in test}
    assert len(test_texts) == 1 and len(test) == 6
    assert not test_texts & train_texts


def test_videos_are_h264_with_aac_and_match_the_audio_within_a_frame(small_corpus):
    root, corpus = small_corpus
    for entry in speech_clips(corpus)[:6]:
        info = probe(root / entry["video"])
        assert info["video_codec"] == "h264" and info["pix_fmt"] == "yuv420p"
        assert info["audio_codec"] == "aac"
        assert info["frames"] == entry["frames"]
        audio, rate = read_wav(root / entry["audio"])
        assert abs(len(audio) / rate - entry["frames"] / corpus["fps"]) <= 1 / corpus["fps"]
        assert abs(info["duration"] - entry["frames"] / corpus["fps"]) <= 1 / corpus["fps"]


def test_labels_cover_the_audio_and_match_the_truth(small_corpus):
    root, corpus = small_corpus
    entry = speech_clips(corpus)[0]
    labels = read_labels(root / entry["labels"])
    audio, rate = read_wav(root / entry["audio"])
    assert labels[0][1] == 0
    assert labels[-1][2] == pytest.approx(len(audio) / rate, abs=1e-6)
    assert all(a[2] == pytest.approx(b[1]) for a, b in itertools.pairwise(labels))
    truth = np.load(root / entry["truth"], allow_pickle=False)
    np.testing.assert_allclose(truth["phone_times"], [[s, e] for _, s, e in labels], atol=1e-7)


def test_eye_region_brightens_as_the_blink_closes_the_eyes(small_corpus):
    root, corpus = small_corpus
    entry = clip(corpus, "blink")
    frames = frames_of(root / entry["video"]).astype(float).mean(axis=3)
    landmarks = np.load(root / entry["landmarks"])
    truth = np.load(root / entry["truth"])
    groups = corpus["point_groups"]
    # The eye openings at rest (this clip has no head motion), as a pixel mask.
    mask = np.zeros(frames.shape[1:], np.uint8)
    for eye in ("eye_left", "eye_right"):
        cv2.fillPoly(mask, [np.round(landmarks[0, groups[eye]]).astype(np.int32)], 1)
    intensity = frames[:, mask > 0].mean(axis=1)
    # Eyelid skin is brighter than iris and pupil.
    r = np.corrcoef(intensity, truth["blink"])[0, 1]
    assert r > 0.8
    assert truth["eyelid_closure"].max() > 0.95
    np.testing.assert_allclose(truth["eyelid_closure"], truth["blink"], atol=0.02)


def test_inner_lip_gap_grows_with_the_jaw_opening_curve(small_corpus):
    root, corpus = small_corpus
    inner = corpus["point_groups"]["lips_inner"]
    upper, lower = inner[1:6], inner[11:6:-1]
    gaps, jaw, closure, tuck = [], [], [], []
    for entry in speech_clips(corpus):
        landmarks = np.load(root / entry["landmarks"])
        truth = np.load(root / entry["truth"])
        gaps.append((landmarks[:, lower, 1] - landmarks[:, upper, 1]).mean(axis=1))
        # the jaw opening: articulation plus the emotion's own (afraid and happy open the jaw a little)
        jaw.append(truth["visemes"][:, 0] + mixed_actions(truth["emotion"])[:, ACTIONS.index("jaw")])
        closure.append(truth["visemes"][:, 3])
        tuck.append(truth["visemes"][:, 4])
    gaps, jaw, closure, tuck = map(np.concatenate, (gaps, jaw, closure, tuck))
    assert np.corrcoef(gaps, jaw)[0, 1] > 0.7
    open_lips = (closure < 0.1) & (tuck < 0.1)
    assert np.corrcoef(gaps[open_lips], jaw[open_lips])[0, 1] > 0.9
    assert gaps[closure > 0.9].mean() < 0.3 * gaps[open_lips].mean()


@pytest.mark.slow
def test_landmarks_stay_on_the_face(small_corpus):
    root, corpus = small_corpus
    groups = corpus["point_groups"]
    face = sorted(i for g in corpus["face_groups"] for i in groups[g])
    nose = groups["nose_bridge"][1:]
    for entry in corpus["clips"]:
        landmarks = np.load(root / entry["landmarks"])
        frames = frames_of(root / entry["video"])
        assert (landmarks >= 0).all() and (landmarks <= 159).all(), entry["id"]
        for points, frame in zip(landmarks[::5], frames[::5], strict=True):
            outline = cv2.convexHull(points[groups["face_edge"] + groups["hair"]].astype(np.float32))
            inside = [cv2.pointPolygonTest(outline, tuple(map(float, p)), True) for p in points[face]]
            assert min(inside) > -2, entry["id"]
            # the nose landmarks sit on skin: red above green above blue
            x, y = np.round(points[nose]).astype(int).T
            skin = frame[y, x].astype(int)
            assert (skin[:, 0] > skin[:, 1]).all() and (skin[:, 1] > skin[:, 2]).all(), entry["id"]


def test_emotions_have_measurably_different_statistics(small_corpus):
    root, corpus = small_corpus
    groups = corpus["point_groups"]
    corners = [groups["lips_outer"][0], groups["lips_outer"][8]]
    eyes = groups["eye_left"] + groups["eye_right"]
    stats = {}
    for emotion in EMOTIONS:
        energy, corner = [], []
        for entry in speech_clips(corpus):
            if entry["emotion"] != emotion:
                continue
            landmarks = np.load(root / entry["landmarks"]).astype(float)
            centre = landmarks.mean(axis=1)
            energy.append(np.mean(np.sum(np.diff(centre, axis=0) ** 2, axis=1)))
            # corner height relative to the eyes, in inter-ocular distances (pose-normalised)
            left, right = landmarks[:, groups["eye_left"]].mean(1), landmarks[:, groups["eye_right"]].mean(1)
            iod = np.linalg.norm(left - right, axis=1)
            corner.append(np.mean((landmarks[:, corners, 1].mean(1) - landmarks[:, eyes, 1].mean(1)) / iod))
        stats[emotion] = (np.mean(energy), np.mean(corner))
    assert stats["angry"][0] > 4 * stats["sad"][0]
    assert stats["happy"][1] < stats["sad"][1] - 0.05  # happy corners are higher (smaller y)


@pytest.mark.slow
def test_one_seed_gives_identical_files(tmp_path):
    def digest(root):
        return {
            p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*"))
            if p.is_file()
        }

    kwargs = {"sentences_per_emotion": 1, "size": 96, "test_fraction": 0.0}
    record_corpus(tmp_path / "a", seed=3, **kwargs)
    record_corpus(tmp_path / "b", seed=3, **kwargs)
    record_corpus(tmp_path / "c", seed=4, **kwargs)
    a, b, c = digest(tmp_path / "a"), digest(tmp_path / "b"), digest(tmp_path / "c")
    assert a == b
    assert a.keys() == c.keys() and a != c


def test_plan_refuses_impossible_requests():
    sentences = load_sentences()
    # The library names its own arguments; the command line says --sentences-per-emotion.
    with pytest.raises(UsageError, match=r"^sentences_per_emotion=0 must be >= 1$"):
        CorpusPlan.build(0, 0.2, sentences)
    with pytest.raises(UsageError, match="exceeds"):
        CorpusPlan.build(len(sentences) + 1, 0.2, sentences)
    with pytest.raises(UsageError, match=r"^test_fraction=1\.0 must be in"):
        CorpusPlan.build(5, 1.0, sentences)


def test_existing_output_is_refused_and_left_alone(tmp_path):
    out = tmp_path / "corpus"
    out.mkdir()
    (out / "keep.txt").write_text("precious")
    with pytest.raises(UsageError, match="exists and is not empty"):
        record_corpus(out, sentences_per_emotion=1)
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


def test_closed_lips_stay_closed_while_the_head_turns(small_corpus):
    """Touching lips share one depth, so rotation cannot pull them apart or through each other."""
    root, corpus = small_corpus
    inner = corpus["point_groups"]["lips_inner"]
    upper, lower = inner[1:6], inner[11:6:-1]
    landmarks = np.load(root / clip(corpus, "rotation")["landmarks"])
    gap = (landmarks[:, lower, 1] - landmarks[:, upper, 1]).mean(axis=1)
    assert np.abs(gap).max() < 0.2


def test_the_sentence_list_serves_the_unseen_sentence_checks():
    """benchmarks/speech_quality.py scores speech of sentences that are not in the corpus with
    pocketsphinx: a 30-per-emotion corpus must leave 60 of them, and the recogniser must know their
    words (a word outside its dictionary counts as an error whoever speaks)."""
    import os

    import pocketsphinx

    from synthesis.recognition import words

    sentences = load_sentences()
    assert len(set(sentences)) == len(sentences)
    used = {text for _, _, text, _ in CorpusPlan.build(30, 0.2, sentences).sentences}
    assert len([s for s in sentences if s not in used]) >= 60
    dictionary = os.path.join(os.path.dirname(pocketsphinx.__file__), "model", "en-us", "cmudict-en-us.dict")
    with open(dictionary, encoding="utf-8") as handle:
        known = {line.split()[0].split("(")[0] for line in handle if line.strip()}
    unknown = {word for sentence in sentences for word in words(sentence)} - known
    # Words of the first sentences, which every default corpus is recorded from, kept as they are.
    assert unknown == {"roadworks", "hooting", "bobbed"}

"""Voices: training, files, the Synthesizer, and ``say`` as a user runs it."""

import json

import numpy as np
import pytest

from synthesis import EMOTIONS
from synthesis.errors import ModelFileError, UsageError
from synthesis.media import probe, read_wav
from synthesis.voice import Synthesizer, load_voice, train_voice
from tests.synthesis.cli_helpers import assert_usage_error
from tests.synthesis.cli_helpers import run_cli as run


def test_voice_files_load_and_describe_the_training(small_voice):
    voice = load_voice(small_voice)
    assert voice.aam.kind == "regions"
    assert voice.info["sentences"] == 12 and voice.info["leaves"] > 7 * 5
    assert voice.stream.weights_.shape == (6, 7)
    assert {"voice.json", "aam.npz", "cat.npz"} <= {p.name for p in small_voice.iterdir()}


def test_a_voice_speaks_with_the_voice_its_corpus_was_recorded_with(small_corpus, small_voice):
    """The default actor's corpus is festival's speech, so say's audio is the actor's own delivery
    of the sentence: the same samples as the recording of a training sentence in that emotion."""
    root, corpus = small_corpus
    assert corpus["speech"] == "festival cmu_us_slt_arctic_hts"
    assert load_voice(small_voice).info["speech"] == "festival"
    clip = next(c for c in corpus["clips"] if c["kind"] == "speech" and c["emotion"] == "sad")
    recorded, rate = read_wav(root / clip["audio"])
    result = Synthesizer(small_voice).synthesize(clip["text"], {"sad": 1.0})
    assert result.sample_rate == rate and result.n_frames == clip["frames"]
    np.testing.assert_array_equal(result.audio, recorded)


def test_damaged_voices_are_refused(small_voice, tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    for name in ("voice.json", "aam.npz"):
        (broken / name).write_bytes((small_voice / name).read_bytes())
    (broken / "cat.npz").write_bytes(b"not a zip")
    with pytest.raises(ModelFileError, match=r"cat\.npz"):
        load_voice(broken)
    meta = json.loads((small_voice / "voice.json").read_text())
    meta["version"] = 42
    (broken / "voice.json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match="version 42"):
        load_voice(broken)
    with pytest.raises(UsageError, match=r"no voice\.json"):
        load_voice(tmp_path)


def test_generation_with_gv_reaches_each_emotions_global_variance(small_voice):
    """Every modelled dimension's variance comes nearer the GV model's target for the expression
    than plain MLPG's (whose variance is off either way: the small voice's few sentences are
    shorter than this one), and the typical one within 5% (a dimension whose states' means disagree
    with the target can hold it off: the exact 5% is tested on synthetic input in test_gv)."""
    from synthesis.frontend.analysis import analyse
    from synthesis.frontend.labels import PAUSE
    from synthesis.hmm.generation import expression_lambda, generate_trajectory, phone_frames_from_times
    from synthesis.hmm.gv import global_variance, speech_frames

    voice = load_voice(small_voice)
    assert voice.gv.cluster_log_means.shape == (7, voice.aam.n_modes)
    utterance = analyse("Please put the empty bottles back in the kitchen.", lead_in=0.2)
    frames = phone_frames_from_times(utterance.phones, utterance.duration)
    speech = speech_frames(frames, [c.phone == PAUSE for c in utterance.contexts])  # where GV is taken
    assert 0 < speech.sum() < len(speech)
    for emotion in ("angry", "sad"):
        lam = expression_lambda(np.eye(6)[EMOTIONS.index(emotion)], voice.stream.weights_)
        args = (voice.stream, voice.duration, voice.inventory, utterance.contexts, frames, lam)
        plain, _ = generate_trajectory(*args)
        with_gv, _ = generate_trajectory(*args, voice.gv)
        target = np.exp(voice.gv.log_mean(lam))
        moving = voice.gv.modelled & (target > 1e-3)  # held to a GV, and moving within a sentence at all
        assert moving.sum() >= voice.aam.n_modes - 3
        ratio = global_variance(with_gv, speech)[moving] / target[moving]
        plain_ratio = global_variance(plain, speech)[moving] / target[moving]
        assert np.all(np.abs(np.log(ratio)) <= np.abs(np.log(plain_ratio)) + 1e-9), (ratio, plain_ratio)
        assert abs(np.median(ratio) - 1) < 0.05, ratio
        assert np.median(np.abs(np.log(plain_ratio))) > 0.1  # MLPG alone is off (either way)


def test_a_voice_from_before_gv_loads_and_generates_plain_mlpg(small_voice, tmp_path):
    old = tmp_path / "old"
    old.mkdir()
    (old / "aam.npz").write_bytes((small_voice / "aam.npz").read_bytes())
    with np.load(small_voice / "cat.npz") as data:
        np.savez(old / "cat.npz", **{k: data[k] for k in data.files if not k.startswith("gv_")})
    meta = json.loads((small_voice / "voice.json").read_text())
    meta["version"] = 1
    del meta["gv"]
    (old / "voice.json").write_text(json.dumps(meta))
    assert load_voice(old).gv is None
    text = "Five brave violinists."
    old_clip = Synthesizer(old).synthesize(text, {"happy": 1.0}, speech=False)
    plain = Synthesizer(small_voice).synthesize(text, {"happy": 1.0}, speech=False, gv=False)
    with_gv = Synthesizer(small_voice).synthesize(text, {"happy": 1.0}, speech=False)
    np.testing.assert_allclose(old_clip.params, plain.params)
    assert np.abs(with_gv.params - plain.params).max() > 0.05 * np.abs(plain.params).max()
    result = run("say", text, "--voice", old, "--modality", "video", "--size", 64, "-o", tmp_path / "x.mp4")
    assert result.returncode == 0 and "no global-variance model" in result.stderr
    meta["version"], meta["gv"] = 2, True  # claims a GV model that cat.npz lacks
    (old / "voice.json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match=r"cat\.npz"):
        load_voice(old)


def test_training_refuses_an_existing_output(small_corpus, small_voice):
    with pytest.raises(UsageError, match="not empty"):
        train_voice(small_corpus[0], small_voice / "aam.npz", small_voice)


def test_synthesis_lines_up_video_and_audio(small_voice):
    result = Synthesizer(small_voice).synthesize("Please put the empty bottles back.", {"happy": 1.0})
    assert result.params.shape == (result.n_frames, 17)
    assert abs(len(result.audio) / result.sample_rate - result.n_frames / result.fps) < 1 / result.fps
    frames = list(result.frames())
    assert len(frames) == result.n_frames and frames[0].shape == (160, 160, 3)
    # the mouth moves: the lip opening varies over the sentence
    inner = result.aam.groups_["lips_inner"]
    shapes = result.landmarks()
    opening = (shapes[:, inner[11:6:-1], 1] - shapes[:, inner[1:6], 1]).mean(1)
    assert opening.std() > 0.3


def test_expression_changes_the_trajectory_and_interpolates(small_voice):
    synthesizer = Synthesizer(small_voice)
    text = "The boat was moored by the old stone bridge."
    happy = synthesizer.synthesize(text, {"happy": 1.0}).params
    sad = synthesizer.synthesize(text, {"sad": 1.0}).params
    mix = synthesizer.synthesize(text, {"happy": 0.5, "sad": 0.5}).params
    n = min(len(happy), len(sad), len(mix))
    assert np.abs(happy[:n] - sad[:n]).mean() > 0.1 * np.abs(happy).mean()
    # the mix is nearer the midpoint than either end (prosody differs, so timing differs slightly)
    mid = 0.5 * (happy[:n] + sad[:n])
    assert np.abs(mix[:n] - mid).mean() < np.abs(mix[:n] - happy[:n]).mean()
    assert np.abs(mix[:n] - mid).mean() < np.abs(mix[:n] - sad[:n]).mean()


def test_video_only_is_the_av_clips_picture_unless_model_timing_is_asked(small_voice):
    synthesizer = Synthesizer(small_voice)
    text = "Five brave violinists."
    av = synthesizer.synthesize(text, {"angry": 1.0})
    video = synthesizer.synthesize(text, {"angry": 1.0}, speech=False)
    np.testing.assert_array_equal(video.params, av.params)
    assert av.audio.any() and not video.audio.any()
    model = synthesizer.synthesize(text, {"angry": 1.0}, durations="model", speech=False)
    assert model.n_frames > 10 and not model.audio.any()
    assert model.n_frames != av.n_frames or np.abs(model.params - av.params).max() > 1e-3


@pytest.mark.parametrize(
    ("modality", "suffix", "video", "audio"),
    [("av", ".mp4", "h264", "aac"), ("video", ".mp4", "h264", None), ("audio", ".m4a", None, "aac")],
)
def test_say_writes_each_modality(small_voice, tmp_path, modality, suffix, video, audio):
    out = tmp_path / f"clip{suffix}"
    result = run(
        "say",
        "Hello there.",
        "--emotion",
        "happy=1",
        "--voice",
        small_voice,
        "--modality",
        modality,
        "--size",
        128,
        "-o",
        out,
    )
    assert result.returncode == 0, result.stderr
    if video:
        info = probe(out)
        assert info["video_codec"] == video and info["pix_fmt"] == "yuv420p" and info["size"] == (128, 128)
        assert info["audio_codec"] == audio
    else:
        assert out.stat().st_size > 1000
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_say_video_only_is_the_av_clip_muted(small_voice, tmp_path):
    from synthesis.media import read_video

    clips = {}
    for modality in ("av", "video"):
        clips[modality] = tmp_path / f"{modality}.mp4"
        args = ("say", "Five brave violinists.", "--emotion", "sad", "--voice", small_voice, "--size", 128)
        assert run(*args, "--modality", modality, "-o", clips[modality]).returncode == 0
    np.testing.assert_array_equal(read_video(clips["video"]), read_video(clips["av"]))
    assert probe(clips["video"])["audio_codec"] is None


def test_say_writes_wav(small_voice, tmp_path):
    out = tmp_path / "speech.wav"
    assert run("say", "Hello there.", "--voice", small_voice, "--modality", "audio", "-o", out).returncode == 0
    audio, rate = read_wav(out)
    assert rate == 22050 and len(audio) > 0.3 * rate


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--emotion", "joyful=1"], "unknown emotion 'joyful'"),
        (["--emotion", "happy=-1"], "from 0 to 2"),
        (["--emotion", "happy=0"], "all zero"),
        (["--emotion", "happy=lots"], "'lots' is not a number"),
        (["--modality", "audio"], "writes .wav or .m4a"),
        (["--size", "63"], "--size 63"),
        (["--timing", "model"], "--timing model with --modality av"),
    ],
)
def test_say_bad_arguments(small_voice, tmp_path, args, fragment):
    result = run("say", "Hello.", "--voice", small_voice, *args, "-o", tmp_path / "x.mp4")
    assert_usage_error(result, fragment)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_say_refuses_unsayable_text_and_missing_directories(small_voice, tmp_path):
    assert_usage_error(run("say", "   ", "--voice", small_voice, "-o", tmp_path / "x.mp4"), "empty")
    assert_usage_error(run("say", "?!", "--voice", small_voice, "-o", tmp_path / "x.mp4"), "pronounced")
    assert_usage_error(run("say", "Hi.", "--voice", small_voice, "-o", tmp_path / "no" / "x.mp4"), "does not exist")


@pytest.mark.slow
def test_say_builds_the_default_voice_on_first_use(tmp_path):
    """``say`` on a fresh checkout: records the default actor, builds the AAM, trains, speaks.
    (A corpus of 2 sentences per emotion instead of 10, the same path in a quarter of the time.)"""
    var = tmp_path / "var"
    out = tmp_path / "hello.mp4"
    env = {"VTTS_VAR_DIR": str(var), "VTTS_DEFAULT_SENTENCES_PER_EMOTION": "2"}
    result = run("say", "Hello there.", "--emotion", "happy=1", "-o", out, env=env)
    assert result.returncode == 0, result.stderr[-2000:]
    assert probe(out)["audio_codec"] == "aac"
    assert (var / "voices" / "default" / "voice.json").is_file()
    assert len(json.loads((var / "corpus" / "default" / "corpus.json").read_text())["clips"]) == 2 + 6 * 2
    again = run("say", "Goodbye.", "-o", tmp_path / "bye.mp4", env=env)
    assert again.returncode == 0 and "training" not in again.stderr
    bad = run(
        "say",
        "Hi.",
        "-o",
        tmp_path / "x.mp4",
        env={"VTTS_VAR_DIR": str(tmp_path / "v2"), "VTTS_DEFAULT_SENTENCES_PER_EMOTION": "1"},
    )
    assert_usage_error(bad, "VTTS_DEFAULT_SENTENCES_PER_EMOTION='1'")
    assert not (tmp_path / "x.mp4").exists()


def decoded_audio(path) -> np.ndarray:
    """The AAC stream of an MP4 decoded by ffmpeg to 16-bit mono PCM."""
    import subprocess

    import imageio_ffmpeg

    command = [imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error", "-i", str(path)]
    pcm = subprocess.run([*command, "-f", "s16le", "-ac", "1", "-"], check=True, capture_output=True).stdout
    return np.frombuffer(pcm, np.int16)


def test_festival_speaks_while_the_face_is_rendered(small_voice, tmp_path, monkeypatch):
    """The phones come from festival's timing voice, the speech follows in the background: the
    face is planned and rendered before the voice has finished, and the clip is the one written
    when nothing is pending."""
    import threading

    from synthesis.actor import speech as actor_speech_module
    from synthesis.frontend import festival
    from synthesis.output import write_synthesis

    text = "Thick fog rolled over the hills before dawn."
    synthesizer = Synthesizer(small_voice)
    ready = synthesizer.synthesize(text, {"tender": 1.0})
    write_synthesis(ready, tmp_path / "ready.mp4")
    festival._recent.clear()
    release, asked = threading.Event(), threading.Event()
    real = actor_speech_module.actor_speech

    def held_back(*args, **kwargs):
        asked.set()
        assert release.wait(30)
        return real(*args, **kwargs)

    monkeypatch.setattr(actor_speech_module, "actor_speech", held_back)
    pending = synthesizer.synthesize(text, {"tender": 1.0})
    assert asked.wait(30) and pending.audio_pending
    np.testing.assert_array_equal(pending.params, ready.params)
    frames = list(pending.frames())  # rendering does not wait for the voice
    assert len(frames) == ready.n_frames and pending.audio_pending
    writer = threading.Thread(target=write_synthesis, args=(pending, tmp_path / "pending.mp4"))
    writer.start()
    release.set()
    writer.join(60)
    np.testing.assert_array_equal(pending.audio, ready.audio)
    for name in ("ready.mp4", "pending.mp4"):
        info = probe(tmp_path / name)
        assert (info["video_codec"], info["audio_codec"], info["frames"]) == ("h264", "aac", ready.n_frames)
    np.testing.assert_array_equal(decoded_audio(tmp_path / "pending.mp4"), decoded_audio(tmp_path / "ready.mp4"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pending.mp4", "ready.mp4"]


def test_speech_that_disagrees_with_its_timing_is_refused(small_voice, monkeypatch):
    from synthesis.actor import speech as actor_speech_module
    from synthesis.frontend.espeak import Phone, SpeechResult

    real = actor_speech_module.actor_timing

    def shifted(text, weights):
        timed = real(text, weights)
        first, second = timed.phones[0], timed.phones[1]
        moved = [Phone(first.name, first.start, first.end + 10, first.word_index)]
        moved.append(Phone(second.name, second.start + 10, second.end, second.word_index))
        return SpeechResult(timed.audio, timed.sample_rate, moved + timed.phones[2:])

    monkeypatch.setattr(actor_speech_module, "actor_timing", shifted)
    result = Synthesizer(small_voice).synthesize("Five brave violinists.", {"happy": 1.0})
    with pytest.raises(RuntimeError, match="lips and audio would disagree"):
        _ = result.audio


def test_video_only_never_waits_for_the_voice(small_voice, monkeypatch):
    from synthesis.actor import speech as actor_speech_module

    def refuse(*args, **kwargs):
        raise AssertionError("video without audio asked for speech")

    monkeypatch.setattr(actor_speech_module, "actor_speech", refuse)
    synthesizer = Synthesizer(small_voice)
    for durations in ("audio", "model"):
        result = synthesizer.synthesize("Five brave violinists.", {"sad": 1.0}, durations=durations, speech=False)
        assert not result.audio_pending and not result.audio.any()


def test_bilabials_close_the_lips_in_the_rendered_frames(small_voice):
    """Judged by an instrument that is not the model: dlib's 68 points on the rendered frames.
    At the middle of every /b p m/ the inner lips meet; at the stressed vowels they are apart."""
    from synthesis.face_measures import BILABIALS, FaceMeasures, detect_clip, phone_frames

    result = Synthesizer(small_voice).synthesize("Bob bought a map of Bombay.", {"neutral": 1.0}, speech=False)
    points = detect_clip(result.frames())
    assert not np.isnan(points).any()  # a face in every frame
    gap = FaceMeasures.from_points(points).lip_gap  # pixels at 160 x 160
    closed = gap[phone_frames(result.phones, result.fps, result.n_frames, BILABIALS)]
    stressed = [p for p in result.phones if p.name.startswith("'")]
    opened = gap[[min(int(0.5 * (p.start + p.end) * result.fps), result.n_frames - 1) for p in stressed]]
    assert len(closed) >= 6 and len(opened) >= 4
    assert np.median(closed) < 1.0, closed
    assert np.median(opened) > 2.5 * max(np.median(closed), 0.4), (closed, opened)

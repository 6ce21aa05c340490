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
    result = Synthesizer(small_voice).synthesize(clip["text"], {"sad": 1.0}, engine="festival")
    assert result.sample_rate == rate and result.n_frames == clip["frames"]
    np.testing.assert_array_equal(result.audio, recorded)


def test_the_voices_own_speech_can_take_the_recordings_timing(small_corpus, small_voice):
    """Study stimuli of a corpus sentence last as long as its recording, whoever speaks: the front
    end's timing is the one the corpus was recorded with."""
    root, corpus = small_corpus
    clip = next(c for c in corpus["clips"] if c["kind"] == "speech" and c["emotion"] == "angry")
    synthesizer = Synthesizer(small_voice)
    timed = synthesizer.synthesize(clip["text"], {"angry": 1.0}, durations="front-end")
    recorded, rate = read_wav(root / clip["audio"])
    assert timed.n_frames == clip["frames"] and abs(len(timed.audio) - len(recorded)) < rate / 25
    assert timed.audio.any() and not np.array_equal(timed.audio[: len(recorded)], recorded[: len(timed.audio)])
    own = synthesizer.synthesize(clip["text"], {"angry": 1.0})  # the duration model's timing
    assert own.n_frames != timed.n_frames or np.abs(own.params - timed.params).max() > 1e-3
    with pytest.raises(UsageError, match="'front-end'"):
        synthesizer.synthesize(clip["text"], {"angry": 1.0}, durations="festival")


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
    with the target can hold it off: the exact 5% is tested on synthetic input in test_gv). The
    head's pose takes its GV over every frame, the rest over the speech frames."""
    from synthesis.frontend.analysis import analyse
    from synthesis.frontend.labels import PAUSE
    from synthesis.hmm.generation import expression_lambda, generate_trajectory, phone_frames_from_times
    from synthesis.hmm.gv import global_variance, speech_frames

    voice = load_voice(small_voice)
    assert voice.gv.cluster_log_means.shape == (7, voice.aam.n_modes)
    whole = voice.gv.whole_utterance
    assert list(whole) == [name.startswith("pose") for name in voice.aam.mode_names_] and whole.sum() == 2
    utterance = analyse("Please put the empty bottles back in the kitchen.", lead_in=0.2)
    frames = phone_frames_from_times(utterance.phones, utterance.duration)
    speech = speech_frames(frames, [c.phone == PAUSE for c in utterance.contexts])  # where GV is taken
    assert 0 < speech.sum() < len(speech)

    def variance(trajectory):  # each dimension's over the frames its GV is taken over
        return np.where(whole, global_variance(trajectory), global_variance(trajectory, speech))

    for emotion in ("angry", "sad"):
        lam = expression_lambda(np.eye(6)[EMOTIONS.index(emotion)], voice.stream.weights_)
        args = (voice.stream, voice.duration, voice.inventory, utterance.contexts, frames, lam)
        plain, _ = generate_trajectory(*args)
        with_gv, _ = generate_trajectory(*args, voice.gv)
        target = np.exp(voice.gv.log_mean(lam))
        moving = voice.gv.modelled & (target > 1e-3)  # held to a GV, and moving within a sentence at all
        assert moving.sum() >= voice.aam.n_modes - 3
        ratio = variance(with_gv)[moving] / target[moving]
        plain_ratio = variance(plain)[moving] / target[moving]
        assert np.all(np.abs(np.log(ratio)) <= np.abs(np.log(plain_ratio)) + 1e-9), (ratio, plain_ratio)
        assert abs(np.median(ratio) - 1) < 0.05, ratio
        assert np.median(np.abs(np.log(plain_ratio))) > 0.1  # MLPG alone is off (either way)


def test_a_voice_from_before_gv_loads_and_generates_plain_mlpg(small_voice, tmp_path):
    old = tmp_path / "old"
    old.mkdir()
    (old / "aam.npz").write_bytes((small_voice / "aam.npz").read_bytes())
    with np.load(small_voice / "cat.npz") as data:
        np.savez(old / "cat.npz", **{k: data[k] for k in data.files if k.startswith(("aam_", "dur_"))})
    meta = json.loads((small_voice / "voice.json").read_text())
    meta["version"] = 1
    del meta["gv"], meta["speech"]
    (old / "voice.json").write_text(json.dumps(meta))
    assert load_voice(old).gv is None and load_voice(old).speech is None
    text = "Five brave violinists."
    old_clip = Synthesizer(old).synthesize(text, {"happy": 1.0}, speech=False)
    festival = {"speech": False, "engine": "festival"}
    plain = Synthesizer(small_voice).synthesize(text, {"happy": 1.0}, gv=False, **festival)
    with_gv = Synthesizer(small_voice).synthesize(text, {"happy": 1.0}, **festival)
    np.testing.assert_allclose(old_clip.params, plain.params)
    assert np.abs(with_gv.params - plain.params).max() > 0.05 * np.abs(plain.params).max()
    result = run("say", text, "--voice", old, "--modality", "video", "--size", 64, "-o", tmp_path / "x.mp4")
    assert result.returncode == 0 and "no global-variance model" in result.stderr
    meta["version"], meta["gv"] = 2, True  # claims a GV model that cat.npz lacks
    (old / "voice.json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match=r"cat\.npz"):
        load_voice(old)


def test_a_voice_from_before_whole_utterance_gv_takes_every_dimension_over_speech(small_voice, tmp_path, monkeypatch):
    """Without the whole-utterance flags (voices trained before them) every dimension's GV is over
    the speech frames in one pass, as then; with them, a second pass takes the pose over every
    frame; flags of the wrong size are refused."""
    import synthesis.hmm.generation as generation

    older = tmp_path / "older"
    older.mkdir()
    for name in ("aam.npz", "voice.json"):
        (older / name).write_bytes((small_voice / name).read_bytes())
    with np.load(small_voice / "cat.npz") as data:
        arrays = {k: data[k] for k in data.files}
    np.savez(older / "cat.npz", **{k: v for k, v in arrays.items() if k != "gv_whole_utterance"})
    assert load_voice(older).gv.whole_utterance is None
    passes = []  # per mlpg_gv call: (how many dimensions, over the speech frames only)
    original = generation.mlpg_gv

    def recording(*args, **kwargs):
        passes.append((kwargs["start"].shape[1], kwargs["gv_frames"] is not None))
        return original(*args, **kwargs)

    monkeypatch.setattr(generation, "mlpg_gv", recording)
    text, festival = "Five brave violinists.", {"speech": False, "engine": "festival"}
    Synthesizer(older).synthesize(text, {"angry": 1.0}, **festival)
    gv = load_voice(older).gv
    assert passes == [(gv.modelled.sum(), True)]
    passes.clear()
    Synthesizer(small_voice).synthesize(text, {"angry": 1.0}, **festival)
    pose = (gv.modelled & load_voice(small_voice).gv.whole_utterance).sum()
    assert pose == 2 and passes == [(gv.modelled.sum() - pose, True), (pose, False)]
    np.savez(older / "cat.npz", **{**arrays, "gv_whole_utterance": np.ones(3, bool)})
    with pytest.raises(ModelFileError, match="global-variance"):
        load_voice(older)


def video_only_copy(voice, directory):
    """``voice`` as a version 2 voice, from before the speech streams."""
    directory.mkdir()
    (directory / "aam.npz").write_bytes((voice / "aam.npz").read_bytes())
    with np.load(voice / "cat.npz") as data:
        np.savez(directory / "cat.npz", **{k: data[k] for k in data.files if k.startswith(("aam_", "dur_", "gv_"))})
    meta = json.loads((voice / "voice.json").read_text())
    meta["version"] = 2
    del meta["speech"]
    (directory / "voice.json").write_text(json.dumps(meta))
    return directory


def test_a_voice_from_before_the_speech_streams_speaks_with_its_engine(small_voice, tmp_path):
    old = video_only_copy(small_voice, tmp_path / "old")
    assert load_voice(old).speech is None
    text = "Five brave violinists."
    old_clip = Synthesizer(old).synthesize(text, {"happy": 1.0})
    festival = Synthesizer(small_voice).synthesize(text, {"happy": 1.0}, engine="festival")
    np.testing.assert_array_equal(old_clip.audio, festival.audio)
    with pytest.raises(UsageError, match="no speech streams"):
        Synthesizer(old).synthesize(text, {"happy": 1.0}, engine="model")
    result = run("say", text, "--voice", old, "--size", 64, "-o", tmp_path / "x.mp4")
    assert result.returncode == 0 and "no speech streams" in result.stderr and "speech by festival" in result.stdout
    assert_usage_error(run("say", text, "--voice", old, "--speech", "model", "-o", tmp_path / "y.mp4"), "--streams av")


def test_damaged_speech_streams_are_refused_by_name(small_voice, tmp_path):
    broken = tmp_path / "broken"
    broken.mkdir()
    for name in ("aam.npz", "cat.npz"):
        (broken / name).write_bytes((small_voice / name).read_bytes())
    meta = json.loads((small_voice / "voice.json").read_text())
    for damage, fragment in (
        (lambda m: m.pop("speech"), "speech is missing"),
        (lambda m: m["speech"]["streams"].pop("lf0"), "speech.streams.lf0 is missing"),
        (lambda m: m["speech"].update(mcep_order=24), "another vocoder layout"),
        (lambda m: m["speech"].update(gv=["bap"]), "speech.gv"),
    ):
        damaged = json.loads(json.dumps(meta))
        damage(damaged)
        (broken / "voice.json").write_text(json.dumps(damaged))
        with pytest.raises(ModelFileError, match=fragment):
            load_voice(broken)
    with np.load(small_voice / "cat.npz") as data:
        np.savez(broken / "cat.npz", **{k: data[k] for k in data.files if not k.startswith("lf0_gv")})
    (broken / "voice.json").write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match=r"cat\.npz"):
        load_voice(broken)


def test_model_speech_and_the_face_share_one_timing(small_voice):
    """One duration model times both: the audio is silent in the leading pause and speaks from the
    first phone's planned start, and the clip's phones are the plan's."""
    from synthesis.frontend.labels import is_vowel
    from synthesis.hmm.features import MODEL_RATE

    result = Synthesizer(small_voice).synthesize("Five brave violinists.", {"sad": 1.0})
    assert result.phones[0].name == "_" and result.phones[1].name != "_"
    first_vowel = next(p for p in result.phones if is_vowel(p.name))
    audio = result.audio.astype(float)
    window = result.sample_rate // 100  # 10 ms
    energy = np.array([np.sqrt(np.mean(audio[i : i + window] ** 2)) for i in range(0, len(audio) - window, window)])
    loud = np.nonzero(energy > 0.1 * energy.max())[0]
    # loud from the first phone (a quiet /f/ may not be) to no later than the first vowel's start
    assert result.phones[1].start - 0.03 <= loud[0] / 100 <= first_vowel.start + 0.03, (loud[0] / 100, result.phones)
    assert energy[: int(result.phones[1].start * 100) - 3].max() < 0.02 * energy.max()  # the lead-in is silent
    assert abs(len(result.audio) / result.sample_rate - result.n_frames / result.fps) < 1 / result.fps
    frames = [round((p.end - p.start) * MODEL_RATE) for p in result.phones]
    assert sum(frames) / MODEL_RATE == pytest.approx(result.phones[-1].end)


def test_expression_weights_interpolate_f0_linearly(small_voice):
    """CAT means are linear in lambda and lambda in the weights: on one plan of states, log F0's
    frame means for happy=0.5 + sad=0.5 are the midpoint of happy's and sad's, and generation
    without GV (linear in the means, variances fixed) keeps it so."""
    from synthesis.frontend.analysis import analyse
    from synthesis.hmm.acoustic import msd_mlpg
    from synthesis.hmm.generation import expand, expression_lambda, plan_states

    voice = load_voice(small_voice)
    timer = Synthesizer(voice).timer(np.eye(len(EMOTIONS))[0])  # the voice's front end: festival's phones
    utterance = analyse("The boat was moored by the old stone bridge.", lead_in=0.2, speak=timer)
    lambdas = {
        name: expression_lambda(np.array(w, float), voice.stream.weights_)
        for name, w in (("happy", [0, 0, 0, 0, 1, 0]), ("sad", [0, 0, 0, 0, 0, 1]), ("mix", [0, 0, 0, 0, 0.5, 0.5]))
    }
    asked = np.union1d(voice.stream.asked_questions(), voice.speech.asked_questions())
    plan = plan_states(voice.duration, voice.inventory, utterance.contexts, None, lambdas["happy"], asked)
    lf0 = {name: expand(voice.speech.streams["lf0"], plan, lam) for name, lam in lambdas.items()}
    np.testing.assert_allclose(lf0["mix"][0], 0.5 * (lf0["happy"][0] + lf0["sad"][0]), atol=1e-12)
    voiced = np.ones(plan.n_frames, bool)
    generated = {name: msd_mlpg(*lf0[name], voiced) for name in lambdas}
    np.testing.assert_allclose(generated["mix"], 0.5 * (generated["happy"] + generated["sad"]), atol=1e-9)
    assert np.mean(generated["happy"]) > np.mean(generated["sad"])  # the actor's happy is higher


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


@pytest.mark.parametrize("engine", ["model", "festival"])
def test_video_only_is_the_av_clips_picture(small_voice, engine):
    synthesizer = Synthesizer(small_voice)
    text = "Five brave violinists."
    av = synthesizer.synthesize(text, {"angry": 1.0}, engine=engine)
    video = synthesizer.synthesize(text, {"angry": 1.0}, speech=False, engine=engine)
    np.testing.assert_array_equal(video.params, av.params)
    assert av.audio.any() and not video.audio.any()
    model = synthesizer.synthesize(text, {"angry": 1.0}, durations="model", speech=False, engine=engine)
    assert model.n_frames > 10 and not model.audio.any()
    if engine == "model":  # the voice's own speech is timed by its duration model already
        np.testing.assert_array_equal(model.params, av.params)
    else:  # festival's timing is not the duration model's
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
        (["--timing", "model", "--speech", "festival"], "--timing model with --speech festival"),
        (["--speech", "espeak"], "learned festival's phones"),
        (["--speech", "opera"], "invalid choice: 'opera'"),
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
    ready = synthesizer.synthesize(text, {"tender": 1.0}, engine="festival")
    write_synthesis(ready, tmp_path / "ready.mp4")
    festival._recent.clear()
    release, asked = threading.Event(), threading.Event()
    real = actor_speech_module.actor_speech

    def held_back(*args, **kwargs):
        asked.set()
        assert release.wait(30)
        return real(*args, **kwargs)

    monkeypatch.setattr(actor_speech_module, "actor_speech", held_back)
    pending = synthesizer.synthesize(text, {"tender": 1.0}, engine="festival")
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
    result = Synthesizer(small_voice).synthesize("Five brave violinists.", {"happy": 1.0}, engine="festival")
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

    result = Synthesizer(small_voice).synthesize(
        "Bob bought a map of Bombay.", {"neutral": 1.0}, speech=False, engine="festival"
    )
    points = detect_clip(result.frames())
    assert not np.isnan(points).any()  # a face in every frame
    gap = FaceMeasures.from_points(points).lip_gap  # pixels at 160 x 160
    closed = gap[phone_frames(result.phones, result.fps, result.n_frames, BILABIALS)]
    stressed = [p for p in result.phones if p.name.startswith("'")]
    opened = gap[[min(int(0.5 * (p.start + p.end) * result.fps), result.n_frames - 1) for p in stressed]]
    assert len(closed) >= 6 and len(opened) >= 4
    assert np.median(closed) < 1.0, closed
    assert np.median(opened) > 2.5 * max(np.median(closed), 0.4), (closed, opened)


@pytest.mark.slow
def test_training_names_unusable_audio_and_resamples_other_rates(small_corpus, small_voice, tmp_path):
    """A silent clip and a clipped one are left out of the speech streams by name; a clip at
    16 kHz is resampled and used; training goes on; a corpus with no usable audio stops clearly."""
    import shutil

    from scipy.signal import resample_poly

    from synthesis.media import write_wav

    corpus = tmp_path / "corpus"
    shutil.copytree(small_corpus[0], corpus)
    index = json.loads((corpus / "corpus.json").read_text())
    train = [c for c in index["clips"] if c["kind"] == "speech" and c["split"] == "train"]
    silent, clipped, other_rate = train[0], train[1], train[2]
    audio, rate = read_wav(corpus / silent["audio"])
    write_wav(corpus / silent["audio"], np.zeros_like(audio), rate)
    audio, rate = read_wav(corpus / clipped["audio"])
    write_wav(corpus / clipped["audio"], np.clip(audio.astype(np.int32) * 40, -32768, 32767).astype(np.int16), rate)
    audio, rate = read_wav(corpus / other_rate["audio"])
    write_wav(corpus / other_rate["audio"], resample_poly(audio.astype(float), 320, 441).astype(np.int16), 16000)
    result = run("train", corpus, "--aam", small_voice / "aam.npz", "-o", tmp_path / "voice")
    assert result.returncode == 0, result.stderr[-2000:]
    assert f"clip {silent['id']}: its audio is silent" in result.stdout
    assert f"clip {clipped['id']}: its audio is clipped" in result.stdout
    info = load_voice(tmp_path / "voice").info
    assert info["speech_sentences"] == len(train) - 2 and len(info["speech_notes"]) == 2, info["speech_notes"]
    for clip in train:
        audio, rate = read_wav(corpus / clip["audio"])
        write_wav(corpus / clip["audio"], np.zeros_like(audio), rate)
    assert_usage_error(
        run("train", corpus, "--aam", small_voice / "aam.npz", "-o", tmp_path / "none"), "--streams video"
    )
    assert not (tmp_path / "none").exists()
    video = run("train", corpus, "--aam", small_voice / "aam.npz", "-o", tmp_path / "video", "--streams", "video")
    assert video.returncode == 0 and load_voice(tmp_path / "video").speech is None


def test_voices_of_one_corpus_share_their_speech_streams(small_corpus, small_voice, tmp_path):
    """A base-AAM voice that takes the regions voice's acoustic streams has exactly the streams it
    would have trained itself (they do not depend on the AAM), its own face stream, and speaks."""
    from synthesis.aam import AAM, TrainingSet, save_model
    from synthesis.corpus import Corpus

    corpus_dir = small_corpus[0]
    aam = AAM("base").fit(TrainingSet.from_corpus(Corpus.open(corpus_dir), 30))
    save_model(aam, tmp_path / "base.npz")
    own = train_voice(corpus_dir, tmp_path / "base.npz", tmp_path / "own")
    result = run(
        "train", corpus_dir, "--aam", tmp_path / "base.npz", "-o", tmp_path / "shared", "--speech-from", small_voice
    )
    assert result.returncode == 0, result.stderr[-2000:]
    shared = load_voice(tmp_path / "shared")
    with np.load(tmp_path / "own" / "cat.npz") as a, np.load(tmp_path / "shared" / "cat.npz") as b:
        speech_keys = [k for k in a.files if k.split("_")[0] in ("mcep", "lf0", "bap", "vuv")]
        assert speech_keys and sorted(a.files) == sorted(b.files)
        for key in a.files:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)  # the face's too: same AAM
    assert (
        shared.info["speech_from"] == str(small_voice)
        and shared.info["speech_sentences"] == own.info["speech_sentences"]
    )
    text = "Five brave violinists."
    np.testing.assert_array_equal(
        Synthesizer(tmp_path / "shared").synthesize(text, {"sad": 1.0}).audio,
        Synthesizer(tmp_path / "own").synthesize(text, {"sad": 1.0}).audio,
    )
    # Given as a loaded voice rather than a path, the source is still named by its directory.
    again = train_voice(corpus_dir, aam, tmp_path / "again", speech_from=load_voice(small_voice))
    assert again.info["speech_from"] == str(small_voice) and again.directory == tmp_path / "again"


def test_speech_is_shared_only_between_voices_that_can_share_it(small_corpus, small_voice, tmp_path):
    import shutil

    corpus_dir = small_corpus[0]
    other = tmp_path / "other-corpus"
    shutil.copytree(corpus_dir, other)
    aam = small_voice / "aam.npz"
    assert_usage_error(
        run("train", other, "--aam", aam, "-o", tmp_path / "a", "--speech-from", small_voice), "not " + str(other)
    )
    assert_usage_error(
        run("train", corpus_dir, "--aam", aam, "-o", tmp_path / "b", "--speech-from", small_voice, "--realign", "1"),
        "--realign 0",
    )
    assert_usage_error(
        run(
            "train", corpus_dir, "--aam", aam, "-o", tmp_path / "c", "--speech-from", small_voice, "--streams", "video"
        ),
        "streams av",
    )
    video = run("train", corpus_dir, "--aam", aam, "-o", tmp_path / "video", "--streams", "video")
    assert video.returncode == 0
    assert_usage_error(
        run("train", corpus_dir, "--aam", aam, "-o", tmp_path / "d", "--speech-from", tmp_path / "video"),
        "no speech streams",
    )
    assert not any((tmp_path / name).exists() for name in "abcd")

"""Stimuli from the embedded synthesizer: jobs with progress, the real database worker, trapping cards."""

from __future__ import annotations

import numpy as np
import pytest

from evalsite.studies.jobs import synthesis_job_create, synthesis_job_run, trap_card_lines, trap_stimuli_create
from evalsite.studies.models import Sentence, Stimulus, SynthesisJob, System
from synthesis.media import probe, probe_media, read_video
from tests.evalsite.helpers import manage

pytestmark = pytest.mark.django_db


@pytest.fixture
def synth_system(small_voice):
    return System.objects.create(
        slug="regions", name="Regions AAM", source=System.Source.SYNTHESIZER, voice=str(small_voice)
    )


def test_a_job_renders_each_stimulus_once_and_counts_its_progress(synth_system, media_root):
    sentence = Sentence.objects.create(key="t1", text="The boat was moored by the old stone bridge.")
    job = synthesis_job_create(
        system=synth_system,
        sentences=[sentence],
        emotions=["happy", "sad"],
        modalities=["av", "audio"],
        size=128,
        enqueue=False,
    )
    assert job.total == 4

    class Counter:
        n = 0

        def update(self, k):
            self.n += k

    progress = Counter()
    job = synthesis_job_run(job, progress=progress)
    assert job.status == SynthesisJob.Status.DONE and job.done == 4 and progress.n == 4, job.message
    stimuli = Stimulus.objects.filter(system=synth_system)
    assert stimuli.count() == 4
    video = stimuli.get(emotion="happy", modality="av")
    facts = probe(video.file.path)
    assert facts["video_codec"] == "h264" and facts["audio_codec"] == "aac" and facts["size"] == (128, 128)
    assert abs(video.duration - facts["duration"]) < 0.05 and video.duration > 1.5
    audio = stimuli.get(emotion="sad", modality="audio")
    assert audio.file.name.endswith(".m4a") and not probe_media(audio.file.path)["has_video"]
    # Running the job again renders nothing new: stimuli that exist are kept.
    again = synthesis_job_run(job)
    assert again.status == SynthesisJob.Status.DONE and Stimulus.objects.filter(system=synth_system).count() == 4


def test_a_failing_job_says_why(media_root):
    system = System.objects.create(
        slug="broken", name="b", source=System.Source.SYNTHESIZER, voice="/nonexistent/voice"
    )
    sentence = Sentence.objects.create(key="t1", text="Hello there.")
    job = synthesis_job_run(
        synthesis_job_create(system=system, sentences=[sentence], emotions=["sad"], modalities=["av"], enqueue=False)
    )
    assert job.status == SynthesisJob.Status.FAILED and "voice" in job.message.lower()


def test_bad_job_requests_are_refused():
    system = System.objects.create(slug="s", name="s", source=System.Source.SYNTHESIZER)
    external = System.objects.create(slug="e", name="e")
    sentence = Sentence.objects.create(key="t1", text="Hello there.")
    with pytest.raises(ValueError, match="emotion 'joy'"):
        synthesis_job_create(system=system, sentences=[sentence], emotions=["joy"], modalities=["av"])
    with pytest.raises(ValueError, match="not a synthesizer"):
        synthesis_job_create(system=external, sentences=[sentence], emotions=["sad"], modalities=["av"])
    assert SynthesisJob.objects.count() == 0


def test_trapping_cards_show_the_answer_part_way_through(small_voice, media_root):
    stimuli = trap_stimuli_create(answers=["sad"], modalities=["video", "audio"], size=128, voice=small_voice)
    video = next(s for s in stimuli if s.modality == "video")
    assert video.role == Stimulus.Role.TRAP and video.trap_answer == "sad"
    frames = read_video(video.file.path)
    brightness = frames.reshape(len(frames), -1).mean(axis=1)
    card = brightness > 200  # the card is a white page; the face frames are far darker
    assert 0 < card.argmax() < len(frames) // 2 and card[: card.argmax()].sum() == 0
    assert 40 <= card.sum() <= 60  # two seconds at 25 fps
    assert not card[0] and not card[-1]
    assert trap_card_lines("sad")[0] == ["Attention check:", "please answer Sad"]
    audio = next(s for s in stimuli if s.modality == "audio")
    assert audio.duration > 1.0 and not probe_media(audio.file.path)["has_video"]
    assert np.isfinite(audio.duration)


@pytest.mark.slow
def test_the_database_worker_runs_a_queued_job(small_voice, tmp_path):
    """The real path: the command queues a job in the database; `db_worker --batch` runs it."""
    env = {
        "DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}",
        "DJANGO_MEDIA_ROOT": str(tmp_path / "media"),
        "DJANGO_SECRET_KEY": "k" * 50,
    }
    assert manage("migrate", env=env).returncode == 0
    sentences = tmp_path / "sentences.txt"
    sentences.write_text("# test\nw1\tFive brave violinists played.\n")
    queued = manage(
        "synthesize_stimuli",
        "--system",
        "regions",
        "--voice",
        str(small_voice),
        "--sentences",
        str(sentences),
        "--emotions",
        "angry",
        "--modalities",
        "audio",
        "--size",
        "64",
        env=env,
    )
    assert queued.returncode == 0, queued.stderr
    assert "queued synthesis job" in queued.stdout
    worked = manage("db_worker", "--batch", "--no-startup-delay", env=env, timeout=300)
    assert worked.returncode == 0, worked.stderr
    check = manage(
        "shell",
        "-c",
        "from evalsite.studies.models import *; j = SynthesisJob.objects.get(); "
        "print(j.status, j.done, j.total, Stimulus.objects.filter(sentence__key='w1', emotion='angry').count())",
        env=env,
    )
    assert check.stdout.strip().splitlines()[-1].split() == ["done", "1", "1", "1"], check.stdout + check.stderr


@pytest.mark.slow
def test_synthesize_stimuli_refuses_bad_input_with_one_line(tmp_path):
    env = {"DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}", "DJANGO_SECRET_KEY": "k" * 50}
    assert manage("migrate", env=env).returncode == 0
    result = manage("synthesize_stimuli", "--system", "x", "--keys", "nope", env=env)
    assert result.returncode == 2 and "no sentence with key nope" in result.stderr and "Traceback" not in result.stderr
    result = manage("synthesize_stimuli", "--system", "x", "--keys", "nope", "--emotions", "joy", env=env)
    assert result.returncode == 2 and "emotion 'joy'" in result.stderr
    check = manage("shell", "-c", "from evalsite.studies.models import System; print(System.objects.count())", env=env)
    assert check.stdout.strip().splitlines()[-1] == "0"


def test_broken_clips_are_far_from_the_real_ones(small_voice, media_root):
    from evalsite.studies.jobs import broken_stimuli_create
    from synthesis.cards import broken
    from synthesis.voice import Synthesizer

    sentence = Sentence.objects.create(key="g1", text="Five brave violinists played for the festival.")
    [stimulus] = broken_stimuli_create(
        sentences=[sentence], emotions=["neutral"], modalities=["video"], size=96, voice=small_voice
    )
    assert stimulus.role == Stimulus.Role.BROKEN and stimulus.system.slug == "broken-clips"
    real = Synthesizer(small_voice).synthesize(sentence.text, {"neutral": 1.0}, size=96)
    wrong = broken(real)
    assert wrong.n_frames == real.n_frames
    lips = lambda s: s.landmarks()  # noqa: E731
    # The broken face moves several times as far from the mean as the real one does.
    real_spread = np.abs(lips(real) - lips(real).mean(axis=0)).mean()
    wrong_spread = np.abs(lips(wrong) - lips(real).mean(axis=0)).mean()
    assert wrong_spread > 2.5 * real_spread
    # and its first frame is the real clip's last, exaggerated: the speech runs against the face.
    n_pose = real.aam.n_pose
    assert np.allclose(wrong.params[0, :n_pose], real.params[-1, :n_pose])
